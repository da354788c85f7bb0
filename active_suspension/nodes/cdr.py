# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The graph's per-step messages read from and written as their serialized form (CDR).

A subscription of ``sensor_msgs/JointState``, ``sensor_msgs/Imu`` or ``rosgraph_msgs/Clock``
made with :func:`fast_reader` takes each message as the bytes DDS holds (rclpy's ``raw``
take) and reads them here into a read-only named tuple with the message's field names
(``header.stamp.sec``, ``name``, ``position``, ``orientation.y``, ``clock.nanosec``, ...),
instead of rclpy making the message's Python objects (JointState: a Header, a Time, three
``array.array`` and the names). rclpy's ``deserialize_message`` and this reader, quiet,
best of 3 here: JointState 17.8 and 4.8 us, Imu 28.6 and 3.6 us, Clock 7.3 and 0.8 us. What the
nodes read from a message is the same: the values are the bytes' doubles and integers,
the names their UTF-8 strings (test_cdr.py holds every field equal to rclpy's own
``deserialize_message`` over random messages).

The other way, :func:`write_joint_state` and :func:`write_clock` give the bytes of the
graph's per-step outputs (the plant's JointStates and ``/clock``, the estimates, the
commands), which rclpy's ``publish`` sends as they are: rclpy converting a Python message
for its serializer cost about 12 us of the 18 a JointState took to publish here. rclpy's
``deserialize_message`` reads them as the message of the same fields (test_cdr.py).

The format: an encapsulation header of 4 bytes (``00 01 00 00``: plain CDR, little
endian), then the fields in order, each aligned to its own size from the end of the header
(a string is its length as uint32, NUL included, then its bytes; a sequence its count as
uint32, then its elements; a fixed array only its elements).

Bytes this reader does not read (cut short, a length beyond the end, another
encapsulation such as big endian) go to rclpy's own deserialization, which reads them or
raises as a take of them would.

"""

from collections import namedtuple
import struct

from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState


class CdrError(ValueError):
    """The bytes are not a message this reader can read."""


#: ``builtin_interfaces/Time``.
Stamp = namedtuple('Stamp', 'sec nanosec')
#: ``std_msgs/Header``.
Header = namedtuple('Header', 'stamp frame_id')
#: ``sensor_msgs/JointState`` as read (the arrays as tuples).
JointStateView = namedtuple('JointStateView', 'header name position velocity effort')
#: ``geometry_msgs/Vector3`` (``w`` None) or ``Quaternion``.
Vector = namedtuple('Vector', 'x y z w', defaults=(None,))
#: ``sensor_msgs/Imu`` as read: the header, the three vectors and their covariances.
ImuView = namedtuple('ImuView', 'header orientation orientation_covariance angular_velocity '
                     'angular_velocity_covariance linear_acceleration '
                     'linear_acceleration_covariance')
#: ``rosgraph_msgs/Clock`` as read.
ClockView = namedtuple('ClockView', 'clock')


_HEADER = struct.Struct('<iII').unpack_from       # stamp.sec, stamp.nanosec, len(frame_id)
_UINT32 = struct.Struct('<I').unpack_from
_IMU_VALUES = struct.Struct('<37d').unpack_from   # 3 vectors and 3 covariances, in order
_CLOCK = struct.Struct('<iI').unpack_from
#: Readers of n doubles, for the n the graph's messages have (others are not kept).
_DOUBLES = {count: struct.Struct(f'<{count}d').unpack_from for count in range(17)}


def _check_encapsulation(data, size):
    # plain CDR, little endian, and at least ``size`` bytes
    if len(data) < size or data[0] != 0 or data[1] != 1:
        raise CdrError('not plain little-endian CDR')


def _header(data):
    # The std_msgs/Header after the encapsulation, which starts every message read here
    # at offset 4; returns the header and the offset after it.
    _check_encapsulation(data, 16)
    sec, nanosec, length = _HEADER(data, 4)
    end = 16 + length
    if length == 0 or end > len(data) or data[end - 1] != 0:
        raise CdrError('frame_id without its end')
    return Header(Stamp(sec, nanosec), data[16:end - 1].decode()), end


def _count(data, offset):
    # a uint32 (a length or a count), aligned to 4 from the end of the encapsulation
    offset += -offset % 4
    return _UINT32(data, offset)[0], offset + 4


def read_joint_state(data):
    """Return a :class:`JointStateView` of serialized ``sensor_msgs/JointState`` bytes."""
    header, offset = _header(data)
    size = len(data)
    count, offset = _count(data, offset)
    if count > size:
        raise CdrError('more names than bytes')
    names = []
    for _ in range(count):
        length, offset = _count(data, offset)
        end = offset + length
        if length == 0 or end > size or data[end - 1] != 0:
            raise CdrError('a name without its end')
        names.append(data[offset:end - 1].decode())
        offset = end
    arrays = []
    for _ in range(3):
        count, offset = _count(data, offset)
        if count == 0:
            arrays.append(())
            continue
        offset += -(offset - 4) % 8
        end = offset + 8 * count
        if end > size:
            raise CdrError('more values than bytes')
        read = _DOUBLES.get(count)
        arrays.append(read(data, offset) if read is not None
                      else struct.unpack_from(f'<{count}d', data, offset))
        offset = end
    return JointStateView(header, names, *arrays)


def read_imu(data):
    """Return an :class:`ImuView` of serialized ``sensor_msgs/Imu`` bytes."""
    header, offset = _header(data)
    v = _IMU_VALUES(data, offset + -(offset - 4) % 8)
    return ImuView(header, Vector(v[0], v[1], v[2], v[3]), v[4:13], Vector(*v[13:16]),
                   v[16:25], Vector(*v[25:28]), v[28:37])


def read_clock(data):
    """Return a :class:`ClockView` of serialized ``rosgraph_msgs/Clock`` bytes."""
    _check_encapsulation(data, 12)
    return ClockView(Stamp(*_CLOCK(data, 4)))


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


# Writing ---------------------------------------------------------------------------------

_ENCAPSULATION = b'\x00\x01\x00\x00'
_JOINT_STATE_LAYOUTS = {}


def _cdr_string(part, text):
    # a string at the end of ``part`` (a bytearray of the fields from offset 0, the end of
    # the encapsulation): aligned to 4, its length with the NUL, its bytes and the NUL
    part.extend(bytes(-len(part) % 4))
    encoded = text.encode() + b'\0'
    part.extend(struct.pack('<I', len(encoded)))
    part.extend(encoded)


def _joint_state_layout(frame_id, names, count):
    # The struct that packs a JointState of these names and frame, its arrays ``count``
    # long: the stamp, the bytes of the frame and names (the same for every message), then
    # the three arrays, each its count and its doubles (aligned to 8).
    key = (frame_id, names, count)
    layout = _JOINT_STATE_LAYOUTS.get(key)
    if layout is None:
        fixed = bytearray(8)                # the stamp's place
        _cdr_string(fixed, frame_id)
        fixed.extend(bytes(-len(fixed) % 4))
        fixed.extend(struct.pack('<I', len(names)))
        for name in names:
            _cdr_string(fixed, name)
        form, offset = f'<4siI{len(fixed) - 8}s', len(fixed)
        for _ in range(3):
            padding = -offset % 4
            form += f'{padding}xI'
            offset += padding + 4
            if count:
                padding = -offset % 8
                form += f'{padding}x{count}d'
                offset += padding + 8 * count
        layout = (struct.Struct(form).pack, bytes(fixed[8:]))
        if len(_JOINT_STATE_LAYOUTS) < 256:
            _JOINT_STATE_LAYOUTS[key] = layout
    return layout


def write_joint_state(names, stamp, position, velocity, effort, frame_id=''):
    """
    Return the serialized ``sensor_msgs/JointState`` of ``names`` at ``stamp`` [ns >= 0].

    What rclpy's ``deserialize_message`` reads as the message of these fields, as long as
    rclpy's serialization of it for one name or more (test_cdr.py; zeros where rclpy
    leaves its padding as it was in memory), so a publisher sends them as they are
    (rclpy's ``publish`` of bytes).
    ``names``: a tuple of str; ``position``, ``velocity``, ``effort``: as many floats as
    names each.

    """
    count = len(names)
    if not len(position) == len(velocity) == len(effort) == count:
        raise ValueError(f'write_joint_state: {count} names but arrays of lengths '
                         f'{len(position)}, {len(velocity)}, {len(effort)}')
    pack, fixed = _joint_state_layout(frame_id, names, count)
    sec, nanosec = divmod(int(stamp), 1_000_000_000)
    return pack(_ENCAPSULATION, sec, nanosec, fixed, count, *position, count, *velocity,
                count, *effort)


_IMU_LAYOUTS = {}


def write_imu(stamp, values, frame_id):
    """
    Return the serialized ``sensor_msgs/Imu`` at ``stamp`` [ns >= 0] in ``frame_id``.

    ``values``: the message's 37 floats in order (orientation x, y, z, w; its covariance;
    angular velocity x, y, z; its covariance; linear acceleration x, y, z; its covariance),
    what :func:`read_imu` reads back and rclpy's ``deserialize_message`` reads as the message
    of these fields (test_cdr.py).

    """
    pack = _IMU_LAYOUTS.get(frame_id)
    if pack is None:
        # the header's stamp and frame, then the doubles aligned to 8 from offset 4
        part = bytearray()
        _cdr_string(part, frame_id)
        end = 12 + len(part)
        layout = struct.Struct(f'<4siI{len(part)}s{-(end - 4) % 8}x37d')
        fixed = bytes(part)
        pack = _IMU_LAYOUTS[frame_id] = (layout.pack, fixed)
    sec, nanosec = divmod(int(stamp), 1_000_000_000)
    return pack[0](_ENCAPSULATION, sec, nanosec, pack[1], *values)


_CLOCK_WRITE = struct.Struct('<4siI').pack


def write_clock(stamp):
    """Return the serialized ``rosgraph_msgs/Clock`` at ``stamp`` [ns >= 0]."""
    sec, nanosec = divmod(int(stamp), 1_000_000_000)
    return _CLOCK_WRITE(_ENCAPSULATION, sec, nanosec)
