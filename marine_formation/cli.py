"""Command line: ``marine-formation reproduce --out DIR``, ``marine-formation benchmark``,
``marine-formation report DIR``, ``marine-formation dataset`` and ``marine-formation bench``.

A user error (a bad flag, a policy that cannot be loaded, an output folder that cannot be written) is found
before any episode runs and printed as one line naming the flag, with exit status 2; a traceback means a bug
(``--debug`` shows tracebacks for user errors too). Ctrl-C exits with status 130; the benchmark keeps the
cells it finished (``--resume`` continues).
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path

from ._checks import MAX_SEED, UsageError, episode_flags, flags_at_least, path_flag, writable_folder
from .extras import MissingExtra
from .defaults import DECISION_DT, EPISODE_SECONDS

MAX_EPISODES = 100_000  # episodes of a dataset or behind its reference scores
# fleet transitions of one dataset: it is held in memory until written (776 bytes a 3-vessel transition of the
# default observation with its infos, measured on nominal with the robust expert: 1e7 is 7.8 GB)
MAX_TRANSITIONS = 10_000_000

#: Minari's ``(namespace/)name-vN``, with namespaces of plain names only: nothing can escape the datasets root
DATASET_ID = re.compile(r"(?:[A-Za-z0-9_][A-Za-z0-9_.\-]*/)*[A-Za-z0-9_][A-Za-z0-9_.\-]*-v\d+")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="marine-formation", description=__doc__.split("\n\n")[0])
    parser.add_argument("--debug", action="store_true", help="show the traceback of a user error too")
    sub = parser.add_subparsers(dest="command", required=True)
    rep = sub.add_parser("reproduce", help="run the paper's simulations, write figures and a metrics table")
    rep.add_argument("--out", default="results", help="output folder (default: results)")
    rep.add_argument("--gains", default="default", choices=["default", "paper"], help="controller gain preset")
    rep.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    bench = sub.add_parser("bench", help="print throughput figures")
    bench.add_argument("--quick", action="store_true", help="shorter timings (noisier)")
    bench.add_argument("--skip-peers", action="store_true", help="do not time PettingZoo MPE")
    sub.add_parser("warmup", help="compile and cache every kernel variant now (for images: later processes start "
                   "in under a second)")
    from .benchmark import add_arguments

    add_arguments(sub.add_parser("benchmark", help="controllers x scenarios x seeds with confidence intervals"))
    report = sub.add_parser("report", help="redraw a finished benchmark's summaries, figures and report.html from "
                            "its results.json")
    report.add_argument("folder", help="the benchmark's --out folder")
    report.add_argument("--out", default=None, help="write there instead of the run's folder")
    data = sub.add_parser("dataset", help="an imitation-learning dataset from an in-loop expert (Minari, npz)")
    data.add_argument("--scenario", default="nominal")
    from .control import CONTROLLERS

    data.add_argument("--controller", default="eso_dsc_robust", help=f"the expert: one of {', '.join(CONTROLLERS)}")
    data.add_argument("--episodes", type=int, default=100)
    data.add_argument("--seed", type=int, default=0, help="episode k is seeded seed + k")
    data.add_argument("--dataset-id", default=None, help="write a Minari dataset with this id (the datasets extra), "
                      "e.g. marine_formation/nominal-eso_dsc_robust-v0")
    data.add_argument("--overwrite", action="store_true", help="replace an existing Minari dataset of that id")
    data.add_argument("--npz", default=None, help="write the dataset to this file (.npz is added if missing)")
    data.add_argument("--decision-dt", type=float, default=DECISION_DT)
    data.add_argument("--seconds", type=float, default=EPISODE_SECONDS, help="episode length [s]")
    data.add_argument("--reference-episodes", type=int, default=100, help="episodes behind each reference score")
    data.add_argument("--envs", type=int, default=64, help="episodes collected at once on the vector env")
    data.add_argument("--action-noise", type=float, default=0.0, help="std of Gaussian noise on the played "
                      "actions (the labels stay the expert's; DART)")
    return parser


def _dataset_plan(args) -> dict:
    """Every check of ``dataset`` before collection: flags, the Minari id (inside the datasets root, new unless
    ``--overwrite``) and the npz file's folder."""
    from .policies import BUILTIN
    from .scenarios import scenario_names

    if args.dataset_id is None and args.npz is None:
        raise UsageError("give --dataset-id, --npz or both")
    if args.scenario not in scenario_names():
        raise UsageError(f"--scenario: unknown {args.scenario!r}; choose from {scenario_names()}")
    if args.controller not in BUILTIN:
        raise UsageError(f"--controller must be one of {list(BUILTIN)} (an in-loop expert), got {args.controller!r}")
    from .envs.config import MAX_ENVS

    flags_at_least(episodes=(args.episodes, 1), reference_episodes=(args.reference_episodes, 1),
                   envs=(args.envs, 1), seed=(args.seed, 0))
    for flag, value, top in (("--episodes", args.episodes, MAX_EPISODES), ("--reference-episodes",
                             args.reference_episodes, MAX_EPISODES), ("--envs", args.envs, MAX_ENVS),
                             ("--seed", args.seed, MAX_SEED - args.episodes)):
        if value > top:
            raise UsageError(f"{flag} must be at most {top}, got {value}")
    episode_flags(args.seconds, args.decision_dt)
    if args.episodes * args.seconds / args.decision_dt > MAX_TRANSITIONS:
        raise UsageError(f"--episodes ({args.episodes}) x --seconds ({args.seconds:g}) / --decision-dt "
                         f"({args.decision_dt:g}) makes {args.episodes * args.seconds / args.decision_dt:.3g} fleet "
                         f"transitions, held in memory until written; at most {MAX_TRANSITIONS:.0e} are allowed")
    if not (math.isfinite(args.action_noise) and args.action_noise >= 0):
        raise UsageError(f"--action-noise must be a finite std >= 0, got {args.action_noise}")
    from .datasets import env_options
    from .envs.config import FormationConfig

    try:  # the env the dataset is collected in, checked as the env checks it (decision_dt's bounds and multiple)
        FormationConfig.build(**env_options(args.scenario, args.controller, args.decision_dt, args.seconds))
    except ValueError as exc:
        raise UsageError(f"--scenario {args.scenario} with --decision-dt {args.decision_dt:g} and --seconds "
                         f"{args.seconds:g}: {exc}") from None
    plan = {"npz": None, "dataset_id": None}
    if args.npz is not None:
        npz = path_flag("--npz", args.npz)
        npz = npz if npz.suffix == ".npz" else npz.with_name(npz.name + ".npz")  # numpy's own rule, made visible
        if not npz.name or npz.is_dir():
            raise UsageError(f"--npz {args.npz!r}: must name a file")
        writable_folder("--npz", npz.parent)
        plan["npz"] = npz
    if args.dataset_id is not None:
        if not DATASET_ID.fullmatch(args.dataset_id):
            raise UsageError(f"--dataset-id {args.dataset_id!r}: must be Minari's (namespace/)name-vN with names "
                             "of letters, digits, '_', '-' and '.' (no '..', no leading '/')")
        from .extras import require

        require("minari", "datasets", "writing Minari datasets")
        from minari.storage.datasets_root_dir import get_dataset_path

        root = get_dataset_path().resolve()
        target = path_flag("--dataset-id", root / args.dataset_id).resolve()
        if root not in target.parents:
            raise UsageError(f"--dataset-id {args.dataset_id!r}: resolves outside the datasets root {root}")
        if target.exists() and not args.overwrite:
            raise UsageError(f"--dataset-id {args.dataset_id!r}: a dataset of that id exists in {root}; pass "
                             "--overwrite to replace it")
        writable_folder("--dataset-id", root)
        plan["dataset_id"] = args.dataset_id
    return plan


def _dataset(args) -> int:
    from .datasets import collect, write_minari, write_npz

    plan = _dataset_plan(args)
    res = collect(args.scenario, args.controller, args.episodes, args.seed, args.decision_dt, args.seconds,
                  args.reference_episodes, args.envs, args.action_noise)
    meta = res["metadata"]
    print(f"{meta['episodes']} episodes, {meta['transitions']:,} fleet transitions at "
          f"{res['transitions_per_s']:,.0f} per second ({res['transitions_per_s'] * meta['n_vessels']:,.0f} vessel "
          f"transitions/s); reference scores: zero action {meta['ref_min_score']:.1f}, "
          f"{args.controller} {meta['ref_max_score']:.1f} ({meta['reference_episodes']} episodes from seed "
          f"{meta['reference_seed']})")
    if plan["npz"] is not None:
        print(f"wrote {write_npz(plan['npz'], res['episodes'], meta)}")
    if plan["dataset_id"] is not None:
        if args.overwrite:
            import minari

            if plan["dataset_id"] in minari.list_local_datasets():
                minari.delete_dataset(plan["dataset_id"])
        dataset = write_minari(plan["dataset_id"], res["episodes"], meta)
        print(f"wrote Minari dataset {plan['dataset_id']} ({dataset.total_episodes} episodes, "
              f"{dataset.total_steps} steps) in {dataset.spec.data_path}")
    return 0


def _reproduce(args) -> int:
    from .reproduce import reproduce

    writable_folder("--out", args.out)
    res = reproduce(args.out, gains=args.gains, progress=not args.no_progress)
    print((res["tables"][1]).read_text())
    print(f"wrote {len(res['figures'])} figures and {', '.join(str(p) for p in res['tables'])} "
          f"in {res['seconds']:.1f} s")
    return 0


def warmup() -> dict[str, float]:
    """Compile (or load) every kernel variant: force mode, residual mode over each registered controller and the
    runner, each built, reset and stepped once; ``{variant: seconds}``."""
    import dataclasses
    import time

    import numpy as np

    from . import parallel_env
    from .control import CONTROLLERS
    from .reproduce import run_scenario
    from .scenarios import paper_eso_test

    seconds = {}

    def timed(name: str, env_options: dict) -> None:
        start = time.perf_counter()
        env = parallel_env(**env_options)
        env.reset(seed=0)
        env.step({a: np.zeros(3, dtype=np.float32) for a in env.agents})
        seconds[name] = time.perf_counter() - start

    timed("force", {})
    for name in CONTROLLERS:
        timed(f"residual over {name}", {"action_mode": "residual", "base_controller": name})
    start = time.perf_counter()
    run_scenario(dataclasses.replace(paper_eso_test(), duration=1.0), record=False)
    seconds["runner (the paper's scenarios)"] = time.perf_counter() - start
    return seconds


def _run(args, argv) -> int:
    if args.command == "warmup":
        from ._jit import CACHE_DIR

        for name, t in warmup().items():
            print(f"{name:>32}: {t:6.2f} s")
        print(f"kernels cached in {CACHE_DIR or 'numba default (__pycache__ beside the sources)'}")
        return 0
    if args.command == "dataset":
        return _dataset(args)
    if args.command == "benchmark":
        from .benchmark import main as benchmark

        words = sys.argv[1:] if argv is None else list(argv)
        benchmark(args, words[words.index("benchmark") + 1:])
        return 0
    if args.command == "report":
        from .benchmark import redraw

        redraw(args)
        return 0
    if args.command == "reproduce":
        return _reproduce(args)
    from .throughput import run_all

    run_all(quick=args.quick, peers=not args.skip_peers)
    return 0


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        return _run(args, argv)
    except (UsageError, MissingExtra) as exc:
        if args.debug:
            raise
        print(f"marine-formation {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except Exception:  # a bug: its traceback follows, after where the finished work is
        if args.command == "benchmark" and (Path(args.out) / "results.jsonl").exists():
            print(f"marine-formation benchmark: failed; the finished cells are kept in "
                  f"{Path(args.out) / 'results.jsonl'} (--resume continues once the cause is fixed)", file=sys.stderr)
        raise
    except KeyboardInterrupt:
        kept = ""
        if args.command == "benchmark":
            kept = (f"; the finished cells are kept in {Path(args.out) / 'results.jsonl'}: run the same command "
                    "with --resume to finish")
        print(f"marine-formation {args.command}: interrupted{kept}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
