"""The multi-agent comparison (issue 25, experiments/learning-log.md): each policy family against its base on one budget.

    marine-formation benchmark --scenarios nominal --controllers "eso_dsc_robust,export:marine_formation/zoo/policies/mappo_residual_nominal_s*/export,..." \\
        --trust-policy-files --workers 2 --out results/compare_nominal --quiet
    python baselines/multiagent_table.py results/compare_nominal/results.json results/compare_hard/results.json

A row is a family of training seeds (``NAME_sK``) on one scenario: its late formation RMS (mean over training and
held-out seeds), the paired change against ``eso_dsc_robust`` with its 95 % Student-t interval over the held-out
seeds (``marine_formation.benchmark.aggregate.paired_families``), the effort change, the collisions over all its
episodes, and from each training run's own record (``run.json`` of ``torchrl_ppo.py`` / ``rllib_ppo.py``,
``model.json`` or ``best_model.json`` of ``train.py``, found under ``--runs``) the budget in vessel-frames, the wall
time per seed and the training rate (vessel-frames per second of wall time, however many runs shared the machine:
see the notes).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from marine_formation.benchmark.aggregate import family_of, paired_families

REFERENCE = "eso_dsc_robust"


def training_record(folder: Path) -> dict:
    """Library, algorithm, vessel-frames and wall time of one training run (its folder)."""
    if (folder / "run.json").exists():
        run = json.loads((folder / "run.json").read_text())
        return {"method": f"{run['library']} {run['algorithm']}", "frames": int(run["vessel_frames"]),
                "wall_s": float(run["wall_s"]), "note": run.get("note", "")}
    saved = folder / "model.json"  # the final model's, or (a run that ships only its selected checkpoint) that one's
    meta = json.loads((saved if saved.exists() else folder / "best_model.json").read_text())
    import stable_baselines3

    return {"method": f"Stable-Baselines3 {stable_baselines3.__version__} PPO (shared policy)",
            "frames": int(meta["timesteps"]), "wall_s": float(meta["wall_s"]), "note": meta.get("note", "")}


def rows(records: list[dict], runs: list[Path]) -> list[dict]:
    out = []
    for row in paired_families(records, REFERENCE, ("formation_rms_settled", "effort")):
        names = sorted({r["controller"] for r in records if family_of(r["controller"]) == row["family"]})
        folders = [next((root / n for root in runs if (root / n).is_dir()), None) for n in names]
        found = [training_record(f) for f in folders if f is not None]
        mine = [r for r in records if r["scenario"] == row["scenario"] and r["controller"] in names]
        out.append({**row, "members": names, "runs": found,
                    "collisions": int(sum(r["collisions"] > 0 for r in mine)), "episodes": len(mine)})
    return out


def markdown(table: list[dict]) -> str:
    pct = lambda m: f"{100 * m['change']:+.1f} ± {100 * m['half_width']:.1f} %"
    lines = ["| family | method | scenario | late RMS [m] | vs `eso_dsc_robust`, paired (95 %) | effort change | "
             "collisions | vessel-frames per seed | wall per seed [min] | vessel-frames/s |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in table:
        rms, runs = r["formation_rms_settled"], r["runs"]
        if runs:
            method = runs[0]["method"]
            frames = f"{np.mean([x['frames'] for x in runs]):,.0f}"
            walls = [x["wall_s"] / 60 for x in runs]
            wall = f"{min(walls):.1f}-{max(walls):.1f}"
            rate = f"{np.mean([x['frames'] / x['wall_s'] for x in runs]):,.0f}"
        else:
            method = frames = wall = rate = "(run record not found)"
        lines.append(f"| `{r['family']}` ({r['training_seeds']} seeds) | {method} | `{r['scenario']}` | "
                     f"{rms['mean']:.3g} (base {rms['reference']:.3g}) | {pct(rms)} | {pct(r['effort'])} | "
                     f"{r['collisions']}/{r['episodes']} | {frames} | {wall} | {rate} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("results", nargs="+", type=Path, help="results.json of marine-formation benchmark runs")
    p.add_argument("--runs", nargs="+", type=Path, default=[Path("marine_formation/zoo/policies"), Path("runs")],
                   help="folders holding the training runs, one sub-folder per seed named as its controller")
    args = p.parse_args(argv)
    records = [r for path in args.results for r in json.loads(path.read_text())["records"]]
    print(markdown(rows(records, args.runs)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
