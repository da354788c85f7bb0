# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The recorder as a real process, its bag read by rosbags' own Reader.

The test drives the graph's simulated time itself: it publishes ``/clock`` at 1 kHz for
:data:`DRIVEN` and, at each tick, one ``suspension/state`` sample of the paper's passive
run (computed offline); the ``road_profile`` node (a real process, ``use_sim_time``) answers
each tick with its ``road/profile`` sample. So every count is exact: the bag must hold all
1,001 ``suspension/state`` messages, every ``road/profile`` sample and every ``/clock`` tick,
with their stamps and values. Then the four nodes in lockstep, recorded, over
:data:`DURATION`: every message of every topic; and a plant told to wait for a recorder that
comes late (a 1 s run).

"""

from pathlib import Path
import threading
import time

from active_suspension.report.document import write_report
from active_suspension.road import ROAD_PROFILE_PARAMS
from active_suspension.sim.offline import simulate
from builtin_interfaces.msg import Time as TimeMessage
from graph_checks import direct_metrics
import numpy as np
import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ros_process import describe_all, scenario_copy, start_graph, wait_for
from rosbags.rosbag2 import Reader
from rosbags.typesys import get_typestore, Stores
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String
import yaml

REPO = Path(__file__).resolve().parents[1]
NAMESPACE = '/car1'
DISCOVERY_TIMEOUT = 15.0  # [s]
TICK_TIMEOUT = 2.0  # [s] for road_profile to answer a tick
RATE_HZ = 1000.0
# [s] after the recorder's subscription matched a publisher, for the publisher's side of the
# match (the recorder sees only its own side)
SETTLE_TIME = 0.5
DIAGNOSTICS = 'diagnostic_msgs/msg/DiagnosticArray'
POINTS = ('front', 'center', 'rear')
PAPER = REPO / 'config' / 'paper_bump.yaml'
#: [s] simulated, of the paper's scenario: the bump (front axle on it at 0.1 s, the rear at
#: 0.5 s) and the body's swing after it, 3,001 steps at 1 kHz: over RECORDER_LAG_STEPS (1000)
#: of the plant's recorder hold, so a recorder behind the graph is held, not lost.
DURATION = 3.0
STEPS = round(DURATION * RATE_HZ) + 1
#: [s] simulated, of the graph the test drives tick by tick (no plant, so no recorder hold
#: to reach): the bump and the swing of the body after it, 1,001 ticks, each a round trip to
#: road_profile (2-4 ms on a loaded machine; 3,001 of them were most of the test's time).
DRIVEN = 1.0


@pytest.fixture(scope='module')
def paper_short(tmp_path_factory):
    return scenario_copy(PAPER, tmp_path_factory.mktemp('scenario') / 'paper_short.yaml',
                         {'suspension_plant': {'duration': DURATION}})


@pytest.fixture(scope='module')
def passive_run(paper_short):
    return simulate(paper_short, mode='passive')


@pytest.fixture(scope='module')
def driven_run(tmp_path_factory):
    return simulate(scenario_copy(PAPER, tmp_path_factory.mktemp('driven') / 'paper_driven.yaml',
                                  {'suspension_plant': {'duration': DRIVEN}}), mode='passive')


def time_message(nanoseconds):
    return TimeMessage(sec=nanoseconds // 10 ** 9, nanosec=nanoseconds % 10 ** 9)


class StampWatcher:
    """Remembers the stamps seen on a topic, to wait for one."""

    def __init__(self, graph, topic):
        self.stamps = []
        self.condition = threading.Condition()
        self.subscription = graph.node.create_subscription(JointState, topic, self.on_message,
                                                           1000)

    def on_message(self, message):
        with self.condition:
            self.stamps.append(message.header.stamp.sec * 10 ** 9 + message.header.stamp.nanosec)
            self.condition.notify_all()

    def wait_for_stamp(self, nanoseconds, timeout):
        with self.condition:
            return self.condition.wait_for(
                lambda: self.stamps and self.stamps[-1] >= nanoseconds, timeout)


def recorder_subscribed(recorder, topics):
    """Return True when the recorder's subscription to every topic matched a publisher."""
    output = recorder.output
    return all(f'recording {topic} (' in output for topic in topics)


def state_message(columns, k, stamp):
    message = JointState()
    message.header.stamp = time_message(stamp)
    message.name = list(POINTS) + ['pitch']
    message.position = [float(columns[f'z_{p}'][k]) for p in POINTS] + \
        [float(columns['pitch'][k])]
    message.velocity = [float(columns[f'v_{p}'][k]) for p in POINTS] + \
        [float(columns['pitch_rate'][k])]
    message.effort = [0.0] * 4
    return message


def test_bag_of_a_real_graph_holds_every_message(launcher, graph, tmp_path, driven_run):
    test_start_ns = time.time_ns()
    road = launcher.start('road_profile', parameters={
        'use_sim_time': True, 'profile': 'pulse', 'pulse.amplitude': 0.05,
        'pulse.length': 1.0, 'pulse.start_distance': 1.0, 'speed': 10.0, 'wheelbase': 4.0,
        'rate_hz': RATE_HZ}, remappings={'__ns': NAMESPACE})
    bag = tmp_path / 'graph_passive'
    recorder = launcher.start('recorder', parameters={
        'bag': str(bag),
        'topics': 'road/profile, suspension/state, /clock, /diagnostics, late/notes'},
        remappings={'__ns': NAMESPACE})
    profile = StampWatcher(graph, f'{NAMESPACE}/road/profile')
    clock = graph.node.create_publisher(Clock, '/clock', QoSProfile(
        depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    assert wait_for(lambda: not road.running or not recorder.running or recorder_subscribed(
        recorder, ['/clock', f'{NAMESPACE}/road/profile', '/diagnostics']), DISCOVERY_TIMEOUT), \
        recorder.describe() + road.describe()
    time.sleep(SETTLE_TIME)
    assert wait_for(lambda: profile.subscription.get_publisher_count() > 0
                    and clock.get_subscription_count() >= 2, DISCOVERY_TIMEOUT), road.describe()

    state = graph.node.create_publisher(JointState, f'{NAMESPACE}/suspension/state', 1000)
    assert wait_for(lambda: recorder_subscribed(recorder, [f'{NAMESPACE}/suspension/state']),
                    DISCOVERY_TIMEOUT), recorder.describe()
    # A topic of a type the recorder does not know in advance, appearing only now: it must be
    # found in the graph and picked up.
    notes = graph.node.create_publisher(String, f'{NAMESPACE}/late/notes', 10)
    assert wait_for(lambda: recorder_subscribed(recorder, [f'{NAMESPACE}/late/notes'])
                    and notes.get_subscription_count() > 0, DISCOVERY_TIMEOUT), \
        recorder.describe()
    for number in range(5):
        notes.publish(String(data=f'note {number}'))

    columns = driven_run.columns
    ticks = np.round(columns['t'] * 1e9).astype(np.int64)
    clock_published = 0
    started = time.monotonic()
    for k, tick in enumerate(ticks.tolist()):
        state.publish(state_message(columns, k, tick))
        for _ in range(int(TICK_TIMEOUT / 0.05)):
            clock.publish(Clock(clock=time_message(tick)))
            clock_published += 1
            if profile.wait_for_stamp(tick, timeout=0.05):
                break
        else:
            pytest.fail(f'no road/profile sample for t = {tick} ns\n' + road.describe())
        time.sleep(max(0.0, started + (k + 1) / RATE_HZ - time.monotonic()))   # 1 kHz
    published_end_ns = time.time_ns()
    assert road.stop() == 0, road.describe()
    assert recorder.stop(timeout=15.0) == 0, recorder.describe()
    assert 'wrote' in recorder.output, recorder.describe()

    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(bag) as reader:
        by_topic = {c.topic: c for c in reader.connections}
        assert set(by_topic) == {f'{NAMESPACE}/road/profile', f'{NAMESPACE}/suspension/state',
                                 '/clock', '/diagnostics', f'{NAMESPACE}/late/notes'}
        assert {t: c.msgtype for t, c in by_topic.items()} == {
            f'{NAMESPACE}/road/profile': 'sensor_msgs/msg/JointState',
            f'{NAMESPACE}/suspension/state': 'sensor_msgs/msg/JointState',
            '/clock': 'rosgraph_msgs/msg/Clock',
            '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
            f'{NAMESPACE}/late/notes': 'std_msgs/msg/String'}
        assert by_topic[f'{NAMESPACE}/late/notes'].msgcount == 5
        assert by_topic[f'{NAMESPACE}/suspension/state'].msgcount == len(ticks) == \
            round(DRIVEN * RATE_HZ) + 1
        # one road/profile sample per tick (the node samples a time once, however often
        # the tick is sent): all of them, and the lockstep_lookahead ones past the last
        # tick; a tick sent again (no sample within 50 ms, on a loaded machine) is answered
        # with the samples sent from it on again, recorded as they were sent (seen: 3009
        # messages of 3008 stamps)
        lookahead = ROAD_PROFILE_PARAMS['lockstep_lookahead'].default
        assert by_topic[f'{NAMESPACE}/road/profile'].msgcount >= len(set(profile.stamps))
        assert len(ticks) <= len(set(profile.stamps)) <= len(ticks) + lookahead
        assert by_topic['/clock'].msgcount == clock_published
        assert by_topic['/diagnostics'].msgcount >= 1
        decoded = {topic: [] for topic in by_topic}
        received = {topic: [] for topic in by_topic}
        for connection, timestamp, data in reader.messages():
            decoded[connection.topic].append(store.deserialize_cdr(data, connection.msgtype))
            received[connection.topic].append(timestamp)

    states = decoded[f'{NAMESPACE}/suspension/state']
    stamps = [m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec for m in states]
    assert stamps == ticks.tolist()
    np.testing.assert_array_equal([m.position[0] for m in states], columns['z_front'])
    np.testing.assert_array_equal([m.velocity[2] for m in states], columns['v_rear'])
    assert all(list(m.name) == ['front', 'center', 'rear', 'pitch'] for m in states)
    profiles = decoded[f'{NAMESPACE}/road/profile']
    profile_stamps = [m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec for m in profiles]
    # every sample the node sent, as the test's own subscription saw them; the bag may hold
    # look-ahead samples past the last tick that the test's subscription, spun in a
    # thread of a loaded test process, had not taken when the node stopped (seen: three)
    assert set(profile.stamps) <= set(profile_stamps)
    assert all(stamp > ticks[-1] for stamp in set(profile_stamps) - set(profile.stamps))
    assert sorted(set(profile_stamps))[:len(ticks)] == ticks.tolist()   # then the look-ahead
    profiles = sorted(dict(zip(profile_stamps, profiles)).items())
    profiles = [m for _, m in profiles]
    profiles = profiles[:len(ticks)]
    heights = np.array([m.position for m in profiles])
    np.testing.assert_allclose(heights, np.column_stack(
        [columns['z_road_front'], columns['z_road_rear']]), atol=1e-12)
    clocks = [m.clock.sec * 10 ** 9 + m.clock.nanosec for m in decoded['/clock']]
    assert sorted(set(clocks)) == ticks.tolist()
    assert [m.data for m in decoded[f'{NAMESPACE}/late/notes']] == [
        f'note {number}' for number in range(5)]
    assert any('road_profile' in status.name for m in decoded['/diagnostics']
               for status in m.status)
    for topic, times in received.items():   # reception times: wall clock, within the run
        assert test_start_ns < times[0] <= times[-1] < published_end_ns + 5 * 10 ** 9, topic

    metadata = yaml.safe_load((bag / 'metadata.yaml').read_text())
    information = metadata['rosbag2_bagfile_information']
    assert information['version'] == 9 and information['storage_identifier'] == 'mcap'
    # the recording ended cleanly, and the bag says so (a killed one says 'recording')
    assert information['custom_data'] == {'active_suspension.recording': 'closed'}
    assert information['message_count'] == sum(len(v) for v in decoded.values())
    offered = {entry['topic_metadata']['name']: entry['topic_metadata']['offered_qos_profiles']
               for entry in information['topics_with_message_count']}
    assert [q['reliability'] for q in offered['/clock']] == ['reliable']
    assert all(q['durability'] == 'volatile' for qos in offered.values() for q in qos)
    assert len(offered[f'{NAMESPACE}/road/profile']) == 1

    # The report of the recorded bag gives the numbers of the offline run it carries.
    report = write_report([bag], tmp_path / 'report')
    (run,) = report.runs
    assert run.mode == 'passive' and run.kind == 'bag'
    metrics, expected = report.metrics[run.label], direct_metrics(columns)
    for name in ('z_front', 'z_center', 'z_rear', 'v_front', 'pitch'):
        assert metrics['peak_abs'][name] == driven_run.summary['peak_abs'][name]
        assert metrics['rms'][name] == driven_run.summary['rms'][name]
    np.testing.assert_allclose(metrics['comfort']['a_w'], expected['a_w'], rtol=1e-9)
    np.testing.assert_allclose(metrics['comfort']['vdv'], expected['vdv'], rtol=1e-9)
    np.testing.assert_allclose(metrics['travel']['front']['max_abs'],
                               expected['travel_front'].max_abs, rtol=1e-9)


def test_a_bag_that_exists_is_not_overwritten(launcher, tmp_path):
    bag = tmp_path / 'taken'
    bag.mkdir()
    recorder = launcher.start('recorder', parameters={'bag': str(bag)})
    assert recorder.wait(timeout=20.0) == 1, recorder.describe()
    assert 'cannot create the bag' in recorder.output and 'exists already' in recorder.output
    assert list(bag.iterdir()) == []


def test_bag_of_the_plant_graph_in_lockstep(launcher, graph, tmp_path, passive_run,
                                            paper_short):
    """The four-node graph, passive, recorded: 3 s at 1 kHz, all 3,001 states."""
    scenario = paper_short
    bag = tmp_path / 'graph_passive'
    recorder = launcher.start('recorder', parameters={'bag': str(bag), 'use_sim_time': True})
    # The plant starts stepping as soon as its inputs are matched and does not wait for the
    # recorder: start it and the estimator and controller first (nothing moves without the
    # road), wait until the recorder is matched with all their publishers, road last.
    plant = launcher.start('plant', params_file=scenario)
    for executable, extra in (('estimator', {}), ('controller', {'active': False})):
        launcher.start(executable, params_file=scenario,
                       parameters={'use_sim_time': True, **extra})
    waited = ('/suspension/state', '/sensors/imu', '/sensors/suspension', '/sensors/road_force',
              '/actuator/state', '/clock', '/estimate/road_force', '/estimate/state',
              '/actuator/command')
    assert wait_for(lambda: not plant.running or recorder_subscribed(recorder, waited),
                    DISCOVERY_TIMEOUT), recorder.describe() + plant.describe()
    time.sleep(SETTLE_TIME)
    launcher.start('road_profile', params_file=scenario, parameters={'use_sim_time': True})
    assert wait_for(lambda: not plant.running, 300.0), plant.describe()
    assert plant.wait(timeout=1.0) == 0, plant.describe()
    assert f'scenario finished: {STEPS} steps' in plant.output, plant.describe()
    assert recorder.stop(timeout=15.0) == 0, recorder.describe()

    with Reader(bag) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        types = {c.topic: c.msgtype for c in reader.connections}
        state = [c for c in reader.connections if c.topic == '/suspension/state']
        store = get_typestore(Stores.ROS2_JAZZY)
        stamps = []
        for _, _, data in reader.messages(connections=state):
            stamp = store.deserialize_cdr(data, 'sensor_msgs/msg/JointState').header.stamp
            stamps.append(stamp.sec * 10 ** 9 + stamp.nanosec)
    graph_topics = ('/road/profile', '/suspension/state', '/sensors/imu', '/sensors/suspension',
                    '/sensors/road_force', '/actuator/state', '/estimate/road_force',
                    '/estimate/state', '/actuator/command', '/clock')
    assert counts['/suspension/state'] == STEPS, counts
    # The plant sends a tick or a sensor set again when its answer is late: what was
    # published, resends included, is in the bag. Nothing is lost to the start (the plant
    # waits for the recorder's first recorder/progress, sent once it has matched every
    # topic) nor to a recorder slower than the graph (the plant holds a step while the
    # recorder is more than RECORDER_LAG_STEPS behind; without it a bag held 6662 of 10001).
    assert {t: counts.get(t, 0) for t in graph_topics if counts.get(t, 0) < STEPS} == {}, \
        counts
    assert counts['/diagnostics'] >= 1
    assert types['/sensors/imu'] == 'sensor_msgs/msg/Imu'
    assert stamps == np.round(passive_run.columns['t'] * 1e9).astype(np.int64).tolist()
    with Reader(bag) as reader:
        road = [c for c in reader.connections if c.topic == '/road/profile']
        road_stamps = sorted({
            (lambda h: h.sec * 10 ** 9 + h.nanosec)(
                store.deserialize_cdr(data, 'sensor_msgs/msg/JointState').header.stamp)
            for _, _, data in reader.messages(connections=road)})
        diagnostics = [c for c in reader.connections if c.topic == '/diagnostics']
        holds = [kv.value for _, _, data in reader.messages(connections=diagnostics)
                 for status in store.deserialize_cdr(data, DIAGNOSTICS).status
                 if status.name.startswith('/suspension_plant:') for kv in status.values
                 if kv.key == 'steps held for the recorder']
    print(f'\nthe plant held {holds[-1] if holds else "?"} steps for the recorder')
    # every sample, and the road's lockstep_lookahead samples past the last step
    lookahead = ROAD_PROFILE_PARAMS['lockstep_lookahead'].default
    assert road_stamps == [k * 10 ** 6 for k in range(0, STEPS + lookahead)]

    report = write_report([bag], tmp_path / 'report')
    (run,) = report.runs
    assert run.mode == 'passive'
    metrics, expected = report.metrics[run.label], direct_metrics(passive_run.columns)
    for name in ('z_front', 'z_center', 'z_rear', 'v_front'):
        np.testing.assert_allclose(metrics['peak_abs'][name], expected[name][0], rtol=1e-9)
        np.testing.assert_allclose(metrics['rms'][name], expected[name][1], rtol=1e-9)
    np.testing.assert_allclose(metrics['comfort']['a_w'], expected['a_w'], rtol=1e-9)
    np.testing.assert_allclose(metrics['comfort']['vdv'], expected['vdv'], rtol=1e-9)
    for axle in ('front', 'rear'):
        np.testing.assert_allclose(metrics['road_power'][axle]['net'],
                                   expected[f'road_{axle}'].net, rtol=1e-9)
    # suspension/state carries the true pitch (its 'pitch' joint), as the offline run.
    np.testing.assert_allclose(metrics['peak_abs']['pitch'], expected['pitch'][0], rtol=1e-9)
    np.testing.assert_allclose(metrics['rms']['pitch'], expected['pitch'][1], rtol=1e-9)
    assert run.latency['sensor_to_command']['count'] == counts['/actuator/command']


def test_a_plant_told_to_wait_for_the_recorder_waits_for_one_that_comes_late(
        launcher, graph, tmp_path):
    # suspension bringup --record runs the plant with wait_for_recorder: however late the
    # recorder is discovered (a make demo run saw it match 1.4 s after the plant had
    # started, and its bags began at 2 s), the first step waits for its first report.
    scenario = scenario_copy(PAPER, tmp_path / 'short.yaml',
                             {'suspension_plant': {'duration': 1.0}})
    processes = start_graph(launcher, scenario, 'passive', None,
                            plant_parameters={'wait_for_recorder': True})
    plant = processes['plant']
    assert wait_for(lambda: 'the recorder to match the topics it records' in plant.output,
                    DISCOVERY_TIMEOUT), describe_all(processes)
    time.sleep(2.0)         # the graph is matched; without the parameter it would run now
    assert 'graph connected' not in plant.output, plant.describe()
    bag = tmp_path / 'late'
    recorder = launcher.start('recorder', parameters={'bag': str(bag), 'use_sim_time': True})
    assert wait_for(lambda: not plant.running, 120.0), describe_all(processes)
    assert plant.wait(timeout=1.0) == 0, plant.describe()
    assert 'scenario finished: 1001 steps' in plant.output, plant.describe()
    assert 'no recorder/progress report' not in plant.output, plant.describe()
    assert recorder.stop(timeout=15.0) == 0, recorder.describe()
    with Reader(bag) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        stamps = []
        connections = [c for c in reader.connections if c.topic == '/suspension/state']
        store = get_typestore(Stores.ROS2_JAZZY)
        for connection, _, raw in reader.messages(connections=connections):
            stamp = store.deserialize_cdr(raw, connection.msgtype).header.stamp
            stamps.append(stamp.sec * 10 ** 9 + stamp.nanosec)
    assert counts['/suspension/state'] == 1001, counts
    assert sorted(stamps) == [k * 1_000_000 for k in range(1001)]
