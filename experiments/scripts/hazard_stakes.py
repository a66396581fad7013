"""What is at stake in each hazard scenario: the robust expert, which does not avoid anything, over held-out seeds.

    python experiments/scripts/hazard_stakes.py --markdown experiments/tables/hazard_stakes.md \
        --json experiments/tables/hazard_stakes.json       # the table of docs/hazards.md (20 seeds each)
    python experiments/scripts/hazard_stakes.py --scenarios island --seeds 5

Each scenario runs as scenario_targets.py's episodes (the residual env with the zero action, one vector env of
``--seeds`` envs seeded from ``--seed-start``, 600 s at the controller's 0.1 s): the episode ends at the first
grounding or ship collision. Columns: the share of episodes ended by a hazard (95 % Wilson interval), the median
smallest clearance to a hazard and closest approach to a ship (centres), the mean time a ship spent in a vessel's
Fujii domain (worst vessel), the encounters' COLREGs compliance (pooled over episodes), the median episode length.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from marine_formation.scenarios import scenario_names
from scenario_targets import SEED_START, run_scenario  # this folder's: the suite's episodes

COLUMNS = ("groundings", "ship_collisions", "min_obstacle_clearance", "min_ship_clearance", "min_cpa",
           "domain_violations", "encounters", "colregs_compliance", "episode_seconds")


def wilson(k: int, n: int) -> tuple[float, float]:
    if n == 0:
        return math.nan, math.nan
    z, p = 1.96, k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(centre - half, 0.0), min(centre + half, 1.0)


def _tee(lines: list):
    import builtins

    def out(text="", **kwargs):
        builtins.print(text, **kwargs)
        lines.append(text)
    return out


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenarios", default=",".join(scenario_names("hazards")))
    p.add_argument("--controller", default="eso_dsc_robust")
    p.add_argument("--seeds", type=int, default=20)
    p.add_argument("--seed-start", type=int, default=SEED_START)
    p.add_argument("--json", type=Path, default=None, help="also write the per-scenario numbers here")
    p.add_argument("--markdown", type=Path, default=None, help="also write the table (and how it was made) here")
    args = p.parse_args(argv)
    lines = []
    print = _tee(lines)
    print("| scenario | ended by a hazard | min clearance [m] (median) | closest approach [m] (median) | time in a "
          "domain [s] (mean) | COLREGs compliance | episode [s] (median) |")
    print("|---|---|---|---|---|---|---|")
    t0 = time.perf_counter()
    results = {}
    for name in args.scenarios.split(","):
        m = run_scenario(name, args.controller, args.seeds, args.seed_start, 600.0, columns=COLUMNS)
        hit = (np.nan_to_num(m["groundings"]) > 0) | (np.nan_to_num(m["ship_collisions"]) > 0)
        lo, hi = wilson(int(hit.sum()), args.seeds)
        clearance = np.fmin(m["min_obstacle_clearance"], m["min_ship_clearance"])
        enc = np.nan_to_num(m["encounters"])
        compliant = np.nansum(np.nan_to_num(m["colregs_compliance"]) * enc)
        share = f"{compliant / enc.sum():.2f} of {int(enc.sum())}" if enc.sum() else "no encounter ended"
        cpa = np.nanmedian(m["min_cpa"]) if np.isfinite(m["min_cpa"]).any() else math.nan
        row = {"ended_by_hazard": float(hit.mean()), "interval": [lo, hi],
               "min_clearance_median": float(np.nanmedian(clearance)), "min_cpa_median": float(cpa),
               # the episodes' decision step is scenario_targets' 0.1 s
               "domain_seconds_mean": float(np.nanmean(m["domain_violations"])) * 0.1, "compliance": share,
               "episode_seconds_median": float(np.nanmedian(m["episode_seconds"]))}
        results[name] = row
        cpa_text = "-" if not math.isfinite(cpa) else f"{cpa:.1f}"
        print(f"| `{name}` | {hit.mean():.2f} [{lo:.2f}, {hi:.2f}] | {row['min_clearance_median']:.1f} | "
              f"{cpa_text} | {row['domain_seconds_mean']:.0f} | {share} | {row['episode_seconds_median']:.0f} |",
              flush=True)
    wall = time.perf_counter() - t0
    command = " ".join(["python experiments/scripts/hazard_stakes.py", *(sys.argv[1:] if argv is None else argv)])
    print(f"\n{args.controller}, seeds {args.seed_start}..{args.seed_start + args.seeds - 1}, 600 s episodes, wall "
          f"{wall:.0f} s on {os.cpu_count()} CPUs: `{command}`")
    if args.markdown:
        args.markdown.write_text("\n".join(lines) + "\n")
    if args.json:
        args.json.write_text(json.dumps({"controller": args.controller, "seeds": [args.seed_start, args.seeds],
                                         "wall_s": wall, "scenarios": results}, indent=1))


if __name__ == "__main__":
    main()
