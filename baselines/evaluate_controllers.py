"""Score the reference controllers and the residual env's zero action on the same episodes, with physical metrics.

(The scenario suite, more controllers, plugins, files and figures: ``marine-formation benchmark``. This
script keeps the SB3 ``predict`` path of the analytical controllers on the force-mode env, and checks it
against the residual env with ``a = 0``.)

    python baselines/evaluate_controllers.py --episodes 10

Every policy acts through SB3's ``predict`` protocol on ``MarineFormation-v5`` with the
controller rate as decision rate (0.1 s) and 300 s episodes (``max_episode_steps=3000``,
which ``gym.make`` gives the env itself); the analytical controllers read the
measurement observation (``MeasurementObservation``). Episode ``k`` of every policy is
reset with the same seed (``seed + k``: the same start and loads, paired). Printed per
policy: the mean and a 95 % confidence interval (Student t) of the return and of the
episode metrics the env reports at the end of each episode; policies are ranked by the
settled formation error, the task's physical measure.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import marine_formation  # noqa: F401  (registers the ids)
from marine_formation.control import make_controller
from marine_formation.envs import MeasurementObservation
from marine_formation.evaluation import evaluate

ENV_KWARGS = dict(decision_dt=0.1, max_episode_steps=3000)
SEED_START = 10_000  # held out: no training script in baselines/ uses seeds from here on
COLUMNS = ("return", "formation_rms_settled", "formation_max_settled", "heading_rms", "settling_time", "effort",
           "saturation")


class ZeroPolicy:
    """The residual env's ``a = 0``: the expert alone, through the learning interface."""

    def __init__(self, shape):
        self.shape = shape

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return np.zeros(np.shape(observation)[:-1] + self.shape, dtype=np.float32), None


def episodes_of(policy, env: gym.Env, seeds) -> list[dict[str, float]]:
    """One record per seed: the return and the env's episode metrics (``marine_formation.evaluation``)."""
    return [{c: record[c] for c in COLUMNS} for record in evaluate(policy, env, seeds)]


def confidence_interval(values, level: float = 0.95) -> tuple[float, float]:
    """Mean and half-width of the Student-t interval of ``values`` (the benchmark's :func:`interval`)."""
    from marine_formation.benchmark.report import interval

    mean, half, _ = interval(values, level)
    return mean, half


def run(episodes: int = 3, seed: int = SEED_START, env_kwargs: dict | None = None, verbose: bool = True) -> dict:
    kwargs = {**ENV_KWARGS, **(env_kwargs or {})}
    seeds = range(seed, seed + episodes)
    results = {}
    for name in ("eso_dsc", "dsc_no_eso", "pd"):
        env = MeasurementObservation(gym.make("MarineFormation-v5", **kwargs))
        cfg = env.unwrapped.config.resolved
        policy = make_controller(name, cfg.model, cfg.mission, action_scale=cfg.action_scale)
        results[name] = episodes_of(policy, env, seeds)
    env = gym.make("MarineFormationResidual-v5", **kwargs)
    results["residual, a = 0"] = episodes_of(ZeroPolicy(env.action_space.shape), env, seeds)
    if verbose:
        seconds = kwargs["max_episode_steps"] * kwargs["decision_dt"]
        print(f"{episodes} paired episodes of {seconds:g} s (seeds {seed}-{seed + episodes - 1}); "
              "mean ± 95 % CI; ranked by the settled formation RMS")
        print(f"{'policy':>16} | " + " | ".join(f"{c:>22}" for c in COLUMNS))
        ranked = sorted(results, key=lambda n: np.mean([r["formation_rms_settled"] for r in results[n]]))
        for name in ranked:
            cells = []
            for c in COLUMNS:
                mean, half = confidence_interval([r[c] for r in results[name]])
                cells.append(f"{mean:10.4g} ± {half:<9.2g}")
            print(f"{name:>16} | " + " | ".join(cells))
    return results


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--episodes", type=int, default=3)
    p.add_argument("--seed", type=int, default=SEED_START, help="first seed (held out from training)")
    a = p.parse_args()
    run(a.episodes, a.seed)
