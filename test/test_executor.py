# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The nodes' executor (``active_suspension.nodes.executor``).

In one process, over DDS (no intra-process shortcut): subscriptions get every message in
order, timers fire, a service and a client get their request and response through rclpy's
own path, and a subscription created while the executor spins is waited on from then on
(the kept wait set is rebuilt). ``ACTIVE_SUSPENSION_EXECUTOR`` chooses the executor; a value
it does not know stops a node at start-up with one line and exit code 1. The graph tests
(test_graph_lockstep.py and the others) run every node in it.

"""

import subprocess
import threading
import time

from active_suspension.nodes import common
from active_suspension.nodes.executor import (
    DRAIN, EXECUTOR_VARIABLE, LeanExecutor, make_executor)
import numpy as np
import pytest
import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ros_process import find_executable, private_domain_id, ros_environment, wait_for
from std_msgs.msg import Int64
from std_srvs.srv import Trigger

QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


def test_the_environment_chooses_the_executor():
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=private_domain_id())
    try:
        assert type(make_executor({}, context)) is LeanExecutor
        assert type(make_executor({EXECUTOR_VARIABLE: 'lean'}, context)) is LeanExecutor
        assert type(make_executor({EXECUTOR_VARIABLE: 'rclpy'}, context)) is SingleThreadedExecutor
        with pytest.raises(ValueError, match=f'{EXECUTOR_VARIABLE}=.fast.: not one of'):
            make_executor({EXECUTOR_VARIABLE: 'fast'}, context)
    finally:
        rclpy.shutdown(context=context)


def test_lean_executor_runs_subscriptions_timers_services_and_new_entities():
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=private_domain_id())
    server = Node('lean_server', context=context)
    client_node = Node('lean_client', context=context)
    received, late, ticks = [], [], []
    server.create_subscription(Int64, 'numbers', lambda m: received.append(m.data), QOS)
    server.create_timer(0.01, lambda: ticks.append(time.monotonic()))
    server.create_service(Trigger, 'trigger', lambda request, response: setattr(
        response, 'success', True) or setattr(response, 'message', 'served') or response)
    publisher = client_node.create_publisher(Int64, 'numbers', QOS)
    client = client_node.create_client(Trigger, 'trigger')
    executor = LeanExecutor(context=context)
    executor.add_node(server)
    executor.add_node(client_node)

    def spin():
        try:
            executor.spin()
        except ExternalShutdownException:
            pass

    spinner = threading.Thread(target=spin, daemon=True)
    spinner.start()
    try:
        assert wait_for(lambda: publisher.get_subscription_count() == 1, 10.0)
        for number in range(500):
            publisher.publish(Int64(data=number))
            time.sleep(0.0005)
        assert wait_for(lambda: len(received) == 500, 10.0), len(received)
        assert received == list(range(500))            # every message, in order
        assert len(ticks) > 10                          # the 10 ms timer kept firing
        assert client.wait_for_service(timeout_sec=10.0)
        for _ in range(3):                              # services answer every time
            future = client.call_async(Trigger.Request())
            assert wait_for(future.done, 10.0)
            assert future.result().message == 'served'
        # A subscription created while spinning is taken from too, on the fast path (the
        # kept wait set is rebuilt with it; rclpy's own path, every POLL, would hide a miss).
        subscription = server.create_subscription(
            Int64, 'later', lambda m: late.append(m.data), QOS)
        assert wait_for(lambda: any(entry[0] is subscription
                                    for entry in executor._subscriptions), 10.0)
        later = client_node.create_publisher(Int64, 'later', QOS)
        assert wait_for(lambda: later.get_subscription_count() == 1, 10.0)
        later.publish(Int64(data=7))
        assert wait_for(lambda: late == [7], 10.0), late
    finally:
        executor.shutdown()
        rclpy.shutdown(context=context)
        spinner.join(timeout=5.0)
    assert not spinner.is_alive()


class Batched(Node):
    """A node told after each wake-up that took its messages (as a step node is)."""

    def __init__(self, context):
        super().__init__('lean_batched', context=context)
        self.received, self.wake_ups = [], []
        self.create_subscription(Int64, 'burst', lambda m: self.received.append(m.data), QOS)

    def after_messages(self):
        self.wake_ups.append(len(self.received))


def test_a_wake_up_takes_what_waits_and_tells_the_node_once():
    # A node that fell behind reads up to DRAIN messages a wake-up, in order, and is told
    # after each wake-up (a realtime step node then sends the newest step it computed).
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=private_domain_id())
    node = Batched(context)
    sender = Node('lean_sender', context=context)
    publisher = sender.create_publisher(Int64, 'burst', QOS)
    executor = LeanExecutor(context=context)
    executor.add_node(node)
    try:
        assert wait_for(lambda: publisher.get_subscription_count() == 1, 10.0)
        executor.spin_once(timeout_sec=0.0)     # the first call is rclpy's own path
        count = 3 * DRAIN + 5
        for number in range(count):
            publisher.publish(Int64(data=number))
        time.sleep(0.5)                         # delivered to the reader's history
        calls = 0
        while len(node.received) < count and calls < 50:
            executor.spin_once(timeout_sec=1.0)
            calls += 1
        assert node.received == list(range(count))
        # each wake-up took a whole drain (rclpy's own path, every POLL, takes one)
        taken = np.diff([0] + node.wake_ups)
        assert max(taken) == DRAIN and calls <= 8, (taken, calls)
        assert node.wake_ups[-1] == count       # told after the last one too
    finally:
        executor.shutdown()
        rclpy.shutdown(context=context)


def test_a_callback_that_destroys_its_subscription_ends_the_drain():
    # The handle is held through the wake-up, so rclpy destroys the subscription after it:
    # without the end of the drain, the callback would get every message still waiting.
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=private_domain_id())
    node = Node('lean_once', context=context)
    sender = Node('lean_once_sender', context=context)
    publisher = sender.create_publisher(Int64, 'once', QOS)
    received = []

    def once(message):
        received.append(message.data)
        node.destroy_subscription(subscription)

    subscription = node.create_subscription(Int64, 'once', once, QOS)
    executor = LeanExecutor(context=context)
    executor.add_node(node)
    try:
        assert wait_for(lambda: publisher.get_subscription_count() == 1, 10.0)
        executor.spin_once(timeout_sec=0.0)     # the first call is rclpy's own path
        for number in range(10):
            publisher.publish(Int64(data=number))
        time.sleep(0.5)
        for _ in range(5):
            executor.spin_once(timeout_sec=0.2)
        assert received == [0]
    finally:
        executor.shutdown()
        rclpy.shutdown(context=context)


def test_a_node_refuses_an_unknown_executor_in_one_line(tmp_path):
    environment = ros_environment(private_domain_id(), tmp_path / 'ros_log')
    environment[EXECUTOR_VARIABLE] = 'fast'
    result = subprocess.run([find_executable('road_profile')], capture_output=True, text=True,
                            timeout=60.0, env=environment, cwd=tmp_path,
                            stdin=subprocess.DEVNULL)
    output = result.stdout + result.stderr
    assert result.returncode == common.EXIT_PARAMETER_ERROR, output
    assert 'Traceback' not in output, output
    lines = [line for line in output.splitlines() if 'invalid environment' in line]
    assert len(lines) == 1 and f"{EXECUTOR_VARIABLE}='fast'" in lines[0], output
