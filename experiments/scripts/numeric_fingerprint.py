"""SHA-256 fingerprints of what the package computes, to show that a refactor moved nothing: the reproduction's
metrics table, every env id's observations, rewards and final infos on fixed seeds and actions, the parallel env in
force mode and in residual mode over every built-in controller, and benchmark records. Run it on two checkouts
(each with its own kernel cache) and compare the lines.

    python experiments/scripts/numeric_fingerprint.py > experiments/fingerprints/HEAD.txt
"""

from __future__ import annotations

import hashlib
import json
import tempfile

import gymnasium as gym
import numpy as np

import marine_formation
from marine_formation.benchmark import BenchmarkConfig, run
from marine_formation.control import CONTROLLERS
from marine_formation.reproduce import reproduce

STEPS, SEEDS = 40, (0, 1, 2)


def digest(*arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(np.asarray(a, dtype=np.float64)).tobytes())
    return h.hexdigest()[:16]


def episode(env, seed: int) -> list:
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(STEPS):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-0.3, 0.3, env.action_space.shape))
        out += [obs, [reward, terminated, truncated]]
        if terminated or truncated:
            break
    return out


def parallel_episode(env, seed: int) -> list:
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    out = [np.stack([obs[a] for a in env.possible_agents])]
    for _ in range(STEPS):
        actions = {a: rng.uniform(-0.3, 0.3, 3) for a in env.agents}
        obs, rewards, terms, truncs, infos = env.step(actions)
        out += [np.stack([obs[a] for a in env.possible_agents]), list(rewards.values())]
        if not env.agents:
            break
    out.append(env.state())
    return out


def main() -> None:
    for env_id in marine_formation.ENV_IDS:
        for scenario in ("nominal", "hard"):
            env = gym.make(env_id, scenario=scenario)
            print(f"{env_id} {scenario}: {digest(*[x for s in SEEDS for x in episode(env, s)])}")
    options = [{}] + [{"action_mode": "residual", "base_controller": name} for name in CONTROLLERS]
    for opts in options:
        env = marine_formation.parallel_env(scenario="moderate_sea", **opts)
        name = opts.get("base_controller", "force")
        print(f"parallel_env {name} moderate_sea: {digest(*[x for s in SEEDS for x in parallel_episode(env, s)])}")
    records = run(BenchmarkConfig(("nominal", "hard"), ("eso_dsc_robust", "pd"), seeds=2, seconds=60.0),
                  quiet=True)["records"]
    print("benchmark records: " + hashlib.sha256(json.dumps(records, sort_keys=True).encode()).hexdigest()[:16])
    with tempfile.TemporaryDirectory() as tmp:
        res = reproduce(tmp, progress=False)
        table = res["tables"][0].read_bytes()
    print("reproduction metrics.csv: " + hashlib.sha256(table).hexdigest()[:16])


if __name__ == "__main__":
    main()
