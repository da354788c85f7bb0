# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The ride while driving: ISO 2631-1 measures updated sample by sample, for a planner.

:class:`RideMonitor` takes one sample (or a block of consecutive samples) at a time of the
vertical acceleration at the mass centre, the suspension deflection per axle and, where the
model has wheels, the tire load per axle, and keeps:

* the Wk-weighted r.m.s. acceleration over a sliding window (linear integration,
  ISO 2631-1 6.3.1 Eq. 6; 1 s by default, the integration time the standard recommends
  for the running r.m.s. and the MTVV: long enough to hold several periods of the body's
  1-2 Hz bounce, short enough to show a bump within a second) and its maximum so far (the
  MTVV), the weighted r.m.s. of the whole ride so far (a_w, 6.1) and the vibration dose
  value so far (VDV, 6.3.2);
* the peak |acceleration|, weighted and unweighted;
* the suspension travel used in extension and in compression against what is available,
  per axle;
* the smallest total tire load (static plus dynamic) against the static load, per axle.

The weighting is the causal digital Wk filter of
:func:`~active_suspension.metrics.weighting.weighting_sos` at the sampling rate (the
filter starts at rest, as the batch measures' does): a streaming measure cannot look
ahead, where :func:`~active_suspension.metrics.weighting.weight_signal`'s default
oversampled filter looks about 40 samples ahead. So the monitor's numbers at the end of a
record equal the batch measures of :mod:`.comfort` with ``oversample=1`` to rounding, and
those of ``suspension simulate`` (``oversample=8``) within the causal filter's error at
1 kHz, 0.1 % at 25 Hz (test/test_ride_monitor.py measures both).

"""

from dataclasses import dataclass
import math
from typing import Optional, Tuple

from active_suspension.metrics._validation import check_rate
from active_suspension.metrics.ride_fields import (  # noqa: F401 - the ride's names too
    DEFAULT_WINDOW, RIDE_FIELDS, RIDE_UNITS)
from active_suspension.metrics.weighting import weighting_sos
from active_suspension.vehicle import AXLES
import numpy as np


@dataclass(frozen=True)
class AxleTravel:
    """
    Suspension travel available from static, per axle.

    Parameters
    ----------
    compression, extension : float
        Travel before the bump and the rebound stop [m]; ``inf`` where there is no stop.

    """

    compression: float
    extension: float


@dataclass(frozen=True)
class RideState:
    """
    The ride so far (SI units).

    Attributes
    ----------
    samples : int
        Samples taken.
    duration : float
        ``samples / fs`` [s].
    a_w_window : float
        Weighted r.m.s. over the last ``window`` [m/s^2] (over the samples so far until
        the window is full).
    window_full : bool
        Whether ``window`` of samples has been taken.
    mtvv : float
        Largest ``a_w_window`` over complete windows so far [m/s^2]; ``nan`` before the
        first complete window.
    a_w : float
        Weighted r.m.s. of the whole ride so far [m/s^2].
    vdv : float
        Vibration dose value so far [m/s^1.75].
    peak_weighted, peak_unweighted : float
        Largest |weighted| and |unweighted| acceleration so far [m/s^2].
    extension, compression : tuple of float
        Largest extension and compression of the suspension from static so far, per axle
        (front, rear) [m], each >= 0.
    travel_used : tuple of float
        Per axle the larger of ``extension / available extension`` and ``compression /
        available compression`` (1: a stop reached); ``nan`` without an available travel.
    min_tire_load : tuple of float or None
        Smallest total tire load (static plus dynamic) so far per axle [N]; None without
        tire loads.
    min_tire_load_ratio : tuple of float or None
        ``min_tire_load / static load`` (1: never below static, 0 or less: the tire left
        the road).

    """

    samples: int
    duration: float
    a_w_window: float
    window_full: bool
    mtvv: float
    a_w: float
    vdv: float
    peak_weighted: float
    peak_unweighted: float
    extension: Tuple[float, float]
    compression: Tuple[float, float]
    travel_used: Tuple[float, float]
    min_tire_load: Optional[Tuple[float, float]]
    min_tire_load_ratio: Optional[Tuple[float, float]]

    def values(self):
        """Return the measures of :data:`RIDE_FIELDS` as a dict (``nan`` where missing)."""
        ratio = self.min_tire_load_ratio or (math.nan, math.nan)
        return {
            'a_w_window': self.a_w_window, 'mtvv': self.mtvv, 'a_w': self.a_w,
            'vdv': self.vdv, 'peak_weighted': self.peak_weighted,
            'peak_unweighted': self.peak_unweighted,
            'travel_used_front': self.travel_used[0], 'travel_used_rear': self.travel_used[1],
            'min_tire_load_front': ratio[0], 'min_tire_load_rear': ratio[1],
            'duration': self.duration,
        }


class RideMonitor:
    """
    ISO 2631-1 ride measures, suspension travel and tire load, updated per sample.

    Parameters
    ----------
    fs : float
        Sampling rate [Hz].
    window : float
        Sliding window of the running r.m.s. [s] (:data:`DEFAULT_WINDOW`); a whole number
        of samples, ``round(window fs)``.
    weighting : str
        Frequency weighting of the acceleration (``'Wk'``: vertical, ISO 2631-1).
    travel : dict of str -> AxleTravel, optional
        Available travel per axle; without it ``travel_used`` is ``nan``.
    static_loads : dict of str -> float, optional
        Static tire load per axle [N] (:func:`~active_suspension.model.limits.static_axle_loads`),
        for the tire-load measures.

    Raises
    ------
    ValueError
        For a rate, window or static load that is not a positive finite number.

    """

    def __init__(self, fs, window=DEFAULT_WINDOW, weighting='Wk', travel=None,
                 static_loads=None):
        self.fs = check_rate(fs)
        if not (isinstance(window, (int, float)) and math.isfinite(window) and window > 0.0):
            raise ValueError(f'window must be a positive number [s], got {window!r}')
        self.window = window
        self.weighting = weighting
        self._sections = [tuple(float(v) for v in row)
                          for row in weighting_sos(weighting, self.fs)]
        self._state = [[0.0, 0.0] for _ in self._sections]
        self._length = max(1, int(round(window * self.fs)))
        self._ring = [0.0] * self._length
        self._position = 0
        self._window_sum = 0.0
        self._samples = 0
        self._sum_square = 0.0
        self._sum_fourth = 0.0
        self._mtvv = -math.inf
        self._peak_weighted = 0.0
        self._peak = 0.0
        self._extension = [0.0] * len(AXLES)
        self._compression = [0.0] * len(AXLES)
        travel = travel or {}
        self._available = np.array([[travel[a].extension, travel[a].compression]
                                    if a in travel else [math.nan, math.nan] for a in AXLES])
        if static_loads is not None:
            loads = np.array([static_loads[a] for a in AXLES], dtype=float)
            if not np.all(np.isfinite(loads) & (loads > 0.0)):
                raise ValueError(f'static_loads must be positive numbers [N], got {static_loads}')
            self._static = [float(v) for v in loads]
        else:
            self._static = None
        self._min_load = [math.inf] * len(AXLES)
        self._has_load = False

    @property
    def samples(self):
        """Return the number of samples taken."""
        return self._samples

    def update(self, accel, deflection=None, tire_load=None):
        """
        Take one sample.

        Parameters
        ----------
        accel : float
            Vertical acceleration at the mass centre [m/s^2], unweighted, without gravity.
        deflection : sequence of 2 floats, optional
            Suspension deflection (front, rear) [m], body minus wheel, positive in
            extension.
        tire_load : sequence of 2 floats, optional
            Tire force minus its static value (front, rear) [N], positive in compression
            (needs ``static_loads``).

        Raises
        ------
        ValueError
            A value that is not finite, or of the wrong size; the monitor is unchanged.

        """
        accel = float(accel)
        values = [accel]
        if deflection is not None:
            deflection = [float(v) for v in deflection]
            values += deflection
            if len(deflection) != len(AXLES):
                raise ValueError(f'deflection needs {len(AXLES)} values, got {len(deflection)}')
        if tire_load is not None:
            if self._static is None:
                raise ValueError('tire_load needs the static loads (static_loads)')
            tire_load = [float(v) for v in tire_load]
            values += tire_load
            if len(tire_load) != len(AXLES):
                raise ValueError(f'tire_load needs {len(AXLES)} values, got {len(tire_load)}')
        if not all(map(math.isfinite, values)):
            raise ValueError('non-finite sample')
        weighted = accel
        for (b0, b1, b2, _, a1, a2), state in zip(self._sections, self._state):
            out = b0 * weighted + state[0]          # direct form II transposed, as sosfilt
            state[0] = b1 * weighted - a1 * out + state[1]
            state[1] = b2 * weighted - a2 * out
            weighted = out
        square = weighted * weighted
        self._sum_square += square
        self._sum_fourth += square * square
        self._peak_weighted = max(self._peak_weighted, abs(weighted))
        self._peak = max(self._peak, abs(accel))
        ring, position = self._ring, self._position
        self._window_sum += square - ring[position]
        ring[position] = square
        position += 1
        self._samples += 1
        if position == self._length:
            position = 0
            self._window_sum = math.fsum(ring)      # no drift over a long ride
        self._position = position
        if self._samples >= self._length and self._window_sum > self._mtvv:
            self._mtvv = self._window_sum
        if deflection is not None:
            for k, value in enumerate(deflection):
                self._extension[k] = max(self._extension[k], value)
                self._compression[k] = max(self._compression[k], -value)
        if tire_load is not None:
            for k, value in enumerate(tire_load):
                self._min_load[k] = min(self._min_load[k], self._static[k] + value)
            self._has_load = True

    def update_many(self, accel, deflection=None, tire_load=None):
        """
        Take a block of consecutive samples, as :meth:`update` one by one.

        ``accel`` shape (K,), ``deflection`` and ``tire_load`` shape (K, 2). Stops at the
        first bad sample with ValueError (the samples before it taken).

        """
        accel = np.asarray(accel, dtype=float).ravel()
        rows = [None] * accel.size
        deflection = rows if deflection is None else np.asarray(deflection, dtype=float)
        tire_load = rows if tire_load is None else np.asarray(tire_load, dtype=float)
        for k in range(accel.size):
            self.update(accel[k], deflection[k], tire_load[k])

    def state(self):
        """Return the :class:`RideState` so far (zeros before the first sample)."""
        count = self._samples
        fs = self.fs
        in_window = min(count, self._length)
        window_rms = math.sqrt(max(self._window_sum, 0.0) / in_window) if count else 0.0
        mtvv = math.sqrt(max(self._mtvv, 0.0) / self._length) if count >= self._length \
            else math.nan
        with np.errstate(invalid='ignore', divide='ignore'):
            used = np.fmax(np.array(self._extension) / self._available[:, 0],
                           np.array(self._compression) / self._available[:, 1])
        if self._has_load:
            low = tuple(self._min_load)
            ratio = tuple(v / s for v, s in zip(self._min_load, self._static))
        else:
            low = ratio = None
        return RideState(
            samples=count, duration=count / fs, a_w_window=window_rms,
            window_full=count >= self._length, mtvv=mtvv,
            a_w=math.sqrt(self._sum_square / count) if count else 0.0,
            vdv=(self._sum_fourth / fs) ** 0.25, peak_weighted=self._peak_weighted,
            peak_unweighted=self._peak,
            extension=tuple(float(v) for v in self._extension),
            compression=tuple(float(v) for v in self._compression),
            travel_used=tuple(float(v) for v in used),
            min_tire_load=low, min_tire_load_ratio=ratio)
