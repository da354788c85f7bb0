# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The report of a study directory: ``report.md`` and the figures, from its table.

``suspension study`` writes it into the study directory at the end; ``suspension report
STUDY_DIR --out DIR`` writes it anywhere. ``report.md`` holds the study (scenario, what
varies, the points), per law the mean and range of the headline measures, and the figures
(:mod:`~active_suspension.study.figures`).

"""

from dataclasses import dataclass, field
from pathlib import Path
from typing import List

from active_suspension.report.runs import ReportError
from active_suspension.study.figures import draw_study_figures, StudyData
from active_suspension.study.results import is_study, read_results
import numpy as np


@dataclass
class StudyReport:
    """What :func:`write_study_report` wrote."""

    markdown_path: Path
    figures: list = field(default_factory=list)
    headline: List[str] = field(default_factory=list)


def _number(value):
    return '' if not np.isfinite(value) else f'{value:.4g}'


def law_table(data: StudyData):
    """Return per law ``{measure: (mean, min, max, points)}`` of the headline measures."""
    table = {}
    for law in data.law_order:
        chosen = data.laws == law
        table[law] = {}
        for measure in data.measures:
            values = data.measure(measure.name)[chosen]
            values = values[np.isfinite(values)]
            if values.size:
                table[law][measure.name] = (float(np.mean(values)), float(np.min(values)),
                                            float(np.max(values)), int(values.size))
    return table


def write_study_report(directory, out):
    """
    Write ``report.md`` and the figures of the study in ``directory`` into ``out``.

    Returns
    -------
    StudyReport

    Raises
    ------
    ReportError
        When ``directory`` is no finished study (no ``study.json`` or no table).

    """
    directory, out = Path(directory), Path(out)
    if not is_study(directory):
        raise ReportError(f'{directory}: not a study directory (no study.json)')
    if not (directory / 'results.parquet').is_file():
        raise ReportError(f'{directory}: the study has no table yet (results.parquet): run '
                          'it again to finish it')
    table, description = read_results(directory)
    data = StudyData(table, description.get('varied', []))
    out.mkdir(parents=True, exist_ok=True)
    figures = draw_study_figures(data, out / 'figures')
    by_law = law_table(data)
    counts = {key: len(set(data.columns[key].tolist())) for key in data.varied}
    fixed = [f'`{key}` = {data.columns[key][0]}' for key, n in counts.items() if n == 1]
    lines = ['# Study report', '',
             f'Scenario `{description.get("scenario")}`, {data.rows} points. Varied: '
             + (', '.join(f'`{key}` ({n} values)' for key, n in counts.items() if n > 1)
                or 'nothing') + '.' + (f' Set: {", ".join(fixed)}.' if fixed else ''), '',
             'Per law, the mean and (in brackets) the smallest and largest value over its '
             'points.', '',
             '| law | points | ' + ' | '.join(m.label for m in data.measures) + ' |',
             '|---|---|' + '---|' * len(data.measures)]
    headline = []
    for law, measures in by_law.items():
        count = max((entry[3] for entry in measures.values()), default=0)
        cells = []
        for measure in data.measures:
            entry = measures.get(measure.name)
            cells.append('' if entry is None else
                         f'{_number(entry[0])} ({_number(entry[1])} - {_number(entry[2])})')
        lines.append(f'| {law} | {count} | ' + ' | '.join(cells) + ' |')
        if 'a_w' in measures:
            mean, low, high, _ = measures['a_w']
            headline.append(f'{law}: Wk a_w {mean:.4g} m/s^2 ({low:.4g} - {high:.4g}) over '
                            f'{count} points')
    lines.append('')
    if figures:
        lines += ['## Figures', '']
        for info in figures:
            name = Path(info.path).relative_to(out)
            lines += [f'![{info.caption}]({name})', '', f'*{name}*: {info.caption}', '']
    path = out / 'report.md'
    path.write_text('\n'.join(lines))
    return StudyReport(path, figures, headline)
