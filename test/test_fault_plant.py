# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Faults at the plant, injected into a running node graph.

* lockstep, the paper's scenario shortened: bad ``road/profile`` and ``actuator/command``
  messages of every kind are published while the graph runs; the run still equals the
  offline simulator and the plant's /diagnostics counts them exactly, per topic and reason;
* lockstep, the same run (one graph for both, a module fixture), before the bad messages
  go in: the road_profile node paused (SIGSTOP) stalls the plant, which waits without
  spinning and reports ERROR naming the step it waits for; resumed (SIGCONT), the run goes
  on, still equals the offline simulator, and the stall adds no reason not to trust it;
* realtime, a step road (the counter-force law commands -100 N on every step): a rogue
  second publisher on ``actuator/command`` sending +-1 MN at a kilohertz; the applied force
  (``actuator/state``) stays within the actuator's force and rate limits, and the plant
  reports two publishers; then the controller is killed (SIGKILL): the plant reports ERROR
  naming the stale commands within ``command_timeout`` plus a diagnostics period and the
  applied force goes to zero through the rate limit; a restarted controller brings the law
  back. ``pytest -s`` prints the counts and times.

"""

from pathlib import Path
import signal
import threading
import time
from types import SimpleNamespace

from active_suspension.contract import EXIT_UNTRUSTED, LIVELINESS_LEASE, UNTRUSTED_LOG
from diagnostic_msgs.msg import DiagnosticArray
from graph_checks import (
    assert_equals_offline, bad_joint_states, latest_status, level_of, wait_status)
import numpy as np
import pytest
from rclpy.duration import Duration
from rclpy.qos import LivelinessPolicy, QoSProfile, ReliabilityPolicy
from ros_process import (
    describe_all, GraphProbe, inject, private_domain_id, ProcessLauncher, scenario_copy,
    start_graph, TopicRecorder, wait_for)
from sensor_msgs.msg import JointState

pytestmark = pytest.mark.slow

#: What a publisher of the plant's inputs must offer to be heard: reliable, a liveliness
#: lease (the plant's subscriptions ask for one, docs/faults.md); a publisher without one
#: does not match, and is named on /diagnostics as incompatible QoS.
PLANT_INPUT_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                             liveliness=LivelinessPolicy.AUTOMATIC,
                             liveliness_lease_duration=Duration(seconds=LIVELINESS_LEASE))

PAPER = Path(__file__).resolve().parents[1] / 'config' / 'paper_bump.yaml'
DURATION = 2.0  # [s] simulated, lockstep
STEPS = round(DURATION * 1000) + 1
RUN_TIMEOUT = 90.0  # [s] wall
DIAGNOSTICS_PERIOD = 1.0  # [s]
PLANT = 'suspension_plant'
TICKS = 100  # clock ticks per second of /proc/<pid>/stat
WATCHED = 1.0  # [s] the stalled plant's CPU time is measured over


def cpu_seconds(pid):
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS


def joint_state(names, effort=None, position=None, velocity=None):
    message = JointState(name=list(names))
    message.position = list(position if position is not None else [0.0] * len(names))
    message.velocity = list(velocity if velocity is not None else [0.0] * len(names))
    message.effort = list(effort if effort is not None else [0.0] * len(names))
    return message


def plant_injections():
    """Bad messages per plant input; the stamp-0 variant is another step's, not bad."""
    injections = {}
    for topic in ('road/profile', 'actuator/command'):
        bad = bad_joint_states(lambda: joint_state(('front', 'rear')))
        # a stamp before the last step is a message for another step in lockstep: counted
        # as such, not dropped as bad
        injections[topic] = [(reason, message) for reason, message in bad
                             if not (reason == 'stamp' and message.header.stamp.sec == 0)]
    return injections


class Stall:
    """What was seen while road_profile was paused (SIGSTOP) in the lockstep run."""

    def __init__(self):
        self.seen = self.status = self.cpu = None
        self.paused = self.steps_before = self.steps_after = None
        self.running = False

    def pause(self, plant, road, state, diagnostics):
        """Pause road_profile, watch the plant for :data:`WATCHED` s, resume it."""
        road.process.send_signal(signal.SIGSTOP)
        self.paused = time.monotonic()
        try:
            after = len(diagnostics.snapshot())
            self.seen, self.status = wait_status(
                diagnostics, PLANT,
                lambda s: level_of(s[0]) == 2 and 'waiting for road/profile of step' in s[1],
                20.0, after)
            if self.seen:
                cpu_before = cpu_seconds(plant.process.pid)
                self.steps_before = state.count()
                time.sleep(WATCHED)
                self.cpu = cpu_seconds(plant.process.pid) - cpu_before
                self.steps_after = state.count()
                self.running = plant.running
        finally:
            road.process.send_signal(signal.SIGCONT)


@pytest.fixture(scope='module')
def lockstep_run(tmp_path_factory):
    """
    Run the module's lockstep graph once, for its two lockstep tests: bad inputs, a stall.

    The paper's scenario shortened, active. Once it steps, road_profile is paused (SIGSTOP)
    for the plant's ERROR and :data:`WATCHED` s more, and resumed (SIGCONT); then the bad
    road/profile and actuator/command messages are injected; the run goes to its end.
    One graph start-up (some 5 s) for both: the drops and the stall are different
    things of the same run (each test checks its own; the exit code is the foreign
    publishers', and the stall adds no reason to it).

    """
    directory = tmp_path_factory.mktemp('lockstep_run')
    domain_id = private_domain_id()
    launcher = ProcessLauncher(directory, domain_id)
    probe = GraphProbe(domain_id)
    try:
        # command_timeout: a load spike on this 2-core machine must not make a step fall
        # back (zero force): the run is compared with the offline one sample for sample.
        scenario = scenario_copy(PAPER, directory / 'paper_short.yaml', {
            'suspension_plant': {'duration': DURATION, 'command_timeout': 10.0}})
        state = TopicRecorder(probe, JointState, '/suspension/state', raw=True)
        diagnostics = TopicRecorder(probe, DiagnosticArray, '/diagnostics', depth=1000)
        bad = plant_injections()
        publishers = {topic: probe.node.create_publisher(JointState, f'/{topic}',
                                                         PLANT_INPUT_QOS)
                      for topic in bad}
        processes = start_graph(launcher, scenario, 'active', None,
                                lambda p: wait_for(lambda: state.connected, 20.0))
        plant, road = processes['plant'], processes['road_profile']
        assert wait_for(lambda: state.count() > 100 or not plant.running, RUN_TIMEOUT), \
            describe_all(processes)
        # the pause first, at once: mid-run whatever the machine's speed (the plant does not
        # step while paused, so the injection that follows is still early in the run)
        stall = Stall()
        if plant.running:
            stall.pause(plant, road, state, diagnostics)
        inject(publishers, bad)
        assert wait_for(lambda: not plant.running, RUN_TIMEOUT), describe_all(processes)
        yield SimpleNamespace(scenario=scenario, diagnostics=diagnostics, bad=bad,
                              processes=processes, code=plant.wait(5.0), stall=stall,
                              states=state.settled(expected=STEPS))
    finally:
        launcher.stop_all()
        probe.shutdown()


def untrusted_reasons(plant):
    """Return the reasons of the plant's 'run not trusted' line."""
    line = next(line for line in plant.output.splitlines() if UNTRUSTED_LOG in line)
    return line.split(UNTRUSTED_LOG, 1)[1].strip().split('; ')


def test_bad_road_and_command_messages_are_dropped_and_counted(lockstep_run):
    run = lockstep_run
    plant, bad, diagnostics = run.processes['plant'], run.bad, run.diagnostics
    # The test's publishers are foreign to the graph: the run, equal to the offline one as
    # every bad message was dropped, still ends untrusted, naming them.
    assert run.code == EXIT_UNTRUSTED, plant.describe()
    untrusted = '; '.join(untrusted_reasons(plant))
    for topic in bad:
        assert f'1 foreign publisher(s) on {topic}' in untrusted, untrusted
    assert '/test_probe (gid ' in untrusted, untrusted

    error, _ = assert_equals_offline(run.states, run.scenario, 'active')
    status = wait_for(lambda: latest_status(diagnostics, PLANT), 5.0)
    assert status, describe_all(run.processes)
    level, message, values = status
    print(f'\nmax |z - offline| = {error:.3g} m; plant ({message}):')
    for topic, messages in bad.items():
        expected = {}
        for reason, _ in messages:
            expected[reason] = expected.get(reason, 0) + 2
        for reason, count in expected.items():
            assert int(values[f'{topic} dropped {reason}']) == count, (topic, reason, values)
        assert int(values[f'{topic} dropped']) == sum(expected.values())
        print(f'  {topic}: injected {sum(expected.values())}, dropped '
              f'{values[f"{topic} dropped"]} ({expected})')
        assert int(values[f'{topic} publishers']) == 2     # the test's and the node's
        assert int(values[f'{topic} foreign publishers']) == 1
    assert level_of(level) == 2 and 'publishers on' in message, message


def test_a_stalled_road_node_makes_the_lockstep_plant_wait_and_report(lockstep_run):
    run, stall = lockstep_run, lockstep_run.stall
    plant = run.processes['plant']
    assert stall.paused is not None, ('the run ended before the pause', plant.describe())
    assert stall.seen, (stall.status, describe_all(run.processes))
    assert stall.steps_before < STEPS       # paused mid-run
    assert stall.steps_after == stall.steps_before      # waiting, not stepping
    # (a plant spinning on its wait uses a core: WATCHED s of CPU)
    assert stall.cpu < 0.3 * WATCHED, \
        f'the waiting plant used {stall.cpu:.2f} s of CPU in {WATCHED} s'
    assert stall.running
    # resumed, the run went on to its end and equals the offline one; the stall is no
    # reason not to trust it (the exit code is the foreign publishers' alone)
    reasons = untrusted_reasons(plant)
    assert run.code == EXIT_UNTRUSTED and len(reasons) == 2 and all(
        'foreign publisher(s) on' in reason for reason in reasons), (run.code, reasons)
    assert_equals_offline(run.states, run.scenario, 'active')
    assert 'waiting for road/profile of step' in plant.output
    print(f'\nstall reported {stall.seen - stall.paused:.2f} s after SIGSTOP '
          f'({stall.status[1]}); the waiting plant used {stall.cpu:.2f} s CPU in {WATCHED} s')


class AppliedForce:
    """The plant's actuator/state (applied force per step), with receive times."""

    def __init__(self, probe):
        self.lock = threading.Lock()
        self.entries = []
        self.subscription = probe.node.create_subscription(
            JointState, '/actuator/state', self.on_message,
            QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE))

    def on_message(self, message):
        with self.lock:
            self.entries.append((time.monotonic(), message.header.stamp.sec * 10 ** 9
                                 + message.header.stamp.nanosec, tuple(message.effort)))

    def since(self, start):
        with self.lock:
            return [(t, s, e) for t, s, e in self.entries if t >= start]


MAX_FORCE = 150.0  # [N]
MAX_RATE = 20000.0  # [N/s]: 20 N a step
COMMAND_TIMEOUT = 0.3  # [s]


@pytest.mark.realtime
def test_rogue_commands_are_limited_and_a_dead_controller_falls_back(
        launcher, probe, tmp_path):
    # A step road under both axles from t = 0: the law's command is -100 N on every step.
    scenario = scenario_copy(PAPER, tmp_path / 'realtime_step.yaml', {
        'road_profile': {'profile': 'step', 'step.height': 0.05, 'step.start_distance': -10.0},
        'suspension_plant': {'clock_mode': 'realtime', 'duration': 120.0,
                             # a fault test, not a timing one: room for a loaded machine
                             'realtime_max_lag': 30.0, 'realtime_max_late': 1.0,
                             'command_timeout': COMMAND_TIMEOUT,
                             'actuator': {'max_force': MAX_FORCE, 'max_rate': MAX_RATE}}})
    diagnostics = TopicRecorder(probe, DiagnosticArray, '/diagnostics', depth=1000)
    applied = AppliedForce(probe)
    processes = start_graph(launcher, scenario, 'active', None,
                            lambda p: wait_for(lambda: diagnostics.connected, 20.0),
                            lockstep=False)
    law = (lambda e: all(abs(f + 100.0) < 1e-6 for f in e[2]))
    assert wait_for(lambda: any(law(e) for e in applied.since(0.0)), 40.0), \
        describe_all(processes)

    # A publisher without a liveliness lease does not match the realtime plant's command
    # input: its QoS does not match, named on /diagnostics with both sides.
    unleased = probe.node.create_publisher(
        JointState, '/actuator/command', QoSProfile(depth=10,
                                                    reliability=ReliabilityPolicy.RELIABLE))
    mismatch = wait_status(diagnostics, PLANT, lambda s: 'actuator/command QoS incompatible'
                           in s[2] and 'test_probe' in s[2]['actuator/command QoS incompatible'],
                           20.0)
    assert mismatch[0], (mismatch[1], describe_all(processes))
    text = mismatch[1][2]['actuator/command QoS incompatible']
    assert 'incompatible QoS (liveliness)' in text and \
        'this subscription (best_effort, volatile, liveliness lease 2 s)' in text and \
        '/test_probe (reliable, volatile, liveliness lease none)' in text, text
    assert unleased.get_subscription_count() == 0
    probe.node.destroy_publisher(unleased)

    # A rogue publisher: +-1 MN alternating, stamped now, at about 1 kHz for 1 s.
    qos = PLANT_INPUT_QOS
    rogue = probe.node.create_publisher(JointState, '/actuator/command', qos)
    assert wait_for(lambda: rogue.get_subscription_count() > 0, 20.0)
    start = time.monotonic()
    sent = 0
    while time.monotonic() - start < 1.0:
        message = joint_state(('front', 'rear'), effort=[1e6 * (-1) ** sent] * 2)
        message.header.stamp = probe.node.get_clock().now().to_msg()
        rogue.publish(message)
        sent += 1
        time.sleep(0.001)
    conflict = wait_status(diagnostics, PLANT,
                           lambda s: s[2].get('actuator/command publishers') == '2', 10.0)
    probe.node.destroy_publisher(rogue)
    assert conflict[0], (conflict[1], describe_all(processes))
    during = applied.since(start)
    force = np.array([e for _, _, e in during])
    assert len(force) > 100
    assert np.max(np.abs(force)) <= MAX_FORCE + 1e-9
    assert np.max(np.abs(np.diff(force, axis=0))) <= MAX_RATE * 1e-3 + 1e-9
    print(f'\nrogue: {sent} commands of +-1 MN; applied |F| <= {np.max(np.abs(force)):.1f} N '
          f'(max {MAX_FORCE:g}), |dF| <= {np.max(np.abs(np.diff(force, axis=0))):.2f} N a '
          f'step (max {MAX_RATE * 1e-3:g}); plant: {conflict[1][1]!r}')
    assert wait_for(lambda: any(law(e) for e in applied.since(time.monotonic() - 0.05)),
                    20.0), 'the law is back after the rogue'

    # The controller dies: zero force through the rate limit, ERROR naming the commands.
    controller = processes['controller']
    controller.process.send_signal(signal.SIGKILL)
    killed = time.monotonic()
    after = len(diagnostics.snapshot())
    seen, status = wait_status(
        diagnostics, PLANT,
        lambda s: level_of(s[0]) == 2 and 'actuator/command stale' in s[1], 20.0, after)
    assert seen, (status, describe_all(processes))
    assert seen - killed < COMMAND_TIMEOUT + DIAGNOSTICS_PERIOD + 2.0
    zero = wait_for(lambda: next((t for t, _, e in applied.since(killed)
                                  if all(f == 0.0 for f in e)), None), 10.0)
    assert zero, 'the applied force goes to zero'
    ramp = np.array([e for _, _, e in applied.since(killed)])
    assert np.max(np.abs(np.diff(ramp, axis=0))) <= MAX_RATE * 1e-3 + 1e-9
    print(f'controller killed: zero force {zero - killed:.2f} s later, ERROR after '
          f'{seen - killed:.2f} s ({status[1]!r})')

    processes['controller'] = launcher.start('controller', scenario, {'active': True})
    restarted = time.monotonic()
    back = wait_for(lambda: next((t for t, _, e in applied.since(restarted) if law((0, 0, e))),
                                 None), 40.0)
    assert back, describe_all(processes)
    seen, status = wait_status(diagnostics, PLANT, lambda s: level_of(s[0]) < 2, 20.0,
                               len(diagnostics.snapshot()))
    assert seen, status
    # the restarted controller replaced the killed one (its liveliness lease ran out): not
    # a conflict, not foreign
    assert int(status[2]['actuator/command foreign publishers']) == 1, status  # the rogue
    assert int(status[2]['actuator/command replaced publishers']) == 1, status
    print(f'controller restarted: the law back {back - restarted:.2f} s later, plant '
          f'{status[1]!r}')
