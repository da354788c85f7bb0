# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Messages of the node graph: building them and reading them back, checked.

Every node converts between its core's numpy values and messages here, and nowhere else:
stamps, ``sensor_msgs/JointState`` always filled to the length of ``name``
(:func:`joint_state`) and read back by name with checks (:func:`joint_values`), the plant's
sensors, the estimator's estimates and the actuator command. A message that cannot be used
raises :class:`~active_suspension.protocol.stamps.InputError`, whose ``reason`` is the
counter it goes to.

"""

import functools
import math
import sys

from active_suspension.contract import GRAPH_DEPTH, IMU_FRAME, SUSPENSION_JOINTS
from active_suspension.control.estimators import Estimate
from active_suspension.model.sensors import MEASUREMENTS, pitch_quaternion, quaternion_pitch
from active_suspension.nodes.cdr import write_imu, write_joint_state
from active_suspension.protocol.stamps import InputError
from active_suspension.vehicle import AXLES
from builtin_interfaces.msg import Time
import numpy as np
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64MultiArray


def queue_depth(lockstep):
    """Return the history depth of the graph's topics in lockstep or realtime mode."""
    return GRAPH_DEPTH['lockstep' if lockstep else 'realtime']


#: Joint names of ``sensors/suspension`` (see the contract).
SUSPENSION_NAMES = SUSPENSION_JOINTS

_INDEX = {name: k for k, name in enumerate(MEASUREMENTS)}
_IMU = [_INDEX[name] for name in ('pitch', 'pitch_rate', 'accel_z')]
_DEFLECTION = [_INDEX[f'deflection_{axle}'] for axle in AXLES]
_DEFLECTION_RATE = [_INDEX[f'deflection_rate_{axle}'] for axle in AXLES]
_STRUT_FORCE = [_INDEX[f'strut_force_{axle}'] for axle in AXLES]
_ROAD_FORCE = [_INDEX[f'road_force_{axle}'] for axle in AXLES]
_ACTUATOR_FORCE = [_INDEX[f'actuator_force_{axle}'] for axle in AXLES]


#: Largest magnitude the estimator and controller take in a message value (SI units: no
#: sensor or estimate of a car comes near 1e9 m, m/s, N or rad/s); beyond it a message is
#: dropped as 'range', so that what passes keeps every filter and law finite.
VALUE_LIMIT = 1e9

_LARGEST = sys.float_info.max


def stamp_ns(stamp):
    """Return a ``builtin_interfaces/Time`` as integer nanoseconds."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def time_message(nanoseconds):
    """Return integer nanoseconds (>= 0) as a ``builtin_interfaces/Time``."""
    nanoseconds = int(nanoseconds)
    return Time(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


def clock_message(nanoseconds):
    """Return a ``rosgraph_msgs/Clock`` at ``nanoseconds``."""
    return Clock(clock=time_message(nanoseconds))


def joint_state(names, stamp, position=None, velocity=None, effort=None, into=None):
    """
    Return a ``sensor_msgs/JointState`` with every array as long as ``names``.

    Parameters
    ----------
    names : sequence of str
        Joint names.
    stamp : int
        ``header.stamp`` [ns].
    position, velocity, effort : array_like, optional
        Values per name; a missing one is zeros (the rosbags reader rejects a message that
        ends in an empty float64 array).
    into : sensor_msgs.msg.JointState, optional
        A message made by this function for the same ``names``, to fill again instead of
        making a new one (a publisher sends a copy: the message may be filled again once
        published; making one costs more than filling it).

    """
    count = len(names)
    if into is None:
        message = JointState(name=list(names))
    else:
        message = into
    message.header.stamp = time_message(stamp)
    zeros = [0.0] * count
    message.position = zeros if position is None else [float(v) for v in position]
    message.velocity = zeros if velocity is None else [float(v) for v in velocity]
    message.effort = zeros if effort is None else [float(v) for v in effort]
    if not len(message.position) == len(message.velocity) == len(message.effort) == count:
        raise ValueError(f'joint_state: {count} names but arrays of lengths '
                         f'{len(message.position)}, {len(message.velocity)}, '
                         f'{len(message.effort)}')
    return message


def joint_values(message, names, fields=('position', 'velocity', 'effort'), exact=False,
                 limit=None):
    """
    Read ``fields`` of a JointState for ``names`` (in that order, any order in the message).

    Parameters
    ----------
    message : sensor_msgs.msg.JointState
        The message.
    names : sequence of str
        The joints wanted, in the order returned.
    fields : sequence of str
        Of ``'position'``, ``'velocity'``, ``'effort'``.
    exact : bool
        Strict, as the estimator and controller read: refuse names other than ``names``
        too, and hold every array of the message, read or not, to the JointState rule
        (empty or as long as ``name``) and to the checks below.
    limit : float, optional
        Largest magnitude accepted (default: any finite value).

    Returns
    -------
    tuple of ndarray
        One array per field, shape ``(len(names),)``.

    Raises
    ------
    InputError
        ``reason`` ``'names'``: a name is missing or repeated (or, ``exact``, unknown);
        ``'size'``: a field's length differs from ``name``'s; ``'non-finite'``: a value is
        not finite; ``'range'``: a value beyond ``limit``.

    """
    given = list(message.name)
    if given == list(names) and len(set(given)) == len(given):
        columns = None      # the names wanted, in that order: no reordering
    else:
        if len(set(given)) != len(given):
            raise InputError(f'repeated joint names: {given}', 'names')
        unknown = set(given) - set(names) if exact else ()
        if unknown or not set(names) <= set(given):
            raise InputError(f'expected joints {list(names)}, got {given}', 'names')
        columns = [given.index(name) for name in names]
    checked = ('position', 'velocity', 'effort') if exact else fields
    # Plain Python on these few values: numpy's per-call overhead cost about 50 us a message.
    high = _LARGEST if limit is None else float(limit)
    low = -high
    arrays = {}
    for field in checked:
        values = getattr(message, field)
        if len(values) != len(given) and (field in fields or len(values) != 0):
            raise InputError(f'{field} has {len(values)} values for {len(given)} names',
                             'size')
        values = [float(v) for v in values] if exact or columns is None else \
            [float(values[k]) for k in columns]
        for value in values:
            if not low <= value <= high:     # also False for NaN
                if not all(map(math.isfinite, values)):
                    raise InputError(f'{field} is not finite: {values}', 'non-finite')
                raise InputError(f'{field} beyond +-{limit:g}: {values}', 'range')
        if field in fields:
            arrays[field] = np.array([values[k] for k in columns] if exact and columns
                                     is not None else values)
    return tuple(arrays[field] for field in fields)


def imu_message(stamp, pitch, pitch_rate, accel_z, variances=(0.0, 0.0, 0.0), into=None):
    """
    Return the body IMU as ``sensor_msgs/Imu``.

    Parameters
    ----------
    stamp : int
        [ns].
    pitch : float
        Rotation about y (positive nose down, REP 103) [rad], as the quaternion
        ``(0, sin(pitch / 2), 0, cos(pitch / 2))``.
    pitch_rate : float
        ``angular_velocity.y`` [rad/s].
    accel_z : float
        ``linear_acceleration.z``: the vertical specific force, gravity included (REP 145;
        +9.80665 on a car at rest, see :data:`~active_suspension.model.sensors.AT_REST`)
        [m/s^2].
    variances : sequence of 3 float
        Of pitch, pitch rate and acceleration (the squared noise parameters); the other
        axes are not in the planar model and have zero covariance.
    into : sensor_msgs.msg.Imu, optional
        A message made by this function, to fill again (see :func:`joint_state`).

    """
    message = Imu() if into is None else into
    message.header.stamp = time_message(stamp)
    message.header.frame_id = IMU_FRAME
    message.orientation.y, message.orientation.w = pitch_quaternion(pitch)
    message.angular_velocity.y = float(pitch_rate)
    message.linear_acceleration.z = float(accel_z)
    message.orientation_covariance[4] = float(variances[0])
    message.angular_velocity_covariance[4] = float(variances[1])
    message.linear_acceleration_covariance[8] = float(variances[2])
    return message


def imu_values(message, limit=None):
    """
    Return (pitch, pitch rate, vertical specific force) of an Imu (see :func:`imu_message`).

    The pitch is that of the orientation's yaw-pitch-roll (z-y-x) angles, so a car's IMU
    driver, whose orientation also holds the heading, reads as the package's own; the IMU
    is taken as mounted at the mass centre with base_link's axes (no mounting offset is
    corrected).

    Raises
    ------
    InputError
        ``'non-finite'``: a value used (or the orientation) is not finite; with ``limit``,
        ``'range'``: the rate or acceleration is beyond it, the orientation is not a unit
        quaternion (to 1e-6), or the driver gives none (``orientation_covariance[0]`` -1,
        REP 145): the estimator needs the pitch.

    """
    q = message.orientation
    quaternion = [float(q.x), float(q.y), float(q.z), float(q.w)]
    rates = [float(message.angular_velocity.y), float(message.linear_acceleration.z)]
    if not all(map(math.isfinite, quaternion + rates)):
        raise InputError(f'imu is not finite: orientation {quaternion}, pitch '
                         f'rate and acceleration {rates}', 'non-finite')
    if limit is not None:
        if message.orientation_covariance[0] == -1.0:
            raise InputError('imu has no orientation (orientation_covariance[0] is -1): the '
                             'estimator needs the pitch', 'range')
        try:
            norm = math.sqrt(math.fsum(value * value for value in quaternion))
        except OverflowError:
            norm = math.inf
        if not abs(norm - 1.0) <= 1e-6:
            raise InputError(f'imu orientation is not a unit quaternion (norm {norm:g})',
                             'range')
        if any(abs(value) > limit for value in rates):
            raise InputError(f'imu pitch rate or acceleration beyond +-{limit:g}: '
                             f'{rates}', 'range')
    x, y, z, w = quaternion
    if x == 0.0 and z == 0.0:       # a rotation about y alone (the plant's): exact
        pitch = quaternion_pitch(y, w)
    else:
        pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    return np.array([pitch, rates[0], rates[1]])


def sensor_messages(stamp, sample, noise, into=None):
    """
    Turn one sensor sample into the plant's three sensor messages.

    Parameters
    ----------
    stamp : int
        [ns].
    sample : ndarray
        In :data:`~active_suspension.model.sensors.MEASUREMENTS` order.
    noise : ndarray
        Noise standard deviation per measurement (for the IMU covariances).
    into : tuple of 3 messages, optional
        Messages made by this function, to fill again (see :func:`joint_state`).

    Returns
    -------
    (Imu, JointState, JointState)
        ``sensors/imu``, ``sensors/suspension`` (:data:`SUSPENSION_NAMES`: deflection,
        deflection rate, strut force; for the actuators the same stroke and their force
        sensor) and ``sensors/road_force`` (effort: the measured road force per axle).

    """
    imu, suspension, road_force = _sensor_fields(sample, noise)
    into = into or (None, None, None)
    return (imu_message(stamp, *imu, into=into[0]),
            joint_state(SUSPENSION_NAMES, stamp, *suspension, into=into[1]),
            joint_state(AXLES, stamp, *road_force, into=into[2]))


def sensor_payloads(stamp, sample, noise):
    """
    Return :func:`sensor_messages` as the plant sends them: serialized.

    ``(bytes, bytes, bytes)``: the Imu as :func:`imu_bytes` writes it, the JointStates as
    :func:`~active_suspension.nodes.cdr.write_joint_state` does (rclpy's ``publish`` sends
    bytes as they are, without converting a message).

    """
    imu, suspension, road_force = _sensor_fields(sample, noise)
    return (imu_bytes(stamp, *imu),
            write_joint_state(_SUSPENSION_TUPLE, stamp, *suspension),
            write_joint_state(_AXLES_TUPLE, stamp, *road_force))


def imu_bytes(stamp, pitch, pitch_rate, accel_z, variances=(0.0, 0.0, 0.0)):
    """Return :func:`imu_message` of these arguments serialized (``cdr.write_imu``)."""
    y, w = pitch_quaternion(pitch)
    pitch_variance, rate_variance, accel_variance = (float(v) for v in variances)
    return write_imu(stamp, (
        0.0, y, 0.0, w, 0.0, 0.0, 0.0, 0.0, pitch_variance, 0.0, 0.0, 0.0, 0.0,
        0.0, float(pitch_rate), 0.0, 0.0, 0.0, 0.0, 0.0, rate_variance, 0.0, 0.0, 0.0, 0.0,
        0.0, 0.0, float(accel_z), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, accel_variance),
        IMU_FRAME)


_SUSPENSION_TUPLE = tuple(SUSPENSION_NAMES)
_AXLES_TUPLE = tuple(AXLES)


def _sensor_fields(sample, noise):
    # The fields of the three sensor messages: (imu_message's arguments, the suspension's
    # and the road force's position, velocity, effort)
    # Python floats: numpy's per-call overhead on these few values cost more than the rest
    values = [float(v) for v in sample]
    noise = [float(v) for v in noise]
    imu = [values[k] for k in _IMU] + [[noise[k] * noise[k] for k in _IMU]]
    deflection = [values[k] for k in _DEFLECTION]
    rate = [values[k] for k in _DEFLECTION_RATE]
    suspension = (deflection + deflection, rate + rate,
                  [values[k] for k in _STRUT_FORCE] + [values[k] for k in _ACTUATOR_FORCE])
    zeros = [0.0] * len(AXLES)
    road_force = (zeros, zeros, [values[k] for k in _ROAD_FORCE])
    return imu, suspension, road_force


def suspension_values(message, limit=VALUE_LIMIT):
    """Return (deflection, rate, force) of ``sensors/suspension``, checked (exact names)."""
    return joint_values(message, SUSPENSION_NAMES, exact=True, limit=limit)


def named_suspension_parser(names, limit=VALUE_LIMIT):
    """
    Return a reader of a car's suspension JointState whose joints have other names.

    ``names``: the message's names of :data:`SUSPENSION_NAMES` (strut front, rear, actuator
    front, rear), in that order. A joint_state_broadcaster publishes every joint of the car
    in its own order: the others are ignored, these read by name, each checked as
    :func:`suspension_values` checks them. The package's own names (``names`` equal to
    :data:`SUSPENSION_NAMES`) read exactly as :func:`suspension_values`.

    """
    names = tuple(names)
    if len(names) != len(SUSPENSION_NAMES) or len(set(names)) != len(names):
        raise ValueError(f'suspension joints: {len(SUSPENSION_NAMES)} different names '
                         f'({", ".join(SUSPENSION_NAMES)}) wanted, got {list(names)}')
    if names == SUSPENSION_NAMES:
        return functools.partial(suspension_values, limit=limit)
    return functools.partial(joint_values, names=names, limit=limit)


def road_force_values(message, limit=VALUE_LIMIT):
    """Return the measured road force per axle of ``sensors/road_force``, checked [N]."""
    return joint_values(message, AXLES, ('effort',), exact=True, limit=limit)[0]


def checked_imu_values(message, limit=VALUE_LIMIT):
    """Return :func:`imu_values` with the estimator's checks (unit quaternion, limit)."""
    return imu_values(message, limit=limit)


#: The estimator's input topics and how each message is checked and read.
SENSOR_PARSERS = {
    'sensors/imu': checked_imu_values,
    'sensors/suspension': suspension_values,
    'sensors/road_force': road_force_values,
}


def measurement_from_values(imu, suspension, road_force):
    """Return the MEASUREMENTS vector of the three checked sensor values (see below)."""
    sample = np.zeros(len(MEASUREMENTS))
    sample[_IMU] = imu
    deflection, rate, force = suspension
    sample[_DEFLECTION] = deflection[:2]
    sample[_DEFLECTION_RATE] = rate[:2]
    sample[_STRUT_FORCE] = force[:2]
    sample[_ACTUATOR_FORCE] = force[2:]
    sample[_ROAD_FORCE] = road_force
    return sample


def measurement_vector(imu, suspension, road_force, limit=VALUE_LIMIT):
    """
    Return the MEASUREMENTS vector of the three sensor messages (inverse of the above).

    Raises
    ------
    InputError
        A message is not a valid sensor message (see :func:`joint_values`).

    """
    return measurement_from_values(checked_imu_values(imu, limit),
                                   suspension_values(suspension, limit),
                                   road_force_values(road_force, limit))


def truth_road_force(truth):
    """Return the noise-free road force per axle of a MEASUREMENTS vector [N]."""
    return truth[_ROAD_FORCE]


def _wheel_states(state_names):
    return [state_names.index(f'z_wheel_{axle}') if f'z_wheel_{axle}' in state_names
            else None for axle in AXLES]


def estimate_messages(stamp, estimate: Estimate, state_names):
    """
    Turn an estimate into ``estimate/road_force`` and ``estimate/state``.

    ``estimate/road_force``: names ``front``, ``rear`` (position: body displacement,
    velocity: body velocity, effort: road force) and, when the model has wheels,
    ``wheel_front``, ``wheel_rear`` (position: wheel displacement, velocity: wheel velocity,
    effort: zero) and ``road_front``, ``road_rear`` (velocity: the estimated rate of the
    road height under the axle [m/s], the filter's random-walk input when the road enters
    as a displacement, zero in force mode; position and effort: zero). The preview law
    feeds the front's road rate forward to the rear. ``estimate/state``: names
    ``state_names``, position the state.

    """
    return (estimate_road_force_message(stamp, estimate, state_names),
            estimate_state_message(stamp, estimate, state_names))


def estimate_road_force_message(stamp, estimate: Estimate, state_names, into=None):
    """Return ``estimate/road_force`` (see :func:`estimate_messages`; ``into``: joint_state)."""
    names, position, velocity, effort = _estimate_road_force_fields(estimate, state_names)
    return joint_state(names, stamp, position, velocity, effort, into=into)


def estimate_road_force_bytes(stamp, estimate: Estimate, state_names):
    """Return ``estimate/road_force`` serialized (:func:`~.cdr.write_joint_state`)."""
    names, position, velocity, effort = _estimate_road_force_fields(estimate, state_names)
    return write_joint_state(names, stamp, position, velocity, effort)


def _estimate_road_force_fields(estimate, state_names):
    wheels, names = _estimate_names(tuple(state_names))
    position = estimate.body_displacement.tolist()
    velocity = estimate.body_velocity.tolist()
    effort = estimate.road_force.tolist()
    if wheels:
        position += [float(estimate.state[k]) for k in wheels] + [0.0, 0.0]
        velocity += estimate.wheel_velocity.tolist() + estimate.road_velocity.tolist()
        effort += [0.0, 0.0, 0.0, 0.0]
    return names, position, velocity, effort


def estimate_state_message(stamp, estimate: Estimate, state_names, into=None):
    """Return ``estimate/state`` (see :func:`estimate_messages`; ``into``: joint_state)."""
    return joint_state(state_names, stamp, estimate.state.tolist(), into=into)


def estimate_state_bytes(stamp, estimate: Estimate, state_names):
    """Return ``estimate/state`` serialized (:func:`~.cdr.write_joint_state`)."""
    count = len(state_names)
    zeros = [0.0] * count
    return write_joint_state(tuple(state_names), stamp, estimate.state.tolist(), zeros, zeros)


@functools.lru_cache(maxsize=16)
def _estimate_names(state_names):
    # (the wheel displacement states' indices, empty without wheels; the joint names of
    # estimate/road_force) for a model's state names, worked out once per model
    wheels = tuple(k for k in _wheel_states(state_names) if k is not None)
    names = tuple(AXLES) + (tuple(f'{part}_{a}' for part in ('wheel', 'road') for a in AXLES)
                            if wheels else ())
    return wheels, names


def estimate_road_force_values(message, state_names, limit=VALUE_LIMIT):
    """
    Return the five arrays of an ``estimate/road_force`` message.

    Displacement, velocity and force of the body at the axles, wheel velocity, road
    velocity (zeros without wheels).

    The names must be exactly those :func:`estimate_messages` writes for ``state_names``.

    """
    wheels, names = _estimate_names(tuple(state_names))
    position, velocity, effort = joint_values(message, names, exact=True, limit=limit)
    wheel_velocity = velocity[2:4] if wheels else np.zeros(2)
    road_velocity = velocity[4:6] if wheels else np.zeros(2)
    return position[:2], velocity[:2], effort[:2], wheel_velocity, road_velocity


def estimate_state_values(message, state_names, limit=VALUE_LIMIT):
    """Return the state of ``estimate/state`` (position, names exactly ``state_names``)."""
    return joint_values(message, state_names, ('position',), exact=True, limit=limit)[0]


def estimate_parsers(state_names, limit=VALUE_LIMIT):
    """Return the controller's input topics and how each message is checked and read."""
    return {
        'estimate/road_force':
            lambda message: estimate_road_force_values(message, state_names, limit),
        'estimate/state': lambda message: estimate_state_values(message, state_names, limit),
    }


def estimate_from_values(road_force, state):
    """Return the :class:`Estimate` of the two checked estimator values (see below)."""
    displacement, velocity, force, wheel_velocity, road_velocity = road_force
    return Estimate(force, state, displacement, velocity, wheel_velocity, road_velocity)


def estimate_from_messages(road_force, state, state_names, limit=VALUE_LIMIT):
    """
    Return the :class:`Estimate` of the two estimator messages (inverse of the above).

    Raises
    ------
    InputError
        A message is not a valid estimate message (see :func:`joint_values`).

    """
    return estimate_from_values(estimate_road_force_values(road_force, state_names, limit),
                                estimate_state_values(state, state_names, limit))


def command_message(stamp, force, into=None):
    """Return ``actuator/command``: effort = the force per axle [N] (``into``: joint_state)."""
    return joint_state(AXLES, stamp, effort=force, into=into)


def command_bytes(stamp, force):
    """Return ``actuator/command`` serialized (:func:`~.cdr.write_joint_state`)."""
    return write_joint_state(_AXLES_TUPLE, stamp, _ZEROS_2, _ZEROS_2,
                             [float(value) for value in force])


_ZEROS_2 = (0.0, 0.0)


def effort_command_message(force, order, into=None):
    """
    Return the command in ros2_control's effort convention (a forward command controller).

    Parameters
    ----------
    force : sequence of 2 float
        Per axle, :data:`~active_suspension.vehicle.AXLES` order [N].
    order : sequence of int
        For each joint of the controller's ``joints`` parameter, in its order, the axle
        index (0 front, 1 rear) whose force it takes.
    into : std_msgs.msg.Float64MultiArray, optional
        A message made by this function, to fill again.

    Returns
    -------
    std_msgs.msg.Float64MultiArray
        ``data[i]`` the effort of joint i; the layout empty (a plain vector), as
        forward_command_controller reads it.

    """
    message = Float64MultiArray() if into is None else into
    message.data = [float(force[axle]) for axle in order]
    return message


def command_values(message, exact=False, limit=None):
    """
    Return the commanded force per axle of an ``actuator/command`` [N].

    ``exact`` and ``limit`` as for :func:`joint_values` (by default: other joints ignored,
    any finite force, for the plant's actuator model to limit).

    """
    return joint_values(message, AXLES, ('effort',), exact=exact, limit=limit)[0]
