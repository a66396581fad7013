"""The task ladder's script: a tiny rung trains two seeds as separate processes and is scored, paired, against
the analytical controllers on held-out seeds, with its table, records and learning curve."""

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "baselines"))

import ladder  # noqa: E402


def test_a_tiny_rung_trains_its_seeds_and_is_scored_paired_against_the_expert(tmp_path, monkeypatch):
    tiny = ladder.Rung("tiny single-vessel tracking", "nominal", 64, decision_dt=1.0, episode_seconds=20.0,
                       env={"n_vessels": 1}, eval_seeds=2, recipe={"fleets": 2, "target_kl": 0.02})
    monkeypatch.setitem(ladder.RUNGS, "tiny", tiny)
    ladder.train("tiny", [0, 1], jobs=2, root=tmp_path)
    for seed in (0, 1):
        meta = json.loads((tmp_path / f"tiny_s{seed}" / "best_model.json").read_text())
        assert meta["seed"] == seed and meta["env"]["n_vessels"] == 1 and meta["mode"] == "force"
    text = ladder.score("tiny", [0, 1], tmp_path, n_seeds=2, workers=1, mpc=False)
    rows = [line for line in text.splitlines() if line.startswith("| `")]
    assert [r.split("`")[1] for r in rows] == ["eso_dsc_robust", "eso_dsc", "pd", "tiny_s0", "tiny_s1"]
    assert "(reference)" in rows[0] and "| 1.00 |" in rows[0]
    records = json.loads((tmp_path / "tiny.json").read_text())["records"]
    assert len(records) == 5 * 2 and {r["seed"] for r in records} == {10_000, 10_001}
    assert (tmp_path / "tiny_curve.png").stat().st_size > 0 and (tmp_path / "tiny.md").read_text() == text
    doc = tmp_path / "docs" / "learning.md"
    doc.parent.mkdir()
    doc.write_text("# Learned\n\n<!-- ladder:tiny -->\nold\n<!-- /ladder:tiny -->\n\nafter\n")
    ladder.to_doc("tiny", text, tmp_path, doc)
    body = doc.read_text()
    assert "old" not in body and text in body and body.endswith("after\n")
    assert (tmp_path / "docs" / "figures" / "ladder_tiny.png").exists()
