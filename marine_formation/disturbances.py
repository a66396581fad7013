"""Environmental loads (wind, waves, current) with explicit state and RNG.

A disturbance is a tuple of components, each a frozen dataclass that says how
to sample its parameters at reset and, for the stochastic ones, how they evolve.
:class:`DisturbanceProcess` binds them to a vessel model and a batch
``(n_envs, n_vessels)`` and writes the :class:`~marine_formation.dynamics.LoadField`
that the compiled dynamics evaluate at every Runge-Kutta stage.

Randomness comes only from the ``numpy.random.Generator`` passed in, one per
env, so an env seeded alike reproduces its loads exactly whether it runs alone
or inside a batch. Magnitudes are fractions of ``model.disturbance_scale``
[N, N, N m] and speeds scale with ``model.speed_scale`` (Froude), so one
description fits a ship and a model ship.

Components (ranges are sampled uniformly, per env and vessel, at reset):

=====================  ==================================================================
``PaperLoad``          eq. 35 of the paper: ``s * [0.05 sin(pi t/100) + 0.02, 0.03 sin(pi t/100),
                       0.01 sin(pi t/100) + 0.01]`` (body frame), amplitude factor and phase
                       optionally randomised.
``BiasLoad``           earth-fixed slowly varying load (wind, wave drift): first-order
                       Gauss-Markov ``b_dot = -(b - b0)/T + w`` (Fossen's bias model),
                       rotated into the body frame; mean magnitude and direction random.
``WaveLoad``           sum of sinusoids with random frequencies and phases (body frame).
``OceanCurrent``       NED current, constant or Gauss-Markov in speed and direction; acts
                       through the relative velocity in the dynamics.
=====================  ==================================================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numba import njit

from .dynamics import LoadField
from .params import VesselModel


def _check_range(owner: str, name: str, value, low=-math.inf, high=math.inf) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in value)
    except (TypeError, ValueError):
        raise ValueError(f"{owner}.{name} must be a (low, high) pair, got {value!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and low <= lo <= hi <= high):
        raise ValueError(f"{owner}.{name} must satisfy {low} <= low <= high <= {high}, got {value!r}")
    return lo, hi


def _check_positive(owner: str, name: str, value) -> float:
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{owner}.{name} must be a finite positive number, got {value!r}")
    return value


@njit(cache=True, nogil=True)
def _relax(value, mean, a, gain, noise):
    """One exact step of a first-order Gauss-Markov process, in place, per env ``e``:
    ``value = mean + (value - mean) a[e] + gain noise`` with ``a = exp(-dt/T)`` and
    ``gain = std sqrt(1 - a^2)`` (arrays ``(E, V, k)``, ``a (E, 1, 1)``)."""
    for e in range(value.shape[0]):
        ae = a[e, 0, 0]
        for i in range(value.shape[1]):
            for j in range(value.shape[2]):
                value[e, i, j] = (value[e, i, j] - mean[e, i, j]) * ae + mean[e, i, j] + gain[e, i, j] * noise[e, i, j]


class Component:
    """Interface of a disturbance component (see module doc)."""

    n_sinusoids: int = 0
    noise_dim: int = 0  # standard normals per vessel per step
    fields: tuple[str, ...] = ()  # the LoadField entries it writes

    @property
    def stochastic(self) -> bool:
        """Whether ``advance`` changes anything."""
        return False

    def allocate(self, n_envs: int, n_vessels: int) -> dict[str, np.ndarray]:
        return {}

    def sample(self, state, env: int, rng: np.random.Generator, model: VesselModel) -> None:
        raise NotImplementedError

    def advance(self, state, dt: float, noise: np.ndarray) -> None:
        """Evolve stochastic parts over ``dt`` with standard normals ``noise (E, V, noise_dim)``."""

    def contribute(self, state, field: dict[str, np.ndarray], k0: int) -> None:
        raise NotImplementedError


_PAPER_AMP = np.array([0.05, 0.03, 0.01])
_PAPER_CONST = np.array([0.02, 0.0, 0.01])
_PAPER_OMEGA = math.pi / 100.0


@dataclass(frozen=True)
class PaperLoad(Component):
    """Eq. 35 of the paper, scaled by ``model.disturbance_scale`` (1e6 for a supply vessel).

    ``amplitude_range``: factor on the whole load, sampled per vessel (default exact).
    ``random_phase``: add a phase in [0, 2 pi) per vessel (default off: exact eq. 35).
    """

    amplitude_range: tuple[float, float] = (1.0, 1.0)
    random_phase: bool = False

    n_sinusoids = 1
    fields = ("body_const", "amp", "omega", "phase")

    def __post_init__(self):
        object.__setattr__(self, "amplitude_range", _check_range("PaperLoad", "amplitude_range", self.amplitude_range, 0.0))

    def allocate(self, n_envs, n_vessels):
        return {"gain": np.ones((n_envs, n_vessels, 3)), "phase": np.zeros((n_envs, n_vessels))}

    def sample(self, state, env, rng, model):
        n = state["phase"].shape[1]
        factor = rng.uniform(*self.amplitude_range, size=(n, 1))
        state["gain"][env] = factor * model.disturbance_scale
        state["phase"][env] = rng.uniform(0.0, 2 * math.pi, size=n) if self.random_phase else 0.0

    def contribute(self, state, field, k0):
        field["body_const"] += state["gain"] * _PAPER_CONST
        field["amp"][:, :, k0] = state["gain"] * _PAPER_AMP
        field["omega"][:, :, k0] = _PAPER_OMEGA
        field["phase"][:, :, k0] = state["phase"][..., None]


@dataclass(frozen=True)
class BiasLoad(Component):
    """Earth-fixed slowly varying load, first-order Gauss-Markov (Fossen's bias model).

    ``mean_range``: magnitude of the mean horizontal force, fraction of the model's
    force scale; its direction is uniform in NED. The mean yaw moment is
    ``mean_moment_range`` times the moment scale, sign random.
    ``sigma``: stationary standard deviation of each channel, fraction of the scale.
    ``time_constant``: correlation time [s] at full scale (Froude-scaled).
    """

    mean_range: tuple[float, float] = (0.0, 0.05)
    mean_moment_range: tuple[float, float] = (0.0, 0.01)
    sigma: float = 0.01
    time_constant: float = 300.0

    noise_dim = 3
    fields = ("ned_bias",)

    @property
    def stochastic(self) -> bool:
        return self.sigma > 0

    def __post_init__(self):
        object.__setattr__(self, "mean_range", _check_range("BiasLoad", "mean_range", self.mean_range, 0.0))
        object.__setattr__(self, "mean_moment_range", _check_range("BiasLoad", "mean_moment_range", self.mean_moment_range, 0.0))
        if not (np.isfinite(self.sigma) and self.sigma >= 0):
            raise ValueError(f"BiasLoad.sigma must be a finite number >= 0, got {self.sigma!r}")
        _check_positive("BiasLoad", "time_constant", self.time_constant)

    def allocate(self, n_envs, n_vessels):
        z = np.zeros((n_envs, n_vessels, 3))
        return {"mean": z, "value": z.copy(), "std": z.copy(), "T": np.full((n_envs, 1, 1), self.time_constant)}

    def sample(self, state, env, rng, model):
        n = state["mean"].shape[1]
        scale = model.disturbance_scale
        mag = rng.uniform(*self.mean_range, size=n) * scale[0]
        angle = rng.uniform(-math.pi, math.pi, size=n)
        moment = rng.uniform(*self.mean_moment_range, size=n) * scale[2] * rng.choice([-1.0, 1.0], size=n)
        mean = np.stack([mag * np.cos(angle), mag * np.sin(angle), moment], axis=-1)
        std = self.sigma * scale
        state["mean"][env] = mean
        state["std"][env] = std
        state["value"][env] = mean + std * rng.standard_normal((n, 3))
        state["T"][env] = self.time_constant * model.speed_scale
        state.pop("dt", None)  # the discretisation cache follows T and std

    def advance(self, state, dt, noise):
        # exact discretisation: b <- b0 + (b - b0) a + std sqrt(1 - a^2) w, a = exp(-dt / T)
        if state.get("dt") != dt:
            a = np.exp(-dt / state["T"])
            state["a"], state["gain"], state["dt"] = a, state["std"] * np.sqrt(1 - a * a), dt
        _relax(state["value"], state["mean"], state["a"], state["gain"], noise)

    def contribute(self, state, field, k0):
        field["ned_bias"] += state["value"]


@dataclass(frozen=True)
class WaveLoad(Component):
    """Wave-like load: ``n_components`` sinusoids per channel, body frame.

    ``amplitude``: amplitude of the sum (each component gets ``amplitude / sqrt(n)``),
    fraction of the model's scale. ``period_range`` [s] at full scale (Froude-scaled);
    frequencies and per-channel phases are random.
    """

    n_components: int = 4
    amplitude: float = 0.02
    period_range: tuple[float, float] = (6.0, 14.0)

    fields = ("amp", "omega", "phase")

    def __post_init__(self):
        if int(self.n_components) != self.n_components or self.n_components < 1:
            raise ValueError(f"WaveLoad.n_components must be a positive integer, got {self.n_components!r}")
        if not (np.isfinite(self.amplitude) and self.amplitude >= 0):
            raise ValueError(f"WaveLoad.amplitude must be a finite number >= 0, got {self.amplitude!r}")
        object.__setattr__(self, "period_range", _check_range("WaveLoad", "period_range", self.period_range, 1e-6))

    @property
    def n_sinusoids(self) -> int:  # type: ignore[override]
        return int(self.n_components)

    def allocate(self, n_envs, n_vessels):
        k = self.n_sinusoids
        return {"amp": np.zeros((n_envs, n_vessels, k, 3)), "omega": np.zeros((n_envs, n_vessels, k)),
                "phase": np.zeros((n_envs, n_vessels, k, 3))}

    def sample(self, state, env, rng, model):
        n, k = state["omega"].shape[1:]
        tscale = math.sqrt(model.froude_scale)
        periods = rng.uniform(*self.period_range, size=(n, k)) / tscale
        state["omega"][env] = 2 * math.pi / periods
        state["amp"][env] = self.amplitude / math.sqrt(k) * model.disturbance_scale
        state["phase"][env] = rng.uniform(0.0, 2 * math.pi, size=(n, k, 3))

    def contribute(self, state, field, k0):
        k = self.n_sinusoids
        field["amp"][:, :, k0:k0 + k] = state["amp"]
        field["omega"][:, :, k0:k0 + k] = state["omega"]
        field["phase"][:, :, k0:k0 + k] = state["phase"]


@dataclass(frozen=True)
class OceanCurrent(Component):
    """NED ocean current, shared by the vessels of one env.

    ``speed_range`` [m/s] at full scale (Froude-scaled) and ``direction_range``
    [rad, direction the current flows towards, from north] are sampled at reset.
    With ``time_constant`` set, speed and direction then vary as first-order
    Gauss-Markov processes with stationary deviations ``speed_sigma`` [m/s] and
    ``direction_sigma`` [rad]; otherwise the current is constant.
    """

    speed_range: tuple[float, float] = (0.0, 0.3)
    direction_range: tuple[float, float] = (-math.pi, math.pi)
    time_constant: float | None = None
    speed_sigma: float = 0.05
    direction_sigma: float = 0.2

    noise_dim = 2
    fields = ("current",)

    @property
    def stochastic(self) -> bool:
        return self.time_constant is not None

    def __post_init__(self):
        object.__setattr__(self, "speed_range", _check_range("OceanCurrent", "speed_range", self.speed_range, 0.0))
        object.__setattr__(self, "direction_range", _check_range("OceanCurrent", "direction_range", self.direction_range))
        if self.time_constant is not None:
            _check_positive("OceanCurrent", "time_constant", self.time_constant)
        for name in ("speed_sigma", "direction_sigma"):
            if not (np.isfinite(getattr(self, name)) and getattr(self, name) >= 0):
                raise ValueError(f"OceanCurrent.{name} must be a finite number >= 0, got {getattr(self, name)!r}")

    def allocate(self, n_envs, n_vessels):
        z = np.zeros((n_envs, 1, 2))
        return {"mean": z, "value": z.copy(), "sigma": z.copy(), "T": np.ones((n_envs, 1, 1)),
                "scale": np.ones((n_envs, 1, 1))}

    def sample(self, state, env, rng, model):
        speed = rng.uniform(*self.speed_range)
        direction = rng.uniform(*self.direction_range)
        state["mean"][env] = (speed, direction)
        state["value"][env] = (speed, direction)
        state["sigma"][env] = (self.speed_sigma, self.direction_sigma)
        state["scale"][env] = model.speed_scale
        state["T"][env] = (self.time_constant or 1.0) * model.speed_scale

    def advance(self, state, dt, noise):
        a = np.exp(-dt / state["T"])
        _relax(state["value"], state["mean"], a, state["sigma"] * np.sqrt(1 - a * a), np.ascontiguousarray(noise[:, :1, :]))
        np.abs(state["value"][..., 0], out=state["value"][..., 0])  # a speed stays a speed

    def contribute(self, state, field, k0):
        speed = state["value"][..., 0] * state["scale"][..., 0]
        direction = state["value"][..., 1]
        field["current"][..., 0] += speed * np.cos(direction)
        field["current"][..., 1] += speed * np.sin(direction)


def paper_disturbance() -> tuple[Component, ...]:
    """Exactly eq. 35 of the paper."""
    return (PaperLoad(),)


def default_disturbance() -> tuple[Component, ...]:
    """The environments' default: eq. 35 with random amplitude (0.5-1.5) and phase,
    a slowly varying earth-fixed bias, and a constant current up to 0.2 m/s (full scale)."""
    return (
        PaperLoad(amplitude_range=(0.5, 1.5), random_phase=True),
        BiasLoad(),
        OceanCurrent(speed_range=(0.0, 0.2)),
    )


DISTURBANCE_PRESETS = {"none": lambda: (), "paper": paper_disturbance, "default": default_disturbance}


def as_components(spec) -> tuple[Component, ...]:
    """Normalise ``None``, a preset name, a component, or a sequence of components."""
    if spec is None:
        return ()
    if isinstance(spec, str):
        if spec not in DISTURBANCE_PRESETS:
            raise ValueError(f"unknown disturbance preset {spec!r}; choose one of {sorted(DISTURBANCE_PRESETS)}")
        return DISTURBANCE_PRESETS[spec]()
    if isinstance(spec, Component):
        return (spec,)
    components = tuple(spec)
    for c in components:
        if not isinstance(c, Component):
            raise ValueError(f"disturbance components must be PaperLoad, BiasLoad, WaveLoad or OceanCurrent, got {c!r}")
    return components


class DisturbanceProcess:
    """The state of a disturbance for a batch ``(n_envs, n_vessels)``.

    ``field`` is the flat :class:`LoadField` (rows ``env * n_vessels + vessel``)
    handed to the dynamics kernels.
    """

    def __init__(self, spec, model: VesselModel, n_envs: int, n_vessels: int):
        self.components = as_components(spec)
        self.model = model
        self.n_envs, self.n_vessels = n_envs, n_vessels
        self.n_sinusoids = sum(c.n_sinusoids for c in self.components)
        self.noise_dim = sum(c.noise_dim for c in self.components)
        self.stochastic = any(c.stochastic for c in self.components)
        self._stochastic_fields = tuple({f for c in self.components if c.stochastic for f in c.fields})
        self._states = [c.allocate(n_envs, n_vessels) for c in self.components]
        offsets = np.cumsum([0] + [c.n_sinusoids for c in self.components])
        self._writers = list(zip(self.components, self._states, offsets[:-1].tolist()))
        E, V, K = n_envs, n_vessels, self.n_sinusoids
        self._grid = {
            "body_const": np.zeros((E, V, 3)), "amp": np.zeros((E, V, K, 3)), "omega": np.zeros((E, V, K)),
            "phase": np.zeros((E, V, K, 3)), "ned_bias": np.zeros((E, V, 3)), "current": np.zeros((E, V, 2)),
        }
        g = self._grid
        self.field = LoadField(*(g[k].reshape((E * V,) + g[k].shape[2:]) for k in LoadField._fields))

    def sample(self, env: int | Sequence[int], rng: np.random.Generator | Sequence[np.random.Generator]) -> None:
        """Draw new parameters for env ``env`` (or each of several envs, one generator each)."""
        envs, rngs = ([env], [rng]) if np.ndim(env) == 0 else (env, rng)
        for e, g in zip(envs, rngs):
            for c, s in zip(self.components, self._states):
                c.sample(s, int(e), g, self.model)
        self._rebuild()  # once for all the envs: a batch reset costs one pass, not one per env

    def advance(self, dt: float, noise: np.ndarray | None) -> None:
        """Evolve the stochastic parts by ``dt`` [s]; ``noise (E, V, noise_dim)`` standard normals."""
        if not self.stochastic:
            return
        j = 0
        for c, s in zip(self.components, self._states):
            if c.stochastic:
                c.advance(s, dt, noise[..., j:j + c.noise_dim])
            j += c.noise_dim
        self._rebuild(self._stochastic_fields)

    def _rebuild(self, names=None) -> None:
        """Rewrite the field entries ``names`` (default all) from every component that writes them."""
        names = tuple(self._grid) if names is None else names
        for name in names:
            self._grid[name][...] = 0.0
        for c, s, k0 in self._writers:
            if any(f in names for f in c.fields):
                c.contribute(s, self._grid, k0)


class NoiseBlocks:
    """Per-env standard normals drawn in blocks, so a batch costs no Python loop per step.

    Row ``i`` comes only from ``rngs[i]`` and is drawn at the same step counts
    whatever the batch size, so an env alone and the same env in a batch see
    the same numbers.
    """

    def __init__(self, n_envs: int, shape: tuple[int, ...], block: int = 64):
        self.shape, self.block = tuple(shape), block
        self._buf = np.zeros((n_envs, block) + self.shape)
        self._pos = np.full(n_envs, block)
        self._rows = np.arange(n_envs)

    def reset(self, env: int) -> None:
        self._pos[env] = self.block

    def take(self, rngs: Sequence[np.random.Generator], envs: np.ndarray | None = None) -> np.ndarray:
        """The next normals of each env in ``envs`` (default all); other rows are zero and keep their place."""
        pos = self._pos
        if envs is None and pos.max() < self.block:
            out = self._buf[self._rows, pos]
            pos += 1
            return out
        rows = self._rows if envs is None else np.asarray(envs, dtype=np.int64)
        for i in rows[pos[rows] >= self.block]:
            self._buf[i] = rngs[i].standard_normal((self.block,) + self.shape)
            pos[i] = 0
        if envs is None:
            out = self._buf[rows, pos]
        else:
            out = np.zeros((len(pos),) + self.shape)
            out[rows] = self._buf[rows, pos[rows]]
        pos[rows] += 1
        return out
