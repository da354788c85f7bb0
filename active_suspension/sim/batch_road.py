# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""The roads of a batch: ISO 8608 roads evaluated fast, every other road as plant_road does."""

import math

from active_suspension.model.road_input import road_input
from active_suspension.road import profile_from_params
from active_suspension.road.iso8608 import Iso8608Road
from active_suspension.road.profiles import _on_interval, RoadProfile
from active_suspension.sim.offline import plant_road
import numpy as np

#: Largest phase advance [rad] of the fastest sinusoid between two anchors of the Taylor
#: expansion (:func:`iso8608_sample`).
ANCHOR_PHASE = 8.0

#: Largest angle [rad] of a sinusoid at which the fast evaluation is used. The reference
#: rounds ``2 pi n x + phi`` to about ``1e-16 |angle|``, so two correct evaluations of a
#: road differ by that much per sinusoid, growing with the distance: over 200 m of the
#: sedan's road (up to 2.83 cycles/m) the rates differ by 1e-13 of their peak, over 600 m
#: by 4e-13. 1.25e4 rad is 700 m at 2.83 cycles/m (about 5e-13); longer roads take
#: :func:`~active_suspension.sim.offline.plant_road`.
MAX_ANGLE = 1.25e4

#: Steps of a point's road that :func:`batch_road` checks against ``plant_road`` first.
CHECK_STEPS = 32


def _taylor_order(phase, tolerance=1e-17):
    """Return the order M with ``phase^M / M! < tolerance`` (height and slope remainders)."""
    order, term = 0, 1.0
    while term * max(phase, 1.0) >= tolerance:
        order += 1
        term *= phase / order
    return order + 1


def iso8608_sample(profile: Iso8608Road, distance, offsets=None):
    """
    Return ``profile.sample(distance)``, evaluated by Taylor expansion about anchors.

    Parameters
    ----------
    profile : Iso8608Road
        The road.
    distance : array_like
        Distances [m], any shape.
    offsets : array_like, optional
        Shifts [m]: the result is at ``distance[..., None] + offsets``, as
        ``profile.sample_offsets`` gives it (the phases at ``distance`` turned by each
        offset; a shifted point before the start is flat).

    Returns
    -------
    height, slope : ndarray
        As :meth:`Iso8608Road.sample` returns them, to about 1e-16 of ``|angle|`` per
        sinusoid (the reference's own rounding; see :data:`MAX_ANGLE`).

    Notes
    -----
    With ``xi = x - start`` on an anchor grid ``xi = (b + s) D``, ``0 <= s < 1``, and
    ``theta_i = 2 pi n_i D``::

        r(xi) = sum_i a_i cos(A_bi + theta_i s)
              = sum_m s^m sum_i a_i theta_i^m / m! cos(A_bi + m pi / 2)

    so the coefficients of every anchor are one matrix product of the coarse anchors'
    ``[cos A, sin A]`` with a fixed matrix, and each sample is a polynomial in ``s`` (its
    derivative gives the slope). ``D`` is a power of two (anchors and the differences
    ``xi - b D`` are exact) with ``theta_i <= ANCHOR_PHASE``; the order makes the
    remainder below 1e-17 of the amplitudes. A sample depends only on its own distance.

    """
    distance = np.asarray(distance, dtype=float)
    shift = np.zeros(1) if offsets is None else np.asarray(offsets, dtype=float).ravel()
    flat = distance.ravel()
    height = np.zeros((flat.size, shift.size))
    slope = np.zeros((flat.size, shift.size))
    on = _on_interval(flat[:, None] + shift, profile.start_distance)
    rows = np.flatnonzero(np.any(on, axis=1))
    if rows.size:
        local = flat[rows] - profile.start_distance
        w = profile._wavenumbers
        spacing = 2.0 ** math.floor(math.log2(ANCHOR_PHASE / float(np.max(w))))
        reach = 1.0 + float(np.max(np.abs(shift))) / spacing
        order = _taylor_order(ANCHOR_PHASE * reach)
        anchor = np.floor(local / spacing)
        s = ((local - anchor * spacing)[:, None] + shift) / spacing
        first = int(anchor.min())
        index = anchor.astype(np.int64) - first
        coefficients = _anchor_coefficients(profile, first, int(index.max()) + 1, spacing,
                                            order)
        coefficients = coefficients[index][:, None, :]
        value = np.broadcast_to(coefficients[..., order - 1], s.shape).copy()
        derivative = np.zeros_like(value)
        for k in range(order - 2, -1, -1):
            derivative = derivative * s + value
            value = value * s + coefficients[..., k]
        height[rows] = value - profile._height_at_start
        slope[rows] = derivative / spacing
        height[~on] = 0.0
        slope[~on] = 0.0
    if offsets is None:
        return height.reshape(distance.shape), slope.reshape(distance.shape)
    shape = distance.shape + np.shape(offsets)
    return height.reshape(shape), slope.reshape(shape)


class FastIso8608Road(RoadProfile):
    """An :class:`Iso8608Road` sampled by :func:`iso8608_sample` (the same road, faster)."""

    def __init__(self, profile: Iso8608Road):
        self.profile = profile

    def sample(self, distance):
        """Return height and slope; see :meth:`RoadProfile.sample`."""
        return iso8608_sample(self.profile, distance)

    def sample_offsets(self, distance, offsets):
        """Return height and slope at ``distance[..., None] + offsets`` (as the profile)."""
        return iso8608_sample(self.profile, distance, offsets)

    def breakpoints(self, low, high):
        """Return the profile's own breakpoints."""
        return self.profile.breakpoints(low, high)


#: Fine anchors per coarse anchor in :func:`_anchor_coefficients`.
FINE_ANCHORS = 6


def _anchor_coefficients(profile, first, count, spacing, order):
    """
    Return the Taylor coefficients of the anchors ``b = first, first + 1, ...``.

    Row ``b - first`` holds ``sum_i a_i theta_i^m / m! cos(A_bi + m pi / 2)``,
    ``m = 0 .. order - 1``, with ``A_bi = 2 pi n_i b D + phi_i``; at least ``count`` rows.
    Anchor ``c F + f`` is coarse anchor ``c`` turned by ``f D``: the turn and the quarter
    turns go into one matrix, so every coefficient is one matrix product of the coarse
    anchors' ``[cos A, sin A]`` with it.

    """
    w, phases = profile._wavenumbers, profile.phases
    fine = FINE_ANCHORS
    coarse = first + np.arange(-(-count // fine)) * fine
    angle = np.multiply.outer(coarse * spacing, w)
    angle += phases
    coarse_phases = np.hstack([np.cos(angle), np.sin(angle)])
    m = np.arange(order)
    factorial = np.cumprod(np.concatenate([[1.0], np.arange(1, order)]))
    taylor = profile.amplitudes[:, None] * (w * spacing)[:, None] ** m / factorial   # (N, M)
    turn = np.multiply.outer(w, np.arange(fine) * spacing)                          # (N, F)
    cos_t, sin_t = np.cos(turn)[:, :, None], np.sin(turn)[:, :, None]
    quarter_cos = np.array([1.0, 0.0, -1.0, 0.0])[m % 4]
    quarter_sin = np.array([0.0, 1.0, 0.0, -1.0])[m % 4]
    # cos(A + t + m pi/2) = cos A cos(t + m pi/2) - sin A sin(t + m pi/2)
    taylor = taylor[:, None, :]
    on_cos = taylor * (cos_t * quarter_cos - sin_t * quarter_sin)
    on_sin = -taylor * (sin_t * quarter_cos + cos_t * quarter_sin)
    matrix = np.concatenate([on_cos, on_sin]).reshape(2 * len(w), fine * order)
    return (coarse_phases @ matrix).reshape(len(coarse) * fine, order)


def fast_road_applies(road_params, duration):
    """Whether :func:`batch_road` evaluates this road fast (an ISO 8608 road, not too long)."""
    profile = profile_from_params(road_params)
    if type(profile) is not Iso8608Road:
        return False
    reach = abs(road_params['initial_distance']) + abs(road_params['speed']) * duration + \
        road_params['wheelbase'] + abs(profile.start_distance)
    return float(np.max(profile._wavenumbers)) * reach <= MAX_ANGLE


def batch_road(plant, road_params, duration, check=True):
    """
    Return ``plant_road(plant, road_params, duration)``, fast for ISO 8608 roads.

    An ISO 8608 road within :data:`MAX_ANGLE` is sampled by :func:`iso8608_sample` and held
    over each step as ``plant_road`` does, once its first :data:`CHECK_STEPS` steps were
    found the same as ``plant_road``'s over the same steps (:func:`_same_road`; ``check``
    False skips it, for a road like one already checked); any other road, or one that
    fails the check, is ``plant_road``'s own.

    """
    if not fast_road_applies(road_params, duration):
        return plant_road(plant, road_params, duration)
    span = (CHECK_STEPS - 1) * plant.dt
    if check and span < duration and not _same_road(plant_road(plant, road_params, span),
                                                    _fast_road(plant, road_params, span)):
        return plant_road(plant, road_params, duration)
    return _fast_road(plant, road_params, duration)


def _fast_road(plant, road_params, duration):
    """``plant_road`` with the ISO 8608 profile sampled by :class:`FastIso8608Road`."""
    profile = FastIso8608Road(profile_from_params(road_params))
    return road_input(plant, profile, road_params['speed'], road_params['wheelbase'],
                      road_params['initial_distance'], duration)


def _same_road(reference, candidate, rtol=1e-9, floor=1e-20):
    """
    Whether two roads are the same road held the same way over their steps.

    Every array of the :class:`RoadInput` to ``rtol`` of its column's largest value (plus
    ``floor``, in SI units: nothing physical): a road held another way over its steps
    differs by far more (about the change of the road over a step, 1e-2 and more), two
    evaluations of one road by far less (1e-13 of the scale, 1e-11 for the hold's
    higher coefficients, whose fit amplifies rounding); the steps split at breakpoints
    must be the same.

    """
    if reference.t.shape != candidate.t.shape or np.any(reference.t != candidate.t):
        return False
    for name in ('height', 'rate', 'forcing', 'coefficients', 'end_jumps'):
        a, b = getattr(reference, name, None), getattr(candidate, name, None)
        if a is None and b is None:
            continue
        if a is None or b is None or np.shape(a) != np.shape(b):
            return False
        scale = np.max(np.abs(a), axis=0) if len(a) else 0.0
        if not np.all(np.abs(a - b) <= rtol * scale + floor):
            return False
    return sorted(getattr(reference, 'pieces', {})) == sorted(getattr(candidate, 'pieces', {}))
