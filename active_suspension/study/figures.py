# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Figures of a study's table (matplotlib, PNG): what a person looks at.

* each headline measure against each varied parameter, one colour per law: the mean, and
  the band from the smallest to the largest value over the other varied parameters (the
  seeds);
* a heat map of the headline measures over the first two varied parameters (a parameter
  with many values, a sampled one, in eight bins), the mean over the rest;
* the Pareto front of comfort (Wk r.m.s.) against suspension travel and against tire load:
  each design (the points that differ only in their seeds, averaged) one dot, one colour per
  law, the designs no other design beats in both measures joined.

Parameters whose name ends in ``seed`` are never an axis: they are the spread. Every
function returns a :class:`~active_suspension.report.figures.FigureInfo`.

"""

from dataclasses import dataclass
from typing import Callable, Optional

from active_suspension.report.figures import DPI, FigureInfo, PanelInfo
import numpy as np


@dataclass(frozen=True)
class Measure:
    """A headline measure: its name, axis label, scale and how to read it from the table."""

    name: str
    label: str
    scale: float
    read: Callable


def _column(name):
    def read(columns):
        return columns.get(name)
    return read


def _worse_axle(pattern):
    def read(columns):
        front, rear = columns.get(pattern.format('front')), columns.get(pattern.format('rear'))
        if front is None or rear is None:
            return None
        return np.fmax(front, rear)
    return read


#: The measures the figures show, in order; a table without one leaves it out.
MEASURES = (
    Measure('a_w', 'comfort: Wk r.m.s. acceleration a_w [m/s^2]', 1.0,
            _column('comfort.a_w')),
    Measure('vdv', 'VDV (Wk) [m/s^1.75]', 1.0, _column('comfort.vdv')),
    Measure('travel', 'suspension travel, max abs deflection (worse axle) [mm]', 1e3,
            _worse_axle('travel.{}.max_abs')),
    Measure('tire_load', 'dynamic tire load r.m.s. / static (worse axle) [-]', 1.0,
            _worse_axle('tire_load.{}.relative_rms')),
    Measure('energy', 'actuator energy delivered [J]', 1.0,
            _column('actuator.total.energy_delivered')),
    Measure('pitch', 'peak abs pitch [mrad]', 1e3, _column('peak_abs.pitch')),
)
MEASURE = {measure.name: measure for measure in MEASURES}
#: Distinct values above which an axis is binned.
MAX_LEVELS = 12
#: Designs up to which each dot of the Pareto figure is labelled with its parameters.
MAX_LABELLED = 40
BINS = 8


def _pyplot():
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot
    return pyplot


class StudyData:
    """
    The columns of a study's table the figures need, as numpy arrays.

    Parameters
    ----------
    table : pyarrow.Table
        The study's table (:mod:`~active_suspension.study.results`).
    varied : list of str
        The varied keys.

    """

    def __init__(self, table, varied):
        self.rows = table.num_rows
        self.columns = {}
        for name in table.column_names:
            column = table[name]
            if column.type.num_fields or str(column.type).startswith('list'):
                continue
            values = column.to_numpy(zero_copy_only=False)
            if values.dtype == object and all(isinstance(v, (int, float)) or v is None
                                              for v in values):
                values = np.array([np.nan if v is None else v for v in values], float)
            self.columns[name] = values
        self.laws = self.columns.get('law', np.array(['?'] * self.rows, dtype=object))
        self.law_order = list(dict.fromkeys(self.laws.tolist()))
        self.varied = [key for key in varied if key in self.columns]
        self.axes = [key for key in self.varied
                     if not key.endswith('seed') and key != 'suspension_controller.law'
                     and len(set(self.columns[key].tolist())) > 1]
        self.measures = [m for m in MEASURES if self.measure(m.name) is not None]

    def measure(self, name):
        """Return a headline measure's values (scaled), or None when the table lacks it."""
        values = MEASURE[name].read(self.columns)
        if values is None:
            return None
        values = np.asarray(values, dtype=float) * MEASURE[name].scale
        return values if np.any(np.isfinite(values)) else None

    def colour(self, law):
        """Return the colour of a law (the same in every figure of the study)."""
        return f'C{self.law_order.index(law) % 10}'

    def levels(self, key):
        """Return (level of each row, labels, numeric positions or None) of an axis."""
        values = self.columns[key]
        distinct = list(dict.fromkeys(values.tolist()))
        numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in distinct)
        if numeric and len(distinct) > MAX_LEVELS:
            edges = np.linspace(min(distinct), max(distinct), BINS + 1)
            index = np.clip(np.searchsorted(edges, values, side='right') - 1, 0, BINS - 1)
            centres = 0.5 * (edges[:-1] + edges[1:])
            return index, [f'{c:.3g}' for c in centres], centres
        if numeric:
            distinct = sorted(distinct)
        where = {value: k for k, value in enumerate(distinct)}
        index = np.array([where[v] for v in values.tolist()])
        labels = [f'{v:g}' if numeric else str(v) for v in distinct]
        return index, labels, (np.array(distinct, dtype=float) if numeric else None)


def _short(key):
    return key.split('.', 1)[1] if '.' in key else key


def plot_measures_against(data: StudyData, key, path):
    """
    Write each headline measure against one varied parameter, one colour per law.

    The line is the mean over the other varied parameters, the band their smallest to
    largest value.

    Returns
    -------
    FigureInfo

    """
    pyplot = _pyplot()
    count = len(data.measures)
    ncols = 3 if count > 4 else 2
    nrows = -(-count // ncols)
    figure, grid = pyplot.subplots(nrows, ncols, figsize=(4.6 * ncols, 3.6 * nrows),
                                   squeeze=False)
    level, labels, positions = data.levels(key)
    x = positions if positions is not None else np.arange(len(labels), dtype=float)
    panels = []
    for axes, measure in zip(grid.flat, data.measures):
        values = data.measure(measure.name)
        lines = {}
        for law in data.law_order:
            mean, low, high = [], [], []
            for k in range(len(labels)):
                chosen = values[(data.laws == law) & (level == k)]
                chosen = chosen[np.isfinite(chosen)]
                mean.append(np.mean(chosen) if chosen.size else np.nan)
                low.append(np.min(chosen) if chosen.size else np.nan)
                high.append(np.max(chosen) if chosen.size else np.nan)
            if np.all(np.isnan(mean)):
                continue
            colour = data.colour(law)
            axes.fill_between(x, low, high, color=colour, alpha=0.2, linewidth=0)
            axes.plot(x, mean, marker='o', markersize=3, color=colour, label=law)
            lines[law] = (np.asarray(x, float), np.asarray(mean, float))
        if positions is None:
            axes.set_xticks(x, labels, rotation=30 if len(labels) > 4 else 0)
        axes.set_xlabel(key)
        axes.set_ylabel(measure.label, fontsize=8)
        axes.grid(True, alpha=0.3)
        panels.append(PanelInfo(measure.name, key, measure.label, list(lines), lines))
    for axes in list(grid.flat)[count:]:
        axes.set_visible(False)
    grid.flat[0].legend(loc='best', fontsize=8)
    figure.suptitle(f'Measures against {key}: mean over the other parameters, band min-max '
                    f'({data.rows} points)')
    figure.tight_layout()
    figure.savefig(path, dpi=DPI)
    pyplot.close(figure)
    return FigureInfo(str(path), f'Each headline measure against {key}, one colour per law: '
                      'the mean over the other varied parameters (the seeds) and, shaded, '
                      'their smallest to largest value.', panels)


def _heat_axes(data):
    """Return the two parameters of the heat map: the first two axes, the law first."""
    keys = (['suspension_controller.law'] if len(data.law_order) > 1 and
            'suspension_controller.law' in data.varied else []) + data.axes
    return keys[:2] if len(keys) >= 2 else None


def plot_heat_map(data: StudyData, keys, path):
    """
    Write a heat map per headline measure over two parameters: the mean over the rest.

    Returns
    -------
    FigureInfo

    """
    pyplot = _pyplot()
    names = [m.name for m in data.measures if m.name in ('a_w', 'travel', 'tire_load',
                                                         'energy')][:3]
    (row_level, row_labels, _), (col_level, col_labels, _) = (data.levels(k) for k in keys)
    figure, grid = pyplot.subplots(1, len(names), figsize=(5.2 * len(names), 0.45 *
                                                           max(len(row_labels), 6) + 1.8),
                                   squeeze=False)
    panels = []
    for axes, name in zip(grid.flat, names):
        values = data.measure(name)
        mean = np.full((len(row_labels), len(col_labels)), np.nan)
        for i in range(len(row_labels)):
            for j in range(len(col_labels)):
                chosen = values[(row_level == i) & (col_level == j)]
                chosen = chosen[np.isfinite(chosen)]
                if chosen.size:
                    mean[i, j] = np.mean(chosen)
        image = axes.imshow(mean, aspect='auto', cmap='viridis', origin='lower')
        figure.colorbar(image, ax=axes, shrink=0.9)
        axes.set_xticks(range(len(col_labels)), col_labels, rotation=45 if len(col_labels) > 6
                        else 0, fontsize=8)
        axes.set_yticks(range(len(row_labels)), row_labels, fontsize=8)
        if mean.size <= 150:
            for (i, j), value in np.ndenumerate(mean):
                if np.isfinite(value):
                    axes.text(j, i, f'{value:.3g}', ha='center', va='center', fontsize=7,
                              color='white' if value < np.nanmean(mean) else 'black')
        axes.set_xlabel(keys[1])
        axes.set_ylabel(keys[0])
        axes.set_title(MEASURE[name].label, fontsize=9)
        panels.append(PanelInfo(MEASURE[name].label, keys[1], keys[0], [],
                                {'mean': (np.arange(mean.size, dtype=float), mean.ravel())}))
    figure.suptitle(f'Mean over the other parameters, by {keys[0]} and {keys[1]}')
    figure.tight_layout()
    figure.savefig(path, dpi=DPI)
    pyplot.close(figure)
    return FigureInfo(str(path), f'Heat maps of the headline measures over {keys[0]} and '
                      f'{keys[1]}: the mean over the other varied parameters.', panels)


def designs(data: StudyData, names):
    """
    Average the points of each design over its seeds.

    Returns
    -------
    laws : list of str
        The law of each design.
    values : ndarray, shape (designs, len(names))
        The mean of each measure.
    labels : list of str
        The values of the design's other varied parameters (``'20'`` for a speed).

    """
    keys = [k for k in data.axes if k != 'suspension_controller.law']
    measured = [data.measure(name) for name in names]
    groups = {}
    for row in range(data.rows):
        design = (data.laws[row],) + tuple(data.columns[k][row] for k in keys)
        groups.setdefault(design, []).append(row)
    laws, values, labels = [], [], []
    for design, rows in groups.items():
        laws.append(design[0])
        values.append([np.nanmean(m[rows]) for m in measured])
        labels.append(', '.join(f'{v:.3g}' if isinstance(v, float) else str(v)
                                for v in design[1:]))
    return laws, np.array(values, dtype=float).reshape(len(laws), len(names)), labels


def pareto_front(points):
    """
    Return the indices of the points no other point beats in both coordinates (smaller).

    Ordered by the first coordinate. A point with a NaN is never on the front.

    """
    points = np.asarray(points, dtype=float)
    finite = np.flatnonzero(np.all(np.isfinite(points), axis=1))
    order = finite[np.lexsort((points[finite, 1], points[finite, 0]))]
    front, best = [], np.inf
    for index in order:
        if points[index, 1] < best:
            front.append(int(index))
            best = points[index, 1]
    return front


def plot_pareto(data: StudyData, path):
    """
    Write the Pareto fronts of comfort against suspension travel and against tire load.

    Each design (its seeds averaged) is a dot in its law's colour; the designs on the front
    are joined by a black line.

    Returns
    -------
    FigureInfo, or None when the table has no comfort or no travel

    """
    against = [name for name in ('travel', 'tire_load') if data.measure(name) is not None]
    if data.measure('a_w') is None or not against:
        return None
    pyplot = _pyplot()
    figure, grid = pyplot.subplots(1, len(against), figsize=(6.2 * len(against), 5),
                                   squeeze=False)
    panels = []
    keys = [k for k in data.axes if k != 'suspension_controller.law']
    for axes, name in zip(grid.flat, against):
        laws, values, labels = designs(data, [name, 'a_w'])
        lines = {}
        for law in data.law_order:
            chosen = values[np.array(laws) == law]
            axes.scatter(chosen[:, 0], chosen[:, 1], s=22, color=data.colour(law), label=law,
                         alpha=0.85, edgecolors='none')
            lines[law] = (chosen[:, 0], chosen[:, 1])
        if len(labels) <= MAX_LABELLED and keys:
            for (x, y), label in zip(values, labels):
                axes.annotate(label, (x, y), textcoords='offset points', xytext=(4, 3),
                              fontsize=7, color='0.3')
        front = pareto_front(values)
        axes.plot(values[front, 0], values[front, 1], color='black', linewidth=1.2,
                  drawstyle='steps-post', label='Pareto front')
        axes.scatter(values[front, 0], values[front, 1], s=60, facecolors='none',
                     edgecolors='black', linewidths=1.0)
        lines['Pareto front'] = (values[front, 0], values[front, 1])
        axes.set_xlabel(MEASURE[name].label)
        axes.set_ylabel(MEASURE['a_w'].label)
        axes.grid(True, alpha=0.3)
        axes.legend(loc='best', fontsize=8,
                    title=', '.join(keys) if len(labels) <= MAX_LABELLED and keys else None,
                    title_fontsize=7)
        panels.append(PanelInfo(f'a_w against {name}', MEASURE[name].label,
                                MEASURE['a_w'].label, list(lines), lines))
    figure.suptitle(f'Comfort against {" and ".join(n.replace("_", " ") for n in against)}: '
                    f'{len(values)} designs, each its seeds averaged')
    figure.tight_layout()
    figure.savefig(path, dpi=DPI)
    pyplot.close(figure)
    return FigureInfo(str(path), 'Comfort (Wk r.m.s. acceleration) against suspension travel '
                      'and against dynamic tire load, one dot per design (its seeds '
                      'averaged, labelled with its other parameters), one colour per law; '
                      'joined: the Pareto front, the designs no other design beats in both.',
                      panels)


def draw_study_figures(data: StudyData, directory) -> list:
    """Draw every figure the study allows into ``directory``; return their FigureInfo."""
    from pathlib import Path
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    drawn = []
    pareto: Optional[FigureInfo] = plot_pareto(data, directory / 'pareto.png')
    if pareto is not None:
        drawn.append(pareto)
    axes = data.axes or (['suspension_controller.law'] if len(data.law_order) > 1 and
                         'suspension_controller.law' in data.varied else [])
    for key in axes:
        drawn.append(plot_measures_against(data, key, directory / f'measures_{_short(key)}.png'))
    keys = _heat_axes(data)
    if keys is not None:
        drawn.append(plot_heat_map(data, keys, directory / 'heat_map.png'))
    return drawn
