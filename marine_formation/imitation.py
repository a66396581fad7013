"""Imitation learning from the in-loop expert: DAgger's aggregated data collection.

The expert is stateful (its observer builds a disturbance estimate from the measurements and the thrust
applied), so it cannot be queried as a function of one observation. In force mode with
``expert_labels=True`` the env runs it in *shadow* inside the closed loop: it sees what the vessel
measures and the thrust the *agent* applied, and ``info["expert_action"]`` is its next command as a
force-mode action. :func:`collect` rolls out DAgger's mixture policy and keeps every step's label, so the
expert is queried along the learner's own trajectory (Ross, Gordon & Bagnell 2011, *A reduction of
imitation learning and structured prediction to no-regret online learning*, AISTATS).

At ``decision_dt == control_dt`` (0.1 s) the label is the expert's whole command for the step, and an
agent that plays the labels *is* the expert (tested); at a longer decision step the label is the
expert's first command of the step, which the agent then holds.
"""

from __future__ import annotations

from typing import Callable

import numpy as np


def collect(env, learner: Callable[[np.ndarray], np.ndarray] | None = None, episodes: int = 1, beta: float = 1.0,
            seed: int = 0) -> dict[str, np.ndarray]:
    """Roll out ``episodes`` episodes of DAgger's mixture on a PettingZoo parallel ``env`` in force mode with
    ``expert_labels=True``: at every step each vessel plays the expert's label with probability ``beta`` and
    the ``learner``'s action otherwise (``learner(observations (n_vessels, obs_dim)) -> (n_vessels, 3)``;
    None with ``beta = 1``). Episode ``k`` resets with ``seed + k``.

    Returns arrays over steps ``T``: ``observations (T, n_vessels, obs_dim)``, ``expert_actions`` (the
    labels), ``actions`` (what was played), ``expert_acted (T, n_vessels)``, ``rewards``, ``terminations``,
    ``truncations``, ``episode (T,)``, and ``final_observations (episodes, n_vessels, obs_dim)``.
    """
    task = getattr(env.unwrapped if hasattr(env, "unwrapped") else env, "task", None)
    config = getattr(task, "config", None)
    if config is None or config.action_mode != "force" or not config.expert_labels:
        raise ValueError("collect needs a marine_formation parallel env with action_mode='force' and "
                         "expert_labels=True (the expert runs in shadow and labels every step)")
    if not 0.0 <= float(beta) <= 1.0:
        raise ValueError(f"beta must be in [0, 1], got {beta!r}")
    if learner is None and beta < 1.0:
        raise ValueError("beta < 1 mixes in the learner's actions: pass a learner")
    rng = np.random.default_rng(seed)
    agents = env.possible_agents
    keys = ("observations", "expert_actions", "actions", "expert_acted", "rewards", "terminations", "truncations",
            "episode")
    data: dict[str, list] = {k: [] for k in keys}
    finals = []
    for k in range(int(episodes)):
        obs, info = env.reset(seed=seed + k)
        if hasattr(learner, "reset"):
            learner.reset()
        done = False
        while not done:
            o = np.stack([obs[a] for a in agents])
            label = np.stack([info[a]["expert_action"] for a in agents])
            expert = rng.random(len(agents)) < beta
            action = label if expert.all() else np.where(expert[:, None], label,
                                                          np.asarray(learner(o), dtype=np.float32))
            obs, rew, term, trunc, info = env.step(dict(zip(agents, action)))
            for key, value in zip(keys, (o, label, action, expert, [rew[a] for a in agents],
                                         [term[a] for a in agents], [trunc[a] for a in agents], k)):
                data[key].append(value)
            done = any(term.values()) or any(trunc.values())
        finals.append(np.stack([obs[a] for a in agents]))
    out = {key: np.asarray(value) for key, value in data.items()}
    out["final_observations"] = np.asarray(finals)
    return out


def stack_history(obs: np.ndarray, history: int) -> np.ndarray:
    """Per-vessel observations of one episode ``(T, n_vessels, obs_dim)`` as ``(T, n_vessels, history * obs_dim)``:
    each step with the ``history - 1`` before it, oldest first (the first observation repeated before the
    episode's start), the input :class:`HistoryPolicy` builds online."""
    T = obs.shape[0]
    index = np.maximum(np.arange(T)[:, None] - np.arange(history)[::-1][None, :], 0)  # (T, history)
    return obs[index].transpose(0, 2, 1, 3).reshape(T, obs.shape[1], history * obs.shape[2])


class HistoryPolicy:
    """A per-vessel policy on the last ``history`` observations (:func:`stack_history`), shared by every vessel
    of the centralised env, with SB3's ``predict``; ``network`` maps ``(n, history * obs_dim)`` float32 to
    ``(n, 3)`` (a torch module, or any callable on numpy arrays with ``numpy=True``). Stateful: ``reset()``
    at each episode's start (the benchmark does)."""

    def __init__(self, network, n_vessels: int, obs_dim: int, history: int, numpy: bool = False):
        self.network, self.n_vessels, self.obs_dim, self.history = network, n_vessels, obs_dim, int(history)
        self.numpy = numpy
        self._frames: np.ndarray | None = None

    def reset(self) -> None:
        self._frames = None

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        """``(n_vessels, obs_dim) -> (n_vessels, 3)``: the learner of :func:`collect`."""
        o = np.asarray(observations, dtype=np.float32).reshape(self.n_vessels, 1, self.obs_dim)
        if self._frames is None:
            self._frames = np.repeat(o, self.history, axis=1)
        else:
            self._frames = np.concatenate([self._frames[:, 1:], o], axis=1)
        x = self._frames.reshape(self.n_vessels, -1)
        if self.numpy:
            return np.asarray(self.network(x), dtype=np.float32)
        import torch

        with torch.no_grad():
            return self.network(torch.from_numpy(x)).numpy().astype(np.float32)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return self(np.asarray(observation)).reshape(-1), None


def mlp(inputs: int, hidden: int, outputs: int = 3):
    """The cloned policies' network: ``inputs -> hidden -> hidden -> outputs``, ReLU, a tanh output in [-1, 1]."""
    from .extras import require

    nn = require("torch", "rl", "cloned policies").nn
    return nn.Sequential(nn.Linear(inputs, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU(),
                         nn.Linear(hidden, outputs), nn.Tanh())


def load_policy(path, n_vessels: int) -> HistoryPolicy:
    """A :class:`HistoryPolicy` from a state dict of :func:`mlp` and its ``.json`` sidecar (``history``,
    ``obs_dim``, ``hidden``)."""
    import json
    from pathlib import Path

    from .extras import require

    torch = require("torch", "rl", "loading a cloned policy")
    path = Path(path)
    meta = json.loads(path.with_suffix(".json").read_text())
    history, obs_dim = int(meta["history"]), int(meta["obs_dim"])
    try:
        weights = torch.load(str(path), map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 - torch raises several kinds for a file that is not its own
        raise ValueError(f"{path}: not a torch file of weights ({type(exc).__name__}; loaded with "
                         "weights_only=True, which runs nothing in the file)") from None
    network = mlp(history * obs_dim, int(meta["hidden"]))
    network.load_state_dict(weights)
    network.eval()
    return HistoryPolicy(network, n_vessels, obs_dim, history)
