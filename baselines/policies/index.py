"""Print the index of the shipped policies (baselines/policies/README.md) from their metadata files.

    python baselines/policies/index.py > baselines/policies/README.md
"""

import json
from pathlib import Path

HERE = Path(__file__).resolve().parent

print("# Shipped policies\n")
print("Each folder holds `best_model.zip` (the checkpoint with the lowest validation late formation RMS),")
print("`best_model.json` (env options, which `marine-formation benchmark` reads as `sb3:PATH`, and the run's config),")
print("`curve.png`, `validation.csv` and `summary.json` of the run, copied from the command's `--out` folder")
print("(`runs/NAME`). Scores on held-out seeds, target by target: [docs/learning.md](../../docs/learning.md).\n")
print("| policy | algorithm | mode / base | scenario | timesteps (selected at) | seed | wall time | command |")
print("|---|---|---|---|---|---|---|---|")
for meta_path in sorted(HERE.glob("*/best_model.json")):
    m = json.loads(meta_path.read_text())
    env = m["env"]
    base = env.get("base_controller", "-") if m["mode"] == "residual" else "from scratch"
    print(f"| `{meta_path.parent.name}` | {m['algo'].upper()} | {m['mode']} / {base} | `{env['scenario']}` | "
          f"{m['timesteps']:,} ({m.get('selected_at', m['timesteps']):,}) | {m['seed']} | {m['wall_s'] / 60:.1f} min | "
          f"`{m['command']}` |")

print("\nClones of the in-loop expert (`policy.pt` + `policy.json`, scored as `torch:PATH`; `score.json`: 10 held-out")
print("seeds; [docs/datasets.md](../../docs/datasets.md)):\n")
print("| policy | history | normalised score | late RMS [m] (expert) | command |")
print("|---|---|---|---|---|")
for meta_path in sorted(HERE.glob("*/policy.json")):
    m = json.loads(meta_path.read_text())
    s = json.loads((meta_path.parent / "score.json").read_text())
    print(f"| `{meta_path.parent.name}` | {m['history']} | {s['normalised_score']:.3f} | "
          f"{s['formation_rms_settled']:.3f} ({s['expert_formation_rms_settled']:.3f}) | `{m['config']['command']}` |")
