"""A ``module:callable`` benchmark plugin used by the tests: a force-mode policy that pushes every vessel
gently ahead (the callable's ``env_options`` configure the env it receives)."""

import numpy as np


class Ahead:
    def __init__(self, env):
        self.shape = env.action_space.shape

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        a = np.zeros(self.shape, dtype=np.float32).reshape(-1, 3)
        a[:, 0] = 0.05
        return a.reshape(self.shape), None


def make_ahead(env):
    return Ahead(env)


make_ahead.env_options = {"action_mode": "force"}
