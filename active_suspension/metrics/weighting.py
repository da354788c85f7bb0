# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Frequency weightings of ISO 2631-1:1997 Annex A (and Wb of BS 6841 / ISO 2631-4).

Every weighting is the product of second-order analogue sections (Annex A.2):

* band-limiting high pass ``s**2 / (s**2 + w1 s / Q1 + w1**2)``, Q1 = 1/sqrt(2);
* band-limiting low pass ``w2**2 / (s**2 + w2 s / Q2 + w2**2)``, Q2 = 1/sqrt(2);
* acceleration-velocity transition
  ``(1 + s/w3) / (1 + s/(Q4 w4) + s**2/w4**2)`` (``f3 = inf`` drops the zero,
  ``f4 = inf`` drops the section);
* upward step ``(w5/w6)**2 (1 + s/(Q5 w5) + s**2/w5**2) / (1 + s/(Q6 w6) + s**2/w6**2)``,
  which is ``(s**2 + w5 s/Q5 + w5**2) / (s**2 + w6 s/Q6 + w6**2)``
  (``f5 = f6 = inf`` drops it);

times a gain ``K`` (1 for the ISO 2631-1 weightings), with ``w = 2 pi f``.

Parameters (:data:`WEIGHTINGS`, ISO 2631-1:1997 Table A.2; Wb from BS 6841:1987 in the
ISO 2631-4 / ISO 8041 normalisation):

====  =====  =====  =====  =====  ====  ======  ====  =====  ====  =====
name  f1     f2     f3     f4     Q4    f5      Q5    f6     Q6    K
====  =====  =====  =====  =====  ====  ======  ====  =====  ====  =====
Wk    0.4    100    12.5   12.5   0.63  2.37    0.91  3.35   0.91  1
Wd    0.4    100    2.0    2.0    0.63  inf     -     inf    -     1
Wf    0.08   0.63   inf    0.25   0.86  0.0625  0.80  0.1    0.80  1
Wc    0.4    100    8.0    8.0    0.63  inf     -     inf    -     1
We    0.4    100    1.0    1.0    0.63  inf     -     inf    -     1
Wj    0.4    100    inf    inf    -     3.75    0.91  5.32   0.91  1
Wb    0.4    100    16     16     0.55  2.5     0.90  4.0    0.95  1.024
====  =====  =====  =====  =====  ====  ======  ====  =====  ====  =====

Frequencies in Hz. The Wk and Wd columns reproduce ISO 2631-1 Table 3 within 0.3 % at
its one-third-octave bands, evaluated at the nominal band frequencies (see the tests).
Wb: ``K = 1.024`` makes the upward step go from 0.4 (low frequencies, BS 6841's
``K = 0.4`` with an un-normalised step) to 1.024; the two forms are the same filter.

Digital filtering (:func:`weight_signal`): the bilinear transform of each section, with
the section pre-warped at its natural frequency, applied at ``oversample`` times the
sampling rate (the signal is interpolated and decimated with a linear-phase Kaiser FIR,
80 dB, pass band to 0.4 fs). With the default ``oversample=8`` the magnitude is within
0.2 % and the phase within 0.3 degrees of the analogue weighting up to fs/10, measured
with sines: 0.05 % for Wk, Wd, Wc, We, Wj, Wb at fs = 50 Hz to 1 kHz, 0.19 % for Wf
(steepest roll-off) at fs = 20 Hz; within 1 % up to fs/4 for Wk and Wd. Without oversampling
(``oversample=1``, a causal SOS filter at fs, :func:`weighting_sos`) the bilinear
transform loses 3.3 % at fs/10 for fs = 1 kHz: each order of roll-off in excess becomes
a zero at z = -1.

"""

from dataclasses import dataclass
import functools
import math

from active_suspension.metrics._validation import as_samples, check_rate
import numpy as np
from scipy import signal


#: Q of the band-limiting high and low passes.
Q_BAND = 1.0 / math.sqrt(2.0)

#: Interpolation factor of :func:`weight_signal` unless told otherwise.
DEFAULT_OVERSAMPLE = 8

_FIR_ATTENUATION_DB = 80.0


@dataclass(frozen=True)
class WeightingParameters:
    """
    The parameters of one frequency weighting (ISO 2631-1 Table A.2).

    Parameters
    ----------
    name : str
        ``'Wk'``, ``'Wd'``, ...
    f1, f2 : float
        Corner frequencies of the band-limiting high and low pass [Hz].
    f3, f4 : float
        Zero and pole frequency of the acceleration-velocity transition [Hz]; ``inf``
        where absent.
    q4 : float
        Q of the transition's poles (``nan`` where absent).
    f5, f6 : float
        Zero and pole frequency of the upward step [Hz]; ``inf`` where absent.
    q5, q6 : float
        Q of the step's zeros and poles (``nan`` where absent).
    gain : float
        Overall gain K.
    use : str
        What the weighting is for, and its source.

    """

    name: str
    f1: float
    f2: float
    f3: float
    f4: float
    q4: float
    f5: float
    q5: float
    f6: float
    q6: float
    gain: float
    use: str


_INF = math.inf
_NAN = math.nan

#: The weightings by name.
WEIGHTINGS = {p.name: p for p in (
    WeightingParameters('Wk', 0.4, 100.0, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91, 1.0,
                        'z-axis, seated, standing, recumbent (ISO 2631-1)'),
    WeightingParameters('Wd', 0.4, 100.0, 2.0, 2.0, 0.63, _INF, _NAN, _INF, _NAN, 1.0,
                        'x- and y-axis, seated, standing, recumbent (ISO 2631-1)'),
    WeightingParameters('Wf', 0.08, 0.63, _INF, 0.25, 0.86, 0.0625, 0.80, 0.1, 0.80, 1.0,
                        'motion sickness, z-axis (ISO 2631-1)'),
    WeightingParameters('Wc', 0.4, 100.0, 8.0, 8.0, 0.63, _INF, _NAN, _INF, _NAN, 1.0,
                        'seat-back x-axis (ISO 2631-1)'),
    WeightingParameters('We', 0.4, 100.0, 1.0, 1.0, 0.63, _INF, _NAN, _INF, _NAN, 1.0,
                        'rotational vibration, seated (ISO 2631-1)'),
    WeightingParameters('Wj', 0.4, 100.0, _INF, _INF, _NAN, 3.75, 0.91, 5.32, 0.91, 1.0,
                        'head x-axis, recumbent (ISO 2631-1)'),
    WeightingParameters('Wb', 0.4, 100.0, 16.0, 16.0, 0.55, 2.5, 0.90, 4.0, 0.95, 1.024,
                        'z-axis, seated (BS 6841, ISO 2631-4)'),
)}


def weighting_parameters(name):
    """
    Return the :class:`WeightingParameters` of a weighting.

    Raises
    ------
    ValueError
        For an unknown name, listing the known ones.

    """
    try:
        return WEIGHTINGS[name]
    except (KeyError, TypeError):
        raise ValueError(
            f'unknown frequency weighting {name!r} (known: {", ".join(WEIGHTINGS)})') from None


def _sections(params):
    """Analogue second-order sections ``(b, a, w0)``, descending powers of s."""
    w = 2.0 * math.pi
    w1, w2 = w * params.f1, w * params.f2
    sections = [
        (np.array([1.0, 0.0, 0.0]), np.array([1.0, w1 / Q_BAND, w1 ** 2]), w1),
        (np.array([0.0, 0.0, w2 ** 2]), np.array([1.0, w2 / Q_BAND, w2 ** 2]), w2),
    ]
    if math.isfinite(params.f4):
        w4 = w * params.f4
        if math.isfinite(params.f3):
            w3 = w * params.f3
            b = np.array([0.0, w4 ** 2 / w3, w4 ** 2])
        else:
            b = np.array([0.0, 0.0, w4 ** 2])
        sections.append((b, np.array([1.0, w4 / params.q4, w4 ** 2]), w4))
    if math.isfinite(params.f5):
        w5, w6 = w * params.f5, w * params.f6
        sections.append((np.array([1.0, w5 / params.q5, w5 ** 2]),
                         np.array([1.0, w6 / params.q6, w6 ** 2]), math.sqrt(w5 * w6)))
    return sections


def frequency_weighting(name, f):
    """
    Return the complex frequency response of a weighting.

    Parameters
    ----------
    name : str
        One of :data:`WEIGHTINGS` (``'Wk'``, ``'Wd'``, ``'Wf'``, ``'Wc'``, ``'We'``,
        ``'Wj'``, ``'Wb'``).
    f : float or array_like
        Frequencies [Hz].

    Returns
    -------
    numpy.ndarray
        Complex ``W(j 2 pi f)``, the shape of ``f``; ``abs()`` of it is the weighting
        factor of ISO 2631-1 Table 3.

    Notes
    -----
    ISO 2631-1:1997 Annex A, ``H = H_h H_l H_t H_s`` times the gain; see the module
    docstring for the sections.

    """
    params = weighting_parameters(name)
    s = 2j * math.pi * np.asarray(f, dtype=float)
    response = np.full(s.shape, params.gain, dtype=complex)
    for b, a, _ in _sections(params):
        response = response * np.polyval(b, s) / np.polyval(a, s)
    return response


def weighting_laplace(name):
    """
    Return the weighting as a transfer function in s.

    Returns
    -------
    num, den : numpy.ndarray
        Coefficients in descending powers of s (the convention of ``scipy.signal``,
        ``scipy.signal.freqs(num, den, 2 * pi * f)`` gives :func:`frequency_weighting`),
        gain included, ``den`` monic.

    """
    params = weighting_parameters(name)
    num, den = np.array([params.gain]), np.array([1.0])
    for b, a, _ in _sections(params):
        num, den = np.polymul(num, b), np.polymul(den, a)
    return np.trim_zeros(num, 'f'), den


def weighting_sos(name, fs):
    """
    Return a causal digital filter of a weighting at sampling rate ``fs``, in SOS form.

    Each analogue section goes through the bilinear transform pre-warped at its natural
    frequency (for the step, the geometric mean of ``f5`` and ``f6``); a section whose
    natural frequency is above fs/4 is transformed without pre-warping.

    Parameters
    ----------
    name : str
        Weighting name.
    fs : float
        Sampling rate [Hz].

    Returns
    -------
    numpy.ndarray
        Shape ``(n_sections, 6)``, for ``scipy.signal.sosfilt``.

    Notes
    -----
    The bilinear transform maps the analogue roll-off beyond the pass band onto zeros at
    z = -1: at fs = 1 kHz the magnitude is 0.1 % low at fs/40 and 3.3 % low at fs/10.
    :func:`weight_signal` therefore runs this filter at a multiple of the sampling rate.

    """
    return _weighting_sos(name, check_rate(fs)).copy()


@functools.lru_cache(maxsize=64)
def _weighting_sos(name, fs):
    """Return :func:`weighting_sos`, designed once per weighting and rate."""
    params = weighting_parameters(name)
    rows = []
    for b, a, w0 in _sections(params):
        if w0 < 2.0 * math.pi * fs / 4.0:
            fs_warped = w0 / (2.0 * math.tan(w0 / (2.0 * fs)))
        else:
            fs_warped = fs
        bz, az = signal.bilinear(b, a, fs=fs_warped)
        rows.append(np.concatenate([np.pad(bz, (3 - len(bz), 0)), az]))
    sos = np.array(rows)
    sos[0, :3] *= params.gain
    return sos


@functools.lru_cache(maxsize=16)
def _interpolation_fir(oversample):
    numtaps, beta = signal.kaiserord(_FIR_ATTENUATION_DB, 0.4 / oversample)
    fir = signal.firwin(numtaps | 1, 1.0 / oversample, window=('kaiser', beta))
    fir.flags.writeable = False         # cached: shared by every call
    return fir


def weight_signal(name, signal_in, fs, oversample=DEFAULT_OVERSAMPLE):
    """
    Return a sampled signal with a frequency weighting applied.

    Parameters
    ----------
    name : str
        Weighting name (:data:`WEIGHTINGS`).
    signal_in : array_like
        Samples, 1-D, uniformly spaced (an acceleration [m/s^2] for the translational
        weightings, an angular acceleration [rad/s^2] for We).
    fs : float
        Sampling rate [Hz].
    oversample : int
        Rate multiple at which the weighting filter runs. ``1`` filters causally at
        ``fs`` with :func:`weighting_sos` (less accurate near fs/10, see there); larger
        values interpolate with a linear-phase FIR, filter, and decimate back, which
        looks up to about 40 input samples ahead.

    Returns
    -------
    numpy.ndarray
        Weighted signal, same length, same unit; the filter starts from rest, so the
        first few ``1/f1`` seconds (about 3 s for 0.4 Hz) carry its start-up transient.

    Notes
    -----
    ISO 2631-1:1997 6.4 and Annex A. Accuracy with the default ``oversample=8``: within
    0.2 % in magnitude (0.05 % for the weightings band-limited at 100 Hz) and 0.3 degrees
    in phase of :func:`frequency_weighting` up to fs/10.

    """
    samples = as_samples(signal_in, 'signal')
    fs = check_rate(fs)
    if isinstance(oversample, bool) or not isinstance(oversample, (int, np.integer)) \
            or oversample < 1:
        raise ValueError(f'oversample must be a positive integer, got {oversample!r}')
    if oversample == 1:
        return signal.sosfilt(weighting_sos(name, fs), samples)
    fir = _interpolation_fir(oversample)
    fast = interpolate(samples, oversample, fir)
    fast = signal.sosfilt(weighting_sos(name, fs * oversample), fast)
    return decimate(fast, oversample, fir)


def interpolate(samples, factor, fir):
    """
    Return ``scipy.signal.resample_poly(samples, factor, 1, window=fir)``, by polyphase.

    The same sums of the same products (``fir`` of odd length ``2 H + 1``, centred, the
    signal zero outside its samples): output ``factor k + r`` is
    ``factor sum_d fir[factor d + r + H] x[k - d]``, one matrix product of the windows of
    ``x`` with the filter's phases (``resample_poly`` runs a loop over the outputs), equal
    to it to the rounding of the sums (test_metrics_weighting.py).

    """
    x = np.asarray(samples, dtype=float)
    low, high, phases = _interpolation_phases(factor, fir)
    padded = np.concatenate([np.zeros(high), x, np.zeros(-low)])
    windows = np.lib.stride_tricks.sliding_window_view(padded, high - low + 1)[:len(x)]
    return (np.ascontiguousarray(windows) @ phases).ravel()


def decimate(samples, factor, fir, bands=None):
    """
    Return ``scipy.signal.resample_poly(samples, 1, factor, window=fir)``, by polyphase.

    Output ``k`` is ``sum_j fir[j] s[factor k + H - j]`` (``fir`` of odd length ``2 H + 1``,
    ``s`` zero outside its samples): the samples in blocks of ``factor``, one matrix
    product of the blocks with the filter's phases, ``T[b, c] = sum_r s[factor b + r]
    fir[H - factor c - r]``, and output ``k`` the sum of ``T[k + c, c]`` over ``c``, equal
    to ``resample_poly`` to the rounding of the sums (test_metrics_weighting.py).
    ``bands``: a compiled :func:`_band_sums` for the last sums (equal to rounding).

    """
    s = np.asarray(samples, dtype=float)
    count = -(-len(s) // factor)
    low, high, phases = _decimation_phases(factor, fir)
    width = high - low + 1
    blocks = np.zeros((count + width, factor))
    blocks.ravel()[-low * factor:-low * factor + len(s)] = s
    products = blocks @ phases                                    # (count + width, width)
    if bands is not None:
        out = np.empty(count)
        bands(products, out)
        return out
    step = products.strides
    band = np.lib.stride_tricks.as_strided(products, (count, width),
                                           (step[0], step[0] + step[1]), writeable=False)
    return band.sum(axis=1)


def _cached_phases(build):
    """Cache ``build(factor, fir)`` by the factor and the filter's taps (read-only)."""
    cache = {}

    @functools.wraps(build)
    def cached(factor, fir):
        key = (factor, np.asarray(fir, dtype=float).tobytes())
        if key not in cache:
            if len(cache) >= 16:
                cache.clear()
            low, high, phases = build(factor, np.asarray(fir, dtype=float))
            phases.flags.writeable = False
            cache[key] = low, high, phases
        return cache[key]
    return cached


@_cached_phases
def _interpolation_phases(factor, fir):
    """Return :func:`interpolate`'s ``d`` range and phases (rows ``d = high .. low``)."""
    half = (len(fir) - 1) // 2
    low, high = -((half + factor - 1) // factor), half // factor
    phases = np.zeros((high - low + 1, factor))
    for row, d in enumerate(range(high, low - 1, -1)):
        taps = factor * d + np.arange(factor) + half
        inside = (taps >= 0) & (taps < len(fir))
        phases[row, inside] = factor * fir[taps[inside]]
    return low, high, phases


@_cached_phases
def _decimation_phases(factor, fir):
    """Return :func:`decimate`'s ``c`` range and phases (columns ``c = low .. high``)."""
    half = (len(fir) - 1) // 2
    low, high = -((half + factor - 1) // factor), half // factor
    phases = np.zeros((factor, high - low + 1))
    for column, c in enumerate(range(low, high + 1)):
        taps = half - factor * c - np.arange(factor)
        inside = (taps >= 0) & (taps < len(fir))
        phases[inside, column] = fir[taps[inside]]
    return low, high, phases


def weight_signals(name, signals, fs, oversample=DEFAULT_OVERSAMPLE, compiled=False):
    """
    Return :func:`weight_signal` of each row of ``signals`` (P, T), at once.

    The same digital filter on each row: :func:`interpolate` of each row, the SOS filter
    along the rows (``scipy.signal.sosfilt`` with ``axis=-1``) and :func:`decimate` of each
    row, the same sums of the same products as the single signal's (equal to it to their
    rounding, test_metrics_weighting.py; the resampling's products of a few rows at once
    took longer here than a row's at a time). Rows of finite samples (the caller checks).

    With ``compiled`` (``oversample`` above 1, numba importable: :func:`rows_kernel`),
    the SOS filter is a compiled pass over the rows together (:func:`_filter_rows`), its
    operations in ``sosfilt``'s order: the same numbers. (Its low corners at 8 kHz turn a
    last-bit change of its input into 3e-11 of its output's peak, so the interpolation
    before it stays numpy's own.) The decimation's band sums are compiled too
    (:func:`_band_sums`, after its product, in order: numpy 2.4's reduction gave the same
    numbers; at most their rounding apart. The whole decimation compiled took longer than
    its product.)

    """
    samples = np.asarray(signals, dtype=float)
    if samples.ndim != 2:
        raise ValueError(f'signals must be 2-D (signals, samples), got shape {samples.shape}')
    fs = check_rate(fs)
    if isinstance(oversample, bool) or not isinstance(oversample, (int, np.integer)) \
            or oversample < 1:
        raise ValueError(f'oversample must be a positive integer, got {oversample!r}')
    if oversample == 1:
        return signal.sosfilt(weighting_sos(name, fs), samples, axis=-1)
    fir = _interpolation_fir(oversample)
    fast = np.array([interpolate(row, oversample, fir) for row in samples])
    kernel = rows_kernel() if compiled else None
    if kernel is None:
        fast = signal.sosfilt(weighting_sos(name, fs * oversample), fast, axis=-1)
        return np.array([decimate(row, oversample, fir) for row in fast])
    kernel(fast, _weighting_sos(name, fs * oversample), fast)
    bands = _compiled('bands', _band_sums)
    return np.array([decimate(row, oversample, fir, bands) for row in fast])


_kernels = {}


def rows_kernel():
    """
    Return :func:`_filter_rows` compiled (numba, cached on disk where it can), or None.

    None where numba does not import; without a cache where numba finds no writable
    cache location (it raises RuntimeError at the decoration).

    """
    return _compiled('rows', _filter_rows)


def _compiled(name, function):
    """Return ``function`` compiled by numba (cached by ``name``), as :func:`rows_kernel`."""
    if name not in _kernels:
        try:
            import numba
        except ImportError:
            _kernels[name] = None
        else:
            try:
                _kernels[name] = numba.njit(cache=True)(function)
            except RuntimeError:
                _kernels[name] = numba.njit(function)
    return _kernels[name]


def _band_sums(products, out):
    """
    Set ``out[k]`` to ``sum_c products[k + c, c]``, ``c`` in order (compiled).

    :func:`decimate`'s last sums (numpy's reduction of the strided band took longer than
    the product before it; its pairwise sums and these differ by their rounding).

    """
    width = products.shape[1]
    for k in range(out.shape[0]):
        total = 0.0
        for c in range(width):
            total += products[k + c, c]
        out[k] = total


def _filter_rows(fast, sos, out):
    """
    Filter the rows of ``fast`` (R, N) with ``sos`` into ``out`` (compiled by :func:`rows_kernel`).

    ``scipy.signal.sosfilt``'s direct form II transposed steps (a0 = 1), its operations in
    its order, so the same numbers; a sample of every row at a time, the rows innermost
    (independent: vectorised, where ``sosfilt`` steps one row after the other).

    """
    rows, total = fast.shape
    sections = sos.shape[0]
    state = np.zeros((sections, 2, rows))
    current = np.empty(rows)
    for sample in range(total):
        for i in range(rows):
            current[i] = fast[i, sample]
        for s in range(sections):
            b0, b1, b2 = sos[s, 0], sos[s, 1], sos[s, 2]
            a1, a2 = sos[s, 4], sos[s, 5]
            for i in range(rows):
                x = current[i]
                y = b0 * x + state[s, 0, i]
                state[s, 0, i] = b1 * x - a1 * y + state[s, 1, i]
                state[s, 1, i] = b2 * x - a2 * y
                current[i] = y
        for i in range(rows):
            out[i, sample] = current[i]
