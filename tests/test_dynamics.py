import numpy as np
import pytest

from marine_formation.dynamics import (coriolis_matrix, damping_matrix, nu_dot, rk4_step, rotation_matrix,
                                       wrap_angle)
from marine_formation.params import cybership2, northern_clipper


def test_constant_surge_thrust_settles_at_tau_over_d11():
    model = northern_clipper()
    tau = np.array([1.0e5, 0.0, 0.0])
    eta, nu = rk4_step(np.zeros(3), np.zeros(3), tau, model, dt=1.0, substeps=3000)  # ~28 time constants
    assert nu[0] == pytest.approx(tau[0] / model.D_linear[0, 0], rel=1e-9)
    assert abs(nu[1]) < 1e-12 and abs(nu[2]) < 1e-12


def test_cybership_surge_settles_at_the_root_of_its_cubic_damping():
    model = cybership2()
    X = 2.0
    # X = 0.72253 u + 1.32742 u|u| + 5.86643 u^3  (Skjetne et al.)
    roots = np.roots([5.86643, 1.32742, 0.72253, -X])
    u_ss = roots[np.isreal(roots)].real.max()
    _, nu = rk4_step(np.zeros(3), np.zeros(3), [X, 0, 0], model, dt=0.05, substeps=4000)
    assert nu[0] == pytest.approx(u_ss, rel=1e-8)


def test_coriolis_does_no_work(model, rng):
    nu = rng.normal(size=(50, 3)) * [2.0, 1.0, 0.05]
    C = coriolis_matrix(nu, model)
    assert np.allclose(np.einsum("ni,nij,nj->n", nu, C, nu), 0.0, atol=1e-6)
    assert np.allclose(C, -np.swapaxes(C, -1, -2))


def test_kinetic_energy_never_increases_without_thrust(model, rng):
    nu = rng.normal(size=(8, 3)) * np.array([2.0, 1.0, 0.05]) * model.speed_scale
    eta = np.zeros((8, 3))
    energy = lambda n: 0.5 * np.einsum("ni,ij,nj->n", n, model.M, n)
    initial = previous = energy(nu)
    for _ in range(300):
        eta, nu = rk4_step(eta, nu, np.zeros(3), model, dt=0.05 * model.speed_scale)
        current = energy(nu)
        assert np.all(current <= previous * (1 + 1e-12))
        previous = current
    assert np.all(current < 0.99 * initial)  # damping dissipates


def test_nu_dot_is_the_equation_of_motion(model, rng):
    nu = rng.normal(size=(20, 3)) * [1.0, 0.5, 0.02]
    eta = rng.normal(size=(20, 3))
    tau = rng.normal(size=(20, 3)) * model.tau_max
    C, D = coriolis_matrix(nu, model), damping_matrix(nu, model)
    expected = np.einsum("ij,nj->ni", model.M_inv, tau - np.einsum("nij,nj->ni", C + D, nu))
    assert np.allclose(nu_dot(eta, nu, tau, model), expected, rtol=1e-10, atol=1e-14)


def test_cybership_damping_terms():
    model = cybership2()
    D = damping_matrix(np.array([0.5, -0.2, 0.1]), model)
    assert D[0, 0] == pytest.approx(0.72253 + 1.32742 * 0.5 + 5.86643 * 0.25)
    assert D[1, 1] == pytest.approx(0.88965 + 36.47287 * 0.2 + 0.805 * 0.1)
    assert D[2, 1] == pytest.approx(-0.03130 - 3.95645 * 0.2 - 0.130 * 0.1)


def test_batch_equals_loop(model, rng):
    eta = rng.normal(size=(4, 3, 3)) * [10, 10, 1]
    nu = rng.normal(size=(4, 3, 3)) * [1, 0.5, 0.02] * model.speed_scale
    tau = rng.normal(size=(4, 3, 3)) * model.tau_max * 0.3
    be, bn = rk4_step(eta, nu, tau, model, dt=0.1, substeps=20)
    for i in range(4):
        for j in range(3):
            le, ln = rk4_step(eta[i, j], nu[i, j], tau[i, j], model, dt=0.1, substeps=20)
            assert np.array_equal(le, be[i, j]) and np.array_equal(ln, bn[i, j])


def test_rk4_global_error_falls_sixteenfold_when_the_step_halves():
    # A smooth model (the modulus terms of CyberShip II cost RK4 its order where a velocity crosses zero).
    model = northern_clipper()
    eta0, nu0, tau = np.zeros(3), np.array([2.0, 0.5, 0.02]), np.array([2e5, 1e5, 1e6])
    T = 100.0
    ref = rk4_step(eta0, nu0, tau, model, dt=T / 8000, substeps=8000)
    errors = []
    for n in (25, 50, 100):
        e, v = rk4_step(eta0, nu0, tau, model, dt=T / n, substeps=n)
        errors.append(np.linalg.norm(np.concatenate([e - ref[0], v - ref[1]])))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 13) & (ratios < 19)), ratios


def test_rotated_initial_condition_gives_rotated_trajectory(model):
    eta0, nu0, tau = np.array([10.0, -5.0, 0.3]), np.array([1.0, 0.2, 0.01]) * model.speed_scale, model.tau_max * 0.1
    theta = 1.1
    R = rotation_matrix(theta)
    eta0_rot = R @ eta0 + [0, 0, theta]
    e1, n1 = rk4_step(eta0, nu0, tau, model, dt=0.1, substeps=500)
    e2, n2 = rk4_step(eta0_rot, nu0, tau, model, dt=0.1, substeps=500)
    assert np.allclose(n1, n2, rtol=1e-9, atol=1e-12)
    assert np.allclose(R @ e1 + [0, 0, theta], e2, rtol=1e-9, atol=1e-8)


def test_a_drifting_vessel_ends_up_moving_with_the_current():
    model = northern_clipper()
    current = np.array([0.3, -0.4])
    eta, nu = rk4_step(np.array([0.0, 0.0, 0.7]), np.zeros(3), np.zeros(3), model, dt=1.0, substeps=4000,
                       current=current)
    ground = rotation_matrix(eta[2]) @ nu
    assert np.allclose(ground[:2], current, atol=1e-6)
    assert abs(ground[2]) < 1e-9


def test_wrap_angle_range():
    a = wrap_angle(np.array([-np.pi, np.pi, 3 * np.pi, -3 * np.pi + 1e-9, 0.5]))
    assert np.all(a > -np.pi) and np.all(a <= np.pi)
    assert a[0] == pytest.approx(np.pi) and a[4] == 0.5


def test_bad_arguments():
    model = northern_clipper()
    with pytest.raises(ValueError, match="dt"):
        rk4_step(np.zeros(3), np.zeros(3), np.zeros(3), model, dt=0.0)
    with pytest.raises(ValueError, match="substeps"):
        rk4_step(np.zeros(3), np.zeros(3), np.zeros(3), model, dt=0.1, substeps=0)
    with pytest.raises(ValueError, match=r"\(\.\.\., 3\)"):
        nu_dot(np.zeros(2), np.zeros(2), np.zeros(2), model)
