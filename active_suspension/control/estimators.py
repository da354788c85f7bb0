# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Estimators of the road (bump) force and of the vehicle's state, from the plant's sensors.

Both methods run the same steady-state Kalman filter on the plant model, with the road
inputs (``F_road`` or ``v_road`` per axle) appended to the state as random walks:

- ``direct`` (the seed paper): the road force is measured (the DAQ current sensor); the
  estimate *is* that measurement, and the filter also uses it for the state;
- ``observer``: the road force is not measured; it is estimated, with the state, from the
  IMU and suspension sensors alone (an unknown-input observer in Kalman form).

Each method is registered in :data:`ESTIMATORS` (:func:`register_estimator`): its name (the
estimator's ``method`` parameter), its factory, a summary, the parameters of its group
(``observer.*``) and whether it reads the road-force sensor. The bump_estimator parameter
table (:mod:`active_suspension.control.parameters`) and the README take the methods from it.

"""

from dataclasses import dataclass, field
from typing import Callable, Tuple

from active_suspension.control.gain_cache import (
    cache_directory, cache_key, load_gain, store_gain)
from active_suspension.model.sensors import (
    AT_REST, by_measurement, MEASUREMENTS, NOISE_FLOOR, sensor_matrices)
from active_suspension.params import Param
from active_suspension.vehicle import AXLES
import numpy as np

ROAD_FORCE_ROWS = [MEASUREMENTS.index(f'road_force_{a}') for a in AXLES]
ACTUATOR_ROWS = [MEASUREMENTS.index(f'actuator_force_{a}') for a in AXLES]

#: :data:`~active_suspension.model.sensors.NOISE_FLOOR` in MEASUREMENTS order.
_NOISE_FLOOR = by_measurement(NOISE_FLOOR, 'NOISE_FLOOR')


#: Process noise on every model state per step (model error), in the state's unit.
MODEL_NOISE = 1e-6

_GAINS = {}


def steady_state_gain(F, H, Q, R, tolerance=1e-11, max_iterations=200000):
    """
    Return the steady-state Kalman (filter-form) gain of ``x' = F x + w``, ``y = H x + v``.

    Notes
    -----
    Iterates the Riccati recursion ``P = F (P - P H^T S^-1 H P) F^T + Q`` from a large
    ``P`` until it settles. Unlike a direct DARE solver it copes with the marginal, weakly
    excited modes of the plant's integrated displacements (eigenvalue 1). Cached per model,
    in the process and on disk (:mod:`~active_suspension.control.gain_cache`).

    """
    key = cache_key(_iterated_gain, (F, H, Q, R), (tolerance, max_iterations))
    if key in _GAINS:
        return _GAINS[key]
    directory = cache_directory()
    gain = load_gain(directory, key, (F.shape[0], H.shape[0]))
    if gain is None:
        gain = _iterated_gain(F, H, Q, R, tolerance, max_iterations)
        store_gain(directory, key, gain)
    _GAINS[key] = gain
    return gain


def _iterated_gain(F, H, Q, R, tolerance, max_iterations):
    P = np.eye(F.shape[0])
    for iteration in range(max_iterations):
        S = H @ P @ H.T + R
        K = np.linalg.solve(S, H @ P).T
        updated = F @ (P - K @ H @ P) @ F.T + Q
        updated = 0.5 * (updated + updated.T)
        if iteration % 50 == 0:
            change = np.max(np.abs(updated - P)) / max(np.max(np.abs(updated)), 1e-300)
            if change < tolerance:
                P = updated
                break
        P = updated
    S = H @ P @ H.T + R
    return np.linalg.solve(S, H @ P).T


@dataclass(frozen=True)
class Estimate:
    """
    One step's estimate.

    Attributes
    ----------
    road_force : ndarray, shape (2,)
        Road force per axle (front, rear) [N].
    state : ndarray
        The plant model's state (names in ``KalmanEstimator.state_names``).
    body_displacement, body_velocity : ndarray, shape (2,)
        Body at the axles [m], [m/s].
    wheel_velocity : ndarray, shape (2,)
        Wheels [m/s] (zeros without wheels).
    road_velocity : ndarray, shape (2,)
        Rate of the road height under each axle [m/s], the filter's random-walk input when
        the road enters as a displacement (zeros in force mode).

    """

    road_force: np.ndarray
    state: np.ndarray
    body_displacement: np.ndarray
    body_velocity: np.ndarray
    wheel_velocity: np.ndarray
    road_velocity: np.ndarray = field(default_factory=lambda: np.zeros(2))

    def to_vector(self):
        """Pack into one vector (for delay lines): forces, z, v, wheel v, road v, state."""
        return np.concatenate([self.road_force, self.body_displacement, self.body_velocity,
                               self.wheel_velocity, self.road_velocity, self.state])

    @classmethod
    def from_vector(cls, vector):
        """Unpack :meth:`to_vector`'s vector."""
        v = np.asarray(vector, dtype=float)
        return cls(v[0:2], v[10:], v[2:4], v[4:6], v[6:8], v[8:10])

    @classmethod
    def zero(cls, nstates):
        """Return the estimate before any measurement: the car at rest on a flat road."""
        return cls.from_vector(np.zeros(10 + nstates))


@dataclass(frozen=True)
class EstimatorSpec:
    """
    The registration of an estimation method.

    Attributes
    ----------
    name : str
        The value of the estimator's ``method`` parameter.
    build : callable
        ``build(plant, estimator_params, noise)`` -> an object with ``update(sample)``
        returning an :class:`Estimate` (``noise``: per measurement, MEASUREMENTS order).
    summary : str
        What it does, in a few words (for the ``method`` parameter's description).
    reads_road_force : bool
        Whether it takes the road-force sensor (``road_force_*``) as the estimate.
    parameters : tuple of Param
        Its parameter group: the ``<name>.*`` parameters of the bump_estimator table.

    """

    name: str
    build: Callable
    summary: str
    reads_road_force: bool
    parameters: Tuple[Param, ...] = ()


#: Every estimation method by name, in registration order.
ESTIMATORS = {}


def register_estimator(spec):
    """
    Register an :class:`EstimatorSpec`.

    Raises
    ------
    ValueError
        A name registered twice, or a parameter outside the method's group (naming it).

    """
    if spec.name in ESTIMATORS:
        raise ValueError(f'method {spec.name!r}: registered twice')
    for param in spec.parameters:
        if not param.name.startswith(spec.name + '.'):
            raise ValueError(f'method {spec.name!r}: parameter {param.name!r} is not in its '
                             f'group {spec.name}.*')
    ESTIMATORS[spec.name] = spec
    return spec


def make_estimator(method, estimator_params, plant, noise=None):
    """
    Build the estimator ``method`` from the validated bump_estimator parameters.

    Raises
    ------
    ValueError
        ``'method: unknown method ...'`` for a name that is not registered.

    """
    spec = ESTIMATORS.get(method)
    if spec is None:
        raise ValueError(f'method: unknown method {method!r} (known: {", ".join(ESTIMATORS)})')
    return spec.build(plant, estimator_params, noise)


class KalmanEstimator:
    """
    Steady-state Kalman filter on the plant model with random-walk road inputs.

    Parameters
    ----------
    plant : VehiclePlant
        The model the filter runs on.
    method : str
        A registered method (:data:`ESTIMATORS`): its ``reads_road_force`` says whether the
        road force is measured (and passed through) or estimated.
    noise : ndarray, shape (len(MEASUREMENTS),)
        Standard deviation of each measurement's noise (floored by
        :data:`~active_suspension.model.sensors.NOISE_FLOOR`).
    road_rate : float
        Expected rate of change of the road input, per second (N/s in force mode, m/s^2 in
        displacement mode): the random walk's intensity, how fast the estimate may move.

    """

    def __init__(self, plant, method='direct', noise=None, road_rate=1e5):
        if method not in ESTIMATORS:
            raise ValueError(f'method: unknown method {method!r} '
                             f'(known: {", ".join(ESTIMATORS)})')
        self.plant, self.method = plant, method
        self.reads_road_force = ESTIMATORS[method].reads_road_force
        model, discrete = plant.model, plant.discrete
        n = model.nstates
        road, act = plant.road_columns, plant.actuator_columns
        H = sensor_matrices(plant)
        used = [k for k in range(len(MEASUREMENTS)) if k not in ACTUATOR_ROWS and
                (self.reads_road_force or k not in ROAD_FORCE_ROWS)]
        self._used = used
        # Augmented state [x; r]: x' = Ad x + B_r r + B_a a, r' = r.
        F = np.zeros((n + 2, n + 2))
        F[:n, :n] = discrete.Ad
        F[:n, n:] = discrete.B0[:, road]
        F[n:, n:] = np.eye(2)
        G = np.zeros((n + 2, 2))
        G[:n] = discrete.B0[:, act]
        Hy = np.hstack([H.H_x, H.H_prev[:, road] + H.H_now[:, road]])[used]
        self._Ha = H.H_prev[:, act][used]
        noise = np.zeros(len(MEASUREMENTS)) if noise is None else np.asarray(noise, float)
        R = np.diag(np.maximum(noise, _NOISE_FLOOR)[used] ** 2)
        Q = np.zeros((n + 2, n + 2))
        Q[:n, :n] = MODEL_NOISE ** 2 * np.eye(n)
        Q[n:, n:] = (road_rate * plant.dt) ** 2 * np.eye(2)
        self.gain = steady_state_gain(F, Hy, Q, R)
        self._F, self._G, self._H = F, G, Hy
        self._n = n
        self.state_names = model.states
        self._xi = np.zeros(n + 2)
        self._started = False
        index = model.state_index
        self._z = [index(f'z_{a}') for a in AXLES]
        self._v = [model.output_index(f'v_{a}') for a in AXLES]
        self._C = model.C
        self._wheel = [model.output_index(f'v_wheel_{a}') if f'v_wheel_{a}' in model.outputs
                       else None for a in AXLES]
        self._road_z = [index(f'z_road_{a}') if f'z_road_{a}' in model.states else None
                        for a in AXLES]
        vehicle = plant.vehicle
        self._stiffness = np.array([vehicle.road_stiffness(a) for a in AXLES])
        self._damping = np.array([vehicle.b(a, tire=vehicle.has_wheel(a)) for a in AXLES])
        self._force_mode = plant.config.road_input == 'force'

    def update(self, measurement):
        """
        Take the sensor sample of one step (:data:`MEASUREMENTS` order), return the estimate.

        The actuator force in the sample (applied over the previous step) is the filter's
        known input; the prediction runs from the previous step's estimate. What the
        sensors read at rest (gravity on the accelerometer,
        :data:`~active_suspension.model.sensors.AT_REST`) comes off first: the filter's
        model is about static equilibrium.

        """
        y = np.asarray(measurement, dtype=float) - AT_REST
        applied = y[ACTUATOR_ROWS]
        if self._started:
            predicted = self._F @ self._xi + self._G @ applied
        else:
            predicted = self._xi
            self._started = True
        innovation = y[self._used] - self._H @ predicted - self._Ha @ applied
        self._xi = predicted + self.gain @ innovation
        x, road = self._xi[:self._n], self._xi[self._n:]
        road_velocity = np.zeros(2) if self._force_mode else road.copy()
        if self.reads_road_force:
            road_force = y[ROAD_FORCE_ROWS].copy()
        elif self._force_mode:
            road_force = road.copy()
        else:
            z_road = np.array([x[k] for k in self._road_z])
            road_force = self._stiffness * z_road + self._damping * road
        body_v = np.array([self._C[k, :self._n] @ x for k in self._v])
        wheel_v = np.array([0.0 if k is None else self._C[k, :self._n] @ x
                            for k in self._wheel])
        return Estimate(road_force, x.copy(), x[self._z].copy(), body_v, wheel_v, road_velocity)


def _kalman(method):
    def build(plant, estimator_params, noise):
        return KalmanEstimator(plant, method, noise, estimator_params['observer.road_rate'])
    return build


register_estimator(EstimatorSpec(
    'direct', _kalman('direct'), "the paper's DAQ current sensor, the measured road force",
    reads_road_force=True))
register_estimator(EstimatorSpec(
    'observer', _kalman('observer'),
    'a Kalman filter on the plant model from the IMU and suspension sensors alone',
    reads_road_force=False, parameters=(
        Param('observer.road_rate', float, 1e5,
              'Expected rate of change of the road input, the random walk of the observer '
              '[N/s, or m/s^2 for a displacement road]', 1e-6, 1e12, read_only=True),)))
