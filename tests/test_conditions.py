"""Realistic conditions, each model against an independent fact: noise statistics and the bias's correlation
time, update rate, latency and dropouts; thruster presets; Froude scaling of load periods; sea states; plant
variation and model mismatch; the scenario suite through every entry point and the library checkers."""

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

import marine_formation
from marine_formation.actuators import Actuator, thruster_preset
from marine_formation.closed_loop import ClosedLoop
from marine_formation.disturbances import (MOMENT_ARM, WAVE_BAND, DisturbanceProcess, PaperLoad, Sea, WaveLoad,
                                          peak_period, sea_state)
from marine_formation.dynamics import evaluate_load
from marine_formation.envs.config import FormationConfig
from marine_formation.envs.task import FormationTask
from marine_formation.params import cybership2, northern_clipper
from marine_formation.sensors import SENSOR_PRESETS, Sensor, sensor_preset
from marine_formation.sim import Simulator
from marine_formation.trajectories import Mission, StraightLine


def _drifting_loop(sensor, n_envs=1, dt=0.1, speed=1.0):
    """Vessels gliding north at ``speed`` with no load and no thrust (a known true state), seen by ``sensor``."""
    model = northern_clipper()
    sim = Simulator(model, n_envs, 1, dt=dt)
    mission = Mission(StraightLine(), np.zeros((1, 3)))
    loop = ClosedLoop(sim, mission, None, Actuator(), sensor, dt, model.tau_max, horizon=100_000)
    nu0 = np.zeros((n_envs, 1, 3))
    nu0[..., 0] = speed
    loop.reset(np.arange(n_envs), [np.random.default_rng(k) for k in range(n_envs)], np.zeros((n_envs, 1, 3)), nu0)
    return loop


def _errors(loop, periods):
    out = []
    for _ in range(periods):
        loop.step(1)
        out.append(np.concatenate([loop.eta_m - loop.sim.state.eta, loop.nu_m - loop.sim.state.nu], axis=1))
    return np.array(out)  # (periods, envs, 6)


def test_the_bias_is_gauss_markov_with_the_stated_deviation_and_correlation_time():
    T, std = 5.0, (0.4, 0.01, 0.1, 0.002)
    loop = _drifting_loop(Sensor(bias_std=std, bias_time_constant=(T,) * 4), n_envs=40)
    err = _errors(loop, 2000)  # 200 s = 40 correlation times, 40 envs
    expected = np.array(std)[[0, 0, 1, 2, 2, 3]]
    assert np.allclose(err.reshape(-1, 6).std(axis=0), expected, rtol=0.1)
    lag = int(T / 0.1)  # the autocorrelation of a first-order Gauss-Markov process at one T is exp(-1)
    corr = np.mean(err[:-lag] * err[lag:], axis=(0, 1)) / expected ** 2
    assert np.allclose(corr, math.exp(-1.0), atol=0.1)
    assert np.allclose(np.mean(err[:-1] * err[1:], axis=(0, 1)) / expected ** 2, math.exp(-0.1 / T), atol=0.05)


def test_updates_arrive_at_the_stated_rate_and_latency():
    # no noise: between updates the output is held; at update k it is the true state of `latency` earlier
    loop = _drifting_loop(Sensor(update_period=(1.0, 0.5, 1.0, 0.1), latency=(0.3, 0.0, 0.2, 0.0)), speed=2.0)
    history, outputs, tags = [loop.sim.state.eta[0].copy()], [], []
    for _ in range(60):
        loop.step(1)
        history.append(loop.sim.state.eta[0].copy())
        outputs.append(loop.eta_m[0].copy())
        tags.append(np.concatenate([loop.eta_t[0], loop.nu_t[0]]))
    history, outputs, tags = np.array(history), np.array(outputs), np.array(tags)
    for q in range(1, 61):
        last_update = (q // 10) * 10  # position: every 10 periods
        delayed = history[max(last_update - 3, 0), 0]
        assert outputs[q - 1, 0] == pytest.approx(delayed, abs=1e-12), q
        # the time tag is when that sample was taken; heading every 5 periods, no latency; yaw rate every period
        assert tags[q - 1] == pytest.approx(0.1 * np.array([max(last_update - 3, 0)] * 2 + [(q // 5) * 5]
                                                           + [max(last_update - 2, 0)] * 2 + [q]), abs=1e-12), q


def test_dropouts_hold_the_output_at_the_stated_rate():
    p = 0.3
    loop = _drifting_loop(Sensor(noise_std=(0.1, 0.0, 0.0, 0.0), dropout=(p, 0.0, 0.0, 0.0)), n_envs=20)
    north = []
    for _ in range(500):
        loop.step(1)
        north.append(loop.eta_m[:, 0].copy())
    held = np.diff(np.array(north), axis=0) == 0.0  # a fresh noisy sample never repeats the last one exactly
    assert held.mean() == pytest.approx(p, abs=0.03)
    assert not held[:, :, None].all(axis=0).any()


def test_presets_carry_the_cited_orders_of_magnitude_and_froude_scale():
    rtk, dgps = SENSOR_PRESETS["rtk"], SENSOR_PRESETS["dgps"]
    total = lambda s: np.hypot(s.noise_std, s.bias_std)  # noqa: E731
    assert 0.01 <= total(rtk)[0] <= 0.02 and 0.5 <= total(dgps)[0] <= 1.0  # m, the orientation
    assert 1e-3 <= total(rtk)[1] <= 3e-3 and 1e-3 <= total(dgps)[1] <= 3e-3  # rad
    assert 0.02 <= rtk.noise_std[2] <= 0.05 and 0.02 <= dgps.noise_std[2] <= 0.05  # m/s
    assert SENSOR_PRESETS["perfect"].ideal
    model = sensor_preset("rtk", 70.0)
    assert model.noise_std[0] == pytest.approx(rtk.noise_std[0] / 70) and \
        model.update_period[0] == pytest.approx(rtk.update_period[0] / math.sqrt(70))
    with pytest.raises(ValueError, match="unknown sensor preset 'gps'"):
        sensor_preset("gps")
    with pytest.raises(ValueError, match="whole multiples of the control period"):
        _drifting_loop(Sensor(latency=(0.15, 0, 0, 0)))
    with pytest.raises(ValueError, match="dropout must be 4 finite numbers >= 0 and <= 0.99"):
        Sensor(dropout=(1.0, 0, 0, 0))


def test_the_policy_and_the_expert_read_the_same_measurement():
    env = marine_formation.parallel_env(scenario="dgps", action_mode="residual")
    env.reset(seed=4)
    for _ in range(5):
        _, _, _, _, infos = env.step({a: np.zeros(3) for a in env.agents})
    task = env.task
    measured = np.stack([infos[a]["measurement"][1:4] for a in env.possible_agents])
    assert np.array_equal(measured, task.loop.eta_m)  # what the observation is built from
    assert np.abs(measured - task.sim.state.eta).max() > 0.05  # and it is not the truth


@pytest.mark.parametrize("preset, ramp, lag", [("dp", 15.0, 2.0), ("slow", 30.0, 5.0)])
def test_thruster_presets_reach_full_thrust_in_the_stated_time(preset, ramp, lag):
    model = northern_clipper()
    rate, T = thruster_preset(preset, model.tau_max)
    assert np.allclose(model.tau_max / rate, ramp) and np.allclose(T, lag)
    loop = _drifting_loop(Sensor())
    loop.actuator = Actuator(model.tau_max, rate, T)
    loop._records()
    loop.actions[:] = 1.0
    thrust = np.array([(loop.step(1), loop.tau_applied[0, 0])[1] for _ in range(int((ramp + 6 * lag) / 0.1))])
    t95 = 0.1 * (np.argmax(thrust >= 0.95 * model.tau_max[0]) + 1)
    assert ramp <= t95 <= ramp + 4 * lag  # the ramp, then the lag catches up
    small, _ = thruster_preset(preset, cybership2().tau_max, 70.0)
    assert np.allclose(cybership2().tau_max / small, ramp / math.sqrt(70))  # Froude-scaled time


def test_every_load_period_is_froude_scaled():
    ship, model = northern_clipper(), cybership2()
    for spec in [(PaperLoad(),), (WaveLoad(period_range=(10.0, 10.0)),)]:
        omegas = []
        for m in (ship, model):
            d = DisturbanceProcess(spec, m, 1, 1)
            d.sample(0, np.random.default_rng(0))
            omegas.append(d.field.omega[0, 0])
        assert omegas[1] / omegas[0] == pytest.approx(math.sqrt(70.0))  # T_model = T_ship / sqrt(lambda)
    d = DisturbanceProcess("paper", ship, 1, 1)
    d.sample(0, np.random.default_rng(0))
    assert d.field.omega[0, 0] == pytest.approx(math.pi / 100)  # the paper preset stays eq. 35 on the ship


def test_sea_states_grow_and_their_yaw_moments_fit_the_hull():
    ship = northern_clipper()
    sizes = []
    for name in ("calm", "moderate", "rough"):
        d = DisturbanceProcess(sea_state(name), ship, 200, 1)
        d.sample(range(200), [np.random.default_rng(k) for k in range(200)])
        force = np.hypot(d.gm.mean[:, 0], d.gm.mean[:, 1])
        moment = np.abs(d.gm.mean[:, 2])
        sizes.append((force.mean(), moment.mean(), d.field.current.std()))
        # a moment of the force on a lever of about a tenth of the hull (the wind estimate of disturbances.py)
        assert 0.05 * ship.length < moment.mean() / force.mean() < 0.2 * ship.length
    assert sizes[0][0] < sizes[1][0] < sizes[2][0] and sizes[0][1] < sizes[1][1] < sizes[2][1]
    # rough: the mean wind 0.5 rho_a V^2 C_Y A_L ~ 9e4 N beam-on at 15 m/s (disturbances.MOMENT_ARM's estimate)
    assert 4e4 < sizes[2][0] < 1e5
    # the rough current stays in its stated 0.2-0.6 m/s while it varies
    d = DisturbanceProcess(sea_state("rough"), ship, 20, 1)
    d.sample(range(20), [np.random.default_rng(k) for k in range(20)])
    rng, speeds = np.random.default_rng(0), []
    for _ in range(2000):  # 2000 x 30 s: a hundred correlation times
        d.advance(30.0, rng.standard_normal((20, 1, d.noise_dim)))
        speeds.append(np.hypot(*d.field.current.T))
    speeds = np.array(speeds)
    assert speeds.min() >= 0.2 - 1e-12 and speeds.max() <= 0.6 + 1e-12 and speeds.std() > 0.05


def _beam_sea_sway(hs: float, seconds: float = 1200.0, n_envs: int = 6) -> float:
    """RMS of a free vessel's sway motion in the wave band, heading north in waves travelling east (beam seas,
    no drift, no wind, no thrust)."""
    sea = Sea(hs, drift_coefficient=(0.0, 0.0), drift_sigma=0.0, direction_range=(math.pi / 2, math.pi / 2))
    sim = Simulator(northern_clipper(), n_envs, 1, dt=0.1, disturbance=(sea,))
    sim.reset(np.arange(n_envs), rngs=[np.random.default_rng(k) for k in range(n_envs)], eta=np.zeros((n_envs, 1, 3)),
              nu=np.zeros((n_envs, 1, 3)))
    east = []
    for _ in range(int(seconds / 0.1)):
        sim.step_unchecked(np.zeros((n_envs, 3)), 1)
        east.append(sim.state.eta[:, 1].copy())
    y = np.array(east)[len(east) // 6:]
    y = y - y.mean(axis=0)
    omega = np.fft.rfftfreq(y.shape[0], 0.1) * 2 * math.pi
    band = omega > 0.3 * 2 * math.pi / peak_period(hs)  # the wave band, without the start's slow drift
    return float(np.fft.irfft(np.fft.rfft(y, axis=0) * band[:, None], n=y.shape[0], axis=0).std(axis=0).mean())


def test_a_hull_in_beam_seas_moves_with_the_water():
    # linear theory, long-wave limit: the sway RAO is 1, so the sway's RMS is the sea surface's, Hs / 4, over the
    # spectrum's share in the simulated band (97 %); Hs 4 m: a significant sway amplitude of about 2 m
    for hs in (2.0, 4.0):
        lo, hi = WAVE_BAND
        share = math.exp(-1.25 / hi ** 4) - math.exp(-1.25 / lo ** 4)  # the ITTC spectrum's cumulative
        assert _beam_sea_sway(hs) == pytest.approx(hs / 4 * math.sqrt(share), rel=0.05)


def test_the_mean_wave_drift_follows_the_encounter_angle_at_the_published_scale():
    ship, hs, rho_g = northern_clipper(), 4.0, 1025.0 * 9.81
    d = DisturbanceProcess((Sea(hs, drift_sigma=0.0, direction_range=(0.0, 0.0)),), ship, 40, 1)  # waves go north
    d.sample(range(40), [np.random.default_rng(k) for k in range(40)])
    d.field.wave_amp[:] = 0.0  # the mean drift alone
    unit = rho_g * hs ** 2 / 16  # N/m: the drift per metre of a wall-sided hull in full reflection (C = 1)
    for beta, (cx, cy, cn) in {0.0: (1, 0, 0), math.pi / 2: (0, 1, 0), math.pi / 4: (0.5, 0.5, 1)}.items():
        load = evaluate_load(d.field, np.zeros(40), np.full(40, -beta))  # heading -beta: encounter angle beta
        c = load[:, 1] / (unit * ship.length) if cy else load[:, 0] / (unit * ship.beam)
        assert np.all((0.3 / 2 ** (cy * cx > 0) <= c) & (c <= 0.6))  # the coefficient's published range 0.3-0.6
        if cx and cy:  # quartering: the yaw moment of the sway drift on the wind's lever, zero head or beam on
            assert load[:, 2] == pytest.approx(2 * MOMENT_ARM * ship.length * load[:, 1], rel=1e-12)
        if not cx:
            assert np.allclose(load[:, 0], 0.0, atol=1e-6) and np.allclose(load[:, 2], 0.0, atol=1e-3)


def test_model_mismatch_changes_the_controller_model_only():
    task = FormationTask(FormationConfig.build(scenario="mismatch", action_mode="residual"), 1)
    plant = northern_clipper()
    assert np.allclose(task.base.params.M, 0.75 * plant.M)
    heavy = FormationTask(FormationConfig.build(scenario="mismatch_heavy", action_mode="residual"), 1)
    assert np.allclose(heavy.base.params.M, 1.25 * plant.M)
    assert np.array_equal(task.sim.plant[0][0], plant.M) and np.array_equal(task.sim.plant[2][0],
                                                                             plant.damping_stack)
    assert task.resolved.model.name == plant.name


def test_plant_variation_draws_each_vessel_a_scaled_plant_that_integrates_like_the_scaled_model():
    cfg = FormationConfig.build(plant_variation={"mass": (0.8, 1.2), "damping": (0.5, 1.5)}, disturbance="none",
                                n_vessels=3)
    task = FormationTask(cfg, 2)
    task.reset(None, [np.random.default_rng(1), np.random.default_rng(2)])
    M = task.sim.plant[0]
    factors = M[:, 0, 0] / northern_clipper().M[0, 0]
    assert np.all((0.8 <= factors) & (factors <= 1.2)) and len(np.unique(factors)) == 6
    d_factors = task.sim.plant[2][:, 0, 0, 0] / northern_clipper().D_linear[0, 0]
    # the first vessel's plant integrates exactly like a simulator of the scaled model
    alone = Simulator(northern_clipper().scaled(factors[0], d_factors[0]), 1, 1, dt=0.1)
    alone.reset(eta=task.sim.eta[:1, :1], nu=task.sim.nu[:1, :1])
    tau = np.array([[[3e5, -1e5, 2e6]]])
    both = np.zeros((2, 3, 3))
    both[0, 0] = tau[0, 0]
    for _ in range(50):
        alone.step(tau)
        task.sim.step(both)
    assert np.allclose(alone.eta[0, 0], task.sim.eta[0, 0], rtol=0, atol=1e-9)
    again = FormationTask(cfg, 2)
    again.reset(None, [np.random.default_rng(1), np.random.default_rng(2)])
    assert np.array_equal(again.sim.plant[0], M)  # reproducible from the seeds


def test_scenarios_are_listed_versioned_and_overridable():
    names = marine_formation.scenario_names()
    assert {"nominal", "paper", "rtk", "dgps", "slow_thrusters", "mismatch", "mismatch_heavy", "rough_sea", "hard",
            "fleet10"} <= set(names)
    assert all(marine_formation.get_scenario(n).version >= 1 for n in names)
    env = marine_formation.parallel_env(scenario="hard", sensor="perfect")  # an explicit option wins
    assert env.config.resolved.sensor.ideal and env.config.resolved.thrust_time_constant is not None
    assert env.config.scenario == "hard"
    with pytest.raises(ValueError, match="unknown scenario 'stormy'.*nominal"):
        marine_formation.parallel_env(scenario="stormy")
    assert gym.make("MarineFormation-v5", scenario="fleet10").unwrapped.config.n_vessels == 10
    venv = gym.make_vec("MarineFormation-v5", num_envs=2, vectorization_mode="vector_entry_point", scenario="rtk")
    assert venv.unwrapped.task.resolved.sensor is SENSOR_PRESETS["rtk"]
    from marine_formation.envs.sb3 import SharedPolicyVecEnv

    sb3 = SharedPolicyVecEnv(n_fleets=1, scenario="slow_thrusters")
    assert sb3.task.resolved.thrust_rate_limit is not None
    aec = marine_formation.env(scenario="dgps")
    assert aec.unwrapped.config.resolved.sensor is SENSOR_PRESETS["dgps"]


@pytest.mark.parametrize("model", list(marine_formation.VESSEL_MODELS))
def test_every_model_runs_every_scenario_at_its_froude_scaled_rates(model):
    lam = marine_formation.get_vessel_model(model).froude_scale
    for name in marine_formation.scenario_names():
        env = marine_formation.parallel_env(model=model, scenario=name, max_episode_steps=12)
        c = env.config.resolved
        # the full-scale periods over sqrt(lambda): 0.1 s physics and control, 0.5 s decisions
        assert (c.physics_dt, c.control_dt, c.decision_dt) == pytest.approx(np.array([0.1, 0.1, 0.5]) / lam ** 0.5)
        full = sensor_preset(env.config.sensor or "perfect")
        assert np.allclose(c.sensor.periods("update_period", c.control_dt), full.periods("update_period", 0.1))
        env.reset(seed=3)
        for _ in range(12):
            _, rewards, _, _, infos = env.step({a: env.action_space(a).sample() for a in env.agents})
        assert all(np.isfinite(r) for r in rewards.values()), (model, name)
        assert not any(i["diverged"] for i in infos.values()), (model, name)


@pytest.mark.parametrize("name", marine_formation.scenario_names())
def test_every_scenario_passes_the_pettingzoo_and_gymnasium_checkers(name):
    parallel_api_test(marine_formation.parallel_env(scenario=name, max_episode_steps=30), num_cycles=30)
    check_env(gym.make("MarineFormationResidual-v5", scenario=name, max_episode_steps=30).unwrapped,
              skip_render_check=True)


def _observer_pair_commands(hold_every: int, periods: int = 400):
    """Commands of the robust ESO + DSC with and without the sample-aware observer on one measurement
    sequence (a vessel in a noisy drift; the measurement refreshed every ``hold_every`` periods)."""
    from marine_formation.control import ESODSC

    model = northern_clipper()
    mission = Mission(StraightLine(speed=1.0), np.zeros((1, 3)))
    rng = np.random.default_rng(7)
    aware = ESODSC(model, mission, gains="robust", use_velocity=True, sample_aware=True)
    plain = ESODSC(model, mission, gains="robust", use_velocity=True)
    out, states = [], []
    eta = np.array([[3.0, -2.0, 0.1]])
    held, tag = eta.copy(), np.zeros((1, 3))
    for k in range(periods):
        t = 0.1 * k
        eta = eta + [[0.1, 0.0, 0.0]]
        if k % hold_every == 0:
            held, tag = eta + rng.normal(0.0, [0.05, 0.05, 1e-3]), np.full((1, 3), t)
        tau = np.array([[1e4, -2e4, 1e5]])
        ref = mission.reference(np.array([t]))
        a = aware.act(np.array([t]), held, tau, ref, nu=np.array([[1.0, 0.0, 0.0]]), eta_t=tag)
        b = plain.act(np.array([t]), held, tau, ref, nu=np.array([[1.0, 0.0, 0.0]]))
        out.append((a.copy(), b.copy()))
        states.append(aware.estimates()["K_hat"][0, 0].copy())
    return np.array(out), np.array(states)


def test_the_sample_aware_observer_is_the_imex_observer_when_every_sample_is_new():
    commands, _ = _observer_pair_commands(hold_every=1)
    scale = np.abs(commands[:, 1]).max()
    assert np.abs(commands[:, 0] - commands[:, 1]).max() < 1e-9 * scale  # the same equations, reordered


def _observer_lag(latency_aware: bool, d: int = 2, speed: float = 1.0, periods: int = 3000) -> np.ndarray:
    """The robust observer's position estimate minus the truth, for a vessel gliding north at ``speed`` (no
    load, no thrust) measured exactly but ``d`` periods late (time-tagged), over the last 100 periods."""
    from marine_formation.control import ESODSC

    mission = Mission(StraightLine(speed=1.0), np.zeros((1, 3)))
    obs = ESODSC(northern_clipper(), mission, gains="robust", use_velocity=True, sample_aware=True,
                 latency_aware=latency_aware)
    errors = []
    for k in range(periods):
        t, tag = 0.1 * k, 0.1 * max(k - d, 0)
        eta = np.array([[speed * tag, 0.0, 0.0]])
        obs.act(np.array([t]), eta, np.zeros((1, 3)), mission.reference(np.array([t])),
                nu=np.array([[speed, 0.0, 0.0]]), eta_t=np.full((1, 3), tag))
        errors.append(obs.estimates()["eta_hat"][0, 0, 0] - speed * t)
    return np.array(errors[-100:])


def test_a_latency_aware_observer_removes_the_lag_of_time_tagged_samples():
    # closed form: an observer that takes a sample d late as current trails a vessel at speed U by U d
    assert _observer_lag(False) == pytest.approx(-0.2, abs=2e-3)  # U d = 1 m/s x 0.2 s
    assert np.abs(_observer_lag(True)).max() < 1e-6  # compensated: the estimate is where the vessel is now


def test_the_sample_aware_observer_does_not_correct_on_a_held_sample():
    commands, k_hat = _observer_pair_commands(hold_every=10)
    steps = np.abs(np.diff(k_hat, axis=0)).max(axis=1)
    corrected = np.arange(1, len(k_hat)) % 10 == 0  # k_hat[k] - k_hat[k - 1] moves only at a new sample
    assert np.all(steps[~corrected[:len(steps)]] == 0.0) and np.all(steps[corrected[:len(steps)]] > 0.0)
    assert np.abs(commands[:, 0] - commands[:, 1]).max() > 0.0  # and the plain observer does correct


def _robust_expert_rms(seconds: float = 300.0, seeds: int = 4, **options) -> np.ndarray:
    """Settled formation RMS [m] of ``eso_dsc_robust`` (the residual env, zero action), per seed from 10 000."""
    env = gym.make_vec("MarineFormationResidual-v5", num_envs=seeds, vectorization_mode="vector_entry_point",
                       base_controller="eso_dsc_robust", decision_dt=0.1, max_episode_steps=int(seconds / 0.1),
                       **options)
    env.reset(seed=10_000)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    while True:
        _, _, term, trunc, info = env.step(zero)
        if (term | trunc).all():
            return np.asarray(info["formation_rms_settled"])


def test_the_robust_expert_compensates_the_rtk_latency():
    # the target: on rtk within 1.3x of its perfect-sensor result (uncompensated it was 2x: 0.254 / 0.123)
    perfect, rtk = _robust_expert_rms(sensor="perfect"), _robust_expert_rms(scenario="rtk")
    assert rtk.mean() < 1.3 * perfect.mean()
    # rtk's timing alone, no noise: uncompensated it cost 2x (the audit: 0.247 against 0.126 m); what remains is
    # the load's change over the 0.1 s the controller cannot know yet (measured +8 %)
    late = _robust_expert_rms(sensor=Sensor(latency=(0.1, 0.0, 0.1, 0.0)))
    assert late.mean() < 1.15 * perfect.mean()


def test_the_suite_mismatch_is_the_harmful_direction():
    # a controller built too light under-commands; pd, which uses D, also suffers an overestimated damping
    nominal, harmful = _robust_expert_rms(), _robust_expert_rms(scenario="mismatch")
    assert harmful.mean() > 1.1 * nominal.mean() and _robust_expert_rms(scenario="mismatch_heavy").mean() < \
        nominal.mean()


def test_the_wave_filter_is_the_notch_it_states():
    # the discrete notch against its continuous frequency response: gain 1 at DC and far above, zeta_zero /
    # zeta_pole at the notch frequency (Tustin's warping is 0.05 % there at 0.1 s)
    from marine_formation.control.eso_dsc import _notch

    w0, zz, zp, H = 2 * np.pi / 8.0, 0.05, 1.0, 0.1
    s = np.zeros(2)
    assert [_notch(1.0, H, w0, zz, zp, s, 0) for _ in range(2000)][-1] == pytest.approx(1.0, abs=1e-9)  # DC
    for omega, expected in ((w0, zz / zp), (0.5 * w0, None), (3 * w0, None)):
        s = np.zeros(2)
        t = np.arange(40_000) * H
        y = np.array([_notch(x, H, w0, zz, zp, s, 0) for x in np.sin(omega * t)])
        gain = np.abs(y[20_000:]).max()
        if expected is None:
            r = omega / w0
            expected = abs(complex(1 - r * r, 2 * zz * r) / complex(1 - r * r, 2 * zp * r))
        assert gain == pytest.approx(expected, rel=0.02), omega


def test_the_robust_expert_filters_the_waves(monkeypatch):
    # in Beaufort 5 the unfiltered law chases the first-order wave motion into saturation. Env v4 (each vessel's
    # own mean wind): 2.8 m against 0.50 m filtered, 6 seeds. v5 (one wind per fleet), 10 seeds from 10000, 300 s:
    # 0.279 against 0.173 m (1.6x), its low-frequency part 0.236 against 0.091 m, saturation 0.20 against 0.13; on
    # these 4 seeds 1.8x. The filter costs nominal conditions nothing measurable (0.115 against 0.117 m)
    import marine_formation.control.eso_dsc as eso_dsc

    filtered = _robust_expert_rms(scenario="moderate_sea")
    monkeypatch.setattr(eso_dsc, "ROBUST_WAVE_FILTER", (1e9, 1.0, 1.0))  # zeros on the poles: no filter
    assert 1.5 * filtered.mean() < _robust_expert_rms(scenario="moderate_sea").mean()
