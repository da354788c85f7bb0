# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
A lossy, jittery transport between nodes, for fault tests: ``python fault_relay.py ...``.

Each ``--pair TYPE:FROM:TO`` (TYPE ``Imu`` or ``JointState``) subscribes ``FROM`` and
republishes on ``TO``: every message is dropped with probability ``--drop`` (a seeded
``random.Random``, so a run's drop pattern is reproducible from ``--seed``), the others
are each delayed by ``uniform(0, --jitter)`` seconds of their own, independently: a
message may overtake the one before it (not forwarded in order). Reliable, keep-last
subscriptions and publishers as the package's own. The nodes are put between by
remapping (the plant's ``sensors/imu:=raw/sensors/imu``, the relay's pair
``Imu:raw/sensors/imu:sensors/imu``).

On Ctrl-C it prints, per pair, ``relay FROM -> TO: received R, dropped D, forwarded F,
reordered O, delay mean M ms`` and exits 0. ``--ros-args`` after the relay's own options
go to rclpy.

"""

import argparse
import heapq
import random
import sys
import threading
import time

from active_suspension.contract import LIVELINESS_LEASE
import rclpy
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import LivelinessPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState

TYPES = {'Imu': Imu, 'JointState': JointState}
DEPTH = 100


class Pair:
    """The counters of one relayed topic."""

    def __init__(self, source, target):
        self.source, self.target = source, target
        self.received = self.dropped = self.forwarded = self.reordered = 0
        self.delay_total = 0.0
        self.last_sent_sequence = -1

    def report(self):
        mean = 1e3 * self.delay_total / max(self.forwarded, 1)
        return (f'relay {self.source} -> {self.target}: received {self.received}, dropped '
                f'{self.dropped}, forwarded {self.forwarded}, reordered {self.reordered}, '
                f'delay mean {mean:.3f} ms')


class FaultRelay(Node):
    """Forwards messages of each pair with loss and jitter."""

    def __init__(self, pairs, drop, jitter, seed):
        super().__init__('fault_relay')
        self.drop, self.jitter = drop, jitter
        self.random = random.Random(seed)
        self.queue = []      # (due, sequence, pair index, message, publisher)
        self.condition = threading.Condition()
        self.sequence = 0
        self.pairs = []
        qos = QoSProfile(depth=DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        # what it forwards it offers as the package's nodes do: a liveliness lease, which
        # the plant's and the controller's inputs ask for (docs/faults.md)
        offered = QoSProfile(depth=DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                             liveliness=LivelinessPolicy.AUTOMATIC,
                             liveliness_lease_duration=Duration(seconds=LIVELINESS_LEASE))
        for type_name, source, target in pairs:
            message_type = TYPES[type_name]
            pair = Pair(source, target)
            publisher = self.create_publisher(message_type, target, offered)
            self.create_subscription(
                message_type, source,
                lambda message, p=pair, pub=publisher: self.on_message(p, pub, message), qos)
            self.pairs.append(pair)
        self.running = True
        self.sender = threading.Thread(target=self.send_loop, daemon=True)
        self.sender.start()

    def on_message(self, pair, publisher, message):
        """Drop the message or queue it with its own random delay."""
        pair.received += 1
        if self.random.random() < self.drop:
            pair.dropped += 1
            return
        delay = self.random.uniform(0.0, self.jitter)
        with self.condition:
            heapq.heappush(self.queue, (time.monotonic() + delay, self.sequence, pair,
                                        message, publisher, delay))
            self.sequence += 1
            self.condition.notify()

    def send_loop(self):
        """Publish every queued message at its due time, in order of due time."""
        while self.running:
            with self.condition:
                while self.running and not self.queue:
                    self.condition.wait(0.1)
                if not self.running:
                    return
                due = self.queue[0][0]
                wait = due - time.monotonic()
                if wait > 0:
                    self.condition.wait(wait)
                    continue
                _, sequence, pair, message, publisher, delay = heapq.heappop(self.queue)
            try:
                publisher.publish(message)
            except Exception:  # noqa: B902 (the context shut down under the thread)
                return
            pair.forwarded += 1
            pair.delay_total += delay
            if sequence < pair.last_sent_sequence:
                pair.reordered += 1
            pair.last_sent_sequence = max(pair.last_sent_sequence, sequence)

    def stop(self):
        """Stop the sending thread."""
        with self.condition:
            self.running = False
            self.condition.notify()
        self.sender.join(timeout=1.0)


def parse_arguments(argv):
    """Parse the relay's own options (those before ``--ros-args``)."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--pair', action='append', required=True, metavar='TYPE:FROM:TO')
    parser.add_argument('--drop', type=float, default=0.1, help='drop probability')
    parser.add_argument('--jitter', type=float, default=0.002,
                        help='largest added delay [s] (uniform from 0)')
    parser.add_argument('--seed', type=int, default=1)
    args = parser.parse_args(argv)
    args.pairs = [tuple(text.split(':')) for text in args.pair]
    for pair in args.pairs:
        if len(pair) != 3 or pair[0] not in TYPES:
            parser.error(f'--pair: expected TYPE:FROM:TO with TYPE in {sorted(TYPES)}')
    return args


def main(argv=None):
    """Run the relay until Ctrl-C; print its counters."""
    argv = list(sys.argv[1:] if argv is None else argv)
    split = argv.index('--ros-args') if '--ros-args' in argv else len(argv)
    args = parse_arguments(argv[:split])
    rclpy.init(args=['fault_relay'] + argv[split:])
    relay = FaultRelay(args.pairs, args.drop, args.jitter, args.seed)
    relay.get_logger().info(
        f'relaying {len(args.pairs)} topics: drop {args.drop:g}, jitter uniform 0-'
        f'{args.jitter * 1e3:g} ms, seed {args.seed}')
    try:
        rclpy.spin(relay)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        relay.stop()
        for pair in relay.pairs:
            print(pair.report(), flush=True)
        relay.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
