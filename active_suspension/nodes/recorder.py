# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The recorder node: the package's topics into a rosbag2 bag (MCAP), for machines without rosbag2.

Every topic named by the ``topics`` parameter is recorded as ``ros2 bag record`` does it:

* raw subscriptions, so the bag holds the serialized bytes that came over the wire (CDR with
  its encapsulation header, as rosbag2 stores them), stamped with the reception time (the
  node's clock with ``use_sim_time``, the middleware's reception time otherwise);
* the subscription adapts to the publishers' QoS (reliable only when every publisher is,
  transient local only when every publisher is) and the QoS each publisher offers is written
  to the bag's metadata (``offered_qos_profiles``);
* the package's own topics (their types are known) are subscribed at start, before any
  publisher exists; the bag connection is added when the subscription matches its first
  publisher (for the offered QoS; logged as ``recording TOPIC (TYPE), N publishers
  matched``, the line to wait for before a run starts publishing: messages sent before the
  match are not received), and messages received before that wait in memory; other topics
  are found by polling the graph every ``discovery_period`` and picked up when their first
  publisher appears;
* lockstep back-pressure: every :data:`PROGRESS_EVERY` ``suspension/state`` messages
  written, every ``discovery_period`` and at the end it publishes ``recorder/progress``
  (rosgraph_msgs/Clock: the stamp of the newest state in the bag; zero before the first,
  once every topic it records is matched: those every graph publishes, the others
  once they have a publisher, :data:`~active_suspension.contract.ALWAYS_PUBLISHED`).
  A lockstep plant that sees it waits for the
  first report before its first step, and holds a step while the newest state written is
  more than ``RECORDER_LAG_STEPS`` behind: so a recorder slower than the graph loses
  nothing (a bag of the paper's 10 s held 6662 of 10001 states without it);
* bounded loss: at least every :data:`FLUSH_PERIOD` (wall time, and bag time) it puts what
  it holds in memory into the bag's file (the MCAP chunk closed, the file flushed, then
  synced to the disk by a thread of its own) and rewrites ``metadata.yaml`` (written when
  the bag is opened, kept current: at a new topic and every :data:`METADATA_PERIOD`,
  ``custom_data`` ``active_suspension.recording: recording``); so a recorder killed with
  SIGKILL loses at most the last :data:`FLUSH_PERIOD` of what it had received, and
  ``suspension reindex BAG`` (:mod:`active_suspension.report.repair`) rebuilds the bag;
* on SIGINT or SIGTERM the recorder takes what the middleware has already received on every
  subscription (up to ``drain_timeout``), writes it, then closes the bag: the storage file is
  finalized and ``metadata.yaml`` written (``active_suspension.recording: closed``: the
  recording ended cleanly), so no message received before the stop is lost.

The bag is written through :class:`rosbags.rosbag2.Writer` (rosbag2 format version 9, Jazzy's);
message definitions and type hashes come from the rosbags Jazzy typestore, the hash checked
against the one the publishers announce.

Run: ``ros2 run active_suspension recorder --ros-args -p bag:=out/run1``.

"""

from functools import partial
import importlib
import os
import signal
import struct
import sys
import threading
import time

from active_suspension.contract import (
    ALWAYS_PUBLISHED, RECORDED_TOPICS, RECORDER_PARAMS, split_topics)
from active_suspension.nodes.common import (
    declare_parameters, EXIT_PARAMETER_ERROR, help_requested, usage)
from active_suspension.nodes.executor import make_executor
from active_suspension.params import ParameterError
from active_suspension.report.repair import CLOSED, flush_writer, RECORDING_KEY, write_metadata
from builtin_interfaces.msg import Time
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosbags.interfaces import (
    Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime)
from rosbags.rosbag2 import StoragePlugin, Writer, WriterError
from rosbags.typesys import get_typestore, Stores
from rosgraph_msgs.msg import Clock as ClockMessage

_STORAGE_PLUGINS = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}
#: ``recorder/progress`` goes out every this many ``suspension/state`` messages written.
PROGRESS_EVERY = 50
#: What the recorder holds in memory goes to the bag's file at least this often, in wall
#: time and in the bag's time (the reception stamps) [s]: what a SIGKILL can lose of it.
FLUSH_PERIOD = 0.1
#: ``metadata.yaml`` is rewritten at a flush at most this often (wall time), and at once
#: for a new topic [s]: about a millisecond each time.
METADATA_PERIOD = 1.0


def offered_qos(profile):
    """
    Return the rosbags :class:`~rosbags.interfaces.Qos` of an rclpy ``QoSProfile``.

    Policies map by name (``KEEP_LAST`` -> ``QosHistory.KEEP_LAST``, ...); durations are
    split in seconds and nanoseconds, an infinite one as rosbag2 writes it
    (9223372036 s, 854775807 ns).

    """
    def policy(enum, value):
        return enum.__members__.get(getattr(value, 'name', ''), enum.UNKNOWN)

    def duration(value):
        seconds, nanoseconds = divmod(int(value.nanoseconds), 10 ** 9)
        return QosTime(seconds, nanoseconds)

    return Qos(
        history=policy(QosHistory, profile.history), depth=int(profile.depth),
        reliability=policy(QosReliability, profile.reliability),
        durability=policy(QosDurability, profile.durability),
        deadline=duration(profile.deadline), lifespan=duration(profile.lifespan),
        liveliness=policy(QosLiveliness, profile.liveliness),
        liveliness_lease_duration=duration(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions))


def subscription_qos(publisher_profiles, depth):
    """
    Return the QoS a recorder subscribes with, adapted to the publishers' offers.

    Reliable when every publisher is reliable (else best effort, which matches both);
    transient local when every publisher is (else volatile); keep last ``depth``.

    """
    profiles = list(publisher_profiles)
    reliable = bool(profiles) and all(
        p.reliability == ReliabilityPolicy.RELIABLE for p in profiles)
    latched = bool(profiles) and all(
        p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in profiles)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def message_class(msgtype):
    """Import the Python class of a message type (``'sensor_msgs/msg/JointState'``)."""
    package, kind, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), name)


def default_bag_name():
    """Return ``recording_YYYY_MM_DD-HH_MM_SS`` for the current local time."""
    return time.strftime('recording_%Y_%m_%d-%H_%M_%S')


class _Recording:
    """One recorded topic: its type, subscription, bag connection, messages that wait."""

    def __init__(self, topic, msgtype, message_type, msgdef, digest):
        self.topic = topic
        self.msgtype = msgtype
        self.message_type = message_type
        self.msgdef = msgdef
        self.digest = digest
        self.subscription = None
        self.connection = None   # added once the publishers' QoS is known
        self.pending = []        # (stamp [ns], bytes) received before that

    def matched(self):
        """Return True once the subscription is matched with a publisher."""
        return self.subscription is not None and self.subscription.get_publisher_count() > 0


class _DiskSync(threading.Thread):
    """
    Puts a file's data on the disk (``os.fsync``) after each flush, off the executor's thread.

    A flush leaves the data in the kernel, safe from a killed process; this bounds what a
    lost machine loses too (an fsync takes milliseconds, a flush microseconds).

    """

    def __init__(self, fileno):
        super().__init__(name='recorder-fsync', daemon=True)
        self.fileno = fileno
        self.wanted = threading.Event()
        self.stopping = False
        self.error = None

    def run(self):
        """Sync each time one is wanted, until :meth:`finish`."""
        while True:
            self.wanted.wait()
            self.wanted.clear()
            if self.stopping:
                return
            try:
                os.fsync(self.fileno)
            except OSError as error:
                self.error = error
                return

    def finish(self):
        """Stop the thread (before the file is closed)."""
        self.stopping = True
        self.wanted.set()
        self.join(timeout=5.0)


class RecorderNode(Node):
    """Subscribes raw to the topics to record and writes every message to a bag."""

    def __init__(self):
        super().__init__('recorder')
        self.params = declare_parameters(self, RECORDER_PARAMS)
        self.wanted = {}
        for name in split_topics(self.params['topics']):
            self.wanted.setdefault(self.resolve_topic_name(name), name)
        if not self.wanted:
            raise ParameterError('recorder.topics: no topic to record')
        self.use_sim_time = bool(self.get_parameter('use_sim_time').value)
        self.typestore = get_typestore(Stores.ROS2_JAZZY)
        self.bag_path = self.params['bag'] or default_bag_name()
        self.writer = Writer(self.bag_path, version=9,
                             storage_plugin=_STORAGE_PLUGINS[self.params['storage']])
        self.writer.open()
        self._flush_due = time.monotonic() + FLUSH_PERIOD
        self._pending_since = None  # bag time of the first message not yet flushed [ns]
        self._metadata_due = time.monotonic() + METADATA_PERIOD
        write_metadata(self.writer)
        storage_file = getattr(self.writer.storage, 'bio', None)
        self._disk_sync = None
        if storage_file is not None:
            self._disk_sync = _DiskSync(storage_file.fileno())
            self._disk_sync.start()
        else:
            self.get_logger().warning(
                f'{self.params["storage"]} storage: nothing reaches the file before the bag '
                'is closed (a killed recorder loses the bag); mcap flushes every '
                f'{FLUSH_PERIOD} s')
        self.recordings = {}  # resolved topic -> _Recording
        self.ignored = set()
        self.state_topic = self.resolve_topic_name('suspension/state')
        self.states_written = 0
        self._last_state = None
        self.progress_publisher = self.create_publisher(
            ClockMessage, 'recorder/progress',
            QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        self.message_count = 0
        self._stop_ns = None  # system time of the stop request, while draining
        self._lock = threading.Lock()
        known = {self.resolve_topic_name(name): msgtype for name, msgtype in RECORDED_TOPICS}
        self.always = {self.resolve_topic_name(name) for name in ALWAYS_PUBLISHED}
        for topic in self.wanted:
            if topic in known:
                # The package's own topics are subscribed before any publisher shows up, so
                # that a publisher starting at once (the plant) loses nothing to discovery.
                self.subscribe(topic, known[topic], subscription_qos(
                    [QoSProfile(depth=1)], self.params['queue_depth']))
        self.discovery_timer = self.create_timer(
            self.params['discovery_period'], self.on_discovery,
            clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.flush_timer = self.create_timer(
            FLUSH_PERIOD / 2, self.on_flush_timer, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f'recording {", ".join(sorted(self.wanted))} to {self.bag_path} '
            f'({self.params["storage"]})')
        self.on_discovery()

    def on_discovery(self):
        """Subscribe to the wanted topics that have publishers; record their offered QoS."""
        # The progress again on this timer too: a report sent before the plant's
        # subscription matched is lost, and a held plant sends no new states to report.
        # Before the first state: stamp 0 once every topic recorded is matched (a lockstep
        # plant waits for that before its first step, so the bag misses no start).
        if self._last_state is not None:
            self.report_progress(self._last_state)
        elif all(self._matched(topic) for topic in self.wanted):
            self.progress_publisher.publish(ClockMessage())
        for topic, types in self.get_topic_names_and_types():
            if topic not in self.wanted or topic in self.ignored:
                continue
            recording = self.recordings.get(topic)
            if recording is not None and recording.connection is not None:
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers:
                continue
            if recording is not None and recording.matched():
                self.add_connection(recording, publishers)
                continue
            if len(types) != 1 or (recording is not None and types[0] != recording.msgtype):
                self.get_logger().error(f'{topic}: type {", ".join(types)} is not the one '
                                        'expected; not recorded')
                self.ignore(topic)
                continue
            if recording is None:
                recording = self.subscribe(topic, types[0], subscription_qos(
                    [p.qos_profile for p in publishers], self.params['queue_depth']))
                if recording is None:
                    continue
            elif not all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE
                         for p in publishers):
                # A best-effort publisher does not match the reliable subscription made in
                # advance: subscribe again, best effort.
                self.destroy_subscription(recording.subscription)
                recording.subscription = self._create_raw_subscription(
                    recording, subscription_qos([p.qos_profile for p in publishers],
                                                self.params['queue_depth']))
            if recording.matched():
                self.add_connection(recording, publishers)

    def _matched(self, topic):
        # A wanted topic is matched once its connection is made; one that only some
        # scenarios publish (not in ALWAYS_PUBLISHED), also while it has no publisher.
        recording = self.recordings.get(topic)
        if recording is not None and recording.connection is not None:
            return True
        return topic not in self.always and not self.get_publishers_info_by_topic(topic)

    def subscribe(self, topic, msgtype, qos):
        """Subscribe raw to ``topic``; return its :class:`_Recording` (None: unknown type)."""
        try:
            msgdef, _ = self.typestore.generate_msgdef(msgtype, ros_version=2)
            digest = self.typestore.hash_rihs01(msgtype)
            message_type = message_class(msgtype)
        except (KeyError, ImportError, AttributeError, ValueError) as error:
            self.get_logger().error(f'{topic}: type {msgtype} unknown ({error}); not recorded')
            self.ignored.add(topic)
            return None
        recording = _Recording(topic, msgtype, message_type, msgdef, digest)
        recording.subscription = self._create_raw_subscription(recording, qos)
        self.recordings[topic] = recording
        return recording

    def _create_raw_subscription(self, recording, qos):
        return self.create_subscription(recording.message_type, recording.topic,
                                        partial(self.on_message, recording), qos, raw=True)

    def ignore(self, topic):
        """Stop recording ``topic`` (a type that does not match)."""
        recording = self.recordings.pop(topic, None)
        if recording is not None:
            self.destroy_subscription(recording.subscription)
        self.ignored.add(topic)

    def add_connection(self, recording, publishers):
        """Add the bag connection of a topic, with its publishers' QoS; write what waited."""
        announced = {str(p.topic_type_hash) for p in publishers}
        announced.discard(str(type(publishers[0].topic_type_hash)()) if publishers else '')
        if announced and announced != {recording.digest}:
            self.get_logger().warning(
                f'{recording.topic}: publishers announce type hash '
                f'{", ".join(sorted(announced))}, the typestore has {recording.digest} for '
                f'{recording.msgtype}; recording with the typestore hash')
        with self._lock:
            recording.connection = self.writer.add_connection(
                recording.topic, recording.msgtype, msgdef=recording.msgdef,
                rihs01=recording.digest, serialization_format='cdr',
                offered_qos_profiles=[offered_qos(p.qos_profile) for p in publishers])
            for stamp_ns, data in recording.pending:
                self.writer.write(recording.connection, stamp_ns, data)
            recording.pending = []
            self._flush(metadata=True)    # the new channel in the file and metadata.yaml
        self.get_logger().info(
            f'recording {recording.topic} ({recording.msgtype}), '
            f'{recording.subscription.get_publisher_count()} publishers matched')

    def on_message(self, recording, data, info):
        """Write one serialized message to the bag, stamped with its reception time."""
        received_ns = int(info.get('received_timestamp') or 0)
        if self._stop_ns is not None and received_ns > self._stop_ns:
            return False
        if self.use_sim_time or received_ns == 0:
            stamp_ns = self.get_clock().now().nanoseconds
        else:
            stamp_ns = received_ns
        if recording.connection is None:
            publishers = self.get_publishers_info_by_topic(recording.topic)
            if publishers:
                self.add_connection(recording, publishers)
        with self._lock:
            if self.writer is None:
                return False
            if recording.connection is None:
                recording.pending.append((stamp_ns, bytes(data)))
            else:
                self.writer.write(recording.connection, stamp_ns, bytes(data))
                if self._pending_since is None:
                    self._pending_since = stamp_ns
                elif (stamp_ns - self._pending_since >= FLUSH_PERIOD * 1e9
                      or time.monotonic() >= self._flush_due):
                    self._flush()
            self.message_count += 1
        if recording.topic == self.state_topic:
            self.states_written += 1
            self._last_state = data
            if self.states_written % PROGRESS_EVERY == 0:
                self.report_progress(data)
        return True

    def on_flush_timer(self):
        """Flush what waits since :data:`FLUSH_PERIOD` (when no new message came to do it)."""
        if time.monotonic() >= self._flush_due:
            with self._lock:
                if self.writer is not None and self._pending_since is not None:
                    self._flush()

    def _flush(self, metadata=False):
        """Put the bag's pending messages into its file, and ``metadata.yaml`` when due."""
        flush_writer(self.writer)
        if self._disk_sync is not None:
            self._disk_sync.wanted.set()
        now = time.monotonic()
        if metadata or now >= self._metadata_due:
            write_metadata(self.writer)
            self._metadata_due = now + METADATA_PERIOD
        self._pending_since = None
        self._flush_due = now + FLUSH_PERIOD

    def report_progress(self, data):
        """Publish ``recorder/progress``: the header stamp of a state just written (CDR)."""
        data = bytes(data)
        if len(data) < 12:
            return
        order = '<' if data[1] & 1 else '>'      # the encapsulation's byte order bit
        sec, nanosec = struct.unpack(order + 'iI', data[4:12])
        self.progress_publisher.publish(ClockMessage(clock=Time(sec=sec, nanosec=nanosec)))

    def drain(self):
        """
        Write what the middleware has received before the stop, subscription by subscription.

        Takes messages until a subscription's queue is empty or holds a message received
        after the stop request; gives up after ``drain_timeout``.

        """
        self._stop_ns = time.time_ns()
        self.discovery_timer.cancel()
        deadline = time.monotonic() + self.params['drain_timeout']
        for recording in self.recordings.values():
            subscription = recording.subscription
            while time.monotonic() < deadline:
                with subscription.handle:
                    taken = subscription.handle.take_message(subscription.msg_type, True)
                if taken is None or not self.on_message(recording, *taken):
                    break
        if self._last_state is not None:
            self.report_progress(self._last_state)

    def close(self):
        """Close the bag: finalize the storage file and write ``metadata.yaml``."""
        for recording in self.recordings.values():
            if recording.connection is None and recording.pending and self.writer is not None:
                self.add_connection(recording, [])       # publishers gone: QoS unknown
        with self._lock:
            writer, self.writer = self.writer, None
        if self._disk_sync is not None:
            self._disk_sync.finish()
            if self._disk_sync.error is not None:
                self.get_logger().error(f'{self.bag_path}: fsync failed: '
                                        f'{self._disk_sync.error}')
        if writer is not None:
            writer.set_custom_data(RECORDING_KEY, CLOSED)
            writer.close()
            self.get_logger().info(f'wrote {self.message_count} messages to {self.bag_path}')


def main(args=None):
    """
    Run the recorder until SIGINT or SIGTERM, then drain and close the bag; return the exit code.

    rclpy's own signal handler would shut the context down at once, before the messages
    already received are taken: the recorder handles the signals itself.

    """
    if help_requested(args):
        sys.stdout.write(usage('recorder', 'records the topics of a run into a bag'))
        return 0
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()
    previous = {number: signal.signal(number, lambda *_: stop.set())
                for number in (signal.SIGINT, signal.SIGTERM)}
    node = None
    try:
        try:
            executor = make_executor()
        except ValueError as error:     # a bad ACTIVE_SUSPENSION_EXECUTOR
            rclpy.logging.get_logger('recorder').error(
                f'invalid environment, not starting: {error}')
            return EXIT_PARAMETER_ERROR
        node = RecorderNode()
        executor.add_node(node)
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=0.05)
        node.drain()
    except ParameterError as error:
        rclpy.logging.get_logger('recorder').error(
            f'invalid parameters, not starting: {error}')
        return EXIT_PARAMETER_ERROR
    except WriterError as error:
        rclpy.logging.get_logger('recorder').error(f'cannot create the bag: {error}')
        return EXIT_PARAMETER_ERROR
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.close()
            node.destroy_node()
        rclpy.try_shutdown()
        for number, handler in previous.items():
            signal.signal(number, handler)
    return 0


if __name__ == '__main__':
    sys.exit(main())
