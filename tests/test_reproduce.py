"""The main job writes the paper's figures and the metrics table."""

import csv

import numpy as np
import pytest

from marine_formation.cli import main
from marine_formation.metrics import formation_metrics, settling_time


def test_reproduce_writes_figures_and_tables(tmp_path, capsys):
    assert main(["reproduce", "--out", str(tmp_path), "--no-progress"]) == 0
    figures = sorted(p.name for p in tmp_path.glob("fig*.png"))
    assert figures == ["fig02_eso_path.png", "fig03_eso_positions.png", "fig04_eso_velocities.png",
                       "fig05_eso_disturbance.png", "fig06_formation_paths.png", "fig07_headings.png",
                       "fig08_surge.png", "fig09_sway.png", "fig10_yaw_rate.png"]
    rows = list(csv.DictReader(open(tmp_path / "metrics.csv")))
    fleet = {r["controller"]: r for r in rows if r["scenario"] == "formation_test" and r["vessel"] == "fleet"}
    assert set(fleet) == {"eso_dsc", "dsc_no_eso", "pd"}
    assert float(fleet["eso_dsc"]["pos_max"]) < 0.5 < float(fleet["dsc_no_eso"]["pos_max"]) * 2
    assert "| formation_test | eso_dsc | fleet |" in (tmp_path / "metrics.md").read_text()
    assert "wrote 9 figures" in capsys.readouterr().out


def test_settling_time_and_error_metrics_on_a_closed_form_signal():
    t = np.linspace(0.0, 100.0, 1001)
    err = 10.0 * np.exp(-t / 10.0)  # below 1 m from t = 10 ln 10 = 23.03 s
    assert settling_time(t, err[:, None], 1.0)[0] == pytest.approx(10 * np.log(10), abs=0.1)
    eta = np.zeros((t.size, 1, 3))
    eta[:, 0, 0] = err
    m = formation_metrics(t, eta, np.zeros_like(eta), np.ones_like(eta), np.full(3, 2.0), settle_after=50.0)
    late = err[t >= 50.0]
    assert m["pos_max"][0] == pytest.approx(late.max())
    assert m["pos_rms"][0] == pytest.approx(np.sqrt(np.mean(late**2)))
    assert m["pos_iae"][0] == pytest.approx(100.0 * (np.exp(-5) - np.exp(-10)), rel=1e-3)
    assert m["effort"][0] == pytest.approx(0.75) and m["saturated"][0] == 0.0
