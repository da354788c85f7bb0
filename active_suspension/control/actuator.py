# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The actuator model per axle: delay, first-order lag, rate limit and force saturation.

Order within a step: the command of step k leaves the delay line ``delay_steps`` later, the
lag ``F[k] = a F[k-1] + (1 - a) c[k]`` with ``a = exp(-2 pi f_bw dt)`` (exact for a command
held over the step; ``f_bw = 0`` is an ideal actuator, ``F[k] = c[k]``), then the rate limit
``|F[k] - F[k-1]| <= rate dt``, then the saturation ``|F[k]| <= F_max``. The force is held
over step k. It is the plant's model: it limits whatever command arrives. It counts the
steps each limit acted (:attr:`Actuator.saturated_steps`, :attr:`Actuator.rate_limited_steps`).

"""

import math

from active_suspension.control.delay import DelayLine
import numpy as np


class Actuator:
    """
    Actuators of both axles.

    Parameters
    ----------
    dt : float
        Step [s].
    delay_steps : int
        Actuator delay in steps.
    bandwidth : float
        First-order lag corner frequency [Hz]; 0 for none.
    max_force : float
        Force saturation [N]; ``inf`` for none.
    max_rate : float
        Rate limit [N/s]; ``inf`` for none.
    width : int
        Number of actuators.

    Attributes
    ----------
    saturated, rate_limited : ndarray of bool, shape (width,)
        Whether the force saturation (the force would have exceeded ``max_force``) or the
        rate limit (the change would have exceeded ``max_rate dt``) acted in the last step.
    saturated_steps, rate_limited_steps : ndarray of int, shape (width,)
        How many steps each did, since the start.
    steps : int
        Steps taken.

    """

    def __init__(self, dt, delay_steps=0, bandwidth=0.0, max_force=math.inf,
                 max_rate=math.inf, width=2):
        self.delay = DelayLine(delay_steps, width)
        self.lag = 0.0 if bandwidth <= 0.0 else math.exp(-2.0 * math.pi * bandwidth * dt)
        self.max_force = float(max_force)
        self.max_step = float(max_rate) * dt
        self.force = np.zeros(width)
        self.saturated = np.zeros(width, dtype=bool)
        self.rate_limited = np.zeros(width, dtype=bool)
        self.saturated_steps = np.zeros(width, dtype=int)
        self.rate_limited_steps = np.zeros(width, dtype=int)
        self.steps = 0
        self._limited = math.isfinite(self.max_force) or math.isfinite(self.max_step)

    def step(self, command):
        """Take this step's command, return the force applied over this step [N]."""
        arrived = self.delay.push(command)
        target = self.lag * self.force + (1.0 - self.lag) * arrived
        wanted = target - self.force
        self.steps += 1
        if not self._limited:   # (clipping to +-inf changes no finite value)
            self.force = self.force + wanted
            return self.force.copy()
        # np.clip's definition, without its per-call overhead (a step is a few us)
        change = np.minimum(np.maximum(wanted, -self.max_step), self.max_step)
        unlimited = self.force + change
        self.force = np.minimum(np.maximum(unlimited, -self.max_force), self.max_force)
        # a limit acted where it changed the value
        self.rate_limited = change != wanted
        self.saturated = self.force != unlimited
        self.rate_limited_steps += self.rate_limited
        self.saturated_steps += self.saturated
        return self.force.copy()

    def counts(self):
        """Return the saturation counters (JSON-ready): steps, and per actuator."""
        return {'steps': self.steps,
                'saturated_steps': [int(v) for v in self.saturated_steps],
                'rate_limited_steps': [int(v) for v in self.rate_limited_steps]}
