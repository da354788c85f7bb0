# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The suspension_controller reads road/preview: lockstep as offline, bad previews dropped.

* The four nodes in lockstep over DDS on config/sedan_iso_c_perception.yaml (the preview
  law's front feed-forward from road/preview) shortened to 1 s: ``suspension/state`` equals
  ``suspension simulate`` of the same file (assert_equals_offline, 1e-9; the difference is
  printed), and the controller's /diagnostics say it used the previews: none dropped, no
  step gone on without its capture, the front fell back to wheelbase preview for exactly
  the steps before the first capture is available (latency * rate_hz, as offline).
* The step protocol's hold (StepProtocol ``may_compute`` with the PreviewGate), in
  process: a complete lockstep step waits for the capture it needs, the steps after it
  behind it, in order; a capture that never comes is given up on after ``input_timeout``,
  and the steps after it go on at once until a preview comes again.
* A realtime controller alone (its peers from a model_file), fed by the test: a preview
  with a height not finite and one in another frame are dropped and counted by reason on
  /diagnostics (WARN while the drops grow, OK after), the law falls back to wheelbase
  preview (every step counted, zero feed-forward); a good preview of a road rising 1 cm a
  metre gives the front the feed-forward ``-gain * b_front * speed * slope`` (analytic).

"""

import math
from pathlib import Path
import time

from active_suspension.control.estimators import Estimate
from active_suspension.control.preview import PreviewBuffer
from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.model.plant import PlantConfig, VehiclePlant
from active_suspension.nodes.cloud import preview_cloud
from active_suspension.nodes.guard import leased_publisher
from active_suspension.nodes.messages import estimate_road_force_message
from active_suspension.protocol.inputs import StepInput
from active_suspension.protocol.preview import PreviewGate
from active_suspension.protocol.step import StepProtocol
from active_suspension.road.perception import bin_distances, PreviewSchedule
from active_suspension.scenario import load_scenario
from active_suspension.sim.offline import simulate
from diagnostic_msgs.msg import DiagnosticArray
from graph_checks import assert_equals_offline, level_of, wait_status
import numpy as np
import pytest
from ros_process import (
    describe_all, GraphProbe, scenario_copy, stamp_of, start_graph, TopicRecorder, wait_for)
from sensor_msgs.msg import JointState, PointCloud2

pytestmark = pytest.mark.slow

PERCEPTION = Path(__file__).resolve().parents[1] / 'config' / 'sedan_iso_c_perception.yaml'
DURATION = 1.0      # [s] of simulated time
RUN_TIMEOUT = 90.0  # [s] wall time of the lockstep run
CONTROLLER = 'suspension_controller'


def controller_values(diagnostics, predicate=lambda level, values: True):
    """Return (level, message, values) of every controller status meeting ``predicate``."""
    found = []
    for array in diagnostics.snapshot():
        for status in array.status:
            if status.name.startswith(f'/{CONTROLLER}:'):
                values = {kv.key: kv.value for kv in status.values}
                if predicate(level_of(status.level), values):
                    found.append((level_of(status.level), status.message, values))
    return found


def test_perception_lockstep_graph_equals_offline_simulator(launcher, probe, tmp_path):
    scenario = scenario_copy(PERCEPTION, tmp_path / 'perception_short.yaml',
                             {'suspension_plant': {'duration': DURATION,
                                                   'command_timeout': 10.0}})
    state = TopicRecorder(probe, JointState, '/suspension/state', raw=True)
    diagnostics = TopicRecorder(probe, DiagnosticArray, '/diagnostics')

    def connect(processes):
        assert wait_for(lambda: state.connected, 20.0), describe_all(processes)

    processes = start_graph(launcher, scenario, 'active', None, connect)
    plant = processes['plant']
    assert wait_for(lambda: not plant.running, RUN_TIMEOUT), describe_all(processes)
    assert plant.wait(5.0) == 0, plant.describe()
    error, offline = assert_equals_offline(state.settled(expected=round(DURATION * 1000) + 1),
                                           scenario, 'active', road_force=False)
    steps = len(offline['t'])
    print(f'perception: max |z graph - z offline| = {error:.3g} m over {steps} steps')
    assert error == 0.0     # bit for bit: the same numbers through DDS as offline
    assert np.max(np.abs(offline['F_act_front'])) > 100.0      # a real active run

    # the controller (still running) reports its last step: what it did with the previews
    _, status = wait_status(diagnostics, CONTROLLER,
                            lambda s: s[2].get('steps') == str(steps), 20.0)
    assert status is not None and status[2].get('steps') == str(steps), status
    values = status[2]
    counts = simulate(scenario, mode='active').summary['preview']
    road = load_scenario(scenario).section('road_profile')
    # before the first capture is available (its latency) the front has no preview
    before_first = round(road['perception.latency'] * road['rate_hz'])
    print(f'previews: graph {values["previews received"]} taken, offline {counts}')
    assert counts['fallback_steps'] == {'front': before_first, 'rear': 0}
    assert int(values['preview fallback steps front']) == before_first
    assert int(values['preview fallback steps rear']) == 0         # rear: wheelbase, not asked
    # every capture the offline run had (the graph's look-ahead may have delivered more)
    assert int(values['previews received']) >= counts['previews'] > 90
    assert values['previews dropped'] == '0'
    assert values['preview steps given up'] == '0'
    assert values['steps waiting for a preview'] == '0'
    for name, process in processes.items():
        assert process.running or name == 'plant', process.describe()


class Outbox:
    """What a step node sends, kept: each computed step's stamp."""

    def __init__(self):
        self.sent = []

    def send(self, stamp, answer):
        self.sent.append(stamp)

    def resend(self, stamp):
        self.sent.append(('again', stamp))

    def stale(self, clock_ns):
        raise AssertionError('lockstep: never stale')

    def report(self):
        pass

    info = warning = staticmethod(lambda text, throttle=None: None)


def test_a_lockstep_step_waits_for_its_capture_and_not_for_a_silent_source():
    ms = 1_000_000
    buffer = PreviewBuffer(latency_ns=20 * ms, max_age_ns=100 * ms, keep_ns=1000 * ms)
    gate = PreviewGate(PreviewSchedule(100.0, 0.02), buffer, timeout=2.0)
    outbox = Outbox()
    step_input = StepInput({'estimate': lambda message: message}, True, 0.001, 1.0, 1.0,
                           stamp_of=lambda message: message)
    protocol = StepProtocol(step_input, lambda stamp, values: None, outbox, lambda: None,
                            2.0, 'estimates', outbox, gate.ready)
    x = np.linspace(0.5, 10.0, 20)

    def take(steps, wall):
        for k in steps:
            protocol.take('estimate', k * ms, k * ms, wall)

    take(range(26), 0.0)
    # until 20 ms no capture is available; step 20 ms needs capture 0
    assert outbox.sent == [k * ms for k in range(20)] and protocol.held == 6
    buffer.add(0, x, 0.0 * x)
    protocol.retry(0.1)
    assert outbox.sent == [k * ms for k in range(26)] and protocol.held == 0
    take(range(26, 35), 0.2)        # step 30 ms needs capture 1 (10 ms), which never comes
    assert outbox.sent[-1] == 29 * ms and protocol.held == 5
    protocol.retry(2.19)
    assert protocol.held == 5 and gate.given_up == 0
    protocol.retry(2.2)             # waited input_timeout: it and those held behind it go
    assert outbox.sent == [k * ms for k in range(35)] and gate.given_up == 5
    take(range(35, 41), 2.3)        # the source is silent: no wait (capture 2 at 40 ms too)
    assert outbox.sent[-1] == 40 * ms and protocol.held == 0 and gate.given_up == 11
    buffer.add(20 * ms, x, 0.0 * x)   # it is back (capture 2): steps wait for it again
    take(range(41, 51), 2.4)
    assert outbox.sent[-1] == 49 * ms and protocol.held == 1 and gate.given_up == 11


def sloped_preview(stamp, slope, frame_id='base_footprint', bad=None, near=0.5):
    """Return a road/preview of the sedan sensor's bins (from ``near``), heights ``slope x``."""
    x = bin_distances(near, near + 9.5, 0.05)
    z = slope * x
    if bad == 'non-finite':
        z[7] = math.nan
    return preview_cloud(stamp, x, z, frame_id=frame_id)


def test_bad_previews_are_dropped_counted_and_the_law_falls_back(
        launcher, probe, tmp_path, domain_id):
    car = scenario_copy(PERCEPTION, tmp_path / 'car.yaml',
                        {'suspension_plant': {'clock_mode': 'realtime'}})
    scenario = load_scenario(car)
    plant = VehiclePlant(PlantConfig.from_params(scenario.params(PLANT_PARAMS)))
    states = list(plant.model.states)
    controller = launcher.start('controller', car, {
        'model_file': str(car), 'input_timeout': 60.0, 'input_max_age': 60.0,
        'preview.max_age': 5.0})          # no age limit on a loaded machine
    diagnostics = TopicRecorder(probe, DiagnosticArray, '/diagnostics')
    commands = TopicRecorder(probe, JointState, '/actuator/command')
    # the estimates from a node named as the estimator (the controller's guard expects it)
    estimator = GraphProbe(domain_id, name='bump_estimator')
    try:
        estimates = leased_publisher(estimator.node, JointState, '/estimate/road_force', 100)
        previews = leased_publisher(estimator.node, PointCloud2, '/road/preview', 100)
        assert wait_for(lambda: estimates.get_subscription_count() and
                        previews.get_subscription_count() and commands.connected, 30.0), \
            controller.describe()
        zero = Estimate.zero(plant.model.nstates)

        def step(first_ns, count):
            # count steps of zero estimates; return their commands (front, rear) by stamp;
            # each step once the one before is answered (a realtime controller that finds
            # several waiting answers the newest only)
            wanted = [first_ns + k * 1_000_000 for k in range(1, count + 1)]
            for stamp in wanted:
                estimates.publish(estimate_road_force_message(stamp, zero, states))
                assert wait_for(lambda: stamp in {stamp_of(m) for m in commands.snapshot()},
                                20.0, 0.001), controller.describe()
            forces = {stamp_of(m): tuple(m.effort) for m in commands.snapshot()}
            return [forces[stamp] for stamp in wanted]

        # connected: a preview of the road far ahead (no wheel on it yet: the law falls
        # back), sent again (a repeat, not a fault) until the best-effort reader has it
        far = time.time_ns()
        while not controller_values(diagnostics, lambda level, v: (
                v.get('previews received') == '1')):
            previews.publish(sloped_preview(far, 0.01, near=40.0))
            assert controller.running and time.time_ns() - far < 30e9, controller.describe()
            time.sleep(0.2)

        # bad: a height not finite, a preview in the map frame
        t0 = time.time_ns()
        previews.publish(sloped_preview(t0, 0.01, bad='non-finite'))
        previews.publish(sloped_preview(t0, 0.01, frame_id='map'))
        dropped = wait_for(lambda: controller_values(diagnostics, lambda level, v: (
            level == 1 and v.get('previews dropped non-finite') == '1' and
            v.get('previews dropped frame') == '1')), 20.0)
        assert dropped, controller_values(diagnostics)[-1:]
        level, message, values = dropped[0]
        assert 'road/preview dropped: 1 non-finite, 1 frame' in message, message
        assert values['previews received'] == '1'
        # no preview covers the front wheel: every step falls back to wheelbase preview
        # (zero estimates: no force at all)
        assert step(t0, 5) == [(0.0, 0.0)] * 5

        # good: the road rises 1 cm a metre ahead
        slope = 0.01
        t1 = time.time_ns()
        previews.publish(sloped_preview(t1, slope))
        assert wait_for(lambda: controller_values(diagnostics, lambda level, v: (
            v.get('previews received') == '2' and
            v.get('preview fallback steps front') == '5')), 20.0), \
            controller_values(diagnostics)[-1:]
        forces = step(t1, 5)
        # one step of processing delay: the first is the last step before the preview's
        sections = {name: scenario.section(name) for name in (
            'road_profile', 'suspension_plant', 'suspension_controller')}
        expected = -sections['suspension_controller']['gain'] * \
            sections['suspension_plant']['vehicle.b_front'] * \
            sections['road_profile']['speed'] * slope
        assert forces[0] == (0.0, 0.0)
        for front, rear in forces[1:]:
            # the heights are float32 in the message: 1e-9 m on 1e-2 m, 1e-4 N here
            assert front == pytest.approx(expected, abs=1e-3)
            assert rear == 0.0                  # the rear's from the wheelbase
        assert expected == pytest.approx(-600.0)
        after = wait_for(lambda: controller_values(diagnostics, lambda level, v: (
            v.get('steps') == '10')), 20.0)
        assert after, controller_values(diagnostics)[-1:]
        level, message, values = after[-1]
        assert values['preview fallback steps front'] == '5'        # none more
        assert values['previews dropped'] == '2'
        assert level == 0, message              # the drops no longer grow: OK again
        assert controller.running, controller.describe()
    finally:
        estimator.shutdown()
