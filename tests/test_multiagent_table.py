"""baselines/multiagent_table.py against a direct computation on a small case."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "baselines"))

import multiagent_table  # noqa: E402


def test_a_family_row_is_the_paired_change_and_its_runs_records(tmp_path):
    base = {10000: 1.0, 10001: 2.0, 10002: 4.0}
    family = {"ppo_x_s0": {10000: 0.5, 10001: 1.0, 10002: 3.0}, "ppo_x_s1": {10000: 0.7, 10001: 1.6, 10002: 2.0}}
    records = [{"scenario": "hard", "controller": "eso_dsc_robust", "seed": s, "formation_rms_settled": v,
                "effort": 0.1, "collisions": 0} for s, v in base.items()]
    for name, values in family.items():
        records += [{"scenario": "hard", "controller": name, "seed": s, "formation_rms_settled": v, "effort": 0.11,
                     "collisions": int(name.endswith("s1") and s == 10002)} for s, v in values.items()]
        (tmp_path / name).mkdir()
        (tmp_path / name / "run.json").write_text(json.dumps(
            {"library": "TorchRL 0.0", "algorithm": "MAPPO", "vessel_frames": 1000, "wall_s": 50.0 if "0" in name[-1]
             else 100.0}))
    (row,) = multiagent_table.rows(records, [tmp_path])
    mine = np.array([(family["ppo_x_s0"][s] + family["ppo_x_s1"][s]) / 2 for s in base])
    diff = mine - np.array(list(base.values()))
    scale = np.mean(list(base.values()))
    assert row["formation_rms_settled"]["change"] == pytest.approx(diff.mean() / scale)
    half = 4.302653 * diff.std(ddof=1) / np.sqrt(3)  # Student t, 2 degrees of freedom, 97.5 %
    assert row["formation_rms_settled"]["half_width"] == pytest.approx(half / scale, rel=1e-5)
    assert row["effort"]["change"] == pytest.approx(0.1)
    assert (row["collisions"], row["episodes"], row["training_seeds"]) == (1, 6, 2)
    table = multiagent_table.markdown([row])
    assert "TorchRL 0.0 MAPPO" in table and "0.8-1.7" in table and "| 15 |" in table  # minutes; frames/s mean
