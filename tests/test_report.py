"""The benchmark's per-step series and tracks against the env's own episode metrics and a closed-form pose, the
report redrawn from ``results.json`` alone, and the HTML page's structure (links, embedded figures, nothing
fetched). The page in a real browser: tests/browser/test_report_browser.py."""

import json
import math
import shutil
from html.parser import HTMLParser

import numpy as np
import pytest

from marine_formation.benchmark import BenchmarkConfig, run
from marine_formation.benchmark.series import Recorder, decode, encode
from marine_formation.cli import main as cli


def _late(series: np.ndarray, dt: float, settle_after: float) -> np.ndarray:
    t = dt * np.arange(1, len(series) + 1)  # sample k is taken after decision step k
    return series[t >= settle_after - 1e-9]


def test_series_reproduce_the_episode_metrics_of_the_env():
    """One vessel: the RMS of the settled error series is the episode's formation_rms_settled; for the fleet,
    the settled maximum and the mean effort are the episode's (the env's accumulator, a separate code path)."""
    for env_options, scenario in (({"n_vessels": 1}, "rtk"), ({}, "slow_thrusters")):
        config = BenchmarkConfig((scenario,), ("eso_dsc_robust", "pd"), seeds=1, seconds=160.0,
                                 env_options=env_options, series=True)
        out = run(config, quiet=True)
        settle = out["meta"]["settle_after"]
        assert settle == 100.0 and out["meta"]["dt"] == 0.5
        for r in out["records"]:
            s = out["series"][(scenario, r["controller"], r["seed"])]
            assert len(s["formation_error"]) == config.steps and s["formation_error"].dtype == np.float32
            late = _late(s["formation_error"].astype(np.float64), 0.5, settle)
            assert late.max() == pytest.approx(r["formation_max_settled"], rel=1e-6)
            assert s["effort"].mean(dtype=np.float64) == pytest.approx(r["effort"], rel=1e-5)
            if env_options:
                assert math.sqrt(np.mean(late ** 2)) == pytest.approx(r["formation_rms_settled"], rel=1e-6)
                assert s["saturation"].mean(dtype=np.float64) == pytest.approx(r["saturation"], rel=1e-6)
            # the track is the same error resolved in the path frame: rotation keeps its length
            track = out["tracks"][scenario][r["controller"]].astype(np.float64)
            assert track.shape == (config.steps + 1, env_options.get("n_vessels", 3), 2)
            np.testing.assert_allclose(np.linalg.norm(track[1:], axis=-1).max(axis=1), s["formation_error"],
                                       rtol=1e-5, atol=1e-5)


def test_the_track_resolves_the_slot_error_along_and_across_the_slots_heading():
    """A vessel started 5 m ahead of its slot and 3 m to its starboard, whatever the slot's heading."""
    import gymnasium as gym

    env = gym.make("MarineFormation-v5", max_episode_steps=3)
    env.reset(seed=0)
    slot = env.unwrapped.task.slots().eta[0].copy()
    psi = slot[:, 2]
    eta = slot.copy()
    eta[:, 0] += 5 * np.cos(psi) - 3 * np.sin(psi)
    eta[:, 1] += 5 * np.sin(psi) + 3 * np.cos(psi)
    env.reset(seed=0, options={"eta": eta, "nu": np.zeros((3, 3))})
    recorder = Recorder(env, series=False, track=True)
    recorder.start()
    _, track = recorder.result()
    np.testing.assert_allclose(track[0], [[5.0, 3.0]] * 3, atol=1e-4)


def test_encoding_is_compact_float32():
    x = np.linspace(0, 1, 1200)
    text = encode(x)
    assert len(text) == 6400  # 4 bytes a step, base64's 4 characters per 3 bytes
    np.testing.assert_array_equal(decode(text), x.astype(np.float32).astype(np.float64))


class _Page(HTMLParser):
    def __init__(self):
        super().__init__()
        self.ids, self.links, self.sources, self.tables, self.external = set(), [], [], 0, []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "a" and "href" in a:
            self.links.append(a["href"])
        if tag == "img":
            self.sources.append(a.get("src", ""))
        if tag == "table" and "sortable" in a.get("class", ""):
            self.tables += 1
        for key in ("src", "href"):
            if key in a and a[key].startswith(("http:", "https:", "//", "file:")):
                self.external.append(a[key])
        if tag in ("script", "link") and ("src" in a or a.get("rel") == "stylesheet"):
            self.external.append(str(a))


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "run"
    assert cli(["benchmark", "--scenarios", "nominal,rtk", "--controllers", "eso_dsc_robust,pd", "--seeds", "2",
                "--seconds", "120", "--series", "--report", "--out", str(out), "--quiet"]) == 0
    return out


def test_the_report_page_is_self_contained_and_its_links_land(finished_run):
    html = (finished_run / "report.html").read_text()
    page = _Page()
    page.feed(html)
    assert not page.external, page.external
    figures = sorted(p.name for p in finished_run.glob("*.png"))
    assert len(page.sources) == len(figures) == 7
    assert all(s.startswith("data:image/png;base64,") for s in page.sources)
    internal = [h[1:] for h in page.links if h.startswith("#")]
    assert internal and all(h in page.ids for h in internal), set(internal) - page.ids
    records = [r for r in json.loads((finished_run / "results.json").read_text())["records"]]
    # per (scenario, controller): its map cell and its summary row's two names link to its records
    assert sum(h.startswith("rec-") for h in internal) == 3 * 4
    assert page.tables == 1 + 1 + 1 + 4  # map, summary, aggregate, one per records section
    header = json.loads((finished_run / "results.json").read_text())["header"]
    for fact in (header["command"], header["machine"], "marine_formation " + header["versions"]["marine_formation"]):
        assert fact in html.replace("&#x27;", "'").replace("&quot;", '"'), fact
    assert len(records) == 8


def test_report_redraws_a_finished_run_from_results_json_alone(finished_run, tmp_path):
    alone = tmp_path / "alone"
    alone.mkdir()
    shutil.copy(finished_run / "results.json", alone)
    assert cli(["report", str(alone)]) == 0
    for name in ("summary.md", "summary.json", "results.csv"):
        assert (alone / name).read_text() == (finished_run / name).read_text(), name
    assert sorted(p.name for p in alone.glob("*.png")) == sorted(p.name for p in finished_run.glob("*.png"))
    page, original = _Page(), _Page()
    page.feed((alone / "report.html").read_text())
    original.feed((finished_run / "report.html").read_text())
    assert page.ids == original.ids and page.links == original.links
    assert json.loads((alone / "results.json").read_text()) == json.loads((finished_run / "results.json").read_text())


def test_report_names_what_it_cannot_read(tmp_path, capsys):
    assert cli(["report", str(tmp_path)]) == 2
    assert "no results.json" in capsys.readouterr().err
    (tmp_path / "results.json").write_text("[1, 2]")
    assert cli(["report", str(tmp_path)]) == 2
    assert "needs 'header' and 'records'" in capsys.readouterr().err
