"""The command line: every user error exits 2 with one line naming the flag, before any episode runs; the
benchmark keeps finished cells when interrupted and ``--resume`` gives the uninterrupted run's records."""

import importlib
import json
import os

import pytest

from marine_formation.cli import main as cli

run_module = importlib.import_module("marine_formation.benchmark.run")  # the package exports run() under that name

FAST = ["--scenarios", "nominal", "--seeds", "2", "--seconds", "10", "--quiet"]


def _one_line_error(capsys, argv, expected: str):
    code = cli(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "Traceback" not in err[0], err
    assert expected in err[0], err[0]
    return err[0]


@pytest.fixture
def plugins(tmp_path, monkeypatch):
    """module:callable specs that are not callable, return None, or return a bare array."""
    (tmp_path / "bad_plugins.py").write_text(
        "import numpy as np\n"
        "not_callable = 3\n"
        "def returns_none(env):\n    return None\n"
        "class Bare:\n    def predict(self, obs, deterministic=True):\n        return np.zeros(9)\n"
        "def bare_array(env):\n    return Bare()\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    return tmp_path


@pytest.mark.parametrize("flags, expected", [
    (["--seeds", "0"], "--seeds must be at least 1"),
    (["--scenarios", "atlantis"], "--scenarios: unknown ['atlantis']"),
    (["--scenarios", "nominal,nominal"], "more than once"),
    (["--controllers", "pd,pd"], "distinct names"),
    (["--controllers", "pd,"], "--controllers: an empty name"),
    (["--controllers", "esodsc"], "unknown controller 'esodsc'"),
    (["--workers", "0"], "--workers must be at least 1"),
    (["--workers", "-1"], "--workers must be at least 1"),
    (["--decision-dt", "0"], "--decision-dt must be a finite number"),
    (["--seconds", "0.1"], "--seconds (0.1) must be at least --decision-dt (0.5)"),
    (["--reference", "bogus"], "--reference 'bogus' is not one of the controllers"),
    (["--env-options", '{"decision_dt": 1}'], "env_options cannot set ['decision_dt']"),
    (["--controllers", "bad_plugins:not_callable"], "bad_plugins:not_callable"),
    (["--controllers", "bad_plugins:returns_none"], "has no predict"),
    (["--controllers", "bad_plugins:bare_array"], "must return (action, state)"),
    (["--controllers", "sb3:missing.zip"], "no file missing.zip"),
    (["--controllers", "torch:missing.pt"], "needs missing.pt"),
    (["--resume"], "--resume: no"),
])
def test_benchmark_user_errors_are_one_line_naming_the_flag(capsys, tmp_path, plugins, flags, expected):
    argv = ["benchmark", *FAST, "--controllers", "pd", "--out", str(tmp_path / "out"), *flags]
    _one_line_error(capsys, argv, expected)
    assert not (tmp_path / "out" / "results.jsonl").exists()  # nothing ran


def test_a_bad_torch_sidecar_and_bad_json_name_the_file(capsys, tmp_path):
    (tmp_path / "p.pt").write_bytes(b"")
    (tmp_path / "p.json").write_text(json.dumps({"env": {}, "history": 4}))
    _one_line_error(capsys, ["benchmark", *FAST, "--controllers", f"torch:{tmp_path / 'p.pt'}", "--out",
                             str(tmp_path / "o")], "'obs_dim' must be an integer from 1 to 10000")
    (tmp_path / "p.json").write_text("{not json")
    _one_line_error(capsys, ["benchmark", *FAST, "--controllers", f"torch:{tmp_path / 'p.pt'}", "--out",
                             str(tmp_path / "o")], f"{tmp_path / 'p.json'}: not a readable JSON file")


def test_an_unwritable_out_is_found_before_any_episode(capsys, tmp_path):
    (tmp_path / "file").write_text("a file where the folder would be")
    _one_line_error(capsys, ["benchmark", *FAST, "--controllers", "pd", "--out", str(tmp_path / "file" / "x")],
                    "--out")
    _one_line_error(capsys, ["reproduce", "--out", str(tmp_path / "file" / "x")], "--out")


@pytest.mark.parametrize("flags, expected", [
    (["--envs", "0"], "--envs must be at least 1"),
    (["--episodes", "0"], "--episodes must be at least 1"),
    (["--scenario", "atlantis"], "--scenario: unknown"),
    (["--controller", "mpc"], "--controller must be one of"),
    (["--decision-dt", "0"], "--decision-dt must be a finite number"),
    (["--action-noise", "nan"], "--action-noise"),
    (["--dataset-id", ""], "--dataset-id ''"),
    (["--dataset-id", "../../escaped-v0"], "--dataset-id '../../escaped-v0'"),
    (["--dataset-id", "/abs/olute-v0"], "--dataset-id '/abs/olute-v0'"),
    (["--dataset-id", "no_version"], "--dataset-id 'no_version'"),
])
def test_dataset_user_errors_are_one_line_before_collection(capsys, tmp_path, monkeypatch, flags, expected):
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "datasets"))
    _one_line_error(capsys, ["dataset", "--npz", str(tmp_path / "d.npz"), *flags], expected)
    assert not (tmp_path / "d.npz").exists() and not (tmp_path / "escaped-v0").exists()


def test_dataset_refuses_an_existing_id_unless_overwrite_and_prints_the_exact_files(capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "datasets"))
    argv = ["dataset", "--episodes", "1", "--seconds", "4", "--reference-episodes", "1", "--envs", "1",
            "--dataset-id", "mf/tiny-v0", "--npz", str(tmp_path / "d")]
    assert cli(argv) == 0
    out = capsys.readouterr().out
    assert f"wrote {tmp_path / 'd.npz'}\n" in out and (tmp_path / "d.npz").exists()
    assert str(tmp_path / "datasets" / "mf" / "tiny-v0") in out
    _one_line_error(capsys, argv, "exists")
    assert cli(argv + ["--overwrite"]) == 0


def test_ctrl_c_keeps_finished_cells_and_resume_gives_the_uninterrupted_records(capsys, tmp_path, monkeypatch):
    argv = ["benchmark", "--scenarios", "nominal,rtk", "--seeds", "2", "--seconds", "10", "--quiet",
            "--controllers", "pd,eso_dsc"]
    assert cli(argv + ["--out", str(tmp_path / "whole")]) == 0
    whole = json.loads((tmp_path / "whole" / "results.json").read_text())["records"]
    capsys.readouterr()

    real, calls = run_module.run_cell, []

    def interrupted(cell, config):
        calls.append(cell)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(cell, config)

    monkeypatch.setattr(run_module, "run_cell", interrupted)
    out = tmp_path / "part"
    assert cli(argv + ["--out", str(out)]) == 130
    assert "--resume" in capsys.readouterr().err
    assert len((out / "results.jsonl").read_text().splitlines()) == 1 + 2  # the fingerprint, two finished cells
    assert not (out / "results.json").exists()
    monkeypatch.setattr(run_module, "run_cell", real)
    assert cli(argv + ["--out", str(out), "--resume"]) == 0
    assert json.loads((out / "results.json").read_text())["records"] == whole
    # a resume with other settings is refused, naming what differs
    _one_line_error(capsys, ["benchmark", "--scenarios", "nominal,rtk", "--seeds", "3", "--seconds", "10",
                             "--quiet", "--controllers", "pd,eso_dsc", "--out", str(out), "--resume"], "seeds")


def test_a_fresh_run_replaces_every_output_of_the_last_one(tmp_path):
    out = tmp_path / "o"
    assert cli(["benchmark", *FAST, "--controllers", "pd", "--out", str(out)]) == 0
    assert (out / "tracks.png").exists()
    stale = out / "heatmap_rms.png"
    os.utime(stale, (0, 0))
    assert cli(["benchmark", *FAST, "--controllers", "pd", "--seed-start", "20000", "--out", str(out)]) == 0
    assert stale.stat().st_mtime > 0 and not list(out.glob(".writing-*"))


def test_a_controller_failing_mid_run_keeps_the_finished_cells(capsys, tmp_path, monkeypatch):
    real, calls = run_module.run_cell, []

    def failing(cell, config):
        calls.append(cell)
        if len(calls) == 2:
            raise RuntimeError("a controller failed on the last scenario")
        return real(cell, config)

    monkeypatch.setattr(run_module, "run_cell", failing)
    out = tmp_path / "o"
    with pytest.raises(RuntimeError, match="last scenario"):  # a bug keeps its traceback ...
        cli(["benchmark", *FAST, "--controllers", "pd", "--out", str(out)])
    assert "--resume" in capsys.readouterr().err  # ... after saying where the finished work is
    assert len((out / "results.jsonl").read_text().splitlines()) == 2


def test_warmup_compiles_every_registered_controller_and_the_runner(capsys):
    from marine_formation.cli import main
    from marine_formation.control import CONTROLLERS

    assert main(["warmup"]) == 0
    out = capsys.readouterr().out
    assert all(f"residual over {name}:" in out for name in CONTROLLERS) and "force:" in out and "runner" in out
