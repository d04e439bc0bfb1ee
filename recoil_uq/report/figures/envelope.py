"""The operability envelope: an output over a two-factor grid, the safe region outlined; and,
for the force balance, the first failing acceptance check of each cell."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr
from matplotlib import colors as mcolors
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle

from recoil_uq.errors import ReportError
from recoil_uq.model.metrics import CHECKS, RIG_CHECKS
from recoil_uq.report.figures.common import (
    axis_label,
    collision_margin,
    degree_ticks,
    display_unit,
    new_axes,
    set_title,
)
from recoil_uq.study.analysis import SKIPPED_STATUS

__all__ = [
    "plot_envelope",
    "plot_failing_check",
    "cell_edges",
    "region_outline",
    "hatch_cells",
    "skipped_cells",
    "CHECK_COLOURS",
]

#: The colour of each cell category of :func:`plot_failing_check` and of the settings plane:
#: "safe", then one per
#: acceptance check of :data:`~recoil_uq.model.metrics.CHECKS` (categorical, tab10 without
#: its green, which is the safe cells'), then the rig's checks that E8 has not (RIG_CHECKS).
CHECK_COLOURS: dict[str, str] = dict(
    zip(
        ("safe", *CHECKS),
        (
            "tab:green",
            "tab:red",
            "tab:blue",
            "tab:cyan",
            "tab:purple",
            "tab:pink",
            "tab:brown",
            "tab:gray",
            "tab:orange",
        ),
        strict=True,
    )
)
# the checks of the rig's table (model-spec-rig R4.3) that E8's has not
CHECK_COLOURS.update(
    zip(
        (k for k in RIG_CHECKS if k not in CHECK_COLOURS),
        ("tab:olive", "gold", "navy", "teal", "maroon", "black"),
        strict=True,
    )
)


def cell_edges(centres: np.ndarray) -> np.ndarray:
    """Edges of the cells around sorted centres (midpoints; half a spacing beyond the ends),
    as ``pcolormesh(shading="nearest")`` draws them."""
    if centres.size == 1:
        return np.array([centres[0] - 0.5, centres[0] + 0.5])
    mid = 0.5 * (centres[1:] + centres[:-1])
    return np.concatenate([[2 * centres[0] - mid[0]], mid, [2 * centres[-1] - mid[-1]]])


def hatch_cells(
    ax: Axes, cells: np.ndarray, x_edges: np.ndarray, y_edges: np.ndarray, label: str
) -> Patch:
    """Hatch the cells not run (``cells`` is (ny, nx)); returns their legend handle."""
    for j, i in zip(*np.nonzero(cells)):
        ax.add_patch(
            Rectangle(
                (x_edges[i], y_edges[j]),
                x_edges[i + 1] - x_edges[i],
                y_edges[j + 1] - y_edges[j],
                fill=False,
                hatch="///",
                edgecolor="0.6",
                linewidth=0.0,
            )
        )
    return Patch(facecolor="white", edgecolor="0.6", hatch="///", label=label)


def skipped_cells(grid: xr.Dataset, y: str, x: str) -> np.ndarray:
    """The (ny, nx) cells a heave bound skipped (``status`` :data:`SKIPPED_STATUS`)."""
    if "status" not in grid.data_vars:
        return np.zeros((grid.sizes[y], grid.sizes[x]), dtype=bool)
    return np.asarray(grid["status"].transpose(y, x).values).astype(str) == SKIPPED_STATUS


def _skipped_label(count: int) -> str:
    return f"heave above A_max(ω), Eq. 7.2: not run ({count})"


@dataclass(frozen=True)
class _CellPlane:
    """The two grid factors of a cell figure: sorted, in display units, with their cell edges
    and the cells a heave bound skipped, (ny, nx)."""

    grid: xr.Dataset
    x: str
    y: str
    xs: np.ndarray
    ys: np.ndarray
    x_unit: str
    y_unit: str
    x_edges: np.ndarray
    y_edges: np.ndarray
    skipped: np.ndarray

    @classmethod
    def of(cls, grid: xr.Dataset, var: xr.DataArray, x: str | None, y: str | None) -> _CellPlane:
        x = x or var.dims[0]
        y = y or next(d for d in var.dims if d != x)
        grid = grid.sortby([x, y])
        (x_scale, x_unit), (y_scale, y_unit) = (display_unit(d, grid[d].attrs) for d in (x, y))
        xs = np.asarray(grid[x].values, dtype=float) * x_scale
        ys = np.asarray(grid[y].values, dtype=float) * y_scale
        return cls(
            grid,
            x,
            y,
            xs,
            ys,
            x_unit,
            y_unit,
            cell_edges(xs),
            cell_edges(ys),
            skipped_cells(grid, y, x),
        )

    def mark(self, ax: Axes, failed: np.ndarray, failed_label: str) -> list:
        """Hatch the skipped cells, cross the failed ones (not skipped), frame the axes;
        returns the legend handles of what it drew."""
        handles = []
        if self.skipped.any():
            handles.append(
                hatch_cells(
                    ax,
                    self.skipped,
                    self.x_edges,
                    self.y_edges,
                    _skipped_label(int(self.skipped.sum())),
                )
            )
        failed = failed & ~self.skipped
        if failed.any():
            fx, fy = np.meshgrid(self.xs, self.ys)
            ax.plot(fx[failed], fy[failed], "kx", markersize=6, linestyle="none")
            handles.append(
                Line2D([], [], color="black", marker="x", linestyle="none", label=failed_label)
            )
        ax.set_xlim(self.x_edges[0], self.x_edges[-1])
        ax.set_ylim(self.y_edges[0], self.y_edges[-1])
        ax.set_xlabel(axis_label(self.x, self.grid[self.x].attrs, self.x_unit))
        ax.set_ylabel(axis_label(self.y, self.grid[self.y].attrs, self.y_unit))
        degree_ticks(ax.xaxis, self.x_unit)
        degree_ticks(ax.yaxis, self.y_unit)
        return handles


def region_outline(inside: np.ndarray, x_edges: np.ndarray, y_edges: np.ndarray) -> list:
    """Segments of the cell edges between cells inside and outside a region (``inside`` is
    (ny, nx)), and of the outer border where the region touches it."""
    padded = np.pad(inside, 1, constant_values=False)
    segments = []
    for j in range(inside.shape[0]):  # vertical edges: between columns i-1 and i
        for i in range(inside.shape[1] + 1):
            if padded[j + 1, i] != padded[j + 1, i + 1]:
                segments.append([(x_edges[i], y_edges[j]), (x_edges[i], y_edges[j + 1])])
    for j in range(inside.shape[0] + 1):  # horizontal edges: between rows j-1 and j
        for i in range(inside.shape[1]):
            if padded[j, i + 1] != padded[j + 1, i + 1]:
                segments.append([(x_edges[i], y_edges[j]), (x_edges[i + 1], y_edges[j])])
    return segments


def plot_envelope(
    grid: xr.Dataset,
    output: str = "min_clearance",
    *,
    ax: Axes | None = None,
    margin: float | None = None,
    x: str | None = None,
    y: str | None = None,
    cmap: str | None = None,
) -> Axes:
    """An output over a two-factor grid (phase x heave amplitude), safe region outlined.

    Parameters
    ----------
    grid : xarray.Dataset
        The ``indices.nc`` of a grid study (or :func:`recoil_uq.study.rerun.grid_from_results`
        of its ``results.nc``): two dimensions, the grid factors, with ``output`` and
        ``min_clearance`` laid out on them.
    output : str
        The colour field; each cell is one run (``pcolormesh``, no interpolation).
    margin : float, optional
        Collision margin [m]; default the one the study's solver used. The safe region, the
        runs without collision (``min_clearance >= margin``, the complement of the solver's
        ``collision``), is outlined in black along the cell edges.
    x, y : str, optional
        Grid dimensions on the horizontal and vertical axes; default the first and second.
    cmap : str, optional
        Default for ``min_clearance``: red-blue centred on the margin when some runs stay
        above it, else yellow (at the margin) to dark red; viridis for other outputs.
    Failed runs (NaN) are blank cells marked with x.
    """
    if output not in grid.data_vars:
        raise ReportError(
            f"{output!r} is not in the grid; available: {', '.join(map(str, grid.data_vars))}"
        )
    var = grid[output]
    if var.ndim != 2:
        raise ReportError(
            f"{output!r} has dims {var.dims}: the envelope needs exactly two grid "
            "factors (select the others first, e.g. grid.sel(water_depth=3000))"
        )
    plane = _CellPlane.of(grid, var, x, y)
    grid, x, y = plane.grid, plane.x, plane.y
    var = grid[output]
    margin = collision_margin(grid) if margin is None else float(margin)
    ax = new_axes(ax)
    z = np.asarray(var.transpose(y, x).values, dtype=float)
    finite = z[np.isfinite(z)]
    norm = None
    if cmap is None:
        cmap = "viridis"
        if output == "min_clearance" and finite.size:
            low, high = float(finite.min()), float(finite.max())
            spread = max(high - low, 1e-6)
            if high - margin > 0.05 * spread and margin - low > 0.05 * spread:
                cmap = "RdBu"
                norm = mcolors.TwoSlopeNorm(vcenter=margin, vmin=low, vmax=high)
            elif margin - low > 0.05 * spread:  # nothing clearly above the margin
                cmap = "YlOrRd_r"
                norm = mcolors.Normalize(vmin=low, vmax=max(high, margin))
    mesh = ax.pcolormesh(
        plane.x_edges,
        plane.y_edges,
        np.ma.masked_invalid(z),
        cmap=cmap,
        norm=norm,
        edgecolors="face",
        linewidth=0.0,
    )
    ax.figure.colorbar(mesh, ax=ax, label=axis_label(output, var.attrs, width=34))
    handles = []
    if "min_clearance" in grid.data_vars:
        clearance = np.asarray(grid["min_clearance"].transpose(y, x).values, dtype=float)
        safe = np.isfinite(clearance) & (clearance >= margin)
        segments = region_outline(safe, plane.x_edges, plane.y_edges)
        if segments:
            ax.add_collection(
                LineCollection(segments, colors="black", linewidths=2.2, capstyle="projecting")
            )
        handles.append(
            Line2D(
                [],
                [],
                color="black",
                linewidth=2.2,
                label=f"safe: min clearance ≥ {margin:g} m "
                f"({int(safe.sum())} of "
                f"{safe.size - int(plane.skipped.sum())} runs)",
            )
        )
    handles += plane.mark(ax, ~np.isfinite(z), "failed run")
    if handles:
        ax.legend(
            handles=handles,
            fontsize=8,
            loc="lower center",
            bbox_to_anchor=(0.5, 1.0),
            frameon=False,
            ncols=len(handles),
        )
    set_title(
        ax,
        f"Operability envelope: {var.attrs.get('long_name', output)}",
        fontsize=9,
        pad=22 if handles else None,
    )
    return ax


def plot_failing_check(
    grid: xr.Dataset, *, ax: Axes | None = None, x: str | None = None, y: str | None = None
) -> Axes:
    """The grid cells coloured by their first failing acceptance check (force balance,
    model-spec-engineering E8), the safe cells in their own colour (:data:`CHECK_COLOURS`).

    Parameters
    ----------
    grid : xarray.Dataset
        The ``indices.nc`` of a grid study on the force-balance formulation (or
        :func:`recoil_uq.study.rerun.grid_from_results`): ``failed_checks`` (the failed
        checks of each run joined by ``","`` in table order, ``""`` when safe) on exactly two
        grid dimensions; ``status``, when present, marks failed runs (blank, x).
    x, y : str, optional
        Grid dimensions on the horizontal and vertical axes; default the first and second.

    The first name of ``failed_checks`` is the check that bounds the cell; the legend lists
    the categories that occur, with their numbers of cells.
    """
    if "failed_checks" not in grid.data_vars:
        raise ReportError(
            "the grid holds no 'failed_checks': the first failing check needs "
            'results of formulation = "force_balance"'
        )
    var = grid["failed_checks"]
    if var.ndim != 2:
        raise ReportError(
            f"'failed_checks' has dims {var.dims}: the figure needs exactly two "
            "grid factors (select the others first, e.g. grid.sel(phase_deg=0))"
        )
    plane = _CellPlane.of(grid, var, x, y)
    grid, x, y = plane.grid, plane.x, plane.y
    names = np.asarray(grid["failed_checks"].transpose(y, x).values).astype(str)
    ok = (
        np.asarray(grid["status"].transpose(y, x).values).astype(str) == "ok"
        if "status" in grid.data_vars
        else np.ones(names.shape, dtype=bool)
    )
    categories = list(CHECK_COLOURS)
    first = np.array(
        [categories.index(n.split(",")[0] if n else "safe") for n in names.ravel()]
    ).reshape(names.shape)
    ax = new_axes(ax)
    cmap = mcolors.ListedColormap([CHECK_COLOURS[c] for c in categories])
    ax.pcolormesh(
        plane.x_edges,
        plane.y_edges,
        np.ma.masked_where(~ok, first),
        cmap=cmap,
        norm=mcolors.BoundaryNorm(np.arange(len(categories) + 1) - 0.5, cmap.N),
        edgecolors="white",
        linewidth=0.5,
    )
    handles = [
        Patch(color=CHECK_COLOURS[c], label=f"{c.replace('_', ' ')} ({count})")
        for j, c in enumerate(categories)
        if (count := int(np.sum(ok & (first == j)))) or c == "safe"
    ]
    failed = ~ok & ~plane.skipped
    handles += plane.mark(ax, failed, f"failed run ({int(failed.sum())})")
    ax.legend(
        handles=handles,
        title="first failing check (cells)",
        fontsize=8,
        title_fontsize=8,
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        frameon=False,
    )
    set_title(ax, "Acceptance: first failing check of each run", fontsize=9)
    return ax
