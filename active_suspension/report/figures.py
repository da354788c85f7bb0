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

from active_suspension.vehicle import AXLES
import numpy as np

DPI = 100
POINTS = ('front', 'center', 'rear')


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
    """A written figure: its file, caption and panels."""

    path: str
    caption: str
    panels: List[PanelInfo]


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
    return FigureInfo(str(path), caption, panels)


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
    figure, axes = pyplot.subplots(1, 1, figsize=(9, 4))
    for label, columns in runs:
        axes.plot(columns['t'], columns['v_front'] * 1e3, label=label)
    axes.set_xlabel('time [s]')
    axes.set_ylabel('front vertical velocity v_front [mm/s]')
    return _finish(pyplot, figure, [axes], path, 'Front vertical velocity (paper Fig. 6)',
                   'Vertical velocity of the body at the front axle, per run.')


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
    figure, axes = pyplot.subplots(1, 1, figsize=(9, 4))
    for point in POINTS:
        if f'z_{point}' in columns:
            axes.plot(columns['t'], columns[f'z_{point}'] * 1e3, label=f'z_{point}')
    axes.set_xlabel('time [s]')
    axes.set_ylabel('vertical displacement [mm]')
    switch = 'ON' if mode == 'active' else 'OFF'
    return _finish(pyplot, figure, [axes], path,
                   f'Displacements, {mode} suspension: {label} (paper Fig. {figure_number})',
                   f'Vertical displacement of the body at front, centre and rear, active '
                   f'system {switch} ({label}).')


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
    figure, panels = pyplot.subplots(2, 1, figsize=(9, 6), sharex=True)
    for axes, axle in zip(panels, ('front', 'rear')):
        for label, columns in runs:
            axes.plot(columns['t'], columns[f'P_{axle}'], label=label)
        axes.set_title(f'{axle} axle')
        axes.set_ylabel(f'road power P_{axle} [W]')
    panels[-1].set_xlabel('time [s]')
    window = active_window([(c['t'], c[f'P_{axle}']) for _, c in runs for axle in AXLES])
    caption = ('Power the road delivers to the car at the front and at the rear axle (road '
               'force times the velocity where it acts), per run')
    if window is not None:
        panels[-1].set_xlim(*window)
        caption += f'; time axis from {window[0]:.3g} s to {window[1]:.3g} s, where it is not zero'
    return _finish(pyplot, figure, panels, path,
                   'Power generated by riding over the bump (paper Fig. 9a)', caption + '.')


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
