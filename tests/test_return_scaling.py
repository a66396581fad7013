"""torchrl_ppo.py's reward scaling against Stable-Baselines3's own ``VecNormalize`` on the same reward streams."""

import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "baselines"))

from torchrl_ppo import ReturnScaler  # noqa: E402


class Scripted(gym.Env):
    """Pays ``rewards[t]`` at its ``t``-th step and ends its episode where ``dones[t]``."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def __init__(self, rewards, dones):
        self.rewards, self.dones, self.t = rewards, dones, 0

    def reset(self, *, seed=None, options=None):
        return np.zeros(1, np.float32), {}

    def step(self, action):
        r, d = self.rewards[self.t], self.dones[self.t]
        self.t += 1
        return np.zeros(1, np.float32), float(r), bool(d), False, {}


def test_scaled_rewards_are_vecnormalizes_across_batches():
    rng = np.random.default_rng(3)
    streams, steps, gamma = 4, 60, 0.97
    rewards = rng.normal(2.0, 3.0, (streams, steps)) * rng.choice([0.1, 10.0], (streams, 1))
    dones = rng.random((streams, steps)) < 0.08
    venv = VecNormalize(DummyVecEnv([lambda k=k: Scripted(rewards[k], dones[k]) for k in range(streams)]),
                        norm_obs=False, norm_reward=True, gamma=gamma)
    venv.reset()
    expected = np.stack([venv.step(np.zeros((streams, 1), np.float32))[1] for _ in range(steps)], axis=1)
    scaler = ReturnScaler(gamma)
    ours = np.concatenate([scaler(rewards[:, :25], dones[:, :25]), scaler(rewards[:, 25:], dones[:, 25:])], axis=1)
    np.testing.assert_allclose(ours, expected, rtol=1e-5)
    assert not np.allclose(ours, rewards)  # scaled, not passed through


def test_scaled_rewards_are_clipped():
    scaler = ReturnScaler(0.9, clip=2.0)
    scaled = scaler(np.array([[1.0, 1.0, 1.0, 1e6]]), np.zeros((1, 4), bool))
    assert scaled.max() == 2.0
