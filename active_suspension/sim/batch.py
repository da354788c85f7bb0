# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Many runs of one scenario at once: the points of a study.

:func:`simulate_batch` returns, for each set of overrides, the :class:`Run` that
:func:`~active_suspension.sim.offline.simulate` returns for it.

"""

import contextlib
import ctypes
import dataclasses
from dataclasses import dataclass
import os
import sys
import threading
from typing import Any, Dict

from active_suspension.control.estimators import KalmanEstimator, make_estimator
from active_suspension.control.laws import (CounterForce, Groundhook, Lqr, make_law, Passive,
                                            Preview, Skyhook)
from active_suspension.control.parameters import ESTIMATOR_PARAMS
from active_suspension.control.preview import uses_perception
from active_suspension.metrics.batch_summary import summarize_rows
from active_suspension.model.limits import static_axle_loads
from active_suspension.model.plant import VehiclePlant
from active_suspension.model.sensors import AT_REST, MEASUREMENTS, sensor_matrices
from active_suspension.scenario import load_scenario, Scenario
from active_suspension.sim import batch_kernel
from active_suspension.sim.batch_columns import iter_column_rows
from active_suspension.sim.batch_laws import (batch_estimator, BatchDelay, BatchLaws,
                                              law_order, StackedMatrix)
from active_suspension.sim.batch_road import batch_roads
from active_suspension.sim.closed_loop import LoopConfig
from active_suspension.sim.offline import (finish_run, passive_response, plant_road, Run,
                                           run_setup, simulate)
from active_suspension.vehicle import AXLES
import numpy as np

#: Largest number of points stepped together (memory: about 2 (T n + T m) 8 bytes a point,
#: 3 MB for 10 s at 1 kHz of the sedan, in buffers reused from batch to batch).
BATCH_POINTS = 256

#: Steps of sensor noise drawn at once per point.
NOISE_BLOCK = 1000

#: glibc's malloc settings :func:`freed_memory_kept` makes for a call [bytes]: blocks up
#: to the largest threshold glibc takes (32 MB) from its heap, not new mappings, and up to
#: 2 GB of freed heap kept for the next blocks rather than given back to the system
#: (mallopt takes an int).
MALLOC_SETTINGS = {'M_MMAP_THRESHOLD': 32 << 20, 'M_TRIM_THRESHOLD': (1 << 31) - 1}

#: The mallopt numbers of those settings (glibc's malloc.h), glibc's defaults and the
#: environment variables that set them for a process (Dask's nanny sets
#: ``MALLOC_TRIM_THRESHOLD_`` in its workers).
_MALLOPT = {'M_TRIM_THRESHOLD': -1, 'M_MMAP_THRESHOLD': -3}
_MALLOC_DEFAULTS = {'M_TRIM_THRESHOLD': 128 << 10, 'M_MMAP_THRESHOLD': 128 << 10}
_MALLOC_ENVIRONMENT = {'M_TRIM_THRESHOLD': 'MALLOC_TRIM_THRESHOLD_',
                       'M_MMAP_THRESHOLD': 'MALLOC_MMAP_THRESHOLD_'}

#: Bytes of a thread's workspace (the closed loop's histories) kept from one call to the
#: next: a call that needs more frees it when it ends. 256 sedan points of 10 s at 1 kHz,
#: the study runner's largest batch (``BATCH_POINT_STEPS``), take 673 MB.
WORKSPACE_BYTES = 1 << 30

_state = threading.local()      # each thread's workspace (buffers reused from call to call)
_memory = {'depth': 0}
_memory_lock = threading.Lock()


@dataclass
class Point:
    """One point of a batch: its parameters, plant, loop, and (once prepared) its road."""

    index: int
    overrides: Dict[str, Any]
    road_params: dict
    controller_params: dict
    plant: VehiclePlant
    loop: LoopConfig
    duration: float
    road: Any = None

    @property
    def steps(self):
        """Return the number of samples of the run."""
        return int(round(self.duration / self.plant.dt)) + 1

    def structure(self):
        """Return what points must share to step together (states, inputs, step, steps)."""
        model = self.plant.model
        return (model.states, model.inputs, self.plant.dt, self.steps,
                self.plant.config.road_input)


def simulate_batch(scenario, overrides, mode='active', keep_columns=True):
    """
    Run one scenario for each of ``overrides``.

    Points whose models have the same structure (body model, road input, which axles have
    wheels, step and duration) run as batches of up to :data:`BATCH_POINTS`: the plants'
    discretised systems stacked and the closed loop (sensor noise from each point's own
    seed, the sensor delay, the estimators, their delays, the laws, the controllers'
    delays, the actuators' delay, lag, rate limit and saturation) stepping every point of
    the batch at once; each road is ``plant_road``'s, computed once for the points that
    share it (the ISO 8608 roads of a batch sampled together,
    :func:`~active_suspension.sim.batch_road.batch_roads`), and the columns of the points
    computed together (:func:`~active_suspension.sim.batch_columns.batch_state_columns`).
    Points with physical limits
    (``plant.limits``: tire lift-off, bump stops, a hybrid model) leave the batch: each is
    its own ``simulate`` run, and so are points whose law reads ``road/preview`` (the
    preview law with a perception source: its buffer and previews are per point).

    Parameters
    ----------
    scenario : Scenario or path
        The scenario, or its file.
    overrides : list of dict
        Per point, node name -> {parameter: value} over the file (as for ``simulate``).
    mode : {'passive', 'active'}
        As for ``simulate``, the same for every point.
    keep_columns : bool or collection of int
        Whose runs keep their columns: every point's (True), none (False: each run's
        ``columns`` an empty dict once its summary is made, so a batch's columns are
        freed for the next batch's, as a study without time series needs), or the points
        of these indices into ``overrides``.

    Returns
    -------
    list of Run
        In the order of ``overrides``; each equal to its own ``simulate`` run to rounding
        (1e-12 of each column's scale, test_batch.py), its summary from all its columns.

    """
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    if mode not in ('passive', 'active'):
        raise ValueError(f'mode {mode!r}: expected passive or active')
    plants = {}
    runs = [None] * len(overrides)
    groups = {}
    _state.paths = []
    for index, point_overrides in enumerate(overrides):
        point = _point(scenario, index, point_overrides, plants)
        if point.plant.limits is not None or (
                mode == 'active' and uses_perception(point.controller_params)):
            runs[index] = simulate(scenario, mode, point_overrides)
        elif mode == 'passive':
            runs[index] = _passive_run(point)
        else:
            groups.setdefault(point.structure(), []).append(point)
    if not groups:
        return _dropped(runs, keep_columns)
    workspace = _workspace()
    with freed_memory_kept():
        try:
            for points in groups.values():
                points.sort(key=lambda point: _road_key(point))
                for first in range(0, len(points), BATCH_POINTS):
                    # the points of a law together: each law's group of the batch a slice
                    chunk = sorted(points[first:first + BATCH_POINTS],
                                   key=lambda point: law_order(point.controller_params['law']))
                    for point, run in zip(chunk, _active_runs(chunk, workspace,
                                                              keep_columns)):
                        runs[point.index] = run
                        # its road (2.2 MB for the sedan's 10 s) freed for the next chunk's:
                        # the points of every chunk live until the call returns
                        point.road = None
        finally:
            if sum(array.nbytes for array in workspace.values()) > WORKSPACE_BYTES:
                workspace.clear()
    return _dropped(runs, keep_columns)


def loop_paths():
    """
    Return which closed loop each batch of this thread's last :func:`simulate_batch` took.

    Returns
    -------
    list of (str, str or None)
        Per batch in the order run, ``('compiled', None)`` (the numba kernel,
        :mod:`~active_suspension.sim.batch_kernel`) or ``('numpy', reason)``
        (:func:`~active_suspension.sim.batch_kernel.loop_path`'s reason); none for the
        points that left the batch or a passive call.

    """
    return list(getattr(_state, 'paths', []))


def _dropped(runs, keep_columns, first=0):
    """Return ``runs`` (from index ``first``), the columns of those not kept emptied."""
    if keep_columns is True:
        return runs
    for index, run in enumerate(runs, first):
        if run is not None and run.columns and not _kept(keep_columns, index):
            run.columns = {}
    return runs


@contextlib.contextmanager
def freed_memory_kept():
    """
    Have glibc's malloc keep the memory freed inside the block for the next arrays.

    A batch's arrays of a few MB to 32 MB (roads, columns, sensor blocks) are otherwise
    new mappings or a trimmed heap each time, every page of them a fault the kernel zeroes:
    a fifth of the batch's CPU time here (3 s of system time for 256 sedan points, 0.01 s
    with these settings, :data:`MALLOC_SETTINGS`). The settings are the process's (mallopt
    has no other scope): they are made when the first thread enters and put back when the
    last leaves, to the process's own (its ``MALLOC_TRIM_THRESHOLD_`` and
    ``MALLOC_MMAP_THRESHOLD_``, as Dask's nanny sets them, else glibc's defaults), so the
    freed heap above the trim threshold goes back to the system at the next ``free``
    after the call. One thing cannot be put back: a set mmap threshold ends glibc's
    sliding one for the process (glibc's default 128 KiB is restored, fixed). Yields
    whether the settings are made (False off glibc).

    """
    with _memory_lock:
        _memory['depth'] += 1
        if _memory['depth'] == 1:
            _memory['set'] = _mallopt(MALLOC_SETTINGS)
        made = _memory['set']
    try:
        yield made
    finally:
        with _memory_lock:
            _memory['depth'] -= 1
            if _memory['depth'] == 0 and made:
                _mallopt(_process_malloc_settings())


def _process_malloc_settings():
    """Return the process's own settings: its environment's, else glibc's defaults."""
    settings = {}
    for name, default in _MALLOC_DEFAULTS.items():
        try:
            settings[name] = int(os.environ.get(_MALLOC_ENVIRONMENT[name], default))
        except ValueError:
            settings[name] = default
    return settings


def _mallopt(settings):
    """Make ``settings`` (name -> bytes) with glibc's mallopt; return whether it took all."""
    if not sys.platform.startswith('linux'):
        return False
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return False
    return all(mallopt(_MALLOPT[name], min(value, (1 << 31) - 1)) == 1
               for name, value in settings.items())


def _workspace():
    """Return this thread's workspace: the closed loop's histories, reused from call to call."""
    if not hasattr(_state, 'workspace'):
        _state.workspace = {}
    return _state.workspace


def _point(scenario, index, overrides, plants):
    """Read a point's parameters as ``simulate`` does; plants of equal configs are shared."""
    setup = run_setup(scenario, overrides, plants)
    return Point(index, overrides, setup.road_params, setup.controller_params, setup.plant,
                 dataclasses.replace(setup.loop, active=True), setup.plant_params['duration'])


def _road_key(point):
    return (id(point.plant), point.duration, repr(sorted(point.road_params.items())))


def _roads(points):
    """Set each point's road: ``plant_road``'s, once for the points that share it."""
    unique = {}
    for point in points:
        unique.setdefault(_road_key(point), point)
    by_plant = {}
    for key, point in unique.items():
        by_plant.setdefault((id(point.plant), point.duration), []).append(key)
    roads = {}
    for keys in by_plant.values():
        first = unique[keys[0]]
        params = [unique[key].road_params for key in keys]
        roads.update(zip(keys, batch_roads(first.plant, params, first.duration)))
    for point in points:
        point.road = roads[_road_key(point)]


def _finish(point, response, counts, mode, columns=None):
    """Return the Run of a point's response: columns and summary as ``simulate`` makes them."""
    return finish_run(point.plant, point.loop, response, point.road.height, counts, mode,
                      point.controller_params['law'], columns)


def _passive_run(point):
    point.road = plant_road(point.plant, point.road_params, point.duration)
    response = passive_response(point.plant, point.road)
    return _finish(point, response, {'steps': len(response.t), 'actuator': None}, 'passive')


def _active_runs(points, workspace, keep_columns=True):
    """
    Run points of one structure as one batch; return their Runs in order.

    Each run is made as soon as its columns are (a few points at a time,
    :func:`~active_suspension.sim.batch_columns.iter_column_rows`), their summaries
    together (:func:`~active_suspension.metrics.batch_summary.summarize_rows`, ``finish_run``'s
    summary of each), and the columns of those not kept (:func:`simulate_batch`'s
    ``keep_columns``) are dropped then, so the next points' columns reuse their memory.

    """
    _roads(points)
    x, u, saturated, rate_limited = _closed_loop(points, workspace)
    steps = x.shape[1]
    # the actuator counts of every point, one pass over the histories (stored time first)
    saturated_steps = np.moveaxis(saturated, 0, 1).sum(axis=0)        # (P, 2)
    rate_limited_steps = np.moveaxis(rate_limited, 0, 1).sum(axis=0)
    runs = [None] * len(points)
    compiled = batch_kernel.enabled()       # the summaries' Wk filter (the same numbers)
    by_plant = {}
    for p, point in enumerate(points):
        by_plant.setdefault(id(point.plant), []).append(p)
    for members in by_plant.values():
        plant = points[members[0]].plant
        loads = static_axle_loads(plant.vehicle)
        chunk = slice(members[0], members[-1] + 1) if _contiguous(members) else members
        # the chunks of points none of whose columns are kept: only the summary's columns
        kept = [_kept(keep_columns, points[p].index) for p in members]
        for first, rows, names in iter_column_rows(plant, x[chunk], u[chunk],
                                                   [points[p].road for p in members], kept):
            chosen = members[first:first + len(rows['t'])]
            # the points with actuator limits have their flags' columns (finish_run's)
            flagged = {}
            for r, p in enumerate(chosen):
                loop = points[p].loop
                limited = bool(np.isfinite(loop.max_force) or np.isfinite(loop.max_rate))
                flagged.setdefault(limited, []).append(r)
            for limited, group_rows in flagged.items():
                select = slice(None) if len(group_rows) == len(chosen) else group_rows
                group = {name: rows[name][select] for name in names}
                if limited:
                    which = [chosen[r] for r in group_rows]
                    for k, axle in enumerate(AXLES):
                        for name, flags in (('saturated', saturated),
                                            ('rate_limited', rate_limited)):
                            group[f'{name}_{axle}'] = flags[which, :, k].astype(float)
                counts = [_counts(steps, saturated_steps[chosen[r]],
                                  rate_limited_steps[chosen[r]]) for r in group_rows]
                summaries = summarize_rows(group, loads, counts, compiled=compiled)
                for column_row, (r, summary) in enumerate(zip(group_rows, summaries)):
                    p = chosen[r]
                    point = points[p]
                    summary['loop_delay'] = point.loop.loop_steps * plant.dt
                    summary['law'] = point.controller_params['law']
                    columns = {name: values[column_row] for name, values in group.items()}
                    runs[p] = _dropped([Run('active', columns, summary)], keep_columns,
                                       point.index)[0]
            del rows, group
    return runs


def _kept(keep_columns, index):
    """Return whether the run of ``index`` keeps its columns (:func:`simulate_batch`'s)."""
    if keep_columns is True or keep_columns is False:
        return keep_columns
    return any(int(kept) == index for kept in keep_columns)


def _counts(steps, saturated_steps, rate_limited_steps):
    """Return a batched point's counts (``run_closed_loop``'s): its actuator's flags."""
    counts = {'steps': steps, 'actuator': {}}
    for k, axle in enumerate(AXLES):
        sat, rate = int(saturated_steps[k]), int(rate_limited_steps[k])
        counts['actuator'][axle] = {
            'saturated_steps': sat, 'saturated_fraction': sat / steps,
            'rate_limited_steps': rate, 'rate_limited_fraction': rate / steps}
    return counts


def _contiguous(members):
    return members[-1] - members[0] + 1 == len(members)


def _buffer(workspace, name, shape, dtype=float):
    """
    Return the workspace's array ``name`` of ``shape`` (steps, points, ...).

    A stored array of the same steps and entries and at least as many points serves as
    the view of its first points (a smaller batch after larger ones, the last of a call,
    reuses its pages); otherwise a new one is stored.

    """
    found = workspace.get(name)
    if (found is None or found.dtype != dtype or found.shape[0] != shape[0]
            or found.shape[2:] != shape[2:] or found.shape[1] < shape[1]):
        found = workspace[name] = np.empty(shape, dtype=dtype)
    return found[:, :shape[1]]


#: Laws whose objects points of the same parameters may share in a batch: the batched
#: forms and the kernel read their constants and copy their initial state (a law stepped
#: point by point, :class:`~active_suspension.sim.batch_laws.ScalarLaws`, has its own).
SHARED_LAWS = (CounterForce, Skyhook, Groundhook, Passive, Lqr, Preview)


def _shared(points, make, shareable):
    """
    Return an object per point, one per distinct key where every object is ``shareable``.

    ``make(point, loop)`` returns the point's key and a function making its object. The
    estimators and laws of equal parameters are then made once a batch (the Kalman gains
    and LQR designs: 3-4 ms a point); a batch with any object that is not shareable (one
    stepped point by point, whose state is its own) has one object per point.

    """
    made, objects = {}, []
    for point in points:
        key, build = make(point, point.loop)
        if key not in made:
            made[key] = build()
        objects.append(made[key])
    if all(shareable(item) for item in made.values()):
        return objects
    return [make(point, point.loop)[1]() for point in points]


class _Delays:
    """Two delay lines one after the other."""

    def __init__(self, first, second):
        self._first, self._second = first, second

    def push(self, value):
        """Return ``value`` through both lines."""
        return self._second.push(self._first.push(value))


def _closed_loop(points, workspace):
    """
    Step the closed loop of every point at once (:func:`run_closed_loop`'s step order).

    The sensors' reading of the road and their noise are summed a block of steps at a
    time, so they come in another order than ``run_closed_loop``'s (equal to rounding).
    Each block's steps are the compiled kernel's
    (:class:`~active_suspension.sim.batch_kernel.CompiledLoop`) where it covers the batch's
    estimators and laws and is not switched off, else this function's numpy loop, the
    reference (:func:`~active_suspension.sim.batch_kernel.loop_path`; :func:`loop_paths`
    says which ran).

    Returns
    -------
    x, u, saturated, rate_limited : ndarray
        Shapes (P, T, n), (P, T, m), (P, T, 2), (P, T, 2) (views of arrays stored time
        first).

    """
    count = len(points)
    first = points[0].plant
    steps = points[0].steps
    n, m = first.model.nstates, first.model.ninputs
    actuator_columns = first.actuator_columns
    loops = [point.loop for point in points]
    sensors = {}
    for point in points:        # the points of a plant share its sensor matrices
        if id(point.plant) not in sensors:
            sensors[id(point.plant)] = sensor_matrices(point.plant)
    sensors = [sensors[id(point.plant)] for point in points]
    # z = [x; F]: the sensors read [x[k]; F[k-1]], the step [x[k]; F[k]], each one product
    step = StackedMatrix([np.hstack([p.plant.discrete.Ad,
                                     p.plant.discrete.B0[:, actuator_columns]])
                          for p in points])
    reading = StackedMatrix([np.hstack([H.H_x, H.H_prev[:, actuator_columns]])
                             for H in sensors])
    H_prev = StackedMatrix([H.H_prev for H in sensors])
    H_now = StackedMatrix([H.H_now for H in sensors])
    forcing = np.stack([p.road.forcing for p in points], axis=1,
                       out=_buffer(workspace, 'forcing', (steps, count, n)))
    # each point's plant.inputs(height, rate, 0), time first: its road's columns written
    road_inputs = _buffer(workspace, 'u', (steps, count, m))
    road_inputs[...] = 0.0
    for p, point in enumerate(points):
        road_inputs[:, p, point.plant.road_columns] = point.plant.road_values(
            point.road.height, point.road.rate)
    noise = np.array([loop.noise for loop in loops], dtype=float)
    noisy = np.flatnonzero(np.any(noise != 0.0, axis=1))
    generators = [np.random.default_rng(loops[p].seed) for p in range(count)]
    sensor_delay = BatchDelay([loop.sensor_steps for loop in loops], len(MEASUREMENTS),
                              AT_REST)
    filters = _shared(points, lambda p, loop: (
        (loop.method, repr(sorted((loop.estimator or {}).items())), id(p.plant), loop.noise),
        lambda: make_estimator(loop.method, loop.estimator or ESTIMATOR_PARAMS.defaults(),
                               p.plant, np.asarray(loop.noise, float))),
        lambda f: type(f) is KalmanEstimator)
    estimator = batch_estimator(filters)
    width = 10 + n
    law_objects = _shared(points, lambda p, loop: (
        (loop.law, repr(sorted(loop.controller.items())), id(p.plant), loop.loop_steps,
         p.road_params['speed']),
        lambda: make_law(loop.law, loop.controller, p.plant, loop.loop_steps,
                         p.road_params['speed'])),
        lambda law: type(law) in SHARED_LAWS)
    path, reason = batch_kernel.loop_path(filters, law_objects, width)
    _state.paths = getattr(_state, 'paths', []) + [(path, reason)]
    compiled = None
    if path == 'numpy':
        laws = BatchLaws(law_objects, width)
        if laws.linear:
            # the laws commute with delays: the estimator's, the controller's and the
            # actuators' delays one line of commands (the same numbers, steps later)
            estimator_delay = None
            command_delay = BatchDelay([loop.estimator_steps + loop.controller_steps
                                        + loop.actuator_steps for loop in loops], 2)
        else:
            estimator_delay = BatchDelay([loop.estimator_steps for loop in loops], width)
            command_delay = _Delays(BatchDelay([loop.controller_steps for loop in loops], 2),
                                    BatchDelay([loop.actuator_steps for loop in loops], 2))
    lag = np.array([0.0 if loop.bandwidth <= 0.0 else
                    np.exp(-2.0 * np.pi * loop.bandwidth * p.plant.dt)
                    for p, loop in zip(points, loops)])[:, None]
    follow = 1.0 - lag
    max_force = np.array([float(loop.max_force) for loop in loops])[:, None]
    max_step = np.array([float(loop.max_rate) * p.plant.dt
                         for p, loop in zip(points, loops)])[:, None]
    low_force, low_step = -max_force, -max_step
    if path == 'compiled':
        # the kernel's sensors read [x; F; u[k]; u[k-1]], the road's inputs in one product
        read = StackedMatrix(np.concatenate([reading.stack, H_now.stack, H_prev.stack],
                                            axis=2))
        compiled = batch_kernel.CompiledLoop(step, read, estimator, law_objects, loops,
                                             lag[:, 0], max_force[:, 0], max_step[:, 0],
                                             noise)
    # time first: a step writes one contiguous block of every history; the buffers are
    # the workspace's, reused from batch to batch (a new page costs as much as its use)
    x_history = _buffer(workspace, 'x', (steps, count, n))
    forces = _buffer(workspace, 'force', (steps, count, 2))
    saturated = _buffer(workspace, 'saturated', (steps, count, 2), bool)
    rate_limited = _buffer(workspace, 'rate_limited', (steps, count, 2), bool)
    z = np.zeros((count, n + 2))
    state, force = z[:, :n], z[:, n:]
    target, wanted, change, unlimited = (np.empty((count, 2)) for _ in range(4))
    # each point's draws of a block contiguous: the generator fills them in place
    draws = np.zeros((count, NOISE_BLOCK, len(MEASUREMENTS)))
    for start in range(0, steps, NOISE_BLOCK):
        stop = min(start + NOISE_BLOCK, steps)
        for p in noisy:
            generators[p].standard_normal(out=draws[p, :stop - start])
        if compiled is not None:
            # the workspace's arrays whole (one compiled signature), the first points used;
            # the kernel reads the road's inputs and adds the noise and AT_REST
            compiled.run(start, stop, draws, workspace['u'], workspace['forcing'],
                         workspace['x'], workspace['force'], workspace['saturated'],
                         workspace['rate_limited'])
            continue
        # what the sensors read of the road (now and over the previous step) and their
        # noise, for the block at once; the previous step's force is added step by step
        before = road_inputs[start - 1:stop - 1] if start else np.concatenate(
            [np.zeros((1, count, m)), road_inputs[:stop - 1]])
        road_read = H_now.rows(road_inputs[start:stop])
        road_read += H_prev.rows(before)
        known = road_read + np.moveaxis(draws[:, :stop - start], 0, 1) * noise + AT_REST
        for k in range(start, stop):
            x_history[k] = state
            sample = reading @ z
            sample += known[k - start]
            estimate = estimator.update(sensor_delay.push(sample))
            if estimator_delay is not None:
                estimate = estimator_delay.push(estimate)
            arrived = command_delay.push(laws.command(estimate))
            # target = lag F + (1 - lag) arrived; the rate limit, then the saturation
            np.multiply(lag, force, out=target)
            np.multiply(follow, arrived, out=wanted)
            target += wanted
            np.subtract(target, force, out=wanted)
            np.minimum(np.maximum(wanted, low_step, out=change), max_step, out=change)
            np.add(force, change, out=unlimited)
            np.minimum(np.maximum(unlimited, low_force, out=force), max_force, out=force)
            np.not_equal(change, wanted, out=rate_limited[k])
            np.not_equal(force, unlimited, out=saturated[k])
            forces[k] = force
            state[:] = step @ z
            state += forcing[k]
    u_history = road_inputs
    u_history[:, :, actuator_columns] = forces
    return tuple(np.moveaxis(history, 1, 0) for history in
                 (x_history, u_history, saturated, rate_limited))
