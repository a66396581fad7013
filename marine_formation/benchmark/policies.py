"""The benchmark's controllers: how a spec string becomes an env configuration and a policy.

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
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from .._checks import UsageError, path_flag, short
from ..control import CONTROLLERS

BUILTIN = tuple(CONTROLLERS)  # the registry's controllers, run inside the loop as the residual env's base
MPC = "mpc"
SB3_ALGOS = ("PPO", "SAC", "TD3", "A2C", "DDPG")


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


@dataclass(frozen=True, eq=False)
class ObservationNormalizer:
    """SB3 ``VecNormalize``'s observation transform from its saved statistics:
    ``clip((obs - mean) / sqrt(var + epsilon), -clip, clip)``, kept as JSON beside a model (no pickle)."""

    mean: np.ndarray
    var: np.ndarray
    epsilon: float = 1e-8
    clip: float = 10.0

    @classmethod
    def of(cls, vec_normalize) -> "ObservationNormalizer":
        rms = vec_normalize.obs_rms
        return cls(np.array(rms.mean, dtype=np.float64), np.array(rms.var, dtype=np.float64),
                   float(vec_normalize.epsilon), float(vec_normalize.clip_obs))

    @classmethod
    def from_json(cls, d: dict, obs_dim: int, where: str) -> "ObservationNormalizer":
        try:
            mean, var = np.asarray(d["mean"], dtype=np.float64), np.asarray(d["var"], dtype=np.float64)
            norm = cls(mean, var, float(d.get("epsilon", 1e-8)), float(d.get("clip", 10.0)))
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"{where}: observation_normalization needs 'mean' and 'var' lists ({exc})") from exc
        if mean.shape != (obs_dim,) or var.shape != (obs_dim,) or not (np.isfinite(mean).all() and (var >= 0).all()):
            raise ValueError(f"{where}: observation_normalization must hold {obs_dim} finite means and "
                             f"non-negative variances, got shapes {mean.shape} and {var.shape}")
        return norm

    def to_json(self) -> dict:
        return {"mean": self.mean.tolist(), "var": self.var.tolist(), "epsilon": self.epsilon, "clip": self.clip}

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        z = (np.asarray(obs, dtype=np.float64) - self.mean) / np.sqrt(self.var + self.epsilon)
        return np.clip(z, -self.clip, self.clip).astype(np.float32)


class PerVessel:
    """A per-vessel SB3 policy (trained on ``SharedPolicyVecEnv``) applied to every vessel of the centralised env
    (``n_vessels=1``: a policy of the whole observation), with the observation normalisation it trained under."""

    def __init__(self, model, n_vessels: int, normalizer: ObservationNormalizer | None = None):
        self.model, self.n_vessels, self.normalizer = model, n_vessels, normalizer

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation).reshape(self.n_vessels, -1)
        if self.normalizer is not None:
            obs = self.normalizer(obs)
        action, _ = self.model.predict(obs, deterministic=deterministic)
        return np.asarray(action, dtype=np.float32).reshape(-1), None


TRUST_FLAG = "--trust-policy-files"


def _read_box(entry: dict, key: str, where: Path):
    """A ``Box`` rebuilt from the readable fields SB3 writes beside a pickled space (dtype, shape, bounds)."""
    import gymnasium as gym

    try:
        if "Box" not in entry[":type:"]:
            raise ValueError(f"a {entry[':type:']}")
        shape = entry["_shape"]
        shape = tuple(json.loads(shape) if isinstance(shape, str) else shape)
        bounds = [np.array(entry[b].replace("[", " ").replace("]", " ").split() if isinstance(entry[b], str)
                           else entry[b], dtype=np.float64).reshape(-1) for b in ("low", "high")]
        if any(b.size != int(np.prod(shape)) for b in bounds):
            raise ValueError("bounds printed in summary")
        dtype = np.dtype(entry["dtype"])
        return gym.spaces.Box(bounds[0].reshape(shape).astype(dtype), bounds[1].reshape(shape).astype(dtype), shape,
                              dtype)
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"{where}: its {key} cannot be read without unpickling ({exc}); load it with "
                         f"{TRUST_FLAG} only if you trust the file") from exc


def _safe_objects(path: Path, algo) -> dict:
    """``custom_objects`` replacing every pickled entry of the zip's ``data`` with a value built here: the spaces
    from their readable fields, the algorithm's own MLP policy class, and None for the training state (schedules,
    buffers, last observations), which inference never reads."""
    import zipfile

    with zipfile.ZipFile(path) as z:
        data = json.loads(z.read("data"))
    pickled = {k for k, v in data.items() if isinstance(v, dict) and ":serialized:" in v}
    if "policy_kwargs" in pickled:
        raise ValueError(f"{path}: its policy_kwargs hold Python objects, which cannot be read without "
                         f"unpickling; load it with {TRUST_FLAG} only if you trust the file")
    policy = data.get("policy_class", {})
    if not str(policy.get("__module__", "")).startswith("stable_baselines3."):
        raise ValueError(f"{path}: its policy class is not one of Stable-Baselines3's")
    safe = dict.fromkeys(pickled)
    safe.update(policy_class=algo.policy_aliases["MlpPolicy"], lr_schedule=lambda _: 0.0,
                observation_space=_read_box(data["observation_space"], "observation_space", path),
                action_space=_read_box(data["action_space"], "action_space", path))
    for schedule in ("clip_range", "clip_range_vf"):
        if schedule in pickled:
            safe[schedule] = lambda _: 0.0
    if "learning_rate" in pickled:  # a schedule (a function) rather than a number
        safe["learning_rate"] = 0.0
    if "train_freq" in pickled:  # off-policy: the rollout rule is never used to predict
        safe["train_freq"] = 1
    if "buffer_size" in data:  # nor the replay buffer, which loading would allocate
        safe["buffer_size"] = 1
    return safe


def _load_sb3(path: Path, trust: bool = False):
    """The model in an SB3 zip. Untrusted (the default), nothing in the file is unpickled: SB3 keeps Python
    objects (classes, spaces, schedules) as cloudpickle in the zip's ``data``, which would run code on load, so
    each is replaced by a value built here, and the weights come from ``torch.load(weights_only=True)`` (SB3's
    own). ``trust=True``: SB3's plain ``load``, for custom policies in files you made or trust."""
    from .._optional import require

    sb3 = require("stable_baselines3", "rl", "scoring an SB3 model")
    errors = []
    for name in SB3_ALGOS:
        algo = getattr(sb3, name)
        try:
            objects = None if trust else _safe_objects(path, algo)
            return algo.load(str(path), device="cpu", custom_objects=objects)
        except ValueError as exc:
            if not trust and TRUST_FLAG in str(exc):
                raise
            errors.append(f"{name}: {exc}")
        except Exception as exc:  # noqa: BLE001 - the zip names its class only through a failed load
            errors.append(f"{name}: {type(exc).__name__}")
    raise ValueError(f"{path} is not a Stable-Baselines3 model of {list(SB3_ALGOS)} ({'; '.join(errors)[:500]})")


def _sb3_spec(spec: str, trust: bool) -> ControllerSpec:
    path = Path(spec[4:])
    if not path.exists():
        raise ValueError(f"controller {spec!r}: no file {path}")
    sidecar = path.with_suffix(".json")
    env = {"action_mode": "residual", "base_controller": "eso_dsc"}
    meta = _read_json(sidecar) if sidecar.exists() else {}
    env = dict(meta.get("env", env))
    model = _load_sb3(path, trust)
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
    meta = _read_json(sidecar)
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

    def build(gym_env):
        from ..imitation import load_policy

        cfg = gym_env.unwrapped.config.resolved
        if gym_env.observation_space.shape[0] != cfg.n_vessels * int(meta["obs_dim"]):
            raise ValueError(f"{path}: the policy observes {meta['obs_dim']} per vessel, the env with options {env} "
                             f"gives {gym_env.observation_space.shape[0] // cfg.n_vessels}")
        return load_policy(path, cfg.n_vessels)

    name = path.parent.name if path.stem == "policy" and path.parent.name else path.stem
    return ControllerSpec(name, env, build)


def export_policies(out: Path, policies: dict, agents: dict[str, str], env_options: dict, obs_dim: int,
                    **meta) -> Path:
    """Write ``export:DIR``: each ``torch.nn.Module`` of ``policies`` (policy id -> module mapping
    ``(batch, obs_dim)`` observations to ``(batch, 3)`` actions) through ``torch.export`` with a dynamic
    batch, and ``policy.json`` (``env_options``, ``obs_dim``, ``agents``: agent -> policy id's file, ``meta``)."""
    import torch

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    example = (torch.zeros((2, obs_dim), dtype=torch.float32),)
    files = {}
    for pid, module in policies.items():
        program = torch.export.export(module.eval(), example, dynamic_shapes=({0: torch.export.Dim("batch")},))
        torch.export.save(program, str(out / f"{pid}.pt2"))
        files[pid] = f"{pid}.pt2"
    body = {"env": dict(env_options), "obs_dim": int(obs_dim), "act_dim": 3,
            "agents": {agent: files[pid] for agent, pid in agents.items()}, **meta}
    (out / "policy.json").write_text(json.dumps(body, indent=2) + "\n")
    return out


class ExportedPolicies:
    """Per-vessel exported policies (``export:DIR``) applied to the centralised env's observation."""

    def __init__(self, modules: list, obs_dim: int):
        self.modules, self.obs_dim = modules, obs_dim

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        import torch

        obs = torch.as_tensor(np.asarray(observation, dtype=np.float32).reshape(len(self.modules), self.obs_dim))
        with torch.no_grad():
            actions = [module(obs[i : i + 1])[0] for i, module in enumerate(self.modules)]
        return torch.stack(actions).numpy().astype(np.float32).reshape(-1), None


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
    meta = _read_json(meta_path)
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

    def build(gym_env):
        from .._optional import require

        torch = require("torch", "rl", "scoring an exported policy")
        n_vessels = gym_env.unwrapped.config.n_vessels
        agents = [f"vessel_{i}" for i in range(n_vessels)]  # the parallel env's agent names
        missing = [a for a in agents if a not in meta["agents"]]
        if missing or gym_env.observation_space.shape[0] != n_vessels * int(meta["obs_dim"]):
            raise ValueError(f"{folder}: the policies cover {sorted(meta['agents'])} observing {meta['obs_dim']} "
                             f"each; the env with options {env} has {agents} observing "
                             f"{gym_env.observation_space.shape[0] // n_vessels} each")
        loaded = {f: torch.export.load(str(folder / f)).module() for f in set(meta["agents"].values())}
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


def _read_json(path: Path) -> dict:
    try:
        body = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: not a readable JSON file ({exc})") from exc
    if not isinstance(body, dict):
        raise ValueError(f"{path}: must hold a JSON object, got {type(body).__name__}")
    return body


def expand(spec: str) -> list[str]:
    """A file spec with a glob (``sb3:runs/generalist_s*/best_model.zip``) as one spec per match, sorted; any
    other spec as itself. A glob that matches nothing is an error."""
    kind, sep, path = spec.partition(":")
    if not sep or kind not in FILE_KINDS or not any(c in path for c in "*?["):
        return [spec]
    import glob

    matches = sorted(glob.glob(path))
    if not matches:
        raise ValueError(f"{spec!r} matches no file")
    return [f"{kind}:{m}" for m in matches]


def resolve(spec: str, trust: bool = False) -> ControllerSpec:
    """The :class:`ControllerSpec` of a spec string (see the module doc); a clear error for a bad one.
    ``trust``: the user trusts the policy files (SB3 zips with custom objects, ``export:`` programs), which
    can run code when loaded."""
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
