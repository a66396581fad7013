"""Print the index of the shipped policies (baselines/policies/README.md) from their metadata files.

    python baselines/policies/index.py > baselines/policies/README.md
"""

import json
from pathlib import Path

HERE = Path(__file__).resolve().parent


def table(columns: list[str], metadata: str, row) -> None:
    """A Markdown table with one row per policy folder holding ``metadata``: ``row(folder, parsed metadata)``."""
    print("| " + " | ".join(columns) + " |")
    print("|" + "---|" * len(columns))
    for path in sorted(HERE.glob(f"*/{metadata}")):
        print("| " + " | ".join(row(path.parent, json.loads(path.read_text()))) + " |")


def trained(folder, m):
    env = m["env"]
    base = env.get("base_controller", "-") if m["mode"] == "residual" else "from scratch"
    scenario = f"`{env['scenario']}`" + "".join(f" + `{also}` fleets" for also in m.get("also", []))
    algorithm = m["algo"].upper()
    if m.get("start_average"):
        algorithm = (f"fit to the {m['start_average']}-command average" +
                     (f" on {', '.join(m['start_average_on'])} (the base elsewhere)" if m.get("start_average_on") else "")
                     + (f", then {algorithm}" if m["timesteps"] else f" (an SB3 {algorithm} policy, no {algorithm} update)"))
    wall = m.get("process_wall_s") or m["wall_s"] + (m.get("start_fit") or {}).get("wall_s", 0.0)
    return [f"`{folder.name}`", algorithm, f"{m['mode']} / {base}", scenario,
            f"{m['timesteps']:,} ({m.get('selected_at', m['timesteps']):,})", str(m["seed"]),
            f"{wall / 60:.1f} min", f"`{m['command']}`"]


def multi_agent(folder, m):
    env = m["env"]
    mode = (f"residual / {env['base_controller']}" if env.get("action_mode") == "residual" else
            f"from scratch (`best/` selected at iteration {m['selected_at']})")
    return [f"`{folder.name}`", f"{m['algorithm']} ({m['library']})", mode, f"`{env['scenario']}`",
            f"{m['vessel_frames']:,}", str(m["seed"]), f"{m['wall_s'] / 60:.1f} min", f"`{m['command']}`"]


def cloned(folder, m):
    s = json.loads((folder / "score.json").read_text())
    return [f"`{folder.name}`", str(m["history"]), f"{s['normalised_score']:.3f}",
            f"{s['formation_rms_settled']:.3f} ({s['expert_formation_rms_settled']:.3f})", f"`{m['config']['command']}`"]


print("# Shipped policies\n")
print("Every policy ships as a family of at least three training seeds (`NAME_sK`); `marine-formation benchmark`")
print("scores a family with a glob, e.g. `--controllers 'eso_dsc_robust,sb3:baselines/policies/ppo_residual_hard_s*/best_model.zip'`,")
print("and reports it over its seeds (aggregate scores: [docs/benchmarks.md](../../docs/benchmarks.md)).\n")
print("Each folder holds `best_model.zip` (the checkpoint with the lowest validation late formation RMS),")
print("`best_model.json` (env options, which `marine-formation benchmark` reads as `sb3:PATH`, and the run's config),")
print("`curve.png`, `validation.csv` and `summary.json` of the run, copied from the command's `--out` folder")
print("(`runs/NAME`). Scores on held-out seeds, target by target: [docs/learning.md](../../docs/learning.md).\n")
table(["policy", "algorithm", "mode / base", "scenario", "timesteps (selected at)", "seed", "wall time", "command"],
      "best_model.json", trained)
print("\nMulti-agent policies (TorchRL, `baselines/torchrl_ppo.py` on the batched env; RLlib, `baselines/rllib_ppo.py`")
print("in the fleet formulation; `export/` scored as `export:baselines/policies/NAME/export` with `--trust-policy-files`,")
print("`progress.csv` and `run.json` of the run; a from-scratch run also ships `best/`, the export of its lowest")
print("validation late RMS, and `validation.csv`). The SB3 rows `ppo_shared_residual_*` above are the same comparison's")
print("(docs/learning.md), scored as `sb3:.../model.zip`: the final policy, as the exports are:\n")
table(["policy", "algorithm (library)", "mode / base", "scenario", "vessel-frames", "seed", "wall time", "command"],
      "run.json", multi_agent)
print("\nClones of the in-loop expert (`policy.pt` + `policy.json`, scored as `torch:PATH`; `score.json`: 10 held-out")
print("seeds; [docs/datasets.md](../../docs/datasets.md)):\n")
table(["policy", "history", "normalised score", "late RMS [m] (expert)", "command"], "policy.json", cloned)
