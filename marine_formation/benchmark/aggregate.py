"""Aggregate scores across scenarios and training seeds, as RL benchmarks report them (Agarwal et al. 2021,
"Deep RL at the edge of the statistical precipice"; the ``rliable`` library).

The normalised score of one episode is the reference controller's late formation RMS on the same scenario
and seed over the controller's own:

    score = formation_rms_settled(reference) / formation_rms_settled(controller)

1 is the reference (``eso_dsc_robust``), 2 half its error, 0.5 twice its error, and it falls to 0 as the error
grows (zero thrust scores about 1e-3 on ``nominal``: the formation drifts hundreds of metres); an episode
without a finite late RMS scores 0. A ratio, unlike a score normalised between zero thrust and the reference,
stays sensitive near the reference, where controllers differ (a clone with 1.8x the expert's error scores
0.56, not 0.92).

A *family* is the controllers whose names differ only in a ``_sN`` suffix (one per training seed:
``generalist_s0``, ``generalist_s1``, ...); its runs on a scenario are every (training seed, evaluation seed)
pair. Across scenarios: the interquartile mean (IQM) of all runs of all scenarios, the median and the mean of
the per-scenario mean scores, each with a stratified-bootstrap 95 % interval (runs resampled within each scenario, as rliable's
``StratifiedBootstrap``); the probability of improvement over the reference (per scenario the chance that a
run of the family scores above a run of the reference, Mann-Whitney, averaged over scenarios; its interval
from resampling both independently per scenario); and performance profiles (the fraction of runs scoring above
each threshold tau). ``tests/test_aggregate.py`` checks every statistic against rliable's own.
"""

from __future__ import annotations

import math
import re

import numpy as np

from ..extras import require
from .escape import md_code, md_text

METRIC = "formation_rms_settled"
TAUS = np.round(np.geomspace(0.1, 10.0, 41), 6)  # the profiles' thresholds: a tenth to ten times the reference
_SEED_SUFFIX = re.compile(r"^(.*)_s\d+$")


def interval(values, level: float = 0.95) -> tuple[float, float, int]:
    """``(mean, half-width, n)`` of the Student-t interval of the finite ``values`` (half-width NaN for n < 2)."""
    stats = require("scipy.stats", "benchmark", "confidence intervals")
    x = np.asarray(values, dtype=np.float64)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return math.nan, math.nan, 0
    if x.size < 2:
        return float(x.mean()), math.nan, 1
    half = float(stats.t.ppf(0.5 + level / 2, x.size - 1) * x.std(ddof=1) / math.sqrt(x.size))
    return float(x.mean()), half, int(x.size)


def family_of(name: str) -> str:
    """``generalist_s2`` -> ``generalist``; a name without a seed suffix is its own family."""
    m = _SEED_SUFFIX.match(name)
    return m.group(1) if m else name


def normalised_scores(records: list[dict], reference: str) -> dict[str, dict[str, np.ndarray]]:
    """``{family: {scenario: scores (runs,)}}``, each score paired with the reference's record of the same
    scenario and seed; runs ordered by (controller, seed). Scenarios where the reference did not run are left out."""
    ref = {(r["scenario"], r["seed"]): r[METRIC] for r in records if r["controller"] == reference}
    out: dict[str, dict[str, list]] = {}
    for r in sorted(records, key=lambda r: (r["controller"], r["seed"])):
        key = (r["scenario"], r["seed"])
        if key not in ref:
            continue
        mine, theirs = float(r[METRIC]), float(ref[key])
        score = theirs / mine if math.isfinite(mine) and mine > 0 and math.isfinite(theirs) else 0.0
        if r["controller"] == reference:
            score = 1.0
        out.setdefault(family_of(r["controller"]), {}).setdefault(r["scenario"], []).append(score)
    return {f: {s: np.asarray(v, dtype=np.float64) for s, v in per.items()} for f, per in out.items()}


def as_matrix(per_scenario: dict[str, np.ndarray], scenarios: list[str]) -> np.ndarray:
    """``(runs, scenarios)``: rliable's layout; every scenario must have the same number of runs."""
    counts = {s: len(per_scenario[s]) for s in scenarios}
    if len(set(counts.values())) != 1:
        raise ValueError(f"a family needs the same number of runs on every scenario, got {counts}")
    return np.stack([per_scenario[s] for s in scenarios], axis=1)


# ------------------------------------------------------------------------------------------ the statistics
def _iqm_each(samples: np.ndarray) -> np.ndarray:
    """The IQM of each resample of ``samples (reps, runs, scenarios)``."""
    x = np.sort(samples.reshape(len(samples), -1), axis=1)
    cut = int(0.25 * x.shape[1])
    return x[:, cut:x.shape[1] - cut].mean(axis=1)


def iqm(scores: np.ndarray) -> float:
    """Interquartile mean of all entries (scipy's ``trim_mean(x, 0.25, axis=None)``)."""
    return float(_iqm_each(np.asarray(scores, dtype=np.float64).reshape(1, -1))[0])


# point estimate of (runs, scenarios), and the same of each resample (reps, runs, scenarios); the median and mean
# are of the per-scenario mean scores, as rliable's aggregate_median and aggregate_mean
AGGREGATES = {
    "iqm": (iqm, _iqm_each),
    "median": (lambda x: float(np.median(x.mean(axis=0))), lambda s: np.median(s.mean(axis=1), axis=1)),
    "mean": (lambda x: float(np.mean(x.mean(axis=0))), lambda s: s.mean(axis=(1, 2))),
}


def probability_of_improvement(x: np.ndarray, y: np.ndarray) -> float:
    """P(a run of X scores above a run of Y), ties counted half, per scenario (columns), averaged over them."""
    x, y = np.asarray(x, np.float64), np.asarray(y, np.float64)
    per_task = [np.mean((x[:, None, j] > y[None, :, j]) + 0.5 * (x[:, None, j] == y[None, :, j]))
                for j in range(x.shape[1])]
    return float(np.mean(per_task))


def _resample(scores: np.ndarray, reps: int, rng: np.random.Generator) -> np.ndarray:
    """``(reps, runs, scenarios)``: each entry a run drawn with replacement from its own scenario's runs."""
    runs, tasks = scores.shape
    idx = rng.integers(0, runs, size=(reps, runs, tasks))
    return scores[idx, np.arange(tasks)[None, None, :]]


def stratified_interval(scores: np.ndarray, statistic: str, reps: int = 10_000, level: float = 0.95,
                        seed: int = 0) -> tuple[float, float, float]:
    """``(point, low, high)`` of an aggregate (``"iqm"``, ``"median"``, ``"mean"``) of ``scores (runs,
    scenarios)`` with its stratified-bootstrap percentile interval."""
    point, of_rows = AGGREGATES[statistic]
    rng = np.random.default_rng(seed)
    values = []
    for chunk in np.array_split(np.arange(reps), max(1, reps // 2000)):
        values.append(of_rows(_resample(scores, len(chunk), rng)))
    lo, hi = np.percentile(np.concatenate(values), [50 * (1 - level), 50 * (1 + level)])
    return point(scores), float(lo), float(hi)


def improvement_interval(x: np.ndarray, y: np.ndarray, reps: int = 2_000, level: float = 0.95,
                         seed: int = 0) -> tuple[float, float, float]:
    """``(point, low, high)`` of :func:`probability_of_improvement` with X and Y resampled independently within
    each scenario (rliable's ``StratifiedIndependentBootstrap``)."""
    rng = np.random.default_rng(seed)
    xs, ys = _resample(x, reps, rng), _resample(y, reps, rng)
    # per replicate and scenario: the share of pairs with x > y (ties half)
    gt = (xs[:, :, None, :] > ys[:, None, :, :]).mean(axis=(1, 2))
    eq = (xs[:, :, None, :] == ys[:, None, :, :]).mean(axis=(1, 2))
    values = (gt + 0.5 * eq).mean(axis=1)
    lo, hi = np.percentile(values, [50 * (1 - level), 50 * (1 + level)])
    return probability_of_improvement(x, y), float(lo), float(hi)


def performance_profile(scores: np.ndarray, taus: np.ndarray = TAUS, reps: int = 2_000, level: float = 0.95,
                        seed: int = 0) -> dict[str, np.ndarray]:
    """The fraction of all runs scoring above each ``tau`` (rliable's score distribution), with a
    stratified-bootstrap interval per threshold: ``{"tau", "fraction", "low", "high"}``."""
    taus = np.asarray(taus, dtype=np.float64)
    fraction = (scores.reshape(-1)[None, :] > taus[:, None]).mean(axis=1)
    samples = _resample(scores, reps, np.random.default_rng(seed)).reshape(reps, -1)
    boot = (samples[:, None, :] > taus[None, :, None]).mean(axis=2)
    lo, hi = np.percentile(boot, [50 * (1 - level), 50 * (1 + level)], axis=0)
    return {"tau": taus, "fraction": fraction, "low": lo, "high": hi}


def paired_families(records: list[dict], reference: str, metrics=(METRIC, "effort")) -> list[dict]:
    """Per family and scenario, each metric's change against the reference, paired by evaluation seed: the
    family's mean over its training seeds on that seed minus the reference's, as a fraction of the reference's
    mean, with its 95 % Student-t interval over the seeds (``(mean, half-width, n)``)."""

    by = {}
    for r in records:
        by.setdefault((family_of(r["controller"]), r["scenario"]), {}).setdefault(r["seed"], []).append(r)
    rows = []
    ref_family = family_of(reference)
    for (family, scenario), seeds in by.items():
        if family == ref_family or (ref_family, scenario) not in by:
            continue
        ref = {s: rs[0] for s, rs in by[(ref_family, scenario)].items()}
        common = sorted(set(seeds) & set(ref))
        row = {"family": family, "scenario": scenario, "training_seeds": len(seeds[common[0]]), "seeds": len(common)}
        for m in metrics:
            mine = np.array([np.mean([r[m] for r in seeds[s]]) for s in common])
            theirs = np.array([ref[s][m] for s in common])
            scale = float(np.mean(theirs))
            d, h, n = interval(mine - theirs)
            relative = scale != 0.0  # a reference mean of 0 (no saturation at all) has no relative change
            row[m] = {"mean": float(np.mean(mine)), "reference": scale, "change": d / scale if relative else math.nan,
                      "half_width": h / scale if relative else math.nan, "n": n}
        rows.append(row)
    return rows


# ------------------------------------------------------------------------------------------------- report
def aggregate(records: list[dict], reference: str | None, reps: int = 10_000) -> dict | None:
    """Per family: its per-scenario IQM score, and across scenarios the IQM, median and mean with intervals,
    the probability of improvement over the reference and the performance profile. None without a reference.
    Only scenarios where every family ran enter (the comparison is over one set of tasks)."""
    if reference is None:
        return None
    scores = normalised_scores(records, reference)
    if not scores:
        return None
    scenarios = sorted(set.intersection(*(set(per) for per in scores.values())),
                       key=lambda s: next(k for k, r in enumerate(records) if r["scenario"] == s))
    ref_family = family_of(reference)
    ref = as_matrix(scores[ref_family], scenarios)
    families = {}
    for family, per in scores.items():
        m = as_matrix(per, scenarios)
        entry = {"runs_per_scenario": int(m.shape[0]),
                 "per_scenario_iqm": {s: iqm(m[:, j]) for j, s in enumerate(scenarios)}}
        for stat in AGGREGATES:
            entry[stat] = dict(zip(("point", "low", "high"), stratified_interval(m, stat, reps)))
        entry["probability_of_improvement"] = dict(zip(("point", "low", "high"), improvement_interval(m, ref)))
        profile = performance_profile(m)
        entry["profile"] = {k: v.tolist() for k, v in profile.items()}
        families[family] = entry
    return {"reference": reference, "score": f"{METRIC}({reference}) / {METRIC}(controller), paired by seed",
            "scenarios": scenarios, "bootstrap_reps": reps, "families": families,
            "paired": [row for row in paired_families(records, reference) if row["training_seeds"] > 1]}


def markdown(agg: dict) -> str:
    """The aggregate section of ``summary.md``."""
    scen = agg["scenarios"]
    lines = ["## Aggregate scores", "",
             f"Normalised score = late formation RMS of {md_code(agg['reference'])} / the controller's, paired by seed "
             "(1 = the reference, 2 = half its error, 0 = unbounded error). A family is a policy's training seeds "
             "(names differing in `_sN`); its runs are every training seed x evaluation seed. IQM over all runs, "
             "the median and mean of the per-scenario means over the "
             f"{len(scen)} scenarios with stratified-bootstrap 95 % intervals ({agg['bootstrap_reps']} "
             "resamples); P(improvement): the chance that a run of the family scores above a run of the "
             "reference, per scenario, averaged (rliable's definitions).", "",
             "| family | runs / scenario | IQM | median | mean | P(improvement over reference) |",
             "|---|---|---|---|---|---|"]

    def ci(d):
        return f"{d['point']:.3g} [{d['low']:.3g}, {d['high']:.3g}]"

    for family, e in agg["families"].items():
        lines.append(f"| {md_text(family)} | {e['runs_per_scenario']} | {ci(e['iqm'])} | {ci(e['median'])} | {ci(e['mean'])} "
                     f"| {ci(e['probability_of_improvement'])} |")
    lines += ["", "Per-scenario IQM of the normalised score:", "",
              "| family | " + " | ".join(md_text(s) for s in scen) + " |", "|---|" + "---|" * len(scen)]
    for family, e in agg["families"].items():
        lines.append(f"| {md_text(family)} | " + " | ".join(f"{e['per_scenario_iqm'][s]:.3g}" for s in scen) + " |")
    if agg.get("paired"):
        lines += ["", "Families of several training seeds against the reference, paired by evaluation seed (the "
                  "family's mean over its training seeds on each seed; change as a fraction of the reference's mean, "
                  "95 % Student-t interval over the seeds):", "",
                  "| family | scenario | late RMS [m] | reference [m] | change | effort change |", "|---|---|---|---|---|---|"]
        for row in agg["paired"]:
            rms, eff = row[METRIC], row["effort"]
            lines.append(f"| {md_text(row['family'])} ({row['training_seeds']} seeds) | {md_text(row['scenario'])} | "
                         f"{rms['mean']:.3g} | "
                         f"{rms['reference']:.3g} | {100 * rms['change']:+.1f} ± {100 * rms['half_width']:.1f} % | "
                         f"{100 * eff['change']:+.1f} ± {100 * eff['half_width']:.1f} % |")
    return "\n".join(lines) + "\n"

