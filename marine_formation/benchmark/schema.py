"""What a benchmark's files must hold, checked where they are read back: ``results.json`` (``marine-formation
report DIR`` redraws a run from it alone, so a shared or downloaded run is untrusted input) and the journal's
lines (``--resume``). A file that fails a check is a ``ValueError`` naming the file, the field and what is
allowed, raised before anything is drawn or run; the strings that pass are still escaped wherever they reach
HTML, Markdown or matplotlib (:mod:`.html`, :mod:`.report`, :mod:`.figures`)."""

from __future__ import annotations

import binascii
import math
from numbers import Integral, Real

from .._checks import short
from .series import SERIES, unpack

TEXT_LIMIT = 1_000_000  # characters of one string field: far above any command line a run records
METRIC_LIMIT = 1e15


def _is_int(x) -> bool:
    return isinstance(x, Integral) and not isinstance(x, bool)


def _is_number(x) -> bool:
    return isinstance(x, Real) and not isinstance(x, bool)


def _text(x) -> bool:
    return isinstance(x, str) and len(x) <= TEXT_LIMIT


def _fail(where: str, field: str, value, allowed: str):
    raise ValueError(f"{where}: {field} must be {allowed}, got {short(value)}")


# header fields: (name, check, what is allowed, required)
HEADER = (
    ("command", _text, "a string", True),
    ("machine", _text, "a string", True),
    ("workers", _text, "a string", True),
    ("seeds", lambda x: _is_int(x) and x >= 1, "an integer >= 1", True),
    ("seed_start", lambda x: _is_int(x) and x >= 0, "an integer >= 0", True),
    ("seconds", lambda x: _is_number(x) and math.isfinite(x) and x > 0, "a finite number > 0", True),
    ("decision_dt", lambda x: _is_number(x) and math.isfinite(x) and x > 0, "a finite number > 0", True),
    ("wall_s", lambda x: _is_number(x) and math.isfinite(x) and x >= 0, "a finite number >= 0", True),
    ("title", _text, "a string", False),
    ("date", _text, "a string", False),
    ("reference", lambda x: x is None or _text(x), "a string or null", False),
    ("versions", lambda x: isinstance(x, dict) and all(_text(k) and _text(v) for k, v in x.items()),
     "an object of strings", False),
    ("env_options", lambda x: isinstance(x, dict), "an object", False),
    ("controller_wall_s", lambda x: isinstance(x, dict) and all(_text(k) and _is_number(v) for k, v in x.items()),
     "an object of numbers", False),
    ("solve_times", lambda x: isinstance(x, dict) and all(
        _text(k) and isinstance(v, dict) and all(_is_number(v.get(s)) for s in ("mean", "median", "p95"))
        and _is_int(v.get("solves")) for k, v in x.items()), "an object of {mean, median, p95, solves}", False),
)


def check_header(header, where: str) -> dict:
    if not isinstance(header, dict):
        _fail(where, "header", header, "an object")
    for name, ok, allowed, required in HEADER:
        if name not in header:
            if required:
                raise ValueError(f"{where}: header.{name} is missing")
            continue
        if not ok(header[name]):
            _fail(where, f"header.{name}", header[name], allowed)
    return header


def check_record(record, where: str, fields: tuple[str, ...]) -> dict:
    """One record (:data:`.run.RECORD_FIELDS`): names are strings, seed and counts integers, metrics numbers
    (NaN and inf allowed: an episode without a settled sample has none)."""
    if not isinstance(record, dict):
        _fail(where, "a record", record, "an object")
    missing = [f for f in fields if f not in record]
    if missing:
        raise ValueError(f"{where}: a record lacks {missing}")
    from ..hazards.world import HAZARD_METRICS  # a hazard scenario's records carry these too

    for name in tuple(fields) + tuple(f for f in HAZARD_METRICS if f in record):
        value = record[name]
        if name in ("scenario", "controller"):
            ok, allowed = _text(value) and value != "", "a non-empty string"
        elif name in ("scenario_version", "seed", "solver_failures"):
            ok, allowed = _is_int(value) and value >= 0, "an integer >= 0"
        elif name == "terminated":
            ok, allowed = isinstance(value, bool), "true or false"
        else:  # a metric: bounded far above what an env can report (errors <= 1e5 m, returns <= 6e10)
            ok, allowed = _is_number(value) and (not math.isfinite(value) or abs(value) <= METRIC_LIMIT), \
                f"a number of magnitude <= {METRIC_LIMIT:.0e}, NaN or inf"
        if not ok:
            _fail(where, f"record field {name!r}", value, allowed)
    return record


def check_grid(records: list[dict], header: dict, where: str) -> None:
    """The records of a run: every scenario x controller x seed of ``header``'s range once, one version a
    scenario (what the summaries and the paired aggregates assume)."""
    seeds = set(range(header["seed_start"], header["seed_start"] + header["seeds"]))
    scenarios = list(dict.fromkeys(r["scenario"] for r in records))
    controllers = list(dict.fromkeys(r["controller"] for r in records))
    cells = [(r["scenario"], r["controller"], r["seed"]) for r in records]
    expected = {(s, c, k) for s in scenarios for c in controllers for k in seeds}
    if len(set(cells)) != len(cells) or set(cells) != expected:
        raise ValueError(f"{where}: the records must hold each of {len(scenarios)} scenarios x {len(controllers)} "
                         f"controllers x seeds {header['seed_start']}..{header['seed_start'] + header['seeds'] - 1} "
                         f"once, got {len(cells)} records ({len(set(cells) & expected)} of the {len(expected)} cells)")
    versions = {s: {r["scenario_version"] for r in records if r["scenario"] == s} for s in scenarios}
    mixed = {s: sorted(v) for s, v in versions.items() if len(v) > 1}
    if mixed:
        raise ValueError(f"{where}: a scenario must have one version in a run, got {short(mixed, 200)}")


def check_results(doc, where: str, fields: tuple[str, ...]) -> tuple[dict, list[dict], dict, dict]:
    """``(header, records, series, tracks)`` of a loaded ``results.json``, each checked."""
    if not isinstance(doc, dict) or "header" not in doc or "records" not in doc:
        raise ValueError(f"{where} is not a benchmark's results.json (it needs 'header' and 'records')")
    header = check_header(doc["header"], where)
    if not isinstance(doc["records"], list) or not doc["records"]:
        _fail(where, "records", doc["records"], "a non-empty list")
    records = [check_record(r, where, fields) for r in doc["records"]]
    check_grid(records, header, where)
    for key in ("series", "tracks"):
        section = doc.get(key)
        if section is None:
            continue
        if not isinstance(section, dict) or not isinstance(section.get("episodes"), list):
            _fail(where, key, section, "null or an object with a list of episodes")
        for name, low in (("dt", 0.0), ("settle_after", -1.0)):
            value = section.get(name)
            if not (_is_number(value) and math.isfinite(value) and value > low):
                _fail(where, f"{key}.{name}", value, "a finite number " + ("> 0" if low == 0.0 else ">= 0"))
        for e in section["episodes"]:
            if not isinstance(e, dict) or not (_text(e.get("scenario")) and _text(e.get("controller"))):
                _fail(where, f"a {key} episode", e, "an object naming its scenario and controller")
            if key == "series" and not (_is_int(e.get("seed")) and all(isinstance(e.get(n), str) for n in SERIES)):
                _fail(where, "a series episode", {k: e.get(k) for k in ("seed",) + SERIES},
                      f"an object with an integer seed and each of {list(SERIES)} encoded")
            if key == "tracks" and not (isinstance(e.get("shape"), list) and len(e["shape"]) == 3
                                        and all(_is_int(n) and n >= 1 for n in e["shape"]) and e["shape"][2] == 2):
                _fail(where, "a track's shape", e.get("shape"), "[steps + 1, vessels, 2]")
        if key == "tracks" and not _is_int(section.get("seed")):
            _fail(where, "tracks.seed", section.get("seed"), "an integer")
    try:
        series, tracks = unpack(doc)
    except (KeyError, TypeError, ValueError, binascii.Error) as exc:
        raise ValueError(f"{where}: its series or tracks cannot be decoded ({type(exc).__name__}: "
                         f"{short(str(exc), 120)})") from None
    lengths: dict[str, set] = {}
    for (scenario, _, _), values in series.items():
        lengths.setdefault(scenario, set()).update(len(v) for v in values.values())
    uneven = {s: sorted(n) for s, n in lengths.items() if len(n) > 1}
    if uneven:
        raise ValueError(f"{where}: the series of a scenario must have one length, got {short(uneven, 200)}")
    return header, records, series, tracks


#: A scene's bounds: instants, vessels or ships per instant, obstacles and outline points (far above a run's).
SCENE_LIMITS = {"instants": 10_000, "bodies": 1_000, "obstacles": 1_000, "points": 10_000}


def _points(value, depth: int) -> bool:
    """A nested list of ``depth`` levels whose innermost lists are ``[north, east]`` finite numbers."""
    if depth == 0:
        return (isinstance(value, list) and len(value) == 2 and all(_is_number(x) and math.isfinite(x)
                                                                     for x in value))
    return isinstance(value, list) and len(value) <= SCENE_LIMITS["points"] and all(_points(v, depth - 1)
                                                                                      for v in value)


def check_scenes(scenes, where: str) -> dict:
    """``{scenario: {controller: {"vessels": [[[n, e], ...], ...], "ships": ..., "obstacles": [[[n, e], ...]]}}}``
    (:meth:`.series.Recorder.scene`), or None / absent: every position a finite pair, every list bounded."""
    if scenes is None:
        return {}
    if not isinstance(scenes, dict):
        _fail(where, "scenes", scenes, "null or an object of scenario -> controller -> scene")
    for scenario, per in scenes.items():
        if not isinstance(per, dict):
            _fail(where, f"scenes.{scenario}", per, "an object of controller -> scene")
        for controller, scene in per.items():
            ok = (isinstance(scene, dict) and set(scene) == {"vessels", "ships", "obstacles"}
                  and all(isinstance(scene[k], list) and len(scene[k]) <= SCENE_LIMITS["instants"]
                          and _points(scene[k], 2) for k in ("vessels", "ships"))
                  and isinstance(scene["obstacles"], list) and len(scene["obstacles"]) <= SCENE_LIMITS["obstacles"]
                  and _points(scene["obstacles"], 2))
            if not ok:
                _fail(where, f"scenes.{scenario}.{controller}", scene, "an object of 'vessels' and 'ships' "
                      "(instants of [north, east] pairs) and 'obstacles' (outlines of [north, east] pairs)")
    return scenes


def check_journal_entry(entry, where: str, cells: set, names: set, fields: tuple[str, ...]) -> None:
    """One finished cell of the journal: a cell of this run, whose records are this run's controllers on it."""
    if not isinstance(entry, dict) or not isinstance(entry.get("cell"), list) or len(entry["cell"]) != 2:
        _fail(where, "the line", entry, "an object with 'cell': [scenario, seed] and 'result'")
    scenario, seed = entry["cell"]
    if not (isinstance(scenario, str) and _is_int(seed)) or (scenario, seed) not in cells:
        _fail(where, "'cell'", entry["cell"], "one of this run's [scenario, seed] cells")
    res = entry.get("result")
    if not isinstance(res, dict) or not isinstance(res.get("records"), list):
        _fail(where, "'result'", res, "an object with a list of 'records'")
    for r in res["records"]:
        check_record(r, where, fields)
        if (r["scenario"], r["seed"]) != (scenario, seed) or r["controller"] not in names:
            _fail(where, "a record", {k: r[k] for k in ("scenario", "seed", "controller")},
                  f"a record of cell {[scenario, seed]} by one of {sorted(names)}")
    if sorted(r["controller"] for r in res["records"]) != sorted(names):
        _fail(where, "'records'", [r["controller"] for r in res["records"]], f"one record per controller "
              f"{sorted(names)}")
    for key in ("tracks", "series", "solve_times", "wall_s"):
        if not isinstance(res.get(key), dict):
            _fail(where, f"'result.{key}'", res.get(key), "an object")
    if res.get("scenes") is not None:
        check_scenes({scenario: res["scenes"]}, where)
    for name, seconds in res["wall_s"].items():
        if not _is_number(seconds):
            _fail(where, f"'result.wall_s.{name}'", seconds, "a number")
    for name, times in res["solve_times"].items():
        if not isinstance(times, list) or not all(_is_number(t) for t in times):
            _fail(where, f"'result.solve_times.{name}'", times, "a list of numbers")
