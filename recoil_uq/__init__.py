"""recoil_uq: sensitivity and uncertainty studies of drilling-riser recoil after an
emergency disconnection, on the three-mass model of Wang & Gao (2019),
doi:10.1016/j.oceaneng.2019.106406."""

from importlib.metadata import PackageNotFoundError, version as _version

from .factors import FACTOR_NAMES, FACTORS
from .params import ParameterError, RecoilParameters, wang_gao_2019
from .solver import simulate

try:
    __version__ = _version("recoil_uq")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

__all__ = ["simulate", "RecoilParameters", "ParameterError", "wang_gao_2019", "FACTORS",
           "FACTOR_NAMES", "__version__"]
