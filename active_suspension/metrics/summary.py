# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The summary of a run: every measure of a run from its columns, by one function.

``suspension simulate`` writes :func:`summarize` of a run as ``summary.json``;
``suspension report`` puts :func:`summarize` of each input (an offline run directory or a
bag) in ``metrics.json``. An offline run reported from its directory gives its
``summary.json`` again, number for number.

A run is a dict of columns: 1-D arrays sampled at the times ``t``, evenly spaced. The
names, their units (:data:`UNITS`) and what they hold:

=========================  =========  ===================================================
``t``                      s          sample times ``t[k]``, from the first sample
``z_<point>``, ``v_<p>``   m, m/s     body displacement from static equilibrium and its
                                      velocity at ``front``, ``center`` (the mass centre),
                                      ``rear``
``pitch``, ``pitch_rate``  rad, rad/s body pitch, ``(z_rear - z_front) / wheelbase``
``z_wheel_<axle>``,        m, m/s     wheel displacement and velocity (axles with a wheel)
``v_wheel_<axle>``
``z_road_<axle>``          m          road height under the axle
``v_road_<axle>``          m/s        its rate (bags only: ``road/profile`` velocity)
``F_road_<axle>``          N          road force at the axle (see below)
``P_<axle>``               W          power the road delivers at the axle
``F_act_<axle>``           N          actuator force applied over ``[t[k], t[k+1])``
``F_spring_<axle>``        N          spring force (offline runs only)
``P_act_<axle>``           W          power the actuator delivers at ``t[k]+``
``W_act_<axle>``           J          work the actuator has delivered since ``t[0]``
``E_stored``, ``W_road``,  J          stored energy; work of the road, the dampers, the
``W_dissipated``,                     actuators since ``t[0]`` (offline runs only)
``W_actuator``
``a_center``               m/s^2      vertical acceleration of the mass centre at ``t[k]+``
``deflection_<axle>``      m          suspension deflection: body minus wheel (minus road
                                      without a wheel), positive in extension
``tire_load_<axle>``       N          tire force minus its static value, positive in
                                      compression (axles with a wheel, offline runs only)
=========================  =========  ===================================================

and with physical limits or actuator limits the :data:`LIMIT_COLUMNS` and
:data:`SATURATION_COLUMNS` (offline runs only).

An offline run has all of them (but ``v_road_*``), exact: the simulator computes each from
the model's state and inputs (``a_center`` as the model's derivative, the energies as exact
per-step integrals). A bag of the node graph has what ``suspension/state``, ``road/profile``
and ``actuator/state`` carry (:mod:`active_suspension.report.bag`): ``t``, ``z_*``, ``v_*``
(wheels included), ``pitch``, ``pitch_rate``, ``z_road_*``, ``v_road_*``, ``F_road_*`` and
``F_act_*``. Its ``F_road_*`` is the plant's true road force, Eq. 2's
``k_tire z_road + b_tire dz_road/dt``: with ``road_input: force`` the offline column, with the
road as a displacement not the offline column (there the tire force). :func:`complete_columns`
derives the rest that it can, in one place; see there what is exact and what is not.
A bag has no tire load, spring force, energies or limit columns.

"""

from dataclasses import asdict
import math

from active_suspension.metrics.comfort import comfort_metrics
from active_suspension.metrics.signals import energy_balance, peak, rms
from active_suspension.metrics.suspension import dynamic_tire_load, suspension_travel
from active_suspension.vehicle import AXLES
import numpy as np

#: The columns every offline run has [unit], in the order ``timeseries.csv`` holds them.
COLUMNS = {
    't': 's',
    'z_front': 'm', 'z_center': 'm', 'z_rear': 'm',
    'v_front': 'm/s', 'v_center': 'm/s', 'v_rear': 'm/s',
    'pitch': 'rad', 'pitch_rate': 'rad/s',
    'z_road_front': 'm', 'z_road_rear': 'm',
    'F_road_front': 'N', 'F_road_rear': 'N',
    'P_front': 'W', 'P_rear': 'W',
    'F_act_front': 'N', 'F_act_rear': 'N',
    'F_spring_front': 'N', 'F_spring_rear': 'N',
    'E_stored': 'J', 'W_road': 'J', 'W_dissipated': 'J', 'W_actuator': 'J',
    'a_center': 'm/s^2',
    'deflection_front': 'm', 'deflection_rear': 'm',
    'P_act_front': 'W', 'P_act_rear': 'W',
    'W_act_front': 'J', 'W_act_rear': 'J',
}

#: The wheel's motion, for each axle with a wheel.
WHEEL_COLUMNS = {f'{kind}_wheel_{axle}': unit for axle in AXLES
                 for kind, unit in (('z', 'm'), ('v', 'm/s'))}

#: The tire force deviation from static, positive in compression, when both axles have
#: wheels (and tires) [N].
TIRE_COLUMNS = {'tire_load_front': 'N', 'tire_load_rear': 'N'}

#: With physical limits (``limits.*``): whether each tire touches the road at ``t[k]+`` (1)
#: or not (0), each stop's state (1 bump stop, -1 rebound stop, 0 free) and force (positive
#: pushing the body up), the work the limit forces did.
LIMIT_COLUMNS = {'contact_front': '', 'contact_rear': '', 'stop_front': '', 'stop_rear': '',
                 'F_stop_front': 'N', 'F_stop_rear': 'N', 'W_limits': 'J'}

#: When the actuator has a force or rate limit: whether it acted in step k.
SATURATION_COLUMNS = {'saturated_front': '', 'saturated_rear': '',
                      'rate_limited_front': '', 'rate_limited_rear': ''}

#: Columns only a bag has: the road's rate under each axle (``road/profile`` velocity).
ROAD_RATE_COLUMNS = {'v_road_front': 'm/s', 'v_road_rear': 'm/s'}

#: Every column's unit ('' for flags and states).
UNITS = {**COLUMNS, **WHEEL_COLUMNS, **TIRE_COLUMNS, **LIMIT_COLUMNS, **SATURATION_COLUMNS,
         **ROAD_RATE_COLUMNS}

#: Signals whose peak |x| and r.m.s. the summary gives.
SIGNALS = ('z_front', 'z_center', 'z_rear', 'v_front', 'v_center', 'v_rear', 'pitch')

#: The energy columns, all needed for the ``energy`` block.
ENERGY_COLUMNS = ('E_stored', 'W_road', 'W_dissipated', 'W_actuator')

#: Largest departure of a sample time from the uniform grid, in steps: more is refused.
UNIFORM_TOLERANCE = 1e-3

#: The units of the summary's blocks.
SUMMARY_UNITS = {'peak_abs': 'SI (m, m/s, rad)', 'rms': 'SI (m, m/s, rad)',
                 'comfort': 'm/s^2 (vdv: m/s^1.75, crest_factor: -)', 'travel': 'm',
                 'tire_load': 'N (relative_*: -)', 'actuator': 'N, W, J',
                 'road_power': 'W, J', 'energy': 'J', 'dt': 's', 'duration': 's'}


def time_step(t):
    """
    Return the step of an evenly spaced time base [s].

    Raises
    ------
    ValueError
        With fewer than two samples, or when a sample time is more than
        :data:`UNIFORM_TOLERANCE` steps off the grid (a gap, a repeated sample).

    """
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2 or not t[-1] > t[0]:
        raise ValueError('t: a run needs at least two samples at increasing times')
    dt = float(t[-1] - t[0]) / (t.size - 1)
    steps = np.diff(t)
    if np.max(np.abs(steps - dt)) > UNIFORM_TOLERANCE * dt:
        raise ValueError(f't: the samples are not evenly spaced (steps from {np.min(steps):g} '
                         f'to {np.max(steps):g} s, mean {dt:g} s): the measures need one '
                         'sampling rate')
    return dt


def complete_columns(columns, wheelbase=None):
    """
    Derive the columns a run lacks from those it has, as the simulator defines them.

    Parameters
    ----------
    columns : dict of str -> ndarray
        A run's columns (see the module's table); not changed.
    wheelbase : float, optional
        For ``pitch`` and ``pitch_rate`` when the run has neither [m].

    Returns
    -------
    columns : dict of str -> ndarray
        The columns given and the derived ones.
    derived : list of str
        One line per derived column: its name and how it was derived.

    Notes
    -----
    A column the run has is kept. The derivations, and how they compare with the exact
    columns of an offline run:

    * ``deflection_<axle>``: ``z_<axle> - z_wheel_<axle>``, without a wheel
      ``z_<axle> - z_road_<axle>``: the simulator's subtraction (exact), but without a wheel
      and with the road as a displacement, where the simulator subtracts the road node's
      displacement (the integral of the held road rate) rather than the sampled height;
    * ``P_act_<axle>``: ``F_act (v_<axle> - v_wheel_<axle>)`` (``v_<axle>`` without a
      wheel: the actuator stands on the ground of the road-force model), the simulator's
      element power at ``t[k]+``, and ``W_act_<axle>``: the sum over the steps before k of
      ``F_act[j] (s[j+1] - s[j])``, ``s`` the actuator's stroke: exact for a force held
      over each step (what ``actuator/state`` reports), equal to the simulator's integrals
      to round-off;
    * ``P_<axle>``: ``F_road v`` at the first mass (``v_wheel_<axle>`` with a wheel): the
      road's power with ``road_input: force``; with the road as a displacement, the power
      of a bag's equivalent force (Eq. 2), not the offline column;
    * ``a_center``: the central difference of ``v_center`` (``numpy.gradient``, one-sided at
      the ends): the mean acceleration over the two steps around ``t[k]``, not the
      acceleration at ``t[k]+``; the comfort measures weight neither, but the mean over
      each step (:func:`comfort_acceleration`), which the velocity gives exactly;
    * ``pitch``, ``pitch_rate``: ``(z_rear - z_front) / wheelbase`` and its rate, exact for
      the rigid body, when a wheelbase is given.

    """
    col = dict(columns)
    derived = []

    def add(name, values, how):
        col[name] = values
        derived.append(f'{name} = {how}')

    if 'pitch' not in col and wheelbase and {'z_front', 'z_rear'} <= set(col):
        add('pitch', (col['z_rear'] - col['z_front']) / wheelbase,
            f'(z_rear - z_front) / {wheelbase:g} m')
        if 'pitch_rate' not in col and {'v_front', 'v_rear'} <= set(col):
            add('pitch_rate', (col['v_rear'] - col['v_front']) / wheelbase,
                f'(v_rear - v_front) / {wheelbase:g} m')
    if 'a_center' not in col and 'v_center' in col:
        add('a_center', np.gradient(col['v_center'], time_step(col['t'])),
            'd v_center / dt (central difference)')
    for axle in AXLES:
        wheel = f'z_wheel_{axle}' in col
        lower = f'z_wheel_{axle}' if wheel else f'z_road_{axle}'
        if f'deflection_{axle}' not in col and {f'z_{axle}', lower} <= set(col):
            add(f'deflection_{axle}', col[f'z_{axle}'] - col[lower], f'z_{axle} - {lower}')
        mass = f'v_wheel_{axle}' if wheel else f'v_{axle}'
        if f'P_{axle}' not in col and {f'F_road_{axle}', mass} <= set(col):
            add(f'P_{axle}', col[f'F_road_{axle}'] * col[mass], f'F_road_{axle} {mass}')
        force = col.get(f'F_act_{axle}')
        if force is None or f'z_{axle}' not in col or f'v_{axle}' not in col or \
                wheel and f'v_wheel_{axle}' not in col:
            continue
        stroke, rate = col[f'z_{axle}'], col[f'v_{axle}']
        name = f'z_{axle}'
        if wheel:
            stroke, rate = stroke - col[f'z_wheel_{axle}'], rate - col[f'v_wheel_{axle}']
            name = f'(z_{axle} - z_wheel_{axle})'
        if f'P_act_{axle}' not in col:
            add(f'P_act_{axle}', force * rate, f'F_act_{axle} d{name}/dt')
        if f'W_act_{axle}' not in col:
            add(f'W_act_{axle}', np.concatenate(([0.0], np.cumsum(force[:-1] * np.diff(stroke)))),
                f'sum of F_act_{axle}[j] ({name}[j+1] - {name}[j]) over the steps before')
    return col, derived


def comfort_acceleration(columns):
    """
    Return the vertical acceleration of the mass centre that the comfort measures weight.

    Parameters
    ----------
    columns : dict of str -> ndarray
        A run's columns: ``t`` and ``v_center`` (or, without it, ``a_center``).

    Returns
    -------
    (ndarray, ndarray, str) or None
        Times [s], accelerations [m/s^2] and what they are; None without ``v_center`` and
        ``a_center``. With ``v_center``: the mean acceleration over each step,
        ``(v_center[k+1] - v_center[k]) / dt``, at the step's middle (one value fewer than
        samples); else the ``a_center`` samples.

    Notes
    -----
    The step means are exact wherever the velocity samples are (an offline run and a bag
    of it give the same bits), and they are the acceleration averaged over each step: a
    box filter of one step, ``sin(pi f dt) / (pi f dt)``, 2e-4 low at 10 Hz and 7e-4 at
    20 Hz for 1 kHz. Samples of the acceleration at ``t[k]+`` are not an average: the
    actuator force is held over each step while the spring and damper forces move, so the
    samples see the two half a step apart. Where the two nearly cancel (an active run) that
    counts: for the sedan over the ISO C road (30 s, active) the a_w of the ``t[k]+``
    samples is 1.2 % below that of the acceleration drawn linearly between its exact values
    at both ends of each step (weighted at 20 kHz); the step means are 1.6e-4 below it, a
    central difference of the velocity (a bag's ``a_center``) 6e-4.

    """
    if 'v_center' in columns:
        t, velocity = columns['t'], columns['v_center']
        dt = time_step(t)
        return (0.5 * (t[:-1] + t[1:]), np.diff(velocity) / dt,
                'v_center: mean acceleration over each step')
    if 'a_center' in columns:
        return columns['t'], columns['a_center'], 'a_center samples'
    return None


def summarize(columns, static_loads=None, counts=None):
    """
    Summarise a run: peaks, r.m.s. values, comfort, travel, tire load, actuator, energies.

    Parameters
    ----------
    columns : dict of str -> ndarray
        The run's columns (see the module's table): ``t`` and any of the others; a block
        whose columns the run lacks is left out.
    static_loads : dict of str -> float, optional
        Static tire load per axle [N], for the relative tire-load measures.
    counts : dict, optional
        The simulator's counters of the physical and actuator limits
        (:meth:`~active_suspension.sim.closed_loop.PlantCore.limit_counts`), for the
        ``limits`` block.

    Returns
    -------
    dict
        JSON-ready (no NaN: a measure that does not exist is None).
        ``samples``; ``dt``, ``duration`` [s];
        ``peak_abs``, ``rms``: per signal of :data:`SIGNALS` [m, m/s, rad];
        ``comfort`` (with ``v_center`` or ``a_center``): ISO 2631-1 measures of the vertical
        acceleration of the mass centre (:func:`comfort_acceleration`, named in ``signal``)
        with the Wk weighting, whose filter starts at rest with the record: ``a_w``
        (weighted r.m.s. [m/s^2]), ``vdv`` [m/s^1.75], ``mtvv`` (1 s running r.m.s.; None
        for less than 1 s), ``peak`` (of the weighted signal), ``crest_factor``, and
        of the unweighted acceleration ``rms_unweighted`` and ``peak_unweighted``;
        ``travel``: per axle ``max_abs``, ``peak_to_peak``, ``rms`` of ``deflection_*`` [m];
        ``tire_load``: per axle ``rms``, ``peak`` [N], ``relative_rms``, ``relative_peak``
        and ``lift_off_fraction`` (over ``static_load`` [N]; None without it);
        ``actuator``: per axle and ``total``, force r.m.s. and peak [N], ``power_peak``
        [W], energy delivered, absorbed and net [J] (the steps of ``W_act_*`` split by
        sign, so ``energy_net`` is the actuator's work), and with the
        :data:`SATURATION_COLUMNS` the fractions of the steps ``saturated_fraction`` and
        ``rate_limited_fraction``;
        ``road_power``: per axle the peak |P| [W] and the energy delivered, taken back and
        net [J] of the sampled ``P_*`` (trapezoidal rule, split at its zero crossings; the
        exact total is ``energy.road_work``);
        ``energy`` (with the energy columns): ``road_work``, ``actuator_work``,
        ``dissipated``, ``stored_final``, ``stored_max``, ``balance_residual`` and with
        limits ``limits_work`` [J];
        ``limits`` (with ``counts``): ``actuator`` (the counts of saturated and
        rate-limited steps per axle, active runs), ``tire_contact`` per axle (``air_time``
        [s], ``lift_offs``, ``landings``, ``min_tire_force``: the smallest total tire force
        at the samples [N]), ``bump_stops`` per axle (time on the bump and rebound stop
        [s], engagements, ``max_excess`` [m]: the largest travel beyond a stop),
        ``hybrid_steps``;
        ``units``: the units of the blocks.

    Raises
    ------
    ValueError
        For a time base that is not evenly spaced (:func:`time_step`).

    """
    t = columns['t']
    dt = time_step(t)
    summary = {'samples': int(len(t)), 'dt': dt, 'duration': float(t[-1] - t[0]),
               'peak_abs': {}, 'rms': {}}
    for name in SIGNALS:
        if name in columns:
            summary['peak_abs'][name] = peak(columns[name])
            summary['rms'][name] = rms(columns[name])
    accel = comfort_acceleration(columns)
    if accel is not None:
        summary['comfort'] = _comfort(accel[1], 1.0 / dt, accel[2])
    if _have(columns, 'deflection_{}'):
        summary['travel'] = {axle: asdict(suspension_travel(columns[f'deflection_{axle}']))
                             for axle in AXLES}
    if _have(columns, 'tire_load_{}'):
        loads = static_loads or {}
        summary['tire_load'] = {}
        for axle in AXLES:
            static = loads.get(axle)
            entry = asdict(dynamic_tire_load(columns[f'tire_load_{axle}'], static))
            entry['static_load'] = static
            summary['tire_load'][axle] = entry
    if _have(columns, 'F_act_{}', 'P_act_{}', 'W_act_{}'):
        summary['actuator'] = _actuator(columns)
    if _have(columns, 'P_{}'):
        summary['road_power'] = {}
        for axle in AXLES:
            energy = energy_balance(columns[f'P_{axle}'], 1.0 / dt)
            summary['road_power'][axle] = {
                'peak': peak(columns[f'P_{axle}']), 'delivered': energy.delivered,
                'absorbed': energy.absorbed, 'net': energy.net}
    if all(name in columns for name in ENERGY_COLUMNS):
        summary['energy'] = _energy(columns)
    if counts is not None:
        limits = _limits(columns, static_loads or {}, counts)
        if limits:
            summary['limits'] = limits
    summary['units'] = {block: unit for block, unit in SUMMARY_UNITS.items()
                        if block in summary}
    return summary


def _have(columns, *patterns):
    return all(pattern.format(axle) in columns for pattern in patterns for axle in AXLES)


def _finite(value):
    return value if math.isfinite(value) else None


def _comfort(accel, fs, signal):
    measures = comfort_metrics('Wk', accel, fs)
    return {'weighting': 'Wk', 'signal': signal, 'a_w': measures.rms, 'vdv': measures.vdv,
            'mtvv': _finite(measures.mtvv), 'peak': measures.peak,
            'crest_factor': _finite(measures.crest_factor),
            'rms_unweighted': rms(accel), 'peak_unweighted': peak(accel)}


def _actuator(col):
    """Return force r.m.s. and peak, power peak, energies per actuator and in total."""
    block = {}
    for axle in AXLES:
        force = col[f'F_act_{axle}']
        per_step = np.diff(col[f'W_act_{axle}'])
        delivered = float(np.sum(per_step[per_step > 0.0]))
        absorbed = float(-np.sum(per_step[per_step < 0.0]))
        block[axle] = {'force_rms': rms(force), 'force_peak': peak(force),
                       'power_peak': peak(col[f'P_act_{axle}']),
                       'energy_delivered': delivered, 'energy_absorbed': absorbed,
                       'energy_net': delivered - absorbed}
        for name in ('saturated', 'rate_limited'):
            if f'{name}_{axle}' in col:
                block[axle][f'{name}_fraction'] = float(np.mean(col[f'{name}_{axle}']))
    block['total'] = {key: sum(block[axle][key] for axle in AXLES)
                      for key in ('energy_delivered', 'energy_absorbed', 'energy_net')}
    return block


def _energy(col):
    """Return the energy balance at the end: road + actuator + limits = dissipated + stored."""
    limit_work = float(col['W_limits'][-1]) if 'W_limits' in col else 0.0
    block = {
        'road_work': float(col['W_road'][-1]),
        'actuator_work': float(col['W_actuator'][-1]),
        'dissipated': float(col['W_dissipated'][-1]),
        'stored_final': float(col['E_stored'][-1]),
        'stored_max': float(np.max(col['E_stored'])),
        'balance_residual': float(col['W_road'][-1] + col['W_actuator'][-1] + limit_work
                                  - col['W_dissipated'][-1] - col['E_stored'][-1]),
    }
    if 'W_limits' in col:
        block['limits_work'] = limit_work
    return block


def _limits(col, loads, counts):
    """Return the ``limits`` block from the simulator's counters and the columns."""
    block = {}
    if counts.get('actuator'):
        block['actuator'] = counts['actuator']
    tires, stops = {}, {}
    for axle in AXLES:
        contact = counts.get(f'contact_{axle}')
        if contact is not None:
            entry = dict(contact)
            if f'tire_load_{axle}' in col and axle in loads:
                entry['min_tire_force'] = float(np.min(loads[axle] + col[f'tire_load_{axle}']))
            tires[axle] = entry
        stop = counts.get(f'stop_{axle}')
        if stop is not None:
            stops[axle] = dict(stop)
    if tires:
        block['tire_contact'] = tires
    if stops:
        block['bump_stops'] = stops
    if 'hybrid_steps' in counts:
        block['hybrid_steps'] = counts['hybrid_steps']
    return block
