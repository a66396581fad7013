"""Running the benchmark: scenario x seed cells, each played by every controller, serially, on worker
processes or as Ray tasks, with the same results whichever way.

A cell builds, for each controller, the env of its scenario with the controller's options, resets it
with the cell's seed (so every controller starts from the same poses under the same loads: paired), and
plays one episode. A record holds the scenario, its version, the controller, the seed, the return,
``terminated`` and every episode metric of the env (:data:`marine_formation.metrics.EPISODE_METRICS`).
"""

from __future__ import annotations

import binascii
import json
import math
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path

import gymnasium as gym
import numpy as np

from .. import _checks
from ..envs.config import FormationConfig
from ..evaluation import play
from ..hazards.world import HAZARD_METRICS
from ..metrics import EPISODE_METRICS
from ..defaults import DECISION_DT, ENV_ID, EPISODE_SECONDS
from ..params import get_vessel_model
from ..scenarios import ScenarioMixture, get_scenario, scenario_names
from ..policies import BUILTIN, MPC, ZeroAction, mpc_available, resolve
from .schema import check_journal_entry
from .series import Recorder, decode, encode

#: Held-out seeds: no training script of this project draws seeds from here on (baselines/ uses 0-9999).
SEED_START = 10_000
MAX_SEEDS = 100_000  # seeds per scenario: the cells are listed before the run (10**9 would hold 10**9 tuples)
METRICS = tuple(EPISODE_METRICS) + ("settled",)
RECORD_FIELDS = ("scenario", "scenario_version", "controller", "seed", "return", "terminated") + METRICS + (
    "solver_failures",)
#: The safety metrics of a hazard scenario's records (:data:`marine_formation.hazards.HAZARD_METRICS`; NaN where an
#: episode had nothing to measure): a record of a hazard-free scenario has none of them.
HAZARD_FIELDS = tuple(HAZARD_METRICS)


@dataclass(frozen=True)
class BenchmarkConfig:
    """What to run: ``scenarios`` x ``seeds`` cells for every controller spec, ``seconds``-long episodes at
    ``decision_dt``; ``env_options``: options every controller's env gets (e.g. ``{"n_vessels": 1, "model":
    "cybership2"}`` for single-vessel tracking), which no controller's own options may contradict."""

    scenarios: tuple[str, ...]
    controllers: tuple[str, ...]
    seeds: int = 10
    seed_start: int = SEED_START
    seconds: float = EPISODE_SECONDS
    decision_dt: float = DECISION_DT
    env_options: dict = field(default_factory=dict)
    trust_policy_files: bool = False  # load policy files that can run code (policies.TRUST_FLAG)
    series: bool = False  # keep every episode's per-step series (series.SERIES) for the figures over time

    def __post_init__(self):
        for name in self.scenarios:
            get_scenario(name)
        repeated = sorted({s for s in self.scenarios if self.scenarios.count(s) > 1})
        if repeated:
            raise ValueError(f"scenarios {repeated} are listed more than once")
        if not isinstance(self.env_options, dict):
            raise ValueError(f"env_options must be a dict of env options, got {self.env_options!r}")
        owned = sorted({"scenario", "decision_dt", "max_episode_steps", "action_mode"} & set(self.env_options))
        if owned:
            raise ValueError(f"env_options cannot set {owned}: the benchmark and each controller set them")
        names, specs = [], []
        for spec in self.controllers:
            c = resolve(spec, self.trust_policy_files)  # a bad spec fails here, before any cell runs
            specs.append(c)
            clash = {k: (v, c.env_options[k]) for k, v in self.env_options.items()
                     if k in c.env_options and c.env_options[k] != v}
            if clash:
                raise ValueError(f"controller {spec!r} was made for env options {clash} (benchmark's, its own): "
                                 "every controller must meet the same env")
            names.append(c.name)
        shared = {n: [s for s, m in zip(self.controllers, names) if m == n] for n in names if names.count(n) > 1}
        if shared:
            raise ValueError(f"controllers must have distinct names in the results; {shared} share them (a spec "
                             "listed twice, or checkpoints named after the same run folder: copy one elsewhere)")
        object.__setattr__(self, "seeds", _checks.integer("seeds", self.seeds, 1, MAX_SEEDS))
        object.__setattr__(self, "seed_start", _checks.integer("seed_start", self.seed_start, 0,
                                                               _checks.MAX_SEED + 1 - self.seeds))
        for name in ("seconds", "decision_dt"):
            object.__setattr__(self, name, _checks.positive(name, getattr(self, name)))
        if self.seconds < self.decision_dt:
            raise ValueError(f"seconds ({self.seconds!r}) must be at least decision_dt ({self.decision_dt!r}) > 0")
        for scenario in self.scenarios:  # every env a cell will build, built once as a config (a millisecond each)
            for spec, c in zip(self.controllers, specs):
                try:
                    FormationConfig.build(**env_kwargs(scenario, c.env_options, self)[0])
                except ValueError as exc:
                    raise ValueError(f"scenario {scenario!r} with controller {spec!r}: {exc}") from None
        object.__setattr__(self, "names", tuple(names))  # derived: each controller's name in the results

    @property
    def steps(self) -> int:
        return int(round(self.seconds / self.decision_dt))

    def cells(self) -> list[tuple[str, int]]:
        return [(s, self.seed_start + k) for s in self.scenarios for k in range(self.seeds)]

    def fingerprint(self) -> dict:
        """What the cells' results depend on (a journal resumes only a run with the same fingerprint)."""
        from .. import __version__

        return {**asdict(self), "scenarios": list(self.scenarios), "controllers": list(self.controllers),
                "package_version": __version__}


def default_controllers() -> tuple[str, ...]:
    """Every built-in controller; ``mpc`` where CasADi (the ``mpc`` extra) is installed."""
    return tuple(BUILTIN) + ((MPC,) if mpc_available() else ())


def default_config(**changes) -> BenchmarkConfig:
    return BenchmarkConfig(**{"scenarios": tuple(scenario_names("formation")), "controllers": default_controllers(), **changes})


def check_controllers(config: BenchmarkConfig) -> None:
    """Build every controller on the first scenario's env and ask it for one action, before any episode runs: a
    policy that cannot be built (an unreadable file, a factory that raises), has no ``predict``, raises in it, or
    returns an action of the wrong shape, not of real numbers (booleans and complex numbers are not actions) or
    not finite is a ``ValueError`` naming the spec."""
    scenario = config.scenarios[0]
    for spec in config.controllers:
        c = resolve(spec, config.trust_policy_files)
        env = make_env(scenario, c.env_options, config)
        try:
            try:
                policy = ZeroAction(env) if c.build is None else c.build(env)
            except Exception as exc:  # noqa: BLE001 - a user's file or factory: any failure is theirs to fix
                raise ValueError(f"controller {spec!r} could not be built: {_failure(exc)}") from None
            if not callable(getattr(policy, "predict", None)):
                raise ValueError(f"controller {spec!r} built {type(policy).__name__}, which has no predict(obs) "
                                 "(SB3's protocol: predict(observation, deterministic=True) -> (action, state))")
            obs, _ = env.reset(seed=config.seed_start)
            try:
                out = policy.predict(obs, deterministic=True)
            except Exception as exc:  # noqa: BLE001
                raise ValueError(f"controller {spec!r}: predict raised {_failure(exc)}") from None
            action = out[0] if isinstance(out, tuple) and len(out) == 2 else None
            try:
                action = None if action is None else _checks.real_array("action", action)
            except ValueError:
                action = None
            if action is None or action.shape != env.action_space.shape or not np.isfinite(action).all():
                raise ValueError(f"controller {spec!r}: predict must return (action, state) with a finite action of "
                                 f"real numbers of shape {env.action_space.shape}, got {type(out).__name__} "
                                 f"{_checks.short(out, 120)}")
        finally:
            env.close()


def _failure(exc: BaseException) -> str:
    """An exception as one short line: its type and the first line of its message."""
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0][:200]}" if text else type(exc).__name__


def env_kwargs(scenario: str, options: dict, config: BenchmarkConfig) -> tuple[dict, bool]:
    """``(options of gymnasium.make, wrap in MeasurementObservation)`` of ``scenario``'s env with the benchmark's
    and a controller's ``options``."""
    options = {**config.env_options, **options}
    measurement = options.pop("observation", None) == "measurement"
    trained_on = options.pop("scenario", None)  # a policy's saved options name what it trained on; the cell's wins
    if options.get("observe_scenario"):  # ... but a policy that reads its scenario's index keeps the index
        scenario = ScenarioMixture.parse(trained_on).only(scenario).spec
    trained_dt = options.pop("decision_dt", config.decision_dt)
    if abs(trained_dt - config.decision_dt) > 1e-12:
        raise ValueError(f"the policy acts every {trained_dt:g} s, the benchmark every {config.decision_dt:g} s: run "
                         f"it with --decision-dt {trained_dt:g}")
    # the benchmark's seconds are full-scale seconds: on a model ship, its decision step is Froude-scaled too
    scale = 1.0 / math.sqrt(get_vessel_model(options.get("model", "northern_clipper")).froude_scale)
    return {"scenario": scenario, "decision_dt": config.decision_dt * scale, "max_episode_steps": config.steps,
            **options}, measurement


def make_env(scenario: str, options: dict, config: BenchmarkConfig):
    """The centralised Gymnasium env of ``scenario`` with the benchmark's and a controller's ``options``."""
    from ..envs import MeasurementObservation

    kwargs, measurement = env_kwargs(scenario, options, config)
    env = gym.make(ENV_ID, **kwargs)
    return MeasurementObservation(env) if measurement else env


def _one_thread_per_worker() -> None:
    """A worker's policies infer on one intra-op thread: the workers already fill the cores, and oversubscribed
    OpenMP threads spin (measured: a cell of three SB3 policies took 2x the wall time with torch's default
    threads beside training runs)."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    os.environ.setdefault("MKL_NUM_THREADS", "1")
    if "torch" in sys.modules:  # imported already (by the modules the worker unpickled): set it directly
        sys.modules["torch"].set_num_threads(1)


def run_cell(cell: tuple[str, int], config: BenchmarkConfig) -> dict:
    """Every controller on one ``(scenario, seed)``: ``{"records": [...], "series": {controller: {name: array}}
    (with ``config.series``), "tracks": {controller: track} (first seed), "scenes": {controller: scene} (first seed
    of a hazard scenario), "solve_times": {controller: [s, ...]}, "wall_s": {controller: s}}`` (times are not part of a record; :mod:`.series` for the arrays)."""
    scenario, seed = cell
    keep = seed == config.seed_start
    out = {"records": [], "series": {}, "tracks": {}, "scenes": {}, "solve_times": {}, "wall_s": {}}
    version = get_scenario(scenario).version
    for spec in config.controllers:
        c = resolve(spec, config.trust_policy_files)
        env = make_env(scenario, c.env_options, config)
        policy = ZeroAction(env) if c.build is None else c.build(env)
        recorder = Recorder(env, config.series, keep) if (config.series or keep) else None
        resolved = env.unwrapped.task.resolved  # the settled window in the benchmark's (full-scale) seconds
        out["settle_after"] = resolved.settle_after * config.decision_dt / resolved.decision_dt
        start = time.perf_counter()
        episode = play(env, policy, seed, recorder)
        info = episode.info
        record = {"scenario": scenario, "scenario_version": version, "controller": c.name, "seed": int(seed),
                  "return": episode.total, "terminated": episode.terminated,
                  # solves that did not converge (an optimising controller's; 0 for the others)
                  "solver_failures": int(getattr(policy, "solver_failures", 0))}
        out["wall_s"][c.name] = time.perf_counter() - start
        record.update({k: float(info[k]) if k in info else float("nan") for k in METRICS})
        if not env.unwrapped.task.hazards.empty:
            record.update({k: float(info[k]) if k in info else float("nan") for k in HAZARD_FIELDS})
        out["records"].append(record)
        if recorder is not None:
            series, track = recorder.result()
            if series is not None:
                out["series"][c.name] = series
            if track is not None:
                out["tracks"][c.name] = track
            scene = recorder.scene()
            if scene is not None:
                out["scenes"][c.name] = scene
        if hasattr(policy, "solve_times"):
            out["solve_times"][c.name] = list(policy.solve_times)
        env.close()
    return out


def _progress(total: int, quiet: bool):
    try:
        from tqdm import tqdm

        return tqdm(total=total, desc="benchmark cells", disable=quiet, file=sys.stderr)
    except ImportError:  # a counter on stderr
        class Counter:
            n = 0

            def update(self, k=1):
                self.n += k
                if not quiet:
                    print(f"\rbenchmark cells {self.n}/{total}", end="", file=sys.stderr, flush=True)

            def close(self):
                if not quiet:
                    print(file=sys.stderr)

        return Counter()


class Journal:
    """``results.jsonl``: the run's fingerprint, then one line per finished cell, flushed to disk as the cell
    finishes, so that an interrupted or failed run keeps what it finished and ``--resume`` continues it."""

    def __init__(self, path: Path, config: BenchmarkConfig, resume: bool):
        self.path, self.config = Path(path), config
        self.fingerprint = json.loads(json.dumps(config.fingerprint()))
        self.done: dict[tuple[str, int], dict] = {}
        if resume and self.path.exists():
            self.done = self._read()
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            with open(self.path, "w") as f:
                f.write(json.dumps({"fingerprint": self.fingerprint}) + "\n")

    def _read(self) -> dict:
        lines = self.path.read_text().splitlines()
        try:
            head = json.loads(lines[0])["fingerprint"] if lines else None
        except (json.JSONDecodeError, KeyError, TypeError):
            head = None
        if head != self.fingerprint:
            diff = sorted(k for k, v in self.fingerprint.items() if not isinstance(head, dict) or head.get(k) != v)
            raise ValueError(f"--resume: {self.path} was written by a run with other settings ({', '.join(diff)} "
                             "differ); run without --resume to start afresh, or with that run's settings")
        done = {}
        config = self.config
        cells = set(config.cells())
        for number, line in enumerate(lines[1:], start=2):
            try:
                entry = json.loads(line)
            except json.JSONDecodeError:
                if number == len(lines):  # the line being written when the run stopped: dropped, so that the
                    self.path.write_text("\n".join(lines[:-1]) + "\n")  # next line does not append to it
                    continue
                raise ValueError(f"--resume: {self.path} line {number} is not JSON: the journal was edited or "
                                 "damaged; run without --resume to start afresh") from None
            where = f"--resume: {self.path} line {number}"
            check_journal_entry(entry, where, cells, set(config.names), RECORD_FIELDS)
            res = entry["result"]
            try:
                res["tracks"] = {k: decode(v["data"], v["shape"]).astype(np.float32) for k, v in res["tracks"].items()}
                res["series"] = {k: {n: decode(x).astype(np.float32) for n, x in v.items()}
                                 for k, v in res["series"].items()}
            except (KeyError, TypeError, ValueError, binascii.Error) as exc:
                raise ValueError(f"{where}: its tracks or series cannot be decoded ({type(exc).__name__})") from None
            done[(entry["cell"][0], int(entry["cell"][1]))] = res
        return done

    def add(self, cell: tuple[str, int], result: dict) -> None:
        body = {**result, "tracks": {k: {"shape": list(v.shape), "data": encode(v)} for k, v in result["tracks"].items()},
                "series": {k: {n: encode(x) for n, x in v.items()} for k, v in result["series"].items()}}
        with open(self.path, "a") as f:
            f.write(json.dumps({"cell": list(cell), "result": body}) + "\n")
            f.flush()
            os.fsync(f.fileno())


def run(config: BenchmarkConfig, workers: int = 1, ray_address: str | None = None, use_ray: bool = False,
        quiet: bool = False, journal: Path | None = None, resume: bool = False) -> dict:
    """All cells of ``config``; results are sorted by (scenario, controller, seed), so they are the same
    whether the cells ran serially, on ``workers`` processes or as Ray tasks (to the last bit, except that a
    process which has just compiled the kernels can differ from one that loads them from numba's cache in
    the last bit of a float; tested to 1e-12). ``journal``: a :class:`Journal` (or its file) written as cells
    finish; with ``resume``, the cells it holds are not run again."""
    cells = config.cells()
    log = journal if isinstance(journal, Journal) or journal is None else Journal(journal, config, resume)
    done = dict(log.done) if log is not None else {}
    todo = [cell for cell in cells if cell not in done]
    bar = _progress(len(cells), quiet)
    bar.update(len(cells) - len(todo))
    start = time.perf_counter()

    def finished(cell, result):
        done[cell] = result
        if log is not None:
            log.add(cell, result)
        bar.update(1)

    try:
        if use_ray:
            _run_ray(todo, config, ray_address, finished)
        elif workers > 1 and todo:
            # spawned, not forked: a forked child of a process that has used torch (an sb3: spec is loaded to
            # check it) deadlocks in torch's thread pool on its first inference
            context = multiprocessing.get_context("spawn")
            with ProcessPoolExecutor(max_workers=int(workers), mp_context=context,
                                     initializer=_one_thread_per_worker) as pool:
                for cell, r in zip(todo, pool.map(run_cell, todo, [config] * len(todo))):
                    finished(cell, r)
        else:
            for cell in todo:
                finished(cell, run_cell(cell, config))
    finally:
        bar.close()
    results = [done[cell] for cell in cells]
    order = {name: k for k, name in enumerate(config.names)}
    records = sorted((r for res in results for r in res["records"]),
                     key=lambda r: (config.scenarios.index(r["scenario"]), order[r["controller"]], r["seed"]))
    tracks = {cell[0]: res["tracks"] for cell, res in zip(cells, results) if res["tracks"]}
    scenes = {cell[0]: res["scenes"] for cell, res in zip(cells, results) if res.get("scenes")}
    series = {(cell[0], name, cell[1]): values for cell, res in zip(cells, results)
              for name, values in res["series"].items()}
    solve_times: dict[str, list[float]] = {}
    controller_wall: dict[str, float] = {}
    for res in results:
        for name, times in res["solve_times"].items():
            solve_times.setdefault(name, []).extend(times)
        for name, seconds in res["wall_s"].items():
            controller_wall[name] = controller_wall.get(name, 0.0) + seconds
    meta = {"dt": config.decision_dt, "settle_after": results[0].get("settle_after") if results else None}
    return {"records": records, "series": series, "tracks": tracks, "scenes": scenes, "meta": meta,
            "solve_times": solve_times,
            "controller_wall_s": controller_wall, "wall_s": time.perf_counter() - start}


def _run_ray(cells, config, address, finished) -> None:
    from ..extras import require

    ray = require("ray", "ray", "the benchmark's --ray mode")
    if not ray.is_initialized():
        ray.init(address=address or None, include_dashboard=False, log_to_driver=False)
    task = ray.remote(run_cell)
    pending = [task.remote(cell, config) for cell in cells]
    for cell, ref in zip(cells, pending):  # in submission order: the same order as serially
        finished(cell, ray.get(ref))
