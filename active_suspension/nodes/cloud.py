# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
``road/preview``: the road ahead as sensor_msgs/PointCloud2, built and read back, checked.

The agreed format: ``header.frame_id`` the vehicle frame (``base_footprint``, REP 120; REP
103 axes), ``header.stamp`` the capture time; fields ``x``, ``y``, ``z`` FLOAT32 at offsets
0, 4, 8, point_step 12, height 1, width N, little-endian, dense; one point per bin in
increasing x, y = 0, z the road height [m] at distance x [m] ahead of the mass centre.

:func:`preview_cloud` makes the message from numpy arrays; :func:`preview_points` reads one
back for a ROS-free core as ``(stamp_ns, x, z)``. The reader takes any cloud a perception
pipeline may send that carries FLOAT32 ``x`` and ``z`` (other fields, a point step, byte
order and rows of its own), and raises
:class:`~active_suspension.control.preview.PreviewError` for one it cannot use, whose
``reason`` is the counter it goes to: ``layout``, ``non-finite``, ``size`` (fewer than two
points), ``order`` (x not strictly increasing), ``frame`` (not the vehicle frame). The age
limit needs the reader's clock: the preview buffer holds it
(:class:`~active_suspension.control.preview.PreviewBuffer`).

"""

import array

from active_suspension.contract import VEHICLE_FRAME
from active_suspension.control.preview import check_points, PreviewError
from active_suspension.nodes.messages import stamp_ns, time_message
import numpy as np
from sensor_msgs.msg import PointCloud2, PointField

#: The published layout: x, y, z FLOAT32, 12 bytes a point.
POINT_STEP = 12
_FIELDS = ('x', 'y', 'z')


def preview_cloud(stamp, x, z, frame_id=VEHICLE_FRAME, into=None):
    """
    Return the ``road/preview`` message of the points ``(x, z)`` captured at ``stamp``.

    Parameters
    ----------
    stamp : int
        Capture time [ns], ``header.stamp``.
    x, z : array_like
        Distances ahead of the mass centre [m] (increasing) and road heights [m]; sent as
        FLOAT32 (what a reader gets back is their float32 rounding).
    frame_id : str
        ``header.frame_id``.
    into : sensor_msgs.msg.PointCloud2, optional
        A message made by this function, to fill again instead of making a new one.

    Raises
    ------
    ValueError
        ``x`` and ``z`` of different lengths.

    """
    x = np.asarray(x, dtype=float)
    z = np.asarray(z, dtype=float)
    if x.shape != z.shape or x.ndim != 1:
        raise ValueError(f'preview_cloud: x {x.shape} and z {z.shape} differ')
    message = PointCloud2() if into is None else into
    message.header.stamp = time_message(stamp)
    message.header.frame_id = frame_id
    if not message.fields:
        message.fields = [PointField(name=name, offset=4 * k, datatype=PointField.FLOAT32,
                                     count=1) for k, name in enumerate(_FIELDS)]
    points = np.zeros((len(x), 3), dtype='<f4')
    points[:, 0] = x
    points[:, 2] = z
    message.height = 1
    message.width = len(x)
    message.point_step = POINT_STEP
    message.row_step = POINT_STEP * len(x)
    message.is_bigendian = False
    message.is_dense = bool(np.all(np.isfinite(points)))
    message.data = array.array('B', points.tobytes())
    return message


def _field(message, name):
    fields = [f for f in message.fields if f.name == name]
    if len(fields) != 1:
        raise PreviewError(f'road/preview: {len(fields)} fields named {name!r}, one needed',
                           'layout')
    field = fields[0]
    if field.datatype != PointField.FLOAT32 or field.count > 1:
        raise PreviewError(f'road/preview: field {name!r} is datatype {field.datatype} '
                           f'count {field.count}, FLOAT32 ({PointField.FLOAT32}) count 1 '
                           'needed', 'layout')
    if field.offset + 4 > message.point_step:
        raise PreviewError(f'road/preview: field {name!r} at offset {field.offset} does '
                           f'not fit a point of {message.point_step} bytes', 'layout')
    return field.offset


def preview_points(message, frame_id=VEHICLE_FRAME):
    """
    Return ``(stamp_ns, x, z)`` of a ``road/preview`` message, checked.

    Parameters
    ----------
    message : sensor_msgs.msg.PointCloud2
        The message.
    frame_id : str
        The vehicle frame the points must be in.

    Returns
    -------
    stamp_ns : int
        The capture time [ns].
    x, z : ndarray
        Distances [m] (strictly increasing) and heights [m], float64 of the float32 values.

    Raises
    ------
    PreviewError
        With the reason (see the module): the message dropped and counted.

    """
    if message.header.frame_id != frame_id:
        raise PreviewError(f'road/preview: frame {message.header.frame_id!r}, not the '
                           f'vehicle frame {frame_id!r}', 'frame')
    offsets = {name: _field(message, name) for name in ('x', 'z')}
    has_y = any(f.name == 'y' for f in message.fields)
    if has_y:
        offsets['y'] = _field(message, 'y')
    width, height = message.width, message.height
    step, row = message.point_step, message.row_step
    if row < step * width:
        raise PreviewError(f'road/preview: row_step {row} is less than {width} points of '
                           f'{step} bytes', 'layout')
    data = memoryview(message.data).cast('B') if not isinstance(message.data, bytes) \
        else memoryview(message.data)
    if len(data) != row * height:
        raise PreviewError(f'road/preview: {len(data)} data bytes for {height} rows of '
                           f'{row} bytes', 'layout')
    order = '>' if message.is_bigendian else '<'
    dtype = np.dtype({'names': list(offsets), 'formats': [order + 'f4'] * len(offsets),
                      'offsets': list(offsets.values()), 'itemsize': step})
    rows = np.frombuffer(data, dtype=np.uint8).reshape(height, row)[:, :step * width]
    points = np.frombuffer(np.ascontiguousarray(rows).tobytes(), dtype=dtype)
    x = points['x'].astype(float)
    z = points['z'].astype(float)
    if has_y and len(points) and not np.all(np.isfinite(points['y'])):
        raise PreviewError('road/preview: a y not finite', 'non-finite')
    x, z = check_points(x, z)
    return stamp_ns(message.header.stamp), x, z
