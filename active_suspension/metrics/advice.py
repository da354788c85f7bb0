# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
A speed advice from the road ahead: the highest speed whose predicted ride stays comfortable.

:class:`SpeedAdvisor` takes the previewed road, ``x`` [m] ahead of the mass centre and its
height ``z`` [m] (the arrays of a ``road/preview`` message, the road's frame at the capture
time), and drives the vehicle's linear model
(:class:`~active_suspension.model.plant.VehiclePlant`, the passive car: no actuator force)
over it at every candidate speed at once, vectorised over the speeds:

1. the road under each axle at ``t = k dt``: the front axle at ``x = a_front + v t``, the
   rear at ``x = -a_rear + v t``, linear between the previewed points and held at the
   first and last point's height outside them (behind the preview: the road the rear axle
   stands on; beyond it: unknown, taken as level);
2. the model from rest on the road under the axles at ``t = 0`` (its static equilibrium
   there; with ``lookback``, from rest that far behind, over the road remembered, so that
   the body's motion from the road just driven is in the prediction), stepped exactly
   with the road held over each step (zero-order hold), at every speed until the slowest
   candidate's rear axle has left the previewed stretch and one ``window`` more: every
   speed is judged on the same stretch of road (its end cut where the slowest would need
   more than ``max_horizon`` to reach it);
3. the vertical acceleration at the mass centre as the mean over each step (what the
   comfort measures of :mod:`.summary` weight), weighted with the causal Wk filter
   (:func:`~active_suspension.metrics.weighting.weighting_sos`);
4. the measure: the largest running r.m.s. over ``window`` (1 s, the ride monitor's and
   ISO 2631-1's MTVV integration time), with the ride before ``t = 0`` taken as still.

The advice is the highest candidate speed whose measure is at most ``limit`` (0.315 m/s^2
by default, ISO 2631-1 Annex C: "not uncomfortable"), or the lowest candidate when none is.

Why from rest and not from the current state estimate: the car's motion now decays whatever
speed it drives at (the linear response is the sum of that free response and the road's),
so it cannot change which speed the road ahead allows; from rest, the advice depends on the
road ahead only, the same road gives the same advice, and no estimate of a closed loop (with
its controller, which the passive model leaves out) enters. The passive model is the
conservative choice: the package's laws lower the weighted acceleration (0.65-0.88 of
passive, README), so a car with its active system on rides below the limit at the advice.

"""

from dataclasses import dataclass
import math

from active_suspension.metrics.ride_fields import COMFORT_LIMIT
from active_suspension.metrics.weighting import weighting_sos
import numpy as np
from scipy import signal


@dataclass(frozen=True)
class AdviceConfig:
    """
    What the advice looks for, and how finely.

    Parameters
    ----------
    limit : float
        Comfort limit on the predicted measure [m/s^2].
    min_speed, max_speed : float
        The range of the advice [m/s].
    speed_step : float
        Spacing of the candidate speeds from ``max_speed`` down [m/s].
    dt : float
        Step of the prediction [s].
    window : float
        Running r.m.s. window of the measure [s].
    max_horizon : float
        Longest time the slowest candidate's rear axle drives on the preview [s]: the
        stretch judged ends there (a bound on the work of one advice).
    lookback : float
        Distance [m] behind their present place where the axles start from rest: the
        motion the road just driven left in the body, at each candidate speed (the preview
        must then reach ``lookback`` behind the rear axle: the road remembered); only the
        windows that end after the axles reach their present place count. 0: from rest
        where they are.

    """

    limit: float = COMFORT_LIMIT
    min_speed: float = 2.0
    max_speed: float = 30.0
    speed_step: float = 0.5
    dt: float = 0.002
    window: float = 1.0
    max_horizon: float = 20.0
    lookback: float = 0.0

    def __post_init__(self):
        if not (isinstance(self.lookback, (int, float)) and math.isfinite(self.lookback)
                and self.lookback >= 0.0):
            raise ValueError(f'lookback must be a number >= 0, got {self.lookback!r}')
        for name in ('limit', 'min_speed', 'max_speed', 'speed_step', 'dt', 'window',
                     'max_horizon'):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                    not math.isfinite(value) or value <= 0.0:
                raise ValueError(f'{name} must be a positive number, got {value!r}')
        if self.min_speed > self.max_speed:
            raise ValueError(f'min_speed {self.min_speed} is above max_speed {self.max_speed}')

    def speeds(self):
        """Return the candidate speeds, ascending: ``max_speed`` down by ``speed_step``."""
        count = int(math.floor((self.max_speed - self.min_speed) / self.speed_step + 1e-9))
        speeds = self.max_speed - self.speed_step * np.arange(count + 1)
        if speeds[-1] > self.min_speed * (1.0 + 1e-12):
            speeds = np.append(speeds, self.min_speed)
        return speeds[::-1].copy()


@dataclass(frozen=True)
class Prediction:
    """
    The predicted ride at each candidate speed.

    Attributes
    ----------
    speeds : ndarray, shape (N,)
        Candidate speeds [m/s].
    t : ndarray, shape (K,)
        Times of the step means (the middle of each step) [s].
    accel, weighted : ndarray, shape (K, N)
        Mean vertical acceleration of the mass centre over each step and its Wk-weighted
        value [m/s^2].
    measure : ndarray, shape (N,)
        Largest running r.m.s. of ``weighted`` over the window [m/s^2].

    """

    speeds: np.ndarray
    t: np.ndarray
    accel: np.ndarray
    weighted: np.ndarray
    measure: np.ndarray


@dataclass(frozen=True)
class Advice:
    """
    A speed advice.

    Attributes
    ----------
    speed : float
        The advised speed [m/s].
    measure : float
        The predicted measure at it [m/s^2].
    comfortable : bool
        Whether it is within the limit (False: even ``min_speed`` is not, and it is
        advised).
    prediction : Prediction
        What it was chosen from.

    """

    speed: float
    measure: float
    comfortable: bool
    prediction: Prediction


class SpeedAdvisor:
    """
    The speed advice of a vehicle over the previewed road.

    Parameters
    ----------
    plant : VehiclePlant
        The vehicle; its continuous linear model is discretised at ``config.dt``.
    config : AdviceConfig

    """

    def __init__(self, plant, config=AdviceConfig()):
        self.plant, self.config = plant, config
        model = plant.model
        vehicle = plant.vehicle
        self._discrete = model.discretize(config.dt)
        l_ = vehicle.wheelbase
        self.axle_offsets = np.array([vehicle.a_front, -vehicle.a_rear])
        self._v_center = (vehicle.a_rear * model.C[model.output_index('v_front')]
                          + vehicle.a_front * model.C[model.output_index('v_rear')]) / l_
        self._sos = weighting_sos('Wk', 1.0 / config.dt)
        self.speeds = config.speeds()

    def stretch(self, x, z, speeds):
        """
        Return the previewed stretch every candidate speed is judged on, and the steps.

        The stretch ends where the preview does, or earlier where the slowest candidate's
        rear axle would not reach it within ``max_horizon``; the prediction runs until the
        slowest rear axle has left it and one ``window`` more.

        Returns
        -------
        x, z : ndarray
            The stretch: the preview's points up to its end (and the end point).
        steps : int
            Samples of the prediction.

        """
        x, z = _preview(x, z)
        slowest = float(np.min(speeds))
        end = min(x[-1], slowest * self.config.max_horizon + self.axle_offsets[1])
        if end < x[-1]:
            keep = x < end
            z_end = np.interp(end, x, z)
            x, z = np.append(x[keep], end), np.append(z[keep], z_end)
            if x.size < 2:
                x, z = np.array([end - 1.0, end]), np.array([z_end, z_end])
        horizon = (end - self.axle_offsets[1] + self.config.lookback) / slowest + \
            self.config.window
        return x, z, int(math.ceil(max(horizon, 0.0) / self.config.dt)) + 2

    def road_inputs(self, x, z, speeds, steps):
        """
        Return the road under the axles and the model inputs at every step and speed.

        Returns
        -------
        height, rate : ndarray, shape (steps, N, 2)
            Road height [m] and rate [m/s] under (front, rear).
        u : ndarray, shape (steps, N, m)
            The model's inputs (no actuator force).

        """
        t = np.arange(steps) * self.config.dt
        where = self.axle_offsets[None, None, :] - self.config.lookback + \
            (t[:, None] * speeds[None, :])[:, :, None]
        height = np.interp(where, x, z)
        slope = np.interp(where, x, np.gradient(z, x)) * ((where >= x[0]) & (where <= x[-1]))
        rate = slope * speeds[None, :, None]
        return height, rate, self.plant.inputs(height, rate, np.zeros_like(height))

    def predict(self, x, z, speeds=None):
        """
        Predict the ride over the previewed road at each speed (see the module).

        Parameters
        ----------
        x, z : array_like, shape (P,)
            The preview: distances ahead of the mass centre [m], increasing, and road
            heights [m]; at least two points, finite.
        speeds : array_like, optional
            Candidate speeds [m/s] (default: the configuration's).

        Returns
        -------
        Prediction

        """
        speeds = self.speeds if speeds is None else np.atleast_1d(np.asarray(speeds, float))
        x, z, steps = self.stretch(x, z, speeds)
        _, _, u = self.road_inputs(x, z, speeds, steps)
        discrete = self._discrete
        Ad_T, B0_T = discrete.Ad.T, discrete.B0.T
        forcing = u @ B0_T
        state = self._equilibrium(u[0])
        v_center = np.empty((steps, speeds.size))
        for k in range(steps):
            v_center[k] = state @ self._v_center
            state = state @ Ad_T + forcing[k]
        accel = np.diff(v_center, axis=0) / self.config.dt
        weighted = signal.sosfilt(self._sos, accel, axis=0)
        window = max(1, int(round(self.config.window / self.config.dt)))
        cumulative = np.concatenate([np.zeros((1, speeds.size)),
                                     np.cumsum(weighted ** 2, axis=0)])
        start = np.maximum(np.arange(1, accel.shape[0] + 1) - window, 0)
        mean_square = (cumulative[1:] - cumulative[start]) / window
        # only the windows ending once the axles are back at their present place
        arrival = self.config.lookback / speeds / self.config.dt
        mean_square = np.where(np.arange(accel.shape[0])[:, None] + 1 >= arrival[None, :],
                               mean_square, 0.0)
        measure = np.sqrt(np.max(mean_square, axis=0))
        t = (np.arange(accel.shape[0]) + 0.5) * self.config.dt
        return Prediction(speeds, t, accel, weighted, measure)

    def _equilibrium(self, u0):
        """Return the states (N, n) at rest under the inputs ``u0`` (N, m): A x + B u0 = 0."""
        model = self.plant.model
        rhs = -(u0 @ model.B.T).T
        solution, *_ = np.linalg.lstsq(model.A, rhs, rcond=None)
        return solution.T

    def advise(self, x, z):
        """
        Return the :class:`Advice` over the previewed road ``x``, ``z`` (see :meth:`predict`).

        Raises
        ------
        ValueError
            For a preview that is not finite, has fewer than two points or whose ``x`` does
            not increase.

        """
        prediction = self.predict(x, z)
        ok = prediction.measure <= self.config.limit
        if np.any(ok):
            index = int(np.flatnonzero(ok)[-1])
        else:
            index = 0
        return Advice(float(prediction.speeds[index]), float(prediction.measure[index]),
                      bool(ok[index]), prediction)


def _preview(x, z):
    """Return the preview as float arrays, or raise ValueError naming the problem."""
    x = np.asarray(x, dtype=float)
    z = np.asarray(z, dtype=float)
    if x.ndim != 1 or x.shape != z.shape:
        raise ValueError(f'preview: x and z must be 1-D of one length, got {x.shape}, {z.shape}')
    if x.size < 2:
        raise ValueError(f'preview: at least 2 points needed, got {x.size}')
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(z))):
        raise ValueError('preview: non-finite point')
    if not np.all(np.diff(x) > 0.0):
        raise ValueError('preview: x must increase strictly')
    return x, z
