# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
A drive that follows the speed advice against the same road at constant speed.

:func:`~active_suspension.sim.drive.drive` at constant speed equals ``suspension simulate``
of the same road (its road linear between samples against the simulator's exact hold: 4e-5
on every comfort measure, 1.3e-4 of the peak dynamic tire load); following the advice over a
round-top speed hump (the advisor starting 4 m back on the road remembered, so that the
body's motion from the hump is in its prediction), the advice drops before the hump,
recovers after it, and the ride's peak weighted acceleration is below 0.3 of the
constant-speed ride's (0.22 against 1.45 m/s^2 at 8 m/s).

"""

from pathlib import Path

from active_suspension.metrics.advice import AdviceConfig, SpeedAdvisor
from active_suspension.road.profiles import Haversine
from active_suspension.scenario import load_scenario
from active_suspension.sim.drive import drive
from active_suspension.sim.offline import run_setup, simulate
import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
HUMP = {'amplitude': 0.075, 'length': 3.7}


def test_constant_speed_equals_simulate():
    """At a constant 10 m/s over a hump the drive is suspension simulate's run."""
    scenario = load_scenario(REPO / 'config' / 'sedan_bump.yaml')
    overrides = {'road_profile': {'profile': 'haversine', 'speed': 10.0,
                                  'haversine.amplitude': HUMP['amplitude'],
                                  'haversine.length': HUMP['length'],
                                  'haversine.start_distance': 20.0},
                 'suspension_plant': {'duration': 4.0}}
    setup = run_setup(scenario, overrides)
    run = simulate(scenario, 'passive', overrides)
    ride = drive(setup.plant, setup.loop, Haversine(HUMP['amplitude'], HUMP['length'], 20.0),
                 4.0, 10.0)
    for name in ('a_w', 'vdv', 'peak', 'mtvv'):
        assert ride.summary['comfort'][name] == pytest.approx(run.summary['comfort'][name],
                                                              rel=1e-4), name
    for name in ('z_front', 'z_rear', 'tire_load_front', 'tire_load_rear'):
        scale = np.max(np.abs(run.columns[name]))
        assert np.max(np.abs(ride.columns[name] - run.columns[name])) < 5e-4 * scale, name
    assert np.all(ride.columns['speed'] == 10.0)


def test_following_the_advice_rides_softer():
    """The advice drops before the hump and recovers after; the peak a_w(t) is lower."""
    setup = run_setup(load_scenario(REPO / 'config' / 'sedan_bump.yaml'))
    advisor = SpeedAdvisor(setup.plant, AdviceConfig(min_speed=2.0, max_speed=8.0,
                                                     speed_step=1.0, dt=0.005, lookback=4.0))
    start = 28.0
    hump = Haversine(HUMP['amplitude'], HUMP['length'], start)
    options = {'preview_range': 20.0, 'accel_limit': 3.0, 'advice_period': 0.25}
    steady = drive(setup.plant, setup.loop, hump, 6.0, 8.0, **options)
    follow = drive(setup.plant, setup.loop, hump, 12.0, 8.0, advisor=advisor, **options)
    front = follow.advice_distance
    mass_centre = front - setup.plant.vehicle.a_front
    speed = follow.advice_speed
    unseen = mass_centre + 20.0 < start                     # the hump beyond the preview
    assert np.all(speed[unseen] == 8.0)
    assert np.all(speed[(front > start - 10.0) & (front < start)] <= 3.0)   # before it
    # after it: once the rear axle is the advisor's lookback beyond it
    passed = front - setup.plant.vehicle.wheelbase - 4.0 > start + HUMP['length']
    assert np.any(passed) and np.all(speed[passed] == 8.0)
    assert np.all(follow.columns['distance'][-1] > start + HUMP['length'] + 2.6)
    assert steady.columns['distance'][-1] > start + HUMP['length'] + 2.6 + 10.0
    peak_steady = steady.summary['comfort']['peak']
    peak_follow = follow.summary['comfort']['peak']
    assert peak_follow < 0.3 * peak_steady
