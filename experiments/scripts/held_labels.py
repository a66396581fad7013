"""The expert as a dataset's agent: its shadow labels played at the decision step against the controller at
its own rate (marine_formation/datasets.py), 10 held-out seeds from 10 000, 600 s.

    python experiments/scripts/held_labels.py
"""

import numpy as np

from marine_formation.datasets import env_options, expert_policy, rollouts


def main(scenarios=("nominal", "rtk"), controllers=("eso_dsc_robust", "eso_dsc"), seeds: int = 10) -> None:
    for scenario in scenarios:
        for controller in controllers:
            cells = []
            for dt in (0.5, 0.1):
                eps = rollouts(env_options(scenario, controller, dt), seeds, 10_000, expert_policy, n_envs=seeds)
                rms = np.array([e["infos"]["formation_rms_settled"][-1] for e in eps])
                cells.append(f"decision {dt} s: late RMS {rms.mean():.4g} m")
            print(f"{scenario:8s} {controller:15s} " + "; ".join(cells))


if __name__ == "__main__":
    main()
