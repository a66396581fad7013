import math

import numpy as np
import pytest

from marine_formation.disturbances import BiasLoad, DisturbanceProcess, OceanCurrent, PaperLoad, WaveLoad
from marine_formation.dynamics import evaluate_load
from marine_formation.params import cybership2, northern_clipper
from marine_formation.sim import Simulator


def eq35(t):
    s = math.sin(math.pi * t / 100)
    return 1e6 * np.array([0.05 * s + 0.02, 0.03 * s, 0.01 * s + 0.01])


def test_paper_load_is_eq35_exactly_at_any_heading():
    proc = DisturbanceProcess("paper", northern_clipper(), 1, 2)
    proc.sample(0, np.random.default_rng(0))
    for t in (0.0, 13.7, 50.0, 1234.5):
        load = evaluate_load(proc.field, np.full(2, t), np.array([0.0, 2.0]))
        assert np.allclose(load, eq35(t), rtol=1e-12, atol=1e-9)


def test_loads_scale_with_the_vessel_model():
    proc = DisturbanceProcess("paper", cybership2(), 1, 1)
    proc.sample(0, np.random.default_rng(0))
    load = evaluate_load(proc.field, np.array([0.0]), np.array([0.0]))[0]
    # eq. 35's amplitudes on the Northern Clipper (76.2 m) scaled to the 87.9 m ship CyberShip II's 1.255 m models
    # at 1:70 (forces with length^3, moments with length^4), then to the model by 70^3 and 70^4
    ship = 1.255 * 70 / 76.2
    assert load[0] == pytest.approx(0.02e6 * ship**3 / 70**3) and load[2] == pytest.approx(0.01e6 * ship**4 / 70**4)


def test_bias_is_earth_fixed_and_rotated_into_the_body_frame():
    proc = DisturbanceProcess(BiasLoad(mean_range=(0.05, 0.05), sigma=0.0), northern_clipper(), 1, 1)
    proc.sample(0, np.random.default_rng(3))
    b = proc.field.ned_bias[0]
    for psi in (0.0, 0.8, -2.5):
        c, s = math.cos(psi), math.sin(psi)
        expected = [c * b[0] + s * b[1], -s * b[0] + c * b[1], b[2]]
        assert np.allclose(evaluate_load(proc.field, [0.0], [psi])[0], expected)
    assert np.hypot(b[0], b[1]) == pytest.approx(0.05e6)


def test_gauss_markov_bias_has_its_stationary_statistics():
    model = northern_clipper()
    T, sigma, dt = 50.0, 0.02, 5.0
    proc = DisturbanceProcess(BiasLoad(mean_range=(0, 0), mean_moment_range=(0, 0), sigma=sigma, time_constant=T),
                              model, 200, 1)
    rng = np.random.default_rng(1)
    for i in range(200):
        proc.sample(i, rng)
    samples = []
    for _ in range(400):
        proc.advance(dt, rng.standard_normal((200, 1, 3)))
        samples.append(proc.field.ned_bias.copy())  # rows = envs (one vessel each)
    x = np.array(samples)[40:]  # (time, env, 3)
    assert x[..., 0].std() == pytest.approx(sigma * 1e6, rel=0.05)
    lag = int(T / dt)
    corr = np.mean(x[lag:, :, 0] * x[:-lag, :, 0]) / np.mean(x[..., 0] ** 2)
    assert corr == pytest.approx(math.exp(-1), abs=0.05)


def test_current_speed_and_direction_ranges():
    sim = Simulator(n_envs=50, disturbance=OceanCurrent(speed_range=(0.1, 0.2), direction_range=(0.0, 0.5)))
    sim.reset(rngs=[np.random.default_rng(i) for i in range(50)])
    c = sim.current()[:, 0]
    speed, direction = np.hypot(c[:, 0], c[:, 1]), np.arctan2(c[:, 1], c[:, 0])
    assert np.all((speed >= 0.1) & (speed <= 0.2)) and np.all((direction >= 0) & (direction <= 0.5))


def test_same_seed_reproduces_and_different_seeds_differ():
    spec = (PaperLoad(amplitude_range=(0.5, 1.5), random_phase=True), BiasLoad(), WaveLoad(),
            OceanCurrent(time_constant=200.0))

    def run(seed):
        sim = Simulator(n_vessels=2, disturbance=spec)
        sim.reset(rngs=[np.random.default_rng(seed)])
        loads = []
        for _ in range(200):
            sim.step(np.zeros((1, 2, 3)), 5)
            loads.append(np.concatenate([sim.environmental_load().ravel(), sim.current().ravel()]))
        return np.array(loads)

    a, b, c = run(7), run(7), run(8)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)


def test_global_numpy_rng_is_never_used():
    np.random.seed(0)
    state = np.random.get_state()[1].copy()
    sim = Simulator(n_vessels=3, disturbance="default")
    sim.reset(rngs=[np.random.default_rng(1)])
    for _ in range(100):
        sim.step(np.zeros((1, 3, 3)), 2)
    assert np.array_equal(np.random.get_state()[1], state)


@pytest.mark.parametrize("make, message", [
    (lambda: PaperLoad(amplitude_range=(2, 1)), "amplitude_range"),
    (lambda: BiasLoad(sigma=-1), "sigma"),
    (lambda: BiasLoad(time_constant=0), "time_constant"),
    (lambda: WaveLoad(n_components=0), "n_components"),
    (lambda: OceanCurrent(speed_range=(-1, 1)), "speed_range"),
    (lambda: DisturbanceProcess("storm", northern_clipper(), 1, 1), "unknown disturbance preset 'storm'"),
    (lambda: DisturbanceProcess([1, 2], northern_clipper(), 1, 1), "components"),
])
def test_invalid_disturbances_fail_at_construction(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_varying_current_has_its_stationary_statistics():
    spec = OceanCurrent(speed_range=(0.5, 0.5), direction_range=(1.0, 1.0), time_constant=50.0,
                        speed_sigma=0.05, direction_sigma=0.2)
    proc = DisturbanceProcess(spec, northern_clipper(), 300, 1)
    rng = np.random.default_rng(4)
    for i in range(300):
        proc.sample(i, rng)
    speeds, directions = [], []
    for _ in range(300):
        proc.advance(10.0, rng.standard_normal((300, 1, 2)))
        c = proc.field.current
        speeds.append(np.hypot(c[:, 0], c[:, 1]))
        directions.append(np.arctan2(c[:, 1], c[:, 0]))
    speeds, directions = np.array(speeds)[100:], np.array(directions)[100:]
    assert speeds.mean() == pytest.approx(0.5, abs=0.01) and speeds.std() == pytest.approx(0.05, rel=0.1)
    assert directions.mean() == pytest.approx(1.0, abs=0.02) and directions.std() == pytest.approx(0.2, rel=0.1)


def test_the_mean_wind_is_one_per_fleet_and_the_gusts_each_vessels_own():
    """Issue 41: hulls 100 m apart met independent mean winds (v4); v5 draws one per env, the v4 ids keep theirs."""
    import gymnasium as gym

    import marine_formation as mf
    from marine_formation.disturbances import BIAS_E, BIAS_N, BIAS_YAW

    def bias(env):
        gm = env.task.sim.disturbance.gm
        cols = [int(np.flatnonzero(gm.kinds == k)[0]) for k in (BIAS_N, BIAS_E, BIAS_YAW)]
        return gm.mean[:, cols], gm.value[:, cols]

    fleet = mf.MarineFormationVectorEnv(2)
    fleet.reset(seed=5)
    mean, value = bias(fleet)
    assert np.all(mean[0] == mean[1]) and np.all(mean[0] == mean[2])  # one wind over env 0's three vessels
    assert np.all(mean[3] == mean[5]) and not np.allclose(mean[0], mean[3])  # env 1 has its own
    assert len({tuple(v) for v in value[:3]}) == 3  # each vessel's gust
    legacy = gym.make("MarineFormation-v4").unwrapped
    legacy.reset(seed=5)
    mean, _ = bias(legacy)
    assert len({tuple(m) for m in mean[:3]}) == 3
    assert mf.LEGACY_ENV_IDS["MarineFormation-v4"] == {"wind": "per_vessel"}
    with pytest.raises(ValueError, match="wind"):
        mf.parallel_env(wind="gusty")
