# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
A recorder killed with SIGKILL halfway through a lockstep run: its bag is read and rebuilt.

The four nodes run the paper's scenario (2 s, active) in lockstep with the recorder, as
``suspension bringup --record`` starts them; when the graph's ``/clock`` passes half the run
the recorder is killed (SIGKILL: no drain, no close). Then: ``suspension report`` reads the
cut bag as it lies (in memory) and says it was cut; ``suspension reindex`` rebuilds it;
rosbags' AnyReader opens the rebuilt bag; the report of the rebuilt bag reads every topic
the graph publishes and says it was cut; and what was lost is within the recorder's stated
bound: the newest state the recorder had reported written (``recorder/progress``) before the
kill is at most :data:`FLUSH_PERIOD` (plus one step) after the newest state recovered. What
the middleware had not yet delivered to the recorder at the kill is not the recorder's to
keep: the test prints it (the graph's ``/clock`` at the kill minus the newest state
recovered) and holds it to the plant's recorder hold (``RECORDER_LAG_STEPS``).

"""

import json
from pathlib import Path

from active_suspension.cli.main import main as suspension_main
from active_suspension.nodes.recorder import FLUSH_PERIOD
from active_suspension.protocol.plant import RECORDER_LAG_STEPS
from active_suspension.report import repair
import pytest
from rclpy.serialization import deserialize_message
from ros_process import describe_all, scenario_copy, start_graph, TopicRecorder, wait_for
from rosbags.highlevel import AnyReader
from rosbags.typesys import get_typestore, Stores
from rosgraph_msgs.msg import Clock

pytestmark = pytest.mark.slow

PAPER = Path(__file__).resolve().parents[1] / 'config' / 'paper_bump.yaml'
DURATION = 2.0  # [s] simulated
STEP_NS = 1_000_000
RUN_TIMEOUT = 180.0  # [s] wall, for half the run on a loaded machine
GRAPH_TOPICS = ('/road/profile', '/suspension/state', '/sensors/imu', '/sensors/suspension',
                '/sensors/road_force', '/actuator/state', '/estimate/road_force',
                '/estimate/state', '/actuator/command', '/clock')


def newest_stamp(recorder):
    """Return the stamp [ns] of the newest Clock message a raw TopicRecorder holds (or -1)."""
    with recorder.condition:
        last = recorder.messages[-1] if recorder.messages else None
    if last is None:
        return -1
    if recorder.raw:
        last = deserialize_message(last, Clock)
    return last.clock.sec * 10 ** 9 + last.clock.nanosec


def test_a_recorder_killed_halfway_leaves_a_bag_that_is_read_and_rebuilt(
        launcher, probe, tmp_path, capsys):
    scenario = scenario_copy(PAPER, tmp_path / 'short.yaml',
                             {'suspension_plant': {'duration': DURATION}})
    bag = tmp_path / 'run'
    recorder = launcher.start('recorder', parameters={'bag': str(bag), 'use_sim_time': True})
    progress = TopicRecorder(probe, Clock, '/recorder/progress')
    clock = TopicRecorder(probe, Clock, '/clock', raw=True)
    processes = start_graph(launcher, scenario, 'active',
                            plant_parameters={'wait_for_recorder': True})
    processes['recorder'] = recorder
    half = int(DURATION / 2 * 1e9)
    assert wait_for(lambda: newest_stamp(clock) >= half or not recorder.running
                    or not processes['plant'].running, RUN_TIMEOUT, interval=0.002), \
        describe_all(processes)
    assert recorder.running, recorder.describe()
    written_at_kill, clock_at_kill = newest_stamp(progress), newest_stamp(clock)
    recorder.process.kill()
    recorder.process.wait(timeout=10.0)
    for name in ('controller', 'plant', 'estimator', 'road_profile'):
        processes[name].stop()
    assert written_at_kill > 0, describe_all(processes)

    state = repair.bag_state(bag)
    assert state.cut and 'still being recorded' in state.reason and 'no footer' in state.reason
    # suspension report of the bag as it lies: read in memory, said to be cut
    assert suspension_main(['report', str(bag), '--out', str(tmp_path / 'as_cut')]) == 0
    out = capsys.readouterr().out
    assert f'{bag.name}: the recording was cut: bag cut (' in out and 'in memory' in out, out

    assert suspension_main(['reindex', str(bag)]) == 0
    out = capsys.readouterr().out
    assert f'{bag}: cut (' in out and 'rebuilt with' in out, out
    store = get_typestore(Stores.ROS2_JAZZY)
    with AnyReader([bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        states = [c for c in reader.connections if c.topic == '/suspension/state']
        stamps = [(lambda s: s.sec * 10 ** 9 + s.nanosec)(
            store.deserialize_cdr(data, c.msgtype).header.stamp)
            for c, _, data in reader.messages(connections=states)]
    assert {t: counts.get(t, 0) for t in GRAPH_TOPICS if not counts.get(t)} == {}, counts
    assert sorted(set(stamps)) == list(range(0, max(stamps) + 1, STEP_NS))   # no gap
    newest = max(stamps)
    lost_recorded = written_at_kill - newest
    lost_in_transit = clock_at_kill - newest
    with capsys.disabled():
        print(f'\nkilled at /clock {clock_at_kill / 1e9:.3f} s; recorder had written '
              f'{written_at_kill / 1e9:.3f} s; recovered up to {newest / 1e9:.3f} s: '
              f'{lost_recorded / 1e6:.0f} ms of what it had written lost, '
              f'{lost_in_transit / 1e6:.0f} ms of the run in all')
    assert lost_recorded <= FLUSH_PERIOD * 1e9 + STEP_NS, (written_at_kill, newest)
    assert lost_in_transit <= (FLUSH_PERIOD * 1e9 + (RECORDER_LAG_STEPS + 1) * STEP_NS)

    assert suspension_main(['report', str(bag), '--out', str(tmp_path / 'report')]) == 0
    out = capsys.readouterr().out
    assert 'the recording was cut: bag cut, rebuilt by suspension reindex' in out, out
    assert f'suspension/state ends at t = {newest / 1e9:.3f} s' in out, out
    markdown = (tmp_path / 'report' / 'report.md').read_text()
    assert f'**{bag.name}: the recording was cut.** bag cut, rebuilt' in markdown
    metrics = json.loads((tmp_path / 'report' / 'metrics.json').read_text())
    run = metrics['runs'][bag.name]
    assert run['notes'][0].startswith('bag cut, rebuilt by suspension reindex')
    assert {t: run['topics'].get(t, 0) for t in GRAPH_TOPICS if not run['topics'].get(t)} == {}
