# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""The step protocol of the estimator and controller: one answer per complete input set."""

import collections

from active_suspension.protocol.status import ERROR, OK, WARN

#: Wall-time period of the realtime stale-input watchdog (:meth:`StepProtocol.watchdog`) [s].
WATCHDOG_PERIOD = 0.01


class StepProtocol:
    """
    A node that answers each complete set of inputs (one stamp) with one computed step.

    Every message goes through ``step_input`` (a
    :class:`~active_suspension.protocol.inputs.StepInput`: checks, window, pairing); each
    new step it releases is computed by ``compute(stamp, values)`` and sent by
    ``outbox.send(stamp, answer)``; a repeated stamp (the plant resending an unanswered
    step) by ``outbox.resend(stamp)``, that step's answer again. Realtime mode: once inputs are
    stale for ``input_timeout`` [s] of wall time (:meth:`watchdog`), the node is *stale*:
    ``outbox.stale(clock_ns)`` is called at every watchdog tick (the controller sends zero
    force, the estimator nothing), and when inputs return ``restart()`` starts the core
    again (what it held is of the car before the gap) before the step is computed.

    Realtime mode with ``newest_only`` (:attr:`newest_only`): every step is computed (the
    filter and the delay lines see every sample, as offline), but of the steps computed
    between two :meth:`flush` calls only the newest is sent: a node that fell behind its
    inputs answers with what is newest instead of working through answers that are already
    late (the node calls :meth:`flush` once it has taken what was waiting; the steps not
    sent are counted in :attr:`superseded`). Lockstep sends every step.

    Parameters
    ----------
    step_input : StepInput
        The node's inputs.
    compute : callable
        ``(stamp, values) -> answer`` (values: topic -> checked values).
    outbox : object
        ``send(stamp, answer)``, ``resend(stamp)``, ``stale(clock_ns)``, ``report()``
        (publish the status now, out of its period).
    restart : callable
        Builds the core again after a stale period.
    input_timeout : float
        [s] of wall time.
    what : str
        What the inputs are, for the texts: ``'sensors'``, ``'estimates'``.
    log : object
        ``info(text)``, ``warning(text, throttle=None)``.
    may_compute : callable, optional
        ``(stamp, wall) -> bool``: whether a complete new step may be computed now (a
        lockstep controller's road preview, :class:`~active_suspension.protocol.preview.
        PreviewGate`). A step it refuses is held, and the steps after it behind it, until
        :meth:`retry` finds it may (the node calls it when what it waits for comes, and on
        a timer). None: every complete step at once.

    """

    def __init__(self, step_input, compute, outbox, restart, input_timeout, what, log,
                 may_compute=None):
        self.step_input, self.compute, self.outbox = step_input, compute, outbox
        self.may_compute = may_compute
        self._held = collections.deque()    # released steps waiting for may_compute
        self.restart, self.input_timeout, self.what, self.log = restart, input_timeout, \
            what, log
        self.lockstep = step_input.lockstep
        self.steps = 0
        self.stale = False
        self.stale_periods = 0      # times the node went stale
        self.stale_ticks = 0        # watchdog ticks while stale
        self.last_stamp = None
        #: realtime: send only the newest step computed before :meth:`flush`
        self.newest_only = False
        self.superseded = 0         # steps computed and not sent: a newer one was ready
        self._unsent = None         # (stamp, answer) computed, not yet sent

    def take(self, topic, message, now_ns, wall):
        """Take one message at the node's clock ``now_ns`` (or a function returning it)."""
        rejected = self.step_input.rejected
        steps = self.step_input.take(topic, message, now_ns, wall)
        if self.step_input.rejected != rejected:
            bad_topic, error = self.step_input.last_error
            self.log.warning(f'dropped a {bad_topic} message ({error.reason}): {error}',
                             throttle=5.0)
        if self.may_compute is not None:
            self._held.extend(steps)
            self.retry(wall)
            return
        self._run(steps)

    @property
    def held(self):
        """Return how many released steps wait for ``may_compute``."""
        return len(self._held)

    def retry(self, wall):
        """Compute the held steps, in order, as far as ``may_compute`` lets (at ``wall``)."""
        while self._held:
            kind, stamp, _ = self._held[0]
            if kind == 'new' and not self.may_compute(stamp, wall):
                return
            self._run([self._held.popleft()])

    def _run(self, steps):
        for kind, stamp, values in steps:
            if kind == 'repeat':
                self.outbox.resend(stamp)
                continue
            if self.stale:
                self.stale = False
                self.restart()
                self.log.info(f'{self.what} are back: restarted')
                self.outbox.report()
            answer = self.compute(stamp, values)
            self.last_stamp = stamp
            self.steps += 1
            if self.newest_only and not self.lockstep:
                if self._unsent is not None:
                    self.superseded += 1
                self._unsent = (stamp, answer)
            else:
                self.outbox.send(stamp, answer)

    def flush(self):
        """Send the newest step computed and not sent yet (:attr:`newest_only`), if any."""
        unsent, self._unsent = self._unsent, None
        if unsent is not None:
            self.outbox.send(*unsent)

    def resume(self):
        """
        Await the inputs afresh, as before the first step: the node is active again.

        Nothing is stale until the next complete step (in realtime the watchdog would
        otherwise count the inactive period as a stale one); the counts stay.

        """
        self.stale = False
        self._unsent = None
        self.step_input.last_step_wall = None
        self.step_input.last_valid = dict.fromkeys(self.step_input.topics)

    def stale_report(self, wall, now_ns):
        """Return what is stale, one line (see ``StepInput.stale_report``), or ``''``."""
        return self.step_input.stale_report(wall, self.input_timeout, now_ns, self.what)

    def watchdog(self, wall, clock_ns):
        """Realtime mode, every :data:`WATCHDOG_PERIOD`: notice stale inputs, act on them."""
        if not self.stale:
            report = self.stale_report(wall, clock_ns)
            if not report:
                return
            self.stale = True
            self.stale_periods += 1
            self.log.warning(f'{self.what} stale: {report}')
            self.outbox.report()
        self.stale_ticks += 1
        self.outbox.stale(clock_ns)

    def status(self, wall, now_ns, window=True):
        """
        Return ``(level, stale, values)`` of the node's inputs for ``/diagnostics``.

        ``level`` is ERROR while inputs are stale (``stale``: the line saying so), WARN once
        any input was dropped, else OK. ``window`` rolls the latency window.

        """
        values = self.step_input.report_values(window, wall)
        stale = self.stale_report(wall, now_ns)
        values['stale'] = stale or 'no'
        if not self.lockstep:
            values['steps not sent (a newer one was ready)'] = self.superseded
        level = ERROR if stale else WARN if self.step_input.troubled else OK
        return level, stale, values
