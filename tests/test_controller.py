"""The ESO + DSC expert against closed forms and the paper's claims."""

import dataclasses

import numpy as np
import pytest

from marine_formation.control import ESODSC, ESOGains
from marine_formation.control.gains import DSCGains, ESODSCGains
from marine_formation.control.fal import fal, solve_injection
from marine_formation.disturbances import BiasLoad
from marine_formation.metrics import formation_metrics, observer_metrics
from marine_formation.params import northern_clipper
from marine_formation.reproduce import run_scenario
from marine_formation.runner import rollout
from marine_formation.scenarios import paper_eso_test, paper_formation_test
from marine_formation.sim import Simulator
from marine_formation.trajectories import Mission, StraightLine


def test_fal_is_continuous_by_default_and_the_printed_branch_is_not():
    a, d = 0.25, 0.1
    inside, outside = fal(d, a, d, False), fal(d * (1 + 1e-12), a, d, False)
    assert inside == pytest.approx(outside, rel=1e-9) and inside == pytest.approx(d**a)
    assert fal(d, a, d, True) == pytest.approx(d ** (2 - a))  # d * d^(1-a): a jump of ~30x at |z| = d
    assert fal(-0.5, a, d, False) == pytest.approx(-(0.5**a))
    assert fal(0.3, 1.0, d, False) == pytest.approx(0.3)  # alpha = 1 is linear


@pytest.mark.parametrize("paper", [False, True])
@pytest.mark.parametrize("w", [1e-4, -0.05, 0.9, -3.0, 250.0])
def test_implicit_injection_solves_its_equation(w, paper):
    c, a, d = 0.1 * 30.0, 0.25, 0.1
    z = solve_injection(w, c, a, d, paper)
    residual = z + c * fal(z, a, d, paper) - w
    if paper and abs(z) == d:  # w falls in the printed fal's jump: z stays on its edge
        assert (w - z) / c >= fal(d * 0.999999, a, d, paper) * np.sign(w) * np.sign(w)
    else:
        assert abs(residual) < 1e-10 * (1 + abs(w))


def _constant_load_run(duration=600.0):
    """One vessel holding station on a straight line under a constant NED load."""
    model = northern_clipper()
    load = BiasLoad(mean_range=(0.05, 0.05), mean_moment_range=(0.01, 0.01), sigma=0.0)
    mission = Mission(StraightLine(speed=1.0), np.zeros((1, 3)))
    sim = Simulator(model, n_vessels=1, dt=0.1, disturbance=load)
    return rollout(sim, ESODSC(model, mission), mission, duration, 0.1, np.zeros((1, 3)),
                   rng=np.random.default_rng(2))


def test_K_hat_converges_to_the_true_K_under_a_constant_load():
    r = _constant_load_run()
    err = np.abs(r.estimates["K_hat"] - r.K_true)[r.t >= 300.0]
    scale = np.abs(r.K_true[r.t >= 300.0]).max(axis=0)
    # measured: 1.2e-8 of the load's own size after 300 s (north), smaller in east and yaw
    assert np.all(err.max(axis=0) < 1e-4 * scale + 1e-12)


def test_K_hat_tracks_the_eq35_sinusoid_and_eta_hat_tracks_eta():
    s = paper_eso_test()
    r = run_scenario(s, "eso_dsc")
    obs = observer_metrics(r.t, r.eta, r.estimates["eta_hat"], 0 * r.eta, 0 * r.eta, r.K_true,
                           r.estimates["K_hat"], after=200.0)
    amplitude = 0.05e6 / s.model.M[0, 0]  # surge part of eq. 35 as an acceleration
    # measured: RMS of K_hat - K is 6.6 % of the sinusoid's amplitude in north, 2.5e-3 m position error
    assert obs["K_err"][0, 0] < 0.10 * amplitude
    assert np.all(obs["eta_err"][0] < [1e-4, 1e-4, 1e-7])


@pytest.fixture(scope="module")
def formation_runs():
    s = paper_formation_test()
    return s, {name: run_scenario(s, name) for name in ("eso_dsc", "dsc_no_eso")}


def test_default_preset_holds_the_paper_formation_after_400s(formation_runs):
    s, runs = formation_runs
    r = runs["eso_dsc"]
    m = formation_metrics(r.t, r.eta, r.eta_ref, r.tau, r.tau_max, settle_after=400.0)
    assert not r.diverged
    assert np.all(m["pos_max"] < 0.5), m["pos_max"]
    assert np.all(m["head_max"] < 0.01), m["head_max"]


def test_the_eso_clearly_beats_dsc_without_it_under_eq35(formation_runs):
    s, runs = formation_runs
    rms = {k: formation_metrics(r.t, r.eta, r.eta_ref, r.tau, r.tau_max)["pos_rms"].max() for k, r in runs.items()}
    # measured: 0.042 m against 0.52 m
    assert rms["eso_dsc"] * 5 < rms["dsc_no_eso"], rms


def test_printed_K_D_diverges_and_is_detected():
    s = dataclasses.replace(paper_formation_test(), duration=20.0)
    r = run_scenario(s, "eso_dsc", gains="paper")
    assert r.diverged


def test_reset_restores_the_initial_state_exactly():
    model = northern_clipper()
    mission = Mission.make("paper", "line_abreast", 3)
    ctl = ESODSC(model, mission, n_envs=2)
    fresh = ctl.get_state().copy()
    rng = np.random.default_rng(0)
    obs = np.zeros((2, 3, 16))

    def drive(steps):
        out = []
        for k in range(steps):
            obs[..., 0] = 0.1 * k
            obs[..., 1:4] = rng.normal(size=(2, 3, 3)) + mission.reference(0.1 * k).eta
            out.append(ctl.predict(obs)[0])
        return np.array(out)

    first = drive(30)
    ctl.reset()
    assert np.array_equal(ctl.get_state(), fresh)
    rng = np.random.default_rng(0)
    assert np.array_equal(drive(30), first)  # the same measurements give the same commands again
    ctl.reset(np.array([True, False]))
    assert np.array_equal(ctl.get_state()[:3], fresh[:3]) and not np.array_equal(ctl.get_state()[3:], fresh[3:])


def test_predict_follows_the_sb3_protocol_and_episode_start_resets():
    model = northern_clipper()
    mission = Mission.make("paper", "line_abreast", 3)
    a, b = ESODSC(model, mission, action_scale=model.tau_max), ESODSC(model, mission, action_scale=model.tau_max)
    obs = np.zeros((3, 16))
    obs[:, 1:4] = mission.reference(0.0).eta + 5.0
    for k in range(5):
        obs[:, 0] = 0.1 * k
        a.predict(obs)
    obs[:, 0] = 0.0
    act_a, state = a.predict(obs, episode_start=np.array([True]))
    act_b, _ = b.predict(obs)
    assert state is None and act_a.shape == (3, 3) and np.all(np.abs(act_a) <= 1)
    assert np.array_equal(act_a, act_b)
    with pytest.raises(ValueError, match="measurement of shape"):
        a.predict(np.zeros((3, 7)))


def test_pd_tracks_without_disturbance():
    s = dataclasses.replace(paper_formation_test(), disturbance=None, duration=1200.0)
    r = run_scenario(s, "pd")
    m = formation_metrics(r.t, r.eta, r.eta_ref, r.tau, r.tau_max, settle_after=800.0)
    assert np.all(m["pos_max"] < 0.5)


@pytest.mark.parametrize("make, message", [
    (lambda: ESOGains(alpha=1.5), "alpha"),
    (lambda: ESOGains(fal="han"), "fal"),
    (lambda: ESOGains(integrator="rk4"), "integrator"),
    (lambda: DSCGains(T=0), "T"),
    (lambda: ESODSCGains().replace(K_P=1), "unknown gain"),
    (lambda: ESODSC(northern_clipper(), "paper"), "Mission"),
])
def test_bad_gains_fail_at_construction(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_froude_scaling_moves_every_rate_by_its_power_of_the_time_scale():
    """Under Froude similarity a rate of 1/s^k scales with lambda^(k/2) and a time with lambda^(-1/2)."""
    from marine_formation.control.gains import ROBUST_GAINS, froude_scaled

    lam = 70.0
    scaled = froude_scaled(ROBUST_GAINS, lam)
    assert scaled.eso.beta == pytest.approx([b * lam ** (k / 2) for k, b in enumerate(ROBUST_GAINS.eso.beta, 1)])
    assert scaled.dsc.Lambda1 == pytest.approx(np.array(ROBUST_GAINS.dsc.Lambda1) * lam ** 0.5)
    assert scaled.dsc.K_D == pytest.approx(np.array(ROBUST_GAINS.dsc.K_D) * lam ** 0.5)
    assert scaled.dsc.T == pytest.approx(np.array(ROBUST_GAINS.dsc.T) / lam ** 0.5)
    assert froude_scaled(ROBUST_GAINS, 1.0) is ROBUST_GAINS
    with pytest.raises(ValueError, match="linear observer"):
        froude_scaled(ESODSCGains(), lam)  # the paper's fal observer: delta is a length and an angle


@pytest.mark.parametrize("controller, tolerance", [("eso_dsc_robust", 0.10), ("pd", 0.15)])
def test_a_model_ship_holds_the_formation_as_its_full_scale_twin_in_full_scale_metres(controller, tolerance):
    """CyberShip II (1:70) on `nominal` under the analytical controllers: its late formation RMS times lambda within
    10 % of the full-scale vessel's on the same seeds (issue 41: the robust gains unscaled gave 24 m against 0.12 m).
    The PD, with no disturbance estimate, holds an offset of the load over its gains, and the hulls differ
    (CyberShip II's sway time constant is 318 s full scale, the Northern Clipper's 30 s): 0.90-0.92x on 10 seeds
    (experiments/scripts/model_ship_targets.py), so 15 %."""
    import gymnasium as gym

    from marine_formation.params import get_vessel_model

    def late_rms(model):
        env = gym.make_vec("MarineFormationResidual-v5", num_envs=4, vectorization_mode="vector_entry_point",
                           scenario="nominal", base_controller=controller, model=model)
        env.reset(seed=20_000)
        zero = np.zeros(env.action_space.shape, dtype=np.float32)
        while True:
            _, _, term, trunc, info = env.step(zero)
            if (term | trunc).all():
                assert not term.any()
                return np.mean(info["formation_rms_settled"]) * get_vessel_model(model).froude_scale

    full, model = late_rms("northern_clipper"), late_rms("cybership2")
    assert model == pytest.approx(full, rel=tolerance), (full, model)
