"""The paper's two simulations (Section 4), with every unstated value made explicit.

Assumptions (docs/reproduction.md gives the measurements behind them):

* vessel: Northern Clipper (the paper's reference [11] could not be checked);
* ESO test: straight line north at 1 m/s (the formation test's ``n_d = t``)
  from ``eta = [0, 0, 0]``, 1000 s (five periods of eq. 35);
* formation test: 2000 s (past the inflexion at 600 pi ≈ 1885 s);
* no thrust limits (the paper gives none); the observer starts at the first
  measurement with ``v_hat = 0``, ``K_hat = 0``;
* RK4 physics at 0.1 s; controller (ESO + DSC) at 0.1 s with the IMEX observer.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .params import VesselModel, northern_clipper
from .trajectories import Mission, PaperPath, StraightLine

PAPER_ETA0 = np.array([[65.0, 782.0, -np.pi / 3], [80.0, 831.0, -7 * np.pi / 30], [75.0, 743.0, -np.pi / 4]])
PAPER_OFFSETS = np.array([[0.0, 0.0, 0.0], [0.0, -100.0, 0.0], [0.0, 100.0, 0.0]])


@dataclass(frozen=True, eq=False)
class Scenario:
    name: str
    model: VesselModel
    mission: Mission
    eta0: np.ndarray
    duration: float  # s
    physics_dt: float = 0.1  # s, RK4 step
    control_dt: float = 0.1  # s, controller period
    disturbance: object = "paper"
    tau_limit: np.ndarray | None = None
    settle_after: float = 400.0  # s, start of the steady-state metrics window
    notes: dict = field(default_factory=dict)


def paper_eso_test(model: VesselModel | None = None) -> Scenario:
    """Figures 2-5: one vessel, straight line north, eq. 35."""
    return Scenario(
        name="eso_test", model=model or northern_clipper(),
        mission=Mission(StraightLine(speed=1.0, course=0.0), np.zeros((1, 3))),
        eta0=np.zeros((1, 3)), duration=1000.0, settle_after=200.0,
    )


def paper_formation_test(model: VesselModel | None = None) -> Scenario:
    """Figures 6-10: three vessels, the paper's path, offsets and initial poses, eq. 35."""
    return Scenario(
        name="formation_test", model=model or northern_clipper(),
        mission=Mission(PaperPath(), PAPER_OFFSETS.copy()), eta0=PAPER_ETA0.copy(), duration=2000.0,
    )
