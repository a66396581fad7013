"""Score the reference controllers and simple policies on the same env, scenarios and metric.

    python baselines/evaluate_controllers.py --episodes 5

Every policy goes through SB3's ``evaluate_policy`` on ``MarineFormation-v1`` with
the controller rate as decision rate (0.1 s) and 300 s episodes; the analytical
controllers read the measurement observation (``MeasurementObservation``).
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import marine_formation  # noqa: F401  (registers the ids)
from marine_formation.control import make_controller
from marine_formation.envs import MeasurementObservation

ENV_KWARGS = dict(decision_dt=0.1, max_episode_steps=3000)


class ZeroPolicy:
    """The residual env's ``a = 0``: the expert alone, through the learning interface."""

    def __init__(self, shape):
        self.shape = shape

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        batch = np.shape(observation)[:-1]  # evaluate_policy passes a VecEnv batch
        return np.zeros(batch + self.shape, dtype=np.float32), None


def run(episodes: int = 3, seed: int = 0, env_kwargs: dict | None = None, verbose: bool = True) -> dict:
    from stable_baselines3.common.evaluation import evaluate_policy

    kwargs = {**ENV_KWARGS, **(env_kwargs or {})}
    results = {}
    for name in ("eso_dsc", "dsc_no_eso", "pd"):
        env = MeasurementObservation(gym.make("MarineFormation-v1", **kwargs))
        cfg = env.unwrapped.config
        policy = make_controller(name, cfg.model, cfg.mission, action_scale=cfg.action_scale)
        env.reset(seed=seed)
        results[name] = evaluate_policy(policy, env, n_eval_episodes=episodes, deterministic=True)
    env = gym.make("MarineFormationResidual-v1", **kwargs)
    env.reset(seed=seed)
    results["residual, a = 0"] = evaluate_policy(ZeroPolicy(env.action_space.shape), env, n_eval_episodes=episodes)
    if verbose:
        print(f"{'policy':>20} | mean episode return (± std), {episodes} episodes")
        for name, (mean, std) in results.items():
            print(f"{name:>20} | {mean:10.1f} ± {std:.1f}")
    return results


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--episodes", type=int, default=3)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    run(a.episodes, a.seed)
