"""The env, the vector env and the reproduction runner are one simulation, not three."""

import numpy as np
import gymnasium as gym
import pytest

import marine_formation
from marine_formation.control import ESODSC
from marine_formation.reproduce import run_scenario
from marine_formation.scenarios import paper_formation_test


def test_expert_through_the_env_reproduces_the_paper_run():
    s = paper_formation_test()
    duration = 600.0
    limit = np.array([1e12, 1e12, 1e14])  # never binds: the paper has no saturation
    # the paper's vessels 1 and 3 start with overlapping hulls (docs/reproduction.md): no collision ending
    env = marine_formation.parallel_env(
        disturbance="paper", physics_dt=0.1, control_dt=0.1, decision_dt=0.1, thrust_limit=limit,
        max_episode_steps=int(duration / 0.1), safety_distance=-np.inf, max_position_error=1e4,
    )
    expert = ESODSC(env.config.resolved.model, env.config.resolved.mission, action_scale=limit)
    _, infos = env.reset(seed=0, options={"eta": s.eta0, "nu": np.zeros((3, 3))})
    etas = []
    while env.agents:
        measurement = np.stack([infos[a]["measurement"] for a in env.possible_agents])
        action, _ = expert.predict(measurement)
        _, _, _, _, infos = env.step({a: action[i] for i, a in enumerate(env.possible_agents)})
        etas.append(env.task.sim.eta[0].copy())
    ref = run_scenario(s.__class__(**{**s.__dict__, "duration": duration}), "eso_dsc")
    etas = np.array(etas)
    assert etas.shape == ref.eta[1:].shape
    # only rounding separates them: tau / limit * limit is not always tau to the last bit
    assert np.abs(etas - ref.eta[1:]).max() < 1e-6


def _rollout_single(make, seeds, steps, actions):
    """A loop of single envs with Gymnasium's NEXT_STEP autoreset, by hand."""
    out = []
    for i, seed in enumerate(seeds):
        env = make()
        obs, _ = env.reset(seed=seed)
        rec = [(obs, 0.0, False, False)]
        done = False
        for k in range(steps):
            if done:
                obs, _ = env.reset()
                r, te, tr = 0.0, False, False
            else:
                obs, r, te, tr, _ = env.step(actions[k, i])
            done = te or tr
            rec.append((obs, r, te, tr))
        out.append(rec)
    return out


@pytest.mark.parametrize("config", [
    dict(max_episode_steps=7, disturbance="default", measurement_noise=(0.3, 0.01, 0.02, 0.001)),
    dict(max_episode_steps=5, action_mode="residual", thrust_rate_limit=(2e5, 1e5, 2e6), n_vessels=4,
         formation="column"),
    dict(n_vessels=2, max_position_error=25.0, max_episode_steps=40),  # terminations, not only truncations
])
def test_vector_env_equals_a_loop_of_single_envs_across_autoresets(config):
    n, steps = 4, 23
    venv = gym.make_vec("MarineFormation-v5", num_envs=n, **config)
    assert isinstance(venv, marine_formation.MarineFormationVectorEnv)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.2, 1.2, size=(steps,) + venv.action_space.shape)
    obs, _ = venv.reset(seed=100)
    vec = [[(obs[i], 0.0, False, False)] for i in range(n)]
    ends = 0
    for k in range(steps):
        obs, r, te, tr, _ = venv.step(actions[k])
        ends += int(np.sum(te | tr))
        for i in range(n):
            vec[i].append((obs[i], r[i], te[i], tr[i]))
    single = _rollout_single(lambda: marine_formation.MarineFormationEnv(**config), [100 + i for i in range(n)],
                             steps, actions)
    assert ends > 0
    for i in range(n):
        for k, ((o1, r1, te1, tr1), (o2, r2, te2, tr2)) in enumerate(zip(vec[i], single[i])):
            assert np.allclose(o1, o2, rtol=0, atol=1e-12), (i, k)
            assert abs(r1 - r2) <= 1e-12 and te1 == te2 and tr1 == tr2, (i, k)


def test_sb3_shared_policy_vecenv_matches_the_parallel_env_and_trains():
    from stable_baselines3 import PPO
    from marine_formation.envs.sb3 import SharedPolicyVecEnv

    venv = SharedPolicyVecEnv(n_fleets=2, n_vessels=3, action_mode="residual", max_episode_steps=20)
    venv.seed(5)
    obs = venv.reset()
    par = marine_formation.parallel_env(n_vessels=3, action_mode="residual", max_episode_steps=20)
    pobs, _ = par.reset(seed=5)
    assert obs.shape == (6, par.task.obs_dim)
    assert np.array_equal(obs[:3], np.stack([pobs[a] for a in par.possible_agents]))
    a = np.zeros((6, 3))
    for k in range(20):
        obs, rewards, dones, infos = venv.step(a)
        pobs, prew, _, _, _ = par.step({ag: np.zeros(3) for ag in par.agents})
        if k < 19:
            assert np.array_equal(obs[:3], np.stack([pobs[ag] for ag in par.possible_agents]))
        assert np.allclose(rewards[:3], [prew[ag] for ag in par.possible_agents])
    assert dones.all() and infos[0]["TimeLimit.truncated"] and "terminal_observation" in infos[0]
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=48, n_epochs=1, seed=0, device="cpu")
    model.learn(192)


def test_vessel_vector_env_is_the_parallel_env_vessel_by_vessel_across_autoresets():
    """Sub-env k = vessel k % 3 of fleet k // 3; fleet f seeded s + f plays the parallel env seeded s + f, its
    own rewards per vessel; Gymnasium's NEXT_STEP autoreset (reward 0 on the resetting step, then the next
    episode, which is the parallel env's reset() after the end) and the episode metrics at the end, per vessel."""
    from marine_formation.envs.vector import VesselVectorEnv

    options = dict(action_mode="residual", max_episode_steps=6, scenario="rtk")
    venv = VesselVectorEnv(6, **options)
    assert venv.single_observation_space.shape == (21,) and venv.single_action_space.shape == (3,)
    rng = np.random.default_rng(1)
    actions = rng.uniform(-1, 1, (15, 6, 3))
    obs, _ = venv.reset(seed=40)
    pars = [marine_formation.parallel_env(**options) for _ in range(2)]
    pobs = [p.reset(seed=40 + f)[0] for f, p in enumerate(pars)]
    restart = [False, False]
    for k in range(15):
        for f, p in enumerate(pars):
            assert np.array_equal(obs[3 * f:3 * f + 3], np.stack([pobs[f][a] for a in p.possible_agents])), (k, f)
        obs, rew, term, trunc, info = venv.step(actions[k])
        for f, p in enumerate(pars):
            if restart[f]:  # NEXT_STEP: this step reset the fleet
                pobs[f], _ = p.reset()
                restart[f] = False
                assert np.all(rew[3 * f:3 * f + 3] == 0) and not trunc[3 * f:3 * f + 3].any()
                continue
            pobs[f], prew, _, ptrunc, pinfo = p.step({a: actions[k, 3 * f + i] for i, a in enumerate(p.agents)})
            assert np.allclose(rew[3 * f:3 * f + 3], [prew[a] for a in p.possible_agents], rtol=0, atol=1e-12)
            assert list(trunc[3 * f:3 * f + 3]) == [ptrunc[a] for a in p.possible_agents]
            if all(ptrunc.values()):
                restart[f] = True
                assert info["_formation_rms_settled"][3 * f:3 * f + 3].all()
                assert info["formation_rms_settled"][3 * f] == pinfo["vessel_0"]["formation_rms_settled"]
    with pytest.raises(ValueError, match="multiple of n_vessels"):
        VesselVectorEnv(4)
