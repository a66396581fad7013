"""Encounter geometry, compiled once and shared by the env's outputs, the metrics and the traffic's rules.

* **Clearance** of a hull to an obstacle (a convex polygon rounded by a radius: a circle is one vertex) and to a
  traffic ship's hull: :func:`marine_formation.safety.convex_clearance` of their outlines, minus the radius.
* **CPA and TCPA** of two constant velocities (the closed form): with the target's position ``d`` and velocity
  ``w`` relative to the own vessel, ``TCPA = -(d . w) / |w|^2`` and ``CPA = |d + w TCPA|`` (0 relative velocity:
  ``TCPA = 0``, ``CPA = |d|``). Negative TCPA: the closest point is past.
* **Encounter class** by COLREGs Rules 13-15 from the relative bearings (:func:`encounter_class`).
* **Ship domain**: the ellipse of Fujii and Tanaka (1971), semi-axes ``4 L`` ahead and astern and ``1.6 L`` abeam
  of the own ship, centred on it (the open-sea domain: major axis 8 L, minor 3.2 L; Fujii, Y., Tanaka, K.,
  "Traffic capacity", Journal of Navigation 24(4), 1971). A target whose centre lies inside violates it.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import INNER, JIT, njit
from ..frames import unrotate, wrap
from ..safety import convex_clearance, hull_corners

#: Encounter classes of a vessel-ship pair, from the own vessel's point of view (index order of the observation's
#: one-hot and of ``info``): none, Rule 14 head-on, Rule 15 crossing with the target on the own starboard side
#: (own gives way), Rule 15 crossing with the target to port (own stands on), Rule 13 the own vessel overtaking,
#: Rule 13 the own vessel being overtaken (stands on, Rule 17).
ENCOUNTER_CLASSES = ("none", "head_on", "crossing_give_way", "crossing_stand_on", "overtaking", "overtaken")
NONE, HEAD_ON, GIVE_WAY, STAND_ON, OVERTAKING, OVERTAKEN = range(6)
#: The classes whose own vessel must keep out of the way (Rules 13, 14, 15, 16).
GIVE_WAY_CLASSES = (HEAD_ON, GIVE_WAY, OVERTAKING)
#: Rule 13(b): a vessel is overtaking when "coming up with another vessel from a direction more than 22.5 degrees
#: abaft her beam": relative bearings from 112.5 to 247.5 degrees (the sternlight's 135-degree arc, Rule 21(c)).
STERN_SECTOR = (math.radians(112.5), math.radians(247.5))
#: Rule 14(b): head-on when the other vessel is seen "ahead or nearly ahead" with the masthead lights "in a line or
#: nearly in a line". The Rule gives no number; 6 degrees each side of the bow, for the bearing of each vessel from
#: the other, is the half-angle common encounter classifiers use for it.
HEAD_ON_HALF_ANGLE = math.radians(6.0)
#: Fujii and Tanaka's (1971) open-sea domain, semi-axes in own ship lengths (along the heading, across it).
DOMAIN_SEMI_AXES = (4.0, 1.6)


@njit(**JIT)
def cpa_tcpa(dn, de, wn, we):
    """``(CPA [m], TCPA [s])`` of a target at ``(dn, de)`` moving at ``(wn, we)`` relative to the own vessel (NED)."""
    w2 = wn * wn + we * we
    tcpa = 0.0 if w2 == 0.0 else -(dn * wn + de * we) / w2
    x, y = dn + wn * tcpa, de + we * tcpa
    return math.sqrt(x * x + y * y), tcpa


@njit(**INNER)
def _bearing(dn, de, heading):
    """The relative bearing [rad] of the direction ``(dn, de)`` from a heading, in ``[0, 2 pi)``, clockwise."""
    b = math.atan2(de, dn) - heading
    b = b % (2.0 * math.pi)
    return 0.0 if b >= 2.0 * math.pi else b


@njit(**JIT)
def encounter_class(dn, de, own_heading, target_heading):
    """The COLREGs class of a target at ``(dn, de)`` from the own vessel (:data:`ENCOUNTER_CLASSES`), from the
    target's relative bearing ``beta`` (from the own bow) and the own vessel's ``alpha`` (from the target's bow):
    ``alpha`` in the stern sector and ``beta`` not: the own vessel overtakes; ``beta`` there and ``alpha`` not: it
    is overtaken; both there: the two ships are abaft each other (moving apart, no encounter); both within
    :data:`HEAD_ON_HALF_ANGLE` of the bow: head-on; otherwise crossing, the own vessel giving way to a target on
    its starboard side (``beta`` below pi) and standing on to one on its port side. Whether the encounter holds a
    risk of collision is CPA and TCPA's question, not this one's."""
    beta = _bearing(dn, de, own_heading)
    alpha = _bearing(-dn, -de, target_heading)
    lo, hi = STERN_SECTOR
    own_astern, target_astern = lo <= alpha <= hi, lo <= beta <= hi
    if own_astern and target_astern:
        return NONE
    if own_astern:
        return OVERTAKING
    if target_astern:
        return OVERTAKEN
    if abs(wrap(beta)) <= HEAD_ON_HALF_ANGLE and abs(wrap(alpha)) <= HEAD_ON_HALF_ANGLE:
        return HEAD_ON
    return GIVE_WAY if beta < math.pi else STAND_ON


@njit(**INNER)
def in_domain_cs(dn, de, c, s, own_length):
    """:func:`in_domain` with the own heading's cosine and sine given (computed once for every target)."""
    x, y = unrotate(c, s, dn, de)
    a, b = DOMAIN_SEMI_AXES[0] * own_length, DOMAIN_SEMI_AXES[1] * own_length
    return (x / a) ** 2 + (y / b) ** 2 < 1.0


@njit(**JIT)
def in_domain(dn, de, own_heading, own_length):
    """Whether a target at ``(dn, de)`` (NED, from the own vessel) lies inside the own vessel's Fujii ellipse."""
    return in_domain_cs(dn, de, math.cos(own_heading), math.sin(own_heading), own_length)


@njit(**INNER)
def polygon_clearance(hx, hy, vx, vy, nv, radius):
    """Clearance [m] of the hull of corners ``(hx, hy)`` (:func:`~marine_formation.safety.hull_corners`) to an
    obstacle: the convex polygon of the first ``nv`` vertices ``(vx, vy)`` rounded by ``radius`` (the Minkowski sum
    with a disc, so the clearance of the core polygon minus the radius is exact, apart or overlapping). A traffic
    ship is the polygon of its hull's corners, radius 0."""
    return convex_clearance(hx, hy, 4, vx, vy, nv) - radius


@njit(**INNER)
def obstacle_clearance(n, e, psi, length, beam, vx, vy, nv, radius):
    """:func:`polygon_clearance` of a ``length x beam`` hull at ``(n, e, psi)``."""
    hx, hy = hull_corners(n, e, psi, length, beam)
    return polygon_clearance(hx, hy, vx, vy, nv, radius)


@njit(**INNER)
def nearest_point(pn, pe, vx, vy, nv):
    """The point of the convex polygon (its first ``nv`` vertices; one vertex: a point, two: a segment) nearest to
    ``(pn, pe)``, on its boundary: where a vessel sees an obstacle (its radius aside)."""
    best, bn, be = math.inf, vx[0], vy[0]
    for k in range(max(nv if nv >= 3 else nv - 1, 1)):
        m = (k + 1) % nv
        dx, dy = vx[m] - vx[k], vy[m] - vy[k]
        d2 = dx * dx + dy * dy
        s = 0.0 if d2 == 0.0 else min(max(((pn - vx[k]) * dx + (pe - vy[k]) * dy) / d2, 0.0), 1.0)
        qn, qe = vx[k] + s * dx, vy[k] + s * dy
        dist2 = (qn - pn) ** 2 + (qe - pe) ** 2
        if dist2 < best:
            best, bn, be = dist2, qn, qe
    return bn, be


@njit(**JIT)
def _clearance_rows(poses, length, beam, vx, vy, nv, radius, out):
    for i in range(poses.shape[0]):
        out[i] = obstacle_clearance(poses[i, 0], poses[i, 1], poses[i, 2], length, beam, vx, vy, nv, radius)


def hull_obstacle_clearance(poses, length: float, beam: float, vertices, radius: float = 0.0) -> np.ndarray:
    """Clearance [m] of ``length x beam`` hulls at ``poses (..., 3)`` to the obstacle of ``vertices (k, 2)`` (north,
    east; a convex polygon in order, a segment or a point) rounded by ``radius``: the numpy face of the kernel the
    env uses."""
    poses = np.asarray(poses, dtype=np.float64)
    flat = np.ascontiguousarray(poses.reshape(-1, 3))
    v = np.ascontiguousarray(np.asarray(vertices, dtype=np.float64).reshape(-1, 2))
    out = np.empty(flat.shape[0])
    _clearance_rows(flat, float(length), float(beam), np.ascontiguousarray(v[:, 0]), np.ascontiguousarray(v[:, 1]),
                    v.shape[0], float(radius), out)
    return out.reshape(poses.shape[:-1])


__all__ = ["ENCOUNTER_CLASSES", "cpa_tcpa", "encounter_class", "in_domain", "hull_obstacle_clearance"]
