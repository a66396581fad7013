"""Environmental loads (wind, waves, current) with explicit state and RNG.

A disturbance is a tuple of components, each a frozen dataclass that says how
to sample its parameters at reset. :class:`DisturbanceProcess` binds them to a
vessel model and a batch ``(n_envs, n_vessels)`` and owns the loads stage of the
closed loop: the :class:`~marine_formation.dynamics.LoadField` that the compiled
dynamics evaluate at every Runge-Kutta stage, and the Gauss-Markov channels
(bias, varying current) whose exact update and field write are compiled
(:func:`advance_loads_env`).

Randomness comes only from the ``numpy.random.Generator`` passed in, one per
env, so an env seeded alike reproduces its loads exactly whether it runs alone
or inside a batch. Magnitudes are fractions of ``model.disturbance_scale``
[N, N, N m] and speeds scale with ``model.speed_scale`` (Froude), so one
description fits a ship and a model ship.

Components (ranges are sampled uniformly, per env and vessel, at reset):

| component | load |
|---|---|
| ``PaperLoad`` | eq. 35 of the paper: ``s * [0.05 sin(pi t/100) + 0.02, 0.03 sin(pi t/100), 0.01 sin(pi t/100) + 0.01]`` (body frame), amplitude factor and phase optionally randomised |
| ``BiasLoad`` | earth-fixed slowly varying load (wind, wave drift): first-order Gauss-Markov ``b_dot = -(b - b0)/T + w`` (Fossen's bias model), rotated into the body frame; mean magnitude and direction random |
| ``WaveLoad`` | sum of sinusoids with random frequencies and phases (body frame) |
| ``OceanCurrent`` | NED current, constant or Gauss-Markov in speed and direction (the speed kept in its range); acts through the relative velocity in the dynamics |
| ``Sea`` | a wave field of significant height ``Hs`` and peak period ``Tp`` travelling towards a random direction: first-order wave-frequency forces of a slender hull following the water (ITTC spectrum), and the mean wave drift at the encounter angle, slowly varying (Gauss-Markov gain); docs/scenarios.md |
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, Sequence

import numpy as np

from . import _checks
from ._jit import JIT, INNER, njit
from .dynamics import (DRIFT_GAIN, DRIFT_N, DRIFT_X, DRIFT_Y, WAVE_COLUMNS, WAVE_COS, WAVE_SIN, WAVE_Z, WF_N, WF_X, WF_Y,
                       LoadField)
from .params import VesselModel

# Kinds of Gauss-Markov channel: what a channel's value adds to the load field.
BIAS_N, BIAS_E, BIAS_YAW, CURRENT_SPEED, CURRENT_DIRECTION, WAVE_DRIFT = range(6)

RHO_WATER = 1025.0  # kg/m^3, sea water
GRAVITY = 9.81  # m/s^2


class GaussMarkov(NamedTuple):
    """First-order Gauss-Markov channels, ``(N, G)`` rows ``env * n_vessels + vessel``:
    ``value``, stationary ``mean`` and ``std``, time constant ``T`` [s] (``inf``: constant), the range
    ``low, high`` a channel is reflected into, and ``kinds (G,)``.

    Over ``dt`` each channel takes the exact step ``x <- m + (x - m) a + std sqrt(1 - a^2) w``,
    ``a = exp(-dt / T)``, ``w`` a standard normal, then is reflected into ``[low, high]``; current channels use the
    env's first vessel's normal, so the vessels of one env share one current.
    """

    value: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    T: np.ndarray
    low: np.ndarray
    high: np.ndarray
    kinds: np.ndarray


@njit(**INNER)
def write_field_env(e, n_vessels, gm, field):
    """Write the Gauss-Markov channels of env ``e`` into the field's ``ned_bias`` and ``current``."""
    value, kinds = gm[0], gm[6]
    ned_bias, current, waves = field[4], field[5], field[6]
    for v in range(n_vessels):
        i = e * n_vessels + v
        bn = be = bm = cn = ce = 0.0
        for g in range(kinds.shape[0]):
            k = kinds[g]
            x = value[i, g]
            if k == BIAS_N:
                bn += x
            elif k == BIAS_E:
                be += x
            elif k == BIAS_YAW:
                bm += x
            elif k == CURRENT_SPEED:
                cn += x * math.cos(value[i, g + 1])
                ce += x * math.sin(value[i, g + 1])
            elif k == WAVE_DRIFT:
                waves[i, DRIFT_GAIN] = x
        ned_bias[i, 0], ned_bias[i, 1], ned_bias[i, 2] = bn, be, bm
        current[i, 0], current[i, 1] = cn, ce


@njit(**INNER)
def advance_loads_env(e, n_vessels, dt, normals, gm, field):
    """The loads stage of env ``e`` over ``dt`` seconds: every Gauss-Markov channel takes its exact step with
    ``normals[e] (n_vessels, G)``, reflected into its range, then the field is rewritten."""
    value, mean, std, T, low, high, kinds = gm
    for v in range(n_vessels):
        i = e * n_vessels + v
        for g in range(kinds.shape[0]):
            if std[i, g] == 0.0 and value[i, g] == mean[i, g]:
                continue  # a constant channel (a constant current, a noise-free bias at its mean)
            a = math.exp(-dt / T[i, g])
            k = kinds[g]
            w = normals[e, 0 if (k == CURRENT_SPEED or k == CURRENT_DIRECTION) else v, g]
            x = mean[i, g] + (value[i, g] - mean[i, g]) * a + std[i, g] * math.sqrt(1.0 - a * a) * w
            value[i, g] = reflect(x, low[i, g], high[i, g])
    write_field_env(e, n_vessels, gm, field)


@njit(**INNER)
def reflect(x, low, high):
    """``x`` reflected at the walls of ``[low, high]`` (either may be infinite) until inside."""
    for _ in range(64):
        if x < low:
            x = 2.0 * low - x
        elif x > high:
            x = 2.0 * high - x
        else:
            return x
    return min(max(x, low), high)


@njit(**JIT)
def _advance_all(n_envs, n_vessels, dt, normals, gm, field):
    for e in range(n_envs):
        advance_loads_env(e, n_vessels, dt, normals, gm, field)


@njit(**JIT)
def _write_all(envs, n_vessels, gm, field):
    for e in envs:
        write_field_env(e, n_vessels, gm, field)


def load_scale(model: VesselModel, moment_arm: float | None) -> np.ndarray:
    """``[force, force, moment]`` scale of a load: the model's ``disturbance_scale``, with the moment
    ``force * moment_arm * L`` when ``moment_arm`` is set (a load's centre of effort off midship)."""
    scale = np.array(model.disturbance_scale, dtype=np.float64)
    if moment_arm is not None:
        scale[2] = scale[0] * moment_arm * model.length
    return scale


class Component:
    """Interface of a disturbance component (see module doc).

    A component writes time-only parts of the field (``contribute``) and/or owns Gauss-Markov
    channels of the kinds ``gm_kinds``, whose parameters it draws in ``sample``.
    """

    n_sinusoids: int = 0
    n_waves: int = 0  # components of a Sea's wave field
    gm_kinds: tuple[int, ...] = ()

    @property
    def stochastic(self) -> bool:
        """Whether its Gauss-Markov channels have noise."""
        return False

    def allocate(self, n_envs: int, n_vessels: int) -> dict[str, np.ndarray]:
        return {}

    def sample(self, state, env: int, rng: np.random.Generator, model: VesselModel, gm: GaussMarkov) -> None:
        """Draw env ``env``'s parameters; ``gm`` holds this component's channels, ``(n_vessels, k)`` each."""
        raise NotImplementedError

    def contribute(self, state, field: dict[str, np.ndarray], k0: int) -> None:
        """Add the time-only parts to the field grids ``(n_envs, n_vessels, ...)``; sinusoids from ``k0``."""


_PAPER_AMP = np.array([0.05, 0.03, 0.01])
_PAPER_CONST = np.array([0.02, 0.0, 0.01])
_PAPER_OMEGA = math.pi / 100.0


@dataclass(frozen=True)
class PaperLoad(Component):
    """Eq. 35 of the paper, scaled by ``model.disturbance_scale`` (1e6 for a supply vessel).

    ``amplitude_range``: factor on the whole load, sampled per vessel (default exact).
    ``random_phase``: add a phase in [0, 2 pi) per vessel (default off: exact eq. 35).
    ``moment_arm``: None (the yaw channel on the paper's 1e6 N m scale, exact eq. 35) or a fraction of
    the hull length, as :class:`BiasLoad`'s: the yaw moment of the load's force on that lever.
    """

    amplitude_range: tuple[float, float] = (1.0, 1.0)
    random_phase: bool = False
    moment_arm: float | None = None

    n_sinusoids = 1

    def __post_init__(self):
        object.__setattr__(self, "amplitude_range",
                           _checks.value_range("PaperLoad", "amplitude_range", self.amplitude_range, 0.0))
        _checks.boolean("PaperLoad.random_phase", self.random_phase)
        _checks.positive("PaperLoad.moment_arm", self.moment_arm, allow_none=True)

    def sample(self, state, env, rng, model, gm):
        n = state["phase"].shape[1]
        factor = rng.uniform(*self.amplitude_range, size=(n, 1))
        state["gain"][env] = factor * load_scale(model, self.moment_arm)
        state["phase"][env] = rng.uniform(0.0, 2 * math.pi, size=n) if self.random_phase else 0.0
        state["omega"][env] = _PAPER_OMEGA * math.sqrt(model.froude_scale)  # 200 s at full scale (Froude)

    def allocate(self, n_envs, n_vessels):
        return {"gain": np.ones((n_envs, n_vessels, 3)), "phase": np.zeros((n_envs, n_vessels)),
                "omega": np.full((n_envs, n_vessels), _PAPER_OMEGA)}

    def contribute(self, state, field, k0):
        field["body_const"] += state["gain"] * _PAPER_CONST
        field["amp"][:, :, k0] = state["gain"] * _PAPER_AMP
        field["omega"][:, :, k0] = state["omega"]
        field["phase"][:, :, k0] = state["phase"][..., None]


@dataclass(frozen=True)
class BiasLoad(Component):
    """Earth-fixed slowly varying load, first-order Gauss-Markov (Fossen's bias model).

    ``mean_range``: magnitude of the mean horizontal force, fraction of the model's
    force scale; its direction is uniform in NED. The mean yaw moment is
    ``mean_moment_range`` times the moment scale, sign random.
    ``sigma``: stationary standard deviation of each channel, fraction of the scale.
    ``time_constant``: correlation time [s] at full scale (Froude-scaled).
    ``moment_arm``: None (the moment scale is ``disturbance_scale[2]``, the paper's 1e6 N m) or a
    fraction of the hull length: the moment scale is then the force scale times ``moment_arm * L``.
    ``per_vessel``: False (one mean per env: the fleet's vessels, a few hulls apart, meet one wind; their gusts,
    the Gauss-Markov variation, are each vessel's own), True (each vessel draws its own mean: env v4 and earlier),
    or None (the env's ``wind`` option decides; False elsewhere).
    """

    mean_range: tuple[float, float] = (0.0, 0.05)
    mean_moment_range: tuple[float, float] = (0.0, 0.01)
    sigma: float = 0.01
    time_constant: float = 300.0
    moment_arm: float | None = None
    per_vessel: bool | None = None

    gm_kinds = (BIAS_N, BIAS_E, BIAS_YAW)

    @property
    def stochastic(self) -> bool:
        return self.sigma > 0

    def __post_init__(self):
        object.__setattr__(self, "mean_range", _checks.value_range("BiasLoad", "mean_range", self.mean_range, 0.0))
        object.__setattr__(self, "mean_moment_range",
                           _checks.value_range("BiasLoad", "mean_moment_range", self.mean_moment_range, 0.0))
        _checks.number("BiasLoad.sigma", self.sigma, 0.0)
        _checks.positive("BiasLoad.time_constant", self.time_constant)
        _checks.positive("BiasLoad.moment_arm", self.moment_arm, allow_none=True)
        if self.per_vessel not in (None, True, False):
            raise ValueError(f"BiasLoad.per_vessel must be True, False or None, got {self.per_vessel!r}")

    def sample(self, state, env, rng, model, gm):
        n = gm.value.shape[0]
        scale = load_scale(model, self.moment_arm)
        k = n if self.per_vessel else 1  # the means drawn: one per vessel, or one for the env's fleet
        mag = rng.uniform(*self.mean_range, size=k) * scale[0]
        angle = rng.uniform(-math.pi, math.pi, size=k)
        moment = rng.uniform(*self.mean_moment_range, size=k) * scale[2] * rng.choice([-1.0, 1.0], size=k)
        mean = np.broadcast_to(np.stack([mag * np.cos(angle), mag * np.sin(angle), moment], axis=-1), (n, 3))
        std = self.sigma * scale
        gm.mean[:] = mean
        gm.std[:] = std
        gm.value[:] = mean + std * rng.standard_normal((n, 3))
        gm.T[:] = self.time_constant * model.speed_scale


@dataclass(frozen=True)
class WaveLoad(Component):
    """Wave-like load: ``n_components`` sinusoids per channel, body frame.

    ``amplitude``: amplitude of the sum (each component gets ``amplitude / sqrt(n)``),
    fraction of the model's scale. ``period_range`` [s] at full scale (Froude-scaled);
    frequencies and per-channel phases are random. ``moment_arm``: as :class:`BiasLoad`'s.
    """

    n_components: int = 4
    amplitude: float = 0.02
    period_range: tuple[float, float] = (6.0, 14.0)
    moment_arm: float | None = None

    def __post_init__(self):
        _checks.integer("WaveLoad.n_components", self.n_components, 1)
        _checks.number("WaveLoad.amplitude", self.amplitude, 0.0)
        object.__setattr__(self, "period_range",
                           _checks.value_range("WaveLoad", "period_range", self.period_range, 1e-6))
        _checks.positive("WaveLoad.moment_arm", self.moment_arm, allow_none=True)

    @property
    def n_sinusoids(self) -> int:  # type: ignore[override]
        return int(self.n_components)

    def allocate(self, n_envs, n_vessels):
        k = self.n_sinusoids
        return {"amp": np.zeros((n_envs, n_vessels, k, 3)), "omega": np.zeros((n_envs, n_vessels, k)),
                "phase": np.zeros((n_envs, n_vessels, k, 3))}

    def sample(self, state, env, rng, model, gm):
        n, k = state["omega"].shape[1:]
        tscale = math.sqrt(model.froude_scale)
        periods = rng.uniform(*self.period_range, size=(n, k)) / tscale
        state["omega"][env] = 2 * math.pi / periods
        state["amp"][env] = self.amplitude / math.sqrt(k) * load_scale(model, self.moment_arm)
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
    ``direction_sigma`` [rad], the speed reflected into ``speed_bounds`` [m/s]; otherwise the current is constant.
    """

    speed_range: tuple[float, float] = (0.0, 0.3)
    direction_range: tuple[float, float] = (-math.pi, math.pi)
    time_constant: float | None = None
    speed_sigma: float = 0.05
    direction_sigma: float = 0.2
    speed_bounds: tuple[float, float] = (0.0, math.inf)

    gm_kinds = (CURRENT_SPEED, CURRENT_DIRECTION)

    @property
    def stochastic(self) -> bool:
        return self.time_constant is not None

    def __post_init__(self):
        object.__setattr__(self, "speed_range", _checks.value_range("OceanCurrent", "speed_range", self.speed_range, 0.0))
        object.__setattr__(self, "direction_range",
                           _checks.value_range("OceanCurrent", "direction_range", self.direction_range))
        _checks.positive("OceanCurrent.time_constant", self.time_constant, allow_none=True)
        _checks.number("OceanCurrent.speed_sigma", self.speed_sigma, 0.0)
        _checks.number("OceanCurrent.direction_sigma", self.direction_sigma, 0.0)
        lo, hi = _checks.value_range("OceanCurrent", "speed_bounds", self.speed_bounds, 0.0, allow_inf=True)
        if not lo <= self.speed_range[0] <= self.speed_range[1] <= hi:
            raise ValueError(f"OceanCurrent.speed_range {self.speed_range} must lie inside speed_bounds {(lo, hi)}")
        object.__setattr__(self, "speed_bounds", (lo, hi))

    def sample(self, state, env, rng, model, gm):
        speed = rng.uniform(*self.speed_range) * model.speed_scale
        direction = rng.uniform(*self.direction_range)
        gm.mean[:] = gm.value[:] = (speed, direction)
        gm.low[:, 0], gm.high[:, 0] = (x * model.speed_scale for x in self.speed_bounds)  # a varying speed's walls
        if self.stochastic:
            gm.std[:] = (self.speed_sigma * model.speed_scale, self.direction_sigma)
            gm.T[:] = self.time_constant * model.speed_scale
        else:
            gm.std[:] = 0.0
            gm.T[:] = math.inf


def peak_period(significant_height: float) -> float:
    """The peak period [s] of a fully developed sea of ``Hs`` [m]: the modified Pierson-Moskowitz relation
    ``omega_p = 0.4 sqrt(g / Hs)`` (Fossen 2011, *Handbook of Marine Craft Hydrodynamics and Motion Control*,
    sec. 8.2)."""
    return 2.0 * math.pi / (0.4 * math.sqrt(GRAVITY / significant_height))


def wave_spectrum(omega, significant_height: float, peak_period_s: float):
    """The ITTC (Bretschneider) two-parameter spectrum ``S(omega)`` [m^2 s]:
    ``5/16 Hs^2 w_p^4 / w^5 exp(-5/4 (w_p / w)^4)``, whose area is ``Hs^2 / 16``."""
    w = np.asarray(omega, dtype=np.float64)
    wp = 2.0 * math.pi / peak_period_s
    return 5.0 / 16.0 * significant_height ** 2 * wp ** 4 / w ** 5 * np.exp(-1.25 * (wp / w) ** 4)


#: The band of the sea's components, multiples of the peak frequency: it holds 97 % of the spectrum's energy.
WAVE_BAND = (0.6, 2.5)


@dataclass(frozen=True)
class Sea(Component):
    """A wave field of significant height ``significant_height`` [m] and peak period ``peak_period`` [s] (full
    scale; Froude-scaled), travelling towards a direction drawn per env from ``direction_range``.

    First order: ``n_components`` frequencies, one per equal slice of :data:`WAVE_BAND` times the peak frequency
    (drawn inside it per vessel, phases uniform), amplitudes ``sqrt(2 S(w) dw)`` of :func:`wave_spectrum`; the
    force is that of a slender hull following the water's surface acceleration (long-wave limit, added mass
    included in ``M``), averaged over its length at the peak wavenumber (:func:`~marine_formation.dynamics.wave_load`):
    in beam seas the hull moves with the water, a sway of significant amplitude ``Hs / 2``.
    Mean drift: beam-on ``C rho g Hs^2 / 16 L`` (sway), ``C rho g Hs^2 / 16 B`` head-on (surge), ``C`` drawn
    from ``drift_coefficient`` per env, and a yaw moment of the sway drift on the :data:`MOMENT_ARM` lever, at the
    encounter angle; its gain varies slowly (wave groups): Gauss-Markov, mean 1, deviation ``drift_sigma``,
    ``drift_time_constant`` [s], kept >= 0. Docs/scenarios.md gives the sources and the measured motion.
    """

    significant_height: float = 4.0
    peak_period: float | None = None  # s; default the fully developed sea's (peak_period(Hs))
    n_components: int = 12
    drift_coefficient: tuple[float, float] = (0.3, 0.6)
    drift_sigma: float = 0.5
    drift_time_constant: float = 60.0
    direction_range: tuple[float, float] = (-math.pi, math.pi)

    gm_kinds = (WAVE_DRIFT,)

    def __post_init__(self):
        _checks.positive("Sea.significant_height", self.significant_height, maximum=20.0)
        if self.peak_period is None:
            object.__setattr__(self, "peak_period", peak_period(self.significant_height))
        _checks.positive("Sea.peak_period", self.peak_period, maximum=30.0)
        _checks.integer("Sea.n_components", self.n_components, 1, 256)
        object.__setattr__(self, "drift_coefficient",
                           _checks.value_range("Sea", "drift_coefficient", self.drift_coefficient, 0.0))
        _checks.number("Sea.drift_sigma", self.drift_sigma, 0.0)
        _checks.positive("Sea.drift_time_constant", self.drift_time_constant)
        object.__setattr__(self, "direction_range",
                           _checks.value_range("Sea", "direction_range", self.direction_range))

    @property
    def n_waves(self) -> int:  # type: ignore[override]
        return int(self.n_components)

    @property
    def stochastic(self) -> bool:
        return self.drift_sigma > 0

    def allocate(self, n_envs, n_vessels):
        k = self.n_waves
        return {"waves": np.zeros((n_envs, n_vessels, WAVE_COLUMNS)), "amp": np.zeros((n_envs, n_vessels, k)),
                "omega": np.zeros((n_envs, n_vessels, k)), "phase": np.zeros((n_envs, n_vessels, k))}

    def sample(self, state, env, rng, model, gm):
        n, k = state["omega"].shape[1:]
        lam = model.froude_scale
        hs, tp = self.significant_height / lam, self.peak_period / math.sqrt(lam)
        wp = 2.0 * math.pi / tp
        edges = np.linspace(*WAVE_BAND, k + 1) * wp
        width = np.diff(edges)
        omega = edges[:-1] + rng.uniform(size=(n, k)) * width
        zeta = np.sqrt(2.0 * wave_spectrum(omega, hs, tp) * width)
        state["omega"][env] = omega
        state["amp"][env] = omega ** 2 * zeta  # the surface particles' acceleration amplitude [m/s^2]
        state["phase"][env] = rng.uniform(0.0, 2.0 * math.pi, size=(n, k))
        chi = rng.uniform(*self.direction_range)
        drift = rng.uniform(*self.drift_coefficient) * RHO_WATER * GRAVITY * hs ** 2 / 16.0  # N/m
        w = state["waves"][env]
        w[:, WAVE_COS], w[:, WAVE_SIN], w[:, WAVE_Z] = math.cos(chi), math.sin(chi), wp ** 2 / GRAVITY * model.length / 2
        w[:, WF_X], w[:, WF_Y], w[:, WF_N] = model.M[0, 0], model.M[1, 1], model.M[1, 1] * model.length / 2
        w[:, DRIFT_X], w[:, DRIFT_Y] = drift * model.beam, drift * model.length
        w[:, DRIFT_N] = MOMENT_ARM * model.length * drift * model.length
        gm.mean[:], gm.std[:], gm.low[:], gm.high[:] = 1.0, self.drift_sigma, 0.0, math.inf
        gm.T[:] = self.drift_time_constant * model.speed_scale
        gm.value[:] = np.abs(1.0 + self.drift_sigma * rng.standard_normal((n, 1)))

    def contribute(self, state, field, k0):
        field["waves"][..., :DRIFT_GAIN] = state["waves"][..., :DRIFT_GAIN]  # the gain: its Gauss-Markov channel
        field["wave_amp"][...] = state["amp"]
        field["wave_omega"][...] = state["omega"]
        field["wave_phase"][...] = state["phase"]


#: Lever of the wind and wave-drift yaw moment, fraction of L. Estimate: a beam wind of 15 m/s on a 76 m supply
#: vessel gives Y = 0.5 rho_a V^2 C_Y A_L ~ 9e4 N and N = 0.5 rho_a V^2 C_N A_L L ~ 8e5 N m
#: (A_L ~ 760 m^2, C_Y ~ 0.9, C_N ~ 0.1; Fossen 2011, sec. 8.1), so N / Y ~ 0.12 L.
MOMENT_ARM = 0.12


def paper_disturbance() -> tuple[Component, ...]:
    """Exactly eq. 35 of the paper."""
    return (PaperLoad(),)


def default_disturbance() -> tuple[Component, ...]:
    """The environments' default: eq. 35 with random amplitude (0.5-1.5) and phase,
    a slowly varying earth-fixed bias, and a constant current up to 0.2 m/s (full scale);
    yaw moments on the vessel's lever (``MOMENT_ARM``), not the paper's 1e6 N m scale."""
    return (
        PaperLoad(amplitude_range=(0.5, 1.5), random_phase=True, moment_arm=MOMENT_ARM),
        BiasLoad(moment_arm=MOMENT_ARM),
        OceanCurrent(speed_range=(0.0, 0.2)),
    )




def sea_state(name: str) -> tuple[Component, ...]:
    """Wind, waves and current of a sea state, for a full-scale vessel (Froude-scaled for a model ship):

    ``calm`` (Beaufort 3, ~4 m/s wind, Hs 0.6 m, current <= 0.2 m/s), ``moderate`` (Beaufort 5, ~10 m/s,
    Hs 2 m, current 0.1-0.5 m/s varying), ``rough`` (Beaufort 7, ~15 m/s, Hs 4 m, current 0.2-0.6 m/s
    varying). Wind: a :class:`BiasLoad` of the mean wind force (``0.5 rho_a V^2 C_Y A_L`` at the sea state's
    speed, 20 % gusts over 300 s), its yaw moment on the ``MOMENT_ARM`` lever; waves: a :class:`Sea` of the
    fully developed height and peak period (first-order motion and mean drift at the encounter angle).
    Magnitudes and sources: docs/scenarios.md.
    """
    if name == "calm":
        return (BiasLoad((0.003, 0.007), (0.003, 0.007), 0.001, 300.0, MOMENT_ARM), Sea(0.6),
                OceanCurrent((0.0, 0.2)))
    if name == "moderate":
        return (BiasLoad((0.02, 0.045), (0.02, 0.045), 0.006, 300.0, MOMENT_ARM), Sea(2.0),
                OceanCurrent((0.1, 0.5), time_constant=600.0, speed_sigma=0.05, direction_sigma=0.1,
                             speed_bounds=(0.1, 0.5)))
    if name == "rough":
        return (BiasLoad((0.045, 0.095), (0.045, 0.095), 0.015, 300.0, MOMENT_ARM), Sea(4.0),
                OceanCurrent((0.2, 0.6), time_constant=600.0, speed_sigma=0.1, direction_sigma=0.15,
                             speed_bounds=(0.2, 0.6)))
    raise ValueError(f"unknown sea state {name!r}; choose one of {sorted(SEA_STATES)}")


SEA_STATES = ("calm", "moderate", "rough")

DISTURBANCE_PRESETS = {"none": lambda: (), "paper": paper_disturbance, "default": default_disturbance,
                       **{name: (lambda name=name: sea_state(name)) for name in SEA_STATES}}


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
    try:
        components = tuple(spec)
    except TypeError:
        components = (spec,)
    for c in components:
        if not isinstance(c, Component):
            raise ValueError(f"disturbance components must be PaperLoad, BiasLoad, WaveLoad, OceanCurrent or Sea, "
                             f"got {c!r}")
    return components


class DisturbanceProcess:
    """The loads stage for a batch ``(n_envs, n_vessels)``.

    ``field`` is the flat :class:`LoadField` (rows ``env * n_vessels + vessel``) handed to the
    dynamics kernels; ``gm`` the :class:`GaussMarkov` channels. Only base arrays are stored
    (no views), so a deep copy or a pickle round trip keeps them connected.
    """

    def __init__(self, spec, model: VesselModel, n_envs: int, n_vessels: int):
        self.components = as_components(spec)
        self.model = model
        self.n_envs, self.n_vessels = n_envs, n_vessels
        self.n_sinusoids = sum(c.n_sinusoids for c in self.components)
        kinds = [k for c in self.components for k in c.gm_kinds]
        self.noise_dim = len(kinds)
        self.stochastic = any(c.stochastic for c in self.components)
        self._states = [c.allocate(n_envs, n_vessels) for c in self.components]
        offsets = np.cumsum([0] + [c.n_sinusoids for c in self.components])
        channels = np.cumsum([0] + [len(c.gm_kinds) for c in self.components])
        self._layout = list(zip(self.components, self._states, offsets[:-1].tolist(), channels[:-1].tolist(),
                                channels[1:].tolist()))
        seas = [c for c in self.components if isinstance(c, Sea)]
        if len(seas) > 1:
            raise ValueError(f"a disturbance holds at most one Sea (one wave field), got {len(seas)}")
        N, K, G = n_envs * n_vessels, self.n_sinusoids, self.noise_dim
        self.field = LoadField.zeros(N, K, sum(c.n_waves for c in self.components))
        self.gm = GaussMarkov(np.zeros((N, G)), np.zeros((N, G)), np.zeros((N, G)), np.full((N, G), math.inf),
                              np.full((N, G), -math.inf), np.full((N, G), math.inf),
                              np.array(kinds, dtype=np.int64))

    def _grid(self, name: str) -> np.ndarray:
        a = getattr(self.field, name)
        return a.reshape((self.n_envs, self.n_vessels) + a.shape[1:])

    def sample(self, env: int | Sequence[int], rng: np.random.Generator | Sequence[np.random.Generator]) -> None:
        """Draw new parameters for env ``env`` (or each of several envs, one generator each)."""
        envs, rngs = ([env], [rng]) if np.ndim(env) == 0 else (list(env), list(rng))
        V = self.n_vessels
        gm_rows = [GaussMarkov(*(a.reshape(self.n_envs, V, -1) for a in self.gm[:6]), self.gm.kinds)]
        for e, g in zip(envs, rngs):
            e = int(e)
            for c, s, _, j0, j1 in self._layout:
                c.sample(s, e, g, self.model, GaussMarkov(*(a[e, :, j0:j1] for a in gm_rows[0][:6]), None))
        grids = {name: self._grid(name) for name in ("body_const", "amp", "omega", "phase")}
        for g in grids.values():
            g[...] = 0.0
        grids.update({name: self._grid(name) for name in ("waves", "wave_amp", "wave_omega", "wave_phase")})
        for c, s, k0, _, _ in self._layout:
            c.contribute(s, grids, k0)
        _write_all(np.asarray(envs, dtype=np.int64), V, self.gm, self.field)

    def advance(self, dt: float, normals: np.ndarray | None) -> None:
        """Evolve every env's Gauss-Markov channels by ``dt`` [s]; ``normals (E, V, noise_dim)``."""
        if self.noise_dim == 0:
            return
        if normals is None:
            normals = np.zeros((self.n_envs, self.n_vessels, self.noise_dim))
        _advance_all(self.n_envs, self.n_vessels, float(dt), normals, self.gm, self.field)
