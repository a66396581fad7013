"""The sea's first-order wave force on the Northern Clipper beam on, against its sway thrust, and how much of it
comes from waves shorter than twice the beam (where the slender-hull long-wave model of the load overstates it),
plus how often `rough_sea`'s robust expert holds or loses the formation (scenario_targets.py's episodes).

    python experiments/scripts/wave_force.py              # 64 sea draws per height; rough_sea over 40 seeds

The force: `dynamics.evaluate_load` of a `Sea` alone over 3,600 s at 0.1 s, the heading set so the waves run
beam on (encounter angle 90 deg), its mean (the drift) removed; RMS over time, then over the draws. The short-wave
share: each component's wavelength 2 pi g / omega^2 against 2 B, its share of the sway force's variance
(amplitude^2, the same hull factor for every component beam on).
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from marine_formation.disturbances import GRAVITY, WAVE_COS, WAVE_SIN, DisturbanceProcess, Sea
from marine_formation.dynamics import evaluate_load
from marine_formation.params import get_vessel_model
from scenario_targets import SEED_START, run_scenario  # this folder's: the suite's episodes


def first_order_force(hs: float, draws: int, seconds: float = 3600.0, dt: float = 0.1) -> dict:
    model = get_vessel_model("northern_clipper")
    proc = DisturbanceProcess((Sea(hs),), model, n_envs=draws, n_vessels=1)
    proc.sample(list(range(draws)), [np.random.default_rng(k) for k in range(draws)])
    field = proc.field
    waves = field.waves
    beam_on = np.arctan2(waves[:, WAVE_SIN], waves[:, WAVE_COS]) - math.pi / 2  # heading: the waves on the beam
    t = np.arange(0.0, seconds, dt)
    rms = np.empty(draws)
    for k in range(draws):
        rows = np.full(t.size, k)
        sub = type(field)(*[np.ascontiguousarray(a[rows]) for a in field])  # the draw's row, once per instant
        y = evaluate_load(sub, t, np.full(t.size, beam_on[k]))[:, 1]
        rms[k] = np.sqrt(np.mean((y - y.mean()) ** 2))
    wavelength = 2.0 * math.pi * GRAVITY / field.wave_omega ** 2
    power = field.wave_amp ** 2
    short = (power * (wavelength < 2.0 * model.beam)).sum(axis=1) / power.sum(axis=1)
    return {"rms": rms, "ratio": rms / model.tau_max[1], "short": short, "tau_max": model.tau_max[1]}


def rough_sea_outcomes(seeds: int) -> None:
    rms = run_scenario("rough_sea", "eso_dsc_robust", seeds, SEED_START, 600.0)["formation_rms_settled"]
    held, lost = int((rms <= 1.0).sum()), int((rms > 5.0).sum())
    print(f"rough_sea, eso_dsc_robust, {seeds} seeds from {SEED_START}: late RMS <= 1 m in {held}, > 5 m in "
          f"{lost}, between in {seeds - held - lost}; median {np.median(rms):.2f} m, mean {rms.mean():.1f} m")


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--draws", type=int, default=64)
    p.add_argument("--seeds", type=int, default=40)
    args = p.parse_args(argv)
    for hs in (2.0, 4.0):
        r = first_order_force(hs, args.draws)
        print(f"Hs {hs:g} m: first-order sway force beam on {r['rms'].mean():.3g} N RMS (draws {r['rms'].min():.3g}"
              f"-{r['rms'].max():.3g}) = {r['ratio'].mean():.1f}x the sway thrust limit ({r['tau_max']:.3g} N); "
              f"waves shorter than 2 B carry {100 * r['short'].mean():.0f} % of its variance")
    rough_sea_outcomes(args.seeds)


if __name__ == "__main__":
    main()
