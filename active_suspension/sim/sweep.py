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


class SweepRows:
    """
    The rows of ``suspension sweep``, each given to ``emit`` as soon as it can be written.

    A row needs its point's and the passive point's peaks; rows go out in delay order.

    Parameters
    ----------
    keys : list of str
        The points' keys: the passive point, then one per delay.
    delays : list of float
        The loop delays [s].
    factor : float
        The improvement looked for (:meth:`best`).
    emit : callable
        Takes each line (the header first, from :meth:`start`).

    """

    def __init__(self, keys, delays, factor, emit):
        self.keys, self.delays, self.factor, self.emit = list(keys), list(delays), factor, emit
        self.peaks = {}
        self.lines = ['loop_delay [s],' + ','.join(f'passive/active {p}' for p in POINTS)]
        self.factors = []

    def start(self):
        """Emit the header."""
        self.emit(self.lines[0])

    def take(self, keys, rows):
        """Take finished points (summary rows with ``peak_abs.<point>``); emit what is due."""
        for key, row in zip(keys, rows):
            self.peaks[key] = {p: row[f'peak_abs.{p}'] for p in POINTS}
        passive = self.peaks.get(self.keys[0])
        while passive is not None and len(self.factors) < len(self.delays):
            active = self.peaks.get(self.keys[1 + len(self.factors)])
            if active is None:
                return
            factors = improvement_factors(passive, active)
            self.factors.append(factors)
            delay = self.delays[len(self.factors) - 1]
            self.lines.append(f'{delay:.6g},' + ','.join(f'{factors[p]:.6g}' for p in POINTS))
            self.emit(self.lines[-1])

    def best(self):
        """Return the largest delay with every factor at least ``factor`` (None: none)."""
        best = None
        for delay, factors in zip(self.delays, self.factors):
            if min(factors.values()) >= self.factor:
                best = delay
        return best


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
