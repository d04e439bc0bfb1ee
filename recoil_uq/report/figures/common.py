"""What every figure family shares: display units and labels, the collision margin line,
titles that wrap to their axes, figure creation (not through pyplot) and PNG output.

Labels are ``long_name [units]`` from the variables' attributes; forces and stiffnesses are
shown in kN or MN and riser diameters and wall thicknesses in mm (display only). Titles are
set through :func:`set_title` / :func:`set_suptitle`, which break them into lines no wider
than the axes (or the figure), measured in the title's font: a title is never cut at the
edges of the image, which :func:`figure_to_png_bytes` also crops to what is drawn.
"""

from __future__ import annotations

import functools
import io
import re
import textwrap
from collections.abc import Mapping
from typing import Any

import numpy as np
import xarray as xr
from matplotlib import rcParams
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.font_manager import FontProperties
from matplotlib.text import Text
from matplotlib.textpath import TextToPath
from matplotlib.ticker import MaxNLocator

from recoil_uq.model.factors import FACTORS
from recoil_uq.model.options import stored_options
from recoil_uq.study import store

__all__ = [
    "FIGSIZE",
    "PNG_DPI",
    "figure_to_png_bytes",
    "save_figure",
    "set_title",
    "set_suptitle",
    "wrap_to_width",
]


#: Size of a figure made by a ``plot_*`` function [in].
FIGSIZE = (7.0, 4.2)
#: Resolution of :func:`figure_to_png_bytes` [dots per inch].
PNG_DPI = 150

MAX_COLOUR = "tab:blue"
MIN_COLOUR = "tab:red"
MARGIN_COLOUR = "0.35"
#: Variables shown in millimetres when stored in metres (engineers quote pipe sizes in mm).
#: Units shown with an SI prefix chosen from the magnitude of the data.
_PREFIXED_UNITS = frozenset({"N", "N/m", "Pa", "J", "W"})


def new_axes(ax: Axes | None, figsize=FIGSIZE) -> Axes:
    """``ax``, or the Axes of a new Figure (not through pyplot: nothing registered globally)."""
    if ax is not None:
        return ax
    return Figure(figsize=figsize, layout="constrained").add_subplot()


def unit_text(units: str) -> str:
    """The unit as shown in a label (an en dash for dimensionless)."""
    return "–" if units in ("1", "-", "") else units


def sentence(text: str) -> str:
    """``text`` with its first letter in upper case."""
    return text[:1].upper() + text[1:]


def display_unit(name: str, attrs: Mapping[str, Any], values=None) -> tuple[float, str]:
    """Scale factor and unit to show a variable in (values are multiplied by the factor)."""
    units = str(attrs.get("units", ""))
    factor = FACTORS.get(name)
    if factor is not None and factor.display_unit and units == factor.unit:
        return factor.display_scale, factor.display_unit
    if units in _PREFIXED_UNITS and values is not None:
        finite = np.abs(np.asarray(values, dtype=float))
        finite = finite[np.isfinite(finite)]
        largest = float(finite.max()) if finite.size else 0.0
        for factor, prefix in ((1e-9, "G"), (1e-6, "M"), (1e-3, "k")):
            if largest >= 1.0 / factor:
                return factor, prefix + units
    return 1.0, units


def axis_label(
    name: str, attrs: Mapping[str, Any], unit: str | None = None, width: int | None = None
) -> str:
    """``Long name [unit]`` of a variable, wrapped to ``width`` characters when given."""
    long_name = str(attrs.get("long_name", name))
    unit = str(attrs.get("units", "")) if unit is None else unit
    text = f"{sentence(long_name)} [{unit_text(unit)}]"
    return textwrap.fill(text, width, break_long_words=False) if width else text


def var_label(var: xr.DataArray, values=None, width: int | None = None) -> tuple[float, str]:
    factor, unit = display_unit(str(var.name), var.attrs, var.values if values is None else values)
    return factor, axis_label(str(var.name), var.attrs, unit, width)


def factor_name(name: str) -> str:
    """Readable name of a factor or group (the factor's long name when it is one)."""
    return FACTORS[name].long_name if name in FACTORS else name


def value_text(name: str, value: float, attrs: Mapping[str, Any]) -> str:
    factor, unit = display_unit(name, attrs)
    unit = unit_text(unit)
    return f"{value * factor:.4g} {unit}" if unit != "–" else f"{value * factor:.4g}"


def degree_ticks(axis, units: str) -> None:
    """Ticks at round angles (multiples of 10, 30, 45, 60 or 90 deg) on an axis shown in deg."""
    if units == "deg":
        axis.set_major_locator(MaxNLocator(nbins=9, steps=[1, 3, 4.5, 6, 9, 10]))


def collision_margin(*datasets: xr.Dataset | None) -> float:
    """The collision margin stored with the data (solver attribute or solver options) [m]."""
    for ds in datasets:
        if ds is None:
            continue
        if "collision_margin" in ds.attrs:
            return float(ds.attrs["collision_margin"])
        options = stored_options(ds.attrs)
        if "collision_margin" in options:
            return float(options["collision_margin"])
    return 0.0


def margin_line(ax: Axes, margin: float, *, vertical: bool = False, label: bool = True) -> None:
    """The dashed collision-margin line [m], horizontal (or vertical), labelled for a legend."""
    text = f"collision margin {margin:g} m" if label else None
    line = ax.axvline if vertical else ax.axhline
    line(margin, color=MARGIN_COLOUR, linestyle="--", linewidth=1.0, label=text, zorder=1)


#: Share of the axes (or figure) width a title line may take: the measure of the text path
#: runs a few per cent short of the rendered, hinted glyphs.
_TITLE_FILL = 0.94
#: Where a long title breaks first: after "; " and ", " (the clauses of a run's factor
#: list), then between words.
_CLAUSE_END = re.compile(r"(?<=[;,]) ")


@functools.cache
def _text_path() -> TextToPath:
    return TextToPath()


def _width_pt(text: str, font: FontProperties) -> float:
    """Width of one line of ``text`` in ``font`` [pt]."""
    width, _, _ = _text_path().get_text_width_height_descent(text, font, ismath=False)
    return float(width)


def wrap_to_width(text: str, width_pt: float, font: FontProperties) -> str:
    """``text`` with line breaks so that no line is wider than ``width_pt`` points in
    ``font`` (where one word alone is wider, it keeps its own line). Breaks fall after a
    clause ("; ", ", ") where they can, else between words; line breaks already in ``text``
    are kept."""
    lines: list[str] = []
    for paragraph in text.split("\n"):
        line = ""
        for clause in _CLAUSE_END.split(paragraph):
            pieces = [clause] if _width_pt(clause, font) <= width_pt else clause.split(" ")
            for piece in pieces:
                joined = f"{line} {piece}" if line else piece
                if line and _width_pt(joined, font) > width_pt:
                    lines.append(line)
                    line = piece
                else:
                    line = joined
        lines.append(line)
    return "\n".join(lines)


def _root_figure(artist: Any) -> Figure:
    """The Figure that ``artist`` (an Axes, a Figure or a SubFigure) is drawn in."""
    fig = artist if isinstance(artist, Figure) else artist.figure
    while not isinstance(fig, Figure):
        fig = fig.figure
    return fig


def _title_font(fontsize: Any) -> FontProperties:
    size = rcParams["axes.titlesize"] if fontsize is None else fontsize
    return FontProperties(size=size, weight=rcParams["axes.titleweight"])


def set_title(ax: Axes, text: str, *, fontsize: Any = None, **kwargs: Any) -> Text:
    """``ax.set_title(text)`` with ``text`` wrapped to the width of ``ax`` (as its figure
    places it now: a layout engine only widens an axes); ``kwargs`` go to ``set_title``."""
    width = ax.get_position().width * _root_figure(ax).get_figwidth() * 72.0 * _TITLE_FILL
    return ax.set_title(
        wrap_to_width(text, width, _title_font(fontsize)), fontsize=fontsize, **kwargs
    )


def set_suptitle(fig: Figure, text: str, *, fontsize: Any = None, **kwargs: Any) -> Text:
    """``fig.suptitle(text)`` with ``text`` wrapped to the figure's width."""
    size = rcParams["figure.titlesize"] if fontsize is None else fontsize
    font = FontProperties(size=size, weight=rcParams["figure.titleweight"])
    width = _root_figure(fig).get_figwidth() * 72.0 * _TITLE_FILL
    return fig.suptitle(wrap_to_width(text, width, font), fontsize=fontsize, **kwargs)


def save_figure(figure: Figure | Axes, path, *, dpi: int = PNG_DPI):
    """Write the figure (or the figure of an Axes) to ``path`` as PNG, atomically; the path."""
    return store.save_bytes(figure_to_png_bytes(figure, dpi=dpi), path)


def figure_to_png_bytes(figure: Figure | Axes, *, dpi: int = PNG_DPI) -> bytes:
    """The figure (or the figure of an Axes) as PNG bytes, for ``store.save_bytes`` or for
    embedding (base64) in an HTML report. The image is cropped to what is drawn, with a
    small margin (``bbox_inches="tight"``): nothing that reaches past the figure's edge (a
    long label, an annotation) is cut."""
    fig = _root_figure(figure)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, bbox_inches="tight", pad_inches=0.06)
    return buffer.getvalue()
