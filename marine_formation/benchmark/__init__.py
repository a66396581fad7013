"""``marine-formation benchmark``: controllers x scenarios x seeds, physical metrics with confidence
intervals, paired against a reference controller (docs/benchmarks.md).

    marine-formation benchmark --scenarios nominal,hard --controllers eso_dsc_robust,mpc,sb3:model.zip \\
        --seeds 10 --out results/benchmark

Cells (a scenario and a seed) run serially, on ``--workers K`` processes or as Ray tasks (``--ray``);
the records are the same whichever way. See :mod:`marine_formation.policies.specs` for the controller specs, :mod:`.run` for
the cells and :mod:`.report` for the outputs.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from .._checks import UsageError, episode_flags, flags_at_least, path_flag, short, writable_folder
from .. import zoo
from ..defaults import DECISION_DT, EPISODE_SECONDS
from ..scenarios import scenario_names
from ..policies import BUILTIN, MPC, expand, resolve
from .report import clear, load, machine, summarize, versions, write
from .run import MAX_SEEDS, SEED_START, BenchmarkConfig, Journal, check_controllers, default_controllers, run, run_cell

DEFAULT_REFERENCE = "eso_dsc_robust"


def _json_object(text: str) -> dict:
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"not JSON ({exc})") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"must be a JSON object, got {text!r}")
    return value


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenarios", default=",".join(scenario_names("formation")),
                   help="comma-separated (default: the formation suite; the hazard scenarios by name)")
    p.add_argument("--controllers", default=None,
                   help=f"comma-separated specs: {', '.join(tuple(BUILTIN) + (MPC,))}, zoo:NAME, sb3:PATH.zip, module:callable "
                        "(default: every built-in; mpc where CasADi is installed); a file spec may be a glob "
                        "('sb3:runs/generalist_s*/best_model.zip': one controller per training seed, scored as "
                        "a family)")
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--seed-start", type=int, default=SEED_START, help="first seed (default: the held-out range)")
    p.add_argument("--seconds", type=float, default=EPISODE_SECONDS, help="episode length [s]")
    p.add_argument("--decision-dt", type=float, default=DECISION_DT, help="decision step [s] of every controller")
    p.add_argument("--env-options", type=_json_object, default={}, help="env options every controller's env gets, "
                   "as a JSON object, e.g. '{\"n_vessels\": 1, \"model\": \"cybership2\"}'")
    p.add_argument("--trust-policy-files", action="store_true", help="load policy files that can run code when "
                   "loaded (export: programs, SB3 zips with custom Python objects): only files you made or trust")
    p.add_argument("--reference", default=None,
                   help="the controller the paired differences are taken against (default eso_dsc_robust where it "
                   "runs; 'none' for no differences)")
    p.add_argument("--workers", type=int, default=1, help="processes running cells in parallel")
    p.add_argument("--ray", nargs="?", const="", default=None, metavar="ADDRESS",
                   help="run the cells as Ray tasks (a local cluster, or the one at ADDRESS)")
    p.add_argument("--out", default="results/benchmark", help="output folder")
    p.add_argument("--doc", default=None, help="also write the summary table to this Markdown file")
    p.add_argument("--doc-append", action="store_true", help="append to --doc as a section instead of replacing it")
    p.add_argument("--title", default="Benchmark", help="the table's heading (a section's, with --doc-append)")
    p.add_argument("--series", action="store_true", help="keep each episode's formation error, effort and "
                   "saturation per decision step (float32, in results.json) for the figures over time")
    p.add_argument("--report", action="store_true", help="also write report.html: one self-contained page with "
                   "the figures, sortable tables and per-seed records")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--resume", action="store_true", help="continue the run in --out from its results.jsonl (the "
                   "cells it finished are kept; the same flags are required)")


def _flags(args: argparse.Namespace) -> tuple[BenchmarkConfig, str | None]:
    """The config and reference of the command line, or a :class:`UsageError` naming the flag."""
    scenarios = tuple(x.strip() for x in args.scenarios.split(","))
    unknown = [x for x in scenarios if x not in scenario_names()]
    if unknown:
        raise UsageError(f"--scenarios: unknown {unknown}; choose from {scenario_names()}")
    controllers = tuple(x.strip() for x in args.controllers.split(",")) if args.controllers else default_controllers()
    if "" in controllers:
        raise UsageError(f"--controllers: an empty name in {args.controllers!r}")
    try:
        controllers = tuple(name for spec in controllers for name in
                            (zoo.expand(spec) if spec.startswith("zoo:") else expand(spec)))
    except ValueError as exc:
        raise UsageError(f"--controllers: {exc}") from None
    flags_at_least(seeds=(args.seeds, 1), seed_start=(args.seed_start, 0), workers=(args.workers, 1))
    if args.seeds > MAX_SEEDS:
        raise UsageError(f"--seeds must be at most {MAX_SEEDS}, got {args.seeds}")
    episode_flags(args.seconds, args.decision_dt)
    try:
        config = BenchmarkConfig(scenarios, controllers, args.seeds, args.seed_start, args.seconds, args.decision_dt,
                                 args.env_options, args.trust_policy_files, args.series)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    names = list(config.names)
    if args.reference is None:  # the default: eso_dsc_robust where it runs
        return config, DEFAULT_REFERENCE if DEFAULT_REFERENCE in names else None
    if args.reference in ("none", ""):
        return config, None
    if args.reference not in names:
        raise UsageError(f"--reference {args.reference!r} is not one of the controllers {names} (or 'none')")
    return config, args.reference


def prepare(args: argparse.Namespace) -> dict:
    """Every check of the command before any episode runs: flags, controllers (each built and asked for one
    action), the output folder and ``--doc`` writable, and ``--resume``'s journal (every line checked). A refused
    command leaves nothing behind."""
    config, reference = _flags(args)
    out = writable_folder("--out", args.out)
    doc = path_flag("--doc", args.doc) if args.doc else None
    if doc is not None:
        if doc.is_dir() or not doc.name:
            raise UsageError(f"--doc {short(str(doc))}: names a folder; give a Markdown file")
        writable_folder("--doc", doc.parent)
    try:
        check_controllers(config)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    journal = out / "results.jsonl"
    if args.resume and not journal.exists():
        raise UsageError(f"--resume: no {journal} to resume (a run writes it as its cells finish)")
    if args.resume:
        try:
            log = Journal(journal, config, resume=True)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
    else:
        clear(out)
        log = Journal(journal, config, resume=False)
    return {"config": config, "reference": reference, "out": out, "doc": doc, "journal": log}


def main(args: argparse.Namespace, argv: list[str] | None = None) -> dict:
    plan = prepare(args)
    config, reference = plan["config"], plan["reference"]
    result = run(config, workers=args.workers, ray_address=args.ray or None, use_ray=args.ray is not None,
                 quiet=args.quiet, journal=plan["journal"], resume=args.resume)
    rows = summarize(result["records"], reference)
    solve = {}
    for name, times in result["solve_times"].items():
        t = np.asarray(times)
        solve[name] = {"mean": float(t.mean()), "median": float(np.median(t)), "p95": float(np.percentile(t, 95)),
                       "solves": int(t.size)}
    command = "marine-formation benchmark " + " ".join(shlex.quote(a) for a in (argv if argv is not None else
                                                                                    sys.argv[2:]))
    workers = f"Ray{' at ' + args.ray if args.ray else ''}" if args.ray is not None else (
        f"{args.workers} worker processes" if args.workers > 1 else "1 process")
    header = {"title": args.title, "command": command.strip(), "machine": machine(), "versions": versions(),
              "date": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"), "wall_s": result["wall_s"],
              "workers": workers, "seeds": config.seeds, "seed_start": config.seed_start, "seconds": config.seconds,
              "decision_dt": config.decision_dt, "env_options": config.env_options,
              "controller_wall_s": result["controller_wall_s"], "solve_times": solve}
    files = write(plan["out"], result, rows, reference, header, plan["doc"], append=args.doc_append,
                  html=args.report)
    print(files[2].read_text())
    print("wrote " + ", ".join(str(f) for f in files))
    return {"result": result, "rows": rows, "files": files}


def redraw(args: argparse.Namespace) -> list[Path]:
    """``marine-formation report DIR``: the summaries, figures and report page of a finished run again, from its
    ``results.json`` alone (into ``--out``, default the run's own folder)."""
    folder = path_flag("FOLDER", args.folder)
    try:
        result, header = load(folder)
    except (FileNotFoundError, ValueError) as exc:
        raise UsageError(str(exc)) from None
    out = writable_folder("--out", args.out if args.out else folder)
    reference = header.get("reference")
    rows = summarize(result["records"], reference)
    files = write(out, result, rows, reference, header, html=True)
    print("wrote " + ", ".join(str(f) for f in files))
    return files


__all__ = ["redraw", "BenchmarkConfig", "run", "run_cell", "summarize", "resolve", "main", "add_arguments"]
