"""Controller specs: how a spec string becomes an env configuration and a policy (the benchmark's ``--controllers``,
``marine-formation dataset``, any script).

| spec | what runs |
|---|---|
| ``eso_dsc``, ``eso_dsc_robust``, ``dsc_no_eso``, ``pd`` | a built-in controller, inside the loop at the controller's rate, through the residual env with the zero action (``a = 0`` is exactly the base controller, tested) |
| ``mpc`` | :class:`~marine_formation.control.mpc.FormationMPC` (the ``mpc`` extra) through ``predict`` on the measurement, in force mode; it knows the thrusters' limits, rate and lag, and is built from the controller's model (``expert_model``) |
| ``sb3:PATH.zip`` | a Stable-Baselines3 model (PPO, SAC, TD3, A2C or DDPG, found by loading); the env options it was trained with are read from ``PATH.json`` (``{"env": {...}}``, as ``baselines/train.py`` writes) or default to residual over ``eso_dsc``; a per-vessel policy (``SharedPolicyVecEnv``) is applied to every vessel; ``observation_normalization`` in the sidecar (``VecNormalize``'s statistics, :class:`ObservationNormalizer`) is applied to its observations |
| ``torch:PATH.pt`` | a per-vessel torch MLP policy on a history of observations (:class:`~marine_formation.imitation.HistoryPolicy`, as ``baselines/behaviour_cloning.py`` and ``baselines/dagger.py`` save it); ``PATH.json`` holds ``env``, ``history``, ``obs_dim``, ``hidden`` |
| ``export:DIR`` | a policy exported by :func:`export_policies` (``baselines/rllib_ppo.py``, ``baselines/torchrl_ppo.py``): ``torch.export`` programs (one shared or one per vessel) mapping vessel observations ``(batch, obs_dim)`` to actions ``(batch, 3)``, run with torch alone (no Ray, no TorchRL); ``DIR/policy.json`` holds ``env``, ``obs_dim`` and ``agents`` (agent -> program file) |
| ``module:callable`` | ``callable(env)`` returns a policy with SB3's ``predict``; the callable's attribute ``env_options`` (a dict, optional) configures the env before it is built |

Env options may include ``"observation": "measurement"`` (the harness wraps the env in
``MeasurementObservation``). Every controller meets the same scenario, seed, decision rate and
episode length; only the options above differ.
"""

from __future__ import annotations

import importlib
import importlib.util
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from .._checks import UsageError, path_flag, short
from ..control import CONTROLLERS
from .formats import ExportedPolicies, ObservationNormalizer, read_json
from .sb3 import TRUST_FLAG, PerVessel, load_sb3

BUILTIN = CONTROLLERS  # the registry itself (a live view: a controller registered later is a built-in too)
MPC = "mpc"


@dataclass(frozen=True)
class ControllerSpec:
    """A resolved controller: its name in the results, its env options and how to build its policy."""

    name: str
    env_options: dict = field(default_factory=dict)
    build: Callable | None = None  # build(env) -> policy with predict; None: the zero action


class ZeroAction:
    """The residual env's ``a = 0``: the base controller alone."""

    def __init__(self, env):
        self.shape = env.action_space.shape

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return np.zeros(self.shape, dtype=np.float32), None


def _sb3_spec(spec: str, trust: bool) -> ControllerSpec:
    path = Path(spec[4:])
    if not path.exists():
        raise ValueError(f"controller {spec!r}: no file {path}")
    sidecar = path.with_suffix(".json")
    env = {"action_mode": "residual", "base_controller": "eso_dsc"}
    meta = read_json(sidecar) if sidecar.exists() else {}
    env = dict(meta.get("env", env))
    model = load_sb3(path, trust)
    normalizer = None
    if meta.get("observation_normalization") is not None:
        normalizer = ObservationNormalizer.from_json(meta["observation_normalization"],
                                                     model.observation_space.shape[0], str(sidecar))

    def build(gym_env):
        n_vessels = gym_env.unwrapped.config.n_vessels
        per_vessel = model.observation_space.shape[0] * n_vessels == gym_env.observation_space.shape[0]
        if not per_vessel and model.observation_space.shape != gym_env.observation_space.shape:
            raise ValueError(f"{path}: the model observes {model.observation_space.shape}, the env with options "
                             f"{env} gives {gym_env.observation_space.shape}; put its env options in {sidecar}")
        return PerVessel(model, n_vessels if per_vessel else 1, normalizer)

    # a run folder's checkpoint is named after the folder (runs/ppo_hard/best_model.zip -> ppo_hard)
    name = path.parent.name if path.stem in ("model", "best_model") and path.parent.name else path.stem
    return ControllerSpec(name, env, build)


#: the largest shapes a ``torch:`` sidecar may declare, checked before anything is allocated (``hidden=10**9``
#: would ask for a 72 GB layer): far above what ``baselines/behaviour_cloning.py`` trains (its default hidden 256)
TORCH_SHAPE_BOUNDS = {"history": 1024, "obs_dim": 10_000, "hidden": 8192}
TORCH_MAX_WEIGHTS = 10**8  # of the first layer: 400 MB of float32


def _torch_spec(spec: str) -> ControllerSpec:
    path = Path(spec[6:])
    sidecar = path.with_suffix(".json")
    if not path.exists() or not sidecar.exists():
        raise ValueError(f"controller {spec!r}: needs {path} and its sidecar {sidecar}")
    meta = read_json(sidecar)
    for key, top in TORCH_SHAPE_BOUNDS.items():
        value = meta.get(key)
        if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= top:
            raise ValueError(f"{sidecar}: {key!r} must be an integer from 1 to {top} (the policy's shape), got "
                             f"{short(value)}")
    first_layer = meta["history"] * meta["obs_dim"] * meta["hidden"]
    if first_layer > TORCH_MAX_WEIGHTS:
        raise ValueError(f"{sidecar}: history x obs_dim x hidden = {first_layer:.3g} weights in the first layer; at "
                         f"most {TORCH_MAX_WEIGHTS:.0e} are allowed")
    env = dict(meta.get("env", {"action_mode": "force"}))

    loaded = {}  # the network, read from the file once (each build gets a policy of its own frames)

    def build(gym_env):
        from ..imitation import HistoryPolicy, load_policy

        cfg = gym_env.unwrapped.config.resolved
        if gym_env.observation_space.shape[0] != cfg.n_vessels * int(meta["obs_dim"]):
            raise ValueError(f"{path}: the policy observes {meta['obs_dim']} per vessel, the env with options {env} "
                             f"gives {gym_env.observation_space.shape[0] // cfg.n_vessels}")
        if "network" not in loaded:
            loaded["network"] = load_policy(path, cfg.n_vessels).network
        return HistoryPolicy(loaded["network"], cfg.n_vessels, int(meta["obs_dim"]), int(meta["history"]))

    name = path.parent.name if path.stem == "policy" and path.parent.name else path.stem
    return ControllerSpec(name, env, build)


def _export_spec(spec: str, trust: bool) -> ControllerSpec:
    folder = Path(spec[7:])
    meta_path = folder / "policy.json"
    if not meta_path.exists():
        raise ValueError(f"controller {spec!r}: no {meta_path} (baselines/rllib_ppo.py and torchrl_ppo.py write it "
                         "under OUT/export)")
    if not trust:
        raise ValueError(f"controller {spec!r}: torch.export programs carry weights and constants that torch "
                         f"unpickles when it loads them, so code in the file would run; pass {TRUST_FLAG} "
                         "(BenchmarkConfig(trust_policy_files=True)) for exports you made or trust")
    meta = read_json(meta_path)
    if not isinstance(meta.get("agents"), dict) or not meta["agents"]:
        raise ValueError(f"{meta_path}: 'agents' must map agent names to program files")
    root = folder.resolve()
    for agent, program in meta["agents"].items():
        target = (folder / str(program)).resolve()
        if not isinstance(program, str) or target.parent != root or not target.is_file():
            raise ValueError(f"{meta_path}: agent {agent!r}'s program {program!r} must be a file directly inside "
                             f"{folder}")
    env = dict(meta.get("env", {}))
    env.pop("max_episode_steps", None)  # the benchmark sets the episode length
    loaded = {}

    def build(gym_env):
        from ..extras import require

        torch = require("torch", "rl", "scoring an exported policy")
        n_vessels = gym_env.unwrapped.config.n_vessels
        agents = [f"vessel_{i}" for i in range(n_vessels)]  # the parallel env's agent names
        missing = [a for a in agents if a not in meta["agents"]]
        if missing or gym_env.observation_space.shape[0] != n_vessels * int(meta["obs_dim"]):
            raise ValueError(f"{folder}: the policies cover {sorted(meta['agents'])} observing {meta['obs_dim']} "
                             f"each; the env with options {env} has {agents} observing "
                             f"{gym_env.observation_space.shape[0] // n_vessels} each")
        if not loaded:  # each program read from its file once
            loaded.update({f: torch.export.load(str(folder / f)).module() for f in set(meta["agents"].values())})
        return ExportedPolicies([loaded[meta["agents"][a]] for a in agents], int(meta["obs_dim"]))

    # a run's final export and its validation-selected one (torchrl_ppo.py's best/) are named after the run
    name = folder.parent.name if folder.name in ("export", "best") and folder.parent.name else folder.name
    return ControllerSpec(name, env, build)


def _module_spec(spec: str) -> ControllerSpec:
    module, _, name = spec.partition(":")
    try:
        factory = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as exc:
        raise ValueError(f"controller {short(spec)}: cannot import {short(name)} from {short(module)} "
                         f"({type(exc).__name__}: {short(str(exc), 200)})") from None
    if not callable(factory):
        raise ValueError(f"controller {spec!r}: {name!r} of {module!r} is a {type(factory).__name__}, not a callable "
                         "factory(env) -> policy")
    options = getattr(factory, "env_options", {})
    if not isinstance(options, dict):
        raise ValueError(f"controller {spec!r}: its env_options must be a dict, got {options!r}")
    options = dict(options)
    return ControllerSpec(spec, options, factory)


def _mpc_build(env):
    from ..control.mpc import FormationMPC

    cfg = env.unwrapped.config.resolved
    return FormationMPC(cfg.expert_model, cfg.mission, action_scale=cfg.action_scale, thrust_limit=cfg.thrust_limit,
                        thrust_rate_limit=cfg.thrust_rate_limit, thrust_time_constant=cfg.thrust_time_constant)


def expand(spec: str) -> list[str]:
    """A file spec with a glob (``sb3:runs/generalist_s*/best_model.zip``) as one spec per match, sorted; any
    other spec as itself (``zoo:NAME`` is the zoo's: :func:`marine_formation.zoo.expand`). A glob that matches
    nothing is an error."""
    kind, sep, path = spec.partition(":")
    if not sep or kind not in FILE_KINDS or not any(c in path for c in "*?["):
        return [spec]
    import glob

    matches = sorted(glob.glob(path))
    if not matches:
        raise ValueError(f"{spec!r} matches no file")
    return [f"{kind}:{m}" for m in matches]


#: the specs resolved in this process, each with the stamps (size, modification time) of the files it read: a policy
#: file is read once per process however many cells play it, and again only if it changed
_RESOLVED: dict[tuple, ControllerSpec] = {}


def resolve(spec: str, trust: bool = False) -> ControllerSpec:
    """The :class:`ControllerSpec` of a spec string (see the module doc); a clear error for a bad one.
    ``trust``: the user trusts the policy files (SB3 zips with custom objects, ``export:`` programs), which
    can run code when loaded. Resolved once per process (the files' stamps are part of the key)."""
    if not (isinstance(spec, str) and spec.partition(":")[0] in FILE_KINDS):
        return _resolve(spec, trust)  # built-ins cost nothing; a module's import is cached by Python
    key = (spec, bool(trust), _stamps(spec))
    if key not in _RESOLVED:
        _RESOLVED[key] = _resolve(spec, trust)
    return _RESOLVED[key]


def _stamps(spec) -> tuple:
    """``(path, size, mtime_ns)`` of every file a file spec reads (empty where none exists)."""
    kind, _, path = spec.partition(":")
    target = Path(path)
    try:
        files = ([target, target.with_suffix(".json")] if kind in ("sb3", "torch") else
                 sorted(target.glob("*")) if target.is_dir() else [])
        return tuple((str(f), f.stat().st_size, f.stat().st_mtime_ns) for f in files if f.is_file())
    except (OSError, ValueError):  # a name the system refuses: _resolve says so
        return ()


def _resolve(spec: str, trust: bool) -> ControllerSpec:
    if not isinstance(spec, str) or not spec:
        raise ValueError(f"a controller spec must be a non-empty string, got {spec!r}")
    if spec in BUILTIN:
        return ControllerSpec(spec, {"action_mode": "residual", "base_controller": spec}, None)
    if spec == MPC:
        return ControllerSpec(MPC, {"action_mode": "force", "observation": "measurement"}, _mpc_build)
    kind, _, path = spec.partition(":")
    if kind in FILE_KINDS:
        try:
            path_flag(f"controller {kind}:", path)
        except UsageError as exc:
            raise ValueError(str(exc)) from None
    if kind == "sb3":
        return _sb3_spec(spec, trust)
    if kind == "torch":
        return _torch_spec(spec)
    if kind == "export":
        return _export_spec(spec, trust)
    if ":" in spec:
        return _module_spec(spec)
    raise ValueError(f"unknown controller {short(spec)}; use one of {list(BUILTIN) + [MPC]}, 'sb3:PATH.zip', "
                     "'torch:PATH.pt', 'export:DIR' or 'module:callable'")


FILE_KINDS = ("sb3", "torch", "export")  # the specs that name a file or folder


def mpc_available() -> bool:
    return importlib.util.find_spec("casadi") is not None
