"""What ``marine-formation benchmark --series`` costs: the same cells with and without the per-step series.

    python experiments/scripts/series_overhead.py [--repeats 5] [--seeds 3] [--seconds 600]

Runs one process (no workers), interleaving the two settings ``--repeats`` times so that a machine whose speed
drifts slows both alike, and prints the median wall time of each and their ratio, and the ratio of the fastest runs (the issue's budget:
+5 %). The recorder's own cost, timed alone: about 1.6 us a step against about 120 us for a step of the env with
its expert (``Recorder.step``: two row copies).
The controllers: the analytical ones and, where the shipped policy exists, the generalist's first seed (a
policy's inference is part of a cell's time, so the series' share is smallest there).
"""

import argparse
import statistics
import time
from pathlib import Path

from marine_formation.benchmark import BenchmarkConfig, run

POLICY = Path(__file__).resolve().parents[2] / "marine_formation/zoo/policies/ppo_residual_generalist_s0/best_model.zip"


def timed(config: BenchmarkConfig) -> float:
    start = time.perf_counter()
    run(config, quiet=True)
    return time.perf_counter() - start


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--seconds", type=float, default=600.0)
    p.add_argument("--scenarios", default="nominal,hard")
    args = p.parse_args()
    controllers = ("eso_dsc_robust", "eso_dsc", "dsc_no_eso", "pd")
    for label, specs in (("analytical", controllers), ("SB3 policy", (f"sb3:{POLICY}",) if POLICY.exists() else ())):
        if not specs:
            continue
        configs = {flag: BenchmarkConfig(tuple(args.scenarios.split(",")), specs, seeds=args.seeds,
                                         seconds=args.seconds, series=flag) for flag in (False, True)}
        timed(configs[True])  # compiled, loaded and warm
        times = {False: [], True: []}
        for _ in range(args.repeats):
            for flag in (False, True):
                times[flag].append(timed(configs[flag]))
        plain, series = statistics.median(times[False]), statistics.median(times[True])
        best = min(times[True]) / min(times[False]) - 1
        cells = len(configs[False].cells()) * len(specs)
        print(f"{label:>10}: {cells} episodes of {args.seconds:g} s; without series {plain:.2f} s, with "
              f"{series:.2f} s (median of {args.repeats}): {100 * (series / plain - 1):+.1f} % (fastest of each: "
              f"{100 * best:+.1f} %)")


if __name__ == "__main__":
    main()
