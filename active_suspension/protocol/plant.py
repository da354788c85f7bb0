# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""The plant's step protocol: when it steps, what it sends, resends, waits and holds for."""

import enum

from active_suspension.model.road_input import hold_forcing, linear_hold
from active_suspension.model.sensors import AT_REST
from active_suspension.protocol.inputs import InputStatistics
from active_suspension.protocol.publishers import PublisherGuard
from active_suspension.protocol.stamps import InputError, StampWindow, step_time_ns
from active_suspension.protocol.status import ERROR, OK, WARN
import numpy as np

#: Wall time after which an unanswered clock tick or sensor set is sent again [s].
#: Largest difference [m] between a road/profile sample and the configured road (the same
#: profile evaluated by two nodes agrees to rounding, far below a micrometre).
ROAD_CHECK_TOLERANCE = 1e-9

RESEND_PERIOD = 0.1
#: Wall-time period of the lockstep watchdog (:meth:`PlantProtocol.tick`) [s].
WATCHDOG_PERIOD = 0.02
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
#: In lockstep, how many steps ahead of the plant's step a stamp may be (if more than
#: ``input_max_ahead``): the road's look-ahead and the pipelined sensor sets.
LOCKSTEP_AHEAD_STEPS = 100
#: The plant's input topics, and the sensor topics whose subscribers it waits for.
ROAD, COMMAND, PROGRESS = 'road/profile', 'actuator/command', 'recorder/progress'
SENSOR_TOPICS = ('sensors/imu', 'sensors/suspension', 'sensors/road_force')
#: The sensor topics a run waits for a reader of: every estimator reads these two; only the
#: ``direct`` method reads sensors/road_force (which it subscribes before them).
WAITED_SENSOR_TOPICS = SENSOR_TOPICS[:2]


class Phase(enum.Enum):
    """What the plant is doing: the states of its protocol."""

    STARTING = 'starting'      # waiting for its peers (both modes)
    ROAD = 'road'              # lockstep: waiting for this step's road sample
    COMMAND = 'command'        # lockstep: waiting for a command (waiting_for: its index)
    RECORDER = 'recorder'      # lockstep: held while the recorder is too far behind
    STEPPING = 'stepping'      # lockstep: between events, every input of the step in
    RUNNING = 'running'        # realtime: stepping on the wall clock
    FINISHED = 'finished'      # the scenario ended (both modes)


class PlantProtocol:
    """
    The suspension_plant's side of the node graph, without ROS.

    Drives a :class:`~active_suspension.sim.closed_loop.PlantCore` from the inputs it is
    given and tells ``outbox`` what to send. Every event takes the wall time ``now``
    (``time.monotonic()`` in the node, a virtual clock in tests).

    Lockstep (``lockstep=True``): :meth:`tick` every :data:`WATCHDOG_PERIOD` starts the run
    once ``graph`` shows its peers (and, for a recorder, its first report); the plant then
    sends ``/clock`` t[0], and for each step k: the road sample stamped t[k] makes it sense
    and send the sensors (stamped t[k + sensor_steps], the step they are released at); the
    command for step ``k - actuator_steps`` makes it step, then it sends the next step's
    sensors if their road sample is in, and only then the finished step's state and the next
    ``/clock`` (nothing waits for those). Unanswered ticks and sensor sets are sent again
    every :data:`RESEND_PERIOD`; a command missing for ``command_timeout`` makes the step go
    on with zero force (``fallback``) until commands come back. A recorder reporting its
    progress holds a step while it is more than :data:`RECORDER_LAG_STEPS` behind.

    Realtime: :meth:`realtime_step` at each wall-clock deadline steps with the newest road
    sample and command (zero force when the command is older than ``command_timeout``).

    Parameters
    ----------
    core : PlantCore
        The physics (in lockstep with its sensor and actuator delay lines at zero: the
        protocol keeps those delays as step indices).
    steps : int
        Steps of the scenario.
    rate_hz : float
        Steps per second of simulated time.
    lockstep : bool
        The clock mode.
    sensor_steps, actuator_steps : int
        Lockstep: the sensor and actuator delays [steps].
    command_timeout : float
        [s] of wall time.
    window : StampWindow
        The stamps taken (``input_max_ahead``, ``input_max_age``).
    graph : object
        ``publisher_count(topic)``, ``subscriber_count(topic)``: how many are matched.
    outbox : object
        ``clock(stamp)``, ``sensors(stamp, sample, resend=False)``, ``step(stamp, state,
        previous, truth, applied)``, ``finished_run()``: what to send.
    log : object
        ``info(text)``, ``warning(text, throttle=None)``.
    wait_for_recorder : bool
        Lockstep: wait up to :data:`RECORDER_START_TIMEOUT` for a recorder's first report.
    now : float
        Wall time of creation.
    max_lag, max_late : float
        Realtime: the lag behind the wall clock that stops the run [s]; the share of late
        steps beyond which the run is not trusted (:meth:`untrusted`).

    """

    def __init__(self, core, steps, rate_hz, lockstep, sensor_steps, actuator_steps,
                 command_timeout, window: StampWindow, graph, outbox, log,
                 wait_for_recorder=False, now=0.0, road_table=None, guard=None,
                 max_lag=1.0, max_late=1.0):
        self.core, self.steps, self.rate_hz = core, int(steps), float(rate_hz)
        # lockstep: the road of each step from the configured profile (a RoadInput), the
        # road/profile samples its check
        self.road_table = road_table
        #: lockstep without a road table: the road linear between its samples (each step
        #: waits for the next step's sample too) instead of held
        self.road_linear = False
        #: lockstep: whether the configured road is still to come (its parameters asked of
        #: the road_profile node); the first step waits for it
        self.road_pending = False
        self.road_mismatches = 0
        self.dt = 1.0 / self.rate_hz
        self.lockstep = bool(lockstep)
        self.sensor_steps, self.actuator_steps = int(sensor_steps), int(actuator_steps)
        self.command_timeout = float(command_timeout)
        # lockstep: ahead of the step by input_max_ahead, and at least LOCKSTEP_AHEAD_STEPS
        self.window = window if not lockstep else StampWindow(max(
            window.max_ahead_ns, step_time_ns(LOCKSTEP_AHEAD_STEPS, rate_hz)) * 1e-9)
        self.graph, self.outbox, self.log = graph, outbox, log
        self.wait_for_recorder = bool(wait_for_recorder)
        self.created = now
        self.phase = Phase.STARTING
        self.phase_since = self.last_resend = now
        self.step = 0
        self.step_stamp = 0
        self.sensed = False          # lockstep: step k's sample taken and sent
        self.connected = False       # lockstep: the first command came back
        self.roads = {}              # lockstep: road samples by stamp [ns]
        self.commands = {}           # lockstep: commands by step index (None: timed out)
        self.sensor_sets = {}        # lockstep: the sensor samples sent, by step index
        self.deferred = []           # lockstep: (send, argument) once the next sensors are out
        self.waiting_for = None      # lockstep: the command index a step waits for
        self.started_at = None
        self.finished_at = None      # wall time of the last step
        self.peers_since = None
        self.fallback = False
        self.latest_road = (np.zeros(2), np.zeros(2))
        self.latest_command = None   # realtime: (force, wall time received)
        self.last_command_at = now
        self.last_waiting_log = -float('inf')
        self.recorder_written = -1      # stamp of the newest state a recorder wrote [ns]
        self.recorder_heard = None      # wall time of its first report (start gate)
        self.recorder_progressed = None  # wall time its written stamp last went up
        self.recorder_holds = 0
        self.recorder_gave_up = False
        self.resends = self.fallbacks = self.late_commands = 0
        self.stale_steps = self.late_steps = 0
        #: steps without a command received within command_timeout before them (in
        #: realtime the steps of the start, before the first command came and within
        #: command_timeout of the first step, are not among them: nothing was late yet)
        self.timeout_steps = 0
        self.first_command_step = None  # realtime: the first step a command was applied at
        self.rejected = {ROAD: 0, COMMAND: 0}
        self.rejected_reasons = {ROAD: {}, COMMAND: {}}
        self.other_steps = {ROAD: 0, COMMAND: 0}
        #: the publishers of the inputs (foreign ones, conflicts); the node feeds it DDS's
        #: matched and liveliness statuses, the watchdog the publisher counts
        self.guard = guard if guard is not None else PublisherGuard(
            {ROAD: 'road_profile', COMMAND: 'suspension_controller'}, log)
        self.guard.on_foreign = self._foreign
        self.conflict_steps = 0     # realtime: steps at zero force for a command conflict
        self.max_lag = float(max_lag)   # realtime: how far behind the wall clock [s]
        self.max_late = float(max_late)  # realtime: largest share of late steps
        self.lag = 0.0                  # realtime: the largest lag seen [s]
        self.lag_step = None            # realtime: the step it was seen at
        self.behind = False             # realtime: stopped for falling behind
        self.inputs = {ROAD: InputStatistics(self.dt), COMMAND: InputStatistics(self.dt)}
        self.rate_window = (now, 0)

    # Inputs ---------------------------------------------------------------------------

    def reject(self, topic, error, now=None):
        """Count an input of ``topic`` dropped for ``error`` (an :class:`InputError`)."""
        self.rejected[topic] += 1
        reason = getattr(error, 'reason', None) or 'invalid'
        reasons = self.rejected_reasons[topic]
        reasons[reason] = reasons.get(reason, 0) + 1
        self.log.warning(f'dropped a {topic} message: {error}', throttle=5.0)

    def _take(self, topic, stamp, clock_ns):
        # The stamp window: lockstep against the step (the road's look-ahead and the
        # pipelined sensor sets may be ahead), realtime against the clock.
        try:
            if self.lockstep:
                self.window.check(stamp, self.step_stamp, who="the plant's step")
            else:
                self.window.check(stamp, clock_ns, clock_ns, who='the plant')
        except InputError as error:
            self.reject(topic, error)
            return False
        self.inputs[topic].add(None if self.lockstep else (clock_ns - stamp) * 1e-9)
        return True

    def road(self, stamp, heights, rates, now, clock_ns=None):
        """Take a checked road sample: in lockstep, the one of this step starts the step."""
        if not self._take(ROAD, stamp, clock_ns):
            return
        if not self.lockstep:
            self.latest_road = (heights, rates)
            return
        if stamp < self.step_stamp or (stamp == self.step_stamp and self.sensed) \
                or self.phase in (Phase.STARTING, Phase.FINISHED):
            self.other_steps[ROAD] += 1     # a resent or early answer
            return
        self.roads[stamp] = (heights, rates)
        if self.phase is Phase.ROAD:
            self.advance(now)

    def command(self, stamp, force, now, clock_ns=None):
        """Take a checked actuator command: in lockstep, the one of this step ends the step."""
        if not self._take(COMMAND, stamp, clock_ns):
            return
        if not self.lockstep:
            if (clock_ns - stamp) * 1e-9 > self.command_timeout:
                # computed from a measurement older than command_timeout: for a road that
                # has moved on since, so not applied (an overloaded loop goes passive
                # instead of pushing at the wrong time)
                self.late_commands += 1
                return
            self.latest_command = (force, now)
            self._commands_back(now)
            return
        # Any valid command shows the controller is back: the next step waits for its
        # command again (in fallback a step goes on with zero force at its road sample).
        self._commands_back(now)
        index = int(round(stamp * self.rate_hz / 1e9))
        if step_time_ns(index, self.rate_hz) != stamp or index in self.commands \
                or index < self.step - self.actuator_steps or self.phase is Phase.FINISHED:
            self.other_steps[COMMAND] += 1  # resent, late or not a step
            return
        self.commands[index] = force
        if self.phase is Phase.COMMAND and index == self.waiting_for:
            self.advance(now)

    def recorder_progress(self, stamp, now):
        """Lockstep: a recorder's newest suspension/state written; a held step goes on."""
        self.recorder_heard = self.recorder_heard or now
        if stamp > self.recorder_written:
            self.recorder_written = stamp
            self.recorder_progressed = now
            if self.recorder_gave_up:
                self.log.info('the recorder writes again: waiting for it again')
                self.recorder_gave_up = False
        if self.phase is Phase.RECORDER:
            self.advance(now)

    def _commands_back(self, now):
        self.last_command_at = now
        if self.fallback:
            self.log.info('actuator commands are back')
            self.fallback = False

    # Start-up -------------------------------------------------------------------------

    def missing_peers(self, now):
        """Return what the plant still waits for before its first step (texts)."""
        graph, missing = self.graph, []
        if self.road_pending:
            missing.append("road_profile's parameters (the configured road)")
        if graph.publisher_count(ROAD) == 0:
            missing.append('a road/profile publisher')
        if graph.publisher_count(COMMAND) == 0:
            missing.append('an actuator/command publisher')
        if self.lockstep and graph.subscriber_count('/clock') == 0:
            missing.append('a /clock subscriber')
        if self.lockstep and self.recorder_heard is None and \
                now - self.created < RECORDER_START_TIMEOUT and \
                (self.wait_for_recorder or graph.publisher_count(PROGRESS) > 0):
            missing.append('the recorder to match the topics it records (recorder/progress)')
        missing += [f'a {topic} subscriber' for topic in WAITED_SENSOR_TOPICS
                    if graph.subscriber_count(topic) == 0]
        return missing

    def try_start(self, now):
        """Return whether the run starts now (its peers matched and discovery settled)."""
        if self.missing_peers(now):
            self.peers_since = None
            return False
        # Peers matched: a moment more for the rest of the graph to be discovered (a
        # recorder, whose recorder/progress makes the first lockstep step wait for it; in
        # realtime, the other ends of the plant's endpoints and the loop's own between the
        # estimator and the controller: started at once, the first command of the four
        # processes at the realtime policy came 79-216 steps late, past command_timeout).
        self.peers_since = self.peers_since if self.peers_since is not None else now
        if now - self.peers_since < DISCOVERY_SETTLE:
            return False
        self.started_at = now
        if self.lockstep and self.wait_for_recorder and self.recorder_heard is None:
            self.log.warning(
                f'no recorder/progress report within {RECORDER_START_TIMEOUT:g} s: running '
                'without waiting for the recorder (its bag may miss the start)')
        self.log.info('graph connected: running')
        self.last_waiting_log = -float('inf')     # the first stall is logged at once
        self.rate_window = (now, 0)
        return True

    # Lockstep -------------------------------------------------------------------------

    def tick(self, now):
        """Lockstep watchdog: start when connected; resend unanswered messages; time out."""
        self.check_publishers()
        if self.phase is Phase.STARTING:
            if self.try_start(now):
                self._begin(now)
            else:
                self._log_waiting(now, 'waiting for ' + (
                    ', '.join(self.missing_peers(now)) or 'discovery to settle'))
            return
        stall = self.stall(now)
        if stall:
            self._log_waiting(now, stall)
        if self.phase is Phase.RECORDER:
            # Held: go on once the recorder is gone, or when its bag has not grown for
            # RECORDER_TIMEOUT (a recorder without suspension/state, or stopped); a report
            # that the bag grew again makes the plant wait for it again.
            progressed = max(self.recorder_progressed or 0.0, self.phase_since)
            if self.graph.publisher_count(PROGRESS) == 0:
                self.advance(now)
            elif now - progressed > RECORDER_TIMEOUT:
                self.log.warning(
                    f'the recorder wrote no suspension/state for {RECORDER_TIMEOUT:g} s: '
                    'going on without waiting for it (its bag may miss messages)')
                self.recorder_gave_up = True
                self.advance(now)
            return
        if self.phase is Phase.ROAD and now - self.last_resend > RESEND_PERIOD:
            self.outbox.clock(self.step_stamp)
            self.resends += 1
            self.last_resend = now
        elif self.phase is Phase.COMMAND:
            if now - self.phase_since > self.command_timeout:
                if not self.fallback:
                    self.log.error(
                        f'no actuator/command for step {self.waiting_for} within '
                        f'{self.command_timeout:g} s: zero force until commands return')
                    self.fallback = True
                    self.fallbacks += 1
                    self._report_now()
                self.commands[self.waiting_for] = None      # stale: zero force
                self.advance(now)
            elif now - self.last_resend > RESEND_PERIOD:
                # the sensor set the missing command answers, sent again
                sample = self.sensor_sets.get(self.waiting_for)
                if sample is not None:
                    self.outbox.sensors(step_time_ns(self.waiting_for, self.rate_hz), sample,
                                        resend=True)
                self.resends += 1
                self.last_resend = now

    def _begin(self, now):
        # Start the run: /clock = t[0]. With a sensor delay the first sensor sets are the
        # delay line's (a car at rest): the first goes out now, the others once its command
        # is back.
        self.step_stamp = step_time_ns(self.step, self.rate_hz)
        self.outbox.clock(self.step_stamp)
        if self.sensor_steps > 0:
            self._send_sensors(0, AT_REST.copy())
        self.advance(now)

    def advance(self, now):
        """
        Lockstep: run every step whose inputs are in, then send what was deferred.

        Step k needs its road sample (to sense, then to integrate) and the command of step
        ``k - actuator_steps``. Until the command of step 0 has come back nothing else is
        sent (no message of the start is lost to discovery while later ones pass it).

        """
        try:
            self._advance_steps(now)
        finally:
            self._send_deferred()

    def _send_deferred(self):
        deferred, self.deferred = self.deferred, []
        for send, argument in deferred:
            send(*argument)

    def _advance_steps(self, now):
        while self.phase is not Phase.FINISHED:
            k = self.step
            if not self.connected and (self.sensed or self.sensor_steps > 0):
                if 0 not in self.commands:
                    self._wait(Phase.COMMAND, now, 0)
                    return
                self.connected = True
                for index in range(1, min(self.sensor_steps, self.steps)):
                    self._send_sensors(index, AT_REST.copy())
            if not self.sensed and self._recorder_behind():
                self.recorder_holds += self.phase is not Phase.RECORDER
                self._wait(Phase.RECORDER, now)
                return
            if not self.sensed:
                road = self.roads.get(self.step_stamp)
                following = None
                if road is not None and self.road_linear and self.road_table is None \
                        and k + 1 < self.steps:
                    following = self.roads.get(step_time_ns(k + 1, self.rate_hz))
                    if following is None:
                        self._wait(Phase.ROAD, now)
                        return
                if road is None:
                    self._wait(Phase.ROAD, now)
                    return
                del self.roads[self.step_stamp]
                sample = self._sense(k, road, following)
                if k + self.sensor_steps < self.steps:
                    self._send_sensors(k + self.sensor_steps, sample)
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
                self._wait(Phase.COMMAND, now, needed)
                return
            self.sensor_sets.pop(needed, None)
            stale = command is None
            self.timeout_steps += stale
            self._finish_step(np.zeros(2) if stale else command, stale, now)
            self.sensed = False
            if self.phase is not Phase.FINISHED:
                self.phase = Phase.STEPPING
                self.step_stamp = step_time_ns(self.step, self.rate_hz)
                self.deferred.append((self.outbox.clock, (self.step_stamp,)))

    def _wait(self, phase, now, command=None):
        if self.phase is not phase or self.waiting_for != command:
            self.phase, self.waiting_for = phase, command
            self.phase_since = self.last_resend = now

    def _send_sensors(self, index, sample):
        self.outbox.sensors(step_time_ns(index, self.rate_hz), sample)
        self.sensor_sets[index] = sample

    def _recorder_behind(self):
        # Only with a recorder reporting its progress (bringup --record): hold while it is
        # more than RECORDER_LAG_STEPS behind this step.
        if self.recorder_gave_up or self.recorder_written >= \
                self.step_stamp - RECORDER_LAG_STEPS * 1e9 / self.rate_hz:
            return False
        return self.graph.publisher_count(PROGRESS) > 0

    def stall(self, now):
        """Return what a stalled lockstep step waits for, or '' (not stalled)."""
        if not self.lockstep or self.phase not in (Phase.ROAD, Phase.RECORDER) or \
                now - self.phase_since < STALL_AFTER:
            return ''
        if self.phase is Phase.RECORDER:
            return (f'waiting for the recorder (its bag at '
                    f'{max(self.recorder_written, 0) * 1e-9:.3f} s) before step {self.step} '
                    f'({self.step_stamp * 1e-9:.3f} s) for {now - self.phase_since:.1f} s')
        if self.step_stamp in self.roads:       # road_model linear: the next one
            return (f'waiting for road/profile of step {self.step + 1} (the road is linear '
                    f'between samples) for {now - self.phase_since:.1f} s')
        return (f'waiting for road/profile of step {self.step} '
                f'({self.step_stamp * 1e-9:.3f} s) for {now - self.phase_since:.1f} s')

    def _log_waiting(self, now, text):
        if now - self.last_waiting_log >= WAITING_LOG_PERIOD:
            self.last_waiting_log = now
            self.log.warning(text)

    def check_publishers(self):
        """Give the guard the publisher counts now (the node's DDS events give it more)."""
        for topic in (ROAD, COMMAND):
            self.guard.poll(topic, self.graph.publisher_count(topic))

    def _foreign(self):
        # A foreign publisher matched on an input: said at once (the guard logged it).
        self._report_now()

    def _report_now(self):
        report = getattr(self.graph, 'report', None)
        if report is not None:
            report()

    def untrusted(self):
        """
        Return why the run's result is not the scenario's (texts; empty: it is).

        Foreign publishers on an input (either mode); in lockstep, steps that went on with
        zero force for want of their command; in realtime, no command in the whole run, or
        a plant that fell more than ``realtime_max_lag`` behind the wall clock, or more than
        ``max_late`` of the steps late (started more than a period after their deadline). A
        realtime fallback to zero force is what a car does and is reported, not a reason.

        """
        reasons = []
        for topic in self.guard.foreign_topics():
            entry = self.guard.inputs[topic]
            reasons.append(f'{entry.foreign} foreign publisher(s) on {topic} '
                           f'({", ".join(entry.names) or "gone"})')
        if self.lockstep and self.stale_steps:
            reasons.append(f'{self.stale_steps} steps with zero force: no actuator/command '
                           f'within command_timeout {self.command_timeout:g} s')
        if not self.lockstep and self.latest_command is None and self.step > 0:
            reasons.append('no actuator/command in the whole run (a controller on '
                           'use_sim_time without /clock? a controller not running?)')
        if not self.lockstep and self.step and self.late_steps > self.max_late * self.step:
            reasons.append(
                f'{self.late_steps} of {self.step} steps '
                f'({100.0 * self.late_steps / self.step:.1f} %) started more than a period '
                f'late (realtime_max_late {self.max_late:g}): this machine did not keep '
                f'{self.rate_hz:g} Hz, and a late step drives on with the newest road sample '
                '(lockstep runs at any speed)')
        if self.behind:
            reasons.append(f'stopped {self.lag:.3f} s behind the wall clock at step '
                           f'{self.step} of {self.steps}')
        return reasons

    # Realtime -------------------------------------------------------------------------

    def start_realtime(self, now):
        """Realtime: start stepping if the peers are matched; return whether it runs."""
        if self.phase is Phase.STARTING and self.try_start(now):
            self.phase = Phase.RUNNING
        return self.phase is not Phase.STARTING

    def set_road_table(self, table):
        """Take the configured road (a RoadInput, or None to hold the samples)."""
        self.road_table = table
        self.road_pending = False

    def _sense(self, k, road, following=None):
        table = self.road_table
        if table is None:
            if following is None:
                return self.core.sense(*road)
            plant = self.core.plant
            coefficients = linear_hold(plant, road[0], following[0])
            return self.core.sense(road[0], road[1], hold_forcing(plant, coefficients),
                                   [(0.0, self.dt, coefficients, np.zeros(2))])
        heights, _ = road
        expected = table.height[k]
        # plain floats: numpy's overhead on the two axles' values cost more than the check
        if any(abs(float(height) - float(configured)) > ROAD_CHECK_TOLERANCE
               for height, configured in zip(heights, expected)):
            if not self.road_mismatches:
                self.log.warning(
                    f'road/profile gives {np.asarray(heights)[0]:.9g} m under the front axle '
                    f'at step {k}, the configured road {expected[0]:.9g} m: the plant '
                    'follows the configured road (another road source? set road_model '
                    'samples)')
            self.road_mismatches += 1
        return self.core.sense(table.height[k], table.rate[k], table.forcing[k],
                               table.step_pieces(k, self.dt))

    def deadline(self):
        """Realtime: return the wall time step :attr:`step` is due at."""
        return self.started_at + self.step * self.dt

    def realtime_step(self, now, clock_ns):
        """Realtime: run one step at wall time ``now``, stamped with the clock ``clock_ns``."""
        if now - self.deadline() > self.dt:
            self.late_steps += 1
        self.step_stamp = clock_ns
        self.outbox.sensors(clock_ns, self.core.sense(*self.latest_road))
        command, stale = np.zeros(2), True
        if self.latest_command is not None:
            force, received = self.latest_command
            if now - received <= self.command_timeout:
                command, stale = force, False
        if stale and (self.latest_command is not None
                      or now - self.started_at > self.command_timeout):
            self.timeout_steps += 1     # (a step passive for a conflict had a fresh one)
        if not stale and COMMAND in self.guard.conflicting():
            # Two live publishers of commands: which is the controller's cannot be told,
            # so neither is applied (passive, the safe state) while both are there.
            command, stale = np.zeros(2), True
            self.conflict_steps += 1
        elif stale and self.latest_command is not None and not self.fallback:
            self.log.error(
                f'no new actuator/command for {self.command_timeout:g} s: zero force')
            self.fallback = True
            self.fallbacks += 1
            self._report_now()
        if not stale and self.first_command_step is None:
            self.first_command_step = self.step
        self._finish_step(command, stale, now)
        lag = now - self.deadline()
        if lag > self.lag:              # the step just run (0-based, as first_command_step)
            self.lag, self.lag_step = lag, self.step - 1
        if lag > self.max_lag and self.phase is not Phase.FINISHED:
            self.behind = True
            self.log.error(
                f'{lag:.3f} s behind the wall clock at step {self.step} (realtime_max_lag '
                f'{self.max_lag:g} s): this machine cannot run the graph at '
                f'{self.rate_hz:g} Hz in real time; stopping (lockstep mode runs at any '
                'speed)')
            self.phase = Phase.FINISHED
            self.finished_at = now
            self.outbox.finished_run()

    # Both modes -----------------------------------------------------------------------

    def _finish_step(self, command, stale, now):
        state = self.core.state
        applied = self.core.actuate(command)
        step = (self.step_stamp, state, self.core.previous, self.core.truth, applied)
        if self.lockstep:
            self.deferred.append((self.outbox.step, step))
        else:
            self.outbox.step(*step)
        self.stale_steps += stale
        self.step += 1
        if self.step >= self.steps:
            self.phase = Phase.FINISHED
            self._send_deferred()
            self.finished_at = now
            self.outbox.finished_run()

    def summary(self, now):
        """Return the end-of-run log line: steps, wall time, real-time factor, counts."""
        end = self.finished_at if self.finished_at is not None else now
        elapsed = end - (self.started_at if self.started_at is not None else end)
        first = 'none' if self.first_command_step is None else self.first_command_step
        return (f'scenario finished: {self.step} steps in {elapsed:.3f} s wall time '
                f'(real-time factor {self.step * self.dt / max(elapsed, 1e-9):.3f}), '
                f'{self.stale_steps} without a command, {self.late_steps} late, '
                f'{self.resends} resends'
                + ('' if self.lockstep else
                   f', largest lag {self.lag * 1e3:.1f} ms, the first command at step '
                   f'{first}, {self.timeout_steps} steps without a command for longer '
                   'than command_timeout'
                   + ('' if self.lag_step is None else
                      f', the largest lag at step {self.lag_step}')))

    def status(self, now, clock_mode):
        """
        Return the plant's health ``(level, message, values)`` for ``/diagnostics``.

        Rates and latencies are over the window since the previous call (wall time
        ``now``); ``clock_mode`` is reported as given.

        """
        start, start_step = self.rate_window
        elapsed = now - start
        rate = (self.step - start_step) / elapsed if elapsed > 0 else 0.0
        self.rate_window = (now, self.step)
        self.check_publishers()
        level, message = OK, self.phase.value
        stall = self.stall(now)
        trouble = self.guard.trouble()
        if self.phase is Phase.STARTING:
            level, message = WARN, 'waiting for ' + ', '.join(
                self.missing_peers(now) or ['the first step'])
        elif self.fallback:
            level, message = ERROR, (
                f'actuator/command stale for {now - self.last_command_at:.2f} s: zero '
                'actuator force (passive)')
        elif stall:     # held for a slow recorder: a warning; a missing road: an error
            level = WARN if self.phase is Phase.RECORDER else ERROR
            message = stall
        elif trouble:
            # a conflict now, or in lockstep a run that took foreign inputs: an error; a
            # realtime stranger that has left: a warning (the run's end says it)
            level = ERROR if self.lockstep or self.guard.conflicting() else WARN
            message = trouble + (': commands not applied (zero force)' if not self.lockstep
                                 and COMMAND in self.guard.conflicting() else '')
        elif any(self.rejected.values()):
            level, message = WARN, f'{self.phase.value}, messages dropped'
        elif self.road_mismatches:
            level, message = WARN, 'road/profile differs from the configured road'
        elif self.behind:
            level, message = ERROR, f'stopped: {self.lag:.3f} s behind the wall clock'
        elif not self.lockstep and self.phase is Phase.RUNNING and rate < 0.9 * self.rate_hz:
            level, message = ERROR, (
                f'running below rate_hz ({rate:.0f} of {self.rate_hz:g} Hz), '
                f'{max(now - self.deadline(), 0.0):.3f} s '
                'behind the wall clock')
        values = {
            'clock_mode': clock_mode,
            'step': self.step,
            'steps': self.steps,
            'simulated time [s]': self.step * self.dt,
            'rate_hz [Hz]': self.rate_hz,
            'step rate [Hz]': rate,
            'real-time factor': rate / self.rate_hz,
            'deadline misses (late steps)': self.late_steps,
            'steps without a command': self.stale_steps,
            'steps without a command for longer than command_timeout': self.timeout_steps,
            'fallbacks to zero force': self.fallbacks,
            'commands older than command_timeout': self.late_commands,
            'resends': self.resends,
            'road samples unlike the configured road': self.road_mismatches,
        }
        if self.lockstep:
            values['steps held for the recorder'] = self.recorder_holds
            values['recorder written up to [s]'] = max(self.recorder_written, 0) * 1e-9
        for topic in (ROAD, COMMAND):
            window = self.inputs[topic].window(now)
            values[f'{topic} rate [Hz]'] = window['rate [Hz]']
            if not self.lockstep:
                values[f'{topic} latency mean [ms]'] = window['latency mean [ms]']
                values[f'{topic} latency max [ms]'] = window['latency max [ms]']
                values[f'{topic} deadline misses'] = self.inputs[topic].deadline_misses
            values[f'{topic} dropped'] = self.rejected[topic]
            for reason, count in sorted(self.rejected_reasons[topic].items()):
                values[f'{topic} dropped {reason}'] = count
            if self.lockstep:
                values[f'{topic} for other steps'] = self.other_steps[topic]
        values.update(self.guard.values())
        if not self.lockstep:
            values['steps at zero force for a command conflict'] = self.conflict_steps
            values['largest lag behind the wall clock [s]'] = self.lag
            if self.lag_step is not None:
                values['step of the largest lag'] = self.lag_step
        values.update(limit_values(self.core.limit_counts()))
        return level, message, values


def limit_values(counts):
    """Return ``PlantCore.limit_counts()`` as flat /diagnostics values."""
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
