"""Building blocks of the HTML pages: table cells and tables, embedded figures, number
formats, display units of factors, and the Jinja2 environment of ``report/templates``.

Used by the report (:mod:`recoil_uq.report.html`, :mod:`recoil_uq.report.sections`) and the
nightly index (:mod:`recoil_uq.nightly.index`).
"""

from __future__ import annotations

import base64
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import xarray as xr
from jinja2 import Environment, PackageLoader, StrictUndefined

from recoil_uq.model.factors import FACTORS
from recoil_uq.model.metrics import label_of
from recoil_uq.report.figures import figure_to_png_bytes

__all__ = [
    "Cell",
    "Table",
    "FigureImage",
    "FIGURE_DPI",
    "MAX_TABLE_ROWS",
    "number_cell",
    "printed_cell",
    "text_cell",
    "verdict_cell",
    "factor_text",
    "factor_header",
    "factor_cell",
    "metric_header",
    "embed_figure",
    "environment",
    "slug",
]

#: Resolution of the embedded figures [dots per inch].
FIGURE_DPI = 110
MAX_TABLE_ROWS = 2000  # longer run tables are cut (the data is in results.nc)


@dataclass(frozen=True)
class Cell:
    """One table cell: its text, the key it sorts by (numbers sort as numbers) and a CSS
    class (``num``, ``ok``, ``bad``, ``na``, ...)."""

    text: str
    sort: str | None = None
    cls: str = ""
    href: str = ""  # the text links there (only anchors of the page: self-contained)


@dataclass(frozen=True)
class Table:
    """A sortable table: caption, column headers, rows of cells, and a note below."""

    caption: str
    columns: tuple[str, ...]
    rows: tuple[tuple[Cell, ...], ...]
    note: str = ""
    id: str = ""
    keys: tuple[str, ...] = ()  # one per row (the rows' data-key attribute), optional


@dataclass(frozen=True)
class FigureImage:
    """A figure embedded as a data URI, with its caption (and the error, if it failed)."""

    caption: str
    data_uri: str = ""
    error: str = ""
    id: str = ""


def number_cell(value: Any, digits: int = 4, unit: str = "", *, strip: bool = False) -> Cell:
    """A number with ``digits`` significant digits (fixed notation unless very large or
    small; integers as integers; ``strip``: no trailing zeros), sorting by its value."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        return Cell(str(value))
    if not math.isfinite(number):
        return Cell("–", sort="", cls="na")
    if number == int(number) and abs(number) < 1e9:
        text = str(int(number))
    elif abs(number) >= 10 ** (digits + 2) or abs(number) < 10 ** -(digits - 1):
        text = f"{number:.{digits - 1}e}"
    else:
        decimals = max(0, digits - 1 - int(math.floor(math.log10(abs(number)))))
        text = f"{number:.{decimals}f}"
        if strip and "." in text:
            text = text.rstrip("0").rstrip(".")
    return Cell(f"{text} {unit}".strip(), sort=repr(number), cls="num")


def printed_cell(value: float, unit: str) -> Cell:
    """A published number as the paper prints it."""
    return Cell(f"{value:g} {unit}".strip(), sort=repr(float(value)), cls="num")


def text_cell(value: Any, cls: str = "") -> Cell:
    """A text cell (sorts as text)."""
    return Cell(str(value), cls=cls)


def verdict_cell(text: str) -> Cell:
    """A verdict of the reproduction, coloured: reproduced green, not reproduced red."""
    cls = {"reproduced": "ok", "not reproduced": "bad"}.get(text, "na")
    return Cell(text, cls=f"verdict {cls}")


def factor_text(name: str, value: float) -> str:
    """A factor value with its display unit (mm for the riser sizes, degrees for the phase)."""
    factor = FACTORS.get(name)
    if factor is not None and factor.display_unit:
        return f"{value * factor.display_scale:.4g} {factor.display_unit}"
    if name == "heave_frequency":
        return f"{value:.4g} rad/s"
    unit = FACTORS[name].unit if name in FACTORS else ""
    return f"{value:.4g}" + ("°" if unit == "deg" else f" {unit}" if unit not in ("1", "") else "")


def factor_header(name: str) -> str:
    """A column header ``long name [display unit]`` for a factor."""
    if name in FACTORS:
        unit = FACTORS[name].shown_unit
        return f"{FACTORS[name].long_name} [{'–' if unit == '1' else unit}]"
    return name


def factor_cell(name: str, value: float) -> Cell:
    """A factor value as a number cell, in its display unit."""
    scale = FACTORS[name].display_scale if name in FACTORS else 1.0
    return number_cell(value * scale, 5, strip=True)


def metric_header(ds: xr.Dataset, name: str) -> str:
    """A column header ``short label [unit]`` for a stored output."""
    unit = str(ds[name].attrs.get("units", "")) if name in ds.variables else ""
    label = label_of(name)
    return f"{label} [{unit}]" if unit and unit != "1" else label


def embed_figure(caption: str, draw: Callable[[], Any], figure_id: str = "") -> FigureImage:
    """Draw one figure (a callable returning an Axes or a Figure) and embed it as PNG; a
    figure that cannot be drawn becomes a note with the error, not a broken report."""
    try:
        png = figure_to_png_bytes(draw(), dpi=FIGURE_DPI)
    except Exception as error:  # a figure must not take the report down
        return FigureImage(caption, error=f"{type(error).__name__}: {error}", id=figure_id)
    uri = "data:image/png;base64," + base64.b64encode(png).decode("ascii")
    return FigureImage(caption, data_uri=uri, id=figure_id)


def environment() -> Environment:
    """The Jinja2 environment of the page templates (``recoil_uq/report/templates``), with the
    ``number`` filter."""
    env = Environment(
        loader=PackageLoader("recoil_uq.report", "templates"),
        autoescape=True,
        undefined=StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.filters["number"] = lambda value, digits=4: number_cell(value, digits).text
    return env


def slug(text: str) -> str:
    """``text`` as an HTML anchor (lower case, non-alphanumerics as dashes)."""
    return "".join(c if c.isalnum() else "-" for c in text.lower()).strip("-")
