"""Where a controller's late formation error sits in frequency: the share of its mean square in period bands.

    python experiments/scripts/error_spectrum.py --scenario hard --seeds 10
    python experiments/scripts/error_spectrum.py --scenario nominal --seeds 10

The base controller alone (the residual env with a zero action is ``--base`` to the bit) plays each held-out seed;
every vessel's slot error, resolved along and across its slot's heading, is sampled each decision step over the
settled window (from ``settle_after`` to the end). The mean square of each component is split by the periodogram
(one-sided, Parseval: the shares sum to 1) into the mean (a steady offset) and period bands; printed per band: the
share of the total mean square over vessels, components and seeds, and the RMS the band alone would leave. A band
is the error a feedback correction at that period would have to remove: what the learned residuals of
experiments/learning-log.md could change.
"""

from __future__ import annotations

import argparse

import numpy as np

BANDS = ((np.inf, "mean (steady offset)"), (100.0, "periods > 100 s"), (30.0, "30-100 s"), (10.0, "10-30 s"),
         (0.0, "< 10 s"))


def settled_errors(scenario: str, base: str, seed: int) -> tuple[np.ndarray, float]:
    """``(steps, n_vessels, 2)`` along- and cross-track slot errors over the settled window; the decision step."""
    import gymnasium as gym

    import marine_formation  # noqa: F401  (registers the env)
    from marine_formation.benchmark.series import slot_errors

    env = gym.make("MarineFormation-v4", scenario=scenario, action_mode="residual", base_controller=base)
    env.reset(seed=seed)
    task = env.unwrapped.task
    dt, first = task.resolved.decision_dt, int(round(task.resolved.settle_after / task.resolved.decision_dt))
    zero, rows = np.zeros(env.action_space.shape, dtype=np.float32), []
    for k in range(task.resolved.max_episode_steps):
        _, _, terminated, truncated, _ = env.step(zero)
        if k + 1 >= first:
            rows.append(slot_errors(task))
        if terminated or truncated:
            break
    env.close()
    return np.array(rows), dt


def band_power(errors: np.ndarray, dt: float) -> np.ndarray:
    """Sum over vessels and components of each band's share of the mean square (``len(BANDS)`` values)."""
    x = errors.reshape(len(errors), -1)
    n = len(x)
    spectrum = np.abs(np.fft.rfft(x, axis=0)) ** 2 / n**2  # |X_k|^2 / n^2: Parseval's mean square per bin
    spectrum[1:(n + 1) // 2] *= 2.0  # one-sided: the negative frequencies folded in (not DC, not Nyquist)
    periods = np.full(spectrum.shape[0], np.inf)
    periods[1:] = 1.0 / np.fft.rfftfreq(n, dt)[1:]
    out = np.zeros(len(BANDS))
    for b, (lower, _) in enumerate(BANDS):
        upper = np.inf if b == 0 else BANDS[b - 1][0]
        mask = (periods == np.inf) if b == 0 else (periods >= lower) & (periods < upper)
        out[b] = spectrum[mask].sum()
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scenario", default="hard")
    p.add_argument("--base", default="eso_dsc_robust")
    p.add_argument("--seeds", type=int, default=10, help="held-out seeds from 10000")
    args = p.parse_args(argv)
    total = np.zeros(len(BANDS))
    for seed in range(10000, 10000 + args.seeds):
        errors, dt = settled_errors(args.scenario, args.base, seed)
        total += band_power(errors, dt)
    square = total.sum()
    print(f"{args.base} on {args.scenario}, {args.seeds} held-out seeds from 10000: settled slot error "
          f"RMS over vessels and seeds {np.sqrt(square / args.seeds / 3):.3g} m per vessel")
    print("| band | share of the mean square | RMS left if only this band remained [m] |\n|---|---|---|")
    for (_, name), power in zip(BANDS, total):
        print(f"| {name} | {power / square:.1%} | {np.sqrt(power / args.seeds / 3):.3g} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
