# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Faults injected into a running node graph: bad messages, a stale or dead estimator.

* lockstep, the paper's scenario shortened: while the graph runs, the test publishes bad
  messages of every kind (not finite, wrong sizes, missing, unknown and repeated names,
  values out of range, stamps far ahead, before time and before the last step) on every
  topic the estimator and controller subscribe. The run still equals the offline
  simulator, and each node's /diagnostics counts exactly what was injected, per topic and
  reason;
* realtime: the estimator is paused (SIGSTOP), resumed (SIGCONT), killed (SIGKILL) and
  started again. The controller's /diagnostics goes to ERROR naming the stale estimate
  topics within ``input_timeout`` plus a diagnostics period, its commands go to zero, and
  it resumes the law (non-zero commands, OK) when estimates return; the times are printed
  (``pytest -s``). The plant paused the same way, in the same realtime graph (a module
  fixture, one start-up for both), makes the estimator report its sensors stale.

"""

import math
from pathlib import Path
import signal
import threading
import time
from types import SimpleNamespace

from active_suspension.contract import LIVELINESS_LEASE
from active_suspension.control.parameters import CONTROLLER_PARAMS, ESTIMATOR_PARAMS
from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.model.plant import PlantConfig, VehiclePlant
from active_suspension.model.sensors import MEASUREMENTS
from active_suspension.nodes.messages import estimate_messages, sensor_messages
from active_suspension.protocol.inputs import MAX_PENDING
from active_suspension.scenario import load_scenario
from active_suspension.sim.closed_loop import EstimatorCore, LoopConfig
from diagnostic_msgs.msg import DiagnosticArray
from graph_checks import (
    assert_equals_offline, bad_joint_states, latest_status, level_of, stamp, wait_status)
import numpy as np
import pytest
from rclpy.duration import Duration
from rclpy.qos import LivelinessPolicy, QoSProfile, ReliabilityPolicy
from ros_process import (
    describe_all, GraphProbe, inject, private_domain_id, ProcessLauncher, scenario_copy,
    start_graph, TopicRecorder, wait_for)
from sensor_msgs.msg import Imu, JointState

pytestmark = pytest.mark.slow

PAPER = Path(__file__).resolve().parents[1] / 'config' / 'paper_bump.yaml'
DURATION = 2.0  # [s] simulated, lockstep
STEPS = round(DURATION * 1000) + 1  # at 1 kHz
RUN_TIMEOUT = 90.0  # [s] wall
# Realtime graphs on this loaded 2-core machine stall for a few hundred ms at times (a
# stall longer than input_timeout is a genuine fall-back, and a message older than
# input_max_age a genuine drop); the defaults are 0.25 s and 0.5 s, the tests give room.
INPUT_TIMEOUT = 0.5  # [s]
STALE_PARAMETERS = {'input_timeout': INPUT_TIMEOUT, 'input_max_age': 2.0}
DIAGNOSTICS_PERIOD = 1.0  # [s]
PAUSE = 5.0  # [s] wall, the lockstep estimator's pause: five times the command_timeout
SENSOR_TOPICS = ('sensors/imu', 'sensors/suspension', 'sensors/road_force')
ESTIMATE_TOPICS = ('estimate/road_force', 'estimate/state')


def paper_model():
    scenario = load_scenario(PAPER)
    plant_params = scenario.params(PLANT_PARAMS)
    plant = VehiclePlant(PlantConfig.from_params(plant_params))
    loop = LoopConfig.from_params(plant.dt, plant_params, scenario.params(ESTIMATOR_PARAMS),
                                  scenario.params(CONTROLLER_PARAMS))
    return plant, loop


def bad_imus(make):
    """Return ``(reason, message)`` pairs of bad Imu messages built from ``make()``."""
    def variant(change):
        message = make()
        change(message)
        return message

    return [
        ('non-finite', variant(lambda m: setattr(m.linear_acceleration, 'z', math.nan))),
        ('non-finite', variant(lambda m: setattr(m.orientation, 'x', math.inf))),
        ('range', variant(lambda m: setattr(m.angular_velocity, 'y', -1e12))),
        ('range', variant(lambda m: setattr(m.orientation, 'w', 2.0))),   # not a unit q
        ('stamp', stamp(make(), 1_000_000)),
        ('stamp', stamp(make(), -100)),
        ('stamp', stamp(make(), 0)),
    ]


def injections():
    """Return topic -> [(reason, message)]: the bad messages of every kind, per topic."""
    plant, loop = paper_model()
    sample = np.linspace(-0.1, 0.1, len(MEASUREMENTS))

    def sensors(k):
        return lambda: sensor_messages(0, sample, np.zeros(len(MEASUREMENTS)))[k]

    def estimates(k):
        estimate = EstimatorCore(plant, loop).step(sample)
        return lambda: estimate_messages(0, estimate, list(plant.model.states))[k]

    return {
        'sensors/imu': bad_imus(sensors(0)),
        'sensors/suspension': bad_joint_states(sensors(1)),
        'sensors/road_force': bad_joint_states(sensors(2)),
        'estimate/road_force': bad_joint_states(estimates(0)),
        'estimate/state': bad_joint_states(estimates(1)),
    }


def test_bad_messages_on_every_input_are_dropped_and_counted(launcher, probe, tmp_path):
    # lqr: the law that reads estimate/state too, so the controller subscribes both estimate
    # topics (and the run, equal to offline, covers lqr in the graph)
    scenario = scenario_copy(PAPER, tmp_path / 'paper_short.yaml',
                             {'suspension_plant': {'duration': DURATION,
                                                   # no fallback on a load spike
                                                   'command_timeout': 10.0},
                              'suspension_controller': {'law': 'lqr'}})
    state = TopicRecorder(probe, JointState, '/suspension/state', raw=True)
    diagnostics = TopicRecorder(probe, DiagnosticArray, '/diagnostics', depth=1000)
    # The plant's and the estimator's QoS, liveliness lease included (the controller's
    # estimate inputs ask for one): the injector is matched, and it is a foreign publisher
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                     liveliness=LivelinessPolicy.AUTOMATIC,
                     liveliness_lease_duration=Duration(seconds=LIVELINESS_LEASE))
    publishers = {topic: probe.node.create_publisher(
        Imu if topic == 'sensors/imu' else JointState, f'/{topic}', qos)
        for topic in SENSOR_TOPICS + ESTIMATE_TOPICS}
    bad = injections()

    def connect(processes):
        assert wait_for(lambda: state.connected, 20.0), describe_all(processes)

    processes = start_graph(launcher, scenario, 'active', None, connect)
    plant = processes['plant']
    # Inject once the graph is stepping (a stamp-0 message is then before the last step),
    # into subscriptions already matched (none of it lost to discovery).
    assert wait_for(lambda: state.count() > 100 or not plant.running, RUN_TIMEOUT), \
        describe_all(processes)
    injected_at = state.count()
    inject(publishers, bad)
    injected_by = state.count()
    assert wait_for(lambda: not plant.running, RUN_TIMEOUT), describe_all(processes)
    assert plant.wait(5.0) == 0, plant.describe()

    # The run is the clean one: equal to the offline simulator sample for sample.
    error, _ = assert_equals_offline(state.settled(expected=STEPS), scenario, 'active')

    expected = {topic: {} for topic in bad}
    for topic, messages in bad.items():
        for reason, _ in messages:
            expected[topic][reason] = expected[topic].get(reason, 0) + 2
    nodes = {'bump_estimator': SENSOR_TOPICS, 'suspension_controller': ESTIMATE_TOPICS}
    resends = int(latest_status(diagnostics, 'suspension_plant')[2]['resends'])

    def counted(node, topics):
        status = latest_status(diagnostics, node)
        if status is None:
            return False
        values = status[2]
        for topic in topics:
            for reason, count in expected[topic].items():
                seen = int(values[f'{topic} dropped {reason}'])
                # A resend of step k can lose the race with step k + 1 (lockstep): its
                # late messages count as 'stamp' too. Without resends, exactly.
                if not (count <= seen <= count + (3 * resends if reason == 'stamp' else 0)):
                    return False
        return status

    for node, topics in nodes.items():
        status = wait_for(lambda: counted(node, topics), 3 * DIAGNOSTICS_PERIOD + 5.0)
        assert status, (node, expected, latest_status(diagnostics, node))
        level, message, values = status
        # ERROR: a lockstep run with a foreign publisher on its inputs, the counts after
        assert level_of(level) == 2, (node, message)
        assert ('publishers on' in message or 'foreign publisher(s) were matched on'
                in message) and 'dropped' in message, message
        assert all(int(values[f'{topic} foreign publishers']) == 1 for topic in topics), values
        assert int(values['pending steps']) <= MAX_PENDING
        assert processes[node.split('_')[-1] if node != 'bump_estimator'
                         else 'estimator'].running, node
    print(f'\ninjected during steps {injected_at}-{injected_by} of '
          f'{int(DURATION * 1000) + 1}, plant resends {resends}, max |z - offline| = '
          f'{error:.3g} m')
    for node, topics in nodes.items():
        values = latest_status(diagnostics, node)[2]
        for topic in topics:
            shown = ', '.join(f'{reason} {count}/{values[f"{topic} dropped {reason}"]}'
                              for reason, count in expected[topic].items())
            print(f'  {node} {topic} (injected/dropped): {shown}')


class CommandLog:
    """The commands the controller sends, with the test's receive time (monotonic)."""

    def __init__(self, probe, topic='/actuator/command'):
        self.lock = threading.Lock()
        self.entries = []
        self.subscription = probe.node.create_subscription(
            JointState, topic, self.on_message,
            QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))

    def on_message(self, message):
        with self.lock:
            self.entries.append((time.monotonic(), tuple(message.effort)))

    def since(self, start):
        with self.lock:
            return [effort for received, effort in self.entries if received >= start]

    def zero_since(self, start):
        """Return the receive time of the first of the zero commands ending the log."""
        with self.lock:
            entries = [(r, e) for r, e in self.entries if r >= start]
        first = None
        for received, effort in entries:
            first = (first or received) if is_zero(effort) else None
        return first

    def first(self, start, predicate):
        """Return the receive time of the first command after ``start`` meeting predicate."""
        with self.lock:
            for received, effort in self.entries:
                if received >= start and predicate(effort):
                    return received
        return None


def is_zero(effort):
    return all(value == 0.0 for value in effort)


def is_law(effort):
    return all(abs(value + 100.0) < 1e-6 for value in effort)   # -K A on each axle


def realtime_step_scenario(tmp_path, name):
    # A step road under both axles from t = 0: a constant road force of K A = 100 N, so the
    # counter-force command is -100 N on every step while the law runs.
    return scenario_copy(PAPER, tmp_path / name, {
        'road_profile': {'profile': 'step', 'step.height': 0.05, 'step.start_distance': -10.0},
        'suspension_plant': {'clock_mode': 'realtime', 'duration': 120.0,
                             # a fault test, not a timing one: room for a loaded machine
                             'realtime_max_lag': 30.0, 'realtime_max_late': 1.0,
                             'command_timeout': 1.0},
        'bump_estimator': STALE_PARAMETERS, 'suspension_controller': STALE_PARAMETERS})


def peer_asks(estimator):
    """
    Say how the estimator's read of the plant's parameters went, from its output.

    common.fetch_parameters logs ``waiting for`` while the plant's service is not seen,
    and ``asking again`` each time a get_parameters request went unanswered for its log
    period (it then asks with a new client); the estimator logs ``active`` once configured.

    """
    output = estimator.output
    waits, asks = output.count('waiting for suspension_plant'), output.count('asking again')
    state = 'configured and active' if '] [bump_estimator]: active' in output else \
        'not configured yet'
    return (f'estimator pid {estimator.pid} {state}: {waits} waits for the service of the '
            f'plant, {asks} unanswered get_parameters requests')


@pytest.fixture(scope='module')
def realtime_graph(tmp_path_factory):
    """
    Start one realtime graph of the step road for the module's two realtime tests.

    The estimator's faults, then the plant's pause, on the one run (the graph's start-up, some
    5 s, once): the pause test asks the estimator for fresh sensors and the law's command first,
    whatever the estimator test left (a restarted estimator). Alone, either test starts it.

    """
    directory = tmp_path_factory.mktemp('realtime_graph')
    domain_id = private_domain_id()
    launcher = ProcessLauncher(directory, domain_id)
    probe = GraphProbe(domain_id)
    try:
        scenario = realtime_step_scenario(directory, 'realtime_step.yaml')
        diagnostics = TopicRecorder(probe, DiagnosticArray, '/diagnostics', depth=1000)
        commands = CommandLog(probe)
        processes = start_graph(launcher, scenario, 'active', None,
                                lambda _: wait_for(lambda: diagnostics.connected, 20.0),
                                lockstep=False)
        yield SimpleNamespace(launcher=launcher, scenario=scenario, diagnostics=diagnostics,
                              commands=commands, processes=processes)
    finally:
        launcher.stop_all()
        probe.shutdown()


@pytest.mark.realtime
def test_stale_and_dead_estimator_make_the_controller_passive(realtime_graph):
    launcher, scenario = realtime_graph.launcher, realtime_graph.scenario
    diagnostics, commands = realtime_graph.diagnostics, realtime_graph.commands
    processes = realtime_graph.processes
    controller = 'suspension_controller'
    ok = (lambda s: level_of(s[0]) < 2 and s[2]['stale'] == 'no' and int(s[2]['steps']) > 0)
    # counter_force reads estimate/road_force only: the controller does not subscribe
    # estimate/state, so only the one topic is stale
    error = (lambda s: level_of(s[0]) == 2 and 'estimate/road_force stale' in s[1]
             and 'estimate/state' not in s[1])
    assert wait_for(lambda: commands.first(0.0, is_law), 40.0), describe_all(processes)
    assert wait_status(diagnostics, controller, ok, 20.0)[0], describe_all(processes)
    estimator = processes['estimator']
    timings = {}

    def fall_back(label, action):
        after = len(diagnostics.snapshot())
        start = time.monotonic()
        action()
        seen, status = wait_status(diagnostics, controller, error, 20.0, after)
        assert seen, (label, status, describe_all(processes))
        # Zero from then on while the estimates are stale (nothing else is commanded); a
        # zero from the law itself (a restarted delay line) before it does not count.
        time.sleep(0.5)
        zero = commands.zero_since(start)
        assert zero and zero <= seen + 1.0, (label, commands.since(start)[-5:])
        assert len(commands.since(seen + 0.1)) >= 3, label   # every WATCHDOG_PERIOD
        timings[label] = (seen - start, zero - start)
        assert all(processes[n].running for n in ('plant', 'controller')), label
        return status

    def resume(label, action):
        after = len(diagnostics.snapshot())
        start = time.monotonic()
        action()
        plant = processes['plant']
        back = wait_for(lambda: commands.first(start, is_law) or not plant.running, 40.0)
        # a plant that fell realtime_max_lag behind the wall clock ended its run: the machine
        # is too slow for this realtime graph (not a fault of the nodes under test)
        assert plant.running, (label, 'the plant stopped', plant.output[-3000:])
        print(f'{label}: {peer_asks(processes["estimator"])}')
        if not back:        # every node's whole output (an assertion message is cut short)
            print(f'{label}: no law command within 40 s\n{describe_all(processes)}')
        assert back, (label, peer_asks(processes['estimator']), commands.since(start)[-5:],
                      describe_all(processes))
        seen, status = wait_status(diagnostics, controller, ok, 20.0, after)
        assert seen, (label, status)
        timings[label] = (seen - start, back - start)

    status = fall_back('SIGSTOP', lambda: estimator.process.send_signal(signal.SIGSTOP))
    assert 'zero force' in status[1], status
    resume('SIGCONT', lambda: estimator.process.send_signal(signal.SIGCONT))
    fall_back('SIGKILL', estimator.process.kill)
    estimator.process.wait(5.0)

    def restart():
        processes['estimator'] = launcher.start('estimator', scenario)

    resume('restart', restart)
    values = latest_status(diagnostics, controller)[2]
    assert int(values['fallbacks to passive']) >= 2, values
    print(f'\ninput_timeout {INPUT_TIMEOUT} s, diagnostics period {DIAGNOSTICS_PERIOD} s; '
          'seconds from the action to (ERROR or OK on /diagnostics, first zero or law '
          'command):')
    for label, (status_time, command_time) in timings.items():
        print(f'  {label}: status {status_time:.3f} s, commands {command_time:.3f} s')
    print(f'  controller: {values["fallbacks to passive"]} fallbacks, '
          f'{values["zero commands in fallback"]} zero commands')
    # The brief's bound, with room for a loaded machine: ERROR within input_timeout and one
    # diagnostics period (the controller reports at once; the bound is not on speed).
    for label in ('SIGSTOP', 'SIGKILL'):
        assert timings[label][0] < INPUT_TIMEOUT + DIAGNOSTICS_PERIOD + 2.0, timings


@pytest.mark.realtime
def test_paused_plant_makes_the_estimator_report_stale_sensors(realtime_graph):
    diagnostics, commands = realtime_graph.diagnostics, realtime_graph.commands
    processes = realtime_graph.processes
    estimator = 'bump_estimator'
    begun = time.monotonic()
    assert wait_for(lambda: commands.first(0.0, is_law), 40.0), describe_all(processes)
    fresh = wait_status(diagnostics, estimator, lambda s: s[2]['stale'] == 'no', 20.0,
                        len(diagnostics.snapshot()))
    assert fresh[0], fresh[1]
    # the restarts before the pause (none in a graph of its own): the pause adds one
    restarts = int(fresh[1][2]['restarts after stale sensors'])
    assert wait_for(lambda: commands.first(begun, is_law), 20.0), describe_all(processes)
    plant = processes['plant']
    after = len(diagnostics.snapshot())
    start = time.monotonic()
    plant.process.send_signal(signal.SIGSTOP)
    try:
        seen, status = wait_status(
            diagnostics, estimator,
            lambda s: level_of(s[0]) == 2 and all(f'{t} stale' in s[1] for t in SENSOR_TOPICS),
            20.0, after)
        assert seen, status
    finally:
        plant.process.send_signal(signal.SIGCONT)
    stale_after = seen - start
    after = len(diagnostics.snapshot())
    resumed = time.monotonic()
    seen, status = wait_status(
        diagnostics, estimator,
        lambda s: level_of(s[0]) < 2 and int(s[2]['restarts after stale sensors']) > restarts,
        20.0, after)
    assert seen, status
    assert wait_for(lambda: commands.first(resumed, is_law), 20.0)
    print(f'\nplant paused: estimator ERROR after {stale_after:.3f} s, back after '
          f'{seen - resumed:.3f} s: {status[1]}')
    assert all(p.running for p in processes.values()), describe_all(processes)


def test_lockstep_controller_reports_the_step_it_waits_for(launcher, probe, tmp_path):
    # Lockstep: no step without the estimates. A paused estimator leaves the controller
    # nothing to answer; it reports the step it waits for, and goes on when they return.
    scenario = scenario_copy(PAPER, tmp_path / 'lockstep_long.yaml', {
        'suspension_plant': {'duration': 600.0},
        'bump_estimator': STALE_PARAMETERS, 'suspension_controller': STALE_PARAMETERS})
    diagnostics = TopicRecorder(probe, DiagnosticArray, '/diagnostics', depth=1000)
    # Only the newest states (a shallow reader history): the lockstep plant runs faster
    # than this probe takes them, and a backlog of states would delay the diagnostics.
    state = TopicRecorder(probe, JointState, '/suspension/state', depth=10)
    processes = start_graph(launcher, scenario, 'active', None,
                            lambda _: wait_for(lambda: state.connected, 20.0))
    assert wait_for(lambda: len(state.snapshot()) > 100, RUN_TIMEOUT), describe_all(processes)
    estimator = processes['estimator']
    after = len(diagnostics.snapshot())
    start = time.monotonic()
    estimator.process.send_signal(signal.SIGSTOP)
    try:
        seen, status = wait_status(
            diagnostics, 'suspension_controller',
            lambda s: level_of(s[0]) == 2 and 'waiting for estimates of step' in s[1],
            INPUT_TIMEOUT + 3 * DIAGNOSTICS_PERIOD + 20.0, after)
        assert seen, (status, describe_all(processes))
        # Paused well past the plant's command_timeout: the plant goes on without commands
        # (passive), thousands of sensor messages queue for the paused estimator, and when
        # it resumes one topic lags the others while its reader repairs what was lost. The
        # graph must come back from that (a CI run once hung here for good).
        time.sleep(max(0.0, start + PAUSE - time.monotonic()))
    finally:
        estimator.process.send_signal(signal.SIGCONT)
    waited = seen - start
    resumed = time.monotonic()
    steps = len(state.snapshot())
    after = len(diagnostics.snapshot())
    back, status_back = wait_status(
        diagnostics, 'suspension_controller', lambda s: s[2]['stale'] == 'no', 60.0, after)
    assert back, (status_back, latest_status(diagnostics, 'bump_estimator'),
                  describe_all(processes))
    assert wait_for(lambda: len(state.snapshot()) > steps + 100, 30.0), describe_all(processes)
    plant = latest_status(diagnostics, 'suspension_plant', after)
    print(f'\nlockstep, estimator paused: controller ERROR after {waited:.3f} s: '
          f'{status[1]!r}; paused {resumed - start:.1f} s, estimates back '
          f'{back - resumed:.1f} s after SIGCONT; plant steps without a command: '
          f'{plant[2]["steps without a command"] if plant else "?"}')
    assert all(p.running for p in processes.values()), describe_all(processes)
