"""One SHA-256 over hazard-free episodes (force mode, residual over eso_dsc_robust, `hard` residual; 3 seeds x 200
decision steps of random actions): every observation and reward, the final episode metrics to 9 decimals and the
centralised state. Run it on two checkouts (each with its own kernel cache) to show that a change left the
hazard-free envs alone; a quicker, narrower companion of numeric_fingerprint.py.

    PYTHONPATH=OTHER_CHECKOUT NUMBA_CACHE_DIR=$(mktemp -d) .venv/bin/python experiments/scripts/episode_fingerprint.py
    .venv/bin/python experiments/scripts/episode_fingerprint.py

`min_separation` is rounded to 1e-9 m: issue 38 moved the hull clearance onto the general convex kernel, which
rounds differently in the last bits (at most 6e-14 m).
"""

from __future__ import annotations

import hashlib

import numpy as np

import marine_formation

CONFIGS = ({}, {"action_mode": "residual", "base_controller": "eso_dsc_robust"},
           {"scenario": "hard", "action_mode": "residual"})


def fingerprint() -> str:
    h = hashlib.sha256()
    for kw in CONFIGS:
        for seed in (0, 1, 2):
            env = marine_formation.parallel_env(max_episode_steps=200, **kw)
            env.reset(seed=seed)
            rng = np.random.default_rng(seed)
            info = {}
            while env.agents:
                obs, r, _, _, info = env.step({a: rng.uniform(-0.3, 0.3, 3) for a in env.agents})
                for a in env.possible_agents:
                    h.update(np.asarray(obs[a], dtype=np.float64).tobytes())
                    h.update(np.float64(r[a]).tobytes())
            m = info["vessel_0"]
            h.update(repr(sorted((k, round(float(v), 9)) for k, v in m.items()
                                 if isinstance(v, (int, float, bool)) and k != "min_separation")).encode())
            h.update(np.float64(round(m.get("min_separation", 0.0), 9)).tobytes())
            h.update(env.state().astype(np.float64).tobytes())
    return h.hexdigest()[:24]


if __name__ == "__main__":
    print(fingerprint())
