"""The sensor stage: what the controller and the policy measure.

``eta_m = eta + sigma_eta w``, ``nu_m = nu + sigma_nu w`` per vessel and control period, with ``w``
standard normals drawn per env (:mod:`marine_formation.noise`). ``noise_std`` is
``(position m, heading rad, speed m/s, yaw rate rad/s)``; position noise acts on n and e
alike, speed noise on u and v.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from . import _checks
from ._jit import JIT


@dataclass(frozen=True, eq=False)
class Sensor:
    """White measurement noise of standard deviation ``noise_std`` (4 numbers >= 0, see module doc)."""

    noise_std: object = (0.0, 0.0, 0.0, 0.0)

    def __post_init__(self):
        object.__setattr__(self, "noise_std", _checks.vector("measurement_noise", self.noise_std, 4, 0.0,
                                                             unit="[m, rad, m/s, rad/s]"))
        object.__setattr__(self, "noisy", bool(np.any(self.noise_std > 0)))

    def record(self) -> np.ndarray:
        """Per-channel std of ``[n, e, psi, u, v, r]``, shape ``(6,)``."""
        return self.noise_std[[0, 0, 1, 2, 2, 3]].copy()


@njit(inline="always", **JIT)
def sense(i, w, eta, nu, std, eta_m, nu_m):
    """Row ``i``'s measurement from the true state and its normals ``w (6,)``."""
    for j in range(3):
        eta_m[i, j] = eta[i, j] + std[j] * w[j]
        nu_m[i, j] = nu[i, j] + std[3 + j] * w[3 + j]
