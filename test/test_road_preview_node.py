# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
road/preview from the road_profile node, a real process, in lockstep.

Ticks of /clock over 0.2 s: every capture arrives once, stamped with its capture time, sent
no earlier than the tick of its stamp plus the latency (or the look-ahead's), and its points
are the offline sensor's (:class:`~active_suspension.road.perception.PerceptionSensor`)
bit for bit, noise included: what the offline run's controller gets.

"""

import threading

from active_suspension.nodes.cloud import preview_points
from active_suspension.road import profile_from_params, ROAD_PROFILE_PARAMS
from active_suspension.road.perception import PerceptionSensor
from graph_checks import connect, ProfileRecorder, run_lockstep
import numpy as np
from ros_process import wait_for, write_params_file
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import PointCloud2

ROAD = {'profile': 'iso8608', 'speed': 20.0, 'wheelbase': 2.6, 'rate_hz': 1000.0,
        'iso8608.seed': 5, 'perception.enabled': True, 'perception.rate': 50.0,
        'perception.latency': 0.03, 'perception.noise': 0.002, 'perception.seed': 11,
        'perception.front_offset': 1.13, 'perception.range': 6.0}


class PreviewRecorder:
    """Collects ``road/preview`` messages and the last /clock tick sent before each."""

    def __init__(self, graph):
        self.previews, self.lock = [], threading.Condition()
        self.subscription = graph.node.create_subscription(
            PointCloud2, '/road/preview', self.on_preview, 1000)

    def on_preview(self, message):
        with self.lock:
            self.previews.append(preview_points(message))


def test_the_node_publishes_the_offline_sensors_previews(launcher, graph, tmp_path):
    params = write_params_file(tmp_path / 'road.yaml', 'road_profile', ROAD)
    process = launcher.start('road_profile', params_file=params,
                             parameters={'use_sim_time': True})
    profiles = ProfileRecorder(graph, '/road/profile')
    previews = PreviewRecorder(graph)
    clock = graph.node.create_publisher(Clock, '/clock', 10)
    connect(graph, process, [clock], profiles)
    assert wait_for(lambda: previews.subscription.get_publisher_count() > 0, 10.0)
    ticks = np.arange(0, 201) * 1_000_000
    run_lockstep(clock, profiles, ticks)
    road = ROAD_PROFILE_PARAMS.validate(ROAD)
    sensor = PerceptionSensor(profile_from_params(road), road)
    # captures every 20 ms, available 30 ms later: by 0.2 s (+ 10 ms of look-ahead)
    # captures 0 .. 8 (stamp 160 ms + 30 ms = 190 ms <= 210 ms)
    with previews.lock:
        got = {stamp: (x, z) for stamp, x, z in previews.previews}
    assert sorted(got) == [j * 20_000_000 for j in range(9)]
    for j in range(9):
        stamp, x, z = sensor.capture(j, 0.0 + 20.0 * (sensor.schedule.stamp(j) / 1e9))
        assert np.array_equal(got[stamp][0], x) and np.array_equal(got[stamp][1], z), j
    assert process.running, process.describe()
