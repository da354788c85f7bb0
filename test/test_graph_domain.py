# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Strangers on the domain (a second graph, a flood of valid-looking inputs), and no clock.

A lockstep run either equals the offline simulator exactly or ``suspension bringup`` exits
non-zero naming the foreign publisher; never a different number with exit 0:

* a second ``bringup`` on a domain where a graph runs refuses to start, and the first one
  is not disturbed;
* two bringups started together on one domain (``--shared-domain``) each end correctly or
  stop with the reason;
* a second process publishing JointState on ``road/profile`` and ``actuator/command`` at
  full speed during a run, stamped after ``/clock`` or after the wall clock, with or
  without a liveliness lease: it is matched, and the run stops naming it;
* a realtime plant with the other nodes on ``use_sim_time``: they say that nothing
  publishes ``/clock``, and the plant's run (no command at all) ends untrusted, exit 3.

"""

import functools
import json
from pathlib import Path
import subprocess
import sys
import threading
import time

from active_suspension.contract import EXIT_UNTRUSTED, LIVELINESS_LEASE, UNTRUSTED_LOG
from active_suspension.nodes.messages import joint_state
from active_suspension.protocol.publishers import NO_CLOCK_LOG
from active_suspension.sim.offline import simulate
import numpy as np
import pytest
from rclpy.duration import Duration
from rclpy.qos import LivelinessPolicy, QoSProfile, ReliabilityPolicy
from ros_process import GraphProbe, private_domain_id, scenario_copy, wait_for
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

pytestmark = pytest.mark.slow

PAPER = Path(__file__).resolve().parents[1] / 'config' / 'paper_bump.yaml'
SUSPENSION = str(Path(sys.prefix) / 'bin' / 'suspension')
DURATION = 1.5  # [s] simulated
FIRST_DURATION = 8.0  # [s] simulated: the graph the second bringup finds
RUN_TIMEOUT = 150.0  # [s] wall
POINTS = ('front', 'center', 'rear')


def start_bringup(scenario, domain_id, tmp_path, tag, *extra, duration=DURATION):
    """Start ``suspension bringup`` (active, ``duration``) as a process; return it."""
    return subprocess.Popen(
        [SUSPENSION, 'bringup', str(scenario), '--mode', 'active', '--duration',
         str(duration), '--domain-id', str(domain_id), '--log-dir', str(tmp_path / tag),
         '--summary', str(tmp_path / f'{tag}.json'), *extra],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL)


def finish(process):
    """Wait for a bringup process; return (exit code, stdout, stderr)."""
    try:
        stdout, stderr = process.communicate(timeout=RUN_TIMEOUT)
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    return process.returncode, stdout, stderr


@functools.lru_cache(maxsize=None)
def peaks_offline(directory, duration):
    """Return the offline run's active peaks of the paper's scenario over ``duration``."""
    short = scenario_copy(PAPER, Path(directory) / f'paper_{duration:g}.yaml',
                          {'suspension_plant': {'duration': duration}})
    peaks = simulate(short, 'active').summary['peak_abs']
    return {point: peaks[f'z_{point}'] for point in POINTS}


@pytest.fixture(scope='module')
def offline_peaks(tmp_path_factory):
    return peaks_offline(str(tmp_path_factory.mktemp('offline')), DURATION)


def assert_correct_or_stopped(code, stdout, stderr, summary_file, offline_peaks):
    """Check a run: exit 0 with the offline peaks, or exit 3 with its reason (returned)."""
    summary = json.loads(Path(summary_file).read_text())
    if code == 0:
        for point in POINTS:
            np.testing.assert_allclose(summary['peak_abs_displacement'][point],
                                       offline_peaks[point], rtol=1e-8)
        return 'correct'
    assert code == 3, (code, stdout, stderr)
    assert summary['failure'] and 'no result' in stderr, (summary, stderr)
    return summary['failure']


def test_a_second_bringup_on_a_busy_domain_refuses_and_the_first_is_undisturbed(
        tmp_path, offline_peaks):
    domain_id = 100 + private_domain_id()
    # long enough to be running while the second bringup looks (3 s of discovery)
    first = start_bringup(PAPER, domain_id, tmp_path, 'first', duration=FIRST_DURATION)
    try:
        plant_log = tmp_path / 'first' / 'plant.log'
        assert wait_for(lambda: first.poll() is not None or (
            plant_log.exists() and 'graph connected' in plant_log.read_text()), 60.0)
        assert first.poll() is None, finish(first)
        second = subprocess.run(
            [SUSPENSION, 'bringup', str(PAPER), '--duration', '1', '--domain-id',
             str(domain_id)], capture_output=True, text=True, timeout=60.0,
            stdin=subprocess.DEVNULL)
        assert second.returncode == 3, second.stdout + second.stderr
        # naming the nodes it found (discovery may have listed some of the four by then)
        assert f'ROS_DOMAIN_ID {domain_id} has a graph of the package running (/' in \
            second.stderr, second.stderr
        assert 'starting' not in second.stdout      # no node of its own started
    finally:
        code, stdout, stderr = finish(first)
    assert assert_correct_or_stopped(
        code, stdout, stderr, tmp_path / 'first.json',
        peaks_offline(str(tmp_path), FIRST_DURATION)) == 'correct', stderr


def test_two_bringups_started_together_on_one_domain_never_print_a_wrong_number(
        tmp_path, offline_peaks):
    domain_id = 100 + private_domain_id()
    runs = [start_bringup(PAPER, domain_id, tmp_path, tag, '--shared-domain')
            for tag in ('a', 'b')]
    outcomes = [assert_correct_or_stopped(*finish(process), tmp_path / f'{tag}.json',
                                          offline_peaks)
                for process, tag in zip(runs, ('a', 'b'))]
    print(f'\ntwo graphs on ROS_DOMAIN_ID {domain_id}: {outcomes}')
    # each ends correct or stopped with its reason (a graph left behind by one that stopped
    # has been seen not to discover its own nodes again: its timeout says what it waits for)
    for outcome in outcomes:
        assert outcome == 'correct' or 'foreign publisher on' in outcome or \
            outcome.startswith('timeout: '), outcomes


LEASED = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                    liveliness=LivelinessPolicy.AUTOMATIC,
                    liveliness_lease_duration=Duration(seconds=LIVELINESS_LEASE))
PLAIN = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


@pytest.mark.parametrize('qos, stamps', [(LEASED, 'clock'), (LEASED, 'wall'), (PLAIN, 'clock')],
                         ids=['plant-qos-clock-stamps', 'plant-qos-wall-stamps',
                              'default-qos-clock-stamps'])
def test_a_flood_of_foreign_inputs_stops_the_run_or_leaves_it_exact(
        tmp_path, offline_peaks, qos, stamps):
    domain_id = 100 + private_domain_id()
    probe = GraphProbe(domain_id, name='stranger')
    try:
        latest = {'clock': None}
        probe.node.create_subscription(
            Clock, '/clock', lambda m: latest.update(clock=m.clock),
            QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
        publishers = [probe.node.create_publisher(JointState, topic, qos)
                      for topic in ('/road/profile', '/actuator/command')]
        run = start_bringup(PAPER, domain_id, tmp_path, 'run')
        assert wait_for(lambda: latest['clock'] is not None or run.poll() is not None, 90.0)
        stop = threading.Event()
        sent = [0]

        def flood():
            # valid-looking values: a 2 cm road and 500 N commands
            while not stop.is_set() and time.monotonic() < start + 5.0:
                stamp = latest['clock'] if stamps == 'clock' else \
                    probe.node.get_clock().now().to_msg()
                road = joint_state(('front', 'rear'), 0, position=[0.02] * 2,
                                   velocity=[0.0] * 2)
                command = joint_state(('front', 'rear'), 0, effort=[500.0] * 2)
                if stamp is not None:
                    road.header.stamp = command.header.stamp = stamp
                publishers[0].publish(road)
                publishers[1].publish(command)
                sent[0] += 2

        start = time.monotonic()
        thread = threading.Thread(target=flood, daemon=True)
        thread.start()
        code, stdout, stderr = finish(run)
        stop.set()
        thread.join(10.0)
    finally:
        probe.shutdown()
    outcome = assert_correct_or_stopped(code, stdout, stderr, tmp_path / 'run.json',
                                        offline_peaks)
    print(f'\nflood of {sent[0]} messages ({stamps} stamps): {outcome}')
    # lockstep: every publisher matches (no lease asked for), the run stops naming it
    assert code == 3 and 'foreign publisher on' in outcome and '/stranger' in outcome, \
        (outcome, stderr)


def test_nodes_on_sim_time_without_a_clock_say_so_and_the_run_is_not_trusted(
        launcher, tmp_path):
    # A realtime plant publishes no /clock; the other nodes left on use_sim_time (as for
    # a lockstep graph) stand still: no estimate, no command, a passive run that looked
    # like a result with exit 0 before.
    scenario = scenario_copy(PAPER, tmp_path / 'realtime.yaml', {
        'suspension_plant': {'clock_mode': 'realtime', 'duration': 4.0,
                             'realtime_max_lag': 30.0, 'realtime_max_late': 1.0}})
    nodes = {name: launcher.start(name, scenario, {'use_sim_time': True})
             for name in ('road_profile', 'estimator', 'controller')}
    plant = launcher.start('plant', scenario)
    assert wait_for(lambda: not plant.running, 90.0), plant.describe()
    assert plant.wait(5.0) == EXIT_UNTRUSTED, plant.describe()
    assert f'{UNTRUSTED_LOG} no actuator/command in the whole run' in plant.output, \
        plant.output
    for name, process in nodes.items():
        assert wait_for(lambda: NO_CLOCK_LOG in process.output, 20.0), process.describe()
