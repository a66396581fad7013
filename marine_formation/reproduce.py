"""The main job: the paper's Section 4 with the expert, its ablations, figures and a metrics table."""

from __future__ import annotations

import csv
import time
from pathlib import Path

import numpy as np

from .control import controller_entry, make_controller
from .control.gains import get_gains
from .frames import body_to_ned
from .metrics import fleet_summary, formation_metrics, observer_metrics
from .runner import Rollout, rollout
from .scenarios import Scenario, paper_eso_test, paper_formation_test
from .sim import Simulator

COMPARED = ("eso_dsc", "dsc_no_eso", "pd")  # the paper's controller, its ablation without the ESO, and a PD rival
COLUMNS = ("pos_rms", "pos_max", "head_rms", "head_max", "settle_time", "effort", "peak_force", "peak_moment",
           "saturated")


def run_scenario(scenario: Scenario, controller: str = "eso_dsc", gains="default", progress: bool = False,
                 record: bool = True) -> Rollout | None:
    """Roll ``controller`` out on ``scenario`` and return the recording."""
    sim = Simulator(scenario.model, n_envs=1, n_vessels=scenario.mission.n_vessels, dt=scenario.physics_dt,
                    disturbance=scenario.disturbance)
    kwargs = {} if controller_entry(controller).gains is None else {"gains": get_gains(gains)}  # ESO + DSC laws
    ctl = make_controller(controller, scenario.model, scenario.mission, **kwargs)
    return rollout(sim, ctl, scenario.mission, scenario.duration, scenario.control_dt, scenario.eta0,
                   thrust_limit=scenario.thrust_limit, record=record, progress=progress)


def _rows(scenario: Scenario, controller: str, r: Rollout) -> list[dict]:
    per = formation_metrics(r.t, r.eta, r.eta_ref, r.tau, r.tau_max, settle_after=scenario.settle_after)
    rows = [{"scenario": scenario.name, "controller": controller, "vessel": str(i + 1),
             **{k: float(per[k][i]) for k in COLUMNS}} for i in range(r.eta.shape[1])]
    rows.append({"scenario": scenario.name, "controller": controller, "vessel": "fleet",
                 **{k: fleet_summary(per)[k] for k in COLUMNS}})
    return rows


def _fmt(x: float) -> str:
    if isinstance(x, str):
        return x
    if not np.isfinite(x):
        return "inf"
    return f"{x:.3g}" if abs(x) < 1e4 else f"{x:.3e}"


def write_tables(rows: list[dict], obs_rows: list[dict], out: Path) -> tuple[Path, Path]:
    csv_path, md_path = out / "metrics.csv", out / "metrics.md"
    keys = ["scenario", "controller", "vessel", *COLUMNS]
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    units = {"pos_rms": "m", "pos_max": "m", "head_rms": "rad", "head_max": "rad", "settle_time": "s",
             "effort": "-", "peak_force": "N", "peak_moment": "N m", "saturated": "-"}
    lines = ["# Reproduction metrics", "",
             "Errors are measured after each scenario's settling window (formation test: t >= 400 s); "
             "`settle_time` is the time to stay within 1 m; `effort` is the mean of ||tau/tau_max||^2 "
             "(tau_max: the model's documented limits, not applied in the paper's scenario).", "",
             "| " + " | ".join(keys[:3] + [f"{k} [{units[k]}]" for k in COLUMNS]) + " |",
             "|" + "---|" * len(keys)]
    for row in rows:
        lines.append("| " + " | ".join(_fmt(row[k]) for k in keys) + " |")
    lines += ["", "## ESO test: observer RMS errors (t >= 200 s)", "",
              "| quantity | n | e | psi |", "|---|---|---|---|"]
    for row in obs_rows:
        lines.append(f"| {row['quantity']} | " + " | ".join(_fmt(v) for v in row["values"]) + " |")
    md_path.write_text("\n".join(lines) + "\n")
    return csv_path, md_path


def reproduce(out: str | Path = "results", gains="default", progress: bool = True) -> dict:
    """Run both of the paper's simulations; write figures and ``metrics.{md,csv}`` into ``out``."""
    from .plotting import eso_figures, formation_figures, require_matplotlib

    require_matplotlib()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    eso_s, form_s = paper_eso_test(), paper_formation_test()
    eso_r = run_scenario(eso_s, "eso_dsc", gains, progress)
    figures = eso_figures(eso_r, out)
    rows = _rows(eso_s, "eso_dsc", eso_r)
    obs = observer_metrics(eso_r.t, eso_r.eta, eso_r.estimates["eta_hat"],
                           body_to_ned(eso_r.eta[..., 2], eso_r.nu), eso_r.estimates["v_hat"], eso_r.K_true, eso_r.estimates["K_hat"],
                           after=eso_s.settle_after)
    obs_rows = [{"quantity": f"{k} ({u})", "values": obs[k][0].tolist()} for k, u in
                (("eta_err", "m, m, rad"), ("v_err", "m/s, m/s, rad/s"), ("K_err", "m/s^2, m/s^2, rad/s^2"))]
    results = {"eso_test": eso_r}
    for name in COMPARED:
        r = run_scenario(form_s, name, gains, progress)
        results[f"formation_test/{name}"] = r
        rows += _rows(form_s, name, r)
        if name == "eso_dsc":
            figures += formation_figures(r, out)
    tables = write_tables(rows, obs_rows, out)
    elapsed = time.perf_counter() - start
    return {"figures": figures, "tables": tables, "rows": rows, "observer": obs, "seconds": elapsed,
            "rollouts": results}
