"""The analytical controllers on a model ship against the full-scale vessel, scenario by scenario: the late
formation RMS of CyberShip II (1:70) in full-scale metres (times lambda) beside the default full-scale vessel's.

    python experiments/scripts/model_ship_targets.py                  # docs/scenarios.md ("Model ships"), 10 seeds
    python experiments/scripts/model_ship_targets.py --scenarios nominal --seeds 3
    python experiments/scripts/model_ship_targets.py --single --scenarios nominal  # one vessel

Each episode is scenario_targets.py's (the residual env with the zero action over the controller, 600 s at its
0.1 s rate), on the model ship Froude-scaled (its time steps, episode length and settling window: the same
number of decisions), seeded from ``--seed-start``. Mean and 95 % Student-t interval over seeds of the worst
vessel's late RMS.
"""

from __future__ import annotations

import math
import time

import numpy as np

import marine_formation  # noqa: F401  (registers the ids)
from marine_formation.params import get_vessel_model
from marine_formation.scenarios import get_scenario
from scenario_targets import interval, run_scenario, suite_arguments  # this folder's: the same episodes

MODELS = ("northern_clipper", "cybership2")


def late_rms(scenario: str, controller: str, model: str, seeds: int, seed_start: int,
             single: bool = False) -> tuple[np.ndarray, int]:
    """(full-scale late RMS per seed [m], episodes with a collision): scenario_targets' episodes, 600 full-scale
    seconds at the controller's 0.1 s rate (Froude-scaled on the model ship: the same number of decisions)."""
    lam = get_vessel_model(model).froude_scale
    overrides = {"model": model, "decision_dt": 0.1 / math.sqrt(lam), **({"n_vessels": 1} if single else {})}
    r = run_scenario(scenario, controller, seeds, seed_start, 600.0, overrides)
    return r["formation_rms_settled"] * lam, int((r["collisions"] > 0).sum())


def main(argv=None) -> None:
    p = suite_arguments(__doc__.split("\n\n")[0], "eso_dsc_robust,pd")
    p.add_argument("--single", action="store_true", help="one vessel (MarineVesselTracking's task)")
    args = p.parse_args(argv)
    print("| scenario | controller | full scale [m] | CyberShip II, full-scale equivalent [m] | ratio | collisions "
          "(full scale, model) |")
    print("|---|---|---|---|---|---|")
    t0 = time.perf_counter()
    for name in args.scenarios.split(","):
        for controller in args.controllers.split(","):
            (full, hit_full), (model, hit_model) = (late_rms(name, controller, m, args.seeds, args.seed_start,
                                                             args.single) for m in MODELS)
            cells = [f"{m:.3g} ± {h:.2g}" for m, h in (interval(full), interval(model))]
            print(f"| {get_scenario(name).id} | {controller} | {cells[0]} | {cells[1]} | "
                  f"{model.mean() / full.mean():.2f} | {hit_full}, {hit_model} |", flush=True)
    print(f"\n{'one vessel, ' if args.single else ''}{args.seeds} seeds from {args.seed_start}, "
          f"{time.perf_counter() - t0:.0f} s wall")


if __name__ == "__main__":
    main()
