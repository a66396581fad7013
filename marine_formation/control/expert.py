"""The paper's controller, ESO + DSC, as a batched stateful policy, and its reference rivals."""

from __future__ import annotations

import numpy as np

from ..dynamics import body_to_ned, ned_to_body, nu_dot, wrap_angle
from ..trajectories import Mission, Reference
from .base import Controller
from .gains import ESODSCGains, get_gains
from .kernels import eso_dsc_kernel

STATE_SLICES = {
    "eta_hat": slice(0, 3), "v_hat": slice(3, 6), "K_hat": slice(6, 9),
    "v_d": slice(9, 12), "v_r": slice(12, 15), "z1": slice(15, 18),
}


class ESODSC(Controller):
    """Extended state observer (eqs. 13-14) + dynamic surface control (eqs. 18-27).

    Per vessel, the ESO estimates ``eta``, ``v_n = eta_dot`` and the lumped
    unknown ``K`` (eq. 12) from the measured ``eta`` and the applied ``tau``;
    the DSC law (eq. 27) ``tau = M_n (v_d_dot - K_hat - beta2 fal(z1) - K_D S2)``
    tracks each vessel's formation slot.

    Arguments (besides :class:`Controller`'s):
        gains: an :class:`ESODSCGains` or preset name (``"default"``, ``"paper"``).
        use_velocity: start ``v_hat`` from the measured ``nu`` (``R(psi) nu``)
            instead of zero. The observer itself uses ``eta`` only, as printed.
        observer: if False there is no ESO: the DSC acts on the measured
            ``eta`` and ``R(psi) nu`` with ``K_hat = 0`` (see :func:`DSCWithoutESO`).
    """

    def __init__(self, model, mission: Mission, n_envs: int = 1, gains="default", use_velocity: bool = False,
                 observer: bool = True, action_scale=None):
        super().__init__(model, mission, n_envs, action_scale)
        self.gains: ESODSCGains = get_gains(gains)
        self.observer = bool(observer)
        self.use_velocity = bool(use_velocity) or not self.observer
        eso, dsc = self.gains.eso, self.gains.dsc
        self._args = (
            self.model.M, self.model.M_inv, np.array(eso.beta), np.array(eso.alpha), float(eso.delta),
            eso.fal == "paper", eso.integrator == "imex", self.observer,
            np.array(dsc.Lambda1), np.array(dsc.T), np.array(dsc.K_D),
        )
        n = self.n_envs * self.n_vessels
        self._state = np.zeros((n, 20))
        self._fresh = np.ones(n, dtype=bool)
        self._tau = np.zeros((n, 3))
        self._t_rows = np.zeros(n)
        self._v_meas = np.zeros((n, 3))

    def reset(self, mask=None) -> None:
        rows = np.repeat(self._mask(mask), self.n_vessels)
        self._state[rows] = 0.0
        self._fresh[rows] = True

    def act(self, t, eta, tau_applied, reference: Reference, nu=None) -> np.ndarray:
        n = self.n_envs * self.n_vessels
        t = np.asarray(t, dtype=np.float64)
        self._t_rows.reshape(self.n_envs, self.n_vessels)[:] = t.reshape(self.n_envs, 1)
        eta_rows = np.ascontiguousarray(eta, dtype=np.float64).reshape(n, 3)
        v_meas = self._v_meas
        if not self.observer:
            if nu is None:
                raise ValueError("DSC without the ESO needs the measured velocity nu")
            v_meas = body_to_ned(eta_rows[:, 2], np.asarray(nu, dtype=np.float64).reshape(n, 3))
        elif self.use_velocity and nu is not None and self._fresh.any():
            f = self._fresh
            self._state[f, 3:6] = body_to_ned(eta_rows[f, 2], np.asarray(nu, dtype=np.float64).reshape(n, 3)[f])
        eso_dsc_kernel(
            self._t_rows, eta_rows, v_meas, np.ascontiguousarray(tau_applied, dtype=np.float64).reshape(n, 3),
            np.ascontiguousarray(reference.eta, dtype=np.float64).reshape(n, 3),
            np.ascontiguousarray(reference.eta_dot, dtype=np.float64).reshape(n, 3),
            *self._args, self._state, self._fresh, self._tau,
        )
        return self._tau.reshape(self.shape).copy()

    def estimates(self) -> dict[str, np.ndarray]:
        """Observer and filter states, each ``(n_envs, n_vessels, 3)``: ``eta_hat``, ``v_hat``,
        ``K_hat``, ``v_d``, ``v_r``, ``z1``."""
        return {k: self._state[:, s].reshape(self.shape).copy() for k, s in STATE_SLICES.items()}

    def get_state(self) -> np.ndarray:
        return np.concatenate([self._state, self._fresh[:, None]], axis=1)


def DSCWithoutESO(model, mission: Mission, n_envs: int = 1, gains="default", action_scale=None) -> ESODSC:
    """The same DSC law on the measured ``eta`` and ``nu``, with no observer and ``K_hat = 0``.

    Setting only ``beta3 = 0`` would not remove the disturbance estimate: the
    ``beta2 fal(z1)`` term of eq. 27 then integrates the load into ``z1`` and
    cancels it all the same (measured in docs/reproduction.md).
    """
    return ESODSC(model, mission, n_envs, gains, observer=False, action_scale=action_scale)


class NonlinearPD(Controller):
    """Computed-torque PD with reference feed-forward, on measured ``eta`` and ``nu``:

        eta_ddot_cmd = eta_d_ddot - K_d (eta_dot - eta_d_dot) - K_p (eta - eta_d)
        tau = M (R^T eta_ddot_cmd - S(r) nu) + C(nu) nu + D(nu) nu

    with the model's own ``C`` and ``D`` (via the shared dynamics). No
    disturbance estimate. Default gains place both poles at ``-omega`` with
    ``omega = 0.1 rad/s`` (full scale, Froude-scaled).
    """

    def __init__(self, model, mission: Mission, n_envs: int = 1, omega: float | None = None, action_scale=None):
        super().__init__(model, mission, n_envs, action_scale)
        w = 0.1 / self.model.speed_scale if omega is None else float(omega)
        if not (np.isfinite(w) and w > 0):
            raise ValueError(f"NonlinearPD.omega must be a finite positive number [rad/s], got {omega!r}")
        self.Kp, self.Kd = w * w, 2.0 * w

    def reset(self, mask=None) -> None:
        self._mask(mask)

    def act(self, t, eta, tau_applied, reference: Reference, nu=None) -> np.ndarray:
        if nu is None:
            raise ValueError("NonlinearPD needs the measured velocity nu")
        eta, nu = np.asarray(eta, dtype=np.float64), np.asarray(nu, dtype=np.float64)
        eta_dot = body_to_ned(eta[..., 2], nu)
        e = eta - reference.eta
        e[..., 2] = wrap_angle(e[..., 2])
        cmd = reference.eta_ddot - self.Kd * (eta_dot - reference.eta_dot) - self.Kp * e
        body = ned_to_body(eta[..., 2], cmd)
        r = nu[..., 2]
        body[..., 0] += r * nu[..., 1]  # - S(r) nu = [r v, -r u, 0]
        body[..., 1] -= r * nu[..., 0]
        free = nu_dot(eta, nu, np.zeros_like(nu), self.model)  # -M^-1 (C nu + D nu)
        return np.einsum("ij,...j->...i", self.model.M, body - free)
