"""The one rotation ``R(psi)`` (body to NED, eq. 3) and the one angle wrap, to (-pi, pi].

    R(psi) = [[cos psi, -sin psi, 0], [sin psi, cos psi, 0], [0, 0, 1]]

Every module rotates and wraps through these functions: the numpy forms for arrays
of any leading shape, the compiled forms (``rotate``, ``unrotate``, ``wrap``) inside
kernels. ``wrap(a) = pi - ((pi - a) mod 2 pi)`` maps both ``-pi`` and ``pi`` to ``pi``.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import JIT, njit

TWO_PI = 2.0 * math.pi


def wrap_angle(angle):
    """Angles [rad] wrapped to (-pi, pi]."""
    return np.pi - np.mod(np.pi - np.asarray(angle, dtype=np.float64), 2.0 * np.pi)


@njit(inline="always", **JIT)
def wrap(a):
    """Compiled :func:`wrap_angle` of one angle."""
    return math.pi - (math.pi - a) % TWO_PI


def rotate_arrays(c, s, x, y):
    """``R(psi) [x, y]`` (body to NED) with ``c, s = cos psi, sin psi``; numpy arrays broadcast."""
    return c * x - s * y, s * x + c * y


def unrotate_arrays(c, s, x, y):
    """``R(psi)^T [x, y]`` (NED to body); numpy arrays broadcast."""
    return c * x + s * y, c * y - s * x


#: The same two functions compiled for kernels (one body each, two uses).
rotate = njit(inline="always", **JIT)(rotate_arrays)
unrotate = njit(inline="always", **JIT)(unrotate_arrays)


def rotation_matrix(psi) -> np.ndarray:
    """``R(psi)``, shape ``(..., 3, 3)``."""
    psi = np.asarray(psi, dtype=np.float64)
    c, s = np.cos(psi), np.sin(psi)
    R = np.zeros(psi.shape + (3, 3))
    R[..., 0, 0], R[..., 0, 1], R[..., 1, 0], R[..., 1, 1], R[..., 2, 2] = c, -s, s, c, 1.0
    return R


def body_to_ned(psi, v) -> np.ndarray:
    """``R(psi) v`` for body-frame vectors ``v (..., 3)`` at headings ``psi (...)``: e.g. ``eta_dot`` from ``nu``."""
    return np.einsum("...ij,...j->...i", rotation_matrix(psi), v)


def ned_to_body(psi, v) -> np.ndarray:
    """``R(psi)^T v`` for NED vectors ``v (..., 3)`` at headings ``psi (...)``."""
    return np.einsum("...ji,...j->...i", rotation_matrix(psi), v)
