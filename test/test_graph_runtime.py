# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The node graph at run time: two vehicles side by side, the paper's switch, refused changes.

* ``/car1`` and ``/car2`` run different scenarios on one domain at once (each remaps
  ``/clock`` into its namespace); each equals its own offline run, so nothing crossed over;
* ``controller/set_active`` switches the law OFF from the next step on, the ``active``
  parameter switches it back ON; out-of-range and read-only changes are refused with the
  reason.

"""

from pathlib import Path
import re

from active_suspension.sim.offline import simulate
import numpy as np
import pytest
from rcl_interfaces.msg import Parameter as ParameterMessage
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from ros_process import describe_all, scenario_copy, stamp_of, start_graph, TopicRecorder, wait_for
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool

pytestmark = pytest.mark.slow

PAPER = Path(__file__).resolve().parents[1] / 'config' / 'paper_bump.yaml'
RUN_TIMEOUT = 90.0  # [s]


def test_two_vehicles_in_namespaces_do_not_cross_talk(launcher, probe, tmp_path):
    scenarios = {
        '/car1': scenario_copy(PAPER, tmp_path / 'car1.yaml',
                               {'suspension_plant': {'duration': 1.0}}),
        '/car2': scenario_copy(PAPER, tmp_path / 'car2.yaml', {
            'suspension_plant': {'duration': 0.8, 'vehicle.mass': 900.0,
                                 'vehicle.k_front': 5000.0, 'sensor_delay': 0.002},
            'road_profile': {'speed': 5.0, 'pulse.amplitude': -0.03}}),
    }
    modes = {'/car1': 'active', '/car2': 'passive'}
    # raw: a fast callback, so that the test keeps up with both plants (a plant ends once
    # its last states are acknowledged)
    recorders = {namespace: TopicRecorder(probe, JointState, f'{namespace}/suspension/state',
                                          raw=True)
                 for namespace in scenarios}
    graphs = {}

    def start(namespaces):
        # Each controller starts once the test listens to its vehicle; the next vehicle's
        # other nodes start while this one's connect (the two start-ups overlap).
        namespace, rest = namespaces[0], namespaces[1:]

        def before_controller(processes):
            if rest:
                start(rest)
            assert wait_for(lambda: recorders[namespace].connected, 20.0), \
                describe_all(processes)

        graphs[namespace] = start_graph(launcher, scenarios[namespace], modes[namespace],
                                        namespace, before_controller)

    start(list(scenarios))
    for namespace, processes in graphs.items():
        plant = processes['plant']
        assert wait_for(lambda: not plant.running, RUN_TIMEOUT), describe_all(processes)
        assert plant.wait(5.0) == 0, plant.describe()
    for namespace, scenario in scenarios.items():
        offline = simulate(scenario, modes[namespace]).columns
        messages = recorders[namespace].settled(expected=len(offline['t']))
        assert len(messages) == len(offline['t']), namespace
        position = np.array([m.position for m in messages])
        for k, point in enumerate(('front', 'center', 'rear')):
            np.testing.assert_allclose(position[:, k], offline[f'z_{point}'], rtol=0,
                                       atol=1e-9, err_msg=f'{namespace} z_{point}')


def parameter(name, value):
    if isinstance(value, bool):
        return ParameterMessage(name=name, value=ParameterValue(
            type=ParameterType.PARAMETER_BOOL, bool_value=value))
    if isinstance(value, str):
        return ParameterMessage(name=name, value=ParameterValue(
            type=ParameterType.PARAMETER_STRING, string_value=value))
    return ParameterMessage(name=name, value=ParameterValue(
        type=ParameterType.PARAMETER_DOUBLE, double_value=float(value)))


def call(client, request, timeout=10.0):
    assert client.wait_for_service(timeout_sec=timeout), client.srv_name
    future = client.call_async(request)
    assert wait_for(future.done, timeout), f'{client.srv_name} did not answer'
    return future.result()


def test_switching_active_at_run_time_and_refused_changes(launcher, probe, tmp_path):
    # A step road under both axles from t = 0: a constant road force of K A = 100 N, so the
    # counter-force command is -100 N on every step while the law is ON.
    scenario = scenario_copy(PAPER, tmp_path / 'step.yaml', {
        'road_profile': {'profile': 'step', 'step.height': 0.05, 'step.start_distance': -10.0},
        'suspension_plant': {'duration': 60.0},
        'suspension_controller': {'processing_delay': 0.0}})
    commands = TopicRecorder(probe, JointState, '/actuator/command')
    estimates = TopicRecorder(probe, JointState, '/estimate/road_force')
    # Before the controller starts: the estimator's estimate/road_force matched (the
    # controller's actuator/command has no publisher until it runs; its first commands may
    # come before the match, the checks below hold for every one received).
    processes = start_graph(
        launcher, scenario, 'active', None,
        lambda _: wait_for(lambda: estimates.connected, 20.0))
    set_active = probe.node.create_client(SetBool, '/controller/set_active')
    set_parameters = probe.node.create_client(
        SetParameters, '/suspension_controller/set_parameters')
    assert wait_for(lambda: len(commands.snapshot()) > 200, 60.0), describe_all(processes)

    answer = call(set_active, SetBool.Request(data=False))
    assert answer.success, answer.message
    switched_after = round(float(re.search(r'the step after ([0-9.]+) s', answer.message)
                                 .group(1)) * 1e9)

    def latest():
        # the newest step commanded [ns]: a count of the commands received would be short
        # of the graph's steps while this process lags behind it, and long with steps a
        # lockstep plant sent again (seen on a loaded machine: ON again 73 ms after the
        # switch, after 200 more commands)
        return max(stamp_of(m) for m in commands.snapshot())

    assert wait_for(lambda: latest() > switched_after + 200 * 1_000_000, 30.0)
    result = call(set_parameters, SetParameters.Request(parameters=[parameter('active', True)]))
    assert result.results[0].successful, result.results[0].reason

    refused = {
        'gain': (50.0, r'gain'),
        'law': ('skyhook', r'read-only parameter: law'),
        'active': ('yes', r'[Ww]rong parameter type|expected true or false'),
    }
    for name, (value, reason) in refused.items():
        result = call(set_parameters, SetParameters.Request(parameters=[parameter(name, value)]))
        assert not result.results[0].successful, name
        assert re.search(reason, result.results[0].reason), (name, result.results[0].reason)
    count = latest()
    assert wait_for(lambda: latest() > count + 200 * 1_000_000, 30.0)

    by_stamp = {stamp_of(m): m.effort[0] for m in commands.snapshot()}
    estimate = {stamp_of(m): m.effort[0] for m in estimates.snapshot()}
    stamps = sorted(by_stamp)
    on_again = min(s for s in stamps if s > switched_after and by_stamp[s] != 0.0)
    for stamp in stamps:
        if stamp <= switched_after or stamp >= on_again:
            assert by_stamp[stamp] == -estimate[stamp], stamp
            # Zero only while the first samples travel the sensor and estimator delays.
            assert by_stamp[stamp] == -100.0 or stamp < 10_000_000, stamp
        else:
            assert by_stamp[stamp] == 0.0, stamp
    # OFF from the very next step on, and it stayed OFF for a while.
    assert by_stamp[switched_after + 1_000_000] == 0.0
    assert on_again - switched_after > 100 * 1_000_000
    assert all(p.running for p in processes.values()), describe_all(processes)
