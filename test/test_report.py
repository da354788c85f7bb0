# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
``suspension report``: offline runs and bags into the same numbers, and figures that show them.

The offline runs are the paper's scenario, passive and active, and two sedan runs. The report
of an offline run directory must give its ``summary.json`` again, every number; the paper's
are also computed here a second time straight from ``timeseries.csv`` with
:mod:`active_suspension.metrics`. A bag of the same runs is written by another writer
(rosbags directly, sqlite3 storage) and its report must give the offline run's numbers where
the bag carries or derives them exactly: the comfort measures too, which weight the mean
acceleration over each step, exact from the velocity samples.

"""

import json
from pathlib import Path
import subprocess
import sys

from active_suspension.cli.main import main as suspension_main
from active_suspension.metrics import dynamic_tire_load
from active_suspension.report.document import write_report
from active_suspension.report.runs import load_bag, read_timeseries, ReportError
from active_suspension.ros.deserialize import MessageDecoder
from active_suspension.sim.offline import simulate
from graph_checks import direct_metrics
from matplotlib import image
import numpy as np
import pytest
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

REPO = Path(__file__).resolve().parents[1]
SCENARIO = REPO / 'config' / 'paper_bump.yaml'
SEDAN_ISO = REPO / 'config' / 'sedan_iso_c.yaml'
POINTS = ('front', 'center', 'rear')
AXLES = ('front', 'rear')
MIN_PNG_BYTES = 10_000


@pytest.fixture(scope='module')
def offline_runs(tmp_path_factory):
    """Run the paper's scenario offline, passive and active, as ``suspension simulate``."""
    out = tmp_path_factory.mktemp('offline')
    runs = {}
    for mode in ('passive', 'active'):
        run = simulate(SCENARIO, mode=mode)
        run.write(out / mode)
        runs[mode] = run
    return out, runs


def write_bag_with_rosbags(path, columns, storage=StoragePlugin.SQLITE3, command_delay=None,
                           clock=False):
    """
    Write a run's columns as the graph's topics, serialized by rosbags, not by rclpy.

    As the plant node publishes them (with the road as a force): suspension/state, joints
    front, center, rear (position z, velocity v, effort the road force under the point: front,
    rear, their sum), and wheel_front, wheel_rear when the run has wheels (effort the road
    force under the axle); for the pitch, sensors/imu; road/profile: z_road; actuator/state:
    effort. Stamps t [ns], recorded 1 us later. With ``command_delay`` [s] also
    actuator/command (the actuator force, stamped as its measurement) recorded that much
    after its stamp; with ``clock`` /clock at every step, as a lockstep plant sends it.

    """
    store = get_typestore(Stores.ROS2_JAZZY)
    JointState = store.types['sensor_msgs/msg/JointState']
    Header = store.types['std_msgs/msg/Header']
    Time = store.types['builtin_interfaces/msg/Time']
    Imu = store.types['sensor_msgs/msg/Imu']
    Quaternion = store.types['geometry_msgs/msg/Quaternion']
    Vector3 = store.types['geometry_msgs/msg/Vector3']
    stamps = np.round(columns['t'] * 1e9).astype(np.int64)

    def header(stamp):
        return Header(stamp=Time(sec=int(stamp // 10 ** 9), nanosec=int(stamp % 10 ** 9)),
                      frame_id='')

    def joint_state(stamp, names, position, velocity, effort):
        return JointState(header=header(stamp), name=list(names),
                          position=np.array(position, dtype=np.float64),
                          velocity=np.array(velocity, dtype=np.float64),
                          effort=np.array(effort, dtype=np.float64))

    def imu(stamp, pitch, pitch_rate):
        message = Imu(header=header(stamp), orientation=Quaternion(
            x=0.0, y=np.sin(0.5 * pitch), z=0.0, w=np.cos(0.5 * pitch)),
            orientation_covariance=np.zeros(9), angular_velocity=Vector3(
                x=0.0, y=pitch_rate, z=0.0), angular_velocity_covariance=np.zeros(9),
            linear_acceleration=Vector3(x=0.0, y=0.0, z=0.0),
            linear_acceleration_covariance=np.zeros(9))
        return message

    wheels = [f'wheel_{axle}' for axle in AXLES if f'z_wheel_{axle}' in columns]
    topics = {
        '/suspension/state': lambda k: joint_state(
            stamps[k], POINTS + tuple(wheels),
            [columns[f'z_{p}'][k] for p in POINTS + tuple(wheels)],
            [columns[f'v_{p}'][k] for p in POINTS + tuple(wheels)],
            [columns['F_road_front'][k], columns['F_road_front'][k]
             + columns['F_road_rear'][k], columns['F_road_rear'][k]]
            + [columns[f'F_road_{w[6:]}'][k] for w in wheels]),
        '/sensors/imu': lambda k: imu(stamps[k], columns['pitch'][k], columns['pitch_rate'][k]),
        '/road/profile': lambda k: joint_state(
            stamps[k], AXLES, [columns[f'z_road_{a}'][k] for a in AXLES], [0.0, 0.0],
            [0.0, 0.0]),
        '/actuator/state': lambda k: joint_state(
            stamps[k], AXLES, [0.0, 0.0], [0.0, 0.0],
            [columns[f'F_act_{a}'][k] for a in AXLES]),
    }
    delays = dict.fromkeys(topics, 1000)
    if command_delay is not None:
        topics['/actuator/command'] = topics['/actuator/state']
        delays['/actuator/command'] = int(round(command_delay * 1e9))
    types = dict.fromkeys(topics, 'sensor_msgs/msg/JointState')
    types['/sensors/imu'] = 'sensor_msgs/msg/Imu'
    if clock:
        Clock = store.types['rosgraph_msgs/msg/Clock']
        topics['/clock'] = lambda k: Clock(clock=header(stamps[k]).stamp)
        types['/clock'], delays['/clock'] = 'rosgraph_msgs/msg/Clock', 1000
    with Writer(path, version=9, storage_plugin=storage) as writer:
        connections = {topic: writer.add_connection(topic, types[topic], typestore=store)
                       for topic in topics}
        for k, stamp in enumerate(stamps):
            for topic, make in topics.items():
                data = store.serialize_cdr(make(k), types[topic])
                writer.write(connections[topic], int(stamp) + delays[topic], data)
    return path


def assert_metrics_equal(metrics, expected, rtol):
    for name in ('z_front', 'z_center', 'z_rear', 'v_front', 'pitch'):
        np.testing.assert_allclose(metrics['peak_abs'][name], expected[name][0], rtol=rtol)
        np.testing.assert_allclose(metrics['rms'][name], expected[name][1], rtol=rtol)
    np.testing.assert_allclose(metrics['comfort']['a_w'], expected['a_w'], rtol=rtol)
    np.testing.assert_allclose(metrics['comfort']['vdv'], expected['vdv'], rtol=rtol)
    for axle in AXLES:
        travel = expected[f'travel_{axle}']
        np.testing.assert_allclose(metrics['travel'][axle]['max_abs'], travel.max_abs,
                                   rtol=rtol)
        np.testing.assert_allclose(metrics['travel'][axle]['peak_to_peak'],
                                   travel.peak_to_peak, rtol=rtol)
        for field, value in expected[f'actuator_{axle}'].items():
            np.testing.assert_allclose(metrics['actuator'][axle][field], value, rtol=rtol,
                                       atol=1e-15, err_msg=field)
        road = expected[f'road_{axle}']
        np.testing.assert_allclose(metrics['road_power'][axle]['net'], road.net, rtol=rtol)
        np.testing.assert_allclose(metrics['road_power'][axle]['delivered'], road.delivered,
                                   rtol=rtol)


def run_description(summary):
    """Return a summary.json without the run's description (law, loop delay): its metrics."""
    return {key: value for key, value in summary.items() if key not in ('law', 'loop_delay')}


@pytest.fixture(scope='module')
def offline_report(offline_runs, tmp_path_factory):
    out, _ = offline_runs
    return write_report([out / 'passive', out / 'active'], tmp_path_factory.mktemp('report'))


@pytest.mark.parametrize('mode', ['passive', 'active'])
def test_offline_report_equals_metrics_of_its_timeseries(offline_runs, offline_report, mode):
    out, runs = offline_runs
    columns = read_timeseries(out / mode / 'timeseries.csv')
    for name, values in runs[mode].columns.items():     # the CSV holds the run exactly
        np.testing.assert_array_equal(columns[name], values)
    metrics = offline_report.metrics[mode]
    assert_metrics_equal(metrics, direct_metrics(columns), rtol=1e-9)
    summary = json.loads((out / mode / 'summary.json').read_text())
    assert metrics == run_description(summary)          # every number, bit for bit
    assert metrics['samples'] == 10001
    assert {run.label: run.mode for run in offline_report.runs} == {
        'passive': 'passive', 'active': 'active'}


def test_offline_report_compares_passive_and_active(offline_runs, offline_report):
    _, runs = offline_runs
    (comparison,) = offline_report.comparisons
    assert (comparison.passive, comparison.active) == ('passive', 'active')
    for point in POINTS:
        expected = runs['passive'].summary['peak_abs'][f'z_{point}'] / \
            runs['active'].summary['peak_abs'][f'z_{point}']
        np.testing.assert_allclose(comparison.improvement(point), expected, rtol=1e-12)
    assert comparison.improvement('front') > 10.0   # the paper's "10 times smaller"
    text = offline_report.markdown_path.read_text()
    assert '| peak abs z_front [mm] | 13.41 | 0.1602 |' in text
    assert '83.7x' in text and '## Figures' in text
    document = json.loads((offline_report.directory / 'metrics.json').read_text())
    assert document['runs']['active']['metrics']['peak_abs'] == \
        offline_report.metrics['active']['peak_abs']


@pytest.fixture(scope='module')
def sqlite_bags(offline_runs, tmp_path_factory):
    """Return a function giving the sqlite3 bag of a mode's offline run, written once."""
    _, runs = offline_runs
    directory = tmp_path_factory.mktemp('sqlite_bags')
    written = {}

    def bag(mode):
        if mode not in written:
            written[mode] = write_bag_with_rosbags(directory / f'{mode}_bag', runs[mode].columns)
        return written[mode]
    return bag


@pytest.fixture(scope='module')
def sqlite_bag_reports(sqlite_bags, tmp_path_factory):
    """Return a function giving the report of a mode's sqlite3 bag, written once."""
    directory = tmp_path_factory.mktemp('sqlite_bag_reports')
    written = {}

    def report(mode):
        if mode not in written:
            written[mode] = write_report([sqlite_bags(mode)], directory / mode)
        return written[mode]
    return report


@pytest.mark.parametrize('prefer_rclpy', [True, False], ids=['rclpy', 'rosbags'])
@pytest.mark.parametrize('mode', ['passive', 'active'])
def test_bag_from_another_writer_gives_the_offline_metrics(offline_runs, sqlite_bags,
                                                           sqlite_bag_reports, mode,
                                                           prefer_rclpy):
    # one bag per mode, read by each decoder (the reading is what the two cases differ in);
    # its report (which reads the bag as the command does, whichever the decoder here) made
    # once per mode, checked by both
    _, runs = offline_runs
    columns = runs[mode].columns
    bag = sqlite_bags(mode)
    with Reader(bag) as reader:                    # an sqlite3 bag of 4 x 10001 messages
        assert reader.message_count == 4 * 10001
        assert {c.topic for c in reader.connections} >= {'/suspension/state'}
    assert list(bag.glob('*.db3'))
    decoder = MessageDecoder(prefer_rclpy=prefer_rclpy)
    run = load_bag(bag, decoder=decoder)
    assert decoder.backend('sensor_msgs/msg/JointState') == \
        ('rclpy' if prefer_rclpy else 'rosbags')
    assert run.kind == 'bag' and run.mode == mode
    np.testing.assert_allclose(run.columns['t'], columns['t'], rtol=0, atol=1e-12)
    for name in ('z_front', 'z_center', 'z_rear', 'v_front', 'F_act_front'):
        np.testing.assert_array_equal(run.columns[name], columns[name])
    np.testing.assert_allclose(run.columns['pitch'], columns['pitch'], rtol=1e-12, atol=1e-18)
    report = sqlite_bag_reports(mode)
    (reported,) = report.runs
    for name in ('P_rear', 'deflection_front', 'P_act_front'):    # derived, as offline
        np.testing.assert_array_equal(reported.columns[name], columns[name])
    assert 'derived a_center = d v_center / dt (central difference)' in reported.notes
    metrics = report.metrics[run.label]
    assert_metrics_equal(metrics, direct_metrics(columns), rtol=1e-9)
    assert_bag_gives_the_summary(metrics, runs[mode].summary)


def assert_bag_gives_the_summary(metrics, summary):
    """Assert a bag's metrics are the offline summary's where the bag has their columns."""
    assert set(summary) - set(metrics) <= {'energy', 'tire_load', 'limits', 'law', 'loop_delay'}
    for block in ('peak_abs', 'rms'):
        for name, value in summary[block].items():    # pitch from the IMU's quaternion
            assert metrics[block][name] == (pytest.approx(value, rel=1e-12)
                                            if name == 'pitch' else value), (block, name)
    assert metrics['comfort'] == summary['comfort']    # the step means of the same velocity
    assert metrics['travel'] == summary['travel']
    assert metrics['road_power'] == summary['road_power']
    for axle in AXLES:
        bag, offline = metrics['actuator'][axle], summary['actuator'][axle]
        for name in ('force_rms', 'force_peak', 'power_peak'):
            assert bag[name] == offline[name], name
        for name in ('energy_delivered', 'energy_absorbed', 'energy_net'):
            assert bag[name] == pytest.approx(offline[name], rel=1e-9, abs=1e-15), name


@pytest.fixture(scope='module', params=['sedan_bump', 'sedan_lift_off'])
def sedan_runs(request, tmp_path_factory):
    """Simulate a sedan scenario (wheels and tires), passive and active, on the command line."""
    out = tmp_path_factory.mktemp(request.param)
    assert suspension_main(['simulate', str(REPO / 'config' / f'{request.param}.yaml'),
                            '--mode', 'both', '--out', str(out)]) == 0
    return request.param, out


def test_simulate_and_report_give_the_same_metrics_of_a_sedan_run(sedan_runs, tmp_path,
                                                                  capsys):
    name, out = sedan_runs
    assert suspension_main(['report', str(out), '--out', str(tmp_path / 'report')]) == 0
    printed = capsys.readouterr().out
    document = json.loads((tmp_path / 'report' / 'metrics.json').read_text())
    both = json.loads((out / 'summary.json').read_text())
    for mode in ('passive', 'active'):
        summary = json.loads((out / mode / 'summary.json').read_text())
        assert summary == both[mode]
        metrics = document['runs'][f'{out.name}/{mode}']['metrics']
        assert metrics == run_description(summary), mode      # every number, bit for bit
        assert set(metrics['tire_load']) == set(AXLES)
        if name == 'sedan_lift_off':
            assert metrics['limits']['tire_contact']['front']['lift_offs'] >= 1
    # the tire loads: in the report, and what the tire-load columns give
    columns = read_timeseries(out / 'active' / 'timeseries.csv')
    loads = both['active']['tire_load']
    expected = dynamic_tire_load(columns['tire_load_rear'], loads['rear']['static_load'])
    assert loads['rear']['rms'] == expected.rms > 100.0
    assert loads['rear']['relative_rms'] == expected.relative_rms
    text = (tmp_path / 'report' / 'report.md').read_text()
    passive = both['passive']['tire_load']['rear']['rms']
    assert f'| dynamic tire load rear, RMS [N] | {passive:.4g} | {expected.rms:.4g} |' in text
    assert '| tire load rear, RMS [N] | ' in text               # compared, passive/active
    assert 'against' in printed


def test_bag_of_a_sedan_run_derives_the_deflection_and_has_no_tire_load(sedan_runs, tmp_path):
    """With wheels the deflection is body minus wheel; the bag carries no tire force."""
    name, out = sedan_runs
    columns = read_timeseries(out / 'active' / 'timeseries.csv')
    summary = json.loads((out / 'active' / 'summary.json').read_text())
    report = write_report([write_bag_with_rosbags(tmp_path / 'graph_active', columns)],
                          tmp_path / 'report')
    (run,) = report.runs
    assert run.mode == 'active'
    assert 'derived deflection_front = z_front - z_wheel_front' in run.notes
    np.testing.assert_array_equal(run.columns['deflection_rear'], columns['deflection_rear'])
    metrics = report.metrics[run.label]
    assert 'tire_load' not in metrics and 'energy' not in metrics
    if name == 'sedan_bump':    # the road as a force: the bag's road force is the offline one
        assert_bag_gives_the_summary(metrics, summary)
    else:
        assert metrics['travel'] == summary['travel']
        assert metrics['actuator']['total']['energy_net'] == pytest.approx(
            summary['actuator']['total']['energy_net'], rel=1e-9)


@pytest.fixture(scope='module')
def sedan_iso_runs(tmp_path_factory):
    """Simulate the sedan over the ISO 8608 class C road, 10 s of it, passive and active."""
    out = tmp_path_factory.mktemp('sedan_iso_c')
    runs = {}
    for mode in ('passive', 'active'):
        runs[mode] = simulate(SEDAN_ISO, mode=mode,
                              overrides={'suspension_plant': {'duration': 10.0}})
        runs[mode].write(out / mode)
    return out, runs


def test_simulate_and_report_give_one_answer_for_a_run_directory_and_its_bag(
        sedan_iso_runs, tmp_path):
    """
    One run, three paths (simulate's summary.json, its directory, a bag of it): one answer.

    The bag carries the run's states bit for bit, so every measure made of them is equal bit
    for bit: the comfort measures weight the mean acceleration over each step, which the
    velocity samples give exactly, and travel is the deflection, body minus wheel.

    """
    out, runs = sedan_iso_runs
    directory, run = out / 'active', runs['active']
    summary = json.loads((directory / 'summary.json').read_text())
    bag = write_bag_with_rosbags(tmp_path / 'iso_active_bag', run.columns)
    report = write_report([directory, bag], tmp_path / 'report')
    offline, recorded = (report.metrics[label] for label in ('active', 'iso_active_bag'))
    assert offline == run_description(summary)
    assert recorded['comfort'] == summary['comfort']
    assert recorded['travel'] == summary['travel']
    for block in ('peak_abs', 'rms'):
        for name in ('z_front', 'z_center', 'z_rear', 'v_front', 'v_center', 'v_rear'):
            assert recorded[block][name] == summary[block][name], (block, name)
    deflection = run.columns['deflection_front']
    assert summary['travel']['front']['max_abs'] == np.max(np.abs(deflection))
    # body minus road also holds the tire's deflection (millimetres): not the travel
    body_minus_road = run.columns['z_front'] - run.columns['z_road_front']
    assert np.max(np.abs(body_minus_road - deflection)) > 1e-3
    row = next(line for line in report.markdown_path.read_text().splitlines()
               if line.startswith('| a_w, Wk-weighted'))
    assert row.count(f'| {summary["comfort"]["a_w"]:.4g} ') == 2, row


def test_figures_of_a_comfort_run_say_its_road_zoom_and_weigh_its_comfort(
        sedan_iso_runs, tmp_path):
    """
    Over an ISO 8608 road: titles from the run, a zoom where traces overlap, comfort figures.

    No figure says "bump"; the long records of overlapping traces get a zoomed panel; the
    comfort figure draws, per run, the 1 s running r.m.s. of the Wk-weighted acceleration
    with the run's a_w (the summary's number) and the PSD of the weighted acceleration over
    0.5 to 80 Hz, against the band where Wk is within 3 dB of its peak.

    """
    out, runs = sedan_iso_runs
    report = write_report([out], tmp_path / 'report')
    by_name = {Path(info.path).name: info for info in report.figures}
    assert set(by_name) == {'fig6_front_velocity.png', 'fig7_displacements_passive.png',
                            'fig8_displacements_active.png', 'fig9a_road_power.png',
                            'comfort_weighted_acceleration.png'}
    road = np.concatenate([runs['passive'].columns[f'z_road_{a}'] for a in AXLES])
    phrase = f'over a rough road (height r.m.s. {np.sqrt(np.mean(road ** 2)) * 1e3:.3g} mm, 10 s)'
    for name, info in by_name.items():
        assert Path(info.path).stat().st_size > MIN_PNG_BYTES, name
        assert 'bump' not in info.title and phrase in info.title, (name, info.title)
        assert f'![{info.caption}]({name})' in report.markdown_path.read_text()
    assert by_name['fig9a_road_power.png'].title == f'Power the road delivers {phrase}'
    for name in ('fig6_front_velocity.png', 'fig8_displacements_active.png',
                 'fig9a_road_power.png'):
        zoomed = [p for p in by_name[name].panels if p.title.startswith('zoom')]
        assert zoomed and '[s]' in by_name[name].panels[-1].xlabel, name
        assert 'shaded on the left' in by_name[name].caption
    label = f'{out.name}/active'
    top, bottom = by_name['comfort_weighted_acceleration.png'].panels
    assert 'ISO 2631-1 Wk' in by_name['comfort_weighted_acceleration.png'].title
    for mode in ('passive', 'active'):
        a_w = report.metrics[f'{out.name}/{mode}']['comfort']['a_w']
        name = f'{out.name}/{mode}: a_w {a_w:.3g} m/s^2'
        assert np.all(top.lines[name][1] == a_w), mode
        t, running = top.lines[f'{out.name}/{mode}: 1 s r.m.s.']
        assert t[0] == pytest.approx(1.0, abs=1e-3) and np.max(running) == pytest.approx(
            report.metrics[f'{out.name}/{mode}']['comfort']['mtvv'], rel=1e-12)
    f, psd = bottom.lines[label]
    assert f[0] >= 0.5 and f[-1] <= 80.0 and np.all(psd > 0.0)
    assert 'frequency [Hz]' in bottom.xlabel
    assert any(line.startswith('Wk within 3 dB: 2.9') for line in bottom.lines)


def test_a_bag_with_a_missing_state_is_refused(offline_runs, tmp_path):
    columns = {name: np.delete(values, 5000)
               for name, values in offline_runs[1]['passive'].columns.items()}
    bag = write_bag_with_rosbags(tmp_path / 'gap', columns)
    with pytest.raises(ReportError, match='gap: t: the samples are not evenly spaced'):
        write_report([bag], tmp_path / 'report')


def test_report_of_mcap_bag_and_sweep_from_the_command_line(offline_runs, tmp_path, capsys):
    out, runs = offline_runs
    passive_bag = write_bag_with_rosbags(tmp_path / 'graph_passive', runs['passive'].columns,
                                         storage=StoragePlugin.MCAP)
    active_bag = write_bag_with_rosbags(tmp_path / 'graph_active', runs['active'].columns,
                                        storage=StoragePlugin.MCAP)
    sweep = subprocess.run(
        [str(Path(sys.prefix) / 'bin' / 'suspension'), 'sweep', str(SCENARIO), '--step',
         '0.02', '--max', '0.06', '--out', str(tmp_path / 'sweep')],
        capture_output=True, text=True, timeout=300)
    assert sweep.returncode == 0, sweep.stderr
    code = suspension_main(['report', str(out), str(passive_bag), str(active_bag),
                            str(tmp_path / 'sweep' / 'sweep.csv'), '--out',
                            str(tmp_path / 'report')])
    printed = capsys.readouterr().out
    assert code == 0
    assert 'graph_active against graph_passive: active peak |z| smaller by front 83.7x' in \
        printed
    assert f'{out.name}/active against {out.name}/passive' in printed
    assert 'largest loop delay with every peak |z| 10x smaller: 40 ms' in printed
    text = (tmp_path / 'report' / 'report.md').read_text()
    assert '## Loop delay sweep (sweep)' in text and '| 20 | 20.9x | 30.8x | 23.1x |' in text
    assert (tmp_path / 'report' / 'sweep_improvement.png').stat().st_size > MIN_PNG_BYTES


@pytest.mark.parametrize('clock_mode', ['lockstep', 'realtime'])
def test_a_report_gives_loop_latency_only_where_it_is_latency(offline_runs, tmp_path,
                                                              clock_mode):
    """
    Realtime: the latency from the stamps. Lockstep: arrival times are not loop time.

    The issue's lockstep bag showed a p99 of 132 ms for a 5 ms loop: the recorder's arrival
    times in simulated time. The report says so instead, and gives the configured loop delay
    of the offline run beside it.

    """
    out, runs = offline_runs
    columns = {name: values[:2001] for name, values in runs['active'].columns.items()}
    delay = 0.132 if clock_mode == 'lockstep' else 0.003
    bag = write_bag_with_rosbags(tmp_path / f'{clock_mode}_active', columns,
                                 command_delay=delay, clock=clock_mode == 'lockstep')
    report = write_report([out / 'active', bag], tmp_path / 'report')
    (run,) = [run for run in report.runs if run.kind == 'bag']
    assert run.clock_mode == clock_mode
    text = report.markdown_path.read_text()
    document = json.loads((tmp_path / 'report' / 'metrics.json').read_text())
    recorded = document['runs'][run.label]
    assert recorded['clock_mode'] == clock_mode
    law = runs['active'].summary['law']
    assert runs['active'].summary['loop_delay'] == pytest.approx(0.005)
    assert f'| active | {law} | 5 | 5 |' in text          # configured: 5 ms, 5 steps
    if clock_mode == 'lockstep':
        assert recorded['latency'] is None
        assert 'latency [ms]' not in text and '132' not in text
        assert f'{run.label}: a lockstep run (the bag holds /clock)' in text
        assert 'not loop time' in text
    else:
        assert recorded['latency']['stamp_to_command']['p99'] == pytest.approx(delay)
        assert '| measurement age at command, median | 3 |' in text
        assert '| sensor to command, p99 | 2.999 |' in text     # the sensor recorded 1 us late
        assert 'not loop time' not in text


def test_an_input_that_is_no_run_is_refused(tmp_path, capsys):
    (tmp_path / 'empty').mkdir()
    with pytest.raises(ReportError, match='empty: not a bag'):
        write_report([tmp_path / 'empty'], tmp_path / 'out')
    assert suspension_main(['report', str(tmp_path / 'missing'), '--out',
                            str(tmp_path / 'out')]) == 2
    assert 'missing: no such bag' in capsys.readouterr().err


def _panel_lines(info):
    return {label: data for panel in info.panels for label, data in panel.lines.items()}


def test_figures_show_what_their_captions_say(offline_runs, offline_report):
    _, runs = offline_runs
    by_name = {Path(info.path).name: info for info in offline_report.figures}
    assert set(by_name) == {'fig6_front_velocity.png', 'fig7_displacements_passive.png',
                            'fig8_displacements_active.png', 'fig9a_road_power.png'}
    for name, info in by_name.items():
        path = Path(info.path)
        assert path.stat().st_size > MIN_PNG_BYTES, name
        height, width = image.imread(path).shape[:2]
        assert width >= 800 and height >= 350, name
        assert '[s]' in info.panels[-1].xlabel, name     # panels above share the time axis
        for panel in info.panels:
            assert '[' in panel.ylabel and ']' in panel.ylabel, (name, panel.ylabel)
            assert set(panel.legend) == set(panel.lines), name
        assert f'![{info.caption}]({name})' in offline_report.markdown_path.read_text()
    passive, active = runs['passive'].columns, runs['active'].columns

    lines = _panel_lines(by_name['fig6_front_velocity.png'])
    for label, columns in (('passive', passive), ('active', active)):
        np.testing.assert_array_equal(lines[label][0], columns['t'])
        np.testing.assert_allclose(lines[label][1], columns['v_front'] * 1e3, rtol=1e-15)
    assert 'velocity' in by_name['fig6_front_velocity.png'].panels[0].ylabel
    for name, columns in (('fig7_displacements_passive.png', passive),
                          ('fig8_displacements_active.png', active)):
        lines = _panel_lines(by_name[name])
        assert set(lines) == {'z_front', 'z_center', 'z_rear'}
        for point in POINTS:
            np.testing.assert_allclose(lines[f'z_{point}'][1], columns[f'z_{point}'] * 1e3,
                                       rtol=1e-15)
        assert 'displacement [mm]' in by_name[name].panels[0].ylabel
    assert 'OFF' in by_name['fig7_displacements_passive.png'].caption
    assert 'ON' in by_name['fig8_displacements_active.png'].caption
    power = by_name['fig9a_road_power.png']
    assert [panel.title for panel in power.panels] == ['front axle', 'rear axle']
    # the paper's bump: the paper's titles, no zoom, no comfort figure (not a comfort run)
    assert power.title == 'Power generated by riding over the bump (paper Fig. 9a)'
    assert by_name['fig6_front_velocity.png'].title == \
        'Front vertical velocity riding over the bump (paper Fig. 6)'
    assert not any(panel.title.startswith('zoom') for info in by_name.values()
                   for panel in info.panels)
    for panel, axle in zip(power.panels, AXLES):
        np.testing.assert_array_equal(panel.lines['passive'][1], passive[f'P_{axle}'])
        np.testing.assert_array_equal(panel.lines['active'][1], active[f'P_{axle}'])
        assert f'P_{axle} [W]' in panel.ylabel
