# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
How the active system's benefit depends on the loop delay.

Each function takes a scenario (:class:`~active_suspension.scenario.Scenario`) or its file,
read once; every point is an offline run of it with the loop delay overridden, the points
of a sweep one batch (:func:`~active_suspension.sim.batch.simulate_batch`). ``suspension
sweep`` runs the same points as a study (:mod:`active_suspension.cli.study`).

"""

from active_suspension.scenario import load_scenario, Scenario
from active_suspension.sim.batch import simulate_batch
from active_suspension.sim.offline import simulate

POINTS = ('z_front', 'z_center', 'z_rear')


def loop_delay_overrides(delay):
    """Put the whole loop delay at the actuator (only the sum matters to counter_force)."""
    return {'suspension_plant': {'sensor_delay': 0.0, 'actuator_delay': float(delay)},
            'bump_estimator': {'processing_delay': 0.0},
            'suspension_controller': {'processing_delay': 0.0}}


def improvement_factors(passive_peaks, active_peaks):
    """Return passive / active peak |z| per point of :data:`POINTS` (from ``peak_abs``)."""
    return {point: 1.0 / (active_peaks[point] / passive_peaks[point]) for point in POINTS}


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
    active = simulate(scenario, 'active', loop_delay_overrides(delay))
    return improvement_factors(passive.summary['peak_abs'], active.summary['peak_abs'])


def delay_sweep(scenario, delays):
    """Improvement factors per loop delay: a list of (delay, {point: factor})."""
    scenario = _scenario(scenario)
    passive = simulate(scenario, 'passive')
    runs = simulate_batch(scenario, [loop_delay_overrides(d) for d in delays], 'active')
    return [(d, improvement_factors(passive.summary['peak_abs'], run.summary['peak_abs']))
            for d, run in zip(delays, runs)]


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
