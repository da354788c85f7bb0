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

from dataclasses import dataclass, field

from active_suspension.network.model import Response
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
    coefficients : ndarray, shape (T, 2, 4), optional
        The model's road inputs over step k (per axle) as ``sum_j c_j (s / dt)^j``,
        ``0 <= s < dt``: the polynomial hold (:class:`RoadHold`). None for a road held
        from its samples (then ``c_0`` is the sample and the rest zero).
    end_jumps : ndarray, shape (T, 2), optional
        Height jumps at the end of step k (``t[k+1]``) that move the states (a
        displacement road; zero in force mode, where only the force jumps).
    pieces : dict, optional
        Steps with breakpoints inside: step -> list of ``(start, length, coefficients
        (2, 4) over the piece, jumps (2,) at its end)``.

    """

    t: np.ndarray
    height: np.ndarray
    rate: np.ndarray
    forcing: np.ndarray
    coefficients: np.ndarray = None
    end_jumps: np.ndarray = None
    pieces: dict = field(default_factory=dict)

    def __post_init__(self):
        """Fill the polynomial of a road held from its samples."""
        if self.coefficients is None:
            self.coefficients = np.zeros((len(self.t), 2, HOLD_DEGREE + 1))
        if self.end_jumps is None:
            self.end_jumps = np.zeros((len(self.t), 2))

    @property
    def steps(self):
        """Return the number of samples ``T``."""
        return len(self.t)

    def step_pieces(self, k, dt):
        """Return the pieces of step k: ``[(start, length, coefficients, jumps at end)]``."""
        found = self.pieces.get(k)
        if found is not None:
            return found
        return [(0.0, dt, self.coefficients[k], self.end_jumps[k])]

    def end_inputs(self):
        """Return the road inputs (T, 2) at the end of every step, before a jump there."""
        ends = np.sum(self.coefficients, axis=-1)
        for k, pieces in self.pieces.items():
            ends[k] = np.sum(pieces[-1][2], axis=-1)
        return ends

    def end_input(self, k, dt):
        """Return the road inputs (2,) at the end of step k, before a jump there."""
        return np.sum(self.step_pieces(k, dt)[-1][2], axis=-1)


#: Steps of a run's road that a :class:`RoadBlocks` computes at a time (about 0.4 MB).
ROAD_BLOCK = 1000


class RoadBlocks:
    """
    The road of a run step by step, as a :class:`RoadInput` gives it, in memory flat in the run.

    ``height[k]``, ``rate[k]``, ``forcing[k]`` and :meth:`step_pieces` are those of the
    whole run's :func:`road_input`, computed ``block`` steps at a time as the run reaches
    them (the whole run's holds about 400 bytes a step: a day at 1 kHz would be 35 GB).
    ``arguments`` are :func:`road_input`'s. Bit for bit where a sample depends only on its
    own distance; an ISO 8608 road to the rounding of its anchors (5e-13 of the peak).

    """

    def __init__(self, *arguments, block=ROAD_BLOCK):
        self.arguments, self.block = arguments, int(block)
        plant, duration = arguments[0], arguments[-1]
        self.steps = int(round(duration / plant.dt)) + 1
        self._first, self._rows = None, None
        self.height, self.rate, self.forcing = (_BlockRows(self, name)
                                                for name in ('height', 'rate', 'forcing'))

    def rows(self, k):
        """Return the block of step ``k`` (a :class:`RoadInput`) and ``k``'s row in it."""
        if self._rows is None or not 0 <= k - self._first < self._rows.steps:
            self._first = first = k - k % self.block
            self._rows = road_input(*self.arguments, first=first, stop=first + self.block)
        return self._rows, k - self._first

    def step_pieces(self, k, dt):
        """Return the pieces of step k (see :meth:`RoadInput.step_pieces`)."""
        rows, i = self.rows(k)
        found = rows.pieces.get(k)
        if found is not None:
            return found
        return [(0.0, dt, rows.coefficients[i], rows.end_jumps[i])]


class _BlockRows:
    # One array of a RoadBlocks, by step index.
    def __init__(self, blocks, name):
        self.blocks, self.name = blocks, name

    def __getitem__(self, k):
        rows, i = self.blocks.rows(k)
        return getattr(rows, self.name)[i]


def configured_road(plant, road_params, duration, block=None):
    """
    Return the road of a run of ``plant`` from validated road_profile parameters.

    The profile they configure at their constant ``speed`` (:func:`road_input`); what
    ``suspension simulate`` and the lockstep plant node both integrate. With ``block``
    [steps], as :class:`RoadBlocks` (the node's: its memory does not grow with the run).

    """
    from active_suspension.road import profile_from_params
    arguments = (plant, profile_from_params(road_params), road_params['speed'],
                 road_params['wheelbase'], road_params['initial_distance'], duration)
    if block is not None:
        return RoadBlocks(*arguments, block=block)
    return road_input(*arguments)


def road_problem(road_params, plant_params):
    """
    Return why a road cannot drive a plant as configured, ``(key, text)``, or None.

    The road's wheelbase must be the vehicle's ``a_front + a_rear``, and an exact road
    needs the constant ``speed`` (``speed_source`` parameter).

    """
    wheelbase = plant_params['vehicle.a_front'] + plant_params['vehicle.a_rear']
    if not np.isclose(road_params['wheelbase'], wheelbase, rtol=1e-9, atol=0.0):
        return 'wheelbase', (f'{road_params["wheelbase"]:g} m differs from the vehicle\'s '
                             f'a_front + a_rear = {wheelbase:g} m (suspension_plant)')
    if road_params['speed_source'] != 'parameter':
        return 'speed_source', (f'{road_params["speed_source"]!r}: the offline simulator '
                                "drives at the constant 'speed'; use 'parameter'")
    return None


def linear_hold(plant, height, next_height):
    """
    Return the hold coefficients (..., 2, 4) of a road linear between two samples.

    The height goes straight from ``height`` at ``t[k]`` to ``next_height`` at ``t[k+1]``:
    in force mode ``K z`` is that line, in displacement mode the rate is its slope
    ``(z[k+1] - z[k]) / dt``, constant over the step. How a plant takes a road that comes
    only as samples (``road_model: linear``).

    """
    height = np.asarray(height, dtype=float)
    step = np.asarray(next_height, dtype=float) - height
    coefficients = np.zeros(height.shape + (HOLD_DEGREE + 1,))
    if plant.config.road_input == 'force':
        gain = np.array([plant.vehicle.road_stiffness(a) for a in ('front', 'rear')])
        coefficients[..., 0] = gain * height
        coefficients[..., 1] = gain * step
    else:
        coefficients[..., 0] = step / plant.dt
    return coefficients


def hold_forcing(plant, coefficients):
    """Return the road's part of a whole step (n,) under hold ``coefficients`` (2, 4)."""
    _, _, G = RoadHold.of(plant).matrices(plant.dt)
    forcing = np.zeros(plant.model.nstates)
    for j, G_j in enumerate(G):
        forcing += G_j @ coefficients[..., j]
    return forcing


def linear_road_input(plant, t, height, rate):
    """
    Return the :class:`RoadInput` of a road known at its samples, linear between them.

    ``rate`` is what the samples say (the sensors' road columns); the road between two
    samples is :func:`linear_hold`'s, exact for a road that is piecewise linear with its
    kinks on the samples.

    """
    height = np.asarray(height, dtype=float)
    coefficients = np.zeros((len(height), 2, HOLD_DEGREE + 1))
    coefficients[:-1] = linear_hold(plant, height[:-1], height[1:])
    forcing = np.zeros((len(height), plant.model.nstates))
    for k in range(len(height) - 1):        # step by step, as the plant node does
        forcing[k] = hold_forcing(plant, coefficients[k])
    return RoadInput(np.asarray(t, dtype=float), height, np.asarray(rate, dtype=float),
                     forcing, coefficients)


def sampled_road_input(plant, t, height, rate):
    """
    Return the :class:`RoadInput` of a road known only at its samples, held over each step.

    Parameters
    ----------
    plant : VehiclePlant
        The plant the road drives.
    t : ndarray, shape (T,)
        Sample times [s].
    height, rate : ndarray, shape (T, 2)
        Road height [m] and rate [m/s] under (front, rear) at the samples.

    """
    height = np.asarray(height, dtype=float)
    rate = np.asarray(rate, dtype=float)
    u = plant.inputs(height, rate, np.zeros_like(height))
    forcing = u @ plant.discrete.B0.T
    forcing[-1] = 0.0
    coefficients = np.zeros((len(height), 2, HOLD_DEGREE + 1))
    coefficients[:, :, 0] = u[:, plant.road_columns]
    coefficients[-1] = 0.0
    return RoadInput(np.asarray(t, dtype=float), height, rate, forcing, coefficients)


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
        self.B_act = model.B[:, plant.actuator_columns]
        self.road_columns = list(plant.road_columns)
        self.actuator_columns = list(plant.actuator_columns)
        self.width = self.B.shape[1]
        self._cache = {}
        #: Other matrices derived from the hold, by key (the work forms of a step).
        self.cache = {}

    @classmethod
    def of(cls, plant):
        """Return the plant's hold (built once per plant)."""
        found = getattr(plant, '_road_hold', None)
        if found is None:
            found = plant._road_hold = cls(plant)
        return found

    def matrices(self, length):
        """
        Return ``(E, G_act, [G_0, .., G_3])`` for an interval of ``length`` [s].

        ``G_act = int_0^L expm(A (L - s)) B_act ds`` holds the actuator force.

        """
        key = float(length)
        found = self._cache.get(key)
        if found is not None:
            return found
        from scipy.linalg import matrix_balance
        n, w, p = self.n, self.width, HOLD_DEGREE + 1
        a = self.B_act.shape[1]
        chain = n + a
        size = chain + p * w
        block = np.zeros((size, size))
        block[:n, :n] = self._A
        block[:n, n:chain] = self.B_act
        block[:n, chain:chain + w] = self.B
        for j in range(p - 1):
            block[chain + j * w:chain + (j + 1) * w,
                  chain + (j + 1) * w:chain + (j + 2) * w] = np.eye(w)
        balanced, (scale, _) = matrix_balance(block * key, permute=False, separate=True)
        phi = self._expm(balanced) * (scale[:, None] / scale[None, :])
        E = phi[:n, :n]
        factorial = 1.0
        G = []
        for j in range(p):
            factorial *= max(j, 1)
            # phi[:n, chain j] = int expm(A (L - s)) B s^j / j! ds
            G.append(phi[:n, chain + j * w:chain + (j + 1) * w] * (factorial / key ** j))
        found = self._cache[key] = (E, phi[:n, n:chain], G)
        if len(self._cache) > 4096:
            self._cache.clear()
        return found


def breakpoint_step(distance, speed, dt, tolerance):
    """
    Return the step ``k`` a breakpoint ``distance`` ahead of a wheel's start falls in.

    And its time into the step ``sigma``; one within ``tolerance`` [s] of the step's end is
    at the start of the next one (``sigma`` 0).

    """
    tau = distance / speed
    k = int(np.floor(tau / dt))
    sigma = tau - k * dt
    if sigma > dt - tolerance:
        k, sigma = k + 1, 0.0
    return k, sigma


def road_input(plant, profile, speed, wheelbase, initial_distance, duration, first=0,
               stop=None):
    """
    Return the exact :class:`RoadInput` of a run at constant ``speed`` over ``profile``.

    Parameters
    ----------
    plant : VehiclePlant
        The plant the road drives.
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
    first, stop : int, optional
        Only the samples ``first <= k < stop`` of the run (default all): those rows of the
        whole run's road (:class:`RoadBlocks`).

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
    first = int(first)
    stop = steps if stop is None else min(int(stop), steps)
    last = min(stop + 1, steps)     # the rows, and the sample that ends the last one's step
    t = np.arange(first, last) * dt
    speed = float(speed)
    if not speed > 0.0:
        raise ValueError(f'speed must be positive for an exact road, got {speed}')
    starts = initial_distance - np.array([0.0, wheelbase])           # per axle at t = 0
    distances = initial_distance + speed * t
    axle_distances = np.stack([distances, distances - wheelbase], axis=1)       # (T, 2)
    offsets = speed * dt * np.concatenate([[0.0], HOLD_NODES])              # (5,) [m]
    heights, slopes = profile.sample_offsets(axle_distances, offsets)      # (T, 2, 5)
    height, rate = heights[:, :, 0], slopes[:, :, 0] * speed
    force_mode = plant.config.road_input == 'force'
    gain = (np.array([plant.vehicle.road_stiffness(a) for a in ('front', 'rear')])
            if force_mode else None)

    def model_input(where):
        """Return the model's road inputs at axle distances ``where`` (..., 2, nodes)."""
        values_height, values_slope = profile.sample(where)
        return values_height * gain[:, None] if force_mode else values_slope * speed

    hold = RoadHold.of(plant)
    _, _, G = hold.matrices(dt)
    n = plant.model.nstates
    values = (heights[:-1, :, 1:] * gain[:, None] if force_mode
              else slopes[:-1, :, 1:] * speed)                      # (T-1, 2, 4)
    coefficients = values @ _VANDERMONDE_INVERSE.T                  # (T-1, 2, 4)
    coefficients = np.concatenate([coefficients, np.zeros((1, 2, HOLD_DEGREE + 1))])
    rows = last - first
    end_jumps = np.zeros((rows, 2))
    forcing = np.zeros((rows, n))
    for j, G_j in enumerate(G):
        forcing[:-1] += coefficients[:-1, :, j] @ G_j.T
    tolerance = EDGE_TOLERANCE / speed
    interior = {}
    span = speed * dt * (steps - 1)
    for axle in range(2):
        # the breakpoints of the run that fall on these rows' steps (a step's margin either
        # side: one within the tolerance of a sample belongs to the step before or after)
        low = starts[axle] + speed * dt * max(first - 1, 0)
        high = starts[axle] + min(speed * dt * last, span)
        positions, jumps = profile.breakpoints(low, high)
        for position, jump in zip(positions, jumps):
            k, sigma = breakpoint_step(position - starts[axle], speed, dt, tolerance)
            if sigma < tolerance:
                if not force_mode and jump != 0.0 and 1 <= k < steps and first < k < last:
                    end_jumps[k - 1 - first, axle] += jump          # at the end of step k-1
                continue
            if 0 <= k < steps - 1 and first <= k < last - 1:
                interior.setdefault(k, []).append((sigma, axle, jump))
    pieces = {}
    for k, events in interior.items():
        pieces[k] = _split_step(model_input, axle_distances[k - first], speed, dt, events,
                                tolerance, force_mode)
        pieces[k][-1] = pieces[k][-1][:3] + (end_jumps[k - first],)
    for i in np.flatnonzero(np.any(end_jumps != 0.0, axis=1)):
        if i + first not in pieces:
            forcing[i] += hold.B @ end_jumps[i]
    for k, step in pieces.items():
        x = np.zeros(n)
        for _, length, piece, jumps in step:
            E_piece, _, G_piece = hold.matrices(length)
            x = E_piece @ x
            for j, G_j in enumerate(G_piece):
                x += G_j @ piece[:, j]
            x += hold.B @ jumps
        forcing[k - first] = x
    rows = stop - first
    if first == 0 and rows == len(t):
        return RoadInput(t, height, rate, forcing, coefficients, end_jumps, pieces)
    return RoadInput(t[:rows], height[:rows].copy(), rate[:rows], forcing[:rows],
                     coefficients[:rows], end_jumps[:rows], pieces)


def _split_step(model_input, where, speed, dt, events, tolerance, force_mode):
    """Return the pieces of one step with breakpoints inside (see :class:`RoadInput`)."""
    events.sort()
    cuts = []
    for sigma, axle, jump in events:
        if cuts and sigma - cuts[-1][0] < tolerance:
            cuts[-1][1].append((axle, jump))
        else:
            cuts.append((sigma, [(axle, jump)]))
    pieces = []
    start = 0.0
    for end, jumps in cuts + [(dt, [])]:
        length = end - start
        impulse = np.zeros(2)
        if not force_mode:
            for axle, jump in jumps:
                impulse[axle] += jump
        if length > 0.0:
            nodes = where[:, None] + speed * (start + length * HOLD_NODES)      # (2, 4)
            coefficients = model_input(nodes) @ _VANDERMONDE_INVERSE.T          # (2, 4)
            pieces.append((start, length, coefficients, impulse))
        elif pieces:
            pieces[-1] = pieces[-1][:3] + (pieces[-1][3] + impulse,)
        start = end
    return pieces


#: Gauss-Legendre rule of the work over a step (or a piece of one): the integrand is the
#: product of two signals each a polynomial of the hold times exponentials of the plant's
#: modes, so over a step (mode frequency w, w dt << 1) the 8-point rule is exact to
#: rounding (its error is of order (w dt)^16); the energy balance of a run checks it.
_WORK_NODES, _WORK_WEIGHTS = np.polynomial.legendre.leggauss(8)


def road_work(plant, road: RoadInput, x, u):
    """
    Return the energy each element absorbs over each step [J], exactly.

    Parameters
    ----------
    plant : VehiclePlant
        The plant of the run.
    road : RoadInput
        Its road.
    x, u : ndarray, shape (T, n), (T, m)
        States at ``t[k]+`` and the inputs at the samples (the actuator columns hold the
        force of step k).

    Returns
    -------
    dict of str -> ndarray, shape (T - 1,)
        Per element. Over a step the road follows its polynomial hold and the actuator
        force is held; the state follows from ``x[k]`` exactly. At a height jump of a
        displacement road (an impulse of the road's velocity source) an element absorbs
        ``jump * (a(w) f_r + a_r f(w))`` with ``w`` the mean of the states either side,
        the finite part: an ideal jump through a damper would dissipate without bound
        (``b jump^2 / duration``), a term left out of the road's work and the
        dissipation alike, so the balance still closes.

    """
    hold = RoadHold.of(plant)
    model = plant.model
    dt = plant.dt
    road_columns = np.asarray(plant.road_columns)
    actuator = np.asarray(u)[:, plant.actuator_columns]
    signals = model.signals
    steps = len(x) - 1
    work = {name: np.zeros(steps) for name in signals}
    split = np.zeros(steps, dtype=bool)
    for k in road.pieces:
        if k < steps:
            split[k] = True
    whole = np.flatnonzero(~split)
    if whole.size:
        _whole_step_work(hold, model, road, x, actuator, whole, dt, work)
    for k in np.flatnonzero(split):
        state = x[k].copy()
        for start, length, coefficients, jumps in road.step_pieces(k, dt):
            inputs = np.array(u[k], dtype=float)
            for name, value in _piece_work(hold, model, state, inputs, actuator[k],
                                           coefficients, length, road_columns).items():
                work[name][k] += value
            E, G_act, G = hold.matrices(length)
            state = E @ state + G_act @ actuator[k]
            for j, G_j in enumerate(G):
                state = state + G_j @ coefficients[:, j]
            inputs[road_columns] = np.sum(coefficients, axis=-1)
            state = _jump_work(hold, model, state, inputs, jumps, road_columns, work, k)
    for k in np.flatnonzero(np.any(road.end_jumps[:steps] != 0.0, axis=1) & ~split):
        inputs = np.array(u[k], dtype=float)
        inputs[road_columns] = road.end_input(k, dt)
        before = x[k + 1] - hold.B @ road.end_jumps[k]
        _jump_work(hold, model, before, inputs, road.end_jumps[k], road_columns, work, k)
    return work


def _whole_step_work(hold, model, road, x, actuator, rows, dt, work):
    """
    Add the work over the steps ``rows`` (no breakpoint inside) as quadratic forms.

    Over a whole step ``w(s) = [x(s); u(s)]`` is linear in ``z = [x[k]; F_act[k]; c[k]]``
    (``c`` the hold's coefficients), ``w(s_q) = M_q z``; an element's work is then
    ``z^T W z`` with ``W = sum_q weight_q M_q^T Q M_q``, ``Q`` its power as a symmetric
    form in ``w``: the matrices once per plant and step, the steps one product each.

    """
    matrices = _work_matrices(hold, model, dt)
    c = road.coefficients[rows].reshape(len(rows), -1)          # (R, 2 * 4), axle-major
    z = np.concatenate([x[rows], actuator[rows], c], axis=1)
    names = list(matrices)
    size = z.shape[1]
    stacked = np.concatenate([matrices[name] for name in names], axis=1)     # (D, E D)
    per_step = ((z @ stacked).reshape(len(z), len(names), size) * z[:, None, :]).sum(axis=2)
    for e, name in enumerate(names):
        work[name][rows] += per_step[:, e]


def _work_matrices(hold, model, dt):
    """Return per element ``W`` over ``z = [x; F_act; c]`` for a whole step ``dt``."""
    cache = hold.cache
    found = cache.get(('work', dt))
    if found is not None:
        return found
    n, m = model.nstates, model.ninputs
    act, roads = hold.actuator_columns, hold.road_columns
    p = HOLD_DEGREE + 1
    size = n + len(act) + len(roads) * p
    coefficient = n + len(act)
    times = 0.5 * dt * (_WORK_NODES + 1.0)
    weights = 0.5 * dt * _WORK_WEIGHTS
    forms = {}
    for name, signal in model.signals.items():
        Q = signal.across.T @ signal.through
        forms[name] = 0.5 * (Q + Q.T)
    result = {name: np.zeros((size, size)) for name in model.signals}
    for s, weight in zip(times, weights):
        E, G_act, G = hold.matrices(s)
        scale = (s / dt) ** np.arange(p)
        M = np.zeros((n + m, size))
        M[:n, :n] = E
        M[:n, n:coefficient] = G_act
        for a, column in enumerate(roads):
            for j in range(p):
                index = coefficient + a * p + j
                M[:n, index] = G[j][:, a] * scale[j]
                M[n + column, index] = scale[j]
        for i, column in enumerate(act):
            M[n + column, n + i] = 1.0
        for name, Q in forms.items():
            result[name] += weight * (M.T @ Q @ M)
    cache[('work', dt)] = result
    return result


def _piece_work(hold, model, state, inputs, force, coefficients, length, road_columns):
    """Return the work per element over one piece of a step, from ``state`` at its start."""
    result = dict.fromkeys(model.signals, 0.0)
    times = 0.5 * length * (_WORK_NODES + 1.0)
    weights = 0.5 * length * _WORK_WEIGHTS
    for s, weight in zip(times, weights):
        E, G_act, G = hold.matrices(s)
        scale = (s / length) ** np.arange(HOLD_DEGREE + 1)
        x = E @ state + G_act @ force
        for j, G_j in enumerate(G):
            x = x + G_j @ (coefficients[:, j] * scale[j])
        u = inputs.copy()
        u[road_columns] = coefficients @ scale
        w = np.concatenate([x, u])
        for name, signal in model.signals.items():
            result[name] += weight * float(np.sum((signal.across @ w) * (signal.through @ w)))
    return result


def _jump_work(hold, model, before, inputs, jumps, road_columns, work, k):
    """Add the finite part of the work of the height jumps at one instant; return after."""
    n = model.nstates
    state = before
    for axle, jump in enumerate(jumps):
        if jump == 0.0:
            continue
        after = state + hold.B[:, axle] * jump
        u = inputs.copy()
        u[road_columns[axle]] = 0.0
        w = np.concatenate([0.5 * (state + after), u])
        column = n + road_columns[axle]
        for name, signal in model.signals.items():
            a, f = signal.across @ w, signal.through @ w
            work[name][k] += jump * float(np.sum(a * signal.through[:, column]
                                                 + signal.across[:, column] * f))
        state = after
    return state


class RoadResponse(Response):
    """A :class:`~active_suspension.network.model.Response` whose work follows the road."""

    def __init__(self, t, x, u, plant, road: RoadInput):
        super().__init__(t, x, u, plant.model, plant.discrete)
        self.plant, self.road = plant, road
        self._steps = None

    def step_work(self):
        """Return the energy each element absorbs over each step [J] (:func:`road_work`)."""
        if self._steps is None:
            self._steps = road_work(self.plant, self.road, self.x, self.u)
        return self._steps

    def work(self):
        """Energy absorbed by every element from ``t[0]`` to each sample [J], exactly."""
        return {name: np.concatenate([[0.0], np.cumsum(values)])
                for name, values in self.step_work().items()}
