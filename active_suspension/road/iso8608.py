# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Random roads of ISO 8608 classes A to H, as sums of sinusoids with random phases.

ISO 8608:2016 (Mechanical vibration, road surface profiles, reporting of measured data)
classifies roads by their displacement power spectral density (one-sided, in spatial
frequency ``n`` [cycles/m])::

    Gd(n) = Gd(n0) * (n / n0) ** -w,    n0 = 0.1 cycles/m,  w = 2

where ``Gd(n0)`` [m^3] is the class's geometric mean (class A: 16e-6 m^3, each next class
four times more). A class spans a factor two either side of its mean: class A is below
32e-6, B between 32e-6 and 128e-6, and so on. Plain numpy, no ROS.

"""

import math

from active_suspension.road.profiles import _distance_array, _on_interval, _points, RoadProfile
import numpy as np

#: Reference spatial frequency n0 of ISO 8608 [cycles/m].
REFERENCE_FREQUENCY = 0.1

#: Geometric mean of Gd(n0) of each ISO 8608 class [m^3].
CLASS_MEAN_PSD = {
    'A': 16e-6, 'B': 64e-6, 'C': 256e-6, 'D': 1024e-6,
    'E': 4096e-6, 'F': 16384e-6, 'G': 65536e-6, 'H': 262144e-6,
}

#: The class letters, best road first.
ROAD_CLASSES = tuple(CLASS_MEAN_PSD)

# Largest number of (sample, sinusoid) pairs evaluated at once, to bound the memory.
_CHUNK_ELEMENTS = 1 << 21

#: Largest phase advance [rad] of the fastest sinusoid between two anchors of the Taylor
#: expansion (:meth:`Iso8608Road.sample_offsets`).
ANCHOR_PHASE = 8.0

#: Fine anchors per coarse anchor (:func:`_anchor_coefficients`).
FINE_ANCHORS = 6

#: Coarse anchors per block of :func:`anchor_phases`: the angle of a block's first anchor is
#: evaluated, the others by angle addition.
BLOCK_ANCHORS = 32

#: Largest angle [rad] of the fastest sinusoid up to which :meth:`Iso8608Road.sample_offsets`
#: expands about anchors. The direct evaluation rounds ``2 pi n x + phi`` to about
#: ``1e-16 |angle|``, so two correct evaluations differ by that much per sinusoid, growing
#: with the distance; 1.25e4 rad is 700 m at 2.83 cycles/m (about 5e-13 of the peak).
MAX_ANGLE = 1.25e4


def class_psd(road_class, spatial_frequency):
    """
    Return the displacement PSD of a class's geometric mean, ``Gd(n)``.

    Parameters
    ----------
    road_class : str
        ``'A'`` to ``'H'``.
    spatial_frequency : float or array_like
        Spatial frequency ``n`` [cycles/m], positive.

    Returns
    -------
    numpy.ndarray
        ``Gd(n0) (n / n0)^-2`` [m^3], one-sided.

    """
    frequency = np.asarray(spatial_frequency, dtype=float)
    return CLASS_MEAN_PSD[road_class] * (frequency / REFERENCE_FREQUENCY) ** -2


def class_bounds(road_class):
    """
    Return the lower and upper bound of ``Gd(n0)`` of a class [m^3].

    The bounds are half and twice the class's geometric mean (for class A, the lower bound
    is the one the factor-two rule gives, 8e-6; ISO 8608 leaves class A open below).

    """
    mean = CLASS_MEAN_PSD[road_class]
    return mean / 2.0, mean * 2.0


class Iso8608Road(RoadProfile):
    """
    A random road of an ISO 8608 class, reproducible from its seed.

    Parameters
    ----------
    road_class : str
        ISO 8608 class, ``'A'`` (very good) to ``'H'`` (very poor).
    seed : int
        Seed of the random phases and frequencies; the same seed gives the same road, bit
        for bit.
    min_frequency, max_frequency : float
        Band of spatial frequencies [cycles/m] the road contains (ISO 8608's valid band
        is 0.011 to 2.83 cycles/m, wavelengths 90 m to 0.35 m).
    frequency_count : int
        Number of sinusoids; the frequency resolution is
        ``dn = (max_frequency - min_frequency) / frequency_count``.
    start_distance : float
        Distance where the random road starts [m]; flat before it.

    Notes
    -----
    The band is cut into ``N = frequency_count`` bins of width ``dn``; sinusoid ``i`` has a
    frequency ``n_i`` drawn uniformly inside bin ``i`` (so the road does not repeat every
    ``1 / dn`` metres, as it would with equally spaced frequencies), a phase ``phi_i``
    uniform in ``[0, 2 pi)``, and the amplitude that gives the bin its share of the PSD::

        a_i = sqrt(2 Gd(n_i) dn)

        r(xi)    = sum_i a_i cos(2 pi n_i xi + phi_i)
        z(x)     = r(x - start) - r(0)                  for x >= start, else 0
        dz/dx(x) = -sum_i a_i 2 pi n_i sin(2 pi n_i (x - start) + phi_i)

    A sinusoid of amplitude ``a`` has variance ``a^2 / 2 = Gd(n_i) dn``, so the one-sided
    PSD of ``r`` averaged over a bin is ``Gd``. Subtracting ``r(0)`` makes the road start at
    zero height under a car standing at ``start``; it changes only the mean.

    """

    def __init__(self, road_class='C', seed=0, min_frequency=0.011, max_frequency=2.83,
                 frequency_count=2000, start_distance=0.0):
        if road_class not in CLASS_MEAN_PSD:
            raise ValueError(f'unknown ISO 8608 class {road_class!r} '
                             f'(known: {", ".join(ROAD_CLASSES)})')
        if not 0.0 < min_frequency < max_frequency:
            raise ValueError('need 0 < min_frequency < max_frequency')
        if frequency_count < 1:
            raise ValueError('frequency_count must be at least 1')
        self.road_class = road_class
        self.seed = int(seed)
        self.min_frequency = float(min_frequency)
        self.max_frequency = float(max_frequency)
        self.frequency_count = int(frequency_count)
        self.start_distance = float(start_distance)
        generator = np.random.default_rng(self.seed)
        self.frequency_step = (self.max_frequency - self.min_frequency) / self.frequency_count
        offsets = generator.uniform(0.0, 1.0, self.frequency_count)
        #: Spatial frequency of each sinusoid [cycles/m].
        self.frequencies = self.min_frequency + (
            np.arange(self.frequency_count) + offsets) * self.frequency_step
        #: Phase of each sinusoid [rad].
        self.phases = generator.uniform(0.0, 2.0 * np.pi, self.frequency_count)
        #: Amplitude of each sinusoid [m].
        self.amplitudes = np.sqrt(
            2.0 * class_psd(road_class, self.frequencies) * self.frequency_step)
        self._wavenumbers = 2.0 * np.pi * self.frequencies
        self._slope_amplitudes = self.amplitudes * self._wavenumbers
        self._height_at_start = float(np.sum(self.amplitudes * np.cos(self.phases)))

    def sample(self, distance):
        """Return height and slope; see :meth:`RoadProfile.sample`."""
        return self._evaluate(distance, with_slope=True)

    def breakpoints(self, low, high):
        """Its start (the slope jumps from zero); see :meth:`RoadProfile.breakpoints`."""
        return _points([self.start_distance], [0.0], low, high)

    def sample_offsets(self, distance, offsets):
        """
        Return height and slope at ``distance[..., None] + offsets``, by Taylor expansion.

        With ``xi = x - start`` on an anchor grid ``xi = (b + s) D``, ``0 <= s < 1``, and
        ``theta_i = 2 pi n_i D``::

            r(xi) = sum_i a_i cos(A_bi + theta_i s)
                  = sum_m s^m sum_i a_i theta_i^m / m! cos(A_bi + m pi / 2)

        so the coefficients of every anchor are one matrix product of a few anchors'
        ``[cos A, sin A]`` with a fixed matrix, and each point is a polynomial in ``s`` (its
        derivative gives the slope): some ten times faster than :meth:`sample`, equal to
        it to the rounding of the angles (1e-16 of ``|angle|`` per sinusoid, 1e-13 of the
        peak over 600 m). ``D`` is a power of two with ``theta_i <= ANCHOR_PHASE``; the
        order makes the remainder below 1e-17 of the amplitudes. A point depends only on
        its own distance. Beyond :data:`MAX_ANGLE` of the fastest sinusoid it evaluates
        the sinusoids directly. A shifted point before :attr:`start_distance` is flat.

        """
        distance = _distance_array(distance)
        shift = np.asarray(offsets, dtype=float).ravel()
        flat = distance.ravel()
        height = np.zeros((flat.size, shift.size))
        slope = np.zeros((flat.size, shift.size))
        local_reach = np.max(np.abs(flat - self.start_distance)) + np.max(np.abs(shift)) \
            if flat.size else 0.0
        if float(np.max(self._wavenumbers)) * local_reach > MAX_ANGLE:
            heights, slopes = self.sample(flat[:, None] + shift)
            return heights.reshape(distance.shape + shift.shape), \
                slopes.reshape(distance.shape + shift.shape)
        on = _on_interval(flat[:, None] + shift, self.start_distance)
        rows = np.flatnonzero(np.any(on, axis=1))
        if rows.size:
            local = flat[rows] - self.start_distance
            w = self._wavenumbers
            spacing = 2.0 ** math.floor(math.log2(ANCHOR_PHASE / float(np.max(w))))
            reach = 1.0 + float(np.max(np.abs(shift))) / spacing
            order = _taylor_order(ANCHOR_PHASE * reach)
            anchor = np.floor(local / spacing)
            s = ((local - anchor * spacing)[:, None] + shift) / spacing
            first = int(anchor.min())
            index = anchor.astype(np.int64) - first
            coefficients = _anchor_coefficients(self, first, int(index.max()) + 1, spacing,
                                                order)
            coefficients = coefficients[index][:, None, :]
            value = np.broadcast_to(coefficients[..., order - 1], s.shape).copy()
            derivative = np.zeros_like(value)
            for k in range(order - 2, -1, -1):
                derivative = derivative * s + value
                value = value * s + coefficients[..., k]
            height[rows] = value - self._height_at_start
            slope[rows] = derivative / spacing
            height[~on] = 0.0
            slope[~on] = 0.0
        return height.reshape(distance.shape + shift.shape), \
            slope.reshape(distance.shape + shift.shape)

    def height(self, distance):
        """Road height [m] at ``distance`` [m] (without computing the slope)."""
        return self._evaluate(distance, with_slope=False)[0]

    def _evaluate(self, distance, with_slope):
        # Every sample is summed on its own (a row reduction, not a matrix product), so the
        # height at a distance does not depend on which other distances come with it: a
        # node sampling two axles and an offline run sampling a whole trajectory agree to
        # the last bit.
        distance = _distance_array(distance)
        flat = distance.ravel()
        height = np.zeros_like(flat)
        slope = np.zeros_like(flat)
        on = np.flatnonzero(_on_interval(flat, self.start_distance))
        chunk = max(1, _CHUNK_ELEMENTS // self.frequency_count)
        for first in range(0, on.size, chunk):
            index = on[first:first + chunk]
            local = flat[index] - self.start_distance
            angle = np.multiply.outer(local, self._wavenumbers)
            angle += self.phases
            terms = np.cos(angle)
            terms *= self.amplitudes
            height[index] = terms.sum(axis=1) - self._height_at_start
            if with_slope:
                terms = np.sin(angle, out=angle)
                terms *= self._slope_amplitudes
                slope[index] = -terms.sum(axis=1)
        return height.reshape(distance.shape), slope.reshape(distance.shape)


def _taylor_order(phase, tolerance=1e-17):
    """Return the order M with ``phase^M / M! < tolerance`` (height and slope remainders)."""
    order, term = 0, 1.0
    while term * max(phase, 1.0) >= tolerance:
        order += 1
        term *= phase / order
    return order + 1


def _anchor_coefficients(profile, first, count, spacing, order):
    """
    Return the Taylor coefficients of the anchors ``b = first, first + 1, ...``.

    Row ``b - first`` holds ``sum_i a_i theta_i^m / m! cos(A_bi + m pi / 2)``,
    ``m = 0 .. order - 1``, with ``A_bi = 2 pi n_i b D + phi_i``; at least ``count`` rows.
    Anchor ``c F + f`` is coarse anchor ``c`` turned by ``f D``: the turn and the quarter
    turns go into one matrix, so every coefficient is one matrix product of the coarse
    anchors' ``cos A`` and ``sin A`` (:func:`anchor_phases`) with it.

    """
    w = profile._wavenumbers
    fine = FINE_ANCHORS
    coarse_count = -(-count // fine)
    coarse_cos, coarse_sin = anchor_phases(w, profile.phases, first, coarse_count, spacing)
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
    coefficients = coarse_cos @ on_cos.reshape(len(w), fine * order)
    coefficients += coarse_sin @ on_sin.reshape(len(w), fine * order)
    return coefficients.reshape(coarse_count * fine, order)


def anchor_phases(wavenumbers, phases, first, count, spacing):
    """
    Return ``cos A`` and ``sin A`` of the coarse anchors ``c = first + k F``, ``k < count``.

    ``A_ci = w_i c D + phi_i`` (``F`` :data:`FINE_ANCHORS`, ``D`` ``spacing``), each of
    shape ``wavenumbers.shape[:-1] + (count, N)`` for ``wavenumbers`` and ``phases`` of
    shape ``(..., N)``. The anchors go in blocks of :data:`BLOCK_ANCHORS`: the angle of a
    block's first anchor ``h`` is evaluated as ``w_i h D + phi_i``, the turns
    ``e^(i l theta_i)``, ``theta_i = w_i F D``, ``l < BLOCK_ANCHORS``, by multiplying by
    ``e^(i theta_i)`` ``l`` times, and the others by angle addition,
    ``cos(A_h + T) = cos A_h cos T - sin A_h sin T`` and ``sin(A_h + T) = sin A_h cos T
    + cos A_h sin T``: ``2 N (count / BLOCK_ANCHORS + 1)`` sines and cosines evaluated, not
    ``2 N count``. Its error against ``cos`` and ``sin`` of the angle evaluated directly:
    a few units of the last place per turn (under 1e-14), below the rounding of the angle
    itself (about ``1e-16 |A|``, both ways; test_road_iso8608.py).

    """
    cos_h, sin_h, cos_t, sin_t = anchor_turns(wavenumbers, phases, first, count, spacing)
    lead, size = cos_h.shape[:-2], cos_h.shape[-1]
    blocks = cos_h.shape[-2]
    cos_h, sin_h = cos_h[..., :, None, :], sin_h[..., :, None, :]
    cos_t, sin_t = cos_t[..., None, :, :], sin_t[..., None, :, :]
    shape = lead + (blocks, BLOCK_ANCHORS, size)
    cos_a, sin_a, other = np.empty(shape), np.empty(shape), np.empty(shape)
    np.multiply(cos_h, cos_t, out=cos_a)
    cos_a -= np.multiply(sin_h, sin_t, out=other)
    np.multiply(sin_h, cos_t, out=sin_a)
    sin_a += np.multiply(cos_h, sin_t, out=other)
    shape = lead + (blocks * BLOCK_ANCHORS, size)
    return cos_a.reshape(shape)[..., :count, :], sin_a.reshape(shape)[..., :count, :]


def anchor_turns(wavenumbers, phases, first, count, spacing, turned=None):
    """
    Return :func:`anchor_phases`' parts: its blocks' first angles and the turns in a block.

    ``cos_h``, ``sin_h`` (..., blocks, N) of each block's first anchor's angle, evaluated;
    ``cos_t``, ``sin_t`` (..., BLOCK_ANCHORS, N) of the turns ``l theta_i`` by repeated
    multiplication. Anchor ``h + l`` is ``cos_h cos_t - sin_h sin_t`` and
    ``sin_h cos_t + cos_h sin_t``. ``turned(cos_step, sin_step, cos_t, sin_t)``, where
    given, makes the turns after the first with this function's operations (the batch's
    compiled form: the same numbers), for ``wavenumbers`` of shape (P, N).

    """
    w = np.asarray(wavenumbers, dtype=float)
    lead, size = w.shape[:-1], w.shape[-1]
    blocks = -(-count // BLOCK_ANCHORS)
    heads = (first + np.arange(blocks) * (BLOCK_ANCHORS * FINE_ANCHORS)) * spacing
    angle = w[..., None, :] * heads[:, None]
    angle += np.asarray(phases, dtype=float)[..., None, :]
    cos_h, sin_h = np.cos(angle), np.sin(angle)
    step = w * (FINE_ANCHORS * spacing)
    cos_step, sin_step = np.cos(step), np.sin(step)
    cos_t, sin_t = np.empty(lead + (BLOCK_ANCHORS, size)), np.empty(lead + (BLOCK_ANCHORS, size))
    cos_t[..., 0, :], sin_t[..., 0, :] = 1.0, 0.0
    if turned is not None:
        turned(cos_step, sin_step, cos_t, sin_t)
        return cos_h, sin_h, cos_t, sin_t
    for turn in range(1, BLOCK_ANCHORS):
        before_cos, before_sin = cos_t[..., turn - 1, :], sin_t[..., turn - 1, :]
        cos_t[..., turn, :] = before_cos * cos_step - before_sin * sin_step
        sin_t[..., turn, :] = before_sin * cos_step + before_cos * sin_step
    return cos_h, sin_h, cos_t, sin_t
