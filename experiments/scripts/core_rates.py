"""Steps per second of the parallel env (force and residual) and of the vector env, for the checkout on the path.

Compare two releases in one session (this machine's speed drifts between runs), e.g.::

    git worktree add /tmp/previous <commit>
    NUMBA_CACHE_DIR=/tmp/previous-cache PYTHONPATH=/tmp/previous .venv/bin/python experiments/scripts/core_rates.py
    .venv/bin/python experiments/scripts/core_rates.py

Each is timed twice (the first pass also loads or compiles the kernels); the second line is the figure.
"""

import marine_formation
from marine_formation import throughput as bench


def main(seconds: float = 1.5) -> None:
    for _ in range(2):
        force = bench.parallel_env_rate(seconds)
        residual = bench.parallel_env_rate(seconds, action_mode="residual")
        vector = bench.vector_rate(seconds, 1024) * 1024 * 3
        print(f"{marine_formation.__file__}: parallel env force {force:,.0f} steps/s, residual {residual:,.0f} "
              f"steps/s; vector env 1024 x 3 {vector / 1e6:.3f} M vessel decision-steps/s")


if __name__ == "__main__":
    main()
