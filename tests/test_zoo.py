"""The policy zoo: every shipped family listed with its metadata, loaded by name into SB3's predict, scored by the
benchmark as ``zoo:NAME``; its index and the docs' table are generated from the same metadata."""

import json
from pathlib import Path

import numpy as np
import pytest

from marine_formation import zoo
from marine_formation.cli import main as cli

ROOT = Path(__file__).resolve().parents[1]


def test_every_folder_belongs_to_a_family_of_three_seeds_with_its_claims():
    folders = sorted(p.name for p in zoo.POLICY_ROOT.iterdir() if p.is_dir())
    listed = sorted(folder.name for f in zoo.families().values() for folder in f.folders)
    assert folders == listed
    notes = json.loads(zoo.FAMILIES_FILE.read_text())
    assert set(notes) == set(zoo.names())
    for f in zoo.families().values():
        assert len(f.seeds) >= 3 and f.summary and f.claims and f.source, f.name
        assert f.algorithm and f.library and f.budget and f.scenario not in ("", "None"), f.name


def test_the_index_and_the_docs_table_are_the_metadata():
    index = zoo.index()
    assert (ROOT / "marine_formation" / "zoo" / "README.md").read_text() == index
    table = index[index.index("| family |"):index.index("\nThe command, wall time")].strip()
    assert f"<!-- zoo-table -->\n{table}\n<!-- /zoo-table -->" in (ROOT / "docs" / "learning.md").read_text()


@pytest.mark.parametrize("name, trust", [("ppo_shared_residual_nominal", False), ("dagger_nominal", False),
                                         ("mappo_residual_nominal", True)])
def test_a_family_loads_by_name_and_acts_on_its_env(name, trust):
    policy = zoo.load(name, trust=trust)
    env = policy.make_env()
    obs, _ = env.reset(seed=10_000)
    action, state = policy.predict(obs)
    assert action.shape == env.action_space.shape and np.isfinite(action).all() and state is None
    policy.reset()
    with pytest.raises(ValueError, match="ships seeds"):
        zoo.load(name, seed=7, trust=trust)


def test_exports_need_trust_and_unknown_names_list_the_families():
    with pytest.raises(ValueError, match="trust=True"):
        zoo.load("mappo_residual_nominal")
    with pytest.raises(ValueError, match="choose one of"):
        zoo.load("ppo_everything")


def test_the_benchmark_scores_a_family_as_zoo_name(tmp_path):
    assert cli(["benchmark", "--scenarios", "nominal", "--controllers", "eso_dsc_robust,zoo:ppo_shared_residual_nominal",
                "--seeds", "1", "--seconds", "4", "--quiet", "--out", str(tmp_path)]) == 0
    records = json.loads((tmp_path / "results.json").read_text())["records"]
    assert sorted(r["controller"] for r in records) == ["eso_dsc_robust"] + [
        f"ppo_shared_residual_nominal_s{k}" for k in range(3)]
