"""Hazards: the geometry against closed forms and brute force, the traffic against its equations, the encounter
classes on hand-labelled geometries, the env views with hazards on, the metrics against an independent per-step
computation, and bad input refused at construction."""

from __future__ import annotations

import copy
import importlib.util
import json
import math
import pickle

import gymnasium as gym
import numpy as np
import pytest

import marine_formation
from marine_formation.hazards import (ENCOUNTER_CLASSES, HAZARD_OBS, Encounter, HazardSpec, Obstacle, TrafficShip,
                                      cpa_tcpa, encounter_class, hull_obstacle_clearance, in_domain)
from marine_formation.hazards.traffic import GIVE_WAY_TURN, S_CHI, S_E, S_LEG, S_N, S_RATE, S_U

L, B = 76.2, 18.8  # the Northern Clipper's hull (params.py)


# ----------------------------------------------------------------------------------------------------- geometry
def test_cpa_and_tcpa_match_the_closed_form_and_a_dense_time_search():
    rng = np.random.default_rng(0)
    for _ in range(200):
        d, w = rng.uniform(-2000, 2000, 2), rng.uniform(-8, 8, 2)
        cpa, tcpa = cpa_tcpa(d[0], d[1], w[0], w[1])
        times = np.linspace(tcpa - 50, tcpa + 50, 20001)
        dist = np.hypot(d[0] + w[0] * times, d[1] + w[1] * times)
        assert times[np.argmin(dist)] == pytest.approx(tcpa, abs=0.01)
        assert cpa == pytest.approx(dist.min(), abs=1e-6)
    assert cpa_tcpa(100.0, 0.0, -5.0, 0.0) == pytest.approx((0.0, 20.0))  # head-on at 10 m/s closing: 20 s
    assert cpa_tcpa(30.0, 40.0, 0.0, 0.0) == (50.0, 0.0)  # no relative motion: now, at the range


def _boundary(poly: np.ndarray, radius: float = 0.0, n: int = 400) -> np.ndarray:
    """Points on the outline of a convex polygon (a point or a segment) rounded by ``radius``, densely."""
    pts = []
    k = len(poly)
    for j in range(max(k, 1)):
        a, b = poly[j], poly[(j + 1) % k]
        for s in np.linspace(0.0, 1.0, n // max(k, 1) + 2):
            pts.append(a + s * (b - a))
    pts = np.array(pts)
    if radius > 0:
        ang = np.linspace(0, 2 * np.pi, 120, endpoint=False)
        pts = (pts[:, None, :] + radius * np.stack([np.cos(ang), np.sin(ang)], -1)[None]).reshape(-1, 2)
    return pts


def _inside(points: np.ndarray, poly: np.ndarray, radius: float) -> np.ndarray:
    """Which points lie inside the convex polygon (a point or a segment: nowhere) rounded by ``radius``."""
    inside = np.zeros(len(points), dtype=bool)
    if len(poly) >= 3:
        edges = np.roll(poly, -1, axis=0) - poly
        rel = points[:, None, :] - poly[None]
        cross = edges[None, :, 0] * rel[..., 1] - edges[None, :, 1] * rel[..., 0]
        inside = (cross >= 0).all(1) | (cross <= 0).all(1)
    if radius > 0:
        near = _boundary(poly, 0.0, 2000)
        inside |= np.hypot(*(points[:, None, :] - near[None]).transpose(2, 0, 1)).min(1) < radius
    return inside


def _hull(pose) -> np.ndarray:
    n, e, psi = pose
    c, s = math.cos(psi), math.sin(psi)
    local = np.array([[L / 2, B / 2], [L / 2, -B / 2], [-L / 2, -B / 2], [-L / 2, B / 2]])
    return np.column_stack([n + c * local[:, 0] - s * local[:, 1], e + s * local[:, 0] + c * local[:, 1]])


@pytest.mark.parametrize("vertices, radius", [
    ([[0.0, 0.0]], 40.0),  # a buoy
    ([[-200.0, 0.0], [200.0, 0.0]], 10.0),  # a rounded wall
    ([[80 * math.cos(a), 80 * math.sin(a)] for a in np.arange(6) * math.pi / 3], 0.0),  # the island preset
    ([[0.0, 0.0], [50.0, 10.0], [20.0, 90.0]], 5.0),  # a rounded triangle
])
def test_hull_to_obstacle_clearance_matches_brute_force(vertices, radius):
    poly = np.array(vertices)
    outline = _boundary(poly, radius)
    rng = np.random.default_rng(1)
    apart = 0
    for _ in range(40):
        pose = np.array([*rng.uniform(-250, 250, 2), rng.uniform(-np.pi, np.pi)])
        got = float(hull_obstacle_clearance(pose, L, B, poly, radius))
        hull = _boundary(_hull(pose))
        brute = np.min(np.hypot(*(hull[:, None, :] - outline[None]).transpose(2, 0, 1)))
        if got > 1.0:
            apart += 1
            assert got == pytest.approx(brute, abs=1.5), pose
        elif got < -1.0:  # overlapping: a point of the hull lies inside the obstacle, or one of it inside the hull
            assert _inside(hull, poly, radius).any() or _inside(outline, _hull(pose), 0.0).any()
    assert apart > 10


def test_clearance_by_hand_and_overlap_depth():
    # a circle of 10 m radius 50 m ahead of the bow: 50 - L/2 - 10
    assert float(hull_obstacle_clearance([0, 0, 0], L, B, [[50.0 + L / 2, 0.0]], 10.0)) == pytest.approx(40.0)
    # a square bank beside the hull, 30 m from its side
    bank = [[-100.0, B / 2 + 30], [100.0, B / 2 + 30], [100.0, 300.0], [-100.0, 300.0]]
    assert float(hull_obstacle_clearance([0, 0, 0], L, B, bank)) == pytest.approx(30.0)
    # the hull 5 m into the bank: minus the 5 m that separates them
    assert float(hull_obstacle_clearance([0, 35.0, 0], L, B, bank)) == pytest.approx(-5.0)


@pytest.mark.parametrize("bearing_deg, target_course_deg, expected", [
    (0.0, 180.0, "head_on"), (5.0, 183.0, "head_on"), (-5.0, 177.0, "head_on"),
    (8.0, 188.0, "crossing_give_way"),  # just outside the 6-degree head-on bound, target to starboard
    (45.0, 270.0, "crossing_give_way"), (90.0, 225.0, "crossing_give_way"), (112.0, 260.0, "crossing_give_way"),
    (-45.0, 90.0, "crossing_stand_on"), (-90.0, 135.0, "crossing_stand_on"), (-112.0, 100.0, "crossing_stand_on"),
    (0.0, 0.0, "overtaking"), (20.0, 10.0, "overtaking"),  # the target ahead on the same course: we come up astern
    (180.0, 0.0, "overtaken"), (113.0, 45.0, "overtaken"),  # past 112.5 degrees: in our stern sector
    (180.0, 180.0, "none"),  # astern and heading away: abaft each other's beams
])
def test_encounter_classes_on_hand_labelled_geometries(bearing_deg, target_course_deg, expected):
    for own_heading in (0.0, 1.0, -2.5):  # rotating the whole picture changes nothing
        b = own_heading + math.radians(bearing_deg)
        dn, de = 1000.0 * math.cos(b), 1000.0 * math.sin(b)
        kind = encounter_class(dn, de, own_heading, own_heading + math.radians(target_course_deg))
        assert ENCOUNTER_CLASSES[kind] == expected, (bearing_deg, target_course_deg, own_heading)


def test_stern_sector_bound_is_112_5_degrees():
    """A target on the same course just inside / outside 112.5 degrees abaft: crossing vs overtaken."""
    for bearing, expected in ((112.4, "crossing_give_way"), (112.6, "overtaken"), (247.4, "overtaken"),
                              (247.6, "crossing_stand_on")):
        b = math.radians(bearing)
        # target heading so that we are well forward of its beam (it is not being overtaken by us)
        kind = encounter_class(1000 * math.cos(b), 1000 * math.sin(b), 0.0, b + math.pi)
        assert ENCOUNTER_CLASSES[kind] == expected, bearing


def test_fujii_domain_is_an_ellipse_of_4_by_1_6_lengths():
    assert in_domain(3.99 * L, 0.0, 0.0, L) and not in_domain(4.01 * L, 0.0, 0.0, L)
    assert in_domain(0.0, 1.59 * L, 0.0, L) and not in_domain(0.0, 1.61 * L, 0.0, L)
    # turned 90 degrees: the long axis points east
    assert in_domain(0.0, 3.99 * L, math.pi / 2, L) and not in_domain(1.61 * L, 0.0, math.pi / 2, L)


# ------------------------------------------------------------------------------------------------------ traffic
def _env_with(spec, **kw):
    return marine_formation.parallel_env(hazards=spec, **kw)


def _run(env, steps, action=None):
    action = np.zeros(3) if action is None else action
    for _ in range(steps):
        if not env.agents:
            break
        env.step({a: action for a in env.agents})


def test_a_ship_on_a_straight_course_moves_as_its_equation_says():
    ship = TrafficShip(((3000.0, -3000.0), (3000.0 + 4000.0, -3000.0 + 3000.0)), speed=4.0)
    env = _env_with(HazardSpec(ships=(ship,)))
    env.reset(seed=0)
    _run(env, 100)
    row = env.task.hazards.ship[0, 0]
    t = env.task.sim.state.t[0]
    assert t == pytest.approx(50.0)
    assert (row[S_N], row[S_E]) == pytest.approx((3000.0 + 4.0 * t * 0.8, -3000.0 + 4.0 * t * 0.6), abs=1e-9)
    assert row[S_CHI] == pytest.approx(math.atan2(3.0, 4.0))


def test_a_ship_turns_at_a_waypoint_no_faster_than_its_rate_and_then_heads_for_the_next():
    ship = TrafficShip(((3000.0, -3000.0), (3100.0, -3000.0), (3100.0, -2000.0)), speed=5.0, length=100.0, beam=16.0)
    env = _env_with(HazardSpec(ships=(ship,)), action_mode="residual")  # the expert holds the formation
    env.reset(seed=0)
    w = env.task.hazards
    assert w.ship[0, 0, S_RATE] == pytest.approx(5.0 / (2.5 * 100.0))  # IMO's 5-length tactical diameter
    courses = []
    for _ in range(400):
        assert env.agents
        _run(env, 1)
        courses.append(w.ship[0, 0, S_CHI])
    steps = np.abs(np.diff(courses))
    assert steps.max() <= w.ship[0, 0, S_RATE] * 0.5 + 1e-12  # the decision step is 0.5 s
    row = w.ship[0, 0]
    assert w.ship[0, 0, S_LEG] == 2  # its leg: the last waypoint's
    toward = math.atan2(-2000.0 - row[S_E], 3100.0 - row[S_N])  # it overshot the turn: back toward the waypoint
    assert courses[-1] == pytest.approx(toward, abs=1e-3) and toward > math.pi / 2


def test_a_give_way_ship_turns_to_starboard_and_a_stand_on_ship_keeps_course():
    for behaviour, expect_turn in (("colregs", True), ("keep", False)):
        env = _env_with(HazardSpec(encounters=(Encounter("crossing_stand_on", time=200.0, cpa=0.0,
                                                         behaviour=behaviour),)))
        env.reset(seed=3)
        row = env.task.hazards.ship[0, 0]
        start = row[S_CHI]
        _run(env, 300)
        turned = math.remainder(row[S_CHI] - start, 2 * math.pi)
        if expect_turn:
            assert turned == pytest.approx(GIVE_WAY_TURN, abs=0.02)  # 30 degrees to starboard (clockwise)
        else:
            assert turned == pytest.approx(0.0, abs=1e-12)


def test_presets_draw_the_encounter_they_name():
    """Each drawn ship's planned track (its start, course and speed) meets the leader's planned track at the
    drawn time and CPA, in the kind's class at onset (from the leader's planned pose, by this test's own
    arithmetic)."""
    from marine_formation.hazards.traffic import REACTION_TIME

    for kind in ("head_on", "crossing_give_way", "crossing_stand_on", "overtaking", "overtaken"):
        env = _env_with(kind)
        path = env.config.resolved.mission.path
        times = np.linspace(0.0, 700.0, 70001)
        lead = path.leader(times).eta
        for seed in range(10):
            env.reset(seed=seed)
            row = env.task.hazards.ship[0, 0]
            v = row[S_U] * np.array([math.cos(row[S_CHI]), math.sin(row[S_CHI])])
            track = np.array([row[S_N], row[S_E]]) + times[:, None] * v
            gap = np.hypot(*(track - lead[:, :2]).T)
            k = int(np.argmin(gap))
            assert 290.0 <= times[k] <= 430.0 and gap[k] <= 41.0, (kind, seed, times[k], gap[k])
            onset = int(np.searchsorted(times, max(times[k] - REACTION_TIME, 0.0)))
            d = track[onset] - lead[onset, :2]
            b = math.atan2(d[1], d[0]) - lead[onset, 2]  # the ship's bearing from the leader's bow
            a = math.atan2(-d[1], -d[0]) - row[S_CHI]  # the leader's from the ship's
            b, a = math.degrees(b) % 360, math.degrees(a) % 360
            astern = lambda x: 112.5 <= x <= 247.5
            ahead = lambda x: min(x, 360 - x) <= 6.0
            expected = {"head_on": ahead(b) and ahead(a), "crossing_give_way": 0 < b < 112.5 and not astern(a),
                        "crossing_stand_on": 247.5 < b < 360 and not astern(a),
                        "overtaking": astern(a) and not astern(b), "overtaken": astern(b) and not astern(a)}
            assert expected[kind], (kind, seed, b, a)


# -------------------------------------------------------------------------------------------------------- views
def test_observation_block_by_hand_with_perfect_sensors():
    """One NED buoy ahead: the block holds the body-frame vector to its nearest point, the clearance, CPA, TCPA."""
    buoy = Obstacle.circle(600.0, 1000.0, 30.0)
    env = _env_with(HazardSpec(obstacles=(buoy,)), observe_hazards=2)
    env.reset(seed=0)
    _run(env, 3)
    task = env.task
    col = task.obs_dim - 2 * HAZARD_OBS
    eta, nu = task.loop.eta_m.reshape(1, 3, 3)[0], task.loop.nu_m.reshape(1, 3, 3)[0]
    for v in range(3):
        o = task.observations()[0, v, col:]
        n, e, psi = eta[v]
        c, s = math.cos(psi), math.sin(psi)
        d = np.array([600.0 - n, 1000.0 - e])
        x, y = c * d[0] + s * d[1], -s * d[0] + c * d[1]
        clearance = float(hull_obstacle_clearance(eta[v], L, B, [[600.0, 1000.0]], 30.0))
        vn, ve = c * nu[v, 0] - s * nu[v, 1], s * nu[v, 0] + c * nu[v, 1]
        cpa, tcpa = cpa_tcpa(d[0], d[1], -vn, -ve)
        assert o[0] == 1.0 and o[9] == 0.0  # valid, not a ship
        assert o[1:3] == pytest.approx([x / 1000, y / 1000], abs=1e-6)  # the centre is the nearest point
        assert o[5] == pytest.approx(clearance / 1000, abs=1e-6)
        assert o[6:8] == pytest.approx([cpa / 1000, tcpa / 600], abs=1e-6)
        assert o[8] == pytest.approx(60.0 / 1000)  # the diameter
        assert not o[HAZARD_OBS:].any()  # one hazard: the second slot is empty (its validity 0)


def test_nearest_first_and_the_state_holds_every_hazard():
    spec = HazardSpec(obstacles=(Obstacle.circle(900.0, 900.0, 20.0), Obstacle.circle(500.0, 800.0, 20.0),
                                 Obstacle.circle(3000.0, 3000.0, 20.0)), ships=(TrafficShip(((-3000, 0), (0, 0)), 3.0),))
    env = _env_with(spec, observe_hazards=3)
    env.reset(seed=0)
    task = env.task
    col = task.obs_dim - 3 * HAZARD_OBS
    o = task.observations()[0, 0, col:].reshape(3, HAZARD_OBS)
    assert (o[:, 0] == 1).all() and (np.diff(o[:, 5]) >= 0).all()  # valid, by clearance
    state = env.state()
    assert state.shape == (9 * 3 + 1 + 9 * 4,) == env.state_space.shape
    block = state[28:].reshape(4, 9)
    assert block[:, 0].tolist() == [1, 1, 1, 1] and block[:, 1].tolist() == [0, 0, 0, 1]


@pytest.mark.parametrize("spec", ["traffic", "channel"])
def test_every_view_runs_hazards_and_agrees(spec):
    kw = dict(hazards=spec, observe_hazards=3, max_episode_steps=40)
    par = marine_formation.parallel_env(**kw)
    venv = marine_formation.MarineFormationVectorEnv(2, **kw)
    pobs, _ = par.reset(seed=7)
    vobs, _ = venv.reset(seed=7)
    assert np.array_equal(vobs[0].reshape(3, -1), np.stack([pobs[a] for a in par.possible_agents]))
    for _ in range(10):
        pobs, *_ = par.step({a: np.full(3, 0.1) for a in par.agents})
        vobs, *_ = venv.step(np.full(venv.action_space.shape, 0.1))
    assert np.array_equal(vobs[0].reshape(3, -1), np.stack([pobs[a] for a in par.possible_agents]))
    for clone in (copy.deepcopy(par), pickle.loads(pickle.dumps(par))):
        a = {ag: np.full(3, -0.2) for ag in par.agents}
        o1, *_ = clone.step(a)
        o2, *_ = copy.deepcopy(par).step(a)
        assert all(np.array_equal(o1[k], o2[k]) for k in o1)


def test_seeded_layouts_replay_and_differ_between_seeds():
    env = _env_with("traffic")
    env.reset(seed=1)
    first = env.task.hazards.ship[0, :, :4].copy()
    env.reset(seed=2)
    assert not np.array_equal(first, env.task.hazards.ship[0, :, :4])
    env.reset(seed=1)
    assert np.array_equal(first, env.task.hazards.ship[0, :, :4])


def test_gymnasium_and_sb3_checkers_pass_with_hazards():
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(marine_formation.RESIDUAL_ENV_ID, hazards="traffic", observe_hazards=2, max_episode_steps=30,
                   base_controller="eso_dsc_robust")
    check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(gym.make(marine_formation.ENV_ID, hazards="island", observe_hazards=2).unwrapped)


def test_rendering_draws_the_hazards():
    pytest.importorskip("matplotlib")
    frames = []
    for spec in (None, "island"):
        env = marine_formation.parallel_env(hazards=spec, render_mode="rgb_array")
        env.reset(seed=0)
        frames.append(env.render())
        env.close()
    assert frames[0].shape == frames[1].shape and frames[0].ndim == 3
    assert (frames[0] != frames[1]).any(axis=-1).mean() > 0.01  # the island and the domains are drawn


# ------------------------------------------------------------------------------------------------------ metrics
def test_episode_metrics_match_an_independent_per_step_computation():
    spec = HazardSpec(obstacles=(Obstacle.circle(300.0, 700.0, 40.0),),
                      encounters=(Encounter("head_on", time=200.0, cpa=60.0),))
    env = _env_with(spec, action_mode="residual", base_controller="eso_dsc_robust", max_episode_steps=500)
    env.reset(seed=4)
    task = env.task
    min_obstacle, min_ship, domain, min_cpa = np.inf, np.inf, np.zeros(3), np.inf
    while env.agents:
        _, _, _, _, infos = env.step({a: np.zeros(3) for a in env.agents})
        eta = task.sim.eta[0]
        row = task.hazards.ship[0, 0]
        ship_poly = _hull((row[S_N], row[S_E], row[S_CHI]))
        min_obstacle = min(min_obstacle, hull_obstacle_clearance(eta, L, B, [[300.0, 700.0]], 40.0).min())
        min_ship = min(min_ship, hull_obstacle_clearance(eta, L, B, ship_poly).min())
        for v in range(3):
            d = np.array([row[S_N] - eta[v, 0], row[S_E] - eta[v, 1]])
            c, s = math.cos(eta[v, 2]), math.sin(eta[v, 2])
            x, y = c * d[0] + s * d[1], -s * d[0] + c * d[1]
            domain[v] += (x / (4 * L)) ** 2 + (y / (1.6 * L)) ** 2 < 1
            min_cpa = min(min_cpa, np.hypot(*d))  # the closest approach reached
    m = infos["vessel_0"]
    assert m["min_obstacle_clearance"] == pytest.approx(min_obstacle, abs=1e-9)
    assert m["min_ship_clearance"] == pytest.approx(min_ship, abs=1e-9)
    assert m["min_cpa"] == pytest.approx(min_cpa, abs=1e-6)
    assert m["domain_violations"] == domain.max() > 0
    assert m["groundings"] == 0 and m["ship_collisions"] == 0 and m["encounters"] >= 1


def test_the_robust_expert_without_avoidance_grounds_on_the_island():
    env = _env_with("island", action_mode="residual", base_controller="eso_dsc_robust")
    env.reset(seed=0)
    infos = {}
    while env.agents:
        _, _, term, _, infos = env.step({a: np.zeros(3) for a in env.agents})
    assert any(term.values()) and infos["vessel_0"]["groundings"] >= 1 and infos["vessel_0"]["grounding"]
    assert infos["vessel_0"]["min_obstacle_clearance"] < 0


# ---------------------------------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("make, match", [
    (lambda: Obstacle.circle(0.0, 0.0, -5.0), "radius"),
    (lambda: Obstacle.circle(float("nan"), 0.0, 5.0), "finite"),
    (lambda: Obstacle(((0, 0), (100, 0), (50, 10), (100, 100), (0, 100))), "convex"),
    (lambda: Obstacle(((0, 0), (10, 0), (20, 0))), "convex"),
    (lambda: Obstacle(((0.0, 0.0),)), "radius > 0"),
    (lambda: TrafficShip(((0, 0), (0, 0)), 3.0), "coincide"),
    (lambda: TrafficShip(((0, 0), (10, 0)), -3.0), "speed"),
    (lambda: Encounter("sideways"), "kind"),
    (lambda: HazardSpec(obstacles=tuple(Obstacle.circle(5000.0 + 100 * k, 0, 1.0) for k in range(33))), "at most 32"),
    (lambda: HazardSpec(random_encounters=17), "random_encounters"),
    (lambda: marine_formation.parallel_env(hazards="volcano"), "hazards must be one of"),
    (lambda: marine_formation.parallel_env(hazards={"rocks": 1}), "unknown hazards field"),
    (lambda: marine_formation.parallel_env(observe_hazards=-1), "observe_hazards"),
    (lambda: marine_formation.parallel_env(hazards=HazardSpec(obstacles=(Obstacle.circle(0.0, 0.0, 30.0),))),
     "obstacle 0"),
    (lambda: marine_formation.parallel_env(hazards=HazardSpec(ships=(TrafficShip(((0.0, 100.0), (1000, 100)),
                                                                                 3.0),))), "overlaps the fleet"),
])
def test_bad_hazards_are_refused_at_construction(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_the_benchmark_reports_the_safety_metrics_and_reloads_them(tmp_path):
    from marine_formation.cli import main as cli

    out = tmp_path / "run"
    assert cli(["benchmark", "--scenarios", "island,nominal", "--controllers", "eso_dsc_robust", "--seeds", "1",
                "--seconds", "260", "--out", str(out), "--quiet"]) == 0
    records = json.loads((out / "results.json").read_text())["records"]
    island = next(r for r in records if r["scenario"] == "island")
    nominal = next(r for r in records if r["scenario"] == "nominal")
    assert island["groundings"] >= 1 and island["min_obstacle_clearance"] < 0 and "groundings" not in nominal
    assert "Hazards:" in (out / "summary.md").read_text()
    scenes = json.loads((out / "results.json").read_text())["scenes"]
    assert set(scenes) == {"island"} and len(scenes["island"]["eso_dsc_robust"]["obstacles"]) == 1
    assert cli(["report", str(out)]) == 0  # the safety fields and the scene pass the schema's checks on reload
    assert "groundings" in (out / "results.csv").read_text().splitlines()[0]
    if importlib.util.find_spec("matplotlib") is not None:
        assert (out / "hazards.png").is_file()


def test_imazu_situations_meet_the_leader_together_from_imazus_directions():
    """At one instant between 330 and 390 s every target of a situation is within 20 m of the leader's planned
    position, and those closing no slower than IMAZU_CLOSING sail Imazu's course and speed (TUD_RL's encoding)."""
    from marine_formation.hazards.spec import IMAZU, IMAZU_CLOSING, IMAZU_SLOW

    path_env = _env_with("imazu_1")
    path = path_env.config.resolved.mission.path
    times = np.linspace(0.0, 600.0, 60001)
    lead = path.leader(times)
    for situation in (1, 4, 10, 13, 16, 19, 22):
        env = _env_with(f"imazu_{situation}")
        env.reset(seed=situation)
        w = env.task.hazards
        assert w.n_ships[0] == len(IMAZU[situation])
        gaps = []
        for s, (course, slow) in enumerate(IMAZU[situation]):
            row = w.ship[0, s]
            v = row[S_U] * np.array([math.cos(row[S_CHI]), math.sin(row[S_CHI])])
            track = np.array([row[S_N], row[S_E]]) + times[:, None] * v
            gap = np.hypot(*(track - lead.eta[:, :2]).T)
            gaps.append(gap)
            k = int(np.argmin(gap))
            speed_lead = np.hypot(*lead.eta_dot[k, :2])
            relative = math.remainder(row[S_CHI] - lead.eta[k, 2], 2 * math.pi)
            closing = np.hypot(math.cos(math.radians(course)) * (IMAZU_SLOW if slow else 1) - 1,
                               math.sin(math.radians(course)) * (IMAZU_SLOW if slow else 1))
            if slow or closing >= IMAZU_CLOSING:  # Imazu's own course and speed
                assert math.degrees(relative) == pytest.approx(course if course != 180 else math.copysign(
                    180, math.degrees(relative)), abs=1.5), (situation, s)
                assert row[S_U] / speed_lead == pytest.approx(IMAZU_SLOW if slow else 1.0, rel=0.02)
        worst = np.max(gaps, axis=0)  # the farthest target from the leader at each instant
        k = int(np.argmin(worst))
        assert worst[k] <= 20.5 and 329.0 <= times[k] <= 391.0, (situation, worst[k], times[k])


def test_the_imazu_scenario_draws_one_situation_per_episode():
    env = marine_formation.parallel_env(scenario="imazu")
    counts = set()
    for seed in range(20):
        env.reset(seed=seed)
        counts.add(int(env.task.hazards.n_ships[0]))
    assert counts == {1, 2, 3}


def test_the_hazard_sensor_samples_late_and_holds_between_updates():
    """A noiseless sensor of update period 10 s and latency 4 s: each sample is the ship's position 4 s before its
    update instant (back along its straight course), held until the next update."""
    from marine_formation.hazards import HazardSensor
    from marine_formation.hazards.traffic import M_E, M_N, M_T

    ship = TrafficShip(((3000.0, -3000.0), (3000.0, 3000.0)), speed=5.0)
    sensor = HazardSensor(update_period=10.0, latency=4.0)
    env = _env_with(HazardSpec(ships=(ship,), sensor=sensor), action_mode="residual")
    env.reset(seed=0)
    row = env.task.hazards.ship[0, 0]
    for _ in range(45):  # 22.5 s
        _run(env, 1)
        t = env.task.sim.state.t[0]
        sampled = row[M_T]
        assert sampled == pytest.approx(10.0 * math.floor(t / 10.0 + 1e-9))  # updates at 0, 10, 20 s
        assert (row[M_N], row[M_E]) == pytest.approx((3000.0, -3000.0 + 5.0 * (sampled - 4.0)), abs=1e-9)
    noisy = _env_with(HazardSpec(ships=(ship,), sensor="ais"), observe_hazards=1)
    noisy.reset(seed=0)
    w = noisy.task.hazards.ship[0, 0]
    assert abs(w[M_N] - w[S_N]) > 0 and abs(w[M_N] - w[S_N]) < 30  # 5 m std: off, and not far off


def test_a_mixture_of_hazard_and_hazard_free_scenarios_keeps_one_layout():
    """Observations the same size in every member (observe_hazards explicit), the state padded to the hazard
    member's, the hazard infos given by every env (no hit and no hazard, inf, where its member has none)."""
    env = marine_formation.parallel_env(scenario="nominal,traffic", observe_hazards=2)
    dims = set()
    for seed in range(12):
        obs, infos = env.reset(seed=seed)
        dims.add(obs["vessel_0"].shape)
        assert env.state().shape == env.state_space.shape == (9 * 3 + 1 + 9 * 4,)
        scenario = infos["vessel_0"]["scenario"]
        clearance = infos["vessel_0"]["hazard_clearance"]
        assert (clearance == np.inf) == (scenario == "nominal")
        assert infos["vessel_0"]["grounding"] is False
    assert dims == {(18 + 2 * HAZARD_OBS,)}
    _run(env, 3)
