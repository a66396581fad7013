"""The learned baselines against the targets of issue 12, from a benchmark's records (docs/learning.md).

    P=baselines/policies
    marine-formation benchmark --controllers eso_dsc,eso_dsc_robust,dsc_no_eso,sb3:$P/ppo_residual_hard/best_model.zip,\\
sb3:$P/ppo_residual_nominal/best_model.zip,sb3:$P/ppo_residual_dsc_no_eso_nominal/best_model.zip \\
    --workers 2 --out results/learned
    python baselines/learning_targets.py results/learned/results.json

Ratios are of means over the same held-out seeds (paired); intervals are Student-t intervals of the paired
per-seed differences. The from-scratch policies act every 2 s and are scored by ``baselines/ladder.py score``.
"""

from __future__ import annotations

import json
import sys

import numpy as np

from marine_formation.benchmark.report import interval

METRICS = ("formation_rms_settled", "formation_max_settled", "heading_rms", "settling_time", "effort", "saturation")


def values(records, scenario, controller, metric):
    rows = sorted((r for r in records if r["scenario"] == scenario and r["controller"] == controller),
                  key=lambda r: r["seed"])
    return np.array([r[metric] for r in rows])


def compare(records, scenario, policy, base, metric):
    a, b = values(records, scenario, policy, metric), values(records, scenario, base, metric)
    mean, half, _ = interval(a - b)
    return a.mean(), b.mean(), mean, half


def main(path: str) -> None:
    records = json.load(open(path))["records"]
    p, q, d, h = compare(records, "hard", "ppo_residual_hard", "eso_dsc_robust", "formation_rms_settled")
    e = compare(records, "hard", "ppo_residual_hard", "eso_dsc_robust", "effort")
    hits = [values(records, "hard", c, "collisions").sum() for c in ("ppo_residual_hard", "eso_dsc_robust")]
    print(f"hard, residual over eso_dsc_robust: late RMS {p:.3f} vs {q:.3f} m ({p / q - 1:+.1%}; paired {d:+.3f} ± "
          f"{h:.3f} m; target <= -30 %), effort {e[0] / e[1] - 1:+.1%} (target <= +10 %), collisions {hits[0]:.0f} "
          f"vs {hits[1]:.0f}")
    for policy in ("ppo_residual_hard", "ppo_residual_nominal"):
        cells = []
        for m in METRICS:
            a, b, _, _ = compare(records, "nominal", policy, "eso_dsc_robust", m)
            cells.append(f"{m} {a:.3g} vs {b:.3g} ({a / b - 1 if b > 0 else 0.0:+.1%})")
        cells = ", ".join(cells)
        print(f"nominal, {policy} against eso_dsc_robust (target: no metric worse by more than 5 %): {cells}")
    dsc = values(records, "nominal", "dsc_no_eso", "formation_rms_settled").mean()
    eso = values(records, "nominal", "eso_dsc", "formation_rms_settled").mean()
    res = values(records, "nominal", "ppo_residual_dsc_no_eso_nominal", "formation_rms_settled").mean()
    print(f"nominal, residual over dsc_no_eso: {res:.3f} m against dsc_no_eso {dsc:.3f} and eso_dsc {eso:.3f}: closes "
          f"{(dsc - res) / (dsc - eso):.0%} of the gap (target >= 50 %)")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "results/learned/results.json")
