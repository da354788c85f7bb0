# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""Plain signal measures: r.m.s., peak, and the energy of a power signal split by sign."""

from dataclasses import dataclass

from active_suspension.metrics._validation import as_samples, check_rate
import numpy as np


def rms(values):
    """
    Return the root mean square of a sampled signal.

    Parameters
    ----------
    values : array_like
        Samples, 1-D, any unit.

    Returns
    -------
    float
        ``sqrt(mean(values**2))``, the unit of ``values``.

    """
    samples = as_samples(values, 'values')
    return float(np.sqrt(np.mean(samples ** 2)))


def peak(values):
    """
    Return the largest magnitude of a sampled signal.

    Parameters
    ----------
    values : array_like
        Samples, 1-D, any unit.

    Returns
    -------
    float
        ``max(abs(values))``, the unit of ``values``.

    """
    samples = as_samples(values, 'values')
    return float(np.max(np.abs(samples)))


@dataclass(frozen=True)
class EnergyBalance:
    """
    Energy of a power signal, split by the sign of the power.

    Parameters
    ----------
    delivered : float
        Integral of the positive part of the power [J].
    absorbed : float
        Integral of the negative part, as a positive number [J] (taken back).
    net : float
        ``delivered - absorbed`` [J], the trapezoidal integral of the power.

    """

    delivered: float
    absorbed: float
    net: float


def interval_energies(start, end):
    """
    Return each interval's delivered and absorbed parts of the power, in units of dt / 2.

    ``start`` and ``end``: the power at the intervals' ends (arrays of one shape, any
    batch axes). Linear between them, split at the zero crossing where the sign changes
    (:func:`energy_balance`); the interval's energies are these times ``dt / 2``.

    """
    same_sign = start * end >= 0.0
    span = np.where(same_sign, 1.0, np.abs(start) + np.abs(end))
    high = np.maximum(np.maximum(start, end), 0.0)
    low = np.maximum(-np.minimum(start, end), 0.0)
    delivered = np.where(same_sign, np.maximum(start, 0.0) + np.maximum(end, 0.0),
                         high ** 2 / span)
    absorbed = np.where(same_sign, np.maximum(-start, 0.0) + np.maximum(-end, 0.0),
                        low ** 2 / span)
    return delivered, absorbed


def energy_balance(power, fs):
    """
    Return the energy delivered and taken back by a sampled power signal.

    Parameters
    ----------
    power : array_like
        Power [W], 1-D, at least two samples, uniformly spaced.
    fs : float
        Sampling rate [Hz].

    Returns
    -------
    EnergyBalance
        Delivered, absorbed and net energy [J].

    Notes
    -----
    The power is taken as linear between samples (the trapezoidal rule); an interval in
    which it changes sign is split at the interpolated zero crossing, so the positive and
    negative parts are integrated exactly for that interpolant and
    ``delivered - absorbed`` equals the trapezoidal integral of the power.

    """
    samples = as_samples(power, 'power', min_length=2)
    dt = 1.0 / check_rate(fs)
    delivered, absorbed = interval_energies(samples[:-1], samples[1:])
    delivered = 0.5 * dt * float(np.sum(delivered))
    absorbed = 0.5 * dt * float(np.sum(absorbed))
    return EnergyBalance(delivered, absorbed, delivered - absorbed)
