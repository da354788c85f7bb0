# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
A node stops within its grace after SIGINT, whatever it is doing (nodes/common.py run_node).

* busy taking and answering messages (road_profile under a /clock flood): exit code 0, at
  once (before: Ctrl-C raised inside rclpy's message conversion, exit code 1, once in 30
  stops of a loaded graph);
* still in its ``__init__``, waiting for a peer (the controller asking for the plant's
  parameters): exit code 0, at once (rclpy's signal handler wakes its wait);
* stuck in native code that holds the GIL (Fast DDS destroying the node's participant, seen
  once in 30 stops under load, SIGKILLed after 20 s): the teardown deadline ends the process
  as Ctrl-C ends a program, exit status -SIGINT, after ``TEARDOWN_TIMEOUT``.

"""

from pathlib import Path
import signal
import subprocess
import sys
import threading
import time

from active_suspension.nodes.common import TEARDOWN_TIMEOUT
from builtin_interfaces.msg import Time as TimeMessage
import pytest
from ros_process import wait_for
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

pytestmark = pytest.mark.slow

PAPER = Path(__file__).resolve().parents[1] / 'config' / 'paper_bump.yaml'
STOP_WITHIN = 2.0  # [s] wall, from SIGINT to the exit, on a loaded machine
STARTS = 2

STUCK = """
import ctypes, sys, time
from active_suspension.nodes.common import _interrupt_after
disarm = _interrupt_after({deadline})
if sys.argv[1] == 'disarm':
    disarm()
ctypes.PyDLL(None).sleep(3)   # native code holding the GIL, as a hung DDS teardown
print('survived', flush=True)
"""


def stopped_within(process, timeout):
    """Send SIGINT; return (exit code, seconds it took), None for the code on a timeout."""
    start = time.monotonic()
    process.process.send_signal(signal.SIGINT)
    try:
        code = process.wait(timeout)
    except subprocess.TimeoutExpired:
        code = None
    return code, time.monotonic() - start


@pytest.mark.parametrize('arm', ['hang', 'disarm'])
def test_the_teardown_deadline_ends_a_process_stuck_in_native_code(arm):
    start = time.monotonic()
    result = subprocess.run([sys.executable, '-c', STUCK.format(deadline=0.5), arm],
                            capture_output=True, text=True, timeout=30)
    elapsed = time.monotonic() - start
    if arm == 'hang':
        assert result.returncode == -signal.SIGINT, result.stderr
        assert 'survived' not in result.stdout and elapsed < 2.9
    else:
        assert result.returncode == 0 and 'survived' in result.stdout, result.stderr
    assert 0.5 < TEARDOWN_TIMEOUT < 10.0   # well within bringup's STOP_TIMEOUT


def test_a_node_busy_with_messages_stops_at_once_on_sigint(launcher, probe):
    clock = probe.node.create_publisher(Clock, '/clock', 10)
    answers = []
    probe.node.create_subscription(JointState, '/road/profile', answers.append, 1000)
    flooding = threading.Event()

    def flood():
        tick = 0
        while flooding.is_set():
            tick += 1_000_000
            clock.publish(Clock(clock=TimeMessage(sec=tick // 10 ** 9,
                                                  nanosec=tick % 10 ** 9)))
            time.sleep(0.0002)

    for start in range(STARTS):
        road = launcher.start('road_profile', PAPER, {'use_sim_time': True})
        answered = len(answers)
        flooding.set()
        thread = threading.Thread(target=flood, daemon=True)
        thread.start()
        try:
            assert wait_for(lambda: len(answers) > answered + 200 or not road.running,
                            30.0), road.describe()
            code, took = stopped_within(road, 15.0)
        finally:
            flooding.clear()
            thread.join()
        assert code == 0 and took < STOP_WITHIN, (start, took, road.describe())


def test_a_node_waiting_for_its_peer_stops_at_once_on_sigint(launcher, probe):
    # the controller asks the plant for its parameters in __init__; no plant runs
    for start in range(STARTS):
        controller = launcher.start('controller', PAPER, {'use_sim_time': True})
        assert wait_for(lambda: 'suspension_controller' in probe.node.get_node_names()
                        or not controller.running, 30.0), controller.describe()
        time.sleep(0.5)     # in fetch_parameters by now
        code, took = stopped_within(controller, 15.0)
        assert code == 0 and took < STOP_WITHIN, (start, took, controller.describe())


def test_a_signal_handled_late_does_not_replace_the_end_of_a_wait_for_a_peer():
    # A SIGTERM delivered to a DDS thread runs the Python handler on the main thread later,
    # after rclpy shut the context down and the wait for the peer ended: a KeyboardInterrupt
    # raised then replaced the WaitStopped that names the peer, and the node ended silently
    # with exit code 0 (CI, under load). In such a wait the handler only sets the flag.
    from active_suspension.nodes import common
    previous = {number: signal.getsignal(number) for number in (signal.SIGINT, signal.SIGTERM)}
    before = common._STOP
    try:
        stop = common._StopRequest()
        stop.waiting = '/car/suspension_plant/get_parameters (the suspension_plant node)'
        stop._handle(signal.SIGTERM, None)          # no KeyboardInterrupt: the wait ends
        assert stop.requested and common._stopping()
        assert stop.describe_wait() == ('stopped while waiting for /car/suspension_plant/'
                                        'get_parameters (the suspension_plant node) by '
                                        'SIGTERM: not started')
        stop = common._StopRequest()                # a start-up in no such wait: interrupted
        with pytest.raises(KeyboardInterrupt):
            stop._handle(signal.SIGINT, None)
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)
        common._STOP = before
