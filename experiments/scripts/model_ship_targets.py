"""The analytical controllers on a model ship against the full-scale vessel, scenario by scenario: the late
formation RMS of CyberShip II (1:70) in full-scale metres (times lambda) beside the default full-scale vessel's.

    python experiments/scripts/model_ship_targets.py                  # docs/scenarios.md ("Model ships"), 10 seeds
    python experiments/scripts/model_ship_targets.py --scenarios nominal --seeds 3
    python experiments/scripts/model_ship_targets.py --env MarineVesselTracking-v5 --scenarios nominal  # one vessel

Each episode is the residual env with the zero action over the controller, the env's defaults otherwise (its
time steps, episode length and settling window Froude-scale with the model: the same number of decisions),
seeded from ``--seed-start``. Mean and 95 % Student-t interval over seeds of the worst vessel's late RMS.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import marine_formation  # noqa: F401  (registers the ids)
from marine_formation.params import get_vessel_model
from marine_formation.scenarios import get_scenario, scenario_names
from scenario_targets import SEED_START, interval  # this folder's: the same seeds and interval

MODELS = ("northern_clipper", "cybership2")


def late_rms(scenario: str, controller: str, model: str, seeds: int, seed_start: int,
             env_id: str = "MarineFormationResidual-v5") -> tuple[np.ndarray, int]:
    """(full-scale late RMS per seed [m], episodes with a collision)."""
    residual = {} if env_id == "MarineFormationResidual-v5" else {"action_mode": "residual"}
    env = gym.make_vec(env_id, **residual, num_envs=seeds, vectorization_mode="vector_entry_point",
                       scenario=scenario, base_controller=controller, model=model)
    env.reset(seed=seed_start)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    rms, hit = np.full(seeds, np.nan), np.zeros(seeds, dtype=bool)
    done = np.zeros(seeds, dtype=bool)
    while not done.all():
        _, _, term, trunc, info = env.step(zero)
        ended = (term | trunc) & ~done
        if ended.any():
            rms[ended] = np.asarray(info["formation_rms_settled"])[ended]
            hit[ended] = np.asarray(info["collisions"])[ended] > 0
        done |= ended
    env.close()
    return rms * get_vessel_model(model).froude_scale, int(hit.sum())


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenarios", default=",".join(scenario_names()))
    p.add_argument("--controllers", default="eso_dsc_robust,pd")
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--seed-start", type=int, default=SEED_START)
    p.add_argument("--env", default="MarineFormationResidual-v5", help="or MarineVesselTracking-v5 (one vessel)")
    args = p.parse_args(argv)
    print("| scenario | controller | full scale [m] | CyberShip II, full-scale equivalent [m] | ratio | collisions "
          "(full scale, model) |")
    print("|---|---|---|---|---|---|")
    t0 = time.perf_counter()
    for name in args.scenarios.split(","):
        for controller in args.controllers.split(","):
            (full, hit_full), (model, hit_model) = (late_rms(name, controller, m, args.seeds, args.seed_start,
                                                             args.env) for m in MODELS)
            cells = [f"{m:.3g} ± {h:.2g}" for m, h in (interval(full), interval(model))]
            print(f"| {get_scenario(name).id} | {controller} | {cells[0]} | {cells[1]} | "
                  f"{model.mean() / full.mean():.2f} | {hit_full}, {hit_model} |", flush=True)
    print(f"\n{args.env}, {args.seeds} seeds from {args.seed_start}, {time.perf_counter() - t0:.0f} s wall")


if __name__ == "__main__":
    main()
