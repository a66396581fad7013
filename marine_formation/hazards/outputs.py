"""What the hazards do to each env at a decision step, compiled: the traffic moves and is measured, every vessel's
clearance to every hazard is taken (groundings and ship collisions end the episode), the observation's hazard block
is written, and the episode's safety metrics and COLREGs encounters are accumulated.

**Encounters and their scoring.** A vessel-ship pair is in an encounter from the first step with a risk of
collision (CPA below :data:`ENCOUNTER_CPA_LENGTHS` own lengths, TCPA within the reaction time) until the CPA is past
(TCPA <= 0). Its class is fixed at onset (:func:`~.geometry.encounter_class`, the vessel's role). At its end it is
scored pass or fail, rule by rule, after the structure of Woerner, Benjamin, Novitzky and Leonard's protocol
evaluation (Autonomous Robots 43, 2019: the rules that apply to the role, and whether the manoeuvre met them), in a
simplified binary form:

* give way (head-on, crossing give-way, overtaking; Rules 13-16): the ship never entered the vessel's domain (kept
  out of the way), and in head-on and crossing the vessel never altered more than :data:`PORT_TOLERANCE` to port
  (Rule 14(a), Rule 15 and 17(c): a turn to starboard, never to port);
* stand on (crossing stand-on, overtaken; Rule 17(a)(i)): until the ship entered the domain (after which Rule
  17(b) lets it act) the vessel kept its course within :data:`KEEP_TOLERANCE` and its speed within
  :data:`SPEED_TOLERANCE` of its path speed;
* an encounter that ends in a collision with its ship fails, whatever the role.

Course and speed are judged against the vessel's plan (its slot's heading and speed): a formation vessel that
follows its curving slot keeps its course, and one that turns off it alters course.
"""

from __future__ import annotations

import math

from .._jit import INNER, njit
from ..frames import unrotate, wrap
from ..safety import hull_corners, rectangle_corners
from .geometry import GIVE_WAY, HEAD_ON, OVERTAKEN, OVERTAKING, STAND_ON, cpa_tcpa, encounter_class, \
    in_domain_cs, nearest_point, polygon_clearance
from .traffic import M_CHI, M_E, M_N, M_U, S_BEAM, S_CHI, S_COS, S_E, S_LENGTH, S_N, S_REACH, S_SIN, S_U, \
    advance_traffic, measure_traffic

# Columns of a vessel's hazard accumulator ``(N, HAZARD_ACC_DIM)``.
(H_MIN_OBSTACLE, H_MIN_SHIP, H_MIN_CPA, H_N_DOMAIN, H_N_NEAR, H_N_GROUNDED, H_N_SHIP_HIT, H_N_ENCOUNTERS,
 H_N_COMPLIANT, H_N_ENC, H_SUM_POS2_ENC, H_N_POST, H_SUM_POS2_POST, H_LAST_END, H_SAILED, H_SLOT_SAILED,
 H_PREV_N, H_PREV_E, H_PREV_SN, H_PREV_SE, H_N_SAMPLES) = range(21)
HAZARD_ACC_DIM = 21
# Columns of a vessel-ship pair's encounter record ``(E, V, S, ENC_DIM)``.
(X_ACTIVE, X_CLASS, X_HEADING, X_SPEED, X_PORT, X_KEPT, X_SPEED_DEV, X_DOMAIN, X_HIT) = range(9)
ENC_DIM = 9
#: Entries per observed hazard: valid, the body-frame vector to it (2), its body-frame velocity relative to the
#: vessel (2), clearance, CPA, TCPA, size, is a ship, the encounter class's one-hot (5).
HAZARD_OBS = 15
# The parameters' slots (``params (P_DIM,)``).
(P_LENGTH, P_BEAM, P_SAFETY, P_NEAR, P_POS_SCALE, P_SPEED_SCALE, P_TIME_SCALE, P_REACTION, P_BOUND) = range(9)
P_DIM = 9
#: An encounter's risk: CPA below this many own lengths.
ENCOUNTER_CPA_LENGTHS = 2.0
PORT_TOLERANCE = math.radians(5.0)
KEEP_TOLERANCE = math.radians(10.0)
SPEED_TOLERANCE = 0.25


@njit(**INNER)
def _clip(x, bound):
    if not x == x:
        return 0.0
    return min(max(x, -bound), bound)


@njit(**INNER)
def _ned_velocity(eta, nu, i):
    c, s = math.cos(eta[i, 2]), math.sin(eta[i, 2])
    return c * nu[i, 0] - s * nu[i, 1], s * nu[i, 0] + c * nu[i, 1]


@njit(**INNER)
def _score(rec):
    """Pass or fail of an ended encounter (the module doc)."""
    kind = int(rec[X_CLASS])
    if kind == HEAD_ON or kind == GIVE_WAY:
        return rec[X_DOMAIN] == 0.0 and rec[X_PORT] <= PORT_TOLERANCE
    if kind == OVERTAKING:
        return rec[X_DOMAIN] == 0.0
    if kind == STAND_ON or kind == OVERTAKEN:
        return rec[X_KEPT] <= KEEP_TOLERANCE and rec[X_SPEED_DEV] <= SPEED_TOLERANCE
    return True


@njit(**INNER)
def _encounters(e, v, i, t, eta, nu, slot, slot_dot, ship, n_ships, enc, acc, reaction, length):
    """Open, follow and close the encounters of vessel ``v`` (row ``i``) with env ``e``'s ships (truth). The
    vessel's course and speed are judged against its plan: the change, since onset, of its heading's and its
    speed's departure from its slot's (a vessel that follows its curving slot keeps its course and speed)."""
    vn, ve = _ned_velocity(eta, nu, i)
    c_own, s_own = math.cos(eta[i, 2]), math.sin(eta[i, 2])
    in_any = False
    heading_off = wrap(eta[i, 2] - slot[v, 2])
    speed_off = math.sqrt(vn * vn + ve * ve) - math.sqrt(slot_dot[v, 0] ** 2 + slot_dot[v, 1] ** 2)
    plan_speed = max(math.sqrt(slot_dot[v, 0] ** 2 + slot_dot[v, 1] ** 2), 1e-9)
    a = acc[i]
    for s in range(n_ships[e]):
        row, rec = ship[e, s], enc[e, v, s]
        dn, de = row[S_N] - eta[i, 0], row[S_E] - eta[i, 1]
        cpa, tcpa = cpa_tcpa(dn, de, row[S_U] * row[S_COS] - vn, row[S_U] * row[S_SIN] - ve)
        a[H_MIN_CPA] = min(a[H_MIN_CPA], math.sqrt(dn * dn + de * de))  # the realised CPA: the closest reached
        inside = in_domain_cs(dn, de, c_own, s_own, length)
        in_any = in_any or inside
        if rec[X_ACTIVE] == 0.0:
            if cpa < ENCOUNTER_CPA_LENGTHS * length and 0.0 < tcpa <= reaction:
                kind = encounter_class(dn, de, eta[i, 2], row[S_CHI])
                if kind != 0:
                    rec[X_ACTIVE], rec[X_CLASS], rec[X_HEADING], rec[X_SPEED] = 1.0, kind, heading_off, speed_off
                    rec[X_PORT] = rec[X_KEPT] = rec[X_SPEED_DEV] = rec[X_DOMAIN] = rec[X_HIT] = 0.0
        if rec[X_ACTIVE] > 0.0:
            change = wrap(heading_off - rec[X_HEADING])
            rec[X_PORT] = max(rec[X_PORT], -change)
            if rec[X_DOMAIN] == 0.0 and not inside:
                rec[X_KEPT] = max(rec[X_KEPT], abs(change))
                rec[X_SPEED_DEV] = max(rec[X_SPEED_DEV], abs(speed_off - rec[X_SPEED]) / plan_speed)
            if inside:
                rec[X_DOMAIN] = 1.0
            if tcpa <= 0.0 or rec[X_HIT] > 0.0:  # past its CPA, or ended by a collision
                a[H_N_ENCOUNTERS] += 1.0
                a[H_N_COMPLIANT] += 1.0 if rec[X_HIT] == 0.0 and _score(rec) else 0.0
                a[H_LAST_END] = t
                rec[X_ACTIVE] = 0.0
    return in_any


@njit(**INNER)
def _lower_bound(n, e, reach, h, n_o, obstacles, ship, measured):
    """A lower bound of a hull's clearance to hazard ``h`` (obstacles first, then ships): the distance of their
    centres less both bounding radii (a shape inside a circle is separated by moving it that far, so its
    penetration is no deeper either). The exact clearance is computed only where this bound could beat it."""
    centre, bound = obstacles[6], obstacles[7]
    if h < n_o:
        cn, ce, r = centre[h, 0], centre[h, 1], bound[h]
    else:
        row = ship[h - n_o]
        cn, ce = (row[M_N], row[M_E]) if measured else (row[S_N], row[S_E])
        r = row[S_REACH]
    return math.sqrt((cn - n) * (cn - n) + (ce - e) * (ce - e)) - reach - r


@njit(**INNER)
def _exact(hx, hy, h, n_o, obstacles, ship, measured):
    """The clearance of the hull of corners ``(hx, hy)`` to hazard ``h`` (an obstacle's rounded polygon, or a
    ship's hull at its true or measured pose)."""
    vx, vy, nv, radius = obstacles[0], obstacles[1], obstacles[2], obstacles[3]
    if h < n_o:
        return polygon_clearance(hx, hy, vx[h], vy[h], nv[h], radius[h])
    row = ship[h - n_o]
    if measured:
        sx, sy = hull_corners(row[M_N], row[M_E], row[M_CHI], row[S_LENGTH], row[S_BEAM])
    else:
        sx, sy = rectangle_corners(row[S_N], row[S_E], row[S_COS], row[S_SIN], row[S_LENGTH], row[S_BEAM])
    return polygon_clearance(hx, hy, sx, sy, 4, 0.0)


@njit(**INNER)
def _observe(e, v, i, eta_m, nu_m, mine, ship, n_ships, params, k_obs, col, cand, obs):
    """The vessel's ``k_obs`` nearest hazards by measured clearance, nearest first (the module's layout); ``mine``:
    env ``e``'s obstacle record (:func:`hazard_env`'s). Exact clearances are computed in order of their lower
    bounds until the next bound cannot beat the nearest left: the same choice and order as computing all of them."""
    vx, vy, nv, size, n_obs = mine[0], mine[1], mine[2], mine[4], mine[5]
    length, beam = params[P_LENGTH], params[P_BEAM]
    P, U, T, bound = params[P_POS_SCALE], params[P_SPEED_SCALE], params[P_TIME_SCALE], params[P_BOUND]
    n0, e0, psi = eta_m[i, 0], eta_m[i, 1], eta_m[i, 2]
    c, s = math.cos(psi), math.sin(psi)
    vn, ve = c * nu_m[i, 0] - s * nu_m[i, 1], s * nu_m[i, 0] + c * nu_m[i, 1]
    hx, hy = hull_corners(n0, e0, psi, length, beam)
    reach = 0.5 * math.sqrt(length * length + beam * beam)
    n_o = n_obs[e]
    m = n_o + n_ships[e]
    exact, lower, taken = cand[e, 0], cand[e, 1], cand[e, 2]
    for h in range(m):
        lower[h] = _lower_bound(n0, e0, reach, h, n_o, mine, ship[e], True)
        exact[h] = math.nan
        taken[h] = 0.0
    o = obs[e, v]
    for slot in range(k_obs):
        k = col + HAZARD_OBS * slot
        for j in range(HAZARD_OBS):
            o[k + j] = 0.0
        pick = -1
        while True:  # the untaken hazard of the smallest key (its exact clearance if known, else its bound)
            pick, key = -1, math.inf
            for h in range(m):
                if taken[h] == 0.0:
                    x = exact[h] if exact[h] == exact[h] else lower[h]
                    if pick < 0 or x < key:
                        pick, key = h, x
            if pick < 0 or exact[pick] == exact[pick]:
                break
            exact[pick] = _exact(hx, hy, pick, n_o, mine, ship[e], True)
        if pick < 0:
            continue
        taken[pick] = 1.0
        best = exact[pick]
        if pick < n_o:
            qn, qe = nearest_point(n0, e0, vx[pick], vy[pick], nv[pick])
            dn, de, wn, we = qn - n0, qe - e0, -vn, -ve
            extent, is_ship, kind = size[pick], 0.0, 0
        else:
            row = ship[e, pick - n_o]
            cm, sm = math.cos(row[M_CHI]), math.sin(row[M_CHI])
            dn, de = row[M_N] - n0, row[M_E] - e0
            wn, we = row[M_U] * cm - vn, row[M_U] * sm - ve
            extent, is_ship, kind = row[S_LENGTH], 1.0, encounter_class(dn, de, psi, row[M_CHI])
        cpa, tcpa = cpa_tcpa(dn, de, wn, we)
        x, y = unrotate(c, s, dn, de)
        wx, wy = unrotate(c, s, wn, we)
        o[k] = 1.0
        o[k + 1], o[k + 2] = _clip(x / P, bound), _clip(y / P, bound)
        o[k + 3], o[k + 4] = _clip(wx / U, bound), _clip(wy / U, bound)
        o[k + 5], o[k + 6] = _clip(best / P, bound), _clip(cpa / P, bound)
        o[k + 7], o[k + 8], o[k + 9] = _clip(tcpa / T, bound), _clip(extent / P, bound), is_ship
        if kind > 0:
            o[k + 9 + kind] = 1.0


@njit(**INNER)
def hazard_env(e, n_vessels, t, eta, nu, eta_m, nu_m, slot, slot_dot, hz, add, obs, pos_err, hit):
    """The hazards of env ``e`` at this decision step (the module doc); ``hit[e, v]``: vessel ``v`` grounded or
    struck a ship now (truth, at ``safety_distance`` of clearance)."""
    obstacles, ships, sensor, out, enc, acc, params, k_obs, col, cand = hz
    n_obs = obstacles[5]
    ship, wp, n_wp, n_ships, traffic_t = ships
    sensor_params, normals = sensor
    clearance, grounded, struck, any_grounded, any_struck = out
    length, beam, safety, near = params[P_LENGTH], params[P_BEAM], params[P_SAFETY], params[P_NEAR]
    if add:
        advance_traffic(e, t[e] - traffic_t[e], ship, wp, n_wp, n_ships, eta, nu, n_vessels, params[P_REACTION])
    traffic_t[e] = t[e]
    measure_traffic(e, t[e], ship, n_ships, sensor_params, normals, not add)
    r0 = e * n_vessels
    any_grounded[e], any_struck[e] = False, False
    # env e's obstacles: vertices, vertex counts, radii, sizes, counts of every env, bounding circles
    mine = (obstacles[0][e], obstacles[1][e], obstacles[2][e], obstacles[3][e], obstacles[4][e], n_obs,
            obstacles[6][e], obstacles[7][e])
    reach = 0.5 * math.sqrt(length * length + beam * beam)
    n_o = n_obs[e]
    for v in range(n_vessels):
        i = r0 + v
        hx, hy = hull_corners(eta[i, 0], eta[i, 1], eta[i, 2], length, beam)
        lowest_obstacle, lowest_ship = math.inf, math.inf
        for h in range(n_o):  # exact where the bound could beat the lowest so far: the exact minimum
            if _lower_bound(eta[i, 0], eta[i, 1], reach, h, n_o, mine, ship[e], False) < lowest_obstacle:
                lowest_obstacle = min(lowest_obstacle, _exact(hx, hy, h, n_o, mine, ship[e], False))
        for h in range(n_ships[e]):
            if _lower_bound(eta[i, 0], eta[i, 1], reach, n_o + h, n_o, mine, ship[e], False) < max(lowest_ship,
                                                                                                  safety):
                d = _exact(hx, hy, n_o + h, n_o, mine, ship[e], False)
                lowest_ship = min(lowest_ship, d)
                if d < safety:
                    enc[e, v, h, X_HIT] = 1.0
        clearance[e, v] = min(lowest_obstacle, lowest_ship)
        grounded[e, v] = lowest_obstacle < safety
        struck[e, v] = lowest_ship < safety
        hit[e, v] = grounded[e, v] or struck[e, v]
        any_grounded[e] = any_grounded[e] or grounded[e, v]
        any_struck[e] = any_struck[e] or struck[e, v]
        if add:
            a = acc[i]
            a[H_MIN_OBSTACLE] = min(a[H_MIN_OBSTACLE], lowest_obstacle)
            a[H_MIN_SHIP] = min(a[H_MIN_SHIP], lowest_ship)
            a[H_N_NEAR] += 1.0 if clearance[e, v] < near else 0.0
            a[H_N_GROUNDED] += 1.0 if grounded[e, v] else 0.0
            a[H_N_SHIP_HIT] += 1.0 if struck[e, v] else 0.0
            in_any = _encounters(e, v, i, t[e], eta, nu, slot, slot_dot, ship, n_ships, enc, acc, params[P_REACTION],
                                 length)
            a[H_N_DOMAIN] += 1.0 if in_any else 0.0
            active = False
            for h in range(n_ships[e]):
                active = active or enc[e, v, h, X_ACTIVE] > 0.0
            p2 = pos_err[e, v] * pos_err[e, v]
            if active:
                a[H_N_ENC] += 1.0
                a[H_SUM_POS2_ENC] += p2
            elif a[H_LAST_END] > -math.inf:
                a[H_N_POST] += 1.0
                a[H_SUM_POS2_POST] += p2
            sn, se = slot[v, 0], slot[v, 1]
            if a[H_N_SAMPLES] > 0.0:
                a[H_SAILED] += math.sqrt((eta[i, 0] - a[H_PREV_N]) ** 2 + (eta[i, 1] - a[H_PREV_E]) ** 2)
                a[H_SLOT_SAILED] += math.sqrt((sn - a[H_PREV_SN]) ** 2 + (se - a[H_PREV_SE]) ** 2)
            a[H_PREV_N], a[H_PREV_E], a[H_PREV_SN], a[H_PREV_SE] = eta[i, 0], eta[i, 1], sn, se
            a[H_N_SAMPLES] += 1.0
        if k_obs > 0:
            _observe(e, v, i, eta_m, nu_m, mine, ship, n_ships, params, k_obs, col, cand, obs)
