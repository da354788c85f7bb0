# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Physical limits of the plant: tire lift-off and bump stops, as an exact hybrid model.

Physical limits (:class:`LimitsConfig`) make the plant piecewise linear (hybrid): a *mode*
says which tires touch the road and which bump stops are engaged, and each mode is an exact
linear model, the contact model plus limit forces that are linear in the state and the
inputs (:class:`PhysicalLimits`). :class:`LimitStepper` steps it: while every guard of the
linear (nominal) mode holds at both ends of a step, the step is the linear one, bit for bit;
otherwise the step is integrated mode by mode with the exact matrix exponential, a switch
located to :data:`SWITCH_TIME_TOLERANCE` inside the step.

"""

from dataclasses import dataclass

from active_suspension.network import compile_network, flow_source
from active_suspension.network.model import Response
from active_suspension.vehicle import AXLES, bicycle_network
import numpy as np
from scipy.linalg import matrix_balance

#: Standard gravity, for the static axle loads [m/s^2].
GRAVITY = 9.81

#: A switch (lift-off, landing, a stop engaging or letting go) is located inside a step to
#: this time [s]. The limit forces are continuous at a switch (a tire force or a stop force
#: passes through zero), so an error dt in the switch time moves the state by about
#: (d force / dt) dt^2 / mass: 1e-9 s gives far below 1e-12 m.
SWITCH_TIME_TOLERANCE = 1e-9

#: At most this many switches in one step (a guard against a chattering model).
MAX_SWITCHES_PER_STEP = 64

#: Derivatives of the road inputs carried in a mode's state (the road's polynomial hold
#: over a step is a cubic: :mod:`active_suspension.model.road_input`).
ROAD_DERIVATIVES = 3


def static_axle_loads(vehicle):
    """
    Return the static tire load of each axle [N], (front, rear).

    Notes
    -----
    ``(m a_r / l + m_wheel_front) g`` at the front and ``(m a_f / l + m_wheel_rear) g`` at
    the rear: the body's weight shared by the lever rule, plus the wheel's own.

    """
    l_ = vehicle.wheelbase
    share = {'front': vehicle.mass * vehicle.a_rear / l_,
             'rear': vehicle.mass * vehicle.a_front / l_}
    return {axle: (share[axle] + getattr(vehicle, f'wheel_mass_{axle}')) * GRAVITY
            for axle in AXLES}


@dataclass(frozen=True)
class LimitsConfig:
    """
    The plant's physical limits (the ``limits.*`` parameters).

    Attributes
    ----------
    tire_contact : bool
        Unilateral tire contact on the axles with a wheel: the tire force (static load plus
        the dynamic force) cannot go negative.
    travel_compression, travel_extension : float
        Suspension travel from static before a stop engages [m]; 0 for no stop.
    bump_stop_stiffness : float
        Stiffness of a stop beyond its travel [N/m] (piecewise linear).

    """

    tire_contact: bool = False
    travel_compression: float = 0.0
    travel_extension: float = 0.0
    bump_stop_stiffness: float = 500000.0

    @classmethod
    def from_params(cls, params):
        """From the validated flat parameters (``limits.*``; defaults where absent)."""
        values = {name: params[f'limits.{name}'] for name in
                  ('tire_contact', 'travel_compression', 'travel_extension',
                   'bump_stop_stiffness') if f'limits.{name}' in params}
        return cls(**values)

    @property
    def stops(self):
        """Whether any travel limit is configured."""
        return self.travel_compression > 0.0 or self.travel_extension > 0.0

    def enabled(self, vehicle):
        """Whether any limit applies to ``vehicle``."""
        return self.stops or (self.tire_contact and
                              any(vehicle.has_wheel(axle) for axle in AXLES))


_PADE13 = (64764752532480000.0, 32382376266240000.0, 7771770303897600.0,
           1187353796428800.0, 129060195264000.0, 10559470521600.0, 670442572800.0,
           33522128640.0, 1323241920.0, 40840800.0, 960960.0, 16380.0, 182.0, 1.0)


def expm(M):
    """
    Return the matrix exponential of a small square matrix ``M``.

    Scaling and squaring with the [13/13] Pade approximant (Higham, SIAM J. Matrix Anal.
    Appl. 26, 2005), the method of :func:`scipy.linalg.expm`, in plain numpy: the limit
    engine takes many exponentials of matrices of some 20 rows, where SciPy's may spend
    milliseconds on BLAS threads on a loaded machine, this one some 20 microseconds.

    """
    b = _PADE13
    norm = np.linalg.norm(M, 1)
    squarings = max(0, int(np.ceil(np.log2(norm / 5.371920351148152)))) if norm > 0 else 0
    A = M / 2.0 ** squarings
    identity = np.eye(len(M))
    A2 = A @ A
    A4 = A2 @ A2
    A6 = A4 @ A2
    U = A @ (A6 @ (b[13] * A6 + b[11] * A4 + b[9] * A2) + b[7] * A6 + b[5] * A4
             + b[3] * A2 + b[1] * identity)
    V = A6 @ (b[12] * A6 + b[10] * A4 + b[8] * A2) + b[6] * A6 + b[4] * A4 + b[2] * A2 \
        + b[0] * identity
    R = np.linalg.solve(V - U, V + U)
    for _ in range(squarings):
        R = R @ R
    return R


def guard_value(guard, z):
    """
    Return a guard's value at ``z``: it holds while >= 0.

    A guard is ``(rows, component, new state[, any])``: the value is the smallest of
    ``rows @ z``, or the largest when ``any`` is given (true).

    """
    values = guard[0] @ z
    return float(np.max(values) if len(guard) > 3 else np.min(values))


class _Mode:
    """
    One mode's exact linear model over ``z = [x; u; 1; q]`` and its guards.

    ``q`` holds the first three time derivatives of the road inputs (per axle): the road
    columns of ``u`` follow them (a chain of integrators), so a mode integrates the
    road's polynomial hold over a step exactly; the actuator force stays held.

    """

    def __init__(self, limits, key):
        n, m, size = limits.n, limits.m, limits.size
        self.key = key
        K = np.zeros((len(limits.components), size))
        guards = []
        for i, ((kind, axle), state) in enumerate(zip(limits.components, key)):
            rows = limits.rows[axle]
            if kind == 'contact':
                if state == 0:
                    guards.append((rows['tire'][None], i, 1))
                else:
                    K[i] = -rows['tire']            # cancels static load and dynamic force
                    # max(-geometric, -tire) >= 0: in the air until both are positive
                    guards.append((-np.array([rows['geometric'], rows['tire']]), i, 0, True))
            else:
                k_s, cfg = limits.config.bump_stop_stiffness, limits.config
                compression = rows['compression_margin']    # travel_c - compression
                extension = rows['extension_margin']        # travel_e - extension
                if state == 0:
                    if cfg.travel_compression > 0.0:
                        guards.append((compression[None], i, 1))
                    if cfg.travel_extension > 0.0:
                        guards.append((extension[None], i, -1))
                elif state == 1:
                    K[i] = -k_s * compression               # pushes body up, wheel down
                    guards.append((-compression[None], i, 0))
                else:
                    K[i] = k_s * extension                  # pulls body down, wheel up
                    guards.append((-extension[None], i, 0))
        self.K = K
        F = np.zeros((size, size))
        F[:n, :n] = limits.A
        F[:n, n:n + m] = limits.B
        F[:n] += limits.B_limits @ K
        for row, column in limits.chain:
            F[row, column] = 1.0
        self.F = F
        # F = D Fb D^-1 with D a diagonal of powers of two (exact): the states' units
        # (N, m, m/s) make F badly scaled; balanced, its exponential needs few squarings.
        self._balanced, (scale, _) = matrix_balance(F, permute=False, separate=True)
        self._outer = scale[:, None] / scale[None, :]
        self.guards = guards
        self._full = None
        self._dt, self._n = limits.dt, n

    def exponential(self, tau):
        """Return ``expm(F tau) = D expm(Fb tau) D^-1`` (through the balanced ``Fb``)."""
        return expm(self._balanced * tau) * self._outer

    def transition(self, tau):
        """Return ``expm(F tau)``: ``z(tau) = Phi z(0)``."""
        if tau == self._dt:
            if self._full is None:
                self._full = self.exponential(tau)
            return self._full
        return self.exponential(tau)

    def violated(self, z):
        """Return the guards that do not hold at ``z`` (value < 0)."""
        return [g for g in self.guards if guard_value(g, z) < 0.0]


class PhysicalLimits:
    """
    The limits of a :class:`VehiclePlant` as a piecewise-linear (hybrid) model.

    Components (one entry of a mode key each): ``('contact', axle)`` for every axle with a
    wheel when ``tire_contact`` (0 in contact, 1 in the air), ``('stop', axle)`` for every
    axle when a travel is set (0 free, 1 on the bump stop, -1 on the rebound stop).

    A mode adds limit forces ``f = K_mode z`` (``z = [x; u; 1]``) to the contact model
    through extra force sources compiled into the same network: at the wheel from the
    ground (airborne: ``f = -(F_static + y_tire)``, so the tire carries nothing while its
    spring state keeps integrating the geometry) and between body and wheel in the
    actuator's direction (a stop: ``k_stop`` times the travel excess). Guards, each to
    stay >= 0 in its mode: in contact the total tire force ``F_static + y_tire``; in the
    air ``max(-(F_static + y_geometric), -(F_static + y_tire))`` changes sign at landing
    (the tire compressed again and not pulling); free stops the margins
    ``travel - compression`` and ``travel - extension``; an engaged stop minus its margin.

    Parameters
    ----------
    plant : VehiclePlant

    """

    def __init__(self, plant):
        from active_suspension.model.sensors import sensor_matrices
        model, vehicle = plant.model, plant.vehicle
        self.config = cfg = plant.config.limits
        self.dt = plant.dt
        self.n, self.m = n, m = model.nstates, model.ninputs
        self.one = n + m                        # the index of the constant 1 in z
        roads = list(plant.road_columns)
        self.road_columns = roads
        self.size = n + m + 1 + ROAD_DERIVATIVES * len(roads)
        #: (row, column) of F's chain: d u_road / dt = q1, d q1 / dt = q2, d q2 / dt = q3
        self.chain = []
        for a, column in enumerate(roads):
            previous = n + column
            for d in range(ROAD_DERIVATIVES):
                index = self.one + 1 + d * len(roads) + a
                self.chain.append((previous, index))
                previous = index
        self.A, self.B = model.A, model.B
        self.static_loads = static_axle_loads(vehicle)
        self.components = [('contact', a) for a in AXLES
                           if cfg.tire_contact and vehicle.has_wheel(a)]
        self.components += [('stop', a) for a in AXLES if cfg.stops]
        network = bicycle_network(vehicle, body=plant.config.body_model,
                                  road_input=plant.config.road_input)
        names = []
        for kind, axle in self.components:
            name = f'limit_{kind}_{axle}'
            if kind == 'contact':
                network.add(flow_source(name, 'ground', f'wheel_{axle}', input=f'F_{name}'))
            else:
                lower = 'ground'
                if vehicle.has_wheel(axle):
                    lower = f'wheel_{axle}'
                elif plant.config.road_input == 'displacement':
                    lower = f'road_{axle}'
                network.add(flow_source(name, lower, axle, input=f'F_{name}'))
            names.append(name)
        self.element_names = tuple(names)
        integrate = [s[2:] for s in model.states if s.startswith('z_')]
        augmented = compile_network(network, integrate=integrate)
        if augmented.states != model.states or not np.allclose(augmented.A, model.A,
                                                               rtol=1e-12, atol=1e-12):
            raise RuntimeError('the limit sources changed the compiled plant')
        self.augmented = augmented
        columns = [augmented.input_index(i) for i in model.inputs]
        limit_columns = [augmented.input_index(f'F_{name}') for name in names]
        self.B_limits = augmented.B[:, limit_columns]
        #: Column order of the augmented inputs as [u; f_limits].
        self._order = np.concatenate([np.arange(n), n + np.array(columns + limit_columns)])
        H = sensor_matrices(plant)
        from active_suspension.model.sensors import MEASUREMENTS
        self.rows = {}
        for k, axle in enumerate(AXLES):
            rows = {}
            if vehicle.has_wheel(axle):
                static = self.static_loads[axle]
                spring = -self._over_z(model.signals[f'tire_{axle}'].through[0])
                tire = spring.copy()
                if f'tire_damper_{axle}' in model.signals:
                    tire -= self._over_z(model.signals[f'tire_damper_{axle}'].through[0])
                if plant.config.road_input == 'force':
                    spring[n + plant.road_columns[k]] += 1.0
                    tire[n + plant.road_columns[k]] += 1.0
                spring[self.one] += static
                tire[self.one] += static
                rows['tire'], rows['geometric'] = tire, spring
            j = MEASUREMENTS.index(f'deflection_{axle}')
            deflection = self._over_z(np.concatenate([H.H_x[j], H.H_now[j] + H.H_prev[j]]))
            rows['deflection'] = deflection               # positive in extension
            one = np.eye(1, self.size, self.one)[0]
            rows['compression_margin'] = deflection + one * cfg.travel_compression
            rows['extension_margin'] = -deflection + one * cfg.travel_extension
            self.rows[axle] = rows
        self.nominal = (0,) * len(self.components)
        self._modes = {}
        self.Ad, self.B0 = plant.discrete.Ad, plant.discrete.B0
        self.B_act = self.B0[:, plant.actuator_columns]
        self.actuator_columns = plant.actuator_columns
        nominal = self.mode(self.nominal)
        G = np.array([g[0][0] for g in nominal.guards])
        self.guard_x, self.guard_u = G[:, :n], G[:, n:n + m]
        self.guard_0 = G[:, self.one]
        if np.any(G[:, self.one + 1:]):
            raise RuntimeError('a guard depends on the derivatives of the road')

    def _over_z(self, row):
        """Extend a row over the plant's ``[x; u]`` to a row over ``z = [x; u; 1; q]``."""
        return np.concatenate([row, np.zeros(self.size - len(row))])

    def z_of(self, x, u, derivatives=None):
        """Return ``z = [x; u; 1; q]`` (``q`` the road's derivatives, zero by default)."""
        z = np.zeros(self.size)
        z[:self.n], z[self.n:self.one], z[self.one] = x, u, 1.0
        if derivatives is not None:
            z[self.one + 1:] = derivatives
        return z

    def mode(self, key):
        """Return the (cached) model of mode ``key``."""
        found = self._modes.get(key)
        if found is None:
            found = self._modes[key] = _Mode(self, key)
        return found

    def limit_forces(self, key, z):
        """Return the limit forces of mode ``key`` at ``z`` [N], one per component."""
        if key == self.nominal:
            return np.zeros(len(self.components))
        return self.mode(key).K @ z

    def element_rows(self, key, name):
        """Return (across, through) rows over ``z`` of element ``name`` in mode ``key``."""
        s = self.augmented.signals[name]
        K = self.mode(key).K
        n_m = self.n + self.m
        out = []
        for rows in (s.across, s.through):
            rows = rows[:, self._order]
            out.append(np.concatenate([rows[:, :n_m], np.zeros((len(rows), self.size - n_m))],
                                      axis=1) + rows[:, n_m:] @ K)
        return out

    def nominal_holds(self, x, u):
        """Vectorised: whether the nominal guards hold at ``x``, ``u`` (arrays (T, n))."""
        values = x @ self.guard_x.T + u @ self.guard_u.T + self.guard_0
        return np.min(values, axis=-1) >= 0.0


class LimitStepper:
    """
    Steps a plant with :class:`PhysicalLimits`; counts lift-offs, landings, stop time.

    ``step(x, u)`` is ``Ad x + B0 u`` bit for bit when the nominal mode's guards hold at
    the start and at the end of the step (one check each); otherwise the step is
    integrated exactly, mode by mode, each switch located by the Illinois (modified
    regula falsi) method on the guard, in time, to :data:`SWITCH_TIME_TOLERANCE`. A guard
    that fails and recovers within one step is not seen (a limit event shorter than a
    step); at 1 kHz the events of a car (wheel hop about 11 Hz) last tens of steps.

    Parameters
    ----------
    limits : PhysicalLimits
    record : bool
        Keep each non-linear step's segments ``(step, mode, start, length, z)`` and each
        switch ``(step, time in step, component, new state)`` (for exact work and mode
        columns offline).

    """

    def __init__(self, limits: PhysicalLimits, record=False, step_index=0):
        self.limits = limits
        self.mode = limits.nominal
        self.step_index = step_index
        self.record = record
        self.segments = []
        self.switches = []
        self.jumps = []           # (step, z before, jumps): a displacement road's height jumps
        count = len(limits.components)
        self.time_in_mode = np.zeros((count, 3))      # per component: state (0), 1, -1 [s]
        self.entries = np.zeros((count, 3), dtype=int)
        self.max_excess = np.zeros(count)            # largest stop excess at a step end [m]
        self.hybrid_steps = 0

    def step(self, x, u, forcing=None, pieces=None):
        """
        Return the state at the end of the step from ``x``, the actuator force in ``u`` held.

        ``forcing`` is the road's part of the linear step and ``pieces`` the road over the
        step (:meth:`~active_suspension.model.road_input.RoadInput.step_pieces`); without
        them the road in ``u`` is held over the step.

        """
        limits = self.limits
        if self.mode == limits.nominal:
            gu = limits.guard_u @ u + limits.guard_0
            if min((limits.guard_x @ x + gu).tolist()) >= 0.0:
                if forcing is None:
                    x_next = limits.Ad @ x + limits.B0 @ u
                else:
                    x_next = limits.Ad @ x + limits.B_act @ u[limits.actuator_columns] \
                        + forcing
                if pieces is not None:
                    u_end = np.array(u, dtype=float)
                    u_end[limits.road_columns] = np.sum(pieces[-1][2], axis=-1)
                    gu = limits.guard_u @ u_end + limits.guard_0
                if min((limits.guard_x @ x_next + gu).tolist()) >= 0.0:
                    self.step_index += 1
                    return x_next
        x_next = self._hybrid(x, u, pieces)
        self.step_index += 1
        return x_next

    def _hybrid(self, x, u, pieces):
        limits = self.limits
        n, roads = limits.n, limits.road_columns
        if pieces is None:
            held = np.zeros((len(roads), ROAD_DERIVATIVES + 1))
            held[:, 0] = np.asarray(u)[roads]
            pieces = [(0.0, limits.dt, held, np.zeros(len(roads)))]
        z = limits.z_of(x, u)
        self.hybrid_steps += 1
        B_road = limits.B[:, roads]
        for start, length, coefficients, jumps in pieces:
            z[n + np.asarray(roads)] = coefficients[:, 0]
            factorial = 1.0
            for d in range(1, ROAD_DERIVATIVES + 1):
                factorial *= d
                first = limits.one + 1 + (d - 1) * len(roads)
                z[first:first + len(roads)] = factorial * coefficients[:, d] / length ** d
            self._settle(z, start)
            z = self._integrate(z, start, length)
            if np.any(jumps):
                if self.record:
                    self.jumps.append((self.step_index, z.copy(), np.array(jumps, float)))
                z[:n] += B_road @ jumps
        for i, (kind, axle) in enumerate(limits.components):
            if kind == 'stop' and self.mode[i] != 0:
                margin = 'compression_margin' if self.mode[i] == 1 else 'extension_margin'
                excess = -float(limits.rows[axle][margin] @ z)
                self.max_excess[i] = max(self.max_excess[i], excess)
        return z[:n]

    def _integrate(self, z, start, length):
        """Integrate ``z`` over ``[start, start + length]`` of the step, mode by mode."""
        limits = self.limits
        offset, remaining = 0.0, length
        switches = 0
        while True:
            mode = limits.mode(self.mode)
            z_end = mode.transition(remaining) @ z
            violated = mode.violated(z_end)
            if not violated:
                self._segment(mode, start + offset, remaining, z)
                return z_end
            tau, z_hit, guard = min((self._locate(mode, z, remaining, g, z_end) + (g,)
                                     for g in violated), key=lambda item: item[0])
            self._segment(mode, start + offset, tau, z)
            offset += tau
            remaining = length - offset
            z = z_hit
            self._switch(guard[1], guard[2], start + offset)
            self._settle(z, start + offset)
            switches += 1
            if switches > MAX_SWITCHES_PER_STEP:
                raise RuntimeError(f'more than {MAX_SWITCHES_PER_STEP} limit switches in '
                                   f'step {self.step_index}: the limits chatter')
            if remaining <= SWITCH_TIME_TOLERANCE * 1e-3:
                return z

    def _segment(self, mode, start, length, z):
        for i, state in enumerate(mode.key):
            self.time_in_mode[i, state] += length
        if self.record and length > 0.0:
            self.segments.append((self.step_index, mode.key, start, length, z.copy()))

    def _switch(self, component, state, start):
        key = list(self.mode)
        key[component] = state
        self.mode = tuple(key)
        self.entries[component, state] += 1
        if self.record:
            self.switches.append((self.step_index, start, component, state))

    def _settle(self, z, start):
        """Switch while the current mode's guards fail at ``z`` (an input jump)."""
        for _ in range(4 * len(self.mode) + 1):
            violated = self.limits.mode(self.mode).violated(z)
            if not violated:
                return
            guard = violated[0]
            self._switch(guard[1], guard[2], start)
        raise RuntimeError(f'no consistent limit mode in step {self.step_index}')

    def _locate(self, mode, z, length, guard, z_end):
        """
        Return (tau, z(tau)) just past the first zero of ``guard`` in (0, length].

        Illinois steps on the guard value in time; after each one the other side is probed
        at the tolerance, so the bracket closes to :data:`SWITCH_TIME_TOLERANCE` in a few
        matrix exponentials. The point returned is the bracket's right end, where the guard
        fails (so the new mode's guard holds there).

        """
        tol = SWITCH_TIME_TOLERANCE

        def at(tau):
            zt = mode.transition(tau) @ z
            return guard_value(guard, zt), zt

        a, fa = 0.0, guard_value(guard, z)
        b, fb, zb = length, guard_value(guard, z_end), z_end
        side = 0
        for iteration in range(200):
            if b - a <= tol:
                break
            c = b - fb * (b - a) / (fb - fa) if fb != fa else 0.5 * (a + b)
            if iteration > 30 or not a < c < b:
                c = 0.5 * (a + b)
            fc, zc = at(c)
            if fc < 0.0:
                b, fb, zb = c, fc, zc
                if side == -1:
                    fa *= 0.5
                side = -1
                probe = c - tol
                if probe > a:
                    fp, _ = at(probe)
                    if fp >= 0.0:
                        a, fa = probe, fp
            else:
                a, fa = c, fc
                if side == 1:
                    fb *= 0.5
                side = 1
                probe = c + tol
                if probe < b:
                    fp, zp = at(probe)
                    if fp < 0.0:
                        b, fb, zb = probe, fp, zp
        return b, zb

    def counts(self):
        """Return the counters per component (JSON-ready)."""
        result = {}
        for i, (kind, axle) in enumerate(self.limits.components):
            if kind == 'contact':
                result[f'contact_{axle}'] = {
                    'air_time': float(self.time_in_mode[i, 1]),
                    'lift_offs': int(self.entries[i, 1]),
                    'landings': int(self.entries[i, 0])}
            else:
                result[f'stop_{axle}'] = {
                    'compression_time': float(self.time_in_mode[i, 1]),
                    'extension_time': float(self.time_in_mode[i, -1]),
                    'compression_engagements': int(self.entries[i, 1]),
                    'extension_engagements': int(self.entries[i, -1]),
                    'max_excess': float(self.max_excess[i])}
        result['hybrid_steps'] = int(self.hybrid_steps)
        return result


class HybridResponse(Response):
    """
    A response of a plant with :class:`PhysicalLimits`: modes, limit forces, exact work.

    Besides the :class:`Response` it knows the stepper's record, so :meth:`work` is exact in
    the steps that left the linear model too (each segment's work from one matrix
    exponential of its mode, Van Loan's method), and :meth:`limit_work` is the work the
    limit forces did on the network (the stops' springs, and the contact forces that take
    the load off an airborne tire); the energy balance then closes with it.

    """

    def __init__(self, t, x, u, model, discrete, limits, stepper: LimitStepper, counts=None,
                 linear_work=None):
        super().__init__(t, x, u, model, discrete)
        self._linear_work = linear_work
        self.limits, self.stepper = limits, stepper
        self.counts = dict(counts or stepper.counts())
        self._z = np.zeros((len(t), limits.size))
        self._z[:, :limits.n], self._z[:, limits.n:limits.one] = x, u
        self._z[:, limits.one] = 1.0
        self._work_cache = {}

    def mode_samples(self):
        """Return the mode at each sample ``t[k]+``, shape (T, components), int."""
        limits = self.limits
        steps = len(self.t)
        modes = np.zeros((steps, len(limits.components)), dtype=int)
        current = list(limits.nominal)
        k = 0
        for step, start, component, state in self.stepper.switches:
            sample = step if start == 0.0 else step + 1
            if sample >= steps:
                break
            modes[k:sample] = current
            k = max(k, sample)
            current[component] = state
        modes[k:] = current
        return modes

    def limit_forces(self):
        """Return the limit force of each component at each sample ``t[k]+`` [N], (T, L)."""
        limits = self.limits
        modes = self.mode_samples()
        forces = np.zeros(modes.shape)
        keys, inverse = np.unique(modes, axis=0, return_inverse=True)
        for j, key in enumerate(keys):
            key = tuple(int(v) for v in key)
            if key != limits.nominal:
                rows = inverse.reshape(-1) == j
                forces[rows] = self._z[rows] @ limits.mode(key).K.T
        return forces

    def _segment_work(self, key, length):
        """
        Per element name, ``W`` with ``z^T W z`` the work absorbed over the segment.

        ``W = int_0^length Phi(s)^T Q Phi(s) ds`` with ``Phi(s) = expm(F s)`` of the mode
        and ``Q`` the element's power as a quadratic form in ``z``, by 8-point
        Gauss-Legendre quadrature: the integrand is analytic with the frequencies of the
        mode, so over a step (omega dt << 1) the rule is exact to rounding (its error is of
        order (omega dt)^16); the energy balance of a run checks it.

        """
        cached = self._work_cache.get((key, length))
        if cached is not None:
            return cached
        limits = self.limits
        mode = limits.mode(key)
        size = limits.size
        nodes, weights = np.polynomial.legendre.leggauss(8)
        basis = np.zeros((len(nodes), size, size))
        for i, s in enumerate(0.5 * length * (nodes + 1.0)):
            basis[i] = mode.transition(s)
        weights = 0.5 * length * weights
        result = {}
        for name in list(self.model.signals) + list(limits.element_names):
            across, through = limits.element_rows(key, name)
            a = basis.transpose(0, 2, 1) @ across.T           # (nodes, size, ports)
            f = basis.transpose(0, 2, 1) @ through.T
            W = np.einsum('q,qip,qjp->ij', weights, a, f)
            result[name] = 0.5 * (W + W.T)
        if length == limits.dt:
            self._work_cache[(key, length)] = result
        return result

    def _per_step(self):
        if getattr(self, '_steps', None) is not None:
            return self._steps
        w = np.concatenate([self.x, self.u], axis=1)[:-1]
        if self._linear_work is not None:       # the road between samples (road_input)
            per_step = {name: np.array(values) for name, values in self._linear_work.items()}
        else:
            per_step = {name: np.einsum('ki,ij,kj->k', w, W, w)
                        for name, W in self.discrete.step_work_matrices().items()}
        for name in self.limits.element_names:
            per_step[name] = np.zeros(len(w))
        hybrid = {}
        for step, key, start, length, z in self.stepper.segments:
            if step < len(w):
                hybrid.setdefault(step, []).append((key, length, z))
        for step, segments in hybrid.items():
            for name in per_step:
                per_step[name][step] = 0.0
            for key, length, z in segments:
                for name, W in self._segment_work(key, length).items():
                    per_step[name][step] += z @ W @ z
        limits = self.limits
        n = limits.n
        for step, z, jumps in self.stepper.jumps:
            if step >= len(w):
                continue
            state = z[:n].copy()
            for axle, jump in enumerate(jumps):
                if jump == 0.0:
                    continue
                # the finite part of the impulse's work (road_input.road_work)
                column = limits.road_columns[axle]
                after = state + limits.B[:, column] * jump
                inputs = z[n:limits.one].copy()
                inputs[column] = 0.0
                mean = np.concatenate([0.5 * (state + after), inputs])
                for name, signal in self.model.signals.items():
                    a, f = signal.across @ mean, signal.through @ mean
                    per_step[name][step] += jump * float(np.sum(
                        a * signal.through[:, n + column] + signal.across[:, n + column] * f))
                state = after
        self._steps = per_step
        return per_step

    def work(self):
        """Energy absorbed by every network element from ``t[0]`` to each sample [J]."""
        return {name: np.concatenate([[0.0], np.cumsum(values)])
                for name, values in self._per_step().items()
                if name not in self.limits.element_names}

    def limit_work(self):
        """Return the work the limit forces did on the network since ``t[0]`` [J]."""
        per_step = self._per_step()
        total = -sum(per_step[name] for name in self.limits.element_names)
        return np.concatenate([[0.0], np.cumsum(total)])
