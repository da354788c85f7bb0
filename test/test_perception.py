# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Road preview from perception without ROS: the sensor model, the buffer, the law, offline.

The sensor against the road it looks at, the buffer's choice of preview and its fallback
and drop counts, the preview law's feed-forward over a sine road against its closed form,
and the gain the issue asks for: front preview from perception beats wheelbase-only
preview on comfort for the sedan on ISO C.

"""

import math

from active_suspension.control.preview import (
    PerceivedRoad, PREVIEW_DROP_REASONS, PreviewBuffer, PreviewError)
from active_suspension.params import ParameterError
from active_suspension.road import profile_from_params, ROAD_PROFILE_PARAMS
from active_suspension.road.perception import PerceptionSensor, PreviewSchedule
from active_suspension.scenario import ScenarioError
from active_suspension.sim.batch import simulate_batch
from active_suspension.sim.offline import simulate
import numpy as np
import pytest

ISO_C = 'config/sedan_iso_c.yaml'
SEDAN_A_FRONT, SEDAN_B_FRONT, SEDAN_B_REAR = 1.13, 3000.0, 2600.0


def _road(**values):
    params = ROAD_PROFILE_PARAMS.validate({'perception.enabled': True, **values})
    return params, profile_from_params(params)


def test_a_noise_free_preview_is_the_road_at_the_bins():
    params, profile = _road(profile='iso8608', **{'perception.near': 0.5,
                                                  'perception.range': 8.0,
                                                  'perception.resolution': 0.25,
                                                  'perception.front_offset': 1.13})
    sensor = PerceptionSensor(profile, params)
    stamp, x, z = sensor.capture(7, 31.0)
    assert stamp == 70_000_000     # 7 / 100 Hz
    assert len(x) == 31 and x[0] == 0.5 and x[-1] == 8.0
    heights, _ = profile.sample(31.0 - 1.13 + np.arange(31) * 0.25 + 0.5)
    # what the message carries: float32 (3e-8 of 0.05 m is below a micrometre)
    assert np.array_equal(z, heights.astype(np.float32).astype(float))
    assert np.max(np.abs(z - heights)) < 1e-8


def test_the_noise_is_seeded_per_capture_and_has_its_deviation():
    params, profile = _road(profile='flat', **{'perception.noise': 0.002,
                                               'perception.seed': 3,
                                               'perception.range': 200.0})
    sensor = PerceptionSensor(profile, params)
    first = sensor.capture(5, 0.0)[2]
    sensor.capture(6, 0.0)
    assert np.array_equal(PerceptionSensor(profile, params).capture(5, 0.0)[2], first)
    assert not np.array_equal(sensor.capture(4, 0.0)[2], first)
    # 3991 heights: the sample deviation within 5 % of 2 mm (about 4 standard errors)
    assert abs(np.std(first) - 0.002) < 0.05 * 0.002
    other = dict(params, **{'perception.seed': 4})
    assert not np.array_equal(PerceptionSensor(profile, other).capture(5, 0.0)[2], first)


def test_too_few_bins_are_refused():
    with pytest.raises(ParameterError, match='perception.range'):
        _road(**{'perception.near': 2.0, 'perception.range': 2.01})


def test_the_schedule_names_the_newest_capture_available():
    schedule = PreviewSchedule(100.0, 0.025)
    assert schedule.needed(24_999_999) is None
    assert schedule.needed(25_000_000) == 0
    assert schedule.needed(34_999_999) == 0
    assert schedule.needed(35_000_000) == 10_000_000
    assert list(schedule.available_until(1, 55_000_000)) == [1, 2, 3]
    thirds = PreviewSchedule(3.0, 0.0)      # stamps rounded: 333333333, 666666667
    assert thirds.needed(666_666_666) == 333_333_333
    assert thirds.needed(666_666_667) == 666_666_667


X = np.linspace(0.0, 10.0, 201)


def test_the_buffer_uses_a_preview_from_its_arrival_until_its_age_limit():
    buffer = PreviewBuffer(latency_ns=20, max_age_ns=100, keep_ns=1000)
    buffer.add(0, X, np.zeros_like(X))
    buffer.add(50, X, np.ones_like(X))          # came early (look-ahead): used from 70
    assert [p[0] for p in buffer.usable(69)] == [0]
    assert [p[0] for p in buffer.usable(70)] == [50, 0]
    assert [p[0] for p in buffer.usable(150)] == [50, 0]
    assert buffer.usable(151) == ()             # the newest is older than 100: fall back
    assert buffer.add(50, X, X) is False and buffer.repeated == 1


def test_bad_previews_are_dropped_and_counted():
    buffer = PreviewBuffer(0, 100, 1000)
    buffer.add(500, X, X)
    bad = [('non-finite', 600, X, np.full_like(X, math.nan)),
           ('size', 600, X[:1], X[:1]),
           ('size', 600, np.array([]), np.array([])),
           ('order', 600, X[::-1], X),
           ('stamp', 400, X, X)]                # before the newest
    for reason, stamp, x, z in bad:
        with pytest.raises(PreviewError) as caught:
            buffer.add(stamp, x, z)
        assert caught.value.reason == reason
    with pytest.raises(PreviewError, match='old on arrival'):
        buffer.add(600, X, X, now_ns=701)       # realtime: older than max_age on arrival
    buffer.drop(PreviewError('frame map', 'frame'), 650)
    assert buffer.dropped == {'layout': 0, 'non-finite': 1, 'size': 2, 'order': 1,
                              'frame': 1, 'stamp': 2}
    assert set(buffer.dropped) == set(PREVIEW_DROP_REASONS)
    assert buffer.received == 1 and buffer.newest_seen == 650


def test_the_road_velocity_a_wheel_meets_and_the_fallback():
    # a ramp of slope 0.01 at 20 m/s: 0.2 m/s wherever the preview covers the wheel
    buffer = PreviewBuffer(0, 100_000_000, 10**9)
    road = PerceivedRoad(buffer, (1.0, -1.5), 20.0, 0, 1.0)
    assert road.velocities(0, [0, 1]) == [None, None]
    buffer.add(0, X, 0.01 * X)
    front, rear = road.velocities(0, [0, 1])
    assert front == pytest.approx(0.2, rel=1e-6) and rear is None    # rear not covered
    # at 60 ms the front meets x = 1 + 1.2 m of that preview, the rear x = -0.3: no
    assert road.velocities(60_000_000, [0, 1])[1] is None
    assert road.fallbacks == [1, 3]
    assert road.velocities(100_000_001, [0]) == [None]                 # too old


def _sine_run(duration=1.0):
    wavelength, amplitude, speed = 8.0, 0.01, 20.0
    overrides = {
        'road_profile': {'profile': 'sine', 'sine.wavelength': wavelength,
                         'sine.amplitude': amplitude, 'sine.start_distance': -100.0,
                         'perception.enabled': True, 'perception.front_offset': 1.13,
                         'perception.latency': 0.02, 'perception.range': 12.0},
        'bump_estimator': {'method': 'direct'},     # feedback is off: it reads no estimate
        'suspension_plant': {'duration': duration, 'actuator.bandwidth': 0.0,
                             'actuator.max_force': 0.0, 'actuator.max_rate': 0.0},
        'suspension_controller': {'law': 'preview', 'preview.front_source': 'perception',
                                  'preview.rear_source': 'perception', 'skyhook.damping': 0.0,
                                  'skyhook.damper_compensation': 0.0, 'preview.span': 1.0}}
    return simulate(ISO_C, 'active', overrides), (wavelength, amplitude, speed)


def test_the_offline_feed_forward_is_the_previewed_road_velocity():
    # Feedback off, an ideal actuator: the force applied over step k is -b v_road of the
    # road the wheel is on at t[k], v_road the slope averaged over the 1 m span (a
    # triangle: the sine's slope times sinc^2(k_w h / 2), h = 0.5 m) times the speed.
    run, (wavelength, amplitude, speed) = _sine_run()
    t = run.columns['t']
    k_w, h = 2 * math.pi / wavelength, 0.5
    factor = (math.sin(k_w * h / 2) / (k_w * h / 2)) ** 2
    for axle, offset, damping in (('front', 0.0, SEDAN_B_FRONT), ('rear', -2.6, SEDAN_B_REAR)):
        distance = speed * t + offset + 100.0
        v_road = speed * amplitude * k_w * np.cos(k_w * distance) * factor
        expected = -damping * v_road
        force = run.columns[f'F_act_{axle}']
        covered = t >= 0.2           # the first preview arrived, the rear's road seen
        # interpolation between 5 cm bins and float32 heights: within 0.2 % of the peak
        peak = damping * speed * amplitude * k_w
        assert np.max(np.abs(force[covered] - expected[covered])) < 2e-3 * peak
    # 100 Hz captures from 0 to 0.98 s (arrived by 1 s), the front covered from the first
    # step it had one (20 ms), the rear from when its road had passed the sensor's near end
    preview = run.summary['preview']
    assert preview['previews'] == 99
    assert preview['fallback_steps']['front'] == 20
    assert 20 < preview['fallback_steps']['rear'] < 200


def test_perception_front_preview_beats_wheelbase_preview_on_iso_c():
    short = {'suspension_plant': {'duration': 4.0}}
    road = {'perception.enabled': True, 'perception.front_offset': SEDAN_A_FRONT}
    wheelbase = simulate(ISO_C, 'active', {**short, 'suspension_controller': {
        'law': 'preview'}})
    perception = simulate(ISO_C, 'active', {**short, 'road_profile': road,
                                            'suspension_controller': {
                                                'law': 'preview',
                                                'preview.front_source': 'perception'}})
    ratio = perception.summary['comfort']['a_w'] / wheelbase.summary['comfort']['a_w']
    assert ratio < 0.95, ratio


def test_a_perception_set_up_that_cannot_work_is_refused():
    law = {'law': 'preview', 'preview.front_source': 'perception'}
    with pytest.raises(ScenarioError, match='perception.enabled is false'):
        simulate(ISO_C, 'active', {'suspension_controller': law})
    with pytest.raises(ScenarioError, match='front_offset'):
        simulate(ISO_C, 'active', {'suspension_controller': law,
                                   'road_profile': {'perception.enabled': True}})


def test_the_batch_runs_a_perception_point_as_simulate_does():
    overrides = [{'suspension_plant': {'duration': 0.3},
                  'road_profile': {'perception.enabled': True,
                                   'perception.front_offset': SEDAN_A_FRONT},
                  'suspension_controller': {'law': 'preview',
                                            'preview.front_source': 'perception'}}]
    batch, = simulate_batch(ISO_C, overrides)
    single = simulate(ISO_C, 'active', overrides[0])
    for name, column in single.columns.items():
        assert np.array_equal(batch.columns[name], column), name


def test_the_lockstep_gate_waits_for_the_preview_the_step_needs():
    from active_suspension.protocol.preview import PreviewGate
    buffer = PreviewBuffer(30_000_000, 100_000_000, 10**9)
    gate = PreviewGate(PreviewSchedule(100.0, 0.03), buffer, timeout=0.25)
    assert gate.ready(29_000_000, now=0.0)              # no capture available yet
    assert not gate.ready(30_000_000, now=0.0)          # needs capture 0
    buffer.add(0, X, X)
    assert gate.ready(30_000_000, now=0.1)
    assert not gate.ready(45_000_000, now=0.1)          # needs capture 1 (10 ms)
    buffer.drop(PreviewError('bad', 'non-finite'), 10_000_000)
    assert gate.ready(45_000_000, now=0.1)              # a bad one: fall back, go on
    assert not gate.ready(50_000_000, now=1.0)          # capture 2 never comes
    assert not gate.ready(50_000_000, now=1.2)
    assert gate.ready(50_000_000, now=1.25) and gate.given_up == 1
