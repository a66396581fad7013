"""Measure what the paper's printed values do, for docs/reproduction.md.

    python experiments/scripts/paper_readings.py

Prints, on the paper's formation scenario (eq. 35, 2000 s unless it diverges):
the worst position / heading error after 400 s and the peak thrust for
each reading of K_D, each ESO integrator and step, and each fal variant.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from marine_formation.control.gains import ESODSCGains
from marine_formation.metrics import tracking_errors
from marine_formation.reproduce import run_scenario
from marine_formation.scenarios import paper_formation_test


def measure(label: str, gains: ESODSCGains, control_dt: float = 0.1, physics_dt: float = 0.1,
            duration: float = 2000.0) -> None:
    s = dataclasses.replace(paper_formation_test(), control_dt=control_dt, physics_dt=physics_dt, duration=duration)
    r = run_scenario(s, "eso_dsc", gains)
    pos, head = tracking_errors(r.eta, r.eta_ref)
    late = r.t >= 400.0
    ok = (not r.diverged) and late.any() and np.isfinite(pos).all() and r.t[-1] >= duration - 1e-9
    if ok:
        result = f"pos_max {pos[late].max():9.4f} m  head_max {np.abs(head[late]).max():8.5f} rad"
    else:
        result = f"DIVERGED at t = {r.t[-1]:7.1f} s (pos error {pos[-1].max():.3g} m)"
    print(f"{label:58s} {result}  peak |X| {np.abs(r.tau[..., 0]).max():9.3e} N")


def main() -> None:
    base = ESODSCGains()
    print("K_D readings (IMEX ESO, control and physics at 0.1 s)")
    for kd in (0.1, 0.5, 2.0, 6.5e4):
        measure(f"  K_D = {kd:g} 1/s (acceleration gain)", base.replace(K_D=(kd,) * 3))
    # K_D as a force gain [N s/m]: the acceleration gain is K_D / m_ii
    m = paper_formation_test().model.M.diagonal()
    kd_acc = tuple(6.5e4 / m)
    measure(f"  K_D = 6.5e4 N s/m (force gain, = {kd_acc[0]:.2e}, {kd_acc[2]:.2e} 1/s)", base.replace(K_D=kd_acc))
    print("ESO integrator and step (K_D = 0.5 1/s)")
    for integ, dt in (("imex", 0.5), ("imex", 0.2), ("imex", 0.1), ("euler", 0.02), ("euler", 0.01), ("euler", 0.005)):
        measure(f"  {integ:5s} at {dt:5.3f} s", base.replace(integrator=integ), control_dt=dt, physics_dt=min(dt, 0.1),
                duration=2000.0 if dt >= 0.01 else 600.0)
    print("Ablation: beta3 = 0 only (the extended state off, observer kept)")
    measure("  beta = (30, 15, 0)", base.replace(beta=(30.0, 15.0, 0.0)))
    print("fal variant (IMEX, 0.1 s)")
    measure("  paper's printed inner branch z / delta^(alpha-1)", base.replace(fal="paper"))
    measure("  Han's per-channel alpha (1, 0.5, 0.25)", base.replace(alpha=(1.0, 0.5, 0.25)))


if __name__ == "__main__":
    main()
