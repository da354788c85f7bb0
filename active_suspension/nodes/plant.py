# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The suspension_plant node: the simulated car, its sensors and actuators.

A thin adapter over :class:`~active_suspension.sim.closed_loop.PlantCore`: road in, sensors
out, actuator command in, state on, with the step semantics of the offline engine.

Subscribes ``road/profile`` (position: road height, velocity: its rate, per axle) and
``actuator/command`` (effort: commanded force per axle). Publishes, stamped with the step's
time ``t[k]``:

* ``suspension/state`` (JointState, ground truth): names ``front``, ``center`` (the mass
  centre), ``rear`` (and ``wheel_front``, ``wheel_rear`` with wheels); position:
  displacement from static equilibrium [m], velocity [m/s], effort: the true road force
  under that point's axle [N] (Eq. 2, noise-free and undelayed; ``center``: front + rear,
  the resultant that heaves the body). With ``road_input: force`` that is the offline
  ``F_road_*`` columns; with the road as a displacement it is Eq. 2's equivalent force
  ``k_tire z_road + b_tire dz_road/dt`` (what the road-force sensor measures), while
  ``F_road_*`` is the force through the road source (the tire force). Last ``pitch``:
  position the pitch [rad], velocity the pitch rate [rad/s], effort 0. Published once
  the step's command is applied, so it holds ``x[k]`` and the outputs with ``u[k]``;
* ``sensors/imu``, ``sensors/suspension``, ``sensors/road_force``: the sensor sample leaving
  the acquisition delay line at step k (``sensor_delay``; see
  :mod:`active_suspension.nodes.messages`), with the configured noise;
* ``actuator/state`` (JointState effort): the force the actuators applied over
  ``[t[k], t[k+1])`` [N], after the actuator's delay, lag and limits;
* ``/clock`` in lockstep mode; ``/diagnostics`` about once a second (wall time).

``clock_mode: lockstep`` (default): once a road publisher, a command publisher and a clock
subscriber are matched, the plant publishes ``/clock`` = ``t[0]``; the road sample stamped
``t[k]`` makes it publish step k's sensors; the command stamped ``t[k]`` (computed from
them) makes it advance and publish ``/clock`` = ``t[k+1]`` (after the next step's sensors,
when its road sample is in: the sensors are what the loop waits for; ``suspension/state``
and ``actuator/state`` of step k likewise). A tick or a sensor set left unanswered for
:data:`RESEND_PERIOD` is sent again (the estimator and controller answer a repeated stamp
with their previous answer, the road with the samples it sent from that tick on). Without
the step's command for ``command_timeout`` (wall time) it steps with zero force and goes on
so, reporting stale commands, until commands come back. With a recorder (its
``recorder/progress``, or ``wait_for_recorder``), a lockstep plant also waits before its
first step until the recorder has matched every topic it records, and holds a step while
the newest ``suspension/state`` in the bag is more than :data:`RECORDER_LAG_STEPS` behind,
so the bag misses nothing of a run faster than the recorder (it goes on without it after
:data:`RECORDER_TIMEOUT` without a report). ``clock_mode: realtime``: steps on the wall
clock at ``rate_hz`` with the newest road sample and command, in a thread of its own that
sleeps to each step's absolute deadline (the executor thread only takes the messages in); a
step started more than one period after its deadline is a deadline miss, and late steps are
caught up at once. Zero force when the newest command is older than ``command_timeout``.

Faults (DESIGN section 5): a road sample or command that is not finite, names joints other
than ``front`` and ``rear`` (or one twice), has an array that is neither empty nor one value
per joint, holds a value beyond 1e9, or carries a stamp the plant can never use (ahead of
its clock by more than :data:`MAX_AHEAD`; in realtime, older than :data:`MAX_AGE`) is
dropped and counted per reason on ``/diagnostics``; a lockstep message for another step (a
resent answer) is counted, not used. In realtime a command whose stamp (the time of the
measurement it was computed from) is older than ``command_timeout`` is counted and not
applied: it was computed for a road that has moved on, and an overloaded loop goes passive
instead of pushing at the wrong time. Stale commands make the status ERROR
(``actuator/command stale for 0.53 s: zero actuator force (passive)``) until a command
arrives again; a lockstep step that waits longer than :data:`STALL_AFTER` for its road
sample is an ERROR naming the step, logged every :data:`WAITING_LOG_PERIOD`; more than one
publisher on ``road/profile`` or ``actuator/command`` is reported as a conflict (the
actuator model limits the applied force in magnitude and rate whoever sends the command).
The physical-limit and saturation counters of
:meth:`~active_suspension.sim.closed_loop.PlantCore.limit_counts` are in every status.

The node ends (exit code 0) after ``duration`` of simulated time, the last messages
acknowledged by their subscribers.

Run: ``ros2 run active_suspension plant --ros-args --params-file config/X.yaml``.

"""

import dataclasses
import sys
import threading
import time

from active_suspension.control.parameters import CONTROLLER_PARAMS, ESTIMATOR_PARAMS
from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.model.plant import PlantConfig, VehiclePlant
from active_suspension.nodes.common import (
    declare_parameters, diagnostic_array, lean_publisher, lean_subscription, run_node)
from active_suspension.nodes.messages import (
    clock_message, command_values, InputStatistics, joint_state, joint_values, MessageError,
    queue_depth, sensor_messages, stamp_ns, step_time_ns, truth_road_force)
from active_suspension.params import ParameterError
from active_suspension.sim.closed_loop import BodyPoints, LoopConfig, PlantCore
from active_suspension.vehicle import AXLES
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.task import Future
from rosgraph_msgs.msg import Clock as ClockMessage
from sensor_msgs.msg import Imu, JointState

#: Wall time after which an unanswered clock tick or sensor set is sent again [s].
RESEND_PERIOD = 0.1
#: Wall-time period of the lockstep watchdog (start-up, resends, timeouts) [s].
WATCHDOG_PERIOD = 0.02
#: Wall-time period of the /diagnostics status [s].
DIAGNOSTICS_PERIOD = 1.0
#: Start of the plant's last log line: the peak |displacement| of every point [m].
PEAK_LOG = 'peak |z| [m]:'
#: How long the plant waits at the end for its last messages to be acknowledged [s]: a
#: lockstep plant may run ahead of a slow subscriber (a recorder), which gets the rest then.
FINAL_ACK_TIMEOUT = 10.0
#: Lockstep back-pressure from a recorder: the plant holds its next step while the newest
#: suspension/state the recorder reports written (``recorder/progress``) is more than this
#: many steps behind, so a recorder slower than the graph loses nothing (its history is
#: 5000 deep per topic).
RECORDER_LAG_STEPS = 1000
#: Wall time without a progress report after which a held plant goes on without the
#: recorder (a recorder that records no suspension/state, or has stopped) [s].
RECORDER_TIMEOUT = 5.0
#: Wall time a lockstep plant waits after its peers are matched before its first step, for
#: the rest of the graph (a recorder) to be discovered [s].
DISCOVERY_SETTLE = 0.5
#: At the start, how long a lockstep plant that sees a recorder waits for its first
#: ``recorder/progress`` (sent once it has matched every topic it records) [s].
RECORDER_START_TIMEOUT = 30.0
#: Wall time a lockstep step may wait for its road sample before the plant reports a stall [s].
STALL_AFTER = 1.0
#: Wall-time period of the log line while the plant waits (start-up, stalls) [s].
WAITING_LOG_PERIOD = 5.0
#: How far ahead of the plant's clock a stamp may be (realtime: of the wall clock) [s].
MAX_AHEAD = 0.1
#: In lockstep, how many steps ahead of the plant's step a stamp may be (if more than
#: MAX_AHEAD): the road's look-ahead and the pipelined sensor sets.
LOCKSTEP_AHEAD_STEPS = 100
#: In realtime, how old a stamp may be [s]: older is from a stalled or replaying sender (a
#: merely late message is taken; staleness is command_timeout's, by receive time).
MAX_AGE = 1.0
#: Largest force or road value the plant takes from a message (beyond it: a bad message).
VALUE_LIMIT = 1e9


def _without_processing(table):
    # The plant builds its part of the loop (sensor and actuator delays, noise, limits); the
    # estimator's and controller's delays are theirs.
    return dict(table.defaults(), processing_delay=0.0)


class PlantNode(Node):
    """Integrates the vehicle network one step per road sample and command."""

    def __init__(self):
        super().__init__('suspension_plant')
        self.params = p = declare_parameters(self, PLANT_PARAMS)
        try:
            self.plant = VehiclePlant(PlantConfig.from_params(p))
            loop = LoopConfig.from_params(
                self.plant.dt, p, _without_processing(ESTIMATOR_PARAMS),
                _without_processing(CONTROLLER_PARAMS), source=self.get_fully_qualified_name())
        except ValueError as error:     # DelayError, NetworkError: the scenario is wrong
            raise ParameterError(str(error)) from None
        self.lockstep = p['clock_mode'] == 'lockstep'
        self.depth = queue_depth(self.lockstep)
        # In lockstep the node keeps the sensor and actuator delays itself, as step indices:
        # the sample of step k goes out stamped t[k + sensor_steps] at once, and step k
        # needs only the command stamped t[k - actuator_steps]; so up to their sum of steps
        # run while commands are on their way (the same values: a delay line of zeros in
        # front of the rest). Realtime keeps them in the core's delay lines.
        self.sensor_steps, self.actuator_steps = loop.sensor_steps, loop.actuator_steps
        if self.lockstep:
            loop = dataclasses.replace(loop, sensor_steps=0, actuator_steps=0)
        self.core = PlantCore(self.plant, loop)
        self.points = BodyPoints(self.plant)
        self.noise = np.asarray(loop.noise, dtype=float)
        self.rate_hz = p['rate_hz']
        self.steps = int(round(p['duration'] / self.plant.dt)) + 1
        self.command_timeout = p['command_timeout']
        self.finished = Future()

        def publisher(message_type, topic):
            return lean_publisher(self, message_type, topic, self.depth)

        self.state_publisher = publisher(JointState, 'suspension/state')
        self.imu_publisher = publisher(Imu, 'sensors/imu')
        self.suspension_publisher = publisher(JointState, 'sensors/suspension')
        self.road_force_publisher = publisher(JointState, 'sensors/road_force')
        self.actuator_publisher = publisher(JointState, 'actuator/state')
        self.diagnostics_publisher = publisher(DiagnosticArray, '/diagnostics')
        self.clock_publisher = publisher(ClockMessage, '/clock') if self.lockstep else None
        self.road_subscription = lean_subscription(
            self, JointState, 'road/profile', self.on_road, self.depth)
        self.command_subscription = lean_subscription(
            self, JointState, 'actuator/command', self.on_command, self.depth)
        self.progress_subscription = lean_subscription(
            self, ClockMessage, 'recorder/progress', self.on_recorder_progress,
            10) if self.lockstep else None
        self.recorder_written = -1      # stamp of the newest state a recorder wrote [ns]
        self.recorder_heard = None      # wall time of its first report (start gate)
        self.recorder_progressed = None  # wall time its written stamp last went up
        self.recorder_holds = 0         # steps held for it
        self.recorder_gave_up = False
        self._created = time.monotonic()
        self._peers_since = None

        self.step = 0
        self.step_stamp = 0
        self.sensed = False          # lockstep: step k's sample taken and sent
        self.connected = False       # lockstep: the first command came back (no pipelining before)
        self.roads = {}              # lockstep: road samples by stamp [ns]
        self.commands = {}           # lockstep: commands by step index
        self.sensor_sets = {}        # lockstep: the sensor samples sent, by step index
        # the messages filled again at every step (see _publish_sensors, _publish_step)
        self.sensor_out = self.state_out = self.actuator_out = None
        # lockstep: what a finished step sends that no other step waits for (its
        # suspension/state, actuator/state and the next /clock), built and sent once the
        # next step's sensors are out or the plant waits: (function, its argument)
        self.deferred = []
        self.waiting_for = None      # lockstep: the command index a step waits for
        self.phase = 'starting'
        self.phase_since = self.last_resend = time.monotonic()
        self.fallback = False
        self.latest_road = (np.zeros(2), np.zeros(2))
        self.latest_command = None
        self.peak_displacement = np.zeros(len(self.points.names))
        self.resends = 0
        self.fallbacks = 0
        self.late_commands = 0
        self.stale_steps = 0
        self.late_steps = 0
        self.rejected = {'road/profile': 0, 'actuator/command': 0}
        self.rejected_reasons = {topic: {} for topic in self.rejected}
        self.other_steps = {'road/profile': 0, 'actuator/command': 0}
        self.last_command_at = time.monotonic()
        self.publisher_counts = {'road/profile': 0, 'actuator/command': 0}
        self.last_waiting_log = 0.0
        self.road_input = InputStatistics(deadline=self.plant.dt)
        self.command_input = InputStatistics(deadline=self.plant.dt)
        self._window = (time.monotonic(), 0)
        self._started_at = None

        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if self.lockstep:
            self.watchdog_timer = self.create_timer(WATCHDOG_PERIOD, self.on_watchdog,
                                                    clock=steady)
        else:
            self.step_thread = threading.Thread(
                target=self.run_realtime, name='realtime_steps', daemon=True)
            self.step_thread.start()
        self.diagnostics_timer = self.create_timer(DIAGNOSTICS_PERIOD, self.on_diagnostics,
                                                   clock=steady)
        self.get_logger().info(
            f'{p["clock_mode"]} plant at {self.rate_hz:g} Hz for {p["duration"]:g} s '
            f'({self.steps} steps), loop delays: sensor {loop.sensor_steps}, actuator '
            f'{loop.actuator_steps} steps')

    # Start-up -------------------------------------------------------------------------

    def _missing_peers(self):
        missing = []
        if self.road_subscription.get_publisher_count() == 0:
            missing.append('a road/profile publisher')
        if self.command_subscription.get_publisher_count() == 0:
            missing.append('an actuator/command publisher')
        if self.lockstep and self.clock_publisher.get_subscription_count() == 0:
            missing.append('a /clock subscriber')
        if self.lockstep and self.recorder_heard is None and \
                time.monotonic() - self._created < RECORDER_START_TIMEOUT and \
                (self.params['wait_for_recorder'] or
                 self.progress_subscription.get_publisher_count() > 0):
            missing.append('the recorder to match the topics it records (recorder/progress)')
        for publisher in self._sensor_publishers():
            if publisher.get_subscription_count() == 0:
                missing.append(f'a {publisher.topic_name} subscriber')
        return missing

    def _start(self):
        if self._missing_peers():
            self._peers_since = None
            return False
        if self.lockstep:
            # Peers matched: a moment more for the rest of the graph to be discovered (a
            # recorder, whose recorder/progress makes the first step wait for it).
            now = time.monotonic()
            self._peers_since = self._peers_since or now
            if now - self._peers_since < DISCOVERY_SETTLE:
                return False
        self._started_at = time.monotonic()
        self._window = (self._started_at, 0)
        if self.lockstep and self.params['wait_for_recorder'] and self.recorder_heard is None:
            self.get_logger().warning(
                f'no recorder/progress report within {RECORDER_START_TIMEOUT:g} s: running '
                'without waiting for the recorder (its bag may miss the start)')
        self.get_logger().info('graph connected: running')
        self.last_waiting_log = 0.0     # the first stall is logged at once, not throttled
        return True

    # Lockstep -------------------------------------------------------------------------

    def on_watchdog(self):
        """Start when the graph is connected; resend unanswered messages; time out commands."""
        now = time.monotonic()
        self._check_publishers()
        if self.phase == 'starting':
            if self._start():
                self._begin_lockstep()
            else:
                self._log_waiting(now, 'waiting for ' + (
                    ', '.join(self._missing_peers()) or 'discovery to settle'))
            return
        stall = self.stall(now)
        if stall:
            self._log_waiting(now, stall)
        if self.phase == 'recorder':
            # Held: go on once the recorder is gone, or when its bag has not grown for
            # RECORDER_TIMEOUT (a recorder without suspension/state, or stopped); a report
            # that the bag grew again makes the plant wait for it again.
            progressed = max(self.recorder_progressed or 0.0, self.phase_since)
            if self.progress_subscription.get_publisher_count() == 0:
                self._advance()
            elif now - progressed > RECORDER_TIMEOUT:
                self.get_logger().warning(
                    f'the recorder wrote no suspension/state for {RECORDER_TIMEOUT:g} s: '
                    'going on without waiting for it (its bag may miss messages)')
                self.recorder_gave_up = True
                self._advance()
            return
        if self.phase == 'road' and now - self.last_resend > RESEND_PERIOD:
            self.clock_publisher.publish(clock_message(self.step_stamp))
            self.resends += 1
            self.last_resend = now
        elif self.phase == 'command':
            if now - self.phase_since > self.command_timeout:
                if not self.fallback:
                    self.get_logger().warning(
                        f'no actuator/command for step {self.waiting_for} within '
                        f'{self.command_timeout:g} s: zero force until commands return')
                    self.fallback = True
                    self.fallbacks += 1
                self.commands[self.waiting_for] = None      # stale: zero force
                self._advance()
            elif now - self.last_resend > RESEND_PERIOD:
                # the sensor set the missing command answers, sent again
                for publisher, message in zip(self._sensor_publishers(),
                                              self._sensor_set(self.waiting_for)):
                    publisher.publish(message)
                self.resends += 1
                self.last_resend = now

    def _begin_lockstep(self):
        # Start the run: /clock = t[0]. With a sensor delay the first sensor sets are the
        # delay line's zeros: the first goes out now, the others once its command is back.
        self.step_stamp = step_time_ns(self.step, self.rate_hz)
        self.clock_publisher.publish(clock_message(self.step_stamp))
        if self.sensor_steps > 0:
            self._publish_sensors(0, np.zeros(len(self.core.truth)))
        self._advance()

    def _advance(self):
        # Lockstep: run every step whose inputs are in. Step k needs its road sample (to
        # sense, then to integrate) and the command of step k - actuator_steps. Until the
        # command of step 0 has come back, nothing else is sent (no message of the start
        # is lost to discovery while later ones pass it). The sensors of the next step go
        # out before the finished step's other messages: they are what the loop (the
        # estimator, then the controller, then this plant) waits for.
        try:
            self._advance_steps()
        finally:
            self._send_deferred()

    def _send_deferred(self):
        deferred, self.deferred = self.deferred, []
        for send, what in deferred:
            send(what)

    def _advance_steps(self):
        while self.phase != 'finished':
            k = self.step
            if not self.connected and (self.sensed or self.sensor_steps > 0):
                if 0 not in self.commands:
                    self._wait('command', 0)
                    return
                self.connected = True
                for index in range(1, min(self.sensor_steps, self.steps)):
                    self._publish_sensors(index, np.zeros(len(self.core.truth)))
            if not self.sensed and self._recorder_behind():
                self.recorder_holds += self.phase != 'recorder'
                self._wait('recorder')
                return
            if not self.sensed:
                road = self.roads.pop(self.step_stamp, None)
                if road is None:
                    self._wait('road')
                    return
                sample = self.core.sense(*road)
                if k + self.sensor_steps < self.steps:
                    self._publish_sensors(k + self.sensor_steps, sample)
                self.sensed = True
                continue        # (not connected yet: wait for the command of step 0)
            needed = k - self.actuator_steps
            if needed < 0:
                command = np.zeros(2)
            elif needed in self.commands:
                command = self.commands.pop(needed)
            elif self.fallback:
                command = None
            else:
                self._wait('command', needed)
                return
            self.sensor_sets.pop(needed, None)
            stale = command is None
            self._finish_step(np.zeros(2) if stale else command, stale=stale)
            self.sensed = False
            if self.phase != 'finished':
                self.phase = 'stepping'
                self.step_stamp = step_time_ns(self.step, self.rate_hz)
                self.deferred.append((self.clock_publisher.publish,
                                      clock_message(self.step_stamp)))

    def _wait(self, phase, command=None):
        if self.phase != phase or self.waiting_for != command:
            self.phase, self.waiting_for = phase, command
            self.phase_since = self.last_resend = time.monotonic()

    def _publish_sensors(self, index, sample):
        # The same three messages filled again every step (a publisher sends a copy); a
        # resend builds the set of its step anew from the sample kept.
        self.sensor_out = sensor_messages(step_time_ns(index, self.rate_hz), sample,
                                          self.noise, into=self.sensor_out)
        for publisher, message in zip(self._sensor_publishers(), self.sensor_out):
            publisher.publish(message)
        self.sensor_sets[index] = sample

    def _sensor_set(self, index):
        # the sensor messages sent for step index (none when it has no set kept)
        sample = self.sensor_sets.get(index)
        if sample is None:
            return ()
        return sensor_messages(step_time_ns(index, self.rate_hz), sample, self.noise)

    def on_road(self, message):
        """Take a road sample: in lockstep, the one of this step starts the step."""
        try:
            heights, rates = joint_values(message, AXLES, ('position', 'velocity'),
                                          exact=True, limit=VALUE_LIMIT)
            stamp = self._check_stamp(message)
        except MessageError as error:
            self._reject('road/profile', error)
            return
        if self.lockstep:
            self.road_input.add()
            if stamp < self.step_stamp or (stamp == self.step_stamp and self.sensed) \
                    or self.phase in ('starting', 'finished'):
                self.other_steps['road/profile'] += 1     # a resent or early answer
                return
            self.roads[stamp] = (heights, rates)
            if self.phase == 'road':
                self._advance()
        else:
            self.road_input.add(self._latency(stamp))
            self.latest_road = (heights, rates)

    def on_command(self, message):
        """Take an actuator command: in lockstep, the one of this step ends the step."""
        try:
            force = command_values(message, exact=True, limit=VALUE_LIMIT)
            stamp = self._check_stamp(message)
        except MessageError as error:
            self._reject('actuator/command', error)
            return
        if self.lockstep:
            self.command_input.add()
            # Any valid command shows the controller is back: the next step waits for its
            # command again (in fallback a step goes on with zero force at its road sample).
            self._commands_back()
            index = int(round(stamp * self.rate_hz / 1e9))
            if step_time_ns(index, self.rate_hz) != stamp or index in self.commands \
                    or index < self.step - self.actuator_steps or self.phase == 'finished':
                self.other_steps['actuator/command'] += 1  # resent, late or not a step
                return
            self.commands[index] = force
            if self.phase == 'command' and index == self.waiting_for:
                self._advance()
        else:
            latency = self._latency(stamp)
            self.command_input.add(latency)
            if latency > self.command_timeout:
                # computed from a measurement older than command_timeout: for a road that
                # has moved on since, so not applied (a stalled or overloaded loop goes
                # passive instead of pushing at the wrong time)
                self.late_commands += 1
                return
            self.latest_command = (force, time.monotonic())
            self._commands_back()

    def _recorder_behind(self):
        # Only with a recorder reporting its progress (bringup --record): hold while it is
        # more than RECORDER_LAG_STEPS behind this step.
        if self.recorder_gave_up or self.recorder_written >= \
                self.step_stamp - RECORDER_LAG_STEPS * 1e9 / self.rate_hz:
            return False
        return self.progress_subscription.get_publisher_count() > 0

    def on_recorder_progress(self, message):
        """Lockstep: a recorder's newest suspension/state written; a held step goes on."""
        stamp = stamp_ns(message.clock)
        now = time.monotonic()
        self.recorder_heard = self.recorder_heard or now
        if stamp > self.recorder_written:
            self.recorder_written = stamp
            self.recorder_progressed = now
            if self.recorder_gave_up:
                self.get_logger().info('the recorder writes again: waiting for it again')
                self.recorder_gave_up = False
        if self.phase == 'recorder':
            self._advance()

    def _commands_back(self):
        self.last_command_at = time.monotonic()
        if self.fallback:
            self.get_logger().info('actuator commands are back')
            self.fallback = False

    def _check_stamp(self, message):
        # A stamp the plant can never use: ahead of its clock (lockstep: of the step it
        # waits for) by more than MAX_AHEAD, or, in realtime, older than MAX_AGE.
        stamp = stamp_ns(message.header.stamp)
        if message.header.stamp.nanosec >= 1_000_000_000 or message.header.stamp.sec < 0:
            raise MessageError('stamp: not a valid time', reason='stamp')
        now = self.step_stamp if self.lockstep else self.get_clock().now().nanoseconds
        ahead = MAX_AHEAD * 1e9
        if self.lockstep:   # the road's look-ahead and the sensor delay's pipelining
            ahead = max(ahead, LOCKSTEP_AHEAD_STEPS * 1e9 / self.rate_hz)
        if stamp > now + ahead:
            raise MessageError(f'stamp {stamp * 1e-9:.6f} s is ahead of the plant '
                               f'({now * 1e-9:.6f} s)', reason='stamp')
        if not self.lockstep and stamp < now - MAX_AGE * 1e9:
            raise MessageError(f'stamp {stamp * 1e-9:.6f} s is more than {MAX_AGE:g} s old',
                               reason='stamp')
        return stamp

    def _check_publishers(self):
        # More than one publisher on an input is a conflict (a rogue or a second graph):
        # reported; the actuator model limits whatever arrives.
        for topic, subscription in (('road/profile', self.road_subscription),
                                    ('actuator/command', self.command_subscription)):
            count = subscription.get_publisher_count()
            if count > 1 and count != self.publisher_counts[topic]:
                self.get_logger().warning(
                    f'{count} publishers on {topic}: their messages conflict (the actuator '
                    'model limits the applied force whoever sends it)')
            self.publisher_counts[topic] = count

    def stall(self, now=None):
        """Return what a stalled lockstep step waits for, or '' (not stalled)."""
        now = time.monotonic() if now is None else now
        if not self.lockstep or self.phase not in ('road', 'recorder') or \
                now - self.phase_since < STALL_AFTER:
            return ''
        if self.phase == 'recorder':
            return (f'waiting for the recorder (its bag at '
                    f'{max(self.recorder_written, 0) * 1e-9:.3f} s) before step {self.step} '
                    f'({self.step_stamp * 1e-9:.3f} s) for {now - self.phase_since:.1f} s')
        return (f'waiting for road/profile of step {self.step} '
                f'({self.step_stamp * 1e-9:.3f} s) for {now - self.phase_since:.1f} s')

    def _log_waiting(self, now, text):
        if now - self.last_waiting_log >= WAITING_LOG_PERIOD:
            self.last_waiting_log = now
            self.get_logger().warning(text)

    # Realtime -------------------------------------------------------------------------

    def run_realtime(self):
        """Step on the wall clock until the scenario ends (realtime mode, its own thread)."""
        try:
            while self.phase == 'starting':
                if not self.context.ok():
                    return
                if self._start():
                    self.phase = 'running'
                else:
                    time.sleep(WATCHDOG_PERIOD)
            dt, started = self.plant.dt, self._started_at
            while self.phase == 'running':
                due = started + self.step * dt
                now = time.monotonic()
                if due > now:
                    time.sleep(due - now)
                    now = time.monotonic()
                elif now - due > dt:
                    self.late_steps += 1
                self._realtime_step(now)
        except Exception as error:  # noqa: B902 (the context shut down under the thread)
            if self.context.ok():
                self.get_logger().error(f'realtime stepping stopped: {error!r}')
                if not self.finished.done():
                    self.finished.set_result(1)

    def _realtime_step(self, now):
        self.step_stamp = self.get_clock().now().nanoseconds
        self._sense(*self.latest_road)
        command, stale = np.zeros(2), True
        if self.latest_command is not None:
            force, received = self.latest_command
            if now - received <= self.command_timeout:
                command, stale = force, False
        if stale and self.latest_command is not None and not self.fallback:
            self.get_logger().warning(
                f'no new actuator/command for {self.command_timeout:g} s: zero force')
            self.fallback = True
            self.fallbacks += 1
        self._finish_step(command, stale=stale)

    # Both modes -----------------------------------------------------------------------

    def _sensor_publishers(self):
        return (self.imu_publisher, self.suspension_publisher, self.road_force_publisher)

    def _sense(self, heights, rates):
        # realtime: the core's delay line releases the sample of sensor_steps ago
        sample = self.core.sense(heights, rates)
        self.sensor_out = sensor_messages(self.step_stamp, sample, self.noise,
                                          into=self.sensor_out)
        for publisher, message in zip(self._sensor_publishers(), self.sensor_out):
            publisher.publish(message)

    def _finish_step(self, command, stale=False):
        state = self.core.state
        applied = self.core.actuate(command)
        step = (self.step_stamp, state, self.core.previous, self.core.truth, applied)
        if self.lockstep:
            self.deferred.append((self._publish_step, step))    # see _advance
        else:
            self._publish_step(step)
        self.stale_steps += stale
        self.step += 1
        if self.step >= self.steps:
            self._finish()

    def _publish_step(self, step):
        # suspension/state and actuator/state of a finished step
        stamp, state, previous, truth, applied = step
        displacement, velocity = self.points(state, previous)
        road_force = truth_road_force(truth)
        point_force = [road_force[0], road_force[0] + road_force[1], road_force[1]]
        point_force += [road_force[AXLES.index(a)] for a in self.points.wheel_axles] + [0.0]
        self.state_out = joint_state(self.points.names, stamp, displacement, velocity,
                                     point_force, into=self.state_out)
        self.state_publisher.publish(self.state_out)
        self.actuator_out = joint_state(AXLES, stamp, effort=applied, into=self.actuator_out)
        self.actuator_publisher.publish(self.actuator_out)
        self.peak_displacement = np.maximum(self.peak_displacement, np.abs(displacement))

    def _finish(self):
        self.phase = 'finished'
        self._send_deferred()
        elapsed = time.monotonic() - (self._started_at or time.monotonic())
        for publisher in (self.state_publisher, self.actuator_publisher,
                          self.imu_publisher, self.suspension_publisher,
                          self.road_force_publisher):
            if not publisher.wait_for_all_acked(Duration(seconds=FINAL_ACK_TIMEOUT)):
                self.get_logger().warning(
                    f'{publisher.topic_name}: not every subscriber acknowledged the last '
                    'messages')
        self.on_diagnostics()
        self.get_logger().info(
            f'scenario finished: {self.steps} steps in {elapsed:.3f} s wall time '
            f'(real-time factor {self.steps * self.plant.dt / max(elapsed, 1e-9):.3f}), '
            f'{self.stale_steps} without a command, {self.late_steps} late, '
            f'{self.resends} resends')
        peaks = ', '.join(f'{name} {peak:.9g}' for name, peak in
                          zip(self.points.names, self.peak_displacement) if name != 'pitch')
        self.get_logger().info(f'{PEAK_LOG} {peaks}')
        self.finished.set_result(0)

    def _latency(self, stamp):
        return (self.get_clock().now().nanoseconds - stamp) * 1e-9

    def _reject(self, topic, error):
        self.rejected[topic] += 1
        reason = getattr(error, 'reason', None) or 'invalid'
        reasons = self.rejected_reasons[topic]
        reasons[reason] = reasons.get(reason, 0) + 1
        self.get_logger().warning(f'dropped a {topic} message: {error}',
                                  throttle_duration_sec=5.0)

    def on_diagnostics(self):
        """Publish the plant's health: rate, real-time factor, latencies, misses, drops."""
        now = time.monotonic()
        start, start_step = self._window
        elapsed = now - start
        rate = (self.step - start_step) / elapsed if elapsed > 0 else 0.0
        self._window = (now, self.step)
        self._check_publishers()
        level, message = DiagnosticStatus.OK, self.phase
        stall = self.stall(now)
        conflicts = [f'{count} publishers on {topic}'
                     for topic, count in self.publisher_counts.items() if count > 1]
        if self.phase == 'starting':
            level, message = DiagnosticStatus.WARN, 'waiting for ' + ', '.join(
                self._missing_peers() or ['the first step'])
        elif self.fallback:
            level, message = DiagnosticStatus.ERROR, (
                f'actuator/command stale for {now - self.last_command_at:.2f} s: zero '
                'actuator force (passive)')
        elif stall:     # held for a slow recorder: a warning; a missing road: an error
            level = DiagnosticStatus.WARN if self.phase == 'recorder' else \
                DiagnosticStatus.ERROR
            message = stall
        elif conflicts:
            level, message = DiagnosticStatus.WARN, ', '.join(conflicts) + ': conflict'
        elif any(self.rejected.values()):
            level, message = DiagnosticStatus.WARN, f'{self.phase}, messages dropped'
        elif not self.lockstep and self.phase == 'running' and rate < 0.9 * self.rate_hz:
            level, message = DiagnosticStatus.WARN, 'running below rate_hz'
        values = {
            'clock_mode': self.params['clock_mode'],
            'step': self.step,
            'steps': self.steps,
            'simulated time [s]': self.step * self.plant.dt,
            'rate_hz [Hz]': self.rate_hz,
            'step rate [Hz]': rate,
            'real-time factor': rate / self.rate_hz,
            'deadline misses (late steps)': self.late_steps,
            'steps without a command': self.stale_steps,
            'fallbacks to zero force': self.fallbacks,
            'commands older than command_timeout': self.late_commands,
            'resends': self.resends,
        }
        if self.lockstep:
            values['steps held for the recorder'] = self.recorder_holds
            values['recorder written up to [s]'] = max(self.recorder_written, 0) * 1e-9
        for name, statistics in (('road/profile', self.road_input),
                                 ('actuator/command', self.command_input)):
            window = statistics.window()
            values[f'{name} rate [Hz]'] = window['rate [Hz]']
            if not self.lockstep:
                values[f'{name} latency mean [ms]'] = window['latency mean [ms]']
                values[f'{name} latency max [ms]'] = window['latency max [ms]']
                values[f'{name} deadline misses'] = statistics.deadline_misses
            values[f'{name} dropped'] = self.rejected[name]
            for reason, count in sorted(self.rejected_reasons[name].items()):
                values[f'{name} dropped {reason}'] = count
            values[f'{name} publishers'] = self.publisher_counts[name]
            if self.lockstep:
                values[f'{name} for other steps'] = self.other_steps[name]
        values.update(_limit_values(self.core.limit_counts()))
        self.diagnostics_publisher.publish(
            diagnostic_array(self, 'plant', level, message, values))


def _limit_values(counts):
    # PlantCore.limit_counts() as flat /diagnostics values: 'actuator front saturated
    # steps', 'contact front lift_offs', ...
    values = {}
    for group, entries in counts.items():
        if not isinstance(entries, dict):
            if group != 'steps':
                values[group.replace('_', ' ')] = entries
            continue
        for key, entry in entries.items():
            if isinstance(entry, dict):
                for name, value in entry.items():
                    values[f'{group} {key} {name}'.replace('_', ' ')] = value
            else:
                values[f'{group} {key}'.replace('_', ' ')] = entry
    return values


def main(args=None):
    """Run the suspension_plant node; return the process exit code."""
    return run_node(PlantNode, args=args, node_name='suspension_plant')


if __name__ == '__main__':
    sys.exit(main())
