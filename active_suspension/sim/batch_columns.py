# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The columns of many runs of one plant at once: :func:`state_columns` with a batch axis.

:func:`batch_state_columns` returns, for states ``x[p]`` and inputs ``u[p]`` of the points
of one plant, what :func:`~active_suspension.sim.offline.state_columns` returns for each
point's :class:`~active_suspension.model.road_input.RoadResponse`, equal to rounding: the
same linear rows and quadratic forms of ``w = [x; u]``, applied to the stacked points as
one matrix product each; only the columns are computed (not every output of the model).
Linear runs only (no physical limits: those points leave the batch).

"""

from active_suspension.metrics.summary import (COLUMNS, ENERGY_COLUMNS, SIGNALS, TIRE_COLUMNS,
                                               WHEEL_COLUMNS)
from active_suspension.model.road_input import _work_matrices, road_work, RoadHold
from active_suspension.sim import batch_kernel
from active_suspension.vehicle import AXLES
import numpy as np

#: Points whose columns are computed at once (memory: about 1 kB a step each): the
#: arrays of a chunk stay below glibc's largest mmap threshold (32 MB), in memory reused
#: from chunk to chunk rather than new pages.
COLUMN_POINTS = 8

#: Steps of the points' histories transposed at a time (the step work's entries first).
TRANSPOSE_STEPS = 256

#: The columns ``summarize_rows`` reads of a batched run (``t``, the signals, the travel,
#: tire load, actuator, road power and energy blocks' columns; ``a_center`` only without
#: ``v_center``, which these runs have): all a run whose columns are not kept needs.
SUMMARY_COLUMNS = frozenset(('t',) + SIGNALS + ENERGY_COLUMNS + tuple(
    f'{kind}_{axle}' for axle in ('front', 'rear')
    for kind in ('deflection', 'tire_load', 'F_act', 'P_act', 'W_act', 'P')))


def batch_state_columns(plant, x, u, roads):
    """
    Return the columns of each point (``state_columns`` of its response and road).

    Parameters
    ----------
    plant : VehiclePlant
        The plant of every point (no physical limits).
    x, u : ndarray, shape (P, T, n), (P, T, m)
        States at ``t[k]+`` and inputs at the samples, per point.
    roads : list of RoadInput
        Each point's road.

    Returns
    -------
    list of dict of str -> ndarray
        Per point, the columns in ``state_columns``' order.

    """
    return list(iter_state_columns(plant, x, u, roads))


def iter_state_columns(plant, x, u, roads):
    """
    Yield the columns of each point in turn, :data:`COLUMN_POINTS` computed at a time.

    :func:`batch_state_columns`, lazily: the columns of a few points are computed when
    the first of them is asked for, so a caller that drops each point's columns once it
    has used them (a summary) keeps only a few points' in memory.

    """
    for _, rows, names in iter_column_rows(plant, x, u, roads):
        yield from ({name: rows[name][p] for name in names} for p in range(len(rows['t'])))


def iter_column_rows(plant, x, u, roads, kept=None):
    """
    Yield the columns of :data:`COLUMN_POINTS` points at a time, stacked.

    Yields ``(first, rows, names)``: the index of the chunk's first point, each column's
    (points, T) array (row ``p`` the column of point ``first + p``) and the columns' names
    in ``state_columns``' order. ``kept`` (a bool per point, optional): a chunk none of
    whose points is kept has only :data:`SUMMARY_COLUMNS` (the same numbers), the others
    every column.

    """
    if plant.limits is not None:
        raise ValueError('batch_state_columns: a plant with physical limits')
    for first in range(0, len(x), COLUMN_POINTS):
        chunk = slice(first, first + COLUMN_POINTS)
        summary = kept is not None and not any(kept[chunk])
        rows, names = _columns(plant, x[chunk], u[chunk], roads[chunk], summary)
        yield first, rows, names


def _columns(plant, x, u, roads, summary=False):
    """
    Return the columns of a few points, (points, T) each, and their names in order.

    ``summary``: only :data:`SUMMARY_COLUMNS` (and only the rows they are made of).

    """
    vehicle, model = plant.vehicle, plant.model
    count, steps, n = x.shape
    l_, a_f, a_r = vehicle.wheelbase, vehicle.a_front, vehicle.a_rear
    entries = _entries(plant, x, u, roads)      # [u_other; x; F_act; c] (E, P, T)
    rows = _Rows(model)
    col = {}
    for axle in AXLES:
        for name in (f'z_{axle}', f'v_{axle}'):
            rows.name(name)
    if not summary:
        v_center = (a_r * model.C[model.output_index('v_front')]
                    + a_f * model.C[model.output_index('v_rear')]) / l_
        rows.add('a_center', np.concatenate([model.A.T @ v_center, model.B.T @ v_center]))
    force_mode = plant.config.road_input == 'force'
    wheels = all(vehicle.has_wheel(axle) for axle in AXLES)
    for axle in AXLES:
        rows.power(f'road_{axle}')
        rows.power(f'actuator_{axle}')
        if vehicle.has_wheel(axle):
            rows.name(f'z_wheel_{axle}')
            if not summary:
                rows.name(f'v_wheel_{axle}')
        elif not force_mode:
            rows.name(f'z_road_{axle}')
        rows.name(f'F_act_{axle}')
        if not summary:
            rows.name(f'F_spring_{axle}')
        if wheels:
            through = model.signals[f'tire_{axle}'].through[0]
            if f'tire_damper_{axle}' in model.signals:
                through = through + model.signals[f'tire_damper_{axle}'].through[0]
            rows.add(f'tire_{axle}', through)
    storage = [(name, s) for name, s in model.signals.items() if s.storage]
    for name, s in storage:
        for i, row in enumerate(s.across if s.storage == 'capacitive' else s.through):
            rows.add(('energy', name, i), row)
    values = rows.apply(entries, _w_order(plant))                # K of (P, T)

    def get(key):
        return values[rows.index[key]]

    col['t'] = np.tile(np.arange(steps) * plant.dt, (count, 1))
    for axle in AXLES:
        col[f'z_{axle}'] = get(f'z_{axle}')
        col[f'v_{axle}'] = get(f'v_{axle}')
    col['z_center'] = (a_r * col['z_front'] + a_f * col['z_rear']) / l_
    col['v_center'] = (a_r * col['v_front'] + a_f * col['v_rear']) / l_
    col['pitch'] = (col['z_rear'] - col['z_front']) / l_
    if not summary:
        col['pitch_rate'] = (col['v_rear'] - col['v_front']) / l_
        col['a_center'] = get('a_center')
    work = _batch_work(plant, x, u, roads, entries)
    height = np.stack([road.height for road in roads])          # (P, T, 2)
    for k, axle in enumerate(AXLES):
        col[f'z_road_{axle}'] = height[:, :, k]
        col[f'F_road_{axle}'] = get(('through', f'road_{axle}', 0))
        col[f'P_{axle}'] = -rows.power_of(f'road_{axle}', get)
        if vehicle.has_wheel(axle):
            lower = col[f'z_wheel_{axle}'] = get(f'z_wheel_{axle}')
            if not summary:
                col[f'v_wheel_{axle}'] = get(f'v_wheel_{axle}')
        elif force_mode:
            lower = height[:, :, k]
        else:
            lower = get(f'z_road_{axle}')
        col[f'deflection_{axle}'] = col[f'z_{axle}'] - lower
        col[f'P_act_{axle}'] = -rows.power_of(f'actuator_{axle}', get)
        col[f'W_act_{axle}'] = -work[f'actuator_{axle}']
    for axle in AXLES:
        col[f'F_act_{axle}'] = get(f'F_act_{axle}')
        if not summary:
            col[f'F_spring_{axle}'] = get(f'F_spring_{axle}')
    energy = 0
    for name, s in storage:
        if len(s.matrix) == 1:      # one port: the same product, without a stack of (P, T, 1)
            port = get(('energy', name, 0))
            energy = energy + 0.5 * ((port * s.matrix[0, 0]) * port)
            continue
        ports = np.stack([get(('energy', name, i)) for i in range(len(s.matrix))], axis=-1)
        energy = energy + 0.5 * np.sum((ports @ s.matrix) * ports, axis=-1)
    col['E_stored'] = energy
    col['W_road'] = -work['road']
    col['W_dissipated'] = work['dissipated']
    col['W_actuator'] = -(work['actuator_front'] + work['actuator_rear'])
    names = list(COLUMNS) + [name for name in WHEEL_COLUMNS if name in col]
    if wheels:
        for axle in AXLES:
            tension = get(f'tire_{axle}')
            if force_mode:
                tension = tension - col[f'F_road_{axle}']
            col[f'tire_load_{axle}'] = -tension
        names += list(TIRE_COLUMNS)
    if summary:
        names = [name for name in names if name in SUMMARY_COLUMNS]
    for name in names:          # + 0.0: no '-0.0' in the CSV (in place: rows of new arrays)
        col[name] = np.add(col[name], 0.0, out=col[name] if col[name].base is None
                           or col[name].base is rows.product else None)
    return {name: col[name] for name in names}, names


class _Rows:
    """Linear functions of ``w = [x; u]`` by key, applied together as one matrix product."""

    def __init__(self, model):
        self.model = model
        self.index = {}
        self._rows = []

    def add(self, key, row):
        self.index[key] = len(self._rows)
        self._rows.append(np.asarray(row, dtype=float))

    def power(self, element):
        """Add the across and through rows of every port of ``element``."""
        signals = self.model.signals[element]
        for i in range(len(signals.across)):
            self.add(('across', element, i), signals.across[i])
            self.add(('through', element, i), signals.through[i])

    def power_of(self, element, get):
        """Return the power ``element`` absorbs (``element_power``'s sum over its ports)."""
        ports = range(len(self.model.signals[element].across))
        products = [get(('across', element, i)) * get(('through', element, i)) for i in ports]
        return products[0] if len(products) == 1 else np.sum(np.stack(products, -1), -1)

    def name(self, name):
        """Add the row of the output, state or input ``name`` (outputs first, as Response)."""
        model = self.model
        n, m = model.nstates, model.ninputs
        if name in model._output_index:
            i = model._output_index[name]
            row = np.concatenate([model.C[i], model.D[i]])
        elif name in model._state_index:
            row = np.eye(n + m)[model._state_index[name]]
        else:
            row = np.eye(n + m)[n + model._input_index[name]]
        self.add(name, row)

    def apply(self, entries, order):
        """
        Return every row applied to ``w``: a list of (P, T) arrays, in the rows' order.

        ``entries`` (E, P, T): the entries ``order`` of ``w`` first (:func:`_entries`). A
        row of one nonzero entry ``a`` (24 of the sedan's 26: states, inputs, most
        signals) is ``a`` times that entry (the entry itself where ``a`` is 1: a view of
        ``entries``), what the product gives (its other terms exact zeros); the others
        one matrix product (:attr:`product`, whose rows the caller may write).

        """
        count, steps = entries.shape[1:]
        rows = np.array(self._rows)[:, order]
        values = [None] * len(rows)
        dense = []
        for r, row in enumerate(rows):
            nonzero = np.flatnonzero(row)
            if len(nonzero) != 1:
                dense.append(r)
                continue
            j = int(nonzero[0])
            values[r] = entries[j] if row[j] == 1.0 else row[j] * entries[j]
        self.product = None
        if dense:
            self.product = rows[dense] @ entries[:len(order)].reshape(len(order), -1)
            for r, value in zip(dense, self.product.reshape(-1, count, steps)):
                values[r] = value
        return values


def _w_order(plant):
    """Return the entries of ``w = [x; u]`` in :func:`_entries`' order: u_other, x, F_act."""
    n, m = plant.model.nstates, plant.model.ninputs
    actuators = list(plant.actuator_columns)
    others = [j for j in range(m) if j not in actuators]
    return [n + j for j in others] + list(range(n)) + [n + j for j in actuators]


def _entries(plant, x, u, roads):
    """
    Return the points' entries first (E, P, T): ``[u_other; x; F_act; c]``.

    ``u_other`` the inputs but the actuators', ``c`` each road's hold coefficients (8):
    so ``w = [x; u]`` (permuted, :func:`_w_order`) is the first ``n + m`` entries and the
    step work's ``z = [x; F_act; c]`` the last ``n + 10``, each step's entries of every
    point contiguous rows. The histories' copies compiled
    (:func:`~active_suspension.sim.batch_kernel.entries_kernel`) under the kernel's switch.

    """
    count, steps, n = x.shape
    m = u.shape[2]
    actuators = list(plant.actuator_columns)
    others = [j for j in range(m) if j not in actuators]
    hold = roads[0].coefficients.shape[1] * roads[0].coefficients.shape[2]
    entries = np.empty((m + n + hold, count, steps))
    low = len(others)
    kernel = batch_kernel.entries_kernel() if batch_kernel.enabled() else None
    if kernel is not None:          # the same copies, compiled
        kernel(x, u, np.array(others, dtype=np.int64), np.array(actuators, dtype=np.int64),
               entries)
    else:
        for first in range(0, steps, TRANSPOSE_STEPS):
            # a block of steps at a time: the histories are stored time first (a step's
            # points together), and a whole run's transpose would read a new cache line
            # for every entry
            block = slice(first, min(first + TRANSPOSE_STEPS, steps))
            inputs = u[:, block]
            entries[:low, :, block] = inputs[..., others].transpose(2, 0, 1)
            entries[low:low + n, :, block] = x[:, block].transpose(2, 0, 1)
            entries[low + n:m + n, :, block] = inputs[..., actuators].transpose(2, 0, 1)
    for p, road in enumerate(roads):
        entries[m + n:, p] = road.coefficients.reshape(steps, hold).T
    return entries


def _batch_work(plant, x, u, roads, entries):
    """
    Return the work since ``t[0]`` per point (P, T): actuators, road, dissipation.

    ``road_work``'s quadratic forms of whole steps, those of the two roads summed and of
    the conductances summed (what the columns need), applied to the points' stacked
    steps as :func:`_cover_forms` writes them (to :func:`_entries`' ``z``, every step's:
    the last sample's, which no step follows, dropped); a point whose road has steps
    split by breakpoints or height jumps is ``road_work``'s own.

    """
    model = plant.model
    count, steps, n = x.shape
    hold = RoadHold.of(plant)
    matrices = _work_matrices(hold, model, plant.dt)
    dissipated = [name for name, kind in model.kinds.items() if kind == 'conductance']
    forms = {'actuator_front': matrices['actuator_front'],
             'actuator_rear': matrices['actuator_rear'],
             'road': matrices['road_front'] + matrices['road_rear'],
             'dissipated': sum((matrices[name] for name in dissipated),
                               np.zeros_like(matrices['road_front']))}
    names = list(forms)
    products, covers, sums = _cover_forms(hold, [forms[name] for name in names])
    per_step = np.zeros((len(names), count, steps - 1))
    simple = [p for p, road in enumerate(roads)
              if not road.pieces and not np.any(road.end_jumps[:steps - 1])]
    if simple:
        # entries first: each entry of z = [x; F_act; c] of every step a contiguous row
        z = entries[len(entries) - products.shape[0]:].reshape(products.shape[0], -1)
        y = products.T @ z
        for columns, rows in covers:
            y[columns] *= z[rows]
        every = (sums.T @ y).reshape(len(names), count, steps)
        per_step[:, simple] = every[:, simple, :steps - 1]
    for p in sorted(set(range(count)) - set(simple)):
        own = road_work(plant, roads[p], x[p], u[p])
        per_step[:, p] = np.stack([own['actuator_front'], own['actuator_rear'],
                                   own['road_front'] + own['road_rear'],
                                   sum((own[name] for name in dissipated),
                                       np.zeros(steps - 1))])
    total = np.zeros((len(names), count, steps))
    np.cumsum(per_step, axis=2, out=total[:, :, 1:])
    return {name: total[e] for e, name in enumerate(names)}


def _cover_forms(hold, forms):
    """
    Return the quadratic forms ``z' Q_e z`` as one product: ``products``, ``covers``, ``sums``.

    A form whose nonzero entries all lie in the rows or columns ``S`` (a cover, chosen
    greedily: the actuators' work reads the force and the whole step, the roads' the road
    coefficients and the whole step) is ``sum_(i in S) z_i (W_i z)``, with ``W_ij`` =
    ``Q_ij + Q_ji`` for ``j`` outside ``S``, ``Q_ij`` inside: ``y = z @ products`` has a
    column per entry of each form's cover (28 for the sedan's four forms of 24 entries,
    where ``z @ [Q_e]`` had 96); ``y[..., columns] *= z[..., entries]`` for each
    ``(columns, entries)`` of ``covers`` (runs of consecutive entries: slices), and
    ``y @ sums`` adds each form's columns (entries first, as :func:`_batch_work` applies
    them: the transposes of these).

    """
    key = ('batch work covers',) + tuple(Q.tobytes() for Q in forms)
    found = hold.cache.get(key)
    if found is not None:
        return found
    rows, entries, form_of = [], [], []
    for e, Q in enumerate(forms):
        left = (Q != 0.0) | (Q != 0.0).T
        cover = []
        while left.any():
            i = int(np.argmax(left.sum(axis=1)))
            cover.append(i)
            left[i, :] = left[:, i] = False
        inside = np.zeros(len(Q), dtype=bool)
        inside[cover] = True
        for i in sorted(cover):
            rows.append(np.where(inside, Q[i], Q[i] + Q[:, i]))
            entries.append(i)
            form_of.append(e)
    products = np.array(rows).T
    sums = np.zeros((len(rows), len(forms)))
    sums[np.arange(len(rows)), form_of] = 1.0
    covers, first = [], 0
    for k in range(1, len(entries) + 1):
        if k == len(entries) or entries[k] != entries[k - 1] + 1:
            covers.append((slice(first, k), slice(entries[first], entries[k - 1] + 1)))
            first = k
    found = hold.cache[key] = (products, covers, sums)
    return found
