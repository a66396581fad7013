"""The expert on the scenario suite: formation error after settling, collisions and saturation per scenario.

    python experiments/scripts/scenario_targets.py                     # the table of docs/scenarios.md (10 seeds)
    python experiments/scripts/scenario_targets.py --scenarios rtk,hard --controllers eso_dsc_robust --seeds 3

Each scenario runs through the residual env with the zero action (the base controller alone, through
the same loop, sensors and actuators as a learning agent), as one vector env of ``--seeds`` envs seeded
from ``--seed-start`` (the held-out range of ``baselines/``), for ``--seconds`` of simulated time at the
controller's rate. The metrics are the env's episode metrics (``marine_formation.metrics``), averaged over
vessels in an episode, then over seeds (mean and 95 % Student-t interval).
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import marine_formation  # noqa: F401  (registers the ids)
from marine_formation.scenarios import get_scenario, scenario_names

SEED_START = 10_000
COLUMNS = ("formation_rms_settled", "formation_max_settled", "heading_rms", "settling_time", "saturation",
           "collisions", "min_separation")
TARGETS = {"rtk": 0.3, "dgps": 2.0, "slow_thrusters": 1.0, "mismatch": 0.5, "hard": 3.0}  # m, robust gains


def run_scenario(scenario: str, controller: str, seeds: int, seed_start: int, seconds: float,
                 overrides: dict | None = None, columns: tuple = COLUMNS) -> dict[str, np.ndarray]:
    """Per-seed episode metrics ``{metric: (seeds,)}`` of ``controller`` on ``scenario`` (NaN where an episode
    does not report one)."""
    steps = int(round(seconds / 0.1))
    kwargs = {"scenario": scenario, "base_controller": controller, "decision_dt": 0.1, "max_episode_steps": steps,
              **(overrides or {})}  # an override wins (a model ship's Froude-scaled decision step)
    env = gym.make_vec("MarineFormationResidual-v5", num_envs=seeds, vectorization_mode="vector_entry_point",
                       **kwargs)
    env.reset(seed=seed_start)  # env k is seeded seed_start + k
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    out: dict[str, np.ndarray] = {}
    done = np.zeros(seeds, dtype=bool)
    while not done.all():
        _, _, term, trunc, info = env.step(zero)
        ended = (term | trunc) & ~done
        for key in tuple(columns) + ("terminated",):
            if key == "terminated":
                values = term.astype(float)
            else:
                values = np.asarray(info.get(key, np.full(seeds, np.nan)), dtype=float)
            out.setdefault(key, np.full(seeds, np.nan))[ended] = values[ended]
        done |= ended
    env.close()
    return out


def interval(x: np.ndarray) -> tuple[float, float]:
    from scipy import stats

    x = x[np.isfinite(x)]
    if x.size < 2:
        return (float(x.mean()) if x.size else float("nan")), float("nan")
    return float(x.mean()), float(stats.t.ppf(0.975, x.size - 1) * x.std(ddof=1) / np.sqrt(x.size))


def suite_arguments(description: str, controllers: str) -> argparse.ArgumentParser:
    """The flags of the scripts that play the suite's scenarios: scenarios, controllers, seeds, first seed."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--scenarios", default=",".join(scenario_names()))
    p.add_argument("--controllers", default=controllers)
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--seed-start", type=int, default=SEED_START)
    return p


def main(argv=None) -> None:
    p = suite_arguments(__doc__.split("\n\n")[0], "eso_dsc_robust,eso_dsc")
    p.add_argument("--seconds", type=float, default=600.0)
    args = p.parse_args(argv)
    print("| scenario | controller | formation RMS settled [m] | max settled [m] | heading RMS [rad] | "
          "settling [s] | saturation | collisions | min clearance [m] | terminated | target |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    t0 = time.perf_counter()
    for name in args.scenarios.split(","):
        s = get_scenario(name)
        for controller in args.controllers.split(","):
            r = run_scenario(name, controller, args.seeds, args.seed_start, args.seconds)
            cells = []
            for key, fmt in (("formation_rms_settled", ".3g"), ("formation_max_settled", ".3g"),
                             ("heading_rms", ".2g"), ("settling_time", ".0f"), ("saturation", ".2f")):
                m, h = interval(r[key])
                cells.append(f"{m:{fmt}} ± {h:{fmt}}")
            target = TARGETS.get(name)
            rms = np.nanmean(r["formation_rms_settled"])
            verdict = "" if target is None or controller != "eso_dsc_robust" else (
                f"<= {target:g}: {'met' if rms <= target and r['collisions'].sum() == 0 else 'MISSED'}")
            print(f"| {s.id} | {controller} | " + " | ".join(cells) +
                  f" | {int(np.nansum(r['collisions']))} | {np.nanmin(r['min_separation']):.3g} | "
                  f"{int(np.nansum(r['terminated']))}/{args.seeds} | {verdict} |", flush=True)
    print(f"\n{args.seeds} seeds from {args.seed_start}, {args.seconds:g} s episodes, "
          f"{time.perf_counter() - t0:.0f} s wall")


if __name__ == "__main__":
    main()
