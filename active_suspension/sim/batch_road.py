# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The roads of a batch: ISO 8608 roads sampled on one grid, together.

:func:`batch_roads` returns, for each point, the :class:`RoadInput` that
:func:`~active_suspension.sim.offline.plant_road` returns for it. The ISO 8608 roads of
points that drive the same grid (speed, wheelbase, start, step, duration) are sampled at
once by :func:`sample_iso_roads`: a Chebyshev series per anchor instead of
:meth:`~active_suspension.road.iso8608.Iso8608Road.sample_offsets`' Taylor series, the
same anchors' angles, the series of every point evaluated at the shared sample positions
by one batched matrix product. The rest of each road (its hold, forcing, breakpoints) is
:func:`~active_suspension.model.road_input.road_input`'s own. Where :func:`road_path` says
so, a group's series and ``road_input``'s rows are compiled instead
(:func:`compiled_road_inputs`); the numpy path stays the reference.

"""

import math
import os
import threading

from active_suspension.model.road_input import (_VANDERMONDE_INVERSE, breakpoint_step,
                                                HOLD_DEGREE, HOLD_NODES, road_input, RoadHold,
                                                RoadInput)
from active_suspension.road import profile_from_params
from active_suspension.road.iso8608 import (ANCHOR_PHASE, anchor_phases, anchor_turns,
                                            FINE_ANCHORS, Iso8608Road, MAX_ANGLE)
from active_suspension.road.profiles import _on_interval, EDGE_TOLERANCE
from active_suspension.sim import batch_kernel
import numpy as np

#: ISO roads sampled at once (memory: about 320 bytes a sample each compiled; for 10 s each
#: of the 24 roads' arrays below 32 MB, the largest the forcing's 31 MB, from malloc's heap:
#: ``batch.freed_memory_kept``; the series' product over 24 roads took 1.2 ms a road, over
#: 16 1.4).
ROAD_POINTS = 24

#: Roads whose coefficients are computed at once (memory: 8 (C 2N) bytes each, 2 MB for
#: the sedan's ISO road over 200 m; 8 roads' arrays below 32 MB).
_PROFILE_BLOCK = 8

#: Truncation of the Chebyshev series of a sinusoid over an anchor: the first coefficient
#: left out, times the square of its order (the slope's series), below this of its
#: amplitude.
TRUNCATION = 1e-17

_paths = threading.local()      # the paths of this thread's groups since batch_roads


def batch_roads(plant, road_params, duration):
    """
    Return ``plant_road(plant, params, duration)`` for each ``params`` of ``road_params``.

    Equal to it to rounding: an ISO 8608 road sampled with the others of its grid differs
    from its own :meth:`sample_offsets` by the rounding of its series (about 1e-14 of the
    peak height and slope, test_batch.py); every other road is ``road_input``'s.

    """
    _paths.taken = []
    profiles = [profile_from_params(params) for params in road_params]
    roads = [None] * len(profiles)
    groups = {}
    for i, (params, profile) in enumerate(zip(road_params, profiles)):
        if type(profile) is Iso8608Road:
            key = (float(params['speed']), params['wheelbase'], params['initial_distance'],
                   profile.start_distance, _spacing(profile))
            groups.setdefault(key, []).append(i)
        else:
            roads[i] = road_input(plant, profile, params['speed'], params['wheelbase'],
                                  params['initial_distance'], duration)
    for (speed, wheelbase, initial, _, _), group in groups.items():
        distances, offsets = road_grid(plant, speed, wheelbase, initial, duration)
        grid = IsoGrid.of([profiles[i] for i in group], distances, offsets)
        for first in range(0, len(group), ROAD_POINTS):
            members = group[first:first + ROAD_POINTS]
            _sample_group(plant, profiles, members, roads, speed, wheelbase, initial,
                          duration, grid)
    return roads


def _sample_group(plant, profiles, members, roads, speed, wheelbase, initial, duration,
                  grid):
    """
    Sample the ISO roads ``members`` on ``grid``, then give each its ``road_input``.

    Compiled (:func:`compiled_road_inputs`) where :func:`road_path` says so, else in numpy:
    :meth:`IsoGrid.sample`, then ``road_input`` of each road (the reference).

    """
    path, _ = road_path(plant, profiles[members[0]], speed, wheelbase, initial, duration,
                        grid)
    _paths.taken = getattr(_paths, 'taken', []) + [path]
    if path == 'compiled':
        for i, road in zip(members, compiled_road_inputs(
                plant, grid, [profiles[i] for i in members], speed)):
            roads[i] = road
        return
    sampled = None if grid is None else grid.sample([profiles[i] for i in members])
    for k, i in enumerate(members):
        profile = profiles[i]
        if sampled is not None:
            profile = _Presampled(profile, grid.distance, grid.offsets, sampled[0][..., k],
                                  sampled[1][..., k])
        roads[i] = road_input(plant, profile, speed, wheelbase, initial, duration)


def road_paths():
    """Return how each group of ISO roads of this thread's last :func:`batch_roads` was made."""
    return list(getattr(_paths, 'taken', []))


def road_path(plant, profile, speed, wheelbase, initial_distance, duration, grid):
    """
    Return how a group of ISO roads of ``profile``'s grid is made, and why.

    ``('compiled', None)`` where the compiled loop may run (:mod:`batch_kernel`'s switch,
    numba), the grid is a Chebyshev one and ``road_input`` would split no step and move
    no state at a jump on this run (:func:`whole_steps`: an ISO road's start on a sample
    or outside the run); else ``('numpy', reason)``.

    """
    if not batch_kernel.enabled():
        return 'numpy', f'{batch_kernel.SWITCH}={os.environ.get(batch_kernel.SWITCH)}'
    if grid is None:
        return 'numpy', 'beyond MAX_ANGLE: sinusoids evaluated directly'
    if not grid.on_road:
        return 'numpy', 'no sample on the road'
    if not whole_steps(plant, profile, speed, wheelbase, initial_distance, duration):
        return 'numpy', 'a breakpoint inside a step or a height jump'
    if any(kernel() is None for kernel in (
            batch_kernel.road_kernel, batch_kernel.anchor_kernel, batch_kernel.turns_kernel,
            batch_kernel.weights_kernel)):
        return 'numpy', 'numba does not import'
    return 'compiled', None


def whole_steps(plant, profile, speed, wheelbase, initial_distance, duration):
    """
    Return whether ``road_input`` of this run has no pieces and no end jumps.

    Its own classification of the profile's breakpoints over the run (``first = 0``): a
    breakpoint within the tolerance of a sample ends the step before it (a jump there
    moves the states in displacement mode); one inside a step splits it.

    """
    dt = plant.dt
    steps = int(round(duration / dt)) + 1
    speed = float(speed)
    starts = initial_distance - np.array([0.0, wheelbase])
    tolerance = EDGE_TOLERANCE / speed
    span = speed * dt * (steps - 1)
    force_mode = plant.config.road_input == 'force'
    for axle in range(2):
        positions, jumps = profile.breakpoints(starts[axle], starts[axle] + span)
        for position, jump in zip(positions, jumps):
            k, sigma = breakpoint_step(position - starts[axle], speed, dt, tolerance)
            if sigma < tolerance:
                if not force_mode and jump != 0.0 and 1 <= k < steps:
                    return False
                continue
            if 0 <= k < steps - 1:
                return False
    return True


def compiled_road_inputs(plant, grid, profiles, speed):
    """
    Return the ``RoadInput`` of each of ``profiles`` on ``grid``, compiled.

    :func:`~active_suspension.sim.batch_kernel._iso_road_block`: the Chebyshev series at
    the samples (:meth:`IsoGrid.sample`'s coefficients) and ``road_input``'s rows of a run
    without pieces or jumps (:func:`whole_steps`), every road of the group in one call.

    """
    count = len(profiles)
    steps = grid.distance.shape[0]
    n = plant.model.nstates
    coefficients = np.ascontiguousarray(grid.coefficients(profiles, compiled=True))
    at_start = np.array([p._height_at_start for p in profiles])
    force_mode = plant.config.road_input == 'force'
    # the model's road input: the height times the tire's stiffness, else the rate
    scale = (np.array([plant.vehicle.road_stiffness(a) for a in ('front', 'rear')])
             if force_mode else np.full(2, float(speed)))
    basis, offsets, where, offset = grid.kernel_basis(force_mode, scale, _VANDERMONDE_INVERSE)
    _, _, G = RoadHold.of(plant).matrices(plant.dt)
    # row axle J + j: G_j's column of the axle (hold_coefficients' order), (2 J, n)
    hold = np.ascontiguousarray(np.concatenate([np.stack([G_j[:, axle] for G_j in G])
                                                for axle in range(2)]))
    series = np.empty((basis.shape[0], count))
    height, rate = np.empty((count, steps, 2)), np.empty((count, steps, 2))
    hold_coefficients = np.empty((count, steps, 2, HOLD_DEGREE + 1))
    forcing = np.empty((count, steps, n))
    batch_kernel.road_kernel()(basis, offsets, where, offset, coefficients, at_start,
                               grid.half, float(speed), hold, series, height, rate,
                               hold_coefficients, forcing)
    times = np.arange(steps) * plant.dt
    return [RoadInput(times, height[p], rate[p], forcing[p], hold_coefficients[p])
            for p in range(count)]


def road_grid(plant, speed, wheelbase, initial_distance, duration):
    """Return the axle distances (T, 2) and offsets (5,) ``road_input`` samples a road at."""
    dt = plant.dt
    steps = int(round(duration / dt)) + 1
    t = np.arange(0, steps) * dt
    speed = float(speed)
    distances = initial_distance + speed * t
    axle_distances = np.stack([distances, distances - wheelbase], axis=1)
    offsets = speed * dt * np.concatenate([[0.0], HOLD_NODES])
    return axle_distances, offsets


class _Presampled:
    """A profile whose samples on one grid are known: ``road_input`` reads them."""

    def __init__(self, profile, distances, offsets, heights, slopes):
        self._profile = profile
        self._grid = (distances, offsets)
        self._samples = (heights, slopes)

    def sample_offsets(self, distance, offsets):
        """Return the known samples on their grid, else the profile's own."""
        if np.array_equal(distance, self._grid[0]) and np.array_equal(offsets, self._grid[1]):
            return self._samples
        return self._profile.sample_offsets(distance, offsets)

    def sample(self, distance):
        """Return the profile's :meth:`sample`."""
        return self._profile.sample(distance)

    def breakpoints(self, low, high):
        """Return the profile's :meth:`breakpoints`."""
        return self._profile.breakpoints(low, high)


def _spacing(profile):
    """Return the fine anchor spacing of ``Iso8608Road.sample_offsets`` [m]."""
    return 2.0 ** math.floor(math.log2(ANCHOR_PHASE / float(np.max(profile._wavenumbers))))


def sample_iso_roads(profiles, distance, offsets):
    """
    Return height and slope of each road at ``distance[..., None] + offsets``.

    Parameters
    ----------
    profiles : list of Iso8608Road
        Roads of one ``start_distance`` and anchor spacing (:func:`batch_roads`' groups).
    distance : ndarray
        Distances [m].
    offsets : ndarray, shape (S,)
        Offsets [m] added to each.

    Returns
    -------
    (ndarray, ndarray) or None
        Heights and slopes, shape ``distance.shape + (S, P)`` (the roads last); None where
        ``sample_offsets`` would evaluate its sinusoids directly (beyond ``MAX_ANGLE``).

    Notes
    -----
    The sample positions' part (their anchors, the ``T_m`` and ``T_m'``) is
    :class:`IsoGrid`'s, computed once for every road of a grid; ``sample_offsets``' coarse
    anchors ``c`` (``FINE_ANCHORS`` of its fine ones, angles
    ``A_ci = 2 pi n_i c D + phi_i`` computed as it does) each cover the samples ``x`` of
    their fine anchors, ``x = mid + half t``, ``-1 <= t <= 1``; with Jacobi-Anger::

        cos(A + w mid + w half t) = Re e^(i (A + w mid)) sum_m eps_m i^m J_m(w half) T_m(t)

        r(x) = sum_m T_m(t) sum_i a_i eps_m J_m(w_i half) cos(A_ci + w_i mid + m pi / 2)

    (``eps_0 = 1``, else 2), truncated where :data:`TRUNCATION` says (its terms are
    bounded by the amplitudes, with no cancellation of large terms as in a Taylor series).
    The coefficients of every anchor of a road are matrix products of the anchors'
    ``cos A`` and ``sin A`` (``sample_offsets``' own, :func:`anchor_phases`); the ``T_m``
    and ``T_m'`` at the samples are the same for every road of the grid, so the series of
    all roads at the samples of an anchor are one matrix product.

    """
    grid = IsoGrid.of(profiles, distance, offsets)
    return None if grid is None else grid.sample(profiles)


class IsoGrid:
    """
    The sample positions of roads of one grid: their coarse anchors and Chebyshev basis.

    For :func:`sample_iso_roads`: built once for the roads of a grid (:meth:`of`: the
    series' order for the fastest sinusoid of all), then :meth:`sample` for any of them.

    """

    @classmethod
    def of(cls, profiles, distance, offsets):
        """
        Return the grid of ``profiles`` (one start and anchor spacing), or None.

        None beyond ``MAX_ANGLE``, where ``sample_offsets`` evaluates the sinusoids
        directly.

        """
        distance = np.asarray(distance, dtype=float)
        shift = np.asarray(offsets, dtype=float).ravel()
        flat = distance.ravel()
        start = profiles[0].start_distance
        fastest = max(float(np.max(p._wavenumbers)) for p in profiles)
        if flat.size and fastest * (np.max(np.abs(flat - start))
                                    + np.max(np.abs(shift))) > MAX_ANGLE:
            return None
        return cls(distance, shift, start, _spacing(profiles[0]), fastest)

    def __init__(self, distance, shift, start, spacing, fastest):
        self.distance, self.offsets = distance, shift
        flat = distance.ravel()
        self._shape = (flat.size, shift.size)
        self._out_shape = distance.shape + shift.shape
        self._rows = np.zeros(0, dtype=np.int64)
        if not flat.size:
            return
        self._on = _on_interval(flat[:, None] + shift, start)
        self._rows = rows = np.flatnonzero(np.any(self._on, axis=1))
        if not rows.size:
            return
        local = flat[rows] - start
        anchor = np.floor(local / spacing)
        first = int(anchor.min())
        coarse_index = (anchor.astype(np.int64) - first) // FINE_ANCHORS
        coarse = first + np.arange(int(coarse_index.max()) + 1) * FINE_ANCHORS
        x = (local - coarse[coarse_index] * spacing)[:, None] + shift       # (R, S) [m]
        low, high = float(np.min(shift)), FINE_ANCHORS * spacing + float(np.max(shift))
        self._mid, self._half = 0.5 * (low + high), 0.5 * (high - low)
        self._order = chebyshev_order(fastest * self._half)
        self._basis = None          # the numpy path's, made by its first sample()
        self._coarse = (first, len(coarse), spacing)
        self._x, self._coarse_index = x, coarse_index

    @property
    def on_road(self):
        """Return whether any sample of the grid is on the road (after its start)."""
        return bool(self._rows.size)

    @property
    def half(self):
        """Return the half width of the anchors' interval (``x = mid + half t``) [m]."""
        return self._half

    def kernel_basis(self, force_mode, scale, vandermonde_inverse):
        """
        Return the compiled roads' basis: a row for each series the road's rows read.

        For sample row ``r`` (of ``distance.ravel()``, ``2 k + axle``) on the road: the
        height's ``T_m`` and the slope's ``T_m'`` at the sample, and the hold's coefficients
        ``c_j = sum_node vandermonde_inverse[j, node] u(node)`` of the model's road input at
        the hold's nodes (``u = scale[axle] z`` in force mode, ``scale[axle] dz/dx``, the
        speed, in displacement mode; the nodes off the road zero) as series of their own:
        ``sum_node vandermonde_inverse[j, node] scale[axle] T_m(t_node)`` (``T_m' / half``),
        less ``offset[r, j]`` times the road's height at its start (force mode), none for
        the last step (no step follows it). Returns ``basis`` (E, M), its rows by coarse
        anchor, ``offsets`` (C + 1,) each anchor's first row, ``where`` (rows, 2 + J):
        row ``r``'s height, slope and coefficients' rows of ``basis`` (-1: none), and
        ``offset`` (rows, J). The same for every road of the grid: made once, then each
        group of roads is one product an anchor
        (:func:`~active_suspension.sim.batch_kernel._iso_road_block`).

        """
        force_mode = bool(force_mode)
        scale = np.asarray(scale, dtype=float)
        key = (force_mode, scale.tobytes(), np.asarray(vandermonde_inverse).tobytes())
        made = self.__dict__.setdefault('_kernel_basis', {})
        if key in made:
            return made[key]
        total = self._shape[0]
        nodes = len(vandermonde_inverse)
        where = np.full((total, 2 + nodes), -1, dtype=np.int64)
        offset = np.zeros((total, nodes))
        rows = self._rows
        anchors = self._coarse[1] if rows.size else 0
        on = self._on[rows]                                          # (R, S)
        t = (self._x - self._mid) / self._half if rows.size else np.zeros((0,) + on.shape[1:])
        values, derivatives = _chebyshev(t[:, 0], self._order)      # at the samples (R, M)
        node_values, node_derivatives = _chebyshev(t[:, 1:].ravel(), self._order)
        at_nodes = (node_values if force_mode else node_derivatives / self._half).reshape(
            rows.size, nodes, self._order) * on[:, 1:, None]
        factor = scale[rows % 2][:, None, None] * np.asarray(vandermonde_inverse)  # (R, J, N)
        hold = np.matmul(factor, at_nodes)                           # (R, J, M)
        if force_mode:
            offset[rows] = np.sum(factor * on[:, None, 1:], axis=2)
        sampled = on[:, 0]
        held = rows < total - 2                                      # the last step's rows
        pieces = [(values[sampled], rows[sampled], 0), (derivatives[sampled], rows[sampled], 1)]
        pieces += [(hold[held, j], rows[held], 2 + j) for j in range(nodes)]
        basis = np.concatenate([piece for piece, _, _ in pieces])
        row = np.concatenate([which for _, which, _ in pieces])
        column = np.concatenate([np.full(len(which), c) for _, which, c in pieces])
        position = np.searchsorted(rows, row)
        anchor = self._coarse_index[position] if row.size else np.zeros(0, dtype=np.int64)
        order = np.argsort(anchor, kind='stable')
        where[row[order], column[order]] = np.arange(row.size)
        offsets = np.searchsorted(anchor[order], np.arange(anchors + 1)).astype(np.int64)
        found = made[key] = (np.ascontiguousarray(basis[order]), offsets, where, offset)
        return found

    def coefficients(self, profiles, compiled=False):
        """
        Return the roads' Chebyshev coefficients about the anchors, shape (C, M, P).

        ``compiled``: the anchors' turns compiled (:func:`_coefficients`).

        """
        return np.concatenate([
            _coefficients(profiles[k:k + _PROFILE_BLOCK], self._coarse, self._mid,
                          self._half, self._order, compiled)
            for k in range(0, len(profiles), _PROFILE_BLOCK)], axis=-1)

    def sample(self, profiles):
        """Return heights and slopes of ``profiles`` (:func:`sample_iso_roads`)."""
        count = len(profiles)
        height = np.zeros(self._shape + (count,))
        slope = np.zeros(self._shape + (count,))
        rows = self._rows
        if rows.size:
            coefficients = self.coefficients(profiles)                   # (C, M, P)
            if self._basis is None:
                # T_m and T_m' of every sample by anchor (the compiled roads make them at
                # each sample: 0.5 ms a point of a batch's grid they did not use)
                values, derivatives = _chebyshev(
                    (self._x - self._mid).ravel() / self._half, self._order)
                pair_anchor = np.repeat(self._coarse_index, self._shape[1])
                self._basis, self._where = _by_anchor(pair_anchor, self._coarse[1], values,
                                                      derivatives)
            series = np.matmul(self._basis, coefficients)                # (C, 2 slots, P)
            slots = self._basis.shape[1] // 2
            at_start = np.array([p._height_at_start for p in profiles])
            where, shift = self._where, self._shape[1]
            height[rows] = (series[where[0], where[1]] - at_start).reshape(
                rows.size, shift, count)
            slope[rows] = (series[where[0], where[1] + slots] / self._half).reshape(
                rows.size, shift, count)
            height[~self._on] = 0.0
            slope[~self._on] = 0.0
        return (height.reshape(self._out_shape + (count,)),
                slope.reshape(self._out_shape + (count,)))


def chebyshev_order(beta, tolerance=TRUNCATION):
    """Return M with ``(beta / 2)^M / M! M^2 < tolerance`` (bounds ``|J_M(beta)| M^2``)."""
    order, term = 0, 1.0
    while order <= beta or term * max(order, 1) ** 2 >= tolerance:
        order += 1
        term *= 0.5 * beta / order
    return order + 1


def _chebyshev(t, order):
    """Return ``T_m(t)`` and ``T_m'(t) = m U_(m-1)(t)``, shape (len(t), order)."""
    values = np.empty((order, len(t)))
    derivatives = np.empty((order, len(t)))
    values[0], derivatives[0] = 1.0, 0.0
    if order > 1:
        values[1], derivatives[1] = t, 1.0
    u_previous, u = np.ones_like(t), 2.0 * t                # U_0, U_1
    for m in range(2, order):
        values[m] = 2.0 * t * values[m - 1] - values[m - 2]
        derivatives[m] = m * u
        u_previous, u = u, 2.0 * t * u - u_previous
    return values.T, derivatives.T


def _by_anchor(pair_anchor, anchors, values, derivatives):
    """
    Arrange the sample rows by anchor: ``basis`` (anchors, 2 slots, order), ``where``.

    Anchor ``c``'s rows ``basis[c, :slots]`` are ``T_m`` and ``basis[c, slots:]`` are
    ``T_m'`` of its samples (zero rows pad), sample ``j`` at ``(where[0][j], where[1][j])``.

    """
    order = np.argsort(pair_anchor, kind='stable')
    counts = np.bincount(pair_anchor, minlength=anchors)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    slot = np.empty(len(pair_anchor), dtype=np.int64)
    slot[order] = np.arange(len(pair_anchor)) - starts[pair_anchor[order]]
    slots = int(counts.max())
    basis = np.zeros((anchors, 2 * slots, values.shape[1]))
    basis[pair_anchor, slot] = values
    basis[pair_anchor, slot + slots] = derivatives
    return basis, (pair_anchor, slot)


def _coefficients(profiles, coarse, mid, half, order, compiled=False):
    """
    Return the Chebyshev coefficients (C, M, P) of roads about the coarse anchors.

    ``compiled``: the turns within an anchor block (:func:`batch_kernel._anchor_turns`),
    the anchors' ``cos`` and ``sin`` turned from their blocks' first (``anchor_phases``'
    last products, :func:`batch_kernel._anchor_rotations`) and the sinusoids' weights by
    order (:func:`batch_kernel._order_weights`) compiled: numpy's operations, the same
    numbers.

    """
    w = np.array([p._wavenumbers for p in profiles])                # (P, N)
    first, count, spacing = coarse
    phases = np.array([p.phases for p in profiles])
    if compiled:
        parts = anchor_turns(w, phases, first, count, spacing,
                             turned=batch_kernel.turns_kernel())
        cos_a, sin_a = np.empty((2, len(profiles), count, w.shape[1]))
        batch_kernel.anchor_kernel()(*parts, cos_a, sin_a)
    else:
        cos_a, sin_a = anchor_phases(w, phases, first, count, spacing)  # (P, C, N) each
    m = np.arange(order)
    weight = bessel_j(order, (w * half).ravel(), compiled).reshape((order,) + w.shape)
    weight = weight.transpose(1, 0, 2) * np.array([p.amplitudes for p in profiles])[:, None]
    weight[:, 1:] *= 2.0                                            # (P, M, N)
    turn = w * mid
    cos_t, sin_t = np.cos(turn), np.sin(turn)
    quarter_cos = np.array([1.0, 0.0, -1.0, 0.0])[m % 4]
    quarter_sin = np.array([0.0, 1.0, 0.0, -1.0])[m % 4]
    # cos(A + t + m pi/2) = cos A cos(t + m pi/2) - sin A sin(t + m pi/2)
    if compiled:        # the same numbers, in the (P, N, M) layout the products read
        on_cos, on_sin = np.empty((2,) + w.shape + (order,))
        batch_kernel.weights_kernel()(weight, cos_t, sin_t, quarter_cos, quarter_sin,
                                      on_cos, on_sin)
    else:
        cos_t, sin_t = cos_t[:, None], sin_t[:, None]
        quarter_cos, quarter_sin = quarter_cos[:, None], quarter_sin[:, None]
        on_cos = (weight * (cos_t * quarter_cos - sin_t * quarter_sin)).transpose(0, 2, 1)
        on_sin = (-weight * (sin_t * quarter_cos + cos_t * quarter_sin)).transpose(0, 2, 1)
    coefficients = np.matmul(cos_a, on_cos)                         # (P, C, M)
    coefficients += np.matmul(sin_a, on_sin)
    return coefficients.transpose(1, 2, 0)


def bessel_j(count, x, compiled=False):
    """
    Return the Bessel functions ``J_m(x)``, ``m = 0 .. count - 1``, shape (count, len(x)).

    Miller's backward recurrence ``J_(k-1) = (2 k / x) J_k - J_(k+1)`` from an order well
    above ``count`` and ``x``, normalised by ``J_0 + 2 sum J_2k = 1``; ``x > 0``. The
    values are rescaled to about 1 by powers of two (exactly) where they pass 1e100,
    checked every few orders: as many as the fastest growth, ``2 k / x`` an order, keeps
    below 1e250. ``compiled``: the same operations on each value compiled
    (:func:`~active_suspension.sim.batch_kernel.bessel_kernel`: the same numbers, without
    the recurrence's numpy passes).

    """
    x = np.asarray(x, dtype=float)
    start = count + int(math.sqrt(160.0 * count)) + int(np.max(x)) + 2
    start += start % 2
    growth = 2.0 * start / float(np.min(x)) + 2.0
    every = max(1, int(150.0 / math.log10(growth)))
    kernel = batch_kernel.bessel_kernel() if compiled else None
    if kernel is not None:
        result = np.zeros((count, x.size))
        kernel(np.ascontiguousarray(x), start, every, result)
        return result
    result = np.zeros((count, x.size))
    above = np.zeros(x.size)
    current = np.full(x.size, 1e-30)
    total = 2.0 * current
    filled = count
    for k in range(start, 0, -1):
        above, current = current, (2.0 * k / x) * current - above      # J_(k-1)
        if k - 1 < count:
            result[k - 1] = current
            filled = k - 1
        if k - 1 == 0:
            total += current
        elif (k - 1) % 2 == 0:
            total += 2.0 * current
        if k % every == 0 or k == 1:
            big = np.abs(current) > 1e100
            if big.any():
                scale = np.where(big, np.ldexp(1.0, -np.frexp(current)[1]), 1.0)
                current, above, total = current * scale, above * scale, total * scale
                result[filled:] *= scale
    return result / total
