"""Wrappers for the centralised env."""

from __future__ import annotations

import numpy as np
import gymnasium as gym
from gymnasium import spaces

from ..control.base import MEASUREMENT_DIM


class MeasurementObservation(gym.ObservationWrapper):
    """Replace the learning observation by the fleet's raw measurement, flattened
    ``(n_vessels * 10,)`` float64: per vessel ``[t, eta, nu, tau_applied]`` (see
    ``marine_formation.control.base``). A controller built with
    ``action_scale=env.unwrapped.config.resolved.action_scale`` then scores with SB3's
    ``evaluate_policy`` like a learned policy::

        env = MeasurementObservation(gymnasium.make("MarineFormation-v5"))
        expert = ESODSC(cfg.model, cfg.mission, action_scale=cfg.action_scale)
        evaluate_policy(expert, env)
    """

    def __init__(self, env: gym.Env):
        super().__init__(env)
        n = env.unwrapped.config.n_vessels
        self.observation_space = spaces.Box(-np.inf, np.inf, (n * MEASUREMENT_DIM,), np.float64)

    def observation(self, observation):
        return self.env.unwrapped.task.measurements()[0].reshape(-1)

