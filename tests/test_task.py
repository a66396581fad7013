"""The learning task (issue 10): a reward per simulated second that sees the steady state and never pays for
ending early, and one meaning of ``max_episode_steps`` in every entry point."""

import gymnasium as gym
import numpy as np
import pytest

import marine_formation
from marine_formation.envs.sb3 import SharedPolicyVecEnv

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
    returns = [_episode(zero, mode="residual", decision_dt=dt, seed=seed)[0] / EPISODE for dt in (0.1, 0.5, 1.0)]
    assert max(returns) - min(returns) <= 0.05 * abs(np.mean(returns))  # measured: within 0.3 %


def test_the_steady_state_carries_most_of_the_expert_return():
    shares = [(lambda r: r[1] / r[0])(_episode(zero, mode="residual", seed=s)) for s in (0, 7)]
    assert max(shares) <= 0.5  # measured: 0.41-0.44 (the first release: 0.955)


def test_a_terminating_step_pays_for_the_rest_of_the_episode():
    env = marine_formation.parallel_env(n_vessels=2, spacing=100.0, max_episode_steps=100)
    eta = np.array([[0.0, 0.0, 0.0], [0.0, 5.0, 0.0]])  # 5 m apart: a collision at once
    env.reset(seed=0, options={"eta": eta, "nu": np.zeros((2, 3))})
    _, rewards, term, _, _ = env.step({a: np.zeros(3) for a in env.agents})
    rate = env.task.max_cost_rate
    assert all(term.values())
    # no surviving policy can earn less than -rate per second over the 99 remaining steps
    assert all(r <= -rate * 99 * env.config.decision_dt for r in rewards.values())
    assert all(r >= -rate * 100 * env.config.decision_dt - 1e-9 for r in rewards.values())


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
    env = gym.make("MarineFormationResidual-v1", max_episode_steps=n)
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
    venv = gym.make_vec("MarineFormation-v1", num_envs=2, max_episode_steps=n)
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
