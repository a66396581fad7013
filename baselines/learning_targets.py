"""The learned residuals against their targets (issues 12 and 24), from a benchmark's records (experiments/learning-log.md).

    P=marine_formation/zoo/policies
    marine-formation benchmark --controllers "eso_dsc,eso_dsc_robust,dsc_no_eso,sb3:$P/ppo_residual_*_s*/best_model.zip" \\
        --workers 2 --out results/learned
    python baselines/learning_targets.py results/learned/results.json

Each policy is a family of training seeds (``NAME_sK``). A change is the family's mean over its seeds on each
held-out seed minus ``eso_dsc_robust``'s, as a fraction of the latter's mean, with the 95 % Student-t interval
over the held-out seeds (``marine_formation.benchmark.aggregate.paired_families``); the seed-by-seed ratios follow.
"""

from __future__ import annotations

import json
import sys

import numpy as np

from marine_formation.benchmark.aggregate import family_of, paired_families

REFERENCE = "eso_dsc_robust"
METRICS = ("formation_rms_settled", "formation_max_settled", "heading_rms", "settling_time", "effort", "saturation")


def mean_of(records, scenario, controller, metric) -> float:
    return float(np.mean([r[metric] for r in records if r["scenario"] == scenario and r["controller"] == controller]))


def change(row: dict, metric: str) -> str:
    m = row[metric]
    return f"{100 * m['change']:+.1f} ± {100 * m['half_width']:.1f} %"


def per_seed(records, family: str, scenario: str) -> str:
    names = sorted({r["controller"] for r in records if family_of(r["controller"]) == family})
    ref = mean_of(records, scenario, REFERENCE, "formation_rms_settled")
    return ", ".join(f"{n[len(family) + 1:]} {mean_of(records, scenario, n, 'formation_rms_settled') / ref - 1:+.0%}"
                     for n in names)


def main(path: str) -> None:
    records = json.load(open(path))["records"]
    rows = {(r["family"], r["scenario"]): r for r in paired_families(records, REFERENCE, METRICS)}
    families = sorted({f for f, _ in rows})
    if "ppo_residual_hard" in families:
        row = rows[("ppo_residual_hard", "hard")]
        hits = sum(r["collisions"] for r in records if r["scenario"] == "hard" and family_of(r["controller"]) ==
                   "ppo_residual_hard")
        print(f"hard, ppo_residual_hard ({row['training_seeds']} seeds): late RMS {row['formation_rms_settled']['mean']:.3f}"
              f" vs {row['formation_rms_settled']['reference']:.3f} m, {change(row, 'formation_rms_settled')} (target "
              f"<= -30 %; per seed {per_seed(records, 'ppo_residual_hard', 'hard')}), effort {change(row, 'effort')} "
              f"(<= +10 %), collisions {hits} over all seeds")
    for family in ("ppo_residual_hard", "ppo_residual_nominal"):
        if (family, "nominal") in rows:
            row = rows[(family, "nominal")]
            cells = ", ".join(f"{m} {change(row, m)}" for m in METRICS)
            print(f"nominal, {family} (target: no metric worse by more than 5 %): {cells}")
    if ("ppo_residual_dsc_no_eso_nominal", "nominal") in rows:
        dsc = mean_of(records, "nominal", "dsc_no_eso", "formation_rms_settled")
        eso = mean_of(records, "nominal", "eso_dsc", "formation_rms_settled")
        res = rows[("ppo_residual_dsc_no_eso_nominal", "nominal")]["formation_rms_settled"]["mean"]
        print(f"nominal, residual over dsc_no_eso: {res:.3f} m against dsc_no_eso {dsc:.3f} and eso_dsc {eso:.3f}: "
              f"closes {(dsc - res) / (dsc - eso):.0%} of the gap (target >= 50 %; per seed "
              f"{per_seed(records, 'ppo_residual_dsc_no_eso_nominal', 'nominal')} against eso_dsc_robust)")
    scenarios = list(dict.fromkeys(r["scenario"] for r in records))
    for generalist in sorted({family for family, _ in rows if "generalist" in family}):  # shipped or a run
        print(f"\n{generalist} against {REFERENCE} (targets: late RMS no worse than +5 % at the 95 % bound on every "
              "scenario, <= -30 % on hard, effort <= +10 %):\n")
        print("| scenario | late RMS [m] | eso_dsc_robust [m] | change (95 %) | worst bound <= +5 % | effort change | "
              "per training seed |")
        print("|---|---|---|---|---|---|---|")
        for s in scenarios:
            if (generalist, s) not in rows:
                continue
            row = rows[(generalist, s)]
            rms = row["formation_rms_settled"]
            upper = rms["change"] + (rms["half_width"] if np.isfinite(rms["half_width"]) else 0.0)
            print(f"| `{s}` | {rms['mean']:.3g} | {rms['reference']:.3g} | {change(row, 'formation_rms_settled')} | "
                  f"{'yes' if upper <= 0.05 else '**no**'} ({100 * upper:+.1f} %) | {change(row, 'effort')} | "
                  f"{per_seed(records, generalist, s)} |")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "results/learned/results.json")
