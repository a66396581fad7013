"""The package's kernels compiled for numba's generic CPU (what the wheel ships) against this machine's own CPU:
throughput of the bare dynamics and of the vector env, each in a new process with an empty cache of its own.

    python experiments/scripts/cpu_target.py
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile

PROBE = """
import json, numpy as np
from marine_formation._jit import CPU
from marine_formation.sim import Simulator
from marine_formation.throughput import _rate, vector_rate
sim = Simulator(n_envs=1024, n_vessels=3, dt=0.1, disturbance="paper")
sim.reset(rngs=[np.random.default_rng(i) for i in range(1024)])
tau = np.zeros((1024 * 3, 3))
print(json.dumps({"cpu": CPU, "rk4 vessel-substeps/s": _rate(lambda: sim.step_unchecked(tau, 100), 3.0) * 307_200,
                  "vector 1024x3 vessel decision-steps/s": vector_rate(3.0, 1024) * 3072}))
"""


def main() -> None:
    for kernels in ("generic", "compile", "generic", "compile"):  # twice each, interleaved: the machine drifts
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, NUMBA_CACHE_DIR=cache, MARINE_FORMATION_KERNELS=kernels)
            subprocess.run([sys.executable, "-c", PROBE], env=env, check=True, capture_output=True)  # compile
            out = subprocess.run([sys.executable, "-c", PROBE], env=env, check=True, capture_output=True, text=True)
            row = json.loads(out.stdout)
            print(f"{row['cpu']:>8}: " + ", ".join(f"{k} {v:,.0f}" for k, v in row.items() if k != "cpu"))


if __name__ == "__main__":
    main()
