"""What a user asks for: obstacles, traffic ships, encounters with the formation, and the hazard sensor; validated
at construction (every bad value named), Froude-scaled presets, one option ``hazards=`` at every entry point."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from .. import _checks
from .geometry import ENCOUNTER_CLASSES

#: Bounds of one env's world (the per-step cost grows with hazards x vessels).
MAX_OBSTACLES = 32
MAX_SHIPS = 16
MAX_VERTICES = 8
MAX_WAYPOINTS = 16
MAX_SIZE = 1.0e4  # m: an obstacle's extent, a ship's length
MAX_SHIP_SPEED = 30.0  # m/s (58 kn), full scale
BEHAVIOURS = ("keep", "colregs")
#: The encounters the formation's centre (the virtual leader on the path) can meet, named by the leader's role.
ENCOUNTER_KINDS = ENCOUNTER_CLASSES[1:]


def _pair(owner: str, name: str, value, low=-math.inf, high=math.inf) -> tuple[float, float]:
    """A number (a fixed value) or a (low, high) range drawn uniformly each episode, as a pair."""
    if isinstance(value, (int, float, np.integer, np.floating)) and not _checks.is_bool(value):
        value = (value, value)
    return _checks.value_range(owner, name, value, low, high)


def _points(owner: str, name: str, value, low: int, high: int) -> tuple[tuple[float, float], ...]:
    arr = _checks.real_array(f"{owner}.{name}", value)
    if arr.ndim != 2 or arr.shape[1] != 2 or not low <= arr.shape[0] <= high:
        raise ValueError(f"{owner}.{name} must be {low} to {high} (x, y) points [m], got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{owner}.{name} must be finite, got {arr.tolist()}")
    if np.abs(arr).max() > 1.0e7:
        raise ValueError(f"{owner}.{name}: coordinates must lie within 1e7 m, got {np.abs(arr).max():.4g}")
    return tuple((float(x), float(y)) for x, y in arr)


def convex_order(vertices) -> np.ndarray:
    """``vertices (k, 2)`` checked convex (3 or more: every turn the same way, none collinear, no self-crossing;
    1 or 2: a point or a segment), returned as given; raises naming the first bad corner."""
    v = np.asarray(vertices, dtype=float)
    k = len(v)
    if k == 2 and np.allclose(v[0], v[1]):
        raise ValueError(f"a segment's two vertices coincide: {v.tolist()}")
    if k < 3:
        return v
    edges = np.roll(v, -1, axis=0) - v
    cross = edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1] - edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
    scale = np.abs(edges).max() ** 2
    if np.any(np.abs(cross) <= 1e-12 * scale) or not (np.all(cross > 0) or np.all(cross < 0)):
        bad = int(np.flatnonzero((np.abs(cross) <= 1e-12 * scale) | (np.sign(cross) != np.sign(cross.sum())))[0])
        raise ValueError(f"an obstacle's polygon must be convex with no three vertices in a line (split a "
                         f"non-convex one into convex parts); the turn at vertex {(bad + 1) % k} "
                         f"{v[(bad + 1) % k].tolist()} is not, in {v.tolist()}")
    turns = np.arctan2(cross, (edges * np.roll(edges, -1, axis=0)).sum(axis=1))
    if abs(abs(turns.sum()) - 2 * math.pi) > 1e-6:
        raise ValueError(f"an obstacle's polygon winds around more than once (its edges cross): {v.tolist()}")
    return v


@dataclass(frozen=True)
class Obstacle:
    """A static hazard (a buoy, an island, a bank): the convex polygon of ``vertices`` rounded by ``radius`` [m]
    (a circle: one vertex and its radius; a rounded wall: two).

    ``at``: None, ``vertices`` are north and east [m]; a time [s] (or a ``(low, high)`` range drawn each episode):
    they are ``(along, across)`` [m] in the frame of the leader's planned pose at that time, along its path heading
    and to its starboard (an obstacle on the path wherever the path goes). ``across_shift``: a ``(low, high)``
    starboard shift [m] drawn each episode (a path obstacle only)."""

    vertices: tuple
    radius: float = 0.0
    at: object = None
    across_shift: object = 0.0

    def __post_init__(self):
        owner = "Obstacle"
        v = _points(owner, "vertices", self.vertices, 1, MAX_VERTICES)
        convex_order(v)
        object.__setattr__(self, "vertices", v)
        r = _checks.number(f"{owner}.radius", self.radius, 0.0, maximum=MAX_SIZE)
        if len(v) == 1 and r == 0.0:
            raise ValueError("Obstacle: a one-vertex obstacle (a circle) needs a radius > 0, got 0")
        object.__setattr__(self, "radius", r)
        if self.at is not None:
            object.__setattr__(self, "at", _pair(owner, "at", self.at, 0.0, 1.0e7))
        object.__setattr__(self, "across_shift", _pair(owner, "across_shift", self.across_shift, -MAX_SIZE, MAX_SIZE))
        if self.at is None and self.across_shift != (0.0, 0.0):
            raise ValueError("Obstacle.across_shift shifts a path obstacle (give at=); this one has fixed NED vertices")

    @staticmethod
    def circle(north: float, east: float, radius: float, **kwargs) -> "Obstacle":
        """A circle of ``radius`` [m] at ``(north, east)`` (or ``(along, across)`` with ``at=``)."""
        return Obstacle(((north, east),), radius, **kwargs)

    def scaled(self, length_scale: float) -> "Obstacle":
        root = math.sqrt(length_scale)
        return replace(self, vertices=tuple((x * length_scale, y * length_scale) for x, y in self.vertices),
                       radius=self.radius * length_scale, at=None if self.at is None else
                       tuple(t * root for t in self.at), across_shift=tuple(x * length_scale for x in self.across_shift))


def _hull(owner: str, length, beam) -> tuple[float | None, float | None]:
    if (length is None) != (beam is None):
        raise ValueError(f"{owner}: give both length and beam, or neither (the fleet's hull), got {length!r}, {beam!r}")
    if length is None:
        return None, None
    length = _checks.positive(f"{owner}.length", length, maximum=MAX_SIZE)
    beam = _checks.positive(f"{owner}.beam", beam, maximum=length)
    return length, beam


@dataclass(frozen=True)
class TrafficShip:
    """A ship sailing ``waypoints`` (north, east [m]; it starts at the first, heading for the second) at ``speed``
    [m/s], its ``length x beam`` hull (None: the fleet's); ``behaviour`` ``"keep"`` (its plan, whatever happens) or
    ``"colregs"`` (gives way when the rules make it the give-way vessel: :mod:`.traffic`)."""

    waypoints: tuple
    speed: float
    length: float | None = None
    beam: float | None = None
    behaviour: str = "keep"

    def __post_init__(self):
        object.__setattr__(self, "waypoints", _points("TrafficShip", "waypoints", self.waypoints, 2, MAX_WAYPOINTS))
        w = np.asarray(self.waypoints)
        if np.any(np.hypot(*np.diff(w, axis=0).T) == 0.0):
            raise ValueError(f"TrafficShip.waypoints: two consecutive waypoints coincide in {w.tolist()}")
        object.__setattr__(self, "speed", _checks.positive("TrafficShip.speed", self.speed, maximum=MAX_SHIP_SPEED))
        length, beam = _hull("TrafficShip", self.length, self.beam)
        object.__setattr__(self, "length", length)
        object.__setattr__(self, "beam", beam)
        _checks.choice("TrafficShip.behaviour", self.behaviour, BEHAVIOURS)

    def scaled(self, length_scale: float) -> "TrafficShip":
        return replace(self, waypoints=tuple((x * length_scale, y * length_scale) for x, y in self.waypoints),
                       speed=self.speed * math.sqrt(length_scale),
                       length=None if self.length is None else self.length * length_scale,
                       beam=None if self.beam is None else self.beam * length_scale)


#: Per kind, the ship's course relative to the leader's heading [deg] and its speed: an absolute range [m/s, full
#: scale] or, for the overtaking kinds, a range of the leader's path speed (``"ratio"``).
ENCOUNTER_DEFAULTS = {
    "head_on": ((177.0, 183.0), (2.5, 5.0), "absolute"),
    "crossing_give_way": ((-120.0, -60.0), (2.5, 5.0), "absolute"),
    "crossing_stand_on": ((60.0, 120.0), (2.5, 5.0), "absolute"),
    "overtaking": ((-10.0, 10.0), (0.2, 0.5), "ratio"),
    "overtaken": ((-10.0, 10.0), (2.0, 3.0), "ratio"),
}


#: An encounter's defaults [s, m; full scale, Froude-scaled]: when the ship reaches its CPA (its onset, 240 s
#: before, after the formation has settled; 180 s left after it in the 600 s episode), and the CPA's range.
ENCOUNTER_TIME = (300.0, 420.0)
ENCOUNTER_CPA = (-40.0, 40.0)


@dataclass(frozen=True)
class Encounter:
    """A traffic ship placed each episode to meet the formation's centre (the virtual leader on its path) in a
    COLREGs situation ``kind`` (:data:`ENCOUNTER_KINDS`, the leader's role): it reaches its closest point of
    approach to the leader's planned track at ``time`` [s], passing ``cpa`` [m] off it (positive: on the leader's
    starboard side), on a straight course ``course`` [deg] from the leader's heading at ``speed`` [m/s]. Each a
    value or a ``(low, high)`` range drawn per episode, in the units of the model it is given to; None: the
    full-scale defaults (:data:`ENCOUNTER_TIME`, :data:`ENCOUNTER_CPA`, the kind's :data:`ENCOUNTER_DEFAULTS`),
    Froude-scaled."""

    kind: str
    time: object = None
    cpa: object = None
    speed: object = None
    course: object = None
    length: float | None = None
    beam: float | None = None
    behaviour: str = "keep"
    speed_ratio: object = None  # instead of speed: a multiple of the leader's path speed at the encounter

    def __post_init__(self):
        _checks.choice("Encounter.kind", self.kind, ENCOUNTER_KINDS)
        if self.speed is not None and self.speed_ratio is not None:
            raise ValueError(f"Encounter: give speed or speed_ratio, not both, got {self.speed!r} and "
                             f"{self.speed_ratio!r}")
        if self.speed_ratio is not None:
            object.__setattr__(self, "speed_ratio", _pair("Encounter", "speed_ratio", self.speed_ratio, 1e-3, 100.0))
        if self.time is not None:
            object.__setattr__(self, "time", _pair("Encounter", "time", self.time, 1e-3, 1.0e7))
        if self.cpa is not None:
            object.__setattr__(self, "cpa", _pair("Encounter", "cpa", self.cpa, -MAX_SIZE, MAX_SIZE))
        if self.speed is not None:
            object.__setattr__(self, "speed", _pair("Encounter", "speed", self.speed, 1e-3, MAX_SHIP_SPEED))
        if self.course is not None:
            object.__setattr__(self, "course", _pair("Encounter", "course", self.course, -360.0, 360.0))
        length, beam = _hull("Encounter", self.length, self.beam)
        object.__setattr__(self, "length", length)
        object.__setattr__(self, "beam", beam)
        _checks.choice("Encounter.behaviour", self.behaviour, BEHAVIOURS)

    def scaled(self, length_scale: float) -> "Encounter":
        root = math.sqrt(length_scale)
        return replace(self, time=None if self.time is None else tuple(t * root for t in self.time),
                       cpa=None if self.cpa is None else tuple(c * length_scale for c in self.cpa),
                       speed=None if self.speed is None else tuple(s * root for s in self.speed),
                       length=None if self.length is None else self.length * length_scale,
                       beam=None if self.beam is None else self.beam * length_scale)


@dataclass(frozen=True)
class HazardSensor:
    """How a vessel measures the traffic ships (charted obstacles are known exactly): white noise on position
    [m], course [rad] and speed [m/s], a new sample every ``update_period`` [s] (held between), each of the state
    ``latency`` [s] before (back along the ship's velocity: exact on a straight course). Presets:
    :data:`HAZARD_SENSORS`."""

    position_std: float = 0.0
    course_std: float = 0.0
    speed_std: float = 0.0
    update_period: float = 0.0
    latency: float = 0.0

    def __post_init__(self):
        for name, top in (("position_std", 1.0e3), ("course_std", math.pi), ("speed_std", 10.0),
                          ("update_period", 600.0), ("latency", 600.0)):
            object.__setattr__(self, name, _checks.number(f"HazardSensor.{name}", getattr(self, name), 0.0,
                                                          maximum=top))

    @property
    def noisy(self) -> bool:
        return max(self.position_std, self.course_std, self.speed_std) > 0.0

    def scaled(self, length_scale: float) -> "HazardSensor":
        root = math.sqrt(length_scale)
        return replace(self, position_std=self.position_std * length_scale, speed_std=self.speed_std * root,
                       update_period=self.update_period * root, latency=self.latency * root)


#: Hazard sensors, full scale (Froude-scaled on a model ship).
#: ``ais``: a Class A transponder's reports, every 10 s (ITU-R M.1371-5, Annex 1, Table 1: 0-14 kn, not changing
#: course); position std 5 m, half the 10 m of the message's high-accuracy flag (DGNSS); course 0.5 deg and speed
#: 0.05 m/s, about the message's resolution (0.1 deg, 0.1 kn). ``radar``: a target tracker's plots, one per antenna
#: turn (3 s: 20 rpm); position std 15 m, half of IMO MSC.192(79)'s range accuracy bound (30 m or 1 % of the range
#: scale); course 2 deg and speed 0.25 m/s, a tracker's settled output. The std-as-half-a-bound is this project's
#: reading, not the standards'.
HAZARD_SENSORS = {
    "perfect": HazardSensor(),
    "ais": HazardSensor(position_std=5.0, course_std=math.radians(0.5), speed_std=0.05, update_period=10.0),
    "radar": HazardSensor(position_std=15.0, course_std=math.radians(2.0), speed_std=0.25, update_period=3.0),
}


@dataclass(frozen=True)
class HazardSpec:
    """The hazards of an env: fixed ``obstacles`` and ``ships``, ``encounters`` placed each episode, plus
    ``random_encounters`` of kinds drawn uniformly (the ``traffic`` preset), measured by ``sensor`` (a
    :class:`HazardSensor`, or a name of :data:`HAZARD_SENSORS`: full scale, Froude-scaled). In the units of the
    model it is given to (a preset name of :data:`HAZARD_PRESETS` is full scale, Froude-scaled)."""

    obstacles: tuple = ()
    ships: tuple = ()
    encounters: tuple = ()
    random_encounters: int = 0
    sensor: object = "perfect"
    #: sets of encounters of which each episode draws one, uniformly, its ships meeting the leader at one drawn
    #: time (the first one's ``time`` range): Imazu's situations
    alternatives: tuple = ()

    def __post_init__(self):
        for name, kind in (("obstacles", Obstacle), ("ships", TrafficShip), ("encounters", Encounter)):
            items = getattr(self, name)
            if isinstance(items, (kind, str, dict)) or not isinstance(items, (tuple, list)):
                raise ValueError(f"HazardSpec.{name} must be a list of {kind.__name__}, got {_checks.short(items)}")
            for item in items:
                if not isinstance(item, kind):
                    raise ValueError(f"HazardSpec.{name} must hold {kind.__name__} objects, got "
                                     f"{_checks.short(item)}")
            object.__setattr__(self, name, tuple(items))
        if not isinstance(self.alternatives, (tuple, list)) or not all(
                isinstance(a, (tuple, list)) and a and all(isinstance(e, Encounter) for e in a)
                for a in self.alternatives):
            raise ValueError("HazardSpec.alternatives must be a list of non-empty lists of Encounter objects, got "
                             f"{_checks.short(self.alternatives)}")
        object.__setattr__(self, "alternatives", tuple(tuple(a) for a in self.alternatives))
        n = _checks.integer("HazardSpec.random_encounters", self.random_encounters, 0, MAX_SHIPS)
        object.__setattr__(self, "random_encounters", n)
        if len(self.obstacles) > MAX_OBSTACLES:
            raise ValueError(f"HazardSpec: at most {MAX_OBSTACLES} obstacles, got {len(self.obstacles)}")
        if self.n_ships > MAX_SHIPS:
            raise ValueError(f"HazardSpec: at most {MAX_SHIPS} ships (ships + encounters + random_encounters), got "
                             f"{self.n_ships}")
        if isinstance(self.sensor, str):
            _checks.choice("HazardSpec.sensor", self.sensor, HAZARD_SENSORS)
        elif not isinstance(self.sensor, HazardSensor):
            raise ValueError(f"HazardSpec.sensor must be a HazardSensor or one of {list(HAZARD_SENSORS)}, got "
                             f"{_checks.short(self.sensor)}")

    @property
    def n_ships(self) -> int:
        """The most ships an episode can hold."""
        most = max((len(a) for a in self.alternatives), default=0)
        return len(self.ships) + len(self.encounters) + self.random_encounters + most

    @property
    def hazard_sensor(self) -> HazardSensor:
        return HAZARD_SENSORS[self.sensor] if isinstance(self.sensor, str) else self.sensor

    @property
    def empty(self) -> bool:
        return not self.obstacles and self.n_ships == 0

    def scaled(self, length_scale: float) -> "HazardSpec":
        """The same hazards for a vessel ``length_scale`` times as long (Froude similarity)."""
        if length_scale == 1.0:
            return self
        return replace(self, obstacles=tuple(o.scaled(length_scale) for o in self.obstacles),
                       ships=tuple(s.scaled(length_scale) for s in self.ships),
                       encounters=tuple(e.scaled(length_scale) for e in self.encounters),
                       alternatives=tuple(tuple(e.scaled(length_scale) for e in a) for a in self.alternatives),
                       sensor=self.sensor if isinstance(self.sensor, str) else self.sensor.scaled(length_scale))


def _hexagon(radius: float) -> tuple:
    return tuple((radius * math.cos(a), radius * math.sin(a)) for a in np.arange(6) * math.pi / 3)


def _bank(across_near: float, across_far: float, half_length: float) -> Obstacle:
    return Obstacle(((-half_length, across_near), (half_length, across_near), (half_length, across_far),
                     (-half_length, across_far)), at=(240.0, 300.0))


#: Imazu's (1987) 22 encounter situations of an own ship with one to three targets, as TUD_RL encodes them
#: (tud_rl/envs/_envs/MMG_Imazu.py, after Sawada, Sato and Majima, J. Mar. Sci. Technol. 26, 2021): per target its
#: course relative to the own ship's [deg] and whether it is slow (the overtaken ones: propeller 0.7 against 1.8
#: revolutions per second there, about 0.4 of the speed); the others sail at the own ship's speed, and every
#: target reaches the own ship's CPA point at the same time. In that encoding situation 8 repeats 5 and 22
#: repeats 15. Here the own ship is the formation's centre, and each target passes within 20 m of the leader's
#: planned track between 330 and 390 s, the same instant for all the targets of a situation.
IMAZU = {
    1: ((180, 0),), 2: ((-90, 0),), 3: ((0, 1),), 4: ((45, 0),),
    5: ((180, 0), (-90, 0)), 6: ((-10, 0), (-45, 0)), 7: ((0, 1), (-45, 0)), 8: ((180, 0), (-90, 0)),
    9: ((-30, 0), (-90, 0)), 10: ((-90, 0), (15, 0)), 11: ((90, 0), (-30, 0)),
    12: ((180, 0), (-45, 0), (-10, 0)), 13: ((180, 0), (10, 0), (45, 0)), 14: ((-10, 0), (-45, 0), (-90, 0)),
    15: ((0, 1), (-45, 0), (-90, 0)), 16: ((45, 0), (90, 0), (-90, 0)), 17: ((0, 1), (10, 0), (-45, 0)),
    18: ((-135, 0), (-15, 0), (-30, 0)), 19: ((15, 0), (-15, 0), (-135, 0)), 20: ((0, 1), (-15, 0), (-90, 0)),
    21: ((-15, 0), (15, 0), (-90, 0)), 22: ((0, 1), (-45, 0), (-90, 0)),
}
IMAZU_SLOW = 0.4
#: The least closing speed of an Imazu target [own speeds]. At equal speeds a target 10 or 15 degrees off the own
#: course closes at 0.17-0.26 of the own speed; the formation moves at 1-2 m/s, so in a 600 s episode it would
#: start inside the formation. Such a target keeps the direction it closes from (its bearing, hence its role) and
#: closes at this speed instead; the rest sail Imazu's courses and speeds exactly (:func:`imazu_target`).
IMAZU_CLOSING = 0.75
IMAZU_TIME = (330.0, 390.0)


def imazu_target(course_deg: float, slow: bool) -> tuple[float, float, str]:
    """``(course [deg], speed [own speeds], class)`` of an Imazu target against an own ship heading north at unit
    speed: Imazu's, or its closing velocity stretched to :data:`IMAZU_CLOSING`; the class from the own ship's side
    240 s before they meet (:func:`~.geometry.encounter_class`)."""
    from .geometry import encounter_class

    chi = math.radians(course_deg)
    ratio = IMAZU_SLOW if slow else 1.0
    w = np.array([ratio * math.cos(chi) - 1.0, ratio * math.sin(chi)])  # the target's velocity relative to own
    if not slow and np.hypot(*w) < IMAZU_CLOSING:
        w *= IMAZU_CLOSING / np.hypot(*w)
        v = np.array([1.0, 0.0]) + w
        chi, ratio = math.atan2(v[1], v[0]), float(np.hypot(*v))
    kind = ENCOUNTER_CLASSES[encounter_class(-w[0] * 240.0, -w[1] * 240.0, 0.0, chi)]
    return math.degrees(chi), ratio, kind


def imazu_encounters(situation: int) -> tuple:
    """The encounters of Imazu's situation ``situation`` (1-22): one per target, all at one drawn time."""
    if situation not in IMAZU:
        raise ValueError(f"Imazu's situations are 1 to 22, got {situation!r}")
    out = []
    for course, slow in IMAZU[situation]:
        chi, ratio, kind = imazu_target(course, bool(slow))
        out.append(Encounter(kind, time=IMAZU_TIME, cpa=(-20.0, 20.0), course=(chi - 1.0, chi + 1.0),
                             speed_ratio=ratio))
    return tuple(out)


#: Named hazard sets at full scale (the suite's hazard scenarios; Froude-scaled on a model ship). The formation's
#: line abreast is 200 m between its wing slots (219 m over the hulls); the times put each encounter inside the
#: 600 s episode, after the 100 s the formation takes to settle.
HAZARD_PRESETS = {
    "none": HazardSpec(),
    "head_on": HazardSpec(encounters=(Encounter("head_on"),)),
    "crossing_give_way": HazardSpec(encounters=(Encounter("crossing_give_way"),)),
    # the ship is the give-way vessel: it turns to starboard as Rule 15 asks; the formation's duty is to stand on
    "crossing_stand_on": HazardSpec(encounters=(Encounter("crossing_stand_on", behaviour="colregs"),)),
    "overtaking": HazardSpec(encounters=(Encounter("overtaking"),)),
    # the overtaking ship keeps out of the way (Rule 13)
    "overtaken": HazardSpec(encounters=(Encounter("overtaken", behaviour="colregs"),)),
    # an island 160 m across (a hexagon of 80 m radius) on the path, within 30 m of it
    "island": HazardSpec(obstacles=(Obstacle(_hexagon(80.0), at=(200.0, 300.0), across_shift=(-30.0, 30.0)),)),
    # a 120 m passage between two banks 600 m long, on the path: narrower than the line abreast is wide
    "channel": HazardSpec(obstacles=(_bank(-60.0, -160.0, 300.0), _bank(60.0, 160.0, 300.0))),
    # four ships of random kinds, each meeting the formation once between 240 and 480 s
    "traffic": HazardSpec(random_encounters=4),
    # one of Imazu's 22 situations each episode (imazu_1 ... imazu_22: one alone)
    "imazu": HazardSpec(alternatives=tuple(imazu_encounters(k) for k in IMAZU)),
    **{f"imazu_{k}": HazardSpec(alternatives=(imazu_encounters(k),)) for k in IMAZU},
}


def hazard_spec(value, length_scale: float = 1.0) -> HazardSpec:
    """The :class:`HazardSpec` an env option names: None (no hazards), a preset name of :data:`HAZARD_PRESETS`
    (full scale, Froude-scaled by ``length_scale``), a :class:`HazardSpec` (used as given) or a dict of its fields."""
    if value is None:
        return HAZARD_PRESETS["none"]
    if isinstance(value, HazardSpec):
        return value
    if isinstance(value, str):
        _checks.choice("hazards", value, HAZARD_PRESETS)
        return HAZARD_PRESETS[value].scaled(length_scale)
    if isinstance(value, dict):
        known = {f.name for f in fields(HazardSpec)}
        unknown = sorted(str(k)[:60] for k in set(value) - known)
        if unknown:
            raise ValueError(f"unknown hazards field(s) {unknown}; known: {sorted(known)}")
        return HazardSpec(**value)
    raise ValueError(f"hazards must be None, a preset name ({list(HAZARD_PRESETS)}), a HazardSpec or a dict of its "
                     f"fields, got {_checks.short(value)}")


__all__ = ["Obstacle", "TrafficShip", "Encounter", "HazardSensor", "HazardSpec", "HAZARD_PRESETS", "HAZARD_SENSORS",
           "ENCOUNTER_KINDS", "hazard_spec"]
