# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""The parameter table of the suspension_plant node (also read by the offline simulator)."""

from active_suspension.params import Param, ParamTable
from active_suspension.vehicle import BODY_MODELS, ROAD_INPUTS

#: How the plant node runs time (docs/architecture.md, "Time model and stamps").
CLOCK_MODES = ('lockstep', 'realtime')

_VEHICLE = [
    Param('vehicle.mass', float, 1500.0, 'Sprung (body) mass m [kg]', 1.0, 1e6, read_only=True),
    Param('vehicle.a_front', float, 2.0, 'Mass centre to front axle a_f [m]', 0.01, 100.0,
          read_only=True),
    Param('vehicle.a_rear', float, 2.0, 'Mass centre to rear axle a_r [m]', 0.01, 100.0,
          read_only=True),
    Param('vehicle.inertia', float, 0.0,
          'Pitch inertia I [kg m^2]; 0 for a uniform beam, m l^2 / 12 (Eq. 3)', 0.0, 1e8,
          read_only=True),
]
for _axle in ('front', 'rear'):
    _VEHICLE += [
        Param(f'vehicle.k_{_axle}', float, 2000.0, f'Suspension stiffness, {_axle} [N/m]',
              1.0, 1e8, read_only=True),
        Param(f'vehicle.b_{_axle}', float, 10.0, f'Suspension damping, {_axle} [N s/m]',
              0.0, 1e7, read_only=True),
        Param(f'vehicle.wheel_mass_{_axle}', float, 0.0,
              f'Unsprung mass, {_axle} [kg]; 0 for no wheel (the paper)', 0.0, 1e4,
              read_only=True),
        Param(f'vehicle.k_tire_{_axle}', float, 0.0,
              f'Tire stiffness, {_axle} [N/m] (with a wheel)', 0.0, 1e9, read_only=True),
        Param(f'vehicle.b_tire_{_axle}', float, 0.0,
              f'Tire damping, {_axle} [N s/m] (with a wheel)', 0.0, 1e7, read_only=True),
    ]

PLANT_PARAMS = ParamTable('suspension_plant', [
    Param('rate_hz', float, 1000.0, 'Simulation rate; the step is dt = 1 / rate_hz [Hz]',
          1.0, 100000.0, read_only=True),
    Param('duration', float, 10.0, 'Length of the scenario in simulated time [s]',
          0.001, 86400.0, read_only=True),
    Param('body_model', str, 'coupled',
          "How the body's inertia is written: Eq. 11 mass matrix, Fig. 3b star, or rigid "
          'body with levers (Eqs. 5-6); all give the same motion', choices=BODY_MODELS,
          read_only=True),
    Param('road_input', str, 'force',
          "'force': the paper's F = K z_road sources (Eq. 2); 'displacement': road velocity "
          'behind the springs and dampers', choices=ROAD_INPUTS, read_only=True),
    Param('clock_mode', str, 'lockstep',
          "How the plant node runs time: 'lockstep' publishes clock and advances a step "
          "only when the step's road sample and actuator command have arrived "
          "(deterministic, equal to the offline simulator); 'realtime' steps on the wall "
          'clock at rate_hz', choices=CLOCK_MODES, read_only=True),
    Param('road_model', str, 'profile',
          "How the plant knows the road between its samples: 'profile' evaluates the "
          "road_profile node's configured profile itself, exactly between samples (lockstep "
          'with speed_source parameter; the road/profile samples are checked against it); '
          "'linear' takes the road as straight between its road/profile samples, each step "
          "waiting for the next step's sample too (a source that publishes ahead, such as "
          "road_profile's lockstep look-ahead); 'samples' holds each sample over its step "
          '(a road from odometry; realtime always does)',
          choices=('profile', 'linear', 'samples'), read_only=True),
    Param('wait_for_recorder', bool, False,
          'Lockstep: before the first step, wait (at most 30 s of wall time) for the first '
          "recorder/progress report of the package's recorder, so its bag holds the run "
          'from the start however slow discovery is (suspension bringup --record sets it; '
          'without it the plant waits only for a recorder it has discovered by then)',
          read_only=True),
    Param('command_timeout', float, 1.0,
          'Wall time the plant node goes on without the actuator command it needs (the '
          "step's command in lockstep mode, a new one in realtime mode) before it applies "
          'zero force (passive) and reports stale commands; it resumes when commands '
          'return [s]', 0.001, 3600.0, read_only=True),
    Param('realtime_max_lag', float, 1.0,
          'Realtime mode: how far the plant may fall behind the wall clock (a step due this '
          'long ago and not yet run) before it stops the run with an error: a machine too '
          'slow for rate_hz would otherwise drive a road that no longer matches the '
          'simulated time [s]', 0.001, 3600.0, read_only=True),
    Param('realtime_max_late', float, 0.01,
          'Realtime mode: the largest share of the steps that may start more than a period '
          'after their deadline (caught up with the newest road sample, so the road passes '
          "faster than it drives and the loop delays are not the scenario's) for the run "
          'to count: beyond it the run ends untrusted (exit code 3), the share named '
          '[fraction of steps]', 0.0, 1.0, read_only=True),
    Param('input_max_ahead', float, 0.1,
          'A road sample or command stamped further ahead than this of the plant (lockstep: '
          'of its step, and at least 100 steps, for the road look-ahead and pipelined '
          'sensor sets; realtime: of the wall clock) is dropped and counted [s]', 0.0,
          3600.0, read_only=True),
    Param('input_max_age', float, 1.0,
          'Realtime mode: a road sample or command older than this when it arrives is '
          'dropped and counted (a stalled or replaying sender) [s]', 0.001, 3600.0,
          read_only=True),
    Param('sensor_delay', float, 0.0,
          'Acquisition delay of every sensor; a whole number of steps [s]', 0.0, 1.0,
          read_only=True),
    Param('actuator_delay', float, 0.0,
          'Delay from command to actuator; a whole number of steps [s]', 0.0, 1.0,
          read_only=True),
    Param('actuator.bandwidth', float, 0.0,
          'First-order lag corner frequency of the actuators; 0 for an ideal actuator [Hz]',
          0.0, 10000.0, read_only=True),
    Param('actuator.max_force', float, 0.0,
          'Force saturation per actuator; 0 for none [N]', 0.0, 1e7, read_only=True),
    Param('actuator.max_rate', float, 0.0,
          'Force rate limit per actuator; 0 for none [N/s]', 0.0, 1e9, read_only=True),
    Param('sensors.force_noise', float, 0.0,
          'Noise (standard deviation) of the road-force measurement, the DAQ current '
          'sensor [N]', 0.0, 1e6, read_only=True),
    Param('sensors.pitch_noise', float, 0.0, 'Noise of the IMU pitch [rad]', 0.0, 1.0,
          read_only=True),
    Param('sensors.pitch_rate_noise', float, 0.0, 'Noise of the IMU pitch rate [rad/s]',
          0.0, 10.0, read_only=True),
    Param('sensors.accel_noise', float, 0.0,
          'Noise of the IMU vertical acceleration [m/s^2]', 0.0, 100.0, read_only=True),
    Param('sensors.deflection_noise', float, 0.0, 'Noise of the suspension deflection [m]',
          0.0, 1.0, read_only=True),
    Param('sensors.deflection_rate_noise', float, 0.0,
          'Noise of the suspension deflection rate [m/s]', 0.0, 10.0, read_only=True),
    Param('sensors.strut_force_noise', float, 0.0,
          'Noise of the strut and actuator force sensors [N]', 0.0, 1e6, read_only=True),
    Param('sensors.seed', int, 0, 'Seed of the sensor noise; the same seed, the same run',
          0, 2 ** 31 - 1, read_only=True),
] + _VEHICLE + [
    Param('limits.tire_contact', bool, False,
          'Unilateral tire contact (with wheels): a tire cannot pull, the wheel leaves the '
          'road when the total tire force (static load plus dynamic force) would go '
          'negative and lands when the tire is compressed again. Off by default: the '
          'presets before it are linear', read_only=True),
    Param('limits.travel_compression', float, 0.0,
          'Suspension travel in compression from static before the bump stop engages; 0 '
          'for no stop [m]', 0.0, 10.0, read_only=True),
    Param('limits.travel_extension', float, 0.0,
          'Suspension travel in extension from static before the rebound stop engages; 0 '
          'for no stop [m]', 0.0, 10.0, read_only=True),
    Param('limits.bump_stop_stiffness', float, 500000.0,
          'Stiffness of the bump and rebound stops beyond the travel, per axle (a stiff '
          'linear spring) [N/m]', 1.0, 1e9, read_only=True),
])
