"""One episode loop for every evaluator: the benchmark's cells, ``baselines/evaluate_controllers.py``, the training
scripts' validation and any user script play episodes through :func:`play` (or :func:`evaluate`, several seeds).

A policy has SB3's ``predict(observation, deterministic=True) -> (action, state)`` and, if stateful, ``reset()``,
called at each episode's start. ``recorder`` (optional) has ``start()`` and ``step(info)``: the benchmark's
:class:`~marine_formation.benchmark.series.Recorder` samples the episode through it.

The batched loops stay where a batch is the point: ``datasets.rollouts`` steps the vector env (64 episodes in one
compiled call) and ``imitation.collect`` mixes the expert's and the learner's actions per vessel on the PettingZoo
view.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .metrics import EPISODE_METRICS


@dataclass
class Episode:
    """What one episode gave: its return, whether it terminated, its length and the final info (which holds the
    episode metrics, :data:`~marine_formation.metrics.EPISODE_METRICS`)."""

    seed: int
    total: float
    terminated: bool
    steps: int
    info: dict = field(repr=False)

    def record(self) -> dict:
        """``{"seed", "return", "terminated", "steps", metric: value, ...}`` (NaN where a metric is missing)."""
        return {"seed": self.seed, "return": self.total, "terminated": self.terminated, "steps": self.steps,
                **{k: float(self.info[k]) if k in self.info else float("nan") for k in EPISODE_METRICS}}


def play(env, policy, seed: int, recorder=None) -> Episode:
    """One episode of the Gymnasium ``env`` from ``reset(seed=seed)``, ``policy`` acting deterministically."""
    obs, _ = env.reset(seed=int(seed))
    if hasattr(policy, "reset"):
        policy.reset()
    if recorder is not None:
        recorder.start()
    total, steps, done, info, terminated = 0.0, 0, False, {}, False
    while not done:
        action, _ = policy.predict(obs, deterministic=True)
        obs, reward, terminated, truncated, info = env.step(action)
        total += float(reward)
        steps += 1
        done = terminated or truncated
        if recorder is not None:
            recorder.step(info)
    return Episode(int(seed), total, bool(terminated), steps, info)


def evaluate(policy, env, seeds, recorder=None) -> list[dict]:
    """:func:`play` on each of ``seeds`` (paired: every policy given the same seeds meets the same starts and
    loads); one :meth:`Episode.record` per seed."""
    return [play(env, policy, seed, recorder).record() for seed in seeds]


__all__ = ["Episode", "evaluate", "play"]
