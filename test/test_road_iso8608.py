# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
ISO 8608 random roads: their spectrum is inside their class in every octave band.

The PSD is estimated with Welch's method over 3 km sampled every 0.1 m (Nyquist 5 cycles/m,
above the road's 2.83; 410 m segments, resolution 0.0024 cycles/m, at least four bins in
the lowest octave), then the displacement
PSD is compensated by ``(n / n0)^2`` and averaged over each octave band of 0.011-2.83
cycles/m: that average must lie within the class's bounds on ``Gd(n0)`` (a factor two either
side of the class's geometric mean).

"""

from active_suspension.road import (
    class_bounds, class_psd, Iso8608Road, profile_from_params, ROAD_PROFILE_PARAMS)
from active_suspension.road import iso8608
from active_suspension.road.iso8608 import CLASS_MEAN_PSD, REFERENCE_FREQUENCY
import numpy as np
import pytest
from scipy import signal

SAMPLE_SPACING = 0.1  # [m]
ROAD_LENGTH = 3000.0  # [m]
SEGMENT_SAMPLES = 4096  # 410 m per Welch segment
OCTAVE_EDGES = 0.011 * 2.0 ** np.arange(9)  # 0.011 ... 2.816 cycles/m


def octave_levels(heights):
    """Return the compensated PSD ``Gd(n) (n / n0)^2`` averaged over each octave [m^3]."""
    frequency, psd = signal.welch(heights, fs=1.0 / SAMPLE_SPACING, nperseg=SEGMENT_SAMPLES)
    levels = []
    for low, high in zip(OCTAVE_EDGES[:-1], OCTAVE_EDGES[1:]):
        band = (frequency >= low) & (frequency < high)
        assert np.count_nonzero(band) >= 4
        levels.append(np.mean(psd[band] * (frequency[band] / REFERENCE_FREQUENCY) ** 2))
    return np.array(levels)


@pytest.mark.parametrize('road_class', ['A', 'C', 'E'])
@pytest.mark.parametrize('seed', [0, 1, 2], ids=['seed0', 'seed1', 'seed2'])
def test_psd_lies_inside_the_class_in_every_octave(road_class, seed):
    road = profile_from_params({'profile': 'iso8608', 'iso8608.road_class': road_class,
                                'iso8608.seed': seed})
    distance = np.arange(0.0, ROAD_LENGTH, SAMPLE_SPACING)
    levels = octave_levels(road.height(distance))
    lower, upper = class_bounds(road_class)
    assert np.all(levels > lower) and np.all(levels < upper), (
        f'class {road_class} seed {seed}: Gd(n0) per octave {levels} outside '
        f'[{lower:g}, {upper:g}] m^3')
    # and close to the class's mean, which the road is made of: within 30 % in every octave
    np.testing.assert_allclose(levels, CLASS_MEAN_PSD[road_class], rtol=0.3)


def test_class_table_is_iso8608():
    means = [CLASS_MEAN_PSD[c] for c in 'ABCDEFGH']
    np.testing.assert_allclose(means, 16e-6 * 4.0 ** np.arange(8), rtol=1e-12)
    assert class_bounds('B') == pytest.approx((32e-6, 128e-6))
    assert class_bounds('A')[1] == pytest.approx(32e-6)
    assert class_psd('C', 0.1) == pytest.approx(256e-6)
    assert class_psd('C', 0.2) == pytest.approx(64e-6)
    assert ROAD_PROFILE_PARAMS['iso8608.road_class'].choices == tuple('ABCDEFGH')


def test_amplitudes_follow_the_documented_formula():
    road = Iso8608Road('D', seed=5, min_frequency=0.011, max_frequency=2.83,
                       frequency_count=700)
    step = (2.83 - 0.011) / 700
    assert road.frequency_step == pytest.approx(step)
    np.testing.assert_allclose(road.amplitudes,
                               np.sqrt(2.0 * class_psd('D', road.frequencies) * step),
                               rtol=1e-12)
    # one frequency inside each bin, so the road does not repeat every 1 / dn metres
    bins = np.floor((road.frequencies - 0.011) / step)
    np.testing.assert_array_equal(bins, np.arange(700))


def test_height_variance_is_the_integral_of_the_psd():
    road = Iso8608Road('C', seed=11)
    heights = road.height(np.arange(0.0, ROAD_LENGTH, SAMPLE_SPACING))
    # integral of Gd(n0) (n / n0)^-2 from n1 to n2 = Gd(n0) n0^2 (1 / n1 - 1 / n2)
    variance = 256e-6 * REFERENCE_FREQUENCY ** 2 * (1.0 / 0.011 - 1.0 / 2.83)
    # a 3 km road holds about 33 wavelengths of the longest component: 20 %
    assert np.var(heights) == pytest.approx(variance, rel=0.2)


def test_same_seed_same_road_bit_for_bit():
    distance = np.linspace(-10.0, 2000.0, 4001)
    params = {'profile': 'iso8608', 'iso8608.road_class': 'E', 'iso8608.seed': 42}
    first = profile_from_params(params).sample(distance)
    second = profile_from_params(dict(params)).sample(distance)
    np.testing.assert_array_equal(first[0], second[0])
    np.testing.assert_array_equal(first[1], second[1])
    other = profile_from_params({**params, 'iso8608.seed': 43}).height(distance)
    assert np.max(np.abs(other - first[0])) > 0.01


def test_a_height_does_not_depend_on_the_other_distances_evaluated_with_it():
    road = Iso8608Road('C', seed=3)
    distance = np.linspace(0.0, 500.0, 5001)
    together, together_slope = road.sample(distance)
    for index in range(0, distance.size, 617):
        pair = road.sample(np.array([distance[index], distance[index] - 4.0]))
        assert pair[0][0] == together[index]
        assert pair[1][0] == together_slope[index]
        assert road.height(distance[index]) == together[index]


def test_random_road_starts_at_zero_height_and_is_flat_before():
    road = Iso8608Road('F', seed=1, start_distance=20.0)
    np.testing.assert_array_equal(road.height([0.0, 10.0, 19.9]), [0.0, 0.0, 0.0])
    assert road.height(20.0) == pytest.approx(0.0, abs=1e-15)
    # continuous at the start: rising from zero with the slope the profile reports
    step = 1e-6
    assert road.height(20.0 + step) / step == pytest.approx(road.slope(20.0), rel=1e-3)


def test_invalid_band_is_refused():
    with pytest.raises(ValueError, match='min_frequency < max_frequency'):
        Iso8608Road('A', min_frequency=2.0, max_frequency=1.0)
    with pytest.raises(ValueError, match="unknown ISO 8608 class 'I'"):
        Iso8608Road('I')


def test_the_hold_nodes_equal_the_direct_sum():
    """sample_offsets (Taylor about anchors) against sample at the shifted distances."""
    road = Iso8608Road('C', seed=4, frequency_count=500, start_distance=2.0)
    distance = np.random.default_rng(3).uniform(-1.0, 600.0, (400, 2))
    offsets = np.array([0.0, 0.0013, 0.0091, 0.017])
    height, slope = road.sample_offsets(distance, offsets)
    expected_height, expected_slope = road.sample(distance[..., None] + offsets)
    assert height.shape == (400, 2, 4)
    for got, expected in ((height, expected_height), (slope, expected_slope)):
        np.testing.assert_allclose(got, expected, rtol=0,
                                   atol=1e-12 * np.max(np.abs(expected)))
    assert np.all(height[distance[..., None] + offsets < 2.0] == 0.0)
    # beyond MAX_ANGLE the sinusoids are summed directly: the same answer
    far = road.sample_offsets(np.array([1e5]), offsets)
    np.testing.assert_array_equal(far[0], road.sample(1e5 + offsets)[0][None])


def test_anchor_phases_equal_the_sines_and_cosines_of_the_angles():
    """The blocks' angle addition against cos and sin of each anchor's angle."""
    road = Iso8608Road('C', seed=6)
    w, phases = road._wavenumbers, road.phases
    spacing, first, count = 2.0 ** -2, -3, 2 * iso8608.BLOCK_ANCHORS + 5
    cos_a, sin_a = iso8608.anchor_phases(w, phases, first, count, spacing)
    angle = np.multiply.outer((first + np.arange(count) * iso8608.FINE_ANCHORS) * spacing, w)
    angle += phases
    assert cos_a.shape == sin_a.shape == (count, w.size)
    # both round the angle, about 1e-16 of it (here up to 1800 rad); the turns' products
    # add under 1e-14
    for got, expected in ((cos_a, np.cos(angle)), (sin_a, np.sin(angle))):
        assert np.all(np.abs(got - expected) <= 1e-14 + 4e-16 * np.abs(angle))
    stacked = iso8608.anchor_phases(np.stack([w, w]), np.stack([phases, phases]), first,
                                    count, spacing)
    np.testing.assert_array_equal(stacked[0][1], cos_a)
    np.testing.assert_array_equal(stacked[1][1], sin_a)
