"""The files a policy is kept in, readable without running anything from them: the observation normaliser's JSON
(SB3 ``VecNormalize``'s statistics beside a model) and ``export:DIR`` (``torch.export`` programs and
``policy.json``, written by ``baselines/rllib_ppo.py`` and ``baselines/torchrl_ppo.py``)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np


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


def read_json(path: Path) -> dict:
    try:
        body = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: not a readable JSON file ({exc})") from exc
    if not isinstance(body, dict):
        raise ValueError(f"{path}: must hold a JSON object, got {type(body).__name__}")
    return body


