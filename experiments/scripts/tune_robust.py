"""The robust tuning's trade-off: ESO + DSC gains against the realistic scenarios (docs/tuning.md).

    python experiments/scripts/tune_robust.py                    # the sweep of docs/tuning.md (3 seeds, 600 s)
    python experiments/scripts/tune_robust.py --omega 0.2 --kd 0.1 --lambda1 0.05 --T 1,2,3,5 --seeds 10
    python experiments/scripts/tune_robust.py --controller eso_dsc --omega 0.2 --kd 0.1 --lambda1 0.05 --T 3

The observer is the paper's ESO made linear (``alpha = 1``) with its three poles at ``-omega``
(Gao's bandwidth parameterisation: ``beta = (3 omega, 3 omega^2, omega^3)``); the DSC keeps the
paper's structure with the first surface ``Lambda1``, the filter ``T`` and the second surface ``K_D``.
Each point is scored on every scenario in ``--scenarios`` with the same seeds (the training range is
never used: seeds from 20 000); printed per point and scenario: the settled formation RMS and the
fraction of time at the thrust limit (saturation, where command noise shows first).
"""

from __future__ import annotations

import argparse
import itertools
import time

import numpy as np

from marine_formation.control.gains import DSCGains, ESODSCGains, ESOGains

from scenario_targets import run_scenario  # noqa: E402  (experiments/scripts/ is the working directory's sibling)

SCENARIOS = "nominal,rtk,dgps,slow_thrusters,mismatch,rough_sea,hard"


def bandwidth_gains(omega: float, k_d: float, lambda1: float, T: float) -> ESODSCGains:
    """The tuning family: a linear ESO with a triple pole at ``-omega``, the DSC's ``Lambda1``, ``T``, ``K_D``."""
    return ESODSCGains(ESOGains(beta=(3 * omega, 3 * omega ** 2, omega ** 3), alpha=(1.0, 1.0, 1.0)),
                       DSCGains(Lambda1=(lambda1,) * 3, T=(T,) * 3, K_D=(k_d,) * 3))


def floats(text: str) -> list[float]:
    return [float(x) for x in text.split(",")]


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenarios", default=SCENARIOS)
    p.add_argument("--omega", default="0.1,0.15,0.2,0.3,0.5", help="ESO bandwidths [rad/s]")
    p.add_argument("--kd", default="0.07,0.1,0.2", help="K_D [1/s]")
    p.add_argument("--lambda1", default="0.05,0.08", help="Lambda1 [1/s]")
    p.add_argument("--T", default="3.0", help="DSC filter time constants [s]")
    p.add_argument("--controller", default="eso_dsc_robust", help="eso_dsc_robust (sample-aware observer) or eso_dsc")
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--seed-start", type=int, default=20_000)
    p.add_argument("--seconds", type=float, default=600.0)
    args = p.parse_args(argv)
    scenarios = args.scenarios.split(",")
    print("| omega | K_D | Lambda1 | T | " + " | ".join(scenarios) + " | worst |")
    print("|---|---|---|---|" + "---|" * (len(scenarios) + 1))
    t0 = time.perf_counter()
    for omega, k_d, lam, T in itertools.product(floats(args.omega), floats(args.kd), floats(args.lambda1),
                                                floats(args.T)):
        gains = bandwidth_gains(omega, k_d, lam, T)
        cells, worst = [], 0.0
        for name in scenarios:
            r = run_scenario(name, args.controller, args.seeds, args.seed_start, args.seconds,
                             {"expert_gains": gains})
            rms = float(np.nanmean(r["formation_rms_settled"]))
            lost = int(np.nansum(r["terminated"]))
            worst = max(worst, rms if lost == 0 else np.inf)
            cells.append(f"{rms:.3g} / {np.nanmean(r['saturation']):.2f}" + (f" ({lost} lost)" if lost else ""))
        print(f"| {omega:g} | {k_d:g} | {lam:g} | {T:g} | " + " | ".join(cells) + f" | {worst:.3g} |", flush=True)
    print(f"\ncells: settled formation RMS [m] / saturation fraction; {args.seeds} seeds from {args.seed_start}, "
          f"{args.seconds:g} s; {time.perf_counter() - t0:.0f} s wall")


if __name__ == "__main__":
    main()
