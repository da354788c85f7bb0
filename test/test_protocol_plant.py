# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The plant's step protocol as a state machine, without rclpy: each transition and its sends.

A :class:`~active_suspension.protocol.plant.PlantProtocol` is driven by hand with plain
values (stamps, arrays, wall times); its outbox and graph are recorders, so every test says
exactly what the plant sends and when.

"""

from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.model.plant import PlantConfig, VehiclePlant
from active_suspension.protocol import plant as protocol
from active_suspension.protocol.plant import Phase, PlantProtocol
from active_suspension.protocol.stamps import InputError, StampWindow, step_time_ns
from active_suspension.protocol.status import ERROR, OK, WARN
from active_suspension.sim.closed_loop import LoopConfig, PlantCore
import numpy as np
import pytest

MS = 1_000_000      # one step at 1 kHz [ns]


class Graph:
    """Matched publishers and subscribers, as a test sets them."""

    def __init__(self, **counts):
        self.counts = {'road/profile': 1, 'actuator/command': 1, '/clock': 1,
                       'recorder/progress': 0, 'sensors/imu': 1, 'sensors/suspension': 1,
                       'sensors/road_force': 1}
        self.counts.update(counts)

    def publisher_count(self, topic):
        return self.counts[topic]

    def subscriber_count(self, topic):
        return self.counts[topic]


class Outbox:
    """What the plant sends, in order: ('clock', stamp), ('sensors', stamp), ('step', ...)."""

    def __init__(self):
        self.sent = []
        self.done = False

    def clock(self, stamp):
        self.sent.append(('clock', stamp))

    def sensors(self, stamp, sample, resend=False):
        self.sent.append(('resend' if resend else 'sensors', stamp))

    def step(self, stamp, state, previous, truth, applied):
        self.sent.append(('step', stamp))

    def finished_run(self):
        self.done = True

    def take(self):
        sent, self.sent = self.sent, []
        return sent


class Log:
    def __init__(self):
        self.lines = []

    def info(self, text):
        self.lines.append(text)

    def warning(self, text, throttle=None):
        self.lines.append(text)

    def error(self, text):
        self.lines.append(text)


def make_plant(steps=5, sensor_steps=0, actuator_steps=0, command_timeout=1.0,
               lockstep=True, graph=None, wait_for_recorder=False):
    params = PLANT_PARAMS.validate({})
    vehicle = VehiclePlant(PlantConfig.from_params(params))
    core = PlantCore(vehicle, LoopConfig())
    outbox, log = Outbox(), Log()
    plant = PlantProtocol(core, steps, 1000.0, lockstep, sensor_steps, actuator_steps,
                          command_timeout, StampWindow(0.1, 1.0), graph or Graph(), outbox,
                          log, wait_for_recorder=wait_for_recorder, now=0.0)
    return plant, outbox, log


ROAD = (np.zeros(2), np.zeros(2))


def start(plant, now=0.0):
    """Tick through the discovery settle time; return the time the run started."""
    plant.tick(now)
    settled = now + protocol.DISCOVERY_SETTLE
    plant.tick(settled)
    assert plant.phase is not Phase.STARTING
    return settled


def test_waits_for_every_peer_and_names_what_is_missing():
    graph = Graph(**{'actuator/command': 0, '/clock': 0})
    plant, outbox, log = make_plant(graph=graph)
    plant.tick(0.0)
    assert plant.phase is Phase.STARTING and outbox.take() == []
    assert plant.missing_peers(0.0) == ['an actuator/command publisher', 'a /clock subscriber']
    level, message, _ = plant.status(0.0, 'lockstep')
    assert level == WARN and 'an actuator/command publisher' in message
    graph.counts.update({'actuator/command': 1, '/clock': 1})
    plant.tick(1.0)     # matched: the discovery settle time starts
    assert plant.phase is Phase.STARTING
    plant.tick(1.0 + protocol.DISCOVERY_SETTLE)
    assert plant.phase is Phase.ROAD and outbox.take() == [('clock', 0)]


def test_one_step_road_sensors_command_then_the_next_clock():
    plant, outbox, _ = make_plant()
    now = start(plant)
    outbox.take()
    plant.road(0, *ROAD, now)
    assert plant.phase is Phase.COMMAND and plant.waiting_for == 0
    assert outbox.take() == [('sensors', 0)]
    # the next step's road is already in (look-ahead): its sensors go before the finished
    # step's state and the next /clock, which no step waits for
    plant.road(MS, *ROAD, now)
    plant.command(0, np.zeros(2), now)
    assert outbox.take() == [('sensors', MS), ('step', 0), ('clock', MS)]
    assert plant.phase is Phase.COMMAND and plant.step == 1


def test_a_sensor_delay_sends_the_delay_lines_zeros_first_and_waits_for_the_first_command():
    plant, outbox, _ = make_plant(sensor_steps=2)
    now = start(plant)
    assert outbox.take() == [('clock', 0), ('sensors', 0)]
    assert plant.phase is Phase.COMMAND and plant.waiting_for == 0
    plant.road(0, *ROAD, now)
    assert outbox.take() == []       # nothing more before the first command is back
    plant.command(0, np.zeros(2), now)
    assert outbox.take() == [('sensors', MS), ('sensors', 2 * MS), ('step', 0), ('clock', MS)]


def test_resends_the_tick_and_then_the_sensors_of_an_unanswered_step():
    plant, outbox, _ = make_plant()
    now = start(plant)
    outbox.take()
    plant.tick(now + protocol.RESEND_PERIOD / 2)
    assert outbox.take() == []
    plant.tick(now + protocol.RESEND_PERIOD * 1.01)
    assert outbox.take() == [('clock', 0)] and plant.resends == 1
    plant.road(0, *ROAD, now + 0.2)
    outbox.take()
    plant.tick(0.2 + now + protocol.RESEND_PERIOD * 1.01)
    assert outbox.take() == [('resend', 0)] and plant.resends == 2


def test_a_missing_command_times_out_to_zero_force_until_commands_return():
    plant, outbox, log = make_plant(command_timeout=0.3)
    now = start(plant)
    plant.road(0, *ROAD, now)
    plant.tick(now + 0.31)
    assert plant.fallback and plant.stale_steps == 1 and plant.step == 1
    assert 'no actuator/command for step 0 within 0.3 s' in log.lines[-1]
    level, message, _ = plant.status(now + 0.31, 'lockstep')
    assert level == ERROR and 'zero actuator force (passive)' in message
    # in fallback a step goes on at its road sample, without waiting for its command
    plant.road(MS, *ROAD, now + 0.32)
    assert plant.step == 2 and plant.stale_steps == 2
    # a command shows the controller is back: the next step waits for its command again
    plant.command(MS, np.ones(2), now + 0.33)
    assert not plant.fallback and log.lines[-1] == 'actuator commands are back'
    plant.road(2 * MS, *ROAD, now + 0.34)
    assert plant.phase is Phase.COMMAND and plant.waiting_for == 2
    plant.command(2 * MS, np.ones(2), now + 0.35)
    assert plant.step == 3 and plant.stale_steps == 2


def test_other_steps_and_stamps_out_of_the_window_are_counted_not_used():
    plant, outbox, _ = make_plant()
    now = start(plant)
    plant.road(0, *ROAD, now)
    plant.command(500_000, np.zeros(2), now)        # not a step time
    plant.road(0, *ROAD, now)                       # the step's sample again
    assert plant.other_steps == {'road/profile': 1, 'actuator/command': 1}
    plant.road(step_time_ns(101, 1000.0), *ROAD, now)     # beyond the look-ahead window
    assert plant.rejected_reasons['road/profile'] == {'stamp': 1}
    plant.reject('actuator/command', InputError('bad', 'non-finite'))
    level, message, values = plant.status(now, 'lockstep')
    assert level == WARN and values['actuator/command dropped non-finite'] == 1
    assert plant.step == 0


def test_holds_a_step_for_a_recorder_behind_and_goes_on_without_it_after_a_timeout():
    graph = Graph(**{'recorder/progress': 1})
    plant, outbox, log = make_plant(steps=protocol.RECORDER_LAG_STEPS + 5, graph=graph)
    plant.tick(0.0)
    assert 'the recorder to match the topics it records (recorder/progress)' in \
        plant.missing_peers(0.0)
    plant.recorder_progress(0, 0.1)
    now = start(plant, 0.1)
    for k in range(protocol.RECORDER_LAG_STEPS + 2):
        plant.road(step_time_ns(k, 1000.0), *ROAD, now)
        plant.command(step_time_ns(k, 1000.0), np.zeros(2), now)
    assert plant.phase is Phase.RECORDER and plant.recorder_holds == 1
    plant.recorder_progress(0, now + 1.0)       # a report, but the bag did not grow
    assert plant.phase is Phase.RECORDER
    level, message, _ = plant.status(now + 2.0, 'lockstep')
    assert level == WARN and message.startswith('waiting for the recorder')
    plant.tick(now + 1.0 + protocol.RECORDER_TIMEOUT + 0.01)
    assert plant.phase is Phase.ROAD and plant.recorder_gave_up and plant.step == 1002
    assert 'going on without waiting for it' in log.lines[-1]
    # a recorder that writes again is waited for again
    plant.recorder_progress(step_time_ns(1, 1000.0), now + 7.0)
    assert not plant.recorder_gave_up


def test_a_stalled_road_is_an_error_naming_the_step():
    plant, outbox, log = make_plant()
    now = start(plant)
    assert plant.stall(now + 0.5) == ''
    stall = plant.stall(now + protocol.STALL_AFTER + 0.1)
    assert stall.startswith('waiting for road/profile of step 0 (0.000 s) for 1.1 s')
    level, message, _ = plant.status(now + protocol.STALL_AFTER + 0.1, 'lockstep')
    assert level == ERROR and message == stall


def test_the_run_ends_after_its_steps_and_reports_it():
    plant, outbox, _ = make_plant(steps=3)
    now = start(plant)
    for k in range(3):
        plant.road(k * MS, *ROAD, now)
        plant.command(k * MS, np.zeros(2), now)
    assert plant.phase is Phase.FINISHED and outbox.done
    assert [kind for kind, _ in outbox.sent].count('step') == 3
    # the wall time of the run ends with its last step (not when the summary is written)
    assert plant.summary(now + 1.0).startswith('scenario finished: 3 steps in 0.000 s')
    level, message, _ = plant.status(now + 1.0, 'lockstep')
    assert level == OK and message == 'finished'


def started(plant, now=0.0):
    """Start a realtime plant at ``now``, its peers matched DISCOVERY_SETTLE before."""
    assert not plant.start_realtime(now - protocol.DISCOVERY_SETTLE)
    return plant.start_realtime(now)


def test_realtime_steps_with_the_newest_inputs_and_goes_passive_on_stale_commands():
    plant, outbox, log = make_plant(lockstep=False, command_timeout=0.05, steps=100)
    # its peers matched at -DISCOVERY_SETTLE: it waits for the rest of discovery, then runs
    assert not plant.start_realtime(-protocol.DISCOVERY_SETTLE)
    assert plant.phase is Phase.STARTING
    assert not plant.start_realtime(-0.001) and plant.phase is Phase.STARTING
    assert plant.start_realtime(0.0) and plant.phase is Phase.RUNNING and plant.started_at == 0
    clock = 10 ** 9
    plant.command(clock, np.array([5.0, 5.0]), 0.0, clock)
    plant.realtime_step(0.0, clock)
    assert plant.stale_steps == 0 and outbox.take() == [('sensors', clock), ('step', clock)]
    plant.realtime_step(0.06, clock + 60 * MS)      # the command is older than the timeout
    assert plant.fallback and plant.stale_steps == 1
    assert plant.late_steps == 1                    # 59 ms after its deadline
    # a command computed from a measurement older than command_timeout is not applied
    plant.command(clock, np.ones(2), 0.07, clock + 70 * MS)
    assert plant.late_commands == 1 and plant.fallback
    # realtime stamps are held to input_max_ahead / input_max_age of the clock
    plant.road(clock + 200 * MS, *ROAD, 0.07, clock + 70 * MS)
    plant.road(clock - 2000 * MS, *ROAD, 0.07, clock + 70 * MS)
    assert plant.rejected_reasons['road/profile'] == {'stamp': 2}


def test_realtime_steps_before_the_first_command_are_told_from_commands_timed_out():
    # issue 16's "no step without a fresh command for longer than command_timeout": the
    # steps of the start, before the first command and within command_timeout of the first
    # step, are without a command but not timed out; a gap past the timeout is
    plant, _, _ = make_plant(lockstep=False, command_timeout=0.05, steps=200)
    assert started(plant)
    clock = 10 ** 9
    for k in range(3):                              # no command yet: the start
        plant.realtime_step(k * 1e-3, clock + k * MS)
    plant.command(clock, np.array([5.0, 5.0]), 3e-3, clock + 3 * MS)
    for k in range(3, 60):                          # fresh until 53 ms, then timed out
        plant.realtime_step(k * 1e-3, clock + k * MS)
    assert plant.first_command_step == 3 and plant.stale_steps == 3 + 6
    assert plant.timeout_steps == 6
    values = plant.status(60e-3, 'realtime')[2]
    assert values['steps without a command for longer than command_timeout'] == 6
    assert plant.summary(60e-3).endswith(
        'the first command at step 3, 6 steps without a command for longer than '
        'command_timeout')
    # with no command at all, the steps past command_timeout of the start are timed out
    plant, _, _ = make_plant(lockstep=False, command_timeout=0.05, steps=200)
    assert started(plant)
    for k in range(60):
        plant.realtime_step(k * 1e-3, clock + k * MS)
    assert plant.stale_steps == 60 and plant.timeout_steps == 60 - 51
    assert plant.first_command_step is None and 'the first command at step none' in \
        plant.summary(60e-3)


def test_a_realtime_run_with_more_late_steps_than_realtime_max_late_is_untrusted():
    plant, _, _ = make_plant(lockstep=False, steps=100)
    plant.max_late = PLANT_PARAMS.validate({})['realtime_max_late']      # the default, 1 %
    assert plant.max_late == 0.01
    assert started(plant)
    clock = 10 ** 9
    plant.command(clock, np.ones(2), 0.0, clock)
    for k in range(100):
        # on time, but for steps 10 and 50: each started 1.5 periods after its deadline
        late = 1.5e-3 if k in (10, 50) else 0.0
        plant.realtime_step(k * 1e-3 + late, clock + k * MS)
        plant.command(clock + k * MS, np.ones(2), k * 1e-3 + late, clock + k * MS)
    assert plant.phase is Phase.FINISHED and plant.late_steps == 2
    # the largest lag, and when (the lag: how far a step started behind its period)
    assert plant.lag == pytest.approx(0.5e-3) and plant.lag_step == 10
    assert plant.summary(0.1).endswith('largest lag 0.5 ms, the first command at step 0, 0 '
                                       'steps without a command for longer than '
                                       'command_timeout, the largest lag at step 10')
    assert plant.status(0.1, 'realtime')[2]['step of the largest lag'] == 10
    reasons = plant.untrusted()
    assert len(reasons) == 1 and reasons[0].startswith(
        '2 of 100 steps (2.0 %) started more than a period late (realtime_max_late 0.01)')
    plant.max_late = 0.02       # two late steps in a hundred: a result again
    assert plant.untrusted() == []


class ReportingGraph(Graph):
    """A graph that counts the plant's out-of-period status reports."""

    def __init__(self, **counts):
        super().__init__(**counts)
        self.reports = 0

    def report(self):
        self.reports += 1


def test_a_lockstep_fallback_is_reported_at_once_and_makes_the_run_untrusted():
    graph = ReportingGraph()
    plant, _, log = make_plant(command_timeout=0.3, steps=2, graph=graph)
    now = start(plant)
    plant.road(0, *ROAD, now)
    plant.tick(now + 0.31)
    # the status goes out when the fallback happens, not at the next period
    assert graph.reports == 1 and plant.fallback
    plant.command(MS, np.ones(2), now + 0.32)
    plant.road(MS, *ROAD, now + 0.33)
    plant.command(MS, np.ones(2), now + 0.33)
    assert plant.phase is Phase.FINISHED
    assert plant.untrusted() == [
        '1 steps with zero force: no actuator/command within command_timeout 0.3 s']


def test_a_clean_lockstep_run_is_trusted():
    plant, _, _ = make_plant(steps=2)
    now = start(plant)
    for k in range(2):
        plant.road(k * MS, *ROAD, now)
        plant.command(k * MS, np.zeros(2), now)
    assert plant.phase is Phase.FINISHED and plant.untrusted() == []


def test_a_second_road_publisher_is_foreign_reported_at_once_and_untrusted():
    graph = ReportingGraph()
    plant, _, log = make_plant(steps=3, graph=graph)
    now = start(plant)
    plant.road(0, *ROAD, now)
    plant.command(0, np.zeros(2), now)
    graph.counts['road/profile'] = 2     # a stranger joins
    plant.tick(now + 0.1)
    assert graph.reports == 1
    assert any(line.startswith('foreign publisher on road/profile') for line in log.lines)
    level, message, values = plant.status(now + 0.1, 'lockstep')
    assert level == ERROR and '2 publishers on road/profile' in message, message
    assert values['road/profile foreign publishers'] == 1
    graph.counts['road/profile'] = 1     # it left: no conflict now, but it was there
    plant.tick(now + 0.2)
    level, message, _ = plant.status(now + 0.2, 'lockstep')
    assert level == ERROR and 'foreign publisher(s) were matched on road/profile' in message
    assert plant.untrusted()[0].startswith('1 foreign publisher(s) on road/profile')


def test_realtime_commands_from_two_live_publishers_are_not_applied():
    graph = Graph()
    plant, outbox, log = make_plant(lockstep=False, command_timeout=0.5, steps=100,
                                    graph=graph)
    applied = []
    real_actuate = plant.core.actuate
    plant.core.actuate = lambda command: applied.append(np.array(command)) or \
        real_actuate(command)
    assert started(plant)
    clock = 10 ** 9
    plant.command(clock, np.array([5.0, 5.0]), 0.0, clock)
    plant.realtime_step(0.0, clock)
    graph.counts['actuator/command'] = 2     # a second live publisher
    plant.check_publishers()
    plant.command(clock + MS, np.array([7.0, 7.0]), 0.001, clock + MS)
    plant.realtime_step(0.001, clock + MS)
    level, message, values = plant.status(0.002, 'realtime')
    assert level == ERROR and 'commands not applied (zero force)' in message, message
    graph.counts['actuator/command'] = 1     # it left
    plant.check_publishers()
    plant.command(clock + 2 * MS, np.array([9.0, 9.0]), 0.002, clock + 2 * MS)
    plant.realtime_step(0.002, clock + 2 * MS)
    assert [list(a) for a in applied] == [[5.0, 5.0], [0.0, 0.0], [9.0, 9.0]]
    assert plant.conflict_steps == 1 and values['actuator/command foreign publishers'] == 1


def test_a_realtime_plant_that_falls_behind_stops_with_an_error():
    plant, outbox, log = make_plant(lockstep=False, steps=10_000)
    plant.max_lag = 0.5
    assert started(plant)
    clock = 10 ** 9
    now = 0.0
    while plant.phase is Phase.RUNNING:     # each step takes 2 ms: half of real time
        plant.command(clock, np.zeros(2), now, clock)
        plant.realtime_step(now, clock)
        now += 0.002
        clock += 2 * MS
    assert outbox.done and plant.behind and 400 < plant.step < 600, plant.step
    assert 'behind the wall clock' in log.lines[-1] and 'realtime_max_lag 0.5' in log.lines[-1]
    assert plant.untrusted()[-1].startswith('stopped 0.50')
    level, message, _ = plant.status(now, 'realtime')
    assert level == ERROR and 'behind the wall clock' in message
