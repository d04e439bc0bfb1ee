"""Figures of recoil_uq results (the only package that imports matplotlib), one module per
family.

Two kinds of function, used the same way everywhere:

- ``plot_*(data, ..., ax=None) -> matplotlib.axes.Axes`` draws on one Axes. With ``ax=None``
  it makes a new :class:`matplotlib.figure.Figure` (not through pyplot: nothing is
  registered globally, nothing leaks between calls, any backend or none works); the figure
  is ``returned_axes.figure``. Functions with a colour scale add a colorbar beside ``ax``.
- ``figure_*(data, ...) -> matplotlib.figure.Figure`` lays out several panels, each drawn by
  a ``plot_*`` function.

Plot functions compute nothing: they draw the Datasets that the engine stores
(``simulate`` outputs, ``results.nc``, ``indices.nc``) or that :mod:`recoil_uq.study.rerun`
prepares. Axis labels are ``long_name [units]`` from the variables' attributes; forces and
stiffnesses are shown in kN or MN and riser diameters and wall thicknesses in mm (display
only; :mod:`~recoil_uq.report.figures.common`). Nothing is written to files here except by
:func:`save_figure`: :func:`figure_to_png_bytes` gives PNG bytes, which
``recoil_uq.study.store.save_bytes`` writes or the HTML report embeds.

Modules, their functions, the data they draw and the paper's figure:

- ``clearance``: :func:`plot_clearance_history` (Fig. 9), :func:`plot_time_series` and
  :func:`figure_mud_discharge` (Fig. 7), from ``simulate(..., keep_time_series=True)``.
- ``dat``: :func:`plot_dat_force` (Fig. 5), :func:`plot_dat_stiffness` (Fig. 6),
  :func:`figure_dat_curves`, from :func:`recoil_uq.model.dat_curves.dat_curves`.
- ``sweeps``: :func:`plot_sweep_clearance` (Figs. 10-15), from
  :func:`recoil_uq.study.rerun.sweep_time_series`; :func:`plot_sweep_extremes` (Table 3),
  from one table of :func:`recoil_uq.study.analysis.sweep_tables`.
- ``sensitivity``: :func:`plot_morris`, :func:`plot_sobol_indices`, :func:`plot_sobol_s2`,
  from the ``indices.nc`` of a Morris or Sobol' study; :func:`plot_sobol_convergence`, from
  its ``convergence.nc``.
- ``uncertainty``: :func:`plot_histogram`, :func:`plot_cdf` (``results.nc``, optionally with
  ``indices.nc``), :func:`plot_collision_probability` (``indices.nc`` of uncertainty studies),
  :func:`plot_rsa_cdfs` (``regional.nc``: safe and unsafe runs of one factor).
- ``envelope``: :func:`plot_envelope` and, for the force balance,
  :func:`plot_failing_check` (cells coloured by the first failing acceptance check), from
  the ``indices.nc`` of a grid study (or :func:`recoil_uq.study.rerun.grid_from_results`).
- ``settings``: :func:`plot_settings_plane`, from the ``settings.nc`` of a settings study.
- ``limiting_heave``: :func:`plot_limiting_heave`, from the ``limiting_heave.nc`` of a
  limiting_heave study (model-spec-rig R5): A_lim per setting and heave period of one row.
- ``operability``: :func:`plot_operability`, from the ``indices.nc`` of a sea_state_grid
  study (seastate-spec §7.1).
- ``time_history``: :func:`plot_time_history`, the seven panels of one run (the governing
  run of a study, model-spec-rig R7), from ``simulate(..., keep_time_series=True)``; it
  takes and returns the seven Axes (``axes=None``, a numpy array), not one.
- ``common``: display units and labels shared by the families; :func:`figure_to_png_bytes`,
  :func:`save_figure`.
"""

from recoil_uq.report.figures.clearance import (
    figure_mud_discharge,
    plot_clearance_history,
    plot_time_series,
)
from recoil_uq.report.figures.common import FIGSIZE, PNG_DPI, figure_to_png_bytes, save_figure
from recoil_uq.report.figures.dat import figure_dat_curves, plot_dat_force, plot_dat_stiffness
from recoil_uq.report.figures.envelope import plot_envelope, plot_failing_check
from recoil_uq.report.figures.limiting_heave import plot_limiting_heave
from recoil_uq.report.figures.operability import plot_operability
from recoil_uq.report.figures.sensitivity import (
    plot_morris,
    plot_sobol_convergence,
    plot_sobol_indices,
    plot_sobol_s2,
)
from recoil_uq.report.figures.settings import plot_settings_plane
from recoil_uq.report.figures.sweeps import plot_sweep_clearance, plot_sweep_extremes
from recoil_uq.report.figures.time_history import plot_time_history
from recoil_uq.report.figures.uncertainty import (
    plot_cdf,
    plot_collision_probability,
    plot_histogram,
    plot_rsa_cdfs,
)

__all__ = [
    "plot_clearance_history",
    "plot_time_series",
    "figure_mud_discharge",
    "save_figure",
    "plot_dat_force",
    "plot_dat_stiffness",
    "figure_dat_curves",
    "plot_sweep_clearance",
    "plot_sweep_extremes",
    "plot_morris",
    "plot_sobol_indices",
    "plot_sobol_s2",
    "plot_sobol_convergence",
    "plot_rsa_cdfs",
    "plot_histogram",
    "plot_cdf",
    "plot_collision_probability",
    "plot_envelope",
    "plot_failing_check",
    "plot_operability",
    "plot_settings_plane",
    "plot_limiting_heave",
    "plot_time_history",
    "figure_to_png_bytes",
    "FIGSIZE",
    "PNG_DPI",
]
