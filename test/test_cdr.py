# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The graph's input messages read from their bytes (nodes/cdr.py) equal rclpy's own reading.

Random JointState, Imu and Clock messages (names of any text, arrays of any length with
nan, inf and extreme values, any stamp) serialized by rclpy, as DDS hands them over, are
read field for field as ``rclpy.serialization.deserialize_message`` reads them (floats to
the bit, names exactly); bytes cut short go to rclpy's reading, which raises on them as
its take would.

The writers (the graph's per-step outputs serialized for rclpy's ``publish`` of bytes) are
held to rclpy the other way round: what they write, rclpy's ``deserialize_message`` reads
as the message of those fields (floats to the bit), as long as rclpy's own serialization of
it (whose padding bytes it leaves as they were in memory: only the fields are compared);
each builder of the outboxes writes what its message builder makes.

"""

import math
import struct

from active_suspension.control.estimators import Estimate
from active_suspension.model.sensors import MEASUREMENTS
from active_suspension.nodes.cdr import (CdrError, fast_reader, read_clock, read_imu,
                                         read_joint_state, write_clock, write_imu,
                                         write_joint_state)
from active_suspension.nodes.messages import (
    command_bytes, command_message, estimate_road_force_bytes, estimate_road_force_message,
    estimate_state_bytes, estimate_state_message, sensor_messages, sensor_payloads)
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState

doubles = st.floats(allow_nan=True, allow_infinity=True, width=64)
names = st.text(st.characters(blacklist_categories=('Cs',), blacklist_characters='\x00'),
                max_size=12)
stamps = st.tuples(st.integers(-2**31, 2**31 - 1), st.integers(0, 2**32 - 1))


def bits(values):
    """Return the IEEE 754 bytes of each value (a nan equals a nan of the same payload)."""
    return [struct.pack('<d', v) for v in values]


def same_header(view, message):
    assert (view.header.stamp.sec, view.header.stamp.nanosec) == \
        (message.header.stamp.sec, message.header.stamp.nanosec)
    assert view.header.frame_id == message.header.frame_id


@settings(max_examples=300, deadline=None)
@given(stamp=stamps, frame=names, joints=st.lists(names, max_size=6),
       arrays=st.tuples(*[st.lists(doubles, max_size=7)] * 3))
def test_joint_state_reads_as_rclpy_reads_it(stamp, frame, joints, arrays):
    message = JointState(name=joints, position=arrays[0], velocity=arrays[1],
                         effort=arrays[2])
    message.header.stamp.sec, message.header.stamp.nanosec = stamp
    message.header.frame_id = frame
    data = serialize_message(message)
    view, reference = read_joint_state(data), deserialize_message(data, JointState)
    same_header(view, reference)
    assert list(view.name) == list(reference.name) == joints
    for field in ('position', 'velocity', 'effort'):
        assert bits(getattr(view, field)) == bits(getattr(reference, field))


@settings(max_examples=200, deadline=None)
@given(stamp=stamps, frame=names, values=st.lists(doubles, min_size=37, max_size=37))
def test_imu_reads_as_rclpy_reads_it(stamp, frame, values):
    message = Imu()
    message.header.stamp.sec, message.header.stamp.nanosec = stamp
    message.header.frame_id = frame
    q = message.orientation
    q.x, q.y, q.z, q.w = values[0:4]
    message.orientation_covariance = values[4:13]
    a = message.angular_velocity
    a.x, a.y, a.z = values[13:16]
    message.angular_velocity_covariance = values[16:25]
    b = message.linear_acceleration
    b.x, b.y, b.z = values[25:28]
    message.linear_acceleration_covariance = values[28:37]
    data = serialize_message(message)
    view, reference = read_imu(data), deserialize_message(data, Imu)
    same_header(view, reference)
    for vector in ('orientation', 'angular_velocity', 'linear_acceleration'):
        axes = 'xyzw' if vector == 'orientation' else 'xyz'
        assert bits([getattr(getattr(view, vector), k) for k in axes]) == \
            bits([getattr(getattr(reference, vector), k) for k in axes])
        covariance = vector + '_covariance'
        assert bits(getattr(view, covariance)) == bits(getattr(reference, covariance))


@given(stamp=stamps)
def test_clock_reads_as_rclpy_reads_it(stamp):
    message = Clock()
    message.clock.sec, message.clock.nanosec = stamp
    view = read_clock(serialize_message(message))
    assert (view.clock.sec, view.clock.nanosec) == stamp


def test_bytes_cut_short_go_to_rclpy_which_raises():
    message = JointState(name=['front', 'rear'], position=[1.0, 2.0], velocity=[3.0, 4.0],
                         effort=[math.inf, -0.0])
    data = serialize_message(message)
    received = []
    raw, callback = fast_reader(JointState, received.append)
    assert raw
    callback(data)
    assert received[0].effort == (math.inf, -0.0) and received[0].name == ['front', 'rear']
    for cut in (0, 3, 10, 30, 60, 90):
        with pytest.raises(CdrError):
            read_joint_state(data[:cut])
        with pytest.raises(RuntimeError, match='deserialize'):
            callback(data[:cut])
    assert len(received) == 1
    # another type is subscribed as before: rclpy makes its message
    assert fast_reader(Imu, print)[0] and not fast_reader(str, print)[0]


ns_stamps = st.integers(0, 2**31 * 1_000_000_000 - 1)


def same_joint_state(read, message):
    same_header(read, message)
    assert list(read.name) == list(message.name)
    for field in ('position', 'velocity', 'effort'):
        assert bits(getattr(read, field)) == bits(getattr(message, field))


@settings(max_examples=300, deadline=None)
@given(stamp=ns_stamps, frame=names, data=st.data(),
       joints=st.lists(names, min_size=1, max_size=8))
def test_a_joint_state_written_is_what_rclpy_reads(stamp, frame, data, joints):
    arrays = [data.draw(st.lists(doubles, min_size=len(joints), max_size=len(joints)))
              for _ in range(3)]
    written = write_joint_state(tuple(joints), stamp, *arrays, frame_id=frame)
    message = JointState(name=joints, position=arrays[0], velocity=arrays[1],
                         effort=arrays[2])
    message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
    message.header.frame_id = frame
    same_joint_state(deserialize_message(written, JointState), message)
    assert len(written) == len(serialize_message(message))
    same_joint_state(read_joint_state(written), message)


def test_a_joint_state_with_arrays_not_as_long_as_its_names_is_refused():
    with pytest.raises(ValueError, match='2 names but arrays of lengths 2, 1, 2'):
        write_joint_state(('front', 'rear'), 0, [0.0, 0.0], [0.0], [0.0, 0.0])


@settings(max_examples=200, deadline=None)
@given(stamp=ns_stamps, frame=names, values=st.lists(doubles, min_size=37, max_size=37))
def test_an_imu_written_is_what_rclpy_reads(stamp, frame, values):
    written = write_imu(stamp, values, frame)
    message = deserialize_message(written, Imu)
    assert (message.header.stamp.sec, message.header.stamp.nanosec) == \
        divmod(stamp, 1_000_000_000)
    assert message.header.frame_id == frame
    got = [message.orientation.x, message.orientation.y, message.orientation.z,
           message.orientation.w, *message.orientation_covariance,
           message.angular_velocity.x, message.angular_velocity.y, message.angular_velocity.z,
           *message.angular_velocity_covariance, message.linear_acceleration.x,
           message.linear_acceleration.y, message.linear_acceleration.z,
           *message.linear_acceleration_covariance]
    assert bits(got) == bits(values)
    assert len(written) == len(serialize_message(message))
    assert bits(read_imu(written).linear_acceleration_covariance) == bits(values[28:37])


@given(stamp=ns_stamps)
def test_a_clock_written_is_what_rclpy_reads(stamp):
    clock = deserialize_message(write_clock(stamp), Clock).clock
    assert (clock.sec, clock.nanosec) == divmod(stamp, 1_000_000_000)


#: The sedan's states (with wheels) and the paper's (without).
SEDAN_STATES = ['v_front', 'v_rear', 'v_wheel_front', 'v_wheel_rear', 'F_tire_front',
                'F_spring_front', 'F_tire_rear', 'F_spring_rear', 'z_front', 'z_rear',
                'z_road_front', 'z_wheel_front', 'z_road_rear', 'z_wheel_rear']
PAPER_STATES = ['v_front', 'v_rear', 'F_spring_front', 'F_spring_rear', 'z_front', 'z_rear']


@settings(max_examples=100, deadline=None)
@given(stamp=ns_stamps, seed=st.integers(0, 2**32 - 1), wheels=st.booleans())
def test_the_outboxes_write_what_their_message_builders_make(stamp, seed, wheels):
    rng = np.random.default_rng(seed)
    sample = rng.normal(size=len(MEASUREMENTS)) * 10.0 ** rng.integers(-6, 6)
    noise = rng.uniform(size=len(MEASUREMENTS))
    imu, suspension, road_force = sensor_messages(stamp, sample, noise)
    written = sensor_payloads(stamp, sample, noise)
    assert deserialize_message(written[0], Imu) == imu
    assert read_imu(written[0]) == read_imu(serialize_message(imu))
    same_joint_state(deserialize_message(written[1], JointState), suspension)
    same_joint_state(deserialize_message(written[2], JointState), road_force)
    force = rng.normal(size=2) * 1e3
    same_joint_state(deserialize_message(command_bytes(stamp, force), JointState),
                     command_message(stamp, force))
    states = SEDAN_STATES if wheels else PAPER_STATES
    estimate = Estimate.from_vector(rng.normal(size=len(Estimate.zero(
        len(states)).to_vector())))
    same_joint_state(deserialize_message(
        estimate_road_force_bytes(stamp, estimate, states), JointState),
        estimate_road_force_message(stamp, estimate, states))
    same_joint_state(deserialize_message(
        estimate_state_bytes(stamp, estimate, states), JointState),
        estimate_state_message(stamp, estimate, states))
