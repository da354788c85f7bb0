# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""road/preview as PointCloud2 (nodes/cloud.py): the agreed layout, read back, bad ones named."""

import array
import math

from active_suspension.contract import VEHICLE_FRAME
from active_suspension.control.preview import PreviewError
from active_suspension.nodes.cloud import preview_cloud, preview_points
import numpy as np
import pytest
from sensor_msgs.msg import PointField

X = np.array([0.5, 0.55, 0.6, 0.65])
Z = np.array([0.0, 0.001, -0.002, 0.0125])


def test_the_message_has_the_agreed_layout():
    message = preview_cloud(1_500_000_123, X, Z)
    assert message.header.frame_id == VEHICLE_FRAME == 'base_footprint'
    assert (message.header.stamp.sec, message.header.stamp.nanosec) == (1, 500_000_123)
    assert [(f.name, f.offset, f.datatype, f.count) for f in message.fields] == [
        ('x', 0, PointField.FLOAT32, 1), ('y', 4, 7, 1), ('z', 8, 7, 1)]
    assert (message.height, message.width, message.point_step, message.row_step) == \
        (1, 4, 12, 48)
    assert not message.is_bigendian and message.is_dense
    # independent of the writer: the bytes as little-endian float32 triples
    points = np.frombuffer(bytes(message.data), dtype='<f4').reshape(4, 3)
    assert np.array_equal(points[:, 0], X.astype(np.float32))
    assert np.all(points[:, 1] == 0.0)
    assert np.array_equal(points[:, 2], Z.astype(np.float32))


def test_read_back_gives_the_float32_values_and_the_stamp():
    stamp, x, z = preview_points(preview_cloud(42, X, Z))
    assert stamp == 42
    assert np.array_equal(x, X.astype(np.float32).astype(float))
    assert np.array_equal(z, Z.astype(np.float32).astype(float))


def test_a_pipelines_own_layout_is_read():
    # big-endian, an intensity field first, z before x, two rows with padding
    rows, width, step, row_step = 2, 2, 16, 40
    data = bytearray(rows * row_step)
    for k in range(4):
        r, c = divmod(k, width)
        base = r * row_step + c * step
        data[base + 4:base + 8] = np.array([Z[k]], '>f4').tobytes()
        data[base + 12:base + 16] = np.array([X[k]], '>f4').tobytes()
    message = preview_cloud(0, X, Z)
    message.fields = [PointField(name='intensity', offset=0, datatype=7, count=1),
                      PointField(name='z', offset=4, datatype=7, count=1),
                      PointField(name='x', offset=12, datatype=7, count=1)]
    message.height, message.width, message.point_step, message.row_step = \
        rows, width, step, row_step
    message.is_bigendian = True
    message.data = array.array('B', bytes(data))
    _, x, z = preview_points(message)
    assert np.array_equal(x, X.astype(np.float32)) and np.array_equal(z, Z.astype(np.float32))


def _bad(reason, **change):
    x, z = change.pop('x', X), change.pop('z', Z)
    message = preview_cloud(0, x, z, frame_id=change.pop('frame', VEHICLE_FRAME))
    for name, value in change.items():
        setattr(message, name, value)
    with pytest.raises(PreviewError) as caught:
        preview_points(message)
    assert caught.value.reason == reason, str(caught.value)
    return str(caught.value)


def test_bad_previews_are_refused_with_their_reason():
    assert 'not finite' in _bad('non-finite', z=np.array([0.0, math.nan, 0.0, 0.0]))
    assert 'not finite' in _bad('non-finite', x=np.array([0.5, math.inf, 0.7, 0.8]))
    assert 'at least 2' in _bad('size', x=np.array([]), z=np.array([]))
    assert 'at least 2' in _bad('size', x=X[:1], z=Z[:1])
    assert 'increasing' in _bad('order', x=X[::-1])
    assert 'increasing' in _bad('order', x=np.array([0.5, 0.6, 0.6, 0.7]))
    assert "'map'" in _bad('frame', frame='map')
    assert 'row_step' in _bad('layout', width=5)
    assert 'data bytes' in _bad('layout', height=2)
    assert 'FLOAT32' in _bad('layout', fields=[
        PointField(name='x', offset=0, datatype=PointField.FLOAT64, count=1),
        PointField(name='z', offset=8, datatype=7, count=1)])
    only_x = [PointField(name='x', offset=0, datatype=7, count=1)]
    assert "'z'" in _bad('layout', fields=only_x)
