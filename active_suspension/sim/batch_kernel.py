# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The batch's closed loop compiled with numba: every point's steps of a block in one call.

:class:`CompiledLoop` steps what ``batch._closed_loop``'s numpy loop steps (the sensors'
reading ``reading @ z + known``, the sensor delay, the fused Kalman step of
:class:`~active_suspension.sim.batch_laws.BatchKalman`, the law, the estimator's,
controller's and actuator's delays as one line of commands, the actuator's lag, rate limit
and saturation, its flags and the state step), a step of every point at a time: the fused
Kalman step and the state step of the points that share their matrices one matrix product
(BLAS's), the rest point by point. The same operations on the same numbers, the products
summed in another order: equal to rounding (test_batch_kernel.py).

It covers the batches whose estimators are all :class:`KalmanEstimator` (every registered
method) and whose laws all have a form here (:func:`law_form`: counter force, skyhook,
groundhook, passive, the LQR with and without the tracked lag, the preview law from the
wheelbase); any other batch (a law subclass, another estimator) steps in numpy, which stays
the reference. :func:`loop_path` says which loop a batch takes and why; the environment
variable :data:`SWITCH` set to ``off`` forces numpy, and so does a numba that does not import.

The batch's ISO roads have kernels here too (:func:`road_kernel`, :func:`anchor_kernel`:
``batch_road.compiled_road_inputs``), under the same switch.

The kernel is compiled on its first use in a process (a few seconds) and cached
(``cache=True``): numba's cache beside this file (``__pycache__``), or, where that directory
is not writable (a read-only install), numba's own user-wide location (``NUMBA_CACHE_DIR``
if set); where no location is writable, compiled without a cache (:func:`kernel`).

"""

import math
import os

from active_suspension.control.estimators import KalmanEstimator
from active_suspension.control.laws import (CounterForce, Groundhook, Lqr, Passive, Preview,
                                            Skyhook)
from active_suspension.model.sensors import AT_REST
from active_suspension.sim.batch_laws import linear_gain
import numpy as np

#: The environment variable that switches the compiled loop off: ``off`` (or ``0``,
#: ``false``, ``no``) runs every batch's closed loop in numpy.
SWITCH = 'ACTIVE_SUSPENSION_COMPILED'

_OFF = ('off', '0', 'false', 'no')

#: Entries of the estimate vector: the front's road force and road velocity (the preview).
_ROAD_FORCE_FRONT, _ROAD_VELOCITY_FRONT, _STATE = 0, 8, 10

_compiled = {}


def kernel():
    """
    Return the compiled block step (numba's dispatcher), or None when numba does not import.

    Compiled with ``cache=True``; where numba finds no writable cache location (it raises
    RuntimeError at the decoration), without a cache (:data:`cached` says which).

    """
    return _compile('step', _step_block)


def road_kernel():
    """Return the compiled ISO road block (:func:`_iso_road_block`), or None without numba."""
    return _compile('road', _iso_road_block)


def anchor_kernel():
    """Return the compiled anchors' rotation (:func:`_anchor_rotations`), or None."""
    return _compile('anchors', _anchor_rotations)


def bessel_kernel():
    """Return the compiled Bessel recurrence (:func:`_bessel_block`), or None."""
    return _compile('bessel', _bessel_block)


def turns_kernel():
    """Return the compiled turns of an anchor block (:func:`_anchor_turns`), or None."""
    return _compile('turns', _anchor_turns)


def weights_kernel():
    """Return the compiled sinusoids' weights by order (:func:`_order_weights`), or None."""
    return _compile('weights', _order_weights)


def entries_kernel():
    """Return the compiled copy of the columns' entries (:func:`_entries_block`), or None."""
    return _compile('entries', _entries_block)


def _compile(name, function):
    """Return ``function`` compiled (cached by ``name``), as :func:`kernel` says."""
    if name not in _compiled:
        try:
            import numba
        except ImportError:
            _compiled[name], _compiled['cached'] = None, False
        else:
            try:
                _compiled[name] = numba.njit(cache=True)(function)
                _compiled.setdefault('cached', True)
            except RuntimeError:
                _compiled[name] = numba.njit(function)
                _compiled['cached'] = False
    return _compiled[name]


def cached():
    """Return whether the compiled kernel is cached on disk (False without numba)."""
    kernel()
    return _compiled['cached']


def enabled():
    """Return whether the compiled loop may run: :data:`SWITCH` is not ``off``."""
    return os.environ.get(SWITCH, 'on').strip().lower() not in _OFF


def law_form(law, width):
    """
    Return the kernel's form of ``law``, or None when it has none.

    ``command = G v - K_F f + d * e``: ``G`` (2, width) on the estimate vector ``v``, the
    tracked force ``f`` (the LQR's lag: ``f = a f + (1 - a) command`` after each command)
    with ``K_F`` (2, 2), and the preview's earlier estimate ``e`` (entry ``entry`` of ``v``
    ``steps`` steps ago) with weights ``d`` (2,). Returns ``(G, K_F, a or None, steps,
    entry, d)``.

    """
    cls = type(law)
    force_gain, lag, ahead, entry, weights = np.zeros((2, 2)), None, 0, 0, np.zeros(2)
    if cls in (CounterForce, Skyhook, Groundhook, Passive) or cls is Lqr and law._lag is None:
        gain = linear_gain(law, width)
    elif cls is Lqr:
        n = law._n
        gain = np.zeros((2, width))
        gain[:, _STATE + np.asarray(law._states)] = -law.K[:, :n]
        force_gain, lag = np.array(law.K[:, n:], dtype=float), float(law._lag)
    elif cls is Preview and not law.timed and (
            law.feedback is None or type(law.feedback) is Skyhook):
        ahead = law._front.steps
        weights = np.array([0.0, -law.gain * law.rear_over_front])
        if law.feedback is None:        # -gain [front, ratio * earlier front]
            gain = np.zeros((2, width))
            gain[0, _ROAD_FORCE_FRONT] = -law.gain
            entry = _ROAD_FORCE_FRONT
        else:                           # skyhook, the rear less gain b_rear v_road earlier
            gain = linear_gain(law.feedback, width)
            entry = _ROAD_VELOCITY_FRONT
    else:
        return None
    return gain, force_gain, lag, int(ahead), entry, weights


def loop_path(filters, laws, width):
    """
    Return which closed loop a batch of these estimators and laws takes, and why.

    Returns
    -------
    path, reason : str, str or None
        ``('compiled', None)``, or ``('numpy', reason)``: the switch is off, numba does
        not import, an estimator or a law the kernel has no form of.

    """
    if not enabled():
        return 'numpy', f'{SWITCH}={os.environ.get(SWITCH)}'
    for f in filters:
        if type(f) is not KalmanEstimator:
            return 'numpy', f'estimator {type(f).__name__} has no compiled form'
    for law in laws:
        if law_form(law, width) is None:
            return 'numpy', f'law {type(law).__name__} has no compiled form'
    if kernel() is None:
        return 'numpy', 'numba does not import'
    return 'compiled', None


def _distinct(stack, transposed=False):
    """
    Return the distinct matrices of ``stack`` (P, r, c) and each point's index into them.

    ``transposed``: the matrices' transposes (c, r), C order (the kernel's products).

    """
    stack = np.ascontiguousarray(stack, dtype=float)
    # by their bytes, in the order first met (np.unique's sort of rows took 0.7 ms a point)
    found, firsts = {}, []
    which = np.empty(len(stack), dtype=np.int64)
    for p, matrix in enumerate(stack):
        index = found.setdefault(matrix.tobytes(), len(firsts))
        if index == len(firsts):
            firsts.append(p)
        which[p] = index
    distinct = stack[firsts]
    if transposed:
        distinct = distinct.transpose(0, 2, 1)
    return (np.ascontiguousarray(distinct),
            np.ascontiguousarray(which.ravel(), dtype=np.int64))


def _segments(which):
    """
    Return the runs of consecutive points of one matrix: rows ``(first, stop, matrix)``.

    The kernel's products go a run at a time (points sorted by law, then by plant, as
    ``simulate_batch`` orders a batch, share their matrices in runs).

    """
    which = np.asarray(which, dtype=np.int64)
    starts = np.flatnonzero(np.concatenate([[True], which[1:] != which[:-1]]))
    stops = np.concatenate([starts[1:], [len(which)]])
    return np.ascontiguousarray(np.stack([starts, stops, which[starts]], axis=1),
                                dtype=np.int64)


def _nonzero(lists, dtype=np.int64):
    """Return ``lists`` as the rows of one array (zero padded) and each one's length."""
    counts = np.array([len(values) for values in lists], dtype=np.int64)
    rows = np.zeros((len(lists), max(1, int(counts.max(initial=0)))), dtype=dtype)
    for row, values in zip(rows, lists):
        row[:len(values)] = values
    return rows, counts


def _ring(steps, width, initial=0.0):
    """Return delay lines of ``steps[p]`` samples (their buffers, ``max + 1`` deep)."""
    steps = np.asarray(steps, dtype=np.int64)
    ring = np.empty((len(steps), int(steps.max(initial=0)) + 1, width))
    ring[:] = initial
    return ring, steps


class CompiledLoop:
    """
    The state of a batch's compiled closed loop, stepped a block of steps at a time.

    Parameters
    ----------
    step, reading : StackedMatrix
        The state step ``[A_d B_act]`` and the sensors' reading of ``z = [x; F]``.
    estimator : BatchKalman
        The points' fused Kalman steps.
    laws : list
        Each point's law (every one with a :func:`law_form`).
    loops : list of LoopConfig
        Each point's delays.
    lag, max_force, max_step : ndarray, shape (P,)
        The actuators' lag factor, force and step limits.

    """

    def __init__(self, step, reading, estimator, laws, loops, lag, max_force, max_step,
                 noise):
        count = len(laws)
        self._n = step.stack.shape[1]
        self._step, step_of = _distinct(step.stack, transposed=True)
        self._step_segments = _segments(step_of)
        self._reading, reading_of = _distinct(reading.stack, transposed=True)
        self._reading_segments = _segments(reading_of)
        self._noise = np.ascontiguousarray(noise, dtype=float)
        # the first step's and the steady step's matrices, one index for both
        both, filter_of = _distinct(np.concatenate(
            [estimator._first.stack, estimator._steady.stack], axis=1), transposed=True)
        self._filter_segments = _segments(filter_of)
        rows = estimator._first.stack.shape[1]
        self._first = np.ascontiguousarray(both[:, :, :rows])
        self._steady = np.ascontiguousarray(both[:, :, rows:])
        self._z = np.zeros((count, self._n + 2))
        measurements = self._reading.shape[2]
        # the Kalman step's input [xi; y - AT_REST] (xi carried from step to step), its
        # output [v_head; xi'] and the state step's, every point's a row
        self._q = np.zeros((count, self._first.shape[1]))
        self._out = np.empty((count, self._first.shape[2]))
        self._advanced = np.empty((count, self._n))
        self._samples = np.empty((count, measurements))
        self._observed = np.empty((count, self._reading.shape[1]))
        self._sensor, self._sensor_steps = _ring([loop.sensor_steps for loop in loops],
                                                 measurements, AT_REST)
        width = 10 + estimator._n
        forms = [law_form(law, width) for law in laws]
        self._gain, self._gain_of = _distinct([form[0] for form in forms])
        # each law's entries of v its gains read (the others' products are exact zeros)
        self._gain_entries, self._gain_count = _nonzero(
            [np.flatnonzero(np.any(gain != 0.0, axis=0)) for gain in self._gain])
        self._force_gain = np.array([form[1] for form in forms])
        self._tracked = np.array([form[2] is not None for form in forms])
        self._law_lag = np.array([0.0 if form[2] is None else form[2] for form in forms])
        self._tracked_force = np.zeros((count, 2))
        self._ahead, self._ahead_steps = _ring([form[3] for form in forms], 1)
        self._ahead_entry = np.array([form[4] for form in forms], dtype=np.int64)
        self._ahead_weight = np.array([form[5] for form in forms])
        # the laws commute with delays: the estimator's, the controller's and the
        # actuators' one line of commands (as the numpy loop's, BatchLaws.linear)
        self._command, self._command_steps = _ring(
            [loop.estimator_steps + loop.controller_steps + loop.actuator_steps
             for loop in loops], 2)
        self._lag = np.ascontiguousarray(lag, dtype=float)
        self._follow = 1.0 - self._lag
        self._max_force = np.ascontiguousarray(max_force, dtype=float)
        self._max_step = np.ascontiguousarray(max_step, dtype=float)
        self._at_rest = np.asarray(AT_REST, dtype=float)

    def run(self, start, stop, draws, road_inputs, forcing, x_history, forces, saturated,
            rate_limited):
        """
        Step every point over steps ``start`` to ``stop`` (the next block).

        ``draws`` (P, >= stop - start, measurements): the block's standard normal draws of
        the sensor noise (times each point's ``noise``); ``road_inputs`` (T, >= P, m): the
        model's inputs of the road ``u`` (the actuators' columns zero), which the sensors
        read as ``H_now u[k] + H_prev u[k-1]``; ``forcing`` (T, >= P, n): the road's part
        of each step; the histories (T, >= P, ...) are written at those steps for the
        first P points.

        """
        kernel()(start, stop, draws, self._noise, road_inputs, self._observed,
                 self._z, self._q, self._out, self._advanced, self._samples,
                 self._step, self._step_segments, self._reading, self._reading_segments,
                 self._first, self._steady, self._filter_segments, self._at_rest,
                 self._sensor, self._sensor_steps,
                 self._gain, self._gain_of, self._gain_entries, self._gain_count,
                 self._force_gain, self._tracked,
                 self._law_lag, self._tracked_force,
                 self._ahead, self._ahead_steps, self._ahead_entry, self._ahead_weight,
                 self._command, self._command_steps,
                 self._lag, self._follow, self._max_step, self._max_force,
                 forcing, x_history, forces, saturated, rate_limited)


def _step_block(start, stop, draws, noise, road_inputs, observed, z, q, out, advanced, samples,
                step,
                step_segments, reading, reading_segments,
                first, steady, filter_segments, at_rest, sensor, sensor_steps,
                gain, gain_of, gain_entries, gain_count, force_gain, tracked, law_lag,
                tracked_force,
                ahead, ahead_steps, ahead_entry, ahead_weight, command_line, command_steps,
                lag, follow, max_step, max_force, forcing, x_history, forces, saturated,
                rate_limited):
    """
    Step the points' closed loops over ``start`` to ``stop`` (compiled by :func:`kernel`).

    Each step in phases over the points: the sensors' reading of ``z = [x; F]`` and of
    the road's inputs now and at the step before, ``observed = [z; u[k]; u[k-1]]``, of every
    point as one matrix product a segment (``reading_segments``: rows ``a:b`` of points
    sharing matrix ``r``, ``samples = observed @ R_r.T``, BLAS's dgemm); its delay and the
    Kalman step's input ``q = [xi; y - at_rest]`` point by point; the fused Kalman step,
    one product a segment (``filter_segments``); the laws, delays and actuators point by
    point; the state step ``[A_d B_act] [x; F]``, one product a segment
    (``step_segments``), plus the road's forcing. The matrices come transposed (``M.T``,
    C order). The laws' gains (67-100 % zero columns) are summed over their nonzero
    entries only (``gain_entries``), in the dense sums' order: the terms left out are
    exact zeros. Their noise and ``at_rest`` are added to their reading (the numpy loop's
    ``known``: its reading of the road summed in the product here). The products a
    segment at a time were 4-5 times faster than each point's own sums (the points' rows
    one matrix product: dgemm's blocking and fused multiply-adds; the reading's 86 %
    zeros summed over its nonzero entries took 0.6 ms a point, the product 0.1); their
    sums' order is BLAS's, equal to rounding.

    """
    count = z.shape[0]
    n = advanced.shape[1]
    measurements = sensor.shape[2]
    inner = q.shape[1] - measurements
    command = np.empty(2)
    # each delay line's slot of step k (k modulo its length), carried from step to step
    # (an integer division each a point-step cost more than the rest of its bookkeeping)
    sensor_slot = np.empty(count, dtype=np.int64)
    ahead_slot = np.empty(count, dtype=np.int64)
    command_slot = np.empty(count, dtype=np.int64)
    for p in range(count):
        sensor_slot[p] = start % (sensor_steps[p] + 1)
        ahead_slot[p] = start % (ahead_steps[p] + 1)
        command_slot[p] = start % (command_steps[p] + 1)
    width, inputs = z.shape[1], road_inputs.shape[2]
    for k in range(start, stop):
        # the sensors read [x[k]; F[k-1]] and the road (now and over the previous step),
        # a segment a product
        for p in range(count):
            for i in range(width):
                observed[p, i] = z[p, i]
            for j in range(inputs):
                observed[p, width + j] = road_inputs[k, p, j]
                observed[p, width + inputs + j] = (road_inputs[k - 1, p, j] if k > 0
                                                   else 0.0)
        for s in range(reading_segments.shape[0]):
            a, b = reading_segments[s, 0], reading_segments[s, 1]
            np.dot(observed[a:b], reading[reading_segments[s, 2]], samples[a:b])
        for p in range(count):
            for i in range(n):
                x_history[k, p, i] = z[p, i]
            # their noise; the sensor delay
            slot = sensor_slot[p]
            for i in range(measurements):
                sensor[p, slot, i] = samples[p, i] + (draws[p, k - start, i] * noise[p, i]
                                                      + at_rest[i])
            slot = 0 if slot == sensor_steps[p] else slot + 1   # sensor_steps ago
            sensor_slot[p] = slot
            # the Kalman step's input: q = [xi; y - AT_REST] (xi kept in q's head)
            for i in range(measurements):
                q[p, inner + i] = sensor[p, slot, i] - at_rest[i]
        # the Kalman step of every point: [v_head; xi'] = [M_xi M_y] q, a segment a product
        fused = first if k == 0 else steady
        for s in range(filter_segments.shape[0]):
            a, b = filter_segments[s, 0], filter_segments[s, 1]
            np.dot(q[a:b], fused[filter_segments[s, 2]], out[a:b])
        for p in range(count):
            for i in range(inner):
                q[p, i] = out[p, 10 + i]
            # the law on v = out[p, :entries]
            slot = ahead_slot[p]
            ahead[p, slot, 0] = out[p, ahead_entry[p]]
            slot = 0 if slot == ahead_steps[p] else slot + 1
            ahead_slot[p] = slot
            earlier = ahead[p, slot, 0]
            front, rear = 0.0, 0.0
            read = gain_of[p]
            law = gain[read]
            for e in range(gain_count[read]):
                j = gain_entries[read, e]
                front += law[0, j] * out[p, j]
                rear += law[1, j] * out[p, j]
            command[0], command[1] = front, rear
            for i in range(2):
                command[i] = (command[i] - (force_gain[p, i, 0] * tracked_force[p, 0]
                                            + force_gain[p, i, 1] * tracked_force[p, 1])
                              + ahead_weight[p, i] * earlier)
            if tracked[p]:
                for i in range(2):
                    tracked_force[p, i] = (law_lag[p] * tracked_force[p, i]
                                           + (1.0 - law_lag[p]) * command[i])
            # the commands' delay line, then the actuator: lag, rate limit, saturation
            slot = command_slot[p]
            command_line[p, slot, 0] = command[0]
            command_line[p, slot, 1] = command[1]
            slot = 0 if slot == command_steps[p] else slot + 1
            command_slot[p] = slot
            for i in range(2):
                force = z[p, n + i]
                wanted = lag[p] * force + follow[p] * command_line[p, slot, i] - force
                change = min(max(wanted, -max_step[p]), max_step[p])
                unlimited = force + change
                force = min(max(unlimited, -max_force[p]), max_force[p])
                rate_limited[k, p, i] = change != wanted
                saturated[k, p, i] = force != unlimited
                forces[k, p, i] = force
                z[p, n + i] = force
        # x[k+1] = [A_d B_act] [x[k]; F[k]] + the road's forcing, a segment a product
        for s in range(step_segments.shape[0]):
            a, b = step_segments[s, 0], step_segments[s, 1]
            np.dot(z[a:b], step[step_segments[s, 2]], advanced[a:b])
        for p in range(count):
            for i in range(n):
                z[p, i] = advanced[p, i] + forcing[k, p, i]


def _iso_road_block(basis, offsets, where, offset, coefficients, at_start, half, speed, hold,
                    series, height, rate, hold_coefficients, forcing):
    """
    Sample ISO roads of one grid and make their ``road_input`` rows (compiled by numba).

    :class:`~active_suspension.sim.batch_road.IsoGrid`'s Chebyshev series of every road:
    ``series = basis @ coefficients[c]`` an anchor ``c`` at a time (its rows
    ``offsets[c]:offsets[c + 1]`` of :meth:`IsoGrid.kernel_basis`, BLAS's dgemm over the
    roads of the group): of grid row ``2 k + axle``, ``where[row]`` the series of the
    height and slope at the sample and of the hold's coefficients
    (:func:`~active_suspension.model.road_input.road_input`'s ``values @
    vandermonde_inverse.T`` of the model's road input at the hold's nodes, less
    ``offset[row, j]`` times the height at the road's start), -1 where none (off the road,
    the last step: zero). The height and rate at the sample, the coefficients, and the
    forcing ``sum_j G_j c_j``, every road's and step's one product with ``hold`` (2 J, n),
    row ``axle J + j`` the column ``axle`` of ``G_j`` (the coefficients' order; summed a
    step at a time, the forcing took 1.5 ms a road). Outputs (P, T, ...).

    """
    for c in range(offsets.shape[0] - 1):
        a, b = offsets[c], offsets[c + 1]
        if b > a:
            np.dot(basis[a:b], coefficients[c], series[a:b])
    steps = height.shape[1]
    count = at_start.shape[0]
    nodes = offset.shape[1]
    for k in range(steps):
        for axle in range(2):
            row = 2 * k + axle
            value, slope = where[row, 0], where[row, 1]
            for p in range(count):
                height[p, k, axle] = 0.0 if value < 0 else series[value, p] - at_start[p]
                rate[p, k, axle] = 0.0 if slope < 0 else (series[slope, p] / half) * speed
            for j in range(nodes):
                e = where[row, 2 + j]
                for p in range(count):
                    hold_coefficients[p, k, axle, j] = (
                        0.0 if e < 0 else series[e, p] - offset[row, j] * at_start[p])
    # the forcing of every road and step, one product (the last row's coefficients zero)
    np.dot(hold_coefficients.reshape((count * steps, 2 * nodes)), hold,
           forcing.reshape((count * steps, forcing.shape[2])))


def _anchor_rotations(cos_h, sin_h, cos_t, sin_t, cos_a, sin_a):
    """
    Turn each block's first anchor to its others: ``anchor_phases``' last products.

    ``cos_h``, ``sin_h`` (P, blocks, N), ``cos_t``, ``sin_t`` (P, L, N)
    (:func:`~active_suspension.road.iso8608.anchor_turns`); anchor ``c`` (block ``c // L``,
    turn ``c % L``) of ``cos_a``, ``sin_a`` (P, C, N): ``cos_h cos_t - sin_h sin_t`` and
    ``sin_h cos_t + cos_h sin_t``, in one pass (numpy's four products and two sums were
    passes over arrays of every anchor).

    """
    roads, count, size = cos_a.shape
    turns = cos_t.shape[1]
    for p in range(roads):
        for c in range(count):
            b, turn = c // turns, c % turns
            for i in range(size):
                cos_a[p, c, i] = (cos_h[p, b, i] * cos_t[p, turn, i]
                                  - sin_h[p, b, i] * sin_t[p, turn, i])
                sin_a[p, c, i] = (sin_h[p, b, i] * cos_t[p, turn, i]
                                  + cos_h[p, b, i] * sin_t[p, turn, i])


def _anchor_turns(cos_step, sin_step, cos_t, sin_t):
    """
    Make the turns ``l theta_i`` of an anchor block after the first (``anchor_turns``').

    ``cos_t``, ``sin_t`` (P, L, N), row 0 given; row ``l`` is row ``l - 1`` turned by
    ``cos_step``, ``sin_step`` (P, N): ``anchor_turns``' operations in its order (the same
    numbers), in one pass rather than numpy's six an anchor.

    """
    roads, turns, size = cos_t.shape
    for p in range(roads):
        for turn in range(1, turns):
            for i in range(size):
                before_cos, before_sin = cos_t[p, turn - 1, i], sin_t[p, turn - 1, i]
                cos_t[p, turn, i] = before_cos * cos_step[p, i] - before_sin * sin_step[p, i]
                sin_t[p, turn, i] = before_sin * cos_step[p, i] + before_cos * sin_step[p, i]


def _order_weights(weight, cos_t, sin_t, quarter_cos, quarter_sin, on_cos, on_sin):
    """
    Set ``batch_road._coefficients``' weights of each sinusoid by order, (P, N, M) each.

    ``on_cos[p, i, m] = weight[p, m, i] (cos_t[p, i] quarter_cos[m] - sin_t[p, i]
    quarter_sin[m])`` and ``on_sin[p, i, m] = -weight[p, m, i] (sin_t[p, i] quarter_cos[m]
    + cos_t[p, i] quarter_sin[m])``: numpy's operations on each value (the same numbers),
    in the layout the products read, in one pass.

    """
    roads, order, size = weight.shape
    for p in range(roads):
        for i in range(size):
            c, s = cos_t[p, i], sin_t[p, i]
            for m in range(order):
                w = weight[p, m, i]
                on_cos[p, i, m] = w * (c * quarter_cos[m] - s * quarter_sin[m])
                on_sin[p, i, m] = -w * (s * quarter_cos[m] + c * quarter_sin[m])


def _entries_block(x, u, others, actuators, entries):
    """
    Copy the points' histories into the columns' entries, ``[u_other; x; F_act]`` first.

    ``x`` (P, T, n) and ``u`` (P, T, m), any strides (views of the closed loop's histories,
    stored time first); ``entries`` (>= m + n, P, T): rows ``u[..., others]``, then ``x``,
    then ``u[..., actuators]`` (``batch_columns._entries``' numpy copies): a step at a
    time, its points' entries read together (contiguous in the histories), each written
    to its row (0.83 against numpy's 1.05 ms a point; a point at a time took 1.3).

    """
    count, steps, n = x.shape
    low = others.shape[0]
    for k in range(steps):
        for p in range(count):
            for j in range(low):
                entries[j, p, k] = u[p, k, others[j]]
            for i in range(n):
                entries[low + i, p, k] = x[p, k, i]
            for j in range(actuators.shape[0]):
                entries[low + n + j, p, k] = u[p, k, actuators[j]]


def _bessel_block(x, start, every, result):
    """
    Set ``result`` (count, len(x)) to ``batch_road.bessel_j``'s ``J_m(x)`` (compiled).

    Its operations on each value, in its order: Miller's recurrence from ``start``, the
    normalising sum, the rescaling by a power of two of a value above 1e100 (checked every
    ``every`` orders and at the last), the division by the sum: the same numbers (the
    values independent, innermost).

    """
    count, size = result.shape
    above = np.zeros(size)
    current = np.full(size, 1e-30)
    total = 2.0 * current
    filled = count
    for k in range(start, 0, -1):
        factor = 2.0 * k
        for i in range(size):
            value = (factor / x[i]) * current[i] - above[i]
            above[i] = current[i]
            current[i] = value
        if k - 1 < count:
            for i in range(size):
                result[k - 1, i] = current[i]
            filled = k - 1
        if k - 1 == 0:
            for i in range(size):
                total[i] += current[i]
        elif (k - 1) % 2 == 0:
            for i in range(size):
                total[i] += 2.0 * current[i]
        if k % every == 0 or k == 1:
            for i in range(size):
                if abs(current[i]) > 1e100:
                    scale = math.ldexp(1.0, -math.frexp(current[i])[1])
                    current[i] *= scale
                    above[i] *= scale
                    total[i] *= scale
                    for m in range(filled, count):
                        result[m, i] *= scale
    for m in range(count):
        for i in range(size):
            result[m, i] /= total[i]
