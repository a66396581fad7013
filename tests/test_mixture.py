"""Scenario mixtures: one scenario drawn per episode (per env, per fleet), reproducibly from the seed, at every
entry point; each drawn episode is the named scenario's own episode."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils import seeding

import marine_formation as mf
from marine_formation.envs.config import FormationConfig
from marine_formation.envs.mixture import MixtureTask
from marine_formation.envs.task import FormationTask
from marine_formation.scenarios import ScenarioMixture

RESIDUAL = {"action_mode": "residual", "base_controller": "eso_dsc_robust", "max_episode_steps": 8}


def test_the_spec_forms_name_the_same_mixture():
    forms = ["nominal:3,hard:1", {"nominal": 3, "hard": 1}, ScenarioMixture(("nominal", "hard"), (0.75, 0.25))]
    parsed = [ScenarioMixture.parse(f) for f in forms]
    assert all(p == parsed[0] for p in parsed) and parsed[0].weights == (0.75, 0.25)
    assert ScenarioMixture.parse(["nominal", "rtk"]).weights == (0.5, 0.5)
    assert ScenarioMixture.parse("nominal") is None and ScenarioMixture.parse(["rtk"]) is None
    assert ScenarioMixture.parse(parsed[0].spec) == parsed[0]  # what a saved config records reads back


@pytest.mark.parametrize("spec, message", [
    ("nominal,atlantis", "unknown scenario 'atlantis'"), ("nominal:-1,hard", "must be a finite number >= 0"),
    ("nominal:0,hard:0", "at least one weight must be positive"), ("nominal,nominal", "names a scenario twice"),
    ("nominal:x,hard", "got 'x'"), (3, "scenario must be a suite name"),
])
def test_bad_mixtures_fail_at_construction_naming_the_value(spec, message):
    with pytest.raises(ValueError, match=message):
        mf.parallel_env(scenario=spec)


def test_members_must_agree_on_the_spaces_and_observe_scenario_needs_a_mixture():
    with pytest.raises(ValueError, match="must agree on n_vessels.*'fleet10': 10"):
        mf.parallel_env(scenario="nominal,fleet10")
    with pytest.raises(ValueError, match="observe_scenario=True needs a scenario mixture"):
        mf.parallel_env(scenario="nominal", observe_scenario=True)


def test_explicit_options_apply_to_every_member_and_scenario_options_stay_their_own():
    config = FormationConfig.build(scenario="nominal,hard", sensor="dgps", **RESIDUAL)
    nominal, hard = config.members()
    assert nominal.sensor == hard.sensor == "dgps"
    assert nominal.disturbance != hard.disturbance == "moderate" and hard.thrusters == "slow"


def test_each_drawn_episode_is_that_scenarios_own_episode():
    """An env of the mixture plays exactly the plain scenario env's episode, from the generator advanced by
    the one draw."""
    config = FormationConfig.build(scenario="nominal,rtk,mismatch", **RESIDUAL)
    mix = MixtureTask(config, n_envs=1)
    actions = np.full((1, 3, 3), 0.2)
    for seed in range(6):
        rng = seeding.np_random(seed)[0]
        mix.reset(None, [rng])
        name = mix.scenario_of(0)
        twin_rng = seeding.np_random(seed)[0]
        twin_rng.random()
        plain = FormationTask(FormationConfig.build(scenario=name, **RESIDUAL), n_envs=1)
        plain.reset(None, [twin_rng])
        for _ in range(3):
            np.testing.assert_array_equal(mix.observations(), plain.observations())
            mix.step(actions)
            plain.step(actions)
        np.testing.assert_array_equal(mix.rewards(), plain.rewards())
        np.testing.assert_array_equal(mix.infos()["measurement"], plain.infos()["measurement"])


def test_draws_follow_the_weights_and_a_zero_weight_is_never_drawn():
    mixture = ScenarioMixture.parse({"nominal": 3, "rtk": 1, "hard": 0})
    rng = np.random.default_rng(0)
    draws = np.array([mixture.draw(rng) for _ in range(4000)])
    assert not (draws == 2).any()
    share = (draws == 0).mean()
    assert abs(share - 0.75) < 4 * np.sqrt(0.75 * 0.25 / 4000)  # within 4 binomial standard deviations


def test_the_vector_env_draws_per_env_and_per_episode_reproducibly():
    def run(seed):
        env = gym.make_vec("MarineFormation-v5", num_envs=6, scenario="nominal,rtk,mismatch", **RESIDUAL)
        _, info = env.reset(seed=seed)
        seen = [info["scenario"].tolist()]
        for _ in range(2 * 8 + 1):  # two episodes of 8 steps and the autoreset steps
            _, _, term, trunc, info = env.step(np.zeros(env.action_space.shape))
            seen.append(info["scenario"].tolist())
        env.close()
        return seen

    a, b, c = run(4), run(4), run(5)
    assert a == b and a != c
    assert len(set(a[0])) > 1  # the envs of one batch play different scenarios
    assert a[0] != a[-1]  # and a new episode draws anew


def test_shared_policy_vec_env_draws_per_fleet_and_reports_it_at_the_episode_end():
    from marine_formation.envs.sb3 import SharedPolicyVecEnv

    venv = SharedPolicyVecEnv(n_fleets=6, scenario="nominal,rtk,mismatch", **RESIDUAL)
    venv.seed(1)
    venv.reset()
    first = venv.task.scenarios().tolist()
    assert len(set(first)) > 1
    assert venv.scenarios().tolist() == [s for s in first for _ in range(3)]  # per SB3 env (vessel)
    for _ in range(8):
        _, _, dones, infos = venv.step(np.zeros((18, 3)))
    assert dones.all()
    # every vessel of fleet f reports the scenario fleet f just finished, and scenarios() has moved on to the next
    assert [infos[3 * f + v]["scenario"] for f in range(6) for v in range(3)] == [s for s in first for _ in range(3)]
    assert venv.scenarios().tolist() == [s for s in venv.task.scenarios().tolist() for _ in range(3)]


def test_concatenated_vec_envs_report_each_parts_scenarios():
    from marine_formation.envs.sb3 import ConcatVecEnv, SharedPolicyVecEnv

    mixed = SharedPolicyVecEnv(n_fleets=2, scenario="nominal,rtk", **RESIDUAL)
    plain = SharedPolicyVecEnv(n_fleets=1, scenario="mismatch", **RESIDUAL)
    venv = ConcatVecEnv([mixed, plain])
    venv.seed(3)
    venv.reset()
    assert venv.scenarios().tolist() == [*mixed.scenarios().tolist(), "mismatch", "mismatch", "mismatch"]


def test_single_envs_report_the_drawn_scenario_and_observe_its_index_when_asked():
    env = gym.make("MarineFormation-v5", scenario="nominal,rtk", observe_scenario=True, **RESIDUAL)
    plain = gym.make("MarineFormation-v5", scenario="nominal,rtk", **RESIDUAL)
    for seed in range(4):
        obs, info = env.reset(seed=seed)
        bare, _ = plain.reset(seed=seed)
        k = ["nominal", "rtk"].index(info["scenario"])
        per_vessel = obs.reshape(3, -1)
        np.testing.assert_array_equal(per_vessel[:, -2:], np.eye(2)[[k, k, k]])
        np.testing.assert_array_equal(per_vessel[:, :-2].ravel(), bare)
    par = mf.parallel_env(scenario="nominal,rtk", **RESIDUAL)
    _, infos = par.reset(seed=0)
    assert {d["scenario"] for d in infos.values()} <= {"nominal", "rtk"}


def test_the_benchmark_plays_a_scenario_observing_policy_on_its_member_index():
    from marine_formation.benchmark.run import BenchmarkConfig, make_env

    config = BenchmarkConfig(("rtk",), ("eso_dsc",), seeds=1, seconds=10.0)
    options = {"scenario": "nominal,rtk,hard", "observe_scenario": True, "action_mode": "residual"}
    env = make_env("rtk", options, config)
    for seed in range(3):
        _, info = env.reset(seed=seed)
        assert info["scenario"] == "rtk"
    with pytest.raises(ValueError, match="not a member of the mixture"):
        make_env("dgps", options, config)


def test_concat_vec_env_is_its_parts_stepped_side_by_side():
    """Fleets of two sizes in one SB3 VecEnv: each part gives exactly what it gives alone, seeded as SB3's own
    seed() would seed the whole, through an episode end and its reset."""
    from stable_baselines3.common.vec_env import VecMonitor

    from marine_formation.envs.sb3 import ConcatVecEnv, SharedPolicyVecEnv

    def parts():
        return [SharedPolicyVecEnv(n_fleets=2, scenario="nominal,rtk", **{**RESIDUAL, "max_episode_steps": 4}),
                SharedPolicyVecEnv(n_fleets=1, scenario="fleet10", **{**RESIDUAL, "max_episode_steps": 3})]

    whole, alone = VecMonitor(ConcatVecEnv(parts())), parts()
    assert whole.num_envs == 16
    whole.seed(5)
    alone[0].seed(5)
    alone[1].seed(5 + 6)
    expected = np.concatenate([p.reset() for p in alone])
    np.testing.assert_array_equal(whole.reset(), expected)
    rng = np.random.default_rng(0)
    lengths = {}
    for _ in range(5):
        a = rng.uniform(-1, 1, (16, 3))
        obs, rewards, dones, infos = whole.step(a)
        steps = [alone[0].step(a[:6]), alone[1].step(a[6:])]
        np.testing.assert_array_equal(obs, np.concatenate([s[0] for s in steps]))
        np.testing.assert_array_equal(rewards, np.concatenate([s[1] for s in steps]))
        np.testing.assert_array_equal(dones, np.concatenate([s[2] for s in steps]))
        lengths.update({k: info["episode"]["l"] for k, info in enumerate(infos) if "episode" in info})
    assert lengths == {k: 4 if k < 6 else 3 for k in range(16)}  # each part's own episode length
    assert whole.get_attr("n_vessels") == [3] * 6 + [10] * 10


def test_concat_vec_env_refuses_parts_of_different_spaces():
    from marine_formation.envs.sb3 import ConcatVecEnv, SharedPolicyVecEnv

    with pytest.raises(ValueError, match="share their spaces"):
        ConcatVecEnv([SharedPolicyVecEnv(1, **RESIDUAL), SharedPolicyVecEnv(1, action_mode="force")])
    with pytest.raises(ValueError, match="at least one"):
        ConcatVecEnv([])
