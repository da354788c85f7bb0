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

import os
from pathlib import Path
import signal
import subprocess
import threading
import time

from active_suspension.nodes import common
from active_suspension.nodes import executor as executor_module
from active_suspension.nodes.composed import (
    ComposedExecutor, intra_process_choice, INTRA_PROCESS_VARIABLE)
from active_suspension.nodes.executor import (
    DRAIN, EXECUTOR_VARIABLE, LeanExecutor, make_executor, middleware_priority,
    realtime_priority, REALTIME_PRIORITY_VARIABLE, take_polled)
import numpy as np
import pytest
import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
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


def test_a_polled_subscription_is_read_when_its_node_asks_and_does_not_wake_it(monkeypatch):
    # The realtime plant reads its road samples and commands at each step (take_polled):
    # the executor does not wait on them, so a message there wakes nothing and calls no
    # callback, and take_polled takes every waiting one in order, in the caller's callback.
    # Setting polled_subscriptions back (and waking the executor) waits on it again.
    # (rclpy's own path, every POLL, takes from every subscription: POLL made long here.)
    monkeypatch.setattr(executor_module, 'POLL', 30.0)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=private_domain_id())
    node = Node('lean_polled', context=context)
    sender = Node('lean_polled_sender', context=context)
    publisher = sender.create_publisher(Int64, 'polled', QOS)
    received, ticks = [], []
    subscription = node.create_subscription(Int64, 'polled',
                                            lambda m: received.append(m.data), QOS)
    executor = LeanExecutor(context=context)
    executor.add_node(node)
    try:
        assert wait_for(lambda: publisher.get_subscription_count() == 1, 10.0)
        node.polled_subscriptions = (subscription,)
        executor.wake()
        executor.spin_once(timeout_sec=0.0)     # the first call is rclpy's own path
        for number in range(5):
            publisher.publish(Int64(data=number))
        time.sleep(0.3)                         # delivered to the reader's history
        start = time.monotonic()
        executor.spin_once(timeout_sec=0.2)     # not ended by the waiting messages
        assert time.monotonic() - start >= 0.18 and received == []
        timer = node.create_timer(0.01, lambda: ticks.append(take_polled(
            node.polled_subscriptions)))
        assert spin_until(executor, lambda: ticks)
        assert received == list(range(5)) and ticks[0] == 5
        node.destroy_timer(timer)
        node.polled_subscriptions = ()
        executor.wake()
        publisher.publish(Int64(data=5))
        assert spin_until(executor, lambda: received[-1:] == [5], 5.0)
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


def test_the_environment_chooses_the_realtime_priority():
    assert realtime_priority({}) is None and realtime_priority({REALTIME_PRIORITY_VARIABLE: ''})\
        is None and realtime_priority({REALTIME_PRIORITY_VARIABLE: '0'}) is None
    assert realtime_priority({REALTIME_PRIORITY_VARIABLE: ' 50 '}) == 50
    for text in ('high', '100', '-1', '5.5'):
        with pytest.raises(ValueError, match=f'{REALTIME_PRIORITY_VARIABLE}=.{text}.: a '
                                             'SCHED_FIFO priority is an integer from 1 to 99'):
            realtime_priority({REALTIME_PRIORITY_VARIABLE: text})


def scheduling_of_threads(pid):
    """Return {thread id: (policy, realtime priority)} of process ``pid`` (/proc)."""
    result = {}
    for task in os.listdir(f'/proc/{pid}/task'):
        try:
            with open(f'/proc/{pid}/task/{task}/stat') as stat:
                fields = stat.read().rsplit(')', 1)[1].split()
        except OSError:         # the thread ended
            continue
        result[int(task)] = (int(fields[38]), int(fields[37]))  # stat's fields 41 and 40
    return result


def test_the_middleware_threads_run_one_priority_below_the_loop_and_never_below_one():
    assert [middleware_priority(n) for n in (1, 2, 50, 99)] == [1, 1, 49, 98]


@pytest.mark.parametrize('command', [['road_profile'], ['composed', '--nodes', 'road_profile']],
                         ids=['node', 'composed'])
def test_a_node_asked_for_realtime_priority_runs_its_executor_at_it_the_rest_one_below(
        tmp_path, command):
    environment = ros_environment(private_domain_id(), tmp_path / 'ros_log')
    environment[REALTIME_PRIORITY_VARIABLE] = '7'
    process = subprocess.Popen([find_executable(command[0])] + command[1:],
                               stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True, env=environment,
                               cwd=tmp_path, stdin=subprocess.DEVNULL)
    try:
        output = ''
        while 'realtime scheduling' not in output:
            line = process.stdout.readline()
            assert line, output
            output += line
        # the node made (its DDS participant's threads), they inherited the policy one
        # below the priority asked for; the thread that spins the executor (the main
        # thread, its id the process's) was raised to it then
        assert wait_for(lambda: len(scheduling_of_threads(process.pid)) > 8
                        and scheduling_of_threads(process.pid).get(process.pid)
                        == (os.SCHED_FIFO, 7), 30.0), (output, scheduling_of_threads(
                            process.pid))
        threads = scheduling_of_threads(process.pid)
        assert threads.pop(process.pid) == (os.SCHED_FIFO, 7)
        assert set(threads.values()) == {(os.SCHED_FIFO, 6)}, threads
        assert f'SCHED_FIFO priority 7 ({REALTIME_PRIORITY_VARIABLE}) for the executor, 6 ' \
            'for the middleware threads' in output
    finally:
        process.send_signal(signal.SIGINT)
        rest, _ = process.communicate(timeout=30.0)
    assert process.returncode == 0, output + rest
    assert set(scheduling_of_threads(os.getpid()).values()) != {(os.SCHED_FIFO, 7)}


def test_a_node_refuses_a_realtime_priority_it_may_not_have_in_one_line(tmp_path):
    # without CAP_SYS_NICE (setpriv drops it, as an unprivileged user has none) and with no
    # rtprio limit, SCHED_FIFO is not allowed: one line, the way to allow it, exit code 2
    environment = ros_environment(private_domain_id(), tmp_path / 'ros_log')
    environment[REALTIME_PRIORITY_VARIABLE] = '7'
    command = [find_executable('road_profile')]
    if os.geteuid() == 0:
        command = ['setpriv', '--inh-caps=-sys_nice', '--bounding-set=-sys_nice'] + command
    result = subprocess.run(command, capture_output=True, text=True, timeout=60.0,
                            env=environment, cwd=tmp_path, stdin=subprocess.DEVNULL,
                            preexec_fn=lambda: __import__('resource').setrlimit(
                                __import__('resource').RLIMIT_RTPRIO, (0, 0)))
    output = result.stdout + result.stderr
    assert result.returncode == common.EXIT_PARAMETER_ERROR, output
    assert 'Traceback' not in output, output
    lines = [line for line in output.splitlines() if 'invalid environment' in line]
    assert len(lines) == 1, output
    assert f'{REALTIME_PRIORITY_VARIABLE}=7: SCHED_FIFO priority 7 not allowed' in lines[0]
    assert 'CAP_SYS_NICE or an rtprio limit' in lines[0]


class Reader(Node):
    """A node taking ``topic`` as bytes (as the package's per-step inputs are), told after."""

    def __init__(self, name, context, topic='numbers', qos=QOS):
        super().__init__(name, context=context)
        self.received, self.told = [], 0
        self.subscription = self.create_subscription(
            Int64, topic, lambda data: self.received.append(deserialize_message(data, Int64)
                                                            .data), qos, raw=True)

    def after_messages(self):
        self.told += 1


def spin_until(executor, condition, timeout=10.0):
    """Spin ``executor`` until ``condition()``; return it."""
    end = time.monotonic() + timeout
    while not condition() and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
    return condition()


def test_composed_executor_hands_messages_to_the_process_s_own_nodes():
    # The composed process's nodes get each other's messages without DDS (IntraProcess):
    # every message, once, in order, as bytes or as messages published; DDS carries them
    # only for a reader the process does not link (here a node outside the executor).
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=private_domain_id())
    reader = Reader('intra_reader', context)
    sender = Node('intra_sender', context=context)
    publisher = sender.create_publisher(Int64, 'numbers', QOS)
    outsider = Node('intra_outsider', context=context)
    executor = ComposedExecutor(context=context)
    executor.add_node(reader)
    executor.add_node(sender)
    try:
        assert wait_for(lambda: publisher.get_subscription_count() == 1, 10.0)
        executor.spin_once(timeout_sec=0.0)             # builds the wait set, links
        assert 'publish' in vars(publisher)
        for number in range(100):
            publisher.publish(Int64(data=number) if number % 2 else
                              serialize_message(Int64(data=number)))
        assert spin_until(executor, lambda: len(reader.received) >= 100)
        assert reader.received == list(range(100)) and reader.told > 0
        time.sleep(0.2)
        assert reader.subscription.handle.take_message(Int64, True) is None     # not via DDS
        # a reader outside the executor: DDS as well; the process's reader still gets one
        # copy of each (the one DDS brings back is dropped)
        seen = []
        outsider.create_subscription(Int64, 'numbers', lambda m: seen.append(m.data), QOS)
        assert wait_for(lambda: publisher.get_subscription_count() == 2, 10.0)
        for number in range(100, 150):
            publisher.publish(Int64(data=number))
        assert spin_until(executor, lambda: len(reader.received) >= 150)
        outside = SingleThreadedExecutor(context=context)
        outside.add_node(outsider)
        end = time.monotonic() + 10.0
        while len(seen) < 50 and time.monotonic() < end:
            outside.spin_once(timeout_sec=0.05)
        for _ in range(20):
            executor.spin_once(timeout_sec=0.01)        # the copies DDS brought back
        assert seen == list(range(100, 150))
        assert reader.received == list(range(150)), reader.received[100:]
        assert not any(link.recent for link in executor.intra._links)
    finally:
        executor.shutdown()
        assert 'publish' not in vars(publisher)         # rclpy's own path again
        rclpy.shutdown(context=context)


def test_the_process_links_only_what_dds_would_match():
    # A best-effort publisher does not reach a reliable subscription (DDS would not match
    # them); a subscription taking messages as objects gets them through DDS; with
    # ACTIVE_SUSPENSION_INTRA_PROCESS=off nothing is linked.
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=private_domain_id())
    best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    reliable = Reader('intra_reliable', context, topic='loose')
    objects = []
    sender = Node('intra_loose_sender', context=context)
    sender.create_subscription(Int64, 'loose', lambda m: objects.append(m.data), best_effort)
    publisher = sender.create_publisher(Int64, 'loose', best_effort)
    executor = ComposedExecutor(context=context)
    executor.add_node(reliable)
    executor.add_node(sender)
    try:
        assert wait_for(lambda: publisher.get_subscription_count() == 1, 10.0)
        executor.spin_once(timeout_sec=0.0)
        assert not executor.intra._links        # DDS for both (noted, taken at once)
        for number in range(5):
            publisher.publish(Int64(data=number))
        assert spin_until(executor, lambda: len(objects) == 5)
        assert objects == list(range(5)) and reliable.received == []
    finally:
        executor.shutdown()
        rclpy.shutdown(context=context)
    assert intra_process_choice({}) and intra_process_choice({INTRA_PROCESS_VARIABLE: 'ON'})
    assert not intra_process_choice({INTRA_PROCESS_VARIABLE: 'off'})
    with pytest.raises(ValueError, match=f'{INTRA_PROCESS_VARIABLE}=.no.: not one of on, off'):
        intra_process_choice({INTRA_PROCESS_VARIABLE: 'no'})


def test_messages_queued_for_a_destroyed_subscription_are_dropped_the_others_kept():
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=private_domain_id())
    first, second = Reader('intra_first', context), Reader('intra_second', context)
    sender = Node('intra_sender_2', context=context)
    publisher = sender.create_publisher(Int64, 'numbers', QOS)
    executor = ComposedExecutor(context=context)
    for node in (first, second, sender):
        executor.add_node(node)
    try:
        assert wait_for(lambda: publisher.get_subscription_count() == 2, 10.0)
        executor.spin_once(timeout_sec=0.0)
        for number in range(3):
            publisher.publish(Int64(data=number))
        first.destroy_subscription(first.subscription)  # queued for it: dropped
        assert spin_until(executor, lambda: len(second.received) == 3)
        assert first.received == [] and second.received == [0, 1, 2]
        assert 'publish' in vars(publisher)             # linked again, to the second only
        publisher.publish(Int64(data=3))
        assert spin_until(executor, lambda: len(second.received) == 4)
    finally:
        executor.shutdown()
        rclpy.shutdown(context=context)


def test_bringup_gives_its_nodes_the_realtime_priority_asked_for(monkeypatch):
    from active_suspension.cli.bringup import graph_environment
    monkeypatch.setenv(REALTIME_PRIORITY_VARIABLE, '60')   # bringup's own: not the nodes'
    assert REALTIME_PRIORITY_VARIABLE not in graph_environment(150)
    assert graph_environment(150, 30)[REALTIME_PRIORITY_VARIABLE] == '30'
    paper = str(Path(__file__).resolve().parents[1] / 'config' / 'paper_bump.yaml')
    result = subprocess.run([find_executable('suspension'), 'bringup', paper,
                             '--realtime-priority', '100'], capture_output=True, text=True,
                            timeout=60.0)
    assert result.returncode == 2, result.stdout + result.stderr
    assert result.stderr.strip() == ('suspension bringup: error: --realtime-priority: 100 is '
                                     'not a SCHED_FIFO priority (1-99)')


def test_a_peer_slow_to_answer_is_heard_on_the_client_asked_first():
    # A loaded peer answers the first request after the asker's log period: the asker has
    # asked again on a new client by then, and the peer answers that one with nothing (it
    # does not match yet: here, an empty answer). The first client's answer is the one
    # taken; destroyed with its client, it was lost (the restarted estimator of
    # test_fault_inputs_graph went unanswered for 5 s under load).
    from rcl_interfaces.msg import ParameterType, ParameterValue
    from rcl_interfaces.srv import GetParameters
    from active_suspension.params import Param, ParamTable
    table = ParamTable('peer', [Param('gain', float, 1.0, 'a gain', 0.0, 10.0)])
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=private_domain_id())
    requests = []

    def answer(request, response):
        requests.append(time.monotonic())
        if len(requests) == 1:
            time.sleep(0.8)         # beyond the asker's log period (0.5 s)
            response.values = [ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                              double_value=2.5)]
        else:
            time.sleep(0.3)         # after the first answer has arrived
        return response

    peer = Node('standing_in_for_the_peer', context=context, start_parameter_services=False)
    peer.create_service(GetParameters, 'peer/get_parameters', answer)
    asker = Node('asker', context=context, start_parameter_services=False)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(peer)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    try:
        start = time.monotonic()
        values = common.fetch_parameters(asker, 'peer', table, log_period=0.5, timeout=10.0)
        # the first request's answer, after the log period (the asker had asked again on
        # a new client by then; whether that request reached the peer before the answer
        # came depends on the load: the new client is matched first)
        assert values == {'gain': 2.5}
        assert time.monotonic() - start >= 0.8
    finally:
        executor.shutdown(timeout_sec=1.0)
        rclpy.shutdown(context=context)
        thread.join(5.0)
