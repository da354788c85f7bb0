# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The road as the plant sees it over each step: samples for the sensors, forcing for the state.

A :class:`RoadInput` holds, for a run of ``T`` steps of a :class:`VehiclePlant`, the road at
the samples (height and rate under each axle at ``t[k]+``, what the sensors and the road
columns use) and the road's contribution to each step of the linear plant::

    x[k+1] = Ad x[k] + B_act F_act[k] + forcing[k]

with the actuator force held over the step (zero-order hold, as a real actuator command is).

"""

from dataclasses import dataclass

import numpy as np


@dataclass
class RoadInput:
    """
    The road of a run, per step.

    Attributes
    ----------
    t : ndarray, shape (T,)
        Sample times ``k dt`` [s].
    height, rate : ndarray, shape (T, 2)
        Road height [m] and rate [m/s] under (front, rear) at ``t[k]+``.
    forcing : ndarray, shape (T, n)
        The road's part of ``x[k+1]`` (last row zero: no step follows it).

    """

    t: np.ndarray
    height: np.ndarray
    rate: np.ndarray
    forcing: np.ndarray

    @property
    def steps(self):
        """Number of samples ``T``."""
        return len(self.t)


def sampled_road_input(plant, t, height, rate):
    """
    Return the :class:`RoadInput` of a road known only at its samples, held over each step.

    Parameters
    ----------
    plant : VehiclePlant
    t : ndarray, shape (T,)
    height, rate : ndarray, shape (T, 2)

    """
    height = np.asarray(height, dtype=float)
    rate = np.asarray(rate, dtype=float)
    forcing = plant.inputs(height, rate, np.zeros_like(height)) @ plant.discrete.B0.T
    forcing[-1] = 0.0
    return RoadInput(np.asarray(t, dtype=float), height, rate, forcing)


#: Nodes of the polynomial hold on [0, 1]: the road input over a step (or over a piece of a
#: step between breakpoints) is the cubic through its values at the four Gauss-Legendre
#: points. Exact for piecewise-linear and piecewise-cubic roads; for a smooth road it is
#: integrated with the Gauss-Legendre order (the error of a sinusoid of angular frequency
#: w over a step h is of order (w h)^8 1e-10, below 1e-12 of its amplitude up to w h = 0.6).
HOLD_NODES = 0.5 * (np.polynomial.legendre.leggauss(4)[0] + 1.0)

#: Degree of the polynomial hold.
HOLD_DEGREE = len(HOLD_NODES) - 1

_VANDERMONDE_INVERSE = np.linalg.inv(np.vander(HOLD_NODES, HOLD_DEGREE + 1, increasing=True))


class RoadHold:
    """
    The exact response of a plant to a polynomial road input over an interval.

    For an interval of length ``L`` and the road inputs (one column per axle) given as
    ``u(s) = sum_j c_j (s / L)^j``, ``0 <= s <= L``, :meth:`matrices` returns
    ``E = expm(A L)`` and ``G_j = int_0^L expm(A (L - s)) B_road (s / L)^j ds`` from one
    matrix exponential of the block ``[[A, B_road, 0..], [0, 0, I, ..], ...]`` (a chain of
    integrators carries the polynomial), balanced first.

    """

    def __init__(self, plant):
        from active_suspension.model.limits import expm
        self._expm = expm
        model = plant.model
        self.n = model.nstates
        self._A = model.A
        self.B = model.B[:, plant.road_columns]
        self.width = self.B.shape[1]
        self._cache = {}

    def matrices(self, length):
        """Return ``(E, [G_0, .., G_3])`` for an interval of ``length`` [s]."""
        key = float(length)
        found = self._cache.get(key)
        if found is not None:
            return found
        from scipy.linalg import matrix_balance
        n, w, p = self.n, self.width, HOLD_DEGREE + 1
        size = n + p * w
        block = np.zeros((size, size))
        block[:n, :n] = self._A
        block[:n, n:n + w] = self.B
        for j in range(p - 1):
            block[n + j * w:n + (j + 1) * w, n + (j + 1) * w:n + (j + 2) * w] = np.eye(w)
        balanced, (scale, _) = matrix_balance(block * key, permute=False, separate=True)
        phi = self._expm(balanced) * (scale[:, None] / scale[None, :])
        E = phi[:n, :n]
        factorial = 1.0
        G = []
        for j in range(p):
            factorial *= max(j, 1)
            # phi[:n, chain j] = int expm(A (L - s)) B s^j / j! ds
            G.append(phi[:n, n + j * w:n + (j + 1) * w] * (factorial / key ** j))
        found = self._cache[key] = (E, G)
        if len(self._cache) > 4096:
            self._cache.clear()
        return found


def road_input(plant, profile, speed, wheelbase, initial_distance, duration):
    """
    Return the exact :class:`RoadInput` of a run at constant ``speed`` over ``profile``.

    Parameters
    ----------
    plant : VehiclePlant
    profile : RoadProfile
        The road (:mod:`active_suspension.road`), with its breakpoints.
    speed : float
        Constant speed [m/s], > 0.
    wheelbase : float
        Front to rear axle [m]; the rear axle is that far behind the front one.
    initial_distance : float
        Distance of the front axle at ``t = 0`` [m].
    duration : float
        Simulated time [s]; ``T = round(duration / dt) + 1`` samples.

    Notes
    -----
    Between breakpoints the model's road input (``K z`` in ``road_input='force'``, the
    road's rate ``v dz/dx`` in ``'displacement'``) is integrated with the polynomial hold
    of :class:`RoadHold`. A step with breakpoints inside is split at each; at a jump of
    the height the displacement input is a Dirac impulse of area the jump, so the states
    jump by ``B_road jump`` (through a tire or suspension damper, the impulse a height step
    is); in force mode the force jumps and the states do not. A breakpoint within
    :data:`~active_suspension.road.profiles.EDGE_TOLERANCE` of a sample is on it: it
    ends the step before (the sample at ``t[k]`` is the road after it, the profiles'
    intervals being half-open).

    """
    from active_suspension.road.profiles import EDGE_TOLERANCE
    dt = plant.dt
    steps = int(round(duration / dt)) + 1
    t = np.arange(steps) * dt
    speed = float(speed)
    if not speed > 0.0:
        raise ValueError(f'speed must be positive for an exact road, got {speed}')
    starts = initial_distance - np.array([0.0, wheelbase])           # per axle at t = 0
    distances = initial_distance + speed * t
    axle_distances = np.stack([distances, distances - wheelbase], axis=1)       # (T, 2)
    height, slope = profile.sample(axle_distances)
    rate = slope * speed
    force_mode = plant.config.road_input == 'force'
    gain = (np.array([plant.vehicle.road_stiffness(a) for a in ('front', 'rear')])
            if force_mode else None)

    def model_input(where):
        """Return the model's road inputs at axle distances ``where`` (..., 2, nodes)."""
        values_height, values_slope = profile.sample(where)
        return values_height * gain[:, None] if force_mode else values_slope * speed

    hold = RoadHold(plant)
    E, G = hold.matrices(dt)
    n = plant.model.nstates
    offsets = speed * dt * HOLD_NODES                               # (4,) [m]
    nodes = axle_distances[:-1, :, None] + offsets                  # (T-1, 2, 4)
    values = model_input(nodes)
    coefficients = values @ _VANDERMONDE_INVERSE.T                  # (T-1, 2, 4)
    forcing = np.zeros((steps, n))
    for j, G_j in enumerate(G):
        forcing[:-1] += coefficients[:, :, j] @ G_j.T
    tolerance = EDGE_TOLERANCE / speed
    interior = {}
    span = speed * dt * (steps - 1)
    for axle in range(2):
        positions, jumps = profile.breakpoints(starts[axle], starts[axle] + span)
        for position, jump in zip(positions, jumps):
            tau = (position - starts[axle]) / speed
            k = int(np.floor(tau / dt))
            sigma = tau - k * dt
            if sigma > dt - tolerance:
                k, sigma = k + 1, 0.0
            if sigma < tolerance:
                if not force_mode and jump != 0.0 and 1 <= k < steps:
                    forcing[k - 1] += hold.B[:, axle] * jump        # at the end of step k-1
                continue
            if 0 <= k < steps - 1:
                interior.setdefault(k, []).append((sigma, axle, jump))
    for k, events in interior.items():
        forcing[k] = _split_step(hold, model_input, axle_distances[k], speed, dt, events,
                                 tolerance, force_mode)
    return RoadInput(t, height, rate, forcing)


def _split_step(hold, model_input, where, speed, dt, events, tolerance, force_mode):
    """Return the road's part of one step with breakpoints inside, piece by piece."""
    events.sort()
    cuts = []
    for sigma, axle, jump in events:
        if cuts and sigma - cuts[-1][0] < tolerance:
            cuts[-1][1].append((axle, jump))
        else:
            cuts.append((sigma, [(axle, jump)]))
    x = np.zeros(hold.n)
    start = 0.0
    for end, jumps in cuts + [(dt, [])]:
        length = end - start
        if length > 0.0:
            E, G = hold.matrices(length)
            nodes = where[:, None] + speed * (start + length * HOLD_NODES)      # (2, 4)
            coefficients = model_input(nodes) @ _VANDERMONDE_INVERSE.T          # (2, 4)
            x = E @ x
            for j, G_j in enumerate(G):
                x += G_j @ coefficients[:, j]
        if not force_mode:
            for axle, jump in jumps:
                x += hold.B[:, axle] * jump
        start = end
    return x
