"""What the benchmark's figures draw over time: per decision step series of an episode (``--series``) and the
first seed's track in the path frame, each stored compactly (float32, base64) so that ``results.json`` alone
redraws every figure and the HTML report (``marine-formation report DIR``).

Per decision step ``k`` (full-scale time ``k * decision_dt``, after the step):

* ``formation_error``: the worst vessel's slot position error [m] (the per-step quantity of the episode's
  ``formation_rms_settled``, which is the worst vessel's RMS of it);
* ``effort``: ``||tau / tau_max||^2`` averaged over the vessels (the episode's ``effort`` is its mean);
* ``saturation``: the fraction of vessels with a thrust channel at its limit.

The track (first seed of each scenario, every controller): each vessel's slot error resolved along and across
its slot's heading [m], ``(steps + 1, n_vessels, 2)`` from the reset on: the trajectory zoomed onto the error.

The scene (first seed of a hazard scenario, every controller): the vessels' and the traffic ships' north and
east positions [m], at most :data:`SCENE_POINTS` instants of the episode, and the obstacles' outlines: plain
JSON lists, the hazards' figure's data.
"""

from __future__ import annotations

import base64

import numpy as np

from ..metrics import SATURATION_FRACTION

SERIES = ("formation_error", "effort", "saturation")
SCENE_POINTS = 240  # instants of a scene kept (evenly spaced): 2.5 s apart over a 600 s episode
SATURATED = SATURATION_FRACTION  # a normalised channel this close to 1 is at its limit (the episode metric's rule)


def encode(values) -> str:
    """Little-endian float32, base64 (1 200 steps: 6.4 kB)."""
    return base64.b64encode(np.ascontiguousarray(values, dtype="<f4").tobytes()).decode("ascii")


def decode(text: str, shape=None) -> np.ndarray:
    a = np.frombuffer(base64.b64decode(text, validate=True), dtype="<f4").astype(np.float64)
    return a if shape is None else a.reshape(shape)


def slot_errors(task) -> np.ndarray:
    """``(n_vessels, 2)``: each vessel's position error from its slot now, resolved along and across the slot's
    heading [m] (the first env of the task)."""
    slot = task.slots().eta[0]
    e, psi = task.sim.eta[0] - slot, slot[:, 2]
    c, s = np.cos(psi), np.sin(psi)
    return np.stack([c * e[:, 0] + s * e[:, 1], -s * e[:, 0] + c * e[:, 1]], axis=-1)


class Recorder:
    """Samples one episode of a benchmark env after its reset and after every step.

    ``series``: keep the per-step series (two row copies a step; the arithmetic once, at the end); ``track``:
    keep the track in the path frame (the slots' lookup every step, on the first seed only).
    """

    def __init__(self, env, series: bool, track: bool):
        self.task = env.unwrapped.task
        self.series, self.track = series, track
        self.limit = np.asarray(self.task.resolved.action_scale, dtype=np.float64)
        steps, n = self.task.resolved.max_episode_steps, self.task.n_vessels
        self._pos, self._tau, self._k = np.empty((steps, n)), np.empty((steps, n, 3)), 0
        self._track = []
        world = getattr(self.task, "hazards", None)
        self._world = world if track and world is not None and not world.empty else None
        self._scene: list[tuple[np.ndarray, np.ndarray]] = []
        self._outlines: list[np.ndarray] = []

    def start(self) -> None:
        if self.track:
            self._sample_track()
        if self._world is not None:  # the episode's obstacles, drawn at its reset
            self._outlines = self._world.outlines(0)

    def step(self, info: dict) -> None:
        if self.series:  # copied into arrays made once (keeping the info's arrays alive measured slower)
            self._pos[self._k] = info["position_error"]
            self._tau[self._k] = info["tau_applied"]
            self._k += 1
        if self.track:
            self._sample_track()

    def _sample_track(self) -> None:
        self._track.append(slot_errors(self.task))
        if self._world is not None:
            n = int(self._world.n_ships[0])
            self._scene.append((self.task.sim.eta[0][:, :2].copy(), self._world.ship[0, :n, :2].copy()))

    def scene(self) -> dict | None:
        """The episode's scene (the module doc), or None (not a hazard scenario's first seed)."""
        if self._world is None or not self._scene:
            return None
        keep = np.unique(np.linspace(0, len(self._scene) - 1, min(SCENE_POINTS, len(self._scene))).astype(int))
        rounded = lambda a: np.round(np.asarray(a, dtype=np.float64), 1).tolist()
        return {"vessels": rounded([self._scene[k][0] for k in keep]),
                "ships": rounded([self._scene[k][1] for k in keep]),
                "obstacles": [rounded(o) for o in self._outlines]}

    def result(self) -> tuple[dict | None, np.ndarray | None]:
        """``({name: (steps,) float32}, track (steps + 1, n_vessels, 2) float32)``, each None unless kept."""
        series = None
        if self.series:
            pos, x = self._pos[:self._k], self._tau[:self._k] / self.limit
            series = {"formation_error": pos.max(axis=1, initial=0.0),
                      "effort": np.sum(x * x, axis=-1).mean(axis=1) if len(x) else np.zeros(0),
                      "saturation": (np.abs(x) >= SATURATED).any(axis=-1).mean(axis=1) if len(x) else np.zeros(0)}
            series = {k: v.astype(np.float32) for k, v in series.items()}
        track = np.array(self._track, dtype=np.float32) if self.track else None
        return series, track


def pack(series: dict, tracks: dict, dt: float, settle_after: float, track_seed: int) -> dict:
    """``results.json``'s ``"series"`` and ``"tracks"`` sections from a run's
    ``{(scenario, controller, seed): {name: array}}`` and ``{scenario: {controller: track}}``."""
    out = {"series": None, "tracks": None}
    if series:
        out["series"] = {"dt": dt, "settle_after": settle_after, "encoding": "float32 little-endian, base64",
                         "names": list(SERIES),
                         "episodes": [{"scenario": s, "controller": c, "seed": int(seed),
                                       **{k: encode(v) for k, v in values.items()}}
                                      for (s, c, seed), values in series.items()]}
    if tracks:
        out["tracks"] = {"dt": dt, "settle_after": settle_after, "seed": int(track_seed),
                         "encoding": "float32 little-endian, base64, (steps + 1, n_vessels, 2): along, across",
                         "episodes": [{"scenario": s, "controller": c, "shape": list(t.shape), "track": encode(t)}
                                      for s, per in tracks.items() for c, t in per.items()]}
    return out


def unpack(doc: dict) -> tuple[dict, dict]:
    """The inverse of :func:`pack` on a loaded ``results.json``: ``(series, tracks)`` as above (empty without)."""
    series, tracks = {}, {}
    for e in (doc.get("series") or {}).get("episodes", []):
        series[(e["scenario"], e["controller"], int(e["seed"]))] = {k: decode(e[k]) for k in SERIES if k in e}
    for e in (doc.get("tracks") or {}).get("episodes", []):
        tracks.setdefault(e["scenario"], {})[e["controller"]] = decode(e["track"], e["shape"])
    return series, tracks
