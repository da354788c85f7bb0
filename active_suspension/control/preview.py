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
