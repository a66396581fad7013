"""IPPO or MAPPO with TorchRL's own modules, collector and objective (the ``torchrl`` extra).

    python baselines/torchrl_ppo.py --iterations 50 --out runs/torchrl_mappo            # MAPPO
    python baselines/torchrl_ppo.py --critic local --out runs/torchrl_ippo             # IPPO
    marine-formation benchmark --controllers eso_dsc_robust,export:runs/torchrl_mappo/export --trust-policy-files

The structure of TorchRL's multi-agent PPO tutorial (VMAS): the env is the batched TorchRL env, ``--fleets`` fleets
stepped in one compiled call, the vessels one group (:func:`marine_formation.integrations.torchrl_batched_env`);
the policy is one ``MultiAgentMLP`` shared by the vessels (``share_params=True``) feeding a ``TanhNormal``
``ProbabilisticActor``; the critic is a ``MultiAgentMLP`` on every vessel's observation (``--critic
central``: MAPPO) or on its own (``--critic local``: IPPO); a ``Collector`` gathers ``--frames`` fleet-steps per
iteration (TorchRL's frames: fleets x steps; ``vessel_frames`` in the progress counts every vessel);
``ClipPPOLoss`` with GAE (advantages normalised per minibatch, ``--no-normalize-advantage`` to turn off) trains on
minibatches from a ``ReplayBuffer``. The recipe of the shipped ``mappo_residual_*`` policies: ``--iterations 120
--fleets 64 --frames 6400 --minibatch 800 --epochs 5`` with the base's estimates observed (marine_formation/zoo/policies).

The from-scratch recipe's three stabilisers (experiments/learning-log.md, the task ladder), as ``baselines/train.py`` has them
for SB3: ``--norm-reward`` (rewards divided by the running std of each vessel's discounted return, clipped at 10:
SB3's ``VecNormalize``, tested against it), ``--target-kl`` (an iteration's epochs stop at the first minibatch whose
approximate KL to the collecting policy exceeds 1.5 x the target: SB3's rule and estimator, :func:`approx_kl`) and
``--lr-schedule linear`` (the rate falls linearly to zero over the iterations). ``--eval-every K`` plays the
deterministic policy every K iterations on the validation seeds of ``train.py`` (9000 + k) and exports the lowest
late RMS to ``best/``.

Written to ``--out``: ``progress.csv`` (per iteration, rewritten as the run goes: frames, vessel-frames, mean
reward per vessel-step as the env pays it, the late formation RMS of the episodes that ended, losses, the critic's
explained variance, the policy's std, the largest KL estimate (with ``--target-kl``), the minibatch steps taken,
the learning rate, the validation's late RMS, wall time), ``run.json`` (the command, seed, budget, wall time and the selected iteration),
``checkpoint.pt`` (policy, critic and optimiser state dicts, the reward scaler's statistics), ``export/``: the
shared policy's deterministic action ``tanh(loc)`` through ``torch.export`` with ``policy.json``, which
``marine-formation benchmark`` scores as ``export:DIR`` with torch alone, and with ``--eval-every``
``validation.csv`` and ``best/``, the export of the lowest validation late RMS.
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
import time
from pathlib import Path

# torch's OpenMP threads would spin after each policy forward and take the cores from the env's kernel threads
# (experiments/scripts/torchrl_collection.py: 95,000 -> 127,000 vessel-frames/s at 1024 fleets); set before torch loads
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

from multiagent_cli import add_common, check, small_action_rows, write_progress, write_run


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--iterations", type=int, default=20, help="collector batches")
    p.add_argument("--fleets", type=int, default=16, help="fleets stepped together (the env's batch)")
    p.add_argument("--frames", type=int, default=4800, help="fleet-steps per iteration (a multiple of --fleets)")
    p.add_argument("--minibatch", type=int, default=400, help="fleet-steps per minibatch")
    p.add_argument("--epochs", type=int, default=10)
    p.add_argument("--hidden", type=int, default=64)
    p.add_argument("--depth", type=int, default=2)
    p.add_argument("--critic", choices=("central", "local"), default="central", help="MAPPO or IPPO")
    p.add_argument("--critic-loss", choices=("smooth_l1", "l2"), default="smooth_l1",
                   help="the value loss (TorchRL's default smooth L1, whose gradient stops growing at an error of 1)")
    p.add_argument("--normalize-advantage", action=argparse.BooleanOptionalAction, default=True,
                   help="advantages scaled to zero mean and unit std per minibatch (SB3's and CleanRL's default)")
    p.add_argument("--norm-reward", action=argparse.BooleanOptionalAction, default=False,
                   help="rewards divided by the running std of the discounted return, clipped at 10 (SB3's VecNormalize)")
    p.add_argument("--target-kl", type=float, default=None,
                   help="stop an iteration's epochs once a minibatch's approximate KL exceeds 1.5 x this")
    p.add_argument("--lr-schedule", choices=("constant", "linear"), default="constant",
                   help="linear: the learning rate falls to zero over the iterations (SB3's linear schedule)")
    p.add_argument("--scale", choices=("state", "parameter"), default="state",
                   help="the Gaussian's std: an output of the policy network for each observation, or one learned "
                        "parameter per action channel whatever the observation (SB3's log_std)")
    p.add_argument("--eval-every", type=int, default=0,
                   help="iterations between validations on train.py's validation seeds (0: none)")
    p.add_argument("--eval-seeds", type=int, default=5, help="validation episodes")
    add_common(p, "runs/torchrl_ppo")
    args = check(p, p.parse_args(argv), ("iterations", "fleets", "frames", "minibatch", "epochs", "hidden", "depth",
                                         "eval_seeds"))
    if args.frames % args.fleets:
        p.error(f"--frames ({args.frames}) must be a multiple of --fleets ({args.fleets}): a batch is whole steps")
    if args.target_kl is not None and not args.target_kl > 0:
        p.error(f"--target-kl must be > 0, got {args.target_kl}")
    if args.eval_every < 0:
        p.error(f"--eval-every must be >= 0 (0: no validation), got {args.eval_every}")
    return args


class ReturnScaler:
    """SB3 ``VecNormalize``'s reward scaling on a collected batch: each stream's discounted return
    ``R <- gamma R + r`` (zeroed after a done) feeds a running variance (Gymnasium's ``RunningMeanStd``),
    and each reward is divided by ``sqrt(var + epsilon)`` as it is at that step, then clipped to ``[-clip, clip]``.
    The returns carry over from one batch to the next, as the collector's trajectories do."""

    def __init__(self, gamma: float, epsilon: float = 1e-8, clip: float = 10.0):
        from gymnasium.wrappers.utils import RunningMeanStd

        self.gamma, self.epsilon, self.clip = gamma, epsilon, clip
        self.rms, self.returns = RunningMeanStd(shape=()), None

    def __call__(self, rewards, dones):
        """``rewards`` ``(streams, steps)``, ``dones`` ``(streams, steps)`` (True where the step ended an episode):
        the scaled rewards, float64."""
        import numpy as np

        rewards, dones = np.asarray(rewards, dtype=np.float64), np.asarray(dones, dtype=bool)
        if self.returns is None:
            self.returns = np.zeros(rewards.shape[0])
        scaled = np.empty_like(rewards)
        for t in range(rewards.shape[1]):
            self.returns = self.returns * self.gamma + rewards[:, t]
            self.rms.update(self.returns)
            scaled[:, t] = np.clip(rewards[:, t] / np.sqrt(self.rms.var + self.epsilon), -self.clip, self.clip)
            self.returns[dones[:, t]] = 0.0
        return scaled

    def state_dict(self) -> dict:
        return {"mean": float(self.rms.mean), "var": float(self.rms.var), "count": float(self.rms.count)}


def scale_rewards(batch, scaler: ReturnScaler) -> None:
    """The collected batch's vessel rewards ``[fleets, steps, vessels, 1]`` scaled in place, one return stream
    per fleet and vessel."""
    import torch

    reward = batch["next", "vessels", "reward"]
    fleets, steps, vessels, _ = reward.shape
    streams = reward[..., 0].permute(0, 2, 1).reshape(fleets * vessels, steps)
    dones = batch["next", "done"][..., 0].unsqueeze(1).expand(fleets, vessels, steps).reshape(fleets * vessels, steps)
    scaled = torch.as_tensor(scaler(streams.numpy(), dones.numpy()), dtype=reward.dtype)
    batch["next", "vessels", "reward"] = scaled.reshape(fleets, vessels, steps).permute(0, 2, 1).unsqueeze(-1)


class Validation:
    """``baselines/train.py``'s validation of the deterministic policy (its seeds 9000 + k, the benchmark's
    centralised env, the training episode's length), keeping the export of the lowest late RMS in ``best/``."""

    def __init__(self, args, n_vessels: int, obs_dim: int):
        from marine_formation.defaults import DECISION_DT
        from marine_formation.envs import FormationConfig

        options = {"decision_dt": DECISION_DT, **args.env_options}
        resolved = FormationConfig(**options).resolved
        self.options = {k: v for k, v in options.items() if k != "max_episode_steps"}
        self.seconds, self.seeds, self.n_vessels, self.obs_dim = resolved.episode_seconds, args.eval_seeds, n_vessels, obs_dim
        self.best, self.best_iteration, self.rows, self.args = float("inf"), None, [], args

    def __call__(self, policy, iteration: int, vessel_frames: int) -> float:
        import torch
        from train import validate

        class Greedy:  # what train.validate's PerVessel calls: SB3's predict on (vessels, obs_dim)
            def __init__(self, net):
                self.net = net

            def predict(self, obs, deterministic=True):
                with torch.no_grad():
                    return self.net(torch.as_tensor(obs, dtype=torch.float32)).numpy(), None

        mode = deterministic(policy)
        score = validate(Greedy(mode), self.options, self.seeds, self.seconds)
        self.rows.append({"iteration": iteration, "vessel_frames": vessel_frames, **score})
        if score["formation_rms_settled"] < self.best:
            self.best, self.best_iteration = score["formation_rms_settled"], iteration
            export(policy, dict(self.args.env_options), [f"vessel_{i}" for i in range(self.n_vessels)],
                   self.obs_dim, self.args.out / "best", selected_at=iteration, validation=score)
        return score["formation_rms_settled"]

    def write(self, out: Path) -> None:
        with open(out / "validation.csv", "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(self.rows[0]))
            writer.writeheader()
            writer.writerows(self.rows)


def approx_kl(policy, minibatch) -> float:
    """SB3's estimate of the KL from the collecting policy to this one, per vessel: Schulman's ``mean((r - 1) -
    log r)``, ``r`` the ratio of the policy's probability of each vessel's sampled action to the collecting
    policy's. Low variance and never negative; TorchRL's ``kl_approx`` is the mean of ``-log r``, whose largest
    value over an epoch's minibatches of 255 vessel-steps was 0.026-0.031 where the KL on 2,000 samples was
    0.004-0.009 and SB3's estimate 0.009-0.014 (``experiments/scripts/first_step_kl.py``): as the stop's input it ended the
    from-scratch iterations at a quarter of SB3's steps (experiments/learning-log.md)."""
    import torch

    with torch.no_grad():
        log_r = policy.get_dist(minibatch).log_prob(minibatch["vessels", "action"]) - minibatch["vessels", "sample_log_prob"]
        return torch.mean(torch.expm1(log_r) - log_r).item()


def build(env, args):
    """The policy (a ``ProbabilisticActor``), the critic and the PPO loss."""
    import torch
    from tensordict.nn import AddStateIndependentNormalScale, NormalParamExtractor, TensorDictModule
    from torchrl.modules import MultiAgentMLP, ProbabilisticActor, TanhNormal
    from torchrl.objectives import ClipPPOLoss, ValueEstimators

    n_vessels = env.full_action_spec["vessels", "action"].shape[-2]
    obs_dim = env.observation_spec["vessels", "observation"].shape[-1]
    per_state = args.scale == "state"
    policy_net = torch.nn.Sequential(
        MultiAgentMLP(n_agent_inputs=obs_dim, n_agent_outputs=(2 if per_state else 1) * 3, n_agents=n_vessels,
                      centralised=False, share_params=True, depth=args.depth, num_cells=args.hidden,
                      activation_class=torch.nn.Tanh),
        # the head's second half is the log std; or one log std per channel, shared by every vessel and state
        NormalParamExtractor(scale_mapping="exp") if per_state else
        AddStateIndependentNormalScale(3, scale_mapping="exp", init_value=args.log_std_init),
    )
    policy = ProbabilisticActor(
        TensorDictModule(policy_net, in_keys=[("vessels", "observation")],
                         out_keys=[("vessels", "loc"), ("vessels", "scale")]),
        spec=env.full_action_spec["vessels", "action"], in_keys=[("vessels", "loc"), ("vessels", "scale")],
        out_keys=[("vessels", "action")], distribution_class=TanhNormal,
        distribution_kwargs={"low": -1.0, "high": 1.0}, return_log_prob=True,
        log_prob_key=("vessels", "sample_log_prob"))
    critic = TensorDictModule(
        MultiAgentMLP(n_agent_inputs=obs_dim, n_agent_outputs=1, n_agents=n_vessels,
                      centralised=args.critic == "central", share_params=True, depth=args.depth,
                      num_cells=args.hidden, activation_class=torch.nn.Tanh),
        in_keys=[("vessels", "observation")], out_keys=[("vessels", "state_value")])
    loss = ClipPPOLoss(actor_network=policy, critic_network=critic, clip_epsilon=0.2, entropy_coeff=1e-4,
                       normalize_advantage=args.normalize_advantage, loss_critic_type=args.critic_loss)
    loss.set_keys(reward=("vessels", "reward"), action=("vessels", "action"), value=("vessels", "state_value"),
                  sample_log_prob=("vessels", "sample_log_prob"), done=("vessels", "done"),
                  terminated=("vessels", "terminated"))
    loss.make_value_estimator(ValueEstimators.GAE, gamma=args.gamma, lmbda=args.lmbda)
    return policy, critic, loss


def init_last_layer(policy, log_std: float, zero_mean: bool) -> None:
    """The shared policy's last layer as ``baselines/train.py`` starts its SB3 policies: log std exactly
    ``log_std`` on every observation (SB3's ``log_std_init``; the head's rows, or ``--scale parameter``'s
    parameter); the mean's rows exactly zero with ``zero_mean`` (``tanh(0) = 0``: the residual's base
    controller), otherwise small (``multiagent_cli.small_action_rows``)."""
    import torch

    params = policy.module[0].module[0].params
    last = max(params.keys(), key=int)
    with torch.no_grad():
        weight, bias = params[last, "weight"], params[last, "bias"]
        weight[3:], bias[:] = 0.0, 0.0
        bias[3:] = log_std
        weight[:3] = 0.0 if zero_mean else small_action_rows(tuple(weight[:3].shape))
        scale = policy.module[0].module[1]
        if hasattr(scale, "state_independent_scale"):
            scale.state_independent_scale.fill_(log_std)


def deterministic(policy):
    """The shared policy network's deterministic action ``tanh(loc)`` on ``(batch, obs_dim)``: what is exported
    (TanhNormal's mode on [-1, 1])."""
    import torch

    net = policy.module[0].module[0].get_stateful_net(copy=True)

    class Mode(torch.nn.Module):
        def __init__(self):
            super().__init__()
            self.net = net

        def forward(self, obs):
            return torch.tanh(self.net(obs)[..., :3])

    return Mode().eval()


def torchrl_version() -> str:
    import torchrl

    return torchrl.__version__


def export(policy, env_options: dict, agents: list[str], obs_dim: int, out: Path, **meta) -> Path:
    from marine_formation.policies import export_policies

    return export_policies(out, {"shared": deterministic(policy)}, dict.fromkeys(agents, "shared"), env_options,
                           obs_dim, algorithm="PPO (TorchRL)", torchrl=torchrl_version(), **meta)


def main(argv=None) -> int:
    args = parse_args(argv)
    from marine_formation.extras import require

    torch = require("torch", "torchrl", "baselines/torchrl_ppo.py")
    require("torchrl", "torchrl", "baselines/torchrl_ppo.py")
    from torchrl.collectors import Collector
    from torchrl.data.replay_buffers import ReplayBuffer
    from torchrl.data.replay_buffers.samplers import SamplerWithoutReplacement
    from torchrl.data.replay_buffers.storages import LazyTensorStorage

    from marine_formation.integrations import torchrl_batched_env

    torch.manual_seed(args.seed)
    env = torchrl_batched_env(args.fleets, seed=args.seed, **args.env_options)
    policy, critic, loss = build(env, args)
    if args.start_at_base:
        init_last_layer(policy, args.log_std_init, zero_mean=args.env_options.get("action_mode") == "residual")
    collector = Collector(env, policy, frames_per_batch=args.frames, total_frames=args.frames * args.iterations,
                          auto_register_policy_transforms=True)
    buffer = ReplayBuffer(storage=LazyTensorStorage(args.frames), sampler=SamplerWithoutReplacement(),
                          batch_size=min(args.minibatch, args.frames))
    optimiser = torch.optim.Adam(loss.parameters(), args.lr)
    scaler = ReturnScaler(args.gamma) if args.norm_reward else None
    obs_dim = env.observation_spec["vessels", "observation"].shape[-1]
    validation = Validation(args, env.n_vessels, obs_dim) if args.eval_every else None
    args.out.mkdir(parents=True, exist_ok=True)
    rows, start = [], time.perf_counter()
    for it, batch in enumerate(collector, start=1):
        reward_mean = batch["next", "vessels", "reward"].mean().item()  # as the env pays it, before any scaling
        if scaler is not None:
            scale_rewards(batch, scaler)
        lr = args.lr * (1.0 - (it - 1) / args.iterations) if args.lr_schedule == "linear" else args.lr
        for group in optimiser.param_groups:
            group["lr"] = lr
        with torch.no_grad():
            loss.value_estimator(batch, params=loss.critic_network_params, target_params=loss.target_critic_network_params)
        buffer.extend(batch.reshape(-1))
        updates, kls, stopped = 0, [], False
        for _ in range(args.epochs):
            for _ in range(max(1, args.frames // buffer.batch_size)):
                minibatch = buffer.sample()
                parts = loss(minibatch)
                if args.target_kl is not None:  # one more policy forward a minibatch: only when a stop reads it
                    kls.append(approx_kl(policy, minibatch))
                if kls and kls[-1] > 1.5 * args.target_kl:
                    stopped = True  # SB3's rule: this minibatch's step is not taken, nor any after it
                    break
                total = parts["loss_objective"] + parts["loss_critic"] + parts["loss_entropy"]
                optimiser.zero_grad()
                total.backward()
                torch.nn.utils.clip_grad_norm_(loss.parameters(), 1.0)
                optimiser.step()
                updates += 1
            if stopped:
                break
        collector.update_policy_weights_()
        target, value = batch["value_target"], batch["vessels", "state_value"]  # GAE writes its targets at the root
        explained = 1.0 - ((target - value).var() / target.var().clamp_min(1e-12)).item()  # the critic's fit
        ended = batch["next", "done"].squeeze(-1)
        late = batch["next", "episode", "formation_rms_settled"][ended]
        rows.append({"iteration": it, "frames": it * args.frames, "vessel_frames": it * args.frames * env.n_vessels,
                     "reward_mean": reward_mean,
                     "episodes": int(ended.sum()), "late_rms": late.mean().item() if late.numel() else float("nan"),
                     "loss_objective": parts["loss_objective"].item(), "loss_critic": parts["loss_critic"].item(),
                     "explained_variance": round(explained, 4),
                     "action_std": batch["vessels", "scale"].mean().item() if ("vessels", "scale") in batch.keys(True)
                     else float("nan"),
                     "kl_max": max(kls, default=float("nan")), "updates": updates, "lr": lr,
                     "wall_s": round(time.perf_counter() - start, 2)})
        rows[-1]["validation_rms"] = float("nan")
        if validation is not None and (it % args.eval_every == 0 or it == args.iterations):
            rows[-1]["validation_rms"] = validation(policy, it, rows[-1]["vessel_frames"])
        write_progress(args.out, rows)
        print(f"iteration {it}: frames {rows[-1]['frames']}, reward per vessel-step {rows[-1]['reward_mean']:.4g}, "
              f"late RMS {rows[-1]['late_rms']:.4g} m over {rows[-1]['episodes']} episodes, {rows[-1]['wall_s']} s",
              flush=True)
    collector.shutdown()
    write_run(args.out, "torchrl_ppo.py", argv, rows, algorithm="MAPPO" if args.critic == "central" else "IPPO",
              library=f"TorchRL {torchrl_version()}", env=dict(args.env_options), seed=args.seed,
              fleet_steps=rows[-1]["frames"], vessel_frames=rows[-1]["vessel_frames"], wall_s=rows[-1]["wall_s"],
              **({} if validation is None else {"selected_at": validation.best_iteration}))
    torch.save({"policy": policy.state_dict(), "critic": critic.state_dict(), "optimiser": optimiser.state_dict(),
                "reward_scaler": None if scaler is None else scaler.state_dict(),
                "args": {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()}},
               args.out / "checkpoint.pt")
    agents = [f"vessel_{i}" for i in range(env.n_vessels)]
    path = export(policy, dict(args.env_options), agents, obs_dim, args.out / "export")
    if validation is not None:
        validation.write(args.out)
    print(f"checkpoint {args.out / 'checkpoint.pt'}; exported policy {path} "
          f"(marine-formation benchmark --controllers export:{path} --trust-policy-files)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
