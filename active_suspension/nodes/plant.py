# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The suspension_plant node: the simulated car, its sensors and actuators.

Wiring of :class:`~active_suspension.protocol.plant.PlantProtocol` (when to step, what to
send and resend) over :class:`~active_suspension.sim.closed_loop.PlantCore` (the physics):
``road/profile`` and ``actuator/command`` in; ``sensors/*``, ``suspension/state``,
``actuator/state``, ``/clock`` (lockstep) and ``/diagnostics`` out. The protocol, the
messages and the faults are described in docs/architecture.md and the README.

Run: ``ros2 run active_suspension plant --ros-args --params-file config/X.yaml``.

"""

import dataclasses
import sys
import time

from active_suspension.contract import (
    EXIT_UNTRUSTED, PEAK_LOG, PROGRESS_LOG, PROGRESS_PERIOD, qos_reliable, UNTRUSTED_LOG)
from active_suspension.control.parameters import CONTROLLER_PARAMS, ESTIMATOR_PARAMS
from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.model.plant import PlantConfig, VehiclePlant
from active_suspension.model.road_input import configured_road, ROAD_BLOCK, road_problem
from active_suspension.nodes.cdr import write_clock, write_joint_state
from active_suspension.nodes.common import (
    answered_parameters, clock_reader, declare_parameters, diagnostic_array, lean_publisher,
    lean_subscription, NodeLog, run_node)
from active_suspension.nodes.executor import take_polled
from active_suspension.nodes.guard import (
    describe_publishers, guarded_subscription, input_qos, leased_publisher, QosProblems)
from active_suspension.nodes.messages import (
    command_bytes, command_values, joint_values, queue_depth, sensor_payloads, stamp_ns,
    truth_road_force, VALUE_LIMIT)
from active_suspension.params import ParameterError
from active_suspension.protocol.inputs import header_stamp
from active_suspension.protocol.plant import (
    COMMAND, Phase, PlantProtocol, PROGRESS, ROAD, SENSOR_TOPICS, WATCHDOG_PERIOD)
from active_suspension.protocol.publishers import PublisherGuard
from active_suspension.protocol.stamps import InputError, StampWindow
from active_suspension.road import ROAD_PROFILE_PARAMS
from active_suspension.sim.closed_loop import BodyPoints, LoopConfig, PlantCore
from active_suspension.vehicle import AXLES
from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
from rcl_interfaces.srv import GetParameters
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.task import Future
from rosgraph_msgs.msg import Clock as ClockMessage
from sensor_msgs.msg import Imu, JointState

#: Most late realtime steps caught up in one timer call (messages are taken in between).
MAX_CATCH_UP = 10
#: A realtime step is run when its deadline is less than this many periods ahead (the
#: timer's calls and the deadlines are on the same grid, up to rounding).
EARLY_STEP = 0.5
#: Wall-time period of the /diagnostics status [s].
DIAGNOSTICS_PERIOD = 1.0
#: How long the plant waits at the end for its last messages to be acknowledged [s]: a
#: lockstep plant may run ahead of a slow subscriber (a recorder), which gets the rest then.
FINAL_ACK_TIMEOUT = 10.0


def _without_processing(table):
    # The plant builds its part of the loop (sensor and actuator delays, noise, limits); the
    # estimator's and controller's delays are theirs.
    return dict(table.defaults(), processing_delay=0.0)


class PlantMessages:
    """
    The plant protocol's outbox: what it sends, as messages on ``publishers``.

    ``publishers``: topic -> an object with ``publish(message)`` (``/clock``,
    ``sensors/imu``, ``sensors/suspension``, ``sensors/road_force``, ``suspension/state``,
    ``actuator/state``); ``finished``: called once the scenario ended. The JointStates and
    the clock and the Imu go out serialized (:mod:`~active_suspension.nodes.cdr`: rclpy
    sends bytes as they are, without converting a message).

    """

    def __init__(self, plant, noise, publishers, finished):
        self.points = BodyPoints(plant)
        self.noise = np.asarray(noise, dtype=float)
        self.publishers = publishers
        self.sensor_publishers = [publishers[topic] for topic in SENSOR_TOPICS]
        self.finished_run = finished
        self.peak_displacement = np.zeros(len(self.points.names))
        self.names = tuple(self.points.names)

    def clock(self, stamp):
        """Send ``/clock``."""
        self.publishers['/clock'].publish(write_clock(stamp))

    def sensors(self, stamp, sample, resend=False):
        """Send a sensor set."""
        messages = sensor_payloads(stamp, sample, self.noise)
        for publisher, message in zip(self.sensor_publishers, messages):
            publisher.publish(message)

    def step(self, stamp, state, previous, truth, applied):
        """Send a finished step's ``suspension/state`` and ``actuator/state``."""
        displacement, velocity = self.points(state, previous)
        road_force = truth_road_force(truth)
        point_force = [road_force[0], road_force[0] + road_force[1], road_force[1]]
        point_force += [road_force[AXLES.index(a)] for a in self.points.wheel_axles] + [0.0]
        self.publishers['suspension/state'].publish(write_joint_state(
            self.names, stamp, displacement.tolist(), velocity.tolist(),
            [float(force) for force in point_force]))
        # actuator/state: the applied force per axle, in the command's layout
        self.publishers['actuator/state'].publish(command_bytes(stamp, applied))
        np.maximum(self.peak_displacement, np.abs(displacement), out=self.peak_displacement)

    def peaks(self):
        """Return the end-of-run line of peak displacements (:data:`PEAK_LOG`)."""
        return PEAK_LOG + ' ' + ', '.join(
            f'{name} {peak:.9g}' for name, peak in
            zip(self.points.names, self.peak_displacement) if name != 'pitch')


def take_road(protocol, message, now, clock_ns=None):
    """Check a ``road/profile`` message and give it to the plant protocol."""
    try:
        stamp = header_stamp(message)
        heights, rates = joint_values(message, AXLES, ('position', 'velocity'), exact=True,
                                      limit=VALUE_LIMIT)
    except InputError as error:
        protocol.reject(ROAD, error)
        return
    protocol.road(stamp, heights, rates, now, clock_ns)


def take_command(protocol, message, now, clock_ns=None):
    """Check an ``actuator/command`` message and give it to the plant protocol."""
    try:
        stamp = header_stamp(message)
        force = command_values(message, exact=True, limit=VALUE_LIMIT)
    except InputError as error:
        protocol.reject(COMMAND, error)
        return
    protocol.command(stamp, force, now, clock_ns)


class PlantNode(Node):
    """Integrates the vehicle network one step per road sample and command."""

    def __init__(self):
        super().__init__('suspension_plant')
        self._now_ns = clock_reader(self)
        self.params = p = declare_parameters(self, PLANT_PARAMS)
        try:
            plant = VehiclePlant(PlantConfig.from_params(p))
            loop = LoopConfig.from_params(
                plant.dt, p, _without_processing(ESTIMATOR_PARAMS),
                _without_processing(CONTROLLER_PARAMS), source=self.get_fully_qualified_name())
        except ValueError as error:     # DelayError, NetworkError: the scenario is wrong
            raise ParameterError(str(error)) from None
        lockstep = p['clock_mode'] == 'lockstep'
        depth = queue_depth(lockstep)
        # In lockstep the protocol keeps the sensor and actuator delays as step indices
        # (the sample of step k goes out stamped t[k + sensor_steps]); realtime keeps them
        # in the core's delay lines.
        core = PlantCore(plant, dataclasses.replace(loop, sensor_steps=0, actuator_steps=0)
                         if lockstep else loop)
        self.finished = Future()

        self.log = NodeLog(self)
        self.qos_problems = QosProblems(self, self.log)

        def publisher(message_type, topic):
            return leased_publisher(self, message_type, topic, depth, self.qos_problems)

        publishers = {topic: publisher(message_type, topic) for topic, message_type in (
            ('sensors/imu', Imu), ('sensors/suspension', JointState),
            ('sensors/road_force', JointState), ('suspension/state', JointState),
            ('actuator/state', JointState))}
        if lockstep:
            publishers['/clock'] = lean_publisher(self, ClockMessage, '/clock', depth)
        self.diagnostics_publisher = publisher(DiagnosticArray, '/diagnostics')
        self.outbox = PlantMessages(plant, loop.noise, publishers, self.finished_run)
        self.publishers_by_topic = publishers
        # Each input has one publisher in a run (the graph's road_profile, controller); the
        # guard knows every other one (protocol/publishers.py). Realtime asks for a
        # liveliness lease, so that a restarted controller replaces its killed predecessor;
        # lockstep does not (every second publisher is foreign there, and a paused node
        # whose lease ran out must lose nothing when it resumes).
        self.guard = PublisherGuard({ROAD: 'road_profile', COMMAND: 'suspension_controller'},
                                    self.log, lambda topic: describe_publishers(self, topic))
        self.polled_subscriptions = ()     # realtime, once stepping: read at each step
        self.subscriptions_by_topic = {
            topic: guarded_subscription(self, JointState, topic, callback,
                                        input_qos(depth, qos_reliable('loop', lockstep),
                                                  lease=not lockstep),
                                        self.guard, self.qos_problems, fast=True)
            for topic, callback in ((ROAD, self.on_road), (COMMAND, self.on_command))}
        if lockstep:
            self.subscriptions_by_topic[PROGRESS] = lean_subscription(
                self, ClockMessage, PROGRESS, self.on_recorder_progress, 10)
        steps = int(round(p['duration'] / plant.dt)) + 1
        self.protocol = PlantProtocol(
            core, steps, p['rate_hz'], lockstep, loop.sensor_steps, loop.actuator_steps,
            p['command_timeout'], StampWindow(p['input_max_ahead'], p['input_max_age']),
            graph=self, outbox=self.outbox, log=self.log,
            wait_for_recorder=p['wait_for_recorder'], now=time.monotonic(), guard=self.guard,
            max_lag=p['realtime_max_lag'], max_late=p['realtime_max_late'])
        self.plant = plant
        self.road_client = self.road_request = None
        self.protocol.road_linear = lockstep and p['road_model'] == 'linear'
        if p['road_model'] == 'profile':
            if lockstep:
                self.protocol.road_pending = True
                self.road_timer = self.create_timer(0.2, self.ask_road, clock=Clock(
                    clock_type=ClockType.STEADY_TIME))
        if not lockstep and p['road_model'] != 'samples':
            self.get_logger().info('realtime: each road/profile sample is held over its step '
                                   '(the road between samples needs lockstep)')

        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if lockstep:
            self.watchdog_timer = self.create_timer(WATCHDOG_PERIOD, self.on_watchdog,
                                                    clock=steady)
        else:
            self.step_timer = None
            self.start_timer = self.create_timer(WATCHDOG_PERIOD, self.on_realtime_start,
                                                 clock=steady)
        self.diagnostics_timer = self.create_timer(DIAGNOSTICS_PERIOD, self.on_diagnostics,
                                                   clock=steady)
        self.get_logger().info(
            f'{p["clock_mode"]} plant at {p["rate_hz"]:g} Hz for {p["duration"]:g} s '
            f'({steps} steps); its part of the loop delay: sensor_delay {loop.sensor_steps}, '
            f'actuator_delay {loop.actuator_steps} steps (the processing delays are the '
            "estimator's and controller's)")

    def ask_road(self):
        """
        Lockstep, road_model profile: ask road_profile for its parameters (again after 5 s).

        The answer gives the run's road from road_profile's configured profile, exact
        between samples as the offline simulator computes it; a road from odometry is held
        from its samples, said in one line.

        """
        now = time.monotonic()
        if self.road_request is not None:
            future, asked = self.road_request
            if future.done() or now - asked < 5.0:
                return
            self.destroy_client(self.road_client)       # no answer: a new client
            self.road_client = None
        if self.road_client is None:
            self.road_client = self.create_client(GetParameters, 'road_profile/get_parameters')
        if not self.road_client.service_is_ready():
            return
        request = GetParameters.Request(names=[param.name for param in ROAD_PROFILE_PARAMS])
        future = self.road_client.call_async(request)
        future.add_done_callback(self.on_road_parameters)
        self.road_request = (future, now)

    def on_road_parameters(self, future):
        """Build the configured road from road_profile's answer."""
        if not self.protocol.road_pending:
            return
        self.road_timer.cancel()
        try:
            road = answered_parameters(future.result().values, ROAD_PROFILE_PARAMS,
                                       'road_profile')
            if road['speed_source'] != 'parameter':
                self.get_logger().warning(
                    f"road_profile.speed_source is {road['speed_source']!r}: the road is "
                    'known only at its samples, each held over its step')
                self.protocol.set_road_table(None)
                return
            problem = road_problem(road, self.params)
            if problem is not None:
                raise ParameterError(f'road_profile.{problem[0]}: {problem[1]}')
            self.protocol.set_road_table(
                configured_road(self.plant, road, self.params['duration'],
                                block=ROAD_BLOCK))
        except (ParameterError, ValueError) as error:
            self.get_logger().error(f'the configured road cannot be used: {error}')
            if not self.finished.done():
                self.finished.set_result(2)

    # The protocol's view of the graph ------------------------------------------------

    def publisher_count(self, topic):
        """Return how many publishers the plant's subscription of ``topic`` has matched."""
        subscription = self.subscriptions_by_topic.get(topic)
        return 0 if subscription is None else subscription.get_publisher_count()

    def report(self):
        """Publish the status now (a fallback to zero force, a foreign publisher)."""
        if self.context.ok():
            self.on_diagnostics()

    def subscriber_count(self, topic):
        """Return how many subscribers the plant's publisher of ``topic`` has matched."""
        publisher = self.publishers_by_topic.get(topic)
        return 0 if publisher is None else publisher.get_subscription_count()

    # Inputs ---------------------------------------------------------------------------

    def on_road(self, message):
        """Take a road sample."""
        take_road(self.protocol, message, time.monotonic(), self._clock_ns())

    def on_command(self, message):
        """Take an actuator command."""
        take_command(self.protocol, message, time.monotonic(), self._clock_ns())

    def on_recorder_progress(self, message):
        """Take a recorder's progress (lockstep back-pressure)."""
        self.protocol.recorder_progress(stamp_ns(message.clock), time.monotonic())

    def _clock_ns(self):
        return None if self.protocol.lockstep else self._now_ns()

    def on_watchdog(self):
        """Lockstep: start, resend and time out (the protocol's tick)."""
        self.guard.refresh()        # nothing unless a foreign publisher is still unnamed
        self.protocol.tick(time.monotonic())

    def on_realtime_start(self):
        """Realtime: start once the peers are matched, stepping on a timer of period dt."""
        protocol = self.protocol
        if not protocol.start_realtime(time.monotonic()):
            return
        self.start_timer.cancel()
        self.destroy_timer(self.start_timer)
        # From now on the road samples and commands are read at each step, not as they
        # come: a step uses the newest of each, so a wake-up for each message would only
        # cost CPU (the executor learns of the change from the timer made next)
        self.polled_subscriptions = (self.subscriptions_by_topic[ROAD],
                                     self.subscriptions_by_topic[COMMAND])
        self.step_timer = self.create_timer(protocol.dt, self.on_realtime_steps,
                                            clock=Clock(clock_type=ClockType.STEADY_TIME))
        # The timer fires at its creation + k dt (steady time, time.monotonic's clock):
        # step k is due at its k-th call, step 0 now.
        protocol.started_at = (time.monotonic() - protocol.dt
                               + 1e-9 * self.step_timer.time_until_next_call())
        self.on_realtime_steps()

    def on_realtime_steps(self):
        """Realtime: run the steps that are due (late ones caught up, counted as late)."""
        protocol = self.protocol
        early = EARLY_STEP * protocol.dt
        for _ in range(MAX_CATCH_UP):
            if protocol.phase is not Phase.RUNNING:
                self.step_timer.cancel()
                return
            if protocol.deadline() - time.monotonic() > early:
                return
            take_polled(self.polled_subscriptions)
            protocol.realtime_step(time.monotonic(), self._now_ns())

    # The end ------------------------------------------------------------------------

    def finished_run(self):
        """End the node once the scenario ended: the last acknowledgements, the report."""
        for topic, publisher in self.publishers_by_topic.items():
            if topic == '/clock':
                continue
            if not publisher.wait_for_all_acked(Duration(seconds=FINAL_ACK_TIMEOUT)):
                self.get_logger().warning(
                    f'{publisher.topic_name}: not every subscriber acknowledged the last '
                    'messages')
        self.on_diagnostics()
        self.get_logger().info(self.protocol.summary(time.monotonic()))
        untrusted = self.protocol.untrusted()
        if untrusted:
            self.get_logger().error(f'{UNTRUSTED_LOG} ' + '; '.join(untrusted))
        self.get_logger().info(self.outbox.peaks())
        if not self.finished.done():
            self.finished.set_result(EXIT_UNTRUSTED if untrusted else 0)

    def on_diagnostics(self):
        """Publish the plant's health: rate, real-time factor, latencies, misses, drops."""
        now = time.monotonic()
        self.guard.refresh()
        level, message, values = self.protocol.status(now, self.params['clock_mode'])
        values.update(self.qos_problems.values())
        protocol = self.protocol
        if protocol.started_at is not None and protocol.phase is not Phase.FINISHED:
            logged, step = getattr(self, '_progress', (protocol.started_at, 0))
            if now - logged >= PROGRESS_PERIOD:
                factor = (protocol.step - step) * protocol.dt / (now - logged)
                self.get_logger().info(
                    f'{PROGRESS_LOG} {protocol.step * protocol.dt:.3f} of '
                    f'{(protocol.steps - 1) * protocol.dt:.3f} s simulated, real-time factor '
                    f'{factor:.2f}')
                self._progress = (now, protocol.step)
        self.diagnostics_publisher.publish(
            diagnostic_array(self, 'plant', level, message, values))


def main(args=None):
    """Run the suspension_plant node; return the process exit code."""
    return run_node(PlantNode, args=args, node_name='suspension_plant')


if __name__ == '__main__':
    sys.exit(main())
