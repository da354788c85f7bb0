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

from graph_checks import assert_equals_offline
import numpy as np
import pytest
from ros_process import describe_all, scenario_copy, start_graph, TopicRecorder, wait_for
from sensor_msgs.msg import JointState

pytestmark = pytest.mark.slow

PAPER = Path(__file__).resolve().parents[1] / 'config' / 'paper_bump.yaml'
DURATION = 2.0  # [s] of simulated time
RUN_TIMEOUT = 60.0  # [s] wall time for the whole run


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


@pytest.mark.parametrize('mode', ['passive', 'active'])
def test_lockstep_graph_equals_offline_simulator(launcher, probe, tmp_path, mode):
    scenario = scenario_copy(PAPER, tmp_path / 'paper_short.yaml',
                             {'suspension_plant': {'duration': DURATION,
                                                   # no fallback on a load spike
                                                   'command_timeout': 10.0}})
    state, processes = run_graph(launcher, probe, scenario, mode)
    error, offline = assert_equals_offline(state.settled(), scenario, mode)
    print(f'{mode}: max |z graph - z offline| = {error:.3g} m over {len(offline["t"])} steps')
    # The run is a real bump response, not zeros equal to zeros.
    assert np.max(np.abs(offline['z_front'])) > (1e-3 if mode == 'passive' else 1e-5)
    if mode == 'active':
        assert np.max(np.abs(offline['F_act_front'])) > 50.0
    for name, process in processes.items():
        assert process.running or name == 'plant', process.describe()


SEDAN_ISO = Path(__file__).resolve().parents[1] / 'config' / 'sedan_iso_c.yaml'


def test_lockstep_preview_on_a_rough_road_equals_offline(launcher, probe, tmp_path):
    # The sedan on its ISO class C road (the road enters as a displacement) with the preview
    # law: its feed-forward is the estimator's road-rate estimate at the front, which the
    # estimate topics must carry to the controller (estimate/road_force, road_front).
    scenario = scenario_copy(SEDAN_ISO, tmp_path / 'sedan_preview.yaml', {
        'suspension_plant': {'duration': 1.0, 'command_timeout': 10.0},
        'suspension_controller': {'law': 'preview'}})
    state, processes = run_graph(launcher, probe, scenario, 'active')
    error, offline = assert_equals_offline(state.settled(), scenario, 'active',
                                           road_force=False)
    print(f'sedan, preview: max |z graph - z offline| = {error:.3g} m over '
          f'{len(offline["t"])} steps')
    assert np.max(np.abs(offline['F_act_rear'])) > 50.0
