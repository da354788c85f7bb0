# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""Safety measures of a suspension: travel and dynamic tire load."""

from dataclasses import dataclass
import math
from typing import Optional

from active_suspension.metrics._validation import as_samples
import numpy as np


@dataclass(frozen=True)
class SuspensionTravel:
    """
    Extent of the suspension deflection.

    Parameters
    ----------
    peak_to_peak : float
        ``max - min`` of the deflection [m], the stroke used.
    max_abs : float
        Largest |deflection| [m], to compare with the rattle space.
    rms : float
        r.m.s. deflection [m].

    """

    peak_to_peak: float
    max_abs: float
    rms: float


def suspension_travel(deflection):
    """
    Return the :class:`SuspensionTravel` of a deflection signal.

    Parameters
    ----------
    deflection : array_like
        Suspension deflection (sprung minus unsprung position, from static equilibrium)
        [m], 1-D.

    Returns
    -------
    SuspensionTravel
        Peak-to-peak, largest magnitude and r.m.s. [m].

    """
    samples = as_samples(deflection, 'deflection')
    return SuspensionTravel(
        peak_to_peak=float(np.max(samples) - np.min(samples)),
        max_abs=float(np.max(np.abs(samples))),
        rms=float(np.sqrt(np.mean(samples ** 2))))


@dataclass(frozen=True)
class TireLoad:
    """
    Dynamic tire load.

    Parameters
    ----------
    rms : float
        r.m.s. of the tire force deviation from static [N].
    peak : float
        Largest |deviation| [N].
    relative_rms : float or None
        ``rms / static_load`` (dimensionless), None without a static load.
    relative_peak : float or None
        ``peak / static_load``, None without a static load.
    lift_off_fraction : float or None
        Fraction of samples in which the deviation is at or below ``-static_load``, i.e.
        the tire would leave the road; None without a static load.

    """

    rms: float
    peak: float
    relative_rms: Optional[float] = None
    relative_peak: Optional[float] = None
    lift_off_fraction: Optional[float] = None


def dynamic_tire_load(force_deviation, static_load=None):
    """
    Return the :class:`TireLoad` of a tire force signal.

    Parameters
    ----------
    force_deviation : array_like
        Vertical tire force minus its static value [N], 1-D, positive in compression
        (subtract the static load from a total tire force first).
    static_load : float, optional
        Static tire load [N], positive.

    Returns
    -------
    TireLoad
        Absolute measures [N], and relative ones when ``static_load`` is given.

    Notes
    -----
    ``relative_rms`` is the usual road-holding index: the r.m.s. dynamic tire load over
    the static load; a value of 1/3 means the load drops below zero about 0.1 % of the
    time for a Gaussian force.

    """
    samples = as_samples(force_deviation, 'force_deviation')
    force_rms = float(np.sqrt(np.mean(samples ** 2)))
    force_peak = float(np.max(np.abs(samples)))
    if static_load is None:
        return TireLoad(force_rms, force_peak)
    if isinstance(static_load, bool) or not isinstance(static_load, (int, float)) \
            or not math.isfinite(static_load) or static_load <= 0.0:
        raise ValueError(f'static_load must be a positive number [N], got {static_load!r}')
    return TireLoad(force_rms, force_peak,
                    relative_rms=force_rms / static_load,
                    relative_peak=force_peak / static_load,
                    lift_off_fraction=float(np.mean(samples <= -static_load)))
