# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
How the active system's benefit depends on the loop delay.

Each function takes a scenario (:class:`~active_suspension.scenario.Scenario`) or its file,
read once; every point is an offline run of it with the loop delay overridden.

"""

from active_suspension.scenario import load_scenario, Scenario
from active_suspension.sim.offline import compare, simulate

POINTS = ('z_front', 'z_center', 'z_rear')


def _loop_delay_overrides(delay):
    """Put the whole loop delay at the actuator (only the sum matters to counter_force)."""
    return {'suspension_plant': {'sensor_delay': 0.0, 'actuator_delay': float(delay)},
            'bump_estimator': {'processing_delay': 0.0},
            'suspension_controller': {'processing_delay': 0.0}}


def _scenario(scenario):
    return scenario if isinstance(scenario, Scenario) else load_scenario(scenario)


def improvement(scenario, delay, passive=None):
    """
    Passive / active peak displacement at front, center and rear for one loop delay.

    Returns
    -------
    dict of str -> float
        Per point, how many times smaller the active peak |z| is.

    """
    scenario = _scenario(scenario)
    passive = passive or simulate(scenario, 'passive')
    active = simulate(scenario, 'active', _loop_delay_overrides(delay))
    ratios = compare(passive, active)['peak_abs']
    return {point: 1.0 / ratios[point] for point in POINTS}


def delay_sweep(scenario, delays):
    """Improvement factors per loop delay: a list of (delay, {point: factor})."""
    scenario = _scenario(scenario)
    passive = simulate(scenario, 'passive')
    return [(d, improvement(scenario, d, passive)) for d in delays]


def largest_delay_for(scenario, factor, dt, max_delay):
    """
    Largest loop delay (a whole number of steps <= ``max_delay``) still ``factor`` times better.

    Bisection over whole steps; assumes the improvement falls monotonically with the delay.

    """
    scenario = _scenario(scenario)
    passive = simulate(scenario, 'passive')

    def good(steps):
        return min(improvement(scenario, steps * dt, passive).values()) >= factor
    low, high = 0, int(round(max_delay / dt))
    if good(high):
        return high * dt
    while high - low > 1:
        middle = (low + high) // 2
        if good(middle):
            low = middle
        else:
            high = middle
    return low * dt
