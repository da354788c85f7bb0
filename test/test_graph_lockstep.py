# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The node graph in lockstep mode equals the offline simulator.

Four processes (road_profile, plant, estimator, controller) over DDS run the paper's
scenario (1 ms sensor, 1 ms estimator, 1 ms controller and 2 ms actuator delay) shortened
to 2 s; every sample of ``suspension/state`` must equal ``suspension simulate`` on the same
file to 1e-9. What only DDS shows is here: real transport, discovery, QoS; the protocol's
equality in passive mode, with preview, and under lost, repeated and reordered messages is
test/test_protocol_graph.py's.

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
    state = TopicRecorder(probe, JointState, f'{namespace}/suspension/state', raw=True)

    def connect(processes):
        assert wait_for(lambda: state.connected, 20.0), describe_all(processes)

    processes = start_graph(launcher, scenario, mode, namespace or None, connect)
    plant = processes['plant']
    assert wait_for(lambda: not plant.running, RUN_TIMEOUT), describe_all(processes)
    assert plant.wait(5.0) == 0, plant.describe()
    return state, processes


def test_lockstep_graph_equals_offline_simulator(launcher, probe, tmp_path):
    scenario = scenario_copy(PAPER, tmp_path / 'paper_short.yaml',
                             {'suspension_plant': {'duration': DURATION,
                                                   # no fallback on a load spike
                                                   'command_timeout': 10.0}})
    state, processes = run_graph(launcher, probe, scenario, 'active')
    error, offline = assert_equals_offline(
        state.settled(expected=round(DURATION * 1000) + 1), scenario, 'active')
    print(f'active: max |z graph - z offline| = {error:.3g} m over {len(offline["t"])} steps')
    assert error == 0.0     # bit for bit
    # The run is a real bump response, not zeros equal to zeros.
    assert np.max(np.abs(offline['z_front'])) > 1e-5
    assert np.max(np.abs(offline['F_act_front'])) > 50.0
    for name, process in processes.items():
        assert process.running or name == 'plant', process.describe()
