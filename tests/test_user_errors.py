"""User errors found at construction, before any episode: one line ``marine-formation CMD: error: ...`` with exit 2
that names the value, and nothing left behind; options validated however a config is made."""

import collections
import copy
import dataclasses
import importlib
import json
import os
import pickle
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import marine_formation
from marine_formation.cli import main as cli
from marine_formation.envs.config import FormationConfig
from marine_formation.envs.sb3 import SharedPolicyVecEnv

run_module = importlib.import_module("marine_formation.benchmark.run")  # the package exports run() under that name
LONG = "n" * 300  # longer than a file name may be (ENAMETOOLONG)
FAST = ["--scenarios", "nominal", "--seeds", "2", "--seconds", "2", "--quiet", "--controllers", "pd"]


def _listing(folder):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def _refused(capsys, argv, expected: str, folder) -> str:
    """``argv`` exits 2 with one line naming ``expected`` and leaves ``folder`` as it was."""
    before = _listing(folder)
    code = cli(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert err[0].startswith(f"marine-formation {argv[0]}: error: ") and expected in err[0], err[0]
    assert _listing(folder) == before  # no empty --out, no journal, no dataset
    return err[0]


@pytest.fixture
def plugins(tmp_path, monkeypatch):
    (tmp_path / "faulty.py").write_text(textwrap.dedent("""
        import numpy as np
        OPTIONS = {"action_mode": "residual", "base_controller": "pd"}
        class Fixed:
            def __init__(self, env, action):
                self.action = action
            def predict(self, obs, deterministic=True):
                if self.action is None:
                    raise RuntimeError("predict failed")
                return self.action, None
        def raises(env):
            raise RuntimeError("factory failed")
        def predict_raises(env):
            return Fixed(env, None)
        def bool_action(env):
            return Fixed(env, np.ones(9, dtype=bool))
        def complex_action(env):
            return Fixed(env, np.zeros(9) + 1j)
        for f in (raises, predict_raises, bool_action, complex_action):
            f.env_options = OPTIONS
    """))
    (tmp_path / "unreadable.pt").write_bytes(b"not a torch file")
    (tmp_path / "unreadable.json").write_text(json.dumps({"history": 1, "obs_dim": 18, "hidden": 8}))
    (tmp_path / "huge.pt").write_bytes(b"")
    (tmp_path / "huge.json").write_text(json.dumps({"history": 1, "obs_dim": 18, "hidden": 10**9}))
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.mark.parametrize("flags, expected", [
    (["--controllers", "pd,faulty:raises"], "could not be built: RuntimeError: factory failed"),
    (["--controllers", "pd,faulty:predict_raises"], "predict raised RuntimeError: predict failed"),
    (["--controllers", "pd,faulty:bool_action"], "finite action of real numbers"),
    (["--controllers", "pd,faulty:complex_action"], "finite action of real numbers"),
    (["--controllers", "pd,torch:unreadable.pt"], "not a torch file of weights"),
    (["--controllers", "pd,torch:huge.pt"], "'hidden' must be an integer from 1 to 8192"),
    (["--controllers", f"pd,sb3:{LONG}.zip"], "File name too long"),
    (["--out", LONG], "--out"),
    (["--doc", f"{LONG}.md"], "--doc"),
    (["--doc", "."], "--doc '.': names a folder"),
    (["--seconds", "1e308"], "--seconds (1e+308) over --decision-dt (0.5)"),
    (["--seeds", "1000000000"], "--seeds must be at most 100000"),
    (["--seed-start", str(2**40)], "seed_start must be an integer"),
    (["--env-options", '{"n_vessels": 3.5}'], "n_vessels must be an integer"),
    (["--env-options", '{"reward_weights": {"position": 0, "heading": 0, "effort": 0}}'], "at least one of"),
    (["--env-options", '{"physics_dt": 1e-12}'], "physics_dt must be a finite number >= 0.001"),
    (["--env-options", '{"thrust_rate_limit": 1e300}'], "thrust_rate_limit must be 3 finite numbers"),
])
def test_benchmark_errors_are_one_line_before_any_episode_and_leave_nothing(capsys, plugins, monkeypatch, flags,
                                                                            expected):
    monkeypatch.setattr(run_module, "run_cell", _no_cell)
    argv = ["benchmark", *FAST, "--out", "out", *flags]
    _refused(capsys, argv, expected, plugins)


def _no_cell(*args, **kwargs):
    raise AssertionError("a cell ran")


@pytest.mark.parametrize("flags, expected", [
    (["--seconds", "6e8"], "--seconds (6e+08) over --decision-dt (0.5) makes 1.2e+09 decision steps"),
    (["--decision-dt", "61"], "decision_dt must be a finite number >= 0.001 and <= 60, got 61"),
    (["--decision-dt", "0.25"], "decision_dt (0.25 s) must be a whole multiple of control_dt (0.1 s)"),
    (["--episodes", "1000000"], "--episodes must be at most 100000"),
    (["--episodes", "100000", "--seconds", "600"], "fleet transitions"),
    (["--npz", f"{LONG}/x.npz"], "--npz"),
])
def test_dataset_errors_check_the_envs_bounds_before_collection(capsys, tmp_path, monkeypatch, flags, expected):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr("marine_formation.datasets.collect", _no_cell)
    _refused(capsys, ["dataset", "--npz", "data.npz", *flags], expected, tmp_path)


# ----------------------------------------------------------------------------------------------- report input
@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    out = tmp_path_factory.mktemp("finished") / "run"
    assert cli(["benchmark", "--scenarios", "nominal,rtk", "--controllers", "pd,eso_dsc", "--seeds", "2",
                "--seconds", "4", "--series", "--quiet", "--out", str(out)]) == 0
    return json.loads((out / "results.json").read_text())


def _variants(doc):
    def edit(change):
        d = copy.deepcopy(doc)
        change(d)
        return d

    yield "a list", "needs 'header' and 'records'", []
    yield "no records", "needs 'header' and 'records'", {"header": doc["header"]}
    yield "header a string", "header must be an object", edit(lambda d: d.update(header="x"))
    yield "seeds a string", "header.seeds must be an integer", edit(lambda d: d["header"].update(seeds="3"))
    yield "no command", "header.command is missing", edit(lambda d: d["header"].pop("command"))
    yield "records an object", "records must be a non-empty list", edit(lambda d: d.update(records={}))
    yield "a record short", "a record lacks", edit(lambda d: d["records"][0].pop("seed"))
    yield "a metric a string", "must be a number", edit(lambda d: d["records"][0].update(effort="low"))
    yield "a metric 1e308", "magnitude <= 1e+15", edit(lambda d: d["records"][0].update(effort=1e308))
    yield "a missing cell", "each of 2 scenarios x 2 controllers", edit(lambda d: d["records"].pop())
    yield "a series without dt", "series.dt must be", edit(lambda d: d["series"].pop("dt"))
    yield "a series not decodable", "cannot be decoded", edit(
        lambda d: d["series"]["episodes"][0].update(effort="@@@"))
    yield "a track's shape", "a track's shape", edit(lambda d: d["tracks"]["episodes"][0].update(shape=[7, 7]))


def test_report_refuses_every_malformed_results_json_in_one_line(capsys, tmp_path, finished):
    for k, (what, expected, doc) in enumerate(_variants(finished)):
        folder = tmp_path / f"v{k}"
        folder.mkdir()
        (folder / "results.json").write_text(json.dumps(doc))
        line = _refused(capsys, ["report", str(folder)], expected, tmp_path)
        assert str(folder) in line, what


def test_a_tampered_journal_line_is_named_by_number_before_the_run_resumes(capsys, tmp_path, monkeypatch):
    out = tmp_path / "out"
    argv = ["benchmark", *FAST, "--out", str(out)]
    assert cli(argv) == 0
    capsys.readouterr()
    journal = out / "results.jsonl"
    lines = journal.read_text().splitlines()
    entry = json.loads(lines[1])
    tampered = [
        {"cell": ["nominal", 1], "result": entry["result"]},  # a cell of no run of these flags
        {**entry, "result": {**entry["result"], "records": []}},  # no record of the controller
        {**entry, "result": {**entry["result"], "records": [{**entry["result"]["records"][0], "seed": "x"}]}},
        {**entry, "result": {**entry["result"], "wall_s": []}},
        "just a string",
    ]
    monkeypatch.setattr(run_module, "run_cell", _no_cell)
    for bad in tampered:
        journal.write_text("\n".join([lines[0], json.dumps(bad), lines[2]]) + "\n")
        line = _refused(capsys, argv + ["--resume"], f"{journal} line 2", tmp_path)
        assert "--resume" in line


# ------------------------------------------------------------------------------------------- option bounds
@pytest.mark.parametrize("options, expected", [
    ({"physics_dt": 1e-12}, "physics_dt must be a finite number >= 0.001"),
    ({"thrust_limit": 1e-300}, "thrust_limit must be 3 finite numbers >="),
    ({"thrust_rate_limit": 1e-300}, "thrust_rate_limit must be 3 finite numbers >="),
    ({"thrust_rate_limit": 1e300}, "thrust_rate_limit must be 3 finite numbers >="),
    ({"thrust_time_constant": 1e-300}, "thrust_time_constant must be 0 (no lag) or at least 0.001 s"),
    ({"reward_weights": {"position": 0, "heading": 0, "effort": 0}}, "at least one of 'position'"),
    ({"n_vessels": 3.5}, "n_vessels must be an integer"),
    ({"safety_distance": True}, "safety_distance must be metres"),
    ({"scenario": {"nominal": True, "hard": 1}}, "the weight of 'nominal' must be a finite number"),
    ({"scenario": {"nominal": "3", "hard": 1}}, "the weight of 'nominal' must be a finite number"),
    ({"scenario": "nominal:1_000,hard:1"}, "the weight of 'nominal' must be a finite number"),
    ({"scenario": "nominal," + "x" * 1_000_000}, "unknown scenario 'xxxx"),
    ({"formation": {"a": 1}}, "formation offsets must hold real numbers"),  # found by a fuzz of 1,500 configs
    ({"formation": 1 + 2j}, "formation offsets must hold real numbers"),
])
def test_bad_options_are_refused_at_construction_naming_the_option(options, expected):
    with pytest.raises(ValueError, match=None) as info:
        marine_formation.parallel_env(**options)
    assert expected in str(info.value) and len(str(info.value)) < 1_000, str(info.value)[:300]


def test_integers_are_integers_in_the_spec_and_bounds_accept_their_documented_extremes():
    config = FormationConfig.build(n_vessels=3.0, n_neighbours=2.0, max_episode_steps=100.0, action_mode="residual",
                                   observe_base_history=4.0, observe_thrust_history=2.0)
    for name in ("n_vessels", "n_neighbours", "max_episode_steps", "observe_base_history", "observe_thrust_history"):
        assert type(getattr(config, name)) is int, name
    env = marine_formation.parallel_env(n_vessels=3.0)
    env.reset(seed=0)
    assert len(env.agents) == 3
    assert FormationConfig.build(spacing=10_000.0).resolved.spacing == 10_000.0  # the documented maximum
    assert FormationConfig.build(safety_distance=np.int64(5)).resolved.safety_distance == 5.0
    big = marine_formation.parallel_env(scenario={"nominal": 1e308, "hard": 1e308}).config.resolved.mixture
    assert big.weights == (0.5, 0.5)
    with pytest.raises(ValueError, match=r"'nominal:0,hard:0'") as info:
        marine_formation.parallel_env(scenario="nominal:0,hard:0")
    assert "nominal:0,hard:0" in str(info.value)


def test_validation_runs_however_a_config_is_made():
    config = FormationConfig.build()
    for make in (lambda: dataclasses.replace(config, n_vessels=0),
                 lambda: FormationConfig(n_vessels=0),
                 lambda: FormationConfig(base_controller="pd"),  # force mode: no base runs
                 lambda: FormationConfig(settle_after=1e6),
                 lambda: dataclasses.replace(config, base_controller="pd")):
        with pytest.raises(ValueError):
            make()
    state = config.__getstate__()
    state["n_vessels"] = 0
    with pytest.raises(ValueError, match="n_vessels"):
        pickle.loads(pickle.dumps(config)).__setstate__(state)
    # a default given explicitly has an effect (none), so it is never refused as having none
    assert FormationConfig.build(base_controller="eso_dsc").base_controller == "eso_dsc"


# -------------------------------------------------------------------------------------------- reset and step
@pytest.mark.parametrize("options, expected", [
    ({"bogus": 1}, "unknown reset option(s) ['bogus']"),
    ({"eta": "complex"}, "reset option 'eta' must hold real numbers"),
    ({"nu": np.zeros((3, 3), dtype=bool)}, "reset option 'nu' must hold real numbers"),
])
def test_reset_options_are_validated_like_constructor_options(options, expected):
    env = marine_formation.parallel_env()
    env.reset(seed=0)
    if options.get("eta") == "complex":
        options = {"eta": env.task.sim.eta[0] + 5j}
    with pytest.raises(ValueError) as info:
        env.reset(seed=0, options=options)
    assert expected in str(info.value)
    env.reset(seed=0, options={"options": 1})  # PettingZoo's API test probes with this key


def test_the_step_fast_path_takes_plain_dicts_only_and_seeds_refuse_booleans():
    env = marine_formation.parallel_env()
    env.reset(seed=0)
    actions = collections.defaultdict(lambda: np.zeros(3), {a: np.zeros(3) for a in env.agents[1:]})
    actions["intruder"] = np.zeros(3)
    with pytest.raises(ValueError, match=r"missing \['vessel_0'\], unexpected \['intruder'\]"):
        env.step(actions)
    venv = SharedPolicyVecEnv(n_fleets=1)
    with pytest.raises(ValueError, match="seed must be an integer"):
        venv.seed(True)


def test_a_refused_cache_folder_is_removed_when_the_process_ends(tmp_path):
    planted = tmp_path / f"marine_formation-numba-cache-{os.getuid()}"
    planted.mkdir(mode=0o755)  # open to others: not private, so each process makes its own
    child = textwrap.dedent(f"""
        from marine_formation._jit import private_cache_folder
        folder, shared = private_cache_folder({str(tmp_path)!r})
        assert not shared and folder.is_dir()
        print(folder)
    """)
    out = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True, check=True).stdout.strip()
    assert out and not os.path.exists(out)
    assert sorted(p.name for p in tmp_path.iterdir()) == [planted.name]


# ---------------------------------------------------------------------------------------------- escaping
PAYLOAD = ('<img src=x onerror="window.pwned=1"><script>window.pwned=2</script>[x](javascript:alert(1))|`$\\frac$'
           ' {: onclick="window.pwned=3" }')


def plant(doc: dict, payload: str = PAYLOAD) -> dict:
    """``doc`` (a results.json) with ``payload`` in every string of its header and its records, and each name
    (scenario, controller, reference) renamed consistently, so that the run stays a valid one."""
    doc = copy.deepcopy(doc)
    rename = {}

    def new_name(name):
        return rename.setdefault(name, f"{name}{payload}{len(rename)}")

    for r in doc["records"]:
        r["scenario"], r["controller"] = new_name(r["scenario"]), new_name(r["controller"])
    h = doc["header"]
    for key in ("title", "command", "machine", "workers", "date"):
        h[key] = payload
    h["versions"] = {payload: payload}
    h["reference"] = rename.get(h.get("reference"), h.get("reference"))
    h["controller_wall_s"] = {new_name(k): v for k, v in h.get("controller_wall_s", {}).items()}
    for section in ("series", "tracks"):
        for e in (doc.get(section) or {}).get("episodes", []):
            e["scenario"], e["controller"] = new_name(e["scenario"]), new_name(e["controller"])
    return doc


def test_report_escapes_every_string_of_a_planted_run_in_html_and_markdown(tmp_path, finished):
    (tmp_path / "results.json").write_text(json.dumps(plant(finished)))
    assert cli(["report", str(tmp_path)]) == 0  # mathtext in the names draws literally: no ParseFatalException
    page = (tmp_path / "report.html").read_text()
    assert "<script>window" not in page and "<img src=x" not in page and "onerror=\"" not in page
    assert "&lt;script&gt;window.pwned=2&lt;/script&gt;" in page
    summary = (tmp_path / "summary.md").read_text()
    for markup in ("<script", "<img", "](javascript", "`$", "{:"):
        assert markup not in summary, markup
    assert summary.count("&lt;script&gt;") >= 3  # title, machine, each name


def test_names_with_mathtext_draw_literally(finished):
    from matplotlib import cbook

    from marine_formation.benchmark import aggregate, figures

    doc = plant(finished, payload="$\\frac{1}{0}$")
    records = doc["records"]
    reference = doc["header"]["reference"]
    figs = figures.build(records, reference, aggregate.aggregate(records, reference, reps=50), {}, {},
                         {"dt": 0.5, "settle_after": 1.0})
    named = [t for fig in figs.values() for t in fig.findobj(lambda a: hasattr(a, "get_text"))
             if "frac" in t.get_text()]
    assert named and not any(cbook.is_math_text(t.get_text()) for t in named)
    for fig in figs.values():
        fig.canvas.draw()  # a mathtext parse of "\frac{1}{0}" would raise here


def test_the_docs_hold_the_option_bounds_and_each_bound_is_the_checks():
    from pathlib import Path

    from marine_formation.envs.config import option_bounds, option_bounds_table

    docs = (Path(__file__).resolve().parents[1] / "docs" / "scenarios.md").read_text()
    assert option_bounds_table() in docs
    rows = {name: (low, high) for name, low, high in option_bounds()}
    # each bound as the table prints it, taken at full scale: accepted at the bound, refused just beyond it
    tau = FormationConfig.build().resolved.model.tau_max
    probes = {
        "n_vessels": (1, 0, 100, 101), "physics_dt": (1e-3, 0.9e-3, None, None),
        "decision_dt": (None, None, 60.0, 61.0), "max_episode_steps": (1, 0, 10**9, 10**9 + 1),
        "thrust_limit": (1e-6 * tau, 0.9e-6 * tau, 1e8 * tau, 1.1e8 * tau),
        "thrust_rate_limit": (1e-6 * tau, 0.9e-6 * tau, 1e8 * tau, 1.1e8 * tau),
        "thrust_time_constant": (1e-3, 0.9e-3, 600.0, 601.0), "init_speed_range": (0.0, -1e-9, 5.0, 5.1),
        "max_position_error": (None, 0.0, 1e5, 1.1e5), "near_miss_distance": (0.0, -1.0, 1e4, 1.1e4),
        "safety_distance": (-1e4, -1.1e4, None, None), "init_heading_range": (0.0, -0.1, np.pi, 3.2),
    }
    for option, (low, below, high, above) in probes.items():
        assert option in rows, option
        for ok, bad in ((low, below), (high, above)):
            if ok is not None:
                FormationConfig.build(**{option: ok})
            if bad is not None:
                with pytest.raises(ValueError, match=option):
                    FormationConfig.build(**{option: bad})


def test_a_payload_in_any_field_is_refused_or_shown_escaped(capsys, tmp_path, finished):
    """Each header and record field in turn holds the payload: the report refuses the file in one line (a field
    that must be a number, a name that breaks the run's grid) or writes pages where it is only text."""
    targets = [("header", key) for key in finished["header"]] + [("records", key) for key in finished["records"][0]]
    refused = 0
    for k, (part, key) in enumerate(targets):
        doc = copy.deepcopy(finished)
        (doc["header"] if part == "header" else doc["records"][0])[key] = PAYLOAD
        folder = tmp_path / f"f{k}"
        folder.mkdir()
        (folder / "results.json").write_text(json.dumps(doc))
        code = cli(["report", str(folder)])
        err = capsys.readouterr().err.strip().splitlines()
        if code == 2:
            assert len(err) == 1 and err[0].startswith("marine-formation report: error: "), (key, err)
            refused += 1
            continue
        assert code == 0, (key, err)
        for name in ("report.html", "summary.md"):
            text = (folder / name).read_text()
            assert "<script>window" not in text and "<img src=x" not in text, (key, name)
    assert 0 < refused < len(targets)


def test_the_planted_summary_renders_with_the_sites_markdown_extensions_as_text(tmp_path, finished):
    """summary.md (and ``--doc``) as the docs site renders it: Python-Markdown with the site's extensions
    (mkdocs.yml: attr_list, tables, admonition, toc) makes no element, attribute or link of the payload."""
    markdown = pytest.importorskip("markdown")
    (tmp_path / "results.json").write_text(json.dumps(plant(finished)))
    assert cli(["report", str(tmp_path)]) == 0
    html = markdown.markdown((tmp_path / "summary.md").read_text(),
                             extensions=["attr_list", "tables", "admonition", "toc"])
    from html.parser import HTMLParser

    class Elements(HTMLParser):
        def __init__(self):
            super().__init__()
            self.tags, self.attributes = set(), set()

        def handle_starttag(self, tag, attrs):
            self.tags.add(tag)
            self.attributes.update(f"{k}={v}" for k, v in attrs)

    parsed = Elements()
    parsed.feed(html)
    assert parsed.tags <= {"h1", "h2", "p", "code", "table", "thead", "tbody", "tr", "th", "td", "em", "strong"}, \
        parsed.tags
    assert all(a.startswith("id=") for a in parsed.attributes), parsed.attributes  # toc's heading ids only
    assert "&lt;script&gt;" in html and "<table>" in html
