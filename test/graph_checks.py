# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
What the graph tests check a running node graph's output with.

* :func:`assert_equals_offline`: a run's ``suspension/state`` against ``suspension
  simulate`` of the same scenario;
* :func:`direct_metrics`: a run's measures computed straight from its columns, without the
  report or the summary, for the report of a bag or a run directory to be held to;
* :func:`latest_status`, :func:`wait_status`, :func:`level_of`: a node's ``/diagnostics``;
* :func:`bad_joint_states`, :func:`stamp`: the bad inputs the fault tests inject;
* :class:`ProfileRecorder`, :func:`connect`, :func:`run_lockstep`: a road_profile process
  driven tick by tick on its ``/clock``.

These know the package (its simulator, metrics, message layout); ros_process.py knows only
how to run processes and listen to topics, and neither imports a test module.

"""

import math
import re
import threading
import time

from active_suspension.metrics import (
    energy_balance, peak, rms, suspension_travel, vdv, weighted_rms)
from active_suspension.sim.offline import simulate
from active_suspension.vehicle import AXLES
from builtin_interfaces.msg import Time
import numpy as np
import pytest
from ros_process import stamp_of, wait_for
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

#: The body points of ``suspension/state``, in its order.
POINTS = ('front', 'center', 'rear')


def assert_equals_offline(messages, scenario, mode, road_force=True):
    """
    Assert the graph's ``suspension/state`` equals the offline run; return (error, columns).

    ``road_force``: compare the efforts (true road forces) with the offline ``F_road_*``
    columns too: the same quantity when the road enters as a force (with the road as a
    displacement the plant publishes Eq. 2's equivalent force, the offline column is the
    tire force).

    """
    offline = simulate(scenario, mode=mode).columns
    steps = len(offline['t'])
    assert len(messages) == steps
    stamps = np.array([stamp_of(m) for m in messages])
    np.testing.assert_array_equal(stamps, np.round(offline['t'] * 1e9).astype(np.int64))
    names = list(messages[0].name)
    wheels = ['wheel_front', 'wheel_rear'] if 'wheel_front' in names else []
    assert all(list(m.name) == list(POINTS) + wheels + ['pitch'] for m in messages)
    position = np.array([m.position for m in messages])
    velocity = np.array([m.velocity for m in messages])
    effort = np.array([m.effort for m in messages])
    for k, point in enumerate(POINTS):
        np.testing.assert_allclose(position[:, k], offline[f'z_{point}'], rtol=0, atol=1e-9,
                                   err_msg=f'z_{point}')
        np.testing.assert_allclose(velocity[:, k], offline[f'v_{point}'], rtol=0, atol=1e-9,
                                   err_msg=f'v_{point}')
    np.testing.assert_allclose(position[:, -1], offline['pitch'], rtol=0, atol=1e-12)
    np.testing.assert_allclose(velocity[:, -1], offline['pitch_rate'], rtol=0, atol=1e-12)
    road = np.column_stack([offline['F_road_front'], offline['F_road_front']
                            + offline['F_road_rear'], offline['F_road_rear']]
                           + [offline['F_road_front'], offline['F_road_rear']][:len(wheels)]
                           + [np.zeros(steps)])
    if road_force:
        np.testing.assert_allclose(effort, road, rtol=0, atol=1e-9)
    return float(np.max(np.abs(position[:, :len(POINTS)] - np.column_stack(
        [offline[f'z_{p}'] for p in POINTS])))), offline


def direct_metrics(columns, acceleration=None):
    """
    Compute the measures straight from the columns, without the report or the summary.

    ``acceleration``: the centre's acceleration for Wk; by default the mean over each step,
    the difference of ``v_center`` over the step. Travel: body minus road (the paper's model,
    no wheels).
    Actuator energies: the steps of the simulator's exact work ``W_act_*`` split by sign.

    """
    fs = 1.0 / (columns['t'][1] - columns['t'][0])
    if acceleration is None:
        acceleration = np.diff(columns['v_center']) * fs
    result = {name: (peak(columns[name]), rms(columns[name]))
              for name in ('z_front', 'z_center', 'z_rear', 'v_front', 'pitch')}
    result['a_w'] = weighted_rms('Wk', acceleration, fs)
    result['vdv'] = vdv('Wk', acceleration, fs)
    for axle in AXLES:
        result[f'travel_{axle}'] = suspension_travel(columns[f'z_{axle}']
                                                     - columns[f'z_road_{axle}'])
        steps = np.diff(columns[f'W_act_{axle}'])
        result[f'actuator_{axle}'] = {
            'force_peak': peak(columns[f'F_act_{axle}']),
            'force_rms': rms(columns[f'F_act_{axle}']),
            'energy_delivered': float(np.sum(steps[steps > 0.0])),
            'energy_absorbed': float(-np.sum(steps[steps < 0.0]))}
        result[f'road_{axle}'] = energy_balance(columns[f'P_{axle}'], fs)
    return result


def realtime_summary(plant_log):
    """
    Return the counts of a realtime plant's ``scenario finished`` line in ``plant_log``.

    ``(steps, wall time [s], steps without a command, late steps, largest lag [ms])``; the
    test fails, showing the log, when there is no such line.

    """
    found = re.search(r'scenario finished: (\d+) steps in ([0-9.]+) s wall time .*?'
                      r'(\d+) without a command, (\d+) late, \d+ resends, largest lag '
                      r'([0-9.]+) ms', plant_log)
    assert found, plant_log
    steps, wall, stale, late, lag = found.groups()
    return int(steps), float(wall), int(stale), int(late), float(lag)


def latest_status(diagnostics, node, after=0):
    """Return (level, message, values) of the newest status of ``node``, or None."""
    for array in reversed(diagnostics.snapshot()[after:]):
        for status in array.status:
            if status.name.startswith(f'/{node}:'):
                return (status.level, status.message,
                        {kv.key: kv.value for kv in status.values})
    return None


def level_of(level):
    """Return a DiagnosticStatus level as an int (rclpy gives it as bytes)."""
    return level if isinstance(level, int) else int.from_bytes(level, 'little')


def wait_status(diagnostics, node, predicate, timeout, after=0):
    """
    Wait for a status of ``node`` meeting predicate; return (test time seen, status).

    Only statuses from the ``after``-th /diagnostics message on count.

    """
    found = wait_for(lambda: (lambda s: s if s is not None and predicate(s) else None)(
        latest_status(diagnostics, node, after)), timeout, interval=0.01)
    return (time.monotonic(), found) if found else (None, latest_status(diagnostics, node))


def stamp(message, sec, nanosec=0):
    """Set ``header.stamp`` of ``message`` and return it."""
    message.header.stamp = Time(sec=sec, nanosec=nanosec)
    return message


def bad_joint_states(make):
    """
    Return ``(reason, message)`` pairs of bad JointStates built from ``make()``, a valid one.

    One message per way of being bad; every one would be valid but for that.

    """
    def variant(change):
        message = make()
        change(message)
        return message

    def set_value(field, value):
        def change(message):
            values = list(getattr(message, field))
            values[0] = value
            setattr(message, field, values)
        return change

    def renamed(names):
        def change(message):
            message.name = names(list(message.name))
        return change

    def resized(message):
        message.velocity = list(message.velocity) + [0.0]

    def drop_last(message):
        message.name = list(message.name)[:-1]
        for field in ('position', 'velocity', 'effort'):
            setattr(message, field, list(getattr(message, field))[:-1])

    return [
        ('non-finite', variant(set_value('position', math.nan))),
        ('non-finite', variant(set_value('effort', -math.inf))),
        ('size', variant(resized)),
        ('size', variant(lambda m: setattr(m, 'position', list(m.position)[:-1]))),
        ('names', variant(renamed(lambda n: n[:-1] + ['not_a_joint']))),   # unknown
        ('names', variant(drop_last)),                                      # missing
        ('names', variant(renamed(lambda n: [n[0]] + n[:-1]))),            # repeated
        ('range', variant(set_value('velocity', 1e12))),
        ('stamp', stamp(make(), 1_000_000)),        # 1e6 s ahead
        ('stamp', stamp(make(), -100)),             # before the start of time
        ('stamp', stamp(make(), 0)),                # before the last step (sent later on)
    ]


# road_profile driven on its /clock (test_road_profile_node, test_road_preview_node) ----

#: [s] for the node to start and the graph to connect
ROAD_DISCOVERY_TIMEOUT = 10.0
#: [s] for one sample after a clock tick
SAMPLE_TIMEOUT = 2.0


class ProfileRecorder:
    """Collects ``road/profile`` messages: stamp [ns], names, position, velocity, effort."""

    def __init__(self, graph, topic):
        self.samples = []
        self.received = 0       # messages, repeated answers included
        self.by_stamp = {}
        self.different = []     # a stamp answered twice with different samples
        self.condition = threading.Condition()
        self.subscription = graph.node.create_subscription(
            JointState, topic, self.on_profile, 1000)

    def on_profile(self, message):
        self.received += 1
        sample = (message.header.stamp.sec * 10 ** 9 + message.header.stamp.nanosec,
                  list(message.name), list(message.position), list(message.velocity),
                  list(message.effort))
        with self.condition:
            first = self.by_stamp.setdefault(sample[0], sample)
            if first is not sample:     # a repeated tick's answer: kept once
                if first != sample:
                    self.different.append((first, sample))
                return
            self.samples.append(sample)
            self.condition.notify_all()

    def wait_for_stamp(self, nanoseconds, timeout=SAMPLE_TIMEOUT):
        with self.condition:
            return self.condition.wait_for(
                lambda: self.samples and self.samples[-1][0] >= nanoseconds, timeout)

    def arrays(self):
        with self.condition:
            samples = list(self.samples)
            assert not self.different, self.different[:3]
        stamps = np.array([s[0] for s in samples], dtype=np.int64)
        return (stamps, np.array([s[2] for s in samples]), np.array([s[3] for s in samples]),
                np.array([s[4] for s in samples]), [s[1] for s in samples])


def time_message(nanoseconds):
    return Time(sec=nanoseconds // 10 ** 9, nanosec=nanoseconds % 10 ** 9)


def connect(graph, process, publishers=(), recorder=None):
    """Wait until the node runs and every test publisher and subscription is matched."""
    def connected():
        if not process.running:
            return True
        return all(p.get_subscription_count() > 0 for p in publishers) and (
            recorder is None or recorder.subscription.get_publisher_count() > 0)

    assert wait_for(connected, ROAD_DISCOVERY_TIMEOUT), process.describe()
    assert process.running, process.describe()


def run_lockstep(clock_publisher, recorder, tick_ns, before_tick=None):
    """
    Publish each /clock tick, waiting for its sample before the next one.

    /clock is best effort and the node's subscription may match a little after rclpy's own
    one, and its publisher may match this reader a little after this side sees it: a tick
    without an answer within 50 ms is sent again (the node answers a repeated tick with the
    samples it sent from it on; the recorder keeps one sample per stamp).

    """
    for tick in tick_ns:
        if before_tick is not None:
            before_tick(tick)
        for _ in range(int(SAMPLE_TIMEOUT / 0.05)):
            clock_publisher.publish(Clock(clock=time_message(int(tick))))
            if recorder.wait_for_stamp(int(tick), timeout=0.05):
                break
        else:
            pytest.fail(f'no road/profile sample for t = {tick} ns')
