"""Fossen 3-DOF equations of motion: one compiled implementation, batched.

    eta_dot = R(psi) nu
    M nu_r_dot + C(nu_r) nu_r + D(nu_r) nu_r = tau + tau_d,   nu_r = nu - R(psi)^T [Vc_n, Vc_e, 0]

``eta = [n, e, psi]`` (NED position [m], heading [rad]); ``nu = [u, v, r]``
(body velocities [m/s, m/s, rad/s]). With an irrotational current that is
constant over a step, ``M_RB nu_dot + C_RB(nu) nu = M_RB nu_r_dot + C_RB(nu_r) nu_r``
(Fossen 2011, Property 8.1), so the whole model can be written in the relative
velocity and ``nu_dot = nu_r_dot - S(r) R^T v_c``.

The environmental load ``tau_d`` is evaluated inside the derivative at each
Runge-Kutta stage, from a :class:`LoadField` (see ``disturbances``):

    tau_d = c_body + sum_k a_k * sin(w_k t + phi_k) + R(psi)^T b_ned + waves(beta, t)

where ``waves`` is a sea's first-order wave-frequency load and mean wave drift at the encounter angle
``beta = chi - psi`` of the waves travelling towards ``chi`` (:func:`wave_load`).

Every caller (simulator, vector env, controller model, tests) uses these
kernels; the numpy-facing functions at the bottom accept any leading batch
shape ``(..., 3)``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ._jit import INNER as _INNER, JIT as _JIT, njit
from .frames import body_to_ned, ned_to_body, rotate, rotation_matrix, unrotate, wrap_angle
from .params import VesselModel

__all__ = [
    "LoadField", "plant_params", "rk4_kernel", "body_acceleration", "nu_dot", "rk4_step", "coriolis_matrix",
    "damping_matrix", "evaluate_load", "body_to_ned", "ned_to_body", "rotation_matrix", "wrap_angle",
]


def plant_params(model: VesselModel, rows: int = 1) -> tuple:
    """The plant stage's record ``(M, M_inv, D_stack)`` of a vessel model, as the kernels take it: ``rows``
    copies along a leading axis (1: every vessel shares them; one per vessel: randomised plants)."""
    return tuple(np.repeat(np.asarray(a)[None], rows, axis=0) for a in (model.M, model.M_inv, model.damping_stack))


class LoadField(NamedTuple):
    """Parameters of the environmental load and current, one row per vessel.

    Shapes (``N`` vessels, ``K`` sinusoids): ``body_const (N, 3)`` [N, N, N m];
    ``amp (N, K, 3)``; ``omega (N, K)`` [rad/s]; ``phase (N, K, 3)`` [rad];
    ``ned_bias (N, 3)`` earth-fixed load rotated into the body frame;
    ``current (N, 2)`` NED current velocity [m/s]; ``waves (N, WAVE_COLUMNS)`` a sea's wave direction and load
    scales (columns ``WAVE_COS`` ..., :func:`wave_load`); ``wave_amp, wave_omega, wave_phase (N, Kw)`` its
    components' surface particle accelerations [m/s^2], frequencies [rad/s] and phases [rad].
    """

    body_const: np.ndarray
    amp: np.ndarray
    omega: np.ndarray
    phase: np.ndarray
    ned_bias: np.ndarray
    current: np.ndarray

    waves: np.ndarray
    wave_amp: np.ndarray
    wave_omega: np.ndarray
    wave_phase: np.ndarray

    @staticmethod
    def zeros(n: int, n_sinusoids: int = 0, n_waves: int = 0) -> "LoadField":
        return LoadField(
            np.zeros((n, 3)), np.zeros((n, n_sinusoids, 3)), np.zeros((n, n_sinusoids)),
            np.zeros((n, n_sinusoids, 3)), np.zeros((n, 3)), np.zeros((n, 2)), np.zeros((n, WAVE_COLUMNS)),
            np.zeros((n, n_waves)), np.zeros((n, n_waves)), np.zeros((n, n_waves)),
        )


# Columns of ``LoadField.waves``: the direction the waves travel towards (cos, sin), k_p L / 2 (the hull's length in
# half peak wavenumbers), the wave-frequency scales of surge, sway, yaw (M11, M22 [kg], M22 L / 2 [kg m]), the mean
# drift's beam-on surge, sway and yaw amplitudes [N, N, N m], and the slowly varying drift's gain.
WAVE_COS, WAVE_SIN, WAVE_Z, WF_X, WF_Y, WF_N, DRIFT_X, DRIFT_Y, DRIFT_N, DRIFT_GAIN = range(10)
WAVE_COLUMNS = 10


# ----------------------------------------------------------------------------- terms


@njit(inline="always", **_JIT)
def coriolis_coefficients(u, v, r, M):
    """``C(nu) = [[0, 0, c13], [0, 0, c23], [-c13, -c23, 0]]``; returns ``(c13, c23)``."""
    m23 = 0.5 * (M[1, 2] + M[2, 1])
    return -M[1, 1] * v - m23 * r, M[0, 0] * u


@njit(inline="always", **_JIT)
def damping_entry(a, b, u, v, r, Dk):
    """Entry ``(a, b)`` of ``D(nu) = D_L + |u| D_u + |v| D_v + |r| D_r + u^2 D_uu``."""
    return (Dk[0, a, b] + abs(u) * Dk[1, a, b] + abs(v) * Dk[2, a, b]
            + abs(r) * Dk[3, a, b] + u * u * Dk[4, a, b])


@njit(inline="always", **_JIT)
def time_load(i, t, field):
    """The parts of ``tau_d`` that depend on time only: the body-frame constant plus sinusoids ``(X, Y, N)``,
    and the sea's surface particle acceleration along the waves' direction and its quadrature, ``(a, b)``."""
    fb, fa, fw, fp = field[0], field[1], field[2], field[3]
    wa, ww, wp = field[7], field[8], field[9]
    tx = fb[i, 0]
    ty = fb[i, 1]
    tn = fb[i, 2]
    for k in range(fw.shape[1]):
        wt = fw[i, k] * t
        tx += fa[i, k, 0] * math.sin(wt + fp[i, k, 0])
        ty += fa[i, k, 1] * math.sin(wt + fp[i, k, 1])
        tn += fa[i, k, 2] * math.sin(wt + fp[i, k, 2])
    a = b = 0.0
    for k in range(ww.shape[1]):
        theta = ww[i, k] * t + wp[i, k]
        a += wa[i, k] * math.sin(theta)
        b += wa[i, k] * math.cos(theta)
    return tx, ty, tn, a, b


@njit(inline="always", **_JIT)
def wave_load(i, c, s, a, b, waves):
    """The sea's load on row ``i`` at heading ``(c, s)``, from the particle acceleration ``a`` and its quadrature ``b``
    (:func:`time_load`): encounter angle ``beta``, ``cb = cos beta``, ``sb = sin beta``, ``z = k_p L / 2 cb``,

        first order   X = M11 cb g(z) a,   Y = M22 sb g(z) a,   N = M22 L / 2 sb h(z) b
        mean drift    X = G Dx cb |cb|,    Y = G Dy sb |sb|,    N = G Dn 2 sb cb

    ``g(z) = sin z / z`` and ``h(z) = cos z / z - sin z / z^2`` are the hull-length averages of the wave's phase
    along a slender hull (docs/scenarios.md, "Sea states")."""
    w = waves[i]
    cb = w[WAVE_COS] * c + w[WAVE_SIN] * s
    sb = w[WAVE_SIN] * c - w[WAVE_COS] * s
    z = w[WAVE_Z] * cb
    if abs(z) < 1e-3:  # the series: g = 1 - z^2 / 6, h = -z / 3 (no 0 / 0)
        g, h = 1.0 - z * z / 6.0, -z / 3.0
    else:
        g, h = math.sin(z) / z, math.cos(z) / z - math.sin(z) / (z * z)
    gain = w[DRIFT_GAIN]
    x = w[WF_X] * cb * g * a + gain * w[DRIFT_X] * cb * abs(cb)
    y = w[WF_Y] * sb * g * a + gain * w[DRIFT_Y] * sb * abs(sb)
    n = w[WF_N] * sb * h * b + gain * w[DRIFT_N] * 2.0 * sb * cb
    return x, y, n


@njit(inline="always", **_JIT)
def state_load(i, c, s, lt, field):
    """``tau_d`` of row ``i`` at heading ``(c, s)`` from its time-only parts ``lt`` (:func:`time_load`): those plus the
    earth-fixed bias rotated into the body frame and, in a sea, the wave load."""
    tx, ty, tn, a, b = lt
    fbias, waves = field[4], field[6]
    bx, by = unrotate(c, s, fbias[i, 0], fbias[i, 1])
    tx, ty, tn = tx + bx, ty + by, tn + fbias[i, 2]
    if waves[i, WF_X] != 0.0 or waves[i, DRIFT_X] != 0.0:
        wx, wy, wn = wave_load(i, c, s, a, b, waves)
        tx, ty, tn = tx + wx, ty + wy, tn + wn
    return tx, ty, tn


@njit(inline="always", **_JIT)
def environmental_load(i, t, c, s, field):
    """``tau_d`` of vessel row ``i`` at time ``t``, heading ``psi`` given as ``c = cos psi, s = sin psi``."""
    return state_load(i, c, s, time_load(i, t, field), field)


@njit(inline="always", **_JIT)
def body_acceleration(c, s, u, v, r, X, Y, N, vcn, vce, M, M_inv, Dk):
    """``nu_dot`` at heading ``(c, s) = (cos psi, sin psi)`` for total body load ``(X, Y, N)``
    and NED current ``(vcn, vce)``."""
    uc, vc = unrotate(c, s, vcn, vce)
    ur = u - uc
    vr = v - vc
    c13, c23 = coriolis_coefficients(ur, vr, r, M)
    f0 = X - c13 * r
    f1 = Y - c23 * r
    f2 = N + c13 * ur + c23 * vr
    # D(nu_r) nu_r row by row, as loops (unrolled by LLVM) so damping_entry is inlined, and typed, once;
    # each row's sum in the order d_a0 u + d_a1 v + d_a2 r
    for a in range(3):
        row = 0.0
        for b in range(3):
            row += damping_entry(a, b, ur, vr, r, Dk) * (ur if b == 0 else (vr if b == 1 else r))
        if a == 0:
            f0 -= row
        elif a == 1:
            f1 -= row
        else:
            f2 -= row
    du = M_inv[0, 0] * f0 + M_inv[0, 1] * f1 + M_inv[0, 2] * f2 + r * vc
    dv = M_inv[1, 0] * f0 + M_inv[1, 1] * f1 + M_inv[1, 2] * f2 - r * uc
    dr = M_inv[2, 0] * f0 + M_inv[2, 1] * f1 + M_inv[2, 2] * f2
    return du, dv, dr


@njit(inline="always", **_JIT)
def _derivative(i, psi, u, v, r, lt, tau, M, M_inv, Dk, field):
    """State derivative, given the time-only load ``lt`` at this stage's time (:func:`time_load`)."""
    c, s = math.cos(psi), math.sin(psi)
    lx, ly, ln = state_load(i, c, s, lt, field)
    fcur = field[5]
    du, dv, dr = body_acceleration(
        c, s, u, v, r, tau[i, 0] + lx, tau[i, 1] + ly, tau[i, 2] + ln, fcur[i, 0], fcur[i, 1], M, M_inv, Dk,
    )
    dn, de = rotate(c, s, u, v)
    return dn, de, r, du, dv, dr


# ----------------------------------------------------------------------------- kernels


@njit(**_INNER)  # one compiled function every caller links (its own terms inlined): compiled once, not per caller
def rk4_row(i, eta, nu, tau, t0, dt, n_steps, plant, field):
    """Advance row ``i`` of ``eta, nu`` (N, 3) in place by ``n_steps`` RK4 steps of ``dt`` from time ``t0``,
    with ``tau[i]`` held; ``plant = (M, M_inv, D_stack)`` (see :func:`plant_params`), ``field`` a :class:`LoadField`.

    The time-only load is evaluated at ``t``, ``t + dt/2`` and ``t + dt``; the two middle
    stages share one value and each step reuses the last one of the step before.
    """
    k = i if plant[0].shape[0] > 1 else 0  # one plant per row, or one for all
    M, M_inv, Dk = plant[0][k], plant[1][k], plant[2][k]
    h2 = 0.5 * dt
    h6 = dt / 6.0
    n, e, p = eta[i, 0], eta[i, 1], eta[i, 2]
    u, v, r = nu[i, 0], nu[i, 1], nu[i, 2]
    t = t0
    l0 = time_load(i, t, field)
    for _ in range(n_steps):
        lh = time_load(i, t + h2, field)
        l1 = time_load(i, t + dt, field)
        # The four stages as one loop (unrolled by LLVM), so the derivative is inlined, and typed, once: each
        # stage starts from the state plus c_k times the last stage's derivative; the sums keep the textbook's
        # order of operations, a + 2 (b + c) + d.
        d2 = d3 = d4 = d5 = 0.0
        s0 = s1 = s2 = s3 = s4 = s5 = 0.0  # a, the first stage
        m0 = m1 = m2 = m3 = m4 = m5 = 0.0  # b + c, the middle stages
        for k in range(4):
            c = 0.0 if k == 0 else (h2 if k < 3 else dt)
            lt = l0 if k == 0 else (lh if k < 3 else l1)
            x0, x1, x2, x3, x4, x5 = _derivative(i, p + c * d2, u + c * d3, v + c * d4, r + c * d5, lt, tau,
                                                 M, M_inv, Dk, field)
            if k == 0:
                s0, s1, s2, s3, s4, s5 = x0, x1, x2, x3, x4, x5
            elif k == 1:
                m0, m1, m2, m3, m4, m5 = x0, x1, x2, x3, x4, x5
            elif k == 2:
                m0, m1, m2, m3, m4, m5 = m0 + x0, m1 + x1, m2 + x2, m3 + x3, m4 + x4, m5 + x5
            else:
                n += h6 * (s0 + 2.0 * m0 + x0)
                e += h6 * (s1 + 2.0 * m1 + x1)
                p += h6 * (s2 + 2.0 * m2 + x2)
                u += h6 * (s3 + 2.0 * m3 + x3)
                v += h6 * (s4 + 2.0 * m4 + x4)
                r += h6 * (s5 + 2.0 * m5 + x5)
            d2, d3, d4, d5 = x2, x3, x4, x5
        t += dt
        l0 = l1
    eta[i, 0], eta[i, 1], eta[i, 2] = n, e, p
    nu[i, 0], nu[i, 1], nu[i, 2] = u, v, r


@njit(**_JIT)
def rk4_kernel(eta, nu, tau, t0, dt, n_steps, plant, field):
    """:func:`rk4_row` for every row; ``t0 (N,)`` is each row's start time."""
    for i in range(eta.shape[0]):
        rk4_row(i, eta, nu, tau, t0[i], dt, n_steps, plant, field)


@njit(**_JIT)
def _nu_dot_kernel(eta, nu, tau, current, M, M_inv, Dk, out):
    for i in range(eta.shape[0]):
        du, dv, dr = body_acceleration(math.cos(eta[i, 2]), math.sin(eta[i, 2]), nu[i, 0], nu[i, 1], nu[i, 2], tau[i, 0], tau[i, 1],
                                       tau[i, 2], current[i, 0], current[i, 1], M, M_inv, Dk)
        out[i, 0], out[i, 1], out[i, 2] = du, dv, dr


@njit(**_JIT)
def _matrices_kernel(nu, M, Dk, C_out, D_out):
    for i in range(nu.shape[0]):
        u, v, r = nu[i, 0], nu[i, 1], nu[i, 2]
        c13, c23 = coriolis_coefficients(u, v, r, M)
        C_out[i, 0, 2], C_out[i, 1, 2] = c13, c23
        C_out[i, 2, 0], C_out[i, 2, 1] = -c13, -c23
        for a in range(3):
            for b in range(3):
                D_out[i, a, b] = damping_entry(a, b, u, v, r, Dk)


@njit(**_JIT)
def _load_kernel(t, psi, field, out):
    for i in range(psi.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = environmental_load(i, t[i], math.cos(psi[i]), math.sin(psi[i]), field)


# ----------------------------------------------------------------------------- numpy API


def _rows(x, name: str) -> np.ndarray:
    arr = np.ascontiguousarray(x, dtype=np.float64)
    if arr.shape[-1:] != (3,):
        raise ValueError(f"{name} must have shape (..., 3), got {arr.shape}")
    return arr.reshape(-1, 3)


def _current_rows(current, shape) -> np.ndarray:
    n = int(np.prod(shape[:-1], dtype=int))
    if current is None:
        return np.zeros((n, 2))
    c = np.broadcast_to(np.asarray(current, dtype=np.float64), shape[:-1] + (2,))
    return np.ascontiguousarray(c).reshape(n, 2)


def coriolis_matrix(nu, model: VesselModel) -> np.ndarray:
    """``C(nu)`` (Coriolis-centripetal, rigid body + added mass), shape ``(..., 3, 3)``."""
    return _matrices(nu, model)[0]


def damping_matrix(nu, model: VesselModel) -> np.ndarray:
    """``D(nu)``, shape ``(..., 3, 3)``."""
    return _matrices(nu, model)[1]


def _matrices(nu, model: VesselModel):
    nu = np.asarray(nu, dtype=np.float64)
    rows = _rows(nu, "nu")
    C = np.zeros((rows.shape[0], 3, 3))
    D = np.zeros((rows.shape[0], 3, 3))
    _matrices_kernel(rows, model.M, model.damping_stack, C, D)
    return C.reshape(nu.shape + (3,)), D.reshape(nu.shape + (3,))


def nu_dot(eta, nu, tau, model: VesselModel, current=None) -> np.ndarray:
    """Body acceleration ``nu_dot`` [m/s^2, m/s^2, rad/s^2] for total load ``tau`` (..., 3).

    ``current``: NED current velocity ``(..., 2)`` [m/s], or None.
    """
    eta = np.asarray(eta, dtype=np.float64)
    shape = np.broadcast_shapes(eta.shape, np.shape(nu), np.shape(tau))
    e, n, t = (_rows(np.broadcast_to(x, shape), name) for x, name in ((eta, "eta"), (nu, "nu"), (tau, "tau")))
    out = np.empty_like(n)
    _nu_dot_kernel(e, n, t, _current_rows(current, shape), model.M, model.M_inv, model.damping_stack, out)
    return out.reshape(shape)


def rk4_step(eta, nu, tau, model: VesselModel, dt: float, substeps: int = 1, current=None):
    """Integrate ``substeps`` RK4 steps of ``dt`` [s] with ``tau`` (..., 3) held.

    No load other than ``tau`` and an optional constant NED ``current``.
    Returns new ``(eta, nu)``; inputs are not modified.
    """
    if not (dt > 0 and np.isfinite(dt)):
        raise ValueError(f"dt must be a finite positive number of seconds, got {dt!r}")
    if int(substeps) != substeps or substeps < 1:
        raise ValueError(f"substeps must be a positive integer, got {substeps!r}")
    shape = np.broadcast_shapes(np.shape(eta), np.shape(nu), np.shape(tau))
    e = _rows(np.broadcast_to(eta, shape), "eta").copy()
    n = _rows(np.broadcast_to(nu, shape), "nu").copy()
    t = _rows(np.broadcast_to(tau, shape), "tau")
    field = LoadField.zeros(e.shape[0])._replace(current=_current_rows(current, shape))
    rk4_kernel(e, n, t, np.zeros(e.shape[0]), float(dt), int(substeps), plant_params(model), field)
    return e.reshape(shape), n.reshape(shape)


def evaluate_load(field: LoadField, t, psi) -> np.ndarray:
    """``tau_d`` (N, 3) of every row of ``field`` at times ``t`` (N,) and headings ``psi`` (N,)."""
    psi = np.ascontiguousarray(psi, dtype=np.float64).reshape(-1)
    t = np.ascontiguousarray(np.broadcast_to(t, psi.shape), dtype=np.float64)
    out = np.empty((psi.shape[0], 3))
    _load_kernel(t, psi, tuple(field), out)
    return out
