"""Environment configuration, validated once at construction."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

from .. import _checks
from ..control.gains import get_gains
from ..disturbances import as_components
from ..params import VesselModel, get_vessel_model
from ..actuators import thruster_preset
from ..safety import nearest_clearance
from ..sensors import SENSOR_FIELDS, SENSOR_PRESETS, Sensor, sensor_preset
from ..sim import PlantVariation
from ..trajectories import Mission, check_offsets, formation_offsets, make_path

ACTION_MODES = ("force", "residual")
BASE_CONTROLLERS = ("eso_dsc", "eso_dsc_robust", "dsc_no_eso", "pd")

# The ranges every option is held to (full scale; lengths, times and speeds are Froude-scaled to the model).
# They are wide: what lies outside describes no vessel, sea or sensor the env models (docs/scenarios.md).
MAX_VESSELS = 100  # the hull-clearance check is O(n^2) per step
MAX_ENVS = 100_000  # envs or fleets in one batch
MAX_DISTANCE = 1.0e4  # m: spacing, clearances and start boxes up to 10 km
MAX_POSITION_ERROR = 1.0e5  # m
MAX_DT = {"physics_dt": 1.0, "control_dt": 10.0, "decision_dt": 60.0}  # s: RK4, controller, decision periods
MAX_EPISODE_STEPS = 10**9  # memory does not grow with the episode (ReferenceTable); 16 years at 0.5 s
MAX_TIME_CONSTANT = 600.0  # s: thruster lag
MAX_START_SPEED = 5.0  # m/s added to the slot's velocity at reset
MAX_NOISE = (100.0, math.pi, 10.0, 1.0)  # white-noise std of position m, heading rad, speed m/s, yaw rate rad/s
MODEL_FACTOR = (0.5, 2.0)  # mass and damping factors of a mismatched or randomised model
MAX_THRUST_FACTOR = 1.0e8  # thrust_limit up to 1e8 x the model's tau_max (a limit that never binds)
MAX_REWARD_WEIGHT = 1.0e3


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


@dataclass(frozen=True, eq=False)
class FormationConfig:
    """Every option of the formation environments (see the env class docstring for the table).

    Lengths and speeds given as None default to full-scale values scaled to the
    vessel model (Froude similarity), so the same config fits CyberShip II.
    """

    n_vessels: int = 3
    formation: object = "line_abreast"  # shape name or offsets (n_vessels, 3)
    spacing: float | None = None  # m; default 100 m at full scale
    path: object = "paper"
    model: object = "northern_clipper"
    disturbance: object = "default"
    physics_dt: float = 0.1  # s
    control_dt: float = 0.1  # s
    decision_dt: float = 0.5  # s
    max_episode_steps: int = 1200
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
    expert_gains: object = None  # ESO + DSC gains; None: the base controller's own (default or robust)
    base_controller: str = "eso_dsc"  # residual mode: the controller the action corrects
    observe_base_estimates: bool = False  # residual mode over eso_dsc: add the observer's v_hat and K_hat
    observe_time: bool = False  # add the elapsed fraction of the episode
    expert_labels: bool = False  # force mode: run base_controller in shadow, its action in info["expert_action"]
    expert_model: object = None  # the base controller's vessel model (None: the plant's)
    thrust_time_constant: object = None  # s, first-order thruster lag per channel, or None
    thrusters: str | None = None  # a response preset ("ideal", "dp", "slow") filling rate limit and lag
    sensor: object = None  # a preset ("perfect", "rtk", "dgps"), a Sensor or a dict of its fields
    plant_variation: object = None  # {"mass": (lo, hi), "damping": (lo, hi)} factors drawn at reset
    scenario: str | None = None  # the suite's scenario these options came from (set by build)
    render_mode: str | None = None

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)
        set_("n_vessels", _checks.integer("n_vessels", self.n_vessels, 1, MAX_VESSELS))
        set_("model", get_vessel_model(self.model))
        model: VesselModel = self.model
        length_scale = 1.0 / model.froude_scale
        time_scale = math.sqrt(length_scale)
        max_distance = MAX_DISTANCE * length_scale
        set_("spacing", _checks.positive("spacing", 100.0 * length_scale if self.spacing is None else self.spacing,
                                         maximum=max_distance))
        if isinstance(self.formation, str):
            offsets = formation_offsets(self.formation, self.n_vessels, self.spacing)
        else:
            offsets = check_offsets(self.formation, self.n_vessels)
        set_("mission", Mission(make_path(self.path, length_scale), offsets))
        set_("disturbance", as_components(self.disturbance))
        for name, top in MAX_DT.items():
            _checks.positive(name, getattr(self, name), maximum=top * time_scale)
        set_("n_physics_per_control", _checks.rate_ratio("control_dt", self.control_dt, "physics_dt", self.physics_dt))
        set_("n_control_per_decision", _checks.rate_ratio("decision_dt", self.decision_dt, "control_dt", self.control_dt))
        set_("max_episode_steps", _checks.integer("max_episode_steps", self.max_episode_steps, 1, MAX_EPISODE_STEPS))
        _checks.choice("action_mode", self.action_mode, ACTION_MODES)
        _checks.choice("base_controller", self.base_controller, BASE_CONTROLLERS)
        set_("residual_gain", _checks.positive("residual_gain", self.residual_gain, maximum=1.0))
        if isinstance(self.thrust_limit, str):
            if self.thrust_limit != "model":
                raise ValueError(f"thrust_limit must be 'model', None or 3 positive numbers, got {self.thrust_limit!r}")
            set_("thrust_limit", model.tau_max.copy())
        elif self.thrust_limit is not None:
            set_("thrust_limit", _checks.vector("thrust_limit", self.thrust_limit, 3, 0.0, strict=True, unit="[N, N, N m]",
                                                maximum=MAX_THRUST_FACTOR * model.tau_max))
        if self.thrust_rate_limit is not None:
            set_("thrust_rate_limit", _checks.vector("thrust_rate_limit", self.thrust_rate_limit, 3, 0.0, strict=True,
                                                     unit="[N/s, N/s, N m/s]"))
        if self.thrust_time_constant is not None:
            set_("thrust_time_constant", _checks.vector("thrust_time_constant", self.thrust_time_constant, 3, 0.0,
                                                        unit="[s]", maximum=MAX_TIME_CONSTANT * time_scale))
        if self.thrusters is not None:
            rate, lag = thruster_preset(self.thrusters, model.tau_max if self.thrust_limit is None else
                                        self.thrust_limit, model.froude_scale)
            if self.thrust_rate_limit is None:
                set_("thrust_rate_limit", rate)
            if self.thrust_time_constant is None:
                set_("thrust_time_constant", lag)
        noise_top = np.array(MAX_NOISE) * [length_scale, 1.0, model.speed_scale, 1.0 / time_scale]
        set_("measurement_noise", _checks.vector("measurement_noise", self.measurement_noise, 4, 0.0,
                                                 unit="[m, rad, m/s, rad/s]", maximum=noise_top))
        set_("sensor", self._sensor(model))
        horizon = self.max_episode_steps * self.decision_dt
        slowest = float(max(self.sensor.latency.max(), self.sensor.update_period.max()))
        if slowest >= horizon:
            raise ValueError(f"the sensor's latency or update period ({slowest:g} s) must be shorter than the episode "
                             f"({self.max_episode_steps} steps of {self.decision_dt:g} s = {horizon:g} s): no "
                             "measurement would arrive")
        set_("plant_variation", PlantVariation.of(self.plant_variation))
        set_("max_position_error", _checks.positive(
            "max_position_error", 1000.0 * length_scale if self.max_position_error is None else self.max_position_error,
            maximum=MAX_POSITION_ERROR * length_scale))
        set_("init_position_range", _checks.number(
            "init_position_range", 0.2 * self.spacing if self.init_position_range is None else self.init_position_range,
            0.0, maximum=min(max_distance, self.max_position_error)))
        set_("init_heading_range", _checks.number("init_heading_range", self.init_heading_range, 0.0, maximum=math.pi))
        set_("init_speed_range", _checks.number(
            "init_speed_range", 0.2 * model.speed_scale if self.init_speed_range is None else self.init_speed_range, 0.0,
            maximum=MAX_START_SPEED * model.speed_scale))
        if not (self.safety_distance == -math.inf or isinstance(self.safety_distance, (int, float, np.floating))
                and not isinstance(self.safety_distance, bool) and math.isfinite(self.safety_distance)
                and abs(self.safety_distance) <= max_distance):
            raise ValueError(f"safety_distance must be metres of hull clearance in [-{max_distance:g}, {max_distance:g}] "
                             f"or -inf (no collisions), got {self.safety_distance!r}")
        set_("safety_distance", float(self.safety_distance))
        if self.n_vessels > 1:
            closest = nearest_clearance(offsets, model.length, model.beam)
            if closest <= max(self.safety_distance, 0.0):
                raise ValueError(
                    f"the formation puts two slots' hulls {closest:.3g} m apart (clearance of {model.length:g} m x "
                    f"{model.beam:g} m hulls), not more than safety_distance ({max(self.safety_distance, 0.0):.3g} m): "
                    "every episode would start in a collision; increase spacing or use fewer vessels or another "
                    "shape")
        if not isinstance(self.reward_weights, RewardWeights):
            if not isinstance(self.reward_weights, dict):
                raise ValueError(f"reward_weights must be a RewardWeights or a dict, got {self.reward_weights!r}")
            unknown = sorted(set(self.reward_weights) - {f.name for f in fields(RewardWeights)})
            if unknown:
                raise ValueError(f"unknown reward_weights {unknown}; known: {[f.name for f in fields(RewardWeights)]}")
            set_("reward_weights", RewardWeights(**self.reward_weights))
        set_("team_reward", _checks.boolean("team_reward", self.team_reward))
        _checks.boolean("observe_time", self.observe_time)
        _checks.boolean("expert_labels", self.expert_labels)
        if _checks.boolean("observe_base_estimates", self.observe_base_estimates) and (
                self.action_mode != "residual" or self.base_controller not in ("eso_dsc", "eso_dsc_robust")):
            raise ValueError("observe_base_estimates=True needs action_mode='residual' and an observer to read "
                             "(base_controller 'eso_dsc' or 'eso_dsc_robust'), got "
                             f"{self.action_mode!r} and {self.base_controller!r}")
        set_("settle_after", _checks.number(
            "settle_after", 100.0 * time_scale if self.settle_after is None else self.settle_after, 0.0))
        set_("near_miss_distance", _checks.number(
            "near_miss_distance", 0.5 * model.length if self.near_miss_distance is None else self.near_miss_distance,
            0.0, maximum=max_distance))
        if self.n_neighbours is None:
            set_("n_neighbours", min(2, self.n_vessels - 1))
        else:
            set_("n_neighbours", _checks.integer("n_neighbours", self.n_neighbours, 0, self.n_vessels - 1))
        set_("expert_gains", get_gains(self.expert_gains if self.expert_gains is not None else
                                       "robust" if self.base_controller == "eso_dsc_robust" else "default"))
        set_("expert_model", self._expert_model(model))
        if self.render_mode not in (None, "human", "rgb_array"):
            raise ValueError(f"render_mode must be None, 'human' or 'rgb_array', got {self.render_mode!r}")
        if self.action_mode == "force" and self.thrust_limit is None:
            raise ValueError("action_mode='force' scales actions by thrust_limit; it cannot be None")

    def _sensor(self, model: VesselModel) -> Sensor:
        if self.sensor is None:
            return Sensor(noise_std=self.measurement_noise)
        if np.any(self.measurement_noise > 0):
            raise ValueError("give either measurement_noise or sensor, not both (sensor's noise_std is the "
                             f"measurement noise), got measurement_noise={self.measurement_noise.tolist()} and "
                             f"sensor={self.sensor!r}")
        if isinstance(self.sensor, dict):
            unknown = sorted(set(self.sensor) - set(SENSOR_FIELDS))
            if unknown:
                raise ValueError(f"unknown sensor field(s) {unknown}; known: {list(SENSOR_FIELDS)}")
            return Sensor(**self.sensor)
        if not isinstance(self.sensor, (str, Sensor)):
            raise ValueError(f"sensor must be None, a preset name ({sorted(SENSOR_PRESETS)}), a Sensor or a dict, "
                             f"got {self.sensor!r}")
        return sensor_preset(self.sensor, model.froude_scale)

    def _expert_model(self, model: VesselModel) -> VesselModel:
        spec = self.expert_model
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

    @staticmethod
    def build(config: "FormationConfig | None" = None, **kwargs) -> "FormationConfig":
        """A config from keyword arguments (unknown names are an error that lists the known ones).

        ``scenario="NAME"`` starts from that scenario of the suite (:mod:`marine_formation.scenarios`);
        explicit keyword arguments override its values."""
        known = {f.name for f in fields(FormationConfig)}
        unknown = sorted(set(kwargs) - known)
        if unknown:
            raise ValueError(f"unknown option(s) {unknown}; known options: {sorted(known)}")
        explicit = set(kwargs)
        if kwargs.get("scenario") is not None:
            from ..scenarios import scenario_options

            kwargs = {**scenario_options(kwargs["scenario"]), **kwargs}
        if config is not None:
            base = {f.name: getattr(config, f.name) for f in fields(FormationConfig)}
            base.update(kwargs)
            kwargs = base
        built = FormationConfig(**kwargs)
        idle = built.idle_options(explicit)
        if idle:
            raise ValueError(f"option(s) with no effect here: {idle}")
        if "settle_after" in explicit and built.settle_after >= built.episode_seconds:
            raise ValueError(f"settle_after ({built.settle_after:g} s) must fall inside the episode "
                             f"({built.episode_seconds:g} s), or no settled sample is ever taken")
        return built

    def idle_options(self, given) -> dict[str, str]:
        """Of the option names ``given``, those this config ignores, with the reason (a scenario's own options
        are never counted: a suite scenario serves every mode)."""
        why = {}
        if self.action_mode == "force" and not self.expert_labels:
            for name in ("base_controller", "expert_gains", "expert_model", "residual_gain"):
                why[name] = "force mode runs no base controller (action_mode='residual', or expert_labels=True)"
        if self.action_mode == "force":
            why["residual_gain"] = "force mode scales actions by thrust_limit, not residual_gain"
        if self.base_controller == "pd" and "expert_gains" not in why:
            why["expert_gains"] = "the 'pd' base has no ESO + DSC gains"
        if self.action_mode == "residual":
            why["expert_labels"] = "residual mode labels every step already (info['expert_action'])"
        return {k: v for k, v in why.items() if k in set(given)}
