"""Centralised Gymnasium env: the whole fleet's joint observation and action."""

from __future__ import annotations

import numpy as np
import gymnasium as gym
from gymnasium import spaces

from .. import _checks
from .config import FormationConfig
from .rendering import RenderMixin
from .mixture import make_task
from .task import OBS_CLIP


def _time_limit_of_gymnasium_make() -> int | None:
    """The ``max_episode_steps`` given to ``gymnasium.make`` if it is constructing this env, else None.

    ``gymnasium.make(ID, max_episode_steps=N)`` wraps the env in a ``TimeLimit`` of N but does not pass N
    to the env, which needs it for its own truncation and its elapsed-time observation. Gymnasium offers no hook for this (registered
    ``additional_wrappers`` are refused by ``make_vec`` with a vector entry point), so the value is read from
    ``make``'s frame; with any other caller, or a Gymnasium whose ``make`` has no such argument, the env keeps
    its configured length. ``tests/test_task.py`` checks the behaviour on the installed Gymnasium.
    """
    import inspect

    from gymnasium.envs import registration

    frame = inspect.currentframe()
    try:
        while frame is not None:
            if frame.f_code is registration.make.__code__:
                steps = frame.f_locals.get("max_episode_steps")
                if isinstance(steps, (bool, np.bool_)):
                    raise ValueError(f"max_episode_steps must be an integer >= 1, got {steps!r}")
                return int(steps) if isinstance(steps, (int, np.integer)) and steps > 0 else None
            frame = frame.f_back
        return None
    finally:
        del frame


class MarineFormationEnv(RenderMixin, gym.Env):
    """The formation task of :class:`~marine_formation.envs.parallel.MarineFormationParallelEnv`
    as one Gymnasium agent controlling every vessel.

    Observation: the per-vessel observations (see that class's table) concatenated,
    ``Box(-10, 10, (n_vessels * obs_dim,), float32)``. Action: the per-vessel
    actions concatenated, ``Box(-1, 1, (n_vessels * 3,), float32)``. Reward: the
    mean of the per-vessel rewards. ``terminated`` / ``truncated`` and the
    arguments are those of the parallel env; ``info`` holds the per-vessel arrays
    ``(n_vessels, ...)``.

    Registered as ``MarineFormation-v5`` (force mode), ``MarineFormationResidual-v5``
    (``action_mode="residual"``) and ``MarineVesselTracking-v5`` (one vessel), 1200 steps;
    ``gym.make(ID, max_episode_steps=N)`` gives the env itself N steps, as ``make_vec`` does.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(self, config: FormationConfig | None = None, **kwargs):
        if "max_episode_steps" not in kwargs and config is None:
            steps = _time_limit_of_gymnasium_make()
            if steps is not None:
                kwargs["max_episode_steps"] = steps
        self.config = FormationConfig.build(config, **kwargs)
        self.task = make_task(self.config, n_envs=1)
        V = self.config.n_vessels
        self.observation_space = spaces.Box(-OBS_CLIP, OBS_CLIP, (V * self.task.obs_dim,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (V * 3,), np.float32)
        self.render_mode = self.config.render_mode
        self._running = False

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=_checks.seed(seed))
        self.task.reset(None, [self.np_random], options)
        self._reset_renderer()
        self._running = True
        if self.render_mode == "human":
            self.render()
        return self.task.observations()[0].reshape(-1), self._info()

    def step(self, action):
        if not self._running:
            raise RuntimeError("step() called before reset() or after the episode ended (terminated or "
                               "truncated); call reset() first")
        a = _checks.real_array("action", action)
        if a.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape}, got {a.shape}")
        self.task.step(a.reshape(1, self.config.n_vessels, 3))
        obs = self.task.observations()[0].reshape(-1)
        reward = float(self.task.rewards()[0].mean())
        if self.render_mode == "human":
            self.render()
        term, trunc = bool(self.task.terminated[0]), bool(self.task.truncated[0])
        info = self._info()
        if term or trunc:
            self._running = False
            info.update(self.task.episode_metrics(0))
        return obs, reward, term, trunc, info

    def _info(self) -> dict:
        return {k: v[0] for k, v in self.task.infos().items()}
