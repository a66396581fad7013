"""The MPC against `eso_dsc_robust` from a benchmark's journal (its `results.jsonl`, complete or not): per scenario
the seeds run, each controller's late formation RMS and the paired difference (mean ± 95 % Student-t half-width),
the MPC's solver failures, solve times and wall time per episode.

    marine-formation benchmark --controllers mpc,eso_dsc_robust --workers 2 --out results/mpc-suite --quiet
    python experiments/scripts/mpc_suite.py results/mpc-suite/results.jsonl

An interrupted run resumes with the same command and `--resume`.
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict

import numpy as np
from scipy import stats


def interval(x) -> str:
    x = np.asarray(x, dtype=float)
    if x.size < 2:
        return f"{x.mean():.3g}"
    return f"{x.mean():.3g} ± {stats.t.ppf(0.975, x.size - 1) * x.std(ddof=1) / np.sqrt(x.size):.2g}"


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("journal")
    args = p.parse_args(argv)
    rms, failures, solves, wall = defaultdict(dict), defaultdict(int), defaultdict(list), defaultdict(list)
    for line in open(args.journal):
        entry = json.loads(line)
        if "cell" not in entry:
            continue
        scenario, seed = entry["cell"]
        result = entry["result"]
        for r in result["records"]:
            rms[scenario].setdefault(r["controller"], {})[seed] = r["formation_rms_settled"]
            if r["controller"] == "mpc":
                failures[scenario] += int(r.get("solver_failures", 0))
        solves[scenario] += result.get("solve_times", {}).get("mpc", [])
        wall[scenario].append(result.get("wall_s", {}).get("mpc", float("nan")))
    print("| scenario | seeds | `mpc` late RMS [m] | `eso_dsc_robust` [m] | paired difference [m] | solver failures / "
          "solves | solve time mean, p95 [ms] | MPC wall per episode [s] |")
    print("|---|---|---|---|---|---|---|---|")
    for scenario, by in rms.items():
        seeds = sorted(set(by.get("mpc", {})) & set(by.get("eso_dsc_robust", {})))
        mpc = [by["mpc"][s] for s in seeds]
        ref = [by["eso_dsc_robust"][s] for s in seeds]
        t = np.asarray(solves[scenario]) * 1e3
        print(f"| {scenario} | {len(seeds)} | {interval(mpc)} | {interval(ref)} | "
              f"{interval(np.subtract(mpc, ref))} | {failures[scenario]} / {t.size} | "
              f"{t.mean():.1f}, {np.percentile(t, 95):.1f} | {np.nanmean(wall[scenario]):.0f} |")


if __name__ == "__main__":
    main()
