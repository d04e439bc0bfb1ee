"""recoil_uq: sensitivity and uncertainty studies of drilling-riser recoil after an
emergency disconnection, on the three-mass model of Wang & Gao (2019),
doi:10.1016/j.oceaneng.2019.106406.

The public face: everything the command line and a user's script need. The layers below
(``model`` <- ``study`` <- ``report`` <- ``nightly``; docs/architecture.md) import nothing
from here.

The names are loaded on first use (module ``__getattr__``, PEP 562): ``import recoil_uq``
and ``recoil-uq --version`` cost only the version and the errors; ``recoil_uq.simulate``
imports the model, ``recoil_uq.write_report`` the report layer and matplotlib.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from recoil_uq._version import __version__
from recoil_uq.errors import ModelError, NightlyError, RecoilUQError, ReportError, StudyError

if TYPE_CHECKING:  # the same names, for readers and type checkers (loaded lazily below)
    from recoil_uq.model.factors import FACTOR_NAMES, FACTORS
    from recoil_uq.model.guards import force
    from recoil_uq.model.metrics import METRICS
    from recoil_uq.model.options import (
        DEFAULT_DURATION,
        DEFAULT_IRREGULAR_DURATION,
        DEFAULT_RECOIL_WINDOW,
        OPTION_RULES,
        SolverOptions,
    )
    from recoil_uq.model.params import ParameterError, RecoilParameters, wang_gao_2019
    from recoil_uq.model.physics.rao import RAO_NAMES, HeaveRAO, SdofRAO
    from recoil_uq.model.physics.realisation import HeaveComponents
    from recoil_uq.model.physics.spectrum import SpectrumTable
    from recoil_uq.model.solver import simulate
    from recoil_uq.nightly.run import run_nightly
    from recoil_uq.report.figures import (
        plot_clearance_history,
        plot_operability,
        plot_settings_plane,
        plot_time_history,
        save_figure,
    )
    from recoil_uq.report.governing import GoverningRun, governing_run
    from recoil_uq.report.html import REPORT_FILE, REPRODUCTION_FILE, write_report
    from recoil_uq.study.parser import load_study
    from recoil_uq.study.pipeline import (
        CONVERGENCE_FILE,
        INDICES_FILE,
        REGIONAL_FILE,
        RESULTS_FILE,
        analysis_file,
        analyze_dir,
        run_study,
    )
    from recoil_uq.study.settings import SETTINGS_FILE, settings_analysis, settings_design

#: Where each lazily loaded name lives.
_LAZY: dict[str, str] = {
    **dict.fromkeys(("FACTOR_NAMES", "FACTORS"), "recoil_uq.model.factors"),
    "force": "recoil_uq.model.guards",
    "METRICS": "recoil_uq.model.metrics",
    **dict.fromkeys(
        (
            "DEFAULT_DURATION",
            "DEFAULT_IRREGULAR_DURATION",
            "DEFAULT_RECOIL_WINDOW",
            "OPTION_RULES",
            "SolverOptions",
        ),
        "recoil_uq.model.options",
    ),
    **dict.fromkeys(
        ("ParameterError", "RecoilParameters", "wang_gao_2019"), "recoil_uq.model.params"
    ),
    **dict.fromkeys(("RAO_NAMES", "HeaveRAO", "SdofRAO"), "recoil_uq.model.physics.rao"),
    "HeaveComponents": "recoil_uq.model.physics.realisation",
    "SpectrumTable": "recoil_uq.model.physics.spectrum",
    "simulate": "recoil_uq.model.solver",
    "run_nightly": "recoil_uq.nightly.run",
    **dict.fromkeys(
        (
            "plot_clearance_history",
            "plot_operability",
            "plot_settings_plane",
            "plot_time_history",
            "save_figure",
        ),
        "recoil_uq.report.figures",
    ),
    **dict.fromkeys(("GoverningRun", "governing_run"), "recoil_uq.report.governing"),
    **dict.fromkeys(("REPORT_FILE", "REPRODUCTION_FILE", "write_report"), "recoil_uq.report.html"),
    "load_study": "recoil_uq.study.parser",
    **dict.fromkeys(
        (
            "CONVERGENCE_FILE",
            "INDICES_FILE",
            "REGIONAL_FILE",
            "RESULTS_FILE",
            "analysis_file",
            "analyze_dir",
            "run_study",
        ),
        "recoil_uq.study.pipeline",
    ),
    **dict.fromkeys(
        ("SETTINGS_FILE", "settings_analysis", "settings_design"), "recoil_uq.study.settings"
    ),
}

__all__ = [
    "simulate",
    "RecoilParameters",
    "ParameterError",
    "wang_gao_2019",
    "FACTORS",
    "FACTOR_NAMES",
    "METRICS",
    "SolverOptions",
    "OPTION_RULES",
    "RAO_NAMES",
    "DEFAULT_DURATION",
    "DEFAULT_IRREGULAR_DURATION",
    "DEFAULT_RECOIL_WINDOW",
    "load_study",
    "run_study",
    "analyze_dir",
    "write_report",
    "run_nightly",
    "force",
    "RecoilUQError",
    "ModelError",
    "StudyError",
    "ReportError",
    "NightlyError",
    "plot_clearance_history",
    "plot_operability",
    "plot_settings_plane",
    "plot_time_history",
    "governing_run",
    "GoverningRun",
    "save_figure",
    "settings_design",
    "settings_analysis",
    "analysis_file",
    "SETTINGS_FILE",
    "RESULTS_FILE",
    "INDICES_FILE",
    "CONVERGENCE_FILE",
    "REGIONAL_FILE",
    "REPORT_FILE",
    "REPRODUCTION_FILE",
    "HeaveComponents",
    "HeaveRAO",
    "SdofRAO",
    "SpectrumTable",
    "__version__",
]


def __getattr__(name: str) -> Any:
    """Load a public name on first use and keep it (PEP 562)."""
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'recoil_uq' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
