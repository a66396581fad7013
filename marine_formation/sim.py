"""The batched simulator: state, time, loads and randomness of ``(n_envs, n_vessels)`` vessels.

It knows nothing of rewards, observations or controllers: ``step(tau)``
applies a body-frame thrust ``tau`` [N, N, N m] held for ``n_steps`` RK4 steps
of ``dt`` seconds. Headings are integrated continuously (not wrapped); wrap
them where they are compared.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from numba import njit

from .disturbances import DisturbanceProcess, NoiseBlocks
from .dynamics import evaluate_load, rk4_kernel
from .params import VesselModel, get_vessel_model


def check_array(value, shape: tuple[int, ...], name: str = "tau") -> np.ndarray:
    """``value`` as a finite float64 array of ``shape``, or a ValueError naming what is wrong."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.isfinite(arr).all():
        bad = np.argwhere(~np.isfinite(arr))[0].tolist()
        raise ValueError(f"{name} must be finite, got {arr[tuple(bad)]!r} at index {bad}")
    return arr


@njit(cache=True, nogil=True)
def _guard_kernel(eta, nu, eta_before, nu_before, max_speed2, n_vessels, diverged):
    """Restore rows whose state is not finite or faster than allowed; flag their envs."""
    for i in range(eta.shape[0]):
        ok = nu[i, 0] * nu[i, 0] + nu[i, 1] * nu[i, 1] <= max_speed2  # False for NaN
        for j in range(3):
            ok = ok and math.isfinite(eta[i, j]) and math.isfinite(nu[i, j])
        if not ok:
            for j in range(3):
                eta[i, j] = eta_before[i, j]
                nu[i, j] = nu_before[i, j]
            diverged[i // n_vessels] = True


class Simulator:
    """Fossen 3-DOF vessels in a batch, integrated with RK4.

    Arguments:
        model: a :class:`VesselModel` or a preset name.
        n_envs, n_vessels: batch shape.
        dt: RK4 step [s].
        disturbance: a preset name, component(s) (see ``disturbances``) or None.
        max_speed: a row whose speed exceeds this [m/s, full scale, Froude-scaled]
            or whose state is not finite is flagged ``diverged`` and its state is
            kept at its last finite value.

    State (read-only views): ``eta (n_envs, n_vessels, 3)`` [m, m, rad],
    ``nu (n_envs, n_vessels, 3)`` [m/s, m/s, rad/s], ``t (n_envs,)`` [s].
    """

    def __init__(self, model: str | VesselModel = "northern_clipper", n_envs: int = 1, n_vessels: int = 1,
                 dt: float = 0.1, disturbance=None, max_speed: float = 50.0):
        self.model = get_vessel_model(model)
        for name, value in (("n_envs", n_envs), ("n_vessels", n_vessels)):
            if int(value) != value or value < 1:
                raise ValueError(f"{name} must be a positive integer, got {value!r}")
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a finite positive number of seconds, got {dt!r}")
        if not (np.isfinite(max_speed) and max_speed > 0):
            raise ValueError(f"max_speed must be a finite positive number [m/s], got {max_speed!r}")
        self.n_envs, self.n_vessels, self.dt = int(n_envs), int(n_vessels), float(dt)
        self.shape = (self.n_envs, self.n_vessels, 3)
        self.max_speed = float(max_speed) * self.model.speed_scale
        self.disturbance = DisturbanceProcess(disturbance, self.model, self.n_envs, self.n_vessels)
        self._noise = NoiseBlocks(self.n_envs, (self.n_vessels, self.disturbance.noise_dim))
        self._eta = np.zeros(self.shape)
        self._nu = np.zeros(self.shape)
        self._t = np.zeros(self.n_envs)
        self._t_rows = np.zeros(self.n_envs * self.n_vessels)
        self._flat_eta = self._eta.reshape(-1, 3)
        self._flat_nu = self._nu.reshape(-1, 3)
        self._eta_before = np.zeros_like(self._flat_eta)
        self._nu_before = np.zeros_like(self._flat_nu)
        self.diverged = np.zeros(self.n_envs, dtype=bool)
        self.rngs: list[np.random.Generator] = [np.random.default_rng(i) for i in range(self.n_envs)]
        self._model_args = (self.model.M, self.model.M_inv, self.model.damping_stack)

    # state views -------------------------------------------------------------
    @property
    def eta(self) -> np.ndarray:
        v = self._eta.view()
        v.flags.writeable = False
        return v

    @property
    def nu(self) -> np.ndarray:
        v = self._nu.view()
        v.flags.writeable = False
        return v

    @property
    def t(self) -> np.ndarray:
        v = self._t.view()
        v.flags.writeable = False
        return v

    # reset / step ------------------------------------------------------------
    def reset(self, envs: Sequence[int] | None = None, *, rngs: Sequence[np.random.Generator] | None = None,
              eta=None, nu=None) -> None:
        """Reset the listed envs (default all) to ``eta``, ``nu`` ``(len(envs), n_vessels, 3)``.

        ``rngs``: one generator per listed env; it becomes that env's source of
        randomness. Disturbance parameters are drawn from it now.
        """
        envs = list(range(self.n_envs)) if envs is None else [int(i) for i in envs]
        k = len(envs)
        if rngs is not None:
            if len(rngs) != k:
                raise ValueError(f"rngs must hold one generator per reset env ({k}), got {len(rngs)}")
            for i, rng in zip(envs, rngs):
                self.rngs[i] = rng
        shape = (k, self.n_vessels, 3)
        eta = np.zeros(shape) if eta is None else check_array(eta, shape, "eta")
        nu = np.zeros(shape) if nu is None else check_array(nu, shape, "nu")
        self._eta[envs] = eta
        self._nu[envs] = nu
        self._t[envs] = 0.0
        self.diverged[envs] = False
        self.disturbance.sample(envs, [self.rngs[i] for i in envs])
        for i in envs:
            self._noise.reset(i)

    def step(self, tau, n_steps: int = 1) -> None:
        """Apply ``tau (n_envs, n_vessels, 3)`` for ``n_steps`` RK4 steps of ``dt``.

        Raises ValueError for a wrong shape or a non-finite entry.
        """
        tau = check_array(tau, self.shape)
        self.step_unchecked(np.ascontiguousarray(tau).reshape(-1, 3), n_steps)

    def step_unchecked(self, tau_rows: np.ndarray, n_steps: int, active: np.ndarray | None = None) -> None:
        """``step`` for callers that have validated ``tau`` (rows ``(n_envs*n_vessels, 3)``).

        ``active``: indices of the envs whose randomness advances (default all); the
        others are integrated too but are about to be reset by the caller.
        """
        eta_before, nu_before = self._snapshot()
        self._t_rows.reshape(self.n_envs, self.n_vessels)[:] = self._t[:, None]
        rk4_kernel(self._flat_eta, self._flat_nu, tau_rows, self._t_rows, self.dt, n_steps,
                   *self._model_args, *self.disturbance.field)
        self._t += self.dt * n_steps
        self.advance_disturbance(self.dt * n_steps, active)
        self._guard(eta_before, nu_before)

    def compiled_step(self, run, advance_dt: float, active: np.ndarray | None = None) -> None:
        """Let a compiled closed loop built on ``rk4_kernel`` integrate in place.

        ``run(eta_rows, nu_rows, t, model_args, field)`` must advance ``t`` by the
        time it integrates; then the loads evolve over ``advance_dt`` and the
        divergence guard runs, as after :meth:`step`.
        """
        eta_before, nu_before = self._snapshot()
        run(self._flat_eta, self._flat_nu, self._t, self._model_args, self.disturbance.field)
        self.advance_disturbance(advance_dt, active)
        self._guard(eta_before, nu_before)

    def advance_disturbance(self, dt: float, active: np.ndarray | None = None) -> None:
        """Evolve the stochastic loads (bias, varying current) over ``dt`` seconds."""
        if self.disturbance.stochastic:
            self.disturbance.advance(dt, self._noise.take(self.rngs, active))

    def _snapshot(self):
        np.copyto(self._eta_before, self._flat_eta)
        np.copyto(self._nu_before, self._flat_nu)
        return self._eta_before, self._nu_before

    def _guard(self, eta_before: np.ndarray, nu_before: np.ndarray) -> None:
        _guard_kernel(self._flat_eta, self._flat_nu, eta_before, nu_before, self.max_speed ** 2, self.n_vessels,
                      self.diverged)

    # evaluation helpers -----------------------------------------------------
    def environmental_load(self) -> np.ndarray:
        """The current ``tau_d (n_envs, n_vessels, 3)`` [N, N, N m] at each vessel's heading."""
        t = np.repeat(self._t, self.n_vessels)
        return evaluate_load(self.disturbance.field, t, self._flat_eta[:, 2]).reshape(self.shape)

    def current(self) -> np.ndarray:
        """NED current velocity ``(n_envs, n_vessels, 2)`` [m/s]."""
        return self.disturbance.field.current.reshape(self.n_envs, self.n_vessels, 2).copy()
