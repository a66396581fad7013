"""Formation, heading, effort and observer metrics of a recorded rollout.

All functions take arrays with leading ``(n_records, n_vessels)`` and the
record times ``t (n_records,)`` [s]; integrals use the trapezoidal rule.
"""

from __future__ import annotations

import numpy as np

from .frames import wrap_angle


def tracking_errors(eta, eta_ref):
    """Position error norm [m] and wrapped heading error [rad], each ``(n_records, n_vessels)``."""
    e = np.asarray(eta) - np.asarray(eta_ref)
    return np.hypot(e[..., 0], e[..., 1]), wrap_angle(e[..., 2])


def settling_time(t, error, threshold: float) -> np.ndarray:
    """First time [s] after which ``error`` stays below ``threshold``, per vessel (inf if never)."""
    t = np.asarray(t)
    above = np.asarray(error) >= threshold
    out = np.full(above.shape[1], np.inf)
    for i in range(above.shape[1]):
        idx = np.flatnonzero(above[:, i])
        if idx.size == 0:
            out[i] = t[0]
        elif idx[-1] + 1 < t.size:
            out[i] = t[idx[-1] + 1]
    return out


_trapezoid = getattr(np, "trapezoid", None) or np.trapz  # numpy < 2 names it trapz


def _integral(t, y):
    return _trapezoid(y, t, axis=0) if t.size > 1 else np.zeros(y.shape[1:])


def formation_metrics(t, eta, eta_ref, tau, tau_max, settle_after: float = 400.0,
                      settle_threshold: float = 1.0) -> dict[str, np.ndarray]:
    """Per-vessel metrics; each value has shape ``(n_vessels,)``.

    ``pos_rms``, ``pos_iae``, ``pos_max`` [m] and ``head_rms``, ``head_max`` [rad]
    after ``settle_after`` seconds; ``settle_time`` [s] to stay within
    ``settle_threshold`` m; ``effort`` = mean of ``||tau / tau_max||^2`` over time
    (dimensionless, 3 means every channel at its limit throughout); ``peak_force``
    [N] (surge and sway) and ``peak_moment`` [N m]; ``saturated`` fraction of time
    any channel is at or beyond its limit.
    """
    t = np.asarray(t)
    pos, head = tracking_errors(eta, eta_ref)
    late = t >= settle_after
    if not late.any():
        raise ValueError(f"settle_after={settle_after} s is beyond the last record ({t[-1]} s)")
    tl = t[late]
    norm = np.asarray(tau) / np.asarray(tau_max)
    duration = max(t[-1] - t[0], np.finfo(float).tiny)
    return {
        "pos_rms": np.sqrt(np.mean(pos[late] ** 2, axis=0)),
        "pos_iae": _integral(tl, pos[late]),
        "pos_max": pos[late].max(axis=0),
        "head_rms": np.sqrt(np.mean(head[late] ** 2, axis=0)),
        "head_max": np.abs(head[late]).max(axis=0),
        "settle_time": settling_time(t, pos, settle_threshold),
        "effort": _integral(t, np.sum(norm ** 2, axis=-1)) / duration,
        "peak_force": np.abs(np.asarray(tau)[..., :2]).max(axis=(0, 2)),
        "peak_moment": np.abs(np.asarray(tau)[..., 2]).max(axis=0),
        "saturated": np.mean(np.any(np.abs(norm) >= 1.0 - 1e-12, axis=-1), axis=0),
    }


def observer_metrics(t, eta, eta_hat, v_n, v_hat, K, K_hat, after: float = 0.0) -> dict[str, np.ndarray]:
    """RMS observer errors after ``after`` seconds, per vessel and DOF ``(n_vessels, 3)``:
    ``eta_err`` (``eta_hat - eta``, heading wrapped), ``v_err``, ``K_err``."""
    late = np.asarray(t) >= after
    e_eta = np.asarray(eta_hat) - np.asarray(eta)
    e_eta[..., 2] = wrap_angle(e_eta[..., 2])
    rms = lambda x: np.sqrt(np.mean(np.asarray(x)[late] ** 2, axis=0))
    return {"eta_err": rms(e_eta), "v_err": rms(np.asarray(v_hat) - v_n), "K_err": rms(np.asarray(K_hat) - K)}


def fleet_summary(per_vessel: dict[str, np.ndarray]) -> dict[str, float]:
    """Fleet-level numbers: the worst vessel for errors and times, the mean for effort."""
    worst = {"pos_rms", "pos_iae", "pos_max", "head_rms", "head_max", "settle_time", "peak_force",
             "peak_moment", "saturated"}
    return {k: float(np.max(v) if k in worst else np.mean(v)) for k, v in per_vessel.items()}
