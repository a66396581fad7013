"""Traffic ships: kinematic hulls on waypoint plans, with an optional rule-following behaviour, advanced in the
compiled outputs once per decision step.

**Kinematic, not a Fossen model, on purpose.** A traffic ship is a scenario's moving hazard whose track the
scenario must control (where it meets the formation, at what CPA): a kinematic ship sails exactly the course and
speed it is given, so an encounter is the one drawn and a test can check its motion against its equations. Its
hull, sea loads and thrusters would add nothing the formation feels (there is no contact force and no wake
model) and would make the drawn encounter drift with the sea. The ship's state is ``(n, e, chi, U)``; per step of
``h`` seconds its course turns toward the desired one at most ``r_max h`` and it moves along the mean course:

    chi_{k+1} = chi_k + clip(wrap(chi_d - chi_k), -r_max h, r_max h)
    p_{k+1}   = p_k + U h [cos chi_m, sin chi_m],   chi_m = chi_k + (chi_{k+1} - chi_k) / 2

exact on a straight course, second order in a turn. ``r_max = U / (2.5 L)``: the turn of IMO's manoeuvrability
standard's largest tactical diameter, 5 ship lengths (IMO MSC.137(76), 2002, 5.3.1). The desired course points at
the next waypoint (the ship switches to the next when it is within one step's run of the current one, and keeps its
course after the last).

**Rules** (``behaviour="colregs"``): when the ship is the give-way vessel toward a fleet vessel (the vessel is
head-on, on the ship's starboard side crossing, or ahead being overtaken: :func:`~.geometry.encounter_class` from
the ship's side) with a risk of collision (CPA below :data:`RISK_CPA_LENGTHS` ship lengths, TCPA within
:data:`REACTION_TIME`), it alters course :data:`GIVE_WAY_TURN` to starboard (Rules 14 and 15: to starboard, so as to
pass astern of a crossing vessel; Rule 8(b): large enough to be readily apparent), holds that course until it is
past every vessel it gave way to (every TCPA negative), then resumes its plan. A stand-on ship keeps course and
speed (Rule 17(a)(i)).
"""

from __future__ import annotations

import math

from .._jit import INNER, njit
from ..frames import wrap
from .geometry import GIVE_WAY_CLASSES, cpa_tcpa, encounter_class

# Columns of a ship's row ``ship (E, S, SHIP_DIM)``: true state, hull, plan, behaviour, then its measurement.
(S_N, S_E, S_CHI, S_U, S_LENGTH, S_BEAM, S_RATE, S_LEG, S_RULES, S_AVOIDING, S_AVOID_CHI,
 M_N, M_E, M_CHI, M_U, M_T, S_COS, S_SIN, S_REACH) = range(19)
SHIP_DIM = 19  # S_COS, S_SIN: of the course, kept with it; S_REACH: the hull's half diagonal (its bounding circle)
#: A risk of collision for the ship's rule: CPA below this many of its lengths [L].
RISK_CPA_LENGTHS = 2.0
#: The ship acts on a risk whose TCPA is within this many seconds (full scale; Froude-scaled).
REACTION_TIME = 240.0
#: The give-way ship's alteration to starboard [rad].
GIVE_WAY_TURN = math.radians(30.0)
#: The largest tactical diameter of IMO MSC.137(76) 5.3.1, in ship lengths: ``r_max = U / (diameter L / 2)``.
TACTICAL_DIAMETER = 5.0


@njit(**INNER)
def _plan_course(ship, wp, n_wp, e, s, h):
    """The course to the ship's current waypoint (advancing to the next when within one step's run)."""
    row = ship[e, s]
    leg = int(row[S_LEG])
    last = n_wp[e, s] - 1
    dn, de = wp[e, s, leg, 0] - row[S_N], wp[e, s, leg, 1] - row[S_E]
    while leg < last and math.sqrt(dn * dn + de * de) <= row[S_U] * h:
        leg += 1
        dn, de = wp[e, s, leg, 0] - row[S_N], wp[e, s, leg, 1] - row[S_E]
    row[S_LEG] = leg
    if leg == last and math.sqrt(dn * dn + de * de) <= row[S_U] * h:
        return row[S_CHI]  # past the last waypoint: straight on
    return math.atan2(de, dn)


@njit(**INNER)
def _gives_way(row, eta, nu, r0, n_vessels, reaction_time):
    """Whether the ship must give way to one of the fleet's vessels now, and whether any risk is still ahead."""
    c, s = row[S_COS], row[S_SIN]
    must, ahead = False, False
    for v in range(n_vessels):
        i = r0 + v
        cv, sv = math.cos(eta[i, 2]), math.sin(eta[i, 2])
        vn, ve = cv * nu[i, 0] - sv * nu[i, 1], sv * nu[i, 0] + cv * nu[i, 1]
        dn, de = eta[i, 0] - row[S_N], eta[i, 1] - row[S_E]
        cpa, tcpa = cpa_tcpa(dn, de, vn - row[S_U] * c, ve - row[S_U] * s)
        if tcpa > 0.0:
            ahead = True
        if cpa < RISK_CPA_LENGTHS * row[S_LENGTH] and 0.0 < tcpa <= reaction_time:
            kind = encounter_class(dn, de, row[S_CHI], eta[i, 2])
            for g in GIVE_WAY_CLASSES:
                must = must or kind == g
    return must, ahead


@njit(**INNER)
def advance_traffic(e, h, ship, wp, n_wp, n_ships, eta, nu, n_vessels, reaction_time):
    """Advance env ``e``'s ships by ``h`` seconds (the module doc's equations and rules)."""
    if h <= 0.0:
        return
    for s in range(n_ships[e]):
        row = ship[e, s]
        desired = _plan_course(ship, wp, n_wp, e, s, h)
        if row[S_RULES] > 0.0:
            must, ahead = _gives_way(row, eta, nu, e * n_vessels, n_vessels, reaction_time)
            if row[S_AVOIDING] == 0.0 and must:
                row[S_AVOIDING], row[S_AVOID_CHI] = 1.0, row[S_CHI] + GIVE_WAY_TURN
            elif row[S_AVOIDING] > 0.0 and not ahead:
                row[S_AVOIDING] = 0.0
            if row[S_AVOIDING] > 0.0:
                desired = row[S_AVOID_CHI]
        step = row[S_RATE] * h
        turn = min(max(wrap(desired - row[S_CHI]), -step), step)
        mid = row[S_CHI] + 0.5 * turn
        row[S_N] += row[S_U] * h * math.cos(mid)
        row[S_E] += row[S_U] * h * math.sin(mid)
        row[S_CHI] = wrap(row[S_CHI] + turn)
        row[S_COS], row[S_SIN] = math.cos(row[S_CHI]), math.sin(row[S_CHI])


@njit(**INNER)
def measure_traffic(e, t, ship, n_ships, sensor, normals, fresh):
    """The hazard sensor's sample of each ship of env ``e`` when its update is due (or ``fresh``, after a reset):
    the state ``latency`` seconds ago (back along its velocity) plus white noise; held between updates.
    ``sensor = (position std, course std, speed std, update period, latency)``."""
    for s in range(n_ships[e]):
        row = ship[e, s]
        if not (fresh or t - row[M_T] >= sensor[3] - 1e-9):
            continue
        back = sensor[4]
        c, sn = row[S_COS], row[S_SIN]
        z = normals[e, s]
        row[M_N] = row[S_N] - row[S_U] * back * c + sensor[0] * z[0]
        row[M_E] = row[S_E] - row[S_U] * back * sn + sensor[0] * z[1]
        row[M_CHI] = wrap(row[S_CHI] + sensor[1] * z[2])
        row[M_U] = max(row[S_U] + sensor[2] * z[3], 0.0)
        row[M_T] = t
