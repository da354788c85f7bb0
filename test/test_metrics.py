# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""Comfort, signal and suspension metrics on signals whose answers are known in closed form."""

import math

from active_suspension.metrics import comfort_metrics
from active_suspension.metrics import crest_factor
from active_suspension.metrics import dynamic_tire_load
from active_suspension.metrics import energy_balance
from active_suspension.metrics import frequency_weighting
from active_suspension.metrics import mtvv
from active_suspension.metrics import peak
from active_suspension.metrics import rms
from active_suspension.metrics import running_rms
from active_suspension.metrics import suspension_travel
from active_suspension.metrics import vdv
from active_suspension.metrics import weighted_rms
import numpy as np
import pytest

FS = 500.0


def _sine(amplitude, f, duration, fs=FS):
    t = np.arange(int(round(duration * fs))) / fs
    return amplitude * np.sin(2 * np.pi * f * t)


def _faded_in_sine(amplitude, f, duration, fade=3.0, fs=FS):
    """Return a sine with a raised-cosine fade-in (no start-up transient in peak or MTVV)."""
    t = np.arange(int(round(duration * fs))) / fs
    envelope = np.where(t < fade, 0.5 - 0.5 * np.cos(np.pi * t / fade), 1.0)
    return amplitude * envelope * np.sin(2 * np.pi * f * t)


SINES = [('Wk', 1.0), ('Wk', 4.0), ('Wk', 8.0), ('Wk', 31.5), ('Wd', 1.0), ('Wd', 6.3),
         ('Wb', 5.0), ('Wj', 12.5)]
SINE_IDS = [f'{name}-{f:g}Hz' for name, f in SINES]


@pytest.mark.parametrize('name, f', SINES, ids=SINE_IDS)
def test_weighted_rms_of_a_sine_is_weighted_amplitude_over_root_2(name, f):
    # 60 s from rest: the start-up transient of the 0.4 Hz high pass is included.
    amplitude = 0.8
    expected = abs(frequency_weighting(name, f)) * amplitude / math.sqrt(2)
    assert weighted_rms(name, _sine(amplitude, f, 60.0), FS) == pytest.approx(
        expected, rel=0.01)


@pytest.mark.parametrize('name, f', SINES, ids=SINE_IDS)
def test_vdv_of_a_sine_is_the_closed_form(name, f):
    amplitude, duration = 1.5, 60.0
    weighted_amplitude = abs(frequency_weighting(name, f)) * amplitude
    expected = (weighted_amplitude ** 4 * 3.0 / 8.0 * duration) ** 0.25
    assert vdv(name, _sine(amplitude, f, duration), FS) == pytest.approx(expected, rel=0.01)


def test_vdv_grows_with_the_fourth_root_of_time():
    short = vdv('Wk', _sine(1.0, 5.0, 30.0), FS)
    long = vdv('Wk', _sine(1.0, 5.0, 480.0), FS)
    assert long / short == pytest.approx(16.0 ** 0.25, rel=0.002)


def test_mtvv_of_a_burst_is_the_burst_rms_not_the_overall_rms():
    f, amplitude = 5.0, 1.0
    signal_in = np.zeros(int(30.0 * FS))
    burst = _sine(amplitude, f, 3.0)
    start = int(10.0 * FS)
    signal_in[start:start + burst.size] = burst
    burst_rms = abs(frequency_weighting('Wk', f)) * amplitude / math.sqrt(2)
    assert mtvv('Wk', signal_in, FS) == pytest.approx(burst_rms, rel=0.02)
    metrics = comfort_metrics('Wk', signal_in, FS)
    assert metrics.rms == pytest.approx(burst_rms * math.sqrt(3.0 / 30.0), rel=0.02)
    assert metrics.mtvv_ratio == pytest.approx(math.sqrt(10.0), rel=0.03)


def test_comfort_metrics_of_a_sine():
    # An abrupt start would put a start-up transient 3 % above the steady peak (and the
    # first 1 s window 1.6 % above the steady r.m.s.): fade in. The weighting scales the
    # slowly faded sine by |W(f)|, so the expected values follow from the input's moments.
    accel = _faded_in_sine(1.0, 6.3, 60.0)
    gain = abs(frequency_weighting('Wk', 6.3))
    metrics = comfort_metrics('Wk', accel, FS)
    assert metrics.weighting == 'Wk'
    assert metrics.duration == pytest.approx(60.0)
    assert metrics.rms == pytest.approx(gain * rms(accel), rel=0.002)
    # A 1 s window holds 6.3 periods: its mean square of sin**2 peaks at
    # 1/2 + |sin(w tau)| / (2 w tau), 2.4 % above 1/2.
    omega_tau = 2 * math.pi * 6.3 * 1.0
    window_peak = math.sqrt(0.5 + abs(math.sin(omega_tau)) / (2 * omega_tau))
    assert metrics.mtvv == pytest.approx(gain * window_peak, rel=0.002)
    assert metrics.peak == pytest.approx(gain, rel=0.002)
    assert metrics.crest_factor == pytest.approx(1.0 / rms(accel), rel=0.003)
    fourth_moment = np.mean(accel ** 4) ** 0.25
    assert metrics.vdv == pytest.approx(gain * fourth_moment * 60.0 ** 0.25, rel=0.002)
    # Steady sine: VDV / (a_w T**0.25) = (3/8 * 4)**0.25 = 1.107; the fade-in adds 0.6 %.
    assert metrics.vdv_ratio == pytest.approx(fourth_moment / rms(accel), rel=0.003)
    assert metrics.vdv_ratio == pytest.approx(1.5 ** 0.25, rel=0.01)


def test_crest_factor_of_a_steady_sine_is_root_2():
    # Discarding nothing, a long steady part makes the fade-in's share small.
    accel = _faded_in_sine(2.0, 3.15, 600.0)
    assert crest_factor('Wd', accel, FS) == pytest.approx(math.sqrt(2), rel=0.005)


def test_running_rms_linear_and_exponential():
    fs = 100.0
    constant = np.full(500, 3.0)
    linear = running_rms(constant, fs, tau=1.0)
    assert linear.shape == (401,)
    np.testing.assert_allclose(linear, 3.0, rtol=1e-12)
    # A step into the exponential average: 3 (1 - exp(-t/tau))**0.5, t at each sample.
    exponential = running_rms(constant, fs, tau=0.5, method='exponential')
    t = (np.arange(500) + 1) / fs
    np.testing.assert_allclose(exponential, 3.0 * np.sqrt(1 - np.exp(-t / 0.5)), rtol=0.01)


def test_running_rms_rejects_short_signals_and_unknown_methods():
    with pytest.raises(ValueError, match='shorter than one integration window of 100'):
        running_rms(np.ones(99), 100.0)
    with pytest.raises(ValueError, match="method must be 'linear' or 'exponential'"):
        running_rms(np.ones(200), 100.0, method='peak')


KNOWN_SIGNALS = [
    # name, samples over whole periods, rms, peak
    ('sine', 2.0 * np.sin(2 * np.pi * np.arange(1000) / 100), 2.0 / math.sqrt(2), 2.0),
    ('square', np.where(np.arange(1000) % 100 < 50, 1.5, -1.5), 1.5, 1.5),
    ('constant', np.full(10, -4.0), 4.0, 4.0),
    ('triangle', np.abs((np.arange(1000) % 100) - 50) / 25.0 - 1.0, 1.0 / math.sqrt(3),
     1.0),
]


@pytest.mark.parametrize('samples, expected_rms, expected_peak',
                         [case[1:] for case in KNOWN_SIGNALS],
                         ids=[case[0] for case in KNOWN_SIGNALS])
def test_rms_and_peak_of_known_signals(samples, expected_rms, expected_peak):
    # The sampled triangle's mean square is (1/3 + 2/(3 * 50**2)), 0.04 % above 1/3.
    assert rms(samples) == pytest.approx(expected_rms, rel=5e-4)
    assert peak(samples) == pytest.approx(expected_peak, rel=1e-12)


def test_energy_of_a_sinusoidal_power_splits_evenly():
    fs, f, p0, periods = 1000.0, 2.0, 50.0, 10
    power = p0 * np.sin(2 * np.pi * f * np.arange(int(periods / f * fs) + 1) / fs)
    energy = energy_balance(power, fs)
    # Each half period carries p0 / (pi f); linear interpolation loses (pi f/fs)**2 / 6.
    assert energy.delivered == pytest.approx(periods * p0 / (math.pi * f), rel=1e-4)
    assert energy.absorbed == pytest.approx(periods * p0 / (math.pi * f), rel=1e-4)
    assert energy.net == pytest.approx(0.0, abs=1e-9)


def test_energy_splits_at_interpolated_zero_crossings():
    # 0.5 s intervals: 2 -> -2 crosses at the middle, -2 -> 6 at a quarter.
    energy = energy_balance([2.0, -2.0, 6.0, 6.0], fs=2.0)
    assert energy.delivered == pytest.approx(0.25 + 0.5 * 0.75 * 6 * 0.5 + 3.0)
    assert energy.absorbed == pytest.approx(0.25 + 0.5 * 0.25 * 2 * 0.5)
    assert energy.net == pytest.approx(np.trapezoid([2.0, -2.0, 6.0, 6.0], dx=0.5))


def test_energy_of_a_constant_power():
    energy = energy_balance(np.full(101, 20.0), fs=10.0)
    assert (energy.delivered, energy.absorbed) == pytest.approx((200.0, 0.0))


def test_suspension_travel_of_an_offset_sine():
    deflection = 0.01 + 0.02 * np.sin(2 * np.pi * np.arange(400) / 40)
    travel = suspension_travel(deflection)
    assert travel.peak_to_peak == pytest.approx(0.04, rel=1e-12)
    assert travel.max_abs == pytest.approx(0.03, rel=1e-12)
    assert travel.rms == pytest.approx(math.sqrt(0.01 ** 2 + 0.02 ** 2 / 2), rel=1e-12)


def test_dynamic_tire_load_relative_to_static_load():
    static = 3000.0
    deviation = np.array([1000.0, -1000.0, 1000.0, -3000.0])
    load = dynamic_tire_load(deviation, static_load=static)
    assert load.rms == pytest.approx(math.sqrt((3 * 1e6 + 9e6) / 4))
    assert load.relative_rms == pytest.approx(load.rms / static)
    assert load.relative_peak == pytest.approx(1.0)
    assert load.lift_off_fraction == pytest.approx(0.25)


def test_dynamic_tire_load_without_static_load_has_no_relative_measures():
    load = dynamic_tire_load([300.0, -400.0])
    assert load.peak == 400.0
    assert load.relative_rms is None and load.lift_off_fraction is None
    with pytest.raises(ValueError, match='static_load must be a positive number'):
        dynamic_tire_load([1.0], static_load=-5.0)
