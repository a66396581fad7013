"""Step time of SharedPolicyVecEnv on one scenario against a mixture of the ten 3-vessel suite scenarios.

    python experiments/scripts/mixture_speed.py [--fleets 8] [--steps 2000]

A mixture steps one compiled call per member that holds an env (marine_formation.envs.mixture); this prints
what that costs per vector step, residual mode over eso_dsc_robust with its estimates observed (the generalist's
training env).
"""

import argparse
import time

import numpy as np

from marine_formation.envs.sb3 import SharedPolicyVecEnv
from marine_formation.scenarios import SUITE

MIXTURE = ",".join(n for n, s in SUITE.items() if "n_vessels" not in s.options)


def step_time(scenario: str, fleets: int, steps: int) -> float:
    venv = SharedPolicyVecEnv(n_fleets=fleets, scenario=scenario, action_mode="residual",
                              base_controller="eso_dsc_robust", observe_base_estimates=True, max_episode_steps=1200)
    venv.seed(0)
    venv.reset()
    actions = np.zeros((venv.num_envs, 3))
    for _ in range(50):  # compiled and warm
        venv.step(actions)
    start = time.perf_counter()
    for _ in range(steps):
        venv.step(actions)
    return (time.perf_counter() - start) / steps


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--fleets", type=int, default=8)
    p.add_argument("--steps", type=int, default=2000)
    args = p.parse_args()
    for label, scenario in (("hard", "hard"), (f"mixture of {MIXTURE.count(',') + 1}", MIXTURE)):
        t = step_time(scenario, args.fleets, args.steps)
        print(f"{label:>16}: {t * 1e3:.3f} ms per vector step, {args.fleets * 3 / t:,.0f} vessel-steps/s "
              f"({args.fleets} fleets)")


if __name__ == "__main__":
    main()
