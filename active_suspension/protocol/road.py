# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""The road_profile node's answer to simulated time: which samples each /clock tick sends."""

import collections

#: Samples kept to answer a repeated /clock tick with (more than the look-ahead).
RESEND_MEMORY = 64


class RoadClock:
    """
    One road sample per period of simulated time, the road ahead, and resends.

    :meth:`tick` takes each ``/clock`` time [ns]: the first tick and every tick that
    reaches the next multiple of the period sends a sample at the tick's time (a clock
    jumping several periods gives one sample, at its time), then the samples of the next
    ``lookahead`` periods (a speed known in advance determines them, so a lockstep plant
    finds the next step's sample waiting). The same tick again (a lockstep plant resending
    a step whose sample it did not get) is answered with every sample sent from that time
    on, as sent: a reader matched only after a tick's burst lost the look-ahead too. A
    clock that goes back sends nothing until it passes the next sample time again.

    Parameters
    ----------
    period_ns : int
        Sample period [ns].
    lookahead : int
        Periods sampled ahead of the clock.
    sample : callable
        ``sample(time_ns)`` samples and sends the road at that time; returns what it sent.
    resend : callable
        ``resend(sent)`` sends a returned sample again.
    log : object
        ``warning(text, throttle=None)``.

    """

    def __init__(self, period_ns, lookahead, sample, resend, log, memory=RESEND_MEMORY):
        self.period_ns, self.lookahead = int(period_ns), int(lookahead)
        self.sample, self.resend, self.log, self.memory = sample, resend, log, memory
        self.sent = collections.OrderedDict()      # stamp [ns] -> what was sent
        self.next_sample_ns = None
        self.last_clock_ns = None
        self.resent = 0

    def tick(self, nanoseconds):
        """Answer one ``/clock`` time [ns]."""
        if self.last_clock_ns is not None and nanoseconds < self.last_clock_ns:
            self.log.warning(
                'simulated time went back: no samples until it passes '
                f'{self.next_sample_ns / 1e9:.9f} s again (restart the node to restart '
                'the drive)', throttle=5.0)
            return
        if nanoseconds == self.last_clock_ns:
            for stamp, sent in self.sent.items():
                if stamp >= nanoseconds:
                    self.resend(sent)
                    self.resent += 1
            return
        self.last_clock_ns = nanoseconds
        if self.next_sample_ns is None or nanoseconds >= self.next_sample_ns:
            self._send(nanoseconds)
            self.next_sample_ns = (nanoseconds // self.period_ns + 1) * self.period_ns
        horizon = nanoseconds + self.lookahead * self.period_ns
        while self.next_sample_ns <= horizon:
            self._send(self.next_sample_ns)
            self.next_sample_ns += self.period_ns

    def _send(self, nanoseconds):
        self.sent[nanoseconds] = self.sample(nanoseconds)
        if len(self.sent) > self.memory:
            self.sent.popitem(last=False)
