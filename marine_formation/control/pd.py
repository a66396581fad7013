"""Computed-torque PD with reference feed-forward: a rival controller stage with no disturbance estimate."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .. import _checks
from .._jit import JIT, njit
from ..dynamics import body_acceleration
from ..frames import rotate, unrotate, wrap
from ..trajectories import Mission
from .base import Controller
from .stage import register


class PDParams(NamedTuple):
    """The controller's own model (``M``, ``M_inv``, damping stack ``Dk``) and the gains [1/s^2, 1/s]."""

    M: np.ndarray
    M_inv: np.ndarray
    Dk: np.ndarray
    Kp: float
    Kd: float


@njit(**JIT)
def pd_step(p, state, r0, n, t, measurement, tau_applied, ref, ref_dot, ref_ddot, tau_out):
    """``tau = M (R^T a_cmd - S(r) nu - nu_dot_free)`` with ``a_cmd = eta_d_ddot - Kd (eta_dot - eta_d_dot)
    - Kp (eta - eta_d)`` and ``nu_dot_free = -M^-1 (C nu + D nu)`` of the controller's model."""
    M = p.M
    eta_m, nu_m = measurement[0], measurement[1]
    for v in range(n):
        i = r0 + v
        c, s = math.cos(eta_m[i, 2]), math.sin(eta_m[i, 2])
        u, vv, r = nu_m[i, 0], nu_m[i, 1], nu_m[i, 2]
        dn, de = rotate(c, s, u, vv)
        a0 = ref_ddot[v, 0] - p.Kd * (dn - ref_dot[v, 0]) - p.Kp * (eta_m[i, 0] - ref[v, 0])
        a1 = ref_ddot[v, 1] - p.Kd * (de - ref_dot[v, 1]) - p.Kp * (eta_m[i, 1] - ref[v, 1])
        a2 = ref_ddot[v, 2] - p.Kd * (r - ref_dot[v, 2]) - p.Kp * wrap(eta_m[i, 2] - ref[v, 2])
        b0, b1 = unrotate(c, s, a0, a1)
        b0 += r * vv  # - S(r) nu = [r v, -r u, 0]
        b1 -= r * u
        f0, f1, f2 = body_acceleration(c, s, u, vv, r, 0.0, 0.0, 0.0, 0.0, 0.0, M, p.M_inv, p.Dk)
        x0, x1, x2 = b0 - f0, b1 - f1, a2 - f2
        tau_out[i, 0] = M[0, 0] * x0 + M[0, 1] * x1 + M[0, 2] * x2
        tau_out[i, 1] = M[1, 0] * x0 + M[1, 1] * x1 + M[1, 2] * x2
        tau_out[i, 2] = M[2, 0] * x0 + M[2, 1] * x1 + M[2, 2] * x2


register(PDParams, pd_step)


class NonlinearPD(Controller):
    """Computed-torque PD with reference feed-forward, on measured ``eta`` and ``nu``:

        eta_ddot_cmd = eta_d_ddot - K_d (eta_dot - eta_d_dot) - K_p (eta - eta_d)
        tau = M (R^T eta_ddot_cmd - S(r) nu) + C(nu) nu + D(nu) nu

    with the controller's own model's ``C`` and ``D`` (the shared dynamics). No
    disturbance estimate. Default gains place both poles at ``-omega`` with
    ``omega = 0.1 rad/s`` (full scale, Froude-scaled).
    """

    def __init__(self, model, mission: Mission, n_envs: int = 1, omega: float | None = None, action_scale=None):
        super().__init__(model, mission, n_envs, action_scale)
        w = 0.1 / self.model.speed_scale if omega is None else _checks.positive("NonlinearPD.omega [rad/s]", omega)
        self.Kp, self.Kd = w * w, 2.0 * w
        self.params = PDParams(self.model.M, self.model.M_inv, self.model.damping_stack, self.Kp, self.Kd)
        self.state = np.zeros((self.n_envs * self.n_vessels, 0))
