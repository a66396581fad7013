"""Measure the learning task's properties quoted in the env docstring and the README (issue 10).

    python experiments/scripts/task_properties.py

Prints, on the default scenario (600 s episodes, seeds 0-4): the expert's (residual, a = 0) return per
simulated second at decision steps of 0.1, 0.5 and 1.0 s; the share of its cost (the reward it forgoes,
``decision_dt - r`` a step) incurred in the first 100 s; its per-step rewards; the returns of zero thrust, of
a drive-off policy and of random actions; and the percentiles of the expert's steady command
|tau_base| / tau_max (200-600 s) behind the default residual gain kappa.
"""

from __future__ import annotations

import numpy as np

import marine_formation
from marine_formation.defaults import DECISION_DT

EPISODE = 600.0


def episode(policy, mode: str = "force", decision_dt: float = DECISION_DT, seed: int = 0):
    env = marine_formation.parallel_env(action_mode=mode, decision_dt=decision_dt,
                                        max_episode_steps=int(round(EPISODE / decision_dt)))
    env.reset(seed=seed)
    total, early, t, base, rewards = 0.0, 0.0, 0.0, [], []
    while env.agents:
        _, r, *_ = env.step({a: policy() for a in env.agents})
        t += decision_dt
        mean = float(np.mean(list(r.values())))
        total += mean
        rewards.extend(r.values())
        early += mean if t <= 100.0 + 1e-9 else 0.0
        if mode == "residual" and t > 200.0:
            base.append(np.abs(env.task.tau_base_used[0]) / env.config.resolved.action_scale)
    return total, early, t, np.array(base), np.array(rewards)


def main() -> None:
    zero = lambda: np.zeros(3)  # noqa: E731
    print("expert (residual, a = 0): return per simulated second by decision step, seeds 0-4")
    for dt in (0.1, 0.5, 1.0):
        rates = [episode(zero, "residual", dt, s)[0] / EPISODE for s in range(5)]
        print(f"  decision_dt = {dt:3.1f} s: " + ", ".join(f"{r:.4f}" for r in rates))
    shares, bases, steps = [], [], []
    for s in range(5):
        total, early, t, base, rewards = episode(zero, "residual", 0.5, s)
        shares.append((100.0 - early) / (t - total))
        bases.append(base.reshape(-1, 3))
        steps.append(rewards)
    print("share of the expert's cost incurred in the first 100 s: " + ", ".join(f"{x:.3f}" for x in shares))
    q = np.quantile(np.concatenate(steps), [0.01, 0.5, 0.99])
    print(f"expert's per-vessel rewards per 0.5 s step: 1 % {q[0]:.3f}, median {q[1]:.3f}, 99 % {q[2]:.3f}")
    q = np.quantile(np.concatenate(bases), [0.5, 0.95, 0.99], axis=0)
    for name, row in zip(("50 %", "95 %", "99 %"), q):
        print(f"steady |tau_base| / tau_max, {name}: surge {row[0]:.3f}, sway {row[1]:.3f}, yaw {row[2]:.3f}")
    expert = episode(zero, "residual")[0]
    idle, _, t_idle, *_ = episode(zero)
    away, _, t_away, *_ = episode(lambda: np.array([-1.0, 1.0, 0.3]))
    rng = np.random.default_rng(0)
    rand, _, t_rand, *_ = episode(lambda: rng.uniform(-1, 1, 3))
    print(f"returns (seed 0): expert {expert:.1f}; zero thrust {idle:.1f} ({t_idle:.0f} s); "
          f"drive-off {away:.1f} (ended at {t_away:.0f} s); random {rand:.1f} ({t_rand:.0f} s)")


if __name__ == "__main__":
    main()
