"""The benchmark's outputs: per-record tables, summaries with 95 % confidence intervals and paired
differences, and figures.

Intervals are Student-t intervals of the mean over seeds (``scipy.stats``, the ``benchmark`` extra); a
paired difference is the mean over seeds of ``metric(controller) - metric(reference)`` with its own
Student-t interval, so the variation that seeds share (starts, loads) cancels.
"""

from __future__ import annotations

import csv
import json
import math
import os
import platform
from pathlib import Path

import numpy as np

from ..defaults import ENV_ID
from .aggregate import aggregate, interval
from .escape import md_code, md_text
from .aggregate import markdown as aggregate_markdown
from .figures import FIGURES, draw
from .run import HAZARD_FIELDS, RECORD_FIELDS
from .schema import check_results, check_scenes
from .series import pack

REPORT = "report.html"

SUMMARY_METRICS = ("formation_rms_settled", "formation_rms_lf_settled", "formation_max_settled", "heading_rms",
                   "settling_time", "effort",
                   "saturation", "collisions", "near_misses", "min_separation", "return")
TABLE = (("formation_rms_settled", "formation RMS settled [m]", ".3g"),
         ("formation_rms_lf_settled", "low-frequency RMS settled [m]", ".3g"),
         ("formation_max_settled", "max settled [m]", ".3g"), ("heading_rms", "heading RMS [rad]", ".2g"), ("settling_time", "settling [s]", ".0f"),
         ("effort", "effort", ".3f"), ("saturation", "saturation", ".2f"))


def summarize(records: list[dict], reference: str | None) -> list[dict]:
    """One row per (scenario, controller): mean, half-width and n of each metric; with a reference, the
    paired difference ``metric - metric(reference)`` over the seeds both ran."""
    rows = []
    keys = list(dict.fromkeys((r["scenario"], r["controller"]) for r in records))
    for scenario, controller in keys:
        mine = {r["seed"]: r for r in records if r["scenario"] == scenario and r["controller"] == controller}
        ref = {r["seed"]: r for r in records if r["scenario"] == scenario and r["controller"] == reference}
        clearances = [r["min_separation"] for r in mine.values() if np.isfinite(r["min_separation"])]
        row = {"scenario": scenario, "scenario_version": next(iter(mine.values()))["scenario_version"],
               "controller": controller, "seeds": len(mine),
               "terminated": int(sum(r["terminated"] for r in mine.values())),
               "collisions_total": int(sum(r["collisions"] for r in mine.values())),
               "solver_failures": int(sum(r.get("solver_failures", 0) for r in mine.values())),
               "min_clearance": float(min(clearances)) if clearances else math.nan}
        for m in SUMMARY_METRICS:
            row[m] = interval([r[m] for r in mine.values()])
            if reference is not None and ref and controller != reference:
                common = sorted(set(mine) & set(ref))
                row[f"{m}_diff"] = interval([mine[s][m] - ref[s][m] for s in common])
        safety = [r for r in mine.values() if "groundings" in r]
        if safety:  # a hazard scenario: its safety columns
            row["hazard_ends"] = int(sum(r["groundings"] > 0 or r["ship_collisions"] > 0 for r in safety))
            for key in ("min_obstacle_clearance", "min_ship_clearance", "min_cpa"):
                values = [r[key] for r in safety if np.isfinite(r[key])]
                row[key] = float(min(values)) if values else math.nan
            row["domain_violations"] = interval([r["domain_violations"] for r in safety])
            ended = sum(r["encounters"] for r in safety)
            row["encounters_total"] = int(ended)
            row["colregs_compliance"] = (sum(r["colregs_compliance"] * r["encounters"] for r in safety
                                             if r["encounters"] > 0) / ended) if ended else math.nan
        rows.append(row)
    return rows


def safety_markdown(rows: list[dict]) -> list[str]:
    """The hazard scenarios' safety table (none without one): episodes ended by a grounding or a ship collision,
    the smallest clearances and closest approach over seeds, the domain steps, the encounters' COLREGs
    compliance pooled over seeds (docs/hazards.md)."""
    rows = [r for r in rows if "hazard_ends" in r]
    if not rows:
        return []
    g = lambda x: "-" if not math.isfinite(x) else f"{x:.3g}"
    lines = ["", "Hazards: episodes ended by a grounding or a ship collision; the smallest hull clearance to an "
             "obstacle and to a ship, and the closest approach to a ship (centres), over seeds; the steps with a ship "
             "in a vessel's Fujii domain (worst vessel); the ended encounters' COLREGs compliance, pooled.", "",
             "| scenario | controller | ended by a hazard | min obstacle clearance [m] | min ship clearance [m] | "
             "closest approach [m] | domain steps | COLREGs compliance |", "|---|---|---|---|---|---|---|---|"]
    for row in rows:
        compliance = "-" if not row["encounters_total"] else f"{row['colregs_compliance']:.2f} of {row['encounters_total']}"
        lines.append(f"| {md_text(row['scenario'])}-v{row['scenario_version']:d} | {md_text(row['controller'])} | "
                     f"{row['hazard_ends']}/{row['seeds']} | {g(row['min_obstacle_clearance'])} | "
                     f"{g(row['min_ship_clearance'])} | {g(row['min_cpa'])} | {_cell(row['domain_violations'], '.3g')} | "
                     f"{compliance} |")
    return lines


def _cell(stat, fmt: str) -> str:
    mean, half, n = stat
    if n == 0:
        return "-"
    return f"{mean:{fmt}}" if not math.isfinite(half) else f"{mean:{fmt}} ± {half:{fmt}}"


def machine() -> str:
    return (f"{platform.system()} {platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}, "
            f"{platform.processor() or 'unknown processor'}")


def versions() -> dict[str, str]:
    """The installed versions of the packages a result depends on (those installed)."""
    from importlib import metadata

    out = {}
    for name in ("marine_formation", "numpy", "numba", "gymnasium", "pettingzoo", "stable_baselines3", "torch",
                 "casadi"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    out["env"] = ENV_ID
    return out


def markdown(rows: list[dict], reference: str | None, header: dict) -> str:
    """The summary table and its header as Markdown; every string from the run escaped (:mod:`.escape`)."""
    lines = [f"# {md_text(header.get('title', 'Benchmark'))}", "", f"Command: {md_code(header['command'])}", "",
             f"Machine: {md_text(header['machine'])}. Wall time: {header['wall_s']:.0f} s "
             f"({md_text(header['workers'])}).", "",
             f"{header['seeds']:d} seeds from {header['seed_start']:d} (held out from training), {header['seconds']:g} s "
             f"episodes at a decision step of {header['decision_dt']:g} s; mean ± 95 % Student-t half-width over "
             "seeds; \"settled\" from 100 s on; collisions: decision steps with hulls in contact, summed over seeds; "
             "min clearance: the smallest hull clearance of any seed; every controller meets the same starts and "
             "loads (paired); the last column is the paired difference of the settled formation RMS.", ""]
    if header.get("controller_wall_s"):
        lines += ["Wall time per controller (all cells): " + ", ".join(
            f"{md_text(k)} {v:.0f} s" for k, v in header["controller_wall_s"].items()) + ".", ""]
    for name, s in header.get("solve_times", {}).items():
        failed = sum(row.get("solver_failures", 0) for row in rows if row["controller"] == name)
        lines += [f"{md_code(name)} solve time per step: mean {s['mean'] * 1e3:.1f} ms, median "
                  f"{s['median'] * 1e3:.1f} ms, 95th percentile {s['p95'] * 1e3:.1f} ms over {s['solves']:d} solves "
                  f"(one per vessel and decision step); {failed} did not converge (their command: the last converged "
                  "plan shifted to now, or the thrust held).", ""]
    cols = " | ".join(label for _, label, _ in TABLE)
    diff = f" | vs {md_code(reference)}: RMS difference [m]" if reference else ""
    lines += [f"| scenario | controller | {cols} | collisions | min clearance [m] | terminated{diff} |",
              "|---|---|" + "---|" * len(TABLE) + "---|---|---|" + ("---|" if reference else "")]
    for row in rows:
        cells = " | ".join(_cell(row[key], fmt) for key, _, fmt in TABLE)
        d = ""
        if reference:
            d = " | " + (_cell(row["formation_rms_settled_diff"], ".3g")
                         if "formation_rms_settled_diff" in row else "(reference)")
        lines.append(f"| {md_text(row['scenario'])}-v{row['scenario_version']:d} | {md_text(row['controller'])} | "
                     f"{cells} | {row['collisions_total']} | {row['min_clearance']:.3g} | "
                     f"{row['terminated']}/{row['seeds']}{d} |")
    lines += safety_markdown(rows)
    return "\n".join(lines) + "\n"


#: what a run writes in its folder (``results.jsonl``, the journal, is written as the cells finish)
OUTPUTS = ("results.csv", "results.json", "summary.md", "summary.json", REPORT) + FIGURES


def clear(out: Path) -> None:
    """Remove an earlier run's outputs and journal from ``out`` (a fresh run starts in a clean folder)."""
    for name in OUTPUTS + ("results.jsonl",):
        (out / name).unlink(missing_ok=True)


def write(out: Path, result: dict, rows: list[dict], reference: str | None, header: dict,
          doc: Path | None = None, append: bool = False, html: bool = False) -> list[Path]:
    """``results.csv``, ``results.json``, ``summary.md``, ``summary.json``, the figures and, with ``html``, the
    report page, in ``out``, all or none: they are written in a staging folder and moved in together (the outputs
    of an earlier run that this one does not write are removed), and ``doc`` is replaced in one move."""
    import shutil
    import tempfile

    out.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=".writing-", dir=out))
    try:
        _write(stage, result, rows, reference, header, doc, append, html)
        final = []
        for name in OUTPUTS:
            if (stage / name).exists():
                os.replace(stage / name, out / name)
                final.append(out / name)
            else:
                (out / name).unlink(missing_ok=True)
        if doc is not None:
            os.replace(stage / "doc.md", doc)
            final.insert(4, doc)
        return final
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def _write(out: Path, result: dict, rows: list[dict], reference: str | None, header: dict, doc: Path | None,
           append: bool, html: bool) -> None:
    records = result["records"]
    header = {**header, "reference": reference}
    written = [out / "results.csv", out / "results.json", out / "summary.md", out / "summary.json"]
    with open(written[0], "w", newline="") as f:
        safety = [k for k in HAZARD_FIELDS if any(k in r for r in records)]
        w = csv.DictWriter(f, fieldnames=RECORD_FIELDS + tuple(safety), restval="")
        w.writeheader()
        w.writerows(records)
    meta = result.get("meta", {})
    meta = {"dt": meta.get("dt", header["decision_dt"]), "settle_after": meta.get("settle_after", math.nan),
            "seed": header["seed_start"]}  # what the figures over time and the tracks need
    arrays = pack(result.get("series", {}), result.get("tracks", {}), meta["dt"], meta["settle_after"], meta["seed"])
    written[1].write_text(json.dumps({"header": header, "records": records, **arrays,
                                      "scenes": result.get("scenes") or None}, indent=1))
    agg = aggregate(records, reference)
    text = markdown(rows, reference, header) + ("" if agg is None else "\n" + aggregate_markdown(agg))
    written[2].write_text(text)
    as_json = [{k: (dict(zip(("mean", "half_width", "n"), v)) if isinstance(v, tuple) else v)
                for k, v in row.items()} for row in rows]
    written[3].write_text(json.dumps({"header": header, "reference": reference, "rows": as_json, "aggregate": agg},
                                     indent=1))
    if doc is not None:
        doc.parent.mkdir(parents=True, exist_ok=True)
        if append and doc.exists():  # one more section: its own heading one level down, its own command
            (out / "doc.md").write_text(doc.read_text().rstrip() + "\n\n" + "#" + text)
        else:
            (out / "doc.md").write_text(text)
    figures = draw(out, records, reference, agg, result.get("series", {}), result.get("tracks", {}), meta,
                   result.get("scenes") or {})
    if html:
        from .html import page

        (out / REPORT).write_text(page(header, records, rows, agg, reference, figures))


def load(folder: Path) -> tuple[dict, dict]:
    """A finished run's ``(result, header)`` from its ``results.json`` alone (what :func:`write` needs again),
    every field checked (:mod:`.schema`): a ``ValueError`` names what is wrong."""
    path = Path(folder) / "results.json"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no results.json (a finished `marine-formation benchmark` writes it)")
    try:
        doc = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: not a readable JSON file ({type(exc).__name__}: {exc})") from None
    header, records, series, tracks = check_results(doc, str(path), RECORD_FIELDS)
    scenes = check_scenes(doc.get("scenes"), str(path))
    meta = doc.get("series") or doc.get("tracks") or {}
    result = {"records": records, "series": series, "tracks": tracks, "scenes": scenes,
              "meta": {"dt": meta.get("dt", header["decision_dt"]), "settle_after": meta.get("settle_after")}}
    return result, header
