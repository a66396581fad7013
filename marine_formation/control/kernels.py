"""Compiled ESO (eqs. 13-14) and DSC (eqs. 18-27), one vessel per row.

Discretisation (documented in docs/reproduction.md):

* ``imex``: at each measurement ``eta_k`` the output-injection term is
  implicit. With ``w = eta_k - (eta_hat + h v_hat)`` the error ``z`` solves
  ``z + h beta1 fal_1(z) = w`` (monotone, solved exactly in the linear zone,
  by safeguarded Newton outside), then ``eta_hat = eta_k - z``,
  ``v_hat += h (K_hat + beta2 fal_2(z) + u)``, ``K_hat += h beta3 fal_3(z)``.
  The fast pole (about -170 rad/s at the printed gains) is then stable at any
  step; the slow ones are integrated explicitly.
* ``euler``: explicit Euler on eq. 13 with the previous error.

The DSC filter ``T v_d_dot + v_d = v_r`` is integrated exactly over each
interval with ``v_r`` held. Heading errors are wrapped to (-pi, pi].
"""

from __future__ import annotations

import math

from numba import njit

_JIT = dict(cache=True, nogil=True, error_model="numpy")
_TWO_PI = 2.0 * math.pi


@njit(inline="always", **_JIT)
def wrap(a):
    return a - _TWO_PI * math.floor((a + math.pi) / _TWO_PI)


@njit(inline="always", **_JIT)
def fal(z, alpha, delta, paper_inner):
    """Han's fal: ``|z|^alpha sign(z)`` outside ``delta``, linear inside."""
    az = abs(z)
    if az > delta:
        return math.copysign(az ** alpha, z)
    if paper_inner:
        return z * delta ** (1.0 - alpha)  # printed z / delta^(alpha - 1)
    return z / delta ** (1.0 - alpha)


@njit(inline="always", **_JIT)
def solve_injection(w, c, alpha, delta, paper_inner):
    """The ``z`` with ``z + c fal(z) = w`` (``c >= 0``)."""
    if c == 0.0:
        return w
    k = delta ** (1.0 - alpha) if paper_inner else 1.0 / delta ** (1.0 - alpha)
    z = w / (1.0 + c * k)
    if abs(z) <= delta:
        return z
    target = abs(w)
    if delta + c * delta ** alpha >= target:  # inside the paper-fal jump: z sits on the edge
        return math.copysign(delta, w)
    x = target
    for _ in range(60):
        f = x + c * x ** alpha - target
        x_new = x - f / (1.0 + c * alpha * x ** (alpha - 1.0))
        if x_new < delta:
            x_new = delta
        if abs(x_new - x) <= 1e-14 * (1.0 + x):
            x = x_new
            break
        x = x_new
    return math.copysign(x, w)


@njit(**_JIT)
def eso_dsc_kernel(t, eta, v_meas, tau_applied, ref, ref_dot, M, M_inv, beta, alpha, delta, paper_inner, imex,
                   observer, Lambda1, T, K_D, state, fresh, tau_out):
    """One controller step for every row.

    ``t (N,)`` [s]; ``eta``, ``tau_applied`` (thrust applied since the last
    call), ``ref``, ``ref_dot`` (N, 3). ``state (N, 20)``: ``eta_hat 0:3,
    v_hat 3:6, K_hat 6:9, v_d 9:12, v_r 12:15, z 15:18, psi_prev 18, t_prev 19``.
    ``fresh (N,)``: rows that start from this measurement (``eta_hat = eta``,
    ``K_hat = 0``, ``v_d = v_r``; ``v_hat`` as the caller set it); cleared here.
    With ``observer`` False the ESO is bypassed: ``eta_hat = eta``,
    ``v_hat = v_meas`` (NED velocity ``R nu``), ``K_hat = 0``, ``z1 = 0``.
    Writes ``tau_out (N, 3)``.
    """
    b1, b2, b3 = beta[0], beta[1], beta[2]
    a1, a2, a3 = alpha[0], alpha[1], alpha[2]
    for i in range(eta.shape[0]):
        s = state[i]
        psi = eta[i, 2]
        if fresh[i]:
            for j in range(3):
                s[j] = eta[i, j]
                s[6 + j] = 0.0
                s[15 + j] = 0.0
            s[19] = t[i]
            s[18] = psi
        h = t[i] - s[19]
        if h > 0.0:
            # u over the last interval: R(psi_prev) M^-1 tau_applied
            c0, s0 = math.cos(s[18]), math.sin(s[18])
            b0 = M_inv[0, 0] * tau_applied[i, 0] + M_inv[0, 1] * tau_applied[i, 1] + M_inv[0, 2] * tau_applied[i, 2]
            bb1 = M_inv[1, 0] * tau_applied[i, 0] + M_inv[1, 1] * tau_applied[i, 1] + M_inv[1, 2] * tau_applied[i, 2]
            bb2 = M_inv[2, 0] * tau_applied[i, 0] + M_inv[2, 1] * tau_applied[i, 1] + M_inv[2, 2] * tau_applied[i, 2]
            u0 = c0 * b0 - s0 * bb1
            u1 = s0 * b0 + c0 * bb1
            u2 = bb2
            for j in range(3):
                uj = u0 if j == 0 else (u1 if j == 1 else u2)
                if not observer:
                    z = 0.0
                elif imex:
                    w = eta[i, j] - (s[j] + h * s[3 + j])
                    if j == 2:
                        w = wrap(w)
                    z = solve_injection(w, h * b1, a1, delta, paper_inner)
                    s[j] = eta[i, j] - z
                    s[3 + j] += h * (s[6 + j] + b2 * fal(z, a2, delta, paper_inner) + uj)
                    s[6 + j] += h * b3 * fal(z, a3, delta, paper_inner)
                else:
                    zp = s[15 + j]
                    s[j] += h * (s[3 + j] + b1 * fal(zp, a1, delta, paper_inner))
                    s[3 + j] += h * (s[6 + j] + b2 * fal(zp, a2, delta, paper_inner) + uj)
                    s[6 + j] += h * b3 * fal(zp, a3, delta, paper_inner)
                    z = eta[i, j] - s[j]
                    if j == 2:
                        z = wrap(z)
                s[15 + j] = z
                # exact first-order filter over the interval, v_r held
                decay = math.exp(-h / T[j])
                s[9 + j] = s[12 + j] + (s[9 + j] - s[12 + j]) * decay
        if not observer:
            for j in range(3):
                s[j] = eta[i, j]
                s[3 + j] = v_meas[i, j]
                s[6 + j] = 0.0
                s[15 + j] = 0.0
        # DSC at this instant
        a_out0 = 0.0
        a_out1 = 0.0
        a_out2 = 0.0
        for j in range(3):
            z = s[15 + j]
            S1 = s[j] - ref[i, j]
            if j == 2:
                S1 = wrap(S1)
            v_r = ref_dot[i, j] - b1 * fal(z, a1, delta, paper_inner) - Lambda1[j] * S1
            if fresh[i]:
                s[9 + j] = v_r
            s[12 + j] = v_r
            v_d_dot = (v_r - s[9 + j]) / T[j]
            S2 = s[3 + j] - s[9 + j]
            uj = v_d_dot - s[6 + j] - b2 * fal(z, a2, delta, paper_inner) - K_D[j] * S2
            if j == 0:
                a_out0 = uj
            elif j == 1:
                a_out1 = uj
            else:
                a_out2 = uj
        c, sn = math.cos(psi), math.sin(psi)
        ub0 = c * a_out0 + sn * a_out1  # R^T u
        ub1 = -sn * a_out0 + c * a_out1
        ub2 = a_out2
        tau_out[i, 0] = M[0, 0] * ub0 + M[0, 1] * ub1 + M[0, 2] * ub2
        tau_out[i, 1] = M[1, 0] * ub0 + M[1, 1] * ub1 + M[1, 2] * ub2
        tau_out[i, 2] = M[2, 0] * ub0 + M[2, 1] * ub1 + M[2, 2] * ub2
        s[18] = psi
        s[19] = t[i]
        fresh[i] = False
