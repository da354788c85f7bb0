# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The ride_monitor node: the ride as a planner uses it, and a speed advice from the road ahead.

Reads ``sensors/imu`` (the vertical specific force; gravity, :data:`GRAVITY`, taken off),
``sensors/suspension`` (the deflection per axle) and, where the plant has wheels on both
axles, ``suspension/state`` (the wheels' displacement and velocity) with ``road/profile``
(the road under them) for the tire load; paired by stamp, each complete sample goes into a
:class:`~active_suspension.metrics.ride.RideMonitor`. On a car (``model_file``: the vehicle
from a file, no plant to ask) it reads the IMU and the joint_state_broadcaster's struts
(``sensors.suspension_joints``) only: no tire load (``nan``). Publishes:

* ``ride/comfort`` (std_msgs/Float64MultiArray): the measures of
  :data:`~active_suspension.metrics.ride.RIDE_FIELDS` in that order (``layout.dim[0].label``
  names them, comma-separated), ``nan`` where one is not available (the MTVV before a whole
  window, the travel used without a stop, the tire load without wheels), when the sample
  stamps pass each multiple of ``1 / comfort_rate``;
* ``ride/speed_advice`` (geometry_msgs/TwistStamped): ``twist.linear.x`` the highest speed
  whose predicted weighted acceleration over the previewed road stays under
  ``advice.limit`` (:class:`~active_suspension.metrics.advice.SpeedAdvisor`, on the plant's
  vehicle model), stamped with the capture time of the ``road/preview`` it comes from, in
  the vehicle frame (``frame_id``); computed in a worker thread (an advice takes 0.05-0.3 s),
  on the newest preview at most every ``advice.period`` of capture time;
* ``odom`` (nav_msgs/Odometry) with ``drive.enabled``: the simulated car's forward speed
  going towards the advice at most ``drive.accel_limit``, for road_profile's
  ``speed_source: odom`` (as :func:`~active_suspension.sim.drive.drive` does offline);
* ``/diagnostics`` about once a second: samples, the advice, every message dropped by
  topic and reason.

The logic is :class:`RideLogic`, plain Python fed messages (the tests feed it directly);
:class:`RideMonitorNode` only subscribes, publishes and runs the worker.

"""

import math
import sys
import threading
import time

from active_suspension.contract import qos_depth, qos_reliable
from active_suspension.control.preview import PreviewError
from active_suspension.metrics.advice import SpeedAdvisor
from active_suspension.metrics.ride import AxleTravel, RIDE_FIELDS, RideMonitor
from active_suspension.metrics.ride_parameters import advice_config, RIDE_MONITOR_PARAMS
from active_suspension.model.limits import static_axle_loads
from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.model.plant import PlantConfig, VehiclePlant
from active_suspension.model.sensors import GRAVITY
from active_suspension.nodes.cloud import preview_points
from active_suspension.nodes.common import (
    declare_parameters, diagnostic_array, NodeLog, peer_parameters, run_node)
from active_suspension.nodes.guard import guarded_subscription, QosProblems
from active_suspension.nodes.messages import imu_values, joint_values, stamp_ns, time_message
from active_suspension.params import ParameterError
from active_suspension.protocol.stamps import InputError
from active_suspension.protocol.status import ERROR, OK, WARN
from active_suspension.vehicle import AXLES
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState, PointCloud2
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

#: Wall-time period of the /diagnostics status [s].
DIAGNOSTICS_PERIOD = 1.0
#: Samples held while waiting for the rest of their stamp's inputs.
PENDING_LIMIT = 2000
#: Wall time without a complete sample, after samples came, that is reported stale [s].
STALE_AFTER = 1.0
_WHEELS = tuple(f'wheel_{axle}' for axle in AXLES)


def comfort_message(values):
    """Return ``ride/comfort``: the :data:`RIDE_FIELDS` of ``values`` (a dict), in order."""
    message = Float64MultiArray()
    message.layout.dim = [MultiArrayDimension(label=','.join(RIDE_FIELDS),
                                              size=len(RIDE_FIELDS), stride=len(RIDE_FIELDS))]
    message.data = [float(values[name]) for name in RIDE_FIELDS]
    return message


def advice_message(stamp, speed, frame_id):
    """Return ``ride/speed_advice``: ``twist.linear.x`` the advised speed [m/s]."""
    message = TwistStamped()
    message.header.stamp = time_message(stamp)
    message.header.frame_id = frame_id
    message.twist.linear.x = float(speed)
    return message


def odometry_message(stamp, distance, speed):
    """Return ``odom``: the distance travelled along x and the forward speed (REP 105)."""
    message = Odometry()
    message.header.stamp = time_message(stamp)
    message.header.frame_id = 'odom'
    message.child_frame_id = 'base_link'
    message.pose.pose.position.x = float(distance)
    message.pose.pose.orientation.w = 1.0
    message.twist.twist.linear.x = float(speed)
    return message


def available_travel(plant_params):
    """
    Return the :class:`AxleTravel` per axle of the plant's stops (inf for a missing one).

    Empty without any stop: the travel used is then not available (``nan``), not 0.

    """
    def travel(name):
        value = plant_params[f'limits.travel_{name}']
        return value if value > 0.0 else math.inf
    if travel('compression') == travel('extension') == math.inf:
        return {}
    return {axle: AxleTravel(travel('compression'), travel('extension')) for axle in AXLES}


class Drive:
    """
    The simulated car's speed going towards the advice, and its distance.

    As :func:`~active_suspension.sim.drive.drive`: at each sample the speed moves towards
    the target by at most ``accel_limit`` times the time since the previous sample, the
    distance is the trapezoid of the speed.

    """

    def __init__(self, speed, accel_limit):
        self.speed = self.target = float(speed)
        self.accel_limit = float(accel_limit)
        self.distance = 0.0
        self._last = None

    def advance(self, stamp):
        """Move to the sample time ``stamp`` [ns]; return the speed there [m/s]."""
        if self._last is not None and stamp > self._last:
            dt = (stamp - self._last) * 1e-9
            step = self.accel_limit * dt
            speed = self.speed + min(max(self.target - self.speed, -step), step)
            self.distance += 0.5 * (self.speed + speed) * dt
            self.speed = speed
        self._last = stamp
        return self.speed


class RideLogic:
    """
    The ride monitor without ROS: messages in, messages out through ``outbox``.

    Parameters
    ----------
    plant : VehiclePlant
        The vehicle (the plant's parameters).
    plant_params : mapping
        The plant's validated parameters (its travel limits and tire contact).
    params : mapping
        The validated ride_monitor parameters.
    outbox : dict of str -> callable
        ``'ride/comfort'``, ``'ride/speed_advice'`` and (with ``drive.enabled``) ``'odom'``
        -> a function taking the message.

    Raises
    ------
    ParameterError
        A combination of advice parameters the advisor refuses.

    """

    def __init__(self, plant, plant_params, params, outbox):
        self.plant, self.params, self.outbox = plant, params, outbox
        vehicle = plant.vehicle
        self.wheels = all(vehicle.has_wheel(axle) for axle in AXLES)
        self.dt = plant.dt
        loads = static_axle_loads(vehicle) if self.wheels else None
        self.monitor = RideMonitor(1.0 / plant.dt, params['window'],
                                   travel=available_travel(plant_params), static_loads=loads)
        self._static = None if loads is None else [loads[axle] for axle in AXLES]
        self._tire = [(vehicle.k(axle, tire=True), vehicle.b(axle, tire=True)) for axle in AXLES]
        self._contact = bool(plant_params['limits.tire_contact'])
        self.advisor = SpeedAdvisor(plant, advice_config(params))
        self.frame_id = params['frame_id']
        # the tire load from the simulator's truth; a car (model_file) has none to give
        self.truth = self.wheels and not params['model_file']
        self.strut_joints = tuple(
            name.strip() for name in params['sensors.suspension_joints'].split(','))
        if len(self.strut_joints) != 2 or len(set(self.strut_joints)) != 2:
            raise ParameterError('sensors.suspension_joints: two different names (front '
                                 f'strut, rear strut) wanted, got {list(self.strut_joints)}')
        self.inputs = ('sensors/imu', 'sensors/suspension') + (
            ('suspension/state', 'road/profile') if self.truth else ())
        self._pending = {}
        self.last_stamp = None
        self.gaps = 0
        self.dropped = {}           # (topic, reason) -> count
        self.repeated = 0
        self._comfort_period = int(round(1e9 / params['comfort_rate']))
        self._next_comfort = None
        self.comfort_published = 0
        self.drive = Drive(params['drive.initial_speed'], params['drive.accel_limit']) \
            if params['drive.enabled'] else None
        self._odom_period = int(round(1e9 / params['drive.rate']))
        self._next_odom = None
        self.last_advised = None    # capture stamp of the last preview advised on
        self.advice = None
        self.advices = 0
        self.previews = 0
        self.not_advised = 0

    # Samples ---------------------------------------------------------------------------

    def drop(self, topic, reason):
        """Count a message of ``topic`` dropped for ``reason``."""
        self.dropped[(topic, reason)] = self.dropped.get((topic, reason), 0) + 1

    def take(self, topic, message):
        """
        Take one input message (``topic`` one of :attr:`inputs`); a bad one is counted.

        Returns
        -------
        bool
            Whether it was used (False: dropped, counted, or a repeat of a sample taken).

        """
        try:
            values = self._read(topic, message)
        except InputError as error:
            self.drop(topic, error.reason)
            return False
        stamp = stamp_ns(message.header.stamp)
        if self.last_stamp is not None and stamp <= self.last_stamp:
            self.repeated += 1      # a step sent again (lockstep resends it), or one late
            return False
        entry = self._pending.setdefault(stamp, {})
        entry[topic] = values
        if len(entry) == len(self.inputs):
            self._complete(stamp)
        elif len(self._pending) > PENDING_LIMIT:
            oldest = min(self._pending)
            self._incomplete(oldest, self._pending.pop(oldest))
        return True

    def _read(self, topic, message):
        if topic == 'sensors/imu':
            return imu_values(message)[2] - GRAVITY
        if topic == 'sensors/suspension':
            return joint_values(message, self.strut_joints, ('position',))[0]
        if topic == 'suspension/state':
            return joint_values(message, _WHEELS, ('position', 'velocity'))
        if topic == 'road/profile':
            return joint_values(message, AXLES, ('position', 'velocity'))
        raise KeyError(topic)

    def _incomplete(self, stamp, entry):
        for topic in self.inputs:
            if topic not in entry:
                self.drop(topic, 'missing')

    def _complete(self, stamp):
        entry = self._pending.pop(stamp)
        for older in sorted(s for s in self._pending if s < stamp):
            self._incomplete(older, self._pending.pop(older))
        if self.last_stamp is not None and stamp - self.last_stamp > 1.5e9 * self.dt:
            self.gaps += 1
        self.last_stamp = stamp
        self.monitor.update(entry['sensors/imu'], entry['sensors/suspension'],
                            self.tire_load(entry) if self.truth else None)
        if self._next_comfort is None or stamp >= self._next_comfort:
            self.outbox['ride/comfort'](comfort_message(self.monitor.state().values()))
            self.comfort_published += 1
            self._next_comfort = (stamp // self._comfort_period + 1) * self._comfort_period
        if self.drive is not None:
            speed = self.drive.advance(stamp)
            if self._next_odom is None or stamp >= self._next_odom:
                self.outbox['odom'](odometry_message(stamp, self.drive.distance, speed))
                self._next_odom = (stamp // self._odom_period + 1) * self._odom_period

    def tire_load(self, entry):
        """
        Return the tire force minus static per axle [N] (positive in compression).

        ``k_tire (z_road - z_wheel) + b_tire (v_road - v_wheel)``; with the plant's
        ``limits.tire_contact`` no less than minus the static load (a wheel in the air).

        """
        wheel, wheel_rate = entry['suspension/state']
        road, road_rate = entry['road/profile']
        loads = []
        for k, (stiffness, damping) in enumerate(self._tire):
            load = stiffness * (road[k] - wheel[k]) + damping * (road_rate[k] - wheel_rate[k])
            if self._contact:
                load = max(load, -self._static[k])
            loads.append(load)
        return loads

    # Advice ----------------------------------------------------------------------------

    def take_preview(self, message, now_ns):
        """
        Check a ``road/preview``; return ``(stamp, x, z)`` to advise on, or None.

        Dropped and counted: what :func:`~active_suspension.nodes.cloud.preview_points`
        refuses (its reason), one older than ``advice.max_age`` (``age``). Not advised on
        (counted, not a fault): one within ``advice.period`` of the last advised.

        """
        self.previews += 1
        try:
            stamp, x, z = preview_points(message, self.frame_id)
        except PreviewError as error:
            self.drop('road/preview', error.reason)
            return None
        if now_ns - stamp > self.params['advice.max_age'] * 1e9:
            self.drop('road/preview', 'age')
            return None
        if self.last_advised is not None and \
                stamp - self.last_advised < self.params['advice.period'] * 1e9:
            self.not_advised += 1
            return None
        self.last_advised = stamp
        return stamp, x, z

    def advise(self, stamp, x, z):
        """Advise on the preview captured at ``stamp``; publish it; return the Advice."""
        advice = self.advisor.advise(x, z)
        self.advice = (stamp, advice.speed, advice.measure, advice.comfortable)
        self.advices += 1
        if self.drive is not None:
            self.drive.target = advice.speed
        self.outbox['ride/speed_advice'](advice_message(stamp, advice.speed, self.frame_id))
        return advice

    # Status ----------------------------------------------------------------------------

    def status(self, stale_for=None):
        """Return ``(level, message, values)`` for /diagnostics."""
        state = self.monitor.state()
        level, text = OK, 'monitoring'
        if self.monitor.samples == 0:
            text = 'waiting for ' + ', '.join(self.inputs)
        drops = sum(self.dropped.values())
        if drops:
            level = WARN
            text = 'messages dropped: ' + ', '.join(
                f'{topic} {reason} {count}' for (topic, reason), count in
                sorted(self.dropped.items()))
        if stale_for is not None:
            level, text = ERROR, f'no complete sample for {stale_for:.1f} s'
        values = {'samples': self.monitor.samples, 'sample gaps': self.gaps,
                  'repeated or late samples': self.repeated,
                  'comfort messages': self.comfort_published,
                  'a_w window [m/s^2]': state.a_w_window, 'a_w [m/s^2]': state.a_w,
                  'peak weighted [m/s^2]': state.peak_weighted,
                  'previews received': self.previews, 'advices': self.advices,
                  'previews not advised (within advice.period or superseded)':
                      self.not_advised}
        if self.advice is not None:
            stamp, speed, measure, comfortable = self.advice
            values.update({'advice [m/s]': speed, 'advice predicted measure [m/s^2]': measure,
                           'advice within the limit': comfortable,
                           'advice capture stamp [s]': stamp * 1e-9})
        if self.drive is not None:
            values.update({'drive speed [m/s]': self.drive.speed,
                           'drive distance [m]': self.drive.distance})
        for (topic, reason), count in sorted(self.dropped.items()):
            values[f'dropped {topic} {reason}'] = count
        return level, text, values


class RideMonitorNode(Node):
    """Publishes the ride for a planner and a speed advice from the previewed road."""

    def __init__(self):
        super().__init__('ride_monitor')
        params = declare_parameters(self, RIDE_MONITOR_PARAMS)
        plant_params = peer_parameters(self, 'suspension_plant', PLANT_PARAMS,
                                       params['model_file'])
        try:
            plant = VehiclePlant(PlantConfig.from_params(plant_params))
        except ValueError as error:
            raise ParameterError(f'suspension_plant: {error}') from None
        lockstep = plant_params['clock_mode'] == 'lockstep'
        self.log = NodeLog(self)
        self.qos_problems = QosProblems(self, self.log)
        ride_qos = QoSProfile(depth=qos_depth('ride', lockstep), reliability=_reliability(
            qos_reliable('ride', lockstep)))
        outbox = {topic: self.create_publisher(kind, topic, ride_qos).publish
                  for topic, kind in (('ride/comfort', Float64MultiArray),
                                      ('ride/speed_advice', TwistStamped))}
        if params['drive.enabled']:
            outbox['odom'] = self.create_publisher(Odometry, 'odom', ride_qos).publish
        self.diagnostics_publisher = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.logic = RideLogic(plant, plant_params, params, outbox)
        sensors = QoSProfile(depth=qos_depth('sensors', lockstep), reliability=_reliability(
            qos_reliable('sensors', lockstep)))
        types = {'sensors/imu': Imu, 'sensors/suspension': JointState,
                 'suspension/state': JointState, 'road/profile': JointState}
        self._lock = threading.Lock()
        self._last_wall = None
        for topic in self.logic.inputs:
            guarded_subscription(self, types[topic], topic, self._taker(topic), sensors,
                                 problems=self.qos_problems)
        guarded_subscription(self, PointCloud2, 'road/preview', self.on_preview, sensors,
                             problems=self.qos_problems)
        self._job = None
        self._wake = threading.Condition()
        self._stop = False
        self._worker = threading.Thread(target=self._work, name='speed_advice', daemon=True)
        self._worker.start()
        self.create_timer(DIAGNOSTICS_PERIOD, self.on_diagnostics,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f'ride over a {params["window"]:g} s window of {", ".join(self.logic.inputs)}; '
            f'speed advice {params["advice.min_speed"]:g}-{params["advice.max_speed"]:g} m/s '
            f'under {params["advice.limit"]:g} m/s^2 from road/preview'
            + (f'; driving: odom from {params["drive.initial_speed"]:g} m/s'
               if params['drive.enabled'] else ''))

    def _taker(self, topic):
        def take(message):
            with self._lock:
                if self.logic.take(topic, message):
                    self._last_wall = time.monotonic()
        return take

    def on_preview(self, message):
        """Check a preview; hand the newest one to the advice worker."""
        with self._lock:
            job = self.logic.take_preview(message, self.get_clock().now().nanoseconds)
        if job is None:
            return
        with self._wake:
            if self._job is not None:
                self.logic.not_advised += 1         # superseded before the worker took it
            self._job = job
            self._wake.notify()

    def _work(self):
        while True:
            with self._wake:
                while self._job is None and not self._stop:
                    self._wake.wait()
                if self._stop:
                    return
                job, self._job = self._job, None
            try:
                self.logic.advise(*job)
            except Exception as error:      # noqa: B902 - reported, the worker goes on
                if self._stop:
                    return
                self.get_logger().error(f'speed advice failed: {error}')

    def on_diagnostics(self):
        """Publish the ride monitor's status."""
        stale = None
        if self._last_wall is not None and time.monotonic() - self._last_wall > STALE_AFTER:
            stale = time.monotonic() - self._last_wall
        with self._lock:
            level, text, values = self.logic.status(stale)
        values.update(self.qos_problems.values())
        if self.qos_problems.text:
            level, text = ERROR, self.qos_problems.trouble()
        self.diagnostics_publisher.publish(
            diagnostic_array(self, 'ride monitor', level, text, values))

    def destroy_node(self):
        """Stop the advice worker, then destroy the node."""
        with self._wake:
            self._stop = True
            self._wake.notify()
        self._worker.join(timeout=2.0)
        super().destroy_node()


def _reliability(reliable):
    return ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT


def main(args=None):
    """Run the ride_monitor node; return the process exit code."""
    return run_node(RideMonitorNode, args=args, node_name='ride_monitor')


if __name__ == '__main__':
    sys.exit(main())
