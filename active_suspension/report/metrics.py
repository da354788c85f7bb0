# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The numbers of a report's runs, and the comparison of an active run with a passive one.

A run's numbers are :func:`~active_suspension.metrics.summary.summarize` of its columns, the
function ``suspension simulate`` writes ``summary.json`` with: an offline run reported from
its directory gives its ``summary.json`` again, a bag what its columns allow.

"""

from active_suspension.metrics.summary import summarize
from active_suspension.report.runs import static_loads


def run_metrics(run):
    """
    Return the measures of a :class:`~active_suspension.report.runs.RunData`.

    :func:`~active_suspension.metrics.summary.summarize` of its columns, with the static tire
    loads of an offline run's summary (for the relative tire-load measures), and an offline
    run's ``limits`` block taken from its summary: the simulator's counts of lift-offs, time
    in the air and on the stops (between the samples), which the columns do not hold.

    Raises
    ------
    ValueError
        For columns without an evenly spaced time base.

    """
    metrics = summarize(run.columns, static_loads(run))
    if 'limits' in run.summary:
        metrics['limits'] = run.summary['limits']
    return metrics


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
    ('tire load front, RMS', ('tire_load', 'front', 'rms')),
    ('tire load rear, RMS', ('tire_load', 'rear', 'rms')),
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
