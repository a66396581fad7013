"""Can integral action remove `hard`'s slow drift? A leaky integral of each vessel's slot error added to
``eso_dsc_robust`` as a residual, scored by the benchmark on the held-out seeds (experiments/learning-log.md, "Why hard stays
out of reach").

    python experiments/scripts/integral_residual.py [--scenario hard] [--seeds 10] [--gains 0.01 0.03 0.1 0.3]

The residual action of vessel i is ``k * I_i`` (surge, sway; clipped to [-1, 1], times the env's residual gain and
thrust scale), ``dI/dt = e_i - I_i / 300 s`` with ``e_i`` the observation's body-frame slot error (m / 10 m): a
PI-like correction for errors slower than the observer removes. 81 % of the base's mean square error on `hard` is
at periods over 100 s (``experiments/scripts/error_spectrum.py``), which is what such a term acts on.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

LEAK_S = 300.0
OPTIONS = {"action_mode": "residual", "base_controller": "eso_dsc_robust"}


class IntegralResidual:
    """The residual ``k * I`` on the centralised env's flat observation (one block of ``obs_dim`` per vessel)."""

    def __init__(self, env, gain: float):
        c = env.unwrapped.config.resolved
        self.n, self.dt, self.gain = c.n_vessels, c.decision_dt, gain
        self.obs_dim = env.observation_space.shape[0] // self.n
        self.reset()

    def reset(self) -> None:
        self.integral = np.zeros((self.n, 2))

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        error = np.asarray(observation).reshape(self.n, self.obs_dim)[:, 0:2]
        self.integral += self.dt * (error - self.integral / LEAK_S)
        action = np.zeros((self.n, 3), dtype=np.float32)
        action[:, :2] = np.clip(self.gain * self.integral, -1.0, 1.0)
        return action.reshape(-1), None


def factory(gain: float):
    def build(env):
        return IntegralResidual(env, gain)

    build.env_options = dict(OPTIONS)
    return build


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenario", default="hard")
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--gains", type=float, nargs="+", default=[0.01, 0.03, 0.1, 0.3])
    args = p.parse_args(argv)
    from marine_formation.benchmark import BenchmarkConfig, run
    from marine_formation.benchmark.report import interval

    module = sys.modules[__name__]
    specs = []
    for gain in args.gains:
        name = f"integral_k{gain:g}".replace(".", "p")
        setattr(module, name, factory(gain))
        specs.append(f"{__name__}:{name}")
    records = run(BenchmarkConfig((args.scenario,), ("eso_dsc_robust", *specs), seeds=args.seeds), quiet=True)["records"]
    base = {r["seed"]: r["formation_rms_settled"] for r in records if r["controller"] == "eso_dsc_robust"}
    print(f"{args.scenario}, {args.seeds} held-out seeds: eso_dsc_robust late RMS {np.mean(list(base.values())):.3g} m")
    for gain, spec in zip(args.gains, specs):
        mine = {r["seed"]: r["formation_rms_settled"] for r in records if r["controller"] == spec}
        change, half, _ = interval(np.array([mine[s] - base[s] for s in base]) / np.mean(list(base.values())))
        print(f"  k = {gain:g}: late RMS {np.mean(list(mine.values())):.3g} m, change {100 * change:+.1f} "
              f"± {100 * half:.1f} % (95 % Student-t; {sum(mine[s] < base[s] for s in base)}/{len(base)} seeds better)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
