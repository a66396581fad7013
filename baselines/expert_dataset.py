"""Imitation learning: roll the expert out over randomised scenarios, save a dataset, clone it.

    python baselines/expert_dataset.py --episodes 20 --out expert.npz
    python baselines/expert_dataset.py --episodes 20 --minari marine_formation/expert-v0

The dataset holds, per step, the env's learning observation, the expert's
action (``clip(tau / tau_max, -1, 1)``), reward, ``terminated``, ``truncated``
(the fields of a Minari episode). With ``--minari`` it is written through
``minari.DataCollector`` instead (the ``[datasets]`` extra; Minari needs jax to
write datasets, which is why that path is not part of the default test run).
``behaviour_cloning`` fits an MLP to it (torch, the ``[rl]`` extra).
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import marine_formation  # noqa: F401
from marine_formation.control import ESODSC

# the expert needs the controller rate: it is unstable at decision steps above 0.1 s (docs/reproduction.md)
ENV_KWARGS = dict(decision_dt=0.1, max_episode_steps=1000)


def collect(episodes: int = 10, seed: int = 0, env_kwargs: dict | None = None, env: gym.Env | None = None) -> dict:
    env = env or gym.make("MarineFormation-v2", **{**ENV_KWARGS, **(env_kwargs or {})})
    cfg = env.unwrapped.config
    expert = ESODSC(cfg.model, cfg.mission, action_scale=cfg.action_scale)
    keys = ("observations", "actions", "rewards", "terminations", "truncations", "episode")
    data = {k: [] for k in keys}
    for ep in range(episodes):
        obs, info = env.reset(seed=seed + ep)
        expert.reset()
        done = False
        while not done:
            action, _ = expert.predict(info["measurement"])
            action = action.reshape(-1).astype(np.float32)
            data["observations"].append(obs)
            data["actions"].append(action)
            obs, r, te, tr, info = env.step(action)
            data["rewards"].append(r)
            data["terminations"].append(te)
            data["truncations"].append(tr)
            data["episode"].append(ep)
            done = te or tr
    return {k: np.asarray(v) for k, v in data.items()}


def collect_minari(dataset_id: str, episodes: int = 10, seed: int = 0, env_kwargs: dict | None = None):
    try:
        import minari
    except ImportError as exc:
        raise ImportError("Minari datasets need minari: pip install 'marine-formation[datasets]'") from exc
    env = minari.DataCollector(gym.make("MarineFormation-v2", **{**ENV_KWARGS, **(env_kwargs or {})}))
    collect(episodes, seed, env=env)
    return env.create_dataset(dataset_id=dataset_id, algorithm_name="ESO+DSC expert (Liu et al. 2013)")


def behaviour_cloning(data: dict, epochs: int = 20, hidden: int = 128, seed: int = 0, lr: float = 1e-3):
    """Fit ``a = pi(obs)`` by mean squared error; returns the torch model and the final training loss."""
    try:
        import torch
    except ImportError as exc:
        raise ImportError("behaviour cloning needs torch: pip install 'marine-formation[rl]'") from exc
    torch.manual_seed(seed)
    x = torch.as_tensor(data["observations"], dtype=torch.float32)
    y = torch.as_tensor(data["actions"], dtype=torch.float32)
    net = torch.nn.Sequential(torch.nn.Linear(x.shape[1], hidden), torch.nn.Tanh(),
                              torch.nn.Linear(hidden, hidden), torch.nn.Tanh(),
                              torch.nn.Linear(hidden, y.shape[1]), torch.nn.Tanh())
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    loss = torch.tensor(0.0)
    for _ in range(epochs):
        perm = torch.randperm(x.shape[0])
        for i in range(0, x.shape[0], 256):
            idx = perm[i:i + 256]
            loss = torch.mean((net(x[idx]) - y[idx]) ** 2)
            opt.zero_grad()
            loss.backward()
            opt.step()
    return net, loss.item()


def run(episodes: int = 10, out: str | None = "expert.npz", epochs: int = 20, seed: int = 0,
        env_kwargs: dict | None = None) -> dict:
    data = collect(episodes, seed, env_kwargs)
    if out:
        np.savez_compressed(out, **data)
    net, loss = behaviour_cloning(data, epochs=epochs, seed=seed)
    baseline = float(np.mean((data["actions"] - data["actions"].mean(axis=0)) ** 2))
    print(f"{len(data['actions'])} expert steps; BC training MSE {loss:.4g} (predicting the mean: {baseline:.4g})")
    return {"data": data, "model": net, "loss": loss, "baseline_mse": baseline}


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--episodes", type=int, default=10)
    p.add_argument("--out", default="expert.npz")
    p.add_argument("--epochs", type=int, default=20)
    p.add_argument("--minari", default=None, help="write a Minari dataset with this id instead")
    a = p.parse_args()
    if a.minari:
        collect_minari(a.minari, a.episodes)
    else:
        run(a.episodes, a.out, a.epochs)
