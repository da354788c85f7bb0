# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""The paper's active system offline: delays, actuator, counter-force, the 10x result."""

from pathlib import Path
import re

from active_suspension.control.actuator import Actuator
from active_suspension.control.delay import delay_steps, DelayError, DelayLine
from active_suspension.scenario import load_scenario, ScenarioError
from active_suspension.sim.offline import compare, simulate
from active_suspension.sim.sweep import delay_sweep, largest_delay_for
import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / 'config' / 'paper_bump.yaml'


@pytest.fixture(scope='module')
def passive():
    return simulate(PAPER, 'passive')


def test_paper_result_ten_times_smaller(passive):
    active = simulate(PAPER, 'active')
    assert active.summary['loop_delay'] == pytest.approx(0.005)
    ratios = compare(passive, active)['peak_abs']
    for point in ('z_front', 'z_center', 'z_rear'):
        assert ratios[point] <= 0.1, point
    # the actuator does push: its force is the delayed negative road force
    assert np.min(active.columns['F_act_front']) == pytest.approx(-100.0)


@pytest.mark.parametrize('steps', [0, 1, 3, 7])
def test_delay_line_realises_its_steps(steps):
    line = DelayLine(steps, 2)
    impulse = np.zeros((20, 2))
    impulse[2] = [1.0, -2.0]
    out = np.array([line.push(v) for v in impulse])
    expected = np.zeros((20, 2))
    expected[2 + steps] = [1.0, -2.0]
    np.testing.assert_array_equal(out, expected)


def test_delay_that_is_not_whole_steps_is_refused():
    assert delay_steps(0.003, 0.001) == 3
    with pytest.raises(DelayError, match=r'actuator_delay: 0.0015 s is not a whole number of '
                                         r'steps of 0.001 s \(1.5 steps\)'):
        delay_steps(0.0015, 0.001, 'actuator_delay')


def test_scenario_with_a_fractional_delay_names_file_and_key(tmp_path):
    text = PAPER.read_text().replace('actuator_delay: 0.002', 'actuator_delay: 0.0025')
    path = tmp_path / 'bad_delay.yaml'
    path.write_text(text)
    with pytest.raises(ScenarioError, match=re.escape(f'{path}: suspension_plant.'
                                                      'actuator_delay: 0.0025 s is not')):
        simulate(path, 'active')


def test_zero_loop_delay_cancels_the_bump_exactly():
    """A command from the sample of step k acts over step k: F_act = -F_road, no motion."""
    overrides = {'suspension_plant': {'sensor_delay': 0.0, 'actuator_delay': 0.0},
                 'bump_estimator': {'processing_delay': 0.0},
                 'suspension_controller': {'processing_delay': 0.0}}
    active = simulate(load_scenario(PAPER), 'active', overrides)
    # the road's step is integrated by its polynomial hold, the actuator's by its zero-order
    # hold: they cancel to rounding, a femtometre against the passive 13 mm
    assert np.max(np.abs(active.columns['z_front'])) < 1e-15
    assert np.max(np.abs(active.columns['z_rear'])) < 1e-15


def test_actuator_limits_and_lag():
    dt = 1e-3
    limited = Actuator(dt, delay_steps=0, max_force=500.0, max_rate=1e5)
    forces = np.array([limited.step(np.array([2000.0, -2000.0])) for _ in range(20)])
    assert np.all(np.abs(np.diff(forces, axis=0)) <= 1e5 * dt + 1e-9)
    np.testing.assert_allclose(forces[-1], [500.0, -500.0])
    lagged = Actuator(dt, bandwidth=10.0)
    response = np.array([lagged.step(np.array([1.0, 1.0]))[0] for _ in range(100)])
    a = np.exp(-2 * np.pi * 10.0 * dt)
    np.testing.assert_allclose(response, 1.0 - a ** np.arange(1, 101), rtol=1e-12)


def test_same_seed_same_run_bit_for_bit(tmp_path):
    text = PAPER.read_text().replace('    sensor_delay: 0.001',
                                     '    sensors: {force_noise: 5.0, seed: 7}\n'
                                     '    sensor_delay: 0.001')
    path = tmp_path / 'noisy.yaml'
    path.write_text(text)
    first = simulate(path, 'active').columns
    second = simulate(path, 'active').columns
    for name in first:
        np.testing.assert_array_equal(first[name], second[name])
    other = simulate(path, 'active', {'suspension_plant': {'sensors.seed': 8}}).columns
    assert not np.array_equal(first['z_front'], other['z_front'])


def test_improvement_falls_monotonically_with_the_loop_delay():
    delays = [0.001, 0.002, 0.005, 0.01, 0.02, 0.03, 0.05, 0.07, 0.1]
    rows = delay_sweep(PAPER, delays)
    for point in ('z_front', 'z_center', 'z_rear'):
        factors = [factors[point] for _, factors in rows]
        assert all(b < a for a, b in zip(factors, factors[1:])), point
    # small delays: the improvement is about 1 / (omega tau), pitch omega = 2.83 rad/s
    assert rows[0][1]['z_front'] == pytest.approx(1 / (2.83 * 0.001), rel=0.25)


def test_largest_loop_delay_for_ten_times_is_the_readme_number():
    largest = largest_delay_for(PAPER, 10.0, 0.001, 0.1)
    assert largest == pytest.approx(0.041)
    readme = (REPO / 'README.md').read_text()
    assert f'{largest * 1e3:.0f} ms' in readme
