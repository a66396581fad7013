"""Hull-aware separation: the clearance between two hull footprints, one compiled implementation.

A hull's waterplane footprint is a capsule (a stadium): the segment of length ``L - B`` along the
heading through the vessel's position, widened by ``B / 2`` on every side, so its length is ``L``
and its beam ``B``. Two vessels' clearance is the distance between their segments minus ``B``:
zero when the hulls touch, negative when they overlap. The capsule covers a real hull's
rectangle-with-bow everywhere except at the four corners of the stern, where it cuts them by at
most ``(sqrt(2) - 1) B / 2`` (3.89 m for the Northern Clipper's 18.8 m beam), which is why it is preferred to an
ellipse (which cuts 0.3 B off the beam at a quarter length).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._jit import JIT, INNER


@njit(**JIT)
def _point_segment2(px, py, ax, ay, bx, by):
    dx, dy = bx - ax, by - ay
    d2 = dx * dx + dy * dy
    s = 0.0 if d2 == 0.0 else min(max(((px - ax) * dx + (py - ay) * dy) / d2, 0.0), 1.0)
    x, y = ax + s * dx - px, ay + s * dy - py
    return x * x + y * y


@njit(**JIT)
def _cross(ax, ay, bx, by, cx, cy):
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@njit(**INNER)
def hull_clearance(n1, e1, psi1, n2, e2, psi2, length, beam):
    """Clearance [m] between two capsule hulls of ``length`` and ``beam`` at ``(n, e, psi)``."""
    half = 0.5 * max(length - beam, 0.0)
    c1, s1, c2, s2 = half * math.cos(psi1), half * math.sin(psi1), half * math.cos(psi2), half * math.sin(psi2)
    ax, ay, bx, by = n1 - c1, e1 - s1, n1 + c1, e1 + s1
    cx, cy, dx, dy = n2 - c2, e2 - s2, n2 + c2, e2 + s2
    d1, d2 = _cross(cx, cy, dx, dy, ax, ay), _cross(cx, cy, dx, dy, bx, by)
    d3, d4 = _cross(ax, ay, bx, by, cx, cy), _cross(ax, ay, bx, by, dx, dy)
    if ((d1 > 0.0) != (d2 > 0.0)) and ((d3 > 0.0) != (d4 > 0.0)) and d1 != 0.0 and d3 != 0.0:
        return -beam  # the centre lines cross
    dist2 = min(min(_point_segment2(ax, ay, cx, cy, dx, dy), _point_segment2(bx, by, cx, cy, dx, dy)),
                min(_point_segment2(cx, cy, ax, ay, bx, by), _point_segment2(dx, dy, ax, ay, bx, by)))
    return math.sqrt(dist2) - beam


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


__all__ = ["hull_clearance", "clearance_matrix", "nearest_clearance"]
