"""Train a residual or from-scratch policy on a scenario, with validation, the best checkpoint, logs and a curve.

    python baselines/train.py --algo ppo --mode residual --base eso_dsc_robust --scenario hard \\
        --timesteps 300000 --seed 0 --out runs/ppo_residual_hard
    marine-formation benchmark --controllers eso_dsc_robust,sb3:runs/ppo_residual_hard/best_model.zip

One shared policy for every vessel, trained on ``SharedPolicyVecEnv`` (every vessel of every fleet is one
SB3 env: the fastest view, batched in one compiled call) under ``VecMonitor``; PPO gets ``--fleets`` fleets
(default 8), SAC and TD3 two. In residual mode the policy's output layer starts at zero, so training starts
exactly from the base controller. Every ``--eval-every`` timesteps the deterministic policy plays the
validation seeds (9000 + k: never a training fleet's seed, never the benchmark's held-out range from
10 000) through the centralised env, the same way the benchmark scores it; the checkpoint with the lowest
late formation RMS is kept as ``best_model.zip``. Written to ``--out``: ``model.zip`` (last),
``best_model.zip``, a ``.json`` beside each (the env options, which ``marine-formation benchmark`` reads,
and the whole config), ``progress.csv`` (SB3's logger; TensorBoard events too where ``tensorboard`` is
installed), ``validation.csv`` and ``curve.png`` (validation return and late formation RMS against
timesteps, with the base controller's level).
"""

from __future__ import annotations

import argparse
import csv
import json
import shlex
import sys
import time
from pathlib import Path
from typing import Sequence

import numpy as np

from marine_formation.benchmark.policies import ObservationNormalizer, PerVessel, ZeroAction
from marine_formation.benchmark.run import BenchmarkConfig, make_env, play
from marine_formation.defaults import DECISION_DT

ALGOS = ("ppo", "sac", "td3")
BASES = ("eso_dsc_robust", "eso_dsc", "dsc_no_eso", "pd")
VALIDATION_SEED = 9000


def env_options(args) -> dict:
    """The env options of the run (what the benchmark needs to rebuild its env)."""
    options = {"scenario": args.scenario, "action_mode": args.mode, "decision_dt": args.decision_dt}
    if args.mode == "residual":
        options.update(base_controller=args.base, residual_gain=args.kappa)
        if args.observe_estimates and args.base.startswith("eso_dsc"):
            options["observe_base_estimates"] = True
    options.update(args.env_options)
    return options


def zero_init_residual(model, algo: str) -> None:
    """The policy's mean output exactly zero: a residual starts as its base controller."""
    import torch

    layers = {"ppo": lambda p: [p.action_net], "sac": lambda p: [p.actor.mu],
              "td3": lambda p: [p.actor.mu[-2], p.actor_target.mu[-2]]}[algo](model.policy)
    with torch.no_grad():
        for layer in layers:
            layer.weight.zero_()
            layer.bias.zero_()


def actor_parameters(model) -> list:
    """The parameters of a PPO policy's action distribution (its network, mean layer and log std), not its critic's."""
    policy = model.policy
    return [*policy.mlp_extractor.policy_net.parameters(), *policy.action_net.parameters(), policy.log_std]


def average_targets(observations: np.ndarray, window: int, options: dict) -> np.ndarray:
    """The residual actions that replace the base's sway and yaw command by the mean of its last ``window``
    commands (``benchmarks/command_shaping.py``'s ``MovingAverage``), from vessel observations that hold the base's
    command and at least ``window - 1`` past ones (``observe_base_history``): ``(n, obs_dim) -> (n, 3)``."""
    from marine_formation.envs.config import FormationConfig
    from marine_formation.envs.outputs import thrust_column

    c = FormationConfig.build(**options).resolved
    first = thrust_column(c.n_neighbours) + 3  # the base's current command, then its past ones, newest first
    commands = observations[:, first:first + 3 * window].reshape(len(observations), window, 3)
    actions = np.zeros((len(observations), 3), dtype=np.float32)
    actions[:, 1:] = (commands.mean(axis=1) - commands[:, 0])[:, 1:] / c.residual_gain
    return np.clip(actions, -1.0, 1.0)


def start_at_average(model, venv, window: int, options: dict, steps: int, epochs: int = 100, batch: int = 512,
                     on: Sequence[str] | None = None, balance: float = 0.0) -> dict:
    """Fit the PPO policy's mean to :func:`average_targets` on ``steps`` decision steps of the base alone (zero
    residual) before PPO starts; the value network and log std stay as they are. ``on``: the scenarios whose
    steps get the average as their target, the others zero (the base's own command), so the policy has to tell
    them apart from what it observes; ``None``: every step. Adam over ``epochs`` passes of minibatches of
    ``batch``, its rate annealed from 1e-3 to 1e-5 (400 full-batch steps, the first version, fitted the gate of
    ``on`` too coarsely: docs/learning.md, "The gated generalist").
    ``balance``: each scenario's steps weighted by ``(P_on / P_s) ** balance``, ``P_s`` the power of the average's
    correction on scenario ``s`` and ``P_on`` on the ``on`` scenarios, so a share of it applied where it is small
    (slow thrusters alone: the scenario most hurt by the average's delay) costs more than its size says.
    Returns the fit's RMS error and, per scenario, the share of the average the fitted mean applies (the
    least-squares slope of its sway/yaw actions on the average's: 1 = the average, 0 = the base)."""
    import torch

    observations, names = [venv.reset()], [venv.unwrapped.scenarios()]
    zero = np.zeros((venv.num_envs, 3), dtype=np.float32)
    for _ in range(steps - 1):
        observations.append(venv.step(zero)[0])
        names.append(venv.unwrapped.scenarios())
    obs, names = np.concatenate(observations).astype(np.float32), np.concatenate(names).astype(str)
    average = average_targets(obs, window, options)
    rows_of = {name: names == name for name in sorted(set(names))}
    chosen = np.ones(len(obs), dtype=bool) if on is None else np.isin(names, list(on))
    target = torch.as_tensor(np.where(chosen[:, None], average, 0.0).astype(np.float32))
    x = torch.as_tensor(obs)
    weight = np.ones(len(obs), dtype=np.float32)
    if balance and on is not None and chosen.any():
        target_power = float(np.mean(average[chosen, 1:] ** 2))
        for rows in rows_of.values():
            weight[rows] = (target_power / (float(np.mean(average[rows, 1:] ** 2)) + 1e-12)) ** balance
        weight /= weight.mean()
    weight = torch.as_tensor(weight)[:, None]
    policy = model.policy

    def mean_of(rows):
        return policy.action_net(policy.mlp_extractor.forward_actor(policy.extract_features(rows)))

    optimiser = torch.optim.Adam(actor_parameters(model), lr=1e-3)  # the log std gets no gradient from the mean
    batch = min(batch, len(x))
    per_epoch = len(x) // batch
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, epochs * per_epoch, eta_min=1e-5)
    shuffle = torch.Generator().manual_seed(int(model.seed or 0))
    for _ in range(epochs):
        order = torch.randperm(len(x), generator=shuffle)
        for k in range(per_epoch):
            rows = order[k * batch:(k + 1) * batch]
            optimiser.zero_grad()
            (weight[rows] * (mean_of(x[rows]) - target[rows]) ** 2).mean().backward()
            optimiser.step()
            schedule.step()
    with torch.no_grad():
        mean = mean_of(x)
        loss = float(torch.nn.functional.mse_loss(mean, target))
    fitted = mean.numpy()[:, 1:]
    share = {name: float(np.sum(fitted[rows] * average[rows, 1:]) / max(np.sum(average[rows, 1:] ** 2), 1e-12))
             for name, rows in rows_of.items()}
    return {"rms_error": loss ** 0.5, "share_of_average": share}


def make_model(algo: str, venv, seed: int, steps: int, log_std_init: float, gamma: float = 0.99,
               learning_starts: int = 10_000, target_kl: float | None = None, lr_schedule: str = "constant",
               n_steps: int | None = None, batch_size: int | None = None, n_epochs: int = 10,
               learning_rate: float = 3e-4, policy_width: int = 64):
    """PPO with rollouts of up to 512 steps per env (or ``n_steps``), minibatches of up to 256 (or
    ``batch_size``), ``n_epochs`` epochs (``target_kl``: its epochs stop early past 1.5 x that KL);
    SAC and TD3 with one gradient step per vector step (a replay ratio of 1 / num_envs: 6 vessel-envs on the
    default 2 fleets) after ``learning_starts`` vessel-steps. ``lr_schedule="linear"`` anneals the learning rate
    from ``learning_rate`` to 0 over the run."""
    from stable_baselines3 import PPO, SAC, TD3

    lr = learning_rate if lr_schedule == "constant" else (lambda remaining: learning_rate * remaining)
    if algo == "ppo":
        n_steps = n_steps or max(16, min(512, steps // venv.num_envs))
        batch = batch_size or max(16, min(256, n_steps * venv.num_envs // 4))
        return PPO("MlpPolicy", venv, n_steps=n_steps, batch_size=batch, n_epochs=n_epochs, learning_rate=lr,
                   gamma=gamma,
                   target_kl=target_kl, seed=seed, device="cpu", policy_kwargs=dict(log_std_init=log_std_init, **(
                       {} if policy_width == 64 else {"net_arch": dict(pi=[policy_width] * 2, vf=[64, 64])})),
                   verbose=0)
    off_policy = dict(learning_starts=min(learning_starts, steps // 2), gamma=gamma, train_freq=1, gradient_steps=1,
                      batch_size=256, seed=seed, device="cpu", verbose=0)
    if lr_schedule == "linear":  # else each algorithm's own default rate (SAC 3e-4, TD3 1e-3)
        off_policy["learning_rate"] = lr
    return (SAC if algo == "sac" else TD3)("MlpPolicy", venv, **off_policy)


def validate(model, options: dict, seeds: int, seconds: float,
             normalizer: ObservationNormalizer | None = None, also: tuple[str, ...] = ()) -> dict[str, float]:
    """Mean return and late formation RMS of ``model`` (None: the base controller alone) on the validation
    seeds, through the benchmark's centralised env, with the observation normalisation it trains under.

    A scenario mixture is validated on each member drawn with a positive weight (``rms/NAME``, ``return/NAME``);
    its ``formation_rms_settled`` is then the geometric mean over them (the checkpoint with the lowest has the
    lowest mean log-ratio to any fixed reference: no scenario's scale dominates). The scenarios of ``also``
    (``--also``'s fleets of another size) join the members."""
    from marine_formation.scenarios import ScenarioMixture

    config = BenchmarkConfig(("nominal",), ("eso_dsc",), seeds=1, seconds=seconds,
                             decision_dt=options["decision_dt"])
    opts = {k: v for k, v in options.items() if k not in ("scenario", "decision_dt")}
    mixture = ScenarioMixture.parse(options["scenario"])
    names = [options["scenario"]] if mixture is None else [n for n, w in zip(mixture.names, mixture.weights) if w]
    names += [name for name in also if name not in names]
    out: dict[str, float] = {}
    for name in names:
        env = make_env(name, {**opts, "scenario": options["scenario"]}, config)
        n = env.unwrapped.config.n_vessels
        policy = ZeroAction(env) if model is None else PerVessel(model, n, normalizer)
        returns, errors = [], []
        for k in range(seeds):
            total, _, info = play(env, policy, VALIDATION_SEED + k)
            returns.append(total)
            errors.append(float(info["formation_rms_settled"]))
        env.close()
        out[f"return/{name}"], out[f"rms/{name}"] = float(np.mean(returns)), float(np.mean(errors))
    if len(names) == 1:
        return {"return": out[f"return/{names[0]}"], "formation_rms_settled": out[f"rms/{names[0]}"]}
    return {"return": float(np.mean([out[f"return/{n}"] for n in names])),
            "formation_rms_settled": float(np.exp(np.mean([np.log(out[f"rms/{n}"]) for n in names]))), **out}


def curve(path: Path, rows: list[dict], base: dict) -> None:
    from marine_formation._optional import require_matplotlib

    plt = require_matplotlib()
    steps = [r["timesteps"] for r in rows]
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
    for ax, key, label in ((axes[0], "return", "validation return"),
                           (axes[1], "formation_rms_settled", "late formation RMS [m]")):
        ax.plot(steps, [r[key] for r in rows], marker="o", label="policy")
        ax.axhline(base[key], color="k", ls="--", lw=1, label="base controller")
        ax.set_xlabel("timesteps")
        ax.set_ylabel(label)
    axes[1].set_yscale("log")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def train(args) -> dict:
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from marine_formation.envs.sb3 import ConcatVecEnv, SharedPolicyVecEnv

    import torch

    # one intra-op thread by default: several seeds train side by side, one per core, and oversubscribed OpenMP
    # threads spin (three 2-thread runs on 2 cores took 8 min for their first validation; one thread each, 40 s)
    torch.set_num_threads(args.threads)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    options = env_options(args)
    also = tuple(name for name, _ in args.also)
    steps = int(round(args.episode_seconds / args.decision_dt))
    fleets = args.fleets or (8 if args.algo == "ppo" else 2)
    venv = SharedPolicyVecEnv(n_fleets=fleets, max_episode_steps=steps, **options)
    if args.also:  # fleets of other sizes beside the main ones: one SB3 env a vessel either way
        venv = ConcatVecEnv([venv] + [SharedPolicyVecEnv(n_fleets=n, max_episode_steps=steps,
                                                         **{**options, "scenario": name}) for name, n in args.also])
    venv = VecMonitor(venv, info_keywords=("formation_rms_settled",))
    venv.seed(args.seed)
    # VecMonitor inside: the logged episode returns are the env's; the normalised rewards only train
    norm = None
    if args.norm_obs or args.norm_reward:
        venv = norm = VecNormalize(venv, norm_obs=args.norm_obs, norm_reward=args.norm_reward, gamma=args.gamma,
                                   clip_obs=10.0)
    model = make_model(args.algo, venv, args.seed, max(args.timesteps, 1), args.log_std_init, args.gamma,
                       args.learning_starts, args.target_kl, args.lr_schedule, args.n_steps, args.batch_size,
                       args.epochs, args.learning_rate, args.policy_width)
    if args.mode == "residual":
        zero_init_residual(model, args.algo)
    fit = None
    if args.start_average:
        fit_start = time.perf_counter()
        fit = start_at_average(model, venv, args.start_average, options, steps=args.start_average_steps,
                               on=args.start_average_on, balance=args.start_average_balance)
        fit["wall_s"] = time.perf_counter() - fit_start  # collecting the base's steps and fitting them
        if not args.quiet:
            print(f"policy mean fitted to the {args.start_average}-command average"
                  f"{'' if args.start_average_on is None else ' on ' + ','.join(args.start_average_on)}: "
                  f"RMS error {fit['rms_error']:.4f}, share of the average applied {fit['share_of_average']}")
    formats = ["csv"]
    try:
        import tensorboard  # noqa: F401

        formats.append("tensorboard")
    except ImportError:
        print("tensorboard is not installed: CSV logs only (pip install tensorboard)", file=sys.stderr)
    model.set_logger(configure(str(out), formats))
    config = {"env": options, "algo": args.algo, "mode": args.mode, "timesteps": args.timesteps, "seed": args.seed,
              "fleets": fleets, "also": [f"{name}:{n}" for name, n in args.also],
              "episode_seconds": args.episode_seconds, "gamma": args.gamma,
              "log_std_init": args.log_std_init, "norm_obs": args.norm_obs, "norm_reward": args.norm_reward,
              "target_kl": args.target_kl, "lr_schedule": args.lr_schedule, "learning_rate": args.learning_rate,
              "threads": args.threads,
              "start_average": args.start_average, "critic_warmup": args.critic_warmup,
              "start_average_on": args.start_average_on, "start_average_balance": args.start_average_balance,
              "policy_width": args.policy_width, "start_fit": fit,
              "validation_seeds":
              [VALIDATION_SEED, VALIDATION_SEED + args.eval_seeds - 1], "command": "python baselines/train.py " +
              " ".join(shlex.quote(a) for a in args.argv)}
    base = validate(None, options if args.mode == "residual" else {**options, "action_mode": "residual",
                                                                   "base_controller": args.base},
                    args.eval_seeds, args.episode_seconds, also=also)
    rows: list[dict] = []
    best = {"formation_rms_settled": np.inf}
    start = time.perf_counter()

    def normalizer() -> ObservationNormalizer | None:
        return ObservationNormalizer.of(norm) if args.norm_obs else None

    def save(name: str, extra: dict) -> None:
        model.save(out / f"{name}.zip")
        stats = normalizer()
        extra = {**extra, "observation_normalization": None if stats is None else stats.to_json()}
        (out / f"{name}.json").write_text(json.dumps({**config, **extra}, indent=1))

    def evaluate_now(timesteps: int) -> None:
        score = validate(model, options, args.eval_seeds, args.episode_seconds, normalizer(), also)
        rows.append({"timesteps": timesteps, "wall_s": time.perf_counter() - start, **score})
        model.logger.record("validation/return", score["return"])
        model.logger.record("validation/formation_rms_settled", score["formation_rms_settled"])
        if score["formation_rms_settled"] < best["formation_rms_settled"]:
            best.update(score, timesteps=timesteps)
            save("best_model", {"selected_at": timesteps, "validation": score})

    class Progress(BaseCallback):
        def _on_training_start(self):
            try:
                from tqdm import tqdm

                self.bar = tqdm(total=args.timesteps, desc=f"{args.algo} {args.mode}", disable=args.quiet,
                                file=sys.stderr)
            except ImportError:
                self.bar = None
            self.next_eval = args.eval_every

        def _on_step(self):
            if self.bar is not None:
                self.bar.n = self.num_timesteps
                self.bar.refresh()
            if self.num_timesteps >= self.next_eval:
                evaluate_now(self.num_timesteps)
                self.next_eval += args.eval_every
            return True

        def _on_rollout_end(self):  # before each update: the actor learns only after the critic's warm-up
            if args.critic_warmup:
                for parameter in actor_parameters(self.model):
                    parameter.requires_grad_(self.num_timesteps > args.critic_warmup)

        def _on_training_end(self):
            if self.bar is not None:
                self.bar.close()

    evaluate_now(0)
    if args.timesteps > 0:
        model.learn(args.timesteps, callback=Progress())
    wall = time.perf_counter() - start
    config["wall_s"] = wall
    save("model", {"validation": rows[-1]})
    if rows[-1]["timesteps"] != model.num_timesteps:
        evaluate_now(model.num_timesteps)
    with open(out / "validation.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    curve(out / "curve.png", rows, base)
    if (out / "best_model.json").exists():  # the selected checkpoint carries the whole run's wall time too
        meta = json.loads((out / "best_model.json").read_text())
        (out / "best_model.json").write_text(json.dumps({**meta, "wall_s": wall}, indent=1))
    summary = {"base": base, "best": best, "last": rows[-1], "wall_s": wall}
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    if not args.quiet:
        print(json.dumps(summary, indent=1))
    return summary


def also_fleets(text: str) -> tuple[str, int]:
    """``--also``'s ``SCENARIO:FLEETS`` (one suite scenario, a positive number of fleets)."""
    from marine_formation.scenarios import get_scenario

    name, _, count = text.partition(":")
    if not count.isdigit() or int(count) < 1:
        raise argparse.ArgumentTypeError(f"--also takes SCENARIO:FLEETS with FLEETS >= 1, got {text!r}")
    try:
        get_scenario(name)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return name, int(count)


def parse(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--algo", choices=ALGOS, default="ppo")
    p.add_argument("--mode", choices=("residual", "force"), default="residual")
    p.add_argument("--base", choices=BASES, default="eso_dsc_robust", help="residual mode's base controller "
                   "(force mode: the level drawn on the curve)")
    p.add_argument("--scenario", default="nominal", help="a suite scenario, or a mixture drawn per episode and "
                   "fleet: 'nominal,hard' or 'nominal:1,hard:3' (validated on each member)")
    p.add_argument("--timesteps", type=int, default=200_000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--fleets", type=int, default=None, help="fleets of the training VecEnv (default 8 for PPO, 2 "
                   "otherwise)")
    p.add_argument("--also", type=also_fleets, nargs="+", default=[], metavar="SCENARIO:FLEETS",
                   help="fleets of a scenario of another fleet size trained beside --scenario's (e.g. fleet10:1), "
                        "validated as one more member")
    p.add_argument("--kappa", type=float, default=0.2, help="residual gain")
    p.add_argument("--decision-dt", type=float, default=DECISION_DT)
    p.add_argument("--episode-seconds", type=float, default=600.0)
    p.add_argument("--n-steps", type=int, default=None,
                   help="PPO: steps per env and rollout (default: up to 512, fewer for a short run)")
    p.add_argument("--batch-size", type=int, default=None, help="PPO: the minibatch in vessel-steps (default up to 256)")
    p.add_argument("--epochs", type=int, default=10, help="PPO: epochs per rollout")
    p.add_argument("--log-std-init", type=float, default=-2.0, help="PPO's initial log standard deviation")
    p.add_argument("--gamma", type=float, default=None, help="discount per decision step (default 0.99: a 50 s "
                   "horizon at the default decision step; the vessel's slowest time constants are minutes)")
    p.add_argument("--horizon", type=float, default=None, help="the discount as a horizon in simulated seconds, "
                   "gamma = 1 - decision_dt / horizon (instead of --gamma; the same horizon at any decision step)")
    p.add_argument("--norm-reward", action=argparse.BooleanOptionalAction, default=True, help="scale rewards by "
                   "the running std of the discounted return (SB3's VecNormalize; on by default)")
    p.add_argument("--norm-obs", action=argparse.BooleanOptionalAction, default=False, help="standardise "
                   "observations by running statistics (VecNormalize), saved in the model's .json and applied by "
                   "the benchmark")
    p.add_argument("--target-kl", type=float, default=None, help="PPO: stop an update's epochs once the KL to the "
                   "rollout's policy passes 1.5 x this (from scratch: 0.02; without it PPO's late updates collapsed)")
    p.add_argument("--learning-rate", type=float, default=3e-4, help="the optimiser's learning rate (the start of "
                   "a linear schedule)")
    p.add_argument("--lr-schedule", choices=("constant", "linear"), default="constant", help="the learning rate "
                   "constant, or annealed linearly to 0")
    p.add_argument("--learning-starts", type=int, default=10_000, help="SAC/TD3: vessel-steps of random actions "
                   "before the first update")
    p.add_argument("--observe-estimates", action="store_true", help="observe the base ESO's estimates")
    p.add_argument("--env-options", type=json.loads, default={}, help="more env options as a JSON object, e.g. "
                   "'{\"reward_weights\": {\"effort\": 20}}' (saved with the model, so the benchmark rebuilds them)")
    p.add_argument("--start-average", type=int, default=0, metavar="K", help="PPO residual: start the policy's "
                   "mean at the average of the base's last K sway and yaw commands (needs observe_base_history >= "
                   "K - 1 in --env-options; benchmarks/command_shaping.py) instead of zero")
    p.add_argument("--start-average-on", type=lambda t: t.split(","), default=None, metavar="A,B",
                   help="--start-average's target only on these scenarios of the mixture (zero, the base's command, "
                        "on the others): the start has to tell them apart from its observation")
    p.add_argument("--start-average-balance", type=float, default=0.0, metavar="B", help="weight each scenario's "
                   "steps in the --start-average-on fit by (P_on / P_s) ** B, P the power of the average's correction "
                   "(0: plain least squares; 0.5: a share applied where the correction is small costs more)")
    p.add_argument("--policy-width", type=int, default=64, help="PPO: units in each of the actor's two hidden "
                   "layers (the critic keeps 64)")
    p.add_argument("--start-average-steps", type=int, default=600, help="decision steps of the base alone the "
                   "--start-average fit sees")
    p.add_argument("--critic-warmup", type=int, default=0, metavar="STEPS", help="PPO: update only the critic "
                   "for the first STEPS timesteps (the policy as it starts: a residual's base, or --start-average's "
                   "fit), so the first policy updates follow a fitted value")
    p.add_argument("--eval-every", type=int, default=20_000, help="timesteps between validations")
    p.add_argument("--eval-seeds", type=int, default=5)
    p.add_argument("--threads", type=int, default=1, help="torch's intra-op threads (default 1: one run per core)")
    p.add_argument("--out", default="runs/train")
    p.add_argument("--quiet", action="store_true")
    args = p.parse_args(argv)
    owned = {"scenario", "action_mode", "decision_dt", "base_controller", "residual_gain", "observe_base_estimates"}
    if not isinstance(args.env_options, dict) or owned & set(args.env_options):
        p.error(f"--env-options must be a JSON object without the options set by other flags ({sorted(owned)}), "
                f"got {args.env_options!r}")
    if args.start_average and (args.algo != "ppo" or args.mode != "residual" or args.norm_obs or
                               args.env_options.get("observe_base_history", 0) < args.start_average - 1):
        p.error(f"--start-average {args.start_average} needs --algo ppo, --mode residual, no --norm-obs and "
                f"observe_base_history >= {args.start_average - 1} in --env-options, got --algo {args.algo}, "
                f"--mode {args.mode}, --env-options {json.dumps(args.env_options)}")
    if args.start_average_on is not None:
        from marine_formation.scenarios import ScenarioMixture

        try:
            mixture = ScenarioMixture.parse(args.scenario)
        except ValueError:
            mixture = None  # train() reports a bad --scenario itself
        played = [*(mixture.names if mixture else [args.scenario]), *(name for name, _ in args.also)]
        unknown = [name for name in args.start_average_on if name not in played]
        if not args.start_average or unknown:
            p.error(f"--start-average-on needs --start-average and names among the scenarios trained on "
                    f"({played}), got {','.join(args.start_average_on)}")
    if args.policy_width != 64 and args.algo != "ppo" or not 1 <= args.policy_width <= 4096:
        p.error(f"--policy-width must be 1-4096 and needs --algo ppo, got {args.policy_width} with --algo {args.algo}")
    if not (0 <= args.start_average_balance <= 2) or (args.start_average_balance and args.start_average_on is None):
        p.error(f"--start-average-balance must be in [0, 2] and needs --start-average-on, got "
                f"{args.start_average_balance}")
    if not (0 < args.learning_rate <= 1):
        p.error(f"--learning-rate must be in (0, 1], got {args.learning_rate}")
    if args.critic_warmup and (args.algo != "ppo" or not 0 < args.critic_warmup < max(args.timesteps, 1)):
        p.error(f"--critic-warmup needs --algo ppo and fewer steps than --timesteps ({args.timesteps}), got "
                f"{args.critic_warmup} with --algo {args.algo}")
    if args.gamma is not None and args.horizon is not None:
        p.error("give --gamma or --horizon, not both")
    if args.horizon is not None:
        if not args.horizon > args.decision_dt:
            p.error(f"--horizon must be more than --decision-dt ({args.decision_dt} s), got {args.horizon}")
        args.gamma = 1.0 - args.decision_dt / args.horizon
    args.gamma = 0.99 if args.gamma is None else args.gamma
    if not 0.0 < args.gamma <= 1.0:
        p.error(f"--gamma must be in (0, 1], got {args.gamma}")
    if args.target_kl is not None and not args.target_kl > 0:
        p.error(f"--target-kl must be > 0, got {args.target_kl}")
    if args.learning_starts < 0:
        p.error(f"--learning-starts must be >= 0, got {args.learning_starts}")
    for name in ("n_steps", "batch_size", "epochs"):
        if getattr(args, name) is not None and getattr(args, name) < 1:
            p.error(f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")
    args.argv = list(sys.argv[1:] if argv is None else argv)
    return args


if __name__ == "__main__":
    train(parse())
