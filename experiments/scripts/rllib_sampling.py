"""RLlib's sampling and training rates on the formation env, in both formulations of ``baselines/rllib_ppo.py``.

    .venv-rllib/bin/python experiments/scripts/rllib_sampling.py [--runners 2] [--seconds 10] [--train-iterations 3]

Residual mode over ``eso_dsc_robust``, 3 vessels, 600 s episodes, PPO's shared policy (64 x 64). Rows:

* ``multi-agent``: RLlib's multi-agent env runner over ``ParallelPettingZooEnv`` (``--env multi-agent``), 1 and 8
  fleets per runner (RLlib 2.61's multi-agent runner vectorises, stepping its sub-envs one by one);
* ``vessels``: RLlib's single-agent runner over a ``VesselVectorEnv`` (``--env vessels``), every vessel of 8, 32 and
  128 fleets per runner one sub-env, the fleets stepped in one native call;
* ``fleets``: the single-agent runner over a ``MarineFormationVectorEnv`` of 8, 32 and 128 fleets per runner
  (``--env fleets``), one sub-env a fleet, the policy shared over the vessel axis (``FleetModule``).

*Sampling*: the runners' ``sample()`` in parallel for ``--seconds`` (after a warm-up call), counted in fleet
decision steps (env steps of the multi-agent env; a vessels env step is one vessel's, so / 3) and vessel-steps.
*Training*: ``Algorithm.train()`` with the script's PPO settings (``--epochs`` 10, ``--minibatch`` 256 env steps)
on 12,000 vessel-steps per iteration, timed after the first, with RLlib's timers of the last iteration's phases. The issue's reference: 625 env (fleet) steps/s of training
with 2 runners of one env each; the target 10x that.
"""

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "baselines"))

OPTIONS = '{"scenario": "nominal", "action_mode": "residual", "base_controller": "eso_dsc_robust"}'
N_VESSELS = 3


def build(env: str, fleets: int, runners: int, batch: int, epochs: int = 10, minibatch: int = 256):
    import rllib_ppo

    args = rllib_ppo.parse_args(["--env", env, "--envs-per-runner", str(fleets), "--num-env-runners", str(runners),
                                 "--batch", str(batch), "--epochs", str(epochs), "--minibatch", str(minibatch),
                                 "--env-options", OPTIONS])
    agents = [f"vessel_{i}" for i in range(N_VESSELS)]
    return rllib_ppo.build_config(args, agents).build_algo()


def sampling_rate(algo, env: str, seconds: float) -> float:
    """Fleet decision steps per second of the runners sampling in parallel."""
    group = algo.env_runner_group
    count = lambda episodes: sum(e.env_steps() if hasattr(e, "env_steps") else len(e) for e in episodes)
    group.foreach_env_runner(lambda r: count(r.sample(num_timesteps=200)), local_env_runner=False)  # warm
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        steps += sum(group.foreach_env_runner(lambda r: count(r.sample(num_timesteps=2000)), local_env_runner=False))
    rate = steps / (time.perf_counter() - start)
    return rate / N_VESSELS if env == "vessels" else rate


def training_rate(algo, env: str, iterations: int) -> tuple[float, dict[str, float]]:
    """Fleet decision steps per second of ``Algorithm.train()``, and the seconds of each phase of its last
    iteration by RLlib's own timers (``rllib_ppo.TIMERS``: sampling, learner update, weight sync)."""
    import rllib_ppo

    key = "num_env_steps_sampled_lifetime"
    first = algo.train()
    before = first.get(key, first.get("env_runners", {}).get(key))
    start = time.perf_counter()
    for _ in range(iterations):
        result = algo.train()
    after = result.get(key, result.get("env_runners", {}).get(key))
    rate = (after - before) / (time.perf_counter() - start)
    phases = {name: result.get("timers", {}).get(timer, float("nan")) for name, timer in rllib_ppo.TIMERS.items()}
    return (rate / N_VESSELS if env == "vessels" else rate), phases


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--runners", type=int, default=2)
    p.add_argument("--seconds", type=float, default=10.0)
    p.add_argument("--train-iterations", type=int, default=3)
    p.add_argument("--epochs", type=int, default=10, help="PPO epochs of the training rows")
    p.add_argument("--minibatch", type=int, default=256, help="minibatch of the training rows, in the formulation's env steps")
    p.add_argument("--only", default=None, help="one formulation's rows (multi-agent, vessels or fleets)")
    args = p.parse_args()
    import ray

    ray.init(include_dashboard=False, log_to_driver=False, num_cpus=args.runners + 1)
    rows = []
    try:
        for env, fleets in (("multi-agent", 1), ("multi-agent", 8), ("vessels", 32), ("vessels", 128), ("fleets", 32),
                            ("fleets", 128)):
            if args.only not in (None, env):
                continue
            batch = 12_000 if env == "vessels" else 4_000  # 12,000 vessel-steps either way
            algo = build(env, fleets, args.runners, batch, args.epochs, args.minibatch)
            sample = sampling_rate(algo, env, args.seconds)
            train, phases = training_rate(algo, env, args.train_iterations)
            algo.stop()
            rows.append((f"{env}, {fleets} fleets/runner", sample, train))
            print(f"{rows[-1][0]:>32}: sampling {sample:8,.0f} fleet-steps/s ({sample * N_VESSELS:9,.0f} vessel-steps/s)"
                  f", training {train:7,.0f} fleet-steps/s (an iteration: "
                  + ", ".join(f"{name} {value:.2f}" for name, value in phases.items()) + ")", flush=True)
    finally:
        ray.shutdown()
    best = max(rows, key=lambda r: r[1])
    print(f"{args.runners} env runners, residual over eso_dsc_robust; target >= 6,250 fleet-steps/s (10x 625): "
          f"best sampling {best[1]:,.0f} ({best[0]}; {'met' if best[1] >= 6250 else 'MISSED'}), best training "
          f"{max(r[2] for r in rows):,.0f}")


if __name__ == "__main__":
    main()
