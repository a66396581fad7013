"""TorchRL collection rates: the batched env (``integrations.torchrl_batched_env``) against the PettingZoo wrapper.

    .venv-torchrl/bin/python experiments/scripts/torchrl_collection.py [--fleets 1024] [--seconds 5] [--threads 2]

Residual mode over ``eso_dsc_robust`` (the training env of ``baselines/torchrl_ppo.py``), three vessels, 600 s
episodes. Each row is TorchRL's own ``Collector`` with the MAPPO policy of ``baselines/torchrl_ppo.py`` (shared
``MultiAgentMLP`` + ``TanhNormal``; sampling, log-probabilities and the tensordicts included), timed after one
warm-up batch; vessel-frames/s = env steps x vessels / s. The issue's target: 100,000 vessel-frames/s on 2 cores.

``OMP_WAIT_POLICY=PASSIVE`` is set (unless given): torch's OpenMP threads otherwise spin after each policy forward
and take the cores from the env's kernel threads (measured at 1024 fleets: 95,000 vessel-frames/s with torch's
default active wait on 2 threads, 109,000 on 1 torch thread, 122,000 passive on 2).
"""

import os

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")  # before torch loads its OpenMP runtime

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "baselines"))

OPTIONS = {"action_mode": "residual", "base_controller": "eso_dsc_robust", "max_episode_steps": 1200}


def collect_rate(env, frames_per_batch: int, seconds: float) -> float:
    """Vessel-frames per second of a Collector over ``env`` with the MAPPO policy."""
    from torchrl.collectors import Collector

    import torchrl_ppo

    args = torchrl_ppo.parse_args(["--hidden", "64", "--depth", "2"])
    policy, _, _ = torchrl_ppo.build(env, args)
    n_vessels = env.full_action_spec["vessels", "action"].shape[-2]
    collector = Collector(env, policy, frames_per_batch=frames_per_batch, total_frames=-1)
    batches = iter(collector)
    next(batches)  # warm: compiled kernels, allocations
    frames, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        frames += next(batches).numel()
    elapsed = time.perf_counter() - start
    collector.shutdown()
    return frames * n_vessels / elapsed


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--fleets", type=int, default=1024)
    p.add_argument("--seconds", type=float, default=5.0)
    p.add_argument("--threads", type=int, default=2, help="torch threads (the kernels use NUMBA_NUM_THREADS)")
    p.add_argument("--skip-wrapper", action="store_true", help="do not time the PettingZoo wrapper")
    args = p.parse_args()
    import torch

    from marine_formation.integrations import torchrl_batched_env, torchrl_env

    torch.set_num_threads(args.threads)
    rows = []
    for fleets in sorted({16, args.fleets}):
        env = torchrl_batched_env(fleets, seed=0, **OPTIONS)
        rows.append((f"batched env, {fleets} fleets", collect_rate(env, fleets * 50, args.seconds)))
    if not args.skip_wrapper:
        rows.append(("PettingZooWrapper, 1 fleet", collect_rate(torchrl_env(seed=0, **OPTIONS), 200, args.seconds)))
    print(f"TorchRL Collector + MAPPO policy, residual over eso_dsc_robust, 3 vessels, {args.threads} torch threads, "
          f"OMP_WAIT_POLICY={os.environ['OMP_WAIT_POLICY']}")
    for name, rate in rows:
        print(f"{name:>32}: {rate:12,.0f} vessel-frames/s")
    best = max(r for n, r in rows if n.startswith("batched"))
    print(f"target >= 100,000 vessel-frames/s: {best:,.0f} ({'met' if best >= 1e5 else 'MISSED'})")


if __name__ == "__main__":
    main()
