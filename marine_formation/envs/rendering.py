"""Top-down rendering with matplotlib (the ``[plot]`` extra, imported on first render)."""

from __future__ import annotations

import numpy as np

from ..extras import require_matplotlib
from ..frames import rotate_arrays

TRAIL = 400  # decision steps of trail kept


def hull_outline(eta: np.ndarray, length: float, beam: float) -> np.ndarray:
    """Pointed-bow hull polygon ``(..., 5, 2)`` in (east, north) plot coordinates."""
    x = np.array([0.5, 0.25, -0.5, -0.5, 0.25]) * length  # forward
    y = np.array([0.0, 0.5, 0.5, -0.5, -0.5]) * beam  # starboard
    psi = eta[..., 2:3]
    dn, de = rotate_arrays(np.cos(psi), np.sin(psi), x, y)
    return np.stack([eta[..., 1:2] + de, eta[..., 0:1] + dn], axis=-1)


class RenderMixin:
    """``render()`` and ``close()`` for env views that hold ``self.task`` and ``self.render_mode``."""

    _renderer: "Renderer | None" = None

    def render(self):
        if self.render_mode is None:
            return None
        if self._renderer is None:
            self._renderer = Renderer(self.task, self.render_mode)
        return self._renderer.render()

    def _reset_renderer(self) -> None:
        if self._renderer is not None:
            self._renderer.reset()

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self):
        # a figure is not part of the env's state: a copy or an unpickled env draws a new one
        state = dict(self.__dict__)
        state["_renderer"] = None
        return state


class Renderer:
    """Draws one env of a task: hulls to scale, trails, desired slots and the leader's path."""

    def __init__(self, task, mode: str, env_index: int = 0):
        self.plt = require_matplotlib() if mode == "rgb_array" else _pyplot_interactive()
        self.task, self.mode, self.i = task, mode, env_index
        self.fig, self.ax = self.plt.subplots(figsize=(6, 6), dpi=80)
        self.trail: list[np.ndarray] = []
        horizon = np.linspace(0.0, task.resolved.episode_seconds, 400)
        self.leader_path = task.mission.path.leader(horizon).eta

    def reset(self) -> None:
        self.trail.clear()

    def render(self):
        task, ax, i = self.task, self.ax, self.i
        eta = np.array(task.sim.eta[i])
        self.trail.append(eta[:, :2].copy())
        self.trail = self.trail[-TRAIL:]
        ax.clear()
        ax.plot(self.leader_path[:, 1], self.leader_path[:, 0], color="0.7", lw=1, ls="--", label="leader path")
        slots = task.slots().eta[i]
        m = task.model
        for k in range(task.n_vessels):
            colour = f"C{k % 10}"
            trail = np.array([p[k] for p in self.trail])
            ax.plot(trail[:, 1], trail[:, 0], color=colour, lw=1)
            ax.fill(*hull_outline(slots[k], m.length, m.beam).T, facecolor="none", edgecolor=colour, ls=":")
            ax.fill(*hull_outline(eta[k], m.length, m.beam).T, color=colour, alpha=0.8)
        self._hazards(ax, getattr(task, "hazards", None), eta)
        centre = eta[:, :2].mean(axis=0)
        span = max(3 * task.resolved.spacing, 4 * m.length,
                   1.2 * np.abs(eta[:, :2] - centre).max() + 2 * m.length)
        ax.set_xlim(centre[1] - span, centre[1] + span)
        ax.set_ylim(centre[0] - span, centre[0] + span)
        ax.set_aspect("equal")
        ax.set(xlabel="east [m]", ylabel="north [m]", title=f"t = {task.sim.t[i]:.1f} s")
        self.fig.canvas.draw()
        if self.mode == "human":
            self.plt.pause(1e-3)
            return None
        return np.asarray(self.fig.canvas.buffer_rgba())[..., :3].copy()

    def _hazards(self, ax, world, eta: np.ndarray) -> None:
        """Obstacles (grey, their rounding drawn), traffic ships (red) and each vessel's Fujii domain (dotted)."""
        if world is None or world.empty:
            return
        from matplotlib.patches import Ellipse, Polygon

        from ..hazards.geometry import DOMAIN_SEMI_AXES
        from ..hazards.traffic import S_BEAM, S_CHI, S_E, S_LENGTH, S_N

        i, m = self.i, self.task.model
        for outline in world.outlines(i):
            ax.add_patch(Polygon(outline[:, ::-1], closed=True, facecolor="0.55", edgecolor="0.3"))  # (east, north)
        for s in range(int(world.n_ships[i])):
            row = world.ship[i, s]
            pose = np.array([row[S_N], row[S_E], row[S_CHI]])
            ax.fill(*hull_outline(pose, row[S_LENGTH], row[S_BEAM]).T, color="tab:red", alpha=0.9)
        a, b = DOMAIN_SEMI_AXES
        for k in range(len(eta)):
            ax.add_patch(Ellipse((eta[k, 1], eta[k, 0]), 2 * b * m.length, 2 * a * m.length,
                                 angle=-np.degrees(eta[k, 2]), fill=False, ls=":", lw=0.8, edgecolor="0.4"))

    def close(self) -> None:
        self.plt.close(self.fig)


def _pyplot_interactive():
    try:
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover
        raise ImportError("rendering needs matplotlib: pip install 'marine-formation[plot]'") from exc
    plt.ion()
    return plt
