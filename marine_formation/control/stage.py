"""The controller stage of the closed loop: one compiled step per controller, chosen by its params' type.

A controller's stage is ``(params, state)``: ``params`` a NamedTuple of arrays and numbers
(its own vessel model's matrices, its gains), ``state`` a ``(n_rows, STATE_DIM)`` float
array with a documented column layout. Its compiled step has the signature

    step(params, state, r0, n, t, measurement, tau_applied, ref, ref_dot, ref_ddot, tau_out)

and computes the command of rows ``r0 .. r0 + n - 1`` (one env's vessels) at time ``t`` from
the measurement ``(eta_m, nu_m, eta_t, nu_t)`` (each ``(N, 3)``: the measured ``eta`` and ``nu`` and
their time tags, the instant each channel's sample was taken; ``t`` minus the tag is its age), the
thrust applied over the last period ``(N, 3)``, and
the slots ``ref, ref_dot, ref_ddot (n, 3)``. ``register(ParamsClass, step)`` adds a controller;
:func:`control_env` dispatches on the params' type at compile time, so the closed loop is
compiled (and cached on disk) once per controller type, with no function pointer at run time.
"""

from __future__ import annotations

from typing import NamedTuple


from numba.core.errors import TypingError
from numba.extending import overload

from .._jit import JIT, INNER, njit

STEPS: dict[type, object] = {}


def register(params_cls: type, step) -> None:
    """Make ``step`` the compiled stage of controllers whose params are ``params_cls`` instances."""
    STEPS[params_cls] = step


def control_env(params, state, r0, n, t, measurement, tau_applied, ref, ref_dot, ref_ddot, tau_out):
    """Compiled dispatch only (see the module doc); call it from compiled code."""
    raise TypeError("control_env is called from compiled code; use Controller.act from Python")


@overload(control_env, jit_options=JIT)
def _control_env(params, state, r0, n, t, measurement, tau_applied, ref, ref_dot, ref_ddot, tau_out):
    cls = getattr(params, "instance_class", None)
    step = STEPS.get(cls)
    if step is None:
        raise TypingError(f"no controller stage registered for params of type {params}; known: "
                          f"{[c.__name__ for c in STEPS]}")

    def impl(params, state, r0, n, t, measurement, tau_applied, ref, ref_dot, ref_ddot, tau_out):
        step(params, state, r0, n, t, measurement, tau_applied, ref, ref_dot, ref_ddot, tau_out)

    return impl


class NoControlParams(NamedTuple):
    """The base of force mode: no controller, ``tau_base = 0``."""

    n_rows: int




@njit(**INNER)
def no_control_step(params, state, r0, n, t, measurement, tau_applied, ref, ref_dot, ref_ddot, tau_out):
    for i in range(r0, r0 + n):
        tau_out[i, 0] = tau_out[i, 1] = tau_out[i, 2] = 0.0


register(NoControlParams, no_control_step)


@njit(**JIT)
def act_envs(params, state, t, n_vessels, measurement, tau_applied, ref, ref_dot, ref_ddot, tau_out):
    """The stage for every env ``e`` of ``t (E,)``: references ``(E, n_vessels, 3)``, rows ``(E n_vessels, 3)``."""
    for e in range(t.shape[0]):
        control_env(params, state, e * n_vessels, n_vessels, t[e], measurement, tau_applied, ref[e], ref_dot[e],
                    ref_ddot[e], tau_out)


__all__ = ["register", "control_env", "act_envs", "NoControlParams", "STEPS"]  # no_control_step: an inner kernel
