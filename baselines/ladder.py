"""The training recipes of the shipped PPO policies (experiments/learning-log.md): each rung's recipe, its training seeds
and its scores. The from-scratch task ladder (force mode), and the residuals over an expert (residual mode,
shipped as ``ppo_residual_*``), the generalist among them.

    python baselines/ladder.py train nominal --seeds 0 1 2 --jobs 2     # runs/ladder/nominal_s{0,1,2}
    python baselines/ladder.py score nominal                            # held-out seeds, paired, curves
    python baselines/ladder.py ship nominal                             # marine_formation/zoo/policies/ppo_scratch_nominal_s*
    python baselines/ladder.py list

A rung is one task with one PPO recipe (force mode with no base controller in the loop, or a residual on
one) run by ``baselines/train.py`` with several seeds. ``score`` plays each seed's best checkpoint and the reference
controllers on the benchmark's held-out seeds (10 from 10 000; the same starts and loads for every
controller, at the rung's decision step), and writes ``runs/ladder/RUNG.md`` (the table: late formation RMS
per seed, the paired difference to ``eso_dsc_robust`` with its 95 % Student-t interval, terminations,
collisions, the ratio to the expert), ``RUNG.json`` (the records) and ``RUNG_curve.png`` (validation late
RMS against timesteps: the mean over seeds and the band between the best and worst seed).
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from marine_formation.defaults import EPISODE_SECONDS
from marine_formation.zoo import POLICY_ROOT

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # recipe.py beside it, however this module is imported
from recipe import Recipe  # noqa: E402
REFERENCES = ("eso_dsc_robust", "eso_dsc", "pd")


@dataclass(frozen=True)
class Rung:
    """One task of the ladder and the PPO recipe that learns it from scratch."""

    summary: str
    scenario: str
    timesteps: int
    decision_dt: float = 2.0  # s: the slow hull needs no faster decisions (experiments/learning-log.md)
    episode_seconds: float = EPISODE_SECONDS
    env: dict = field(default_factory=dict)  # env options beyond the scenario's (and the benchmark's)
    # the Recipe's options beyond the rung's own fields; by default PPO's updates bounded (without both, 2 of 2
    # nominal seeds collapsed from < 1 m to 80-500 m: experiments/learning-log.md)
    recipe: dict = field(default_factory=lambda: {"target_kl": 0.02, "lr_schedule": "linear"})
    mode: str = "force"  # or "residual" (over its base, eso_dsc_robust unless the recipe says otherwise)
    shipped_as: str = "ppo_scratch_{rung}"  # marine_formation/zoo/policies/<this>_sK
    eval_every: int | None = None  # default: 20 validations over the run
    eval_seeds: int = 5
    references: tuple[str, ...] = REFERENCES  # the analytical controllers scored beside it

    def recipe_for(self, seed: int, out: Path) -> Recipe:
        """The training run of seed ``seed`` into ``out``."""
        own = dict(algo="ppo", mode=self.mode, scenario=self.scenario, decision_dt=self.decision_dt,
                   episode_seconds=self.episode_seconds, timesteps=self.timesteps,
                   eval_every=self.eval_every or max(self.timesteps // 20, 1), eval_seeds=self.eval_seeds,
                   env_options=dict(self.env), quiet=True)
        return Recipe(**{**own, **self.recipe, "seed": seed, "out": str(out)})

    def train_args(self, seed: int, out: Path) -> list[str]:
        return self.recipe_for(seed, out).to_args()


RESIDUAL = {"decision_dt": 0.5, "mode": "residual"}  # residuals act at the benchmark's decision step
SINGLE_CS2 = {"n_vessels": 1, "model": "cybership2"}
# the 3-vessel scenarios the residual can improve, hard weighted 3; dgps (its 0.5 m bias no feedback removes) and
# rough_sea (beyond the vessels: every controller loses the formation) are scored, not trained on: with all ten at
# equal shares no seed improved its validation error in 0.9 M steps (experiments/attempts/generalist_all10_s0_progress.csv)
GENERALIST_MIXTURE = "nominal,paper,rtk,slow_thrusters,mismatch,mismatch_heavy,moderate_sea,hard:3"
SUITE_MIXTURE = GENERALIST_MIXTURE + ",dgps,rough_sea"  # every 3-vessel scenario: for fits that see no return
# the gated generalist (experiments/learning-log.md): a residual fitted to the 4-command average on hard's steps, zero elsewhere
GATED = {'also': ['fleet10:1'], 'kappa': 1.0, 'log_std_init': -3.6, 'gamma': 0.995, 'observe_estimates': True,
    'start_average': 4, 'start_average_on': ['hard']}
GATED_FIT = {**GATED, 'start_average_balance': 0.5, 'policy_width': 128, 'start_average_steps': 9600}
GATED_MIXTURE = SUITE_MIXTURE.replace("rough_sea", "rough_sea:3")  # its saturated thrust looks slow: see it more
SEEING_THRUST = {"observe_base_history": 6, "observe_thrust_history": 4}
RUNGS: dict[str, Rung] = {
    "tracking_cybership2": Rung("one CyberShip II (1:70 model ship) tracking the paper's path", "nominal", 1_000_000,
                                decision_dt=0.5, episode_seconds=300.0, env=SINGLE_CS2),
    "tracking_supply": Rung("one Northern Clipper supply vessel tracking the paper's path", "nominal", 1_000_000,
                            env={"n_vessels": 1}),
    "nominal": Rung("3 vessels in line abreast, the nominal scenario", "nominal", 3_000_000),
    "rtk": Rung("3 vessels, RTK sensors (noise, bias, 10 Hz, 0.1 s latency)", "rtk", 3_000_000),
    "hard": Rung("3 vessels: rtk + slow thrusters + mismatch + moderate sea (hard-v2; the shipped seeds trained on "
                 "hard-v1)", "hard", 3_000_000),
    # the same, longer: 3 M steps were still improving as the learning rate ran out (experiments/learning-log.md)
    "hard_8m": Rung("the hard rung with 8 M steps", "hard", 8_000_000),
    # residuals over eso_dsc_robust at the benchmark's 0.5 s decision step
    "residual_nominal": Rung("a residual over eso_dsc_robust on the nominal scenario", "nominal", 3_000_000,
                             **RESIDUAL, recipe={'observe_estimates': True},
                             shipped_as="ppo_residual_nominal", eval_every=150_000),
    "residual_hard": Rung("a residual over eso_dsc_robust on the hard scenario", "hard", 3_000_000, **RESIDUAL,
                          recipe={'gamma': 0.995, 'observe_estimates': True},
                          shipped_as="ppo_residual_hard", eval_every=150_000),
    "residual_dsc_no_eso": Rung("a residual over dsc_no_eso (the law without its observer) on nominal", "nominal",
                                3_000_000, **RESIDUAL, recipe={'base': 'dsc_no_eso'},
                                shipped_as="ppo_residual_dsc_no_eso_nominal", eval_every=150_000,
                                references=REFERENCES + ("dsc_no_eso",)),
    # one residual for the whole suite, trained on a mixture of 3-vessel scenarios (the fleet size is fixed within a
    # batch, so fleet10 cannot join; the shared per-vessel policy plays it unchanged)
    "generalist": Rung("a residual over eso_dsc_robust for every suite scenario", GENERALIST_MIXTURE, 3_000_000,
                       **RESIDUAL, recipe={'gamma': 0.995, 'observe_estimates': True},
                       shipped_as="ppo_residual_generalist", eval_every=300_000, eval_seeds=3),
    # the same with one fleet10-v2 fleet beside the 8 of the mixture (ConcatVecEnv): the wedge's slot geometry and
    # neighbours in training too (the generalist above, trained on line abreast only, scored +47 % there)
    "generalist_fleet10": Rung("the generalist with fleet10's wedge trained beside the mixture", GENERALIST_MIXTURE,
                               2_400_000, **RESIDUAL,
                               recipe={'also': ['fleet10:1'], 'gamma': 0.995, 'observe_estimates': True},
                               shipped_as="ppo_residual_generalist_fleet10", eval_every=300_000, eval_seeds=3),
    # and with dgps (a 1 m error, so its rewards do not swamp the others' as rough_sea's 20 m do) and moderate_sea
    # at twice the weight: the two scenarios where the previous rung was worse than its base at the 95 % bound
    "generalist_fleet10_dgps": Rung("the fleet10 generalist with dgps in the mixture and moderate_sea twice",
                                    "nominal,paper,rtk,dgps,slow_thrusters,mismatch,mismatch_heavy,moderate_sea:2,"
                                    "hard:3", 2_400_000, **RESIDUAL,
                                    recipe={'also': ['fleet10:1'], 'gamma': 0.995, 'observe_estimates': True},
                                    shipped_as="ppo_residual_generalist_fleet10_dgps", eval_every=300_000,
                                    eval_seeds=3),
    # memory for hard: with thrusters ramping 30 s to full thrust the base's wave-frequency command (68-91 % of its
    # sway power at periods under 10 s) spends the rate limit 30-62 % of the time; a 2 s moving average of the base's
    # command, which a policy can compute from its last commands, takes hard -20 % at the residual's 0.2 authority
    # and -31 % at 1.0 (experiments/learning-log.md, "Memory for hard"; experiments/scripts/command_shaping.py)
    "generalist_memory": Rung("the fleet10 generalist observing the base's last 6 commands",
                              GENERALIST_MIXTURE, 2_400_000, **RESIDUAL,
                              env={"observe_base_history": 6},
                              recipe={'also': ['fleet10:1'], 'gamma': 0.995, 'observe_estimates': True},
                              shipped_as="ppo_residual_generalist_memory", eval_every=300_000, eval_seeds=3),
    "generalist_memory_k05": Rung("the memory generalist with the residual's authority 0.5 of full thrust (the "
                                  "same exploration in newtons: log std -2.9)", GENERALIST_MIXTURE, 2_400_000,
                                  **RESIDUAL, env={"observe_base_history": 6},
                                  recipe={'also': ['fleet10:1'], 'kappa': 0.5, 'log_std_init': -2.9, 'gamma': 0.995,
                                      'observe_estimates': True},
                                  shipped_as="ppo_residual_generalist_memory_k05", eval_every=300_000,
                                  eval_seeds=3),
    # does PPO find the filter when hard is the whole task? hard alone, 1.5 M steps, with and without the memory
    "residual_hard_short": Rung("the hard residual, 1.5 M steps (the memory rungs' control)", "hard", 1_500_000,
                                **RESIDUAL, recipe={'gamma': 0.995, 'observe_estimates': True},
                                shipped_as="ppo_residual_hard_short", eval_every=150_000),
    "residual_hard_memory": Rung("the hard residual observing the base's last 6 commands, 1.5 M steps", "hard",
                                 1_500_000, **RESIDUAL, env={"observe_base_history": 6},
                                 recipe={'gamma': 0.995, 'observe_estimates': True},
                                 shipped_as="ppo_residual_hard_memory", eval_every=150_000),
    "residual_hard_memory_k1": Rung("the same with the residual's authority full thrust (log std -3.6: the same "
                                    "exploration in newtons)", "hard", 1_500_000, **RESIDUAL,
                                    env={"observe_base_history": 6},
                                    recipe={'kappa': 1.0, 'log_std_init': -3.6, 'gamma': 0.995,
                                        'observe_estimates': True},
                                    shipped_as="ppo_residual_hard_memory_k1", eval_every=150_000),
    # ... and starting at the average (the policy's mean fitted to it before PPO: train.py --start-average)
    "residual_hard_average": Rung("the hard residual started at the 4-command average, full authority", "hard",
                                  1_500_000, **RESIDUAL, env={"observe_base_history": 6},
                                  recipe={'kappa': 1.0, 'log_std_init': -3.6, 'gamma': 0.995,
                                      'observe_estimates': True, 'start_average': 4},
                                  shipped_as="ppo_residual_hard_average", eval_every=150_000),
    # ... with the critic fitted to that start before the policy moves, and smaller policy updates
    "residual_hard_average_warm": Rung("the same, the critic alone for 300 000 steps, target KL 0.01", "hard",
                                       1_500_000, **RESIDUAL, env={"observe_base_history": 6},
                                       recipe={'kappa': 1.0, 'log_std_init': -3.6, 'gamma': 0.995, 'target_kl': 0.01,
                                           'observe_estimates': True, 'start_average': 4, 'critic_warmup': 300000},
                                       shipped_as="ppo_residual_hard_average_warm", eval_every=150_000),
    # ... or with a learning rate 10x smaller, and also 4x the episodes per update (rollouts of 2048 steps per env)
    "residual_hard_average_lr": Rung("the hard residual started at the average, learning rate 3e-5", "hard",
                                     1_500_000, **RESIDUAL, env={"observe_base_history": 6},
                                     recipe={'kappa': 1.0, 'log_std_init': -3.6, 'gamma': 0.995,
                                         'learning_rate': 3e-05, 'observe_estimates': True, 'start_average': 4},
                                     shipped_as="ppo_residual_hard_average_lr", eval_every=150_000),
    "residual_hard_average_lr_long": Rung("the same with rollouts of 2048 steps per env", "hard", 1_500_000,
                                          **RESIDUAL, env={"observe_base_history": 6},
                                          recipe={'kappa': 1.0, 'n_steps': 2048, 'log_std_init': -3.6, 'gamma': 0.995,
                                              'learning_rate': 3e-05, 'observe_estimates': True, 'start_average': 4},
                                          shipped_as="ppo_residual_hard_average_lr_long", eval_every=150_000),
    "generalist_average": Rung("the memory generalist (authority 0.5) started at the 4-command average",
                               GENERALIST_MIXTURE, 1_800_000, **RESIDUAL,
                               env={"observe_base_history": 6},
                               recipe={'also': ['fleet10:1'], 'kappa': 0.5, 'log_std_init': -2.9, 'gamma': 0.995,
                                   'observe_estimates': True, 'start_average': 4},
                               shipped_as="ppo_residual_generalist_average", eval_every=300_000, eval_seeds=3),
    # the specialists' lesson on the mixture: start at the average (full authority) and learn at 3e-5
    "generalist_average_lr": Rung("the memory generalist started at the 4-command average, full authority, "
                                  "learning rate 3e-5", GENERALIST_MIXTURE, 1_800_000, **RESIDUAL,
                                      env={"observe_base_history": 6},
                                  recipe={'also': ['fleet10:1'], 'kappa': 1.0, 'log_std_init': -3.6, 'gamma': 0.995,
                                      'learning_rate': 3e-05, 'observe_estimates': True, 'start_average': 4},
                                  shipped_as="ppo_residual_generalist_average_lr", eval_every=300_000,
                                  eval_seeds=3),
    "generalist_gated": Rung("the memory generalist started at the 4-command average on hard only (the base's "
                             "command elsewhere), full authority, learning rate 3e-5", GENERALIST_MIXTURE, 1_800_000,
                             **RESIDUAL, env={"observe_base_history": 6},
                             recipe={**GATED, 'learning_rate': 3e-05, 'start_average_steps': 4800},
                             shipped_as="ppo_residual_generalist_gated", eval_every=300_000, eval_seeds=3),
    "generalist_gated_start": Rung("generalist_gated's start alone (no PPO), fitted on 9600 decision steps",
                                   GENERALIST_MIXTURE, 0, **RESIDUAL,
                                   env={"observe_base_history": 6}, recipe={**GATED, 'start_average_steps': 9600},
                                   shipped_as="ppo_residual_generalist_gated_start", eval_seeds=3),
    "generalist_gated_thrust_start": Rung("the start fitted on the whole 3-vessel suite and fleet10 seeing the thrust "
                                          "of the last 4 decision steps (no PPO)", SUITE_MIXTURE, 0,
                                          **RESIDUAL, env=SEEING_THRUST,
                                          recipe={**GATED, 'start_average_steps': 9600},
                                          shipped_as="ppo_residual_generalist_gated_thrust_start", eval_seeds=3),
    "generalist_gated_balanced": Rung("the thrust-seeing start with each scenario's steps weighted by the inverse "
                                      "square root of its average's power and a 128-unit actor (no PPO)",
                                      SUITE_MIXTURE, 0, **RESIDUAL, env=SEEING_THRUST,
                                      recipe=GATED_FIT, shipped_as="ppo_residual_generalist_gated_balanced",
                                      eval_seeds=3),
    "generalist_gated_rough": Rung("generalist_gated_balanced with rough_sea drawn three times as often (its thrust "
                                   "saturates, held like a slow thruster's: the gate must learn that it is not)",
                                   GATED_MIXTURE, 0, **RESIDUAL, env=SEEING_THRUST,
                                   recipe=GATED_FIT, shipped_as="residual_generalist_gated", eval_seeds=3),
    "generalist_gated_ppo": Rung("generalist_gated_rough's start, then PPO at learning rate 3e-5", GATED_MIXTURE,
                                 1_800_000, **RESIDUAL, env=SEEING_THRUST,
                                 recipe={**GATED_FIT, 'learning_rate': 3e-05},
                                 shipped_as="ppo_residual_generalist_gated", eval_every=300_000, eval_seeds=3),
}


def run_folder(root: Path, rung: str, seed: int) -> Path:
    return root / f"{rung}_s{seed}"


def record_process_wall(folder: Path, seconds: float) -> None:
    """Add the whole training process's wall time (compiling, validating the base, a --start-average fit, PPO)
    to the run's checkpoint sidecars, which the policy index reports."""
    for name in ("model.json", "best_model.json"):
        path = folder / name
        if path.exists():
            path.write_text(json.dumps({**json.loads(path.read_text()), "process_wall_s": round(seconds, 1)},
                                       indent=1))


def train(rung: str, seeds: list[int], jobs: int, root: Path) -> None:
    """Each seed's run as its own ``baselines/train.py`` process, ``jobs`` at a time, one thread each."""
    spec = RUNGS[rung]
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    pending = [(seed, [sys.executable, str(HERE / "train.py"), *spec.train_args(seed, run_folder(root, rung, seed))])
               for seed in seeds]
    running: list[tuple[int, subprocess.Popen, float]] = []
    failed = []
    while pending or running:
        while pending and len(running) < jobs:
            seed, cmd = pending.pop(0)
            print(f"{rung} seed {seed}: {shlex.join(cmd[1:])}", flush=True)
            running.append((seed, subprocess.Popen(cmd, env=env), time.perf_counter()))
        time.sleep(2.0)
        for item in list(running):
            seed, proc, start = item
            if proc.poll() is not None:
                running.remove(item)
                wall = time.perf_counter() - start
                print(f"{rung} seed {seed}: exit {proc.returncode} after {wall:.0f} s", flush=True)
                if proc.returncode:
                    failed.append(seed)
                else:
                    record_process_wall(run_folder(root, rung, seed), wall)
    if failed:
        raise SystemExit(f"{rung}: seeds {failed} failed")


def curve(path: Path, runs: dict[int, Path], rung: str, reference: float) -> None:
    from marine_formation.extras import require_matplotlib

    plt = require_matplotlib()
    tables = {}
    for seed, folder in runs.items():
        rows = np.genfromtxt(folder / "validation.csv", delimiter=",", names=True)
        tables[seed] = (rows["timesteps"], rows["formation_rms_settled"])
    n = min(len(t[0]) for t in tables.values())
    steps = np.array([t[0][:n] for t in tables.values()]).mean(axis=0)
    errors = np.array([t[1][:n] for t in tables.values()])
    fig, ax = plt.subplots(figsize=(6, 3.4))
    ax.fill_between(steps, errors.min(axis=0), errors.max(axis=0), alpha=0.25, label="best to worst seed")
    ax.plot(steps, np.exp(np.log(errors).mean(axis=0)), marker="o", ms=3, label=f"geometric mean, {len(runs)} seeds")
    ax.axhline(reference, color="k", ls="--", lw=1, label="eso_dsc_robust (validation seeds)")
    ax.set_yscale("log")
    ax.set_xlabel("timesteps (vessel decision steps)")
    ax.set_ylabel("validation late formation RMS [m]")
    ax.set_title(f"PPO from scratch: {rung}", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def score(rung: str, seeds: list[int], root: Path, n_seeds: int, workers: int, mpc: bool, contention: str = "") -> str:
    from marine_formation.benchmark import BenchmarkConfig, run
    from marine_formation.benchmark.report import interval

    spec = RUNGS[rung]
    runs = {s: run_folder(root, rung, s) for s in seeds if (run_folder(root, rung, s) / "best_model.zip").exists()}
    if not runs:
        raise SystemExit(f"{rung}: no trained seed under {root} (run: python baselines/ladder.py train {rung})")
    learned = [f"sb3:{folder / 'best_model.zip'}" for folder in runs.values()]
    controllers = spec.references + (("mpc",) if mpc else ()) + tuple(learned)
    config = BenchmarkConfig((spec.scenario,), controllers, seeds=n_seeds, seconds=spec.episode_seconds,
                             decision_dt=spec.decision_dt, env_options=dict(spec.env))
    start = time.perf_counter()
    result = run(config, workers=workers, quiet=True)
    records = result["records"]

    def per_seed(name: str, metric: str) -> np.ndarray:
        return np.array([r[metric] for r in sorted((r for r in records if r["controller"] == name),
                                                    key=lambda r: r["seed"])])

    ref = per_seed("eso_dsc_robust", "formation_rms_settled")
    lines = ["| controller | late formation RMS [m] | vs `eso_dsc_robust` (paired) [m] | ratio | terminated | "
             "collisions | effort |", "|---|---|---|---|---|---|---|"]
    names = list(dict.fromkeys(r["controller"] for r in records))
    for name in names:
        rms = per_seed(name, "formation_rms_settled")
        m, h, _ = interval(rms)
        d, dh, _ = interval(rms - ref)
        e, eh, _ = interval(per_seed(name, "effort"))
        diff = "(reference)" if name == "eso_dsc_robust" else f"{d:+.3g} ± {dh:.2g}"
        lines.append(f"| `{name}` | {m:.3g} ± {h:.2g} | {diff} | {m / ref.mean():.2f} | "
                     f"{int(per_seed(name, 'terminated').sum())}/{len(rms)} | {int(per_seed(name, 'collisions').sum())} | "
                     f"{e:.3f} ± {eh:.2g} |")
    walls = {s: json.loads((folder / "summary.json").read_text())["wall_s"] for s, folder in runs.items()}
    base = json.loads(next(iter(runs.values())).joinpath("summary.json").read_text())["base"]
    curve(root / f"{rung}_curve.png", runs, rung, base["formation_rms_settled"])
    command = f"python baselines/ladder.py train {rung} --seeds {' '.join(map(str, runs))}"
    text = "\n".join([
        f"### {rung}: {spec.summary}", "",
        f"Recipe: `{command}` = per seed `python baselines/train.py {shlex.join(spec.train_args(0, Path('OUT')))}` "
        f"(seed 0 shown). {spec.timesteps:,} timesteps per seed; wall time per seed "
        + ", ".join(f"{w / 60:.1f} min" for w in walls.values()) + " (each run on one thread; the wall time "
        "counts whatever shared the machine's 2 cores with it)" + (f"; {contention}" if contention else "") + ".", "",
        f"Scored by `python baselines/ladder.py score {rung}`: {n_seeds} held-out seeds from {config.seed_start}, "
        f"{spec.episode_seconds:g} s episodes at a {spec.decision_dt:g} s decision step, env options "
        f"`{ {'scenario': spec.scenario, **spec.env} }`; {time.perf_counter() - start:.0f} s.", "", *lines, ""])
    (root / f"{rung}.md").write_text(text)
    (root / f"{rung}.json").write_text(json.dumps({"records": records, "train_wall_s": walls}, indent=1))
    return text


SHIPPED_FILES = ("best_model.zip", "best_model.json", "curve.png", "validation.csv", "summary.json", "progress.csv",
                 "recipe.toml")


def ship(rung: str, seeds: list[int], root: Path, dest: Path = POLICY_ROOT) -> list[Path]:
    """Copy each seed's run (the selected checkpoint, its sidecar, curve, validation, summary and SB3's training
    log with the critic's explained variance) to ``dest/<the rung's shipped_as>_sK``."""
    import shutil

    out = []
    for seed in seeds:
        src, folder = run_folder(root, rung, seed), dest / f"{RUNGS[rung].shipped_as.format(rung=rung)}_s{seed}"
        missing = [f for f in SHIPPED_FILES if not (src / f).exists()]
        if missing:
            raise SystemExit(f"{src}: missing {missing} (train it first)")
        folder.mkdir(parents=True, exist_ok=True)
        for name in SHIPPED_FILES:
            shutil.copy2(src / name, folder / name)
        out.append(folder)
    return out


def to_doc(rung: str, text: str, root: Path, doc: Path) -> None:
    """Put the rung's table between ``<!-- ladder:RUNG -->`` and ``<!-- /ladder:RUNG -->`` in ``doc`` (appended
    at the end the first time), with its curve copied to ``doc``'s ``figures/ladder_RUNG.png``."""
    import shutil

    figure = doc.parent / "figures" / f"ladder_{rung}.png"
    figure.parent.mkdir(parents=True, exist_ok=True)
    shutil.copy2(root / f"{rung}_curve.png", figure)
    block = (f"<!-- ladder:{rung} -->\n{text}\n![{rung}: validation late formation RMS of the training seeds]"
             f"(figures/{figure.name})\n<!-- /ladder:{rung} -->")
    body = doc.read_text()
    start, end = f"<!-- ladder:{rung} -->", f"<!-- /ladder:{rung} -->"
    if start in body and end in body:
        body = body[:body.index(start)] + block + body[body.index(end) + len(end):]
    else:
        body = body.rstrip() + "\n\n" + block + "\n"
    doc.write_text(body)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("command", choices=("train", "score", "ship", "list"))
    p.add_argument("rung", nargs="?", choices=tuple(RUNGS))
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="training seeds (default 0 1 2)")
    p.add_argument("--jobs", type=int, default=2, help="training processes at a time")
    p.add_argument("--score-seeds", type=int, default=10, help="held-out episodes per controller")
    p.add_argument("--workers", type=int, default=2, help="benchmark worker processes")
    p.add_argument("--mpc", action="store_true", help="score the MPC too (the mpc extra; slow)")
    p.add_argument("--root", default="runs/ladder", help="folder of the runs and the scores")
    p.add_argument("--contention", default="", help="score: a note on what else ran beside the training runs")
    p.add_argument("--doc", default=None, help="score: also put the table and curve in this Markdown file "
                   "(experiments/learning-log.md) between <!-- ladder:RUNG --> markers")
    args = p.parse_args(argv)
    if args.command == "list":
        for name, rung in RUNGS.items():
            print(f"{name:22s} {rung.timesteps:>10,} steps  {rung.summary}")
        return
    if args.rung is None:
        p.error(f"{args.command} needs a rung: one of {list(RUNGS)}")
    if args.jobs < 1 or args.workers < 1 or args.score_seeds < 2:
        p.error("--jobs and --workers must be >= 1 and --score-seeds >= 2 (an interval needs two)")
    root = Path(args.root)
    if args.command == "train":
        train(args.rung, args.seeds, args.jobs, root)
    elif args.command == "ship":
        for folder in ship(args.rung, args.seeds, root):
            print(f"shipped {folder}")
    else:
        text = score(args.rung, args.seeds, root, args.score_seeds, args.workers, args.mpc, args.contention)
        print(text)
        if args.doc:
            to_doc(args.rung, text, root, Path(args.doc))


if __name__ == "__main__":
    main()
