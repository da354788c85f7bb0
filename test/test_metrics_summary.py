# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The summary of a run and the columns it derives, against closed forms and the simulator.

:func:`~active_suspension.metrics.summary.complete_columns` derives what a bag lacks; its
actuator work, deflection and road power are checked against the simulator's exact columns
(the network's element powers and Van Loan integrals), its acceleration against a closed
form. :func:`~active_suspension.metrics.summary.summarize` is checked on signals whose
measures are known.

"""

import json
import math
from pathlib import Path

from active_suspension.metrics import frequency_weighting, weighted_rms
from active_suspension.metrics.summary import complete_columns, summarize, time_step
from active_suspension.sim.offline import simulate
import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
FS = 1000.0
AXLES = ('front', 'rear')
#: The columns a bag of the node graph has (see active_suspension.report.bag).
BAG_COLUMNS = ('t', 'z_front', 'z_center', 'z_rear', 'v_front', 'v_center', 'v_rear', 'pitch',
               'pitch_rate', 'z_wheel_front', 'z_wheel_rear', 'v_wheel_front', 'v_wheel_rear',
               'z_road_front', 'z_road_rear', 'F_road_front', 'F_road_rear', 'F_act_front',
               'F_act_rear')


def _strut(stroke, rate, force, duration):
    """Columns of a run whose front actuator pushes ``force`` over a ``stroke`` (no wheels)."""
    t = np.arange(int(round(duration * FS)) + 1) / FS
    zero = np.zeros_like(t)
    return {'t': t, 'z_front': stroke(t), 'v_front': rate(t), 'z_rear': zero, 'v_rear': zero,
            'F_act_front': force(t), 'F_act_rear': zero}


def _actuator(columns):
    completed, _ = complete_columns(columns)
    return summarize(completed)['actuator']['front']


def test_a_constant_force_over_a_ramp_does_force_times_stroke():
    speed, force, duration = 0.03, 250.0, 2.0
    columns = _strut(lambda t: speed * t, lambda t: np.full_like(t, speed),
                     lambda t: np.full_like(t, force), duration)
    completed, derived = complete_columns(columns)
    np.testing.assert_allclose(completed['W_act_front'], force * speed * columns['t'],
                               rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(completed['P_act_front'], force * speed, rtol=1e-15)
    assert 'W_act_front = sum of F_act_front[j] (z_front[j+1] - z_front[j]) over the steps ' \
        'before' in derived
    block = summarize(completed)['actuator']
    assert block['front']['energy_delivered'] == pytest.approx(force * speed * duration,
                                                               rel=1e-12)
    assert block['front']['energy_absorbed'] == 0.0
    assert block['total']['energy_net'] == pytest.approx(force * speed * duration, rel=1e-12)


def test_an_actuator_acting_as_a_damper_only_absorbs():
    """F = -c ds/dt over s = (v0 / w) sin(w t): c v0^2 / 2 per second absorbed, none given."""
    damping, v0, w, duration = 1500.0, 0.2, 2 * math.pi, 5.0
    effort = _actuator(_strut(lambda t: v0 / w * np.sin(w * t), lambda t: v0 * np.cos(w * t),
                              lambda t: -damping * v0 * np.cos(w * t), duration))
    absorbed = damping * v0 ** 2 / 2 * duration
    # the force held over each step gives back only where ds changes sign within a step
    assert effort['energy_delivered'] < 1e-5 * absorbed
    assert effort['energy_absorbed'] == pytest.approx(absorbed, rel=1e-4)
    assert effort['force_peak'] == pytest.approx(damping * v0, rel=1e-12)
    assert effort['force_rms'] == pytest.approx(damping * v0 / math.sqrt(2), rel=1e-3)
    assert effort['power_peak'] == pytest.approx(damping * v0 ** 2, rel=1e-12)


def test_an_actuator_acting_as_a_spring_held_over_each_step():
    """
    F = k s over s = A sin(w t), the force held over each step: k A^2 given per period.

    Held at ``k s[j]`` over step j, it does ``k (s[j+1]^2 - s[j]^2) / 2 - k ds^2 / 2``: a
    spring, less ``k ds^2 / 2`` a step, in all ``(k / 2) dt A^2 w^2 / 2`` per second (here
    2 % of what it gives), half from what it gives (|s| growing), half added to what it
    takes back.

    """
    k, amplitude, f, periods = 4000.0, 0.05, 2.0, 6
    w = 2 * math.pi * f
    effort = _actuator(_strut(lambda t: amplitude * np.sin(w * t),
                              lambda t: amplitude * w * np.cos(w * t),
                              lambda t: k * amplitude * np.sin(w * t), periods / f))
    spring = periods * k * amplitude ** 2
    held = k / 2 * amplitude ** 2 * w ** 2 / 2 / FS * periods / f
    assert effort['energy_delivered'] == pytest.approx(spring - held / 2, rel=1e-5)
    assert effort['energy_absorbed'] == pytest.approx(spring + held / 2, rel=1e-5)
    assert effort['energy_net'] == pytest.approx(-held, rel=1e-3)
    assert effort['power_peak'] == pytest.approx(k * amplitude ** 2 * w / 2, rel=1e-4)


@pytest.fixture(scope='module', params=['paper_bump', 'sedan_bump', 'sedan_lift_off'])
def active_run(request):
    """Run a scenario 1 s (both bumps), active: with or without wheels, road force or height."""
    run = simulate(REPO / 'config' / f'{request.param}.yaml', 'active',
                   {'suspension_plant': {'duration': 1.0}})
    return request.param, run


def test_what_a_bag_lacks_is_derived_as_the_simulator_computes_it(active_run):
    """Deflection and road power as the simulator's; actuator work to round-off."""
    name, run = active_run
    exact = run.columns
    bag = {column: exact[column] for column in BAG_COLUMNS if column in exact}
    completed, derived = complete_columns(bag)
    assert set(completed) - set(bag) == {
        'a_center', 'deflection_front', 'deflection_rear', 'P_front', 'P_rear',
        'P_act_front', 'P_act_rear', 'W_act_front', 'W_act_rear'}, derived
    for axle in AXLES:
        assert np.max(np.abs(exact[f'F_act_{axle}'])) > 10.0      # the actuator works
        np.testing.assert_array_equal(completed[f'deflection_{axle}'],
                                      exact[f'deflection_{axle}'])
        np.testing.assert_array_equal(completed[f'P_act_{axle}'], exact[f'P_act_{axle}'])
        work = exact[f'W_act_{axle}']
        np.testing.assert_allclose(completed[f'W_act_{axle}'], work, rtol=0,
                                   atol=1e-11 * np.max(np.abs(work)))
        if name != 'sedan_lift_off':    # the road as a force: the bag's force is the column's
            np.testing.assert_array_equal(completed[f'P_{axle}'], exact[f'P_{axle}'])
    if name == 'sedan_lift_off':
        assert run.summary['limits']['hybrid_steps'] > 0     # the limits acted in the run
    derived_summary = summarize(completed)
    for axle in AXLES:
        assert derived_summary['travel'][axle] == run.summary['travel'][axle]
        for key in ('force_rms', 'force_peak', 'power_peak'):
            assert derived_summary['actuator'][axle][key] == run.summary['actuator'][axle][key]
        for key in ('energy_delivered', 'energy_absorbed'):
            assert derived_summary['actuator'][axle][key] == pytest.approx(
                run.summary['actuator'][axle][key], rel=1e-9)


def test_the_derived_acceleration_is_the_central_difference_of_the_velocity():
    """Error of a central difference of sin: w^3 dt^2 / 6 inside, w^2 dt / 2 at the ends."""
    w, dt = 2 * math.pi * 3.0, 1.0 / FS
    t = np.arange(2001) * dt
    completed, derived = complete_columns({'t': t, 'v_center': np.sin(w * t)})
    error = np.abs(completed['a_center'] - w * np.cos(w * t))
    assert np.max(error[1:-1]) <= w ** 3 * dt ** 2 / 6 * 1.0001
    assert np.max(error[1:-1]) > 0.5 * w ** 3 * dt ** 2 / 6
    assert max(error[0], error[-1]) <= w ** 2 * dt / 2 * 1.0001
    assert derived == ['a_center = d v_center / dt (central difference)']


def test_pitch_from_the_wheelbase_and_columns_given_are_kept():
    t = np.arange(11) / FS
    columns = {'t': t, 'z_front': 0.01 * t, 'z_rear': 0.05 * t, 'v_front': np.full(11, 0.01),
               'v_rear': np.full(11, 0.05), 'z_road_front': 0.02 * t}
    given = {name: values.copy() for name, values in columns.items()}
    completed, derived = complete_columns(columns, wheelbase=2.0)
    np.testing.assert_allclose(completed['pitch'], 0.02 * t, rtol=1e-15)
    np.testing.assert_allclose(completed['pitch_rate'], 0.02, rtol=1e-15)
    np.testing.assert_allclose(completed['deflection_front'], -0.01 * t, rtol=1e-15)
    assert 'deflection_rear' not in completed           # no road height at the rear
    assert set(columns) == set(given)                    # the input is not changed
    kept, derived = complete_columns({**columns, 'pitch': np.ones(11)}, wheelbase=2.0)
    np.testing.assert_array_equal(kept['pitch'], np.ones(11))
    assert 'pitch_rate' not in kept and not any(line.startswith('pitch') for line in derived)


def test_comfort_of_a_sine_and_what_a_short_record_lacks():
    amplitude, f = 0.8, 4.0
    t = np.arange(60001) / FS
    accel = amplitude * np.sin(2 * np.pi * f * t)
    comfort = summarize({'t': t, 'a_center': accel})['comfort']
    weighted = abs(frequency_weighting('Wk', f)) * amplitude
    assert comfort['weighting'] == 'Wk'
    assert comfort['a_w'] == pytest.approx(weighted / math.sqrt(2), rel=0.01)
    assert comfort['vdv'] == pytest.approx((weighted ** 4 * 3 / 8 * 60.0) ** 0.25, rel=0.01)
    assert comfort['rms_unweighted'] == pytest.approx(amplitude / math.sqrt(2), rel=1e-4)
    assert comfort['peak_unweighted'] == pytest.approx(amplitude, rel=1e-4)  # none on a crest
    short = summarize({'t': t[:500], 'a_center': accel[:500]})
    assert short['comfort']['mtvv'] is None              # shorter than the 1 s window
    json.dumps(short, allow_nan=False)


def test_comfort_weights_the_mean_acceleration_of_each_step_not_its_samples():
    """
    A held force that cancels a smooth one at every step's start: the samples there say 0.

    The acceleration ``A (sin(w t) - sin(w t[k]))`` over step k (a spring force and a force
    held from the step's start, as an actuator's) is zero at every ``t[k]+``, yet the body
    feels ``A w (t - t[k]) cos(w t[k])``, about ``A w dt / 2 cos(w t)`` averaged over each
    step. Its a_w, weighted at 50 times the rate, is what the step means of the exact
    velocity give, to 1e-4 (the box filter of one step is 6e-5 low at 6 Hz; measured 2e-6).

    """
    amplitude, w, dt, steps, fine = 1.0, 2 * np.pi * 6.0, 1.0 / FS, 20000, 50
    t = np.arange(steps + 1) * dt
    start = t[:-1]
    gain = -amplitude / w * (np.cos(w * t[1:]) - np.cos(w * start)) \
        - amplitude * dt * np.sin(w * start)
    velocity = np.concatenate(([0.0], np.cumsum(gain)))
    held = np.repeat(np.sin(w * start), fine)
    inside = np.repeat(start, fine) + np.tile((np.arange(fine) + 0.5) / fine * dt, steps)
    truth = weighted_rms('Wk', amplitude * (np.sin(w * inside) - held), FS * fine)
    columns = {'t': t, 'v_center': velocity, 'a_center': np.zeros_like(t)}
    comfort = summarize(columns)['comfort']
    assert comfort['signal'] == 'v_center: mean acceleration over each step'
    assert truth > 0.01 * amplitude
    assert comfort['a_w'] == pytest.approx(truth, rel=1e-4)
    assert summarize({'t': t, 'a_center': columns['a_center']})['comfort']['a_w'] == 0.0


def test_tire_load_relative_to_static_and_the_smallest_tire_force():
    t = np.arange(4) / FS
    columns = {'t': t, 'tire_load_front': np.array([1000.0, -1000.0, 1000.0, -3000.0]),
               'tire_load_rear': np.array([0.0, 500.0, -500.0, 0.0])}
    counts = {'contact_front': {'air_time': 0.001, 'lift_offs': 1, 'landings': 0},
              'hybrid_steps': 2}
    summary = summarize(columns, {'front': 3000.0, 'rear': 2500.0}, counts)
    front = summary['tire_load']['front']
    assert front['rms'] == pytest.approx(math.sqrt(12e6 / 4))
    assert front['relative_peak'] == pytest.approx(1.0)
    assert front['lift_off_fraction'] == pytest.approx(0.25)
    assert (front['static_load'], summary['tire_load']['rear']['static_load']) == (3000.0,
                                                                                   2500.0)
    contact = summary['limits']['tire_contact']['front']
    assert contact['min_tire_force'] == 0.0 and contact['lift_offs'] == 1
    assert summary['limits']['hybrid_steps'] == 2
    without = summarize(columns)['tire_load']['front']
    assert without['relative_rms'] is None and without['static_load'] is None


def test_energy_balance_block_closes_with_the_limits_work():
    t = np.arange(3) / FS
    columns = {'t': t, 'W_road': np.array([0.0, 1.0, 2.0]), 'W_actuator': np.array([0, 0.5, 1]),
               'W_limits': np.array([0.0, -0.1, -0.25]), 'W_dissipated': np.array([0, .2, .5]),
               'E_stored': np.array([0.0, 1.2, 2.0])}
    energy = summarize(columns)['energy']
    assert energy['balance_residual'] == pytest.approx(2.0 + 1.0 - 0.25 - 0.5 - 2.0)
    assert (energy['stored_max'], energy['limits_work']) == (2.0, -0.25)


def test_blocks_follow_the_columns():
    """A bag's columns give no energy, tire-load or limits block, and no units for them."""
    t = np.arange(1001) / FS
    columns = {'t': t, 'z_front': np.sin(t), 'v_center': np.cos(t)}
    summary = summarize(complete_columns(columns)[0])
    assert set(summary) == {'samples', 'dt', 'duration', 'peak_abs', 'rms', 'comfort', 'units'}
    assert set(summary['peak_abs']) == {'z_front', 'v_center'}
    assert set(summary['units']) == {'peak_abs', 'rms', 'comfort', 'dt', 'duration'}
    assert (summary['samples'], summary['dt'], summary['duration']) == (1001, 1e-3, 1.0)


@pytest.mark.parametrize('t, problem', [
    (np.delete(np.arange(100) / FS, 50), 'not evenly spaced'),
    (np.insert(np.arange(100) / FS, 50, 0.049), 'not evenly spaced'),
    (np.zeros(1), 'at least two samples'),
    (np.array([1.0, 1.0]), 'at least two samples'),
])
def test_a_time_base_that_is_not_even_is_refused(t, problem):
    with pytest.raises(ValueError, match=problem):
        time_step(t)
    with pytest.raises(ValueError, match=problem):
        summarize({'t': t, 'z_front': np.zeros(len(t))})


def test_the_time_step_of_stamps_rounded_to_nanoseconds():
    stamps = np.round(np.arange(3001) / 300.0 * 1e9).astype(np.int64)
    assert time_step(stamps / 1e9) == pytest.approx(1 / 300.0, rel=1e-12)


def _assert_same_summary(got, expected, rtol=1e-12):
    """Keys in the same order, other values equal, floats to ``rtol`` (1e-300 absolute)."""
    from active_suspension.params import flatten
    got, expected = flatten(got), flatten(expected)
    assert list(got) == list(expected)
    for key, value in expected.items():
        if isinstance(value, float):
            np.testing.assert_allclose(got[key], value, rtol=rtol, atol=1e-300, err_msg=key)
        else:
            assert got[key] == value, key


def _rows(run, factor=1.3):
    """Two runs' columns stacked: the run's and the run's scaled by ``factor`` (t, flags kept)."""
    kept = ('t', 'saturated_front', 'saturated_rear', 'rate_limited_front',
            'rate_limited_rear', 'contact_front', 'contact_rear', 'stop_front', 'stop_rear')
    return {name: np.stack([values, values if name in kept else factor * values])
            for name, values in run.columns.items()}


@pytest.mark.parametrize('compiled', [False, True])
def test_summaries_of_stacked_runs_equal_each_run_summarized(active_run, compiled):
    """
    summarize_rows: every block and measure of each row as summarize gives it, to 1e-12.

    With and without wheels (tire load), limit columns (the lift-off run), static loads
    and counts; the comfort block of a record shorter than the MTVV's second too; the Wk
    filter in numpy and compiled.

    """
    from active_suspension.metrics.batch_summary import summarize_rows
    name, run = active_run
    rows = _rows(run)
    loads = {'front': 5000.0, 'rear': 6000.0}
    counts = [{'steps': 1001, 'actuator': {'front': {'saturated_steps': 3}}}, {'steps': 1001}]
    for static, counted in ((loads, counts), (None, None)):
        got = summarize_rows(rows, static, counted, compiled=compiled)
        for p in range(2):
            expected = summarize({key: values[p] for key, values in rows.items()}, static,
                                 None if counted is None else counted[p])
            _assert_same_summary(got[p], expected)
    short = {key: values[:, :600] for key, values in rows.items()}
    got = summarize_rows(short, loads, compiled=compiled)
    assert got[0]['comfort']['mtvv'] is None
    _assert_same_summary(got[1], summarize({key: values[1] for key, values in short.items()},
                                           loads))


@pytest.mark.parametrize('column', ['z_front', 'v_center', 'deflection_rear',
                                    'tire_load_front', 'F_act_rear', 'P_act_front',
                                    'W_act_front', 'P_rear', 'E_stored', 'W_road',
                                    'saturated_front'])
@pytest.mark.parametrize('compiled', [False, True])
def test_a_tenth_of_a_percent_in_any_measured_column_is_caught(column, compiled):
    """The comparison above fails when one column of one row is 0.1 % off (its measures)."""
    from active_suspension.metrics.batch_summary import summarize_rows
    run = simulate(REPO / 'config' / 'sedan_bump.yaml', 'active',
                   {'suspension_plant': {'duration': 0.5, 'actuator.max_force': 200.0}})
    rows = _rows(run)
    expected = summarize({key: values[1] for key, values in rows.items()})
    rows[column][1] *= 1.001
    if column == 'saturated_front':
        rows[column][1, :10] = 1.0 - rows[column][1, :10]
    with pytest.raises(AssertionError):
        _assert_same_summary(summarize_rows(rows, compiled=compiled)[1], expected)


def test_stacked_runs_with_a_non_finite_sample_or_limit_counts_are_summarized_one_by_one():
    """A NaN is refused as summarize refuses it; a hybrid run's counts give its limits."""
    from active_suspension.metrics.batch_summary import summarize_rows
    t = np.arange(2000) * 1e-3
    rows = {'t': np.stack([t, t]), 'z_front': np.stack([np.sin(t), np.cos(t)])}
    counts = [{'hybrid_steps': 4, 'contact_front': {'air_time': 0.0}}, None]
    got = summarize_rows(rows, None, counts)
    for p in range(2):
        _assert_same_summary(got[p], summarize({k: v[p] for k, v in rows.items()}, None,
                                               counts[p]))
    assert got[0]['limits']['hybrid_steps'] == 4
    for bad in (np.nan, np.inf, -np.inf):
        rows['z_front'][1, 5] = bad
        with pytest.raises(ValueError, match='non-finite'):
            summarize_rows(rows)
