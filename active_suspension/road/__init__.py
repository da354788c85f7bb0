# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Road profiles as functions of distance, sampled under each axle.

A profile maps distance travelled ``x`` [m] to road height ``z`` [m] and slope ``dz/dx``
[m/m], vectorised over numpy arrays. :func:`profile_from_params` builds one from the flat
parameters of the road_profile node (:data:`ROAD_PROFILE_PARAMS`), by the types registered
in :data:`PROFILE_TYPES`;
:class:`DistanceIntegrator` turns speed samples into distance and :class:`AxleSampler` gives
the height and its rate under the front and rear axle. Plain numpy: no ROS here.

"""

from active_suspension.road.build import PROFILE_TYPES, register_profile
from active_suspension.road.files import load_csv_profile, load_opencrg_profile
from active_suspension.road.iso8608 import class_bounds, class_psd, Iso8608Road
from active_suspension.road.parameters import profile_from_params, ROAD_PROFILE_PARAMS
from active_suspension.road.profiles import (
    Chirp, Composite, EDGE_TOLERANCE, Flat, Haversine, pothole, Pulse, RoadProfile, Sine,
    Step, Tabulated, Trapezoid)
from active_suspension.road.travel import AxleSampler, DistanceIntegrator

__all__ = [
    'AxleSampler', 'Chirp', 'class_bounds', 'class_psd', 'Composite', 'DistanceIntegrator',
    'EDGE_TOLERANCE', 'Flat', 'Haversine', 'Iso8608Road', 'load_csv_profile',
    'load_opencrg_profile', 'pothole', 'profile_from_params', 'PROFILE_TYPES', 'Pulse',
    'register_profile', 'ROAD_PROFILE_PARAMS', 'RoadProfile', 'Sine', 'Step', 'Tabulated',
    'Trapezoid',
]
