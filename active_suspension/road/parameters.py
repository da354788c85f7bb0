# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The parameters of the road_profile node: :data:`ROAD_PROFILE_PARAMS`, and the road they give.

The node declares its ROS parameters from this table and the offline simulator validates the
``road_profile`` section of a scenario file with it. The ``profile`` parameter's choices are
the registered types (:data:`~active_suspension.road.build.PROFILE_TYPES`); each type reads
the parameters of its group (``pulse.*``, ``iso8608.*``, ...), which follow the node's own
in registration order; the others are ignored. :func:`profile_from_params`, used by the node
and by the offline simulator, builds the road, so both see the same road from one file.

"""

from active_suspension.params import Param, ParameterError, ParamTable
from active_suspension.road.build import build_profile, DISTANCE_LIMIT, PROFILE_TYPES
from active_suspension.road.perception import PERCEPTION_PARAMS, perception_problem

#: The values of the ``speed_source`` parameter.
SPEED_SOURCES = ('parameter', 'odom')

#: The values of the ``drive_start`` parameter.
DRIVE_STARTS = ('plant', 'node')

ROAD_PROFILE_PARAMS = ParamTable('road_profile', [
    Param('profile', str, 'pulse',
          'Road profile type; each type reads its own parameters (pulse.*, ...)',
          choices=tuple(PROFILE_TYPES)),
    Param('speed_source', str, 'parameter',
          'Where the speed comes from: parameter (the speed parameter) or odom '
          '(twist.twist.linear.x of nav_msgs/Odometry on topic odom, integrated)',
          choices=SPEED_SOURCES, read_only=True),
    Param('speed', float, 10.0,
          'Vehicle speed when speed_source is parameter; negative drives backwards [m/s]',
          min=-100.0, max=100.0),
    Param('drive_start', str, 'plant',
          'On the wall clock (without use_sim_time) with speed_source parameter, when time '
          'zero of the drive is: plant (the stamp of the first suspension/state message, '
          'so a realtime run meets its bump; standing at initial_distance until then) or '
          'node (when the node started)', choices=DRIVE_STARTS, read_only=True),
    Param('initial_distance', float, 0.0,
          'Distance of the front axle along the road at time zero [m]',
          min=-DISTANCE_LIMIT, max=DISTANCE_LIMIT, read_only=True),
    Param('wheelbase', float, 4.0,
          'Front to rear axle distance (the paper: l = a_f + a_r); the rear axle is at '
          'distance - wheelbase [m]', min=0.1, max=50.0, read_only=True),
    Param('rate_hz', float, 1000.0, 'Rate of the road/profile samples [Hz]',
          min=1.0, max=10000.0, read_only=True),
    Param('lockstep_lookahead', int, 10,
          'With use_sim_time and speed_source parameter: samples published ahead of /clock '
          '(the speed determines them), so a lockstep plant finds them waiting; 0: one per '
          'tick', min=0, max=50, read_only=True),
] + PERCEPTION_PARAMS + [param for spec in PROFILE_TYPES.values() for param in spec.parameters])


def profile_from_params(params):
    """
    Return the road profile the parameters describe.

    Parameters
    ----------
    params : mapping
        Flat parameters of the road_profile node (``{'profile': 'pulse',
        'pulse.amplitude': 0.05, ...}``), validated by ``ROAD_PROFILE_PARAMS`` or a part of
        them: missing ones take their defaults. Only the parameters of the chosen profile
        type are used.

    Returns
    -------
    RoadProfile
        The profile; its :meth:`~active_suspension.road.profiles.RoadProfile.sample` gives
        height [m] and slope [m/m] at distances [m].

    Raises
    ------
    ParameterError
        Naming the parameter and the problem: an unknown profile type, a value out of its
        range, an inconsistent combination (``iso8608.max_frequency`` not above
        ``iso8608.min_frequency``, ``composite.starts`` not matching
        ``composite.segments``), a missing or unreadable file.

    Notes
    -----
    ``composite``: ``composite.segments`` lists profile types separated by commas
    (``'flat, pulse, iso8608'``) and ``composite.starts`` the distance where each begins
    ([0.0, 10.0, 50.0]). Segment ``i`` covers ``[start_i, start_{i+1})`` and is evaluated at
    the distance from its own start, configured by its own parameters (``pulse.*``, ...):
    with ``pulse.start_distance: 1.0`` the bump of a pulse segment starting at 10 m is at
    11 m. A type may appear more than once (the same shape again); composites do not nest.

    """
    params = ROAD_PROFILE_PARAMS.validate(params, source='parameters')
    problem = perception_problem(params)
    if problem is not None:
        raise ParameterError(problem)
    return build_profile(params['profile'], params)
