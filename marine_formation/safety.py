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
def rectangle_corners(n, e, c, s, length, beam):
    """The rectangle's four corners at heading ``(c, s) = (cos psi, sin psi)``, in order around it:
    ``(x0, x1, x2, x3), (y0, y1, y2, y3)`` (north, east)."""
    hl, hb = 0.5 * length, 0.5 * beam
    return ((n + c * hl - s * hb, n + c * hl + s * hb, n - c * hl + s * hb, n - c * hl - s * hb),
            (e + s * hl + c * hb, e + s * hl - c * hb, e - s * hl - c * hb, e - s * hl + c * hb))


@njit(**INNER)
def _edges(n):
    """The edges of a convex polygon of ``n`` vertices: ``n`` (a polygon), 1 (a segment) or 0 (a point)."""
    return n if n >= 3 else n - 1


@njit(**INNER)
def _max_gap(ax_, ay_, na, bx_, by_, nb, px, py, npoly):
    """The largest gap between the projections of polygons ``a`` and ``b`` on the edge normals of polygon ``p``
    (one of them); negative: they overlap on every one of those axes."""
    gap = -math.inf
    for k in range(_edges(npoly)):
        m = (k + 1) % npoly
        ux, uy = py[k] - py[m], px[m] - px[k]
        norm = math.sqrt(ux * ux + uy * uy)
        if norm == 0.0:
            continue
        ux, uy = ux / norm, uy / norm
        lo_a = hi_a = ax_[0] * ux + ay_[0] * uy
        for j in range(1, na):
            p = ax_[j] * ux + ay_[j] * uy
            lo_a, hi_a = min(lo_a, p), max(hi_a, p)
        lo_b = hi_b = bx_[0] * ux + by_[0] * uy
        for j in range(1, nb):
            p = bx_[j] * ux + by_[j] * uy
            lo_b, hi_b = min(lo_b, p), max(hi_b, p)
        gap = max(gap, max(lo_b - hi_a, lo_a - hi_b))
    return gap


@njit(**INNER)
def _vertex_edge2(ax_, ay_, na, bx_, by_, nb):
    """The smallest squared distance from a vertex of ``a`` to an edge (or the vertex, for a point) of ``b``."""
    dist2 = math.inf
    for k in range(max(_edges(nb), 1)):
        m = (k + 1) % nb
        for j in range(na):
            dist2 = min(dist2, _point_segment2(ax_[j], ay_[j], bx_[k], by_[k], bx_[m], by_[m]))
    return dist2


@njit(**INNER)
def convex_clearance(ax_, ay_, na, bx_, by_, nb):
    """Clearance [m] between two convex polygons given by their first ``na`` and ``nb`` vertices in order around
    them (north ``x``, east ``y``; tuples or arrays); a polygon of one vertex is a point, of two a segment, and at
    least one of the two has three or more. Apart: the exact Euclidean distance (the closest pair is a vertex of
    one and an edge of the other). Overlapping or touching: minus the penetration depth, the shortest translation
    that separates them, which lies along one of the edge normals (the separating-axis theorem). Symmetric to the
    bit: every term is computed the same way with the polygons swapped."""
    gap = max(_max_gap(ax_, ay_, na, bx_, by_, nb, ax_, ay_, na), _max_gap(ax_, ay_, na, bx_, by_, nb, bx_, by_, nb))
    if gap <= 0.0:
        return gap
    return math.sqrt(min(_vertex_edge2(ax_, ay_, na, bx_, by_, nb), _vertex_edge2(bx_, by_, nb, ax_, ay_, na)))


@njit(**INNER)
def hull_corners(n, e, psi, length, beam):
    """The four corners of a ``length x beam`` hull rectangle at ``(n, e, psi)``, in order around it."""
    return rectangle_corners(n, e, math.cos(psi), math.sin(psi), length, beam)


@njit(**INNER)
def hull_clearance(n1, e1, psi1, n2, e2, psi2, length, beam):
    """Clearance [m] between two ``length x beam`` rectangular hulls at ``(n, e, psi)`` (see the module doc):
    :func:`convex_clearance` of their rectangles."""
    ax_, ay_ = hull_corners(n1, e1, psi1, length, beam)
    bx_, by_ = hull_corners(n2, e2, psi2, length, beam)
    return convex_clearance(ax_, ay_, 4, bx_, by_, 4)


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
