"""The paper's two simulations (Section 4), with every unstated value made explicit.

Assumptions (docs/reproduction.md gives the measurements behind them):

* vessel: Northern Clipper (the paper's reference [11] could not be checked);
* ESO test: straight line north at 1 m/s (the formation test's ``n_d = t``)
  from ``eta = [0, 0, 0]``, 1000 s (five periods of eq. 35);
* formation test: 2000 s (past the inflexion at 600 pi ≈ 1885 s);
* no thrust limits (the paper gives none); the observer starts at the first
  measurement with ``v_hat = 0``, ``K_hat = 0``;
* RK4 physics at 0.1 s; controller (ESO + DSC) at 0.1 s with the IMEX observer.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from numbers import Real

import numpy as np

from ._checks import short
from .params import VesselModel, northern_clipper
from .trajectories import Mission, PaperPath, StraightLine

PAPER_ETA0 = np.array([[65.0, 782.0, -np.pi / 3], [80.0, 831.0, -7 * np.pi / 30], [75.0, 743.0, -np.pi / 4]])
PAPER_OFFSETS = np.array([[0.0, 0.0, 0.0], [0.0, -100.0, 0.0], [0.0, 100.0, 0.0]])


@dataclass(frozen=True, eq=False)
class Scenario:
    name: str
    model: VesselModel
    mission: Mission
    eta0: np.ndarray
    duration: float  # s
    physics_dt: float = 0.1  # s, RK4 step
    control_dt: float = 0.1  # s, controller period
    disturbance: object = "paper"
    thrust_limit: np.ndarray | None = None  # [N, N, N m]; None: no saturation (the paper gives none)
    settle_after: float = 400.0  # s, start of the steady-state metrics window
    notes: dict = field(default_factory=dict)


def paper_eso_test(model: VesselModel | None = None) -> Scenario:
    """Figures 2-5: one vessel, straight line north, eq. 35."""
    return Scenario(
        name="eso_test", model=model or northern_clipper(),
        mission=Mission(StraightLine(speed=1.0, course=0.0), np.zeros((1, 3))),
        eta0=np.zeros((1, 3)), duration=1000.0, settle_after=200.0,
    )


def paper_formation_test(model: VesselModel | None = None) -> Scenario:
    """Figures 6-10: three vessels, the paper's path, offsets and initial poses, eq. 35."""
    return Scenario(
        name="formation_test", model=model or northern_clipper(),
        mission=Mission(PaperPath(), PAPER_OFFSETS.copy()), eta0=PAPER_ETA0.copy(), duration=2000.0,
    )


# ------------------------------------------------------------------------------------------- the scenario suite


@dataclass(frozen=True)
class SuiteScenario:
    """One scenario of the environments' suite: env options with a version (a changed scenario gets a new one,
    so results stay comparable) and why it exists. Table: docs/scenarios.md."""

    name: str
    version: int
    summary: str
    options: dict
    group: str = "formation"  # "formation" (the benchmark's default suite) or "hazards" (obstacles and traffic)

    @property
    def id(self) -> str:
        return f"{self.name}-v{self.version}"


# The controller's model against the plant's. Light mass (M and added mass) is the harmful direction (the controller
# under-commands: eso_dsc_robust 0.135 against 0.106 m, pd 1.44 against 1.06 m on nominal, 6 seeds); heavy damping
# is the harmful one for the controllers that use D (pd 1.33 against 1.06 m; the ESO + DSC law has no D).
_MISMATCH = {"mass": 0.75, "damping": 1.25}
_MISMATCH_HEAVY = {"mass": 1.25, "damping": 0.75}

SUITE: dict[str, SuiteScenario] = {s.name: s for s in (
    SuiteScenario("nominal", 1, "the environments' defaults: perfect sensors, instant thrusters within the "
                  "model's limits, eq. 35 (random amplitude and phase, yaw on the hull's lever) + slow bias + constant "
                  "current", {}),
    SuiteScenario("paper", 1, "the paper's section 4 conditions: eq. 35 exactly, perfect sensors, instant thrust "
                  "(saturated at the model's limits: the env needs them)", {"disturbance": "paper"}),
    SuiteScenario("rtk", 1, "RTK GNSS + GNSS compass (1 cm, 1e-3 rad, bias, 10 Hz, 0.1 s latency, dropouts)",
                  {"sensor": "rtk"}),
    SuiteScenario("dgps", 1, "DGPS + gyro compass (0.3 m white + 0.5 m bias, 1 Hz, 0.2 s latency)",
                  {"sensor": "dgps"}),
    SuiteScenario("slow_thrusters", 1, "thrusters reaching 95 % of full thrust in 31 s (a 30 s ramp and a 5 s lag)",
                  {"thrusters": "slow"}),
    SuiteScenario("mismatch", 2, "the controller's M (with added mass) 25 % too light and damping 25 % too heavy: "
                  "the harmful directions (v1 was the benign one, now mismatch_heavy)",
                  {"expert_model": dict(_MISMATCH)}),
    SuiteScenario("mismatch_heavy", 1, "the controller's M 25 % too heavy and damping 25 % too light (mismatch-v1)",
                  {"expert_model": dict(_MISMATCH_HEAVY)}),
    SuiteScenario("moderate_sea", 1, "Beaufort 5: 10 m/s wind, Hs 2 m waves at a random direction (first-order "
                  "motion and mean drift at the encounter angle), 0.1-0.5 m/s varying current",
                  {"disturbance": "moderate"}),
    SuiteScenario("rough_sea", 2, "Beaufort 7: 15 m/s wind, Hs 4 m waves at a random direction (first-order motion "
                  "and mean drift at the encounter angle), 0.2-0.6 m/s varying current",
                  {"disturbance": "rough"}),
    # hard: every realism at once, in the roughest sea the vessels can hold (in rough_sea's beam seas the mean drift
    # alone exceeds the Northern Clipper's sway thrust: docs/scenarios.md)
    SuiteScenario("hard", 2, "rtk + slow thrusters + mismatch (harmful) + moderate sea",
                  {"sensor": "rtk", "thrusters": "slow", "expert_model": dict(_MISMATCH), "disturbance": "moderate"}),
    # v2: each vessel observes the vessels of its two nearest slots, not i +- 1 (in the wedge those sat 1.4-9
    # spacings away, against 1-2 in the 3-vessel line abreast every policy trains in: docs/scenarios.md)
    SuiteScenario("fleet10", 2, "10 vessels in a wedge, nominal conditions, each observing its nearest slots' "
                  "vessels", {"n_vessels": 10, "formation": "wedge", "neighbour_rule": "nearest"}),
    # hazards: nominal conditions plus obstacles or traffic (marine_formation.hazards, docs/hazards.md)
    *[SuiteScenario(name, 1, summary, {"hazards": name}, "hazards") for name, summary in (
        ("head_on", "a ship meets the formation head-on (Rule 14) between 300 and 420 s, its CPA within 40 m of "
                    "the centre, and keeps its course"),
        ("crossing_give_way", "a ship crosses from starboard (Rule 15: the formation gives way) and stands on"),
        ("crossing_stand_on", "a ship crosses from port and gives way (turns 30 degrees to starboard): the "
                              "formation stands on"),
        ("overtaking", "the formation comes up on a ship at 0.2-0.5 of its speed (Rule 13: it keeps out of the way)"),
        ("overtaken", "a ship at 2-3x the formation's speed overtakes it and keeps out of its way (Rule 13)"),
        ("island", "an island 160 m across on the path, reached between 200 and 300 s"),
        ("channel", "a 120 m passage between two 600 m banks on the path, narrower than the line abreast"),
        ("traffic", "four ships of random encounter kinds between 240 and 480 s"),
        ("imazu", "one of Imazu's (1987) 22 situations of 1-3 ships meeting the formation's centre at once, "
                  "drawn per episode"),
    )],
)}


#: The groups of the suite: the formation's conditions (the benchmark's default) and the hazard scenarios.
GROUPS = ("formation", "hazards")


def scenario_names(group: str | None = None) -> list[str]:
    """The names of the scenario suite, in the table's order; ``group``: only that group's (:data:`GROUPS`)."""
    if group is not None and group not in GROUPS:
        raise ValueError(f"scenario group must be None or one of {list(GROUPS)}, got {group!r}")
    return [name for name, s in SUITE.items() if group is None or s.group == group]


def get_scenario(name: str) -> SuiteScenario:
    if not isinstance(name, str) or name not in SUITE:
        raise ValueError(f"unknown scenario {short(name)}; choose one of {scenario_names()}")
    return SUITE[name]


_DECIMAL = re.compile(r"(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def _weight(w, name: str, spec) -> float:
    """A mixture weight: a finite real number >= 0 (a decimal string in the string form)."""
    if isinstance(w, str):
        value = float(w) if isinstance(spec, str) and _DECIMAL.fullmatch(w) else math.nan
    elif isinstance(w, (Real, np.floating, np.integer)) and not isinstance(w, (bool, np.bool_)):
        value = float(w)
    else:
        value = math.nan
    if not (math.isfinite(value) and value >= 0.0):
        raise ValueError(f"scenario mixture {short(spec)}: the weight of {name!r} must be a finite number >= 0 "
                         f"(a decimal such as 0.5 or 3), got {short(w)}")
    return value


def scenario_table() -> str:
    """The suite as a Markdown table (docs/scenarios.md holds it; a test keeps the two equal)."""
    rows = ["| scenario | version | what it is | options |", "|---|---|---|---|"]
    rows += [f"| `{s.name}` | {s.version} | {s.summary} | `{s.options}` |" for s in SUITE.values()]
    return "\n".join(rows)


def scenario_options(name: str) -> dict:
    """The env options of scenario ``name`` (a fresh copy), with ``scenario`` set to its name."""
    s = get_scenario(name)
    return {**{k: (dict(v) if isinstance(v, dict) else v) for k, v in s.options.items()}, "scenario": s.name}


# --------------------------------------------------------------------------------------------- scenario mixtures
@dataclass(frozen=True)
class ScenarioMixture:
    """Several suite scenarios with weights, one drawn per episode (per env of a batch) from the env's generator.

    Written ``"nominal,hard"`` (equal weights), ``"nominal:3,hard:1"``, ``["nominal", "hard"]`` or
    ``{"nominal": 3, "hard": 1}``; a weight may be 0 (the member stays in the list, and in ``observe_scenario``'s
    one-hot, but is never drawn)."""

    names: tuple[str, ...]
    weights: tuple[float, ...]  # normalised to sum 1

    @staticmethod
    def parse(spec) -> "ScenarioMixture | None":
        """The mixture ``spec`` names, or None where it names one scenario (``"nominal"``, ``["nominal"]``).
        A weight is a real number >= 0: a decimal in the string form (``"nominal:0.75"``), an int or a float in
        the dict form; booleans, other strings and ``1_000`` are refused."""
        if isinstance(spec, ScenarioMixture):
            return spec
        if isinstance(spec, str):
            parts = [p.strip() for p in spec.split(",")]
            pairs = [(p.split(":", 1)[0].strip(), p.split(":", 1)[1].strip()) if ":" in p else (p, 1.0)
                     for p in parts]
        elif isinstance(spec, dict):
            pairs = list(spec.items())
        elif isinstance(spec, (list, tuple)):
            pairs = [(p, 1.0) for p in spec]
        else:
            raise ValueError(f"scenario must be a suite name, 'a,b', 'a:w,b:w', a list of names or a dict of "
                             f"name -> weight, got {short(spec)}")
        names = tuple(name for name, _ in pairs)
        for name in names:
            get_scenario(name)
        if len(set(names)) != len(names):
            raise ValueError(f"scenario mixture {short(spec)} names a scenario twice")
        weights = [_weight(w, name, spec) for name, w in pairs]
        top = max(weights)
        if top <= 0.0:
            raise ValueError(f"scenario mixture {short(spec)}: at least one weight must be positive")
        if len(names) == 1:
            return None
        scaled = [w / top for w in weights]  # over the largest first: weights of 1e308 do not overflow the sum
        total = sum(scaled)
        return ScenarioMixture(names, tuple(w / total for w in scaled))

    @property
    def spec(self) -> str:
        """The canonical string (``"nominal:0.5,hard:0.5"``): what a saved config records."""
        return ",".join(f"{n}:{w:.12g}" for n, w in zip(self.names, self.weights))

    def only(self, name: str) -> "ScenarioMixture":
        """The same members with all the weight on ``name`` (a benchmark cell of a policy that observes the
        scenario's index)."""
        if name not in self.names:
            raise ValueError(f"scenario {name!r} is not a member of the mixture {list(self.names)}: a policy that "
                             "observes its scenario can only play its members")
        return ScenarioMixture(self.names, tuple(float(n == name) for n in self.names))

    def draw(self, rng: np.random.Generator) -> int:
        """The index of the member of one episode (one uniform draw from ``rng``)."""
        u = rng.random()
        return min(int(np.searchsorted(np.cumsum(self.weights), u, side="right")), len(self.names) - 1)
