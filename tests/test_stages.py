"""Each stage of the closed loop against an independent value: the frames' convention, the actuator's closed
forms, the task outputs' tables computed by hand, residual over every base, threads and model mismatch."""

import math

import numpy as np
import pytest

import marine_formation
from marine_formation.actuators import Actuator
from marine_formation.closed_loop import ClosedLoop
from marine_formation.control import ESODSC, NonlinearPD
from marine_formation.envs.config import FormationConfig
from marine_formation.envs.task import FormationTask
from marine_formation.frames import body_to_ned, ned_to_body, wrap, wrap_angle
from marine_formation.params import northern_clipper
from marine_formation.sensors import Sensor
from marine_formation.sim import Simulator
from marine_formation.trajectories import Mission, StraightLine


@pytest.mark.parametrize("a, expected", [(math.pi, math.pi), (-math.pi, math.pi), (3 * math.pi, math.pi),
                                         (0.0, 0.0), (2 * math.pi, 0.0), (-0.5, -0.5), (7.0, 7.0 - 2 * math.pi)])
def test_one_wrap_to_minus_pi_exclusive_pi_inclusive(a, expected):
    assert wrap_angle(a) == pytest.approx(expected, abs=1e-12)
    assert wrap(a) == pytest.approx(expected, abs=1e-12)


def test_rotation_is_body_to_ned_with_heading_clockwise_from_north():
    # a vessel heading east (psi = pi/2) moving forward moves east
    assert np.allclose(body_to_ned(np.pi / 2, [1.0, 0.0, 0.0]), [0.0, 1.0, 0.0])
    v = np.array([0.3, -1.2, 0.05])
    assert np.allclose(ned_to_body(0.7, body_to_ned(0.7, v)), v)


def _single_vessel_loop(actuator, sensor=Sensor(), controller=False, dt=0.1, n_phys=1):
    model = northern_clipper()
    sim = Simulator(model, 1, 1, dt=dt / n_phys)
    mission = Mission(StraightLine(), np.zeros((1, 3)))
    ctrl = ESODSC(model, mission) if controller else None
    loop = ClosedLoop(sim, mission, ctrl, actuator, sensor, dt, model.tau_max, horizon=10_000)
    loop.reset(np.zeros(1, dtype=np.int64), [np.random.default_rng(0)], np.zeros((1, 1, 3)), np.zeros((1, 1, 3)))
    return loop


def test_thruster_lag_follows_the_first_order_step_response():
    T = np.array([20.0, 10.0, 5.0])
    loop = _single_vessel_loop(Actuator(thrust_time_constant=T))
    loop.actions[:] = 1.0  # full demand in every channel from t = 0
    taus = []
    for _ in range(300):
        loop.step(1)
        taus.append(loop.tau_applied[0].copy())
    t = np.arange(1, 301) * 0.1
    # closed form of a unit demand through a first-order lag: 1 - exp(-t / T)
    expected = (1.0 - np.exp(-t[:, None] / T[None, :])) * northern_clipper().tau_max
    assert np.allclose(np.array(taus), expected, rtol=1e-12)


def test_rate_limit_ramps_at_exactly_the_rate_and_saturation_caps_it():
    rate = np.array([1e5, 2e4, 1e6])
    loop = _single_vessel_loop(Actuator([5e5, 1e5, 2e6], rate))
    loop.actions[:] = 1.0
    for k in range(1, 40):
        loop.step(1)
        assert np.allclose(loop.tau_applied[0], np.minimum(rate * 0.1 * k, [5e5, 1e5, 2e6]))


def test_the_sensor_adds_noise_of_the_stated_deviation_to_the_measurement_only():
    std = (0.02, 0.003, 0.05, 0.001)
    loop = _single_vessel_loop(Actuator(), Sensor(std))
    err = []
    for _ in range(4000):
        loop.step(1)
        err.append(np.concatenate([loop.eta_m[0] - loop.sim.state.eta[0], loop.nu_m[0] - loop.sim.state.nu[0]]))
    err = np.array(err)
    expected = np.array(std)[[0, 0, 1, 2, 2, 3]]
    assert np.allclose(err.std(axis=0), expected, rtol=0.06)
    assert np.all(np.abs(err.mean(axis=0)) < 4 * expected / np.sqrt(len(err)))
    assert np.all(np.isfinite(loop.sim.state.eta))


def _task(**kwargs):
    task = FormationTask(FormationConfig(**kwargs), n_envs=1)
    task.reset(None, [np.random.default_rng(3)])
    return task


def test_observation_table_by_hand():
    task = _task(n_vessels=3, n_neighbours=2, disturbance="none")
    c, obs = task.resolved, task.observations()[0]
    eta, nu = task.sim.eta[0], task.sim.nu[0]
    slot = task.slots()
    P, U, W = c.scales["position"], c.scales["speed"], c.scales["yaw_rate"]
    for i in range(3):
        psi = eta[i, 2]
        R_T = np.array([[math.cos(psi), math.sin(psi)], [-math.sin(psi), math.cos(psi)]])
        d = slot.eta[0, i, :2] - eta[i, :2]
        assert np.allclose(obs[i, 0:2], R_T @ d / P, atol=1e-5)
        assert obs[i, 2] == pytest.approx(wrap_angle(slot.eta[0, i, 2] - psi) / np.pi, abs=1e-6)
        assert np.allclose(obs[i, 3:6], nu[i] / [U, U, W], atol=1e-5)
        assert np.allclose(obs[i, 6:8], R_T @ slot.eta_dot[0, i, :2] / U, atol=1e-5)
        for k, j in enumerate([(i + 1) % 3, (i - 1) % 3]):
            rel = (eta[j, :2] - eta[i, :2]) - (slot.eta[0, j, :2] - slot.eta[0, i, :2])
            assert np.allclose(obs[i, 9 + 3 * k:11 + 3 * k], np.clip(R_T @ rel / P, -10, 10), atol=1e-5)
            assert obs[i, 11 + 3 * k] == pytest.approx(np.hypot(*(eta[j, :2] - eta[i, :2])) / c.spacing, rel=1e-5)
        assert np.allclose(obs[i, 15:18], 0.0)  # no thrust applied before the first step


def test_nearest_neighbours_in_a_wedge_by_hand():
    """fleet10's wedge: vessel 0 at the apex, vessels 2k-1 / 2k k spacings astern and to port / starboard. Its
    nearest slots are the adjacent ranks on the same side (sqrt 2 spacings), the apex's the first rank's two; the
    index rule's i +- 1 sit across the wedge (vessel 9's: 0 and 8, sqrt 50 and sqrt 82 spacings)."""
    wedge = {"n_vessels": 10, "formation": "wedge", "disturbance": "none"}
    index, nearest = _task(**wedge), _task(**wedge, neighbour_rule="nearest")
    assert index.neighbours[9].tolist() == [0, 8]
    assert nearest.neighbours[0].tolist() == [1, 2]  # a tie: the index rule's order
    for i in range(1, 10):  # same side (same parity), one rank nearer the apex and one further
        inward, outward = i - 2 if i > 2 else 0, i + 2
        assert set(nearest.neighbours[i]) == ({inward, outward} if outward < 10 else {inward, i - 4 if i > 4 else 0})
    # what the observation's distances read at reset (the vessels start near their slots)
    spacing = nearest.resolved.spacing
    for task, largest in ((index, np.hypot(1, 9)), (nearest, 2 * np.sqrt(2))):
        distances = task.observations()[0][:, [11, 14]]
        assert distances.max() == pytest.approx(largest, rel=0.1)
        assert np.allclose(distances, [[np.hypot(*(task.sim.eta[0, j, :2] - task.sim.eta[0, i, :2])) / spacing
                                        for j in task.neighbours[i]] for i in range(10)], rtol=1e-5)


def test_the_neighbour_rule_changes_what_is_observed_not_the_motion():
    tasks = [_task(n_vessels=10, formation="wedge", action_mode="residual", base_controller="eso_dsc_robust",
                   neighbour_rule=rule) for rule in ("index", "nearest")]
    for _ in range(20):
        for task in tasks:
            task.step(np.zeros((1, 10, 3)))
    assert np.array_equal(tasks[0].sim.eta, tasks[1].sim.eta)
    assert not np.allclose(tasks[0].observations(), tasks[1].observations())


def test_reward_and_episode_end_by_hand():
    task = _task(n_vessels=2, disturbance="none", max_episode_steps=2,
                 reward_weights={"position": 1.0, "heading": 0.5, "effort": 2.0, "position_floor": 0.01})
    a = np.array([[[0.5, -0.2, 0.1], [1.0, 1.0, -1.0]]])
    task.step(a)
    c, r = task.resolved, task.rewards()[0]
    pos, head = task.errors()
    eta, slot = task.sim.eta[0], task.slots().eta[0]
    assert np.allclose(pos[0], np.hypot(*(eta[:, :2] - slot[:, :2]).T))
    for i in range(2):
        effort = np.mean((task.tau_applied[0, i] / c.action_scale) ** 2)
        rate = np.log(1 + pos[0, i] / 0.01) + 0.5 * np.log(1 + abs(head[0, i]) / 1e-3) + 2.0 * min(effort, 1.0)
        c_max = np.log(1 + 1000 / 0.01) + 0.5 * np.log(1 + np.pi / 1e-3) + 2.0
        assert r[i] == pytest.approx(c.decision_dt * (1.0 - rate / c_max), rel=1e-12)
    assert task.max_cost_rate == pytest.approx(c_max)
    assert not task.terminated[0] and not task.truncated[0]
    task.step(a)
    assert task.truncated[0] and not task.terminated[0]


def test_residual_acts_on_the_saturated_base_command():
    """Where the base asks more than the limit, any action still changes the applied thrust."""
    limit = np.array([1e5, 1e5, 1e6])
    task = _task(action_mode="residual", thrust_limit=limit, decision_dt=0.1, disturbance="none",
                 init_position_range=200.0)
    base = task.loop.tau_base.reshape(1, 3, 3).copy()  # the command for the coming period
    assert np.any(np.abs(base) > limit)  # far from the slots the expert saturates
    inward = -np.sign(base) * 0.5  # push back from the limit
    task.step(inward)
    expected = np.clip(np.clip(base, -limit, limit) + 0.5 * task.resolved.residual_gain * limit * -np.sign(base),
                       -limit, limit)
    assert np.allclose(task.tau_applied, expected)
    saturated = np.abs(base) > limit
    assert np.all(np.abs(task.tau_applied[saturated]) < limit[np.nonzero(saturated)[2]])


@pytest.mark.parametrize("base", ["eso_dsc", "dsc_no_eso", "pd"])
def test_residual_with_zero_action_is_its_base_controller_alone(base):
    """The env's residual over each base equals that controller acting through predict on a force env."""
    limit = np.array([1e12, 1e12, 1e14])
    kw = dict(disturbance="paper", decision_dt=0.1, thrust_limit=limit, max_episode_steps=300, safety_distance=0.0)
    res = marine_formation.parallel_env(action_mode="residual", base_controller=base, **kw)
    force = marine_formation.parallel_env(**kw)
    cfg = force.config.resolved
    ctl = (NonlinearPD(cfg.model, cfg.mission, action_scale=limit) if base == "pd" else
           ESODSC(cfg.model, cfg.mission, observer=base == "eso_dsc", action_scale=limit))
    res.reset(seed=1)
    _, infos = force.reset(seed=1)
    for _ in range(300):
        m = np.stack([infos[a]["measurement"] for a in force.possible_agents])
        action, _ = ctl.predict(m)
        _, _, _, _, infos = force.step(dict(zip(force.possible_agents, action)))
        res.step({a: np.zeros(3) for a in res.agents})
    assert np.abs(res.task.sim.eta - force.task.sim.eta).max() < 1e-6


def test_the_base_controller_can_have_its_own_vessel_model():
    plant = northern_clipper()
    off = plant.replace(M=plant.M * 1.25, D_linear=plant.D_linear * 0.75)
    task = _task(action_mode="residual", expert_model=off)
    assert task.base.model is off and task.sim.model is not off
    assert np.array_equal(task.base.params.M, off.M) and np.array_equal(task.sim.plant[0][0], plant.M)
    same = _task(action_mode="residual")
    assert not np.allclose(task.loop.tau_base, same.loop.tau_base)  # the command reflects the controller's model


def test_threaded_batches_are_bit_identical_to_one_thread():
    kw = dict(action_mode="residual", measurement_noise=(0.05, 0.001, 0.01, 0.0001), thrust_rate_limit=(1e5, 1e5, 1e6))
    runs = []
    for threads in (False, True):
        task = FormationTask(FormationConfig(**kw), n_envs=40, threads=threads)
        task.reset(None, [np.random.default_rng(i) for i in range(40)])
        rng = np.random.default_rng(9)
        for _ in range(20):
            task.step(rng.uniform(-1, 1, (40, 3, 3)))
        runs.append((task.sim.eta.copy(), task.observations(), task.rewards()))
    for a, b in zip(*runs):
        assert np.array_equal(a, b)


def test_the_loads_stage_in_the_loop_has_the_gauss_markov_statistics():
    """The bias channels advanced inside the closed loop: stationary deviation sigma, correlation e^-1 after T."""
    from marine_formation.disturbances import BiasLoad

    sigma, T = 0.02, 20.0
    bias = BiasLoad(mean_range=(0.0, 0.0), mean_moment_range=(0.0, 0.0), sigma=sigma, time_constant=T)
    E = 400
    task = FormationTask(FormationConfig(n_vessels=1, disturbance=bias, decision_dt=1.0), n_envs=E)
    task.reset(None, [np.random.default_rng(i) for i in range(E)])
    scale = task.model.disturbance_scale
    first = task.sim.disturbance.field.ned_bias.copy() / scale
    for _ in range(int(T)):
        task.step(np.zeros((E, 1, 3)))
    later = task.sim.disturbance.field.ned_bias / scale
    assert np.allclose(later.std(axis=0), sigma, rtol=0.12)
    corr = np.mean(first * later, axis=0) / sigma**2
    assert np.allclose(corr, np.exp(-1.0), atol=0.12)


def test_formations_whose_hulls_overlap_or_come_within_the_safety_distance_fail_at_construction():
    L, B = northern_clipper().length, northern_clipper().beam  # 76.2 m x 18.8 m
    # side by side the clearance is spacing - B, bow to stern spacing - L (closed forms of the rectangular hull)
    with pytest.raises(ValueError, match="safety_distance"):
        marine_formation.parallel_env(formation="line_abreast", spacing=B - 0.1)
    marine_formation.parallel_env(formation="line_abreast", spacing=B + 0.1)
    with pytest.raises(ValueError, match="safety_distance"):
        marine_formation.parallel_env(formation="line_abreast", spacing=B + 5.0, safety_distance=5.5)
    with pytest.raises(ValueError, match="safety_distance"):
        marine_formation.parallel_env(formation="column", spacing=L - 0.1)
    marine_formation.parallel_env(formation="column", spacing=L + 0.1)
    with pytest.raises(ValueError, match="safety_distance"):  # 9 on a 100 m circle: neighbours 68 m apart, bow to stern
        marine_formation.parallel_env(n_vessels=9, formation="circle")


def _rectangle(row, L, B, n):
    """Points on the perimeter of the L x B rectangle at ``row = (n, e, psi)``, and its unit axes."""
    u = np.array([np.cos(row[2]), np.sin(row[2])])
    w = np.array([-u[1], u[0]])
    t = np.linspace(-0.5, 0.5, n)[:, None]
    edges = [t * L * u + 0.5 * B * w, t * L * u - 0.5 * B * w, 0.5 * L * u + t * B * w, -0.5 * L * u + t * B * w]
    return row[:2] + np.concatenate(edges), u, w


def _sampled_clearance(eta, L, B, n=201):
    """Hull clearance by brute force: the closest pair of points on the rectangles' perimeters, or -1 if one
    rectangle holds a perimeter point of the other (an overlap)."""
    best = np.inf
    for i in range(len(eta)):
        for j in range(i + 1, len(eta)):
            (p, u, w), (q, uq, wq) = _rectangle(eta[i], L, B, n), _rectangle(eta[j], L, B, n)
            inside = lambda pts, c, a, b: np.any((np.abs((pts - c) @ a) < L / 2) & (np.abs((pts - c) @ b) < B / 2))  # noqa: E731
            if inside(q, eta[i, :2], u, w) or inside(p, eta[j, :2], uq, wq):
                return -1.0
            best = min(best, np.hypot(*(p[:, None] - q[None]).transpose(2, 0, 1)).min())
    return best


def test_random_starts_never_overlap():
    # 12 slots on a 150 m circle (neighbours 78 m apart) with offsets up to +-30 m and +-0.3 rad: some draws
    # overlap and are drawn again
    env = marine_formation.parallel_env(n_vessels=12, formation="circle", spacing=150.0)
    model = env.config.resolved.model
    for seed in range(20):
        env.reset(seed=seed)
        eta = np.array(env.task.sim.eta[0])
        assert _sampled_clearance(eta, model.length, model.beam, n=81) > 0.0


def test_hull_clearance_matches_closed_forms_and_brute_force():
    from marine_formation.safety import clearance_matrix

    L, B = 76.2, 18.8
    cases = {  # placements and their clearance, by hand
        "side by side": ([[0, 0, 0], [0, 50, 0]], 50 - B),
        "bow to stern": ([[0, 0, 0], [100, 0, 0]], 100 - L),
        "T ahead": ([[0, 0, 0], [80, 0, np.pi / 2]], 80 - L / 2 - B / 2),
        # corner to corner on the diagonal: the capsule of the first releases gave 30 + (sqrt 2 - 1) B more
        "diagonal corners": ([[0, 0, 0], [L + 30 / np.sqrt(2), B + 30 / np.sqrt(2), 0]], 30.0),
        # overlaps: minus the shortest separating translation
        "crossing": ([[0, 0, 0], [0, 0, np.pi / 2]], -(L + B) / 2),
        "side by side, overlapping": ([[0, 0, 0], [0, 10, 0]], -(B - 10)),
    }
    for name, (eta, expected) in cases.items():
        eta = np.array(eta, dtype=float)
        got = clearance_matrix(eta, L, B)[0, 1]
        assert got == pytest.approx(expected, abs=1e-9), name
        assert got == pytest.approx(clearance_matrix(eta[::-1], L, B)[0, 1], abs=1e-9), name  # symmetric
        if expected > 0:
            assert got == pytest.approx(_sampled_clearance(eta, L, B), abs=0.2), name
    rng = np.random.default_rng(3)
    apart = 0
    for _ in range(60):
        eta = np.column_stack([rng.uniform(-90, 90, 2), rng.uniform(-90, 90, 2), rng.uniform(-np.pi, np.pi, 2)])
        got, sampled = clearance_matrix(eta, L, B)[0, 1], _sampled_clearance(eta, L, B)
        if got > 0.1:
            apart += 1
            assert got == pytest.approx(sampled, abs=0.2)
        elif got < -0.1:
            assert sampled < 0
    assert apart > 20


def test_start_draws_fail_clearly_when_the_box_cannot_fit_the_formation():
    # 12 hulls side by side with 1.2 m of clearance, turned up to +-0.3 rad: some pair always overlaps
    with pytest.raises(ValueError, match="init_position_range"):
        marine_formation.parallel_env(n_vessels=12, spacing=20.0, init_position_range=10.0).reset(seed=0)


def test_the_loops_records_and_guard_slots_are_named_in_their_order():
    """The kernels read the records by the ``L_*`` slots and the guard by the ``G_*`` slots: the names stand for the
    positions ``LoopArgs`` and ``ClosedLoop.guard`` build."""
    from marine_formation import closed_loop as cl

    slots = {name: getattr(cl, name) for name in dir(cl) if name.startswith("L_")}
    assert sorted(slots.values()) == list(range(len(cl.LoopArgs._fields)))
    for name, k in slots.items():
        assert cl.LoopArgs._fields[k] == name[2:].lower(), name
    env = marine_formation.parallel_env()
    env.reset(seed=0)
    loop = env.task.loop
    guard = loop.guard
    assert guard[cl.G_DIVERGED] is loop.diverged and guard[cl.G_MAX_SPEED2] == loop.sim.max_speed ** 2
    assert guard[cl.G_SNAP_CTRL].shape == loop.ctrl_state.shape
    assert loop.arguments(1).kernel_tuple()[cl.L_GUARD] is guard


@pytest.mark.parametrize("surge, expected", [(0.9995, 1.0), (0.99, 0.0), (1.0, 1.0)])
def test_a_channel_counts_as_saturated_from_the_saturation_fraction_of_its_limit(surge, expected):
    from marine_formation.metrics import SATURATION_FRACTION

    assert SATURATION_FRACTION == 0.999
    env = marine_formation.parallel_env(max_episode_steps=4, disturbance="none")
    env.reset(seed=0)
    while env.agents:
        _, _, _, _, infos = env.step({a: np.array([surge, 0.0, 0.0], np.float32) for a in env.agents})
    assert infos["vessel_0"]["saturation"] == expected
