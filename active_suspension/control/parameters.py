# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""The parameter tables of the bump_estimator and suspension_controller nodes."""

from active_suspension.params import Param, ParamTable

ESTIMATOR_METHODS = ('direct', 'observer')
CONTROL_LAWS = ('counter_force', 'skyhook', 'groundhook', 'lqr', 'preview', 'passive')


def _input_params(what, fallback):
    # The input checks of the estimator and controller nodes (not used offline).
    return [
        Param('input_timeout', float, 0.25,
              f'Wall time without a complete step of {what} after which they are stale: '
              f'/diagnostics ERROR naming them; in realtime mode {fallback} [s]', 0.001,
              60.0, read_only=True),
        Param('input_max_ahead', float, 0.1,
              'A message stamped further ahead than this of the node clock (lockstep: of '
              "the newer of /clock plus one step, as the plant sends a step's sensors "
              'before its /clock, and the last step) is dropped and counted [s]', 0.0,
              3600.0, read_only=True),
        Param('input_max_age', float, 0.5,
              'Realtime mode: a message older than this when it arrives is dropped and '
              'counted (lockstep: any stamp before the last step is) [s]', 0.001, 3600.0,
              read_only=True),
    ]


ESTIMATOR_PARAMS = ParamTable('bump_estimator', [
    Param('method', str, 'direct',
          "How the road (bump) force is estimated: 'direct' is the paper's DAQ current "
          "sensor, the measured road force; 'observer' a Kalman filter on the plant model "
          'from the IMU and suspension sensors alone', choices=ESTIMATOR_METHODS,
          read_only=True),
    Param('observer.road_rate', float, 1e5,
          'Expected rate of change of the road input, the random walk of the observer '
          '[N/s, or m/s^2 for a displacement road]', 1e-6, 1e12, read_only=True),
    Param('processing_delay', float, 0.0,
          'DAQ processing delay of the estimate; a whole number of plant steps [s]',
          0.0, 1.0, read_only=True),
] + _input_params('sensors', 'the estimator restarts its filter when they return'))

CONTROLLER_PARAMS = ParamTable('suspension_controller', [
    Param('law', str, 'counter_force',
          "Control law: 'counter_force' (the paper: minus gain times the estimated road "
          "force on each axle), 'skyhook', 'groundhook', 'lqr', 'preview' (wheelbase "
          "preview at the rear) or 'passive' (no force)", choices=CONTROL_LAWS,
          read_only=True),
    Param('active', bool, True, "The paper's ON/OFF switch of the active system"),
    Param('gain', float, 1.0, 'Gain of the counter-force on the estimated road force [-]',
          0.0, 10.0),
    Param('processing_delay', float, 0.001,
          'Controller processing delay; a whole number of plant steps [s]', 0.0, 1.0,
          read_only=True),
    Param('skyhook.damping', float, 4000.0, 'Skyhook damping per axle [N s/m]', 0.0, 1e6),
    Param('skyhook.damper_compensation', float, 0.0,
          'Part of the passive damper the skyhook (and preview) law cancels, a force '
          'c (v_body - v_wheel) per axle [N s/m]', 0.0, 1e6),
    Param('groundhook.damping', float, 2000.0, 'Groundhook damping per axle [N s/m]', 0.0,
          1e6),
    Param('lqr.weight_accel', float, 1.0,
          'LQR weight on the vertical acceleration of the mass centre [1/(m/s^2)^2]', 0.0,
          1e9, read_only=True),
    Param('lqr.weight_pitch', float, 1000.0, 'LQR weight on pitch [1/rad^2]', 0.0, 1e12,
          read_only=True),
    Param('lqr.weight_travel', float, 1000.0, 'LQR weight on suspension travel [1/m^2]',
          0.0, 1e12, read_only=True),
    Param('lqr.weight_force', float, 1e-8, 'LQR weight on actuator force [1/N^2]', 1e-15,
          1.0, read_only=True),
    Param('lqr.actuator_bandwidth', float, 0.0,
          "Actuator lag corner the LQR design includes (the plant's actuator.bandwidth); "
          '0 designs for an ideal actuator [Hz]', 0.0, 10000.0, read_only=True),
    Param('preview.speed', float, 10.0,
          'Driving speed the preview assumes when the road follows odometry (otherwise the '
          "road_profile's speed), for the wheelbase time [m/s]", 0.1, 100.0,
          read_only=True),
    Param('preview.lead', float, 0.0,
          "With wheels: how much earlier than the loop delay the rear's feed-forward is "
          "sent, to lead the actuator's lag (about 1 / (2 pi actuator.bandwidth)) [s]",
          0.0, 1.0, read_only=True),
] + _input_params(
    'estimates', 'the controller commands zero force (passive) until they return, then '
    'restarts its law'))
