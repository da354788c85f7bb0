# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Figures of runs in the style of the seed paper's Figs. 6-9 (matplotlib, PNG).

Every function draws, saves and closes one figure and returns a :class:`FigureInfo`: the
axes' labels, legend entries and the data of every line as drawn (read back from the
``Line2D`` objects before saving), so a test can check that a figure shows what its caption
says. matplotlib is imported on first use, with the Agg backend.

"""

from dataclasses import dataclass, field
from typing import Dict, List, Tuple

from active_suspension.metrics.comfort import running_rms
from active_suspension.metrics.signals import rms
from active_suspension.metrics.summary import comfort_acceleration
from active_suspension.metrics.weighting import frequency_weighting, weight_signal
from active_suspension.vehicle import AXLES
import numpy as np

DPI = 100
POINTS = ('front', 'center', 'rear')
#: Length of the zoomed view of a long record with traces that overlap [s].
ZOOM_SPAN = 2.0
#: A record longer than this many zoom spans, over a road rough throughout, gets one.
ZOOM_FROM = 4.0
#: Frequency range of the comfort figure's PSD [Hz] (ISO 2631-1: 0.5 to 80 Hz for health
#: and comfort).
PSD_RANGE = (0.5, 80.0)


@dataclass
class PanelInfo:
    """One axes of a figure: labels, legend entries, and the lines drawn (x, y)."""

    title: str
    xlabel: str
    ylabel: str
    legend: List[str]
    lines: Dict[str, Tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)


@dataclass
class FigureInfo:
    """A written figure: its file, caption, panels and title."""

    path: str
    caption: str
    panels: List[PanelInfo]
    title: str = ''


def _pyplot():
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot
    return pyplot


def _finish(pyplot, figure, axes_list, path, title, caption):
    """Style the axes (grid, legend), read back what they show, save and close."""
    panels = []
    for axes in axes_list:
        axes.grid(True, alpha=0.3)
        legend = axes.legend(loc='best')
        panels.append(PanelInfo(
            title=axes.get_title(), xlabel=axes.get_xlabel(), ylabel=axes.get_ylabel(),
            legend=[text.get_text() for text in legend.get_texts()],
            lines={line.get_label(): (np.asarray(line.get_xdata(), dtype=float),
                                      np.asarray(line.get_ydata(), dtype=float))
                   for line in axes.get_lines() if not line.get_label().startswith('_')}))
    figure.suptitle(title)
    figure.tight_layout()
    figure.savefig(path, dpi=DPI)
    pyplot.close(figure)
    return FigureInfo(str(path), caption, panels, title)


def road_kind(columns):
    """
    Return what the car rides over: ``'bump'``, ``'rough'`` (a road rough throughout), None.

    ``'bump'`` when the road under the axles is zero but over a part of the run (a pulse, a
    bump, a pothole: :func:`active_window` finds the part), ``'rough'`` when it is not (an
    ISO 8608 road, a measured profile), None without a road or on a flat one.

    """
    roads = [(columns['t'], columns[f'z_road_{axle}']) for axle in AXLES
             if f'z_road_{axle}' in columns]
    if not roads or all(not np.any(z) for _, z in roads):
        return None
    return 'bump' if active_window(roads) is not None else 'rough'


def road_phrase(runs):
    """
    Return how a title says what the runs ride over, from their roads.

    Parameters
    ----------
    runs : sequence of (label, columns)
        The runs of a figure; their ``z_road_*`` columns say what the road is.

    Returns
    -------
    str
        ``'riding over the bump'``, ``'over a rough road (height r.m.s. 12.3 mm, 30 s)'`` or
        ``''`` (no road).

    """
    kinds = {road_kind(columns) for _, columns in runs} - {None}
    if kinds == {'bump'}:
        return 'riding over the bump'
    rough = [columns for _, columns in runs if road_kind(columns) == 'rough']
    if not rough:
        return ''
    columns = rough[0]
    height = rms(np.concatenate([columns[f'z_road_{a}'] for a in AXLES
                                 if f'z_road_{a}' in columns]))
    return (f'over a rough road (height r.m.s. {height * 1e3:.3g} mm, '
            f'{columns["t"][-1] - columns["t"][0]:.3g} s)')


def zoom_window(t, signals, span=ZOOM_SPAN):
    """
    Return a window of ``span`` seconds where overlapping traces differ most, or None.

    Parameters
    ----------
    t : ndarray
        Time [s] of every signal.
    signals : sequence of ndarray
        The traces of one axes; with two or more, the window is centred on the largest
        difference of the first two (passive and active), with one on its largest value.
    span : float
        [s].

    Returns
    -------
    (float, float) or None
        None for a record shorter than :data:`ZOOM_FROM` spans, where the whole is readable.

    """
    if len(t) < 2 or t[-1] - t[0] < ZOOM_FROM * span or not signals:
        return None
    picked = signals[0] - signals[1] if len(signals) > 1 else signals[0]
    centre = float(t[int(np.argmax(np.abs(picked)))])
    low = min(max(centre - span / 2, t[0]), t[-1] - span)
    return low, low + span


def _zoom(runs, t, signals):
    """Return :func:`zoom_window` for runs over a rough road, None over a bump."""
    if not any(road_kind(columns) == 'rough' for _, columns in runs):
        return None
    return zoom_window(t, signals)


def _line(k):
    """Return the style of the k-th trace on an axes: the first wide and pale beneath."""
    return {'linewidth': 2.6, 'alpha': 0.5} if k == 0 else {'linewidth': 1.0}


def _rows(pyplot, count, zoom, height):
    """Return a figure and its rows of axes: (whole,) or, with a zoom, (whole, zoomed)."""
    if zoom is None:
        figure, axes = pyplot.subplots(count, 1, figsize=(9, height), sharex=True,
                                       squeeze=False)
        return figure, [(row[0],) for row in axes]
    figure, axes = pyplot.subplots(count, 2, figsize=(13, height), sharey='row',
                                   gridspec_kw={'width_ratios': [2, 1]}, squeeze=False)
    for whole, zoomed in axes:
        whole.axvspan(*zoom, color='0.85', zorder=0)
        zoomed.set_xlim(*zoom)
        zoomed.set_title(f'zoom: {zoom[0]:.3g} s to {zoom[1]:.3g} s (shaded left)')
    return figure, [tuple(row) for row in axes]


def _zoom_caption(zoom, what):
    if zoom is None:
        return ''
    return (f'; right, {zoom[1] - zoom[0]:.3g} s of it (shaded on the left), around the '
            f'largest {what}')


def plot_displacements(columns, path, title):
    """
    Write a PNG of the displacements at front, centre and rear, and the front velocity.

    Parameters
    ----------
    columns : dict of str -> ndarray
        A run's columns (``t``, ``z_front``, ``z_center``, ``z_rear``, ``v_front``,
        ``F_road_front``, ``F_road_rear``).
    path : str or Path
        The PNG file.
    title : str
        The figure's title.

    Returns
    -------
    FigureInfo

    """
    pyplot = _pyplot()
    figure, (top, middle, bottom) = pyplot.subplots(3, 1, figsize=(9, 8), sharex=True)
    t = columns['t']
    for point in POINTS:
        top.plot(t, columns[f'z_{point}'] * 1e3, label=f'z_{point}')
    top.set_ylabel('displacement [mm]')
    middle.plot(t, columns['v_front'] * 1e3, label='v_front', color='tab:purple')
    middle.set_ylabel('front vertical velocity [mm/s]')
    bottom.plot(t, columns['F_road_front'], label='F_road_front')
    bottom.plot(t, columns['F_road_rear'], label='F_road_rear')
    bottom.set_ylabel('road force [N]')
    bottom.set_xlabel('time [s]')
    return _finish(pyplot, figure, (top, middle, bottom), path, title,
                   'Displacements at front, centre and rear, front vertical velocity and '
                   'road forces.')


def plot_front_velocity(runs, path):
    """
    Write the paper's Fig. 6: the front vertical velocity of each run.

    Parameters
    ----------
    runs : sequence of (label, columns)
        Line label (``'paper_bump (passive)'``) and the run's columns (``t``, ``v_front``).
    path : str or Path
        The PNG file.

    Returns
    -------
    FigureInfo

    """
    pyplot = _pyplot()
    t = runs[0][1]['t']
    zoom = _zoom(runs, t, [c['v_front'] for _, c in runs if len(c['t']) == len(t)])
    figure, rows = _rows(pyplot, 1, zoom, 4)
    for axes in rows[0]:
        for k, (label, columns) in enumerate(runs):
            axes.plot(columns['t'], columns['v_front'] * 1e3, label=label, **_line(k))
        axes.set_xlabel('time [s]')
    rows[0][0].set_ylabel('front vertical velocity v_front [mm/s]')
    phrase = road_phrase(runs)
    title = f'Front vertical velocity {phrase}'.strip()
    if phrase.startswith('riding over the bump'):
        title += ' (paper Fig. 6)'
    what = 'difference of the first two runs' if len(runs) > 1 else 'velocity'
    return _finish(pyplot, figure, [a for row in rows for a in row], path, title,
                   'Vertical velocity of the body at the front axle, per run'
                   + _zoom_caption(zoom, what) + '.')


def plot_point_displacements(label, columns, path, figure_number, mode):
    """
    Write the paper's Fig. 7 (passive) or Fig. 8 (active): z at front, centre and rear.

    Parameters
    ----------
    label : str
        The run's name, for the title.
    columns : dict of str -> ndarray
        ``t``, ``z_front``, ``z_center``, ``z_rear``.
    path : str or Path
        The PNG file.
    figure_number : int
        7 or 8, for the title.
    mode : str
        ``'passive'`` or ``'active'``.

    Returns
    -------
    FigureInfo

    """
    pyplot = _pyplot()
    points = [point for point in POINTS if f'z_{point}' in columns]
    zoom = _zoom([(label, columns)], columns['t'], [columns[f'z_{p}'] for p in points])
    figure, rows = _rows(pyplot, 1, zoom, 4)
    for axes in rows[0]:
        for point in points:
            axes.plot(columns['t'], columns[f'z_{point}'] * 1e3, label=f'z_{point}')
        axes.set_xlabel('time [s]')
    rows[0][0].set_ylabel('vertical displacement [mm]')
    switch = 'ON' if mode == 'active' else 'OFF'
    phrase = road_phrase([(label, columns)])
    title = f'Displacements, {mode} suspension: {label}'
    if phrase.startswith('riding over the bump'):
        title += f' (paper Fig. {figure_number})'
    elif phrase:
        title += f', {phrase}'
    return _finish(pyplot, figure, list(rows[0]), path, title,
                   f'Vertical displacement of the body at front, centre and rear, active '
                   f'system {switch} ({label})'
                   + _zoom_caption(zoom, 'difference of front and centre') + '.')


def plot_road_power(runs, path):
    """
    Write the paper's Fig. 9a: the power the road delivers at the front and the rear axle.

    Parameters
    ----------
    runs : sequence of (label, columns)
        Line label and the run's columns (``t``, ``P_front``, ``P_rear``).
    path : str or Path
        The PNG file.

    Returns
    -------
    FigureInfo

    """
    pyplot = _pyplot()
    t = runs[0][1]['t']
    same = [c for _, c in runs if len(c['t']) == len(t)]
    zoom = _zoom(runs, t, [c['P_front'] for c in same])
    figure, rows = _rows(pyplot, 2, zoom, 6)
    for row, axle in zip(rows, AXLES):
        for axes in row:
            for k, (label, columns) in enumerate(runs):
                axes.plot(columns['t'], columns[f'P_{axle}'], label=label, **_line(k))
        row[0].set_title(f'{axle} axle')
        row[0].set_ylabel(f'road power P_{axle} [W]')
    for axes in rows[-1]:
        axes.set_xlabel('time [s]')
    for axes in rows[0][1:]:
        axes.set_title(f'{axes.get_title()}; front axle')
    for axes in rows[1][1:]:
        axes.set_title('rear axle, the same span')
    window = active_window([(c['t'], c[f'P_{axle}']) for _, c in runs for axle in AXLES])
    caption = ('Power the road delivers to the car at the front and at the rear axle (road '
               'force times the velocity where it acts), per run')
    if window is not None:
        for row in rows:
            row[0].set_xlim(*window)
        caption += f'; time axis from {window[0]:.3g} s to {window[1]:.3g} s, where it is not zero'
    phrase = road_phrase(runs)
    if phrase.startswith('riding over the bump'):
        title = 'Power generated by riding over the bump (paper Fig. 9a)'
    else:
        title = f'Power the road delivers {phrase}'.strip()
    panels = [axes for row in zip(*rows) for axes in row]
    return _finish(pyplot, figure, panels, path, title,
                   caption + _zoom_caption(zoom, 'front difference of the first two runs')
                   + '.')


def active_window(signals, fraction=1e-3, margin=0.25):
    """
    Return the time span where any signal exceeds ``fraction`` of the largest peak, widened.

    Parameters
    ----------
    signals : sequence of (t, values)
        Time [s] and samples.
    fraction : float
        Threshold relative to the largest magnitude of all signals.
    margin : float
        Added before and after, relative to the span (at least two samples).

    Returns
    -------
    (float, float) or None
        The window [s]; None when every signal is zero or the window is the whole run.

    """
    top = max((float(np.max(np.abs(v))) for _, v in signals if len(v)), default=0.0)
    if top == 0.0:
        return None
    starts, ends, whole = [], [], []
    for t, values in signals:
        above = np.flatnonzero(np.abs(values) > fraction * top)
        if len(above):
            starts.append(t[above[0]])
            ends.append(t[above[-1]])
        whole += [t[0], t[-1]]
    step = float(np.median(np.diff(signals[0][0]))) if len(signals[0][0]) > 1 else 0.0
    pad = max(margin * (max(ends) - min(starts)), 2 * step)
    low, high = max(min(starts) - pad, min(whole)), min(max(ends) + pad, max(whole))
    if low <= min(whole) and high >= max(whole):
        return None
    return low, high


def wk_band(level=0.5 ** 0.5):
    """Return the frequencies [Hz] between which |Wk| is within ``level`` of its peak."""
    f = np.logspace(-1, 2.5, 2000)
    gain = np.abs(frequency_weighting('Wk', f))
    inside = f[gain >= level * gain.max()]
    return float(inside[0]), float(inside[-1])


def plot_comfort(runs, path):
    """
    Write the ride comfort of each run: Wk-weighted acceleration over time and its PSD.

    The acceleration is the one the comfort measures weight
    (:func:`~active_suspension.metrics.summary.comfort_acceleration`: the mean over each
    step), weighted with ISO 2631-1 Wk as the measures weight it.

    Parameters
    ----------
    runs : sequence of (label, columns)
        Line label and the run's columns (``t``, ``v_center`` or ``a_center``).
    path : str or Path
        The PNG file.

    Returns
    -------
    FigureInfo
        Top: the 1 s running r.m.s. of the weighted acceleration (its largest value is the
        MTVV) and, dashed, its r.m.s. a_w over the run; bottom: the power spectral density
        of the weighted acceleration (Welch, 8 s segments), with the band where Wk is
        within 3 dB of its peak shaded.

    """
    from scipy import signal
    pyplot = _pyplot()
    figure, (top, bottom) = pyplot.subplots(2, 1, figsize=(9, 7.5))
    highest = 0.0
    for k, (label, columns) in enumerate(runs):
        t, accel, _ = comfort_acceleration(columns)
        fs = 1.0 / float(columns['t'][1] - columns['t'][0])
        weighted = weight_signal('Wk', accel, fs)
        running = running_rms(weighted, fs)
        n = len(weighted) - len(running)
        colour = f'C{k}'
        top.plot(t[n:], running, color=colour, label=f'{label}: 1 s r.m.s.', **_line(k))
        top.axhline(rms(weighted), color=colour, linestyle='--',
                    label=f'{label}: a_w {rms(weighted):.3g} m/s^2')
        f, psd = signal.welch(weighted, fs, nperseg=min(len(weighted), int(8 * fs)))
        keep = (f >= PSD_RANGE[0]) & (f <= PSD_RANGE[1])
        bottom.loglog(f[keep], psd[keep], color=colour, label=label, **_line(k))
        highest = max(highest, float(np.max(psd[keep])))
    top.set_xlabel('time [s]')
    top.set_ylabel('Wk-weighted, 1 s r.m.s. [m/s^2]')
    low, high = wk_band()
    bottom.axvspan(low, high, color='0.9', zorder=0)
    bottom.axvline(low, color='0.6', linestyle=':', label=f'Wk within 3 dB: {low:.3g} to '
                   f'{high:.3g} Hz')
    bottom.axvline(high, color='0.6', linestyle=':')
    bottom.set_xlim(*PSD_RANGE)
    if highest > 0.0:
        bottom.set_ylim(highest * 1e-5, highest * 3.0)     # 50 dB: what Wk lets through
    bottom.set_xlabel('frequency [Hz]')
    bottom.set_ylabel('PSD, Wk-weighted [(m/s^2)^2/Hz]')
    labels = ', '.join(label for label, _ in runs)
    return _finish(pyplot, figure, [top, bottom], path,
                   f'Ride comfort, ISO 2631-1 Wk at the mass centre: {labels}\n'
                   f'{road_phrase(runs)}',
                   'Vertical acceleration of the mass centre (its mean over each step) '
                   'weighted with ISO 2631-1 Wk: its 1 s running r.m.s. (the largest is the '
                   'MTVV) and its r.m.s. a_w over the run (dashed), and its power spectral '
                   'density over 0.5 to 80 Hz, where Wk is within 3 dB of its peak shaded.')


def plot_sweep(sweeps, path, factor=10.0):
    """
    Write the improvement (passive / active peak |z|) against the loop delay.

    Parameters
    ----------
    sweeps : sequence of SweepData
        Delays [s] and factors per point.
    path : str or Path
        The PNG file.
    factor : float
        A reference improvement drawn as a dashed line (the paper's ten times).

    Returns
    -------
    FigureInfo

    """
    pyplot = _pyplot()
    figure, axes = pyplot.subplots(1, 1, figsize=(9, 4.5))
    several = len(sweeps) > 1
    for sweep in sweeps:
        for point, values in sweep.factors.items():
            label = f'{point} ({sweep.label})' if several else point
            axes.plot(sweep.delays * 1e3, values, marker='.', label=label)
    axes.axhline(factor, color='gray', linestyle='--', label=f'{factor:g}x')
    axes.set_yscale('log')
    axes.set_xlabel('loop delay [ms]')
    axes.set_ylabel('improvement, passive / active peak |z| [-]')
    return _finish(pyplot, figure, [axes], path,
                   'Active suspension: improvement against loop delay',
                   f'How many times smaller the active peak displacement is at front, '
                   f'centre and rear, against the loop delay; dashed: {factor:g} times.')
