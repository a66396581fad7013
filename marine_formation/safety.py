"""Hull-aware separation: the clearance between two hull footprints, one compiled implementation.

A hull's waterplane footprint is its ``L x B`` rectangle (length along the heading, beam across, centred on the
vessel's position): it holds the real hull, whose bow tapers inside it, so clearances are conservative by at most
the bow's taper and exact at the parallel midbody and the stern. Two vessels' clearance is the exact Euclidean
distance between their rectangles when they are apart, and minus the penetration depth (the shortest
translation that separates them, along one of the four edge normals: the separating-axis theorem) when they
overlap; zero when they touch. The first releases used a capsule of the same length and beam, which cuts the
rectangle's corners by up to ``(sqrt(2) - 1) B / 2`` (3.89 m for the Northern Clipper) and was optimistic at
oblique angles.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import JIT, INNER, njit


@njit(**JIT)
def _point_segment2(px, py, ax, ay, bx, by):
    dx, dy = bx - ax, by - ay
    d2 = dx * dx + dy * dy
    s = 0.0 if d2 == 0.0 else min(max(((px - ax) * dx + (py - ay) * dy) / d2, 0.0), 1.0)
    x, y = ax + s * dx - px, ay + s * dy - py
    return x * x + y * y


@njit(**INNER)
def _corners(n, e, c, s, length, beam):
    """The rectangle's four corners at heading ``(c, s) = (cos psi, sin psi)``, in order around it:
    ``(x0, x1, x2, x3), (y0, y1, y2, y3)`` (north, east)."""
    hl, hb = 0.5 * length, 0.5 * beam
    return ((n + c * hl - s * hb, n + c * hl + s * hb, n - c * hl + s * hb, n - c * hl - s * hb),
            (e + s * hl + c * hb, e + s * hl - c * hb, e - s * hl - c * hb, e - s * hl + c * hb))


@njit(**INNER)
def _axis_gap(ax_, ay_, bx_, by_, ux, uy):
    """The gap between the projections of two corner sets on the axis ``(ux, uy)`` (negative: they overlap)."""
    lo_a = hi_a = ax_[0] * ux + ay_[0] * uy
    lo_b = hi_b = bx_[0] * ux + by_[0] * uy
    for k in range(1, 4):
        pa, pb = ax_[k] * ux + ay_[k] * uy, bx_[k] * ux + by_[k] * uy
        lo_a, hi_a, lo_b, hi_b = min(lo_a, pa), max(hi_a, pa), min(lo_b, pb), max(hi_b, pb)
    return max(lo_b - hi_a, lo_a - hi_b)


@njit(**INNER)
def hull_clearance(n1, e1, psi1, n2, e2, psi2, length, beam):
    """Clearance [m] between two ``length x beam`` rectangular hulls at ``(n, e, psi)`` (see the module doc).
    Symmetric to the bit: every term is computed the same way with the hulls swapped (``nearest_clearances``
    computes each pair once)."""
    c1, s1, c2, s2 = math.cos(psi1), math.sin(psi1), math.cos(psi2), math.sin(psi2)
    ax_, ay_ = _corners(n1, e1, c1, s1, length, beam)
    bx_, by_ = _corners(n2, e2, c2, s2, length, beam)
    # the separating axes: each rectangle's two edge normals
    gap = max(max(_axis_gap(ax_, ay_, bx_, by_, c1, s1), _axis_gap(ax_, ay_, bx_, by_, -s1, c1)),
              max(_axis_gap(ax_, ay_, bx_, by_, c2, s2), _axis_gap(ax_, ay_, bx_, by_, -s2, c2)))
    if gap <= 0.0:
        return gap  # overlapping (or touching): minus the penetration depth
    dist2 = math.inf  # apart: the closest pair is a corner of one and an edge of the other
    for k in range(4):
        m = (k + 1) % 4
        for j in range(4):
            dist2 = min(dist2, _point_segment2(ax_[j], ay_[j], bx_[k], by_[k], bx_[m], by_[m]),
                        _point_segment2(bx_[j], by_[j], ax_[k], ay_[k], ax_[m], ay_[m]))
    return math.sqrt(dist2)


@njit(**INNER)
def nearest_clearances(eta, r0, n, length, beam, out, k):
    """``out[k, v]`` = the clearance of vessel ``v`` (row ``r0 + v`` of ``eta``) to its nearest other vessel of the
    ``n`` (``inf`` alone), each pair's clearance computed once."""
    for v in range(n):
        out[k, v] = math.inf
    for v in range(n):
        i = r0 + v
        for w in range(v + 1, n):
            j = r0 + w
            d = hull_clearance(eta[i, 0], eta[i, 1], eta[i, 2], eta[j, 0], eta[j, 1], eta[j, 2], length, beam)
            out[k, v] = min(out[k, v], d)
            out[k, w] = min(out[k, w], d)


@njit(**JIT)
def _clearances(eta, length, beam, out):
    n = eta.shape[0]
    for a in range(n):
        for b in range(n):
            out[a, b] = math.inf if a == b else hull_clearance(eta[a, 0], eta[a, 1], eta[a, 2], eta[b, 0],
                                                               eta[b, 1], eta[b, 2], length, beam)


def clearance_matrix(eta, length: float, beam: float) -> np.ndarray:
    """Pairwise hull clearances [m] of vessels at ``eta (V, 3)``, ``(V, V)`` with ``inf`` on the diagonal."""
    eta = np.ascontiguousarray(eta, dtype=np.float64).reshape(-1, 3)
    out = np.empty((eta.shape[0], eta.shape[0]))
    _clearances(eta, float(length), float(beam), out)
    return out


def nearest_clearance(eta, length: float, beam: float) -> float:
    """The smallest clearance between two of the vessels at ``eta (V, 3)`` (``inf`` for one vessel)."""
    return float(clearance_matrix(eta, length, beam).min())


# hull_clearance is an inner kernel (no Python wrapper); from Python, clearance_matrix and nearest_clearance
__all__ = ["clearance_matrix", "nearest_clearance"]
