"""The benchmark's figures stay legible from one controller to fifteen over the whole suite: rules a reader at
100 % zoom needs, checked on the drawn figures (font sizes, panel pixels, nothing clipped or overlapping), and
the figures show the numbers the tables report."""

import math

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from marine_formation.benchmark import aggregate, figures  # noqa: E402
from marine_formation.scenarios import scenario_names  # noqa: E402

SMALLEST_FONT_PT = 8.0  # what the reader needs; the module's own minimum is its choice
SMALLEST_PANEL_PX = (300, 200)
WIDEST_FIGURE_PX = 1920  # one screen's width at 100 % zoom
STEPS = 120


def _suite(controllers: list[str], seeds: int = 3, scenes: dict | None = None) -> tuple[list[dict], dict, dict, dict]:
    """Records, series and tracks of ``controllers`` over the whole suite, drawn at random but with the structure
    of a run (the first controller is the reference); the hazard scenarios' scenes into ``scenes`` if given."""
    rng = np.random.default_rng(0)
    records, series, tracks = [], {}, {}
    scenes = {} if scenes is None else scenes
    for s in scenario_names():
        for k, c in enumerate(controllers):
            for seed in range(10_000, 10_000 + seeds):
                rms = float(np.exp(rng.normal(-2 + 0.2 * k, 0.3)))
                records.append({"scenario": s, "controller": c, "seed": seed, "formation_rms_settled": rms,
                                "effort": float(rng.uniform(0.05, 0.4)), "saturation": float(rng.uniform(0, 0.2))})
                t = np.arange(1, STEPS + 1)
                series[(s, c, seed)] = {"formation_error": (20 * np.exp(-t / 40) + rms).astype(np.float32),
                                        "effort": rng.uniform(0, 0.3, STEPS).astype(np.float32),
                                        "saturation": np.zeros(STEPS, np.float32)}
                if seed == 10_000:
                    tracks.setdefault(s, {})[c] = rng.normal(0, rms, (STEPS + 1, 3, 2)).astype(np.float32)
                    if s in HAZARD_SCENARIOS:  # a scene as Recorder.scene lays it out: JSON lists
                        walk = np.cumsum(rng.normal(1.0, 2.0, (STEPS, 3, 2)), axis=0)
                        ships = 500.0 + np.cumsum(rng.normal(-3.0, 1.0, (STEPS, 2, 2)), axis=0)
                        scenes.setdefault(s, {})[c] = {"vessels": walk.tolist(), "ships": ships.tolist(),
                                                       "obstacles": [[[300, 300], [300, 400], [400, 350]]]}
    return records, series, tracks, {"dt": 0.5, "settle_after": 50.0, "seed": 10_000}


HAZARD_SCENARIOS = set(scenario_names("hazards"))


def _controllers(n: int) -> list[str]:
    names = ["eso_dsc_robust", "eso_dsc", "dsc_no_eso", "pd", "mpc"]
    policies = ["ppo_residual_generalist", "bc_nominal_noise01", "dagger_nominal", "ppo_scratch_nominal",
                "ppo_scratch_hard", "ppo_residual_hard", "ppo_residual_nominal", "mappo_residual", "ippo_residual",
                "rllib_shared"]
    return (names + policies)[:n]


@pytest.fixture(scope="module", params=[1, 15], ids=lambda n: f"{n}-controllers")
def drawn(request):
    import matplotlib.pyplot as plt

    names = _controllers(request.param)
    # policies as families of three training seeds, as shipped
    controllers = [c if k < 5 else f"{c}_s{j}" for k, c in enumerate(names) for j in range(1 if k < 5 else 3)]
    scenes: dict = {}
    records, series, tracks, meta = _suite(controllers, scenes=scenes)
    agg = aggregate.aggregate(records, "eso_dsc_robust", reps=200)
    figs = figures.build(records, "eso_dsc_robust", agg, series, tracks, meta, scenes)
    for fig in figs.values():
        fig.canvas.draw()
    yield request.param, figs, records, agg
    for fig in figs.values():
        plt.close(fig)


def _texts(fig):
    """The texts a reader sees: visible, not empty, and no tick label of a tick outside its axis's view (matplotlib
    keeps those but does not draw them)."""
    hidden = set()
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            lo, hi = sorted(axis.get_view_interval())
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                if not lo - 1e-9 * abs(hi - lo) <= tick.get_loc() <= hi + 1e-9 * abs(hi - lo):
                    hidden.update({id(tick.label1), id(tick.label2)})
    return [t for t in fig.findobj(match=lambda a: hasattr(a, "get_fontsize") and hasattr(a, "get_text"))
            if t.get_visible() and t.get_text().strip() and id(t) not in hidden]


def _panels(fig):
    return [ax for ax in fig.axes if ax.get_visible() and ax.get_label() != "<colorbar>"]


def test_every_figure_is_drawn(drawn):
    n, figs, _, _ = drawn
    assert set(figs) == set(figures.FIGURES)


def test_no_text_is_smaller_than_the_readers_minimum(drawn):
    _, figs, _, _ = drawn
    for name, fig in figs.items():
        small = [(t.get_text()[:30], t.get_fontsize()) for t in _texts(fig) if t.get_fontsize() < SMALLEST_FONT_PT]
        assert not small, f"{name}: text below {SMALLEST_FONT_PT} pt: {small[:5]}"


def test_panels_keep_their_size_and_figures_fit_a_screen(drawn):
    n, figs, _, _ = drawn
    for name, fig in figs.items():
        w, h = fig.get_size_inches() * fig.dpi
        assert w <= WIDEST_FIGURE_PX, f"{name}: {w:.0f} px wide with {n} controllers"
        for ax in _panels(fig):
            box = ax.get_window_extent()
            assert box.width >= SMALLEST_PANEL_PX[0] and box.height >= SMALLEST_PANEL_PX[1] or (
                name == "aggregate.png" and box.height >= 100), (
                f"{name}: a panel of {box.width:.0f} x {box.height:.0f} px with {n} controllers")


def test_no_text_is_clipped_by_the_figure_edge(drawn):
    _, figs, _, _ = drawn
    for name, fig in figs.items():
        renderer = fig.canvas.get_renderer()
        W, H = fig.canvas.get_width_height()
        for t in _texts(fig):
            b = t.get_window_extent(renderer)
            assert b.x0 >= -1 and b.y0 >= -1 and b.x1 <= W + 1 and b.y1 <= H + 1, (
                f"{name}: {t.get_text()[:40]!r} leaves the {W} x {H} px figure ({b})")


def test_the_legend_covers_no_panel(drawn):
    _, figs, _, _ = drawn
    for name, fig in figs.items():
        for legend in fig.legends:
            lb = legend.get_window_extent()
            for ax in _panels(fig):
                assert not lb.overlaps(ax.get_window_extent()), f"{name}: the legend covers a panel"


def test_heatmap_annotations_sit_inside_their_cells_and_equal_the_table(drawn):
    """Each cell's text fits its cell (so no two overlap) and reads the mean over the family's runs."""
    n, figs, records, agg = drawn
    fig = figs["heatmap_rms.png"]
    ax = fig.axes[0]
    renderer = fig.canvas.get_renderer()
    scenarios = scenario_names()
    fams = figures.families([r["controller"] for r in records], "eso_dsc_robust")
    cells = {}
    for t in ax.texts:
        j, i = (int(round(v)) for v in t.get_position())
        cells[(i, j)] = t
        b = t.get_window_extent(renderer)
        lo = ax.transData.transform((j - 0.5, i + 0.5))  # imshow: rows grow downwards
        hi = ax.transData.transform((j + 0.5, i - 0.5))
        assert lo[0] - 1 <= b.x0 and b.x1 <= hi[0] + 1 and lo[1] - 1 <= b.y0 and b.y1 <= hi[1] + 1, (
            f"cell ({scenarios[i]}, {fams[j]}): {t.get_text()!r} overflows its cell")
    assert len(cells) == len(scenarios) * len(fams)
    for (i, j), t in cells.items():
        runs = [r["formation_rms_settled"] for r in records if r["scenario"] == scenarios[i]
                and aggregate.family_of(r["controller"]) == fams[j]]
        assert float(t.get_text()) == pytest.approx(np.mean(runs), rel=5e-3)
    score = figs["heatmap_score.png"].axes[0]
    for t in score.texts:
        j, i = (int(round(v)) for v in t.get_position())
        assert float(t.get_text()) == pytest.approx(agg["families"][fams[j]]["per_scenario_iqm"][scenarios[i]],
                                                    rel=5e-3)


def test_the_reference_is_marked_and_one_colour_names_a_family_everywhere(drawn):
    n, figs, records, _ = drawn
    ax = figs["heatmap_rms.png"].axes[0]
    labels = [t.get_text() for t in ax.get_xticklabels()]
    assert labels[0].startswith("eso_dsc_robust") and "reference" in labels[0]
    assert ax.patches, "the reference's column is outlined"
    fams = figures.families([r["controller"] for r in records], "eso_dsc_robust")
    assert len(fams) == n  # training seeds pooled into families
    ref_lines = {}
    for name in ("error_over_time.png", "tracks.png"):
        legend = figs[name].legends[0]
        entries = sorted((t.get_window_extent().y0 * -1, t.get_window_extent().x0, t.get_text(), h.get_color())
                         for t, h in zip(legend.get_texts(), legend.legend_handles) if t.get_text())
        assert [e[2] for e in entries] == fams  # read row by row, left to right: the families in order
        ref_lines[name] = [str(e[3]) for e in entries]
    assert ref_lines["error_over_time.png"] == ref_lines["tracks.png"]
    assert len(set(ref_lines["tracks.png"])) == n  # no two families share a colour


def test_error_over_time_draws_the_median_of_the_runs():
    """The median line of a scenario's panel equals the median over the family's runs, step by step."""
    import matplotlib.pyplot as plt

    records, series, tracks, meta = _suite(["eso_dsc_robust", "pd"], seeds=5)
    figs = figures.build(records, "eso_dsc_robust", None, series, tracks, meta)
    ax = figs["error_over_time.png"].axes[0]
    s = scenario_names()[0]
    runs = np.array([series[(s, "pd", seed)]["formation_error"] for seed in range(10_000, 10_005)])
    line = ax.get_lines()[1]
    np.testing.assert_allclose(line.get_ydata(), np.median(runs, axis=0), rtol=1e-6)
    np.testing.assert_allclose(line.get_xdata(), 0.5 * np.arange(1, STEPS + 1))
    assert ax.get_yscale() == "log" and not math.isnan(meta["settle_after"])
    for fig in figs.values():
        plt.close(fig)
