# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The ride_monitor node's parameter table, and the advice and drive settings built from it.

Plain Python: the node declares these, the README shows them, a scenario file's
``ride_monitor:`` section is checked against them.

"""

from active_suspension.metrics.ride_fields import COMFORT_LIMIT, DEFAULT_WINDOW
from active_suspension.params import Param, ParameterError, ParamTable

#: The vehicle frame of ``road/preview`` and of the advice (REP 120 ``base_footprint``).
_FRAME = 'base_footprint'

RIDE_MONITOR_PARAMS = ParamTable('ride_monitor', [
    Param('window', float, DEFAULT_WINDOW,
          'Sliding window of the running weighted r.m.s. on ride/comfort and of its maximum '
          '(MTVV), ISO 2631-1 6.3.1 [s]', 0.05, 60.0, read_only=True),
    Param('comfort_rate', float, 10.0,
          'ride/comfort is published when the sample stamps pass each multiple of '
          '1 / comfort_rate [Hz]', 0.1, 1000.0, read_only=True),
    Param('frame_id', str, _FRAME,
          'The vehicle frame road/preview must be in (others are dropped, counted) and of '
          'ride/speed_advice', read_only=True),
    Param('advice.limit', float, COMFORT_LIMIT,
          'Comfort limit on the predicted largest running weighted r.m.s. over the '
          "previewed road (ISO 2631-1 Annex C: 0.315, 'not uncomfortable') [m/s^2]",
          0.001, 100.0, read_only=True),
    Param('advice.min_speed', float, 2.0, 'Lowest speed advised [m/s]', 0.1, 100.0,
          read_only=True),
    Param('advice.max_speed', float, 30.0, 'Highest speed advised [m/s]', 0.1, 100.0,
          read_only=True),
    Param('advice.speed_step', float, 0.5,
          'Spacing of the candidate speeds from advice.max_speed down [m/s]', 0.01, 100.0,
          read_only=True),
    Param('advice.dt', float, 0.002, 'Step of the prediction [s]', 1e-4, 0.1,
          read_only=True),
    Param('advice.max_horizon', float, 20.0,
          "Longest time the slowest candidate's rear axle drives on the preview: the "
          'stretch judged ends there [s]', 0.1, 600.0, read_only=True),
    Param('advice.lookback', float, 0.0,
          'The prediction starts from rest this far behind the axles, over the road the '
          'preview holds behind them (a local height map), so the motion a hump just driven '
          'left in the body is in it; 0: from rest where they are [m]', 0.0, 100.0,
          read_only=True),
    Param('advice.period', float, 0.2,
          'Shortest time between two advices, by capture stamps: previews in between are '
          'not advised on (counted) [s]', 0.0, 60.0, read_only=True),
    Param('advice.max_age', float, 0.5,
          'A road/preview older than this (now - its capture stamp) when it arrives is '
          'dropped, counted [s]', 0.001, 60.0, read_only=True),
    Param('drive.enabled', bool, False,
          'Publish odom whose forward speed follows the advice (for road_profile with '
          'speed_source odom): the simulated car drives at the advised speed', read_only=True),
    Param('drive.initial_speed', float, 10.0, 'Speed before the first advice [m/s]', 0.0,
          100.0, read_only=True),
    Param('drive.accel_limit', float, 2.0,
          'Largest acceleration and braking towards the advice [m/s^2]', 0.01, 100.0,
          read_only=True),
    Param('drive.rate', float, 100.0,
          'odom is published when the sample stamps pass each multiple of 1 / drive.rate '
          '[Hz]', 1.0, 10000.0, read_only=True),
    Param('sensors.suspension_joints', str, 'front, rear',
          'The front and rear strut joints of sensors/suspension (their deflection is the '
          "travel used), comma-separated: a car's joint_state_broadcaster names, read by "
          'name among all of its joints', read_only=True),
    Param('model_file', str, '',
          'A scenario file whose suspension_plant section describes the vehicle (a path, or '
          'package://PACKAGE/PATH), read at start-up instead of asking the suspension_plant '
          'node: a car without the simulator; empty: ask the node', read_only=True),
])


def advice_config(params):
    """
    Return the :class:`~active_suspension.metrics.advice.AdviceConfig` of the parameters.

    Raises
    ------
    ParameterError
        A combination the advisor refuses (``advice.min_speed`` above ``advice.max_speed``).

    """
    from active_suspension.metrics.advice import AdviceConfig   # scipy.signal: when used
    try:
        return AdviceConfig(
            limit=params['advice.limit'], min_speed=params['advice.min_speed'],
            max_speed=params['advice.max_speed'], speed_step=params['advice.speed_step'],
            dt=params['advice.dt'], window=params['window'],
            max_horizon=params['advice.max_horizon'], lookback=params['advice.lookback'])
    except ValueError as error:
        raise ParameterError(f'ride_monitor.advice: {error}') from None
