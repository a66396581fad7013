"""The batched simulator: the plant and loads stages of ``(n_envs, n_vessels)`` vessels.

It knows nothing of rewards, observations or controllers. It owns the plant state
(:attr:`Simulator.state`, the record the closed loop integrates), the loads
(:class:`~marine_formation.disturbances.DisturbanceProcess`), one random generator
per env and the divergence guard. ``step(tau)`` applies a body-frame thrust ``tau``
[N, N, N m] held for ``n_steps`` RK4 steps of ``dt`` seconds; the closed loop
(:mod:`marine_formation.closed_loop`) runs the same plant and loads stages with
sensors, a controller and actuators around them. Headings are integrated
continuously (not wrapped); wrap them where they are compared.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, Sequence

import numpy as np

from . import _checks
from ._jit import INNER, JIT, njit
from .disturbances import DisturbanceProcess
from .dynamics import evaluate_load, plant_params, rk4_row
from .noise import NoiseBlocks
from .params import VesselModel, get_vessel_model


class PlantState(NamedTuple):
    """Rows ``env * n_vessels + vessel``: ``eta (N, 3)`` [m, m, rad], ``nu (N, 3)`` [m/s, m/s, rad/s];
    ``t (n_envs,)`` [s], the one clock of each env."""

    eta: np.ndarray
    nu: np.ndarray
    t: np.ndarray


@njit(**INNER)
def state_ok(r0, n, eta, nu, max_speed2):
    """Whether rows ``r0 .. r0 + n - 1`` are finite and no faster than ``sqrt(max_speed2)``."""
    for i in range(r0, r0 + n):
        if not nu[i, 0] * nu[i, 0] + nu[i, 1] * nu[i, 1] <= max_speed2:  # also False for NaN
            return False
        for j in range(3):
            if not (math.isfinite(eta[i, j]) and math.isfinite(nu[i, j])):
                return False
    return True


@njit(**JIT)
def _integrate(plant, state, field, tau, dt, n_steps, n_vessels, max_speed2, diverged, snapshot):
    """``step``: each env's rows integrated with ``tau`` held; a diverging env keeps its last finite state."""
    eta, nu, t = state
    for e in range(t.shape[0]):
        r0 = e * n_vessels
        for i in range(r0, r0 + n_vessels):
            for j in range(3):
                snapshot[i, 0, j] = eta[i, j]
                snapshot[i, 1, j] = nu[i, j]
            rk4_row(i, eta, nu, tau, t[e], dt, n_steps, plant, field)
        if state_ok(r0, n_vessels, eta, nu, max_speed2):
            t[e] += dt * n_steps
        else:
            for i in range(r0, r0 + n_vessels):
                for j in range(3):
                    eta[i, j] = snapshot[i, 0, j]
                    nu[i, j] = snapshot[i, 1, j]
            diverged[e] = True


@dataclass(frozen=True)
class PlantVariation:
    """Domain randomisation of the plant: at each reset every vessel's ``M`` is scaled by a factor drawn
    uniformly from ``mass`` and all its damping terms by one from ``damping``
    (:meth:`VesselModel.scaled`; loading condition and hull fouling, docs/scenarios.md)."""

    mass: tuple[float, float] = (1.0, 1.0)
    damping: tuple[float, float] = (1.0, 1.0)

    def __post_init__(self):
        for name in ("mass", "damping"):  # factors of a plausible loading and fouling (docs/scenarios.md)
            object.__setattr__(self, name, _checks.value_range("plant_variation", name, getattr(self, name), 0.5, 2.0))

    @staticmethod
    def of(spec) -> "PlantVariation | None":
        if spec is None or isinstance(spec, PlantVariation):
            return spec
        if not isinstance(spec, dict):
            raise ValueError(f"plant_variation must be None, a PlantVariation or a dict with keys 'mass' and "
                             f"'damping' (factor ranges), got {spec!r}")
        unknown = set(spec) - {"mass", "damping"}
        if unknown:
            raise ValueError(f"plant_variation keys must be 'mass' and 'damping', got {sorted(unknown)}")
        return PlantVariation(**spec)

    def draw(self, model: VesselModel, rng: np.random.Generator, plant: tuple, row0: int, n: int) -> None:
        """Rows ``row0 .. row0 + n - 1`` of the plant record from new factors."""
        M, M_inv, Dk = plant
        for i in range(row0, row0 + n):
            m, d = rng.uniform(*self.mass), rng.uniform(*self.damping)
            M[i] = model.M * m
            M_inv[i] = model.M_inv / m
            Dk[i] = model.damping_stack * d


#: A suggested domain-randomisation range (docs/scenarios.md): M 0.85-1.15 (ballast to full load), damping 0.8-1.2
#: (draft, hull fouling). An assumption of this project, not a measured spread.
DOMAIN_RANDOMIZATION = {"mass": (0.85, 1.15), "damping": (0.8, 1.2)}


class Simulator:
    """Fossen 3-DOF vessels in a batch, integrated with RK4.

    Arguments:
        model: a :class:`VesselModel` or a preset name.
        n_envs, n_vessels: batch shape.
        dt: RK4 step [s].
        disturbance: a preset name, component(s) (see ``disturbances``) or None.
        max_speed: a row whose speed exceeds this [m/s, full scale, Froude-scaled]
            or whose state is not finite is flagged ``diverged`` and its env is
            kept at its last finite state.

    State (read-only views): ``eta (n_envs, n_vessels, 3)`` [m, m, rad],
    ``nu (n_envs, n_vessels, 3)`` [m/s, m/s, rad/s], ``t (n_envs,)`` [s].
    """

    def __init__(self, model: str | VesselModel = "northern_clipper", n_envs: int = 1, n_vessels: int = 1,
                 dt: float = 0.1, disturbance=None, max_speed: float = 50.0,
                 plant_variation: "PlantVariation | dict | None" = None):
        self.model = get_vessel_model(model)
        self.n_envs = _checks.integer("n_envs", n_envs, 1)
        self.n_vessels = _checks.integer("n_vessels", n_vessels, 1)
        self.dt = _checks.positive("dt [s]", dt)
        self.shape = (self.n_envs, self.n_vessels, 3)
        self.max_speed = _checks.positive("max_speed [m/s]", max_speed) * self.model.speed_scale
        self.plant_variation = PlantVariation.of(plant_variation)
        N = self.n_envs * self.n_vessels
        self.plant = plant_params(self.model, N if self.plant_variation is not None else 1)
        self.disturbance = DisturbanceProcess(disturbance, self.model, self.n_envs, self.n_vessels)
        self.load_noise = NoiseBlocks(self.n_envs, (self.n_vessels, self.disturbance.noise_dim))
        N = self.n_envs * self.n_vessels
        self.state = PlantState(np.zeros((N, 3)), np.zeros((N, 3)), np.zeros(self.n_envs))
        self.diverged = np.zeros(self.n_envs, dtype=bool)
        self.rngs: list[np.random.Generator] = [np.random.default_rng(i) for i in range(self.n_envs)]
        self._snapshot = np.zeros((N, 2, 3))

    # state views -------------------------------------------------------------
    def _view(self, a: np.ndarray, shape) -> np.ndarray:
        v = a.reshape(shape)
        v.flags.writeable = False
        return v

    @property
    def eta(self) -> np.ndarray:
        return self._view(self.state.eta, self.shape)

    @property
    def nu(self) -> np.ndarray:
        return self._view(self.state.nu, self.shape)

    @property
    def t(self) -> np.ndarray:
        return self._view(self.state.t, (self.n_envs,))

    # reset / step ------------------------------------------------------------
    def reset(self, envs: Sequence[int] | None = None, *, rngs: Sequence[np.random.Generator] | None = None,
              eta=None, nu=None) -> None:
        """Reset the listed envs (default all) to ``eta``, ``nu`` ``(len(envs), n_vessels, 3)``.

        ``rngs``: one generator per listed env; it becomes that env's source of
        randomness. Disturbance parameters are drawn from it now.
        """
        envs = np.arange(self.n_envs) if envs is None else np.asarray(envs, dtype=np.int64).reshape(-1)
        k = len(envs)
        if rngs is not None:
            if len(rngs) != k:
                raise ValueError(f"rngs must hold one generator per reset env ({k}), got {len(rngs)}")
            for i, rng in zip(envs, rngs):
                self.rngs[i] = rng
        shape = (k, self.n_vessels, 3)
        eta = np.zeros(shape) if eta is None else _checks.finite_array(eta, shape, "eta")
        nu = np.zeros(shape) if nu is None else _checks.finite_array(nu, shape, "nu")
        rows = (envs[:, None] * self.n_vessels + np.arange(self.n_vessels)).reshape(-1)
        self.state.eta[rows] = eta.reshape(-1, 3)
        self.state.nu[rows] = nu.reshape(-1, 3)
        self.state.t[envs] = 0.0
        self.diverged[envs] = False
        self.disturbance.sample(envs, [self.rngs[i] for i in envs])
        self.load_noise.reset(envs)
        if self.plant_variation is not None:  # drawn after the loads: without variation the streams are unchanged
            for e in envs:
                self.plant_variation.draw(self.model, self.rngs[e], self.plant, int(e) * self.n_vessels,
                                          self.n_vessels)

    def step(self, tau, n_steps: int = 1) -> None:
        """Apply ``tau (n_envs, n_vessels, 3)`` for ``n_steps`` RK4 steps of ``dt``, then let the loads evolve
        over that time. Raises ValueError for a wrong shape or a non-finite entry."""
        tau = _checks.finite_array(tau, self.shape, "tau")
        self.step_unchecked(np.ascontiguousarray(tau).reshape(-1, 3), _checks.integer("n_steps", n_steps, 1))

    def step_unchecked(self, tau_rows: np.ndarray, n_steps: int) -> None:
        """``step`` for callers that have validated ``tau`` (rows ``(n_envs*n_vessels, 3)``)."""
        _integrate(self.plant, self.state, self.disturbance.field, tau_rows, self.dt, n_steps, self.n_vessels,
                   self.max_speed ** 2, self.diverged, self._snapshot)
        self.advance_disturbance(self.dt * n_steps)

    def load_normals(self, envs: np.ndarray | None = None) -> np.ndarray | None:
        """The next normals of the loads' Gauss-Markov channels ``(n_envs, n_vessels, G)``, None if noise-free."""
        if not self.disturbance.stochastic:
            return None
        return self.load_noise.take(self.rngs, envs)

    def advance_disturbance(self, dt: float) -> None:
        """Evolve the stochastic loads (bias, varying current) over ``dt`` seconds."""
        self.disturbance.advance(dt, self.load_normals())

    # evaluation helpers -----------------------------------------------------
    def environmental_load(self) -> np.ndarray:
        """The current ``tau_d (n_envs, n_vessels, 3)`` [N, N, N m] at each vessel's heading."""
        t = np.repeat(self.state.t, self.n_vessels)
        return evaluate_load(self.disturbance.field, t, self.state.eta[:, 2]).reshape(self.shape)

    def current(self) -> np.ndarray:
        """NED current velocity ``(n_envs, n_vessels, 2)`` [m/s]."""
        return self.disturbance.field.current.reshape(self.n_envs, self.n_vessels, 2).copy()
