# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""Step times, stamps, and the stamp window every node holds its inputs to."""

#: Why a message is dropped (the keys of the per-topic counts on /diagnostics): a value not
#: finite, an array of the wrong length, joint names missing, unknown or repeated, a value
#: beyond the node's limit (or an orientation that is not a unit quaternion), a stamp
#: outside the node's window.
DROP_REASONS = ('non-finite', 'size', 'names', 'range', 'stamp')


class InputError(ValueError):
    """
    An input that cannot be used (wrong names or lengths, not finite, a bad stamp).

    Parameters
    ----------
    text : str
        What is wrong.
    reason : str
        One of :data:`DROP_REASONS` (default ``'size'`` for a caller that gives none).

    """

    def __init__(self, text, reason='size'):
        super().__init__(text)
        self.reason = reason if reason in DROP_REASONS else 'size'


def step_time_ns(step, rate_hz):
    """Return the time of step ``step`` at ``rate_hz``, ``round(step / rate_hz)`` [ns]."""
    return int(round(step * 1e9 / rate_hz))


def stamp_from(sec, nanosec):
    """
    Return a ``(sec, nanosec)`` time as integer nanoseconds, checked.

    Raises
    ------
    InputError
        ``'stamp'``: ``nanosec`` outside ``[0, 1e9)`` or a time before zero.

    """
    sec, nanosec = int(sec), int(nanosec)
    if not 0 <= nanosec < 1_000_000_000:
        raise InputError(f'stamp nanosec {nanosec} out of [0, 1e9)', 'stamp')
    if sec < 0:
        raise InputError(f'stamp {sec} s is before the start of time', 'stamp')
    return sec * 1_000_000_000 + nanosec


class StampWindow:
    """
    The stamps a node takes: at most ``max_ahead`` ahead of a reference, at most ``max_age`` old.

    The plant, the estimator and the controller hold every input to one of these. The
    reference is the node's: the plant's step in lockstep, the newer of the last step and
    the clock plus one step for the estimator and controller, the (wall) clock in realtime.

    Parameters
    ----------
    max_ahead : float
        [s] A stamp further ahead of the reference is refused.
    max_age : float or None
        [s] Realtime: a stamp older than this against the node's clock is refused (None:
        no age limit, as in lockstep, where the step bookkeeping decides what is old).

    """

    def __init__(self, max_ahead, max_age=None):
        self.max_ahead_ns = int(round(max_ahead * 1e9))
        self.max_age_ns = None if max_age is None else int(round(max_age * 1e9))

    def ahead(self, stamp, reference_ns):
        """Return whether ``stamp`` [ns] is beyond the window ahead of ``reference_ns``."""
        return stamp > reference_ns + self.max_ahead_ns

    def check(self, stamp, reference_ns, now_ns=None, who='the node'):
        """
        Refuse a stamp [ns] outside the window (``now_ns``: the clock, for the age limit).

        Raises
        ------
        InputError
            ``'stamp'``, saying which end of the window it is beyond.

        """
        if self.ahead(stamp, reference_ns):
            raise InputError(f'stamp {stamp * 1e-9:.6f} s is ahead of {who} '
                             f'({reference_ns * 1e-9:.6f} s) by more than '
                             f'{self.max_ahead_ns * 1e-9:g} s', 'stamp')
        if self.max_age_ns is not None and now_ns is not None and \
                stamp < now_ns - self.max_age_ns:
            raise InputError(f'stamp {stamp * 1e-9:.6f} s is more than '
                             f"{self.max_age_ns * 1e-9:g} s older than {who}'s clock "
                             f'({now_ns * 1e-9:.6f} s)', 'stamp')
