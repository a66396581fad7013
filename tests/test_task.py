"""The learning task (issue 10): a reward per simulated second that sees the steady state and never pays for
ending early, and one meaning of ``max_episode_steps`` in every entry point."""

import gymnasium as gym
import numpy as np

from test_stages import _sampled_clearance
import pytest

import marine_formation
from marine_formation.envs.sb3 import SharedPolicyVecEnv
from marine_formation.envs.task import OBS_CLIP

EPISODE = 600.0  # s


def _episode(policy, mode="force", decision_dt=0.5, seed=0, **kw):
    """Return (team-mean) of one episode, the part earned in the first 100 s, and its length [s]."""
    env = marine_formation.parallel_env(action_mode=mode, decision_dt=decision_dt,
                                        max_episode_steps=int(round(EPISODE / decision_dt)), **kw)
    env.reset(seed=seed)
    total, early, t = 0.0, 0.0, 0.0
    while env.agents:
        _, r, *_ = env.step({a: policy(a) for a in env.agents})
        t += decision_dt
        mean = float(np.mean(list(r.values())))
        total += mean
        early += mean if t <= 100.0 + 1e-9 else 0.0
    return total, early, t


def zero(agent):
    return np.zeros(3)


def drive_off(agent):
    return np.array([-1.0, 1.0, 0.3])


def test_the_expert_beats_zero_thrust_which_beats_driving_off():
    expert, _, _ = _episode(zero, mode="residual")
    idle, _, t_idle = _episode(zero)
    away, _, t_away = _episode(drive_off)
    assert t_away < EPISODE  # driving off ends the episode early (lost formation) ...
    assert expert > idle > away  # ... and ending early does not pay


@pytest.mark.parametrize("seed", [3, 11])
def test_the_return_per_simulated_second_does_not_depend_on_the_decision_rate(seed):
    # compared on the cost it forgoes (1 - return per second), which the constant survival part would hide
    costs = [1.0 - _episode(zero, mode="residual", decision_dt=dt, seed=seed)[0] / EPISODE for dt in (0.1, 0.5, 1.0)]
    assert max(costs) - min(costs) <= 0.05 * np.mean(costs)  # measured: within 0.3 %


def test_the_steady_state_carries_most_of_the_expert_cost():
    """The cost the expert's return forgoes (``decision_dt - r`` a step) is mostly earned after the transient."""
    def cost_shares(seed):
        total, early, t = _episode(zero, mode="residual", seed=seed)
        return (100.0 - early) / (t - total)

    shares = [cost_shares(s) for s in (0, 7)]
    assert max(shares) <= 0.5  # measured: 0.41-0.44 (the first release: 0.955)


def test_rewards_are_the_survival_form_of_the_cost_and_bounded():
    """r = dt (1 - c / c_max) in [0, dt]: the return is env v2's cost-and-penalty return / c_max + T exactly."""
    dt, steps = 0.5, 40
    env = marine_formation.parallel_env(n_vessels=2, spacing=100.0, max_episode_steps=steps, decision_dt=dt)
    env.reset(seed=0)
    rate = env.task.max_cost_rate
    for _ in range(steps):
        _, rewards, *_ = env.step({a: np.ones(3) for a in env.agents})  # full thrust: the effort term at its bound
        for i, a in enumerate(env.possible_agents):
            pos, head = env.task.errors()
            cost = (np.log1p(pos[0, i] / 0.005) + 0.5 * np.log1p(abs(head[0, i]) / 1e-3)
                    + np.mean((env.task.tau_applied[0, i] / env.config.resolved.action_scale) ** 2))
            assert rewards[a] == pytest.approx(dt * (1.0 - cost / rate), rel=1e-9, abs=1e-12)
            assert 0.0 <= rewards[a] <= dt


def test_a_terminating_step_forgoes_the_rest_of_the_episode():
    env = marine_formation.parallel_env(n_vessels=2, spacing=100.0, max_episode_steps=100)
    eta = np.array([[0.0, 0.0, 0.0], [0.0, 5.0, 0.0]])  # 5 m apart: a collision at once
    env.reset(seed=0, options={"eta": eta, "nu": np.zeros((2, 3))})
    _, rewards, term, _, _ = env.step({a: np.zeros(3) for a in env.agents})
    assert all(term.values())
    # one ordinary reward, no penalty: the 99 steps not lived are forgone, and any surviving policy earns >= 0
    assert all(0.0 <= r <= env.config.resolved.decision_dt for r in rewards.values())
    with pytest.raises(RuntimeError, match="reset"):
        env.step({a: np.zeros(3) for a in env.possible_agents})


def test_the_gym_env_refuses_a_step_after_its_episode_ended():
    env = gym.make("MarineFormation-v5", max_episode_steps=2)
    env.reset(seed=0)
    for _ in range(2):
        *_, trunc, _ = env.step(np.zeros(env.action_space.shape))
    assert trunc
    with pytest.raises(RuntimeError, match="after the episode ended"):
        env.step(np.zeros(env.action_space.shape))
    env.reset(seed=1)
    env.step(np.zeros(env.action_space.shape))  # a reset starts the next episode


def _steps_until_truncation(step, reset):
    reset()
    n = 0
    while True:
        n += 1
        done = step()
        if done:
            return n


@pytest.mark.parametrize("n", [7, 1300])  # shorter and longer than the registered 1200
def test_gym_make_max_episode_steps_reaches_the_env(n):
    env = gym.make("MarineFormationResidual-v5", max_episode_steps=n)
    assert env.unwrapped.config.max_episode_steps == n
    env.reset(seed=0)
    for k in range(1, n + 1):
        _, _, term, trunc, _ = env.step(np.zeros(env.action_space.shape))
        assert not term
        assert trunc == (k == n)
        if trunc:
            break
    assert k == n


def test_every_entry_point_truncates_at_max_episode_steps():
    n = 9
    venv = gym.make_vec("MarineFormation-v5", num_envs=2, max_episode_steps=n)
    venv.reset(seed=0)
    truncs = [venv.step(np.zeros(venv.action_space.shape))[3] for _ in range(n)]
    assert not any(t.any() for t in truncs[:-1]) and truncs[-1].all()

    par = marine_formation.parallel_env(max_episode_steps=n)
    assert _steps_until_truncation(lambda: any(par.step({a: np.zeros(3) for a in par.agents})[3].values()),
                                   lambda: par.reset(seed=0)) == n

    aec = marine_formation.env(max_episode_steps=n)
    aec.reset(seed=0)
    acted, truncated_after = 0, None
    for agent in aec.agent_iter():
        _, _, term, trunc, _ = aec.last()
        if agent == "vessel_0" and trunc and truncated_after is None:
            truncated_after = acted
        if agent == "vessel_0" and not (term or trunc):
            acted += 1
        aec.step(None if term or trunc else np.zeros(3))
    assert truncated_after == n

    sb3 = SharedPolicyVecEnv(n_fleets=1, max_episode_steps=n)
    sb3.seed(0)
    sb3.reset()
    dones = [sb3.step(np.zeros((3, 3)))[2] for _ in range(n)]
    assert not any(d.any() for d in dones[:-1]) and dones[-1].all()


def test_episode_metrics_in_info_equal_metrics_py_on_the_same_rollout():
    """The env's episode metrics against formation_metrics on the recorded errors of the same episode."""
    from marine_formation.metrics import EPISODE_METRICS, fleet_summary, formation_metrics

    env = marine_formation.parallel_env(action_mode="residual", max_episode_steps=400, settle_after=100.0)
    env.reset(seed=2)
    t, eta, ref, tau = [], [], [], []
    while env.agents:
        _, _, _, _, infos = env.step({a: np.zeros(3) for a in env.agents})
        t.append(env.task.sim.t[0])
        eta.append(env.task.sim.eta[0].copy())
        ref.append(env.task.slots().eta[0])
        tau.append(env.task.tau_applied[0].copy())
    info = infos["vessel_0"]
    assert set(EPISODE_METRICS) <= set(info) and info["episode_seconds"] == pytest.approx(200.0)
    m = fleet_summary(formation_metrics(np.array(t), np.array(eta), np.array(ref), np.array(tau),
                                        env.config.resolved.action_scale, settle_after=100.0))
    assert info["formation_rms_settled"] == pytest.approx(m["pos_rms"], rel=1e-9)
    assert info["formation_max_settled"] == pytest.approx(m["pos_max"], rel=1e-9)
    assert info["formation_rms"] == pytest.approx(m["pos_rms_all"], rel=1e-9)
    assert info["heading_rms"] == pytest.approx(m["head_rms_all"], rel=1e-9)
    assert info["settling_time"] == pytest.approx(m["settle_time"]) and info["settled"]
    assert info["effort"] == pytest.approx(m["effort"], rel=1e-9)
    assert info["saturation"] == pytest.approx(m["saturated"])
    # independent check of the separation: the closest pair over the recorded states
    eta = np.array(eta)
    model = env.config.resolved.model
    d = min(_sampled_clearance(e, model.length, model.beam) for e in eta)  # brute force on the hulls
    assert info["min_separation"] == pytest.approx(d, abs=0.05)
    assert info["collisions"] == 0 and all(np.isfinite(v) for v in info.values() if isinstance(v, float))


def test_every_view_reports_the_episode_metrics_at_its_end():
    n = 6
    gym_env = gym.make("MarineFormation-v5", max_episode_steps=n)
    gym_env.reset(seed=0)
    for _ in range(n):
        _, _, term, trunc, info = gym_env.step(np.zeros(gym_env.action_space.shape))
    assert trunc and "formation_rms" in info and info["episode_seconds"] == pytest.approx(n * 0.5)

    venv = gym.make_vec("MarineFormation-v5", num_envs=2, max_episode_steps=n)
    venv.reset(seed=0)
    for k in range(n):
        _, _, _, trunc, infos = venv.step(np.zeros(venv.action_space.shape))
        assert ("formation_rms" in infos) == (k == n - 1)
    assert infos["_formation_rms"].all() and np.isfinite(infos["formation_rms"]).all()

    from stable_baselines3.common.vec_env import VecMonitor

    sb3 = VecMonitor(SharedPolicyVecEnv(n_fleets=2, max_episode_steps=n), info_keywords=("formation_rms_settled",))
    sb3.seed(0)
    sb3.reset()
    for _ in range(n):
        _, _, dones, infos = sb3.step(np.zeros((6, 3)))
    assert dones.all() and all("formation_rms_settled" in i["episode"] for i in infos)


def test_a_learner_can_observe_the_base_observer_and_the_time():
    from pettingzoo.test import parallel_api_test

    from marine_formation.control.eso_dsc import K_HAT, V_HAT

    env = marine_formation.parallel_env(action_mode="residual", observe_base_estimates=True, observe_time=True,
                                        max_episode_steps=40)
    plain = marine_formation.parallel_env(action_mode="residual", max_episode_steps=40)
    obs, _ = env.reset(seed=1)
    plain.reset(seed=1)
    for _ in range(20):
        obs, *_ = env.step({a: np.zeros(3) for a in env.agents})
        ref, *_ = plain.step({a: np.zeros(3) for a in plain.agents})
    c, task = env.config.resolved, env.task
    state = task.loop.ctrl_state
    eta_m = task.loop.eta_m
    for i, a in enumerate(env.possible_agents):
        o = obs[a]
        assert o.shape == (ref[a].shape[0] + 7,) and np.array_equal(o[:-7], ref[a])  # appended, the rest unchanged
        psi = eta_m[i, 2]
        R_T = np.array([[np.cos(psi), np.sin(psi)], [-np.sin(psi), np.cos(psi)]])
        v_hat, K_hat = state[i, V_HAT:V_HAT + 3], state[i, K_HAT:K_HAT + 3]
        a_max = c.action_scale / np.diag(c.model.M)
        assert np.allclose(o[-7:-5], R_T @ v_hat[:2] / c.scales["speed"], atol=1e-6)
        assert np.allclose(o[-4:-2], R_T @ K_hat[:2] / a_max[:2], atol=1e-6)
        assert o[-1] == pytest.approx(10.0 / c.episode_seconds)
    parallel_api_test(marine_formation.parallel_env(action_mode="residual", observe_base_estimates=True,
                                                    observe_time=True, max_episode_steps=30), num_cycles=40)
    with pytest.raises(ValueError, match="observe_base_estimates"):
        marine_formation.parallel_env(observe_base_estimates=True)


def test_the_base_history_is_the_base_commands_of_the_last_steps_and_changes_no_motion():
    """``observe_base_history=k``: after the current base command, the commands of the last k decision steps
    (newest first), checked against the expert labels the info reported at those steps; a reset fills the history
    with the first command; the motion is the same as without it."""
    from pettingzoo.test import parallel_api_test

    k, kw = 3, dict(action_mode="residual", base_controller="eso_dsc_robust", scenario="rtk", max_episode_steps=40)
    env, plain = marine_formation.parallel_env(observe_base_history=k, **kw), marine_formation.parallel_env(**kw)
    obs, infos = env.reset(seed=3)
    plain.reset(seed=3)
    block = 9 + 3 * env.task.neighbours.shape[1] + 3  # the current base command's three entries start here
    labels = [np.array([infos[a]["expert_action"] for a in env.possible_agents])]
    history = np.array([obs[a][block + 3:block + 3 + 3 * k] for a in env.possible_agents]).reshape(3, k, 3)
    assert np.allclose(np.clip(history, -1, 1), labels[0][:, None, :])  # a fresh episode: the first command, k times
    rng = np.random.default_rng(0)
    for step in range(12):
        actions = {a: rng.uniform(-1, 1, 3) for a in env.agents}
        obs, _, _, _, infos = env.step(actions)
        ref, *_ = plain.step(actions)
        labels.insert(0, np.array([infos[a]["expert_action"] for a in env.possible_agents]))
        for i, a in enumerate(env.possible_agents):
            o = obs[a]
            assert o.shape == (ref[a].shape[0] + 3 * k,)
            assert np.array_equal(np.delete(o, np.s_[block + 3:block + 3 + 3 * k]), ref[a])  # the rest unchanged
            past = np.clip(o[block + 3:block + 3 + 3 * k].reshape(k, 3), -1.0, 1.0)
            want = np.array([labels[min(h, len(labels) - 1)][i] for h in range(1, k + 1)])
            assert np.allclose(past, want, atol=1e-6), (step, a)
    assert np.array_equal(env.task.sim.eta, plain.task.sim.eta)
    parallel_api_test(marine_formation.parallel_env(observe_base_history=2, **kw), num_cycles=30)


def test_a_vector_env_refills_the_base_history_of_the_env_it_resets():
    venv = gym.make_vec("MarineFormationResidual-v5", num_envs=2, base_controller="eso_dsc_robust",
                        observe_base_history=2, max_episode_steps=5)
    obs, _ = venv.reset(seed=0)
    V, D = 3, venv.single_observation_space.shape[0] // 3
    block = 9 + 6 + 3
    for _ in range(5):
        obs, _, terminated, truncated, _ = venv.step(np.zeros(venv.action_space.shape, np.float32))
    assert truncated.all()  # the last observation of the episode: the history is the steps before
    o = obs.reshape(2, V, D)
    assert not np.allclose(o[:, :, block + 3:block + 6], o[:, :, block:block + 3])
    obs, *_ = venv.step(np.zeros(venv.action_space.shape, np.float32))  # next-step autoreset: a fresh episode
    o = obs.reshape(2, V, D)
    for h in range(2):
        assert np.array_equal(o[:, :, block + 3 + 3 * h:block + 6 + 3 * h], o[:, :, block:block + 3])


@pytest.mark.parametrize("mode", ["residual", "force"])
def test_the_thrust_history_is_the_thrust_applied_over_the_last_steps_and_changes_no_motion(mode):
    """``observe_thrust_history=k``: the thrust applied over each of the k decision steps before the current one
    (newest first), checked against ``info["tau_applied"]`` of those steps on slow thrusters (whose thrust
    lags its command, so every step differs); a reset fills it with the first; the rest of the observation and
    the motion are the same as without it."""
    from pettingzoo.test import parallel_api_test

    k = 3
    kw = dict(action_mode=mode, scenario="slow_thrusters", max_episode_steps=40,
              **({"base_controller": "eso_dsc_robust"} if mode == "residual" else {}))
    env, plain = marine_formation.parallel_env(observe_thrust_history=k, **kw), marine_formation.parallel_env(**kw)
    obs, _ = env.reset(seed=5)
    plain.reset(seed=5)
    scale = env.task.resolved.action_scale
    first = np.array([obs[a][-3 * k:] for a in env.possible_agents]).reshape(3, k, 3)
    thrust = 9 + 3 * env.task.neighbours.shape[1]
    now = np.array([obs[a][thrust:thrust + 3] for a in env.possible_agents])
    assert np.array_equal(first, np.repeat(now[:, None], k, axis=1))  # a fresh episode: the first thrust, k times
    applied = []
    rng = np.random.default_rng(1)
    for step in range(10):
        actions = {a: rng.uniform(-1, 1, 3) for a in env.agents}
        obs, _, _, _, infos = env.step(actions)
        ref, *_ = plain.step(actions)
        applied.insert(0, np.array([infos[a]["tau_applied"] for a in env.possible_agents]) / scale)
        for i, a in enumerate(env.possible_agents):
            assert np.array_equal(obs[a][:-3 * k], ref[a])
            past = obs[a][-3 * k:].reshape(k, 3)
            want = np.array([applied[h][i] if h < len(applied) else now[i] for h in range(1, k + 1)])
            assert np.allclose(past, np.clip(want, -OBS_CLIP, OBS_CLIP), atol=1e-5), (step, a)
            assert np.allclose(obs[a][thrust:thrust + 3], applied[0][i], atol=1e-5)
    assert np.abs(np.diff(np.array(applied), axis=0)).max() > 1e-3  # the lagging thrust moved between steps
    assert np.array_equal(env.task.sim.eta, plain.task.sim.eta)
    parallel_api_test(marine_formation.parallel_env(observe_thrust_history=2, **kw), num_cycles=30)
