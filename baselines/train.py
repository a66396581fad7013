"""Train a residual or from-scratch policy on a scenario, with validation, the best checkpoint, logs and a curve.

    python baselines/train.py --algo ppo --mode residual --base eso_dsc_robust --scenario hard \\
        --timesteps 300000 --seed 0 --out runs/ppo_residual_hard
    python baselines/train.py --recipe runs/ppo_residual_hard/recipe.toml --seed 1 --out runs/ppo_residual_hard_s1
    marine-formation benchmark --controllers eso_dsc_robust,sb3:runs/ppo_residual_hard/best_model.zip

The options are the fields of :class:`recipe.Recipe` (``baselines/recipe.py``); a run folder holds its
``recipe.toml``; the start fit of ``--start-average`` is ``baselines/start_fit.py``.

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

import csv
import json
import sys
import time
from pathlib import Path

import numpy as np

from marine_formation.policies import ObservationNormalizer, PerVessel, ZeroAction
from marine_formation.benchmark.run import BenchmarkConfig, make_env
from marine_formation.evaluation import play

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the sibling modules when run as a script
from recipe import Recipe  # noqa: E402
from start_fit import actor_parameters, start_at_average  # noqa: E402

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
            episode = play(env, policy, VALIDATION_SEED + k)
            total, info = episode.total, episode.info
            returns.append(total)
            errors.append(float(info["formation_rms_settled"]))
        env.close()
        out[f"return/{name}"], out[f"rms/{name}"] = float(np.mean(returns)), float(np.mean(errors))
    if len(names) == 1:
        return {"return": out[f"return/{names[0]}"], "formation_rms_settled": out[f"rms/{names[0]}"]}
    return {"return": float(np.mean([out[f"return/{n}"] for n in names])),
            "formation_rms_settled": float(np.exp(np.mean([np.log(out[f"rms/{n}"]) for n in names]))), **out}


def curve(path: Path, rows: list[dict], base: dict) -> None:
    from marine_formation.extras import require_matplotlib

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


def train(args: Recipe) -> dict:
    """Run ``args`` (a :class:`~recipe.Recipe`): the run folder gets the checkpoints, their sidecars, the logs, the
    curve and ``recipe.toml`` (``train.py --recipe FILE`` reruns it)."""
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
    (out / "recipe.toml").write_text(args.to_toml())
    options = env_options(args)
    also_pairs = args.also_fleets()
    also = tuple(name for name, _ in also_pairs)
    steps = int(round(args.episode_seconds / args.decision_dt))
    fleets = args.fleets or (8 if args.algo == "ppo" else 2)
    venv = SharedPolicyVecEnv(n_fleets=fleets, max_episode_steps=steps, **options)
    if also_pairs:  # fleets of other sizes beside the main ones: one SB3 env a vessel either way
        venv = ConcatVecEnv([venv] + [SharedPolicyVecEnv(n_fleets=n, max_episode_steps=steps,
                                                         **{**options, "scenario": name}) for name, n in also_pairs])
    venv = VecMonitor(venv, info_keywords=("formation_rms_settled",))
    venv.seed(args.seed)
    # VecMonitor inside: the logged episode returns are the env's; the normalised rewards only train
    norm = None
    if args.norm_obs or args.norm_reward:
        venv = norm = VecNormalize(venv, norm_obs=args.norm_obs, norm_reward=args.norm_reward, gamma=args.discount,
                                   clip_obs=10.0)
    model = make_model(args.algo, venv, args.seed, max(args.timesteps, 1), args.log_std_init, args.discount,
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
              "fleets": fleets, "also": list(args.also),
              "episode_seconds": args.episode_seconds, "gamma": args.discount,
              "log_std_init": args.log_std_init, "norm_obs": args.norm_obs, "norm_reward": args.norm_reward,
              "target_kl": args.target_kl, "lr_schedule": args.lr_schedule, "learning_rate": args.learning_rate,
              "threads": args.threads,
              "start_average": args.start_average, "critic_warmup": args.critic_warmup,
              "start_average_on": args.start_average_on, "start_average_balance": args.start_average_balance,
              "policy_width": args.policy_width, "start_fit": fit,
              "validation_seeds":
              [VALIDATION_SEED, VALIDATION_SEED + args.eval_seeds - 1], "command": args.command()}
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


def parse(argv=None) -> Recipe:
    """The :class:`~recipe.Recipe` of a command line (``--recipe FILE`` and flags); ``--help`` lists every flag."""
    return Recipe.from_args(argv)


def main(argv=None) -> dict:
    return train(parse(argv))


if __name__ == "__main__":
    main()
