"""Why `hard` needs memory: where its base command's power is, how often the slow thrusters' rate limit binds, and
what a moving average of the base's own command does as a residual (experiments/learning-log.md, "Memory for hard").

    python experiments/scripts/command_shaping.py [--scenario hard] [--seeds 10] [--windows 2 4 8] [--gains 0.2 1.0]

Part 1 plays ``eso_dsc_robust`` (zero residual) on the first 3 held-out seeds and prints, over the settled window
(from 100 s), each vessel-mean of: the share of the sway command's power at periods under 10 s (the wave band),
the fraction of decision steps whose applied sway or yaw thrust moved by the rate limit (95 % of the step
``tau_max / ramp``), and the RMS of command and delivered thrust. Part 2 scores, on the benchmark's held-out
seeds, residuals that replace the base's sway and yaw command by the mean of its last ``w`` commands (the
current one included): ``a = (mean - tau_base) / (kappa tau_max)`` clipped to [-1, 1], for each residual gain
``kappa`` (the env's ``residual_gain``; 0.2 is every shipped residual's). A policy that observes the base's last
commands (``observe_base_history``) can compute exactly this. ``--lowpass T ...`` adds first-order low-passes of the
same command (time constants in seconds).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from marine_formation.policies.shaping import LowPass, MovingAverage, observation_blocks

OPTIONS = {"action_mode": "residual", "base_controller": "eso_dsc_robust"}
SETTLED_S = 100.0
WAVE_PERIOD_S = 10.0


def factory(window: float, gain: float, shaper=MovingAverage):
    def build(env):
        return shaper(env, window)

    build.env_options = {**OPTIONS, "residual_gain": gain}
    return build


def diagnose(scenario: str, seeds: list[int]) -> None:
    import gymnasium as gym

    import marine_formation  # noqa: F401  (registers the ids)

    print(f"{scenario}, eso_dsc_robust, settled window from {SETTLED_S:g} s:")
    for seed in seeds:
        env = gym.make("MarineFormationResidual-v4", scenario=scenario, **{k: v for k, v in OPTIONS.items()
                                                                          if k != "action_mode"})
        obs, _ = env.reset(seed=seed)
        n, dim, applied_block, base_block = observation_blocks(env)
        c = env.unwrapped.config.resolved
        applied, base, done = [], [], False
        while not done:
            obs, _, terminated, truncated, _ = env.step(np.zeros(env.action_space.shape, np.float32))
            o = obs.reshape(n, dim)
            applied.append(o[:, applied_block].copy())
            base.append(o[:, base_block].copy())
            done = terminated or truncated
        first = int(round(SETTLED_S / c.decision_dt))
        applied, base = np.array(applied)[first:], np.array(base)[first:]
        ramp_step = np.inf if c.thrust_rate_limit is None else (
            c.decision_dt * np.asarray(c.thrust_rate_limit) / c.action_scale)  # per decision step, in tau_max
        limited = np.abs(np.diff(applied, axis=0)) >= 0.95 * ramp_step
        sway = base[:, :, 1] - base[:, :, 1].mean(axis=0)
        power = np.abs(np.fft.rfft(sway, axis=0)) ** 2
        freq = np.fft.rfftfreq(sway.shape[0], c.decision_dt)
        wave = power[freq > 1.0 / WAVE_PERIOD_S].sum(axis=0) / power.sum(axis=0)
        rms = lambda x: " / ".join(f"{v:.2f}" for v in np.sqrt((x.astype(float) ** 2).mean(axis=(0, 1))))  # noqa: E731
        print(f"  seed {seed}: sway command power under {WAVE_PERIOD_S:g} s {wave.mean():.2f}; steps at the rate "
              f"limit sway {limited[:, :, 1].mean():.2f}, yaw {limited[:, :, 2].mean():.2f}; RMS surge / sway / yaw "
              f"command {rms(base)}, delivered {rms(applied)} (tau_max)")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenario", default="hard")
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--windows", type=int, nargs="+", default=[2, 4, 8])
    p.add_argument("--gains", type=float, nargs="+", default=[0.2, 1.0])
    p.add_argument("--lowpass", type=float, nargs="*", default=[], help="time constants [s] of first-order "
                   "low-passes to score beside the averages")
    args = p.parse_args(argv)
    from marine_formation.benchmark import BenchmarkConfig, run
    from marine_formation.benchmark.report import interval
    from marine_formation.benchmark.run import SEED_START

    diagnose(args.scenario, [SEED_START + k for k in range(3)])
    module = sys.modules[__name__]
    cells = {}
    for gain in args.gains:
        for shaper, windows in ((MovingAverage, args.windows), (LowPass, args.lowpass)):
            for window in windows:
                name = f"{shaper.__name__}_{window:g}_k{gain:g}".replace(".", "p")
                setattr(module, name, factory(window, gain, shaper))
                cells[(gain, shaper, window)] = f"{__name__}:{name}"
    records = run(BenchmarkConfig((args.scenario,), ("eso_dsc_robust", *cells.values()), seeds=args.seeds),
                  quiet=True)["records"]
    base = {r["seed"]: r["formation_rms_settled"] for r in records if r["controller"] == "eso_dsc_robust"}
    print(f"{args.scenario}, {args.seeds} held-out seeds: eso_dsc_robust late RMS {np.mean(list(base.values())):.3g} m")
    for (gain, shaper, window), spec in cells.items():
        mine = {r["seed"]: r["formation_rms_settled"] for r in records if r["controller"] == spec}
        change, half, _ = interval(np.array([mine[s] - base[s] for s in base]) / np.mean(list(base.values())))
        what = f"mean of the last {window:g} commands" if shaper is MovingAverage else f"{window:g} s low-pass"
        print(f"  residual gain {gain:g}, {what}: late RMS "
              f"{np.mean(list(mine.values())):.3g} m, change {100 * change:+.1f} ± {100 * half:.1f} % (95 % "
              f"Student-t; {sum(mine[s] < base[s] for s in base)}/{len(base)} seeds better)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
