"""Closed-loop rollouts of a controller on the simulator, recorded for metrics and figures.

The loop is the one a real vessel runs: at each control instant the controller
reads the measured ``eta`` (and ``nu``), the thrust it applied and the
reference; its command is saturated, held for ``control_dt`` and integrated.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .control.base import Controller
from .control.expert import ESODSC
from .dynamics import body_to_ned, nu_dot
from .sim import Simulator
from .trajectories import Mission, Reference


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


def check_rates(physics_dt: float, control_dt: float) -> int:
    """Physics steps per control step, or a ValueError if ``control_dt`` is not a multiple."""
    for name, value in (("physics_dt", physics_dt), ("control_dt", control_dt)):
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a finite positive number of seconds, got {value!r}")
    ratio = control_dt / physics_dt
    n = int(round(ratio))
    if n < 1 or abs(ratio - n) > 1e-9 * max(1.0, ratio):
        raise ValueError(f"control_dt ({control_dt} s) must be a whole multiple of physics_dt ({physics_dt} s)")
    return n


def rollout(sim: Simulator, controller: Controller, mission: Mission, duration: float, control_dt: float,
            eta0, nu0=None, tau_limit=None, record: bool = True, record_every: int = 1,
            progress: bool = False, rng: np.random.Generator | None = None) -> Rollout | None:
    """Run one env (``sim.n_envs == 1``) for ``duration`` seconds and record it.

    ``tau_limit``: saturation ``[X, Y, N]`` or None (no saturation, as in the paper).
    Returns None when ``record`` is False (the speed benchmark).
    """
    if sim.n_envs != 1 or controller.n_envs != 1:
        raise ValueError("rollout runs one env; use the vector env for batches")
    n_sub = check_rates(sim.dt, control_dt)
    n_steps = int(round(duration / control_dt))
    V = mission.n_vessels
    sim.reset(rngs=[rng or np.random.default_rng(0)], eta=np.reshape(eta0, (1, V, 3)),
              nu=None if nu0 is None else np.reshape(nu0, (1, V, 3)))
    controller.reset()
    times = np.arange(n_steps + 1) * control_dt
    ref = mission.reference(times)
    limit = None if tau_limit is None else np.asarray(tau_limit, dtype=np.float64)
    tau_applied = np.zeros((1, V, 3))
    n_rec = n_steps // record_every + 1
    rec = {k: np.zeros((n_rec, V, 3)) for k in ("eta", "nu", "tau", "tau_cmd", "tau_d")} if record else {}
    current = np.zeros((n_rec, V, 2))
    est_keys = list(controller.estimates()) if (record and isinstance(controller, ESODSC)) else []
    est = {name: np.zeros((n_rec, V, 3)) for name in est_keys}
    last = 0
    bar = _progress(n_steps, progress)
    for k in range(n_steps + 1):
        ref_k = Reference(ref.eta[k:k + 1], ref.eta_dot[k:k + 1], ref.eta_ddot[k:k + 1])
        tau_cmd = controller.act(sim.t, sim.eta, tau_applied, ref_k, nu=sim.nu)
        tau_applied = tau_cmd if limit is None else np.clip(tau_cmd, -limit, limit)
        if record and k % record_every == 0:
            j = k // record_every
            rec["eta"][j], rec["nu"][j] = sim.eta[0], sim.nu[0]
            rec["tau"][j], rec["tau_cmd"][j] = tau_applied[0], tau_cmd[0]
            rec["tau_d"][j] = sim.environmental_load()[0]
            current[j] = sim.current()[0]
            if est:
                for name, value in controller.estimates().items():
                    est[name][j] = value[0]
            last = j
        if k == n_steps:
            break
        if not np.isfinite(tau_applied).all():
            sim.diverged[:] = True
            break
        sim.step_unchecked(np.ascontiguousarray(tau_applied).reshape(-1, 3), n_sub)
        if sim.diverged[0]:
            break
        if bar is not None and k % 1000 == 0:
            bar.update(min(1000, n_steps - k))
    if bar is not None:
        bar.close()
    if not record:
        return None
    n_kept = last + 1  # a diverged run stops early
    idx = np.arange(n_kept) * record_every
    rec = {k: v[:n_kept] for k, v in rec.items()}
    K_true = lumped_disturbance(sim.model, rec["eta"], rec["nu"], rec["tau"], rec["tau_d"], current[:n_kept])
    return Rollout(
        t=times[idx], eta_ref=ref.eta[idx], eta_ref_dot=ref.eta_dot[idx], K_true=K_true,
        estimates={k: v[:n_kept] for k, v in est.items()},
        tau_max=sim.model.tau_max.copy(), diverged=bool(sim.diverged[0]), **rec,
    )


def _progress(total: int, enabled: bool):
    if not enabled:
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # progress is a nicety: tqdm ships with the [plot] extra
        return None
    return tqdm(total=total, unit="step", leave=False)
