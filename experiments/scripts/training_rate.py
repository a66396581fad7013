"""Training rate of each multi-agent learner on the comparison's recipe, one run at a time (experiments/learning-log.md).

    python experiments/scripts/training_rate.py --iterations 10 [--only RLlib]

Each learner trains the residual over ``eso_dsc_robust`` on ``nominal`` with the recipe of the comparison (64 fleets,
6,400 fleet-steps = 19,200 vessel-frames an iteration, 5 epochs of 8 minibatches, one torch thread; RLlib with
the comparison's 1 env runner x 64 fleets and with 2 runners x 32, the issue's reference having 2 runners) for
``--iterations`` iterations, alone on the machine; printed: vessel-frames per second of the run's own training loop
(its ``run.json`` / ``model.json`` wall time: after the library's start-up, collection and updates together).
The comparison's wall times were taken with two to six runs sharing the 2 cores; this is the rate of one.
Each learner runs in its own venv (``make setup-test``, ``setup-torchrl``, ``setup-rllib``); a missing one is skipped.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
ENV = {"scenario": "nominal", "action_mode": "residual", "base_controller": "eso_dsc_robust",
       "observe_base_estimates": True}
RECIPE = ["--fleets", "64", "--minibatch", "800", "--epochs", "5"]


def learners(iterations: int) -> dict[str, tuple[str, list[str], str]]:
    """name -> (venv python, arguments, metadata file)."""
    env = json.dumps(ENV)
    torchrl = ["baselines/torchrl_ppo.py", "--iterations", str(iterations), "--frames", "6400", *RECIPE,
               "--env-options", env]
    rllib = ["baselines/rllib_ppo.py", "--env", "fleets", "--iterations", str(iterations), "--batch", "6400",
             "--minibatch", "800", "--epochs", "5", "--checkpoint-every", str(iterations), "--env-options", env]
    one_runner, two_runners = ["--num-env-runners", "1", "--envs-per-runner", "64"], ["--num-env-runners", "2",
                                                                                   "--envs-per-runner", "32"]
    frames = 19_200 * iterations
    sb3 = ["baselines/train.py", "--algo", "ppo", "--scenario", "nominal", "--observe-estimates", "--gamma", "0.995",
           "--fleets", "64", "--n-steps", "100", "--batch-size", "2400", "--epochs", "5", "--no-norm-reward",
           "--timesteps", str(frames), "--eval-every", str(10 * frames), "--eval-seeds", "1", "--quiet"]
    return {"TorchRL MAPPO": (".venv-torchrl", [*torchrl, "--critic", "central"], "run.json"),
            "TorchRL IPPO": (".venv-torchrl", [*torchrl, "--critic", "local"], "run.json"),
            "RLlib PPO, shared (fleets, 1 runner x 64)": (".venv-rllib", [*rllib, *one_runner, "--policy", "shared"],
                                                          "run.json"),
            "RLlib PPO, per-vessel (fleets, 1 runner x 64)": (".venv-rllib",
                                                              [*rllib, *one_runner, "--policy", "per-vessel"],
                                                              "run.json"),
            "RLlib PPO, shared (fleets, 2 runners x 32)": (".venv-rllib", [*rllib, *two_runners, "--policy", "shared"],
                                                           "run.json"),
            "RLlib PPO, per-vessel (fleets, 2 runners x 32)": (".venv-rllib",
                                                               [*rllib, *two_runners, "--policy", "per-vessel"],
                                                               "run.json"),
            "SB3 PPO, shared": (".venv", sb3, "model.json")}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--iterations", type=int, default=10)
    p.add_argument("--only", default="", help="the learners whose name contains this text (e.g. RLlib)")
    args = p.parse_args(argv)
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OMP_WAIT_POLICY": "PASSIVE"}
    print("| learner | vessel-frames | training-loop wall [s] | vessel-frames/s |\n|---|---|---|---|")
    for name, (venv, arguments, meta) in learners(args.iterations).items():
        if args.only not in name:
            continue
        python = ROOT / venv / "bin" / "python"
        if not python.exists():
            print(f"| {name} | (skipped: {venv} missing) | | |")
            continue
        with tempfile.TemporaryDirectory() as out:
            subprocess.run([str(python), *arguments, "--out", out], cwd=ROOT, env=env, check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            record = json.loads((Path(out) / meta).read_text())
        frames = record.get("vessel_frames", record.get("timesteps"))
        print(f"| {name} | {frames:,} | {record['wall_s']:.1f} | {frames / record['wall_s']:,.0f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
