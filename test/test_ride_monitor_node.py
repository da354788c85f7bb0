# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The ride_monitor node's logic fed the messages a lockstep graph carries, in one process.

The sensor messages come from the plant's own step core (``PlantCore``, what the plant node
publishes, noise off) over the sedan's bump: the comfort the node publishes from the IMU
(specific force, gravity taken off) equals ``suspension simulate``'s measures of the same
run within 1e-4 (a_w, VDV, MTVV, unweighted peak) and 3e-4 (weighted peak): the IMU samples
the acceleration at the end of each step, one step late, where the simulator weights the
step means. The minimum tire load from ``suspension/state`` and ``road/profile`` equals the
simulator's column to 1e-12. Left in, gravity would raise a_w by half (the causal Wk filter
starts at rest: 9.8 m/s^2 at t = 0 is a step it rings on). The advice from a
``road/preview`` message equals the offline advisor's on the same points; bad messages are
dropped and counted by reason; the drive's odometry follows the advice at its acceleration
limit.

"""

import dataclasses
from pathlib import Path

from active_suspension.metrics.advice import SpeedAdvisor
from active_suspension.metrics.ride import RIDE_FIELDS
from active_suspension.metrics.ride_parameters import advice_config, RIDE_MONITOR_PARAMS
from active_suspension.model.limits import static_axle_loads
from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.model.sensors import GRAVITY
from active_suspension.nodes.cloud import preview_cloud
from active_suspension.nodes.messages import joint_state, sensor_messages
from active_suspension.nodes.ride_monitor import RideLogic
from active_suspension.params import ParameterError
from active_suspension.road import ROAD_PROFILE_PARAMS
from active_suspension.road.profiles import Haversine
from active_suspension.scenario import load_scenario
from active_suspension.sim.closed_loop import BodyPoints, PlantCore
from active_suspension.sim.offline import plant_road, run_setup, simulate
from active_suspension.vehicle import AXLES
import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
SEDAN = REPO / 'config' / 'sedan_bump.yaml'
#: A small advice for speed: 2 to 8 m/s in 1 m/s, a 5 ms step, 4 m of road remembered.
ADVICE = {'advice.min_speed': 2.0, 'advice.max_speed': 8.0, 'advice.speed_step': 1.0,
          'advice.dt': 0.005, 'advice.lookback': 4.0, 'advice.period': 0.0}


class Outbox(dict):
    """Every message the logic sends, by topic."""

    def __init__(self):
        super().__init__({topic: [] for topic in ('ride/comfort', 'ride/speed_advice', 'odom')})

    def senders(self):
        """Return topic -> the function the logic calls."""
        return {topic: messages.append for topic, messages in self.items()}


@pytest.fixture(scope='module')
def sedan():
    """Return the sedan's plant, its parameters and its scenario."""
    scenario = load_scenario(SEDAN)
    return run_setup(scenario), scenario.params(PLANT_PARAMS), scenario


def _logic(sedan, **params):
    setup, plant_params, _ = sedan
    outbox = Outbox()
    return RideLogic(setup.plant, plant_params, RIDE_MONITOR_PARAMS.validate(params),
                     outbox.senders()), outbox


def _feed(logic, sedan, steps=None):
    """Feed the plant core's messages of the sedan's bump (noise off) to ``logic``."""
    setup, plant_params, scenario = sedan
    plant = setup.plant
    loop = dataclasses.replace(setup.loop, noise=np.zeros(len(setup.loop.noise)))
    road = plant_road(plant, scenario.params(ROAD_PROFILE_PARAMS), plant_params['duration'])
    core, points = PlantCore(plant, loop), BodyPoints(plant)
    quiet = np.zeros(len(loop.noise))
    for k in range(road.steps if steps is None else steps):
        stamp = int(round(k * plant.dt * 1e9))
        state = core.state
        sample = core.sense(road.height[k], road.rate[k], road.forcing[k],
                            road.step_pieces(k, plant.dt))
        core.actuate(np.zeros(2))
        displacement, velocity = points(state, core.previous)
        imu, suspension, _ = sensor_messages(stamp, sample, quiet)
        # the topics in the order the plant and road_profile send them
        logic.take('road/profile', joint_state(AXLES, stamp, road.height[k], road.rate[k]))
        for topic, message in (('sensors/imu', imu), ('sensors/suspension', suspension)):
            assert logic.take(topic, message)
        logic.take('suspension/state', joint_state(points.names, stamp, displacement,
                                                   velocity, np.zeros(len(points.names))))
    return road.steps


def test_comfort_and_tire_load_equal_simulate(sedan):
    """The node's ride over the bump is suspension simulate's; without gravity taken off not."""
    logic, outbox = _logic(sedan)
    assert logic.inputs == ('sensors/imu', 'sensors/suspension', 'suspension/state',
                            'road/profile')
    steps = _feed(logic, sedan)
    run = simulate(SEDAN, 'passive')
    comfort = run.summary['comfort']
    state = logic.monitor.state()
    assert state.samples == steps and not logic.dropped and logic.gaps == 0
    for name, key, tolerance in (('a_w', 'a_w', 1e-4), ('vdv', 'vdv', 1e-4),
                                 ('mtvv', 'mtvv', 1e-4), ('peak_weighted', 'peak', 3e-4),
                                 ('peak_unweighted', 'peak_unweighted', 1e-4)):
        assert getattr(state, name) == pytest.approx(comfort[key], rel=tolerance), name
    loads = static_axle_loads(sedan[0].plant.vehicle)
    for k, axle in enumerate(AXLES):
        lowest = np.min(loads[axle] + run.columns[f'tire_load_{axle}'])
        assert state.min_tire_load[k] == pytest.approx(lowest, rel=1e-12)
        assert state.travel_used[k] != state.travel_used[k]     # no stops: nan, not 0
    # ride/comfort at 10 Hz of the sample stamps (and the first sample), the layout named
    assert len(outbox['ride/comfort']) == 51
    last = outbox['ride/comfort'][-1]
    assert last.layout.dim[0].label.split(',') == list(RIDE_FIELDS)
    assert last.layout.dim[0].size == len(last.data) == len(RIDE_FIELDS)
    assert dict(zip(RIDE_FIELDS, last.data))['duration'] == pytest.approx(steps * 1e-3)
    # gravity left in the specific force: the causal weighting rings on it, a car at
    # rest for 2 s would read a weighted peak of 8.1 m/s^2 and an MTVV of 2.0 m/s^2
    raw, _ = _logic(sedan)
    raw.monitor.update_many(np.full(2000, GRAVITY))
    assert raw.monitor.state().peak_weighted > 0.8 * GRAVITY
    assert raw.monitor.state().mtvv > 2.0


def _hump_preview(stamp, start, x):
    return preview_cloud(stamp, x, Haversine(0.075, 3.7, start).height(x))


def test_on_a_car_it_reads_the_imu_and_the_broadcasters_struts_only(sedan):
    """With a model_file (a car): no truth topics; the comfort is the simulated run's."""
    car = ('rear_strut', 'front_strut')
    logic, outbox = _logic(sedan, model_file='package://active_suspension/config/real_car.yaml',
                           **{'sensors.suspension_joints': ', '.join(reversed(car))})
    reference, _ = _logic(sedan)
    assert logic.inputs == ('sensors/imu', 'sensors/suspension')
    setup, plant_params, scenario = sedan

    class Car:
        """Passes the simulated graph's messages on as a car's drivers publish them."""

        def take(self, topic, message):
            reference.take(topic, message)
            if topic == 'sensors/suspension':   # the broadcaster: other names, its order
                names = {'front': 'front_strut', 'rear': 'rear_strut'}
                order = [list(message.name).index(n) for n in ('rear', 'actuator_front',
                                                               'front', 'actuator_rear')]
                message = joint_state(
                    [names.get(message.name[i], message.name[i]) for i in order],
                    0, [message.position[i] for i in order],
                    [message.velocity[i] for i in order], [message.effort[i] for i in order])
                message.header.stamp = reference_stamp[0]
            if topic in logic.inputs:
                if topic == 'sensors/imu':
                    reference_stamp[0] = message.header.stamp
                return logic.take(topic, message)
            return True

    reference_stamp = [None]
    _feed(Car(), sedan)
    ours, simulated = logic.monitor.state(), reference.monitor.state()
    assert ours.samples == simulated.samples > 0 and not logic.dropped
    for name in ('a_w', 'vdv', 'mtvv', 'peak_weighted', 'peak_unweighted'):
        assert getattr(ours, name) == getattr(simulated, name), name
    assert np.array_equal(ours.travel_used, simulated.travel_used, equal_nan=True)
    assert ours.min_tire_load is None                   # no truth: not available
    fields = outbox['ride/comfort'][-1].layout.dim[0].label.split(',')
    assert np.isnan(outbox['ride/comfort'][-1].data[fields.index('min_tire_load_front')])
    assert len(outbox['ride/comfort']) == 51
    with pytest.raises(ParameterError, match='sensors.suspension_joints'):
        _logic(sedan, **{'sensors.suspension_joints': 'front_strut'})


def test_advice_equals_the_offline_advisor(sedan):
    """The advice from road/preview: the advisor's on the float32 points, stamped, framed."""
    logic, outbox = _logic(sedan, **ADVICE)
    x = np.arange(-7.0, 20.0, 0.1)
    message = _hump_preview(3_000_000_000, 8.0, x)
    stamp, px, pz = logic.take_preview(message, 3_010_000_000)
    advice = logic.advise(stamp, px, pz)
    offline = SpeedAdvisor(sedan[0].plant, advice_config(RIDE_MONITOR_PARAMS.validate(ADVICE)))
    z32 = Haversine(0.075, 3.7, 8.0).height(x).astype(np.float32).astype(float)
    assert advice.speed == offline.advise(x.astype(np.float32).astype(float), z32).speed
    sent = outbox['ride/speed_advice'][-1]
    assert sent.twist.linear.x == advice.speed < 8.0
    assert (sent.header.stamp.sec, sent.header.stamp.nanosec) == (3, 0)
    assert sent.header.frame_id == 'base_footprint'


def test_advice_drops_before_a_hump_and_recovers(sedan):
    """Previews of a car nearing a hump, on it, past it: top, lower, top again."""
    logic, outbox = _logic(sedan, **ADVICE)
    x = np.arange(-7.0, 20.0, 0.1)
    speeds = []
    for k, start in enumerate((30.0, 12.0, 0.0, -12.0)):     # hump ahead of the mass centre
        job = logic.take_preview(_hump_preview(k, start, x), k)
        speeds.append(logic.advise(*job).speed)
    assert speeds[0] == 8.0 and speeds[-1] == 8.0
    assert max(speeds[1:3]) < 8.0
    assert [m.twist.linear.x for m in outbox['ride/speed_advice']] == speeds


def test_bad_messages_dropped_and_counted(sedan):
    """Non-finite, misnamed, late; previews of another frame, unordered, short, old."""
    logic, _ = _logic(sedan, **{'advice.period': 1.0})
    _feed(logic, sedan, steps=3)
    imu, suspension, _ = sensor_messages(5_000_000, np.zeros(13), np.zeros(13))
    imu.linear_acceleration.z = float('nan')
    assert not logic.take('sensors/imu', imu)
    assert not logic.take('sensors/suspension', joint_state(['a', 'b'], 5_000_000))
    late = sensor_messages(1_000_000, np.zeros(13), np.zeros(13))[0]
    assert not logic.take('sensors/imu', late)
    x = np.arange(0.0, 5.0, 0.5)
    cases = {'frame': preview_cloud(1, x, 0 * x, frame_id='map'),
             'order': preview_cloud(1, x[::-1], 0 * x),
             'non-finite': preview_cloud(1, x, x * np.nan), 'size': preview_cloud(1, x[:1], x[:1]),
             'age': preview_cloud(1, x, 0 * x)}
    for message in cases.values():
        assert logic.take_preview(message, 600_000_001) is None
    assert logic.take_preview(preview_cloud(600_000_000, x, 0 * x), 600_000_001) is not None
    assert logic.take_preview(preview_cloud(900_000_000, x, 0 * x), 900_000_001) is None
    assert logic.not_advised == 1
    expected = {('sensors/imu', 'non-finite'): 1, ('sensors/suspension', 'names'): 1}
    expected.update({('road/preview', reason): 1 for reason in cases})
    assert logic.dropped == expected and logic.repeated == 1
    level, text, values = logic.status()
    assert level == 1 and 'road/preview frame 1' in text
    assert values['dropped sensors/imu non-finite'] == 1 and values['samples'] == 3
    with pytest.raises(ParameterError, match='min_speed'):
        _logic(sedan, **{'advice.min_speed': 9.0, 'advice.max_speed': 8.0})


def test_drive_follows_the_advice_at_its_acceleration_limit(sedan):
    """The odometry at 100 Hz: the speed goes to the advice at 2 m/s^2, then stays."""
    logic, outbox = _logic(sedan, **{'drive.enabled': True, 'drive.initial_speed': 8.0})
    logic.drive.target = 7.0
    _feed(logic, sedan, steps=700)
    odom = outbox['odom']
    assert len(odom) == 70
    speed = np.array([m.twist.twist.linear.x for m in odom])
    t = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in odom])
    np.testing.assert_allclose(speed, np.maximum(8.0 - 2.0 * t, 7.0), atol=1e-9)
    distance = np.array([m.pose.pose.position.x for m in odom])
    expected = np.where(t < 0.5, 8.0 * t - t * t, 3.75 + 7.0 * (t - 0.5))
    np.testing.assert_allclose(distance, expected, atol=1e-9)
