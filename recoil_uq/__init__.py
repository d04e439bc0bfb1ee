"""recoil_uq: sensitivity and uncertainty studies of drilling-riser recoil after an
emergency disconnection, on the three-mass model of Wang & Gao (2019),
doi:10.1016/j.oceaneng.2019.106406.

The public face: everything the command line and a user's script need. The layers below
(``model`` <- ``study`` <- ``report`` <- ``nightly``; docs/architecture.md) import nothing
from here.
"""

from recoil_uq._version import __version__
from recoil_uq.errors import ModelError, NightlyError, RecoilUQError, ReportError, StudyError
from recoil_uq.model.factors import FACTOR_NAMES, FACTORS
from recoil_uq.model.metrics import METRICS
from recoil_uq.model.options import (
    DEFAULT_DURATION,
    DEFAULT_IRREGULAR_DURATION,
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
    "load_study",
    "run_study",
    "analyze_dir",
    "write_report",
    "run_nightly",
    "RecoilUQError",
    "ModelError",
    "StudyError",
    "ReportError",
    "NightlyError",
    "plot_clearance_history",
    "plot_operability",
    "plot_settings_plane",
    "plot_time_history",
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
