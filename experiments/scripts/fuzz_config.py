"""Attack the env's construction: random options (one to three a trial) set to values of every type and extreme,
built with ``parallel_env(**options, max_episode_steps=3)``; a trial must be refused with ``ValueError`` or play
its episode with finite observations and rewards. Prints every other outcome and a summary (issue 43).

    python experiments/scripts/fuzz_config.py --seed 7 --trials 1500   # ok 87 refused 1413 (this release)
"""

import argparse
import random
import warnings
from dataclasses import fields

import numpy as np

import marine_formation as mf
from marine_formation.envs.config import FormationConfig

VALUES = [None, True, False, 0, 1, -1, 3, 3.0, 2.5, 1e-300, 1e300, float("nan"), float("inf"), -float("inf"), "x", "",
          "nominal", "hard,nominal", [1, 2, 3], [1.0, 2.0, 3.0], 1 + 2j, np.int64(2), np.float64(0.5), {"mass": 1.1},
          {"a": 1}, [], "rtk", "slow", "wedge", "cybership2", 10**12, 0.1, 0.5, 60.0, 61.0, 1e-3, np.zeros((3, 3)),
          [[0, 0, 0], [0, 100, 0], [0, -100, 0]], {"mass": (0.9, 1.1)}, (0.5, 0.01, 0.0, 0.0)]


def main(seed: int, trials: int) -> None:
    warnings.filterwarnings("ignore")
    names = [f.name for f in fields(FormationConfig) if f.name not in ("render_mode", "explicit", "max_episode_steps")]
    rng = random.Random(seed)
    ok = refused = bad = 0
    for trial in range(trials):
        options = {rng.choice(names): rng.choice(VALUES) for _ in range(rng.randint(1, 3))}
        try:
            env = mf.parallel_env(**options, max_episode_steps=3)
        except ValueError:
            refused += 1
            continue
        except Exception as exc:  # noqa: BLE001 - what this looks for
            bad += 1
            print("construction:", type(exc).__name__, str(exc)[:100], sorted(options))
            continue
        try:
            env.reset(seed=trial)
            while env.agents:
                obs, rewards, *_ = env.step({a: env.action_space(a).sample() for a in env.agents})
                values = np.concatenate([np.ravel(v) for v in obs.values()] + [np.array(list(rewards.values()))])
                if not np.isfinite(values).all():
                    raise AssertionError("not finite")
            ok += 1
        except Exception as exc:  # noqa: BLE001
            bad += 1
            print("episode:", type(exc).__name__, str(exc)[:100], sorted(options))
    print(f"ok {ok} refused {refused} other {bad}")


if __name__ == "__main__":
    a = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    a.add_argument("--seed", type=int, default=7)
    a.add_argument("--trials", type=int, default=1500)
    args = a.parse_args()
    main(args.seed, args.trials)
