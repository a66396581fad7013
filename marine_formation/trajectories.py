"""Leader paths with analytic derivatives, and formation geometry.

A path gives the virtual leader's NED position ``p(t) = [n_d, e_d]`` and its
first three time derivatives in closed form. Its heading is the tangent,
``psi_d = atan2(e_d_dot, n_d_dot)`` (section 3.2.1), kept continuous by the
path's ``heading_branch`` (the centre of the interval the heading is reported in)
or by a closed form where it winds, with analytic rate and acceleration.

Follower ``i`` with body-frame offset ``l_i = [x_i, y_i, psi_i]`` (forward,
starboard, heading offset) tracks ``eta_di = eta_d + R(psi_d) l_i``; its
derivatives include ``R_dot(psi_d) l_i = R(psi_d) S(psi_d_dot) l_i``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from . import _checks
from ._jit import INNER, njit
from .frames import rotate_arrays, wrap_angle


class Reference(NamedTuple):
    """Desired pose and its derivatives, each ``(..., 3)`` [m, m, rad] per s^k."""

    eta: np.ndarray
    eta_dot: np.ndarray
    eta_ddot: np.ndarray


class Path:
    """A leader path: ``position(t)`` returns ``(p, p_dot, p_ddot, p_dddot)``, each ``(..., 2)``."""

    heading_branch: float = 0.0
    _lengths: tuple[str, ...] = ()  # fields in m, m/s and s, for Froude scaling
    _speeds: tuple[str, ...] = ()
    _times: tuple[str, ...] = ()

    def froude_scaled(self, length_scale: float) -> "Path":
        """The same path for a geometrically similar vessel ``length_scale`` times as long
        (lengths times ``s``, speeds and times times ``sqrt(s)``)."""
        if length_scale == 1.0:
            return self
        root = math.sqrt(length_scale)
        changes = {k: np.multiply(getattr(self, k), length_scale) for k in self._lengths}
        changes.update({k: getattr(self, k) * root for k in self._speeds + self._times})
        changes = {k: tuple(v) if np.ndim(v) else float(v) for k, v in changes.items()}
        return replace(self, **changes)

    def position(self, t: np.ndarray):
        raise NotImplementedError

    def heading(self, t, p_dot, p_ddot, p_dddot):
        """``(psi, psi_dot, psi_ddot)`` of the tangent."""
        x1, y1 = p_dot[..., 0], p_dot[..., 1]
        x2, y2 = p_ddot[..., 0], p_ddot[..., 1]
        x3, y3 = p_dddot[..., 0], p_dddot[..., 1]
        q = x1 * x1 + y1 * y1
        if np.any(q <= 0):
            raise ValueError(f"{type(self).__name__}: the heading is undefined where the path speed is zero")
        num = x1 * y2 - y1 * x2
        psi_dot = num / q
        num_dot = x1 * y3 - y1 * x3
        q_dot = 2 * (x1 * x2 + y1 * y2)
        psi_ddot = (num_dot * q - num * q_dot) / (q * q)
        c = self.heading_branch
        psi = c + wrap_angle(np.arctan2(y1, x1) - c)
        return psi, psi_dot, psi_ddot

    def leader(self, t) -> Reference:
        """The virtual leader's ``eta_d`` and its derivatives at times ``t`` [s]."""
        t = np.asarray(t, dtype=np.float64)
        p, p1, p2, p3 = self.position(t)
        psi, r, r_dot = self.heading(t, p1, p2, p3)
        return Reference(
            np.concatenate([p, psi[..., None]], axis=-1),
            np.concatenate([p1, r[..., None]], axis=-1),
            np.concatenate([p2, r_dot[..., None]], axis=-1),
        )


@dataclass(frozen=True)
class PaperPath(Path):
    """The paper's path: ``n_d = speed t``, ``e_d = amplitude sin(t / time_scale)``.

    Defaults are the printed values (1 m/s, 1000 m, 600 s); its inflexion is at
    ``t = 600 pi`` ≈ 1885 s.
    """

    speed: float = 1.0
    amplitude: float = 1000.0
    time_scale: float = 600.0

    _lengths, _speeds, _times = ("amplitude",), ("speed",), ("time_scale",)

    def __post_init__(self):
        _checks.positive("PaperPath.speed", self.speed)
        _checks.number("PaperPath.amplitude", self.amplitude)
        _checks.positive("PaperPath.time_scale", self.time_scale)

    def position(self, t):
        a, w = self.amplitude, 1.0 / self.time_scale
        z = np.zeros_like(t)
        s, c = np.sin(w * t), np.cos(w * t)
        stack = lambda x, y: np.stack([x, y], axis=-1)
        return (stack(self.speed * t, a * s), stack(self.speed + z, a * w * c),
                stack(z, -a * w * w * s), stack(z, -a * w ** 3 * c))


@dataclass(frozen=True)
class StraightLine(Path):
    """``p = start + speed t [cos(course), sin(course)]``; course [rad] from north."""

    speed: float = 1.0
    course: float = 0.0
    start: tuple[float, float] = (0.0, 0.0)

    _lengths, _speeds = ("start",), ("speed",)

    def __post_init__(self):
        _checks.positive("StraightLine.speed", self.speed)
        _checks.number("StraightLine.course", self.course)
        if len(self.start) != 2 or not np.all(np.isfinite(self.start)):
            raise ValueError(f"StraightLine.start must be two finite numbers [m], got {self.start!r}")

    @property
    def heading_branch(self) -> float:  # type: ignore[override]
        return self.course

    def position(self, t):
        d = np.array([math.cos(self.course), math.sin(self.course)])
        z = np.zeros(np.shape(t) + (2,))
        return np.asarray(self.start) + self.speed * t[..., None] * d, z + self.speed * d, z, z


@dataclass(frozen=True)
class Circle(Path):
    """Circle of ``radius`` [m] around ``center`` at ``speed`` [m/s]; clockwise seen from above
    (turning to starboard) when ``clockwise``. Heading winds continuously."""

    radius: float = 500.0
    speed: float = 1.0
    center: tuple[float, float] = (0.0, 0.0)
    clockwise: bool = True

    _lengths, _speeds = ("radius", "center"), ("speed",)

    def __post_init__(self):
        _checks.positive("Circle.radius", self.radius)
        _checks.positive("Circle.speed", self.speed)
        if len(self.center) != 2 or not np.all(np.isfinite(self.center)):
            raise ValueError(f"Circle.center must be two finite numbers [m], got {self.center!r}")

    def _phase(self, t):
        sign = 1.0 if self.clockwise else -1.0
        return sign * self.speed / self.radius, np.pi + sign * (self.speed / self.radius) * t

    def position(self, t):
        w, th = self._phase(t)
        R = self.radius
        c, s = np.cos(th), np.sin(th)
        st = lambda x, y: np.stack([x, y], axis=-1)
        return (np.asarray(self.center) + st(R * c, R * s), st(-R * w * s, R * w * c),
                st(-R * w * w * c, -R * w * w * s), st(R * w ** 3 * s, -R * w ** 3 * c))

    def heading(self, t, p_dot, p_ddot, p_dddot):
        w, th = self._phase(t)
        psi = th + math.copysign(math.pi / 2, w)
        return psi, np.full_like(th, w), np.zeros_like(th)


@dataclass(frozen=True)
class FigureEight(Path):
    """Lissajous figure-eight ``n = a sin(w t)``, ``e = (a/2) sin(2 w t)``, ``w = speed / a``.

    The heading sweeps 270 degrees and back; it is reported continuously on the
    branch centred at -90 degrees.
    """

    size: float = 500.0
    speed: float = 1.0

    heading_branch = -math.pi / 2
    _lengths, _speeds = ("size",), ("speed",)

    def __post_init__(self):
        _checks.positive("FigureEight.size", self.size)
        _checks.positive("FigureEight.speed", self.speed)

    def position(self, t):
        a, w = self.size, self.speed / self.size
        s1, c1, s2, c2 = np.sin(w * t), np.cos(w * t), np.sin(2 * w * t), np.cos(2 * w * t)
        st = lambda x, y: np.stack([x, y], axis=-1)
        return (st(a * s1, 0.5 * a * s2), st(a * w * c1, a * w * c2),
                st(-a * w * w * s1, -2 * a * w * w * s2), st(-a * w ** 3 * c1, -4 * a * w ** 3 * c2))


PATHS = {"paper": PaperPath, "straight": StraightLine, "circle": Circle, "figure_eight": FigureEight}


def make_path(spec, length_scale: float = 1.0) -> Path:
    """A :class:`Path` from an instance (used as given) or a name in ``PATHS``; a named path's
    full-scale defaults are Froude-scaled by ``length_scale`` (1/70 for a 1:70 model ship)."""
    if isinstance(spec, Path):
        return spec
    if not isinstance(spec, str) or spec not in PATHS:
        raise ValueError(f"path must be one of {sorted(PATHS)} or a Path, got {spec!r}")
    return PATHS[spec]().froude_scaled(length_scale)


# --------------------------------------------------------------------------- formations


def formation_offsets(shape: str, n_vessels: int, spacing: float = 100.0) -> np.ndarray:
    """Body-frame offsets ``l_i (n_vessels, 3)`` [m, m, rad] of a named formation.

    Vessel 0 sits on the leader's point. Shapes: ``line_abreast`` (0, then
    alternately port/starboard: the paper's l = [0,0,0], [0,-100,0], [0,100,0]),
    ``column`` (astern), ``wedge`` (V opening astern), ``diamond`` (4 vessels),
    ``circle`` (on a circle of radius ``spacing`` round the leader).
    """
    if int(n_vessels) != n_vessels or n_vessels < 1:
        raise ValueError(f"n_vessels must be a positive integer, got {n_vessels!r}")
    _checks.positive("formation.spacing", spacing)
    n = int(n_vessels)
    l = np.zeros((n, 3))
    rank = (np.arange(n) + 1) // 2  # 0, 1, 1, 2, 2, ...
    side = np.where(np.arange(n) % 2 == 1, -1.0, 1.0)  # port first, then starboard
    if shape == "line_abreast":
        l[:, 1] = side * rank * spacing
    elif shape == "column":
        l[:, 0] = -np.arange(n) * spacing
    elif shape == "wedge":
        l[:, 0] = -rank * spacing
        l[:, 1] = side * rank * spacing
    elif shape == "diamond":
        if n != 4:
            raise ValueError(f"a diamond formation has 4 vessels, got n_vessels={n}")
        l[:, :2] = [[0, 0], [-spacing, -spacing], [-spacing, spacing], [-2 * spacing, 0]]
    elif shape == "circle":
        if n == 1:
            return l
        ang = 2 * np.pi * np.arange(n) / n
        l[:, 0], l[:, 1] = spacing * np.cos(ang), spacing * np.sin(ang)
    else:
        raise ValueError(
            f"unknown formation shape {shape!r}; choose one of "
            "['circle', 'column', 'diamond', 'line_abreast', 'wedge'] or pass offsets"
        )
    return l


def check_offsets(offsets, n_vessels: int | None = None) -> np.ndarray:
    """Formation offsets ``(n_vessels, 3)`` of finite real numbers (a name is :func:`formation_offsets`')."""
    arr = _checks.real_array("formation offsets", offsets).copy()
    if arr.ndim != 2 or arr.shape[1] != 3 or (n_vessels is not None and arr.shape[0] != n_vessels):
        want = f"({n_vessels}, 3)" if n_vessels is not None else "(n_vessels, 3)"
        raise ValueError(f"formation offsets must have shape {want} [x m, y m, psi rad], got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"formation offsets must be finite, got {arr.tolist()}")
    return arr


def slot_reference(leader: Reference, offsets: np.ndarray) -> Reference:
    """Each vessel's desired pose ``eta_di = eta_d + R(psi_d) l_i`` and derivatives.

    ``leader`` fields ``(..., 3)``, ``offsets (n_vessels, 3)``; result ``(..., n_vessels, 3)``.
    """
    eta, d1, d2 = (x[..., None, :] for x in leader)
    psi, r, r_dot = eta[..., 2], d1[..., 2], d2[..., 2]
    c, s = np.cos(psi), np.sin(psi)
    x, y = offsets[:, 0], offsets[:, 1]
    # R l, and R S(r) l = r R [-y, x], and the second derivative R (S(r_dot) + S(r)^2) l.
    Rl = np.stack(rotate_arrays(c, s, x, y), axis=-1)
    Rl_perp = np.stack(rotate_arrays(c, s, -y, x), axis=-1)
    out_eta = np.broadcast_to(eta, Rl.shape[:-1] + (3,)).copy()
    out_eta[..., :2] += Rl
    out_eta[..., 2] += offsets[:, 2]
    out_d1 = np.broadcast_to(d1, out_eta.shape).copy()
    out_d1[..., :2] += r[..., None] * Rl_perp
    out_d2 = np.broadcast_to(d2, out_eta.shape).copy()
    out_d2[..., :2] += r_dot[..., None] * Rl_perp - (r * r)[..., None] * Rl
    return Reference(out_eta, out_d1, out_d2)


@dataclass(frozen=True, eq=False)
class Mission:
    """What the fleet must do: a leader path and the formation offsets around it."""

    path: Path
    offsets: np.ndarray

    @staticmethod
    def make(path="paper", formation="line_abreast", n_vessels: int = 3, spacing: float = 100.0) -> "Mission":
        offsets = (formation_offsets(formation, n_vessels, spacing) if isinstance(formation, str)
                   else check_offsets(formation, n_vessels))
        return Mission(make_path(path), offsets)

    @property
    def n_vessels(self) -> int:
        return self.offsets.shape[0]

    def reference(self, t) -> Reference:
        """Desired ``eta_di`` and derivatives, ``(..., n_vessels, 3)`` for times ``t (...)``."""
        return slot_reference(self.path.leader(t), self.offsets)


# --------------------------------------------------------------------------- tabulated slots


@njit(**INNER)
def slot_at(table, e, k):
    """Env ``e``'s slots ``(eta_d, eta_d_dot, eta_d_ddot)``, each ``(n_vessels, 3)``, at control instant ``k``;
    ``table = (shared (L, 3, V, 3), windows (E, W, 3, V, 3), window starts (E,))``."""
    shared, windows, start = table
    if k < shared.shape[0]:
        return shared[k, 0], shared[k, 1], shared[k, 2]
    j = k - start[e]
    return windows[e, j, 0], windows[e, j, 1], windows[e, j, 2]


class ReferenceTable:
    """The mission's slots at control instants ``k dt``, for compiled lookup (:func:`slot_at`).

    A table shared by every env covers ``k < length`` (an episode, bounded by
    ``max_bytes``); an env stepped beyond it reads from a window of its own,
    ``window`` instants long (at least twice the longest call), recomputed as it advances.
    Memory is therefore bounded however long an env runs.
    """

    def __init__(self, mission: Mission, dt: float, n_envs: int, length: int, window: int = 256,
                 max_bytes: float = 16e6):
        self.mission, self.dt, self.n_envs = mission, float(dt), int(n_envs)
        V = mission.n_vessels
        cap = max(int(max_bytes // (V * 9 * 8)), 2 * window)
        self.length = int(min(max(length, 2), cap))
        self.window = int(window)
        self._shared = np.stack(mission.reference(np.arange(self.length) * self.dt), axis=1)
        self._windows = np.zeros((self.n_envs, 0, 3, V, 3))
        self._start = np.zeros(self.n_envs, dtype=np.int64)
        self.record = (self._shared, self._windows, self._start)

    def ensure(self, first: np.ndarray, count: int) -> bool:
        """Make instants ``first[e] .. first[e] + count`` readable for every env; True if ``record`` changed."""
        last = first + count
        if last.size == 0 or last.max() < self.length:
            return False
        changed = False
        if count >= self.window:  # a longer call than any before: windows sized for it
            self.window = 2 * count
            self._windows = np.zeros((self.n_envs, 0, 3, self.mission.n_vessels, 3))
        if self._windows.shape[1] == 0:
            self._windows = np.zeros((self.n_envs, self.window, 3, self.mission.n_vessels, 3))
            changed = True
        for e in np.flatnonzero(last >= self.length):
            k0 = int(first[e])
            if self._start[e] <= k0 and last[e] < self._start[e] + self.window and not changed:
                continue
            self._windows[e] = np.stack(self.mission.reference((k0 + np.arange(self.window)) * self.dt), axis=1)
            self._start[e] = k0
        if changed:
            self.record = (self._shared, self._windows, self._start)
        return changed

    def at(self, k: np.ndarray) -> Reference:
        """Slots ``(n_envs, n_vessels, 3)`` at each env's instant ``k (n_envs,)`` (Python-side readers)."""
        k = np.asarray(k)
        if (k < self.length).all():
            return Reference(*(self._shared[k, i] for i in range(3)))
        return self.mission.reference(k * self.dt)
