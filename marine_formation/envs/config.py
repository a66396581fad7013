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
        for f in fields(self):
            strict = f.name.endswith("_floor")
            value = _checks.number(f"reward weight {f.name!r}", getattr(self, f.name), 0.0, strict=strict)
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
    n_neighbours: int = 2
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
        set_("n_vessels", _checks.integer("n_vessels", self.n_vessels, 1))
        set_("model", get_vessel_model(self.model))
        model: VesselModel = self.model
        length_scale = 1.0 / model.froude_scale
        set_("spacing", _checks.positive("spacing", 100.0 * length_scale if self.spacing is None else self.spacing))
        if isinstance(self.formation, str):
            offsets = formation_offsets(self.formation, self.n_vessels, self.spacing)
        else:
            offsets = check_offsets(self.formation, self.n_vessels)
        set_("mission", Mission(make_path(self.path, length_scale), offsets))
        set_("disturbance", as_components(self.disturbance))
        set_("n_physics_per_control", _checks.rate_ratio("control_dt", self.control_dt, "physics_dt", self.physics_dt))
        set_("n_control_per_decision", _checks.rate_ratio("decision_dt", self.decision_dt, "control_dt", self.control_dt))
        set_("max_episode_steps", _checks.integer("max_episode_steps", self.max_episode_steps, 1))
        _checks.choice("action_mode", self.action_mode, ACTION_MODES)
        _checks.choice("base_controller", self.base_controller, BASE_CONTROLLERS)
        set_("residual_gain", _checks.positive("residual_gain", self.residual_gain))
        if isinstance(self.thrust_limit, str):
            if self.thrust_limit != "model":
                raise ValueError(f"thrust_limit must be 'model', None or 3 positive numbers, got {self.thrust_limit!r}")
            set_("thrust_limit", model.tau_max.copy())
        elif self.thrust_limit is not None:
            set_("thrust_limit", _checks.vector("thrust_limit", self.thrust_limit, 3, 0.0, strict=True, unit="[N, N, N m]"))
        if self.thrust_rate_limit is not None:
            set_("thrust_rate_limit", _checks.vector("thrust_rate_limit", self.thrust_rate_limit, 3, 0.0, strict=True,
                                                     unit="[N/s, N/s, N m/s]"))
        if self.thrust_time_constant is not None:
            set_("thrust_time_constant", _checks.vector("thrust_time_constant", self.thrust_time_constant, 3, 0.0,
                                                        unit="[s]"))
        if self.thrusters is not None:
            rate, lag = thruster_preset(self.thrusters, model.tau_max if self.thrust_limit is None else
                                        self.thrust_limit, model.froude_scale)
            if self.thrust_rate_limit is None:
                set_("thrust_rate_limit", rate)
            if self.thrust_time_constant is None:
                set_("thrust_time_constant", lag)
        set_("measurement_noise", _checks.vector("measurement_noise", self.measurement_noise, 4, 0.0,
                                                 unit="[m, rad, m/s, rad/s]"))
        set_("sensor", self._sensor(model))
        set_("plant_variation", PlantVariation.of(self.plant_variation))
        set_("init_position_range", _checks.number(
            "init_position_range", 0.2 * self.spacing if self.init_position_range is None else self.init_position_range, 0.0))
        set_("init_heading_range", _checks.number("init_heading_range", self.init_heading_range, 0.0))
        set_("init_speed_range", _checks.number(
            "init_speed_range", 0.2 * model.speed_scale if self.init_speed_range is None else self.init_speed_range, 0.0))
        if not (self.safety_distance == -math.inf or isinstance(self.safety_distance, (int, float, np.floating))
                and math.isfinite(self.safety_distance)):
            raise ValueError(f"safety_distance must be a finite number of metres of hull clearance or -inf (no "
                             f"collisions), got {self.safety_distance!r}")
        set_("safety_distance", float(self.safety_distance))
        if self.n_vessels > 1:
            closest = nearest_clearance(offsets, model.length, model.beam)
            if closest <= max(self.safety_distance, 0.0):
                raise ValueError(
                    f"the formation puts two slots' hulls {closest:.3g} m apart (clearance of {model.length:g} m x "
                    f"{model.beam:g} m hulls), not more than safety_distance ({max(self.safety_distance, 0.0):.3g} m): "
                    "every episode would start in a collision; increase spacing or use fewer vessels or another "
                    "shape")
        set_("max_position_error", _checks.positive(
            "max_position_error", 1000.0 * length_scale if self.max_position_error is None else self.max_position_error))
        if not isinstance(self.reward_weights, RewardWeights):
            if not isinstance(self.reward_weights, dict):
                raise ValueError(f"reward_weights must be a RewardWeights or a dict, got {self.reward_weights!r}")
            set_("reward_weights", RewardWeights(**self.reward_weights))
        set_("team_reward", _checks.boolean("team_reward", self.team_reward))
        _checks.boolean("observe_time", self.observe_time)
        _checks.boolean("expert_labels", self.expert_labels)
        if _checks.boolean("observe_base_estimates", self.observe_base_estimates) and (
                self.action_mode != "residual" or self.base_controller not in ("eso_dsc", "eso_dsc_robust")):
            raise ValueError("observe_base_estimates=True needs action_mode='residual' and base_controller='eso_dsc' "
                             f"(an observer to read), got {self.action_mode!r} and {self.base_controller!r}")
        set_("settle_after", _checks.number(
            "settle_after", 100.0 * math.sqrt(length_scale) if self.settle_after is None else self.settle_after, 0.0))
        set_("near_miss_distance", _checks.number(
            "near_miss_distance", 0.5 * model.length if self.near_miss_distance is None else self.near_miss_distance,
            0.0))
        set_("n_neighbours", min(_checks.integer("n_neighbours", self.n_neighbours, 0), self.n_vessels - 1))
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
            return model.scaled(**{k: float(v) for k, v in spec.items()})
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
        if kwargs.get("scenario") is not None:
            from ..scenarios import scenario_options

            kwargs = {**scenario_options(kwargs["scenario"]), **kwargs}
        if config is not None:
            base = {f.name: getattr(config, f.name) for f in fields(FormationConfig)}
            base.update(kwargs)
            kwargs = base
        return FormationConfig(**kwargs)
