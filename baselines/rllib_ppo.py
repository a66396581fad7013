"""Multi-agent PPO on RLlib (the ``rllib`` extra): one shared policy or one per vessel, local or on a cluster.

    python baselines/rllib_ppo.py --iterations 20 --num-env-runners 2 --out runs/rllib_ppo
    python baselines/rllib_ppo.py --address auto --num-env-runners 16 ...     # on a running Ray cluster
    python baselines/rllib_ppo.py --env fleets --num-env-runners 2 --envs-per-runner 32 ...  # 2 cores' fastest
    marine-formation benchmark --controllers eso_dsc_robust,export:runs/rllib_ppo/export --trust-policy-files

Two formulations (``--env``), on RLlib's new API stack (``RLModule``, ``Learner``, ``EnvRunner``):
``multi-agent`` (the default), the PettingZoo parallel env through RLlib's ``ParallelPettingZooEnv``
(:func:`marine_formation.integrations.rllib_env`) on RLlib's multi-agent runner, ``--envs-per-runner`` fleets per
runner stepped one by one; ``vessels``, every vessel of ``--envs-per-runner`` fleets one sub-env of a
``VesselVectorEnv`` on RLlib's single-agent runner (:func:`marine_formation.integrations.rllib_vessel_env`): one
shared policy, the fleets stepped in one native call; ``fleets``, every fleet one sub-env of a
``MarineFormationVectorEnv`` on the single-agent runner with ``FleetModule`` (each vessel's action from its own
observation, a centralised critic on the fleet's: RLlib's bookkeeping paid per fleet, the fastest;
:func:`marine_formation.integrations.rllib_fleet_env`). ``experiments/scripts/rllib_sampling.py`` measures all three; in residual mode the policy's mean starts at exactly zero (``--start-at-base``, the
default), so training starts from the base controller. ``--policy shared`` maps every vessel to one policy (parameter sharing, the usual choice
for identical vessels); ``--policy per-vessel`` trains one policy per vessel (multi-agent: one RLModule per agent;
fleets: one network per vessel inside the ``FleetModule``; the vessels formulation shares only). Each iteration samples
``--batch`` env steps across ``--num-env-runners`` env runners (Ray actors: local cores, or the cluster's
nodes with ``--address``), then runs PPO's epochs on the learner in this process.

Written to ``--out``: ``checkpoint/`` (``Algorithm.save_to_path``, every ``--checkpoint-every`` iterations
and at the end; ``--restore`` continues from one), ``progress.csv`` (per iteration: env steps, mean
episode return, wall time) and ``export/``: each policy's deterministic action (the mean of RLlib's
Gaussian, clipped to [-1, 1]) through ``torch.export``, with ``policy.json`` (env options, agent -> file,
observation size). ``marine-formation benchmark`` scores ``export:DIR`` with torch alone, no Ray.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from multiagent_cli import add_common, check, small_action_rows, write_run


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--iterations", type=int, default=20, help="training iterations (each samples --batch env steps)")
    p.add_argument("--batch", type=int, default=4000, help="env steps per iteration (train_batch_size_per_learner)")
    p.add_argument("--minibatch", type=int, default=256)
    p.add_argument("--epochs", type=int, default=10, help="PPO epochs per iteration")
    p.add_argument("--hidden", type=int, nargs="+", default=[64, 64], help="hidden layer sizes of policy and value")
    p.add_argument("--policy", choices=("shared", "per-vessel"), default="shared")
    p.add_argument("--env", choices=("multi-agent", "vessels", "fleets"), default="multi-agent",
                   help="RLlib's multi-agent runner over the PettingZoo env; or its single-agent runner over a native "
                        "vector env with every vessel a sub-env (vessels) or every fleet a sub-env and the policy "
                        "shared over the vessel axis or one per vessel (fleets); vessels trains a shared policy only")
    p.add_argument("--num-env-runners", type=int, default=2, help="Ray actors sampling the env (0: in this process)")
    p.add_argument("--envs-per-runner", type=int, default=1, help="fleets per env runner")
    p.add_argument("--address", default=None,
                   help="a running Ray cluster ('auto' or HOST:PORT; README); default: a local Ray started here")
    p.add_argument("--checkpoint-every", type=int, default=10)
    p.add_argument("--restore", type=Path, default=None, help="a checkpoint folder to continue from")
    add_common(p, "runs/rllib_ppo")
    args = check(p, p.parse_args(argv),
                 ("iterations", "batch", "minibatch", "epochs", "envs_per_runner", "checkpoint_every"))
    if args.num_env_runners < 0:
        p.error(f"--num-env-runners must be >= 0, got {args.num_env_runners}")
    if args.env == "vessels" and args.policy != "shared":
        p.error("--env vessels trains one shared policy; use --env fleets or multi-agent for --policy per-vessel")
    return args


SINGLE = "default_policy"  # the module id of RLlib's single-agent runner
# progress.csv column -> RLlib timer (ray.rllib.utils.metrics): where an iteration's time goes
TIMERS = {"sample_s": "env_runner_sampling_timer", "learn_s": "learner_update_timer", "sync_s": "synch_weights"}


def policy_ids(agents: list[str], mode: str) -> dict[str, str]:
    """agent -> policy id (the multi-agent runner's module ids; the exported files' names)."""
    return {a: ("shared" if mode == "shared" else a) for a in agents}


def module_ids(agents: list[str], mode: str, env: str) -> set[str]:
    """The RLModules the algorithm trains: one per policy on the multi-agent runner, else the single runner's one."""
    return set(policy_ids(agents, mode).values()) if env == "multi-agent" else {SINGLE}


def build_config(args, agents: list[str]):
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.multi_rl_module import MultiRLModuleSpec
    from ray.rllib.core.rl_module.rl_module import RLModuleSpec

    from marine_formation.integrations import register_rllib

    model = {"fcnet_hiddens": list(args.hidden), "fcnet_activation": "tanh", "vf_share_layers": False}
    config = (
        PPOConfig()
        .environment(register_rllib(formulation=args.env), env_config=dict(args.env_options))
        # PPO as baselines/torchrl_ppo.py runs it: the clipped objective alone (no KL penalty), GAE, the global
        # gradient norm clipped at 1; the value loss unclipped (RLlib clips the squared error at 10 by default,
        # which stops the critic's gradient wherever returns are tens of units off)
        .training(train_batch_size_per_learner=args.batch, minibatch_size=min(args.minibatch, args.batch),
                  num_epochs=args.epochs, lr=args.lr, gamma=args.gamma, lambda_=args.lmbda, clip_param=0.2,
                  entropy_coeff=1e-4, use_kl_loss=False, vf_clip_param=float("inf"), grad_clip=1.0,
                  grad_clip_by="global_norm")
        .debugging(seed=args.seed)
    )
    if args.env == "vessels":  # one vector env of every vessel of --envs-per-runner fleets per runner
        return (config.env_runners(num_env_runners=args.num_env_runners,
                                   num_envs_per_env_runner=args.envs_per_runner * len(agents),
                                   gym_env_vectorize_mode="vector_entry_point", rollout_fragment_length="auto")
                .rl_module(rl_module_spec=RLModuleSpec(model_config=model)))
    if args.env == "fleets":  # one vector env of --envs-per-runner fleets, one policy network per vessel or shared
        from marine_formation.rllib_modules import FleetModule

        return (config.env_runners(num_env_runners=args.num_env_runners, num_envs_per_env_runner=args.envs_per_runner,
                                   gym_env_vectorize_mode="vector_entry_point", rollout_fragment_length="auto")
                .rl_module(rl_module_spec=RLModuleSpec(module_class=FleetModule, model_config={
                    "n_vessels": len(agents), "fcnet_hiddens": list(args.hidden),
                    "share_policy": args.policy == "shared"})))
    mapping = policy_ids(agents, args.policy)
    return (config.env_runners(num_env_runners=args.num_env_runners, num_envs_per_env_runner=args.envs_per_runner,
                               rollout_fragment_length="auto")
            .multi_agent(policies=set(mapping.values()),
                         policy_mapping_fn=lambda agent_id, episode, **kwargs: mapping[agent_id])
            .rl_module(rl_module_spec=MultiRLModuleSpec(
                rl_module_specs={pid: RLModuleSpec(model_config=model) for pid in set(mapping.values())})))


def policy_heads(weights: dict) -> list[str]:
    """The output layer's weight key of each policy network in a module's weights: ``pi.4.weight`` (one network),
    ``pi.0.4.weight``, ``pi.1.4.weight``, ... (a ``FleetModule`` with one network per vessel), or RLlib's default
    module's last ``pi.`` layer."""
    last = {}
    for key in weights:
        if key.startswith("pi.") and key.endswith(".weight"):
            last[key.rsplit(".", 2)[0]] = key  # registration order: a network's last layer comes last
    return list(last.values())


def init_heads(algo, pids, log_std: float, zero_mean: bool) -> None:
    """Every policy head's log std exactly ``log_std`` on every observation (SB3's ``log_std_init``) and its mean
    rows exactly zero with ``zero_mean`` (a residual policy then starts as its base controller, as
    ``baselines/train.py`` does for SB3), otherwise small (``multiagent_cli.small_action_rows``); in the learner
    and every env runner."""
    weights = algo.learner_group.get_weights()
    for pid in pids:
        for head in policy_heads(weights[pid]):
            weight, bias = weights[pid][head], weights[pid][head.removesuffix("weight") + "bias"]
            weight[3:], bias[:] = 0.0, 0.0
            bias[3:] = log_std
            weight[:3] = 0.0 if zero_mean else small_action_rows(weight[:3].shape).numpy()
    algo.learner_group.set_weights(weights)
    algo.env_runner_group.sync_weights(from_worker_or_learner_group=algo.learner_group, inference_only=True)


def deterministic(network, act_dim: int, rl_module: bool):
    """The mean of a PPO policy's Gaussian on one vessel's observation, clipped to the action box: what is
    exported. ``network`` is an RLlib module of one vessel (``rl_module``) or a ``FleetModule``'s vessel network."""
    import torch

    class Mean(torch.nn.Module):
        def __init__(self):
            super().__init__()
            self.network = network

        def forward(self, obs):
            out = self.network.forward_inference({"obs": obs})["action_dist_inputs"] if rl_module else self.network(obs)
            return out[..., :act_dim].clamp(-1, 1)

    return Mean().eval()


def export(algo, agents: list[str], mode: str, env_options: dict, obs_dim: int, out: Path,
           env: str = "multi-agent") -> Path:
    """Each policy's deterministic action through ``torch.export`` under ``out`` (``export:DIR``): one file for a
    shared policy, one per vessel otherwise; the vessels formulation's single module is the shared policy."""
    import ray

    from marine_formation.policies import export_policies

    mapping = policy_ids(agents, mode)
    if env == "fleets":
        fleet = algo.get_module(SINGLE)
        networks = {pid: deterministic(fleet.vessel_network(agents.index(a)), 3, rl_module=False)
                    for a, pid in mapping.items()}
    else:
        module = (lambda pid: algo.get_module(pid)) if env == "multi-agent" else (lambda pid: algo.get_module(SINGLE))
        networks = {pid: deterministic(module(pid), 3, rl_module=True) for pid in set(mapping.values())}
    return export_policies(out, networks, mapping, env_options, obs_dim, algorithm="PPO (RLlib)",
                           ray=ray.__version__, formulation=env)


def main(argv=None) -> int:
    args = parse_args(argv)
    from marine_formation.extras import require

    ray = require("ray", "rllib", "baselines/rllib_ppo.py")
    require("ray.rllib", "rllib", "baselines/rllib_ppo.py")
    import marine_formation

    probe = marine_formation.parallel_env(**args.env_options)  # a bad option fails here, before Ray starts
    agents, obs_dim = list(probe.possible_agents), probe.observation_space(probe.possible_agents[0]).shape[0]
    args.out.mkdir(parents=True, exist_ok=True)

    ray.init(address=args.address, include_dashboard=False, log_to_driver=False,
             **({} if args.address else {"num_cpus": max(1, args.num_env_runners) + 1}))
    try:
        algo = build_config(args, agents).build_algo()
        if args.restore is not None:
            algo.restore_from_path(str(args.restore.resolve()))
        elif args.start_at_base:
            init_heads(algo, module_ids(agents, args.policy, args.env), args.log_std_init,
                       zero_mean=args.env_options.get("action_mode") == "residual")
        start, rows = time.perf_counter(), []
        for it in range(1, args.iterations + 1):
            result = algo.train()
            runners = result.get("env_runners", {})
            steps = result.get("num_env_steps_sampled_lifetime", runners.get("num_env_steps_sampled_lifetime"))
            rows.append({"iteration": it, "env_steps": steps,
                         # a vessels env step is one vessel's; a multi-agent or fleets one moves a whole fleet
                         "vessel_steps": steps if args.env == "vessels" else steps * len(agents),
                         "episode_return_mean": runners.get("episode_return_mean", float("nan")),
                         # RLlib's own timers of this iteration's phases (smoothed over iterations by RLlib)
                         **{name: result.get("timers", {}).get(key, float("nan")) for name, key in TIMERS.items()},
                         "wall_s": round(time.perf_counter() - start, 2)})
            print(f"iteration {it}: env steps {rows[-1]['env_steps']}, "
                  f"episode return {rows[-1]['episode_return_mean']:.4g}, {rows[-1]['wall_s']} s", flush=True)
            if it % args.checkpoint_every == 0 or it == args.iterations:
                algo.save_to_path(str((args.out / "checkpoint").resolve()))
        write_run(args.out, "rllib_ppo.py", argv, rows, algorithm=f"PPO ({args.policy} policy, {args.env})",
                  library=f"RLlib {ray.__version__}", env=dict(args.env_options), seed=args.seed,
                  fleet_steps=int(rows[-1]["vessel_steps"]) // len(agents),
                  vessel_frames=int(rows[-1]["vessel_steps"]), wall_s=rows[-1]["wall_s"])
        path = export(algo, agents, args.policy, dict(args.env_options), obs_dim, args.out / "export", args.env)
        print(f"checkpoint {args.out / 'checkpoint'}; exported policy {path} "
              f"(marine-formation benchmark --controllers export:{path} --trust-policy-files)")
        algo.stop()
    finally:
        ray.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
