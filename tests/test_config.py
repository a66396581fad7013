"""The config is a spec and a resolved record: every option and every scenario round-trips through
``config=``, ``dataclasses.replace`` and pickling, and a replaced option re-derives what depends on it."""

from __future__ import annotations

import dataclasses
import pickle

import numpy as np
import pytest

import marine_formation as mf
from marine_formation.envs.config import FormationConfig, ResolvedConfig
from marine_formation.scenarios import SUITE

# A value other than the default for every option (the test below fails when an option is added without one).
NON_DEFAULT = {
    "n_vessels": 4, "formation": "wedge", "spacing": 150.0, "path": "straight", "model": "cybership2",
    "disturbance": "none", "wind": "per_vessel", "physics_dt": 0.05, "control_dt": 0.1, "decision_dt": 1.0, "max_episode_steps": 300,
    "action_mode": "residual", "residual_gain": 0.3, "thrust_limit": [1.0e5, 1.0e5, 1.0e6],
    "thrust_rate_limit": [1.0e4, 1.0e4, 1.0e5], "measurement_noise": (0.5, 0.01, 0.02, 0.001),
    "init_position_range": 5.0, "init_heading_range": 0.1, "init_speed_range": 0.05, "safety_distance": 1.0,
    "max_position_error": 500.0, "reward_weights": {"position": 2.0}, "team_reward": True, "settle_after": 50.0,
    "near_miss_distance": 3.0, "n_neighbours": 1, "neighbour_rule": "nearest", "expert_gains": "robust", "base_controller": "eso_dsc_robust",
    "observe_base_estimates": True, "observe_base_history": 2, "observe_thrust_history": 3, "observe_time": True, "expert_labels": True, "expert_model": {"mass": 1.2},
    "thrust_time_constant": [2.0, 2.0, 2.0], "thrusters": "dp", "sensor": "rtk", "plant_variation":
    {"mass": (0.9, 1.1), "damping": (0.8, 1.2)}, "scenario": "nominal", "render_mode": "rgb_array",
    "observe_scenario": True, "explicit": ("spacing",), "hazards": "island", "observe_hazards": 2,
}
# Options that a NON_DEFAULT of another option rules out, tried with a compatible partner instead.
PARTNERS = {
    "expert_labels": {"action_mode": "force"},  # residual mode labels every step already
    "observe_base_estimates": {"action_mode": "residual"},
    "observe_base_history": {"action_mode": "residual"},
    "expert_gains": {"action_mode": "residual"},
    "base_controller": {"action_mode": "residual"},
    "residual_gain": {"action_mode": "residual"},
    "expert_model": {"action_mode": "residual"},
    "path": {"n_vessels": 3},
    "model": {},
    "observe_scenario": {"scenario": "nominal,rtk"},  # needs a mixture
}


def same(a, b) -> bool:
    """Equal values, arrays compared element by element, records field by field."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.array_equal(np.asarray(a), np.asarray(b))
    if type(a) is not type(b):
        return False
    if dataclasses.is_dataclass(a):
        return all(same(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a))
    if isinstance(a, (tuple, list)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if hasattr(a, "__dict__"):
        return same(vars(a), vars(b))
    return a == b or (a != a and b != b)


def round_trips(config: FormationConfig) -> None:
    again = {
        "config=": mf.parallel_env(config=config).config,
        "replace": dataclasses.replace(config),
        "pickle": pickle.loads(pickle.dumps(config)),
        "build": FormationConfig.build(config),
    }
    for how, other in again.items():
        assert same(other.resolved, config.resolved), how
        assert all(same(getattr(other, f.name), getattr(config, f.name)) for f in dataclasses.fields(config)), how


def test_every_option_has_a_non_default_example():
    assert set(NON_DEFAULT) == {f.name for f in dataclasses.fields(FormationConfig)}


@pytest.mark.parametrize("option", sorted(NON_DEFAULT))
def test_every_option_round_trips(option):
    config = FormationConfig.build(**PARTNERS.get(option, {}), **{option: NON_DEFAULT[option]})
    round_trips(config)


@pytest.mark.parametrize("name", sorted(SUITE))
@pytest.mark.parametrize("mode", ["force", "residual"])
def test_every_scenario_round_trips_and_runs_the_same(name, mode):
    env = mf.parallel_env(scenario=name, action_mode=mode)
    round_trips(env.config)
    twin = mf.parallel_env(config=pickle.loads(pickle.dumps(env.config)))
    a, _ = env.reset(seed=3)
    b, _ = twin.reset(seed=3)
    for _ in range(3):
        actions = {ag: np.full(3, 0.3, dtype=np.float32) for ag in env.agents}
        a, ra, *_ = env.step(actions)
        b, rb, *_ = twin.step(actions)
    assert all(np.array_equal(a[ag], b[ag]) for ag in a) and ra == rb


def test_measurement_noise_round_trips_and_replace_rederives_dependent_defaults():
    env = mf.parallel_env(measurement_noise=(0.5, 0.01, 0.0, 0.0))
    config = env.config
    assert config.resolved.sensor.noise_std[0] == 0.5
    round_trips(config)  # used to raise "give either measurement_noise or sensor, not both"
    wider = dataclasses.replace(config, spacing=200.0)
    assert config.resolved.init_position_range == pytest.approx(20.0)  # 0.2 x spacing
    assert wider.resolved.init_position_range == pytest.approx(40.0)
    model = dataclasses.replace(config, model="cybership2")
    assert np.array_equal(model.resolved.thrust_limit, model.resolved.model.tau_max)
    assert not np.array_equal(model.resolved.thrust_limit, config.resolved.thrust_limit)
    assert config.spacing is None and config.thrust_limit == "model"  # the spec keeps what was given


def test_the_spec_is_frozen_and_the_record_is_resolved_once():
    config = FormationConfig()
    with pytest.raises(dataclasses.FrozenInstanceError):
        config.spacing = 5.0
    assert isinstance(config.resolved, ResolvedConfig) and config.resolved is config.resolved
    with pytest.raises(ValueError, match="spacing"):
        dataclasses.replace(config, spacing=-1.0)  # a bad replacement fails at construction


def _resolved_or_error(**options):
    try:
        return FormationConfig.build(**options).resolved
    except ValueError as exc:
        return exc


@pytest.mark.parametrize("given", ["non-default", "default"])
def test_mixture_members_honour_every_explicit_option_as_the_single_scenario_form_does(given):
    defaults = {f.name: (f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default)
                for f in dataclasses.fields(FormationConfig)}
    checked = 0
    for option in sorted(set(NON_DEFAULT) - {"scenario", "observe_scenario", "explicit", "render_mode"}):
        options = {**PARTNERS.get(option, {}), option: NON_DEFAULT[option] if given == "non-default" else
                   defaults[option]}
        for member in SUITE:
            other = "paper" if member == "nominal" else "nominal"
            single = _resolved_or_error(scenario=member, **options)
            if isinstance(_resolved_or_error(scenario=other, **options), ValueError):
                continue  # the mixture cannot be built for the partner's sake
            try:
                mixed = FormationConfig.build(scenario=f"{member}:1,{other}:1", **options).members()[0].resolved
            except ValueError as exc:
                mixed = exc
            if isinstance(single, ValueError):
                assert isinstance(mixed, ValueError), (option, member)
                continue
            assert not isinstance(mixed, ValueError), (option, member, mixed)
            differing = [f.name for f in dataclasses.fields(ResolvedConfig)
                         if f.name not in ("scenario", "mixture")
                         and not same(getattr(mixed, f.name), getattr(single, f.name))]
            assert not differing, (option, member, differing)
            checked += 1
    assert checked > 400


def test_a_mixture_keeps_an_explicit_default_over_a_members_own_value():
    hard = mf.parallel_env(scenario="hard:1,nominal:0", sensor=None).config.members()[0].resolved
    assert same(hard.sensor, FormationConfig.build(sensor=None).resolved.sensor)  # not hard's rtk
    light = mf.parallel_env(scenario="mismatch:1,nominal:0", action_mode="residual", expert_model=None)
    assert light.config.members()[0].resolved.expert_model.name == light.config.resolved.model.name
    fleets = mf.parallel_env(scenario="fleet10,nominal", n_vessels=3)
    assert [m.n_vessels for m in fleets.config.members()] == [3, 3]
