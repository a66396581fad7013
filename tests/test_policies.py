"""Every shipped policy carries the command that made it, loads, and runs through the benchmark."""

import json

import numpy as np
import pytest

from marine_formation.defaults import DECISION_DT
from marine_formation.scenarios import ScenarioMixture
from marine_formation.benchmark import BenchmarkConfig, run
from marine_formation.benchmark.aggregate import family_of
from marine_formation.zoo import POLICY_ROOT
from test_benchmark import _same_records

POLICIES = sorted(POLICY_ROOT.glob("*/best_model.zip"))


def test_policies_are_shipped():
    assert len(POLICIES) >= 1


@pytest.mark.parametrize("path", POLICIES, ids=[p.parent.name for p in POLICIES])
def test_a_shipped_policy_states_its_making_and_runs_through_the_benchmark(path):
    meta = json.loads(path.with_suffix(".json").read_text())
    assert meta["command"].startswith("python baselines/train.py")
    assert meta["timesteps"] > 0 or meta["start_average"] > 0  # PPO, or a policy fitted to its start alone
    assert meta["wall_s"] > 0 and isinstance(meta["seed"], int) and "scenario" in meta["env"]
    mixture = ScenarioMixture.parse(meta["env"]["scenario"])  # a generalist trained on several: its last member
    scenario = meta["env"]["scenario"] if mixture is None else mixture.names[-1]
    config = BenchmarkConfig((scenario,), (f"sb3:{path}",), seeds=1, seconds=30.0,
                             decision_dt=meta["env"]["decision_dt"])
    record = run(config, quiet=True)["records"][0]
    assert record["controller"] == path.parent.name and record["formation_rms_settled"] >= 0.0


def test_shipped_policies_on_two_worker_processes_give_the_serial_records():
    # the parent loads the models (torch) before the workers start: forked workers used to deadlock here
    config = BenchmarkConfig(("nominal",), tuple(f"sb3:{p}" for p in POLICIES[:2]), seeds=2, seconds=20.0)
    _same_records(run(config, workers=2, quiet=True)["records"], run(config, quiet=True)["records"])


CLONES = sorted(POLICY_ROOT.glob("*/policy.pt"))


@pytest.mark.parametrize("path", CLONES, ids=[p.parent.name for p in CLONES])
def test_a_shipped_clone_states_its_making_and_runs_through_the_benchmark(path):
    meta = json.loads(path.with_suffix(".json").read_text())
    assert meta["config"]["command"].startswith("python baselines/") and meta["history"] >= 1
    config = BenchmarkConfig((meta["env"]["scenario"],), (f"torch:{path}",), seeds=1, seconds=30.0,
                             decision_dt=meta["env"]["decision_dt"])
    record = run(config, quiet=True)["records"][0]
    assert record["controller"] == path.parent.name and record["formation_rms_settled"] >= 0.0


SCRATCH = sorted(POLICY_ROOT.glob("ppo_scratch_nominal_s*"))


def test_from_scratch_nominal_policies_hold_the_formation_as_well_as_the_robust_expert():
    """The stated result (experiments/learning-log.md): every training seed of PPO from scratch on `nominal` within 1.5x of
    eso_dsc_robust's late formation RMS, no episode terminated; here on two held-out seeds outside the 10 the
    docs report."""
    assert len(SCRATCH) >= 3  # three training seeds
    specs = tuple(f"sb3:{p / 'best_model.zip'}" for p in SCRATCH)
    config = BenchmarkConfig(("nominal",), ("eso_dsc_robust",) + specs, seeds=2, seed_start=10_050, seconds=600.0,
                             decision_dt=2.0)
    records = run(config, quiet=True)["records"]
    expert = {r["seed"]: r["formation_rms_settled"] for r in records if r["controller"] == "eso_dsc_robust"}
    for r in records:
        assert not r["terminated"] and r["collisions"] == 0
        assert r["formation_rms_settled"] <= 1.5 * expert[r["seed"]], r


WEDGE = sorted(POLICY_ROOT.glob("ppo_residual_generalist_fleet10_s*"))


def test_the_generalist_trained_beside_a_wedge_holds_fleet10_better_than_its_base():
    """The stated result (experiments/learning-log.md): with a fleet10-v2 fleet in its training batch every training seed of
    the generalist beats eso_dsc_robust on fleet10 (-27 to -53 % over the 10 documented seeds); here each seed on
    two other held-out seeds, over 300 s."""
    assert len(WEDGE) >= 3
    specs = tuple(f"sb3:{p / 'best_model.zip'}" for p in WEDGE)
    config = BenchmarkConfig(("fleet10",), ("eso_dsc_robust",) + specs, seeds=2, seed_start=10_050, seconds=300.0)
    records = run(config, quiet=True)["records"]
    base = {r["seed"]: r["formation_rms_settled"] for r in records if r["controller"] == "eso_dsc_robust"}
    for r in records:
        assert not r["terminated"] and r["collisions"] == 0
        if r["controller"] != "eso_dsc_robust":
            assert r["formation_rms_settled"] < base[r["seed"]], r


GATED = sorted(POLICY_ROOT.glob("residual_generalist_gated_s*"))


@pytest.mark.parametrize("scenario, share", [("hard", (0.7, 1.3)), ("slow_thrusters", (-0.25, 0.25)),
                                             ("moderate_sea", (-0.25, 0.25))])
def test_the_gated_generalist_filters_its_base_on_hard_alone(scenario, share):
    """What experiments/learning-log.md says the shipped gated generalist learned, without being told the scenario: on `hard`
    its residual is the average of the base's last 4 sway/yaw commands (``marine_formation.policies.MovingAverage``), on the slow thrusters alone and the moderate sea (the two halves of `hard`) close to zero,
    measured as the least-squares share of the average's correction it applies, on an episode of a seed it was
    neither fitted nor scored on."""
    import gymnasium as gym
    from stable_baselines3 import PPO

    from marine_formation.policies import MovingAverage

    assert len(GATED) >= 3
    meta = json.loads((GATED[0] / "best_model.json").read_text())
    env = gym.make("MarineFormationResidual-v4", **{**meta["env"], "scenario": scenario}, max_episode_steps=240)
    average = MovingAverage(env, 4)
    models = [PPO.load(p / "best_model.zip", device="cpu") for p in GATED]
    obs, _ = env.reset(seed=77_001)
    got, want = [], []
    for _ in range(240):
        target, _ = average.predict(obs)
        got.append(np.mean([m.predict(obs.reshape(3, -1), deterministic=True)[0].reshape(-1) for m in models], 0))
        want.append(target)
        obs, _, terminated, truncated, _ = env.step(np.zeros(9, np.float32))  # the base alone drives
        if terminated or truncated:
            break
    got, want = np.array(got).reshape(-1, 3)[:, 1:], np.array(want).reshape(-1, 3)[:, 1:]
    applied = float((got * want).sum() / (want * want).sum())
    assert share[0] < applied < share[1], applied


EXPORTS = sorted(POLICY_ROOT.glob("*/run.json"))


@pytest.mark.parametrize("path", EXPORTS, ids=[p.parent.name for p in EXPORTS])
def test_a_shipped_multi_agent_policy_states_its_making_and_runs_through_the_benchmark(path):
    meta = json.loads(path.read_text())
    assert meta["command"].startswith(("python baselines/torchrl_ppo.py", "python baselines/rllib_ppo.py"))
    assert meta["vessel_frames"] > 0
    assert meta["wall_s"] > 0 and isinstance(meta["seed"], int)
    folders = [f for f in (path.parent / "export", path.parent / "best") if f.is_dir()]  # best/: validation-selected
    assert folders[0].name == "export" and ("selected_at" in meta) == (len(folders) == 2)
    for folder in folders:
        config = BenchmarkConfig((meta["env"]["scenario"],), (f"export:{folder}",), seeds=1, seconds=30.0,
                                 decision_dt=meta["env"].get("decision_dt", DECISION_DT), trust_policy_files=True)
        record = run(config, quiet=True)["records"][0]
        assert record["controller"] == path.parent.name and record["formation_rms_settled"] >= 0.0


NOMINAL_FAMILIES = {  # family -> the spec of its seed folder's policy (experiments/learning-log.md: better than the base)
    "mappo_residual_nominal": "export:{}/export", "ippo_residual_nominal": "export:{}/export",
    "rllib_shared_residual_nominal": "export:{}/export", "rllib_pervessel_residual_nominal": "export:{}/export",
    "ppo_shared_residual_nominal": "sb3:{}/model.zip"}


def test_the_multi_agent_residual_families_on_nominal_beat_their_base():
    """The stated result (experiments/learning-log.md, the comparison on one budget): each family's mean over its training
    seeds below eso_dsc_robust's late formation RMS on `nominal`, here on two held-out seeds outside the 10 the docs
    report; MAPPO's every seed."""
    root = POLICY_ROOT
    specs = {}
    for family, spec in NOMINAL_FAMILIES.items():
        folders = sorted(root.glob(f"{family}_s*"))
        assert len(folders) >= 3, family
        specs.update({f.name: spec.format(f) for f in folders})
    config = BenchmarkConfig(("nominal",), ("eso_dsc_robust", *specs.values()), seeds=2, seed_start=10_050,
                             seconds=600.0, trust_policy_files=True)
    records = run(config, quiet=True)["records"]
    base = {r["seed"]: r["formation_rms_settled"] for r in records if r["controller"] == "eso_dsc_robust"}
    for family in NOMINAL_FAMILIES:
        for seed, reference in base.items():
            mine = [r["formation_rms_settled"] for r in records if r["seed"] == seed
                    and family_of(r["controller"]) == family]
            assert len(mine) >= 3 and np.mean(mine) < reference, (family, seed, mine, reference)
    for r in records:
        if r["controller"].startswith("mappo_residual_nominal_s"):
            assert r["formation_rms_settled"] < base[r["seed"]], r
