"""``marine-formation benchmark``: metrics equal metrics.py on the same rollout, paired starts and loads,
the confidence interval against a table value, workers equal to serial, plugins, outputs, and the MPC's
model pinned to the plant."""

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

from marine_formation.benchmark import BenchmarkConfig, run, summarize
from marine_formation.policies import resolve
from marine_formation.benchmark.report import interval
from marine_formation.benchmark.run import make_env
from marine_formation.cli import main as cli

TINY = dict(seeds=2, seconds=40.0)


def test_the_interval_matches_a_t_table():
    mean, half, n = interval([1.0, 2.0, 3.0, 4.0, 5.0])
    # t(0.975, 4) = 2.776 (any t table); s = sqrt(2.5)
    assert (mean, n) == (3.0, 5) and half == pytest.approx(2.776 * math.sqrt(2.5) / math.sqrt(5), rel=1e-3)
    assert math.isnan(interval([2.0])[1]) and interval([])[2] == 0


def test_records_equal_metrics_py_on_the_same_rollout():
    from marine_formation.metrics import fleet_summary, formation_metrics

    config = BenchmarkConfig(("rtk",), ("eso_dsc_robust",), seeds=1, seconds=150.0)
    record = run(config, quiet=True)["records"][0]
    env = make_env("rtk", resolve("eso_dsc_robust").env_options, config)  # the same rollout, recorded by hand
    env.reset(seed=config.seed_start)
    task = env.unwrapped.task
    t, eta, ref, tau, done = [], [], [], [], False
    while not done:
        _, _, term, trunc, _ = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
        done = term or trunc
        t.append(task.sim.t[0])
        eta.append(task.sim.eta[0].copy())
        ref.append(task.slots().eta[0])
        tau.append(task.tau_applied[0].copy())
    m = fleet_summary(formation_metrics(np.array(t), np.array(eta), np.array(ref), np.array(tau),
                                        task.resolved.action_scale, settle_after=100.0))
    assert record["formation_rms_settled"] == pytest.approx(m["pos_rms"], rel=1e-9)
    assert record["formation_max_settled"] == pytest.approx(m["pos_max"], rel=1e-9)
    assert record["heading_rms"] == pytest.approx(m["head_rms_all"], rel=1e-9)
    assert record["effort"] == pytest.approx(m["effort"], rel=1e-9)


def test_every_controller_meets_the_same_starts_and_loads():
    config = BenchmarkConfig(("hard",), ("eso_dsc", "pd", "mpc", "benchmark_plugin:make_ahead"), **TINY)
    seen = []
    for spec in config.controllers:
        env = make_env("hard", resolve(spec).env_options, config)
        env.reset(seed=12345)
        sim = env.unwrapped.task.sim
        seen.append((sim.eta.copy(), sim.nu.copy(), [a.copy() for a in sim.disturbance.field],
                     sim.disturbance.gm.value.copy()))
    for other in seen[1:]:
        assert np.array_equal(other[0], seen[0][0]) and np.array_equal(other[1], seen[0][1])
        assert all(np.array_equal(a, b) for a, b in zip(other[2], seen[0][2]))
        assert np.array_equal(other[3], seen[0][3])
    modes = {resolve(s).env_options.get("action_mode") for s in config.controllers}
    assert modes == {"residual", "force"}  # the same conditions across env modes


def _same_records(a, b):
    # a kernel numba has just compiled and the same kernel loaded from its cache can differ in the last bit
    # (measured on the effort metric: 0.12473915270961705 against ...704), so floats agree to 1e-12
    assert [{k: v for k, v in r.items() if not isinstance(v, float)} for r in a] == \
        [{k: v for k, v in r.items() if not isinstance(v, float)} for r in b]
    for x, y in zip(a, b):
        assert {k: v for k, v in x.items() if isinstance(v, float)} == pytest.approx(
            {k: v for k, v in y.items() if isinstance(v, float)}, rel=1e-12, abs=1e-12)


def test_two_workers_give_the_serial_records():
    config = BenchmarkConfig(("nominal", "dgps"), ("eso_dsc_robust", "dsc_no_eso"), **TINY, series=True)
    serial, parallel = run(config, quiet=True), run(config, workers=2, quiet=True)
    assert len(serial["records"]) == 8
    _same_records(serial["records"], parallel["records"])
    assert set(serial["tracks"]) == {"nominal", "dgps"} and len(serial["series"]) == 8
    for s in serial["tracks"]:
        for c in serial["tracks"][s]:
            np.testing.assert_allclose(serial["tracks"][s][c], parallel["tracks"][s][c], rtol=1e-6, atol=1e-6)
    for key, values in serial["series"].items():
        for name, x in values.items():
            np.testing.assert_allclose(x, parallel["series"][key][name], rtol=1e-6, atol=1e-7)


def test_a_ray_run_gives_the_serial_records():
    ray = pytest.importorskip("ray")
    config = BenchmarkConfig(("nominal",), ("eso_dsc_robust",), **TINY)
    try:
        _same_records(run(config, use_ray=True, quiet=True)["records"], run(config, quiet=True)["records"])
    finally:
        ray.shutdown()


def test_the_command_writes_every_output_and_scores_plugins_and_sb3_models(tmp_path, monkeypatch):
    from stable_baselines3 import PPO

    import gymnasium as gym

    env = gym.make("MarineFormationResidual-v5", max_episode_steps=20)
    model = PPO("MlpPolicy", env, n_steps=32, batch_size=32, n_epochs=1, seed=0, device="cpu")
    model.learn(32)
    model.save(tmp_path / "tiny.zip")
    (tmp_path / "tiny.json").write_text(json.dumps({"env": {"action_mode": "residual"}}))
    out = tmp_path / "bench"
    cli(["benchmark", "--scenarios", "nominal,slow_thrusters", "--controllers",
         f"eso_dsc_robust,eso_dsc,benchmark_plugin:make_ahead,sb3:{tmp_path / 'tiny.zip'}", "--seeds", "2",
         "--seconds", "30", "--out", str(out), "--doc", str(tmp_path / "doc.md"), "--quiet"])
    for name in ("results.csv", "results.json", "summary.md", "summary.json", "heatmap_rms.png", "heatmap_score.png",
                 "heatmap_effort.png", "tracks.png", "aggregate.png"):
        assert (out / name).stat().st_size > 0, name
    assert not (out / "report.html").exists() and not (out / "error_over_time.png").exists()  # --report, --series
    records = json.loads((out / "results.json").read_text())["records"]
    assert {r["controller"] for r in records} == {"eso_dsc_robust", "eso_dsc", "benchmark_plugin:make_ahead", "tiny"}
    assert len(records) == 2 * 2 * 4 and all(r["seed"] in (10_000, 10_001) for r in records)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["reference"] == "eso_dsc_robust"
    row = next(r for r in summary["rows"] if r["controller"] == "eso_dsc" and r["scenario"] == "nominal")
    nominal = {c: np.array([r["formation_rms_settled"] for r in records
                            if r["scenario"] == "nominal" and r["controller"] == c]) for c in ("eso_dsc", "eso_dsc_robust")}
    paired = nominal["eso_dsc"] - nominal["eso_dsc_robust"]
    assert row["formation_rms_settled_diff"]["mean"] == pytest.approx(paired.mean())
    assert (tmp_path / "doc.md").read_text() == (out / "summary.md").read_text()
    first = (tmp_path / "doc.md").read_text()
    cli(["benchmark", "--scenarios", "nominal", "--controllers", "pd", "--seeds", "1", "--seconds", "10", "--out",
         str(tmp_path / "more"), "--doc", str(tmp_path / "doc.md"), "--doc-append", "--title", "More", "--quiet"])
    doc = (tmp_path / "doc.md").read_text()
    section = (tmp_path / "more" / "summary.md").read_text()
    assert doc == first.rstrip() + "\n\n#" + section and section.startswith("# More\n")


def test_bad_specs_fail_before_any_cell_runs():
    with pytest.raises(ValueError, match="unknown controller 'esodsc'"):
        BenchmarkConfig(("nominal",), ("esodsc",))
    with pytest.raises(ValueError, match="no file"):
        BenchmarkConfig(("nominal",), ("sb3:/nonexistent/model.zip",))
    with pytest.raises(ValueError, match="unknown scenario"):
        BenchmarkConfig(("stormy",), ("pd",))


def test_summaries_pair_by_seed():
    records = [{"scenario": "s", "scenario_version": 1, "controller": c, "seed": k, "terminated": False,
                **{m: v for m in ("formation_rms_settled", "formation_rms_lf_settled", "formation_max_settled",
                                  "heading_rms", "settling_time", "effort", "saturation", "collisions", "near_misses",
                                  "min_separation", "return")}}
               for c, values in (("a", [1.0, 2.0, 3.0]), ("b", [1.5, 2.5, 3.5])) for k, v in enumerate(values)]
    rows = summarize(records, "a")
    diff = next(r for r in rows if r["controller"] == "b")["formation_rms_settled_diff"]
    assert diff[0] == pytest.approx(0.5) and diff[1] == pytest.approx(0.0, abs=1e-12)  # paired: no spread


def test_env_options_reach_every_controller_and_may_not_be_contradicted(tmp_path, monkeypatch):
    """Single-vessel tracking through the benchmark: every controller's env has one CyberShip II."""
    from marine_formation.benchmark.run import run_cell

    single = {"n_vessels": 1, "model": "cybership2"}
    config = BenchmarkConfig(("nominal",), ("eso_dsc", "pd"), seeds=1, seconds=5.0, env_options=single)
    out = run_cell(("nominal", config.seed_start), config)
    assert {name: track.shape for name, track in out["tracks"].items()} == {"eso_dsc": (11, 1, 2), "pd": (11, 1, 2)}
    env = make_env("nominal", resolve("eso_dsc").env_options, config)
    assert env.unwrapped.config.resolved.model.name == "cybership2"
    sidecar = tmp_path / "m.json"
    sidecar.write_text(json.dumps({"env": {"action_mode": "force", "n_vessels": 3}}))
    (tmp_path / "m.zip").write_bytes(b"")
    from marine_formation.policies import specs

    monkeypatch.setattr(specs, "load_sb3", lambda path, trust: None)  # only the options matter here
    with pytest.raises(ValueError, match="same env"):
        BenchmarkConfig(("nominal",), (f"sb3:{tmp_path / 'm.zip'}",), env_options=single)
    with pytest.raises(ValueError, match="cannot set"):
        BenchmarkConfig(("nominal",), ("pd",), env_options={"decision_dt": 1.0})


def test_a_glob_scores_a_family_and_the_command_writes_its_aggregate(tmp_path):
    import shutil

    import gymnasium as gym
    from stable_baselines3 import PPO

    from marine_formation.benchmark import aggregate as agg

    env = gym.make("MarineFormationResidual-v5", max_episode_steps=20)
    for seed in (0, 1):
        model = PPO("MlpPolicy", env, n_steps=32, batch_size=32, n_epochs=1, seed=seed, device="cpu")
        model.learn(32)
        (tmp_path / f"fam_s{seed}").mkdir()
        model.save(tmp_path / f"fam_s{seed}" / "best_model.zip")
        (tmp_path / f"fam_s{seed}" / "best_model.json").write_text(json.dumps({"env": {"action_mode": "residual"}}))
    out = tmp_path / "bench"
    cli(["benchmark", "--scenarios", "nominal,rtk", "--controllers",
         f"eso_dsc_robust,pd,sb3:{tmp_path}/fam_s*/best_model.zip", "--seeds", "2", "--seconds", "20",
         "--out", str(out), "--quiet"])
    records = json.loads((out / "results.json").read_text())["records"]
    assert {r["controller"] for r in records} == {"eso_dsc_robust", "pd", "fam_s0", "fam_s1"}
    summary = json.loads((out / "summary.json").read_text())["aggregate"]
    fam = summary["families"]["fam"]
    assert fam["runs_per_scenario"] == 4 and summary["families"]["eso_dsc_robust"]["iqm"]["point"] == 1.0
    ref = {(r["scenario"], r["seed"]): r["formation_rms_settled"] for r in records if r["controller"] == "eso_dsc_robust"}
    direct = [ref[(r["scenario"], r["seed"])] / r["formation_rms_settled"] for r in records
              if r["controller"].startswith("fam_")]
    assert fam["iqm"]["point"] == pytest.approx(agg.iqm(np.array(direct)))
    assert fam["iqm"]["low"] <= fam["iqm"]["point"] <= fam["iqm"]["high"]
    assert "## Aggregate scores" in (out / "summary.md").read_text()
    assert (out / "aggregate.png").stat().st_size > 0
    shutil.rmtree(tmp_path / "fam_s1")
    assert cli(["benchmark", "--scenarios", "nominal", "--controllers", f"sb3:{tmp_path}/none_s*/best_model.zip",
                "--out", str(tmp_path / "x"), "--quiet"]) == 2


def test_a_policy_file_is_loaded_once_per_process_however_many_cells_play_it(tmp_path, monkeypatch):
    from marine_formation.cli import main as cli
    from marine_formation.policies import specs

    calls = []
    real = specs.load_sb3
    monkeypatch.setattr(specs, "load_sb3", lambda path, trust=False: calls.append(path) or real(path, trust))
    monkeypatch.setattr(specs, "_RESOLVED", {})
    policy = Path(__file__).resolve().parents[1] / "marine_formation/zoo/policies/ppo_shared_residual_nominal_s0/best_model.zip"
    assert cli(["benchmark", "--scenarios", "nominal,rtk", "--controllers", f"eso_dsc_robust,sb3:{policy}", "--seeds",
                "3", "--seconds", "2", "--quiet", "--out", str(tmp_path)]) == 0
    assert len(calls) == 1  # 6 cells, the config, the pre-flight check: one load
    twin = tmp_path / "twin.zip"
    twin.write_bytes(policy.read_bytes())
    (tmp_path / "twin.json").write_text(policy.with_suffix(".json").read_text())
    specs.resolve(f"sb3:{twin}")
    specs.resolve(f"sb3:{twin}")
    assert len(calls) == 2  # another file is another load, once
    os.utime(twin, ns=(0, 0))  # a changed file is read again
    specs.resolve(f"sb3:{twin}")
    assert len(calls) == 3
