# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The lockstep graph over a simulated bus equals the offline simulator, whatever the bus does.

The four nodes' protocols, cores and message conversions run in one process
(:mod:`simulated_graph`); each incident that once needed a multi-process run to show is a
test here, and a property test holds the run bit for bit to ``suspension simulate`` under
any loss, duplication, delay and reordering that eventually delivers.

"""

from pathlib import Path

from active_suspension.nodes.messages import stamp_ns
from hypothesis import given, HealthCheck, settings, strategies as st
import numpy as np
import pytest
from simulated_graph import build_graph, Faults, offline_columns, state_arrays

CONFIG = Path(__file__).resolve().parents[1] / 'config'
PAPER = CONFIG / 'paper_bump.yaml'
SEDAN_ISO = CONFIG / 'sedan_iso_c.yaml'
#: The topics of the step protocol (the test's own reader of suspension/state is not).
PROTOCOL_TOPICS = ('/clock', 'road/profile', 'sensors/imu', 'sensors/suspension',
                   'sensors/road_force', 'estimate/road_force', 'estimate/state',
                   'actuator/command')
#: A short paper run: both axles over the bump (front at 0.1 s, rear at 0.5 s).
SHORT = {'duration': 0.7}
#: Timeouts no lossy run reaches: the run must equal offline, never fall back.
PATIENT = {'plant': dict(SHORT, command_timeout=3600.0),
           'estimator': {'input_timeout': 60.0}, 'controller': {'input_timeout': 60.0}}
#: Round-off between the offline engine's vectorised road or passive solution and the
#: graph's step-by-step one: far below anything physical (1e-15 m is a femtometre).
ROUND_OFF = 1e-15


def run(scenario=PAPER, mode='active', limit=600.0, **kwargs):
    """Build and run a graph; return it and its suspension/state once per step."""
    graph = build_graph(scenario, mode, **kwargs)
    assert graph.run(limit), (graph.plant.phase, graph.plant.step,
                              graph.logs['plant'].lines[-5:])
    return graph, graph.unique_states()


def assert_equals_offline(states, scenario, mode='active', atol=0.0, **overrides):
    """Assert the recorded states equal the offline run (``atol`` 0: bit for bit)."""
    offline = offline_columns(scenario, mode, **overrides)
    stamps, position, velocity, _ = state_arrays(states)
    assert len(states) == len(offline['t'])
    np.testing.assert_array_equal(stamps, np.round(offline['t'] * 1e9).astype(np.int64))
    for k, point in enumerate(('front', 'center', 'rear')):
        np.testing.assert_allclose(position[:, k], offline[f'z_{point}'], rtol=0, atol=atol,
                                   err_msg=f'z_{point}')
        np.testing.assert_allclose(velocity[:, k], offline[f'v_{point}'], rtol=0, atol=atol,
                                   err_msg=f'v_{point}')
    return offline


@pytest.mark.parametrize('scenario, mode, atol', [
    (PAPER, 'active', 0.0), (PAPER, 'passive', ROUND_OFF), (SEDAN_ISO, 'active', 0.0)],
    ids=['paper-active', 'paper-passive', 'sedan-active'])
def test_graph_over_a_perfect_bus_equals_offline(scenario, mode, atol):
    plant = {'duration': 0.6}
    graph, states = run(scenario, mode, plant=plant)
    offline = assert_equals_offline(states, scenario, mode, atol, plant=plant)
    assert np.max(np.abs(offline['z_front'])) > 1e-5      # a real response, not zeros
    assert graph.plant.resends == 0 and graph.plant.stale_steps == 0


def lose_once(predicate):
    """Return a ``Faults.lose`` that loses each delivery ``predicate`` picks, once."""
    lost = set()

    def lose(topic, receiver, message):
        if not hasattr(message, 'header'):
            return False
        key = (topic, receiver, stamp_ns(message.header.stamp))
        if key in lost or not predicate(*key):
            return False
        lost.add(key)
        return True
    return lose


def test_a_lost_first_road_sample_is_sent_again():
    # The plant resends the tick of a step whose road sample it did not get; road_profile
    # answers a repeated tick (once it only answered new ones, and the plant waited for
    # ever for the sample of t = 0).
    faults = Faults(lose=lose_once(lambda topic, receiver, stamp:
                                   topic == 'road/profile' and receiver == 'plant'
                                   and stamp == 0))
    graph, states = run(faults=faults, plant=SHORT)
    assert graph.bus.dropped['road/profile'] == 1 and graph.plant.resends == 1
    assert_equals_offline(states, PAPER, plant=SHORT)


def test_a_reader_matched_after_the_first_burst_gets_the_road_ahead_back_at_once():
    # Discovery is not symmetric: the plant saw the road's publisher, but the road's writer
    # matched the plant's reader only after the first tick's burst (t = 0 and the 10 samples
    # ahead). One repeated tick brings every sample from it on back, not one at a time.
    faults = Faults(lose=lose_once(lambda topic, receiver, stamp:
                                   topic == 'road/profile' and receiver == 'plant'
                                   and stamp <= 10_000_000))
    graph, states = run(faults=faults, plant=SHORT)
    assert graph.bus.dropped['road/profile'] == 11
    assert graph.plant.resends == 1, graph.plant.resends
    assert_equals_offline(states, PAPER, plant=SHORT)


def test_estimates_for_the_step_after_the_clock_are_in_the_input_window():
    # A lockstep plant sends a step's sensors before that step's /clock: with
    # input_max_ahead 0 (and no sensor or actuator delay: no sensors sent for steps ahead) the
    # estimator and controller must still take them (the window is one step beyond their
    # clock). Once the window ended at the clock and every step waited for a resend.
    strict = {'input_max_ahead': 0.0}
    plant = dict(SHORT, sensor_delay=0.0, actuator_delay=0.0)
    graph, states = run(plant=plant, estimator=strict, controller=strict)
    assert graph.plant.resends == 0
    assert graph.estimator.step_input.rejected == graph.controller.step_input.rejected == 0
    assert_equals_offline(states, PAPER, plant=plant)


def test_preview_feed_forward_reaches_the_controller():
    # The preview law feeds the front's road-rate estimate forward to the rear: it must
    # cross from the estimator to the controller in estimate/road_force (road_front). Once
    # it arrived as zeros, and the graph's rear force differed from offline at step 125.
    over = {'plant': {'duration': 0.6}, 'controller': {'law': 'preview'}}
    graph, states = run(SEDAN_ISO, **over)
    offline = assert_equals_offline(states, SEDAN_ISO, atol=ROUND_OFF, **over)
    assert np.max(np.abs(offline['F_act_rear'])) > 50.0


def test_a_recorder_matched_late_records_the_whole_run_when_the_plant_waits_for_it():
    # bringup --record makes the plant wait for the recorder's first recorder/progress;
    # here discovery matches the recorder at 0.8 s, after the plant would have started
    # (0.5 s, once its peers are matched and discovery settled; it is busy 1 ms a message).
    slow = Faults(cost={'plant': 1e-3})
    graph, states = run(plant=dict(SHORT, wait_for_recorder=True), recorder_at=0.8,
                        wait_for_recorder=True, faults=slow)
    assert stamp_ns(states[0].header.stamp) == 0
    assert_equals_offline(states, PAPER, plant=SHORT)
    # Without waiting, the same recorder misses the start of the run.
    graph, states = run(plant=SHORT, recorder_at=0.8, faults=slow)
    assert stamp_ns(states[0].header.stamp) > 0 and len(states) < graph.plant.steps


def test_a_lagging_sensor_topic_after_a_pause_does_not_block_the_estimator():
    # The estimator paused (SIGSTOP) while the plant went on without commands (passive),
    # then one sensor topic lagging the others by far more steps than the synchronizer
    # holds, as its reader repaired what it missed. Evicting only the newest steps filled
    # the synchronizer with steps that never complete, and no step completed again (a CI
    # run hung so; here the estimator stopped at step 64). The plant is busy 1 ms a message,
    # the estimator and controller 0.1 ms: they can catch up.
    faults = Faults(cost={'plant': 1e-3, 'estimator': 1e-4, 'controller': 1e-4})
    graph = build_graph(PAPER, 'active', faults=faults, plant={'duration': 2.0,
                                                               'command_timeout': 0.1})
    graph.bus.pause('estimator', 0.6, 0.2)
    graph.bus.hold('estimator', 'sensors/road_force', 0.9)
    assert graph.run(600.0)
    plant_log = [text for _, text in graph.logs['plant'].lines]
    assert any('zero force until commands return' in text for text in plant_log)
    assert any(text == 'actuator commands are back' for text in plant_log), plant_log
    synchronizer = graph.estimator.step_input.synchronizer
    assert synchronizer.pending <= 64 and synchronizer.evicted > 1000
    # the estimator stepped again, through the lagging topic's backlog to the end
    assert graph.estimator.steps > 1000
    assert graph.estimator.last_stamp >= 1_900_000_000


def test_a_lost_estimate_is_asked_for_again_after_later_steps():
    # With a loop delay several sensor sets are in flight. An estimate lost on its way to
    # the controller: the controller holds the later steps for it (steps go in order), the
    # plant resends its sensors, and the estimator answers that older step again.
    faults = Faults(lose=lose_once(lambda topic, receiver, stamp:
                                   topic == 'estimate/road_force' and stamp == 300_000_000))
    graph, states = run(faults=faults, plant=SHORT)
    assert graph.plant.resends >= 1 and graph.plant.stale_steps == 0
    assert graph.controller.step_input.synchronizer.skipped == 0
    assert_equals_offline(states, PAPER, plant=SHORT)


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(drop=st.sampled_from([0.0, 0.05, 0.3]), duplicate=st.sampled_from([0.0, 0.05, 0.3]),
       jitter=st.sampled_from([0.0, 1e-4, 3e-3]), reorder=st.booleans(),
       seed=st.integers(0, 2 ** 16))
def test_lockstep_over_a_lossy_bus_equals_offline_bit_for_bit(
        drop, duplicate, jitter, reorder, seed):
    faults = Faults(drop=drop, duplicate=duplicate, jitter=jitter, reorder=reorder,
                    topics=PROTOCOL_TOPICS)
    graph, states = run(faults=faults, seed=seed, limit=1e5, **PATIENT)
    assert graph.plant.stale_steps == 0
    assert_equals_offline(states, PAPER, plant=PATIENT['plant'])


def test_a_road_linear_between_its_samples_equals_offline_with_that_road():
    """road_model linear: each step waits for the next sample; the road is straight between."""
    from active_suspension.model.plant import PlantConfig, VehiclePlant
    from active_suspension.model.parameters import PLANT_PARAMS
    from active_suspension.model.road_input import linear_road_input
    from active_suspension.road import ROAD_PROFILE_PARAMS
    from active_suspension.scenario import load_scenario
    from active_suspension.sim.closed_loop import LoopConfig, run_closed_loop
    from active_suspension.sim.offline import road_under_axles
    from active_suspension.control.parameters import CONTROLLER_PARAMS, ESTIMATOR_PARAMS
    plant = {'duration': 0.6, 'road_model': 'linear'}
    graph, states = run(PAPER, 'active', plant=plant)
    scenario = load_scenario(PAPER)
    scenario.sections['suspension_plant'].update(plant)
    road, plant_params, estimator, controller = (scenario.params(table) for table in (
        ROAD_PROFILE_PARAMS, PLANT_PARAMS, ESTIMATOR_PARAMS, CONTROLLER_PARAMS))
    vehicle = VehiclePlant(PlantConfig.from_params(plant_params))
    loop = LoopConfig.from_params(vehicle.dt, plant_params, estimator, controller)
    t, height, rate = road_under_axles(road, plant_params['duration'], vehicle.dt)
    response = run_closed_loop(vehicle, linear_road_input(vehicle, t, height, rate), loop,
                               speed=road['speed'])
    _, position, _, _ = state_arrays(states)
    np.testing.assert_array_equal(position[:, 0], response['z_front'])
    np.testing.assert_array_equal(position[:, 2], response['z_rear'])
    assert np.max(np.abs(response['z_front'])) > 1e-6
    assert graph.plant.road_table is None and graph.plant.road_linear
