"""Late formation RMS by vessel: where in a fleet a controller loses (docs/scenarios.md, fleet10-v2).

    python experiments/scripts/per_vessel_error.py --scenario fleet10 \
        --controllers "eso_dsc_robust,sb3:marine_formation/zoo/policies/ppo_residual_generalist_s1/best_model.zip" \
        [--env-options '{"neighbour_rule": "index"}'] [--seeds 3]

Each controller plays the benchmark's env of ``--scenario`` (600 s, 0.5 s decisions) on the held-out seeds from
10 000; ``--env-options`` override the scenario's (``{"neighbour_rule": "index"}``: fleet10-v1's observation).
Printed: each vessel's RMS position error over the settled window (sampled at the decisions), averaged over the
seeds, and the episode metric ``formation_rms_settled`` (the worst vessel's, sampled at every physics step) beside.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from marine_formation.policies import ZeroAction, resolve
from marine_formation.benchmark.run import BenchmarkConfig, make_env
from marine_formation.evaluation import play


class SettledSquares:
    """A ``play`` recorder: each vessel's squared position error at every decision from ``settle_after`` on."""

    def __init__(self, env):
        resolved = env.unwrapped.task.resolved
        self.first = int(np.ceil(resolved.settle_after / resolved.decision_dt - 1e-9))
        self.step_count, self.squares = 0, []

    def start(self) -> None:
        self.step_count, self.squares = 0, []

    def step(self, info: dict) -> None:
        self.step_count += 1
        if self.step_count >= self.first:
            self.squares.append(np.asarray(info["position_error"], dtype=float) ** 2)


def per_vessel_rms(env, policy, seed: int) -> tuple[np.ndarray, float]:
    """Each vessel's RMS position error from ``settle_after`` on, and the episode's ``formation_rms_settled``."""
    recorder = SettledSquares(env)
    info = play(env, policy, seed, recorder).info
    return np.sqrt(np.mean(recorder.squares, axis=0)), float(info["formation_rms_settled"])


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenario", default="fleet10")
    p.add_argument("--controllers", default="eso_dsc_robust")
    p.add_argument("--env-options", type=json.loads, default={})
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--trust-policy-files", action="store_true")
    args = p.parse_args(argv)
    config = BenchmarkConfig((args.scenario,), ("eso_dsc",), seeds=args.seeds)
    for spec in args.controllers.split(","):
        c = resolve(spec, args.trust_policy_files)
        env = make_env(args.scenario, {**c.env_options, **args.env_options}, config)
        policy = ZeroAction(env) if c.build is None else c.build(env)
        runs = [per_vessel_rms(env, policy, 10_000 + k) for k in range(args.seeds)]
        by_vessel = np.mean([r[0] for r in runs], axis=0)
        print(f"{c.name}: by vessel " + " ".join(f"{x:.3f}" for x in by_vessel)
              + f" m; formation_rms_settled {np.mean([r[1] for r in runs]):.3f} m", flush=True)
        env.close()


if __name__ == "__main__":
    main()
