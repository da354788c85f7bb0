# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""The step of many estimators and control laws at once, each point its own object's twin."""

from active_suspension.control.estimators import (ACTUATOR_ROWS, Estimate, KalmanEstimator,
                                                  ROAD_FORCE_ROWS)
from active_suspension.control.laws import (CounterForce, Groundhook, Lqr, Passive, Preview,
                                            Skyhook)
from active_suspension.model.sensors import AT_REST, MEASUREMENTS
import numpy as np


class StackedMatrix:
    """
    One matrix per point, applied to one vector per point: ``y[p] = M[p] @ x[p]``.

    Points that share a matrix (the same vehicle, noise and estimator) are one matrix
    product; the matrices that differ, one batched product.

    """

    def __init__(self, matrices):
        matrices = np.asarray(matrices, dtype=float)
        self.stack = matrices
        if all(np.array_equal(matrices[0], m) for m in matrices[1:]):
            self._shared = matrices[0].T.copy()
        else:
            self._shared = None

    def __matmul__(self, x):
        """Return ``M[p] @ x[p]`` for every point, shape (P, rows)."""
        if self._shared is not None:
            return x @ self._shared
        return np.einsum('pij,pj->pi', self.stack, x)

    def rows(self, x):
        """Return ``M[p] @ x[k, p]`` for steps ``k`` of every point, shape (K, P, rows)."""
        if self._shared is not None:
            # one product of every step's rows (a (K, P, c) product is K of them)
            x = np.ascontiguousarray(x)
            return (x.reshape(-1, x.shape[-1]) @ self._shared).reshape(x.shape[:-1] + (-1,))
        return np.einsum('pij,kpj->kpi', self.stack, x)


class BatchDelay:
    """Delay lines of ``steps[p]`` samples per point (the :class:`DelayLine` of each)."""

    def __init__(self, steps, width, initial=0.0):
        self.steps = np.asarray(steps, dtype=np.int64)
        self.length = int(self.steps.max(initial=0)) + 1
        self._buffer = np.empty((len(self.steps), self.length, width))
        self._buffer[:] = np.asarray(initial, dtype=float)
        self._points = np.arange(len(self.steps))
        self._k = 0
        self._zero = not np.any(self.steps)
        self._uniform = bool(np.all(self.steps == self.length - 1))

    def push(self, value):
        """Put this step's samples in, return each point's sample of ``steps[p]`` ago."""
        if self._zero:
            return value.copy()
        self._buffer[:, self._k % self.length] = value
        if self._uniform:
            out = self._buffer[:, (self._k - self.length + 1) % self.length].copy()
        else:
            out = self._buffer[self._points, (self._k - self.steps) % self.length]
        self._k += 1
        return out


class BatchEstimate:
    """The estimates of a batch: :meth:`Estimate.to_vector` of each point, as rows."""

    def __init__(self, vectors):
        self.vectors = vectors

    road_force = property(lambda self: self.vectors[:, 0:2])
    body_displacement = property(lambda self: self.vectors[:, 2:4])
    body_velocity = property(lambda self: self.vectors[:, 4:6])
    wheel_velocity = property(lambda self: self.vectors[:, 6:8])
    road_velocity = property(lambda self: self.vectors[:, 8:10])
    state = property(lambda self: self.vectors[:, 10:])


class BatchKalman:
    """:meth:`KalmanEstimator.update` of every point at once (same model structure)."""

    def __init__(self, filters):
        first = filters[0]
        self._n = first._n
        self._force_mode = first._force_mode
        self._z, self._road_z = first._z, first._road_z
        self._started = False
        self._fuse(filters)

    def _fuse(self, filters):
        """
        Build the step as one product: ``[v_head; xi'] = M_xi xi + M_y (y - AT_REST)``.

        With ``a = S y`` the actuator rows, the filter's ``p = F xi + G a`` (``p = xi`` at
        the first step), ``xi' = p + K (y - H p - Ha a)``; the estimate vector ``v`` is
        linear in ``xi'`` and ``y`` (the road force measured or estimated, the states and
        the velocities the laws read), ``v = E xi' + R y``; its states are the first ``n``
        entries of ``xi'``, so the product gives ``[v_head; xi']`` and ``v`` is its first
        ``10 + n`` entries.

        """
        count = len(MEASUREMENTS)
        n, width = self._n, self._n + 2
        select = np.zeros((2, count))
        select[[0, 1], ACTUATOR_ROWS] = 1.0
        steady, first = [], []
        made = {}       # the points that share a filter object (simulate_batch's) share these
        for p, f in enumerate(filters):
            if id(f) in made:
                steady.append(steady[made[id(f)]])
                first.append(first[made[id(f)]])
                continue
            made[id(f)] = p
            H = np.zeros((count, width))
            Ha = np.zeros((count, 2))
            K = np.zeros((width, count))
            H[f._used], Ha[f._used], K[:, f._used] = f._H, f._Ha, f.gain
            E = np.zeros((10, width))      # the vector's entries before its states
            R = np.zeros((10, count))
            for axle in range(2):
                if f.reads_road_force:
                    R[axle, ROAD_FORCE_ROWS[axle]] = 1.0
                elif self._force_mode:
                    E[axle, n + axle] = 1.0
                else:
                    E[axle, self._road_z[axle]] = f._stiffness[axle]
                    E[axle, n + axle] = f._damping[axle]
                E[2 + axle, self._z[axle]] = 1.0
                E[4 + axle, :n] = f._C[f._v[axle], :n]
                if f._wheel[axle] is not None:
                    E[6 + axle, :n] = f._C[f._wheel[axle], :n]
                if not self._force_mode:
                    E[8 + axle, n + axle] = 1.0
            update = np.eye(width) - K @ H
            for out, (M_xi, M_a) in ((steady, (update @ f._F, update @ f._G - K @ Ha)),
                                     (first, (update, -K @ Ha))):
                M_y = K + M_a @ select
                # the vector's last n entries are the states, xi's first n: the rows
                # [E_head; I] give [v_head; xi'], v its first 10 + n columns
                out.append((np.vstack([E @ M_xi, M_xi]), np.vstack([E @ M_y + R, M_y])))
        # one product of q = [xi; y - AT_REST] per step: [M_xi M_y] q
        self._steady = StackedMatrix([np.hstack(m) for m in steady])
        self._first = StackedMatrix([np.hstack(m) for m in first])
        self._q = np.zeros((len(filters), width + count))

    def update(self, y):
        """Take the sensor samples of one step (rows), return the estimate vectors."""
        width = self._n + 2
        np.subtract(y, AT_REST, out=self._q[:, width:])
        out = (self._steady if self._started else self._first) @ self._q
        self._started = True
        self._q[:, :width] = out[:, 10:]
        return out[:, :10 + self._n]


class ScalarEstimators:
    """Estimators without a batched form, stepped point by point (any registered method)."""

    def __init__(self, filters):
        self._filters = filters

    def update(self, y):
        """Return the estimate vectors of the points' own filters."""
        return np.array([f.update(row).to_vector() for f, row in zip(self._filters, y)])


def batch_estimator(filters):
    """Return the batched step of ``filters`` (one per point)."""
    if all(type(f) is KalmanEstimator for f in filters):
        return BatchKalman(filters)
    return ScalarEstimators(filters)


# -- laws ------------------------------------------------------------------------------------

class BatchSkyhook:
    """:class:`Skyhook` of each point."""

    def __init__(self, laws):
        self._damping = np.array([law.damping for law in laws])[:, None]
        self._compensation = np.array([law.compensation for law in laws])[:, None]

    def command(self, estimate):
        """Return ``-c_sky * v_body + c_comp * (v_body - v_wheel)`` per point."""
        body = estimate.body_velocity
        return -self._damping * body + self._compensation * (body - estimate.wheel_velocity)


class BatchLqr:
    """:class:`Lqr` of each point with the tracked actuator lag (without: :class:`BatchLinear`)."""

    def __init__(self, laws):
        self._states = laws[0]._states
        n = laws[0]._n
        self._state_gain = StackedMatrix([-law.K[:, :n] for law in laws])
        self._force_gain = StackedMatrix([law.K[:, n:] for law in laws])
        self._lag = np.array([law._lag for law in laws])[:, None]
        self._force = np.array([law._force for law in laws], dtype=float)

    def command(self, estimate):
        """Return ``-K x`` minus the tracked force's part per point."""
        command = (self._state_gain @ estimate.state[:, self._states]
                   - self._force_gain @ self._force)
        self._force = self._lag * self._force + (1.0 - self._lag) * command
        return command


class BatchPreview:
    """:class:`Preview` of each point (all with or all without the skyhook feedback)."""

    def __init__(self, laws):
        self._gain = np.array([law.gain for law in laws])
        self._ratio = np.array([law.rear_over_front for law in laws])
        self._feedback = None
        if laws[0].feedback is not None:
            self._feedback = BatchSkyhook([law.feedback for law in laws])
            self._scale = self._gain * self._ratio
        self._front = BatchDelay([law._front.steps for law in laws], 1)

    def command(self, estimate):
        """Return the feedback's command plus the rear's feed-forward per point."""
        if self._feedback is None:
            front = estimate.road_force[:, 0]
            earlier = self._front.push(front[:, None])[:, 0]
            return -self._gain[:, None] * np.column_stack([front, self._ratio * earlier])
        earlier = self._front.push(estimate.road_velocity[:, :1])[:, 0]
        command = self._feedback.command(estimate)
        command[:, 1] -= self._scale * earlier
        return command


#: Entries of the estimate vector (:meth:`Estimate.to_vector`) per quantity, front and rear.
_ROAD_FORCE, _BODY_VELOCITY, _WHEEL_VELOCITY, _STATE = (0, 1), (4, 5), (6, 7), 10


def linear_gain(law, width):
    """Return the gain ``G`` (2, width) with ``command = G v`` of a memoryless linear law."""
    gain = np.zeros((2, width))
    axles = np.arange(2)
    if type(law) is CounterForce:
        gain[axles, _ROAD_FORCE] = -law.gain
    elif type(law) is Skyhook:       # -c_sky v_body + c_comp (v_body - v_wheel)
        gain[axles, _BODY_VELOCITY] = law.compensation - law.damping
        gain[axles, _WHEEL_VELOCITY] = -law.compensation
    elif type(law) is Groundhook:
        gain[axles, _WHEEL_VELOCITY] = law.damping
    elif type(law) is Lqr:          # unlagged: -K x
        gain[:, _STATE + np.asarray(law._states)] = -law.K
    return gain


class BatchLinear:
    """
    Memoryless linear laws of each point, in any mix: ``command = G[p] v[p]``.

    Counter force, skyhook, groundhook, passive and the LQR without the lag. The few
    distinct gains of a batch are one product of every point's estimate with all of them,
    each point then taking its own; many distinct gains, a batched product.

    """

    #: Most distinct gains taken as one product.
    SHARED = 16

    def __init__(self, laws, width):
        gains = np.array([linear_gain(law, width) for law in laws])
        distinct, which = np.unique(gains.reshape(len(laws), -1), axis=0, return_inverse=True)
        self._points = np.arange(len(laws))
        if len(distinct) <= self.SHARED:
            self._which = which.ravel()
            self._all = distinct.reshape(-1, 2, width).transpose(2, 0, 1).reshape(width, -1)
            self._stack = None
        else:
            self._stack = StackedMatrix(gains)

    def command(self, estimate):
        """Return each point's ``G v``."""
        if self._stack is not None:
            return self._stack @ estimate.vectors
        every = (estimate.vectors @ self._all).reshape(len(self._points), -1, 2)
        return every[self._points, self._which]


class ScalarLaws:
    """Laws without a batched form, stepped point by point (any registered law)."""

    def __init__(self, laws):
        self._laws = laws

    def command(self, estimate):
        """Return each point's own law's command."""
        return np.array([law.command(Estimate.from_vector(v))
                         for law, v in zip(self._laws, estimate.vectors)])


#: The batched twin of each law class with a state (exact classes: a subclass steps point
#: by point); the memoryless linear ones are :class:`BatchLinear`.
BATCH_LAWS = {Lqr: BatchLqr, Preview: BatchPreview}


#: Laws whose batched form is :class:`BatchLinear` (LQR: without the lag).
LINEAR_LAWS = (CounterForce, Skyhook, Groundhook, Passive)


def _law_kind(law):
    cls = type(law)
    if cls in LINEAR_LAWS or cls is Lqr and law._lag is None:
        return (BatchLinear,)
    if cls not in BATCH_LAWS:
        return (ScalarLaws,)
    if cls is Lqr:
        return (cls,)
    if cls is Preview:
        if law.timed:       # reads road/preview: simulate_batch runs it alone
            raise ValueError('a batch cannot step the preview law with road/preview')
        return (cls, law.feedback is None)
    return (cls,)


def law_order(name):
    """Return where the points of law ``name`` go in a batch: the linear laws together."""
    return (name not in ('counter_force', 'skyhook', 'groundhook', 'passive'), name)


class BatchLaws:
    """The control laws of a batch: the points of each law (and form) stepped together."""

    def __init__(self, laws, width):
        groups = {}
        for p, law in enumerate(laws):
            groups.setdefault(_law_kind(law), []).append(p)
        self._count = len(laws)
        self._groups = []
        #: True: every law is linear and time-invariant from rest (a batched form: zero
        #: estimates give zero commands and leave its state as it was), so a delay of its
        #: estimates may as well delay its commands.
        self.linear = ScalarLaws not in {kind[0] for kind in groups}
        for kind, points in groups.items():
            members = [laws[p] for p in points]
            if kind[0] is ScalarLaws:
                step = ScalarLaws(members)
            elif kind[0] is BatchLinear:
                step = BatchLinear(members, width)
            else:
                step = BATCH_LAWS[kind[0]](members)
            contiguous = points[-1] - points[0] + 1 == len(points)
            self._groups.append((slice(points[0], points[-1] + 1) if contiguous
                                 else np.array(points), step))
        self._whole = len(self._groups) == 1

    def command(self, vectors):
        """Return the commands (P, 2) of every point for the estimate vectors (P, width)."""
        if self._whole:
            return self._groups[0][1].command(BatchEstimate(vectors))
        command = np.empty((self._count, 2))
        for points, step in self._groups:
            command[points] = step.command(BatchEstimate(vectors[points]))
        return command
