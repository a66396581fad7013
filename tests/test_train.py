"""The training CLI: a tiny run writes its logs, curve, config and checkpoints, which the benchmark scores;
a zero-initialised residual is exactly its base controller."""

import csv
import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "baselines"))

import train  # noqa: E402

from marine_formation.benchmark import BenchmarkConfig, run  # noqa: E402

TINY = ["--episode-seconds", "20", "--eval-seeds", "2", "--fleets", "2", "--quiet"]


def test_a_tiny_run_writes_logs_curve_config_and_checkpoints(tmp_path):
    out = tmp_path / "run"
    train.train(train.parse(["--algo", "ppo", "--scenario", "rtk", "--timesteps", "128", "--eval-every", "64",
                             "--out", str(out), *TINY]))
    for name in ("model.zip", "model.json", "best_model.zip", "best_model.json", "progress.csv", "validation.csv",
                 "curve.png", "summary.json"):
        assert (out / name).stat().st_size > 0, name
    config = json.loads((out / "best_model.json").read_text())
    assert config["env"] == {"scenario": "rtk", "action_mode": "residual", "decision_dt": 0.5,
                             "base_controller": "eso_dsc_robust", "residual_gain": 0.2}
    assert config["timesteps"] == 128 and "wall_s" in json.loads((out / "model.json").read_text())
    rows = list(csv.DictReader(open(out / "validation.csv")))
    assert [int(r["timesteps"]) for r in rows][0] == 0 and len(rows) >= 3
    with open(out / "progress.csv") as f:
        assert "validation/formation_rms_settled" in f.readline()
    assert list(out.glob("events.out.tfevents.*"))  # TensorBoard (the rl extra brings it)
    scored = run(BenchmarkConfig(("rtk",), (f"sb3:{out / 'best_model.zip'}",), seeds=1, seconds=20.0), quiet=True)
    assert scored["records"][0]["controller"] == "run"  # named after the run folder


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
def test_a_zero_initialised_residual_is_exactly_its_base(tmp_path, algo):
    out = tmp_path / algo
    train.train(train.parse(["--algo", algo, "--scenario", "dgps", "--base", "eso_dsc_robust", "--timesteps", "0",
                             "--out", str(out), *TINY]))
    config = BenchmarkConfig(("dgps",), ("eso_dsc_robust", f"sb3:{out / 'model.zip'}"), seeds=2, seconds=30.0)
    records = run(config, quiet=True)["records"]
    base = [r for r in records if r["controller"] == "eso_dsc_robust"]
    learned = [r for r in records if r["controller"] == algo]
    for a, b in zip(base, learned):
        assert {k: v for k, v in a.items() if k != "controller"} == {k: v for k, v in b.items() if k != "controller"}
