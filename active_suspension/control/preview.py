# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The road ahead as a perception pipeline sees it, for the preview law: checks and a buffer.

A preview is the road height ``z`` [m] at distances ``x`` [m] ahead of the mass centre (x
forward, the front axle at ``+a_front``, the rear at ``-a_rear``), seen at the capture time
``stamp`` [ns] (``road/preview``, sensor_msgs/PointCloud2; the conversion is
``active_suspension/nodes/cloud.py``). :func:`check_points` holds a preview's points to the
reader checks of the agreed format; :class:`PreviewBuffer` keeps the newest usable preview
and answers the law the road height and rate a wheel will meet at a given time, or None
(missing, too old: the law falls back to wheelbase preview, counted). Plain numpy.

"""

import numpy as np

#: Why a preview is dropped (the keys of the per-reason counts on /diagnostics): the
#: message's layout (fields, sizes, byte order), a point not finite, fewer than two
#: points, x not strictly increasing, a frame that is not the vehicle's, a stamp too old
#: (older than the age limit, or older than the preview in use).
PREVIEW_DROP_REASONS = ('layout', 'non-finite', 'size', 'order', 'frame', 'stamp')


class PreviewError(ValueError):
    """
    A preview that cannot be used.

    Parameters
    ----------
    text : str
        What is wrong.
    reason : str
        One of :data:`PREVIEW_DROP_REASONS`.

    """

    def __init__(self, text, reason):
        if reason not in PREVIEW_DROP_REASONS:
            raise ValueError(f'preview drop reason {reason!r}: not one of '
                             f'{", ".join(PREVIEW_DROP_REASONS)}')
        super().__init__(text)
        self.reason = reason


def check_points(x, z):
    """
    Return a preview's points as float arrays, or raise naming what is wrong.

    Parameters
    ----------
    x, z : array_like
        Distances ahead of the mass centre [m] and road heights [m], one per point.

    Raises
    ------
    PreviewError
        ``'size'``: not two 1-D arrays of one length, or fewer than two points;
        ``'non-finite'``: a value not finite; ``'order'``: x not strictly increasing.

    """
    x = np.asarray(x, dtype=float)
    z = np.asarray(z, dtype=float)
    if x.ndim != 1 or x.shape != z.shape:
        raise PreviewError(f'preview: x {x.shape} and z {z.shape} are not one list of '
                           'points', 'size')
    if len(x) < 2:
        raise PreviewError(f'preview: {len(x)} points, at least 2 needed', 'size')
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(z))):
        bad = int(np.count_nonzero(~(np.isfinite(x) & np.isfinite(z))))
        raise PreviewError(f'preview: {bad} of {len(x)} points not finite', 'non-finite')
    steps = np.diff(x)
    if not np.all(steps > 0.0):
        k = int(np.argmax(steps <= 0.0))
        raise PreviewError(f'preview: x not strictly increasing (point {k + 1}: '
                           f'{x[k + 1]:g} m after {x[k]:g} m)', 'order')
    return x, z


class PreviewBuffer:
    """
    The previews a controller has: the newest ones kept, bad and old ones dropped and counted.

    Parameters
    ----------
    latency_ns : int
        A preview stamped ``s`` is used from ``now >= s + latency_ns`` on: in lockstep (and
        offline) the sensor's latency, so that a preview that came early (the road_profile
        node's look-ahead) is used at the step it would have arrived at; in realtime 0
        (what has arrived is there).
    max_age_ns : int
        A preview older than this (``now - stamp``) is not used: when the newest usable one
        is older, the law falls back to wheelbase preview; realtime, one that arrives older
        is dropped (``'stamp'``).
    keep_ns : int
        Previews older than this at a query are forgotten (the rear reads previews that
        long ago, when what it meets was still ahead of the sensor).
    capacity : int
        At most this many previews are kept (the oldest forgotten first): a flood of
        stamps cannot grow the buffer.

    Attributes
    ----------
    dropped : dict
        Previews dropped, by reason (:data:`PREVIEW_DROP_REASONS`).
    received, repeated : int
        Previews taken; previews received again with a stamp already kept (a resend).
    newest_seen : int or None
        The newest stamp [ns] of a preview received, taken or dropped for its content (the
        lockstep gate waits for it).

    """

    def __init__(self, latency_ns, max_age_ns, keep_ns, capacity=4096):
        self.latency_ns, self.max_age_ns = int(latency_ns), int(max_age_ns)
        self.keep_ns, self.capacity = max(int(keep_ns), int(max_age_ns)), int(capacity)
        self._stamps, self._previews = [], []
        self.dropped = dict.fromkeys(PREVIEW_DROP_REASONS, 0)
        self.received = 0
        self.repeated = 0
        self.newest_seen = None

    def _seen(self, stamp):
        if stamp is not None and (self.newest_seen is None or stamp > self.newest_seen):
            self.newest_seen = stamp

    def drop(self, error, stamp=None):
        """Count a preview refused elsewhere (the message reader's ``PreviewError``)."""
        self.dropped[error.reason] += 1
        self._seen(stamp)

    def add(self, stamp, x, z, now_ns=None):
        """
        Take a preview captured at ``stamp`` [ns]; ``now_ns``: the clock, realtime only.

        Returns
        -------
        bool
            False for a repeat of a kept stamp (counted in :attr:`repeated`).

        Raises
        ------
        PreviewError
            Counted in :attr:`dropped`: the points (:func:`check_points`), or ``'stamp'``: a
            stamp before the newest kept one (out of order), or older than ``max_age`` at
            ``now_ns``.

        """
        stamp = int(stamp)
        try:
            x, z = check_points(x, z)
            if stamp in self._stamps:
                self.repeated += 1
                return False
            if self._stamps and stamp < self._stamps[-1]:
                raise PreviewError(f'preview: stamp {stamp * 1e-9:.6f} s is before the '
                                   f'newest one, {self._stamps[-1] * 1e-9:.6f} s', 'stamp')
            if now_ns is not None and now_ns - stamp > self.max_age_ns:
                raise PreviewError(f'preview: {(now_ns - stamp) * 1e-9:.6f} s old on '
                                   f'arrival, more than {self.max_age_ns * 1e-9:g} s',
                                   'stamp')
        except PreviewError as error:
            self.drop(error, stamp)
            raise
        self._seen(stamp)
        self._stamps.append(stamp)
        self._previews.append((stamp, x, z))
        if len(self._stamps) > self.capacity:
            del self._stamps[0], self._previews[0]
        self.received += 1
        return True

    def usable(self, now_ns):
        """
        Return the previews usable at ``now_ns``, newest first, or () when the newest is too old.

        Forgets those older than ``keep_ns``.

        """
        cut = 0
        while cut < len(self._stamps) and self._stamps[cut] < now_ns - self.keep_ns:
            cut += 1
        if cut:
            del self._stamps[:cut], self._previews[:cut]
        last = len(self._stamps) - 1
        while last >= 0 and self._stamps[last] + self.latency_ns > now_ns:
            last -= 1
        if last < 0 or now_ns - self._stamps[last] > self.max_age_ns:
            return ()
        return self._previews[last::-1]


#: Heights interpolated on each half of the span for the slope.
SLOPE_POINTS = 8


class PerceivedRoad:
    """
    The road velocity a wheel meets when a command acts, from the previews of a buffer.

    The preview captured at ``s`` sees at ``x`` what the wheel at ``offset`` (``+a_front``,
    ``-a_rear`` from the mass centre) meets at ``s + (x - offset) / speed`` (constant
    speed, as the wheelbase preview). The velocity is ``speed * (z(x + span/2) -
    z(x - span/2)) / span``, heights interpolated linearly between bins, from the newest
    usable preview that covers ``x +- span/2``; None when none does (the law falls back to
    wheelbase preview, counted in :attr:`fallbacks` per wheel).

    Parameters
    ----------
    buffer : PreviewBuffer
        The previews.
    offsets : sequence of float
        Each wheel's distance ahead of the mass centre [m].
    speed : float
        Driving speed [m/s].
    act_ns : int
        From the controller's step to when its command acts [ns] (its processing and the
        actuator delay, less the lead).
    span : float
        Length over which the road's slope is taken [m].

    """

    def __init__(self, buffer, offsets, speed, act_ns, span):
        self.buffer = buffer
        self.offsets = tuple(float(x) for x in offsets)
        self.speed, self.act_ns, self.half = float(speed), int(act_ns), 0.5 * float(span)
        self.fallbacks = [0] * len(self.offsets)
        self.steps = 0
        # the mean height over the half span ahead minus that behind, over half the span:
        # the slope averaged with a triangular window as long as the span
        self._points = self.half * (np.arange(-SLOPE_POINTS, SLOPE_POINTS) + 0.5) / \
            SLOPE_POINTS
        self._ahead = self._points > 0.0

    def velocities(self, now_ns, wheels):
        """
        Return the road velocity [m/s] each of ``wheels`` (indices) meets, or None, at ``now_ns``.

        A wheel without a velocity is counted in :attr:`fallbacks`.

        """
        self.steps += 1
        previews = self.buffer.usable(now_ns)
        acts = now_ns + self.act_ns
        result = []
        for wheel in wheels:
            value = None
            for stamp, x, z in previews:
                at = self.offsets[wheel] + self.speed * (acts - stamp) * 1e-9
                if x[0] <= at - self.half and at + self.half <= x[-1]:
                    heights = np.interp(at + self._points, x, z)
                    value = self.speed * (heights[self._ahead].mean() -
                                          heights[~self._ahead].mean()) / self.half
                    break
            if value is None:
                self.fallbacks[wheel] += 1
            result.append(value)
        return result


#: Road ahead of the front axle [m] whose previews the buffer keeps, besides the wheelbase
#: (the rear reads a preview from when its road was still ahead of the sensor).
KEEP_DISTANCE = 20.0


def uses_perception(controller_params):
    """Return whether the controller parameters' law reads ``road/preview``."""
    return controller_params['law'] == 'preview' and 'perception' in (
        controller_params['preview.front_source'], controller_params['preview.rear_source'])


def preview_buffer(controller_params, latency, speed, wheelbase):
    """
    Return the :class:`PreviewBuffer` of a controller with these parameters.

    Parameters
    ----------
    controller_params : mapping
        The validated suspension_controller parameters (``preview.max_age``).
    latency : float
        [s] The sensor's latency (lockstep and offline: a preview is used from its stamp
        plus this on); 0 in realtime.
    speed : float
        Driving speed [m/s]: previews are kept for ``wheelbase + KEEP_DISTANCE`` of road.
    wheelbase : float
        [m]

    """
    max_age = controller_params['preview.max_age']
    keep = max_age + (wheelbase + KEEP_DISTANCE) / max(abs(float(speed)), 0.1)
    return PreviewBuffer(int(round(latency * 1e9)), int(round(max_age * 1e9)),
                         int(round(keep * 1e9)))
