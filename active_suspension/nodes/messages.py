# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Messages of the node graph: building them, reading them back, stamps and step pairing.

Every node converts between its core's numpy values and messages here, and nowhere else:

* stamps: :func:`stamp_ns`, :func:`time_message`, :func:`step_time_ns` (the stamp of step
  k is ``round(k * 1e9 / rate_hz)`` ns of simulated time in lockstep mode);
* ``sensor_msgs/JointState`` with ``position``, ``velocity`` and ``effort`` always filled to
  the length of ``name`` (:func:`joint_state`), read back by name with checks
  (:func:`joint_values`, raising :class:`MessageError` for a message to drop and count);
* the plant's sensors (:func:`sensor_messages` / :func:`measurement_vector`: the
  :data:`~active_suspension.model.sensors.MEASUREMENTS` vector as ``sensors/imu``,
  ``sensors/suspension`` and ``sensors/road_force``), the estimator's output
  (:func:`estimate_messages` / :func:`estimate_from_messages`), the actuator command;
* :class:`StampSynchronizer` pairs the messages of several topics that carry one step (the
  same stamp); :class:`InputStatistics` counts an input's rate and latency from stamps,
  and the messages dropped by reason;
* :class:`StepInput` is the input side of the estimator and controller without ROS: every
  message checked (:data:`DROP_REASONS`), its stamp held to a window, paired by stamp,
  counted per topic and reason, and the wall time of the last valid message kept (stale
  inputs).

Bad input never raises anything but :class:`MessageError` here; its ``reason`` is the
counter it goes to.

"""

import functools
import math
import sys
import time

from active_suspension.control.estimators import Estimate
from active_suspension.model.sensors import MEASUREMENTS
from active_suspension.vehicle import AXLES
from builtin_interfaces.msg import Time
import numpy as np
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState

#: History depth of the graph's topics in realtime mode (reliable QoS, keep last): a
#: reader that falls behind loses the oldest messages rather than working through a backlog
#: (latency).
QUEUE_DEPTH = 100
#: The same in lockstep mode: 5 s of steps at 1 kHz, so a subscriber slower than a plant
#: running faster than real time (a recorder, ``ros2 topic echo``, a test's probe) can lag
#: that far behind without losing a message (a keep-last writer overwrites what its
#: readers have not acknowledged).
LOCKSTEP_QUEUE_DEPTH = 5000


def queue_depth(lockstep):
    """Return the history depth of the graph's topics in lockstep or realtime mode."""
    return LOCKSTEP_QUEUE_DEPTH if lockstep else QUEUE_DEPTH


#: Frame of the body IMU (the mass centre).
IMU_FRAME = 'base_link'

#: Joint names of ``sensors/suspension``: per axle the strut (deflection, rate, strut force),
#: then the actuator mounted across it (the same stroke; effort = its own force sensor).
SUSPENSION_NAMES = AXLES + tuple(f'actuator_{axle}' for axle in AXLES)

_INDEX = {name: k for k, name in enumerate(MEASUREMENTS)}
_IMU = [_INDEX[name] for name in ('pitch', 'pitch_rate', 'accel_z')]
_DEFLECTION = [_INDEX[f'deflection_{axle}'] for axle in AXLES]
_DEFLECTION_RATE = [_INDEX[f'deflection_rate_{axle}'] for axle in AXLES]
_STRUT_FORCE = [_INDEX[f'strut_force_{axle}'] for axle in AXLES]
_ROAD_FORCE = [_INDEX[f'road_force_{axle}'] for axle in AXLES]
_ACTUATOR_FORCE = [_INDEX[f'actuator_force_{axle}'] for axle in AXLES]


#: Why a message is dropped (the keys of the per-topic counts on /diagnostics):
#: a value not finite, an array of the wrong length, joint names missing, unknown or
#: repeated, a value beyond :data:`VALUE_LIMIT` (or an orientation that is not a unit
#: quaternion), a stamp outside the node's window.
DROP_REASONS = ('non-finite', 'size', 'names', 'range', 'stamp')

#: Largest magnitude the estimator and controller take in a message value (SI units: no
#: sensor or estimate of a car comes near 1e9 m, m/s, N or rad/s); beyond it a message is
#: dropped as 'range', so that what passes keeps every filter and law finite.
VALUE_LIMIT = 1e9

_LARGEST = sys.float_info.max

#: Most incomplete steps a :class:`StampSynchronizer` holds (beyond it those that can
#: never complete, else the newest, are evicted and counted).
MAX_PENDING = 64


class MessageError(ValueError):
    """
    A message that cannot be used (wrong names or lengths, not finite): drop it, count it.

    Parameters
    ----------
    text : str
        What is wrong.
    reason : str
        One of :data:`DROP_REASONS` (default ``'size'`` for a caller that gives none).

    """

    def __init__(self, text, reason='size'):
        super().__init__(text)
        self.reason = reason if reason in DROP_REASONS else 'size'


def stamp_ns(stamp):
    """Return a ``builtin_interfaces/Time`` as integer nanoseconds."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def time_message(nanoseconds):
    """Return integer nanoseconds (>= 0) as a ``builtin_interfaces/Time``."""
    nanoseconds = int(nanoseconds)
    return Time(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


def step_time_ns(step, rate_hz):
    """Return the time of step ``step`` at ``rate_hz``, ``round(step / rate_hz)`` [ns]."""
    return int(round(step * 1e9 / rate_hz))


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
    MessageError
        ``reason`` ``'names'``: a name is missing or repeated (or, ``exact``, unknown);
        ``'size'``: a field's length differs from ``name``'s; ``'non-finite'``: a value is
        not finite; ``'range'``: a value beyond ``limit``.

    """
    given = list(message.name)
    if given == list(names) and len(set(given)) == len(given):
        columns = None      # the names wanted, in that order: no reordering
    else:
        if len(set(given)) != len(given):
            raise MessageError(f'repeated joint names: {given}', 'names')
        unknown = set(given) - set(names) if exact else ()
        if unknown or not set(names) <= set(given):
            raise MessageError(f'expected joints {list(names)}, got {given}', 'names')
        columns = [given.index(name) for name in names]
    checked = ('position', 'velocity', 'effort') if exact else fields
    # Plain Python on these few values: numpy's per-call overhead cost about 50 us a message.
    high = _LARGEST if limit is None else float(limit)
    low = -high
    arrays = {}
    for field in checked:
        values = getattr(message, field)
        if len(values) != len(given) and (field in fields or len(values) != 0):
            raise MessageError(f'{field} has {len(values)} values for {len(given)} names',
                               'size')
        values = [float(v) for v in values] if exact or columns is None else \
            [float(values[k]) for k in columns]
        for value in values:
            if not low <= value <= high:     # also False for NaN
                if not all(map(math.isfinite, values)):
                    raise MessageError(f'{field} is not finite: {values}', 'non-finite')
                raise MessageError(f'{field} beyond +-{limit:g}: {values}', 'range')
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
        ``linear_acceleration.z``, from static equilibrium (gravity not included) [m/s^2].
    variances : sequence of 3 float
        Of pitch, pitch rate and acceleration (the squared noise parameters); the other
        axes are not in the planar model and have zero covariance.
    into : sensor_msgs.msg.Imu, optional
        A message made by this function, to fill again (see :func:`joint_state`).

    """
    message = Imu() if into is None else into
    message.header.stamp = time_message(stamp)
    message.header.frame_id = IMU_FRAME
    message.orientation.y = math.sin(0.5 * pitch)
    message.orientation.w = math.cos(0.5 * pitch)
    message.angular_velocity.y = float(pitch_rate)
    message.linear_acceleration.z = float(accel_z)
    message.orientation_covariance[4] = float(variances[0])
    message.angular_velocity_covariance[4] = float(variances[1])
    message.linear_acceleration_covariance[8] = float(variances[2])
    return message


def imu_values(message, limit=None):
    """
    Return (pitch, pitch rate, vertical acceleration) of an Imu (see :func:`imu_message`).

    Raises
    ------
    MessageError
        ``'non-finite'``: a value used (or the orientation) is not finite; with ``limit``,
        ``'range'``: the rate or acceleration is beyond it, or the orientation is not a
        unit quaternion (to 1e-6).

    """
    q = message.orientation
    quaternion = [float(q.x), float(q.y), float(q.z), float(q.w)]
    rates = [float(message.angular_velocity.y), float(message.linear_acceleration.z)]
    if not all(map(math.isfinite, quaternion + rates)):
        raise MessageError(f'imu is not finite: orientation {quaternion}, pitch '
                           f'rate and acceleration {rates}', 'non-finite')
    if limit is not None:
        try:
            norm = math.sqrt(math.fsum(value * value for value in quaternion))
        except OverflowError:
            norm = math.inf
        if not abs(norm - 1.0) <= 1e-6:
            raise MessageError(f'imu orientation is not a unit quaternion (norm {norm:g})',
                               'range')
        if any(abs(value) > limit for value in rates):
            raise MessageError(f'imu pitch rate or acceleration beyond +-{limit:g}: '
                               f'{rates}', 'range')
    return np.array([2.0 * math.atan2(quaternion[1], quaternion[3]), rates[0], rates[1]])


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
    # Python floats: numpy's per-call overhead on these few values cost more than the rest
    values = [float(v) for v in sample]
    noise = [float(v) for v in noise]
    into = into or (None, None, None)
    imu = imu_message(stamp, *(values[k] for k in _IMU),
                      variances=[noise[k] * noise[k] for k in _IMU], into=into[0])
    deflection = [values[k] for k in _DEFLECTION]
    rate = [values[k] for k in _DEFLECTION_RATE]
    suspension = joint_state(
        SUSPENSION_NAMES, stamp, deflection + deflection, rate + rate,
        [values[k] for k in _STRUT_FORCE] + [values[k] for k in _ACTUATOR_FORCE],
        into=into[1])
    road_force = joint_state(AXLES, stamp, effort=[values[k] for k in _ROAD_FORCE],
                             into=into[2])
    return imu, suspension, road_force


def suspension_values(message, limit=VALUE_LIMIT):
    """Return (deflection, rate, force) of ``sensors/suspension``, checked (exact names)."""
    return joint_values(message, SUSPENSION_NAMES, exact=True, limit=limit)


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
    MessageError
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
    wheels, names = _estimate_names(tuple(state_names))
    position = estimate.body_displacement.tolist()
    velocity = estimate.body_velocity.tolist()
    effort = estimate.road_force.tolist()
    if wheels:
        position += [float(estimate.state[k]) for k in wheels] + [0.0, 0.0]
        velocity += estimate.wheel_velocity.tolist() + estimate.road_velocity.tolist()
        effort += [0.0, 0.0, 0.0, 0.0]
    return joint_state(names, stamp, position, velocity, effort, into=into)


def estimate_state_message(stamp, estimate: Estimate, state_names, into=None):
    """Return ``estimate/state`` (see :func:`estimate_messages`; ``into``: joint_state)."""
    return joint_state(state_names, stamp, estimate.state.tolist(), into=into)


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
    MessageError
        A message is not a valid estimate message (see :func:`joint_values`).

    """
    return estimate_from_values(estimate_road_force_values(road_force, state_names, limit),
                                estimate_state_values(state, state_names, limit))


def command_message(stamp, force, into=None):
    """Return ``actuator/command``: effort = the force per axle [N] (``into``: joint_state)."""
    return joint_state(AXLES, stamp, effort=force, into=into)


def command_values(message, exact=False, limit=None):
    """
    Return the commanded force per axle of an ``actuator/command`` [N].

    ``exact`` and ``limit`` as for :func:`joint_values` (by default: other joints ignored,
    any finite force, for the plant's actuator model to limit).

    """
    return joint_values(message, AXLES, ('effort',), exact=exact, limit=limit)[0]


class StampSynchronizer:
    """
    Pairs the messages of several topics that belong to one step (the same stamp).

    Parameters
    ----------
    topics : sequence of str
        The inputs of one step.
    max_pending : int
        Most incomplete steps held; beyond it :attr:`evicted` counts what goes: first every
        step that can never complete (each topic it misses has already delivered a later
        stamp), else the newest. So a topic that lags the others by more than
        ``max_pending`` steps (a reliable reader waiting for a repair after its process was
        paused, while a lockstep plant went on without commands) completes the steps kept
        as it catches up, the steps whose other messages went are dropped as it passes
        them, and a flood of stamps ahead cannot push out the steps in use. (Evicting only
        the newest kept the set full of steps that never complete, and refused every step
        after them: a CI run hung so.)

    Notes
    -----
    :meth:`add` returns the complete set when the last of a stamp's messages arrives.
    A message for an older stamp than the newest one used is ``'old'`` at once (dropped and
    counted by the caller), a set completed for the newest stamp again is ``'repeat'`` (a
    resend: the caller answers again with what it answered before); incomplete sets older
    than a completed one are forgotten and counted in :attr:`dropped`.

    """

    def __init__(self, topics, max_pending=MAX_PENDING):
        self.topics = tuple(topics)
        self.max_pending = max(1, int(max_pending))
        self.last_stamp = None
        self.dropped = 0
        self.evicted = 0
        self._pending = {}
        self._newest = {}       # topic -> newest stamp seen

    def _evict(self):
        # Over the bound: first the steps that can never complete (every topic they miss
        # has delivered a later stamp already: its messages come in stamp order), else the
        # newest step (a flood of stamps ahead, e.g. from a rogue publisher, cannot push
        # out the steps in use).
        dead = [s for s, entry in self._pending.items()
                if all(self._newest.get(t, -1) > s for t in self.topics if t not in entry)]
        for s in dead or [max(self._pending)]:
            del self._pending[s]
        self.evicted += len(dead) or 1

    @property
    def pending(self):
        """Return how many incomplete steps are held."""
        return len(self._pending)

    def add(self, topic, stamp, message):
        """
        Add a message; return ``(kind, messages)`` once its stamp's set is complete.

        ``kind`` is ``'new'``, ``'repeat'`` or ``'old'``; ``messages`` is a dict topic ->
        message (``None`` for ``'old'``). Returns ``None`` while the set is incomplete.

        """
        if self.last_stamp is not None and stamp < self.last_stamp:
            return 'old', None
        entry = self._pending.get(stamp)
        self._newest[topic] = max(self._newest.get(topic, stamp), stamp)
        if entry is None:
            entry = self._pending[stamp] = {}
            if len(self._pending) > self.max_pending:
                self._evict()
                if stamp not in self._pending:
                    return None
        entry[topic] = message
        if len(entry) < len(self.topics):
            return None
        del self._pending[stamp]
        if stamp == self.last_stamp:
            return 'repeat', entry
        self.last_stamp = stamp
        stale = [s for s in self._pending if s < stamp]
        for s in stale:
            del self._pending[s]
        self.dropped += len(stale)
        return 'new', entry


class InputStatistics:
    """
    Count one input's messages and its latency (receive time minus ``header.stamp``).

    :meth:`window` returns the rate and latencies since the previous call, for a
    ``/diagnostics`` report; ``deadline`` [s] is the latency above which a message counts
    as a deadline miss (it arrived too late for its step). :meth:`reject` counts a
    dropped message by reason (:attr:`dropped`, :attr:`rejected` the total).

    """

    def __init__(self, deadline):
        self.deadline = deadline
        self.received = 0
        self.rejected = 0
        self.dropped = dict.fromkeys(DROP_REASONS, 0)
        self.deadline_misses = 0
        self._latencies = []
        self._window_start = (time.monotonic(), 0)

    def add(self, latency=None):
        """Count a message received ``latency`` [s] after its stamp (None: not measured)."""
        self.received += 1
        if latency is None:
            return
        self._latencies.append(latency)
        if latency > self.deadline:
            self.deadline_misses += 1

    def reject(self, reason):
        """Count a message dropped for ``reason`` (one of :data:`DROP_REASONS`)."""
        self.rejected += 1
        self.dropped[reason] = self.dropped.get(reason, 0) + 1

    def window(self):
        """Return ``{'rate [Hz]', 'latency mean [ms]', 'latency max [ms]'}`` since last call."""
        now = time.monotonic()
        start, count = self._window_start
        elapsed = now - start
        latencies = np.array(self._latencies) if self._latencies else np.zeros(1)
        self._latencies = []
        self._window_start = (now, self.received)
        return {'rate [Hz]': (self.received - count) / elapsed if elapsed > 0 else 0.0,
                'latency mean [ms]': float(np.mean(latencies)) * 1e3,
                'latency max [ms]': float(np.max(latencies)) * 1e3}


class StepInput:
    """
    The input side of a step-driven node (estimator, controller), without ROS.

    Every message is read and checked by its topic's parser (a :class:`MessageError` drops
    it, counted by reason), then its stamp is held to the window below (``'stamp'``), then
    paired with the other topics' messages of the same stamp (:class:`StampSynchronizer`).

    Parameters
    ----------
    parsers : mapping
        Topic -> function of a message returning its checked values (raising
        :class:`MessageError`); the topics of one step.
    lockstep : bool
        The plant's clock mode.
    dt : float
        Plant step [s] (the latency deadline).
    max_ahead : float
        [s] A stamp further than this ahead of the node's clock is dropped. In lockstep mode
        the reference is the newest of the node's simulated clock plus one step (a
        lockstep plant sends a step's sensors before that step's ``/clock``) and the last
        step completed; in realtime mode the node's (wall) clock.
    max_age : float
        [s] Realtime mode: a stamp older than this when it arrives is dropped (a backlog,
        or a publisher far behind). Not used in lockstep mode, where the window's old end is
        the last step completed: any stamp before it is dropped (a resend of that step is
        answered again, see :attr:`repeats`).
    max_pending : int
        Incomplete steps held at most (see :class:`StampSynchronizer`).

    """

    def __init__(self, parsers, lockstep, dt, max_ahead, max_age, max_pending=MAX_PENDING):
        self.parsers = dict(parsers)
        self.topics = tuple(self.parsers)
        self.lockstep = bool(lockstep)
        self.dt = float(dt)
        self.dt_ns = int(round(self.dt * 1e9))
        self.max_ahead_ns = int(round(max_ahead * 1e9))
        self.max_age_ns = int(round(max_age * 1e9))
        self.synchronizer = StampSynchronizer(self.topics, max_pending)
        self.statistics = {topic: InputStatistics(deadline=dt) for topic in self.topics}
        self.last_valid = dict.fromkeys(self.topics)
        self.last_step_wall = None
        self.steps = 0
        self.repeats = 0
        self.last_error = None
        self._rejected = 0

    @property
    def dropped(self):
        """Return the drops so far, topic -> reason -> count."""
        return {topic: dict(s.dropped) for topic, s in self.statistics.items()}

    @property
    def rejected(self):
        """Return the number of messages dropped so far, every topic and reason."""
        return self._rejected

    def take(self, topic, message, now_ns, wall=None):
        """
        Take one message received at the node's clock ``now_ns`` [ns] (wall time ``wall``).

        ``now_ns`` may be a function returning it: in lockstep mode it is then read only for
        a stamp further ahead of the last step than ``max_ahead`` (reading a node's clock
        costs more than the rest of the window check).

        Returns
        -------
        (kind, stamp, values) or None
            ``kind`` ``'new'`` when this message completed a new step (``values``: topic
            -> checked values), ``'repeat'`` when it completed the last step again (a
            resend; ``values`` None); ``None`` while a step is incomplete or when the
            message was dropped (counted; :attr:`last_error` says why).

        """
        wall = time.monotonic() if wall is None else wall
        statistics = self.statistics[topic]
        if not self.lockstep and callable(now_ns):
            now_ns = now_ns()
        try:
            stamp = self._stamp(message)
            values = self.parsers[topic](message)
            self._check_window(stamp, now_ns)
        except MessageError as error:
            statistics.reject(error.reason)
            self._rejected += 1
            self.last_error = (topic, error)
            return None
        statistics.add(None if self.lockstep else (now_ns - stamp) * 1e-9)
        self.last_valid[topic] = wall
        complete = self.synchronizer.add(topic, stamp, values)
        if complete is None:
            return None
        kind, values = complete
        if kind == 'old':   # not reached: the window refuses it first
            statistics.reject('stamp')
            self._rejected += 1
            return None
        if kind == 'repeat':
            self.repeats += 1
            return 'repeat', stamp, None
        self.steps += 1
        self.last_step_wall = wall
        return 'new', stamp, values

    @staticmethod
    def _stamp(message):
        try:
            stamp = message.header.stamp
            sec, nanosec = int(stamp.sec), int(stamp.nanosec)
        except (AttributeError, TypeError, ValueError):
            raise MessageError('no header.stamp', 'stamp') from None
        if not 0 <= nanosec < 1_000_000_000:
            raise MessageError(f'stamp nanosec {nanosec} out of [0, 1e9)', 'stamp')
        return sec * 1_000_000_000 + nanosec

    def _check_window(self, stamp, now_ns):
        last = self.synchronizer.last_stamp
        if last is not None and stamp < last:
            raise MessageError(f'stamp {stamp} ns is older than the last step, {last} ns',
                               'stamp')
        if stamp < 0:
            raise MessageError(f'stamp {stamp} ns is before the start of time', 'stamp')
        if self.lockstep:
            reference = last or 0
            if stamp > reference + self.max_ahead_ns:    # ahead of the last step: the clock?
                now = now_ns() if callable(now_ns) else now_ns
                reference = max(now + self.dt_ns, reference)
        else:
            reference = now_ns
        if stamp > reference + self.max_ahead_ns:
            raise MessageError(f'stamp {stamp} ns is more than {self.max_ahead_ns} ns ahead '
                               f'of {reference} ns', 'stamp')
        if not self.lockstep and stamp < now_ns - self.max_age_ns:
            raise MessageError(f'stamp {stamp} ns is more than {self.max_age_ns} ns older '
                               f'than {now_ns} ns', 'stamp')

    def stale(self, wall, timeout):
        """
        Return ``[(topic, age)]`` of the topics without a valid message for ``timeout`` [s].

        Topics that never had one are left out (the node is still waiting for them).

        """
        return [(topic, wall - last) for topic, last in self.last_valid.items()
                if last is not None and wall - last > timeout]

    def stale_report(self, wall, timeout, now_ns, what):
        """
        Return what is stale, one line for /diagnostics, or ``''`` when nothing is.

        Realtime mode: stale once the last complete step is older than ``timeout`` [s] of
        wall time (``'estimate/road_force stale for 0.35 s'``, naming each topic without a
        valid message for that long). Lockstep mode, where time stands while the graph
        waits: only while a step is due (the node's clock ``now_ns`` is ahead of the last
        step) and has been waited for longer than ``timeout`` (``'waiting for estimates of
        step 120 for 2.0 s'``). Before the first step nothing is stale (still waiting).

        """
        if self.last_step_wall is None:
            return ''
        waited = wall - self.last_step_wall
        if waited <= timeout:
            return ''
        topics = ', '.join(f'{topic} stale for {age:.2f} s'
                           for topic, age in self.stale(wall, timeout))
        if self.lockstep:
            last = self.synchronizer.last_stamp
            if last is None or now_ns <= last:
                return ''
            step = int(round(now_ns * 1e-9 / self.dt))
            text = f'waiting for {what} of step {step} for {waited:.2f} s'
            return text + (f' ({topics})' if topics else '')
        return topics or f'no complete step of {what} for {waited:.2f} s'

    def drop_summary(self):
        """Return the drops so far as one line: ``'sensors/imu: 2 non-finite; ...'``."""
        parts = []
        for topic, statistics in self.statistics.items():
            counts = ', '.join(f'{count} {reason}' for reason, count in
                               statistics.dropped.items() if count)
            if counts:
                parts.append(f'{topic}: {counts}')
        if self.synchronizer.dropped:
            parts.append(f'{self.synchronizer.dropped} incomplete steps')
        if self.synchronizer.evicted:
            parts.append(f'{self.synchronizer.evicted} pending steps evicted')
        return '; '.join(parts)

    def report_values(self, window=True):
        """
        Return the input part of a step-driven node's /diagnostics values.

        Realtime mode: each topic's latency mean and max since the last window (``window``
        rolls it; False for an out-of-period report, which leaves it). Then the deadline
        misses, the drops (:meth:`diagnostic_values`) and their total.

        """
        values = {}
        misses = 0
        for topic, statistics in self.statistics.items():
            if window:
                latency = statistics.window()
                if not self.lockstep:
                    values[f'{topic} latency mean [ms]'] = latency['latency mean [ms]']
                    values[f'{topic} latency max [ms]'] = latency['latency max [ms]']
            misses += statistics.deadline_misses
        values['deadline misses'] = misses
        values.update(self.diagnostic_values())
        values['rejected'] = self.rejected
        return values

    def diagnostic_values(self):
        """Return the drop counts for /diagnostics: per topic, total and per reason."""
        values = {}
        for topic, statistics in self.statistics.items():
            values[f'{topic} dropped'] = statistics.rejected
            for reason, count in statistics.dropped.items():
                values[f'{topic} dropped {reason}'] = count
        values['incomplete steps dropped'] = self.synchronizer.dropped
        values['pending steps'] = self.synchronizer.pending
        values['pending steps evicted'] = self.synchronizer.evicted
        values['resends answered'] = self.repeats
        return values


def take_step_input(node, topic, message, republish):
    """
    Take one input message of a step-driven node; return a new complete step, or None.

    ``node.step_input`` (a :class:`StepInput`) checks, counts and pairs the message at the
    node's clock; a repeated stamp (the plant resending an unanswered step) calls
    ``republish()``. ``node`` is an estimator or controller node.

    Returns
    -------
    (stamp, values) or None
        The step's stamp [ns] and its checked values by topic, when this message completed
        a new step.

    """
    result = node.step_input.take(topic, message,
                                  lambda: node.get_clock().now().nanoseconds)
    if result is None:
        return None
    kind, stamp, values = result
    if kind == 'repeat':
        republish()
        return None
    return stamp, values
