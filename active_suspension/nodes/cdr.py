# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The graph's per-step input messages read from their serialized form (CDR), without rclpy.

A subscription of ``sensor_msgs/JointState``, ``sensor_msgs/Imu`` or ``rosgraph_msgs/Clock``
made with :func:`fast_reader` takes each message as the bytes DDS holds (rclpy's ``raw``
take) and reads them here into a light, read-only object with the message's field names
(``header.stamp.sec``, ``name``, ``position``, ``orientation.y``, ``clock.nanosec``, ...),
instead of rclpy making the message's Python objects (JointState: a Header, a Time, three
``array.array`` and the names, about 18 us a message here, against about 3 us). What the
nodes read from a message is the same: the values are the bytes' doubles and integers,
the names their UTF-8 strings (test_cdr.py holds every field equal to rclpy's own
``deserialize_message`` over random messages).

The format: an encapsulation header of 4 bytes (``00 01 00 00``: plain CDR, little
endian), then the fields in order, each aligned to its own size from the end of the header
(a string is its length as uint32, NUL included, then its bytes; a sequence its count as
uint32, then its elements; a fixed array only its elements).

Bytes this reader does not read (cut short, a length beyond the end, another
encapsulation such as big endian) go to rclpy's own deserialization, which reads them or
raises as a take of them would.

"""

import struct

from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState


class CdrError(ValueError):
    """The bytes are not a message this reader can read."""


class Stamp:
    """``builtin_interfaces/Time``: ``sec``, ``nanosec``."""

    __slots__ = ('sec', 'nanosec')

    def __init__(self, sec, nanosec):
        self.sec, self.nanosec = sec, nanosec


class Header:
    """``std_msgs/Header``: ``stamp``, ``frame_id``."""

    __slots__ = ('stamp', 'frame_id')

    def __init__(self, stamp, frame_id):
        self.stamp, self.frame_id = stamp, frame_id


class JointStateView:
    """``sensor_msgs/JointState`` as read: ``header``, ``name``, ``position``, ..."""

    __slots__ = ('header', 'name', 'position', 'velocity', 'effort')

    def __init__(self, header, name, position, velocity, effort):
        self.header, self.name = header, name
        self.position, self.velocity, self.effort = position, velocity, effort


class Vector:
    """``geometry_msgs/Vector3`` or ``Quaternion``: ``x``, ``y``, ``z`` (and ``w``)."""

    __slots__ = ('x', 'y', 'z', 'w')

    def __init__(self, x, y, z, w=None):
        self.x, self.y, self.z, self.w = x, y, z, w


class ImuView:
    """``sensor_msgs/Imu`` as read: the header, the three vectors and their covariances."""

    __slots__ = ('header', 'orientation', 'orientation_covariance', 'angular_velocity',
                 'angular_velocity_covariance', 'linear_acceleration',
                 'linear_acceleration_covariance')

    def __init__(self, header, orientation, orientation_covariance, angular_velocity,
                 angular_velocity_covariance, linear_acceleration,
                 linear_acceleration_covariance):
        self.header = header
        self.orientation = orientation
        self.orientation_covariance = orientation_covariance
        self.angular_velocity = angular_velocity
        self.angular_velocity_covariance = angular_velocity_covariance
        self.linear_acceleration = linear_acceleration
        self.linear_acceleration_covariance = linear_acceleration_covariance


class ClockView:
    """``rosgraph_msgs/Clock`` as read: ``clock``."""

    __slots__ = ('clock',)

    def __init__(self, clock):
        self.clock = clock


class _Cursor:
    """Reads aligned CDR values from ``data`` from ``offset`` on."""

    __slots__ = ('data', 'offset', 'order', 'end')

    def __init__(self, data):
        if len(data) < 4 or data[0] != 0 or data[1] != 1:
            raise CdrError('not plain little-endian CDR')
        self.data, self.offset, self.end = data, 4, len(data)
        self.order = '<'

    def _align(self, size):
        # alignment counts from the end of the encapsulation header
        self.offset += -(self.offset - 4) % size

    def uint32(self):
        self._align(4)
        offset = self.offset
        if offset + 4 > self.end:
            raise CdrError('cut short')
        self.offset = offset + 4
        return struct.unpack_from(self.order + 'I', self.data, offset)[0]

    def time(self):
        self._align(4)
        offset = self.offset
        if offset + 8 > self.end:
            raise CdrError('cut short')
        self.offset = offset + 8
        return Stamp(*struct.unpack_from(self.order + 'iI', self.data, offset))

    def string(self):
        length = self.uint32()
        offset = self.offset
        if length == 0 or offset + length > self.end or self.data[offset + length - 1] != 0:
            raise CdrError('a string without its end')
        self.offset = offset + length
        return bytes(self.data[offset:offset + length - 1]).decode('utf-8')

    def doubles(self, count):
        if count:
            self._align(8)
        offset = self.offset
        if offset + 8 * count > self.end:
            raise CdrError('cut short')
        self.offset = offset + 8 * count
        return struct.unpack_from(f'{self.order}{count}d', self.data, offset)

    def header(self):
        stamp = self.time()
        return Header(stamp, self.string())


def read_joint_state(data):
    """Return a :class:`JointStateView` of serialized ``sensor_msgs/JointState`` bytes."""
    cursor = _Cursor(data)
    header = cursor.header()
    count = cursor.uint32()
    if count > cursor.end:
        raise CdrError('more names than bytes')
    names = [cursor.string() for _ in range(count)]
    arrays = []
    for _ in range(3):
        length = cursor.uint32()
        if length > cursor.end:
            raise CdrError('more values than bytes')
        arrays.append(cursor.doubles(length))
    return JointStateView(header, names, *arrays)


def read_imu(data):
    """Return an :class:`ImuView` of serialized ``sensor_msgs/Imu`` bytes."""
    cursor = _Cursor(data)
    header = cursor.header()
    orientation = Vector(*cursor.doubles(4))
    orientation_covariance = cursor.doubles(9)
    angular_velocity = Vector(*cursor.doubles(3))
    angular_velocity_covariance = cursor.doubles(9)
    linear_acceleration = Vector(*cursor.doubles(3))
    return ImuView(header, orientation, orientation_covariance, angular_velocity,
                   angular_velocity_covariance, linear_acceleration, cursor.doubles(9))


def read_clock(data):
    """Return a :class:`ClockView` of serialized ``rosgraph_msgs/Clock`` bytes."""
    return ClockView(_Cursor(data).time())


#: The message types read here, and their readers.
READERS = {JointState: read_joint_state, Imu: read_imu, Clock: read_clock}


def fast_reader(message_type, callback):
    """
    Return ``(raw, callback)`` for a subscription of ``message_type`` calling ``callback``.

    For a type of :data:`READERS`: ``raw`` True (the subscription takes the bytes) and a
    callback that reads them and calls ``callback`` with the result; for another type
    ``(False, callback)``, as given.

    """
    read = READERS.get(message_type)
    if read is None:
        return False, callback

    def on_bytes(data):
        try:
            message = read(data)
        except (CdrError, struct.error, UnicodeDecodeError):
            message = deserialize_message(data, message_type)
        callback(message)

    return True, on_bytes
