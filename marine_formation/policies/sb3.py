"""Stable-Baselines3 models loaded safely (nothing unpickled from an untrusted zip), and applied per vessel."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .formats import ObservationNormalizer

SB3_ALGOS = ("PPO", "SAC", "TD3", "A2C", "DDPG")
TRUST_FLAG = "--trust-policy-files"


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


def load_sb3(path: Path, trust: bool = False):
    """The model in an SB3 zip. Untrusted (the default), nothing in the file is unpickled: SB3 keeps Python
    objects (classes, spaces, schedules) as cloudpickle in the zip's ``data``, which would run code on load, so
    each is replaced by a value built here, and the weights come from ``torch.load(weights_only=True)`` (SB3's
    own). ``trust=True``: SB3's plain ``load``, for custom policies in files you made or trust."""
    from ..extras import require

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


