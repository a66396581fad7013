"""Reference controllers: the paper's ESO + DSC expert and its rivals, each a closed-loop stage."""

from dataclasses import dataclass
from typing import Callable

from .base import MEASUREMENT_DIM, MEASUREMENT_FIELDS, Controller
from .eso_dsc import ESODSC, DSCWithoutESO, ESODSCRobust
from .gains import DEFAULT_GAINS, PAPER_GAINS, ROBUST_GAINS, DSCGains, ESODSCGains, ESOGains, get_gains
from .pd import NonlinearPD
from .stage import NoControlParams


@dataclass(frozen=True)
class ControllerEntry:
    """One controller of the registry.

    ``make(model, mission, n_envs, **kwargs)`` builds it; ``gains`` names its default ESO + DSC gains preset
    (None: it takes no such gains, and ``expert_gains`` is refused over it); ``observable``: its observer's
    ``v_hat`` and ``K_hat`` may be observed (``observe_base_estimates``), read through its ``state_layout``;
    ``summary``: one line for the README, the docs and help texts (generated from here).
    """

    make: Callable[..., Controller]
    gains: str | None
    observable: bool
    summary: str = ""


#: Every built-in controller, by name: the env's base controllers, the benchmark's and the datasets' built-ins
#: and the CLI's choices are this table's keys. A new controller is its own file plus one line here.
CONTROLLERS: dict[str, ControllerEntry] = {
    "eso_dsc": ControllerEntry(ESODSC, "default", observable=True, summary="the paper's ESO + DSC (Liu et al. "
                               "2013) with the corrected K_D: the reproduction's controller"),
    "eso_dsc_robust": ControllerEntry(ESODSCRobust, "robust", observable=True, summary="the same law tuned for "
                                      "sensors, slow thrusters and seas (docs/tuning.md), latency-compensated and "
                                      "wave-filtered: the reference expert"),
    "dsc_no_eso": ControllerEntry(DSCWithoutESO, "default", observable=False, summary="DSC without the observer "
                                  "(the paper's ablation)"),
    "pd": ControllerEntry(NonlinearPD, None, observable=False, summary="nonlinear PD with feed-forward, built on "
                          "the controller's model"),
}


def controller_entry(name: str) -> ControllerEntry:
    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}; choose one of {sorted(CONTROLLERS)}")
    return CONTROLLERS[name]


def make_controller(name: str, model, mission, n_envs: int = 1, **kwargs) -> Controller:
    """A reference controller by name (a key of :data:`CONTROLLERS`)."""
    return controller_entry(name).make(model, mission, n_envs, **kwargs)


__all__ = [
    "Controller", "ESODSC", "ESODSCRobust", "DSCWithoutESO", "NonlinearPD", "ESOGains", "DSCGains", "ESODSCGains",
    "DEFAULT_GAINS", "PAPER_GAINS", "ROBUST_GAINS", "get_gains", "make_controller", "CONTROLLERS", "ControllerEntry",
    "controller_entry", "NoControlParams",
    "MEASUREMENT_FIELDS", "MEASUREMENT_DIM",
]
