"""SuperSuit + SB3, SuperSuit's documented path, beside the project's own SharedPolicyVecEnv; the lazy
imports of marine_formation.integrations. (RLlib and TorchRL run in their own venvs: tests/compat.)"""

import sys

import numpy as np
import pytest

from marine_formation.envs.sb3 import SharedPolicyVecEnv
from marine_formation.integrations import supersuit_vec_env


def _play(venv, seed, steps):
    venv.seed(seed)
    out = [venv.reset()]
    for t in range(steps):
        action = np.random.default_rng(t).uniform(-1, 1, (venv.num_envs, 3)).astype(np.float32)
        obs, rew, done, info = venv.step(action)
        out.append((obs, rew, np.asarray(done, bool),
                    [i.get("terminal_observation") for i in info], [i.get("formation_rms") for i in info]))
    return out


@pytest.mark.parametrize("options", [dict(), dict(action_mode="residual", scenario="rtk")], ids=["force", "rtk"])
def test_supersuit_steps_like_shared_policy_vec_env(options):
    """One fleet, the same seed and actions: the two VecEnvs agree to the bit through two episode ends
    (observations, rewards, dones, terminal observations and episode metrics)."""
    a = _play(supersuit_vec_env(1, max_episode_steps=10, **options), 5, 22)
    b = _play(SharedPolicyVecEnv(1, max_episode_steps=10, **options), 5, 22)
    np.testing.assert_array_equal(a[0], b[0])
    for x, y in zip(a[1:], b[1:]):
        for u, v in zip(x[:3], y[:3]):
            np.testing.assert_array_equal(u, v)
        for u, v in zip(x[3] + x[4], y[3] + y[4]):
            assert (u is None and v is None) or np.array_equal(u, v)
    assert sum(bool(x[2].all()) for x in a[1:]) == 2


def test_supersuit_vec_env_layout_and_sb3_training():
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    venv = supersuit_vec_env(2, n_vessels=3, max_episode_steps=20, action_mode="residual")
    assert venv.num_envs == 6 and venv.observation_space.shape == (21,)
    venv.seed(0)
    first = venv.reset()
    venv.seed(1)
    np.testing.assert_array_equal(venv.reset()[:3], first[3:])  # fleet f is seeded with s + f
    model = PPO("MlpPolicy", VecMonitor(venv), n_steps=16, batch_size=48, n_epochs=1, device="cpu", seed=0)
    model.learn(200)
    assert model.num_timesteps >= 200


def test_bad_fleet_count():
    with pytest.raises(ValueError, match="n_fleets"):
        supersuit_vec_env(0)


def test_missing_libraries_name_their_extra(monkeypatch):
    from marine_formation import integrations

    for module in ("ray", "ray.rllib", "ray.tune", "torchrl", "supersuit"):
        monkeypatch.setitem(sys.modules, module, None)  # import fails as if not installed
    with pytest.raises(ImportError, match=r"marine-formation\[rllib\]"):
        integrations.rllib_env({})
    with pytest.raises(ImportError, match=r"marine-formation\[rllib\]"):
        integrations.register_rllib()
    with pytest.raises(ImportError, match=r"marine-formation\[torchrl\]"):
        integrations.torchrl_env()
    with pytest.raises(ImportError, match=r"marine-formation\[supersuit\]"):
        integrations.supersuit_vec_env()


def test_rllibs_fleet_env_keeps_only_the_episode_metrics_in_its_infos():
    """The RLlib fleet creator's env is the vector env with the per-step diagnostics left out of its infos: the
    same observations, rewards and episode ends through an autoreset, and at the step an episode ends exactly the
    episode metrics (Gymnasium's masked layout) of the plain vector env, as the vessel formulation gives them."""
    from marine_formation.envs import MarineFormationVectorEnv
    from marine_formation.integrations import rllib_fleet_env
    from marine_formation.metrics import EPISODE_METRICS

    wrapped, plain = rllib_fleet_env({"num_envs": 2, "max_episode_steps": 4}), MarineFormationVectorEnv(2, max_episode_steps=4)
    (obs_w, info_w), (obs_p, info_p) = wrapped.reset(seed=3), plain.reset(seed=3)
    np.testing.assert_array_equal(obs_w, obs_p)
    assert info_w == {} and {"tau_applied", "position_error"} <= set(info_p)
    ends = 0
    for t in range(9):
        action = np.random.default_rng(t).uniform(-1, 1, plain.action_space.shape).astype(np.float32)
        *out_w, info_w = wrapped.step(action)
        *out_p, info_p = plain.step(action)
        for a, b in zip(out_w, out_p):
            np.testing.assert_array_equal(a, b)
        assert "tau_applied" in info_p and "tau_applied" not in info_w
        episode = {k: v for k, v in info_p.items() if k.lstrip("_") in EPISODE_METRICS}
        assert info_w.keys() == episode.keys()
        for k in episode:
            np.testing.assert_array_equal(info_w[k], episode[k])
        ends += "formation_rms_settled" in info_w
    assert ends == 2  # steps 4 and 9 end both fleets' episodes
