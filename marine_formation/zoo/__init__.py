"""The shipped policy families: what each is, how it was trained, the held-out scores it claims, and loading one by
name.

    from marine_formation import zoo
    zoo.names()                                   # every family
    family = zoo.family("ppo_residual_generalist_fleet10")
    policy = zoo.load("ppo_residual_generalist_fleet10", seed=0)   # SB3's predict on the centralised env
    env = policy.make_env(scenario="hard")        # the env it was trained for, here on another scenario
    action, _ = policy.predict(env.reset(seed=10_000)[0])

The weights ship inside the package (``marine_formation/zoo/policies/NAME_sK/``: the wheel's package data), one
folder per training seed, each with the metadata its training script wrote (env options, algorithm, budget, seed,
command, wall time). ``families.json`` adds what no run file holds: a one-line summary and the held-out scores the
docs report, with the section they come from. The benchmark takes ``zoo:NAME`` (every seed of a family) and
``zoo:NAME_sK``; ``python -m marine_formation.zoo`` prints the index (``marine_formation/zoo/README.md``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

POLICY_ROOT = Path(__file__).resolve().parent / "policies"
FAMILIES_FILE = Path(__file__).resolve().parent / "families.json"

# each kind of folder: (the file it is known by and its spec names, its metadata file); export programs need
# --trust-policy-files, and an export's validation-selected best/ is played where it ships one
KINDS = {"sb3": ("best_model.zip", "best_model.json"), "torch": ("policy.pt", "policy.json"),
         "export": ("export", "run.json")}


@dataclass(frozen=True)
class Family:
    """One family: its training seeds' folders and what they share."""

    name: str
    summary: str
    algorithm: str
    library: str
    mode: str  # "residual over BASE" or "from scratch"
    scenario: str  # the scenario (or mixture) it was trained on
    seeds: tuple[int, ...]
    budget: str  # timesteps or vessel-frames per seed
    claims: str  # the held-out scores the docs report
    source: str  # where the docs report them
    kind: str  # "sb3", "torch" or "export"

    @property
    def folders(self) -> list[Path]:
        return [POLICY_ROOT / f"{self.name}_s{seed}" for seed in self.seeds]

    def specs(self) -> list[str]:
        """The benchmark's controller spec of each training seed (an export's validation-selected ``best/``
        where it ships one)."""
        def file(folder: Path) -> str:
            if self.kind == "export" and (folder / "best" / "policy.json").exists():
                return "best"
            return KINDS[self.kind][0]

        return [f"{self.kind}:{folder / file(folder)}" for folder in self.folders]

    @property
    def trusted_files(self) -> bool:
        """Whether playing it needs ``--trust-policy-files`` (``export:`` programs, which torch unpickles)."""
        return self.kind == "export"


def _metadata(folder: Path) -> tuple[str, dict]:
    for kind, (file, meta_file) in KINDS.items():
        if (folder / file).exists():
            return kind, json.loads((folder / meta_file).read_text())
    raise ValueError(f"{folder}: no policy file ({', '.join(f for f, _ in KINDS.values())})")


def command(folder: Path) -> str:
    """The command that trained the policy in ``folder``, as its metadata records it."""
    _, meta = _metadata(folder)
    return meta.get("command") or meta.get("config", {}).get("command", "")


def _describe(name: str, kind: str, meta: dict) -> dict:
    if kind == "sb3":
        env, algorithm, library = meta["env"], meta["algo"].upper(), "Stable-Baselines3"
        if meta.get("start_average"):
            algorithm = f"fit to the {meta['start_average']}-command average" + (
                f", then {algorithm}" if meta["timesteps"] else f" (an SB3 {algorithm} policy)")
        budget = f"{meta['timesteps']:,} timesteps"
    elif kind == "torch":
        env, library = meta["env"], "torch"
        algorithm = "DAgger" if name.startswith("dagger") else "behaviour cloning"
        budget = f"{meta['config'].get('samples', 0):,} samples"
    else:
        env, algorithm, library = meta["env"], meta["algorithm"], meta["library"]
        budget = f"{meta['vessel_frames']:,} vessel-frames"
    mode = (f"residual over {env.get('base_controller', 'eso_dsc')}" if env.get("action_mode") == "residual"
            else "imitation of eso_dsc_robust" if kind == "torch" else "from scratch")
    return {"algorithm": algorithm, "library": library, "mode": mode, "scenario": str(env.get("scenario")),
            "budget": budget}


def _families() -> dict[str, Family]:
    notes = json.loads(FAMILIES_FILE.read_text())
    seeds: dict[str, list[int]] = {}
    for folder in sorted(POLICY_ROOT.iterdir()):
        if folder.is_dir():
            name, _, seed = folder.name.rpartition("_s")
            seeds.setdefault(name, []).append(int(seed))
    out = {}
    for name in sorted(seeds):
        kind, meta = _metadata(POLICY_ROOT / f"{name}_s{min(seeds[name])}")
        note = notes.get(name, {})
        out[name] = Family(name, note.get("summary", ""), **_describe(name, kind, meta), seeds=tuple(sorted(seeds[name])),
                           claims=note.get("claims", ""), source=note.get("source", ""), kind=kind)
    return out


_CACHE: dict[str, Family] = {}


def families() -> dict[str, Family]:
    """Every shipped family, by name (read from the folders once)."""
    if not _CACHE:
        _CACHE.update(_families())
    return dict(_CACHE)


def names() -> list[str]:
    return list(families())


def family(name: str) -> Family:
    known = families()
    if name not in known:
        raise ValueError(f"unknown policy family {str(name)[:60]!r}; choose one of {sorted(known)}")
    return known[name]


def expand(spec: str) -> list[str]:
    """``zoo:NAME`` as the specs of every seed of family NAME, ``zoo:NAME_sK`` as that seed's spec."""
    name = spec.partition(":")[2]
    stem, _, seed = name.rpartition("_s")
    if stem in families() and seed.isdigit():
        chosen = family(stem)
        if int(seed) not in chosen.seeds:
            raise ValueError(f"{spec!r}: family {stem!r} ships seeds {list(chosen.seeds)}")
        return [chosen.specs()[chosen.seeds.index(int(seed))]]
    return family(name).specs()


class ZooPolicy:
    """One training seed of a family, with SB3's ``predict`` on the centralised Gymnasium env it was trained for
    (:meth:`make_env`); stateful policies are reset by ``reset()`` (the evaluation loop calls it)."""

    def __init__(self, name: str, seed: int, trust: bool = False):
        from ..policies import resolve

        self.family = family(name)
        if seed not in self.family.seeds:
            raise ValueError(f"family {name!r} ships seeds {list(self.family.seeds)}, got {seed!r}")
        if self.family.trusted_files and not trust:
            raise ValueError(f"family {name!r} is a torch.export program, which torch unpickles when it loads it: "
                             "pass trust=True (these files ship with the package)")
        self.seed = seed
        self.spec = resolve(self.family.specs()[self.family.seeds.index(seed)], trust)
        self._policy = None

    @property
    def env_options(self) -> dict:
        """The env options it was trained with (its saved ``env``)."""
        return dict(self.spec.env_options)

    def make_env(self, **overrides):
        """Its centralised Gymnasium env (``overrides`` on top of its options, e.g. ``scenario="hard"``)."""
        import gymnasium as gym

        from ..envs import MeasurementObservation

        options = {**self.env_options, **overrides}
        measurement = options.pop("observation", None) == "measurement"
        # the env the families were trained and scored on (v4: each vessel's own mean wind), still registered
        env = gym.make("MarineFormation-v4", **options)
        return MeasurementObservation(env) if measurement else env

    def bind(self, env) -> "ZooPolicy":
        """Build the policy for ``env`` (its number of vessels; done by the first ``predict`` otherwise)."""
        self._policy = self.spec.build(env)
        return self

    def reset(self) -> None:
        if self._policy is not None and hasattr(self._policy, "reset"):
            self._policy.reset()

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        if self._policy is None:
            self.bind(self.make_env())
        return self._policy.predict(observation, state, episode_start, deterministic)


def load(name: str, seed: int | None = None, trust: bool = False) -> ZooPolicy:
    """Family ``name``'s policy of training seed ``seed`` (default its first)."""
    chosen = family(name)
    return ZooPolicy(name, chosen.seeds[0] if seed is None else seed, trust)


def index() -> str:
    """The index of the shipped families (``marine_formation/zoo/README.md``)."""
    lines = ["# Shipped policies", "",
             "Generated by `python -m marine_formation.zoo > marine_formation/zoo/README.md` from each folder's "
             "metadata and `families.json`. Every family ships three or more training seeds (`NAME_sK`); "
             "`marine_formation.zoo.load(NAME, seed)` loads one, `marine-formation benchmark --controllers "
             "eso_dsc_robust,zoo:NAME` scores the family over its seeds (`export` families with "
             "`--trust-policy-files`). Scores on held-out seeds, and the story of each run: experiments/learning-log.md.", "",
             "| family | seeds | algorithm (library) | mode | trained on | budget per seed | claims (held out) |",
             "|---|---|---|---|---|---|---|"]
    for f in families().values():
        lines.append(f"| `{f.name}` | {', '.join(map(str, f.seeds))} | {f.algorithm} ({f.library}) | {f.mode} | "
                     f"`{f.scenario}` | {f.budget} | {f.claims} ({f.source}) |")
    lines += ["", "The command, wall time and selected checkpoint of every seed:", "",
              "| folder | command | wall time |", "|---|---|---|"]
    for f in families().values():
        for folder in f.folders:
            _, meta = _metadata(folder)
            wall = meta.get("process_wall_s") or meta.get("wall_s")
            lines.append(f"| `{folder.name}` | `{command(folder)}` | {'-' if wall is None else f'{wall / 60:.1f} min'} |")
    return "\n".join(lines) + "\n"


__all__ = ["POLICY_ROOT", "Family", "ZooPolicy", "expand", "families", "family", "index", "load", "names"]
