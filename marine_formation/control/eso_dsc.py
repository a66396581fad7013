"""The paper's controller, ESO (eqs. 13-14) + DSC (eqs. 18-27), as a compiled controller stage.

Discretisation (docs/reproduction.md): the observer takes the IMEX step of
:mod:`~marine_formation.control.fal` (or explicit Euler); the DSC filter
``T v_d_dot + v_d = v_r`` is integrated exactly over each interval with ``v_r``
held; heading errors are wrapped to (-pi, pi].

Latency (the robust variant, ``latency_aware``): a position sample ``y`` tagged ``t_y = t - d`` is
compared with the estimate at ``t_y``, the observer's own model ``eta' = v, v' = K + u`` run back from
now with the thrust of the last period, ``eta_hat - d v_hat + d^2 / 2 (K_hat + u)`` (exact for that model
when ``d`` is at most one control period, the thrust being held over it); the correction computed there
(``de, dv, dK``) is carried forward through the model's transition, ``eta_hat += de + d dv + d^2 / 2 dK``,
``v_hat += dv + d dK``, ``K_hat += dK``. With ``d = 0`` this is the sample-aware update unchanged. It is the
delayed-measurement update of Kalman-type estimators (innovation at the measurement's time, correction
propagated by the state transition: Larsen, Andersen, Ravn and Poulsen 1998, *Incorporation of time delayed
measurements in a discrete-time Kalman filter*, IEEE CDC), which DP systems apply to time-tagged position
fixes; for the ESO's linear model it needs no buffer of past estimates.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .. import _checks
from .._jit import JIT, njit
from ..frames import rotate, unrotate, wrap
from ..params import get_vessel_model
from ..trajectories import Mission
from .base import Controller
from .fal import fal, solve_injection
from .gains import ROBUST_GAINS, ESODSCGains, froude_scaled, get_gains
from .stage import register

# State layout, one row per vessel: the observer's estimates, the filter, the last error, the last
# measurement's heading and time, whether the next measurement starts the row afresh, and (sample-aware
# observer) the last sample of each channel and its time tag (a newer tag is a new sample).
ETA_HAT, V_HAT, K_HAT, V_D, V_R, Z1 = 0, 3, 6, 9, 12, 15
PSI_PREV, T_PREV, FRESH = 18, 19, 20
SAMPLE, T_SAMPLE = 21, 24
NOTCH = 27  # the wave filter's two states of the north and east innovations
STATE_DIM = 31
STATE_SLICES = {"eta_hat": slice(0, 3), "v_hat": slice(3, 6), "K_hat": slice(6, 9), "v_d": slice(9, 12),
                "v_r": slice(12, 15), "z1": slice(15, 18)}


class ESODSCParams(NamedTuple):
    """The stage's parameters: the controller's own model (``M``, ``M_inv``) and the gains."""

    M: np.ndarray
    M_inv: np.ndarray
    beta: np.ndarray
    alpha: np.ndarray
    delta: float
    paper_inner: bool
    imex: bool
    observer: bool
    use_velocity: bool
    sample_aware: bool
    latency_aware: bool
    wave_omega: float
    wave_zeta: np.ndarray
    Lambda1: np.ndarray
    T: np.ndarray
    K_D: np.ndarray


@njit(**JIT)
def eso_dsc_step(p, state, r0, n, t, measurement, tau_applied, ref, ref_dot, ref_ddot, tau_out):
    """ESO update from the measurement at ``t`` and the thrust applied since the last one, then eq. 27.

    A fresh row starts from this measurement: ``eta_hat = eta``, ``K_hat = 0``, ``v_d = v_r``,
    ``v_hat = R(psi) nu`` if ``use_velocity`` else 0. Without the observer the DSC acts on the
    measured ``eta`` and ``R(psi) nu`` with ``K_hat = 0``, ``z1 = 0``.

    The sample-aware observer corrects a channel when its time tag is new; ``latency_aware``, it compares
    the sample with the estimate at the sample's tag (the ESO's own model run back over the sample's age
    ``d``) and carries the correction forward to ``t`` through the same model (the module doc).
    """
    eta_m, nu_m, eta_t = measurement[0], measurement[1], measurement[2]
    b1, b2, b3 = p.beta[0], p.beta[1], p.beta[2]
    a1, a2, a3 = p.alpha[0], p.alpha[1], p.alpha[2]
    delta, paper = p.delta, p.paper_inner
    M, M_inv = p.M, p.M_inv
    for v in range(n):
        i = r0 + v
        s = state[i]
        psi = eta_m[i, 2]
        c, sn = math.cos(psi), math.sin(psi)
        fresh = s[FRESH] != 0.0
        if fresh:
            for j in range(3):
                s[ETA_HAT + j] = eta_m[i, j]
                s[K_HAT + j] = 0.0
                s[Z1 + j] = 0.0
            if p.use_velocity:
                s[V_HAT], s[V_HAT + 1] = rotate(c, sn, nu_m[i, 0], nu_m[i, 1])
                s[V_HAT + 2] = nu_m[i, 2]
            if p.latency_aware:  # the first sample, carried from its tag to now at the measured speed
                for j in range(3):
                    s[ETA_HAT + j] += (t - eta_t[i, j]) * s[V_HAT + j]
            s[T_PREV] = t
            s[PSI_PREV] = psi
        h = t - s[T_PREV]
        if fresh and p.sample_aware:
            for j in range(3):
                s[SAMPLE + j], s[T_SAMPLE + j] = eta_m[i, j], eta_t[i, j]
        if h > 0.0 and p.observer and p.sample_aware:
            m0 = M_inv[0, 0] * tau_applied[i, 0] + M_inv[0, 1] * tau_applied[i, 1] + M_inv[0, 2] * tau_applied[i, 2]
            m1 = M_inv[1, 0] * tau_applied[i, 0] + M_inv[1, 1] * tau_applied[i, 1] + M_inv[1, 2] * tau_applied[i, 2]
            m2 = M_inv[2, 0] * tau_applied[i, 0] + M_inv[2, 1] * tau_applied[i, 1] + M_inv[2, 2] * tau_applied[i, 2]
            c0, s0 = math.cos(s[PSI_PREV]), math.sin(s[PSI_PREV])
            u0, u1 = rotate(c0, s0, m0, m1)
            for j in range(3):  # prediction over h, then a correction only from a new sample, over its interval
                uj = u0 if j == 0 else (u1 if j == 1 else m2)
                s[ETA_HAT + j] += h * s[V_HAT + j]
                s[V_HAT + j] += h * (s[K_HAT + j] + uj)
                tag = eta_t[i, j]
                if tag > s[T_SAMPLE + j]:
                    H = tag - s[T_SAMPLE + j]
                    d = t - tag if p.latency_aware else 0.0
                    # the estimate at the sample's tag: the ESO's model (eta' = v, v' = K + u) run back over d
                    back = s[ETA_HAT + j] - d * s[V_HAT + j] + 0.5 * d * d * (s[K_HAT + j] + uj)
                    w = eta_m[i, j] - back
                    if j == 2:
                        w = wrap(w)
                    elif p.wave_omega > 0.0:
                        w = _notch(w, H, p.wave_omega, p.wave_zeta[0], p.wave_zeta[1], s, NOTCH + 2 * j)
                    z = solve_injection(w, H * b1, a1, delta, paper)
                    de = w - z  # the correction at the tag (the estimate there becomes eta_m - z) ...
                    dv = H * b2 * fal(z, a2, delta, paper)
                    dk = H * b3 * fal(z, a3, delta, paper)
                    s[ETA_HAT + j] += de + d * dv + 0.5 * d * d * dk  # ... carried forward over d by the model
                    s[V_HAT + j] += dv + d * dk
                    s[K_HAT + j] += dk
                    s[Z1 + j] = z  # held until the next sample: the injection terms of the law are sampled too
                    s[SAMPLE + j], s[T_SAMPLE + j] = eta_m[i, j], tag
        elif h > 0.0 and p.observer:
            # u over the last interval: R(psi_prev) M^-1 tau_applied
            c0, s0 = math.cos(s[PSI_PREV]), math.sin(s[PSI_PREV])
            m0 = M_inv[0, 0] * tau_applied[i, 0] + M_inv[0, 1] * tau_applied[i, 1] + M_inv[0, 2] * tau_applied[i, 2]
            m1 = M_inv[1, 0] * tau_applied[i, 0] + M_inv[1, 1] * tau_applied[i, 1] + M_inv[1, 2] * tau_applied[i, 2]
            m2 = M_inv[2, 0] * tau_applied[i, 0] + M_inv[2, 1] * tau_applied[i, 1] + M_inv[2, 2] * tau_applied[i, 2]
            u0, u1 = rotate(c0, s0, m0, m1)
            for j in range(3):
                uj = u0 if j == 0 else (u1 if j == 1 else m2)
                if p.imex:
                    w = eta_m[i, j] - (s[ETA_HAT + j] + h * s[V_HAT + j])
                    if j == 2:
                        w = wrap(w)
                    z = solve_injection(w, h * b1, a1, delta, paper)
                    s[ETA_HAT + j] = eta_m[i, j] - z
                    s[V_HAT + j] += h * (s[K_HAT + j] + b2 * fal(z, a2, delta, paper) + uj)
                    s[K_HAT + j] += h * b3 * fal(z, a3, delta, paper)
                else:
                    zp = s[Z1 + j]
                    s[ETA_HAT + j] += h * (s[V_HAT + j] + b1 * fal(zp, a1, delta, paper))
                    s[V_HAT + j] += h * (s[K_HAT + j] + b2 * fal(zp, a2, delta, paper) + uj)
                    s[K_HAT + j] += h * b3 * fal(zp, a3, delta, paper)
                    z = eta_m[i, j] - s[ETA_HAT + j]
                    if j == 2:
                        z = wrap(z)
                s[Z1 + j] = z
        if h > 0.0:
            for j in range(3):  # exact first-order filter over the interval, v_r held
                decay = math.exp(-h / p.T[j])
                s[V_D + j] = s[V_R + j] + (s[V_D + j] - s[V_R + j]) * decay
        if not p.observer:
            vn, ve = rotate(c, sn, nu_m[i, 0], nu_m[i, 1])
            for j in range(3):
                s[ETA_HAT + j] = eta_m[i, j]
                s[K_HAT + j] = 0.0
                s[Z1 + j] = 0.0
            s[V_HAT], s[V_HAT + 1], s[V_HAT + 2] = vn, ve, nu_m[i, 2]
        # DSC at this instant
        acc0 = acc1 = acc2 = 0.0
        for j in range(3):
            z = s[Z1 + j]
            S1 = s[ETA_HAT + j] - ref[v, j]
            if j == 2:
                S1 = wrap(S1)
            v_r = ref_dot[v, j] - b1 * fal(z, a1, delta, paper) - p.Lambda1[j] * S1
            if fresh:
                s[V_D + j] = v_r
            s[V_R + j] = v_r
            v_d_dot = (v_r - s[V_D + j]) / p.T[j]
            S2 = s[V_HAT + j] - s[V_D + j]
            uj = v_d_dot - s[K_HAT + j] - b2 * fal(z, a2, delta, paper) - p.K_D[j] * S2
            if j == 0:
                acc0 = uj
            elif j == 1:
                acc1 = uj
            else:
                acc2 = uj
        ub0, ub1 = unrotate(c, sn, acc0, acc1)  # tau = M R^T u
        tau_out[i, 0] = M[0, 0] * ub0 + M[0, 1] * ub1 + M[0, 2] * acc2
        tau_out[i, 1] = M[1, 0] * ub0 + M[1, 1] * ub1 + M[1, 2] * acc2
        tau_out[i, 2] = M[2, 0] * ub0 + M[2, 1] * ub1 + M[2, 2] * acc2
        s[PSI_PREV] = psi
        s[T_PREV] = t
        s[FRESH] = 0.0


@njit(**JIT)
def _notch(x, H, w0, zeta_zero, zeta_pole, s, k):
    """One sample ``x`` through the notch ``(s^2 + 2 zeta_zero w0 s + w0^2) / (s^2 + 2 zeta_pole w0 s + w0^2)``
    (Tustin over the sample interval ``H``; direct form II transposed, its states ``s[k], s[k + 1]``)."""
    K = 2.0 / H
    K2, w2 = K * K, w0 * w0
    a0 = K2 + 2.0 * zeta_pole * w0 * K + w2
    b0, b1, b2 = (K2 + 2.0 * zeta_zero * w0 * K + w2) / a0, 2.0 * (w2 - K2) / a0, \
        (K2 - 2.0 * zeta_zero * w0 * K + w2) / a0
    a1, a2 = 2.0 * (w2 - K2) / a0, (K2 - 2.0 * zeta_pole * w0 * K + w2) / a0
    y = b0 * x + s[k]
    s[k] = b1 * x - a1 * y + s[k + 1]
    s[k + 1] = b2 * x - a2 * y
    return y


register(ESODSCParams, eso_dsc_step)


class ESODSC(Controller):
    """Extended state observer (eqs. 13-14) + dynamic surface control (eqs. 18-27).

    Per vessel, the ESO estimates ``eta``, ``v_n = eta_dot`` and the lumped
    unknown ``K`` (eq. 12) from the measured ``eta`` and the applied ``tau``;
    the DSC law (eq. 27) ``tau = M_n (v_d_dot - K_hat - beta2 fal(z1) - K_D S2)``
    tracks each vessel's formation slot. ``M`` is the controller's own model's.

    Arguments (besides :class:`Controller`'s):
        gains: an :class:`ESODSCGains` or preset name (``"default"``, ``"paper"``).
        use_velocity: start ``v_hat`` from the measured ``nu`` (``R(psi) nu``)
            instead of zero. The observer itself uses ``eta`` only, as printed.
        observer: if False there is no ESO: the DSC acts on the measured
            ``eta`` and ``R(psi) nu`` with ``K_hat = 0`` (see :func:`DSCWithoutESO`).
        sample_aware: the observer predicts every period and corrects a channel only when its
            measurement is a new sample (a held one repeats exactly: a slow or dropped sensor
            update), with the correction gains of the interval since that channel's last sample;
            the law's injection terms use the last sample's error (the robust tuning).
        latency_aware: (with ``sample_aware``) compensate each sample's age from its time tag, as DP
            estimators do with time-tagged position fixes: the innovation is taken against the estimate
            at the tag and the correction is carried forward to now (the module doc).
        wave_filter: (with ``sample_aware``) ``(peak period [s], zeta_zero, zeta_pole)`` of a notch on the north
            and east innovations, so the observer and the law do not chase first-order wave motion (DP wave
            filtering); None: none.
    """

    state_layout = STATE_SLICES

    def __init__(self, model, mission: Mission, n_envs: int = 1, gains="default", use_velocity: bool = False,
                 observer: bool = True, action_scale=None, sample_aware: bool = False, latency_aware: bool = False,
                 wave_filter=None):
        super().__init__(model, mission, n_envs, action_scale)
        self.gains: ESODSCGains = get_gains(gains)
        self.observer = bool(observer)
        self.use_velocity = bool(use_velocity) or not self.observer
        self.needs_velocity = self.use_velocity
        eso, dsc = self.gains.eso, self.gains.dsc
        self.params = ESODSCParams(
            self.model.M, self.model.M_inv, np.array(eso.beta), np.array(eso.alpha), float(eso.delta),
            eso.fal == "paper", eso.integrator == "imex", self.observer, self.use_velocity, bool(sample_aware),
            bool(latency_aware), 0.0 if wave_filter is None else 2.0 * math.pi / _checks.positive(
                "wave_filter", wave_filter[0]), np.array([0.0, 1.0] if wave_filter is None else wave_filter[1:],
                                                         dtype=np.float64), np.array(dsc.Lambda1), np.array(dsc.T), np.array(dsc.K_D),
        )
        self.state = np.zeros((self.n_envs * self.n_vessels, STATE_DIM))
        self.reset()

    def initial_state(self) -> np.ndarray:
        row = np.zeros(STATE_DIM)
        row[FRESH] = 1.0
        return row

    def estimates(self) -> dict[str, np.ndarray]:
        """Observer and filter states, each ``(n_envs, n_vessels, 3)``: ``eta_hat``, ``v_hat``,
        ``K_hat``, ``v_d``, ``v_r``, ``z1``."""
        return {k: self.state[:, s].reshape(self.shape).copy() for k, s in STATE_SLICES.items()}

    def get_state(self) -> np.ndarray:
        return self.state.copy()


def DSCWithoutESO(model, mission: Mission, n_envs: int = 1, gains="default", action_scale=None) -> ESODSC:
    """The same DSC law on the measured ``eta`` and ``nu``, with no observer and ``K_hat = 0``.

    Setting only ``beta3 = 0`` would not remove the disturbance estimate: the
    ``beta2 fal(z1)`` term of eq. 27 then integrates the load into ``z1`` and
    cancels it all the same (measured in docs/reproduction.md).
    """
    return ESODSC(model, mission, n_envs, gains, observer=False, action_scale=action_scale)


def ESODSCRobust(model, mission: Mission, n_envs: int = 1, gains="robust", action_scale=None) -> ESODSC:
    """The paper's ESO + DSC with the robust tuning (docs/tuning.md): the same structure, its bandwidths chosen
    for noisy, slow and mis-modelled vessels, the observer sample-aware, compensating each sample's latency from
    its time tag, and started from the measured speed. On a model ship the ``"robust"`` preset (by name or equal to
    ``ROBUST_GAINS``) is Froude-scaled (:func:`~marine_formation.control.gains.froude_scaled`), as the wave
    filter's period is; other gains are used as they are."""
    lam = get_vessel_model(model).froude_scale
    period, zero, pole = ROBUST_WAVE_FILTER
    if get_gains(gains) == ROBUST_GAINS:
        gains = froude_scaled(ROBUST_GAINS, lam)
    return ESODSC(model, mission, n_envs, gains, use_velocity=True, action_scale=action_scale, sample_aware=True,
                  latency_aware=True, wave_filter=(period / math.sqrt(lam), zero, pole))


#: The robust controller's wave filter: (peak period [s] at full scale, Froude-scaled; zeta of the zeros, of the
#: poles), measured on the suite (docs/controllers.md).
ROBUST_WAVE_FILTER = (8.0, 0.05, 1.0)
