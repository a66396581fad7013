"""Residuals that shape the base controller's own command: the sway and yaw command replaced by the mean of its last
``window`` commands (:class:`MovingAverage`) or a first-order low-pass of it (:class:`LowPass`). What the shipped
gated generalist was fitted to on ``hard``, where the robust expert's wave-frequency command spends the slow
thrusters' rate limit (experiments/learning-log.md); ``baselines/train.py --start-average K`` fits a policy's mean to it."""

from __future__ import annotations

import numpy as np

SWAY_YAW = [1, 2]


def observation_blocks(env) -> tuple[int, int, slice, slice]:
    """``(n_vessels, obs_dim, applied thrust, base command)`` of the centralised env's flat observation."""
    from ..envs.outputs import thrust_column

    task = env.unwrapped.task
    n, dim = task.n_vessels, task.obs_dim
    k = thrust_column(task.neighbours.shape[1])
    return n, dim, slice(k, k + 3), slice(k + 3, k + 6)


def shaped_residual(target: np.ndarray, base: np.ndarray, gain: float) -> np.ndarray:
    """``(n, 3)`` float32: the residual action that turns the base's sway and yaw command ``base`` into ``target``,
    ``(target - base) / kappa`` clipped to [-1, 1], surge left to the base (both ``(n, 3)``, in units of tau_max)."""
    action = np.zeros((len(base), 3))
    action[:, SWAY_YAW] = ((target - base) / gain)[:, SWAY_YAW]
    return np.clip(action, -1.0, 1.0).astype(np.float32)


class MovingAverage:
    """The residual that turns the base's sway and yaw command into the mean of its last ``window`` commands:
    ``a = (mean - tau_base) / (kappa tau_max)`` clipped to [-1, 1] (surge left to the base). Stateful:
    ``reset()`` at each episode's start (the benchmark does)."""

    def __init__(self, env, window: int):
        self.n, self.dim, _, self.base = observation_blocks(env)
        resolved = env.unwrapped.config.resolved
        self.gain, self.window, self.dt = resolved.residual_gain, window, resolved.decision_dt
        self.reset()

    def reset(self) -> None:
        self.past: list[np.ndarray] = []

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        base = np.asarray(observation, dtype=float).reshape(self.n, self.dim)[:, self.base]
        self.past = (self.past + [base])[-self.window:]
        return shaped_residual(np.mean(self.past, axis=0), base, self.gain).reshape(-1), None


class LowPass(MovingAverage):
    """The same with a first-order low-pass of time constant ``window`` seconds instead of the average."""

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        base = np.asarray(observation, dtype=float).reshape(self.n, self.dim)[:, self.base]
        self.filtered = base if not self.past else self.filtered + self.dt / self.window * (base - self.filtered)
        self.past = [base]
        return shaped_residual(self.filtered, base, self.gain).reshape(-1), None
