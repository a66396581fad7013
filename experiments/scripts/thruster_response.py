"""The thruster presets' step response through the closed loop's actuator stage: the time for the applied
thrust to reach 95 % and 99 % of a full-thrust step, from rest (the rate limit and the lag act on one state, so
the times are shorter than ramp + lag). Run: ``python experiments/scripts/thruster_response.py``."""

import numpy as np

from marine_formation.actuators import THRUSTER_PRESETS, Actuator, thruster_preset
from marine_formation.closed_loop import ClosedLoop
from marine_formation.params import northern_clipper
from marine_formation.sensors import Sensor
from marine_formation.sim import Simulator
from marine_formation.trajectories import Mission, StraightLine


def step_response(preset: str, dt: float = 0.1, seconds: float = 120.0) -> np.ndarray:
    """Applied surge thrust / tau_max at every control period of a full-thrust command from rest."""
    model = northern_clipper()
    rate, lag = thruster_preset(preset, model.tau_max)
    loop = ClosedLoop(Simulator(model, 1, 1, dt=dt, disturbance="none"), Mission(StraightLine(), np.zeros((1, 3))),
                      None, Actuator(model.tau_max, rate, lag), Sensor(), dt, model.tau_max, horizon=100_000)
    loop.reset(np.zeros(1, dtype=np.int64), [np.random.default_rng(0)], np.zeros((1, 1, 3)), np.zeros((1, 1, 3)))
    loop.actions[:] = 1.0
    out = []
    for _ in range(int(round(seconds / dt))):
        loop.step(1)
        out.append(loop.tau_applied[0, 0] / model.tau_max[0])
    return np.array(out)


def main() -> None:
    dt = 0.1
    for preset, spec in THRUSTER_PRESETS.items():
        if spec is None:
            continue
        ramp, lag = spec
        y = step_response(preset, dt)
        t95, t99 = ((np.argmax(y >= level) + 1) * dt for level in (0.95, 0.99))
        print(f"{preset:>5}: ramp {ramp:g} s, lag {lag:g} s -> 95 % of full thrust at {t95:.1f} s, 99 % at "
              f"{t99:.1f} s")


if __name__ == "__main__":
    main()
