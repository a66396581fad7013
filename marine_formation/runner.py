"""Closed-loop rollouts of a controller on the simulator, recorded for metrics and figures.

The loop is the one every environment runs (:mod:`marine_formation.closed_loop`): at each
control instant the controller reads the measured ``eta`` (and ``nu``), the thrust it
applied and the reference; its command goes through the actuator (saturation), is held for
``control_dt`` and integrated. The recording is written by the compiled loop itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _checks
from .actuators import Actuator
from .closed_loop import R_CMD, R_CTRL, R_CURRENT, R_ETA, R_NU, R_TAU, R_TAU_D, ClosedLoop
from .control.base import Controller
from .defaults import DECISION_DT
from .dynamics import nu_dot
from .frames import body_to_ned
from .sensors import Sensor
from .sim import Simulator
from .trajectories import Mission


@dataclass
class Rollout:
    """Recorded trajectory; arrays have leading ``(n_records, n_vessels)`` (``n_envs = 1``)."""

    t: np.ndarray
    eta: np.ndarray
    nu: np.ndarray
    tau: np.ndarray  # applied (after saturation)
    tau_cmd: np.ndarray  # commanded
    eta_ref: np.ndarray
    eta_ref_dot: np.ndarray
    tau_d: np.ndarray
    K_true: np.ndarray
    estimates: dict[str, np.ndarray]
    tau_max: np.ndarray
    diverged: bool


def lumped_disturbance(model, eta, nu, tau, tau_d, current) -> np.ndarray:
    """The true ``K`` of eq. 12: ``v_n_dot - R M^-1 tau`` with ``v_n = eta_dot = R nu``.

    ``v_n_dot = R (nu_dot + S(r) nu)``; evaluation only, never given to a controller.
    """
    acc = nu_dot(eta, nu, tau + tau_d, model, current=current)
    r = nu[..., 2]
    acc[..., 0] -= r * nu[..., 1]
    acc[..., 1] += r * nu[..., 0]
    acc -= np.einsum("ij,...j->...i", model.M_inv, tau)
    return body_to_ned(eta[..., 2], acc)


def rollout(sim: Simulator, controller: Controller, mission: Mission, duration: float, control_dt: float,
            eta0, nu0=None, thrust_limit=None, record: bool = True, record_every: int = 1,
            progress: bool = False, rng: np.random.Generator | None = None, decision_dt: float | None = None,
            actuator: Actuator | None = None, sensor: Sensor | None = None) -> Rollout | None:
    """Run one env (``sim.n_envs == 1``) for ``duration`` seconds and record it.

    ``thrust_limit``: saturation ``[X, Y, N]`` or None (no saturation, as in the paper); or an
    ``actuator`` (then ``thrust_limit`` must be None). ``sensor``: measurement noise (default perfect).
    ``decision_dt``: the loads' slowly varying parts are updated at this period, as in an env of that
    decision step (default 0.5 s, the envs' default, or ``control_dt`` where 0.5 s is not a multiple of it).
    Returns None when ``record`` is False (the speed benchmark).
    """
    if sim.n_envs != 1 or controller.n_envs != 1:
        raise ValueError("rollout runs one env; use the vector env for batches")
    if actuator is not None and thrust_limit is not None:
        raise ValueError("give either thrust_limit or an actuator, not both")
    n_steps = int(round(duration / control_dt))
    if decision_dt is None:
        ratio = DECISION_DT / control_dt
        decision_dt = DECISION_DT if abs(ratio - round(ratio)) < 1e-9 and ratio >= 1 else control_dt
    per_update = _checks.rate_ratio("decision_dt", decision_dt, "control_dt", control_dt)
    # one call per load update when the loads are stochastic; otherwise 100 s of periods per call
    chunk = per_update if sim.disturbance.stochastic else per_update * max(1, int(1000 // per_update))
    V = mission.n_vessels
    loop = ClosedLoop(sim, mission, controller, actuator or Actuator(thrust_limit), sensor or Sensor(),
                      control_dt, sim.model.tau_max, horizon=n_steps + 2)
    eta0 = np.reshape(eta0, (1, V, 3))
    nu0 = np.zeros((1, V, 3)) if nu0 is None else np.reshape(nu0, (1, V, 3))
    loop.reset(np.zeros(1, dtype=np.int64), [rng or np.random.default_rng(0)], eta0, nu0)
    rec = loop.new_record(n_steps + 1) if record else None
    bar = _progress(n_steps, progress)
    done = 0
    while done < n_steps:
        k = min(chunk, n_steps - done)
        loop.step(k, record=rec)
        if sim.diverged[0]:
            # the diverging call was undone: replay it period by period up to the last finite instant
            sim.diverged[0] = False
            while not sim.diverged[0]:
                loop.step(1, record=rec)
            break
        done += k
        if bar is not None:
            bar.update(k)
    if bar is not None:
        bar.close()
    diverged = bool(sim.diverged[0])
    if not record:
        return None
    if not diverged:
        loop.step(1, record=rec)  # its start records the final instant; the state it reaches is not used
    # a diverged run keeps the instants up to the last finite state (recorded at the start of the diverging period)
    n_kept = int(loop.clock[0]) + 1 if diverged else n_steps + 1
    idx = np.arange(0, n_kept, record_every)
    times = np.arange(n_steps + 1) * loop.control_dt
    ref = mission.reference(times[idx])
    rec = rec[idx]
    eta, nu, tau, tau_cmd, tau_d = (rec[..., k:k + 3] for k in (R_ETA, R_NU, R_TAU, R_CMD, R_TAU_D))
    current, ctrl = rec[..., R_CURRENT:R_CURRENT + 2], rec[..., R_CTRL:]
    K_true = lumped_disturbance(sim.model, eta, nu, tau, tau_d, current)
    estimates = {k: ctrl[..., s].copy() for k, s in controller.state_layout.items()}
    return Rollout(
        t=times[idx], eta=eta, nu=nu, tau=tau, tau_cmd=tau_cmd, eta_ref=ref.eta, eta_ref_dot=ref.eta_dot,
        tau_d=tau_d, K_true=K_true, estimates=estimates, tau_max=sim.model.tau_max.copy(), diverged=diverged,
    )


def _progress(total: int, enabled: bool):
    if not enabled:
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # progress is a nicety: tqdm ships with the [plot] extra
        return None
    return tqdm(total=total, unit="step", leave=False)
