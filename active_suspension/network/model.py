# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
State-space models compiled from networks, their exact discretisation and responses.

A :class:`StateSpace` is ``dx/dt = A x + B u``, ``y = C x + D u`` with named states, inputs
and outputs. Each element's across and through variables are linear in ``w = [x; u]``
(rows kept in ``signals``), so its stored energy and absorbed power are quadratic forms in
``w``, evaluated exactly, not integrated.

"""

from dataclasses import dataclass
from typing import Dict, Tuple

import numpy as np
from scipy.linalg import expm


@dataclass(frozen=True)
class ElementSignals:
    """
    Rows giving one element's network variables from ``w = [x; u]``.

    Attributes
    ----------
    across, through : ndarray, shape (ports, n + m)
        One row per port.
    storage : str
        ``'capacitive'`` (energy from across), ``'inductive'`` (from through) or ``''``.
    matrix : ndarray
        Stored energy is ``0.5 * a^T matrix a`` (capacitive, a the across vector) or
        ``0.5 * f^T matrix f`` (inductive).

    """

    across: np.ndarray
    through: np.ndarray
    storage: str = ''
    matrix: np.ndarray = None


class StateSpace:
    """
    A continuous-time model with named states, inputs and outputs.

    Attributes
    ----------
    A, B, C, D : ndarray
    states, inputs, outputs : tuple of str
    signals : dict of str -> ElementSignals
        Per element, for energy and power.
    kinds : dict of str -> str
        Per element, its kind (``'conductance'``, ``'flow_source'``, ...).

    """

    def __init__(self, A, B, C, D, states, inputs, outputs, signals=None, kinds=None,
                 units=None):
        self.A, self.B, self.C, self.D = (np.asarray(M, dtype=float) for M in (A, B, C, D))
        self.states, self.inputs, self.outputs = tuple(states), tuple(inputs), tuple(outputs)
        self.signals: Dict[str, ElementSignals] = dict(signals or {})
        self.kinds = dict(kinds or {})
        self.units = dict(units or {})
        n, m, p = len(self.states), len(self.inputs), len(self.outputs)
        for label, M, shape in (('A', self.A, (n, n)), ('B', self.B, (n, m)),
                                ('C', self.C, (p, n)), ('D', self.D, (p, m))):
            if M.shape != shape:
                raise ValueError(f'matrix {label} has shape {M.shape}, expected {shape}')
        self._state_index = {s: i for i, s in enumerate(self.states)}
        self._input_index = {s: i for i, s in enumerate(self.inputs)}
        self._output_index = {s: i for i, s in enumerate(self.outputs)}

    nstates = property(lambda self: len(self.states))
    ninputs = property(lambda self: len(self.inputs))
    noutputs = property(lambda self: len(self.outputs))

    def state_index(self, name):
        """Index of state ``name``."""
        return self._state_index[name]

    def input_index(self, name):
        """Index of input ``name``."""
        return self._input_index[name]

    def output_index(self, name):
        """Index of output ``name``."""
        return self._output_index[name]

    def eigenvalues(self):
        """Eigenvalues of A [1/s]."""
        return np.linalg.eigvals(self.A)

    def derivative(self, x, u):
        """``dx/dt`` at state ``x`` and input ``u``."""
        return self.A @ x + self.B @ u

    def discretize(self, dt, hold='zoh'):
        """
        Exact discretisation for a step ``dt``.

        Parameters
        ----------
        dt : float
            Step [s].
        hold : {'zoh', 'foh'}
            ``'zoh'``: the input is constant over each step (exact for piecewise-constant
            inputs). ``'foh'``: the input is linear between samples (exact for
            piecewise-linear inputs); the step then also uses ``u[k+1]``.

        Returns
        -------
        DiscreteStateSpace

        Notes
        -----
        ZOH: ``expm([[A, B], [0, 0]] dt) = [[Ad, Bd], [0, I]]``. FOH: with
        ``expm([[A, B, 0], [0, 0, I], [0, 0, 0]] dt) = [[Ad, G1, G2], ...]``,
        ``x[k+1] = Ad x[k] + (G1 - G2/dt) u[k] + (G2/dt) u[k+1]``.

        """
        dt = float(dt)
        if not np.isfinite(dt) or dt <= 0.0:
            raise ValueError(f'dt must be positive and finite, got {dt}')
        n, m = self.nstates, self.ninputs
        if hold == 'zoh':
            block = np.zeros((n + m, n + m))
            block[:n, :n], block[:n, n:] = self.A, self.B
            phi = expm(block * dt)
            Ad, B0, B1 = phi[:n, :n], phi[:n, n:], np.zeros((n, m))
        elif hold == 'foh':
            block = np.zeros((n + 2 * m, n + 2 * m))
            block[:n, :n], block[:n, n:n + m] = self.A, self.B
            block[n:n + m, n + m:] = np.eye(m)
            phi = expm(block * dt)
            Ad, G1, G2 = phi[:n, :n], phi[:n, n:n + m], phi[:n, n + m:]
            B0, B1 = G1 - G2 / dt, G2 / dt
        else:
            raise ValueError(f"hold must be 'zoh' or 'foh', got {hold!r}")
        return DiscreteStateSpace(self, dt, Ad, B0, B1, hold)

    # -- energy and power ------------------------------------------------------------------

    def element_power(self, x, u):
        """
        Power absorbed by every element [W], at states ``x`` and inputs ``u``.

        ``x`` and ``u`` may be single vectors or arrays over time (shape (T, n), (T, m)).
        Sources absorb negative power when they deliver energy. By Tellegen's theorem the
        powers of all elements sum to zero.

        """
        w = _stack(x, u)
        return {name: np.sum((w @ s.across.T) * (w @ s.through.T), axis=-1)
                for name, s in self.signals.items()}

    def stored_energy(self, x, u=None):
        """Energy stored in every storage element [J] (capacitive or inductive)."""
        if u is None:
            u = np.zeros(np.shape(x)[:-1] + (self.ninputs,))
        w = _stack(x, u)
        energy = {}
        for name, s in self.signals.items():
            if not s.storage:
                continue
            rows = s.across if s.storage == 'capacitive' else s.through
            values = w @ rows.T
            energy[name] = 0.5 * np.sum((values @ s.matrix) * values, axis=-1)
        return energy

    def element_across(self, name, x, u):
        """Return the across variable(s) of element ``name`` (one column per port)."""
        return _stack(x, u) @ self.signals[name].across.T

    def element_through(self, name, x, u):
        """Return the through variable(s) of element ``name`` (one column per port)."""
        return _stack(x, u) @ self.signals[name].through.T


def _stack(x, u):
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    return np.concatenate([x, u], axis=-1)


class DiscreteStateSpace:
    """
    The exact discretisation of a :class:`StateSpace` for step ``dt``.

    ``x[k+1] = Ad x[k] + B0 u[k] + B1 u[k+1]`` (``B1 = 0`` for a zero-order hold) and
    ``y[k] = C x[k] + D u[k]``.

    """

    def __init__(self, continuous: StateSpace, dt, Ad, B0, B1, hold):
        self.continuous = continuous
        self.dt, self.hold = float(dt), hold
        self.Ad, self.B0, self.B1 = Ad, B0, B1
        self.C, self.D = continuous.C, continuous.D
        self.states, self.inputs, self.outputs = (continuous.states, continuous.inputs,
                                                  continuous.outputs)

    def step(self, x, u, u_next=None):
        """One step: the state at ``k+1`` from ``x[k]``, ``u[k]`` (and ``u[k+1]`` for FOH)."""
        x_next = self.Ad @ x + self.B0 @ u
        if self.hold == 'foh':
            x_next += self.B1 @ (u if u_next is None else u_next)
        return x_next

    def simulate(self, u, x0=None, block=32):
        """
        Response to an input sequence, exact at the samples.

        Parameters
        ----------
        u : ndarray, shape (T, m)
            Inputs at the samples ``t = k dt``.
        x0 : ndarray, shape (n,), optional
            Initial state (default zero: static equilibrium).
        block : int
            Steps per block of the blocked recurrence (a tuning knob, not a physical one).

        Returns
        -------
        Response

        Notes
        -----
        The recurrence ``x[k+1] = Ad x[k] + b[k]`` is evaluated in blocks of ``K`` steps:
        within a block, ``x[j+i] = Ad^i x[j] + sum_l Ad^(i-1-l) b[j+l]``; the sums of all
        blocks are one matrix product with a block-Toeplitz matrix of powers of ``Ad``, the
        block-start states a short loop. Same values as the plain loop to rounding
        (about 1e-15 relative), several times faster in Python.

        """
        u = np.asarray(u, dtype=float)
        if u.ndim != 2 or u.shape[1] != len(self.inputs):
            raise ValueError(f'u must have shape (T, {len(self.inputs)}), got {u.shape}')
        steps = u.shape[0]
        n = self.Ad.shape[0]
        x0 = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float)
        forcing = u @ self.B0.T
        if self.hold == 'foh':
            forcing[:-1] += u[1:] @ self.B1.T
        x = _blocked_recurrence(self.Ad, forcing, x0, block)
        t = np.arange(steps) * self.dt
        return Response(t, x, u, self.continuous, self)

    def forced_response(self, forcing, u, x0=None, block=32):
        """
        Response of ``x[k+1] = Ad x[k] + forcing[k]``, with ``u`` the inputs at the samples.

        For inputs that are not held over a step (a road known between its samples), whose
        exact contribution to each step ``forcing`` already holds; ``u`` is what the
        outputs, powers and energies at the samples use.

        """
        forcing = np.asarray(forcing, dtype=float)
        x0 = np.zeros(self.Ad.shape[0]) if x0 is None else np.asarray(x0, dtype=float)
        x = _blocked_recurrence(self.Ad, forcing, x0, block)
        return Response(np.arange(len(forcing)) * self.dt, x, np.asarray(u, dtype=float),
                        self.continuous, self)

    def step_work_matrices(self):
        """
        Per element, the matrix ``W`` with ``w[k]^T W w[k]`` the energy it absorbs over step k.

        Exact for a zero-order hold: over a step ``w = [x; u]`` obeys ``dw/dt = F w`` with
        ``F = [[A, B], [0, 0]]``, so ``int_0^dt w^T Q w dt = w[k]^T W w[k]`` with
        ``W = int_0^dt e^(F^T s) Q e^(F s) ds``, from one matrix exponential (Van Loan, 1978:
        ``expm([[-F^T, Q], [0, F]] dt) = [[., G12], [0, G22]]``, ``W = G22^T G12``). ``Q`` is
        the element's power as a symmetric quadratic form in ``w``.

        """
        if self.hold != 'zoh':
            raise ValueError('exact step work is defined for a zero-order hold')
        if getattr(self, '_work', None) is None:
            model = self.continuous
            n, m = model.nstates, model.ninputs
            size = n + m
            F = np.zeros((size, size))
            F[:n, :n], F[:n, n:] = model.A, model.B
            self._work = {}
            for name, s in model.signals.items():
                Q = s.across.T @ s.through
                Q = 0.5 * (Q + Q.T)
                block = np.zeros((2 * size, 2 * size))
                block[:size, :size] = -F.T
                block[:size, size:] = Q
                block[size:, size:] = F
                G = expm(block * self.dt)
                self._work[name] = G[size:, size:].T @ G[:size, size:]
        return self._work


def _blocked_recurrence(Ad, forcing, x0, block):
    """States x[0..T-1] of ``x[k+1] = Ad x[k] + forcing[k]`` from ``x[0] = x0``."""
    steps, n = forcing.shape
    x = np.empty((steps, n))
    x[0] = x0
    if steps == 1:
        return x
    K = int(max(1, min(block, steps - 1)))
    powers = np.empty((K + 1, n, n))
    powers[0] = np.eye(n)
    for i in range(1, K + 1):
        powers[i] = Ad @ powers[i - 1]
    # toeplitz[i, l] = Ad^(i - l) for l <= i maps forcing[j + l] to x[j + 1 + i].
    lags = np.arange(K)[:, None] - np.arange(K)[None, :]
    blocks_il = np.where((lags >= 0)[:, :, None, None], powers[np.maximum(lags, 0)], 0.0)
    toeplitz = blocks_il.transpose(0, 2, 1, 3).reshape(K * n, K * n)
    transitions = steps - 1
    blocks = -(-transitions // K)
    padded = np.zeros((blocks * K, n))
    padded[:transitions] = forcing[:transitions]
    particular = (padded.reshape(blocks, K * n) @ toeplitz.T).reshape(blocks, K, n)
    starts = np.empty((blocks, n))
    state = x0
    last = powers[K]
    for b in range(blocks):
        starts[b] = state
        state = last @ state + particular[b, K - 1]
    stacked = powers[1:].reshape(K * n, n)
    homogeneous = (starts @ stacked.T).reshape(blocks, K, n)
    x[1:] = (homogeneous + particular).reshape(blocks * K, n)[:transitions]
    return x


class Response:
    """
    A simulated trajectory: ``t``, ``x``, ``u``, ``y`` and lookup by name.

    Attributes
    ----------
    t : ndarray, shape (T,)
    x : ndarray, shape (T, n)
    u : ndarray, shape (T, m)
    y : ndarray, shape (T, p)
        Outputs ``C x + D u``.

    """

    def __init__(self, t, x, u, model: StateSpace, discrete=None):
        self.t, self.x, self.u, self.model, self.discrete = t, x, u, model, discrete
        self.y = x @ model.C.T + u @ model.D.T

    def __getitem__(self, name):
        """Look up a state, input or output by name (outputs first)."""
        model = self.model
        if name in model._output_index:
            return self.y[:, model._output_index[name]]
        if name in model._state_index:
            return self.x[:, model._state_index[name]]
        if name in model._input_index:
            return self.u[:, model._input_index[name]]
        raise KeyError(f'{name!r} is not an output, state or input of the model')

    def power(self) -> Dict[str, np.ndarray]:
        """Power absorbed by every element over time [W]."""
        return self.model.element_power(self.x, self.u)

    def energy(self) -> Dict[str, np.ndarray]:
        """Energy stored in every storage element over time [J]."""
        return self.model.stored_energy(self.x, self.u)

    def work(self) -> Dict[str, np.ndarray]:
        """
        Energy absorbed by every element from ``t[0]`` to each sample [J], exactly.

        Sources absorb negative energy when they deliver it. Requires a response of a
        zero-order-hold discretisation (see :meth:`DiscreteStateSpace.step_work_matrices`).

        """
        if self.discrete is None:
            raise ValueError('work needs the discrete model that produced the response')
        w = np.concatenate([self.x, self.u], axis=1)[:-1]
        work = {}
        for name, W in self.discrete.step_work_matrices().items():
            per_step = np.einsum('ki,ij,kj->k', w, W, w)
            work[name] = np.concatenate([[0.0], np.cumsum(per_step)])
        return work


def names_with_units(model: StateSpace, names) -> Tuple[str, ...]:
    """``'v_front [m/s]'`` style labels for ``names``."""
    return tuple(f'{n} [{model.units.get(n, "")}]' for n in names)
