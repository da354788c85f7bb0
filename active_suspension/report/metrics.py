# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The numbers of a run, from its columns, with :mod:`active_suspension.metrics`.

The same function serves offline runs and bags, so the two agree whenever their columns do.
All values SI; a measure whose columns a run lacks is left out.

"""

from dataclasses import asdict

from active_suspension.metrics import (
    actuator_effort, comfort_metrics, dynamic_tire_load, energy_balance, peak, rms,
    suspension_travel)
import numpy as np

#: Signals whose peak |x| and r.m.s. are reported (the offline summary's names).
SIGNALS = ('z_front', 'z_center', 'z_rear', 'v_front', 'v_center', 'v_rear', 'pitch')
AXLES = ('front', 'rear')


def sample_rate(t):
    """Return the sampling rate [Hz] of a uniform time base: samples per second."""
    if len(t) < 2 or not t[-1] > t[0]:
        raise ValueError('a run needs at least two samples at increasing times')
    return (len(t) - 1) / float(t[-1] - t[0])


def center_acceleration(columns, fs):
    """
    Return the vertical acceleration at the mass centre [m/s^2], ``d v_center / dt``.

    Central differences inside, one-sided at the two ends (``numpy.gradient``) of the
    sampled velocity.

    """
    return np.gradient(columns['v_center'], 1.0 / fs)


def deflection(columns, axle):
    """
    Return the suspension deflection at ``axle`` [m], or None.

    Body minus wheel when the run has the wheel, else body minus road (the paper's model:
    the strut stands on the road), as the plant's deflection sensor defines it.

    """
    lower = columns.get(f'z_wheel_{axle}', columns.get(f'z_road_{axle}'))
    if lower is None or f'z_{axle}' not in columns:
        return None
    return columns[f'z_{axle}'] - lower


def actuator_velocity(columns, axle):
    """
    Return the extension rate the actuator at ``axle`` works against [m/s].

    The network's actuator stands between the body and the wheel (or the ground of the
    road-force model): ``v_axle - v_wheel``, or ``v_axle`` without a wheel, so that its
    energy is the offline run's ``W_actuator``.

    """
    velocity = columns[f'v_{axle}']
    wheel = columns.get(f'v_wheel_{axle}')
    return velocity - wheel if wheel is not None else velocity


def run_metrics(columns):
    """
    Compute every measure a run's columns allow.

    Returns
    -------
    dict
        ``samples``, ``duration`` [s], ``fs`` [Hz];
        ``peak_abs``, ``rms``: per signal of :data:`SIGNALS` [m, m/s, rad];
        ``comfort``: ISO 2631-1 measures of the centre's vertical acceleration with the
        Wk weighting (``a_w`` [m/s^2], ``vdv`` [m/s^1.75], ``mtvv``, ``peak``,
        ``crest_factor``) and the unweighted ``rms_unweighted``;
        ``travel``: per axle, :class:`~active_suspension.metrics.SuspensionTravel` [m];
        ``tire_load``: per axle, :class:`~active_suspension.metrics.TireLoad` [N], when the
        run has ``F_tire_*``;
        ``actuator``: per axle, :class:`~active_suspension.metrics.ActuatorEffort` [N, W, J],
        when the run has ``F_act_*``;
        ``road_power``: per axle, the peak |P| [W] and the energy the road delivers and
        takes back [J] (Fig. 9a);
        ``limits``: per axle, from the offline run's physical-limit and saturation columns
        where present (``contact_*``, ``stop_*``, ``saturated_*``, ``rate_limited_*``):
        ``air_fraction`` and ``lift_offs`` (at the samples), ``stop_fraction``,
        ``saturated_fraction``, ``rate_limited_fraction``.

    """
    t = columns['t']
    fs = sample_rate(t)
    result = {'samples': int(len(t)), 'duration': float(t[-1] - t[0]), 'fs': fs,
              'peak_abs': {}, 'rms': {}}
    for name in SIGNALS:
        if name in columns:
            result['peak_abs'][name] = peak(columns[name])
            result['rms'][name] = rms(columns[name])
    if 'v_center' in columns:
        accel = center_acceleration(columns, fs)
        comfort = comfort_metrics('Wk', accel, fs)
        result['comfort'] = {'weighting': 'Wk', 'a_w': comfort.rms, 'vdv': comfort.vdv,
                             'mtvv': comfort.mtvv, 'peak': comfort.peak,
                             'crest_factor': comfort.crest_factor,
                             'rms_unweighted': rms(accel)}
    travel = {axle: deflection(columns, axle) for axle in AXLES}
    if all(d is not None for d in travel.values()):
        result['travel'] = {axle: asdict(suspension_travel(d)) for axle, d in travel.items()}
    if all(f'F_tire_{axle}' in columns for axle in AXLES):
        result['tire_load'] = {axle: asdict(dynamic_tire_load(columns[f'F_tire_{axle}']))
                               for axle in AXLES}
    if all(f'F_act_{axle}' in columns for axle in AXLES):
        result['actuator'] = {
            axle: asdict(actuator_effort(columns[f'F_act_{axle}'],
                                         actuator_velocity(columns, axle), fs))
            for axle in AXLES}
    if all(f'P_{axle}' in columns for axle in AXLES):
        result['road_power'] = {}
        for axle in AXLES:
            energy = energy_balance(columns[f'P_{axle}'], fs)
            result['road_power'][axle] = {
                'peak': peak(columns[f'P_{axle}']), 'delivered': energy.delivered,
                'absorbed': energy.absorbed, 'net': energy.net}
    limits = _limit_metrics(columns)
    if limits:
        result['limits'] = limits
    return result


def _limit_metrics(columns):
    """Per axle: fractions of the samples in the air, on a stop, at an actuator limit."""
    block = {}
    for axle in AXLES:
        entry = {}
        contact = columns.get(f'contact_{axle}')
        if contact is not None:
            entry['air_fraction'] = float(np.mean(contact == 0.0))
            entry['lift_offs'] = int(np.sum((contact[1:] == 0.0) & (contact[:-1] != 0.0)))
        if f'stop_{axle}' in columns:
            entry['stop_fraction'] = float(np.mean(columns[f'stop_{axle}'] != 0.0))
        for name in ('saturated', 'rate_limited'):
            if f'{name}_{axle}' in columns:
                entry[f'{name}_fraction'] = float(np.mean(columns[f'{name}_{axle}'] != 0.0))
        if entry:
            block[axle] = entry
    return block


#: Measures compared between a passive and an active run: (label, path in the metrics).
COMPARED = (
    ('peak abs z_front', ('peak_abs', 'z_front')),
    ('peak abs z_center', ('peak_abs', 'z_center')),
    ('peak abs z_rear', ('peak_abs', 'z_rear')),
    ('RMS z_front', ('rms', 'z_front')),
    ('RMS z_center', ('rms', 'z_center')),
    ('RMS z_rear', ('rms', 'z_rear')),
    ('peak abs v_front', ('peak_abs', 'v_front')),
    ('peak abs pitch', ('peak_abs', 'pitch')),
    ('RMS pitch', ('rms', 'pitch')),
    ('a_w (Wk)', ('comfort', 'a_w')),
    ('VDV (Wk)', ('comfort', 'vdv')),
    ('travel front, max abs', ('travel', 'front', 'max_abs')),
    ('travel rear, max abs', ('travel', 'rear', 'max_abs')),
)


def lookup(metrics, keys):
    """Return ``metrics[k0][k1]...`` or None when any level is missing."""
    value = metrics
    for key in keys:
        if not isinstance(value, dict) or key not in value:
            return None
        value = value[key]
    return value


def compare_metrics(passive, active):
    """
    Compare an active run's measures with a passive run's.

    Returns
    -------
    dict of str -> dict
        Measure label -> ``passive``, ``active``, ``ratio`` (active / passive, smaller is
        better) and ``improvement`` (passive / active); a ratio is None where the passive
        value is zero, and measures either run lacks are left out.

    """
    compared = {}
    for label, keys in COMPARED:
        before, after = lookup(passive, keys), lookup(active, keys)
        if before is None or after is None:
            continue
        compared[label] = {
            'passive': before, 'active': after,
            'ratio': after / before if before else None,
            'improvement': before / after if after else None}
    return compared
