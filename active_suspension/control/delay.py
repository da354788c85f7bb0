# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""Exact delay lines in whole steps, shared by every delay of the loop."""

import math

import numpy as np


class DelayError(ValueError):
    """A delay that is not a whole, non-negative number of steps."""


def delay_steps(delay, dt, name='delay'):
    """
    Convert a delay in seconds to whole steps of ``dt``, or refuse it.

    Parameters
    ----------
    delay : float
        The delay [s], >= 0.
    dt : float
        The step [s].
    name : str
        The parameter's name, for the message.

    Raises
    ------
    DelayError
        When ``delay / dt`` is not a whole number (to 1e-9 of a step) or is negative.

    """
    if not math.isfinite(delay) or delay < 0.0:
        raise DelayError(f'{name}: {delay!r} s is not a delay (>= 0)')
    steps = delay / dt
    whole = round(steps)
    if abs(steps - whole) > 1e-9 * max(1.0, steps):
        raise DelayError(f'{name}: {delay:g} s is not a whole number of steps of {dt:g} s '
                         f'({steps:.4g} steps); use {whole * dt:g} s or {(whole + 1) * dt:g} s')
    return int(whole)


class DelayLine:
    """
    A ``steps``-sample delay of a vector signal: what goes in at k comes out at k + steps.

    Parameters
    ----------
    steps : int
        Delay in samples (0: the input itself).
    width : int
        Length of the vector.
    initial : float or array of ``width``
        What comes out before the first input has travelled through.

    """

    def __init__(self, steps, width, initial=0.0):
        if steps < 0:
            raise DelayError(f'delay line of {steps} steps')
        self.steps, self.width = int(steps), int(width)
        self._buffer = np.empty((self.steps + 1, self.width))
        self._buffer[:] = np.asarray(initial, dtype=float)
        self._head = 0

    def push(self, value):
        """Put the sample of this step in, return the sample of ``steps`` steps ago."""
        self._buffer[self._head] = value
        out_index = (self._head - self.steps) % (self.steps + 1)
        self._head = (self._head + 1) % (self.steps + 1)
        return self._buffer[out_index].copy()
