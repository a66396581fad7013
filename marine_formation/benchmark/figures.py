"""The benchmark's figures, drawn from a run's records, series, tracks and scenes alone (``results.json``), sized to stay
readable at 100 % zoom from one controller to fifteen and over the whole suite.

A *column* of a figure is a family (:func:`.aggregate.family_of`): a policy's training seeds pooled, as RL
reports pool them; an analytical controller is its own family. Every figure gives a family the same colour
(the reference black) and keeps its text at :data:`MIN_FONT` points or more; the grids are small multiples of
fixed-size panels, so a bigger suite makes a bigger figure, never smaller panels or type
(``tests/test_figures.py`` checks both rules).

* ``heatmap_rms.png``: scenario x family, the late formation RMS (mean over runs), log colours, each cell
  annotated, the reference's column outlined;
* ``heatmap_score.png``: the per-scenario IQM of the normalised score (:mod:`.aggregate`), 1 = the reference;
* ``heatmap_effort.png``: mean effort, each cell annotated with the saturated share of decision steps;
* ``error_over_time.png`` and ``effort_over_time.png`` (with ``--series``): per scenario the median and
  interquartile band over runs, the settled window shaded;
* ``tracks.png``: per scenario the first seed's worst vessel in the path frame (along- and cross-track slot
  error) over the settled window: the trajectory zoomed onto the error the tables report;
* ``aggregate.png``: IQM with intervals per family and the performance profiles;
* ``hazards.png`` (hazard scenarios): per scenario the first seed's scene, north up: the obstacles, the traffic
  ships' tracks (dashed, a dot where they end) and each family's vessels' tracks.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..extras import require_matplotlib
from .aggregate import METRIC, family_of

MIN_FONT = 9.0  # pt; at DPI a point is 1.39 px
DPI = 100
PANEL = (4.2, 3.0)  # in: one small multiple (420 x 300 px)
GRID_COLUMNS = 4
FIGURES = ("heatmap_rms.png", "heatmap_score.png", "heatmap_effort.png", "error_over_time.png",
           "effort_over_time.png", "tracks.png", "aggregate.png", "hazards.png")


def _style(plt) -> dict:
    return {"text.usetex": False, "font.size": 10, "axes.titlesize": 11, "axes.labelsize": 10, "xtick.labelsize": MIN_FONT,
            "ytick.labelsize": MIN_FONT, "legend.fontsize": 10, "figure.dpi": DPI, "savefig.dpi": DPI}


def literal(name) -> str:
    """A name from the run (a controller spec, a scenario) as matplotlib text that draws exactly these characters:
    its dollar signs escaped, so ``$...$`` is never parsed as mathtext (a spec like ``m:$\\frac$`` would raise
    after the whole run). The axes' own tick labels keep their mathtext (``10^{-1}`` on a log scale)."""
    return str(name).replace("$", r"\$")


def families(names, reference: str | None) -> list[str]:
    """The families of ``names`` in order of first appearance, the reference first."""
    out = list(dict.fromkeys(family_of(n) for n in names))
    if reference in out:
        out.remove(reference)
        out.insert(0, reference)
    return out


def colours(fams: list[str], reference: str | None) -> dict[str, tuple]:
    """A family's colour in every figure: the reference black, the others tab10, then tab20's light shades."""
    from matplotlib import colormaps

    palette = list(colormaps["tab10"].colors) + list(colormaps["tab20"].colors[1::2])
    others = [f for f in fams if f != reference]
    out = {f: palette[k % len(palette)] for k, f in enumerate(others)}
    if reference in fams:
        out[reference] = (0.0, 0.0, 0.0)
    return out


def _cell_means(records: list[dict], key: str, scenarios, fams) -> np.ndarray:
    """``(scenarios, families)``: the mean of ``key`` over each family's finite runs (NaN where none ran)."""
    out = np.full((len(scenarios), len(fams)), np.nan)
    for i, s in enumerate(scenarios):
        for j, f in enumerate(fams):
            x = np.array([r[key] for r in records if r["scenario"] == s and family_of(r["controller"]) == f],
                         dtype=np.float64)
            x = x[np.isfinite(x)]
            if x.size:
                out[i, j] = x.mean()
    return out


LEGEND_ROW = 0.32  # in: one row of the figure legend at 10 pt
LEGEND_ENTRY = 2.6  # in: the width one legend entry is given


def _grid(plt, n: int, fams: list[str], cols: dict, bottom: float = 0.0, panel: tuple = PANEL):
    """Small multiples of ``n`` fixed-size panels under one full-size legend of the families."""
    from matplotlib.lines import Line2D

    ncols = min(GRID_COLUMNS, n)
    nrows = math.ceil(n / ncols)
    width = panel[0] * ncols
    per_row = max(1, min(len(fams), int(width // LEGEND_ENTRY)))
    legend = 0.15 + LEGEND_ROW * math.ceil(len(fams) / per_row)
    height = panel[1] * nrows + legend + bottom
    fig, axes = plt.subplots(nrows, ncols, figsize=(width, height), squeeze=False)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    rows = math.ceil(len(fams) / per_row)
    per_row = math.ceil(len(fams) / rows)  # balanced rows
    # matplotlib fills a legend column by column: place entry k at row k // per_row, column k % per_row
    handles, labels = [Line2D([], [], alpha=0)] * (rows * per_row), [""] * (rows * per_row)
    for k, f in enumerate(fams):
        slot = (k % per_row) * rows + k // per_row
        handles[slot], labels[slot] = Line2D([], [], color=cols[f], lw=2.5 if k == 0 else 1.8), literal(f)
    fig.legend(handles, labels, loc="upper center", ncol=per_row, frameon=False, bbox_to_anchor=(0.5, 1.0))
    rect = (0, bottom / height, 1, 1 - legend / height)
    return fig, axes.flat[:n], rect


def heatmap(plt, values: np.ndarray, labels: list[list[str]], scenarios, fams, reference, title: str, cmap: str,
            norm, colourbar: str):
    """A scenario x family map: ``values`` coloured on ``norm``, each cell written with its ``labels``."""
    n_s, n_f = values.shape
    fig, ax = plt.subplots(figsize=(3.2 + 0.95 * max(n_f, 3), 1.9 + 0.5 * n_s))  # a lone column stays wide
    shown = np.ma.masked_invalid(values)
    image = ax.imshow(shown, cmap=cmap, norm=norm, aspect="auto")
    rgba = image.to_rgba(shown)
    for i in range(n_s):
        for j in range(n_f):
            dark = np.dot(rgba[i, j, :3], (0.299, 0.587, 0.114)) < 0.5 if np.isfinite(values[i, j]) else False
            ax.text(j, i, labels[i][j], ha="center", va="center", fontsize=MIN_FONT,
                    color="white" if dark else "black")
    ax.set_xticks(range(n_f), [literal(f) + ("\n(reference)" if f == reference else "") for f in fams], rotation=30,
                  ha="right", rotation_mode="anchor")
    ax.set_yticks(range(n_s), [literal(s) for s in scenarios])
    if reference in fams:
        j = fams.index(reference)
        ax.add_patch(plt.Rectangle((j - 0.5, -0.5), 1, n_s, fill=False, lw=2.5, ec="black"))
        ax.get_xticklabels()[j].set_fontweight("bold")
    ax.set_title(title)
    fig.colorbar(image, ax=ax, label=colourbar, fraction=0.04, pad=0.02)
    fig.tight_layout()
    return fig


def _fmt(x: float, spec: str = ".3g") -> str:
    return "-" if not np.isfinite(x) else f"{x:{spec}}"


def heatmaps(plt, records, agg, scenarios, fams, reference) -> dict:
    from matplotlib.colors import LogNorm, Normalize

    figs = {}
    rms = _cell_means(records, METRIC, scenarios, fams)
    finite = rms[np.isfinite(rms) & (rms > 0)]
    if finite.size:
        norm = LogNorm(vmin=finite.min(), vmax=max(finite.max(), finite.min() * 1.01))
        figs[FIGURES[0]] = heatmap(plt, np.where(rms > 0, rms, np.nan), [[_fmt(x) for x in row] for row in rms], scenarios, fams,
                reference, "Late formation RMS [m]\n(mean over runs; lower is better)", "viridis_r", norm,
                "formation RMS after settling [m]")
    if agg is not None:
        score = np.array([[agg["families"].get(f, {}).get("per_scenario_iqm", {}).get(s, np.nan) for f in fams]
                          for s in scenarios], dtype=np.float64)
        ok = score[np.isfinite(score) & (score > 0)]
        if ok.size:
            span = max(2.0, 10 ** float(np.max(np.abs(np.log10(ok)))))  # symmetric about 1 on the log scale
            figs[FIGURES[1]] = heatmap(plt, np.where(score > 0, score, np.nan), [[_fmt(x) for x in row] for row in score], scenarios,
                    fams, reference, f"Normalised score (IQM; higher is better)\n{literal(agg['reference'])}'s late RMS / the controller's", "RdBu", LogNorm(vmin=1 / span, vmax=span), "normalised score")
    effort = _cell_means(records, "effort", scenarios, fams)
    sat = _cell_means(records, "saturation", scenarios, fams)
    if np.isfinite(effort).any():
        labels = [[f"{_fmt(e, '.3f')}\n{_fmt(100 * s, '.0f')} % sat" for e, s in zip(er, sr)]
                  for er, sr in zip(effort, sat)]
        figs[FIGURES[2]] = heatmap(plt, effort, labels, scenarios, fams, reference,
                                   "Effort: mean ||tau / tau_max||^2\n(and the share of steps saturated, worst vessel)",
                                   "magma_r", Normalize(vmin=0.0, vmax=max(1e-9, float(np.nanmax(effort)))), "effort")
    return figs


def _runs(series: dict, scenario: str, family: str, name: str) -> np.ndarray:
    """``(runs, steps)``: a family's runs of one series (in (controller, seed) order), NaN after an episode that
    ended early."""
    rows = [series[key][name] for key in sorted(k for k in series if k[0] == scenario and family_of(k[1]) == family)]
    if not rows:
        return np.zeros((0, 0))
    out = np.full((len(rows), max(len(r) for r in rows)), np.nan)
    for k, r in enumerate(rows):
        out[k, :len(r)] = r
    return out


def over_time(plt, series, meta, scenarios, fams, cols, name: str, ylabel: str, log: bool):
    """Per scenario a panel: each family's median over runs of ``name`` with its interquartile band."""
    import warnings

    dt, settle = float(meta["dt"]), float(meta["settle_after"])
    end = dt * max(1, max((len(v[name]) for v in series.values()), default=1))  # the longest episode
    fig, axes, rect = _grid(plt, len(scenarios), fams, cols)
    for ax, s in zip(axes, scenarios):
        for f in fams:
            runs = _runs(series, s, f, name)
            if runs.size == 0:
                continue
            t = dt * np.arange(1, runs.shape[1] + 1)
            with warnings.catch_warnings():  # steps where every run has ended
                warnings.simplefilter("ignore", RuntimeWarning)
                lo, mid, hi = np.nanpercentile(runs, (25, 50, 75), axis=0)
            ax.fill_between(t, lo, hi, color=cols[f], alpha=0.18, lw=0)
            ax.plot(t, mid, color=cols[f], lw=1.8 if f == fams[0] else 1.3, zorder=3 if f == fams[0] else 2)
        ax.axvspan(settle, end, color="0.9", zorder=0)
        if log:
            ax.set_yscale("log")
        ax.set_title(literal(s))
        ax.set_xlabel("time [s]")
        ax.set_ylabel(ylabel)
    fig.tight_layout(rect=rect)
    return fig


def tracks_figure(plt, tracks, meta, scenarios, fams, cols):
    """Per scenario the worst vessel's slot error in the path frame over the settled window, one line per family
    (its first training seed's episode). The panel spans 1.5x the median family's largest error, so that one
    failing controller does not shrink the others to a dot; the families beyond it are named in the title."""
    dt, settle = float(meta["dt"]), float(meta["settle_after"])
    shown = [s for s in scenarios if s in tracks]
    fig, axes, rect = _grid(plt, len(shown), fams, cols, bottom=0.35, panel=(PANEL[0], PANEL[0]))  # square: equal axes
    for ax, s in zip(axes, shown):
        lines = {}
        for f in fams:
            name = next((c for c in tracks[s] if family_of(c) == f), None)
            late = tracks[s][name][int(math.ceil(settle / dt)):] if name is not None else ()
            if len(late) == 0 or not np.isfinite(late).all():
                continue
            worst = int(np.argmax(np.mean(np.sum(late ** 2, axis=-1), axis=0)))
            lines[f] = late[:, worst]
        extent = 1.5 * float(np.median([np.abs(v).max() for v in lines.values()])) if lines else 1.0
        extent = max(extent, 1e-3)
        for f, v in lines.items():
            ax.plot(v[:, 1], v[:, 0], color=cols[f], lw=1.6 if f == fams[0] else 1.1, zorder=3 if f == fams[0] else 2)
        beyond = [f for f, v in lines.items() if np.abs(v).max() > extent]
        ax.set_xlim(-extent, extent)
        ax.set_ylim(-extent, extent)
        ax.set_aspect("equal")
        ax.axhline(0, color="0.6", lw=0.8)
        ax.axvline(0, color="0.6", lw=0.8)
        ax.set_title(literal(s) + (f" ({len(beyond)} off scale)" if beyond else ""))
        ax.set_xlabel("cross-track error [m]")
        ax.set_ylabel("along-track error [m]")
    fig.text(0.5, 0.01, f"Worst vessel's slot error after {settle:g} s, seed {meta.get('seed', '')}", ha="center",
             va="bottom", fontsize=10)
    fig.tight_layout(rect=rect)
    return fig


def scenes_figure(plt, scenes: dict, scenarios, fams, cols):
    """Per hazard scenario the first seed's episode from above (east right, north up): obstacles grey, traffic
    ships' tracks red and dashed (a dot where each ends), each family's vessels in its colour (its first training
    seed's episode); the panel spans what the vessels sailed and what came within 500 m of it."""
    shown = [s for s in scenarios if s in scenes]
    fig, axes, rect = _grid(plt, len(shown), fams, cols, panel=(PANEL[0], PANEL[0]))
    for ax, s in zip(axes, shown):
        first = next(iter(scenes[s].values()))
        sailed = []
        for f in fams:
            name = next((c for c in scenes[s] if family_of(c) == f), None)
            if name is None:
                continue
            v = np.asarray(scenes[s][name]["vessels"], dtype=float)  # (instants, vessels, 2): north, east
            sailed.append(v.reshape(-1, 2))
            for k in range(v.shape[1]):
                ax.plot(v[:, k, 1], v[:, k, 0], color=cols[f], lw=1.4 if f == fams[0] else 1.0,
                        zorder=3 if f == fams[0] else 2)
        box = np.concatenate(sailed) if sailed else np.zeros((1, 2))
        lo, hi = box.min(axis=0) - 500.0, box.max(axis=0) + 500.0
        for outline in first["obstacles"]:
            o = np.asarray(outline, dtype=float)
            ax.fill(o[:, 1], o[:, 0], color="0.6", zorder=1)
        ships = np.asarray(first["ships"], dtype=float)
        for k in range(ships.shape[1] if ships.ndim == 3 else 0):
            inside = ((ships[:, k] >= lo) & (ships[:, k] <= hi)).all(axis=1)
            if inside.any():
                t = ships[inside, k]
                ax.plot(t[:, 1], t[:, 0], color="tab:red", ls="--", lw=1.0, zorder=2)
                ax.plot(t[-1, 1], t[-1, 0], "o", color="tab:red", ms=3, zorder=2)
        centre, half = (lo + hi) / 2.0, float((hi - lo).max()) / 2.0
        ax.set_xlim(centre[1] - half, centre[1] + half)
        ax.set_ylim(centre[0] - half, centre[0] + half)
        ax.set_aspect("equal")
        ax.set_title(literal(s))
        ax.set_xlabel("east [m]")
        ax.set_ylabel("north [m]")
    fig.tight_layout(rect=rect)
    return fig


def aggregate_figure(plt, agg: dict, cols: dict):
    """IQM with intervals per family, and the performance profiles."""
    fams = list(agg["families"])
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 0.5 * len(fams) + 2.6))
    for k, f in enumerate(fams):
        e = agg["families"][f]["iqm"]
        c = cols.get(f, f"C{k}")
        a.errorbar(e["point"], k, xerr=[[e["point"] - e["low"]], [e["high"] - e["point"]]], fmt="o", color=c)
        p = agg["families"][f]["profile"]
        b.plot(p["tau"], p["fraction"], color=c, label=literal(f))
        b.fill_between(p["tau"], p["low"], p["high"], color=c, alpha=0.2)
    a.axvline(1.0, color="k", lw=0.8, ls="--")
    a.set_yticks(range(len(fams)), [literal(f) for f in fams])
    a.invert_yaxis()
    a.set_xscale("log")
    a.set_xlabel(f"IQM normalised score (1 = {literal(agg['reference'])})")
    b.set_xscale("log")
    b.set_xlabel("normalised score tau")
    b.set_ylabel("fraction of runs with score > tau")
    b.legend(loc="lower left")
    fig.tight_layout()
    return fig


def build(records: list[dict], reference: str | None, agg: dict | None, series: dict, tracks: dict,
          meta: dict, scenes: dict | None = None) -> dict:
    """``{file name: matplotlib figure}``: every figure the run's data allows (open: the caller saves and closes
    them; :func:`draw` does)."""
    plt = require_matplotlib()
    scenarios = list(dict.fromkeys(r["scenario"] for r in records))
    fams = families([r["controller"] for r in records], reference)
    cols = colours(fams, reference)
    with plt.rc_context(_style(plt)):
        figs = heatmaps(plt, records, agg, scenarios, fams, reference)
        if series:
            figs[FIGURES[3]] = over_time(plt, series, meta, scenarios, fams, cols, "formation_error",
                                         "worst slot error [m]", True)
            figs[FIGURES[4]] = over_time(plt, series, meta, scenarios, fams, cols, "effort",
                                         "effort ||tau/tau_max||^2", False)
        if tracks:
            figs[FIGURES[5]] = tracks_figure(plt, tracks, meta, scenarios, fams, cols)
        if agg is not None:
            figs[FIGURES[6]] = aggregate_figure(plt, agg, cols)
        if scenes:
            figs[FIGURES[7]] = scenes_figure(plt, scenes, scenarios, fams, cols)
    return figs


def draw(out: Path, records: list[dict], reference: str | None, agg: dict | None, series: dict, tracks: dict,
         meta: dict, scenes: dict | None = None) -> list[Path]:
    """Every figure the run's data allows, written in ``out`` (skipped, with a note, without the ``plot``
    extra)."""
    try:
        plt = require_matplotlib()
    except ImportError as exc:
        print(f"figures skipped: {exc}")
        return []
    files = []
    for name, fig in build(records, reference, agg, series, tracks, meta, scenes).items():
        fig.savefig(out / name, dpi=DPI)
        plt.close(fig)
        files.append(out / name)
    return files
