"""Where one RLlib PPO iteration goes on the multi-agent comparison's recipe, with and without per-step infos.

    .venv-rllib/bin/python experiments/scripts/rllib_iteration.py [--iterations 3] [--profile] [--runners 1 2]

``baselines/rllib_ppo.py``'s fleet formulation (``FleetModule``, shared policy, residual over ``eso_dsc_robust`` on
``nominal`` with the base's estimates observed), 1 env runner x 64 fleets (``--runners 1 2``: also 2 runners x 32,
the same 64 fleets; episode-end infos only), 6,400 fleet-steps an iteration, 5 epochs
of minibatches of 800: ``Algorithm.train()`` timed over ``--iterations`` iterations after a first, with RLlib's own
timers of the last one (``rllib_ppo.TIMERS``). Two envs: the creator's (``rllib_fleet_env``, whose
``EpisodeInfos`` keeps only the episode metrics) and the same vector env with every step's diagnostics in its
infos, as it was before. ``--profile``: cProfile of one more iteration, the 30 largest cumulative entries.
"""

import argparse
import cProfile
import os
import pstats
import sys
from pathlib import Path

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "baselines"))

OPTIONS = ('{"scenario": "nominal", "action_mode": "residual", "base_controller": "eso_dsc_robust", '
           '"observe_base_estimates": true}')
ALL_INFOS = "marine_formation_fleets_all_infos"


def every_step_infos(env_config: dict | None = None):
    """The fleet formulation's vector env without ``EpisodeInfos``: the 8 per-step diagnostics in every step's infos."""
    from marine_formation.envs import MarineFormationVectorEnv

    config = dict(env_config or {})
    return MarineFormationVectorEnv(config.pop("num_envs", 1), **config)


def measure(infos: str, args, runners: int = 1) -> None:
    import rllib_ppo
    from ray.tune.registry import register_env
    from rllib_sampling import training_rate  # this folder's: train() timed after a first, RLlib's phase timers

    options = rllib_ppo.parse_args(["--env", "fleets", "--envs-per-runner", str(64 // runners),
                                    "--num-env-runners", str(runners),
                                    "--batch", "6400", "--minibatch", "800", "--epochs", "5", "--env-options", OPTIONS])
    config = rllib_ppo.build_config(options, [f"vessel_{i}" for i in range(3)])
    if infos == "every step":
        register_env(ALL_INFOS, every_step_infos)
        config = config.environment(ALL_INFOS)
    algo = config.build_algo()
    rate, timers = training_rate(algo, "fleets", args.iterations)
    print(f"{runners} runner(s) x {64 // runners} fleets, infos {infos:>12}: train() {rate:7,.0f} fleet-steps/s; an iteration: "
          + ", ".join(f"{name} {value:.3f}" for name, value in timers.items()), flush=True)
    if args.profile:
        profile = cProfile.Profile()
        profile.enable()
        algo.train()
        profile.disable()
        pstats.Stats(profile).sort_stats("cumulative").print_stats(30)
    algo.stop()


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--iterations", type=int, default=3)
    p.add_argument("--profile", action="store_true")
    p.add_argument("--runners", type=int, nargs="+", default=[1], choices=(1, 2),
                   help="env runners; more than one measures the episode-end env only")
    args = p.parse_args()
    import ray

    ray.init(include_dashboard=False, log_to_driver=False, num_cpus=max(args.runners) + 1)
    try:
        for runners in args.runners:
            for infos in ("every step", "episode ends") if runners == 1 else ("episode ends",):
                measure(infos, args, runners)
    finally:
        ray.shutdown()


if __name__ == "__main__":
    main()
