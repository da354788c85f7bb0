# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The composed graph: the four nodes in one process (``composed``, ``bringup --composed``).

* ``suspension bringup --composed --record`` runs the paper's scenario (2 s) in one process
  beside a recorder process: the bag (read by rosbags) has every topic it records, and its
  ``suspension/state`` equals ``suspension simulate`` as the separate processes' does
  (test_graph_lockstep.py, with the same check). The recorder leaves out the estimates and
  the commands, so those go from node to node within the process only, the topics it
  records through DDS as well (nodes/intra.py: each reaches its subscriber in the process
  once);
* on the wall clock (realtime, 5 s at 1 kHz) it takes every step and closes the loop on
  most of them (what this machine achieves printed);
* a node of the composed process that raises in a callback is named in the log with its
  traceback and reports ERROR on ``/diagnostics``; the process stops every node and exits
  with ``EXIT_NODE_FAILED``.

"""

import os
from pathlib import Path
import subprocess
import sys

from active_suspension.cli.bringup import node_commands
from active_suspension.nodes.composed import EXIT_NODE_FAILED
from diagnostic_msgs.msg import DiagnosticArray
from graph_checks import assert_equals_offline, level_of, realtime_summary
import numpy as np
import pytest
from ros_process import processes_on_domain, scenario_copy, TopicRecorder, wait_for
from rosbags.rosbag2 import Reader
from rosbags.typesys import get_typestore, Stores

pytestmark = pytest.mark.slow

PAPER = Path(__file__).resolve().parents[1] / 'config' / 'paper_bump.yaml'
SUSPENSION = str(Path(sys.prefix) / 'bin' / 'suspension')
RUN_TIMEOUT = 120.0  # [s] wall time of a run

#: What the graph publishes in the paper's scenario, for the recorder.
GRAPH_TOPICS = ('road/profile', 'suspension/state', 'sensors/imu', 'sensors/suspension',
                'sensors/road_force', 'actuator/state', 'estimate/road_force',
                'estimate/state', 'actuator/command', '/clock', '/diagnostics')
#: Topics the recorder leaves out: only the composed process reads them.
WITHIN = ('estimate/road_force', 'estimate/state', 'actuator/command')

#: A controller that raises in its input callback once someone outside the process listens
#: to its /diagnostics (the test's probe) and it has taken 50 inputs.
FAULTY = """
import sys
from active_suspension.nodes import composed
from active_suspension.nodes.controller import ControllerNode


class FaultyController(ControllerNode):
    taken = 0

    def on_input(self, topic, message):
        super().on_input(topic, message)
        self.taken += 1
        if self.taken >= 50 and self.diagnostics_publisher.get_subscription_count() > 0:
            raise ZeroDivisionError('injected fault')


sys.exit(composed.run_nodes([
    (name, FaultyController if name == 'controller' else composed.node_class(name))
    for name in composed.BUILD_ORDER if name in composed.DEFAULT_NODES]))
"""


def test_composed_commands_give_each_node_its_parameters():
    commands = node_commands(PAPER, lockstep=True, mode='active', duration=2.0, composed=True)
    assert list(commands) == ['composed']
    command = commands['composed']
    assert Path(command[0]).name == 'composed'
    assert command[1:5] == ['--nodes', 'road_profile,estimator,plant,controller', '--ros-args',
                            '--params-file']
    given = [command[i + 1] for i, argument in enumerate(command) if argument == '-p']
    assert given == ['road_profile:use_sim_time:=true', 'bump_estimator:use_sim_time:=true',
                     'suspension_plant:duration:=2.0', 'suspension_controller:use_sim_time:=true',
                     'suspension_controller:active:=true']


def test_composed_lockstep_graph_equals_offline_simulator(tmp_path, domain_id):
    recorded = [name for name in GRAPH_TOPICS if name not in WITHIN]
    scenario = scenario_copy(PAPER, tmp_path / 'paper_short.yaml',
                             {'suspension_plant': {'duration': 2.0,
                                                   'command_timeout': 10.0},
                              'recorder': {'topics': ', '.join(recorded)}})
    bag = tmp_path / 'bag'
    result = subprocess.run(
        [SUSPENSION, 'bringup', str(scenario), '--composed', '--mode', 'active', '--record',
         str(bag), '--domain-id', str(domain_id), '--log-dir', str(tmp_path / 'logs')],
        capture_output=True, text=True, timeout=RUN_TIMEOUT, stdin=subprocess.DEVNULL)
    assert result.returncode == 0, result.stdout + result.stderr
    assert 'starting composed, recorder' in result.stdout, result.stdout
    assert processes_on_domain(domain_id) == []
    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(bag) as reader:
        # the recorder sees the graph of separate processes: every topic it records (of
        # those the graph has in this scenario: no perception, no ros2_control effort)
        topics = {c.topic for c in reader.connections}
        state = [c for c in reader.connections if c.topic == '/suspension/state']
        messages = [store.deserialize_cdr(data, 'sensor_msgs/msg/JointState')
                    for _, _, data in reader.messages(connections=state)]
    assert topics == {'/' + name.lstrip('/') for name in recorded}
    error, offline = assert_equals_offline(messages, scenario, 'active')
    print(f'composed: max |z graph - z offline| = {error:.3g} m over {len(messages)} steps')
    assert error == 0.0
    assert np.max(np.abs(offline['F_act_front'])) > 50.0


def test_a_node_that_raises_is_reported_and_the_process_fails(tmp_path, launcher, probe):
    scenario = scenario_copy(PAPER, tmp_path / 'paper_short.yaml',
                             {'suspension_plant': {'duration': 20.0}})
    script = tmp_path / 'faulty_composed.py'
    script.write_text(FAULTY)
    diagnostics = TopicRecorder(probe, DiagnosticArray, '/diagnostics')
    sim_time = [f'-p {name}:use_sim_time:=true'.split() for name in (
        'road_profile', 'bump_estimator', 'suspension_controller')]
    process = launcher.start_command(
        'composed', [sys.executable, str(script), '--ros-args', '--params-file', str(scenario)]
        + [part for pair in sim_time for part in pair], dict(os.environ))
    assert wait_for(lambda: not process.running, RUN_TIMEOUT), process.describe()
    assert process.wait(5.0) == EXIT_NODE_FAILED, process.describe()
    output = process.output
    assert '[suspension_controller]: raised in a callback, cannot go on: ZeroDivisionError: ' \
           'injected fault; stopping every node of the process' in output, output
    assert 'in on_input' in output          # the traceback
    reports = [status for array in diagnostics.snapshot() for status in array.status
               if status.name == '/suspension_controller: composed']
    assert reports, [s.name for a in diagnostics.snapshot() for s in a.status]
    assert level_of(reports[-1].level) == 2            # ERROR
    assert 'injected fault' in reports[-1].message
    # the plant had run: it was stopped, not silently left running or lost
    assert 'graph connected: running' in output


@pytest.mark.realtime
def test_composed_realtime_runs_5s_at_1khz(tmp_path, domain_id):
    """The composed graph on the wall clock: every step taken, the loop closed on most."""
    scenario = scenario_copy(PAPER, tmp_path / 'paper_realtime.yaml', {
        'suspension_plant': {'clock_mode': 'realtime', 'duration': 5.0,
                             'realtime_max_lag': 30.0, 'command_timeout': 0.2,
                             'realtime_max_late': 1.0}})   # printed, not held here
    logs = tmp_path / 'logs'
    result = subprocess.run(
        [SUSPENSION, 'bringup', str(scenario), '--composed', '--mode', 'active',
         '--domain-id', str(domain_id), '--log-dir', str(logs)],
        capture_output=True, text=True, timeout=RUN_TIMEOUT, stdin=subprocess.DEVNULL)
    assert result.returncode == 0, result.stdout + result.stderr
    log = (logs / 'composed.log').read_text()
    steps, wall, stale, late, lag = realtime_summary(log)
    print(f'composed realtime: {steps} steps in {wall:.3f} s, {late} late, {stale} without '
          f'a command, largest lag {lag:.1f} ms')
    # As test_graph_realtime holds the separate processes: every step taken at 30 % of the
    # rate at least, a fresh command on most steps (one process: each step's messages are
    # taken in the same wake-up; what this machine achieves is printed).
    assert steps == 5001
    assert steps / wall > 300.0
    assert stale < 0.2 * steps
    assert processes_on_domain(domain_id) == []
