# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Road profiles, their parameters, the distance integrator and the axle sampler (no ROS).

Tolerances: heights to 1e-12 m (float round-off of closed forms, far below any road
feature), distances to 1e-9 m (the edge tolerance of the discontinuous profiles).

"""

import math
from pathlib import Path

from active_suspension.params import Param, ParameterError
from active_suspension.road import (
    AxleSampler, DistanceIntegrator, EDGE_TOLERANCE, Haversine, load_csv_profile,
    profile_from_params, PROFILE_TYPES, Pulse, register_profile, ROAD_PROFILE_PARAMS)
from active_suspension.scenario import load_scenario
from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pyopencrg
import pytest
from scipy import integrate


def drive(speed, rate_hz, duration, initial_distance=0.0):
    """Return sample times and front-axle distances of a constant-speed drive."""
    integrator = DistanceIntegrator(initial_distance)
    integrator.add(0.0, speed)
    times = np.arange(int(round(duration * rate_hz)) + 1) / rate_hz
    return times, np.array([integrator.distance(t) for t in times])


# --- the seed paper's pulse -------------------------------------------------------------

@pytest.mark.parametrize('speed, rate_hz, length, wheelbase', [
    (10.0, 1000.0, 1.0, 4.0),
    (5.0, 1000.0, 1.0, 4.0),
    (20.0, 1000.0, 1.0, 2.5),
    (10.0, 500.0, 0.3, 4.0),
    (7.0, 1000.0, 0.7, 2.8),
], ids=['paper-10mps-1kHz', '5mps', '20mps-short-wheelbase', '500Hz-0.3m', '7mps-0.7m'])
def test_pulse_lasts_length_over_speed_at_each_axle(speed, rate_hz, length, wheelbase):
    amplitude = 0.05
    profile = profile_from_params({'profile': 'pulse', 'pulse.amplitude': amplitude,
                                   'pulse.length': length, 'pulse.start_distance': 1.0})
    sampler = AxleSampler(profile, wheelbase)
    times, distances = drive(speed, rate_hz, duration=(1.0 + length + wheelbase) / speed + 0.1)
    heights = np.array([sampler.sample(x, speed)[0] for x in distances])
    on_front = np.flatnonzero(heights[:, 0] != 0.0)
    on_rear = np.flatnonzero(heights[:, 1] != 0.0)

    expected_samples = round(length / speed * rate_hz)
    assert on_front.size == expected_samples
    assert on_rear.size == expected_samples
    assert np.all(heights[on_front, 0] == amplitude)
    assert np.all(heights[on_rear, 1] == amplitude)
    # contiguous, starting when the front axle reaches 1 m
    assert np.array_equal(on_front, np.arange(on_front[0], on_front[0] + expected_samples))
    assert on_front[0] == round(1.0 / speed * rate_hz)
    # the rear axle sees the same bump wheelbase / speed later, to the sample
    assert on_rear[0] - on_front[0] == round(wheelbase / speed * rate_hz)


def test_pulse_edges_are_snapped_to_the_float_nearest_the_edge():
    pulse = Pulse(0.05, 1.0, 1.0)
    # 1.0 -+ 1 ulp is on the start edge (on the bump); 2.0 -+ 1 ulp is on the end edge
    # (off the bump, half-open interval); 1e-6 m inside or outside is not snapped.
    distances = np.array([0.9999999999999998, 1.0, 1.0000000000000002, 1.9999999999999998,
                          2.0, 2.0000000000000004, 1.0 - 1e-6, 2.0 - 1e-6])
    expected = [0.05, 0.05, 0.05, 0.0, 0.0, 0.0, 0.0, 0.05]
    np.testing.assert_array_equal(pulse.height(distances), expected)
    assert EDGE_TOLERANCE == pytest.approx(1e-9)
    np.testing.assert_array_equal(pulse.slope(distances), np.zeros(distances.size))


def test_profiles_keep_the_shape_of_their_input():
    for kind in PROFILE_TYPES:
        if kind in ('csv', 'opencrg'):
            continue
        profile = profile_from_params({'profile': kind})
        grid = np.linspace(0.0, 12.0, 24).reshape(2, 3, 4)
        height, slope = profile.sample(grid)
        assert height.shape == slope.shape == grid.shape, kind
        assert np.ndim(profile.height(1.5)) == 0, kind
        np.testing.assert_array_equal(profile.height(grid)[1, 2], profile.height(grid[1, 2]))


# --- closed forms -----------------------------------------------------------------------

def test_haversine_matches_its_closed_form():
    amplitude, length, start = 0.08, 2.5, 3.0
    profile = profile_from_params({
        'profile': 'haversine', 'haversine.amplitude': amplitude,
        'haversine.length': length, 'haversine.start_distance': start})
    x = np.linspace(0.0, 8.0, 8001)
    xi = x - start
    on = (xi >= 0.0) & (xi < length)
    expected = np.where(on, amplitude / 2.0 * (1.0 - np.cos(2.0 * np.pi * xi / length)), 0.0)
    expected_slope = np.where(
        on, amplitude * np.pi / length * np.sin(2.0 * np.pi * xi / length), 0.0)
    height, slope = profile.sample(x)
    np.testing.assert_allclose(height, expected, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(slope, expected_slope, rtol=0.0, atol=1e-12)
    assert profile.height(start + length / 2.0) == pytest.approx(amplitude, abs=1e-15)
    assert height.min() == 0.0


def test_pothole_is_a_haversine_dip():
    profile = profile_from_params({'profile': 'pothole', 'pothole.depth': 0.04,
                                   'pothole.length': 0.5, 'pothole.start_distance': 2.0})
    reference = Haversine(-0.04, 0.5, 2.0)
    x = np.linspace(1.5, 3.0, 301)
    np.testing.assert_array_equal(profile.height(x), reference.height(x))
    assert profile.height(2.25) == pytest.approx(-0.04, abs=1e-15)
    assert profile.height(x).max() == 0.0


def test_chirp_matches_its_closed_form_and_sweeps_its_band():
    amplitude, n0, n1, length, start = 0.02, 0.1, 1.5, 60.0, 5.0
    profile = profile_from_params({
        'profile': 'chirp', 'chirp.amplitude': amplitude, 'chirp.start_frequency': n0,
        'chirp.end_frequency': n1, 'chirp.length': length, 'chirp.start_distance': start})
    x = np.linspace(0.0, 70.0, 140001)
    xi = x - start
    on = (xi >= 0.0) & (xi < length)
    phase = 2.0 * np.pi * (n0 * xi + (n1 - n0) * xi ** 2 / (2.0 * length))
    frequency = n0 + (n1 - n0) * xi / length
    height, slope = profile.sample(x)
    np.testing.assert_allclose(height, np.where(on, amplitude * np.sin(phase), 0.0),
                               rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(
        slope, np.where(on, amplitude * 2.0 * np.pi * frequency * np.cos(phase), 0.0),
        rtol=0.0, atol=1e-12)
    # the number of cycles is the integral of the spatial frequency: (n0 + n1) / 2 * length
    upward_crossings = np.count_nonzero((height[:-1] < 0.0) & (height[1:] >= 0.0) & on[1:])
    assert upward_crossings == pytest.approx((n0 + n1) / 2.0 * length, abs=1.0)


def test_trapezoid_is_a_speed_table():
    profile = profile_from_params({'profile': 'trapezoid'})
    table = ROAD_PROFILE_PARAMS.defaults()
    height = table['trapezoid.height']
    ramp, plateau = table['trapezoid.ramp_length'], table['trapezoid.plateau_length']
    start = table['trapezoid.start_distance']
    assert (height, ramp, plateau) == (0.075, 1.8, 3.0)
    x = np.linspace(start - 1.0, start + 2 * ramp + plateau + 1.0, 100001)
    z, slope = profile.sample(x)
    assert z.max() == pytest.approx(height, abs=1e-15)
    # the cross-section area is height * (ramp + plateau)
    assert integrate.trapezoid(z, x) == pytest.approx(height * (ramp + plateau), rel=1e-6)
    assert profile.height(start + ramp / 2.0) == pytest.approx(height / 2.0, abs=1e-15)
    np.testing.assert_array_equal(np.unique(np.round(slope / (height / ramp), 9)), [-1, 0, 1])


def test_step_and_sine():
    step = profile_from_params({'profile': 'step', 'step.height': -0.03,
                                'step.start_distance': 2.0})
    np.testing.assert_array_equal(step.height([1.0, 1.9999999999999998, 2.0, 50.0]),
                                  [0.0, -0.03, -0.03, -0.03])
    sine = profile_from_params({'profile': 'sine', 'sine.amplitude': 0.01,
                                'sine.wavelength': 4.0, 'sine.start_distance': 1.0})
    np.testing.assert_allclose(sine.height([0.0, 1.0, 2.0, 3.0, 4.0]),
                               [0.0, 0.0, 0.01, 0.0, -0.01], atol=1e-15)
    assert sine.slope(1.0) == pytest.approx(0.01 * 2.0 * np.pi / 4.0, rel=1e-12)


@pytest.mark.parametrize('kind', ['haversine', 'trapezoid', 'pothole', 'sine', 'chirp',
                                  'iso8608', 'composite'])
def test_slope_is_the_derivative_of_height(kind):
    params = {'profile': kind, 'trapezoid.start_distance': 0.3,
              'composite.segments': 'sine, haversine', 'composite.starts': [0.0, 6.0]}
    profile = profile_from_params(params)
    step = 1e-6
    x = np.linspace(0.05, 11.0, 997)
    kinks = np.array([0.3, 2.1, 5.1, 6.9, 6.0, 1.0, 2.0, 1.6, 7.0])
    x = x[np.min(np.abs(x[:, None] - kinks[None, :]), axis=1) > 10 * step]
    central = (profile.height(x + step) - profile.height(x - step)) / (2.0 * step)
    # central differences over 2 um: error below 1e-7 m/m for these curvatures
    np.testing.assert_allclose(profile.slope(x), central, rtol=0.0, atol=1e-6)


# --- files ------------------------------------------------------------------------------

def test_csv_profile_round_trips(tmp_path):
    distances = np.array([0.0, 0.5, 1.25, 2.0, 10.0])
    heights = np.array([0.0, 0.012, -0.004, 0.0305, 0.001])
    path = tmp_path / 'measured.csv'
    rows = '\n'.join(f'{float(d)!r},{float(h)!r}' for d, h in zip(distances, heights))
    path.write_text('# measured with a profilometer\ndistance_m,height_m\n' + rows + '\n')
    profile = profile_from_params({'profile': 'csv', 'csv.file': str(path)})
    np.testing.assert_array_equal(profile.height(distances), heights)
    middle = (distances[:-1] + distances[1:]) / 2.0
    np.testing.assert_allclose(profile.height(middle), (heights[:-1] + heights[1:]) / 2.0,
                               rtol=0.0, atol=1e-15)
    np.testing.assert_allclose(profile.slope(middle), np.diff(heights) / np.diff(distances),
                               rtol=1e-12)
    # ends held, flat
    np.testing.assert_array_equal(profile.sample([-5.0, 20.0])[0], [heights[0], heights[-1]])
    np.testing.assert_array_equal(profile.sample([-5.0, 20.0])[1], [0.0, 0.0])


def test_csv_profile_reads_whitespace_separated_rows(tmp_path):
    path = tmp_path / 'spaces.csv'
    path.write_text('0.0 0.0\n1.0   0.02\n\n2.0\t0.0\n')
    np.testing.assert_allclose(load_csv_profile(path).height([0.5, 1.5]), [0.01, 0.01],
                               atol=1e-15)


@pytest.mark.parametrize('text, problem', [
    ('distance,height\n0,0\n1,0.1\n1,0.2\n', r'line 4: distance 1 m is not greater'),
    ('0,0\n2,0.1\n1,0.2\n', r'line 3: distance 1 m is not greater than the previous one, 2 m'),
    ('0,0\n1,abc\n', r'line 2: expected two numbers'),
    ('0,0\n1,0.1,7\n', r'line 2: expected two numbers'),
    ('0,0\n1,nan\n', r'line 2: distance and height must be finite'),
    ('distance,height\n0,0\n', r'needs at least two rows'),
    ('', r'needs at least two rows'),
], ids=['repeated-distance', 'decreasing', 'not-a-number', 'three-columns', 'nan', 'one-row',
        'empty'])
def test_bad_csv_is_refused_naming_file_and_line(tmp_path, text, problem):
    path = tmp_path / 'bad.csv'
    path.write_text(text)
    with pytest.raises(ParameterError, match=r'^csv\.file: .*bad\.csv.*' + problem):
        profile_from_params({'profile': 'csv', 'csv.file': str(path)})


def test_opencrg_file_is_read_back_to_its_heights(tmp_path):
    u = np.arange(0.0, 30.0001, 0.05)
    v = np.arange(-1.5, 1.5001, 0.1)
    grid = (0.01 * np.sin(2.0 * np.pi * u / 3.0)[:, None] + 0.002 * v[None, :]
            + 0.03 * ((u > 10.0) & (u < 11.0))[:, None])
    path = tmp_path / 'road.crg'
    pyopencrg.CrgRoad(grid, u_inc=0.05, v=v).save(str(path), fmt='KDBI')
    profile = profile_from_params({'profile': 'opencrg', 'opencrg.file': str(path),
                                   'opencrg.lateral_offset': 0.8})
    column = int(np.argmin(np.abs(v - 0.8)))
    np.testing.assert_allclose(profile.height(u), grid[:, column], rtol=0.0, atol=1e-12)
    # between the cross sections, OpenCRG's own evaluation
    road = pyopencrg.read(str(path))
    between = np.random.default_rng(4).uniform(0.0, 30.0, 500)
    np.testing.assert_allclose(profile.height(between), road.uv_to_z(between, 0.8),
                               rtol=0.0, atol=1e-12)


def test_opencrg_errors_name_the_parameter(tmp_path):
    with pytest.raises(ParameterError, match=r'^opencrg\.file: cannot read .*missing\.crg'):
        profile_from_params({'profile': 'opencrg', 'opencrg.file': str(tmp_path / 'missing.crg')})
    garbage = tmp_path / 'garbage.crg'
    garbage.write_text('not a crg file\n')
    with pytest.raises(ParameterError, match=r'^opencrg\.file: .*not a usable OpenCRG file'):
        profile_from_params({'profile': 'opencrg', 'opencrg.file': str(garbage)})
    path = tmp_path / 'narrow.crg'
    pyopencrg.CrgRoad(np.zeros((11, 3)), u_inc=0.1, v=[-0.5, 0.0, 0.5]).save(str(path))
    with pytest.raises(ParameterError,
                       match=r'^opencrg\.lateral_offset: 2 m is outside the road'):
        profile_from_params({'profile': 'opencrg', 'opencrg.file': str(path),
                             'opencrg.lateral_offset': 2.0})


# --- composite --------------------------------------------------------------------------

def test_composite_lays_segments_end_to_end():
    params = {'profile': 'composite', 'composite.segments': 'flat, pulse, sine, pulse',
              'composite.starts': [0.0, 10.0, 20.0, 40.0],
              'pulse.start_distance': 1.0, 'pulse.length': 1.0, 'pulse.amplitude': 0.05,
              'sine.amplitude': 0.01, 'sine.wavelength': 4.0, 'sine.start_distance': 0.0}
    profile = profile_from_params(params)
    np.testing.assert_array_equal(profile.height([-1.0, 5.0, 10.5, 11.0, 11.9, 12.0]),
                                  [0.0, 0.0, 0.0, 0.05, 0.05, 0.0])
    np.testing.assert_allclose(profile.height([21.0, 23.0]), [0.01, -0.01], atol=1e-15)
    np.testing.assert_array_equal(profile.height([39.9, 41.0, 41.5, 42.0]),
                                  [profile.height(39.9), 0.05, 0.05, 0.0])
    assert profile.height(39.9) != 0.0


@pytest.mark.parametrize('params, problem', [
    ({'profile': 'composite', 'composite.segments': 'flat, bump',
      'composite.starts': [0.0, 1.0]}, r"^composite\.segments: unknown profile type 'bump'"),
    ({'profile': 'composite', 'composite.segments': 'flat, composite',
      'composite.starts': [0.0, 1.0]}, r'^composite\.segments: a composite cannot contain'),
    ({'profile': 'composite', 'composite.segments': 'flat, , pulse',
      'composite.starts': [0.0, 1.0, 2.0]}, r'^composite\.segments: .* not a comma-separated'),
    ({'profile': 'composite', 'composite.segments': 'flat, pulse',
      'composite.starts': [0.0]}, r'^composite\.starts: 1 start distances for 2 segments'),
    ({'profile': 'composite', 'composite.segments': 'flat, pulse',
      'composite.starts': [5.0, 5.0]}, r'^composite\.starts: 5 m does not come after 5 m'),
    ({'profile': 'wobbly'}, r"road_profile\.profile: 'wobbly' is not one of"),
    ({'profile': 'pulse', 'pulse.length': -1.0},
     r'road_profile\.pulse\.length: -1 is below the minimum'),
    ({'profile': 'haversine', 'haversine.length': 0.0},
     r'road_profile\.haversine\.length: 0 is below the minimum'),
    ({'pulse.lenght': 1.0}, r'road_profile\.pulse\.lenght: unknown parameter'),
    ({'profile': 'csv'}, r'^csv\.file: no file given'),
    ({'profile': 'csv', 'csv.file': '/nonexistent/road.csv'},
     r'^csv\.file: cannot read /nonexistent/road\.csv: No such file'),
    ({'profile': 'iso8608', 'iso8608.min_frequency': 3.0},
     r'^iso8608\.max_frequency: 2\.83 cycles/m must be above iso8608\.min_frequency'),
    ({'profile': 'iso8608', 'iso8608.road_class': 'Z'},
     r"road_profile\.iso8608\.road_class: 'Z' is not one of: A, B"),
], ids=['unknown-segment', 'nested', 'empty-segment', 'starts-count', 'starts-order',
        'unknown-profile', 'negative-length', 'zero-length', 'unknown-parameter', 'no-csv',
        'missing-csv', 'iso-band', 'iso-class'])
def test_invalid_parameters_raise_naming_the_parameter(params, problem):
    with pytest.raises(ParameterError, match=problem):
        profile_from_params(params)


# --- the parameter table ----------------------------------------------------------------

def test_every_profile_type_has_its_parameters_and_every_number_a_unit():
    names = [param.name for param in ROAD_PROFILE_PARAMS]
    for kind in PROFILE_TYPES:
        if kind != 'flat':
            assert any(name.startswith(kind + '.') for name in names), kind
    for param in ROAD_PROFILE_PARAMS:
        if param.type in (float, list):
            assert param.description.rstrip().endswith(']'), param.name
            assert param.min is not None and param.max is not None, param.name
        param.check(param.default)
    for name in ('rate_hz', 'speed_source', 'wheelbase', 'initial_distance'):
        assert ROAD_PROFILE_PARAMS[name].read_only, name
    assert not ROAD_PROFILE_PARAMS['speed'].read_only
    defaults = ROAD_PROFILE_PARAMS.defaults()
    assert (defaults['pulse.amplitude'], defaults['pulse.length'],
            defaults['pulse.start_distance']) == (0.05, 1.0, 1.0)
    assert (defaults['speed'], defaults['wheelbase'], defaults['rate_hz']) == (10.0, 4.0, 1000.0)


def test_every_registered_type_is_a_choice_of_the_table_with_its_parameter_group():
    assert ROAD_PROFILE_PARAMS['profile'].choices == tuple(PROFILE_TYPES)
    for name, spec in PROFILE_TYPES.items():
        assert spec.name == name
        for param in spec.parameters:
            assert ROAD_PROFILE_PARAMS[param.name] is param, param.name
    segments = [name for name, spec in PROFILE_TYPES.items() if spec.segment]
    assert segments == [name for name in PROFILE_TYPES if name != 'composite']
    with pytest.raises(ParameterError, match=r'\(known: ' + ', '.join(segments) + r'\)$'):
        profile_from_params({'profile': 'composite', 'composite.segments': 'flat, bump'})


def test_a_second_registration_and_a_parameter_outside_the_group_are_refused():
    with pytest.raises(ValueError, match="profile 'pulse': registered twice"):
        register_profile('pulse', lambda params: None)
    with pytest.raises(ValueError, match=r"profile 'ramp': parameter 'pulse\.slope' is not in "
                                         r'its group ramp\.\*'):
        register_profile('ramp', lambda params: None,
                         [Param('pulse.slope', float, 0.1, 'Slope [m/m]')])
    assert 'ramp' not in PROFILE_TYPES and PROFILE_TYPES['pulse'].build({
        'pulse.amplitude': 0.1, 'pulse.length': 1.0, 'pulse.start_distance': 0.0}).height(0.5) \
        == 0.1


# --- distance and axles -----------------------------------------------------------------

def test_distance_is_the_trapezoid_integral_of_a_piecewise_linear_speed():
    times = np.array([0.0, 0.5, 1.0, 1.0, 2.5, 3.0])
    speeds = np.array([0.0, 4.0, 10.0, 6.0, 6.0, -2.0])
    integrator = DistanceIntegrator(initial_distance=7.0)
    for time, speed in zip(times, speeds):
        assert integrator.add(time, speed)
    queries = np.linspace(-1.0, 4.0, 101)

    # the same integral by adaptive quadrature of the interpolated speed, sample interval by
    # sample interval (the step at t = 1 s is a discontinuity), held after the last sample
    def integral(t):
        total = 7.0
        for k in range(len(times) - 1):
            a, b = times[k], min(t, times[k + 1])
            if b > a:
                total += integrate.quad(
                    lambda s: np.interp(s, times[k:k + 2], speeds[k:k + 2]), a, b)[0]
        return total + speeds[-1] * max(t - times[-1], 0.0)

    for t in queries:
        assert integrator.distance(t) == pytest.approx(integral(t), abs=1e-9), t
    assert integrator.speed(0.75) == pytest.approx(7.0)
    assert integrator.speed(1.0) == 6.0
    assert integrator.speed(10.0) == -2.0
    assert integrator.speed(-1.0) == 0.0


@settings(max_examples=60, deadline=None)
@given(steps=st.lists(st.tuples(st.floats(0.001, 0.2), st.floats(-30.0, 30.0)),
                      min_size=1, max_size=40),
       initial=st.floats(-100.0, 100.0))
def test_distance_at_sample_times_is_the_cumulative_trapezoid(steps, initial):
    times = np.concatenate([[0.0], np.cumsum([dt for dt, _ in steps])])
    speeds = np.concatenate([[1.0], [v for _, v in steps]])
    integrator = DistanceIntegrator(initial)
    for time, speed in zip(times, speeds):
        integrator.add(time, speed)
    expected = initial + integrate.cumulative_trapezoid(speeds, times, initial=0.0)
    got = np.array([integrator.distance(t) for t in times])
    np.testing.assert_allclose(got, expected, rtol=0.0, atol=1e-9)


def test_distance_integrator_refuses_old_and_non_finite_samples_and_forgets_safely():
    integrator = DistanceIntegrator()
    assert integrator.add(1.0, 2.0)
    assert not integrator.add(0.5, 3.0)
    assert not integrator.add(2.0, math.nan)
    assert not integrator.add(math.inf, 1.0)
    assert integrator.rejected_count == 3
    assert integrator.add(2.0, 4.0)
    assert integrator.add(4.0, 4.0)
    before = [integrator.distance(t) for t in (2.5, 3.0, 5.0)]
    integrator.forget_before(2.5)
    assert integrator.sample_count == 2
    assert [integrator.distance(t) for t in (2.5, 3.0, 5.0)] == before
    assert integrator.distance(1.0) == 0.0


def test_set_speed_is_a_step_and_keeps_the_distance_continuous():
    integrator = DistanceIntegrator(initial_distance=1.0)
    integrator.add(0.0, 10.0)
    integrator.set_speed(2.0, -5.0)
    assert integrator.distance(2.0) == pytest.approx(21.0, abs=1e-12)
    assert integrator.distance(3.0) == pytest.approx(16.0, abs=1e-12)
    assert integrator.speed(1.999) == 10.0
    assert integrator.speed(2.0) == -5.0


def test_constant_speed_distance_is_initial_plus_speed_times_time():
    times, distances = drive(10.0, 1000.0, 2.0, initial_distance=-3.0)
    np.testing.assert_array_equal(distances, -3.0 + 10.0 * times)


def test_axle_sampler_puts_the_rear_axle_a_wheelbase_behind_and_scales_rates():
    profile = profile_from_params({'profile': 'sine', 'sine.wavelength': 8.0,
                                   'sine.amplitude': 0.02})
    sampler = AxleSampler(profile, wheelbase=2.7)
    heights, rates = sampler.sample(10.0, 12.0)
    np.testing.assert_array_equal(heights, profile.height([10.0, 7.3]))
    np.testing.assert_allclose(rates, 12.0 * profile.slope([10.0, 7.3]), rtol=1e-15)
    assert AxleSampler.AXLES == ('front', 'rear')


def test_the_example_road_file_builds_its_test_track():
    scenario = load_scenario(Path(__file__).resolve().parents[1] / 'config' / 'road_examples.yaml')
    params = scenario.params(ROAD_PROFILE_PARAMS)
    profile = profile_from_params(params)
    assert [type(segment).__name__ for _, segment in profile.segments] == [
        'Flat', 'Pulse', 'Trapezoid', 'Haversine', 'Chirp', 'Iso8608Road']
    assert profile.height(21.5) == 0.05
    assert profile.height(40.0 + 5.0 + 1.8 + 1.5) == pytest.approx(0.075, abs=1e-15)
    assert profile.height(65.3) == pytest.approx(-0.05, abs=1e-15)
    assert np.all(np.isfinite(profile.height(np.linspace(0.0, 1000.0, 2001))))
