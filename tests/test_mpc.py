"""The MPC reference: its prediction model is the plant's equations (pinned to the compiled dynamics), it
keeps its thrust inside the limits and holds a slot."""

import numpy as np
import pytest

pytest.importorskip("casadi")

import gymnasium as gym  # noqa: E402

import marine_formation  # noqa: E402,F401
from marine_formation.control.mpc import FormationMPC, casadi_dynamics  # noqa: E402
from marine_formation.dynamics import nu_dot  # noqa: E402
from marine_formation.envs import MeasurementObservation  # noqa: E402
from marine_formation.frames import body_to_ned  # noqa: E402


def test_the_prediction_model_is_the_compiled_plant(model):
    f = casadi_dynamics(model)
    rng = np.random.default_rng(0)
    s = model.speed_scale
    for _ in range(30):
        eta = rng.normal(0, [50, 50, 2])
        nu = rng.normal(0, [2 * s, 0.5 * s, 0.05 / s])
        tau, d = rng.normal(0, 0.3, 3) * model.tau_max, rng.normal(0, 0.1, 3) * model.tau_max
        x_dot = np.asarray(f(np.concatenate([eta, nu]), tau, d)).reshape(-1)
        expected = nu_dot(eta, nu, tau + d, model)
        assert np.allclose(x_dot[3:], expected, rtol=1e-10, atol=1e-12 * np.abs(expected).max())
        assert np.allclose(x_dot[:3], body_to_ned(eta[2], nu), rtol=1e-12, atol=1e-12)


def test_the_mpc_holds_its_slots_within_the_thrust_and_rate_limits():
    env = MeasurementObservation(gym.make("MarineFormation-v5", scenario="slow_thrusters", max_episode_steps=300))
    cfg = env.unwrapped.config.resolved
    mpc = FormationMPC(cfg.expert_model, cfg.mission, action_scale=cfg.action_scale, thrust_rate_limit=cfg.thrust_rate_limit,
                       thrust_time_constant=cfg.thrust_time_constant)
    obs, _ = env.reset(seed=3)
    info, commanded = {}, []
    for _ in range(300):
        action, _ = mpc.predict(obs)
        commanded.append(action.copy())
        obs, _, term, trunc, info = env.step(action)
        assert not term
    assert np.abs(np.array(commanded)).max() <= 1.0  # the command never asks beyond the limits
    assert info["formation_rms_settled"] < 0.5  # measured: ~0.05 m; the default gains' ESO + DSC: 44 m
    assert mpc.solve_time_summary()["solves"] == 300 * 3


def test_the_mpc_is_not_a_loop_stage():
    from marine_formation.trajectories import Mission, StraightLine

    mpc = FormationMPC("northern_clipper", Mission(StraightLine(), np.zeros((1, 3))))
    with pytest.raises(ValueError, match="not a compiled stage"):
        _ = mpc.stage


def test_an_unconverged_solve_is_counted_and_replaced_by_the_shifted_plan_or_the_held_thrust():
    """IPOPT stopped after one iteration (max_iter=1: 'Maximum_Iterations_Exceeded') is a real failed solve: its
    iterate is never applied; the command is the last converged plan's thrust for the current step, or, before
    any converged plan, the thrust applied, held."""
    from marine_formation.trajectories import Mission, StraightLine

    mission = Mission(StraightLine(speed=1.0), np.zeros((1, 3)))
    good = FormationMPC("northern_clipper", mission)
    crippled = FormationMPC("northern_clipper", mission, max_iter=1)
    eta, nu = np.array([[[5.0, -3.0, 0.2]]]), np.array([[[0.5, 0.1, 0.0]]])
    applied = np.array([[[1.0e5, -2.0e4, 3.0e5]]])
    tau = crippled.act(np.zeros(1), eta, applied, nu=nu)
    assert crippled.solver_failures == 1 and not crippled.converged()
    assert np.array_equal(tau, applied)  # no plan yet: the thrust applied, held
    first = good.act(np.zeros(1), eta, applied, nu=nu)
    assert good.converged() and good.solver_failures == 0
    plan = good._plans[0][1]
    good._solver = crippled._solver  # the same problem, solved by the one-iteration IPOPT from now on
    later = good.act(np.array([good.step * 1.5]), eta, applied, nu=nu)  # inside the plan's second step
    assert good.solver_failures == 1
    assert np.allclose(later[0, 0], np.clip(plan[1], -good.thrust_limit, good.thrust_limit))
    assert np.allclose(first[0, 0], np.clip(plan[0], -good.thrust_limit, good.thrust_limit))
    past = good.act(np.array([good.step * (good.horizon + 1)]), eta, applied, nu=nu)  # beyond the plan
    assert np.array_equal(past, applied)


def test_saturation_counts_the_mpcs_interior_point_solutions_at_the_limit():
    """IPOPT stops just inside its bounds: in the moderate sea the MPC's thrust sits at 0.999-1 of the limit. The
    episode's saturation (worst vessel's share of decision steps at SATURATION_FRACTION of a limit or more) is the
    share computed here from the applied thrust, and the old rule (1 - 1e-12) missed those steps."""
    from marine_formation.benchmark.run import BenchmarkConfig, make_env
    from marine_formation.metrics import SATURATION_FRACTION
    from marine_formation.policies import resolve

    config = BenchmarkConfig(("moderate_sea",), ("mpc",), seeds=1, seconds=30.0)
    spec = resolve("mpc")
    env = make_env("moderate_sea", spec.env_options, config)
    policy = spec.build(env)
    limit = env.unwrapped.config.resolved.action_scale
    obs, _ = env.reset(seed=10_000)
    shares, done = [], False
    while not done:
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        shares.append(np.abs(env.unwrapped.task.tau_applied[0] / limit).max(axis=-1))  # per vessel
        done = terminated or truncated
    shares = np.array(shares)
    assert info["saturation"] == pytest.approx(float((shares >= SATURATION_FRACTION).mean(axis=0).max()))
    assert info["saturation"] > 0.5
    assert (shares >= 1.0 - 1e-12).mean(axis=0).max() < info["saturation"]
