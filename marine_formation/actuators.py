"""The actuator stage: what the thrusters deliver for a commanded ``tau``.

Per control period of ``dt`` seconds and per channel ``[X, Y, N]``:

    demand  = clip(tau_cmd, -limit, limit)                        saturation
    lagged  = demand + (tau_prev - demand) exp(-dt / T)           first-order thruster lag (exact, demand held)
    tau     = clip(lagged, tau_prev - rate dt, tau_prev + rate dt) slew-rate limit

``limit = inf``, ``T = 0`` and ``rate = inf`` switch each effect off exactly (the
clip and the lag then return their input unchanged). ``tau`` is held over the period.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _checks
from ._jit import INNER, njit


@dataclass(frozen=True, eq=False)
class Actuator:
    """Thruster model: ``thrust_limit`` [N, N, N m], ``thrust_rate_limit`` [N/s, N/s, N m/s] and
    ``thrust_time_constant`` [s] per channel, each None for none (the env options of the same names)."""

    thrust_limit: object = None
    thrust_rate_limit: object = None
    thrust_time_constant: object = None

    def __post_init__(self):
        for name, unit in (("thrust_limit", "[N, N, N m]"), ("thrust_rate_limit", "[N/s, N/s, N m/s]")):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, _checks.vector(name, value, 3, 0.0, strict=True, unit=unit))
        if self.thrust_time_constant is not None:
            object.__setattr__(self, "thrust_time_constant",
                               _checks.vector("thrust_time_constant", self.thrust_time_constant, 3, 0.0, unit="[s]"))

    def record(self, dt: float) -> np.ndarray:
        """The stage's record for control period ``dt``, ``(3, 3)``: rows ``limit``, ``rate * dt``, ``exp(-dt / T)``."""
        inf = np.full(3, np.inf)
        limit = inf if self.thrust_limit is None else self.thrust_limit
        step = inf if self.thrust_rate_limit is None else self.thrust_rate_limit * dt
        keep = np.zeros(3)
        if self.thrust_time_constant is not None:
            T = self.thrust_time_constant
            keep = np.where(T > 0, np.exp(-dt / np.where(T > 0, T, 1.0)), 0.0)
        return np.stack([limit, step, keep]).astype(np.float64)


@njit(**INNER)
def actuate(x, previous, j, actuator):
    """Channel ``j``'s delivered thrust for command ``x``, given the previous period's ``previous``."""
    limit, step, keep = actuator[0, j], actuator[1, j], actuator[2, j]
    demand = min(max(x, -limit), limit)
    lagged = demand + (previous - demand) * keep if keep > 0.0 else demand
    return min(max(lagged, previous - step), previous + step)


#: Thruster response presets: ``(seconds from zero to full thrust at the rate limit, lag time constant [s])``,
#: full scale (Froude-scaled for a model ship). ``dp``: a DP vessel's controllable-pitch tunnel and azimuth
#: thrusters, a 15 s ramp to full thrust and a 2 s lag on one state (95 % of full thrust at 15.0 s, inside the
#: 10-30 s range of docs/scenarios.md); ``slow``: a 30 s ramp and a 5 s lag (95 % at 31.1 s), the first
#: release's failing case (``experiments/scripts/thruster_response.py`` prints the times).
THRUSTER_PRESETS: dict[str, tuple[float, float] | None] = {"ideal": None, "dp": (15.0, 2.0), "slow": (30.0, 5.0)}


def thruster_preset(name: str, tau_max, froude_scale: float = 1.0) -> tuple[np.ndarray | None, np.ndarray | None]:
    """``(rate_limit [N/s, N/s, N m/s], time_constant [s])`` of a preset for thrust limits ``tau_max``."""
    if not isinstance(name, str) or name not in THRUSTER_PRESETS:
        raise ValueError(f"thrusters must be one of {sorted(THRUSTER_PRESETS)} or None, got {name!r}")
    preset = THRUSTER_PRESETS[name]
    if preset is None:
        return None, None
    ramp, lag = (x / np.sqrt(froude_scale) for x in preset)
    return np.asarray(tau_max, dtype=np.float64) / ramp, np.full(3, lag)


# actuate is an inner kernel (no Python wrapper: only compiled code calls it), so it is not exported
__all__ = ["Actuator", "THRUSTER_PRESETS", "thruster_preset"]
