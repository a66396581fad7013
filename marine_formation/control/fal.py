"""Han's ``fal`` and the implicit output injection of the ESO (eqs. 13-14), compiled.

Discretisation of the observer (documented in docs/reproduction.md):

* ``imex``: at each measurement ``eta_k`` the output-injection term is
  implicit. With ``w = eta_k - (eta_hat + h v_hat)`` the error ``z`` solves
  ``z + h beta1 fal_1(z) = w`` (monotone, solved exactly in the linear zone,
  by safeguarded Newton outside), then ``eta_hat = eta_k - z``,
  ``v_hat += h (K_hat + beta2 fal_2(z) + u)``, ``K_hat += h beta3 fal_3(z)``.
  The fast pole (about -170 rad/s at the printed gains) is then stable at any
  step; the slow ones are integrated explicitly.
* ``euler``: explicit Euler on eq. 13 with the previous error.
"""

from __future__ import annotations

import math


from .._jit import JIT as _JIT, njit


@njit(**_JIT)
def fal(z, alpha, delta, paper_inner):
    """Han's fal: ``|z|^alpha sign(z)`` outside ``delta``, linear inside."""
    az = abs(z)
    if az > delta:
        return math.copysign(az ** alpha, z)
    if paper_inner:
        return z * delta ** (1.0 - alpha)  # printed z / delta^(alpha - 1)
    return z / delta ** (1.0 - alpha)


@njit(**_JIT)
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
