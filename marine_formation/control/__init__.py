"""Reference controllers: the paper's ESO + DSC expert and its rivals, each a closed-loop stage."""

from .base import MEASUREMENT_DIM, MEASUREMENT_FIELDS, Controller
from .eso_dsc import ESODSC, DSCWithoutESO, ESODSCRobust
from .gains import DEFAULT_GAINS, PAPER_GAINS, ROBUST_GAINS, DSCGains, ESODSCGains, ESOGains, get_gains
from .pd import NonlinearPD
from .stage import NoControlParams

CONTROLLERS = {"eso_dsc": ESODSC, "eso_dsc_robust": ESODSCRobust, "dsc_no_eso": DSCWithoutESO, "pd": NonlinearPD}


def make_controller(name: str, model, mission, n_envs: int = 1, **kwargs) -> Controller:
    """A reference controller by name: ``eso_dsc``, ``eso_dsc_robust``, ``dsc_no_eso`` or ``pd``."""
    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}; choose one of {sorted(CONTROLLERS)}")
    return CONTROLLERS[name](model, mission, n_envs, **kwargs)


__all__ = [
    "Controller", "ESODSC", "ESODSCRobust", "DSCWithoutESO", "NonlinearPD", "ESOGains", "DSCGains", "ESODSCGains",
    "DEFAULT_GAINS", "PAPER_GAINS", "ROBUST_GAINS", "get_gains", "make_controller", "CONTROLLERS", "NoControlParams",
    "MEASUREMENT_FIELDS", "MEASUREMENT_DIM",
]
