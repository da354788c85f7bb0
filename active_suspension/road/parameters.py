# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The parameters of the road_profile node: :data:`ROAD_PROFILE_PARAMS`.

The node declares its ROS parameters from this table and the offline simulator validates the
``road_profile`` section of a scenario file with it. Each profile type reads the parameters
named after it (``pulse.*``, ``iso8608.*``, ...); the others are ignored.

"""

from active_suspension.params import Param, ParamTable
from active_suspension.road.iso8608 import ROAD_CLASSES

#: The values of the ``profile`` parameter.
PROFILE_TYPES = ('flat', 'pulse', 'haversine', 'trapezoid', 'pothole', 'step', 'sine', 'chirp',
                 'iso8608', 'csv', 'opencrg', 'composite')

#: The values of the ``speed_source`` parameter.
SPEED_SOURCES = ('parameter', 'odom')

#: The values of the ``drive_start`` parameter.
DRIVE_STARTS = ('plant', 'node')

_LENGTH_MIN = 1e-3  # [m] shortest bump, ramp, wavelength or sweep
_DISTANCE_LIMIT = 1e7  # [m] largest distance a parameter may give
_HEIGHT_LIMIT = 1.0  # [m] largest bump height, step or amplitude

ROAD_PROFILE_PARAMS = ParamTable('road_profile', [
    Param('profile', str, 'pulse',
          'Road profile type; each type reads its own parameters (pulse.*, ...)',
          choices=PROFILE_TYPES),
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
          min=-_DISTANCE_LIMIT, max=_DISTANCE_LIMIT, read_only=True),
    Param('wheelbase', float, 4.0,
          'Front to rear axle distance (the paper: l = a_f + a_r); the rear axle is at '
          'distance - wheelbase [m]', min=0.1, max=50.0, read_only=True),
    Param('rate_hz', float, 1000.0, 'Rate of the road/profile samples [Hz]',
          min=1.0, max=10000.0, read_only=True),
    Param('lockstep_lookahead', int, 10,
          'With use_sim_time and speed_source parameter: samples published ahead of /clock '
          '(the speed determines them), so a lockstep plant finds them waiting; 0: one per '
          'tick', min=0, max=50, read_only=True),

    Param('pulse.amplitude', float, 0.05,
          'Height of the rectangular bump; negative for a dip [m]',
          min=-_HEIGHT_LIMIT, max=_HEIGHT_LIMIT),
    Param('pulse.length', float, 1.0, 'Length of the rectangular bump [m]',
          min=_LENGTH_MIN, max=_DISTANCE_LIMIT),
    Param('pulse.start_distance', float, 1.0, 'Distance where the bump starts [m]',
          min=-_DISTANCE_LIMIT, max=_DISTANCE_LIMIT),

    Param('haversine.amplitude', float, 0.05,
          'Peak height of the (1 - cos) bump; negative for a dip [m]',
          min=-_HEIGHT_LIMIT, max=_HEIGHT_LIMIT),
    Param('haversine.length', float, 1.0, 'Length of the (1 - cos) bump [m]',
          min=_LENGTH_MIN, max=_DISTANCE_LIMIT),
    Param('haversine.start_distance', float, 1.0, 'Distance where the bump starts [m]',
          min=-_DISTANCE_LIMIT, max=_DISTANCE_LIMIT),

    Param('trapezoid.height', float, 0.075,
          'Plateau height of the speed table (ITE 22 ft table: 3-3.5 in) [m]',
          min=-_HEIGHT_LIMIT, max=_HEIGHT_LIMIT),
    Param('trapezoid.ramp_length', float, 1.8,
          'Length of each straight ramp (ITE 22 ft table: 6 ft) [m]',
          min=0.01, max=1000.0),
    Param('trapezoid.plateau_length', float, 3.0,
          'Length of the flat top (ITE 22 ft table: 10 ft); 0 for a triangular hump [m]',
          min=0.0, max=1000.0),
    Param('trapezoid.start_distance', float, 1.0, 'Distance where the up ramp starts [m]',
          min=-_DISTANCE_LIMIT, max=_DISTANCE_LIMIT),

    Param('pothole.depth', float, 0.05, 'Depth of the haversine-shaped hole [m]',
          min=0.0, max=_HEIGHT_LIMIT),
    Param('pothole.length', float, 0.6, 'Length of the hole along the road [m]',
          min=_LENGTH_MIN, max=1000.0),
    Param('pothole.start_distance', float, 1.0, 'Distance where the hole starts [m]',
          min=-_DISTANCE_LIMIT, max=_DISTANCE_LIMIT),

    Param('step.height', float, 0.05, 'Height of the step; negative for a step down [m]',
          min=-_HEIGHT_LIMIT, max=_HEIGHT_LIMIT),
    Param('step.start_distance', float, 1.0, 'Distance of the step [m]',
          min=-_DISTANCE_LIMIT, max=_DISTANCE_LIMIT),

    Param('sine.amplitude', float, 0.01, 'Amplitude of the sinusoidal road [m]',
          min=0.0, max=_HEIGHT_LIMIT),
    Param('sine.wavelength', float, 10.0,
          'Wavelength; the excitation is speed / wavelength [m]',
          min=_LENGTH_MIN, max=_DISTANCE_LIMIT),
    Param('sine.start_distance', float, 0.0, 'Distance where the undulation starts [m]',
          min=-_DISTANCE_LIMIT, max=_DISTANCE_LIMIT),

    Param('chirp.amplitude', float, 0.01, 'Amplitude of the swept sine [m]',
          min=0.0, max=_HEIGHT_LIMIT),
    Param('chirp.start_frequency', float, 0.05,
          'Spatial frequency at the start of the sweep [cycles/m]', min=0.0, max=100.0),
    Param('chirp.end_frequency', float, 2.0,
          'Spatial frequency at the end of the sweep [cycles/m]', min=0.0, max=100.0),
    Param('chirp.length', float, 200.0, 'Length of the sweep [m]',
          min=_LENGTH_MIN, max=_DISTANCE_LIMIT),
    Param('chirp.start_distance', float, 0.0, 'Distance where the sweep starts [m]',
          min=-_DISTANCE_LIMIT, max=_DISTANCE_LIMIT),

    Param('iso8608.road_class', str, 'C',
          'ISO 8608 road class, A (very good) to H (very poor)', choices=ROAD_CLASSES),
    Param('iso8608.seed', int, 0, 'Seed of the random road; the same seed, the same road',
          min=0, max=2 ** 31 - 1),
    Param('iso8608.min_frequency', float, 0.011,
          'Lowest spatial frequency of the road [cycles/m]', min=1e-4, max=100.0),
    Param('iso8608.max_frequency', float, 2.83,
          'Highest spatial frequency of the road [cycles/m]', min=1e-4, max=100.0),
    Param('iso8608.frequency_count', int, 1000,
          'Number of sinusoids; resolution (max - min) / count [cycles/m]',
          min=1, max=100000),
    Param('iso8608.start_distance', float, 0.0,
          'Distance where the random road starts, at zero height; flat before [m]',
          min=-_DISTANCE_LIMIT, max=_DISTANCE_LIMIT),

    Param('csv.file', str, '',
          'CSV file of distance [m], height [m] rows, linearly interpolated (header allowed)'),

    Param('opencrg.file', str, '', 'ASAM OpenCRG road file (.crg)'),
    Param('opencrg.lateral_offset', float, 0.0,
          'Lateral position of the wheel track on the road, v, positive to the left [m]',
          min=-100.0, max=100.0),

    Param('composite.segments', str, 'flat, pulse',
          'Comma-separated profile types laid end to end, each configured by its own '
          'parameters and evaluated at the distance from its segment start'),
    Param('composite.starts', list, [0.0, 10.0],
          'Distance where each segment starts, strictly increasing, one per segment [m]',
          min=-_DISTANCE_LIMIT, max=_DISTANCE_LIMIT),
])
