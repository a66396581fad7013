import numpy as np
import pytest

from marine_formation.sim import Simulator


def test_tau_with_wrong_shape_or_nan_is_rejected():
    sim = Simulator(n_envs=2, n_vessels=3)
    sim.reset()
    with pytest.raises(ValueError, match=r"shape \(2, 3, 3\)"):
        sim.step(np.zeros((3, 3)))
    bad = np.zeros((2, 3, 3))
    bad[1, 2, 0] = np.nan
    with pytest.raises(ValueError, match=r"finite.*\[1, 2, 0\]"):
        sim.step(bad)
    assert np.isfinite(sim.eta).all() and np.all(sim.t == 0)


def test_divergence_is_flagged_and_the_state_stays_finite():
    sim = Simulator(n_envs=2, n_vessels=1, dt=1.0, max_speed=5.0)
    sim.reset()
    tau = np.zeros((2, 1, 3))
    tau[0, 0, 0] = 1e9  # ~20 kN per kg of thrust: far beyond 5 m/s
    for _ in range(20):
        sim.step(tau)
    assert sim.diverged.tolist() == [True, False]
    assert np.isfinite(sim.eta).all() and np.isfinite(sim.nu).all()
    assert np.hypot(*sim.nu[0, 0, :2]) <= 5.0


def test_an_env_in_a_batch_evolves_exactly_as_it_does_alone():
    seeds = [3, 4, 5]
    rng = np.random.default_rng(0)
    eta0 = rng.normal(size=(3, 2, 3)) * [50, 50, 1]
    taus = rng.normal(size=(40, 3, 2, 3)) * [1e5, 5e4, 1e6]
    batch = Simulator(n_envs=3, n_vessels=2, disturbance="default")
    batch.reset(rngs=[np.random.default_rng(s) for s in seeds], eta=eta0)
    for tau in taus:
        batch.step(tau, 3)
    for i, s in enumerate(seeds):
        alone = Simulator(n_envs=1, n_vessels=2, disturbance="default")
        alone.reset(rngs=[np.random.default_rng(s)], eta=eta0[i:i + 1])
        for tau in taus:
            alone.step(tau[i:i + 1], 3)
        assert np.array_equal(alone.eta[0], batch.eta[i]) and np.array_equal(alone.nu[0], batch.nu[i])


def test_partial_reset_leaves_other_envs_alone():
    sim = Simulator(n_envs=2, n_vessels=1)
    sim.reset()
    sim.step(np.full((2, 1, 3), 1e5), 10)
    before = sim.eta[1].copy()
    sim.reset([0], rngs=[np.random.default_rng(1)])
    assert np.all(sim.eta[0] == 0) and sim.t[0] == 0 and np.array_equal(sim.eta[1], before) and sim.t[1] == 1.0


def test_state_views_are_read_only():
    sim = Simulator()
    with pytest.raises(ValueError):
        sim.eta[0, 0, 0] = 1.0


@pytest.mark.parametrize("kwargs, message", [
    ({"n_envs": 0}, "n_envs"), ({"n_vessels": 1.5}, "n_vessels"), ({"dt": -0.1}, "dt"),
    ({"model": "titanic"}, "unknown vessel model"), ({"max_speed": 0}, "max_speed"),
])
def test_invalid_simulator_configuration(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Simulator(**kwargs)
