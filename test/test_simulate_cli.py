# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
``suspension simulate`` on the paper's scenario, against the same system written with scipy.

The reference builds the mass matrix of Eq. 11, K and B directly, discretises it with
scipy.signal.cont2discrete (zero-order hold) and runs scipy.signal.dlsim with the road
forces of Eq. 2 written out here: a path that shares no code with the package.

"""

import copy
import csv
import json
from pathlib import Path
import subprocess
import sys

from active_suspension.scenario import load_scenario
from active_suspension.sim import sweep
from active_suspension.sim.offline import simulate
import numpy as np
import pytest
from scipy import signal
import yaml

REPO = Path(__file__).resolve().parents[1]
SCENARIO = REPO / 'config' / 'paper_bump.yaml'
REQUIRED = ['t', 'z_front', 'z_center', 'z_rear', 'v_front', 'v_center', 'v_rear',
            'F_road_front', 'F_road_rear', 'P_front', 'P_rear']


def _suspension(*args):
    exe = Path(sys.prefix) / 'bin' / 'suspension'
    return subprocess.run([str(exe), *args], capture_output=True, text=True, timeout=120)


@pytest.fixture(scope='module')
def passive_run(tmp_path_factory):
    out = tmp_path_factory.mktemp('passive')
    result = _suspension('simulate', str(SCENARIO), '--mode', 'passive', '--out', str(out))
    assert result.returncode == 0, result.stderr
    with open(out / 'timeseries.csv') as stream:
        rows = list(csv.reader(stream))
    header = [h.split(' [')[0] for h in rows[0]]
    data = np.array(rows[1:], dtype=float)
    columns = {name: data[:, k] for k, name in enumerate(header)}
    summary = json.loads((out / 'summary.json').read_text())
    return rows[0], columns, summary


def _scipy_reference():
    m, l_, a = 1500.0, 4.0, 2.0
    inertia = m * l_ ** 2 / 12
    M = np.array([[m * (a ** 2 + inertia / m), m * (a * a - inertia / m)],
                  [m * (a * a - inertia / m), m * (a ** 2 + inertia / m)]]) / l_ ** 2
    K, B = np.diag([2000.0, 2000.0]), np.diag([10.0, 10.0])
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-Minv @ K, -Minv @ B]])
    Bu = np.vstack([np.zeros((2, 2)), Minv])
    C, D = np.eye(4), np.zeros((4, 2))
    dt = 1e-3
    Ad, Bd, Cd, Dd, _ = signal.cont2discrete((A, Bu, C, D), dt, method='zoh')
    t = np.arange(10001) * dt
    x_front = 10.0 * t                       # front axle distance, bump on [1 m, 2 m)
    x_rear = x_front - 4.0
    on = (lambda x: (x >= 1.0 - 1e-9) & (x < 2.0 - 1e-9))
    F = np.column_stack([2000.0 * 0.05 * on(x_front), 2000.0 * 0.05 * on(x_rear)])
    _, y, _ = signal.dlsim((Ad, Bd, Cd, Dd, dt), F, t=t)
    return t, y, F


def test_timeseries_has_the_columns_with_units(passive_run):
    header, columns, _ = passive_run
    names = [h.split(' [')[0] for h in header]
    for name in REQUIRED:
        assert name in names
    assert 'z_front [m]' in header and 'P_rear [W]' in header and 't [s]' in header
    assert len(columns['t']) == 10001


def test_matches_an_independent_scipy_model(passive_run):
    _, columns, _ = passive_run
    t, y, F = _scipy_reference()
    np.testing.assert_allclose(columns['t'], t, atol=1e-12)
    np.testing.assert_allclose(columns['F_road_front'], F[:, 0], atol=1e-9)
    np.testing.assert_allclose(columns['F_road_rear'], F[:, 1], atol=1e-9)
    for k, name in enumerate(['z_front', 'z_rear', 'v_front', 'v_rear']):
        np.testing.assert_allclose(columns[name], y[:, k], rtol=0.0, atol=1e-9, err_msg=name)
    np.testing.assert_allclose(columns['z_center'], 0.5 * (y[:, 0] + y[:, 1]), atol=1e-9)
    # the road's power at each axle: F times the body velocity there
    np.testing.assert_allclose(columns['P_front'], F[:, 0] * y[:, 2], atol=1e-9)


def test_bump_timing_front_then_rear(passive_run):
    _, columns, _ = passive_run
    t = columns['t']
    front_on = t[columns['F_road_front'] > 0]
    rear_on = t[columns['F_road_rear'] > 0]
    assert len(front_on) == len(rear_on) == 100              # 1 m at 10 m/s, 1 kHz
    assert front_on[0] == pytest.approx(0.1) and rear_on[0] == pytest.approx(0.5)
    np.testing.assert_allclose(columns['F_road_front'][columns['F_road_front'] > 0], 100.0)


def test_summary_peaks_and_energy(passive_run):
    _, columns, summary = passive_run
    for point in ('front', 'center', 'rear'):
        assert summary['peak_abs'][f'z_{point}'] == pytest.approx(
            np.max(np.abs(columns[f'z_{point}'])), rel=1e-12)
    energy = summary['energy']
    assert energy['road_work'] > 0.0
    assert abs(energy['balance_residual']) < 1e-9 * energy['road_work']


def test_bad_scenario_is_a_clear_error_not_a_traceback(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('suspension_plant:\n  ros__parameters:\n    vehicle: {mass: -3.0}\n')
    result = _suspension('simulate', str(bad), '--out', str(tmp_path / 'o'))
    assert result.returncode == 2
    assert 'Traceback' not in result.stderr
    assert f'{bad}: suspension_plant.vehicle.mass: -3 is below the minimum 1' in result.stderr


def test_netlist_command_writes_a_loadable_netlist(tmp_path):
    from active_suspension.network import compile_network, load_netlist
    from active_suspension.scenario import load_scenario
    from active_suspension.model.parameters import PLANT_PARAMS
    from active_suspension.vehicle import bicycle_network, BicycleParameters
    out = tmp_path / 'fig3b.yaml'
    result = _suspension('netlist', str(SCENARIO), '--body', 'star', '--out', str(out))
    assert result.returncode == 0, result.stderr
    loaded = compile_network(load_netlist(out))
    params = load_scenario(SCENARIO).params(PLANT_PARAMS)
    built = compile_network(bicycle_network(BicycleParameters.from_params(params), body='star'))
    assert loaded.states == built.states and loaded.inputs == built.inputs
    np.testing.assert_allclose(loaded.A, built.A, rtol=1e-12)
    np.testing.assert_allclose(loaded.B, built.B, rtol=1e-12)


def test_demo_prints_the_paper_numbers_and_draws_the_figure(tmp_path):
    result = _suspension('demo', '--out', str(tmp_path))
    assert result.returncode == 0, result.stderr
    assert 'Eq. 12: m_f = 500 kg, m_m = 250 kg, m_r = 500 kg' in result.stdout
    assert "Eq. 17: C'_f = 250, C'_r = 250, C'_m = -750" in result.stdout
    figure = tmp_path / 'passive' / 'displacements.png'
    assert figure.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    assert figure.stat().st_size > 20000          # three panels of curves, not an empty canvas
    summary = json.loads((tmp_path / 'passive' / 'summary.json').read_text())
    assert f'{summary["peak_abs"]["z_front"] * 1e3:7.3f} mm' in result.stdout


def test_simulate_prints_the_limits_a_run_reached(tmp_path):
    result = _suspension('simulate', str(REPO / 'config' / 'sedan_lift_off.yaml'),
                         '--out', str(tmp_path))
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp_path / 'summary.json').read_text())
    contact = summary['limits']['tire_contact']['front']
    assert contact['lift_offs'] >= 1
    assert (f'passive: front tire in the air {contact["air_time"] * 1e3:.1f} ms '
            f'({contact["lift_offs"]} lift-offs)') in result.stdout
    assert 'on its stops' in result.stdout


def _short_copy(tmp_path, **plant):
    """Write the paper's scenario with ``plant`` over its suspension_plant section."""
    document = yaml.safe_load(SCENARIO.read_text())
    document['suspension_plant']['ros__parameters'].update(plant)
    path = tmp_path / 'paper_short.yaml'
    path.write_text(yaml.safe_dump(document))
    return path


def test_simulate_leaves_the_callers_scenario_as_it_was():
    scenario = load_scenario(SCENARIO)
    written = copy.deepcopy(scenario.sections)
    short = simulate(scenario, 'active', {'suspension_plant': {'duration': 0.5},
                                          'suspension_controller': {'processing_delay': 0.0}})
    assert len(short.columns['t']) == 501 and short.summary['loop_delay'] == pytest.approx(
        0.004)                                  # the override acted: 5 ms less 1 ms
    assert scenario.sections == written
    assert len(simulate(scenario, 'passive').columns['t']) == 10001    # the file's 10 s


def test_the_sweep_reads_the_scenario_once_and_each_point_is_its_delay(tmp_path, monkeypatch):
    """A point of the sweep equals a run of the file with that loop delay written in it."""
    path = _short_copy(tmp_path, duration=1.0)
    reads = []

    def counted(given):
        reads.append(given)
        return load_scenario(given)

    monkeypatch.setattr(sweep, 'load_scenario', counted)
    rows = sweep.delay_sweep(path, [0.002, 0.02])
    assert reads == [path]
    delayed = _short_copy(tmp_path, duration=1.0, sensor_delay=0.0, actuator_delay=0.02)
    document = yaml.safe_load(delayed.read_text())
    for node in ('bump_estimator', 'suspension_controller'):
        document.setdefault(node, {'ros__parameters': {}})['ros__parameters'][
            'processing_delay'] = 0.0
    delayed.write_text(yaml.safe_dump(document))
    passive, active = simulate(path, 'passive'), simulate(delayed, 'active')
    assert active.summary['loop_delay'] == pytest.approx(0.02)
    for point in sweep.POINTS:
        assert rows[1][1][point] == pytest.approx(
            passive.summary['peak_abs'][point] / active.summary['peak_abs'][point], rel=1e-12)
    assert rows[0][1]['z_front'] > 5 * rows[1][1]['z_front']     # 10 times shorter delay
