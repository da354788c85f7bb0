# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""The input side of a step-driven node: checks, stamp window, pairing by stamp, counts."""

import collections
import time

from active_suspension.protocol.stamps import (
    DROP_REASONS, InputError, stamp_from, StampWindow, step_time_ns)
import numpy as np

#: Most incomplete steps a :class:`StampSynchronizer` holds (beyond it those that can
#: never complete, else the newest, are evicted and counted).
MAX_PENDING = 64


def header_stamp(message):
    """
    Return ``message.header.stamp`` as integer nanoseconds, checked.

    Raises
    ------
    InputError
        ``'stamp'``: no stamp, or not a valid time.

    """
    try:
        stamp = message.header.stamp
        sec, nanosec = stamp.sec, stamp.nanosec
    except AttributeError:
        raise InputError('no header.stamp', 'stamp') from None
    try:
        return stamp_from(sec, nanosec)
    except (TypeError, ValueError) as error:
        if isinstance(error, InputError):
            raise
        raise InputError(f'stamp is not a time: {error}', 'stamp') from None


class StampSynchronizer:
    """
    Pairs the inputs of several topics that belong to one step (the same stamp).

    Parameters
    ----------
    topics : sequence of str
        The inputs of one step.
    max_pending : int
        Most incomplete steps held; beyond it :attr:`evicted` counts what goes: first every
        step that can never complete (each topic it misses has already delivered a later
        stamp), else the newest. So a topic that lags the others by more than
        ``max_pending`` steps completes the steps kept as it catches up, and a flood of
        stamps ahead cannot push out the steps in use.
    rate_hz : float, optional
        Lockstep: the plant's rate (stamps are step times, ``step_time_ns``). Steps are
        then released in order: after a step, a set that completes for a later stamp than
        the next step is held until the next step's set completes (it was lost and is
        resent) or for ``hold`` seconds of wall time (the plant went on without it); then
        the held steps go in stamp order, and the steps given up on are counted in
        :attr:`skipped`.
    hold : float
        [s] See ``rate_hz``.

    Notes
    -----
    :meth:`add` returns the sets it releases. A set completed again for a stamp already
    released is ``'repeat'`` (a resend: the caller answers again with what it answered for
    that stamp), for the newest stamp and, in lockstep, for the last ``max_pending`` ones (an
    answer lost on its way is asked for again after later steps went through); a message
    for any other older stamp is ``'old'`` (dropped and counted by the caller). Incomplete
    sets older than a released one are forgotten and counted in :attr:`dropped`.

    """

    def __init__(self, topics, max_pending=MAX_PENDING, rate_hz=None, hold=0.25):
        self.topics = tuple(topics)
        self.max_pending = max(1, int(max_pending))
        self.rate_hz = rate_hz
        self.hold = float(hold)
        self.last_stamp = None
        self.dropped = 0
        self.evicted = 0
        self.skipped = 0
        self._pending = {}
        self._newest = {}       # topic -> newest stamp seen
        self._held_since = None  # wall time a complete set began to wait for the next step
        self.released = collections.deque(maxlen=self.max_pending if rate_hz else 1)
        self._again = {}        # released stamp -> the messages of its resend so far
        self._expected = None   # lockstep: the stamp of the next step, once one went

    def _complete(self, entry):
        return len(entry) == len(self.topics)

    def _evict(self):
        dead = [s for s, entry in self._pending.items() if not self._complete(entry) and
                all(self._newest.get(t, -1) > s for t in self.topics if t not in entry)]
        for s in dead or [max(self._pending)]:
            del self._pending[s]
        self.evicted += len(dead) or 1

    @property
    def pending(self):
        """Return how many steps are held (incomplete, or complete and waiting in lockstep)."""
        return len(self._pending)

    def add(self, topic, stamp, message, wall=None):
        """
        Add a message; return the list of ``(kind, stamp, messages)`` it releases.

        ``kind`` is ``'new'``, ``'repeat'`` or ``'old'``; ``messages`` is a dict topic ->
        message (``None`` for ``'old'``). The list is empty while no set is complete.

        """
        if self.last_stamp is not None and stamp <= self.last_stamp:
            return self._resent(topic, stamp, message)
        entry = self._pending.get(stamp)
        self._newest[topic] = max(self._newest.get(topic, stamp), stamp)
        if entry is None:
            entry = self._pending[stamp] = {}
            if len(self._pending) > self.max_pending:
                self._evict()
                if stamp not in self._pending:
                    return self._release_held(wall)
        entry[topic] = message
        if not self._complete(entry):
            return self._release_held(wall)
        if self._expected is not None and stamp != self._expected:
            if self._held_since is None:
                self._held_since = time.monotonic() if wall is None else wall
            return self._release_held(wall)
        return self._release(stamp)

    def _release(self, stamp):
        # Release the complete step at stamp, then (lockstep) the held steps that follow it.
        released = []
        while True:
            entry = self._pending.pop(stamp)
            stale = [s for s in self._pending if s < stamp]
            for s in stale:
                del self._pending[s]
            self.dropped += len(stale)
            self.last_stamp = stamp
            self.released.append(stamp)
            if self._again:
                self._again.pop(stamp, None)
            released.append(('new', stamp, entry))
            if self.rate_hz is None:
                return released
            stamp = self._expected = self._next(stamp)
            following = self._pending.get(stamp)
            if following is None or not self._complete(following):
                if self._held_since is not None and not self._held():
                    self._held_since = None
                return released

    def _resent(self, topic, stamp, message):
        # A message for a stamp released before: part of a resend of that step, or old.
        if stamp not in self.released:
            return [('old', stamp, None)]
        entry = self._again.setdefault(stamp, {})
        entry[topic] = message
        if not self._complete(entry):
            if len(self._again) > self.max_pending:
                del self._again[min(self._again)]
            return []
        del self._again[stamp]
        return [('repeat', stamp, entry)]

    def _index(self, stamp):
        return int(round(stamp * self.rate_hz * 1e-9))

    def _next(self, stamp):
        return step_time_ns(self._index(stamp) + 1, self.rate_hz)

    def _held(self):
        return any(self._complete(entry) for entry in self._pending.values())

    def _release_held(self, wall):
        # Lockstep: give up on the next step once a later complete one waited `hold`.
        if self._held_since is None:
            return []
        wall = time.monotonic() if wall is None else wall
        if wall - self._held_since < self.hold:
            return []
        self._held_since = None
        first = min(s for s, entry in self._pending.items() if self._complete(entry))
        for s in [s for s in self._pending if s < first]:
            del self._pending[s]
        self.skipped += max(self._index(first) - self._index(self.last_stamp) - 1, 0)
        return self._release(first)


class InputStatistics:
    """
    Count one input's messages and its latency (receive time minus ``header.stamp``).

    :meth:`window` returns the rate and latencies since the previous call, for a
    ``/diagnostics`` report; ``deadline`` [s] is the latency above which a message counts
    as a deadline miss (it arrived too late for its step). :meth:`reject` counts a
    dropped message by reason (:attr:`dropped`, :attr:`rejected` the total).

    """

    def __init__(self, deadline):
        self.deadline = deadline
        self.received = 0
        self.rejected = 0
        self.dropped = dict.fromkeys(DROP_REASONS, 0)
        self.deadline_misses = 0
        self._latencies = []
        self._window_start = (time.monotonic(), 0)

    def add(self, latency=None):
        """Count a message received ``latency`` [s] after its stamp (None: not measured)."""
        self.received += 1
        if latency is None:
            return
        self._latencies.append(latency)
        if latency > self.deadline:
            self.deadline_misses += 1

    def reject(self, reason):
        """Count a message dropped for ``reason`` (one of :data:`DROP_REASONS`)."""
        self.rejected += 1
        self.dropped[reason] = self.dropped.get(reason, 0) + 1

    def window(self, now=None):
        """Return ``{'rate [Hz]', 'latency mean [ms]', 'latency max [ms]'}`` since last call."""
        now = time.monotonic() if now is None else now
        start, count = self._window_start
        elapsed = now - start
        latencies = np.array(self._latencies) if self._latencies else np.zeros(1)
        self._latencies = []
        self._window_start = (now, self.received)
        return {'rate [Hz]': (self.received - count) / elapsed if elapsed > 0 else 0.0,
                'latency mean [ms]': float(np.mean(latencies)) * 1e3,
                'latency max [ms]': float(np.max(latencies)) * 1e3}


class StepInput:
    """
    The input side of a step-driven node (estimator, controller).

    Every message is read and checked by its topic's parser (an :class:`InputError` drops
    it, counted by reason), then its stamp is held to the window below (``'stamp'``), then
    paired with the other topics' messages of the same stamp (:class:`StampSynchronizer`,
    in step order in lockstep).

    Parameters
    ----------
    parsers : mapping
        Topic -> function of a message returning its checked values (raising
        :class:`InputError`); the topics of one step.
    lockstep : bool
        The plant's clock mode.
    dt : float
        Plant step [s] (the latency deadline).
    max_ahead : float
        [s] A stamp further than this ahead of the node's clock is dropped. In lockstep mode
        the reference is the newest of the node's simulated clock plus one step (a
        lockstep plant sends a step's sensors before that step's ``/clock``) and the last
        step completed; in realtime mode the node's (wall) clock.
    max_age : float
        [s] Realtime mode: a stamp older than this when it arrives is dropped. Not used in
        lockstep mode, where any stamp before the last step completed is dropped (a resend
        of that step is answered again, see :attr:`repeats`).
    max_pending : int
        Steps held at most (see :class:`StampSynchronizer`).
    hold : float
        [s] Lockstep: how long a step complete ahead of a missing one waits for it.
    stamp_of : callable
        Message -> its stamp [ns] (default :func:`header_stamp`).

    """

    def __init__(self, parsers, lockstep, dt, max_ahead, max_age, max_pending=MAX_PENDING,
                 hold=0.25, stamp_of=header_stamp):
        self.parsers = dict(parsers)
        self.topics = tuple(self.parsers)
        self.lockstep = bool(lockstep)
        self.dt = float(dt)
        self.dt_ns = int(round(self.dt * 1e9))
        self.window = StampWindow(max_ahead, None if lockstep else max_age)
        self.stamp_of = stamp_of
        self.synchronizer = StampSynchronizer(
            self.topics, max_pending, 1.0 / self.dt if lockstep else None, hold)
        self.statistics = {topic: InputStatistics(deadline=dt) for topic in self.topics}
        self.last_valid = dict.fromkeys(self.topics)
        self.last_step_wall = None
        self.steps = 0
        self.repeats = 0
        self.last_error = None
        self._rejected = 0

    @property
    def dropped(self):
        """Return the drops so far, topic -> reason -> count."""
        return {topic: dict(s.dropped) for topic, s in self.statistics.items()}

    @property
    def rejected(self):
        """Return the number of messages dropped so far, every topic and reason."""
        return self._rejected

    def reject(self, topic, error):
        """Count a message of ``topic`` dropped for ``error`` (an :class:`InputError`)."""
        self.statistics[topic].reject(error.reason)
        self._rejected += 1
        self.last_error = (topic, error)

    def take(self, topic, message, now_ns, wall=None):
        """
        Take one message received at the node's clock ``now_ns`` [ns] (wall time ``wall``).

        ``now_ns`` may be a function returning it: in lockstep mode it is then read only for
        a stamp further ahead of the last step than ``max_ahead`` (reading a node's clock
        costs more than the rest of the window check).

        Returns
        -------
        list of (kind, stamp, values)
            The steps this message released, in stamp order: ``kind`` ``'new'`` for a new
            step (``values``: topic -> checked values), ``'repeat'`` for the last step again
            (a resend; ``values`` None), ``stamp`` the step's. Empty while a step is
            incomplete, or when the
            message was dropped (counted; :attr:`last_error` says why).

        """
        wall = time.monotonic() if wall is None else wall
        if not self.lockstep and callable(now_ns):
            now_ns = now_ns()
        try:
            stamp = self.stamp_of(message)
            values = self.parsers[topic](message)
            self._check_window(stamp, now_ns)
        except InputError as error:
            self.reject(topic, error)
            return []
        self.statistics[topic].add(None if self.lockstep else (now_ns - stamp) * 1e-9)
        self.last_valid[topic] = wall
        steps = []
        for kind, stamp, values in self.synchronizer.add(topic, stamp, values, wall):
            if kind == 'old':   # not reached: the window refuses it first
                self.reject(topic, InputError('older than the steps answered', 'stamp'))
            elif kind == 'repeat':
                self.repeats += 1
                steps.append((kind, stamp, None))
            else:
                self.steps += 1
                self.last_step_wall = wall
                steps.append((kind, stamp, values))
        return steps

    def _check_window(self, stamp, now_ns):
        last = self.synchronizer.last_stamp
        if last is not None and stamp < last and stamp not in self.synchronizer.released:
            raise InputError(f'stamp {stamp * 1e-9:.9f} s is older than the last step, '
                             f'{last * 1e-9:.9f} s', 'stamp')
        if self.lockstep:
            reference = last or 0
            if self.window.ahead(stamp, reference):     # ahead of the last step: the clock?
                now = now_ns() if callable(now_ns) else now_ns
                reference = max(now + self.dt_ns, reference)
            self.window.check(stamp, reference, who='the last step or the clock')
        else:
            self.window.check(stamp, now_ns, now_ns, who='the clock')

    def stale(self, wall, timeout):
        """
        Return ``[(topic, age)]`` of the topics without a valid message for ``timeout`` [s].

        Topics that never had one are left out (the node is still waiting for them).

        """
        return [(topic, wall - last) for topic, last in self.last_valid.items()
                if last is not None and wall - last > timeout]

    def stale_report(self, wall, timeout, now_ns, what):
        """
        Return what is stale, one line for /diagnostics, or ``''`` when nothing is.

        Realtime mode: stale once the last complete step is older than ``timeout`` [s] of
        wall time (``'estimate/road_force stale for 0.35 s'``, naming each topic without a
        valid message for that long). Lockstep mode, where time stands while the graph
        waits: only while a step is due (the node's clock ``now_ns`` is ahead of the last
        step) and has been waited for longer than ``timeout`` (``'waiting for estimates of
        step 120 for 2.0 s'``). Before the first step nothing is stale (still waiting).

        """
        if self.last_step_wall is None:
            return ''
        waited = wall - self.last_step_wall
        if waited <= timeout:
            return ''
        topics = ', '.join(f'{topic} stale for {age:.2f} s'
                           for topic, age in self.stale(wall, timeout))
        if self.lockstep:
            last = self.synchronizer.last_stamp
            if last is None or now_ns <= last:
                return ''
            step = int(round(now_ns * 1e-9 / self.dt))
            text = f'waiting for {what} of step {step} for {waited:.2f} s'
            return text + (f' ({topics})' if topics else '')
        return topics or f'no complete step of {what} for {waited:.2f} s'

    def drop_summary(self):
        """Return the drops so far as one line: ``'sensors/imu: 2 non-finite; ...'``."""
        parts = []
        for topic, statistics in self.statistics.items():
            counts = ', '.join(f'{count} {reason}' for reason, count in
                               statistics.dropped.items() if count)
            if counts:
                parts.append(f'{topic}: {counts}')
        if self.synchronizer.dropped:
            parts.append(f'{self.synchronizer.dropped} incomplete steps')
        if self.synchronizer.evicted:
            parts.append(f'{self.synchronizer.evicted} pending steps evicted')
        if self.synchronizer.skipped:
            parts.append(f'{self.synchronizer.skipped} steps skipped')
        return '; '.join(parts)

    @property
    def troubled(self):
        """Return whether any message or step was dropped or evicted so far."""
        sync = self.synchronizer
        return bool(self.rejected or sync.dropped or sync.evicted or sync.skipped)

    def report_values(self, window=True, now=None):
        """
        Return the input part of a step-driven node's /diagnostics values.

        Realtime mode: each topic's latency mean and max since the last window (``window``
        rolls it; False for an out-of-period report, which leaves it). Then the deadline
        misses, the drops (:meth:`diagnostic_values`) and their total.

        """
        values = {}
        misses = 0
        for topic, statistics in self.statistics.items():
            if window:
                latency = statistics.window(now)
                if not self.lockstep:
                    values[f'{topic} latency mean [ms]'] = latency['latency mean [ms]']
                    values[f'{topic} latency max [ms]'] = latency['latency max [ms]']
            misses += statistics.deadline_misses
        values['deadline misses'] = misses
        values.update(self.diagnostic_values())
        values['rejected'] = self.rejected
        return values

    def diagnostic_values(self):
        """Return the drop counts for /diagnostics: per topic, total and per reason."""
        values = {}
        for topic, statistics in self.statistics.items():
            values[f'{topic} dropped'] = statistics.rejected
            for reason, count in statistics.dropped.items():
                values[f'{topic} dropped {reason}'] = count
        values['incomplete steps dropped'] = self.synchronizer.dropped
        values['pending steps'] = self.synchronizer.pending
        values['pending steps evicted'] = self.synchronizer.evicted
        values['steps skipped'] = self.synchronizer.skipped
        values['resends answered'] = self.repeats
        return values
