# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The road_profile node as a real process, seen from a real rclpy graph.

Lockstep tests drive the node's simulated time themselves (``/clock``, one tick per sample,
waiting for each sample before the next tick), so counts are exact; the wall-clock test
checks the rate and the heights against the distance implied by the stamps.

"""

import math
import re
import time

from active_suspension.road import ROAD_PROFILE_PARAMS
from diagnostic_msgs.msg import DiagnosticArray
from graph_checks import (
    connect, ProfileRecorder, ROAD_DISCOVERY_TIMEOUT as DISCOVERY_TIMEOUT, run_lockstep,
    SAMPLE_TIMEOUT, time_message)
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rcl_interfaces.msg import Parameter as ParameterMessage
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.qos import qos_profile_sensor_data
from ros_process import wait_for, write_params_file
from rosgraph_msgs.msg import Clock
from scipy import integrate
from sensor_msgs.msg import JointState

RAMP_SLOPE = 0.001  # [m/m] of the ramp road: distance = height / RAMP_SLOPE


@pytest.fixture
def ramp_csv(tmp_path):
    """Write a straight ramp road, ``z = RAMP_SLOPE * x``, so a height tells the distance."""
    path = tmp_path / 'ramp.csv'
    path.write_text(f'distance_m,height_m\n-1000.0,{-1000.0 * RAMP_SLOPE!r}\n'
                    f'100000.0,{100000.0 * RAMP_SLOPE!r}\n')
    return path


def test_a_repeated_tick_is_answered_with_every_sample_sent_from_it_on(
        launcher, graph, tmp_path):
    # The first tick sends its sample and the look-ahead ones; a reader the node matched
    # only after that burst (discovery is not symmetric) lost them all, so a resent tick
    # gets them all again, as they were sent (seen in a CI run: samples 1-10 ms lost).
    params = write_params_file(tmp_path / 'paper_bump.yaml', 'road_profile', {
        'profile': 'pulse', 'speed': 10.0, 'rate_hz': 1000.0})
    process = launcher.start('road_profile', params_file=params,
                             parameters={'use_sim_time': True})
    recorder = ProfileRecorder(graph, '/road/profile')
    clock = graph.node.create_publisher(Clock, '/clock', 10)
    connect(graph, process, [clock], recorder)
    lookahead = ROAD_PROFILE_PARAMS['lockstep_lookahead'].default
    run_lockstep(clock, recorder, [0])
    burst = lookahead + 1
    assert wait_for(lambda: len(recorder.samples) == burst, SAMPLE_TIMEOUT), recorder.samples
    time.sleep(0.2)         # answers to run_lockstep's own repeats of tick 0, if any
    before = recorder.received
    for _ in range(5):      # /clock is best effort: a repeat can be lost
        clock.publish(Clock(clock=time_message(0)))
        if wait_for(lambda: recorder.received >= before + burst, 1.0):
            break
    time.sleep(0.2)
    assert recorder.received > before and (recorder.received - before) % burst == 0, \
        (before, recorder.received)
    assert len(recorder.samples) == burst and recorder.different == []
    # every sample of the burst, each once (a reader matched during the first burst got its
    # first samples from a repeat of tick 0, after the later ones)
    assert sorted(sample[0] for sample in recorder.samples) == \
        [k * 1_000_000 for k in range(burst)]
    assert process.running, process.describe()


def test_pulse_under_both_axles_in_lockstep(launcher, graph, tmp_path):
    params = write_params_file(tmp_path / 'paper_bump.yaml', 'road_profile', {
        'profile': 'pulse', 'pulse.amplitude': 0.05, 'pulse.length': 1.0,
        'pulse.start_distance': 1.0, 'speed': 10.0, 'wheelbase': 4.0, 'rate_hz': 1000.0})
    process = launcher.start('road_profile', params_file=params,
                             parameters={'use_sim_time': True}, remappings={'__ns': '/car1'})
    recorder = ProfileRecorder(graph, '/car1/road/profile')
    clock = graph.node.create_publisher(Clock, '/clock', 10)
    connect(graph, process, [clock], recorder)

    ticks = np.arange(0, 701) * 1_000_000  # 0 ... 0.7 s, 1 ms steps
    run_lockstep(clock, recorder, ticks)

    stamps, position, velocity, effort, names = recorder.arrays()
    # one sample per tick, stamped with it; past the last tick the lockstep_lookahead ones
    # (the node runs ahead of the clock: the speed is a parameter) as far as they came in
    lookahead = ROAD_PROFILE_PARAMS['lockstep_lookahead'].default
    np.testing.assert_array_equal(stamps[:ticks.size], ticks)
    extra = stamps[ticks.size:]
    assert extra.size <= lookahead
    np.testing.assert_array_equal(extra, ticks[-1] + 1_000_000 * np.arange(1, extra.size + 1))
    stamps, position, velocity, effort, names = (
        stamps[:ticks.size], position[:ticks.size], velocity[:ticks.size],
        effort[:ticks.size], names[:ticks.size])
    assert all(name == ['front', 'rear'] for name in names)
    assert position.shape == velocity.shape == effort.shape == (ticks.size, 2)
    np.testing.assert_array_equal(effort, 0.0)
    np.testing.assert_array_equal(velocity, 0.0)
    front_on = np.flatnonzero(position[:, 0] != 0.0)
    rear_on = np.flatnonzero(position[:, 1] != 0.0)
    # 1 m at 10 m/s: exactly 100 samples of 1 ms, from 0.1 s; the rear 0.4 s later
    np.testing.assert_array_equal(front_on, np.arange(100, 200))
    np.testing.assert_array_equal(rear_on, np.arange(500, 600))
    np.testing.assert_array_equal(position[front_on, 0], 0.05)
    np.testing.assert_array_equal(position[rear_on, 1], 0.05)


def test_wall_clock_samples_at_rate_with_the_right_heights(launcher, graph, ramp_csv):
    rate_hz, speed, wheelbase = 200.0, 12.5, 2.5
    process = launcher.start('road_profile', parameters={
        'profile': 'csv', 'csv.file': str(ramp_csv), 'rate_hz': rate_hz, 'speed': speed,
        'wheelbase': wheelbase, 'initial_distance': 3.0, 'drive_start': 'node'})
    recorder = ProfileRecorder(graph, '/road/profile')
    statuses = []
    graph.node.create_subscription(DiagnosticArray, '/diagnostics',
                                   lambda m: statuses.extend(m.status), 10)
    connect(graph, process, recorder=recorder)
    assert wait_for(lambda: len(recorder.samples) > 1.5 * rate_hz, 10.0), process.describe()
    # two reports: the first one's window includes the node's start, the second is steady
    assert wait_for(lambda: sum(s.name == '/road_profile: road profile' for s in statuses)
                    >= 2, 5.0), process.describe()

    stamps, position, velocity, effort, _ = recorder.arrays()
    seconds = (stamps - stamps[0]) / 1e9
    assert np.all(np.diff(stamps) > 0)
    measured_rate = (stamps.size - 1) / seconds[-1]
    # a wall-clock timer on a loaded 2-core machine: seen 164 Hz of 200 in a CI run
    assert measured_rate == pytest.approx(rate_hz, rel=0.25)
    distance = position[:, 0] / RAMP_SLOPE
    # the front axle moves speed * (stamp difference): the stamp is the sample time
    np.testing.assert_allclose(distance - distance[0], speed * seconds, rtol=0.0, atol=1e-9)
    assert distance[0] >= 3.0
    # the rear axle is a wheelbase behind; the rate is slope * speed under both
    np.testing.assert_allclose(position[:, 0] - position[:, 1], wheelbase * RAMP_SLOPE,
                               rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(velocity, RAMP_SLOPE * speed, rtol=1e-12)
    np.testing.assert_array_equal(effort, 0.0)

    status = [s for s in statuses if s.name == '/road_profile: road profile'][1]
    values = {kv.key: kv.value for kv in status.values}
    assert values['profile'] == 'csv'
    assert float(values['distance [m]']) >= 3.0
    assert float(values['publish rate [Hz]']) == pytest.approx(rate_hz, rel=0.2)


def test_wall_clock_drive_starts_at_the_plants_first_step(launcher, graph, ramp_csv):
    # drive_start: plant (the default): standing at initial_distance until the first
    # suspension/state message, then x = initial_distance + speed * (t - its stamp).
    speed = 12.5
    process = launcher.start('road_profile', parameters={
        'profile': 'csv', 'csv.file': str(ramp_csv), 'rate_hz': 200.0, 'speed': speed,
        'initial_distance': 3.0})
    recorder = ProfileRecorder(graph, '/road/profile')
    plant = graph.node.create_publisher(JointState, 'suspension/state', 10)
    connect(graph, process, publishers=[plant], recorder=recorder)
    assert wait_for(lambda: len(recorder.samples) > 20, 10.0), process.describe()
    _, standing, standing_rate, _, _ = recorder.arrays()
    np.testing.assert_allclose(standing[:, 0], 3.0 * RAMP_SLOPE, rtol=0.0, atol=1e-12)
    np.testing.assert_array_equal(standing_rate, 0.0)

    start = graph.node.get_clock().now()
    started = JointState(name=['front'], position=[0.0], velocity=[0.0], effort=[0.0])
    started.header.stamp = start.to_msg()
    plant.publish(started)
    count = len(recorder.samples)
    assert wait_for(lambda: len(recorder.samples) > count + 40, 10.0), process.describe()
    stamps, position, velocity, _, _ = recorder.arrays()
    # the samples taken before the start message arrived still stand
    moving = position[:, 0] > 3.0 * RAMP_SLOPE + 1e-12
    first = np.argmax(moving)
    assert moving[first:].all() and moving.sum() > 20
    assert 0 <= stamps[first] - start.nanoseconds < 1e9, 'driving within 1 s of the start'
    seconds = (stamps[moving] - start.nanoseconds) / 1e9
    np.testing.assert_allclose(position[moving, 0] / RAMP_SLOPE, 3.0 + speed * seconds,
                               rtol=0.0, atol=1e-9)
    np.testing.assert_allclose(velocity[moving], RAMP_SLOPE * speed, rtol=1e-12)
    assert 'the plant started' in process.output


def test_distance_from_odometry_is_the_integral_of_its_speed(launcher, graph, ramp_csv):
    process = launcher.start('road_profile', parameters={
        'use_sim_time': True, 'speed_source': 'odom', 'profile': 'csv',
        'csv.file': str(ramp_csv), 'rate_hz': 500.0, 'initial_distance': 2.0})
    recorder = ProfileRecorder(graph, '/road/profile')
    clock = graph.node.create_publisher(Clock, '/clock', 10)
    odometry = graph.node.create_publisher(Odometry, '/odom', 100)
    connect(graph, process, [clock, odometry], recorder)

    # odometry every 10 ms, speed varying between -3 and 9 m/s (reversing included);
    # the clock ticks every 2 ms, so most samples fall between two odometry stamps
    odometry_ns = np.arange(0, 61) * 10_000_000
    odometry_speed = 3.0 + 6.0 * np.sin(2.0 * np.pi * odometry_ns / 1e9 / 0.25)
    sent = []

    def send_odometry_until(nanoseconds):
        while len(sent) < odometry_ns.size and odometry_ns[len(sent)] <= nanoseconds:
            message = Odometry()
            message.header.stamp = time_message(int(odometry_ns[len(sent)]))
            message.twist.twist.linear.x = float(odometry_speed[len(sent)])
            message.twist.twist.linear.y = 5.0  # side slip: not travel along the road
            odometry.publish(message)
            sent.append(message)

    # The node's odom reader may match this writer after this side has seen it (discovery
    # is not symmetric): what it misses is lost (volatile). Send the first message until
    # the node's diagnostics count it, then the rest, three (30 ms) ahead of the clock.
    statuses = []
    graph.node.create_subscription(DiagnosticArray, '/diagnostics',
                                   lambda m: statuses.extend(m.status), 10)

    def odometry_counted():
        return any(kv.key == 'odometry received' and int(kv.value) >= 1
                   for s in statuses for kv in s.values)

    for _ in range(10):
        send_odometry_until(0)
        if wait_for(odometry_counted, 1.5):
            break
        sent.clear()           # lost: the same first message again
    assert odometry_counted(), process.describe()
    send_odometry_until(30_000_000)
    wait_for(lambda: False, 0.3)
    ticks = np.arange(0, 301) * 2_000_000  # 0 ... 0.6 s
    run_lockstep(clock, recorder, ticks,
                 before_tick=lambda tick: send_odometry_until(tick + 30_000_000))

    stamps, position, velocity, _, _ = recorder.arrays()
    np.testing.assert_array_equal(stamps, ticks)
    seconds = odometry_ns / 1e9

    def odometry_speed_at(t):
        return np.interp(t, seconds, odometry_speed)

    expected = [2.0 + sum(integrate.quad(odometry_speed_at, a, min(b, t))[0]
                          for a, b in zip(seconds[:-1], seconds[1:]) if a < t)
                for t in ticks / 1e9]
    np.testing.assert_allclose(position[:, 0] / RAMP_SLOPE, expected, rtol=0.0, atol=1e-9)
    np.testing.assert_allclose(velocity[:, 0], RAMP_SLOPE * odometry_speed_at(ticks / 1e9),
                               rtol=0.0, atol=1e-12)
    assert min(expected) < max(expected) - 1.0  # the car did move (and back)


@pytest.mark.parametrize('parameters, file_parameters, problem', [
    ({'pulse.length': -1.0}, None, r'road_profile\.pulse\.length: -1 is below the minimum'),
    ({'profile': 'bumpy'}, None, r"road_profile\.profile: 'bumpy' is not one of"),
    ({'profile': 'csv', 'csv.file': '/nonexistent/road.csv'}, None,
     r'csv\.file: cannot read /nonexistent/road\.csv'),
    ({'pulse.lenght': 1.0}, None, r'road_profile\.pulse\.lenght: unknown parameter'),
    ({}, {'speed': 'fast'}, r"road_profile\.speed: expected a number, got 'fast'"),
    ({}, {'profile': 'composite', 'composite.segments': 'flat, pulse',
          'composite.starts': [0.0]}, r'composite\.starts: 1 start distances for 2 segments'),
], ids=['negative-length', 'unknown-profile', 'missing-csv', 'unknown-parameter',
        'file-not-a-number', 'file-inconsistent-composite'])
def test_invalid_parameters_at_start_up_exit_non_zero_naming_them(
        launcher, tmp_path, parameters, file_parameters, problem):
    params_file = None
    if file_parameters is not None:
        params_file = write_params_file(tmp_path / 'bad.yaml', 'road_profile', file_parameters)
    process = launcher.start('road_profile', params_file=params_file, parameters=parameters)
    code = process.wait(timeout=15.0)
    assert code == 1, process.describe()
    assert 'Traceback' not in process.output, process.describe()
    assert 'invalid parameters, not starting' in process.output, process.describe()
    assert re.search(problem, process.output), process.describe()


def parameter(name, value):
    """Return an rcl_interfaces Parameter message."""
    if isinstance(value, str):
        parameter_value = ParameterValue(type=ParameterType.PARAMETER_STRING,
                                         string_value=value)
    elif isinstance(value, list):
        parameter_value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE_ARRAY,
                                         double_array_value=value)
    else:
        parameter_value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                         double_value=float(value))
    return ParameterMessage(name=name, value=parameter_value)


def set_parameter(client, name, value, attempts=3):
    """
    Call set_parameters for one parameter; return its SetParametersResult.

    A first request may go unanswered while the client's response reader is still being
    matched (wait_for_service sees only the request side): it is sent again, as setting a
    parameter twice is the same as once.

    """
    for _ in range(attempts):
        future = client.call_async(SetParameters.Request(parameters=[parameter(name, value)]))
        if wait_for(future.done, 5.0):
            return future.result().results[0]
    pytest.fail(f'set_parameters {name} got no answer in {attempts} attempts')


def test_set_parameters_refuses_bad_values_with_the_reason(launcher, graph):
    process = launcher.start('road_profile', parameters={
        'profile': 'step', 'step.height': 0.05, 'step.start_distance': -100.0,
        'rate_hz': 50.0}, remappings={'__ns': '/car2'})
    recorder = ProfileRecorder(graph, '/car2/road/profile')
    client = graph.node.create_client(SetParameters, '/car2/road_profile/set_parameters')
    connect(graph, process, recorder=recorder)
    assert client.wait_for_service(timeout_sec=DISCOVERY_TIMEOUT), process.describe()

    refused = {
        'speed': (500.0, r'speed out of range.*Max: 100\.0'),
        'rate_hz': (10.0, r'read-only parameter: rate_hz'),
        'profile': ('csv', r'^csv\.file: no file given'),
        'step.height': ('high', r'Wrong parameter type'),
        'composite.starts': ([1.0, -math.inf], r'^composite\.starts: -inf is not finite'),
    }
    for name, (value, reason) in refused.items():
        result = set_parameter(client, name, value)
        assert not result.successful, name
        assert re.search(reason, result.reason), (name, result.reason)

    assert set_parameter(client, 'speed', 20.0).successful
    assert set_parameter(client, 'step.height', 0.02).successful
    assert wait_for(lambda: recorder.samples and recorder.samples[-1][2] == [0.02, 0.02], 5.0)
    assert process.running, process.describe()


def test_a_best_effort_odometry_publisher_is_heard(launcher, graph, ramp_csv):
    # Most drivers publish odometry with the sensor-data QoS (best effort): a reliable
    # subscription would not match it, and the road would never move.
    process = launcher.start('road_profile', parameters={
        'speed_source': 'odom', 'profile': 'csv', 'csv.file': str(ramp_csv),
        'rate_hz': 200.0})
    odometry = graph.node.create_publisher(Odometry, '/odom', qos_profile_sensor_data)
    connect(graph, process, [odometry])
    statuses = []
    graph.node.create_subscription(DiagnosticArray, '/diagnostics',
                                   lambda m: statuses.extend(m.status), 10)

    def received():
        return max([int(kv.value) for s in statuses for kv in s.values
                    if kv.key == 'odometry received'] or [0])

    def heard():
        message = Odometry()
        message.twist.twist.linear.x = 2.0
        odometry.publish(message)
        return received() >= 1

    assert wait_for(heard, 20.0), process.describe()
