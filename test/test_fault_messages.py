# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Bad messages at the estimator and controller, without ROS: unit tests and hypothesis fuzz.

* every adapter of :mod:`active_suspension.nodes.messages` lets only ``InputError``
  escape, whatever a message holds (random names, arrays of random lengths with nan, inf
  and huge values, random stamps), and names the reason it is dropped for;
* :class:`~active_suspension.nodes.messages.StepInput` holds stamps to their window
  (lockstep and realtime), counts every drop per topic and reason, and bounds the
  synchronizer's pending steps (evictions counted);
* the estimator's and controller's step handling (``EstimatorCore`` and ``ControllerCore``
  fed through ``StepInput``, as the nodes do) keeps the state finite under random input.

"""

import math
from pathlib import Path

from active_suspension.control.estimators import ESTIMATORS
from active_suspension.control.laws import LAWS as REGISTERED_LAWS
from active_suspension.control.parameters import CONTROLLER_PARAMS, ESTIMATOR_PARAMS
from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.model.plant import PlantConfig, VehiclePlant
from active_suspension.model.sensors import MEASUREMENTS
from active_suspension.nodes.messages import (
    command_values, estimate_from_messages, estimate_from_values,
    estimate_messages, estimate_parsers, estimate_road_force_values, estimate_state_values,
    imu_message, imu_values, joint_state, joint_values, measurement_from_values,
    measurement_vector, road_force_values, sensor_messages, SENSOR_PARSERS, suspension_values,
    VALUE_LIMIT)
from active_suspension.protocol.inputs import MAX_PENDING, StampSynchronizer, StepInput
from active_suspension.protocol.stamps import DROP_REASONS, InputError
from active_suspension.scenario import load_scenario
from active_suspension.sim.closed_loop import ControllerCore, EstimatorCore, LoopConfig
from active_suspension.vehicle import AXLES
from builtin_interfaces.msg import Time
from hypothesis import given, HealthCheck, settings, strategies as st
import numpy as np
import pytest
from sensor_msgs.msg import Imu, JointState

CONFIG = Path(__file__).resolve().parents[1] / 'config'
FUZZ = settings(max_examples=300, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
CORE_FUZZ = settings(FUZZ, max_examples=200)
SENSOR_TOPICS = ('sensors/imu', 'sensors/suspension', 'sensors/road_force')
ESTIMATE_TOPICS = ('estimate/road_force', 'estimate/state')
DT_NS = 1_000_000


def plant_of(name='paper_bump.yaml', **overrides):
    scenario = load_scenario(CONFIG / name)
    plant_params = scenario.params(PLANT_PARAMS)
    estimator = dict(scenario.params(ESTIMATOR_PARAMS), **overrides.get('estimator', {}))
    controller = dict(scenario.params(CONTROLLER_PARAMS), **overrides.get('controller', {}))
    plant = VehiclePlant(PlantConfig.from_params(plant_params))
    loop = LoopConfig.from_params(plant.dt, plant_params, estimator, controller)
    return plant, loop


PAPER_PLANT, PAPER_LOOP = plant_of()
STATE_NAMES = list(PAPER_PLANT.model.states)
SEDAN = plant_of('sedan_iso_c.yaml')[0]    # wheels: the estimate has wheel joints
SEDAN_NAMES = list(SEDAN.model.states)


def stamped(message, nanoseconds=None, sec=None, nanosec=None):
    if nanoseconds is not None:
        sec, nanosec = divmod(int(nanoseconds), 1_000_000_000)
    message.header.stamp = Time(sec=sec, nanosec=nanosec)
    return message


def good_sensors(stamp, sample=None):
    sample = np.arange(len(MEASUREMENTS), dtype=float) * 0.01 if sample is None else sample
    return dict(zip(SENSOR_TOPICS, sensor_messages(stamp, sample, np.zeros(len(MEASUREMENTS)))))


def good_estimates(stamp, state_names=STATE_NAMES, plant=PAPER_PLANT):
    estimate = EstimatorCore(plant, PAPER_LOOP).step(np.full(len(MEASUREMENTS), 0.5))
    return dict(zip(ESTIMATE_TOPICS, estimate_messages(stamp, estimate, state_names)))


# Unit tests: each reason -----------------------------------------------------------------

def reason_of(function, *args, **kwargs):
    with pytest.raises(InputError) as raised:
        function(*args, **kwargs)
    return raised.value.reason


def test_joint_values_names_each_reason():
    def message(names, values):
        return JointState(name=names, position=values, velocity=values, effort=values)

    ok = message(['rear', 'front'], [2.0, 1.0])
    assert [v.tolist() for v in joint_values(ok, AXLES)] == [[1.0, 2.0]] * 3
    assert reason_of(joint_values, message(['front'], [1.0]), AXLES) == 'names'
    assert reason_of(joint_values, message(['front', 'front', 'rear'], [1.0] * 3),
                     AXLES) == 'names'
    extra = message(['front', 'rear', 'spare'], [1.0, 2.0, 3.0])
    assert joint_values(extra, AXLES)[0].tolist() == [1.0, 2.0]   # the plant's reading
    assert reason_of(joint_values, extra, AXLES, exact=True) == 'names'
    short = JointState(name=['front', 'rear'], position=[1.0], velocity=[1.0, 2.0])
    assert reason_of(joint_values, short, AXLES, ('position',)) == 'size'
    assert joint_values(short, AXLES, ('velocity',))[0].tolist() == [1.0, 2.0]
    for bad in (math.nan, math.inf, -math.inf):
        assert reason_of(joint_values, message(['front', 'rear'], [bad, 0.0]),
                         AXLES) == 'non-finite'
    huge = message(['front', 'rear'], [2e9, 0.0])
    assert joint_values(huge, AXLES)[0][0] == 2e9
    assert reason_of(joint_values, huge, AXLES, limit=VALUE_LIMIT) == 'range'


def test_the_plant_side_adapters_read_as_before():
    # command_values(message) and joint_values(message, names, fields): other joints
    # ignored, any finite value taken (the actuator model limits the force).
    command = joint_state(['rear', 'front', 'spare'], 5, effort=[-3.0, 1e12, 7.0])
    assert command_values(command).tolist() == [1e12, -3.0]
    assert reason_of(command_values, command, exact=True) == 'names'
    assert reason_of(command_values, command, limit=1e6) == 'range'
    assert issubclass(InputError, ValueError)
    assert InputError('no reason given').reason in DROP_REASONS


def test_imu_values_reasons():
    imu = imu_message(0, 0.01, 0.2, -0.3)
    np.testing.assert_allclose(imu_values(imu), [0.01, 0.2, -0.3])
    bad = imu_message(0, 0.0, 0.0, 0.0)
    bad.orientation.x = math.nan
    assert reason_of(imu_values, bad) == 'non-finite'
    bad = imu_message(0, 0.0, math.inf, 0.0)
    assert reason_of(imu_values, bad) == 'non-finite'
    bad = imu_message(0, 0.0, 0.0, 5e9)
    assert imu_values(bad)[2] == 5e9
    assert reason_of(imu_values, bad, limit=VALUE_LIMIT) == 'range'
    bad = imu_message(0, 0.0, 0.0, 0.0)
    bad.orientation.w = 3.0
    assert reason_of(imu_values, bad, limit=VALUE_LIMIT) == 'range'


def test_sensor_and_estimate_messages_round_trip():
    sample = np.linspace(-1.0, 1.0, len(MEASUREMENTS))
    sensors = good_sensors(7, sample)
    vector = measurement_vector(*(sensors[t] for t in SENSOR_TOPICS))
    parsed = [SENSOR_PARSERS[t](sensors[t]) for t in SENSOR_TOPICS]
    np.testing.assert_allclose(measurement_from_values(*parsed), vector)
    estimates = good_estimates(7)
    estimate = estimate_from_messages(*(estimates[t] for t in ESTIMATE_TOPICS), STATE_NAMES)
    parsers = estimate_parsers(STATE_NAMES)
    again = estimate_from_values(*(parsers[t](estimates[t]) for t in ESTIMATE_TOPICS))
    np.testing.assert_array_equal(estimate.to_vector(), again.to_vector())
    # The estimator's names exactly: an estimate for another model is refused.
    assert reason_of(estimate_state_values, estimates['estimate/state'],
                     STATE_NAMES + ['z_extra']) == 'names'


def test_stamp_synchronizer_pairs_and_bounds_its_pending_steps():
    sync = StampSynchronizer(('a', 'b'), max_pending=4)
    assert sync.add('a', 10, 1) == []
    assert sync.add('b', 10, 2) == [('new', 10, {'a': 1, 'b': 2})]
    assert sync.add('a', 10, 1) == []
    assert sync.add('b', 10, 2)[0][0] == 'repeat'
    assert sync.add('a', 5, 1) == [('old', 5, None)]
    for stamp in range(11, 1011):      # a flood of distinct stamps
        sync.add('a', stamp, 0)
    assert sync.pending == 4 and sync.evicted == 996
    # The earliest pending steps are the ones kept ('b' has delivered nothing later, so
    # they can still complete): the next genuine step completes.
    assert sync.add('b', 11, 0)[0][0] == 'new'
    assert sync.pending == 3 and sync.dropped == 0


def test_stamp_synchronizer_recovers_from_a_topic_lagging_past_its_bound():
    # The lockstep failure seen in CI: the estimator paused for seconds while the plant
    # went on (no commands: passive), then one sensor topic lagging the others by more
    # steps than the bound while its reader repaired losses. Evicting only the newest, the
    # steps whose leading messages had gone filled the set as the lagging topic passed
    # them, and no step completed again.
    sync = StampSynchronizer(('imu', 'suspension', 'road_force'), max_pending=64)
    lag = 500
    completed = []

    def add(topic, stamp):
        for kind, _, _ in sync.add(topic, stamp, stamp):
            completed.append((kind, stamp))

    for step in range(2000):
        for topic in ('imu', 'suspension'):
            add(topic, step)
        if step >= lag:
            add('road_force', step - lag)
    for step in range(2000 - lag, 2000):       # the lagging topic catches up
        add('road_force', step)
    assert sync.pending <= 64
    # Afterwards every step completes again, one for one.
    completed.clear()
    for step in range(2000, 2100):
        for topic in ('imu', 'suspension', 'road_force'):
            add(topic, step)
    assert completed == [('new', step) for step in range(2000, 2100)]
    assert sync.pending == 0


def test_stamp_synchronizer_keeps_the_steps_in_use_against_a_flood_ahead():
    # 64 stamps ahead on one topic (a rogue publisher, within input_max_ahead) do not push
    # out the genuine steps: each genuine step still completes.
    sync = StampSynchronizer(('a', 'b'), max_pending=64)
    for stamp in range(1000, 1064):
        sync.add('a', stamp, 0)
    for step in range(1, 50):
        assert sync.add('a', step, 0) == []
        assert sync.add('b', step, 0) == [('new', step, {'a': 0, 'b': 0})]


def last(steps):
    """Return the last step a take released, or None."""
    return steps[-1] if steps else None


def sensor_input(lockstep=True, max_ahead=0.1, max_age=0.5, **kwargs):
    return StepInput({t: SENSOR_PARSERS[t] for t in SENSOR_TOPICS}, lockstep, 1e-3,
                     max_ahead, max_age, **kwargs)


def test_lockstep_stamp_window():
    inputs = sensor_input(lockstep=True)
    for stamp in (0, DT_NS):
        results = [last(inputs.take(t, m, stamp)) for t, m in good_sensors(stamp).items()]
        assert results[:2] == [None, None] and results[2][:2] == ('new', stamp)
    # A resend of the last step is answered again, not counted as a drop.
    results = [last(inputs.take(t, m, DT_NS)) for t, m in good_sensors(DT_NS).items()]
    assert results[2] == ('repeat', DT_NS, None) and inputs.rejected == 0
    # A step answered before, sent again (its answer was lost): answered again.
    results = [last(inputs.take(t, m, DT_NS)) for t, m in good_sensors(0).items()]
    assert results[2] == ('repeat', 0, None) and inputs.rejected == 0
    # Older than the steps answered, before the start of time, too far ahead: dropped.
    bad = [good_sensors(DT_NS // 2)['sensors/imu'],
           stamped(good_sensors(0)['sensors/imu'], sec=-5, nanosec=0),
           stamped(good_sensors(0)['sensors/imu'], sec=0, nanosec=2_000_000_000),
           # beyond the node's clock (DT_NS) plus one step plus input_max_ahead
           good_sensors(2 * DT_NS + 100_000_001)['sensors/imu'],
           good_sensors(10 ** 18)['sensors/imu']]
    for message in bad:
        assert inputs.take('sensors/imu', message, DT_NS) == []
    assert inputs.dropped['sensors/imu']['stamp'] == len(bad)
    # Within the window ahead (the node's clock may lag the plant's messages): taken.
    assert inputs.take('sensors/imu', good_sensors(DT_NS + 100_000_000)['sensors/imu'],
                       DT_NS) == []
    assert inputs.dropped['sensors/imu']['stamp'] == len(bad)
    assert inputs.synchronizer.pending == 1


def test_lockstep_window_allows_the_step_whose_clock_comes_after_its_sensors():
    # A lockstep plant sends a step's sensors before its /clock: with input_max_ahead 0,
    # the next step's messages (one step ahead of the node's clock and of the last step)
    # are taken, two steps ahead are not.
    inputs = sensor_input(lockstep=True, max_ahead=0.0)
    for topic, message in good_sensors(0).items():
        result = last(inputs.take(topic, message, 0))
    assert result[0] == 'new'
    for topic, message in good_sensors(DT_NS).items():
        result = last(inputs.take(topic, message, 0))
    assert result[0] == 'new' and inputs.rejected == 0
    assert inputs.take('sensors/imu', good_sensors(3 * DT_NS)['sensors/imu'], DT_NS) == []
    assert inputs.dropped['sensors/imu']['stamp'] == 1
    # the clock read only when the stamp is beyond the last step's window
    reads = []
    inputs.take('sensors/imu', good_sensors(2 * DT_NS)['sensors/imu'],
                lambda: reads.append(1) or DT_NS)
    assert reads == [1] and inputs.rejected == 1
    inputs = sensor_input(lockstep=True)
    inputs.take('sensors/imu', good_sensors(DT_NS)['sensors/imu'], lambda: reads.append(2))
    assert reads == [1]


def test_realtime_stamp_window():
    inputs = sensor_input(lockstep=False, max_ahead=0.05, max_age=0.5)
    now = 1_000 * 10 ** 9
    dropped = 0
    for stamp, taken in ((now - 10 ** 9, False), (now + 60 * 10 ** 6, False),
                         (now - 400 * 10 ** 6, True), (now + 40 * 10 ** 6, True)):
        inputs.take('sensors/road_force', good_sensors(stamp)['sensors/road_force'], now)
        dropped += not taken
        assert inputs.dropped['sensors/road_force']['stamp'] == dropped, stamp
    # Latency is measured from the stamp in realtime mode.
    assert inputs.statistics['sensors/road_force'].received == 2


def test_stale_report_names_the_stale_inputs():
    inputs = StepInput(estimate_parsers(STATE_NAMES), False, 1e-3, 0.1, 0.5)
    now = 50 * 10 ** 9
    for topic, message in good_estimates(now).items():
        result = last(inputs.take(topic, message, now, wall=100.0))
    assert result[0] == 'new'
    assert inputs.stale_report(100.2, 0.25, now, 'estimates') == ''
    report = inputs.stale_report(100.35, 0.25, now, 'estimates')
    assert report == ('estimate/road_force stale for 0.35 s, estimate/state stale for '
                      '0.35 s')
    # Lockstep: only while a step is due.
    inputs = StepInput(estimate_parsers(STATE_NAMES), True, 1e-3, 0.1, 0.5)
    for topic, message in good_estimates(120 * DT_NS).items():
        inputs.take(topic, message, 120 * DT_NS, wall=10.0)
    assert inputs.stale_report(13.0, 0.25, 120 * DT_NS, 'estimates') == ''
    assert inputs.stale_report(13.0, 0.25, 121 * DT_NS, 'estimates').startswith(
        'waiting for estimates of step 121 for 3.00 s')


def test_drop_counts_per_topic_and_reason():
    inputs = sensor_input(lockstep=True)
    imu = good_sensors(0)['sensors/imu']
    imu.linear_acceleration.z = math.nan
    suspension = good_sensors(0)['sensors/suspension']
    suspension.effort = suspension.effort[:-1]
    road = good_sensors(0)['sensors/road_force']
    road.name = ['front', 'middle']
    for topic, message in (('sensors/imu', imu), ('sensors/suspension', suspension),
                           ('sensors/road_force', road)):
        assert inputs.take(topic, message, 0) == []
    assert inputs.dropped['sensors/imu']['non-finite'] == 1
    assert inputs.dropped['sensors/suspension']['size'] == 1
    assert inputs.dropped['sensors/road_force']['names'] == 1
    values = inputs.diagnostic_values()
    assert values['sensors/imu dropped'] == 1 and values['sensors/imu dropped names'] == 0
    assert inputs.drop_summary() == ('sensors/imu: 1 non-finite; sensors/suspension: 1 size; '
                                     'sensors/road_force: 1 names')


# Fuzz ------------------------------------------------------------------------------------

FLOATS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, 1.0, -1.0, 1e9, -1e9, 1.0000001e9, 1e300, -1e308, math.nan,
                     math.inf, -math.inf, 5e-324]),
    st.floats(-10.0, 10.0))
NAMES = st.sampled_from(list(AXLES) + [f'actuator_{a}' for a in AXLES]
                        + [f'wheel_{a}' for a in AXLES] + STATE_NAMES + ['', 'x', 'Front'])
STAMPS = st.one_of(
    st.tuples(st.integers(-2 ** 31, 2 ** 31 - 1), st.integers(0, 2 ** 32 - 1)),
    st.tuples(st.integers(0, 3), st.integers(0, 999_999_999)))


@st.composite
def joint_states(draw, names=NAMES):
    count = draw(st.integers(0, 8))
    names = draw(st.lists(names, min_size=count, max_size=count))

    def array():
        size = draw(st.sampled_from([count, count, count, 0, count + 1, max(count - 1, 0)]))
        return draw(st.lists(FLOATS, min_size=size, max_size=size))

    message = JointState(name=names, position=array(), velocity=array(), effort=array())
    sec, nanosec = draw(STAMPS)
    return stamped(message, sec=sec, nanosec=nanosec)


@st.composite
def imus(draw):
    message = Imu()
    for part, fields in (('orientation', 'xyzw'), ('angular_velocity', 'xyz'),
                         ('linear_acceleration', 'xyz')):
        for field in fields:
            setattr(getattr(message, part), field, draw(FLOATS))
    if draw(st.booleans()):   # often a valid orientation, to reach the other checks
        pitch = draw(st.floats(-3.0, 3.0))
        message.orientation.x = message.orientation.z = 0.0
        message.orientation.y, message.orientation.w = math.sin(pitch / 2), math.cos(pitch / 2)
    sec, nanosec = draw(STAMPS)
    return stamped(message, sec=sec, nanosec=nanosec)


def only_message_error(function, *args):
    try:
        result = function(*args)
    except InputError as error:
        assert error.reason in DROP_REASONS
        return None
    for array in result if isinstance(result, tuple) else (result,):
        assert np.all(np.isfinite(array))
    return result


@FUZZ
@given(joint_states(), joint_states(), imus())
def test_fuzz_adapters_raise_only_message_error(a, b, imu):
    only_message_error(joint_values, a, AXLES)
    only_message_error(joint_values, a, AXLES, ('effort',))
    only_message_error(command_values, a)
    only_message_error(suspension_values, a)
    only_message_error(road_force_values, b)
    only_message_error(imu_values, imu)
    for values in (only_message_error(imu_values, imu, VALUE_LIMIT),
                   only_message_error(suspension_values, a)):
        if values is not None:
            assert np.all(np.abs(values) <= VALUE_LIMIT)
    only_message_error(measurement_vector, imu, a, b)
    only_message_error(estimate_road_force_values, a, STATE_NAMES)
    only_message_error(estimate_state_values, b, STATE_NAMES)
    try:
        estimate = estimate_from_messages(a, b, STATE_NAMES)
        assert np.all(np.isfinite(estimate.to_vector()))
    except InputError:
        pass


@st.composite
def sensor_steps(draw):
    steps = []
    for k in range(draw(st.integers(1, 12))):
        sample = np.array(draw(st.lists(st.one_of(st.floats(-1e3, 1e3), FLOATS),
                                        min_size=len(MEASUREMENTS),
                                        max_size=len(MEASUREMENTS))))
        sample = np.nan_to_num(sample, posinf=1e12, neginf=-1e12)
        genuine = list(good_sensors(k * DT_NS, sample).items())
        noise = draw(st.lists(st.one_of(
            st.tuples(st.just('sensors/imu'), imus()),
            st.tuples(st.sampled_from(SENSOR_TOPICS[1:]), joint_states())), max_size=4))
        if draw(st.integers(0, 7)) == 0:   # sometimes the genuine message itself is bad
            genuine[0][1].angular_velocity.y = math.nan
        order = draw(st.permutations(genuine + noise))
        steps.append((k * DT_NS, order))
    return steps


LOOPS = {}


@CORE_FUZZ
@given(sensor_steps(), st.sampled_from(list(ESTIMATORS)), st.booleans())
def test_fuzz_estimator_step_handling_keeps_the_state_finite(steps, method, lockstep):
    if method not in LOOPS:
        LOOPS[method] = plant_of(estimator={'method': method})[1]
    core = EstimatorCore(PAPER_PLANT, LOOPS[method])
    inputs = sensor_input(lockstep=lockstep, max_pending=8)
    taken = 0
    for now, messages in steps:
        for topic, message in messages:
            for kind, stamp, values in inputs.take(topic, message, now):
                if kind != 'new':
                    continue
                sample = measurement_from_values(*(values[t] for t in SENSOR_TOPICS))
                estimate = core.step(sample)
                assert np.all(np.isfinite(estimate.to_vector()))
                answer = estimate_messages(stamp, estimate, STATE_NAMES)
                assert all(np.all(np.isfinite(m.position)) for m in answer)
                taken += 1
    assert inputs.synchronizer.pending <= 8
    assert inputs.steps == taken
    assert sum(sum(r.values()) for r in inputs.dropped.values()) == inputs.rejected


@st.composite
def estimate_steps(draw, state_names):
    steps = []
    for k in range(draw(st.integers(1, 10))):
        stamp = k * DT_NS
        estimates = good_estimates(stamp, state_names, SEDAN)
        for message in estimates.values():
            size = len(message.position)
            for field in ('position', 'velocity', 'effort'):
                if draw(st.booleans()):
                    setattr(message, field, draw(st.lists(
                        st.one_of(st.floats(-1e4, 1e4), FLOATS), min_size=size,
                        max_size=size)))
        noise = draw(st.lists(st.tuples(st.sampled_from(ESTIMATE_TOPICS),
                                        joint_states(st.sampled_from(
                                            list(AXLES) + state_names + ['wheel_front',
                                                                         'wheel_rear']))),
                              max_size=3))
        steps.append((stamp, draw(st.permutations(list(estimates.items()) + noise))))
    return steps


# One controller per law across examples: its state (delay lines, preview memory) carries
# the random history of many examples, not just one.
CONTROLLERS = {}
TAKEN = {}
LAWS = st.sampled_from([law for law in REGISTERED_LAWS if law != 'passive'])


@CORE_FUZZ
@given(estimate_steps(SEDAN_NAMES), LAWS, st.booleans())
def test_fuzz_controller_step_handling_keeps_commands_finite(steps, law, lockstep):
    if law not in CONTROLLERS:
        loop = plant_of('sedan_iso_c.yaml', controller={'law': law})[1]
        CONTROLLERS[law] = ControllerCore(SEDAN, loop, speed=20.0)
    core = CONTROLLERS[law]
    inputs = StepInput(estimate_parsers(SEDAN_NAMES), lockstep, SEDAN.dt, 0.1, 0.5,
                       max_pending=8)
    for now, messages in steps:
        for topic, message in messages:
            for kind, _, values in inputs.take(topic, message, now):
                if kind != 'new':
                    continue
                estimate = estimate_from_values(*(values[t] for t in ESTIMATE_TOPICS))
                command = core.step(estimate)
                assert np.all(np.isfinite(command)), (law, command)
                TAKEN[law] = TAKEN.get(law, 0) + 1
    assert inputs.synchronizer.pending <= 8


@FUZZ
@given(st.lists(st.tuples(st.sampled_from(SENSOR_TOPICS), st.integers(0, 10 ** 12)),
                min_size=1, max_size=400))
def test_fuzz_flood_of_stamps_stays_bounded(flood):
    inputs = sensor_input(lockstep=True, max_ahead=1000.0, max_pending=MAX_PENDING)
    for topic, stamp in flood:
        inputs.take(topic, good_sensors(stamp)[topic], 0)
        assert inputs.synchronizer.pending <= MAX_PENDING
    sync = inputs.synchronizer
    assert inputs.steps + sync.pending + sync.evicted + sync.dropped <= len(flood)


def test_strict_reading_holds_every_array_to_the_joint_state_rule():
    road = joint_state(AXLES, 0, effort=[1.0, 2.0])
    assert road_force_values(road).tolist() == [1.0, 2.0]
    road.position = []                       # empty: not given, allowed
    assert road_force_values(road).tolist() == [1.0, 2.0]
    road.velocity = [0.0]                    # neither empty nor one per name
    assert reason_of(road_force_values, road) == 'size'
    assert joint_values(road, AXLES, ('effort',))[0].tolist() == [1.0, 2.0]   # the plant
    road.velocity = [math.nan, 0.0]          # not read, still not finite
    assert reason_of(road_force_values, road) == 'non-finite'


def test_a_throttled_warning_is_logged_once_per_place_and_period(monkeypatch):
    """A flood of drops logs one warning per call site and period, without calling rclpy."""
    from active_suspension.nodes import common

    logged = []

    class Logger:
        def warning(self, text, **options):
            logged.append((text, options))

    class Node:
        def get_logger(self):
            return Logger()

    clock = [100.0]
    monkeypatch.setattr(common.time, 'monotonic', lambda: clock[0])
    log = common.NodeLog(Node())

    def drop(k):
        log.warning(f'dropped message {k}', throttle=5.0)

    for k in range(1000):
        drop(k)
    log.warning('dropped elsewhere', throttle=5.0)
    assert [text for text, _ in logged] == ['dropped message 0', 'dropped elsewhere']
    clock[0] += 4.9
    drop(1000)
    assert len(logged) == 2
    clock[0] += 0.2
    drop(1001)
    log.warning('not throttled')
    log.warning('not throttled')
    assert [text for text, _ in logged[2:]] == ['dropped message 1001', 'not throttled',
                                                'not throttled']
    # rclpy's own throttle (its caller lookup for every call) is not used
    assert all(options == {} for _, options in logged)
