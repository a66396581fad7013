"""The sensor stage: what the controller and the policy measure.

Per vessel, control period and channel ``j`` of ``[n, e, psi, u, v, r]`` (settings per channel
group: position (n, e), heading, speed (u, v), yaw rate):

    b_j   <- a_j b_j + sigma_b sqrt(1 - a_j^2) w_b      a_j = exp(-dt / T_b): Gauss-Markov bias (exact step)
    y_j    = x_j + b_j + sigma_w w                       the sample of this period (white noise + bias)
    out_j  = y_j of ``latency`` periods ago, taken only at multiples of ``update_period`` and when
             the update is not dropped (probability ``dropout``); between updates the output is held
    tag_j  = the time the sample ``out_j`` was taken (its time tag: ``t - latency`` at an update, held with it)

``w`` are standard normals drawn per env (:mod:`marine_formation.noise`); a dropout is a normal
above the ``1 - dropout`` quantile. The bias starts from its stationary distribution at reset.
Times are seconds and must be whole multiples of the control period (checked when the loop is
built). :data:`SENSOR_PRESETS` holds cited full-scale suites (:func:`sensor_preset` Froude-scales
them for a model ship).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from statistics import NormalDist

import numpy as np

from . import _checks
from ._jit import INNER, njit

CHANNEL_GROUP = (0, 0, 1, 2, 2, 3)  # the settings group of each of the 6 measured channels
#: Normals per vessel and period: 6 white, 6 bias, 4 dropout draws (one per group).
NOISE_DIM = 16
MAX_LATENCY_PERIODS = 50
# Rows of the stage's parameter record (7, 6).
_WHITE, _BIAS_KEEP, _BIAS_STEP, _PERIOD, _LATENCY, _DROP, _FLAGS = range(7)


#: Ranges of a sensor's fields (full scale, per channel of position, heading, speed, yaw rate): wide, but beyond
#: them the channel measures nothing (a 100 m position std, a minute between samples, 99 % of samples lost); the
#: latency's delay line holds 5 s (50 control periods of 0.1 s)
SENSOR_LIMITS = {"noise_std": (100.0, np.pi, 10.0, 1.0), "bias_time_constant": 1e6, "update_period": 60.0,
                 "latency": 5.0, "dropout": 0.99}


@dataclass(frozen=True, eq=False)
class Sensor:
    """Measurement model, 4 numbers per setting: ``(position, heading, speed, yaw rate)``.

    ``noise_std`` [m, rad, m/s, rad/s]: white noise. ``bias_std`` (same units) and
    ``bias_time_constant`` [s]: the Gauss-Markov bias. ``update_period`` [s]: 0 means every
    control period. ``latency`` [s]: the age of a measurement when it arrives. ``dropout``:
    probability in [0, 1) that an update is lost (the output is held).
    """

    noise_std: object = (0.0, 0.0, 0.0, 0.0)
    bias_std: object = (0.0, 0.0, 0.0, 0.0)
    bias_time_constant: object = (600.0, 600.0, 600.0, 600.0)
    update_period: object = (0.0, 0.0, 0.0, 0.0)
    latency: object = (0.0, 0.0, 0.0, 0.0)
    dropout: object = (0.0, 0.0, 0.0, 0.0)

    def __post_init__(self):
        unit = "[m, rad, m/s, rad/s]"
        noise = SENSOR_LIMITS["noise_std"]
        checked = {
            "noise_std": _checks.vector("sensor noise_std", self.noise_std, 4, 0.0, unit=unit, maximum=noise),
            "bias_std": _checks.vector("sensor bias_std", self.bias_std, 4, 0.0, unit=unit, maximum=noise),
            "bias_time_constant": _checks.vector("sensor bias_time_constant", self.bias_time_constant, 4, 0.0,
                                                 strict=True, unit="[s]", maximum=SENSOR_LIMITS["bias_time_constant"]),
            "update_period": _checks.vector("sensor update_period", self.update_period, 4, 0.0, unit="[s]",
                                            maximum=SENSOR_LIMITS["update_period"]),
            "latency": _checks.vector("sensor latency", self.latency, 4, 0.0, unit="[s]",
                                      maximum=SENSOR_LIMITS["latency"]),
            "dropout": _checks.vector("sensor dropout", self.dropout, 4, 0.0, unit="(probability)",
                                      maximum=SENSOR_LIMITS["dropout"]),
        }
        for name, value in checked.items():
            object.__setattr__(self, name, value)
        object.__setattr__(self, "noisy", bool(np.any(self.noise_std > 0) or np.any(self.bias_std > 0)
                                               or np.any(self.dropout > 0)))
        object.__setattr__(self, "ideal", not self.noisy and not np.any(self.update_period > 0)
                           and not np.any(self.latency > 0))

    def periods(self, name: str, dt: float) -> np.ndarray:
        """``update_period`` or ``latency`` in whole control periods of ``dt`` (an error if not whole)."""
        seconds = getattr(self, name)
        n = np.rint(seconds / dt)
        if np.any(np.abs(n * dt - seconds) > 1e-9 * max(1.0, float(seconds.max()))):
            raise ValueError(f"sensor {name} {seconds.tolist()} s must be whole multiples of the control period "
                             f"{dt:g} s")
        return n

    def record(self, dt: float) -> np.ndarray:
        """The stage's parameters for control period ``dt``, ``(7, 6)`` (rows: white std, bias keep, bias step,
        update period and latency in periods, dropout threshold, flags)."""
        g = list(CHANNEL_GROUP)
        keep = np.exp(-dt / self.bias_time_constant)
        period = np.maximum(self.periods("update_period", dt), 1.0)
        latency = self.periods("latency", dt)
        if latency.max() > MAX_LATENCY_PERIODS:
            raise ValueError(f"sensor latency {self.latency.tolist()} s exceeds {MAX_LATENCY_PERIODS} control "
                             f"periods of {dt:g} s")
        threshold = np.array([NormalDist().inv_cdf(1.0 - p) if p > 0 else math.inf for p in self.dropout])
        rec = np.zeros((7, 6))
        rec[_WHITE] = self.noise_std[g]
        rec[_BIAS_KEEP] = keep[g]
        rec[_BIAS_STEP] = (self.bias_std * np.sqrt(1.0 - keep ** 2))[g]
        rec[_PERIOD], rec[_LATENCY], rec[_DROP] = period[g], latency[g], threshold[g]
        rec[_FLAGS, 0] = 0.0 if self.ideal or (not self.bias_std.any() and not self.dropout.any()
                                               and period.max() == 1 and latency.max() == 0) else 1.0
        rec[_FLAGS, 1] = latency.max() + 1  # ring-buffer length
        rec[_FLAGS, 2] = dt  # the control period: a sample's time tag is its period times dt
        return rec

    def state_dim(self, dt: float) -> int:
        """Columns of the stage's per-vessel state: 6 biases and the latency ring buffer (none for white noise
        only)."""
        if self.record(dt)[_FLAGS, 0] == 0.0:
            return 0
        return 6 + 6 * int(self.periods("latency", dt).max() + 1)

    def scaled(self, froude_scale: float) -> "Sensor":
        """The same suite Froude-scaled to a ``1:froude_scale`` model (lengths ``/ lam``, times and angles' rates
        ``/ sqrt(lam)``, speeds ``/ sqrt(lam)``), so the model-ship task keeps the full-scale accuracy ratios."""
        lam = float(froude_scale)
        unit = np.array([1.0 / lam, 1.0, 1.0 / math.sqrt(lam), math.sqrt(lam)])
        t = 1.0 / math.sqrt(lam)
        return Sensor(self.noise_std * unit, self.bias_std * unit, self.bias_time_constant * t,
                      self.update_period * t, self.latency * t, self.dropout)


# Full-scale sensor suites (per group: position, heading, speed, yaw rate). Sources, docs/scenarios.md:
# RTK GNSS 0.01 m + 1 ppm horizontal (u-blox ZED-F9P data sheet, UBX-17051259), 10 Hz; a DP-grade GNSS compass or
# gyro compass about 0.1 deg (1.7e-3 rad; IMO A.424(XI) only bounds a gyro compass at +-0.75 deg sec(lat) settle
# point error with 0.25 deg RMS between settle points, which DP-grade units beat by several times); GNSS speed 0.05 m/s
# (ZED-F9P); MEMS rate gyro noise ~1e-4 rad/s;
# DGPS 0.5-1 m (IMO A.915(22) / US DGPS performance standard, < 1 m typical), 1 Hz.
SENSOR_PRESETS: dict[str, Sensor] = {
    "perfect": Sensor(),
    "rtk": Sensor(noise_std=(0.01, 1e-3, 0.03, 2e-4), bias_std=(0.01, 1e-3, 0.0, 1e-4),
                  bias_time_constant=(300.0, 600.0, 600.0, 300.0), update_period=(0.1, 0.1, 0.1, 0.1),
                  latency=(0.1, 0.0, 0.1, 0.0), dropout=(0.01, 0.0, 0.01, 0.0)),
    "dgps": Sensor(noise_std=(0.3, 2e-3, 0.05, 5e-4), bias_std=(0.5, 2e-3, 0.0, 2e-4),
                   bias_time_constant=(600.0, 900.0, 600.0, 300.0), update_period=(1.0, 0.1, 1.0, 0.1),
                   latency=(0.2, 0.0, 0.2, 0.0), dropout=(0.02, 0.0, 0.02, 0.0)),
}


def sensor_preset(spec, froude_scale: float = 1.0) -> Sensor:
    """A :class:`Sensor` from a preset name (Froude-scaled to the model) or the sensor itself."""
    if isinstance(spec, Sensor):
        return spec
    if not isinstance(spec, str) or spec not in SENSOR_PRESETS:
        raise ValueError(f"unknown sensor preset {spec!r}; choose one of {sorted(SENSOR_PRESETS)} or pass a Sensor")
    base = SENSOR_PRESETS[spec]
    return base if froude_scale == 1.0 else base.scaled(froude_scale)


SENSOR_FIELDS = tuple(f.name for f in fields(Sensor))


@njit(**INNER)
def sense(i, w, q, eta, nu, sensor, meas):
    """Row ``i``'s measurement at control instant ``q`` from the true state and its normals ``w``;
    ``meas = (eta_m, nu_m, eta_t, nu_t)``: the measured values and their time tags."""
    p = sensor[0]
    eta_m, nu_m, eta_t, nu_t = meas
    if p[_FLAGS, 0] == 0.0:  # white noise only, every period, no latency: inline, no state
        now = q * p[_FLAGS, 2]
        for j in range(3):
            eta_m[i, j] = eta[i, j] + p[_WHITE, j] * w[j]
            nu_m[i, j] = nu[i, j] + p[_WHITE, 3 + j] * w[3 + j]
            eta_t[i, j] = nu_t[i, j] = now
    else:
        _sense_held(i, w, q, eta, nu, sensor, meas)


# A plain call, not inlined: it writes the stage's state (see closed_loop._restore on numba's inliner).
@njit(**INNER)
def _sense_held(i, w, q, eta, nu, sensor, meas):
    p, state = sensor
    eta_m, nu_m, eta_t, nu_t = meas
    slots = int(p[_FLAGS, 1])
    here = 6 + 6 * (q % slots)
    for j in range(6):  # this period's sample: the bias takes its step, white noise is added
        x = eta[i, j] if j < 3 else nu[i, j - 3]
        b = p[_BIAS_KEEP, j] * state[i, j] + p[_BIAS_STEP, j] * w[6 + j]
        state[i, j] = b
        state[i, here + j] = x + b + p[_WHITE, j] * w[j]
    for j in range(6):
        g = CHANNEL_GROUP_ARRAY[j]
        if q % int(p[_PERIOD, j]) != 0 or w[12 + g] > p[_DROP, j]:
            continue  # no update this period: the output is held
        lag = int(p[_LATENCY, j])
        age = lag if lag <= q else q  # before the first delayed sample arrives, the first sample
        y = state[i, 6 + 6 * ((q - age) % slots) + j]
        tag = (q - age) * p[_FLAGS, 2]
        if j < 3:
            eta_m[i, j], eta_t[i, j] = y, tag
        else:
            nu_m[i, j - 3], nu_t[i, j - 3] = y, tag


@njit(**INNER)
def start_sensor(i, w, t0, eta, nu, sensor, meas):
    """Row ``i`` after a reset at time ``t0``: the bias drawn from its stationary law, then the first measurement
    (never dropped, tagged ``t0``)."""
    p, state = sensor
    eta_m, nu_m, eta_t, nu_t = meas
    if p[_FLAGS, 0] != 0.0:
        for j in range(6):
            keep = p[_BIAS_KEEP, j]
            std = p[_BIAS_STEP, j] / math.sqrt(1.0 - keep * keep) if keep < 1.0 else 0.0
            state[i, j] = std * w[6 + j]
    rich = p[_FLAGS, 0] != 0.0
    for j in range(6):
        x = eta[i, j] if j < 3 else nu[i, j - 3]
        y = x + p[_WHITE, j] * w[j] + (state[i, j] if rich else 0.0)
        if rich:
            for k in range(int(p[_FLAGS, 1])):
                state[i, 6 + 6 * k + j] = y
        if j < 3:
            eta_m[i, j], eta_t[i, j] = y, t0
        else:
            nu_m[i, j - 3], nu_t[i, j - 3] = y, t0


CHANNEL_GROUP_ARRAY = np.array(CHANNEL_GROUP, dtype=np.int64)

# sense and start_sensor are inner kernels (no Python wrapper: only compiled code calls them), not exported
__all__ = ["Sensor", "SENSOR_PRESETS", "sensor_preset", "NOISE_DIM"]
