"""The hazards of a batch of envs: their arrays ``(env, hazard, ...)``, each env's layout drawn at its reset from
its own generator, the record the compiled outputs read (:func:`.outputs.hazard_env`), and the episode's safety
metrics.

An env without hazards holds arrays of zero hazards: the same types, so the same compiled code, whose hazard
loops run zero times.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..noise import NoiseBlocks
from .geometry import encounter_class, hull_obstacle_clearance, ENCOUNTER_CLASSES
from .outputs import (ENC_DIM, H_LAST_END, H_MIN_CPA, H_MIN_OBSTACLE, H_MIN_SHIP, H_N_COMPLIANT, H_N_DOMAIN, H_N_ENC,
                      H_N_ENCOUNTERS, H_N_GROUNDED, H_N_NEAR, H_N_POST, H_N_SHIP_HIT, H_SAILED, H_SLOT_SAILED,
                      H_SUM_POS2_ENC, H_SUM_POS2_POST, HAZARD_ACC_DIM, HAZARD_OBS, P_BEAM, P_BOUND, P_DIM, P_LENGTH,
                      P_NEAR, P_POS_SCALE, P_REACTION, P_SAFETY, P_SPEED_SCALE, P_TIME_SCALE)
from .spec import ENCOUNTER_CPA, ENCOUNTER_DEFAULTS, ENCOUNTER_TIME, ENCOUNTER_KINDS, MAX_VERTICES, MAX_WAYPOINTS, Encounter, HazardSpec
from .traffic import (M_T, REACTION_TIME, S_AVOIDING, S_BEAM, S_CHI, S_COS, S_E, S_LEG, S_LENGTH, S_N, S_RATE,
                      S_REACH, S_RULES, S_SIN, S_U, SHIP_DIM, TACTICAL_DIAMETER)

#: Full-scale scales of the hazard observation (Froude-scaled): distances [m] and times [s].
HAZARD_POSITION_SCALE = 1000.0
HAZARD_TIME_SCALE = 600.0
#: The random encounters' time window [s, full scale] (inside the 600 s episode; their onsets 240 s before).
RANDOM_ENCOUNTER_TIME = (240.0, 480.0)
#: A drawn layout keeps this clearance [m, full scale] from every slot for the first :data:`START_WINDOW` seconds.
START_WINDOW = 60.0
_TRIES = 50

#: Hazard metrics put in ``info`` at every episode end of an env with hazards: key -> meaning.
HAZARD_METRICS = {
    "groundings": "decision steps with a hull closer than safety_distance to an obstacle (any vessel)",
    "ship_collisions": "decision steps with a hull closer than safety_distance to a traffic ship (any vessel)",
    "min_obstacle_clearance": "smallest hull clearance to an obstacle [m] (envs with obstacles)",
    "min_ship_clearance": "smallest hull clearance to a traffic ship [m] (envs with ships)",
    "min_cpa": "the closest approach reached [m]: the smallest centre distance of a vessel and a ship (envs with ships)",
    "domain_violations": "decision steps with a ship inside a vessel's Fujii domain, worst vessel",
    "hazard_near_misses": "decision steps with a hull clearance to a hazard below near_miss_distance, worst vessel",
    "encounters": "vessel-ship encounters ended (CPA passed), all vessels",
    "colregs_compliance": "fraction of ended encounters whose vessel met its rules (hazards.outputs), if any ended",
    "formation_rms_encounters": "RMS slot error during a vessel's encounters, worst vessel [m], if any",
    "formation_rms_after_encounters": "RMS slot error after a vessel's first encounter, outside any, worst [m]",
    "recovery_time": "time from a vessel's last encounter end until its slot error stays below 1 m (full scale), "
                     "worst vessel [s] (the episode's rest if it never did)",
    "extra_distance": "distance sailed minus the slot's, worst vessel [m]",
}


def new_hazard_accumulator(n: int) -> np.ndarray:
    acc = np.zeros((n, HAZARD_ACC_DIM))
    reset_hazard_accumulator(acc)
    return acc


def reset_hazard_accumulator(acc: np.ndarray) -> None:
    acc[:] = 0.0
    acc[:, [H_MIN_OBSTACLE, H_MIN_SHIP, H_MIN_CPA]] = np.inf
    acc[:, H_LAST_END] = -np.inf


class HazardWorld:
    """The hazards of ``n_envs`` envs of ``n_vessels`` vessels of ``model`` on ``mission`` (``config``: the
    resolved config, for the safety distance, the start box and the scales)."""

    def __init__(self, spec: HazardSpec, n_envs: int, config, observe: int, column: int):
        self.spec, self.config = spec, config
        self.n_envs, self.n_vessels = E, V = n_envs, config.n_vessels
        model, lam = config.model, config.model.froude_scale
        self.length_scale, self.time_scale = 1.0 / lam, math.sqrt(1.0 / lam)
        O, S = len(spec.obstacles), spec.n_ships
        self.n_obstacles_max, self.n_ships_max = O, S
        self.vx, self.vy = np.zeros((E, O, MAX_VERTICES)), np.zeros((E, O, MAX_VERTICES))
        self.nv = np.ones((E, O), dtype=np.int64)
        self.radius, self.size = np.zeros((E, O)), np.zeros((E, O))
        self.centre, self.reach = np.zeros((E, O, 2)), np.zeros((E, O))  # the bounding circles (the broad phase)
        self.n_obs = np.zeros(E, dtype=np.int64)
        self.ship = np.zeros((E, S, SHIP_DIM))
        self.wp = np.zeros((E, S, MAX_WAYPOINTS, 2))
        self.n_wp = np.ones((E, S), dtype=np.int64)
        self.n_ships = np.zeros(E, dtype=np.int64)
        self.traffic_t = np.zeros(E)
        # a preset's name is full scale; a HazardSensor object is in the model's units
        self.sensor = spec.hazard_sensor.scaled(self.length_scale) if isinstance(spec.sensor, str) else spec.sensor
        self._sensor_record = np.array([self.sensor.position_std, self.sensor.course_std, self.sensor.speed_std,
                                        self.sensor.update_period, self.sensor.latency])
        self._normals = NoiseBlocks(E, (S, 4)) if self.sensor.noisy and S else None
        self._zero_normals = np.zeros((E, S, 4))
        self.clearance = np.full((E, V), np.inf)
        self.grounded = np.zeros((E, V), dtype=bool)
        self.struck = np.zeros((E, V), dtype=bool)
        self.hit = np.zeros((E, V), dtype=bool)
        self.any_grounded, self.any_struck = np.zeros(E, dtype=bool), np.zeros(E, dtype=bool)
        self.enc = np.zeros((E, V, S, ENC_DIM))
        self.acc = new_hazard_accumulator(E * V)
        self.cand = np.zeros((E, 3, O + S))  # the observation's scratch: exact clearances, lower bounds, taken
        params = np.zeros(P_DIM)
        params[P_LENGTH], params[P_BEAM] = model.length, model.beam
        params[P_SAFETY] = config.safety_distance
        params[P_NEAR] = config.near_miss_distance
        params[P_POS_SCALE] = HAZARD_POSITION_SCALE * self.length_scale
        params[P_SPEED_SCALE] = config.scales["speed"]
        params[P_TIME_SCALE] = HAZARD_TIME_SCALE * self.time_scale
        params[P_REACTION] = REACTION_TIME * self.time_scale
        params[P_BOUND] = 10.0
        self.params, self.observe, self.column = params, observe, column
        # the slots' poses over the first START_WINDOW seconds, (instants * V, 3): what every draw keeps clear of
        self._start_slots = config.mission.reference(np.linspace(0.0, START_WINDOW * self.time_scale, 7)).eta.reshape(-1, 3)
        self.empty = spec.empty  # no hazards: the views add nothing (read every step)
        self._record = None
        self._check_layouts()

    def record(self, rngs, envs) -> tuple:
        """The plain tuple :func:`.outputs.hazard_env` reads (this call's sensor normals drawn for ``envs``; built
        once where there are none to draw)."""
        if self._normals is None:
            if self._record is None:
                self._record = self._build(self._zero_normals)
            return self._record
        return self._build(self._normals.take(rngs, envs))

    def _build(self, normals: np.ndarray) -> tuple:
        return ((self.vx, self.vy, self.nv, self.radius, self.size, self.n_obs, self.centre, self.reach),
                (self.ship, self.wp, self.n_wp, self.n_ships, self.traffic_t),
                (self._sensor_record, normals), (self.clearance, self.grounded, self.struck, self.any_grounded, self.any_struck), self.enc, self.acc,
                self.params, self.observe, self.column, self.cand)

    # ---------------------------------------------------------------------------------------------- layouts
    def reset(self, envs: np.ndarray, rngs) -> None:
        """Draw each env's layout from its generator; clear its traffic, encounters and metrics."""
        V = self.n_vessels
        for k, e in enumerate(envs):
            self._draw(int(e), rngs[k])
        rows = (np.asarray(envs)[:, None] * V + np.arange(V)).reshape(-1)
        block = self.acc[rows]
        reset_hazard_accumulator(block)
        self.acc[rows] = block
        self.enc[envs] = 0.0
        self.traffic_t[envs] = 0.0
        if self._normals is not None:
            self._normals.reset(envs)

    def _leader(self, t: float):
        ref = self.config.mission.path.leader(np.array([t]))
        return ref.eta[0], ref.eta_dot[0]

    def _start_margin(self) -> float:
        c = self.config
        return max(c.safety_distance, 0.0) + c.init_position_range * math.sqrt(2.0)

    def _obstacle_ok(self, vertices: np.ndarray, radius: float) -> bool:
        m = self.config.model
        return bool(hull_obstacle_clearance(self._start_slots, m.length, m.beam, vertices, radius).min()
                    > self._start_margin())

    def _ship_ok(self, position: np.ndarray, length: float) -> bool:
        m = self.config.model
        reach = 0.5 * length + 0.5 * math.hypot(m.length, m.beam) + self._start_margin()
        slots = self._start_slots
        return bool(np.hypot(*(slots[:, :2] - position).T).min() > reach)

    def _place_obstacle(self, o, rng) -> tuple[np.ndarray, float]:
        v = np.asarray(o.vertices, dtype=float)
        if o.at is None:
            return v, o.radius
        t = rng.uniform(*o.at)
        shift = rng.uniform(*o.across_shift)
        eta, _ = self._leader(t)
        c, s = math.cos(eta[2]), math.sin(eta[2])
        along, across = v[:, 0], v[:, 1] + shift
        return np.column_stack([eta[0] + c * along - s * across, eta[1] + s * along + c * across]), o.radius

    def _encounter(self, enc: Encounter, rng) -> tuple[np.ndarray, float, float, float, bool]:
        """``(waypoints (2, 2), speed, length, beam, rules)`` of an encounter drawn to meet the leader."""
        m = self.config.model
        course_range, speed_range, mode = ENCOUNTER_DEFAULTS[enc.kind]
        course_range = enc.course or course_range
        length, beam = (enc.length, enc.beam) if enc.length is not None else (m.length, m.beam)
        times = enc.time or tuple(t * self.time_scale for t in ENCOUNTER_TIME)
        offsets = enc.cpa or tuple(c * self.length_scale for c in ENCOUNTER_CPA)
        for _ in range(_TRIES):
            T = rng.uniform(*times)
            cpa = rng.uniform(*offsets)
            delta = math.radians(rng.uniform(*course_range))
            eta, eta_dot = self._leader(T)
            v_lead = eta_dot[:2]
            if enc.speed is not None:
                speed = rng.uniform(*enc.speed)
            elif enc.speed_ratio is not None:
                speed = rng.uniform(*enc.speed_ratio) * float(np.hypot(*v_lead))
            elif mode == "ratio":
                speed = rng.uniform(*speed_range) * float(np.hypot(*v_lead))
            else:
                speed = rng.uniform(*speed_range) * self.time_scale
            chi = eta[2] + delta
            v_ship = speed * np.array([math.cos(chi), math.sin(chi)])
            w = v_ship - v_lead
            if np.hypot(*w) < 1e-6:
                continue
            u = np.array([-w[1], w[0]]) / np.hypot(*w)
            if u @ np.array([-math.sin(eta[2]), math.cos(eta[2])]) < 0:
                u = -u
            p0 = eta[:2] + cpa * u - v_ship * T
            onset = max(T - REACTION_TIME * self.time_scale, 0.0)
            lead_on, _ = self._leader(onset)
            d = p0 + v_ship * onset - lead_on[:2]
            if encounter_class(float(d[0]), float(d[1]), float(lead_on[2]), float(chi)) != \
                    ENCOUNTER_CLASSES.index(enc.kind) or not self._ship_ok(p0, length):
                continue
            far = p0 + v_ship * (2.0 * T + 3600.0 * self.time_scale)
            return np.array([p0, far]), speed, length, beam, enc.behaviour == "colregs"
        raise ValueError(f"hazards: no placement of a {enc.kind!r} encounter (time {times} s, cpa {offsets} m) in "
                         f"{_TRIES} draws keeps its class at onset and its ship clear of the fleet's start: widen "
                         "its ranges")

    def _draw(self, e: int, rng: np.random.Generator) -> None:
        spec, m = self.spec, self.config.model
        for h, o in enumerate(spec.obstacles):
            for _ in range(_TRIES):
                v, r = self._place_obstacle(o, rng)
                if self._obstacle_ok(v, r):
                    break
            else:
                raise ValueError(f"hazards: obstacle {h} ({o.vertices}, radius {o.radius:g}) lies within "
                                 f"{self._start_margin():.3g} m of a slot over the first {START_WINDOW:g} s (the "
                                 f"start box and safety_distance) in {_TRIES} draws: move it")
            self.vx[e, h], self.vy[e, h] = 0.0, 0.0
            self.vx[e, h, :len(v)], self.vy[e, h, :len(v)] = v[:, 0], v[:, 1]
            self.nv[e, h], self.radius[e, h] = len(v), r
            self.centre[e, h] = v.mean(axis=0)
            self.reach[e, h] = float(np.hypot(*(v - v.mean(axis=0)).T).max()) + r
            self.size[e, h] = 2.0 * r + (np.hypot(*(v[:, None] - v[None]).transpose(2, 0, 1)).max() if len(v) > 1
                                         else 0.0)
        self.n_obs[e] = len(spec.obstacles)
        plans = []
        for s in spec.ships:
            length, beam = (s.length, s.beam) if s.length is not None else (m.length, m.beam)
            if not self._ship_ok(np.asarray(s.waypoints[0]), length):
                raise ValueError(f"hazards: a traffic ship starting at {s.waypoints[0]} overlaps the fleet's start "
                                 f"(within {self._start_margin():.3g} m of a slot's start box): move it")
            plans.append((np.asarray(s.waypoints), s.speed, length, beam, s.behaviour == "colregs"))
        for enc in spec.encounters:
            plans.append(self._encounter(enc, rng))
        if spec.alternatives:  # one situation, its ships meeting the leader at one drawn time
            chosen = spec.alternatives[int(rng.integers(len(spec.alternatives)))]
            times = chosen[0].time or tuple(t * self.time_scale for t in ENCOUNTER_TIME)
            at = float(rng.uniform(*times))
            for enc in chosen:
                plans.append(self._encounter(dataclasses.replace(enc, time=(at, at)), rng))
        window = tuple(t * self.time_scale for t in RANDOM_ENCOUNTER_TIME)
        for _ in range(spec.random_encounters):
            kind = ENCOUNTER_KINDS[int(rng.integers(len(ENCOUNTER_KINDS)))]
            plans.append(self._encounter(Encounter(kind, time=window), rng))
        for s, (wp, speed, length, beam, rules) in enumerate(plans):
            row = self.ship[e, s]
            row[:] = 0.0
            row[S_N], row[S_E] = wp[0]
            row[S_CHI] = math.atan2(wp[1, 1] - wp[0, 1], wp[1, 0] - wp[0, 0])
            row[S_U], row[S_LENGTH], row[S_BEAM] = speed, length, beam
            row[S_COS], row[S_SIN] = math.cos(row[S_CHI]), math.sin(row[S_CHI])
            row[S_REACH] = 0.5 * math.hypot(length, beam)
            row[S_RATE] = speed / (0.5 * TACTICAL_DIAMETER * length)
            row[S_LEG], row[S_RULES], row[S_AVOIDING] = 1.0, float(rules), 0.0
            row[M_T] = -np.inf
            self.wp[e, s] = 0.0
            self.wp[e, s, :len(wp)] = wp
            self.n_wp[e, s] = len(wp)
        self.n_ships[e] = len(plans)

    def _check_layouts(self) -> None:
        """Draw one layout now, so that a spec no draw can satisfy fails at construction, not in a reset."""
        arrays = (self.vx, self.vy, self.nv, self.radius, self.size, self.n_obs, self.centre, self.reach, self.ship,
                  self.wp, self.n_wp, self.n_ships)
        saved = [a.copy() for a in arrays]
        self._draw(0, np.random.default_rng(0))
        for a, b in zip(arrays, saved):
            a[...] = b

    # ---------------------------------------------------------------------------------------------- outputs
    def outlines(self, env: int, points_per_vertex: int = 24) -> list[np.ndarray]:
        """Env ``env``'s obstacles as closed outlines ``(k, 2)`` (north, east) for drawing: the polygon, or its
        rounding by the radius (the convex hull of a circle of points round each vertex)."""
        out = []
        for h in range(int(self.n_obs[env])):
            k = int(self.nv[env, h])
            pts = np.column_stack([self.vx[env, h, :k], self.vy[env, h, :k]])
            r = float(self.radius[env, h])
            if r > 0:
                a = np.linspace(0, 2 * np.pi, points_per_vertex, endpoint=False)
                pts = (pts[:, None, :] + r * np.stack([np.cos(a), np.sin(a)], -1)[None]).reshape(-1, 2)
                pts = pts[convex_hull(pts)]
            out.append(pts)
        return out

    def state(self, centre: np.ndarray) -> np.ndarray:
        """``(n_envs, 9 (obstacles + ships))``: per hazard ``[valid, is_ship, (n, e) - centre, its NED velocity,
        size, cos chi, sin chi]`` (obstacles: their centroid, zero velocity, ``chi = 0``), scaled as the
        observation; ``centre (n_envs, 2)``: the fleet's slots' mean."""
        E, O, S = self.n_envs, self.n_obstacles_max, self.n_ships_max
        P, U = self.params[P_POS_SCALE], self.params[P_SPEED_SCALE]
        out = np.zeros((E, O + S, 9))
        if O:
            cn, ce = self.centre[..., 0], self.centre[..., 1]
            valid = np.arange(O)[None, :] < self.n_obs[:, None]
            out[:, :O, 0] = valid
            out[:, :O, 2] = (cn - centre[:, None, 0]) / P
            out[:, :O, 3] = (ce - centre[:, None, 1]) / P
            out[:, :O, 6] = self.size / P
            out[:, :O, 7] = 1.0
            out[:, :O] *= valid[..., None]
        if S:
            sh = self.ship
            valid = np.arange(S)[None, :] < self.n_ships[:, None]
            c, s = np.cos(sh[..., S_CHI]), np.sin(sh[..., S_CHI])
            block = np.stack([np.ones_like(c), np.ones_like(c), (sh[..., S_N] - centre[:, None, 0]) / P,
                              (sh[..., S_E] - centre[:, None, 1]) / P, sh[..., S_U] * c / U, sh[..., S_U] * s / U,
                              sh[..., S_LENGTH] / P, c, s], axis=-1)
            out[:, O:] = block * valid[..., None]
        return out.reshape(E, -1)

    def summary(self, env: int, formation_acc: np.ndarray, t_last: float) -> dict[str, float]:
        """The :data:`HAZARD_METRICS` of env ``env`` (``formation_acc``: its vessels' formation accumulators, for
        the settling times), all finite (a metric with nothing to measure is left out)."""
        from ..metrics import LAST_ABOVE

        V = self.n_vessels
        a = self.acc[env * V:(env + 1) * V]
        out = {"groundings": float(a[:, H_N_GROUNDED].max()), "ship_collisions": float(a[:, H_N_SHIP_HIT].max()),
               "domain_violations": float(a[:, H_N_DOMAIN].max()),
               "hazard_near_misses": float(a[:, H_N_NEAR].max()),
               "extra_distance": float((a[:, H_SAILED] - a[:, H_SLOT_SAILED]).max())}
        for key, col in (("min_obstacle_clearance", H_MIN_OBSTACLE), ("min_ship_clearance", H_MIN_SHIP),
                         ("min_cpa", H_MIN_CPA)):
            if np.isfinite(a[:, col].min()):
                out[key] = float(a[:, col].min())
        ended = float(a[:, H_N_ENCOUNTERS].sum())
        out["encounters"] = ended
        if ended > 0:
            out["colregs_compliance"] = float(a[:, H_N_COMPLIANT].sum()) / ended
        if a[:, H_N_ENC].max() > 0:
            n = np.maximum(a[:, H_N_ENC], 1.0)
            out["formation_rms_encounters"] = float(np.sqrt(a[:, H_SUM_POS2_ENC] / n).max())
        if a[:, H_N_POST].max() > 0:
            n = np.maximum(a[:, H_N_POST], 1.0)
            out["formation_rms_after_encounters"] = float(np.sqrt(a[:, H_SUM_POS2_POST] / n).max())
        ends = a[:, H_LAST_END]
        if np.isfinite(ends).any():
            above = formation_acc[:, LAST_ABOVE]
            dt = self.config.decision_dt
            still = above >= t_last - 1e-9 * max(1.0, abs(t_last))
            recovery = np.where(still, t_last - ends, np.maximum(above + dt - ends, 0.0))
            out["recovery_time"] = float(recovery[np.isfinite(ends)].max())
        return out


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Indices of the convex hull of ``points (n, 2)`` in order (Andrew's monotone chain)."""
    order = np.lexsort((points[:, 1], points[:, 0]))

    def half(indices):
        out: list[int] = []
        for j in indices:
            while len(out) >= 2:
                (x0, y0), (x1, y1), (x2, y2) = points[out[-2]], points[out[-1]], points[j]
                if (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0) > 0:
                    break
                out.pop()
            out.append(int(j))
        return out

    lower, upper = half(order), half(order[::-1])
    return np.array(lower[:-1] + upper[:-1])


__all__ = ["HazardWorld", "HAZARD_METRICS", "HAZARD_OBS"]
