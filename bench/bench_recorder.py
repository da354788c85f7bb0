# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Benchmark of the recorder's write path: messages per second with and without its flushes.

The recorder node (in this process, its rclpy node real, no graph) is handed the messages
of a lockstep run of ``--steps`` steps at 1 kHz, as its raw subscriptions would: the eleven
topics it records by default, one message each per step, serialized by rclpy at the sizes
the graph sends (JointState of the body's and the wheels' joints, Imu, Clock, ...), stamped
1 ms apart. Timed: :meth:`RecorderNode.on_message` for every message and the close.
``flushed``: as shipped, the MCAP chunk closed and ``metadata.yaml`` rewritten every
``FLUSH_PERIOD`` of bag time; ``unflushed``: ``FLUSH_PERIOD`` infinite (rosbags closes a
chunk every 1 MiB, as before the flushes). The two run in turn ``--repeat`` times; the table
gives the median rate of each and their ratio. The DDS side (taking messages from the
middleware) is not in it, so the ratio is the flushes' share of the write path alone, an
upper bound of their share of the recorder's work.

``python bench/bench_recorder.py [--steps N] [--repeat N]`` prints the table.

"""

import argparse
import statistics
import sys
import tempfile
import time

from active_suspension.nodes import recorder as recorder_node
import rclpy
from rclpy.serialization import serialize_message


def sample_message(message_type):
    """Return a message of the type, filled as the graph's are (joints, arrays)."""
    message = message_type()
    if hasattr(message, 'name') and hasattr(message, 'position'):
        names = ['front', 'center', 'rear', 'wheel_front', 'wheel_rear', 'pitch']
        message.name = names
        message.position = message.velocity = message.effort = [0.001] * len(names)
    return message


def run_once(directory, steps, flush_period):
    """Write ``steps`` steps of every recorded topic; return (messages, seconds, bytes)."""
    recorder_node.FLUSH_PERIOD = flush_period
    bag = f'{directory}/bag_{time.monotonic_ns()}'
    rclpy.init(args=['--ros-args', '-p', f'bag:={bag}'])
    node = recorder_node.RecorderNode()
    try:
        recordings = list(node.recordings.values())
        for recording in recordings:
            node.add_connection(recording, [])
        data = [serialize_message(sample_message(r.message_type)) for r in recordings]
        start_ns = time.time_ns()
        started = time.perf_counter()
        for k in range(steps):
            info = {'received_timestamp': start_ns + k * 1_000_000}
            for recording, message in zip(recordings, data):
                node.on_message(recording, message, info)
        node.close()
        seconds = time.perf_counter() - started
        size = sum(p.stat().st_size for p in __import__('pathlib').Path(bag).iterdir())
        return steps * len(recordings), seconds, size
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def main(argv=None):
    """Run the benchmark and print its table."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--steps', type=int, default=20000)
    parser.add_argument('--repeat', type=int, default=3)
    args = parser.parse_args(argv)
    shipped = recorder_node.FLUSH_PERIOD
    rates = {'flushed': [], 'unflushed': []}
    sizes = {}
    with tempfile.TemporaryDirectory() as directory:
        for _ in range(args.repeat):
            for label, period in (('unflushed', 1e6), ('flushed', shipped)):
                messages, seconds, size = run_once(directory, args.steps, period)
                rates[label].append(messages / seconds)
                sizes[label] = size
    recorder_node.FLUSH_PERIOD = shipped
    print(f'Recorder write path, {args.steps} steps x 11 topics, median of {args.repeat}:')
    print('| variant | messages/s | bag size [MB] |')
    print('|---|---|---|')
    for label in ('unflushed', 'flushed'):
        print(f'| {label} | {statistics.median(rates[label]):,.0f} | '
              f'{sizes[label] / 1e6:.2f} |')
    ratio = statistics.median(rates['flushed']) / statistics.median(rates['unflushed'])
    print(f'flushed / unflushed: {ratio:.3f} (flush every {shipped} s of bag time; a lockstep '
          f'step at 1 kHz is 11 messages: {statistics.median(rates["flushed"]) / 11:,.0f} '
          'steps/s)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
