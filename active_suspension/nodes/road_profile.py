# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The road_profile node: the road under the front and rear axle, as the car drives.

Publishes ``road/profile`` (JointState ``front``, ``rear``: position the road height [m],
velocity its rate [m/s]) at ``rate_hz``, stamped with the sample time: on a wall-clock
timer, or with ``use_sim_time`` as :class:`~active_suspension.protocol.road.RoadClock`
answers each ``/clock`` tick (the road ahead with ``speed_source: parameter``, a repeated
tick answered again). The front axle is at ``x(t)``, the rear one a wheelbase behind: with
``speed_source: parameter`` ``x(t) = initial_distance + speed * t``, ``t`` from simulated
time zero, or on the wall clock from the plant's first ``suspension/state`` (``drive_start:
plant``) or the node's start (``drive_start: node``); with ``speed_source: odom`` the
forward speed ``twist.twist.linear.x`` of ``nav_msgs/Odometry`` on ``odom``, signed, is
integrated between stamps (:class:`~active_suspension.road.DistanceIntegrator`; an
unstamped message takes the node's clock, older or non-finite ones are dropped and
counted). With ``perception.enabled`` it also plays a forward-looking road sensor,
``road/preview`` (sensor_msgs/PointCloud2, :mod:`active_suspension.nodes.cloud`): each
capture of :class:`~active_suspension.road.perception.PerceptionSensor` sent with the first
sample at or after its stamp plus ``perception.latency`` (in lockstep with the look-ahead
too, and again with a repeated tick's samples). Health on ``/diagnostics`` about once a
second.

Run: ``ros2 run active_suspension road_profile --ros-args --params-file config/X.yaml``.

"""

import sys
import time

from active_suspension.nodes.cdr import write_joint_state
from active_suspension.nodes.cloud import preview_cloud
from active_suspension.nodes.common import (
    changed_values, clock_reader, declare_parameters, diagnostic_array, NodeLog,
    parameter_values, run_node)
from active_suspension.nodes.guard import (
    describe_publishers, guarded_subscription, leased_publisher, plant_is_up, QosProblems)
from active_suspension.nodes.messages import queue_depth, stamp_ns
from active_suspension.params import ParameterError
from active_suspension.protocol.publishers import ClockWatch, PublisherGuard
from active_suspension.protocol.road import RoadClock
from active_suspension.road import (
    AxleSampler, DistanceIntegrator, profile_from_params, ROAD_PROFILE_PARAMS)
from active_suspension.road.perception import PerceptionSensor
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.time import Time
from rosgraph_msgs.msg import Clock as ClockMessage
from sensor_msgs.msg import JointState, PointCloud2

#: Wall-time period of the /diagnostics status [s].
DIAGNOSTICS_PERIOD = 1.0


def road_message(sampler, integrator, t, nanoseconds, standing=False, keep_from=None):
    """
    Return ``road/profile`` at ``t`` [s] of the drive, stamped ``nanoseconds``, serialized.

    The distance and speed come from ``integrator`` (a car ``standing`` has speed zero),
    the heights and rates under both axles from ``sampler``; the integrator forgets what
    lies before ``t`` (before ``keep_from`` [s] if that is earlier: the next road
    preview's capture time). Returns ``(message, distance, speed)``, the message the
    JointState of :func:`~active_suspension.nodes.messages.joint_state` (effort zero) as
    :func:`~active_suspension.nodes.cdr.write_joint_state` writes it (rclpy's ``publish``
    sends bytes as they are: 17-18 us a JointState as a message here, 6-8 written).

    """
    distance = integrator.distance(t)
    speed = 0.0 if standing else integrator.speed(t)
    heights, rates = sampler.sample(distance, speed)
    integrator.forget_before(t if keep_from is None else min(t, keep_from))
    return (write_joint_state(_AXLES, nanoseconds, heights.tolist(), rates.tolist(),
                              _NO_EFFORT), distance, speed)


_AXLES = tuple(AxleSampler.AXLES)
_NO_EFFORT = (0.0,) * len(_AXLES)


class PreviewPublisher:
    """
    ``road/preview`` as the road sensor sees it: each capture once it is available.

    :meth:`publish` at a time of the drive sends every capture of the
    :class:`~active_suspension.road.perception.PerceptionSensor` available then (its stamp
    plus the latency), in order, stamped with its capture time; the distance of the front
    axle at that time comes from the integrator, as the road samples' do.

    """

    def __init__(self, sensor, publisher):
        self.sensor, self.publisher = sensor, publisher
        self.next_capture = 0
        self.published = 0

    def keep_from(self):
        """Return the time [s] of the drive of the next capture (the integrator keeps it)."""
        return self.sensor.schedule.stamp(self.next_capture) / 1e9

    def publish(self, integrator, now_ns, epoch_ns):
        """Send the captures available at ``now_ns`` of the drive; return the messages."""
        sent = []
        for j in self.sensor.schedule.available_until(self.next_capture, now_ns):
            stamp = self.sensor.schedule.stamp(j)
            _, x, z = self.sensor.capture(j, integrator.distance(stamp / 1e9))
            message = preview_cloud(epoch_ns + stamp, x, z)
            self.publisher.publish(message)
            sent.append(message)
            self.next_capture = j + 1
        self.published += len(sent)
        return sent


class RoadProfileNode(Node):
    """Samples the road under both axles from the travelled distance and publishes it."""

    def __init__(self):
        super().__init__('road_profile')
        self._now_ns = clock_reader(self)
        self.params = declare_parameters(self, ROAD_PROFILE_PARAMS)
        self.sampler = AxleSampler(profile_from_params(self.params), self.params['wheelbase'])
        self._pending_profile = self.sampler.profile
        self.add_on_set_parameters_callback(self.on_set_parameters)
        self.add_post_set_parameters_callback(self.on_parameters_set)

        # Times are seconds since an epoch: simulated time zero, or the node's start.
        use_sim_time = self.get_parameter('use_sim_time').value
        self._epoch_ns = 0 if use_sim_time else self.get_clock().now().nanoseconds
        self.plant_subscription = None
        if (not use_sim_time and self.params['speed_source'] == 'parameter'
                and self.params['drive_start'] == 'plant'):
            self._epoch_ns = None   # standing until the plant's first step
            self.plant_subscription = self.create_subscription(
                JointState, 'suspension/state', self.on_plant_started, 10)
        self.integrator = DistanceIntegrator(self.params['initial_distance'])
        self.odometry_received = 0
        self.log = NodeLog(self)
        self.qos_problems = QosProblems(self, self.log)
        if self.params['speed_source'] == 'parameter':
            self.integrator.add(0.0, self.params['speed'])
        else:
            # Best effort: matches a best-effort (sensor data QoS) odometry publisher, as
            # most drivers have, as well as a reliable one.
            self.odometry_subscription = guarded_subscription(
                self, Odometry, 'odom', self.on_odometry,
                QoSProfile(depth=50, reliability=ReliabilityPolicy.BEST_EFFORT),
                problems=self.qos_problems)

        # History as deep as the graph's other publishers in that mode (5000 with
        # use_sim_time, lockstep): a recorder falling a few hundred samples behind a
        # faster-than-real-time graph lost road samples with 100 (8311 of 10001 in a bag).
        self.profile_publisher = leased_publisher(
            self, JointState, 'road/profile', queue_depth(bool(use_sim_time)), self.qos_problems)
        self.diagnostics_publisher = self.create_publisher(
            DiagnosticArray, '/diagnostics', 10)
        self.preview = None
        if self.params['perception.enabled']:
            self.preview = PreviewPublisher(
                PerceptionSensor(self.sampler.profile, self.params), leased_publisher(
                    self, PointCloud2, 'road/preview', queue_depth(bool(use_sim_time)),
                    self.qos_problems))
        self.samples_published = 0
        self._last_sample = None
        self._window_start = (self.get_clock().now().nanoseconds, 0)
        self.road_clock = RoadClock(
            int(round(1e9 / self.params['rate_hz'])),
            self.params['lockstep_lookahead'] if self.params['speed_source'] == 'parameter'
            else 0, self.publish_sample, self.publish_again, NodeLog(self))
        if use_sim_time:
            # One sample per period of simulated time, taken when /clock reaches it, the
            # first one at the first /clock message (time zero in a lockstep run). Best
            # effort, as rclpy's own /clock subscription, to match any clock publisher.
            # One publisher of /clock in a lockstep graph, its plant: any other is foreign
            # (a second graph on the domain), and nothing at all a set-up mistake.
            self.clock_guard = PublisherGuard({'/clock': 'suspension_plant'}, self.log,
                                              lambda topic: describe_publishers(self, topic))
            self.clock_subscription = guarded_subscription(
                self, ClockMessage, '/clock', self.on_clock,
                QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT),
                self.clock_guard, self.qos_problems, fast=True)
            self.clock_watch = ClockWatch(self.log, time.monotonic())
        else:
            self.sample_timer = self.create_timer(1.0 / self.params['rate_hz'], self.on_timer)
        self.diagnostics_timer = self.create_timer(
            DIAGNOSTICS_PERIOD, self.on_diagnostics,
            clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f'road {self.params["profile"]!r}, speed from {self.params["speed_source"]}, '
            f'wheelbase {self.params["wheelbase"]:g} m, {self.params["rate_hz"]:g} Hz on '
            f'{self.profile_publisher.topic_name}')

    def _seconds(self, nanoseconds):
        if self._epoch_ns is None:
            return 0.0
        return (nanoseconds - self._epoch_ns) / 1e9

    def on_plant_started(self, message):
        """Start the drive at the stamp of the plant's first step (drive_start: plant)."""
        if self._epoch_ns is None:
            self._epoch_ns = Time.from_msg(message.header.stamp).nanoseconds
            self.get_logger().info(
                f'the plant started at {self._epoch_ns * 1e-9:.6f} s: driving')
        if self.plant_subscription is not None:
            self.destroy_subscription(self.plant_subscription)
            self.plant_subscription = None

    def on_timer(self):
        """Sample the road at the wall clock's time (without use_sim_time)."""
        self.publish_sample(self._now_ns())

    def on_clock(self, message):
        """Sample the road when simulated time reaches the next sample time (and ahead)."""
        self.road_clock.tick(stamp_ns(message.clock))

    def publish_sample(self, nanoseconds):
        """Publish the road under both axles at a time of the node's clock [ns]."""
        t = self._seconds(nanoseconds)
        if self.samples_published == 0:
            # the first rate window starts at the first sample, not at the node's start-up
            self._window_start = (self.get_clock().now().nanoseconds, 0)
        previews, keep_from = [], None
        if self.preview is not None and self._epoch_ns is not None:
            previews = self.preview.publish(self.integrator, nanoseconds - self._epoch_ns,
                                            self._epoch_ns)
            keep_from = self.preview.keep_from()
        message, distance, speed = road_message(self.sampler, self.integrator, t, nanoseconds,
                                                standing=self._epoch_ns is None,
                                                keep_from=keep_from)
        self.profile_publisher.publish(message)
        self.samples_published += 1
        self._last_sample = (t, distance, speed)
        return message, previews

    def publish_again(self, sent):
        """Send a sample again, with the previews sent with it (a repeated tick)."""
        message, previews = sent
        for preview in previews:
            self.preview.publisher.publish(preview)
        self.profile_publisher.publish(message)

    def on_odometry(self, message):
        """Add the forward speed of an odometry message to the distance integration."""
        stamp = Time.from_msg(message.header.stamp).nanoseconds
        if stamp == 0:
            stamp = self.get_clock().now().nanoseconds
        self.odometry_received += 1
        if not self.integrator.add(self._seconds(stamp), message.twist.twist.linear.x):
            self.get_logger().warning(
                'dropped an odometry message (older than the previous one, or not finite)',
                throttle_duration_sec=5.0)

    def on_set_parameters(self, parameters):
        """Accept a parameter change only if the road it describes can be built."""
        try:
            candidate = changed_values(self, ROAD_PROFILE_PARAMS, parameters)
            self._pending_profile = profile_from_params(candidate)
        except ParameterError as error:
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    def on_parameters_set(self, parameters):
        """Use the accepted parameters: the new road, and a new speed from now on."""
        self.params = ROAD_PROFILE_PARAMS.validate(parameter_values(self, ROAD_PROFILE_PARAMS))
        self.sampler = AxleSampler(self._pending_profile, self.params['wheelbase'])
        if self.preview is not None:
            self.preview.sensor.profile = self._pending_profile
        changed = {parameter.name for parameter in parameters}
        if 'speed' in changed and self.params['speed_source'] == 'parameter':
            t = self._seconds(self.get_clock().now().nanoseconds)
            self.integrator.set_speed(max(t, self.integrator.last_time), self.params['speed'])

    def on_diagnostics(self):
        """Publish the node's health: sample rate, distance, speed, odometry."""
        now_ns = self.get_clock().now().nanoseconds
        start_ns, start_count = self._window_start
        elapsed = (now_ns - start_ns) / 1e9
        rate = (self.samples_published - start_count) / elapsed if elapsed > 0 else 0.0
        self._window_start = (now_ns, self.samples_published)
        level, message = DiagnosticStatus.OK, 'publishing'
        if self._epoch_ns is None:
            message = 'standing at initial_distance until the plant starts'
        elif elapsed <= 0.0:
            message = 'waiting for the clock to advance'
        elif rate < 0.9 * self.params['rate_hz']:
            level, message = DiagnosticStatus.WARN, 'publishing below rate_hz'
        odometry = self.params['speed_source'] == 'odom'
        if odometry and self.integrator.sample_count == 0:
            level, message = DiagnosticStatus.WARN, 'waiting for odometry'
        elif self.integrator.rejected_count:
            level = DiagnosticStatus.WARN
            message += f', {self.integrator.rejected_count} odometry messages dropped'
        if self.get_parameter('use_sim_time').value:
            self.clock_guard.refresh()
            no_clock = self.clock_watch.check(self.count_publishers('/clock'), time.monotonic(),
                                              plant_is_up(self))
            trouble = no_clock or self.clock_guard.trouble()
            if trouble:
                level, message = DiagnosticStatus.ERROR, trouble
        if self.qos_problems.text:
            level, message = DiagnosticStatus.ERROR, self.qos_problems.trouble()
        t, distance, speed = self._last_sample or (None, self.params['initial_distance'], 0.0)
        values = {
            'profile': self.params['profile'],
            'speed source': self.params['speed_source'],
            'rate_hz [Hz]': self.params['rate_hz'],
            'publish rate [Hz]': rate,
            'samples published': self.samples_published,
            'samples sent again (repeated ticks)': self.road_clock.resent,
            'previews published': 0 if self.preview is None else self.preview.published,
            'distance [m]': distance,
            'speed [m/s]': speed,
        }
        if self.get_parameter('use_sim_time').value:
            values.update(self.clock_guard.values())
        values.update(self.qos_problems.values())
        if odometry:
            values['odometry received'] = self.odometry_received
            values['odometry dropped'] = self.integrator.rejected_count
        self.diagnostics_publisher.publish(
            diagnostic_array(self, 'road profile', level, message, values))


def main(args=None):
    """Run the road_profile node; return the process exit code."""
    return run_node(RoadProfileNode, args=args, node_name='road_profile')


if __name__ == '__main__':
    sys.exit(main())
