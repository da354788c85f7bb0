# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Deterministic road profiles: road height as a function of travelled distance.

Every profile maps distance ``x`` [m] (a float or a numpy array of any shape) to the road
height ``z(x)`` [m] and to its slope ``dz/dx`` [m/m], element by element. The rate the wheel
sees is ``dz/dt = dz/dx * speed``. Plain numpy, no ROS.

Between its *breakpoints* a profile is smooth (analytic); :meth:`RoadProfile.breakpoints`
lists them with the jump of the height at each: the edges of a pulse or step (a jump), the
kinks of a trapezoid, of a tabulated road and where a sine, an ISO road or a haversine
starts (no jump; the slope or a higher derivative changes). The plant integrates the road
exactly between breakpoints and splits its steps at them
(:mod:`active_suspension.model.road_input`).

Profiles that start at ``start_distance`` are zero before it. Intervals are half-open,
``[start, end)``. Distances within :data:`EDGE_TOLERANCE` of an edge are treated as exactly on
it, so that a distance computed as ``10 m/s * 0.1 s = 1.0000000000000002`` meets an edge at
``1.0``.

"""

import numpy as np

#: Distance [m] within which a sample counts as exactly on an edge of a discontinuous profile.
EDGE_TOLERANCE = 1e-9


class RoadProfile:
    """
    Road height as a function of distance; the base class of every profile.

    Subclasses implement :meth:`sample`; :meth:`height` and :meth:`slope` return one part of
    it.

    """

    def sample(self, distance):
        """
        Return the road height and its slope at ``distance``.

        Parameters
        ----------
        distance : float or array_like
            Distance travelled along the road [m].

        Returns
        -------
        height : numpy.ndarray
            Road height [m], the shape of ``distance``.
        slope : numpy.ndarray
            Its derivative with respect to distance, ``dz/dx`` [m/m].

        """
        raise NotImplementedError

    def height(self, distance):
        """Road height [m] at ``distance`` [m]."""
        return self.sample(distance)[0]

    def sample_offsets(self, distance, offsets):
        """
        Return height and slope at ``distance[..., None] + offsets``.

        Parameters
        ----------
        distance : array_like
            Distances [m], any shape.
        offsets : array_like, shape (Q,)
            Offsets [m] from each distance.

        Returns
        -------
        height, slope : numpy.ndarray
            Shape ``distance.shape + (Q,)``.

        Notes
        -----
        The plant's polynomial hold evaluates the road a few times in each step with this;
        a profile may compute it faster than by :meth:`sample` (a sum of sinusoids, from
        its phases at ``distance``), to rounding.

        """
        return self.sample(_distance_array(distance)[..., None] + np.asarray(offsets, float))

    def breakpoints(self, low, high):
        """
        Return the breakpoints in ``[low, high]`` and the jump of the height at each.

        Returns
        -------
        positions : ndarray
            Sorted distances [m] where the profile is not smooth.
        jumps : ndarray
            ``z(x+) - z(x-)`` at each [m] (0 at a kink).

        Notes
        -----
        The default is a smooth profile: none. A profile type with edges or kinks lists them
        (a registered type that does not is integrated as if it were smooth).

        """
        return _points([], [], low, high)

    def slope(self, distance):
        """Slope ``dz/dx`` [m/m] of the road at ``distance`` [m]."""
        return self.sample(distance)[1]

    def __call__(self, distance):
        """Road height [m] at ``distance`` [m]; the same as :meth:`height`."""
        return self.height(distance)


def _points(positions, jumps, low, high):
    positions = np.asarray(positions, dtype=float)
    jumps = np.asarray(jumps, dtype=float)
    keep = (positions >= low - EDGE_TOLERANCE) & (positions <= high + EDGE_TOLERANCE)
    order = np.argsort(positions[keep], kind='stable')
    return positions[keep][order], jumps[keep][order]


def _distance_array(distance):
    return np.asarray(distance, dtype=float)


def _on_interval(distance, start, end=np.inf):
    """Mask of ``start <= distance < end``, with both edges snapped by EDGE_TOLERANCE."""
    return (distance >= start - EDGE_TOLERANCE) & (distance < end - EDGE_TOLERANCE)


class Flat(RoadProfile):
    """A flat road: height and slope zero everywhere."""

    def sample(self, distance):
        """Return zeros of the shape of ``distance``; see :meth:`RoadProfile.sample`."""
        distance = _distance_array(distance)
        return np.zeros_like(distance), np.zeros_like(distance)


class Pulse(RoadProfile):
    """
    The seed paper's rectangular bump.

    Parameters
    ----------
    amplitude : float
        Height of the bump [m] (negative for a rectangular dip).
    length : float
        Length of the bump along the road [m].
    start_distance : float
        Distance where the bump starts [m].

    Notes
    -----
    ``z(x) = amplitude`` for ``start <= x < start + length``, else 0. The slope is zero
    except at the two edges, where the derivative is a Dirac impulse; it is reported as zero
    there (the paper's road force is ``K z``, Eq. 2, which needs no rate). At 10 m/s sampled
    at 1 kHz a 1 m bump covers exactly 100 samples.

    """

    def __init__(self, amplitude, length, start_distance):
        self.amplitude = float(amplitude)
        self.length = float(length)
        self.start_distance = float(start_distance)

    def sample(self, distance):
        """Return height and slope; see :meth:`RoadProfile.sample`."""
        distance = _distance_array(distance)
        on = _on_interval(distance, self.start_distance, self.start_distance + self.length)
        return np.where(on, self.amplitude, 0.0), np.zeros_like(distance)

    def breakpoints(self, low, high):
        """Both edges: up by the amplitude, then down; see :meth:`RoadProfile.breakpoints`."""
        return _points([self.start_distance, self.start_distance + self.length],
                       [self.amplitude, -self.amplitude], low, high)


class Haversine(RoadProfile):
    """
    A (1 - cos) bump, smooth in height and slope at both ends.

    Parameters
    ----------
    amplitude : float
        Peak height [m]; negative for a dip (see :func:`pothole`).
    length : float
        Length of the bump along the road [m].
    start_distance : float
        Distance where the bump starts [m].

    Notes
    -----
    With ``xi = x - start`` on ``0 <= xi < length``::

        z(x)     = amplitude / 2 * (1 - cos(2 pi xi / length))
        dz/dx(x) = amplitude * pi / length * sin(2 pi xi / length)

    and zero elsewhere.

    """

    def __init__(self, amplitude, length, start_distance):
        self.amplitude = float(amplitude)
        self.length = float(length)
        self.start_distance = float(start_distance)

    def sample(self, distance):
        """Return height and slope; see :meth:`RoadProfile.sample`."""
        distance = _distance_array(distance)
        on = _on_interval(distance, self.start_distance, self.start_distance + self.length)
        angle = 2.0 * np.pi * (distance - self.start_distance) / self.length
        height = np.where(on, 0.5 * self.amplitude * (1.0 - np.cos(angle)), 0.0)
        slope = np.where(on, self.amplitude * np.pi / self.length * np.sin(angle), 0.0)
        return height, slope

    def breakpoints(self, low, high):
        """Its start and end (the curvature jumps); see :meth:`RoadProfile.breakpoints`."""
        return _points([self.start_distance, self.start_distance + self.length], [0.0, 0.0],
                       low, high)


def pothole(depth, length, start_distance):
    """
    Return a pothole: a haversine-shaped dip ``depth`` deep and ``length`` long.

    Parameters
    ----------
    depth : float
        Depth of the hole [m], positive downwards.
    length : float
        Length of the hole along the road [m].
    start_distance : float
        Distance where the hole starts [m].

    Returns
    -------
    Haversine
        ``z(x) = -depth / 2 * (1 - cos(2 pi (x - start) / length))`` on the hole.

    """
    return Haversine(-float(depth), length, start_distance)


class Trapezoid(RoadProfile):
    """
    A flat-topped speed hump (speed table): straight ramp up, plateau, straight ramp down.

    Parameters
    ----------
    height : float
        Height of the plateau [m].
    ramp_length : float
        Length of each ramp along the road [m] (> 0).
    plateau_length : float
        Length of the flat top [m] (0 gives a triangular hump).
    start_distance : float
        Distance where the up ramp starts [m].

    Notes
    -----
    The defaults of the road_profile node (75 mm high, 1.8 m ramps, 3.0 m plateau) are the
    widely quoted dimensions of the "22-foot speed table" of the Institute of Transportation
    Engineers, *Guidelines for the Design and Application of Speed Humps* (ITE, 2007), also
    described in the FHWA *Traffic Calming ePrimer* (module 3): 3 to 3.5 in (76-89 mm) high,
    6 ft (1.83 m) ramps and a 10 ft (3.05 m) plateau, rounded here to SI values. The UK
    *Highways (Road Humps) Regulations 1999* allow 25-100 mm high humps of this shape.

    The slope at a kink is the one of the segment that starts there (half-open segments).

    """

    def __init__(self, height, ramp_length, plateau_length, start_distance):
        self.plateau_height = float(height)
        self.ramp_length = float(ramp_length)
        self.plateau_length = float(plateau_length)
        self.start_distance = float(start_distance)

    def sample(self, distance):
        """Return height and slope; see :meth:`RoadProfile.sample`."""
        distance = _distance_array(distance)
        top_start = self.start_distance + self.ramp_length
        top_end = top_start + self.plateau_length
        end = top_end + self.ramp_length
        rising = _on_interval(distance, self.start_distance, top_start)
        top = _on_interval(distance, top_start, top_end)
        falling = _on_interval(distance, top_end, end)
        gradient = self.plateau_height / self.ramp_length
        height = np.select(
            [rising, top, falling],
            [gradient * (distance - self.start_distance), self.plateau_height,
             gradient * (end - distance)], 0.0)
        slope = np.select([rising, falling], [gradient, -gradient], 0.0)
        return height, slope

    def breakpoints(self, low, high):
        """Its four kinks; see :meth:`RoadProfile.breakpoints`."""
        start = self.start_distance
        top = start + self.ramp_length
        kinks = sorted({start, top, top + self.plateau_length,
                        top + self.plateau_length + self.ramp_length})
        return _points(kinks, np.zeros(len(kinks)), low, high)


class Step(RoadProfile):
    """
    A step of ``height`` at ``start_distance`` (a kerb, a change of pavement).

    Notes
    -----
    ``z(x) = height`` for ``x >= start``, else 0; the slope is zero (the impulse at the edge
    is not reported, as for :class:`Pulse`).

    """

    def __init__(self, height, start_distance):
        self.step_height = float(height)
        self.start_distance = float(start_distance)

    def sample(self, distance):
        """Return height and slope; see :meth:`RoadProfile.sample`."""
        distance = _distance_array(distance)
        on = _on_interval(distance, self.start_distance)
        return np.where(on, self.step_height, 0.0), np.zeros_like(distance)

    def breakpoints(self, low, high):
        """Its edge; see :meth:`RoadProfile.breakpoints`."""
        return _points([self.start_distance], [self.step_height], low, high)


class Sine(RoadProfile):
    """
    A sinusoidal road (washboard, long undulation) from ``start_distance`` on.

    Notes
    -----
    With ``xi = x - start >= 0``::

        z(x)     = amplitude * sin(2 pi xi / wavelength)
        dz/dx(x) = amplitude * 2 pi / wavelength * cos(2 pi xi / wavelength)

    and zero before the start (the height is continuous there). At speed ``v`` the wheel
    is excited at ``v / wavelength`` Hz.

    """

    def __init__(self, amplitude, wavelength, start_distance):
        self.amplitude = float(amplitude)
        self.wavelength = float(wavelength)
        self.start_distance = float(start_distance)

    def sample(self, distance):
        """Return height and slope; see :meth:`RoadProfile.sample`."""
        distance = _distance_array(distance)
        on = _on_interval(distance, self.start_distance)
        wavenumber = 2.0 * np.pi / self.wavelength
        angle = wavenumber * (distance - self.start_distance)
        height = np.where(on, self.amplitude * np.sin(angle), 0.0)
        slope = np.where(on, self.amplitude * wavenumber * np.cos(angle), 0.0)
        return height, slope

    def breakpoints(self, low, high):
        """Its start (the slope jumps); see :meth:`RoadProfile.breakpoints`."""
        return _points([self.start_distance], [0.0], low, high)


class Chirp(RoadProfile):
    """
    A swept sine: spatial frequency rising linearly over ``length`` metres.

    Parameters
    ----------
    amplitude : float
        Amplitude [m].
    start_frequency, end_frequency : float
        Spatial frequency at the start and at the end of the sweep [cycles/m]. At speed
        ``v`` the excitation sweeps from ``v * start_frequency`` to ``v * end_frequency`` Hz.
    length : float
        Length of the sweep [m].
    start_distance : float
        Distance where the sweep starts [m].

    Notes
    -----
    With ``xi = x - start`` on ``0 <= xi < length``, ``n0 = start_frequency``,
    ``n1 = end_frequency``::

        n(xi)    = n0 + (n1 - n0) xi / length                   [cycles/m]
        phi(xi)  = 2 pi (n0 xi + (n1 - n0) xi^2 / (2 length))   [rad]
        z(x)     = amplitude * sin(phi(xi))
        dz/dx(x) = amplitude * 2 pi n(xi) * cos(phi(xi))

    and zero elsewhere (the height jumps back to zero at the end unless ``phi(length)`` is a
    multiple of pi).

    """

    def __init__(self, amplitude, start_frequency, end_frequency, length, start_distance):
        self.amplitude = float(amplitude)
        self.start_frequency = float(start_frequency)
        self.end_frequency = float(end_frequency)
        self.length = float(length)
        self.start_distance = float(start_distance)

    def sample(self, distance):
        """Return height and slope; see :meth:`RoadProfile.sample`."""
        distance = _distance_array(distance)
        on = _on_interval(distance, self.start_distance, self.start_distance + self.length)
        xi = distance - self.start_distance
        sweep = (self.end_frequency - self.start_frequency) / self.length
        frequency = self.start_frequency + sweep * xi
        phase = 2.0 * np.pi * (self.start_frequency * xi + 0.5 * sweep * xi ** 2)
        height = np.where(on, self.amplitude * np.sin(phase), 0.0)
        slope = np.where(on, self.amplitude * 2.0 * np.pi * frequency * np.cos(phase), 0.0)
        return height, slope

    def breakpoints(self, low, high):
        """Its start, and its end where the height may jump back to zero."""
        n0, n1, length = self.start_frequency, self.end_frequency, self.length
        end_height = self.amplitude * np.sin(2.0 * np.pi * (n0 + 0.5 * (n1 - n0)) * length)
        return _points([self.start_distance, self.start_distance + length],
                       [0.0, -end_height], low, high)


class Tabulated(RoadProfile):
    """
    A measured profile: heights at given distances, linearly interpolated.

    Parameters
    ----------
    distances : array_like
        Distances of the points [m], strictly increasing, at least two.
    heights : array_like
        Road height at each point [m].

    Notes
    -----
    Between two points the height is linear and the slope is the segment's slope (at a
    point, the slope of the segment that starts there). Before the first point and after
    the last one the end heights are held and the slope is zero.

    """

    def __init__(self, distances, heights):
        self.distances = np.asarray(distances, dtype=float)
        self.heights = np.asarray(heights, dtype=float)
        if self.distances.ndim != 1 or self.distances.shape != self.heights.shape:
            raise ValueError('distances and heights must be 1-D arrays of the same length')
        if self.distances.size < 2:
            raise ValueError('a tabulated profile needs at least two points')
        if not np.all(np.diff(self.distances) > 0.0):
            raise ValueError('distances must be strictly increasing')
        self._segment_slopes = np.diff(self.heights) / np.diff(self.distances)

    def sample(self, distance):
        """Return height and slope; see :meth:`RoadProfile.sample`."""
        distance = _distance_array(distance)
        height = np.interp(distance, self.distances, self.heights)
        segment = np.searchsorted(self.distances, distance, side='right') - 1
        inside = (segment >= 0) & (segment < self._segment_slopes.size)
        slope = np.where(
            inside, self._segment_slopes[np.clip(segment, 0, self._segment_slopes.size - 1)],
            0.0)
        return height, slope

    def breakpoints(self, low, high):
        """Every point (a kink); see :meth:`RoadProfile.breakpoints`."""
        first = max(0, int(np.searchsorted(self.distances, low - EDGE_TOLERANCE)))
        last = int(np.searchsorted(self.distances, high + EDGE_TOLERANCE, side='right'))
        points = self.distances[first:last]
        return points.copy(), np.zeros(len(points))


class Composite(RoadProfile):
    """
    A road made of segments laid end to end.

    Parameters
    ----------
    segments : sequence of (float, RoadProfile)
        ``(start, profile)`` pairs with strictly increasing starts [m].

    Notes
    -----
    Segment ``i`` covers ``[start_i, start_{i+1})`` (the last one, the rest of the road) and
    is evaluated at its local distance ``x - start_i``: a segment's own ``start_distance``
    counts from the segment's start. Before the first start the road is flat. Heights are
    not blended at the joints: a segment that does not end at zero leaves a step.

    """

    def __init__(self, segments):
        self.segments = [(float(start), profile) for start, profile in segments]
        if not self.segments:
            raise ValueError('a composite profile needs at least one segment')
        starts = [start for start, _ in self.segments]
        if any(later <= earlier for earlier, later in zip(starts, starts[1:])):
            raise ValueError('segment starts must be strictly increasing')

    def sample(self, distance):
        """Return height and slope; see :meth:`RoadProfile.sample`."""
        distance = _distance_array(distance)
        height = np.zeros_like(distance)
        slope = np.zeros_like(distance)
        ends = [start for start, _ in self.segments[1:]] + [np.inf]
        for (start, profile), end in zip(self.segments, ends):
            on = _on_interval(distance, start, end)
            if np.any(on):
                segment_height, segment_slope = profile.sample(distance[on] - start)
                height[on] = segment_height
                slope[on] = segment_slope
        return height, slope

    def breakpoints(self, low, high):
        """
        Each segment's breakpoints inside it, and every joint with the height it leaves.

        The jump at a joint is the next segment's height at its start minus the left limit
        of the one before (its height at the joint less its own jump there).

        """
        positions, jumps = [], []
        ends = [start for start, _ in self.segments[1:]] + [np.inf]
        previous = None
        for (start, profile), end in zip(self.segments, ends):
            local_end = min(end, high + EDGE_TOLERANCE) - start
            inner, inner_jumps = profile.breakpoints(max(low - start, 0.0) - EDGE_TOLERANCE,
                                                     local_end)
            inside = (inner > EDGE_TOLERANCE) & (inner < end - start - EDGE_TOLERANCE)
            positions += list(inner[inside] + start)
            jumps += list(inner_jumps[inside])
            before = 0.0
            if previous is not None:
                before = _left_limit(*previous, start)
            positions.append(start)
            jumps.append(float(profile.height(0.0)) - before)
            previous = (start, profile)
        return _points(positions, jumps, low, high)


def _left_limit(start, profile, position):
    """Height of segment ``profile`` (starting at ``start``) just before ``position``."""
    local = position - start
    height = float(profile.height(local))
    points, jumps = profile.breakpoints(local - EDGE_TOLERANCE, local + EDGE_TOLERANCE)
    return height - float(np.sum(jumps))
