"""Environment configuration, validated once at construction."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import MISSING, dataclass, field, fields
from types import SimpleNamespace

import numpy as np

from .. import _checks
from ..control import CONTROLLERS
from ..control.gains import get_gains
from ..defaults import CONTROL_DT, DECISION_DT, EPISODE_STEPS, MAX_EPISODE_STEPS, PHYSICS_DT
from ..disturbances import BiasLoad, as_components
from ..hazards.spec import MAX_OBSTACLES, MAX_SHIPS, HazardSpec, hazard_spec
from ..params import VesselModel, get_vessel_model
from ..actuators import thruster_preset
from ..safety import nearest_clearance
from ..sensors import SENSOR_FIELDS, SENSOR_PRESETS, Sensor, sensor_preset
from ..sim import PlantVariation
from ..trajectories import Mission, check_offsets, formation_offsets, make_path

ACTION_MODES = ("force", "residual")
NEIGHBOUR_RULES = ("index", "nearest")
#: ``wind``: the mean wind force of the loads (``disturbances.BiasLoad``) drawn once per env for its whole fleet
#: (v5), or once per vessel (v4 and earlier: hulls 100 m apart met independent winds, found by issue 41's audit).
WIND_MODES = ("fleet", "per_vessel")
BASE_CONTROLLERS = CONTROLLERS  # the registry itself: a controller registered after import is a base too
#: the options that are whole numbers: stored as ``int`` in the spec whatever numeric type was given
INTEGER_OPTIONS = ("n_vessels", "max_episode_steps", "n_neighbours", "observe_base_history", "observe_thrust_history",
                   "observe_hazards")

# The ranges every option is held to (full scale; lengths, times and speeds are Froude-scaled to the model).
# They are wide: what lies outside describes no vessel, sea or sensor the env models (docs/scenarios.md).
MAX_VESSELS = 100  # the hull-clearance check is O(n^2) per step
MAX_ENVS = 100_000  # envs or fleets in one batch
MAX_DISTANCE = 1.0e4  # m: spacing, clearances and start boxes up to 10 km
MAX_POSITION_ERROR = 1.0e5  # m
MAX_DT = {"physics_dt": 1.0, "control_dt": 10.0, "decision_dt": 60.0}  # s: RK4, controller, decision periods
# s: the shortest periods, 100x finer than the default 0.1 s RK4 step (RK4's local error falls as dt^5: a finer
# step resolves nothing a hull does); physics_dt=1e-12 would take 5e11 substeps for one decision step
MIN_DT = {"physics_dt": 1.0e-3, "control_dt": 1.0e-3, "decision_dt": 1.0e-3}
MAX_SUBSTEPS = 100_000  # RK4 substeps per decision step: 10 s of the default 0.1 s decision at the 1 ms minimum
FULL_SCALE_DT = {"physics_dt": PHYSICS_DT, "control_dt": CONTROL_DT, "decision_dt": DECISION_DT}  # s, defaults
MAX_BASE_HISTORY = 32  # past base commands (observe_base_history) or thrusts observed: 16 s at the 0.5 s decision step
MAX_TIME_CONSTANT = 600.0  # s: thruster lag
MIN_TIME_CONSTANT = 1.0e-3  # s: a lag shorter than the 1 ms shortest physics step is no lag (give 0 for none)
MAX_START_SPEED = 5.0  # m/s added to the slot's velocity at reset
MAX_NOISE = (100.0, math.pi, 10.0, 1.0)  # white-noise std of position m, heading rad, speed m/s, yaw rate rad/s
MODEL_FACTOR = (0.5, 2.0)  # mass and damping factors of a mismatched or randomised model
MAX_THRUST_FACTOR = 1.0e8  # thrust_limit up to 1e8 x the model's tau_max (a limit that never binds)
MIN_THRUST_FACTOR = 1.0e-6  # thrust_limit at least 1e-6 x tau_max (below it no thrust reaches the hull)
# thrust_rate_limit in [1e-6, 1e8] x tau_max per second (full scale): from 11.6 days to 10 ns from zero to full thrust
RATE_FACTOR = (1.0e-6, 1.0e8)
MAX_REWARD_WEIGHT = 1.0e3


def option_bounds() -> list[tuple[str, str, str]]:
    """``(option, lowest, highest)`` of every numeric option at full scale (lengths, times and speeds are
    Froude-scaled on a model ship; thrusts relative to the model's ``tau_max``), from the constants the checks
    use: docs/scenarios.md holds them as a table (:func:`option_bounds_table`) and a test tries each bound."""
    g = "{:g}".format
    return [
        ("n_vessels", "1", g(MAX_VESSELS)),
        ("spacing", "> 0 m", f"{g(MAX_DISTANCE)} m"),
        *[(name, f"{g(MIN_DT[name])} s", f"{g(MAX_DT[name])} s") for name in MAX_DT],
        ("physics substeps per decision step", "1", g(MAX_SUBSTEPS)),
        ("max_episode_steps", "1", f"{MAX_EPISODE_STEPS:.0e}"),
        ("residual_gain", "> 0", "1"),
        ("thrust_limit", f"{g(MIN_THRUST_FACTOR)} tau_max", f"{g(MAX_THRUST_FACTOR)} tau_max"),
        ("thrust_rate_limit", f"{g(RATE_FACTOR[0])} tau_max / s", f"{g(RATE_FACTOR[1])} tau_max / s"),
        ("thrust_time_constant", f"0 (no lag) or {g(MIN_TIME_CONSTANT)} s", f"{g(MAX_TIME_CONSTANT)} s"),
        ("measurement_noise", "0", f"({g(MAX_NOISE[0])} m, pi rad, {g(MAX_NOISE[2])} m/s, {g(MAX_NOISE[3])} rad/s)"),
        ("init_position_range", "0", f"{g(MAX_DISTANCE)} m and max_position_error"),
        ("init_heading_range", "0", "pi rad"),
        ("init_speed_range", "0", f"{g(MAX_START_SPEED)} m/s"),
        ("safety_distance", f"-{g(MAX_DISTANCE)} m, or -inf (no collisions)", f"{g(MAX_DISTANCE)} m"),
        ("max_position_error", "> 0 m", f"{g(MAX_POSITION_ERROR)} m"),
        ("reward_weights position, heading, effort", "0 (not all three)", g(MAX_REWARD_WEIGHT)),
        ("reward_weights position_floor, heading_floor", "> 0", f"{g(MAX_DISTANCE)} m, pi rad"),
        ("settle_after", "0 s", "the episode's length"),
        ("near_miss_distance", "0 m", f"{g(MAX_DISTANCE)} m"),
        ("n_neighbours", "0", "n_vessels - 1"),
        ("observe_base_history, observe_thrust_history", "0", g(MAX_BASE_HISTORY)),
        ("observe_hazards", "0", g(MAX_OBSTACLES + MAX_SHIPS)),
        ("expert_model factors, plant_variation ranges", g(MODEL_FACTOR[0]), g(MODEL_FACTOR[1])),
        ("n_envs, n_fleets (batched views)", "1", g(MAX_ENVS)),
    ]


def option_bounds_table() -> str:
    """:func:`option_bounds` as the Markdown table of docs/scenarios.md."""
    rows = ["| option | lowest | highest |", "|---|---|---|"]
    return "\n".join(rows + [f"| `{name}` | {low} | {high} |" for name, low, high in option_bounds()])


@dataclass(frozen=True)
class RewardWeights:
    """Per-vessel cost per simulated second (the env's Rewards section):
    ``position * ln(1 + e_p / position_floor) + heading * ln(1 + |e_psi| / heading_floor)
    + effort * mean((tau / tau_max)^2)``. The floors [m, rad] are full scale (Froude-scaled)."""

    position: float = 1.0
    heading: float = 0.5
    effort: float = 1.0
    position_floor: float = 0.005  # m: below it the position term flattens (the reward resolves centimetres)
    heading_floor: float = 1e-3  # rad

    def __post_init__(self):
        top = {"position_floor": MAX_DISTANCE, "heading_floor": math.pi}
        for f in fields(self):
            strict = f.name.endswith("_floor")
            value = _checks.number(f"reward_weights[{f.name!r}]", getattr(self, f.name), 0.0, strict=strict,
                                   maximum=top.get(f.name, MAX_REWARD_WEIGHT))
            object.__setattr__(self, f.name, value)
        if self.position == self.heading == self.effort == 0.0:
            raise ValueError("reward_weights: at least one of 'position', 'heading' and 'effort' must be > 0 (the "
                             "reward is 1 - cost / the largest cost), got all three 0")


@dataclass(frozen=True, eq=False)
class FormationConfig:
    """Every option of the formation environments as the user gave them (see the env class docstring for the
    table): a frozen spec, never rewritten. Construction validates it and derives everything the env runs on
    once, :attr:`resolved` (:class:`ResolvedConfig`); so ``parallel_env(config=env.config)``,
    ``dataclasses.replace(env.config, ...)`` and pickling round-trip, and a replaced option re-derives the
    defaults that depend on it (``spacing`` moves ``init_position_range``, ``model`` moves ``thrust_limit``).

    Lengths and speeds given as None default to full-scale values scaled to the
    vessel model (Froude similarity), so the same config fits CyberShip II.
    """

    n_vessels: int = 3
    formation: object = "line_abreast"  # shape name or offsets (n_vessels, 3)
    spacing: float | None = None  # m; default 100 m at full scale
    path: object = "paper"
    model: object = "northern_clipper"
    disturbance: object = "default"
    wind: str = "fleet"  # the mean wind (BiasLoad): one per env's fleet ("fleet") or one per vessel (env v4)
    physics_dt: float | None = None  # s; default 0.1 s at full scale (Froude-scaled: 0.012 s on CyberShip II)
    control_dt: float | None = None  # s; default 0.1 s at full scale
    decision_dt: float | None = None  # s; default 0.5 s at full scale
    max_episode_steps: int = EPISODE_STEPS
    action_mode: str = "force"
    residual_gain: float = 0.2  # kappa
    thrust_limit: object = "model"  # "model", [X, Y, N] or None (no saturation)
    thrust_rate_limit: object = None  # [X, Y, N] per second, or None
    measurement_noise: object = (0.0, 0.0, 0.0, 0.0)  # std of position m, heading rad, speed m/s, yaw rate rad/s
    init_position_range: float | None = None  # m, uniform box around each slot; default 0.2 * spacing
    init_heading_range: float = 0.3  # rad
    init_speed_range: float | None = None  # m/s added to the slot's velocity; default 0.2 m/s
    safety_distance: float = 0.0  # m of hull clearance below which two vessels collide (-inf: never)
    max_position_error: float | None = None  # m; default 1000 m
    reward_weights: RewardWeights = field(default_factory=RewardWeights)
    team_reward: bool = False
    settle_after: float | None = None  # s: start of the "settled" window of the episode metrics; default 100 s
    near_miss_distance: float | None = None  # m of hull clearance: a near miss in the metrics; default L / 2
    n_neighbours: int | None = None  # default min(2, n_vessels - 1)
    neighbour_rule: str = "index"  # which vessels are a vessel's neighbours: "index" (i+1, i-1, ...) or "nearest" slots
    expert_gains: object = None  # ESO + DSC gains; None: the base controller's own (default or robust)
    base_controller: str = "eso_dsc"  # residual mode: the controller the action corrects
    observe_base_estimates: bool = False  # residual mode over eso_dsc: add the observer's v_hat and K_hat
    observe_base_history: int = 0  # residual mode: add the base's commands of the last k decision steps (memory)
    observe_thrust_history: int = 0  # add the thrust applied over the last k decision steps (the thrusters' course)
    observe_time: bool = False  # add the elapsed fraction of the episode
    expert_labels: bool = False  # force mode: run base_controller in shadow, its action in info["expert_action"]
    expert_model: object = None  # the base controller's vessel model (None: the plant's)
    thrust_time_constant: object = None  # s, first-order thruster lag per channel, or None
    thrusters: str | None = None  # a response preset ("ideal", "dp", "slow") filling rate limit and lag
    sensor: object = None  # a preset ("perfect", "rtk", "dgps"), a Sensor or a dict of its fields
    plant_variation: object = None  # {"mass": (lo, hi), "damping": (lo, hi)} factors drawn at reset
    hazards: object = None  # obstacles and traffic: a preset name (hazards.HAZARD_PRESETS), a HazardSpec or a dict
    observe_hazards: int = 0  # add each vessel's k nearest hazards to its observation
    scenario: object = None  # the suite's scenario these options came from (set by build), or a mixture of them
    observe_scenario: bool = False  # a mixture: add the one-hot of the episode's member to each observation
    render_mode: str | None = None
    # the option names given explicitly to build() (set by build): a mixture hands each of them to every member,
    # even one equal to its default (sensor=None over hard's rtk)
    explicit: tuple = ()

    def __post_init__(self):
        # invalid options fail here, however the config is made: build, the constructor, dataclasses.replace, pickle
        known = {f.name for f in fields(FormationConfig)} - {"explicit"}
        if not isinstance(self.explicit, (tuple, list, set, frozenset)) or not set(self.explicit) <= known:
            raise ValueError(f"explicit must name options of FormationConfig, got {self.explicit!r:.200}")
        object.__setattr__(self, "explicit", tuple(sorted(set(self.explicit))))
        resolved = resolve(self)
        object.__setattr__(self, "_resolved", resolved)
        for name in INTEGER_OPTIONS:  # integers in the spec too (n_vessels=3.0 is stored as 3)
            if getattr(self, name) is not None:
                object.__setattr__(self, name, getattr(resolved, name))
        idle = self.idle_options(self.given())
        if idle:
            raise ValueError(f"option(s) with no effect here: {idle}")

    @property
    def resolved(self) -> "ResolvedConfig":
        """Every quantity the env runs on, derived from these options once (:func:`resolve`)."""
        return self._resolved

    def __getstate__(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}  # the options only: resolved again on load

    def __setstate__(self, state: dict) -> None:
        for name, value in state.items():
            object.__setattr__(self, name, value)
        self.__post_init__()

    @staticmethod
    def build(config: "FormationConfig | None" = None, **kwargs) -> "FormationConfig":
        """A config from keyword arguments (unknown names are an error that lists the known ones).

        ``scenario="NAME"`` starts from that scenario of the suite (:mod:`marine_formation.scenarios`);
        explicit keyword arguments override its values. A mixture (``"nominal,hard"``, ``{"nominal": 3,
        "hard": 1}``: :class:`~marine_formation.scenarios.ScenarioMixture`) keeps only the explicit options here
        (their names in :attr:`explicit`); each member's config is :meth:`members`, and the env draws one per
        episode."""
        known = {f.name for f in fields(FormationConfig)}
        unknown = sorted(set(kwargs) - known)
        if unknown:
            raise ValueError(f"unknown option(s) {[u[:60] for u in unknown]}; known options: {sorted(known)}")
        explicit = (set(kwargs) | set(kwargs.pop("explicit", ()))) - {"scenario", "explicit"}
        if kwargs.get("scenario") is not None:
            from ..scenarios import ScenarioMixture, scenario_options

            mixture = ScenarioMixture.parse(kwargs["scenario"])
            if mixture is None:
                name = kwargs["scenario"] if isinstance(kwargs["scenario"], str) else next(iter(kwargs["scenario"]))
                name = name.split(":", 1)[0].strip()  # "nominal:1" names one scenario
                kwargs = {**scenario_options(name), **kwargs, "scenario": name}
            else:
                kwargs = {**kwargs, "scenario": mixture.spec}
        if config is not None:
            base = {f.name: getattr(config, f.name) for f in fields(FormationConfig)}
            explicit |= set(config.explicit)
            base.update(kwargs)
            kwargs = base
        return FormationConfig(**{**kwargs, "explicit": tuple(explicit)})

    def members(self) -> "list[FormationConfig]":
        """A mixture's member configs, one per scenario: that scenario's options under this config's explicit
        ones (:attr:`explicit`) and those that differ from their defaults, exactly as
        ``FormationConfig.build(scenario=member, **the same options)``; ``[self]`` for one scenario."""
        mixture = self.resolved.mixture
        if mixture is None:
            return [self]
        own = {f.name: getattr(self, f.name) for f in fields(FormationConfig)
               if f.name not in ("scenario", "observe_scenario", "explicit")
               and (f.name in self.explicit or not _is_default(f, getattr(self, f.name)))}
        return [FormationConfig.build(scenario=name, **own) for name in mixture.names]

    def given(self) -> set[str]:
        """The options this config sets to something other than their default and other than its scenario's own
        value (what :meth:`idle_options` may refuse)."""
        own = {}
        if isinstance(self.scenario, str) and self.resolved.mixture is None:
            from ..scenarios import scenario_options

            own = scenario_options(self.scenario)
        out = set()
        for f in fields(FormationConfig):
            value = getattr(self, f.name)
            if f.name in ("scenario", "explicit") or _is_default(f, value):
                continue
            if f.name in own and _same(value, own[f.name]):
                continue
            out.add(f.name)
        return out

    def idle_options(self, given) -> dict[str, str]:
        """Of the option names ``given``, those this config ignores, with the reason (a scenario's own options
        are never counted: a suite scenario serves every mode)."""
        why = {}
        if self.action_mode == "force" and not self.expert_labels:
            for name in ("base_controller", "expert_gains", "expert_model", "residual_gain"):
                why[name] = "force mode runs no base controller (action_mode='residual', or expert_labels=True)"
        if self.action_mode == "force":
            why["residual_gain"] = "force mode scales actions by thrust_limit, not residual_gain"
        if CONTROLLERS[self.base_controller].gains is None and "expert_gains" not in why:
            why["expert_gains"] = f"the {self.base_controller!r} base has no ESO + DSC gains"
        if self.action_mode == "residual":
            why["expert_labels"] = "residual mode labels every step already (info['expert_action'])"
        return {k: v for k, v in why.items() if k in set(given)}


@dataclass(frozen=True, eq=False)
class ResolvedConfig:
    """What a :class:`FormationConfig` resolves to: every default filled (Froude-scaled to the model), presets
    expanded, one name per quantity. Built by :func:`resolve` only; the env reads it as ``env.config.resolved``."""

    n_vessels: int
    model: VesselModel
    mission: Mission  # the leader path and the formation's offsets
    spacing: float  # m
    disturbance: tuple  # the load components (marine_formation.disturbances)
    wind: str
    physics_dt: float  # s
    control_dt: float  # s
    decision_dt: float  # s
    n_control_per_decision: int
    max_episode_steps: int
    action_mode: str
    residual_gain: float
    thrust_limit: np.ndarray | None  # [N, N, N m]; None: no saturation
    thrust_rate_limit: np.ndarray | None  # [N/s, N/s, N m/s]
    thrust_time_constant: np.ndarray | None  # s
    sensor: Sensor  # noise, bias, update period, latency, dropouts (measurement_noise included)
    plant_variation: PlantVariation | None
    hazards: HazardSpec  # obstacles, traffic ships, encounters and their sensor (empty: none)
    observe_hazards: int
    init_position_range: float  # m
    init_heading_range: float  # rad
    init_speed_range: float  # m/s
    safety_distance: float  # m of hull clearance
    max_position_error: float  # m
    reward_weights: RewardWeights
    team_reward: bool
    settle_after: float  # s
    near_miss_distance: float  # m
    n_neighbours: int
    neighbour_rule: str
    expert_gains: object  # ESO + DSC gains of the base controller
    base_controller: str
    observe_base_estimates: bool
    observe_base_history: int
    observe_thrust_history: int
    observe_time: bool
    expert_labels: bool
    expert_model: VesselModel
    scenario: str | None  # a suite name, or a mixture's canonical spec ("nominal:0.5,hard:0.5")
    mixture: object  # the ScenarioMixture, or None
    observe_scenario: bool
    render_mode: str | None

    @property
    def action_scale(self) -> np.ndarray:
        """``tau = action_scale * a`` in force mode (the thrust limit)."""
        return self.thrust_limit if self.thrust_limit is not None else self.model.tau_max

    @property
    def episode_seconds(self) -> float:
        return self.max_episode_steps * self.decision_dt

    @property
    def scales(self) -> dict[str, float]:
        """Observation scales: position [m], speed [m/s], yaw rate [rad/s]."""
        lam = self.model.froude_scale
        return {"position": 10.0 / lam, "speed": 2.0 * self.model.speed_scale, "yaw_rate": 0.05 * math.sqrt(lam)}


def resolve(spec: "FormationConfig") -> "ResolvedConfig":
    """Every quantity of ``spec``, validated and derived once (defaults filled, presets expanded); raises
    ``ValueError`` naming the bad value and the range allowed."""
    r = SimpleNamespace(**{f.name: getattr(spec, f.name) for f in fields(spec)})
    r.n_vessels = _checks.integer("n_vessels", r.n_vessels, 1, MAX_VESSELS)
    r.model = get_vessel_model(r.model)
    model: VesselModel = r.model
    length_scale = 1.0 / model.froude_scale
    time_scale = math.sqrt(length_scale)
    max_distance = MAX_DISTANCE * length_scale
    r.spacing = _checks.positive("spacing", 100.0 * length_scale if r.spacing is None else r.spacing,
                                     maximum=max_distance)
    if isinstance(r.formation, str):
        offsets = formation_offsets(r.formation, r.n_vessels, r.spacing)
    else:
        offsets = check_offsets(r.formation, r.n_vessels)
    r.mission = Mission(make_path(r.path, length_scale), offsets)
    r.disturbance = as_components(r.disturbance)
    _checks.choice("wind", r.wind, WIND_MODES)
    per_vessel = r.wind == "per_vessel"  # for the wind loads that leave it to the env
    r.disturbance = tuple(dataclasses.replace(c, per_vessel=per_vessel)
                          if isinstance(c, BiasLoad) and c.per_vessel is None else c for c in r.disturbance)
    for name, top in MAX_DT.items():  # the full-scale defaults Froude-scaled: a model ship runs at model rates
        value = getattr(r, name)
        setattr(r, name, _checks.number(name, FULL_SCALE_DT[name] * time_scale if value is None else value,
                                        MIN_DT[name] * time_scale, maximum=top * time_scale))
    r.n_physics_per_control = _checks.rate_ratio("control_dt", r.control_dt, "physics_dt", r.physics_dt)
    r.n_control_per_decision = _checks.rate_ratio("decision_dt", r.decision_dt, "control_dt", r.control_dt)
    if r.n_physics_per_control * r.n_control_per_decision > MAX_SUBSTEPS:
        raise ValueError(f"decision_dt ({r.decision_dt:g} s) over physics_dt ({r.physics_dt:g} s) makes "
                         f"{r.n_physics_per_control * r.n_control_per_decision} RK4 substeps a decision step; at "
                         f"most {MAX_SUBSTEPS} are allowed")
    r.max_episode_steps = _checks.integer("max_episode_steps", r.max_episode_steps, 1, MAX_EPISODE_STEPS)
    _checks.choice("action_mode", r.action_mode, ACTION_MODES)
    _checks.choice("base_controller", r.base_controller, BASE_CONTROLLERS)
    r.residual_gain = _checks.positive("residual_gain", r.residual_gain, maximum=1.0)
    if isinstance(r.thrust_limit, str):
        if r.thrust_limit != "model":
            raise ValueError(f"thrust_limit must be 'model', None or 3 positive numbers, got {r.thrust_limit!r}")
        r.thrust_limit = model.tau_max.copy()
    elif r.thrust_limit is not None:
        r.thrust_limit = _checks.vector("thrust_limit", r.thrust_limit, 3, MIN_THRUST_FACTOR * model.tau_max,
                                        unit="[N, N, N m]", maximum=MAX_THRUST_FACTOR * model.tau_max)
    if r.thrust_rate_limit is not None:
        per_second = model.tau_max / time_scale  # full-scale seconds, Froude-scaled
        r.thrust_rate_limit = _checks.vector("thrust_rate_limit", r.thrust_rate_limit, 3,
                                             RATE_FACTOR[0] * per_second, unit="[N/s, N/s, N m/s]",
                                             maximum=RATE_FACTOR[1] * per_second)
    if r.thrust_time_constant is not None:
        r.thrust_time_constant = _checks.vector("thrust_time_constant", r.thrust_time_constant, 3, 0.0,
                                                unit="[s]", maximum=MAX_TIME_CONSTANT * time_scale)
        short = (r.thrust_time_constant > 0) & (r.thrust_time_constant < MIN_TIME_CONSTANT * time_scale)
        if short.any():
            raise ValueError(f"thrust_time_constant must be 0 (no lag) or at least {MIN_TIME_CONSTANT * time_scale:g} "
                             f"s per channel, got {r.thrust_time_constant.tolist()}")
    if r.thrusters is not None:
        rate, lag = thruster_preset(r.thrusters, model.tau_max if r.thrust_limit is None else
                                    r.thrust_limit, model.froude_scale)
        if r.thrust_rate_limit is None:
            r.thrust_rate_limit = rate
        if r.thrust_time_constant is None:
            r.thrust_time_constant = lag
    noise_top = np.array(MAX_NOISE) * [length_scale, 1.0, model.speed_scale, 1.0 / time_scale]
    r.measurement_noise = _checks.vector("measurement_noise", r.measurement_noise, 4, 0.0,
                                             unit="[m, rad, m/s, rad/s]", maximum=noise_top)
    r.sensor = _sensor(r, model)
    horizon = r.max_episode_steps * r.decision_dt
    slowest = float(max(r.sensor.latency.max(), r.sensor.update_period.max()))
    if slowest >= horizon:
        raise ValueError(f"the sensor's latency or update period ({slowest:g} s) must be shorter than the episode "
                         f"({r.max_episode_steps} steps of {r.decision_dt:g} s = {horizon:g} s): no "
                         "measurement would arrive")
    r.plant_variation = PlantVariation.of(r.plant_variation)
    r.hazards = hazard_spec(r.hazards, length_scale)
    r.observe_hazards = _checks.integer("observe_hazards", r.observe_hazards, 0, MAX_OBSTACLES + MAX_SHIPS)
    r.max_position_error = _checks.positive(
        "max_position_error", 1000.0 * length_scale if r.max_position_error is None else r.max_position_error,
        maximum=MAX_POSITION_ERROR * length_scale)
    # the default start box, 0.2 spacings, is capped at the abandon distance: a 10 km spacing still starts
    r.init_position_range = _checks.number(
        "init_position_range", min(0.2 * r.spacing, r.max_position_error) if r.init_position_range is None else
        r.init_position_range, 0.0, maximum=min(max_distance, r.max_position_error))
    r.init_heading_range = _checks.number("init_heading_range", r.init_heading_range, 0.0, maximum=math.pi)
    r.init_speed_range = _checks.number(
        "init_speed_range", 0.2 * model.speed_scale if r.init_speed_range is None else r.init_speed_range, 0.0,
        maximum=MAX_START_SPEED * model.speed_scale)
    try:
        never = float(r.safety_distance) == -math.inf and not _checks.is_bool(r.safety_distance)
    except (TypeError, ValueError):
        never = False
    if never:
        r.safety_distance = -math.inf
    else:
        try:
            r.safety_distance = _checks.number("safety_distance", r.safety_distance, -max_distance,
                                               maximum=max_distance)
        except ValueError:
            raise ValueError(f"safety_distance must be metres of hull clearance in [-{max_distance:g}, "
                             f"{max_distance:g}] or -inf (no collisions), got {r.safety_distance!r}") from None
    if r.n_vessels > 1:
        closest = nearest_clearance(offsets, model.length, model.beam)
        if closest <= max(r.safety_distance, 0.0):
            raise ValueError(
                f"the formation puts two slots' hulls {closest:.3g} m apart (clearance of {model.length:g} m x "
                f"{model.beam:g} m hulls), not more than safety_distance ({max(r.safety_distance, 0.0):.3g} m): "
                "every episode would start in a collision; increase spacing or use fewer vessels or another "
                "shape")
    if not isinstance(r.reward_weights, RewardWeights):
        if not isinstance(r.reward_weights, dict):
            raise ValueError(f"reward_weights must be a RewardWeights or a dict, got {r.reward_weights!r}")
        unknown = sorted(set(r.reward_weights) - {f.name for f in fields(RewardWeights)})
        if unknown:
            raise ValueError(f"unknown reward_weights {unknown}; known: {[f.name for f in fields(RewardWeights)]}")
        r.reward_weights = RewardWeights(**r.reward_weights)
    r.team_reward = _checks.boolean("team_reward", r.team_reward)
    _checks.boolean("observe_time", r.observe_time)
    _checks.boolean("expert_labels", r.expert_labels)
    observable = [name for name, entry in CONTROLLERS.items() if entry.observable]
    if _checks.boolean("observe_base_estimates", r.observe_base_estimates) and (
            r.action_mode != "residual" or r.base_controller not in observable):
        raise ValueError("observe_base_estimates=True needs action_mode='residual' and an observer to read "
                         f"(base_controller one of {observable}), got {r.action_mode!r} and {r.base_controller!r}")
    r.observe_base_history = _checks.integer("observe_base_history", r.observe_base_history, 0, MAX_BASE_HISTORY)
    if r.observe_base_history and r.action_mode != "residual":
        raise ValueError(f"observe_base_history={r.observe_base_history} needs action_mode='residual' (the base's "
                         f"commands are residual mode's), got {r.action_mode!r}")
    r.observe_thrust_history = _checks.integer("observe_thrust_history", r.observe_thrust_history, 0,
                                               MAX_BASE_HISTORY)
    r.settle_after = _checks.number(
        "settle_after", 100.0 * time_scale if r.settle_after is None else r.settle_after, 0.0)
    if spec.settle_after is not None and r.settle_after >= horizon:
        raise ValueError(f"settle_after ({r.settle_after:g} s) must fall inside the episode ({horizon:g} s), or no "
                         "settled sample is ever taken")
    r.near_miss_distance = _checks.number(
        "near_miss_distance", 0.5 * model.length if r.near_miss_distance is None else r.near_miss_distance,
        0.0, maximum=max_distance)
    if r.n_neighbours is None:
        r.n_neighbours = min(2, r.n_vessels - 1)
    else:
        r.n_neighbours = _checks.integer("n_neighbours", r.n_neighbours, 0, r.n_vessels - 1)
    _checks.choice("neighbour_rule", r.neighbour_rule, NEIGHBOUR_RULES)
    r.expert_gains = get_gains(r.expert_gains if r.expert_gains is not None else
                               CONTROLLERS[r.base_controller].gains or "default")
    r.expert_model = _expert_model(r, model)
    from ..scenarios import ScenarioMixture

    r.mixture = None if r.scenario is None else ScenarioMixture.parse(r.scenario)
    if r.mixture is not None:
        r.scenario = r.mixture.spec
    if _checks.boolean("observe_scenario", r.observe_scenario) and r.mixture is None:
        raise ValueError(f"observe_scenario=True needs a scenario mixture (scenario='a,b,...'), got scenario="
                         f"{r.scenario!r}")
    if r.render_mode not in (None, "human", "rgb_array"):
        raise ValueError(f"render_mode must be None, 'human' or 'rgb_array', got {r.render_mode!r}")
    if r.action_mode == "force" and r.thrust_limit is None:
        raise ValueError("action_mode='force' scales actions by thrust_limit; it cannot be None")
    return ResolvedConfig(**{f.name: getattr(r, f.name) for f in fields(ResolvedConfig)})


def _is_default(f, value) -> bool:
    return _same(value, f.default_factory() if f.default_factory is not MISSING else f.default)


def _same(value, other) -> bool:
    """``value`` is ``other``: the same type and equal (element-wise for arrays and sequences)."""
    if type(value) is not type(other):
        return False
    try:
        return bool(np.all(value == other)) if not isinstance(value, dict) else value == other
    except (TypeError, ValueError):
        return False


def _sensor(r, model: VesselModel) -> Sensor:
    if r.sensor is None:
        return Sensor(noise_std=r.measurement_noise)
    if np.any(r.measurement_noise > 0):
        raise ValueError("give either measurement_noise or sensor, not both (sensor's noise_std is the "
                         f"measurement noise), got measurement_noise={r.measurement_noise.tolist()} and "
                         f"sensor={r.sensor!r}")
    if isinstance(r.sensor, dict):
        unknown = sorted(set(r.sensor) - set(SENSOR_FIELDS))
        if unknown:
            raise ValueError(f"unknown sensor field(s) {unknown}; known: {list(SENSOR_FIELDS)}")
        return Sensor(**r.sensor)
    if not isinstance(r.sensor, (str, Sensor)):
        raise ValueError(f"sensor must be None, a preset name ({sorted(SENSOR_PRESETS)}), a Sensor or a dict, "
                         f"got {r.sensor!r}")
    return sensor_preset(r.sensor, model.froude_scale)


def _expert_model(r, model: VesselModel) -> VesselModel:
    spec = r.expert_model
    if spec is None:
        return model
    if isinstance(spec, dict):
        unknown = sorted(set(spec) - {"mass", "damping"})
        if unknown:
            raise ValueError(f"expert_model as a dict takes factors 'mass' and 'damping' on the plant's model, "
                             f"got {unknown}")
        low, high = MODEL_FACTOR
        return model.scaled(**{k: _checks.number(f"expert_model[{k!r}] (a factor on the plant's)", v, low,
                                                 maximum=high) for k, v in spec.items()})
    return get_vessel_model(spec)
