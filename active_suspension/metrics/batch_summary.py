# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The summaries of many runs at once: ``summarize`` with a batch axis.

:func:`summarize_rows` takes the columns of runs of one time base stacked, one row a run
(a name -> (P, T) array), and returns each run's summary: every measure computed for all
rows at once (the reductions along the rows, the Wk weighting of every run's acceleration
by :func:`~active_suspension.metrics.weighting.weight_signals`), equal to ``summarize``
of each run's own columns to the rounding of its sums (test_metrics_summary.py), with the
same blocks and keys in the same order. Runs with a non-finite sample or with physical
limits' counters are summarised by ``summarize`` itself (which refuses the first, naming
the column).

"""

import math

from active_suspension.metrics.signals import interval_energies
from active_suspension.metrics.summary import (_finite, _have, ENERGY_COLUMNS, SIGNALS,
                                               summarize, SUMMARY_UNITS, time_step)
from active_suspension.metrics.weighting import DEFAULT_OVERSAMPLE, weight_signals
from active_suspension.vehicle import AXLES
import numpy as np


def summarize_rows(columns, static_loads=None, counts=None, compiled=False):
    """
    Return ``summarize`` of each run of ``columns`` (name -> (P, T), one run a row).

    Parameters
    ----------
    columns : dict of str -> ndarray
        The runs' columns, each (P, T) (``t`` too), the same names for every run.
    static_loads : dict of str -> float, optional
        As for ``summarize``, the same for every run.
    counts : list of dict, optional
        Each run's counters (``summarize``'s ``counts``), or None.
    compiled : bool
        Whether the Wk weighting's SOS filter runs compiled
        (:func:`~active_suspension.metrics.weighting.weight_signals`: the same numbers).

    Returns
    -------
    list of dict
        Per run, ``summarize({name: column[p]}, static_loads, counts[p])``.

    """
    rows = len(columns['t'])
    counts = [None] * rows if counts is None else list(counts)
    if not all(np.all(np.isfinite(values)) for values in columns.values()) or any(
            _limit_counts(run) for run in counts):
        return [summarize({name: values[p] for name, values in columns.items()},
                          static_loads, counts[p]) for p in range(rows)]
    t = columns['t']
    steps = [time_step(t[p]) for p in range(rows)]
    summaries = [{'samples': int(t.shape[1]), 'dt': dt, 'duration': float(t[p, -1] - t[p, 0]),
                  'peak_abs': {}, 'rms': {}} for p, dt in enumerate(steps)]
    for name in SIGNALS:
        if name in columns:
            _put(summaries, ('peak_abs', name), _peak(columns[name]))
            _put(summaries, ('rms', name), _rms(columns[name]))
    if 'v_center' in columns or 'a_center' in columns:
        _comfort(summaries, columns, steps, compiled)
    if _have(columns, 'deflection_{}'):
        for summary in summaries:
            summary['travel'] = {axle: {} for axle in AXLES}
        for axle in AXLES:
            deflection = columns[f'deflection_{axle}']
            _put(summaries, ('travel', axle, 'peak_to_peak'),
                 np.max(deflection, axis=1) - np.min(deflection, axis=1))
            _put(summaries, ('travel', axle, 'max_abs'), _peak(deflection))
            _put(summaries, ('travel', axle, 'rms'), _rms(deflection))
    if _have(columns, 'tire_load_{}'):
        _tire_load(summaries, columns, static_loads or {})
    if _have(columns, 'F_act_{}', 'P_act_{}', 'W_act_{}'):
        _actuator(summaries, columns)
    if _have(columns, 'P_{}'):
        for summary in summaries:
            summary['road_power'] = {}
        for axle in AXLES:
            power = columns[f'P_{axle}']
            delivered, absorbed = _energy_balance(power, steps)
            peaks = _peak(power)
            for p, summary in enumerate(summaries):
                summary['road_power'][axle] = {
                    'peak': peaks[p], 'delivered': delivered[p], 'absorbed': absorbed[p],
                    'net': delivered[p] - absorbed[p]}
    if all(name in columns for name in ENERGY_COLUMNS):
        _energy(summaries, columns)
    for p, summary in enumerate(summaries):
        if counts[p] is not None:
            limits = _limits(counts[p])
            if limits:
                summary['limits'] = limits
        summary['units'] = {block: unit for block, unit in SUMMARY_UNITS.items()
                            if block in summary}
    return summaries


def _put(summaries, keys, values):
    """Set ``summary[keys[0]]...[keys[-1]]`` of each run to its value (floats)."""
    for summary, value in zip(summaries, values.tolist()):
        block = summary
        for key in keys[:-1]:
            block = block[key]
        block[keys[-1]] = value


def _peak(values):
    return np.max(np.abs(values), axis=1)


def _rms(values):
    return np.sqrt(np.mean(values ** 2, axis=1))


def _comfort(summaries, columns, steps, compiled=False):
    """Add the ``comfort`` block: ISO 2631-1 measures of each run's Wk-weighted accel."""
    if 'v_center' in columns:
        velocity = columns['v_center']
        dt = np.array(steps)[:, None]
        accel = np.diff(velocity, axis=1) / dt
        signal = 'v_center: mean acceleration over each step'
    else:
        accel, signal = columns['a_center'], 'a_center samples'
    rates = {1.0 / dt for dt in steps}
    if len(rates) != 1:             # runs of other rates: each weighted on its own
        weighted = [weight_signals('Wk', accel[p:p + 1], 1.0 / dt, DEFAULT_OVERSAMPLE,
                                   compiled)[0] for p, dt in enumerate(steps)]
        weighted = np.array(weighted)
    else:
        weighted = weight_signals('Wk', accel, rates.pop(), DEFAULT_OVERSAMPLE, compiled)
    a_w = _rms(weighted).tolist()
    dose = (np.sum(weighted ** 4, axis=1) / (1.0 / np.array(steps))).tolist()
    peaks = _peak(weighted).tolist()
    squares = weighted ** 2
    transient = [math.nan] * len(summaries)
    for p, dt in enumerate(steps):
        fs = 1.0 / dt
        window = max(1, int(round(1.0 * fs)))
        if weighted.shape[1] >= round(fs):
            cumulative = np.concatenate(([0.0], np.cumsum(squares[p])))
            mean_square = (cumulative[window:] - cumulative[:-window]) / window
            transient[p] = float(np.max(np.sqrt(np.maximum(mean_square, 0.0))))
    unweighted_rms, unweighted_peak = _rms(accel).tolist(), _peak(accel).tolist()
    for p, summary in enumerate(summaries):
        crest = peaks[p] / a_w[p] if a_w[p] > 0.0 else math.nan
        summary['comfort'] = {
            'weighting': 'Wk', 'signal': signal, 'a_w': a_w[p],
            'vdv': float(dose[p]) ** 0.25, 'mtvv': _finite(transient[p]), 'peak': peaks[p],
            'crest_factor': _finite(crest), 'rms_unweighted': unweighted_rms[p],
            'peak_unweighted': unweighted_peak[p]}


def _tire_load(summaries, columns, loads):
    """Add the ``tire_load`` block (``dynamic_tire_load`` of each axle, its static load)."""
    for summary in summaries:
        summary['tire_load'] = {}
    for axle in AXLES:
        force = columns[f'tire_load_{axle}']
        static = loads.get(axle)
        force_rms, force_peak = _rms(force).tolist(), _peak(force).tolist()
        if static is not None:
            if isinstance(static, bool) or not isinstance(static, (int, float)) \
                    or not math.isfinite(static) or static <= 0.0:
                raise ValueError(f'static_load must be a positive number [N], got {static!r}')
            lift_off = np.mean(force <= -static, axis=1).tolist()
        for p, summary in enumerate(summaries):
            entry = {'rms': force_rms[p], 'peak': force_peak[p], 'relative_rms': None,
                     'relative_peak': None, 'lift_off_fraction': None}
            if static is not None:
                entry['relative_rms'] = force_rms[p] / static
                entry['relative_peak'] = force_peak[p] / static
                entry['lift_off_fraction'] = lift_off[p]
            entry['static_load'] = static
            summary['tire_load'][axle] = entry


def _actuator(summaries, columns):
    """Add the ``actuator`` block (``summary._actuator`` of each run)."""
    for summary in summaries:
        summary['actuator'] = {}
    for axle in AXLES:
        force = columns[f'F_act_{axle}']
        per_step = np.diff(columns[f'W_act_{axle}'], axis=1)
        delivered = np.sum(np.where(per_step > 0.0, per_step, 0.0), axis=1).tolist()
        absorbed = (-np.sum(np.where(per_step < 0.0, per_step, 0.0), axis=1)).tolist()
        force_rms, force_peak = _rms(force).tolist(), _peak(force).tolist()
        power_peak = _peak(columns[f'P_act_{axle}']).tolist()
        fractions = {name: np.mean(columns[f'{name}_{axle}'], axis=1).tolist()
                     for name in ('saturated', 'rate_limited') if f'{name}_{axle}' in columns}
        for p, summary in enumerate(summaries):
            block = summary['actuator'][axle] = {
                'force_rms': force_rms[p], 'force_peak': force_peak[p],
                'power_peak': power_peak[p], 'energy_delivered': delivered[p],
                'energy_absorbed': absorbed[p], 'energy_net': delivered[p] - absorbed[p]}
            for name, values in fractions.items():
                block[f'{name}_fraction'] = values[p]
    for summary in summaries:
        block = summary['actuator']
        block['total'] = {key: sum(block[axle][key] for axle in AXLES)
                          for key in ('energy_delivered', 'energy_absorbed', 'energy_net')}


def _energy_balance(power, steps):
    """Return ``energy_balance``'s delivered and absorbed energy of each row (lists)."""
    delivered, absorbed = interval_energies(power[:, :-1], power[:, 1:])
    delivered, absorbed = np.sum(delivered, axis=1).tolist(), np.sum(absorbed, axis=1).tolist()
    return ([0.5 * dt * value for dt, value in zip(steps, delivered)],
            [0.5 * dt * value for dt, value in zip(steps, absorbed)])


def _energy(summaries, col):
    """Add the ``energy`` block (``summary._energy`` of each run)."""
    limits = 'W_limits' in col
    ends = {name: col[name][:, -1].tolist() for name in ENERGY_COLUMNS}
    limit_work = col['W_limits'][:, -1].tolist() if limits else [0.0] * len(summaries)
    stored_max = np.max(col['E_stored'], axis=1).tolist()
    for p, summary in enumerate(summaries):
        block = summary['energy'] = {
            'road_work': ends['W_road'][p], 'actuator_work': ends['W_actuator'][p],
            'dissipated': ends['W_dissipated'][p], 'stored_final': ends['E_stored'][p],
            'stored_max': stored_max[p],
            'balance_residual': float(col['W_road'][p, -1] + col['W_actuator'][p, -1]
                                      + limit_work[p] - col['W_dissipated'][p, -1]
                                      - col['E_stored'][p, -1])}
        if limits:
            block['limits_work'] = limit_work[p]


def _limit_counts(counts):
    """Return whether a run's counters have physical limits' (summarised one by one)."""
    return counts is not None and any(
        key.startswith(('contact_', 'stop_')) or key == 'hybrid_steps' for key in counts)


def _limits(counts):
    """Return the ``limits`` block of a run without physical limits: its actuator counts."""
    block = {}
    if counts.get('actuator'):
        block['actuator'] = counts['actuator']
    return block
