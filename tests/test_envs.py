"""API conformance of the PettingZoo, Gymnasium and SB3 views (the libraries' own checkers)."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test

import marine_formation

CONFIGS = [
    dict(),
    dict(n_vessels=1, path="straight"),
    dict(n_vessels=5, formation="wedge", path="circle", action_mode="residual"),
    dict(n_vessels=4, formation="diamond", measurement_noise=(0.5, 0.01, 0.05, 0.001), thrust_rate_limit=(1e5, 1e5, 1e6),
         model="cybership2", team_reward=True),
]


@pytest.mark.parametrize("config", CONFIGS, ids=lambda c: ",".join(f"{k}" for k in c) or "default")
def test_pettingzoo_parallel_api(config):
    parallel_api_test(marine_formation.parallel_env(max_episode_steps=60, **config), num_cycles=80)


@pytest.mark.parametrize("config", CONFIGS[:3], ids=lambda c: ",".join(f"{k}" for k in c) or "default")
def test_pettingzoo_parallel_seed(config):
    parallel_seed_test(lambda: marine_formation.parallel_env(max_episode_steps=40, **config), num_cycles=60)


def test_pettingzoo_aec_api():
    api_test(marine_formation.env(max_episode_steps=30), num_cycles=40)


def test_spaces_are_cached_and_state_is_available():
    env = marine_formation.parallel_env(n_vessels=3)
    env.reset(seed=0)
    assert env.observation_space("vessel_1") is env.observation_space("vessel_1")
    assert env.action_space("vessel_0") is env.action_space("vessel_2")
    s = env.state()
    assert env.state_space.contains(s)
    with pytest.raises(ValueError, match="unknown agent 'boat'"):
        env.observation_space("boat")


@pytest.mark.parametrize("env_id", sorted(marine_formation.ENV_IDS))
def test_gymnasium_checker_and_sb3_checker(env_id):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(env_id)
    gym_check_env(env.unwrapped)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # SB3's checker warns about anything it dislikes
        sb3_check_env(gym.make(env_id).unwrapped)
    assert env.spec.max_episode_steps == marine_formation.MAX_EPISODE_STEPS
    assert gym.make(f"marine_formation:{env_id}").unwrapped.config.n_vessels == env.unwrapped.config.n_vessels


@pytest.mark.parametrize("env_id", sorted(marine_formation.ENV_IDS))
def test_sb3_ppo_learns_a_few_steps(env_id):
    from stable_baselines3 import PPO

    env = gym.make(env_id, max_episode_steps=50)
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=32, n_epochs=1, seed=0, device="cpu")
    model.learn(128)
    action, _ = model.predict(env.reset(seed=0)[0], deterministic=True)
    assert env.action_space.contains(action)


def test_bad_actions_are_reported_clearly():
    env = marine_formation.parallel_env()
    env.reset(seed=0)
    zero = {a: np.zeros(3) for a in env.agents}
    with pytest.raises(ValueError, match=r"missing \['vessel_2'\]"):
        env.step({k: v for k, v in zero.items() if k != "vessel_2"})
    with pytest.raises(ValueError, match=r"unexpected \['vessel_9'\]"):
        env.step({**zero, "vessel_9": np.zeros(3)})
    with pytest.raises(ValueError, match=r"shape \(3,\); got \{.vessel_0.: \(2,\)\}"):
        env.step({**zero, "vessel_0": np.zeros(2)})
    with pytest.raises(ValueError, match="finite"):
        env.step({**zero, "vessel_1": np.array([0.0, np.nan, 0.0])})
    _, _, _, _, infos = env.step({**zero, "vessel_1": np.array([3.0, 0.0, -0.5])})
    assert infos["vessel_1"]["action_clipped"] and not infos["vessel_0"]["action_clipped"]
    assert infos["vessel_1"]["tau_applied"][0] == pytest.approx(env.config.resolved.thrust_limit[0])


@pytest.mark.parametrize("kwargs, message", [
    ({"n_vessels": 0}, "n_vessels"),
    ({"speed": 3}, r"unknown option\(s\) \['speed'\]"),
    ({"action_mode": "torque"}, "action_mode"),
    ({"decision_dt": 0.25}, "whole multiple"),
    ({"formation": "blob"}, "unknown formation shape"),
    ({"thrust_limit": None}, "cannot be None"),
    ({"thrust_limit": (1, -1, 1)}, "thrust_limit"),
    ({"measurement_noise": (0.1, 0.1)}, "measurement_noise"),
    ({"reward_weights": {"position": -1}}, "position"),
    ({"render_mode": "ansi"}, "render_mode"),
    ({"model": "queen_mary"}, "unknown vessel model"),
    ({"disturbance": "hurricane"}, "hurricane"),
])
def test_invalid_configuration_fails_at_construction(kwargs, message):
    with pytest.raises(ValueError, match=message):
        marine_formation.parallel_env(**kwargs)


def test_collision_terminates_and_truncation_is_separate():
    env = marine_formation.parallel_env(n_vessels=2, spacing=100.0)
    eta = np.array([[0.0, 0.0, 0.0], [0.0, 5.0, 0.0]])  # 5 m apart: inside a quarter hull length
    env.reset(seed=0, options={"eta": eta, "nu": np.zeros((2, 3))})
    _, rewards, term, trunc, infos = env.step({a: np.zeros(3) for a in env.agents})
    assert all(term.values()) and not any(trunc.values()) and infos["vessel_0"]["collision"]
    assert 0.0 <= rewards["vessel_0"] <= env.config.resolved.decision_dt  # no penalty: the steps not lived are forgone
    assert env.agents == []

    env = marine_formation.parallel_env(max_episode_steps=3)
    env.reset(seed=0)
    for k in range(3):
        _, _, term, trunc, _ = env.step({a: np.zeros(3) for a in env.agents})
    assert all(trunc.values()) and not any(term.values())


def test_leaving_the_formation_terminates_and_is_not_called_divergence():
    env = marine_formation.parallel_env(max_position_error=60.0, init_position_range=0.0)
    env.reset(seed=0)
    for _ in range(400):
        _, _, term, _, infos = env.step({a: np.array([-1.0, 1.0, 0.0]) for a in env.agents})
        if any(term.values()):
            break
    assert all(term.values()) and infos["vessel_0"]["formation_lost"] and not infos["vessel_0"]["diverged"]
    assert max(infos[a]["position_error"] for a in infos) > 60.0


def test_team_reward_is_shared():
    env = marine_formation.parallel_env(team_reward=True)
    env.reset(seed=1)
    _, rewards, *_ = env.step({a: np.zeros(3) for a in env.agents})
    assert len(set(rewards.values())) == 1


def test_observations_come_from_noisy_measurements():
    clean = marine_formation.parallel_env()
    noisy = marine_formation.parallel_env(measurement_noise=(2.0, 0.0, 0.0, 0.0))
    o1, i1 = clean.reset(seed=3)
    o2, i2 = noisy.reset(seed=3)
    assert np.array_equal(clean.state(), noisy.state())  # same truth
    assert not np.allclose(o1["vessel_0"][:2], o2["vessel_0"][:2])
    assert np.allclose(i1["vessel_0"]["measurement"][1:3], i2["vessel_0"]["measurement"][1:3], atol=10.0)


def test_rgb_array_rendering_changes_as_vessels_move():
    env = marine_formation.parallel_env(render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    for _ in range(20):
        env.step({a: np.array([1.0, 0.0, 0.0]) for a in env.agents})
    later = env.render()
    env.close()
    assert first.shape == later.shape and first.shape[2] == 3 and first.dtype == np.uint8
    assert first.shape[0] >= 200 and not np.array_equal(first, later)


def test_residual_with_zero_action_is_the_expert():
    env = gym.make("MarineFormationResidual-v5").unwrapped
    _, info = env.reset(seed=0)
    for _ in range(400):  # 200 s
        _, _, term, trunc, info = env.step(np.zeros(9))
        assert not term
        assert np.allclose(info["tau_applied"], np.clip(info["tau_expert"], -env.config.resolved.thrust_limit,
                                                        env.config.resolved.thrust_limit))
    assert info["position_error"].max() < 1.0  # measured: ~0.03 m after 200 s under the default disturbance


@pytest.mark.parametrize("config", [
    dict(n_vessels=50, formation="circle", spacing=700.0),
    dict(model="cybership2", path="figure_eight", n_vessels=3, action_mode="residual"),
    dict(model="fss_supply", formation="column", n_vessels=4, disturbance="paper"),
])
def test_large_fleets_and_other_models_run_and_stay_finite(config):
    env = marine_formation.parallel_env(max_episode_steps=30, **config)
    obs, _ = env.reset(seed=0)
    assert len(obs) == env.config.n_vessels
    while env.agents:
        obs, rewards, *_ = env.step({a: np.zeros(3) for a in env.agents})
        assert all(np.isfinite(o).all() and env.observation_space(a).contains(o) for a, o in obs.items())
        assert all(np.isfinite(r) for r in rewards.values())


def test_reset_clears_the_previous_episode_and_checks_its_options():
    env = marine_formation.parallel_env(max_position_error=60.0, init_position_range=0.0)
    env.reset(seed=0)
    while env.agents:
        _, _, term, _, infos = env.step({a: np.array([-1.0, 1.0, 0.0]) for a in env.agents})
    assert infos["vessel_0"]["formation_lost"]
    _, infos = env.reset(seed=1)
    assert not infos["vessel_0"]["formation_lost"] and not infos["vessel_0"]["collision"]
    with pytest.raises(ValueError, match=r"reset option 'eta' must have shape \(3, 3\)"):
        env.reset(options={"eta": np.zeros((2, 3))})
    with pytest.raises(ValueError, match="finite"):
        env.reset(options={"nu": np.full((3, 3), np.inf)})


def test_long_episodes_read_the_reference_beyond_the_shared_table():
    # the expert (residual, a = 0) keeps the fleet in formation for the whole run
    env = marine_formation.parallel_env(max_episode_steps=10**9, action_mode="residual")  # no table of 10^9 steps
    env.reset(seed=0)
    table = env.task.loop.reference
    assert table.length * 3 * 9 * 8 <= 16e6  # bounded
    for _ in range(table.length // 5 + 3):
        env.step({a: np.zeros(3) for a in env.agents})
    assert env.task.loop.clock[0] > table.length
    slot = env.task.slots().eta[0]
    assert np.allclose(slot, env.config.resolved.mission.reference(env.task.sim.t[0]).eta)
    obs, _ = env.reset(seed=0)  # the observation reads the same slot the mission gives
    assert np.isfinite(obs["vessel_0"]).all()


def test_thrust_rate_limit_bounds_the_change_per_control_period():
    rate = np.array([1e5, 5e4, 1e6])
    env = marine_formation.parallel_env(thrust_rate_limit=rate, decision_dt=0.1)  # one control period a step
    env.reset(seed=0)
    previous, history = np.zeros((3, 3)), []
    for k in range(30):
        sign = 1.0 if (k // 10) % 2 == 0 else -1.0
        _, _, _, _, infos = env.step({a: np.full(3, sign) for a in env.agents})
        tau = np.stack([infos[a]["tau_applied"] for a in env.possible_agents])
        assert np.all(np.abs(tau - previous) <= rate * 0.1 * (1 + 1e-12))
        previous = tau
        history.append(tau)
    # full demand far above what the rate allows: a ramp at exactly the rate, up then down
    assert np.allclose(history[9][:, 0], 10 * rate[0] * 0.1)
    assert np.allclose(history[19][:, 0], 0.0, atol=1e-6)
