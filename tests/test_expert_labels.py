"""Expert labels: force mode's controller in shadow labels every step with the expert's own action, and an
agent that plays those labels is the expert (the DAgger oracle's defining property)."""

import numpy as np
import pytest

import marine_formation as mf

OPTIONS = dict(scenario="rtk", base_controller="eso_dsc_robust", decision_dt=0.1, max_episode_steps=300)


def _zeros(env):
    return {a: np.zeros(3, np.float32) for a in env.agents}


def test_playing_the_shadow_experts_labels_is_the_expert():
    # the expert driving (residual, a = 0) against an agent that plays the shadow expert's labels; at a decision
    # step of one control period the label is the whole command, so the two runs differ only by the label's
    # float32 rounding (a relative 6e-8 of the thrust)
    expert = mf.parallel_env(action_mode="residual", **OPTIONS)
    learner = mf.parallel_env(action_mode="force", expert_labels=True, **OPTIONS)
    _, info_e = expert.reset(seed=3)
    _, info_l = learner.reset(seed=3)
    start = expert.task.sim.eta.copy()
    for _ in range(300):
        for a in expert.agents:
            np.testing.assert_allclose(info_l[a]["expert_action"], info_e[a]["expert_action"], rtol=1e-4, atol=1e-5)
        labels = {a: info_l[a]["expert_action"] for a in learner.agents}
        _, _, _, _, info_e = expert.step(_zeros(expert))
        _, _, _, _, info_l = learner.step(labels)
    np.testing.assert_allclose(learner.task.sim.eta, expert.task.sim.eta, rtol=0, atol=1e-4)
    assert np.abs(expert.task.sim.eta - start)[..., :2].min() > 10.0  # 30 s on the path, not a trivial agreement


def test_the_shadow_does_not_act_and_its_label_is_its_command():
    plain = mf.parallel_env(action_mode="force", **{k: v for k, v in OPTIONS.items() if k != "base_controller"})
    shadowed = mf.parallel_env(action_mode="force", expert_labels=True, **OPTIONS)
    plain.reset(seed=5)
    _, info = shadowed.reset(seed=5)
    rng = np.random.default_rng(0)
    for _ in range(50):
        actions = {a: rng.uniform(-0.3, 0.3, 3).astype(np.float32) for a in plain.agents}
        plain.step(actions)
        _, _, _, _, info = shadowed.step(actions)
    assert np.array_equal(plain.task.sim.eta, shadowed.task.sim.eta)  # the same thrust, to the bit
    assert "expert_action" not in plain.step(_zeros(plain))[4][plain.agents[0]]
    tau_base = shadowed.task.loop.tau_base.reshape(1, -1, 3)[0]
    scale = shadowed.task.resolved.action_scale
    for i, a in enumerate(shadowed.agents):
        np.testing.assert_array_equal(info[a]["expert_action"], np.clip(tau_base[i] / scale, -1, 1).astype(np.float32))
        assert np.abs(info[a]["expert_action"]).max() > 0.0


def test_every_view_labels_and_the_option_is_checked():
    import gymnasium as gym

    env = gym.make("MarineFormation-v5", expert_labels=True)
    _, info = env.reset(seed=0)
    assert info["expert_action"].shape == (3, 3) and info["expert_action"].dtype == np.float32
    env.close()
    from marine_formation.envs.vector import MarineFormationVectorEnv

    _, info = MarineFormationVectorEnv(4, expert_labels=True).reset(seed=0)
    assert info["expert_action"].shape == (4, 3, 3)
    with pytest.raises(ValueError, match="expert_labels"):
        mf.parallel_env(expert_labels="yes")


def test_dagger_collects_the_expert_labels_along_the_learners_trajectory():
    from marine_formation.imitation import collect

    short = dict(OPTIONS, max_episode_steps=100)
    env = mf.parallel_env(action_mode="force", expert_labels=True, **short)
    data = collect(env, episodes=2, beta=1.0, seed=7)
    assert data["observations"].shape == (200, 3, env.task.obs_dim) and data["final_observations"].shape[0] == 2
    assert np.array_equal(data["actions"], data["expert_actions"]) and data["expert_acted"].all()
    expert = mf.parallel_env(action_mode="residual", **short)
    expert.reset(seed=8)
    for _ in range(100):
        expert.step(_zeros(expert))
    np.testing.assert_allclose(env.task.sim.eta, expert.task.sim.eta, rtol=0, atol=1e-4)  # the expert's own run

    drift = collect(env, lambda obs: np.zeros((len(obs), 3)), episodes=1, beta=0.0, seed=7)
    assert not drift["actions"].any() and not drift["expert_acted"].any()
    assert np.abs(drift["expert_actions"][-1]).max() > 0.05  # the expert's correction of the drifting fleet
    assert not np.array_equal(drift["expert_actions"], data["expert_actions"][:100])
    with pytest.raises(ValueError, match="expert_labels=True"):
        collect(mf.parallel_env(action_mode="residual"))
    with pytest.raises(ValueError, match="beta"):
        collect(env, beta=1.5)
