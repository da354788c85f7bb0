# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""ISO 2631-1 frequency weightings: the analogue definition against Table 3, and the filter."""

import math

from active_suspension.metrics import frequency_weighting
from active_suspension.metrics import weight_signal
from active_suspension.metrics import weighting
from active_suspension.metrics import weighting_laplace
from active_suspension.metrics import weighting_sos
from active_suspension.metrics import WEIGHTINGS
import numpy as np
import pytest
from scipy import signal

# ISO 2631-1:1997 Table 3, weighting factors x 1000 at the nominal one-third-octave
# centre frequencies [Hz].
TABLE3_WK = {
    0.5: 418, 0.63: 459, 0.8: 477, 1.0: 482, 1.25: 484, 1.6: 494, 2.0: 531, 2.5: 631,
    3.15: 804, 4.0: 967, 5.0: 1039, 6.3: 1054, 8.0: 1036, 10.0: 988, 12.5: 902, 16.0: 768,
    20.0: 636, 25.0: 513, 31.5: 405, 40.0: 314, 50.0: 246, 63.0: 186, 80.0: 132,
}
# Wd at 10 Hz: the value we were handed from memory, 212, disagrees with the Annex A
# formula by 4.9 % (201.7), and with its neighbours, which fall as 2 Hz / f above 4 Hz
# (253 at 8 Hz, 161 at 12.5 Hz, so about 202 at 10 Hz). Every other band agrees within
# 0.4 %; we take 212 for a slip and test 202 (not checked against a printed table).
TABLE3_WD = {
    0.5: 853, 0.63: 944, 0.8: 992, 1.0: 1011, 1.25: 1008, 1.6: 968, 2.0: 890, 2.5: 776,
    3.15: 642, 4.0: 512, 5.0: 409, 6.3: 323, 8.0: 253, 10.0: 202, 12.5: 161, 16.0: 125,
    20.0: 100, 25.0: 80.0, 31.5: 63.2, 40.0: 49.4, 50.0: 38.8, 63.0: 29.5, 80.0: 21.1,
}
TABLE3 = [(name, f, factor) for name, table in (('Wk', TABLE3_WK), ('Wd', TABLE3_WD))
          for f, factor in table.items()]
TABLE3_IDS = [f'{name}-{f:g}Hz' for name, f, _ in TABLE3]


def _last_digit(factor):
    """Return the unit of the third significant digit of a table entry (x 1000)."""
    return 10.0 ** (math.floor(math.log10(factor)) - 2)


@pytest.mark.parametrize('name, f, factor', TABLE3, ids=TABLE3_IDS)
def test_weighting_matches_table3_within_2_percent(name, f, factor):
    magnitude = abs(frequency_weighting(name, f)) * 1000.0
    assert magnitude == pytest.approx(factor, rel=0.02)


@pytest.mark.parametrize('name, f, factor', TABLE3, ids=TABLE3_IDS)
def test_weighting_matches_table3_to_its_printed_precision(name, f, factor):
    # Stricter than the 2 %: the table is the formula to one count of its third
    # significant digit (largest difference 0.7 count, Wk at 16 Hz: 768.7 for 768).
    magnitude = abs(frequency_weighting(name, f)) * 1000.0
    assert abs(magnitude - factor) <= _last_digit(factor)


@pytest.mark.parametrize('name', sorted(WEIGHTINGS))
def test_laplace_form_has_the_same_response(name):
    f = np.geomspace(0.01, 400.0, 200)
    num, den = weighting_laplace(name)
    _, response = signal.freqs(num, den, worN=2.0 * np.pi * f)
    np.testing.assert_allclose(response, frequency_weighting(name, f), rtol=1e-9)


def test_wb_equals_bs6841_form_with_unnormalised_step():
    # BS 6841 writes the step without (f5/f6)**2 and uses K = 0.4 instead of 1.024.
    f = np.geomspace(0.1, 200.0, 100)
    s = 2j * np.pi * f
    w1, w2, w3, w4, w5, w6 = (2 * np.pi * x for x in (0.4, 100.0, 16.0, 16.0, 2.5, 4.0))
    q = 1 / math.sqrt(2)
    band = (s ** 2 / (s ** 2 + w1 / q * s + w1 ** 2)) / (1 + s / (q * w2) + (s / w2) ** 2)
    transition = (1 + s / w3) / (1 + s / (0.55 * w4) + (s / w4) ** 2)
    step = (1 + s / (0.9 * w5) + (s / w5) ** 2) / (1 + s / (0.95 * w6) + (s / w6) ** 2)
    np.testing.assert_allclose(frequency_weighting('Wb', f), 0.4 * band * transition * step,
                               rtol=1e-12)


def test_unknown_weighting_names_the_known_ones():
    with pytest.raises(ValueError, match=r"unknown frequency weighting 'Wz' \(known: Wk, Wd"):
        frequency_weighting('Wz', 1.0)


def _steady_state_response(name, f, fs, oversample=8, settle=20.0, measure=20.0):
    """Return the complex gain of the filter for a sine at f, by lock-in over whole periods."""
    periods = max(1, int(measure * f))
    n_measure = int(round(periods / f * fs))
    t = np.arange(int(settle * fs) + n_measure) / fs
    x = np.sin(2 * np.pi * f * t)
    y = weight_signal(name, x, fs, oversample=oversample)
    reference = np.exp(-2j * np.pi * f * t[-n_measure:])
    return np.sum(y[-n_measure:] * reference) / np.sum(x[-n_measure:] * reference)


FILTER_CASES = [(name, f, 1000.0) for name in ('Wk', 'Wd', 'Wc', 'We', 'Wj', 'Wb')
                for f in (0.5, 2.0, 6.3, 16.0, 40.0, 100.0)]
FILTER_CASES += [('Wk', f, 200.0) for f in (1.0, 8.0, 20.0)]
FILTER_CASES += [('Wf', f, 20.0) for f in (0.1, 0.2, 0.5, 1.0, 2.0)]


@pytest.mark.parametrize('name, f, fs', FILTER_CASES,
                         ids=[f'{n}-{f:g}Hz-fs{fs:g}' for n, f, fs in FILTER_CASES])
def test_digital_filter_matches_analogue_up_to_a_tenth_of_fs(name, f, fs):
    # Required: 1 % in magnitude up to fs/10; the design gives < 0.1 % and < 0.3 deg.
    settle = 60.0 if name == 'Wf' else 20.0
    gain = _steady_state_response(name, f, fs, settle=settle)
    analogue = complex(frequency_weighting(name, f))
    assert abs(gain) / abs(analogue) == pytest.approx(1.0, abs=0.002)
    assert math.degrees(abs(np.angle(gain / analogue))) < 0.5


@pytest.mark.parametrize('f, tolerance', [(1.0, 0.001), (25.0, 0.002), (100.0, 0.04)],
                         ids=['1Hz', 'fs/40', 'fs/10'])
def test_causal_filter_at_fs_keeps_its_documented_accuracy(f, tolerance):
    fs = 1000.0
    _, response = signal.sosfreqz(weighting_sos('Wk', fs), worN=[f], fs=fs)
    ratio = abs(response[0]) / abs(frequency_weighting('Wk', f))
    assert ratio == pytest.approx(1.0, abs=tolerance)


def test_causal_filter_is_causal():
    impulse = np.zeros(2000)
    impulse[1000] = 1.0
    response = weight_signal('Wk', impulse, 1000.0, oversample=1)
    assert np.all(response[:1000] == 0.0)
    assert response[1000] != 0.0


def test_weighted_signal_keeps_length_and_rejects_bad_input():
    assert weight_signal('Wd', np.ones(777), 100.0).shape == (777,)
    with pytest.raises(ValueError, match='sampling rate fs must be a positive'):
        weight_signal('Wk', np.ones(10), 0.0)
    with pytest.raises(ValueError, match='signal must be 1-D'):
        weight_signal('Wk', np.ones((3, 3)), 100.0)
    with pytest.raises(ValueError, match='signal contains non-finite'):
        weight_signal('Wk', [0.0, math.nan], 100.0)
    with pytest.raises(ValueError, match='oversample must be a positive integer'):
        weight_signal('Wk', np.ones(10), 100.0, oversample=0)


@pytest.mark.parametrize('factor', [2, 8, 16])
@pytest.mark.parametrize('length', [1, 5, 37, 10001])
def test_polyphase_resampling_equals_resample_poly(factor, length):
    """Interpolate and decimate: resample_poly's sums in another order, equal to rounding."""
    fir = weighting._interpolation_fir(factor)
    x = np.random.default_rng(length).standard_normal(length)
    expected = signal.resample_poly(x, factor, 1, window=fir)
    got = weighting.interpolate(x, factor, fir)
    assert got.shape == expected.shape
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-14 * np.max(np.abs(expected)))
    fast = np.random.default_rng(length + 1).standard_normal(factor * length + factor // 2)
    expected = signal.resample_poly(fast, 1, factor, window=fir)
    got = weighting.decimate(fast, factor, fir)
    assert got.shape == expected.shape
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-14 * np.max(np.abs(expected)))


@pytest.mark.parametrize('oversample', [1, 2, 8])
def test_signals_weighted_together_equal_each_weighted_alone(oversample):
    """weight_signals: each row as weight_signal weights it, to 1e-14 of its peak."""
    rng = np.random.default_rng(3)
    rows = rng.standard_normal((3, 2500)) * np.array([[1.0], [1e-3], [50.0]])
    got = weighting.weight_signals('Wk', rows, 1000.0, oversample)
    for row, weighted in zip(rows, got):
        expected = weight_signal('Wk', row, 1000.0, oversample)
        np.testing.assert_allclose(weighted, expected, rtol=0,
                                   atol=1e-14 * np.max(np.abs(expected)))
    with pytest.raises(AssertionError):         # a 0.1 % error is caught
        np.testing.assert_allclose(got[0] * 1.001, weight_signal('Wk', rows[0], 1000.0,
                                                                 oversample),
                                   rtol=0, atol=1e-14 * np.max(np.abs(got[0])))
    with pytest.raises(ValueError, match='2-D'):
        weighting.weight_signals('Wk', rows[0], 1000.0)


@pytest.mark.parametrize('oversample, fs, length', [(8, 1000.0, 2500), (2, 1000.0, 777),
                                                    (8, 50.0, 400)])
def test_the_compiled_filter_of_rows_gives_the_numpy_numbers(oversample, fs, length):
    """
    weight_signals(compiled=True): the numpy path's numbers, to 1e-14 of each row's peak.

    The compiled SOS filter is sosfilt's operations in its order: the same numbers.

    """
    assert weighting.rows_kernel() is not None, 'numba (requirements.txt) must compile it'
    rng = np.random.default_rng(length)
    rows = rng.standard_normal((5, length)) * np.array([[1.0], [1e-3], [50.0], [2.0], [7.0]])
    rows[3] += np.sin(np.arange(length) * 0.01)
    for name in ('Wk', 'Wd'):
        expected = weighting.weight_signals(name, rows, fs, oversample)
        got = weighting.weight_signals(name, rows, fs, oversample, compiled=True)
        single = weighting.weight_signals(name, rows[1:2], fs, oversample, compiled=True)
        for row, value in list(zip(got, expected)) + [(single[0], expected[1])]:
            np.testing.assert_allclose(row, value, rtol=0, atol=1e-14 * np.max(np.abs(value)))
        sos = weighting.weighting_sos(name, fs * oversample)
        filtered = np.empty_like(rows)
        weighting.rows_kernel()(rows, sos, filtered)
        np.testing.assert_array_equal(filtered, signal.sosfilt(sos, rows, axis=-1))
