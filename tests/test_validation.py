"""Bad input fails at construction (or at the call) with a message naming the option and what is allowed; what
is accepted keeps every output finite. The cases come from an independent fuzzing round's findings."""

import gymnasium as gym
import numpy as np
import pytest

import marine_formation
from marine_formation.envs.sb3 import SharedPolicyVecEnv

BAD_OPTIONS = [
    # booleans where a number is meant
    ({"thrust_limit": True}, "thrust_limit must be 3 finite numbers"),
    ({"expert_model": {"mass": True}, "action_mode": "residual"}, r"expert_model\['mass'\]"),
    ({"max_episode_steps": True}, "max_episode_steps must be an integer"),
    ({"spacing": True}, "spacing must be a finite number"),
    # beyond a physical or documented range
    ({"spacing": 1e300}, "spacing must be a finite number > 0 and <= 10000"),
    ({"init_position_range": 1e300}, "init_position_range must be a finite number >= 0 and <= 1000"),
    ({"reward_weights": {"position": 1e308}}, r"reward_weights\['position'\] must be a finite number >= 0 and <= 1000"),
    ({"reward_weights": {"positon": 1.0}}, r"unknown reward_weights \['positon'\]"),
    ({"plant_variation": {"mass": (50, 100)}}, "plant_variation.mass must satisfy 0.5 <= low <= high <= 2"),
    ({"expert_model": {"mass": 1e6}, "action_mode": "residual"}, r"expert_model\['mass'\].*<= 2"),
    ({"sensor": {"update_period": 1e9}}, "sensor update_period must be 4 finite numbers >= 0 and <= 60"),
    ({"sensor": {"latency": 5.0}, "max_episode_steps": 1}, "shorter than the episode"),
    ({"sensor": {"dropout": 0.999999}}, "sensor dropout must be 4 finite numbers >= 0 and <= 0.99"),
    ({"sensor": {"noise_std": 1e300}}, "sensor noise_std must be 4 finite numbers >= 0"),
    ({"measurement_noise": (1e300, 0, 0, 0)}, "measurement_noise must be 4 finite numbers >= 0"),
    ({"decision_dt": 1e7}, "decision_dt must be a finite number >= 0.001 and <= 60"),
    ({"n_vessels": 10**30}, "n_vessels must be an integer >= 1 and <= 100"),
    ({"residual_gain": 5.0, "action_mode": "residual"}, "residual_gain must be a finite number > 0 and <= 1"),
    ({"init_heading_range": 10.0}, "init_heading_range must be a finite number >= 0 and <= 3.14"),
    ({"thrust_time_constant": 1e9}, "thrust_time_constant must be 3 finite numbers >= 0 and <= 600"),
    ({"n_neighbours": 100}, "n_neighbours must be an integer >= 0 and <= 2"),
    ({"neighbour_rule": "closest"}, r"neighbour_rule must be one of \['index', 'nearest'\], got 'closest'"),
    ({"observe_base_history": 33, "action_mode": "residual"}, "observe_base_history must be an integer >= 0 and <= 32"),
    ({"observe_base_history": 1.5, "action_mode": "residual"}, "observe_base_history must be an integer"),
    ({"observe_base_history": 2}, r"observe_base_history=2 needs action_mode='residual'"),
    ({"observe_thrust_history": -1}, "observe_thrust_history must be an integer >= 0 and <= 32"),
    ({"observe_thrust_history": "2"}, "observe_thrust_history must be an integer"),
    ({"settle_after": 700.0}, r"settle_after \(700 s\) must fall inside the episode \(600 s\)"),
    # options that would have no effect in the mode chosen
    ({"expert_model": {"mass": 1.2}}, "no effect here.*expert_model"),
    ({"expert_gains": "paper"}, "no effect here.*expert_gains"),
    ({"residual_gain": 0.3}, "no effect here.*residual_gain"),
    ({"base_controller": "pd"}, "no effect here.*base_controller"),
    ({"action_mode": "residual", "base_controller": "pd", "expert_gains": "paper"}, "'pd' base has no ESO"),
    ({"action_mode": "residual", "expert_labels": True}, "residual mode labels every step"),
    # containers where a name is meant: the option named, not "unhashable type"
    ({"path": [1, 2]}, "path must be one of"),
    ({"model": {"mass": 1}}, "unknown vessel model"),
    ({"expert_gains": {}, "action_mode": "residual"}, "expert_gains must be one of"),
    ({"expert_model": [1.0], "action_mode": "residual"}, "unknown vessel model"),
    ({"thrusters": ["dp"]}, "thrusters must be one of"),
    ({"observe_base_estimates": True, "action_mode": "residual", "base_controller": "pd"},
     r"one of \['eso_dsc', 'eso_dsc_robust'\]"),
]


@pytest.mark.parametrize("kwargs, message", BAD_OPTIONS, ids=[str(k) for k, _ in BAD_OPTIONS])
def test_a_bad_option_fails_at_construction_naming_it(kwargs, message):
    with pytest.raises(ValueError, match=message):
        marine_formation.parallel_env(**kwargs)


def test_counts_of_envs_and_fleets_refuse_booleans_and_nan():
    for make in (lambda n: gym.make_vec("MarineFormation-v5", num_envs=n),
                 lambda n: SharedPolicyVecEnv(n_fleets=n)):
        for n in (True, float("nan"), 0, 2.5):
            with pytest.raises(ValueError, match="must be an integer >= 1"):
                make(n)
    with pytest.raises(ValueError, match="max_episode_steps must be an integer >= 1, got True"):
        gym.make("MarineFormation-v5", max_episode_steps=True)


def test_a_scenarios_own_options_serve_every_mode():
    """hard sets expert_model: a force-mode env of that scenario (the MPC's, a from-scratch policy's) is fine."""
    env = marine_formation.parallel_env(scenario="hard")
    assert env.config.action_mode == "force"
    env = marine_formation.parallel_env(config=env.config, max_episode_steps=5)  # a rebuild adds nothing idle
    assert env.config.max_episode_steps == 5


@pytest.mark.parametrize("actions, message", [
    ([[0.0, 0.0, 0.0]] * 3, "actions must be a dict"),
    (np.zeros((3, 3)), "actions must be a dict"),
    (None, "actions must be a dict"),
    ({f"vessel_{i}": ["0.5", "0", "0"] for i in range(3)}, "must hold real numbers"),
    ({f"vessel_{i}": np.array([1 + 1j, 0, 0]) for i in range(3)}, "must hold real numbers"),
    ({f"vessel_{i}": np.zeros(4) for i in range(3)}, r"shape \(3,\)"),
])
def test_the_parallel_env_refuses_actions_that_are_not_a_dict_of_real_triples(actions, message):
    env = marine_formation.parallel_env()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        env.step(actions)


@pytest.mark.parametrize("action", [np.array(["0.1"] * 9), np.zeros(9, dtype=complex), np.zeros(9, dtype=bool)])
def test_the_gym_and_vector_envs_refuse_non_real_actions(action):
    env = gym.make("MarineFormation-v5").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="must hold real numbers"):
        env.step(action)
    venv = gym.make_vec("MarineFormation-v5", num_envs=2)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match="must hold real numbers"):
        venv.step(np.stack([action, action]))


def test_reset_states_far_beyond_the_task_are_refused():
    env = marine_formation.parallel_env()
    slots = env.config.resolved.mission.reference(0.0).eta
    with pytest.raises(ValueError, match="beyond max_position_error"):
        env.reset(seed=0, options={"eta": slots + 1e300})
    with pytest.raises(ValueError, match="runaway speed"):
        env.reset(seed=0, options={"eta": slots, "nu": np.full((3, 3), 1e3)})


@pytest.mark.parametrize("kwargs", [
    {"spacing": 1e4, "max_position_error": 1e5, "init_position_range": 1e4},
    {"reward_weights": {"position": 1e3, "heading": 1e3, "effort": 1e3, "position_floor": 1e-9}},
    {"sensor": {"noise_std": (100.0, np.pi, 10.0, 1.0), "dropout": 0.99, "latency": 5.0}, "max_episode_steps": 40},
    {"plant_variation": {"mass": (0.5, 2.0), "damping": (0.5, 2.0)}, "decision_dt": 60.0, "max_episode_steps": 3},
])
def test_the_edges_of_the_accepted_ranges_keep_every_output_finite(kwargs):
    env = marine_formation.parallel_env(**{"max_episode_steps": 20, **kwargs})
    obs, infos = env.reset(seed=0)
    rng = np.random.default_rng(0)
    while env.agents:
        obs, rewards, _, _, infos = env.step({a: rng.uniform(-1, 1, 3) for a in env.agents})
        values = [np.asarray(v, dtype=float) for d in (obs, rewards) for v in d.values()]
        values += [np.asarray(v, dtype=float) for info in infos.values() for v in info.values()]
        assert all(np.isfinite(v).all() for v in values)
    assert np.isfinite(env.state()).all()
