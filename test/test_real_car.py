# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The estimator and controller on a real car's topics, without the plant (README: vehicle stack).

What a car's drivers publish: sensor_msgs/Imu of specific force (REP 145: +9.80665 m/s^2 on
z at rest), an orientation that also holds the heading, a best-effort IMU publisher, a
joint_state_broadcaster's JointState with every joint of the car in its own order; and
what ros2_control takes, a forward command controller's Float64MultiArray in its joints'
order. The vehicle model comes from a ``model_file``, not from a plant node.

The replay: a lockstep run of the sedan recorded with ``suspension bringup --record``; its
sensor messages restamped to the wall clock and played, through the names a car gives them
(``-r sensors/imu:=/car/imu/data``...), into a realtime estimator and controller with no
plant, road_profile or /clock: every command they compute equals the recorded run's, bit
for bit, on actuator/command and on the effort topic in the configured joint order.
``config/real_car.yaml``, started as docs/vehicle_stack.md says (its model_file a package
URI), runs the two on a car's topics and answers a bump under the front strut.

"""

import math
import os
from pathlib import Path
import subprocess
import time

from active_suspension.control.parameters import CONTROLLER_PARAMS, ESTIMATOR_PARAMS
from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.model.plant import PlantConfig, VehiclePlant
from active_suspension.model.sensors import AT_REST, GRAVITY, MEASUREMENTS
from active_suspension.nodes.controller import CommandPublisher, effort_order
from active_suspension.nodes.messages import (
    imu_message, imu_values, joint_state, named_suspension_parser, suspension_values)
from active_suspension.params import ParameterError
from active_suspension.protocol.stamps import InputError
from active_suspension.scenario import load_scenario
from active_suspension.sim.closed_loop import LoopConfig, PlantCore
import numpy as np
import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from ros_process import (
    ON_PRIVATE_DOMAIN, private_domain_id, scenario_copy, TopicRecorder, wait_for)
from rosbags.rosbag2 import Reader
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64MultiArray

ROOT = Path(__file__).resolve().parents[1]
SEDAN = ROOT / 'config' / 'sedan_iso_c.yaml'
REAL_CAR = ROOT / 'config' / 'real_car.yaml'
SUSPENSION = Path(os.environ.get('VIRTUAL_ENV', ROOT / '.venv')) / 'bin' / 'suspension'
DURATION = 0.5      # [s] of simulated time recorded
#: The car's joint names (a joint_state_broadcaster's: every joint, its own order).
CAR_JOINTS = ('front_strut', 'rear_strut', 'front_actuator', 'rear_actuator')
#: The forward command controller's joints, in its order (rear first, on purpose).
EFFORT_JOINTS = 'rear_actuator, front_actuator'


# In process ------------------------------------------------------------------------------

def test_a_car_at_rest_reads_gravity_on_its_accelerometer():
    params = load_scenario(SEDAN).params(PLANT_PARAMS)
    params.update({'sensors.accel_noise': 0.0, 'sensors.pitch_noise': 0.0})
    plant = VehiclePlant(PlantConfig.from_params(params))
    loop = LoopConfig.from_params(plant.dt, params, ESTIMATOR_PARAMS.defaults(),
                                  CONTROLLER_PARAMS.defaults())
    core = PlantCore(plant, loop)
    for _ in range(3):      # flat road, no force: the car stays at rest
        sample = core.sense(np.zeros(2), np.zeros(2))
        core.actuate(np.zeros(2))
    accel = sample[MEASUREMENTS.index('accel_z')]
    assert accel == GRAVITY == 9.80665
    message = imu_message(0, 0.0, 0.0, accel)
    assert message.linear_acceleration.z == 9.80665
    np.testing.assert_array_equal(AT_REST[[MEASUREMENTS.index('pitch')]], [0.0])


def test_an_imu_drivers_heading_and_roll_leave_the_pitch():
    message = imu_message(0, 0.0, 0.02, GRAVITY)
    for yaw, pitch, roll in ((1.2, 0.03, 0.01), (-2.9, -0.05, -0.02), (0.0, 0.04, 0.0)):
        q = Rotation.from_euler('ZYX', [yaw, pitch, roll]).as_quat()   # x, y, z, w
        message.orientation.x, message.orientation.y = q[0], q[1]
        message.orientation.z, message.orientation.w = q[2], q[3]
        assert abs(imu_values(message, limit=1e9)[0] - pitch) < 1e-12
    # REP 145: orientation_covariance[0] = -1 says the driver gives no orientation
    message.orientation_covariance[0] = -1.0
    with pytest.raises(InputError, match='no orientation') as error:
        imu_values(message, limit=1e9)
    assert error.value.reason == 'range'


def test_a_joint_state_broadcasters_message_is_read_by_the_configured_names():
    read = named_suspension_parser(CAR_JOINTS)
    names = ('steering', 'rear_actuator', 'front_strut', 'rear_strut', 'front_actuator')
    message = joint_state(names, 7, [0.3, 4e-3, 1e-3, 2e-3, 3e-3], [0.1, 0.4, 0.1, 0.2, 0.3],
                          [5.0, 40.0, 10.0, 20.0, 30.0])
    deflection, rate, force = read(message)
    np.testing.assert_array_equal(deflection, [1e-3, 2e-3, 3e-3, 4e-3])
    np.testing.assert_array_equal(rate, [0.1, 0.2, 0.3, 0.4])
    np.testing.assert_array_equal(force, [10.0, 20.0, 30.0, 40.0])
    with pytest.raises(InputError) as error:      # a joint missing: dropped, counted
        read(joint_state(names[:2], 7))
    assert error.value.reason == 'names'
    # the package's own names read as before: exactly
    package = named_suspension_parser(('front', 'rear', 'actuator_front', 'actuator_rear'))
    own = joint_state(('front', 'rear', 'actuator_front', 'actuator_rear'), 7,
                      [1, 2, 3, 4], [5, 6, 7, 8], [9, 10, 11, 12])
    for got, want in zip(package(own), suspension_values(own)):
        np.testing.assert_array_equal(got, want)
    with pytest.raises(ValueError, match='4 different names'):
        named_suspension_parser(('a', 'a', 'b', 'c'))


def test_the_effort_command_follows_the_configured_joint_order():
    params = dict(CONTROLLER_PARAMS.defaults(), **{
        'effort_command.joints': EFFORT_JOINTS,
        'effort_command.front_joint': 'front_actuator',
        'effort_command.rear_joint': 'rear_actuator'})
    assert effort_order(params) == [1, 0]
    sent = []

    class Sink:
        def publish(self, message):
            sent.append(list(message.data) if hasattr(message, 'data') else message)

    publisher = CommandPublisher(Sink(), Sink(), effort_order(params))
    command = joint_state(('front', 'rear'), 5, effort=[120.0, -340.0])
    publisher.publish(command)
    assert sent == [command, [-340.0, 120.0]]
    assert effort_order(dict(params, **{'effort_command.joints': ''})) == []
    for joints in ('rear_actuator', 'rear_actuator, front_actuator, rear_actuator',
                   'rear_actuator, wheel'):
        with pytest.raises(ParameterError, match='effort_command.joints'):
            effort_order(dict(params, **{'effort_command.joints': joints}))


# Over DDS: a recorded run replayed without the plant ------------------------------------

def _bag_messages(bag):
    """Return the recorded messages by topic (rclpy messages, in the bag's order)."""
    types = {'sensors/imu': Imu, 'sensors/suspension': JointState,
             'actuator/command': JointState}
    messages = {topic: [] for topic in types}
    with Reader(bag) as reader:
        connections = [c for c in reader.connections if c.topic.lstrip('/') in types]
        for connection, _, raw in reader.messages(connections=connections):
            topic = connection.topic.lstrip('/')
            messages[topic].append(deserialize_message(raw, types[topic]))
    return messages


def _stamp(message):
    return message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec


def _set_stamp(message, nanoseconds):
    stamp = message.header.stamp
    stamp.sec, stamp.nanosec = divmod(nanoseconds, 1_000_000_000)


def test_a_recorded_run_replayed_into_estimator_and_controller_without_a_plant(
        launcher, probe, tmp_path):
    # The original run's scenario: the sedan (observer estimator, skyhook).
    original = scenario_copy(SEDAN, tmp_path / 'sedan.yaml', {
        'suspension_plant': {'duration': DURATION, 'command_timeout': 30.0}})
    # The car: no plant, no road_profile, no /clock; realtime, its drivers' topic names.
    # Started first, its start-up beside the original run's (nothing is stale before the
    # first complete step: the nodes wait for the replay).
    car = scenario_copy(original, tmp_path / 'car.yaml', {
        'suspension_plant': {'clock_mode': 'realtime'}})
    common = {'model_file': str(car), 'input_timeout': 60.0, 'input_max_age': 60.0}
    remappings = {'sensors/imu': '/car/imu/data', 'sensors/suspension': '/car/joint_states'}
    estimator = launcher.start('estimator', car, dict(common, **{
        'sensors.suspension_joints': ', '.join(CAR_JOINTS)}), remappings)
    controller = launcher.start('controller', car, dict(common, **{
        'effort_command.joints': EFFORT_JOINTS,
        'effort_command.front_joint': 'front_actuator',
        'effort_command.rear_joint': 'rear_actuator'}),
        {'effort_controller/commands': '/car/effort_controller/commands'})
    command_topic = TopicRecorder(probe, JointState, '/actuator/command', depth=5000)
    effort_topic = TopicRecorder(probe, Float64MultiArray, '/car/effort_controller/commands',
                                 depth=5000)
    node = probe.node
    # A best-effort IMU driver (as many are), a reliable joint_state_broadcaster.
    imu = node.create_publisher(Imu, '/car/imu/data', QoSProfile(
        depth=100, reliability=ReliabilityPolicy.BEST_EFFORT))
    joints = node.create_publisher(JointState, '/car/joint_states', 100)

    # The original run: the sedan in lockstep, recorded.
    bag = tmp_path / 'bag'
    result = subprocess.run(
        [str(SUSPENSION), 'bringup', str(original), '--mode', 'active', '--domain-id',
         str(private_domain_id()), ON_PRIVATE_DOMAIN, '--record', str(bag),
         '--log-dir', str(tmp_path / 'logs')],
        capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr
    recorded = _bag_messages(bag / 'active' if (bag / 'active').exists() else bag)
    steps = round(DURATION * 1000) + 1
    # by stamp, once each (the lockstep plant may resend a step's sensors; so may the
    # controller its command: the same values)
    imus = {_stamp(m): m for m in reversed(recorded['sensors/imu'])}
    struts = {_stamp(m): m for m in reversed(recorded['sensors/suspension'])}
    commands = {_stamp(m): list(m.effort) for m in recorded['actuator/command']}
    assert len(imus) == len(struts) == len(commands) == steps
    assert max(abs(f) for force in commands.values() for f in force) > 10.0   # not zeros

    assert wait_for(lambda: imu.get_subscription_count() and joints.get_subscription_count()
                    and command_topic.connected and effort_topic.connected, 30.0), \
        estimator.describe() + controller.describe()
    time.sleep(1.0)     # the estimator's estimate/* matched by the controller

    names = ('wheel_front_left',) + CAR_JOINTS
    original_stamp = {}     # the replay's stamp (the wall clock as it is sent) -> the run's
    for sent, stamp in enumerate(sorted(imus)):
        # One step at a time: each step once the previous one's command came. A realtime
        # estimator and controller that find several steps waiting compute them all and
        # answer the newest only (a car's loop that fell behind), and a best-effort reader
        # that falls further behind than its history (100 in realtime) loses the oldest (468
        # of 501 steps seen in a full test run on a loaded machine, 50 steps ahead)
        assert wait_for(lambda: len(command_topic.messages) >= sent, 30.0, 0.0005), \
            f'{len(command_topic.messages)} commands after {sent} steps'
        imu_message_, suspension = imus[stamp], struts[stamp]
        now = time.time_ns()
        original_stamp[now] = stamp
        _set_stamp(imu_message_, now)
        # what the broadcaster publishes: every joint, its own names, the stamp of the step
        car_joints = joint_state(names, now, [0.0] + list(suspension.position),
                                 [0.0] + list(suspension.velocity),
                                 [0.0] + list(suspension.effort))
        imu.publish(imu_message_)
        joints.publish(car_joints)
    assert wait_for(lambda: len(command_topic.messages) >= steps, 30.0), \
        f'{len(command_topic.messages)} commands of {steps}\n' + estimator.describe() + \
        controller.describe()
    replayed = {}
    for message in command_topic.messages:
        stamp = original_stamp.get(_stamp(message))
        if stamp is not None:
            replayed[stamp] = list(message.effort)
    assert replayed.keys() == commands.keys()
    mismatched = [s for s in commands if replayed[s] != commands[s]]
    assert not mismatched, f'{len(mismatched)} commands differ, first at {mismatched[0]} ns'
    # the effort twin: the same forces, rear then front
    assert wait_for(lambda: len(effort_topic.messages) >= len(command_topic.messages), 10.0)
    efforts = [list(m.data) for m in effort_topic.messages]
    assert efforts == [[m.effort[1], m.effort[0]] for m in command_topic.messages]
    assert math.isfinite(sum(sum(e) for e in efforts))
    assert estimator.running and controller.running


def test_the_real_car_params_file_runs_the_estimator_and_controller_on_a_cars_topics(
        launcher, probe):
    # config/real_car.yaml as docs/vehicle_stack.md starts it: its model_file a package URI,
    # the car's joint names, the forward command controller's joints; no plant, no road.
    remappings = {'sensors/imu': '/imu/data', 'sensors/suspension': '/joint_states'}
    estimator = launcher.start('estimator', REAL_CAR, {}, remappings)
    controller = launcher.start('controller', REAL_CAR, {}, {
        'effort_controller/commands': '/suspension_effort_controller/commands'})
    efforts = TopicRecorder(probe, Float64MultiArray,
                            '/suspension_effort_controller/commands', depth=1000)
    node = probe.node
    imu = node.create_publisher(Imu, '/imu/data', QoSProfile(
        depth=100, reliability=ReliabilityPolicy.BEST_EFFORT))
    joints = node.create_publisher(JointState, '/joint_states', 100)
    assert wait_for(lambda: imu.get_subscription_count() and joints.get_subscription_count()
                    and efforts.connected, 30.0), estimator.describe() + controller.describe()
    time.sleep(1.0)     # the estimator's estimate/* matched by the controller
    names = ('steering_joint', 'front_suspension_joint', 'rear_suspension_joint',
             'front_actuator_joint', 'rear_actuator_joint')
    for k in range(300):    # the car at rest, then a bump under the front strut
        # each step once the previous one is answered (a realtime loop that finds several
        # steps waiting answers the newest only), or after 0.2 s (a best-effort loss)
        wait_for(lambda: len(efforts.messages) >= k, 0.2, 0.0005)
        now = time.time_ns()
        deflection = -0.02 if 100 <= k < 120 else 0.0
        imu.publish(imu_message(now, 0.0, 0.0, GRAVITY))
        joints.publish(joint_state(names, now, [0.1, deflection, 0.0, 0.0, 0.0],
                                   [0.0, 0.0, 0.0, 0.0, 0.0], [0.0] * 5))
    assert wait_for(lambda: len(efforts.messages) >= 250, 20.0), \
        f'{len(efforts.messages)} commands\n' + estimator.describe() + controller.describe()
    data = np.array([list(m.data) for m in efforts.messages])
    assert data.shape[1] == 2 and np.all(np.isfinite(data))
    assert np.max(np.abs(data[:, 0])) > 1.0           # the front actuator answers the bump
    for process in (estimator, controller):
        assert process.running, process.describe()
    assert 'suspension_plant' not in {n for n, _ in node.get_node_names_and_namespaces()}
