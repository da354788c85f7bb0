# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The node graph in lockstep mode equals the offline simulator.

Four processes (road_profile, plant, estimator, controller) over DDS run the paper's
scenario (1 ms sensor, 1 ms estimator, 1 ms controller and 2 ms actuator delay) shortened
to 2 s; every sample of ``suspension/state`` must equal ``suspension simulate`` on the same
file to 1e-9, passive and active.

"""

from pathlib import Path

from active_suspension.sim.offline import simulate
import numpy as np
import pytest
from ros_process import describe_all, scenario_copy, stamp_of, start_graph, TopicRecorder, wait_for
from sensor_msgs.msg import JointState

pytestmark = pytest.mark.slow

PAPER = Path(__file__).resolve().parents[1] / 'config' / 'paper_bump.yaml'
DURATION = 2.0  # [s] of simulated time
RUN_TIMEOUT = 60.0  # [s] wall time for the whole run
POINTS = ('front', 'center', 'rear')


def run_graph(launcher, probe, scenario, mode, namespace=''):
    """Run the graph of ``scenario`` to its end; return the suspension/state messages."""
    state = TopicRecorder(probe, JointState, f'{namespace}/suspension/state')

    def connect(processes):
        assert wait_for(lambda: state.connected, 20.0), describe_all(processes)

    processes = start_graph(launcher, scenario, mode, namespace or None, connect)
    plant = processes['plant']
    assert wait_for(lambda: not plant.running, RUN_TIMEOUT), describe_all(processes)
    assert plant.wait(5.0) == 0, plant.describe()
    return state, processes


def assert_equals_offline(messages, scenario, mode):
    offline = simulate(scenario, mode=mode).columns
    steps = len(offline['t'])
    assert len(messages) == steps
    stamps = np.array([stamp_of(m) for m in messages])
    np.testing.assert_array_equal(stamps, np.round(offline['t'] * 1e9).astype(np.int64))
    assert all(list(m.name) == list(POINTS) + ['pitch'] for m in messages)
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
                            + offline['F_road_rear'], offline['F_road_rear'],
                            np.zeros(steps)])
    np.testing.assert_allclose(effort, road, rtol=0, atol=1e-9)
    return float(np.max(np.abs(position[:, :len(POINTS)] - np.column_stack(
        [offline[f'z_{p}'] for p in POINTS])))), offline


@pytest.mark.parametrize('mode', ['passive', 'active'])
def test_lockstep_graph_equals_offline_simulator(launcher, probe, tmp_path, mode):
    scenario = scenario_copy(PAPER, tmp_path / 'paper_short.yaml',
                             {'suspension_plant': {'duration': DURATION,
                                                   # no fallback on a load spike
                                                   'command_timeout': 10.0}})
    state, processes = run_graph(launcher, probe, scenario, mode)
    error, offline = assert_equals_offline(state.snapshot(), scenario, mode)
    print(f'{mode}: max |z graph - z offline| = {error:.3g} m over {len(offline["t"])} steps')
    # The run is a real bump response, not zeros equal to zeros.
    assert np.max(np.abs(offline['z_front'])) > (1e-3 if mode == 'passive' else 1e-5)
    if mode == 'active':
        assert np.max(np.abs(offline['F_act_front'])) > 50.0
    for name, process in processes.items():
        assert process.running or name == 'plant', process.describe()
