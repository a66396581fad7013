"""Formation, heading, effort and observer metrics of a recorded rollout.

All functions take arrays with leading ``(n_records, n_vessels)`` and the
record times ``t (n_records,)`` [s]; integrals use the trapezoidal rule.
"""

from __future__ import annotations

import math

import numpy as np

#: A thrust channel counts as saturated at this fraction of its limit or more. An interior-point solver stops a hair
#: inside its bounds (IPOPT's bound_push: the MPC applied >= 0.999 of the limit on 98 % of moderate_sea's decision
#: steps, which the earlier rule, 1 - 1e-12, counted as 0.000); a clamped command sits at exactly 1.
SATURATION_FRACTION = 0.999

#: The low-frequency formation error: the slot error vector low-passed by two cascaded first-order lags whose
#: response is -3 dB at this period [s, full scale; Froude-scaled on a model ship]. Wave-frequency motion (periods
#: of 4-20 s in the suite's seas) is first-order motion no dynamic-positioning controller removes, and none should
#: try: DP practice filters it out of the feedback and judges station keeping on the slow motion (Fossen 2011,
#: ch. 11, "wave filtering"; Sorensen 2011, "A survey of dynamic positioning control systems", Annu. Rev. Control
#: 35). At a 10 s period the filter passes 28 % of the amplitude, at 5 s 9 %, at 100 s 95 % (closed form,
#: tests/test_metrics.py).
LOW_FREQUENCY_PERIOD = 25.0
#: Each lag's time constant: ``|H(w)| = 1 / (1 + (w tau)^2)`` is ``1 / sqrt(2)`` at ``w tau = sqrt(sqrt(2) - 1)``.
LOW_FREQUENCY_TAU = LOW_FREQUENCY_PERIOD * math.sqrt(math.sqrt(2.0) - 1.0) / (2.0 * math.pi)

from ._jit import JIT, INNER, njit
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


# Columns of one vessel's episode accumulator (:func:`accumulate`), the one implementation of the
# formation metrics: `formation_metrics` runs it over a recording, the environments once per decision step.
(N_SAMPLES, SUM_POS2, MAX_POS, N_LATE, SUM_POS2_LATE, MAX_POS_LATE, SUM_HEAD2, SUM_HEAD2_LATE, MAX_HEAD_LATE,
 SUM_EFFORT, N_SATURATED, LAST_ABOVE, N_NEAR, N_COLLIDED, MIN_SEPARATION, FIRST_T, PEAK_FORCE,
 PEAK_MOMENT, LAST_T, LF_N1, LF_E1, LF_N2, LF_E2, SUM_LF2, SUM_LF2_LATE) = range(25)
ACC_DIM = 25


def new_accumulator(n: int) -> np.ndarray:
    """``(n, ACC_DIM)`` empty accumulators (one row per vessel)."""
    acc = np.zeros((n, ACC_DIM))
    reset_accumulator(acc)
    return acc


def reset_accumulator(acc: np.ndarray) -> None:
    acc[:] = 0.0
    acc[:, LAST_ABOVE] = -np.inf  # never above the settling threshold yet
    acc[:, MIN_SEPARATION] = np.inf
    acc[:, FIRST_T] = np.nan  # set by the first sample


@njit(**INNER)
def accumulate(acc, t, pos, dn, de, head, effort, saturated, separation, near, collided, force, moment, settle_after,
               settle_threshold, lf_tau):
    """Add one sample at time ``t`` [s] to a vessel's accumulator row ``acc (ACC_DIM,)``: the position error ``pos``
    [m] and its north and east components ``dn, de``, wrapped heading error ``head`` [rad], ``effort = ||tau / tau_max||^2``, ``saturated`` (a
    channel at its limit), the distance to the nearest other vessel [m], near miss / collision flags, the peak
    force [N] and moment [N m] of the sample. ``lf_tau`` [s]: the time constant of the low-frequency error's two
    lags (:data:`LOW_FREQUENCY_TAU`, Froude-scaled), each the exact response to a sample held since the last."""
    if acc[N_SAMPLES] == 0.0:
        acc[FIRST_T] = t
        acc[LF_N1] = acc[LF_N2] = dn  # started at the first error: no transient from zero
        acc[LF_E1] = acc[LF_E2] = de
    else:
        a = math.exp(-(t - acc[LAST_T]) / lf_tau)
        acc[LF_N1] = a * acc[LF_N1] + (1.0 - a) * dn
        acc[LF_E1] = a * acc[LF_E1] + (1.0 - a) * de
        acc[LF_N2] = a * acc[LF_N2] + (1.0 - a) * acc[LF_N1]
        acc[LF_E2] = a * acc[LF_E2] + (1.0 - a) * acc[LF_E1]
    acc[LAST_T] = t
    lf2 = acc[LF_N2] * acc[LF_N2] + acc[LF_E2] * acc[LF_E2]
    acc[SUM_LF2] += lf2
    acc[N_SAMPLES] += 1.0
    acc[SUM_POS2] += pos * pos
    acc[MAX_POS] = max(acc[MAX_POS], pos)
    acc[SUM_HEAD2] += head * head
    acc[SUM_EFFORT] += effort
    acc[N_SATURATED] += 1.0 if saturated else 0.0
    acc[N_NEAR] += 1.0 if near else 0.0
    acc[N_COLLIDED] += 1.0 if collided else 0.0
    acc[MIN_SEPARATION] = min(acc[MIN_SEPARATION], separation)
    acc[PEAK_FORCE] = max(acc[PEAK_FORCE], force)
    acc[PEAK_MOMENT] = max(acc[PEAK_MOMENT], moment)
    if pos >= settle_threshold:
        acc[LAST_ABOVE] = t
    if t >= settle_after:
        acc[N_LATE] += 1.0
        acc[SUM_POS2_LATE] += pos * pos
        acc[SUM_LF2_LATE] += lf2
        acc[MAX_POS_LATE] = max(acc[MAX_POS_LATE], pos)
        acc[SUM_HEAD2_LATE] += head * head
        acc[MAX_HEAD_LATE] = max(acc[MAX_HEAD_LATE], abs(head))


@njit(**JIT)
def _accumulate_recording(acc, t, pos, dn, de, head, effort, saturated, force, moment, settle_after,
                          settle_threshold, lf_tau):
    for k in range(t.shape[0]):
        for i in range(acc.shape[0]):
            accumulate(acc[i], t[k], pos[k, i], dn[k, i], de[k, i], head[k, i], effort[k, i], saturated[k, i], math.inf, False,
                       False, force[k, i], moment[k, i], settle_after, settle_threshold, lf_tau)


def summarize(acc: np.ndarray, t_last: float, dt: float) -> dict[str, np.ndarray]:
    """Per-vessel metrics ``(n,)`` of accumulators whose last sample was at ``t_last``, samples ``dt`` apart.

    Late quantities (``*_late``, after the settling window starts) are NaN where no sample was late.
    ``settle_time`` [s] is the time from which the error stays below the threshold (inf if it is above at the
    last sample).
    """
    n = np.maximum(acc[:, N_SAMPLES], 1.0)
    late = acc[:, N_LATE]
    with np.errstate(invalid="ignore", divide="ignore"):
        late_rms = np.where(late > 0, np.sqrt(acc[:, SUM_POS2_LATE] / late), np.nan)
        late_lf = np.where(late > 0, np.sqrt(acc[:, SUM_LF2_LATE] / late), np.nan)
        head_late = np.where(late > 0, np.sqrt(acc[:, SUM_HEAD2_LATE] / late), np.nan)
    settle = np.where(acc[:, LAST_ABOVE] == -np.inf, acc[:, FIRST_T],
                      np.where(acc[:, LAST_ABOVE] >= t_last - 1e-9 * max(1.0, abs(t_last)), np.inf,
                               acc[:, LAST_ABOVE] + dt))
    return {
        "pos_rms_all": np.sqrt(acc[:, SUM_POS2] / n), "pos_max_all": acc[:, MAX_POS],
        "pos_rms": late_rms, "pos_max": np.where(late > 0, acc[:, MAX_POS_LATE], np.nan),
        "pos_rms_lf_all": np.sqrt(acc[:, SUM_LF2] / n), "pos_rms_lf": late_lf,
        "head_rms_all": np.sqrt(acc[:, SUM_HEAD2] / n), "head_rms": head_late,
        "head_max": np.where(late > 0, acc[:, MAX_HEAD_LATE], np.nan), "settle_time": settle,
        "effort": acc[:, SUM_EFFORT] / n, "saturated": acc[:, N_SATURATED] / n,
        "near_misses": acc[:, N_NEAR], "collisions": acc[:, N_COLLIDED], "min_separation": acc[:, MIN_SEPARATION],
        "peak_force": acc[:, PEAK_FORCE], "peak_moment": acc[:, PEAK_MOMENT],
    }


def formation_metrics(t, eta, eta_ref, tau, tau_max, settle_after: float = 400.0,
                      settle_threshold: float = 1.0, lf_tau: float = LOW_FREQUENCY_TAU) -> dict[str, np.ndarray]:
    """Per-vessel metrics of a recording sampled uniformly at ``t``; each value has shape ``(n_vessels,)``.

    ``pos_rms``, ``pos_iae``, ``pos_max`` [m] and ``head_rms``, ``head_max`` [rad]
    after ``settle_after`` seconds (``pos_rms_all``, ``pos_max_all``, ``head_rms_all``: the whole run);
    ``pos_rms_lf`` (and ``pos_rms_lf_all``) [m]: the RMS of the low-frequency slot error (:data:`LOW_FREQUENCY_PERIOD`;
    ``lf_tau`` [s] is each lag's time constant, :data:`LOW_FREQUENCY_TAU` at full scale);
    ``settle_time`` [s] to stay within ``settle_threshold`` m; ``effort`` = mean of ``||tau / tau_max||^2``
    over the samples (dimensionless, 3 means every channel at its limit throughout); ``peak_force``
    [N] (surge and sway) and ``peak_moment`` [N m]; ``saturated`` fraction of samples in which
    any channel is at or beyond its limit. The same accumulator (:func:`accumulate`) gives the
    environments' episode metrics.
    """
    t = np.asarray(t, dtype=np.float64)
    pos, head = tracking_errors(eta, eta_ref)
    err = np.asarray(eta, dtype=np.float64) - np.asarray(eta_ref, dtype=np.float64)
    late = t >= settle_after
    if not late.any():
        raise ValueError(f"settle_after={settle_after} s is beyond the last record ({t[-1]} s)")
    tau = np.asarray(tau, dtype=np.float64)
    norm = tau / np.asarray(tau_max)
    acc = new_accumulator(pos.shape[1])
    _accumulate_recording(acc, t, np.ascontiguousarray(pos), np.ascontiguousarray(err[..., 0]),
                          np.ascontiguousarray(err[..., 1]),
                          np.ascontiguousarray(head),
                          np.ascontiguousarray(np.sum(norm ** 2, axis=-1)),
                          np.ascontiguousarray(np.any(np.abs(norm) >= SATURATION_FRACTION, axis=-1)),
                          np.ascontiguousarray(np.abs(tau[..., :2]).max(axis=-1)),
                          np.ascontiguousarray(np.abs(tau[..., 2])), float(settle_after), float(settle_threshold),
                          float(lf_tau))
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    out = summarize(acc, float(t[-1]), dt)
    out["pos_iae"] = _integral(t[late], pos[late])
    for key in ("near_misses", "collisions", "min_separation"):  # not measured from a recording of errors
        del out[key]
    return out


def observer_metrics(t, eta, eta_hat, v_n, v_hat, K, K_hat, after: float = 0.0) -> dict[str, np.ndarray]:
    """RMS observer errors after ``after`` seconds, per vessel and DOF ``(n_vessels, 3)``:
    ``eta_err`` (``eta_hat - eta``, heading wrapped), ``v_err``, ``K_err``."""
    late = np.asarray(t) >= after
    e_eta = np.asarray(eta_hat) - np.asarray(eta)
    e_eta[..., 2] = wrap_angle(e_eta[..., 2])
    rms = lambda x: np.sqrt(np.mean(np.asarray(x)[late] ** 2, axis=0))
    return {"eta_err": rms(e_eta), "v_err": rms(np.asarray(v_hat) - v_n), "K_err": rms(np.asarray(K_hat) - K)}


def fleet_summary(per_vessel: dict[str, np.ndarray]) -> dict[str, float]:
    """Fleet-level numbers: the worst vessel for errors, times, peaks, saturation and event counts, the
    smallest separation, the mean for effort."""
    lowest = {"min_separation"}
    mean = {"effort"}
    return {k: float(np.min(v) if k in lowest else np.mean(v) if k in mean else np.max(v))
            for k, v in per_vessel.items()}


#: Episode metrics put in ``info`` at every episode end by every env view: key -> (summary key, meaning).
EPISODE_METRICS = {
    "formation_rms": ("pos_rms_all", "RMS slot position error over the episode, worst vessel [m]"),
    "formation_max": ("pos_max_all", "largest slot position error over the episode, worst vessel [m]"),
    "formation_rms_settled": ("pos_rms", "RMS slot position error from settle_after on, worst vessel [m]"),
    "formation_max_settled": ("pos_max", "largest slot position error from settle_after on, worst vessel [m]"),
    "formation_rms_lf_settled": ("pos_rms_lf", "RMS of the low-frequency slot error (periods above 25 s, full "
                                 "scale: first-order wave motion filtered out) from settle_after on, worst vessel [m]"),
    "heading_rms": ("head_rms_all", "RMS heading error over the episode, worst vessel [rad]"),
    "settling_time": ("settle_time", "time from which every slot error stays below 1 m (full scale) [s]"),
    "effort": ("effort", "mean ||tau / tau_max||^2 over samples and vessels (3: every channel at its limit)"),
    "saturation": ("saturated", "fraction of decision steps with a channel at 99.9 % of its limit or more (an "
                   "interior-point solver stops just inside it), worst vessel"),
    "collisions": ("collisions", "decision steps with two hulls closer than safety_distance (clearance)"),
    "near_misses": ("near_misses", "decision steps with a hull clearance below near_miss_distance"),
    "min_separation": ("min_separation", "smallest clearance between two hulls [m] (fleets of 2 or more)"),
}


def episode_summary(acc: np.ndarray, t_last: float, dt: float) -> dict[str, float]:
    """The :data:`EPISODE_METRICS` of one env's accumulators ``(n_vessels, ACC_DIM)``, all finite.

    An episode that ended before ``settle_after`` reports its whole-episode errors as the settled ones, and
    one that never settled reports ``settling_time`` = its duration (with ``settled = False``).
    """
    fleet = fleet_summary(summarize(acc, t_last, dt))
    out = {key: fleet[name] for key, (name, _) in EPISODE_METRICS.items()}
    if not np.isfinite(out["formation_rms_settled"]):
        out["formation_rms_settled"], out["formation_max_settled"] = out["formation_rms"], out["formation_max"]
        out["formation_rms_lf_settled"] = fleet["pos_rms_lf_all"]
    out["settled"] = bool(np.isfinite(out["settling_time"]))
    if not out["settled"]:
        out["settling_time"] = float(t_last)
    if not np.isfinite(out["min_separation"]):
        del out["min_separation"]  # one vessel: no separation
    out["episode_seconds"] = float(t_last)
    return out
