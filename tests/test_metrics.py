"""The low-frequency formation error against the closed form of its filter: two cascaded first-order lags, each the
exact response to a sample held since the last (metrics.accumulate)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from marine_formation.metrics import LOW_FREQUENCY_PERIOD, LOW_FREQUENCY_TAU, formation_metrics


def _recording(error_north, t):
    eta = np.zeros((t.size, 1, 3))
    eta[:, 0, 0] = error_north
    return dict(t=t, eta=eta, eta_ref=np.zeros_like(eta), tau=np.zeros_like(eta), tau_max=np.ones(3))


def _discrete_gain(period: float, dt: float, tau: float = LOW_FREQUENCY_TAU) -> float:
    """|H(e^{i w dt})| of two lags y <- a y + (1 - a) x, a = exp(-dt / tau)."""
    a = math.exp(-dt / tau)
    return (1.0 - a) ** 2 / abs(1.0 - a * np.exp(-1j * 2.0 * math.pi / period * dt)) ** 2


@pytest.mark.parametrize("period", [5.0, 10.0, LOW_FREQUENCY_PERIOD, 100.0])
def test_the_low_frequency_error_of_an_offset_plus_a_sinusoid_is_the_closed_form(period):
    dt, offset, amplitude = 0.1, 0.3, 1.0
    t = np.arange(0.0, 3000.0 + dt / 2, dt)
    m = formation_metrics(**_recording(offset + amplitude * np.sin(2 * math.pi * t / period), t), settle_after=1000.0)
    gain = _discrete_gain(period, dt)
    assert m["pos_rms_lf"][0] == pytest.approx(math.sqrt(offset ** 2 + (amplitude * gain) ** 2 / 2), rel=2e-3)
    assert m["pos_rms"][0] == pytest.approx(math.sqrt(offset ** 2 + amplitude ** 2 / 2), rel=2e-3)


def test_the_filter_passes_half_the_power_at_its_period_and_keeps_a_constant_error():
    w = 2.0 * math.pi / LOW_FREQUENCY_PERIOD
    assert 1.0 / (1.0 + (w * LOW_FREQUENCY_TAU) ** 2) == pytest.approx(1.0 / math.sqrt(2.0))  # continuous, -3 dB
    t = np.arange(0.0, 500.0, 0.5)
    m = formation_metrics(**_recording(np.full(t.size, 0.7), t), settle_after=100.0)
    assert m["pos_rms_lf"][0] == pytest.approx(0.7, rel=1e-12) and m["pos_rms"][0] == pytest.approx(0.7, rel=1e-12)


def test_the_low_frequency_error_removes_the_waves_and_only_the_waves():
    """The robust expert over 6 held-out seeds, every view's episode info: in calm water the low-frequency error is
    the total one; in the moderate sea well below it (the first-order wave motion filtered out)."""
    import gymnasium as gym

    def settled(scenario):
        env = gym.make_vec("MarineFormationResidual-v5", num_envs=6, vectorization_mode="vector_entry_point",
                           scenario=scenario, base_controller="eso_dsc_robust")
        env.reset(seed=10_000)
        zero = np.zeros(env.action_space.shape, dtype=np.float32)
        while True:
            _, _, term, trunc, info = env.step(zero)
            if (term | trunc).all():
                return np.asarray(info["formation_rms_settled"]), np.asarray(info["formation_rms_lf_settled"])

    total, low = settled("nominal")
    assert low == pytest.approx(total, rel=0.05)
    total, low = settled("moderate_sea")
    assert low.mean() < 0.8 * total.mean()
