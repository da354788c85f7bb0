# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The plant's sensors: what a real car would measure, as linear functions of the model.

At step k the sensors sample (before the actuator force of step k is known):

- IMU at the mass centre: pitch [rad], pitch rate [rad/s] (positive nose down, rear up) and
  the vertical specific force [m/s^2] at ``t[k]-`` (with the inputs of step k-1): what an
  accelerometer reads (REP 145), the acceleration from static equilibrium plus
  :data:`GRAVITY`, so a car at rest reads +9.80665 m/s^2 (:data:`AT_REST`);
- per axle: suspension deflection [m] (body minus wheel, or minus road without a wheel;
  positive in extension), its rate [m/s], and the passive strut force [N] (spring plus
  damper, the network's through variable: positive in extension, when the strut pulls the
  body down);
- the paper's DAQ current sensor: the road force per axle [N] (Eq. 2 ``F = K z_road``,
  plus ``B dz_road/dt`` when the road enters as a displacement);
- the actuator's own force sensor: the force applied over step k-1 [N].

Each is ``H_x x[k] + H_prev u[k-1] + H_now u[k]`` with ``H_now`` only on the road inputs
(known at the sampling instant), so there is no algebraic loop through the actuator, plus
what the sensors read at rest (:data:`AT_REST`: gravity on the accelerometer): the
plant adds it to every sample, an estimator takes it off before its filter, so the
linear model stays about static equilibrium.

"""

from dataclasses import dataclass
import math

from active_suspension.vehicle import AXLES
import numpy as np

#: Names of the measurement vector, in order.
MEASUREMENTS = (
    'pitch', 'pitch_rate', 'accel_z',
    'deflection_front', 'deflection_rear',
    'deflection_rate_front', 'deflection_rate_rear',
    'strut_force_front', 'strut_force_rear',
    'road_force_front', 'road_force_rear',
    'actuator_force_front', 'actuator_force_rear',
)

#: Standard gravity [m/s^2] (ISO 80000-3): what the accelerometer of a car at rest reads.
GRAVITY = 9.80665
#: What the sensors read on a car at rest on a flat road, in MEASUREMENTS order: zero but
#: the accelerometer's specific force ``accel_z`` = +GRAVITY (REP 145: an IMU reads
#: specific force, gravity included). A sample is the linear model's value plus this.
AT_REST = np.zeros(len(MEASUREMENTS))
AT_REST[MEASUREMENTS.index('accel_z')] = GRAVITY
AT_REST.setflags(write=False)
_PITCH = MEASUREMENTS.index('pitch')


def pitch_quaternion(pitch):
    """Return the ``(y, w)`` of the unit quaternion of a rotation ``pitch`` about y [rad]."""
    return math.sin(0.5 * pitch), math.cos(0.5 * pitch)


def quaternion_pitch(y, w):
    """Return the rotation about y of the quaternion ``(0, y, 0, w)`` [rad]."""
    return 2.0 * math.atan2(y, w)


def as_received(sample):
    """
    Return a sensor sample as the estimator gets it over ``sensors/imu``.

    The IMU carries the pitch as its orientation quaternion (:func:`pitch_quaternion`),
    read back by :func:`quaternion_pitch`: the round trip is not exact (a few 1e-17 rad),
    and the offline loop goes through it too, so that the lockstep graph and ``suspension
    simulate`` feed their estimators the same numbers, bit for bit. Every other value
    travels as the float64 it is.

    """
    received = np.array(sample, dtype=float)
    received[_PITCH] = quaternion_pitch(*pitch_quaternion(received[_PITCH]))
    return received


#: Noise parameter (of the suspension_plant table) for each measurement.
NOISE_PARAMETER = {
    'pitch': 'sensors.pitch_noise', 'pitch_rate': 'sensors.pitch_rate_noise',
    'accel_z': 'sensors.accel_noise',
    'deflection_front': 'sensors.deflection_noise', 'deflection_rear': 'sensors.deflection_noise',
    'deflection_rate_front': 'sensors.deflection_rate_noise',
    'deflection_rate_rear': 'sensors.deflection_rate_noise',
    'strut_force_front': 'sensors.strut_force_noise',
    'strut_force_rear': 'sensors.strut_force_noise',
    'road_force_front': 'sensors.force_noise', 'road_force_rear': 'sensors.force_noise',
    'actuator_force_front': 'sensors.strut_force_noise',
    'actuator_force_rear': 'sensors.strut_force_noise',
}

#: Smallest noise (standard deviation) an estimator assumes of each measurement, in its
#: unit: a noiseless sensor still has quantisation.
NOISE_FLOOR = {
    'pitch': 1e-6, 'pitch_rate': 1e-5, 'accel_z': 1e-4,             # [rad], [rad/s], [m/s^2]
    'deflection_front': 1e-6, 'deflection_rear': 1e-6,               # [m]
    'deflection_rate_front': 1e-5, 'deflection_rate_rear': 1e-5,     # [m/s]
    'strut_force_front': 0.1, 'strut_force_rear': 0.1,               # [N]
    'road_force_front': 0.1, 'road_force_rear': 0.1,                 # [N]
    'actuator_force_front': 0.1, 'actuator_force_rear': 0.1,         # [N]
}


def check_measurements(values, what):
    """
    Check that a mapping keyed by measurement name has exactly one entry per measurement.

    Parameters
    ----------
    values : mapping
        Measurement name -> value.
    what : str
        What the values are, for the error (``'NOISE_FLOOR'``).

    Raises
    ------
    ValueError
        Naming the measurements without an entry and the entries that are no measurement.

    """
    missing = [name for name in MEASUREMENTS if name not in values]
    unknown = sorted(set(values) - set(MEASUREMENTS))
    problems = ([f'no entry for {", ".join(missing)}'] if missing else []) + (
        [f'{", ".join(unknown)}: not a measurement'] if unknown else [])
    if problems:
        raise ValueError(f'{what}: ' + '; '.join(problems))


def by_measurement(values, what):
    """Return a mapping of measurement name to number as a vector in MEASUREMENTS order."""
    check_measurements(values, what)
    return np.array([values[name] for name in MEASUREMENTS], dtype=float)


@dataclass(frozen=True)
class SensorMatrices:
    """``y[k] = H_x x[k] + H_prev u[k-1] + H_now u[k]`` over :data:`MEASUREMENTS`."""

    H_x: np.ndarray
    H_prev: np.ndarray
    H_now: np.ndarray


def sensor_matrices(plant):
    """
    Build the sensor matrices of a :class:`~active_suspension.model.plant.VehiclePlant`.

    Returns
    -------
    SensorMatrices

    """
    model = plant.model
    vehicle = plant.vehicle
    n, m = model.nstates, model.ninputs
    road_columns = np.zeros(m, dtype=bool)
    road_columns[plant.road_columns] = True
    act_columns = np.zeros(m, dtype=bool)
    act_columns[plant.actuator_columns] = True

    def out(name):
        k = model.output_index(name)
        c, d = model.C[k].copy(), model.D[k].copy()
        if np.any(d[act_columns] != 0.0):
            raise ValueError(f'output {name} feeds the actuator force through directly')
        return c, d

    def now(name, scale=1.0):
        c, d = out(name)
        return scale * c, np.zeros(m), scale * d

    def zero():
        return np.zeros(n), np.zeros(m), np.zeros(m)

    def add(*terms):
        return tuple(sum(t[i] for t in terms) for i in range(3))

    def accel(name, scale=1.0):
        c, d = out(name)
        if np.any(d != 0.0):
            raise ValueError(f'output {name} depends on an input directly; no acceleration')
        return scale * (c @ model.A), scale * (c @ model.B), np.zeros(m)

    def road_input(axle, scale=1.0):
        row = np.zeros(m)
        row[model.input_index(plant.road_input_name(axle))] = scale
        return np.zeros(n), np.zeros(m), row

    l_, a_f, a_r = vehicle.wheelbase, vehicle.a_front, vehicle.a_rear
    rows = {}
    rows['pitch'] = add(now('z_rear', 1 / l_), now('z_front', -1 / l_))
    rows['pitch_rate'] = add(now('v_rear', 1 / l_), now('v_front', -1 / l_))
    rows['accel_z'] = add(accel('v_front', a_r / l_), accel('v_rear', a_f / l_))
    force_mode = plant.config.road_input == 'force'
    for k, axle in enumerate(AXLES):
        stiffness = vehicle.road_stiffness(axle)
        if vehicle.has_wheel(axle):
            lower_z, lower_v = now(f'z_wheel_{axle}'), now(f'v_wheel_{axle}')
            strut_correction = zero()
        elif force_mode:
            lower_z = road_input(axle, 1.0 / stiffness)     # z_road = F_road / K (Eq. 2)
            lower_v = zero()                                # the Norton form drops dz/dt
            strut_correction = road_input(axle, -1.0)       # network spring is to ground
        else:
            lower_z, lower_v = now(f'z_road_{axle}'), now(f'v_road_{axle}')
            strut_correction = zero()
        rows[f'deflection_{axle}'] = add(now(f'z_{axle}'), _negate(lower_z))
        rows[f'deflection_rate_{axle}'] = add(now(f'v_{axle}'), _negate(lower_v))
        strut = [now(f'F_spring_{axle}'), strut_correction]
        if f'F_damper_{axle}' in model.outputs:
            strut.append(now(f'F_damper_{axle}'))
        rows[f'strut_force_{axle}'] = add(*strut)
        road = [road_input(axle, 1.0 if force_mode else 0.0)]
        if not force_mode:
            damping = vehicle.b(axle, tire=vehicle.has_wheel(axle))
            road = [now(f'z_road_{axle}', stiffness), road_input(axle, damping)]
        rows[f'road_force_{axle}'] = add(*road)
        actuator = np.zeros(m)
        actuator[model.input_index(f'F_act_{axle}')] = 1.0
        rows[f'actuator_force_{axle}'] = (np.zeros(n), actuator, np.zeros(m))
    H = [np.array([rows[name][i] for name in MEASUREMENTS]) for i in range(3)]
    H[2][:, ~road_columns] = 0.0
    return SensorMatrices(*H)


def _negate(term):
    return tuple(-t for t in term)


def noise_levels(plant_params):
    """Return the noise (standard deviation) of each measurement, in MEASUREMENTS order."""
    return by_measurement({name: plant_params[parameter]
                           for name, parameter in NOISE_PARAMETER.items()}, 'NOISE_PARAMETER')


# Every measurement has its noise parameter and noise floor (checked once, at import).
check_measurements(NOISE_PARAMETER, 'NOISE_PARAMETER')
check_measurements(NOISE_FLOOR, 'NOISE_FLOOR')
