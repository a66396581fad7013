"""The command-line options that rllib_ppo.py and torchrl_ppo.py share, and their checks."""

from __future__ import annotations

import argparse
import csv
import json
import shlex
import sys
from pathlib import Path

DEFAULT_ENV = {"scenario": "nominal", "action_mode": "residual", "base_controller": "eso_dsc_robust"}


def add_common(p: argparse.ArgumentParser, out: str) -> None:
    """PPO's learning rate and discount, the residual start, the env options, the seed and the run folder."""
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--gamma", type=float, default=0.995)
    p.add_argument("--lmbda", type=float, default=0.95, help="GAE's lambda")
    p.add_argument("--start-at-base", action=argparse.BooleanOptionalAction, default=True,
                   help="the policy's output layer as SB3 starts it: in residual mode the mean exactly zero (training "
                   "starts as the base), in force mode small (near-zero thrust); the log std --log-std-init on every "
                   "observation. Off: the library's own initialisation")
    p.add_argument("--log-std-init", type=float, default=-2.0, help="the initial log std (with --start-at-base)")
    p.add_argument("--env-options", type=json.loads, default=DEFAULT_ENV,
                   help=f"FormationConfig options as JSON (default {json.dumps(DEFAULT_ENV)})")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=Path(out))


def check(p: argparse.ArgumentParser, args: argparse.Namespace, at_least_one: tuple[str, ...]) -> argparse.Namespace:
    """``p.error`` (exit 2, naming the option) for a negative learning rate, a count below one or env options
    that are not a JSON object."""
    if args.lr < 0:
        p.error(f"--lr must be >= 0, got {args.lr}")
    for name in at_least_one:
        if getattr(args, name) < 1:
            p.error(f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")
    if not isinstance(args.env_options, dict):
        p.error(f"--env-options must be a JSON object, got {args.env_options!r}")
    return args


def small_action_rows(shape: tuple[int, int]):
    """The mean rows of a from-scratch policy's output layer, ``(actions, hidden)``, from torch's generator:
    orthogonal with gain 0.01, as SB3 starts its action head (Andrychowicz et al. 2021, "What matters in on-policy
    RL", decision C57), so the first actions are near zero (``experiments/scripts/first_step_kl.py``: with TorchRL's default
    rows one Adam step moved its from-scratch policy by a KL of 0.020 per vessel, with these 0.0006)."""
    import torch

    return torch.nn.init.orthogonal_(torch.empty(shape), gain=0.01)


def write_progress(out: Path, rows: list[dict]) -> None:
    """``progress.csv``: one row an iteration (rewritten as a run goes, so a long run can be watched)."""
    with open(out / "progress.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def write_run(out: Path, script: str, argv, rows: list[dict], **run) -> None:
    """``progress.csv`` and ``run.json`` (the command that reruns it, shell-quoted, and ``run``: algorithm,
    library, env, seed, budget, wall time) in ``out``."""
    write_progress(out, rows)
    command = f"python baselines/{script} " + shlex.join(sys.argv[1:] if argv is None else argv)
    (out / "run.json").write_text(json.dumps({"command": command, **run}, indent=1) + "\n")
