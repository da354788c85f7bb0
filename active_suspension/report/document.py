# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The report: inputs in, ``report.md``, ``metrics.json`` and PNG figures out.

``report.md`` holds the inputs, a table of every run's measures, the passive against active
comparison (each active run against a passive run of the same kind, offline or bag, when
there is one), the configured loop delays and the loop latencies of realtime bags (a lockstep bag's
recording times are not loop time: the report says so), the delay sweep, and the figures
with captions.
``metrics.json`` holds the same numbers in full precision.

"""

from dataclasses import asdict, dataclass, field
import json
from pathlib import Path
import re
from typing import Dict, List

from active_suspension.report import figures as plots
from active_suspension.report.bag import CUT_NOTE
from active_suspension.report.metrics import compare_metrics, COMPARED, lookup, run_metrics
from active_suspension.report.runs import load_inputs, ReportError

#: Rows of the measures table: (label, keys in the metrics, scale, unit).
#: The comfort figure's running r.m.s. window [s] (ISO 2631-1's 1 s, as the figure draws it):
#: a shorter record (a bag cut early) gets no comfort figure.
COMFORT_WINDOW = 1.0

TABLE_ROWS = (
    ('peak abs z_front', ('peak_abs', 'z_front'), 1e3, 'mm'),
    ('peak abs z_center', ('peak_abs', 'z_center'), 1e3, 'mm'),
    ('peak abs z_rear', ('peak_abs', 'z_rear'), 1e3, 'mm'),
    ('RMS z_front', ('rms', 'z_front'), 1e3, 'mm'),
    ('RMS z_center', ('rms', 'z_center'), 1e3, 'mm'),
    ('RMS z_rear', ('rms', 'z_rear'), 1e3, 'mm'),
    ('peak abs v_front', ('peak_abs', 'v_front'), 1e3, 'mm/s'),
    ('peak abs pitch', ('peak_abs', 'pitch'), 1e3, 'mrad'),
    ('RMS pitch', ('rms', 'pitch'), 1e3, 'mrad'),
    ('a_w, Wk-weighted RMS acceleration (centre)', ('comfort', 'a_w'), 1.0, 'm/s^2'),
    ('VDV (Wk, centre)', ('comfort', 'vdv'), 1.0, 'm/s^1.75'),
    ('MTVV (Wk, centre)', ('comfort', 'mtvv'), 1.0, 'm/s^2'),
    ('suspension travel front, max abs', ('travel', 'front', 'max_abs'), 1e3, 'mm'),
    ('suspension travel rear, max abs', ('travel', 'rear', 'max_abs'), 1e3, 'mm'),
    ('suspension travel front, peak to peak', ('travel', 'front', 'peak_to_peak'), 1e3, 'mm'),
    ('suspension travel rear, peak to peak', ('travel', 'rear', 'peak_to_peak'), 1e3, 'mm'),
    ('dynamic tire load front, RMS', ('tire_load', 'front', 'rms'), 1.0, 'N'),
    ('dynamic tire load rear, RMS', ('tire_load', 'rear', 'rms'), 1.0, 'N'),
    ('dynamic tire load front, peak', ('tire_load', 'front', 'peak'), 1.0, 'N'),
    ('dynamic tire load rear, peak', ('tire_load', 'rear', 'peak'), 1.0, 'N'),
    ('dynamic tire load front, RMS over static', ('tire_load', 'front', 'relative_rms'), 1e2,
     '%'),
    ('dynamic tire load rear, RMS over static', ('tire_load', 'rear', 'relative_rms'), 1e2,
     '%'),
    ('actuator force front, peak', ('actuator', 'front', 'force_peak'), 1.0, 'N'),
    ('actuator force rear, peak', ('actuator', 'rear', 'force_peak'), 1.0, 'N'),
    ('actuator force front, RMS', ('actuator', 'front', 'force_rms'), 1.0, 'N'),
    ('actuator force rear, RMS', ('actuator', 'rear', 'force_rms'), 1.0, 'N'),
    ('actuator power front, peak', ('actuator', 'front', 'power_peak'), 1.0, 'W'),
    ('actuator power rear, peak', ('actuator', 'rear', 'power_peak'), 1.0, 'W'),
    ('actuator energy front, delivered', ('actuator', 'front', 'energy_delivered'), 1.0, 'J'),
    ('actuator energy front, absorbed', ('actuator', 'front', 'energy_absorbed'), 1.0, 'J'),
    ('actuator energy rear, delivered', ('actuator', 'rear', 'energy_delivered'), 1.0, 'J'),
    ('actuator energy rear, absorbed', ('actuator', 'rear', 'energy_absorbed'), 1.0, 'J'),
    ('actuator saturated front, of the steps', ('actuator', 'front', 'saturated_fraction'),
     1e2, '%'),
    ('actuator saturated rear, of the steps', ('actuator', 'rear', 'saturated_fraction'),
     1e2, '%'),
    ('actuator rate-limited front, of the steps',
     ('actuator', 'front', 'rate_limited_fraction'), 1e2, '%'),
    ('actuator rate-limited rear, of the steps',
     ('actuator', 'rear', 'rate_limited_fraction'), 1e2, '%'),
    ('road power front, peak', ('road_power', 'front', 'peak'), 1.0, 'W'),
    ('road power rear, peak', ('road_power', 'rear', 'peak'), 1.0, 'W'),
    ('road work front, net', ('road_power', 'front', 'net'), 1.0, 'J'),
    ('road work rear, net', ('road_power', 'rear', 'net'), 1.0, 'J'),
    ('tire in the air front', ('limits', 'tire_contact', 'front', 'air_time'), 1e3, 'ms'),
    ('tire in the air rear', ('limits', 'tire_contact', 'rear', 'air_time'), 1e3, 'ms'),
    ('lift-offs front', ('limits', 'tire_contact', 'front', 'lift_offs'), 1.0, 'count'),
    ('lift-offs rear', ('limits', 'tire_contact', 'rear', 'lift_offs'), 1.0, 'count'),
    ('on the bump stop front', ('limits', 'bump_stops', 'front', 'compression_time'), 1e3,
     'ms'),
    ('on the bump stop rear', ('limits', 'bump_stops', 'rear', 'compression_time'), 1e3, 'ms'),
    ('on the rebound stop front', ('limits', 'bump_stops', 'front', 'extension_time'), 1e3,
     'ms'),
    ('on the rebound stop rear', ('limits', 'bump_stops', 'rear', 'extension_time'), 1e3,
     'ms'),
    ('beyond a stop front, max', ('limits', 'bump_stops', 'front', 'max_excess'), 1e3, 'mm'),
    ('beyond a stop rear, max', ('limits', 'bump_stops', 'rear', 'max_excess'), 1e3, 'mm'),
)

#: Rows of the latency table: (label, keys in the latency dict).
LATENCY_ROWS = (
    ('sensor to command, median', ('sensor_to_command', 'median')),
    ('sensor to command, p99', ('sensor_to_command', 'p99')),
    ('sensor to command, max', ('sensor_to_command', 'max')),
    ('measurement age at command, median', ('stamp_to_command', 'median')),
    ('measurement age at command, max', ('stamp_to_command', 'max')),
)


@dataclass
class Comparison:
    """An active run against a passive one: measure -> passive, active, ratio."""

    passive: str
    active: str
    measures: Dict[str, Dict[str, float]]

    def improvement(self, point):
        """Return how many times smaller the active peak |z| is at ``point`` (or None)."""
        return self.measures.get(f'peak abs z_{point}', {}).get('improvement')


@dataclass
class Report:
    """What :func:`write_report` produced."""

    directory: Path
    runs: list
    sweeps: list
    metrics: Dict[str, dict]
    comparisons: List[Comparison]
    figures: List[plots.FigureInfo] = field(default_factory=list)

    @property
    def markdown_path(self):
        """Return the path of ``report.md``."""
        return self.directory / 'report.md'

    def headline(self):
        """Return the headline lines: the improvement of each comparison, largest delay."""
        lines = []
        for comparison in self.comparisons:
            factors = ', '.join(f'{point} {_factor(comparison.improvement(point))}'
                                for point in plots.POINTS)
            lines.append(f'{comparison.active} against {comparison.passive}: active peak |z| '
                         f'smaller by {factors}')
        for sweep in self.sweeps:
            delay = _largest_delay(sweep)
            text = 'none' if delay is None else f'{delay * 1e3:.0f} ms'
            lines.append(f'sweep {sweep.label}: largest loop delay with every peak |z| 10x '
                         f'smaller: {text}')
        return lines


def _factor(value):
    return 'n/a' if value is None else f'{value:.3g}x'


def _largest_delay(sweep, factor=10.0):
    best = None
    for k, delay in enumerate(sweep.delays):
        if min(values[k] for values in sweep.factors.values()) >= factor:
            best = float(delay)
    return best


def _slug(text):
    return re.sub(r'[^A-Za-z0-9]+', '_', text).strip('_') or 'run'


def pair_runs(runs):
    """
    Return (passive, active) pairs: each active run with a passive run, same kind preferred.

    Runs of unknown mode are not compared.

    """
    passive = [run for run in runs if run.mode == 'passive']
    pairs = []
    for run in runs:
        if run.mode != 'active' or not passive:
            continue
        same_kind = [p for p in passive if p.kind == run.kind]
        pairs.append(((same_kind or passive)[0], run))
    return pairs


def write_report(inputs, out, namespace=None, wheelbase=None):
    """
    Read the inputs, compute their measures, draw the figures and write the report.

    Parameters
    ----------
    inputs : sequence of path
        Bags, offline run directories, sweeps (see :mod:`active_suspension.report.runs`).
    out : path
        Output directory (created): ``report.md``, ``metrics.json``, ``*.png``.
    namespace : str, optional
        The vehicle's namespace in bags holding several.
    wheelbase : float, optional
        For bags whose ``suspension/state`` has no pitch and that have no IMU: the pitch is
        then ``(z_rear - z_front) / wheelbase`` [m].

    Returns
    -------
    Report

    Raises
    ------
    ReportError
        For an input that cannot be read, or when there is nothing to report.

    """
    runs, sweeps = load_inputs(inputs, namespace=namespace, wheelbase=wheelbase)
    if not runs and not sweeps:
        raise ReportError('nothing to report: no runs and no sweeps')
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    metrics = {}
    for run in runs:
        try:
            metrics[run.label] = run_metrics(run)
        except ValueError as error:
            raise ReportError(f'{run.path}: {error}') from None
    comparisons = [Comparison(p.label, a.label, compare_metrics(metrics[p.label],
                                                                metrics[a.label]))
                   for p, a in pair_runs(runs)]
    report = Report(out, runs, sweeps, metrics, comparisons)
    report.figures = draw_figures(runs, sweeps, out)
    (out / 'metrics.json').write_text(json.dumps(_metrics_document(report), indent=2) + '\n')
    report.markdown_path.write_text(markdown(report))
    return report


def draw_figures(runs, sweeps, out):
    """Draw every figure the runs and sweeps allow; return their FigureInfo."""
    drawn = []
    labelled = [(run.label if run.mode in run.label else f'{run.label} ({run.mode})',
                 run.columns) for run in runs]
    with_velocity = [(label, c) for label, c in labelled if 'v_front' in c]
    if with_velocity:
        drawn.append(plots.plot_front_velocity(with_velocity, out / 'fig6_front_velocity.png'))
    for mode, number in (('passive', 7), ('active', 8)):
        chosen = [run for run in runs if run.mode == mode]
        for run in chosen:
            name = f'fig{number}_displacements_{mode}'
            if len(chosen) > 1:
                name += '_' + _slug(run.label)
            drawn.append(plots.plot_point_displacements(
                run.label, run.columns, out / f'{name}.png', number, mode))
    with_power = [(label, c) for label, c in labelled if 'P_front' in c and 'P_rear' in c]
    if with_power:
        drawn.append(plots.plot_road_power(with_power, out / 'fig9a_road_power.png'))
    # the running r.m.s. needs a record of at least its window (a bag cut early may not)
    comfort = [(label, c) for label, c in labelled if plots.road_kind(c) == 'rough'
               and ('v_center' in c or 'a_center' in c)
               and c['t'][-1] - c['t'][0] >= COMFORT_WINDOW]
    if comfort:
        drawn.append(plots.plot_comfort(comfort, out / 'comfort_weighted_acceleration.png'))
    if sweeps:
        drawn.append(plots.plot_sweep(sweeps, out / 'sweep_improvement.png'))
    return drawn


def _display_unit(label):
    keys = dict(COMPARED)[label]
    for _, row_keys, scale, unit in TABLE_ROWS:
        if row_keys == keys:
            return scale, unit
    return 1.0, 'SI'


def _number(value, scale=1.0):
    if value is None:
        return ''
    if isinstance(value, float) and value != value:
        return 'nan'
    return f'{value * scale:.4g}'


def markdown(report):
    """Return the text of ``report.md``."""
    runs = report.runs
    lines = ['# Active suspension report', '']
    if runs:
        lines += ['## Runs', '', '| run | kind | mode | input | samples | duration [s] | notes |',
                  '|---|---|---|---|---|---|---|']
        for run in runs:
            m = report.metrics[run.label]
            lines.append(f'| {run.label} | {run.kind} | {run.mode} | `{run.path}` | '
                         f'{m["samples"]} | {m["duration"]:.4g} | {"; ".join(run.notes)} |')
        lines += [line for run in runs for note in run.notes if note.startswith(CUT_NOTE)
                  for line in ('', f'**{run.label}: the recording was cut.** {note}.')]
        lines += ['', '## Measures', '',
                  'The measures of `suspension simulate` (its summary.json), over the whole '
                  'run: the comfort measures weight the vertical acceleration of the mass '
                  'centre, its mean over each step (the difference of v_center), with '
                  'ISO 2631-1 Wk; suspension travel is the deflection, body minus wheel '
                  '(minus road without a wheel); road power is road force times the velocity '
                  'where it acts. A bag lacks the deflection and the powers: they are '
                  "derived from its states (see each run's notes).", '',
                  '| measure | ' + ' | '.join(run.label for run in runs) + ' |',
                  '|---|' + '---|' * len(runs)]
        for label, keys, scale, unit in TABLE_ROWS:
            values = [lookup(report.metrics[run.label], keys) for run in runs]
            if all(v is None for v in values):
                continue
            lines.append(f'| {label} [{unit}] | '
                         + ' | '.join(_number(v, scale) for v in values) + ' |')
        lines.append('')
    if report.comparisons:
        lines += ['## Passive against active', '',
                  'Ratio: active / passive (smaller is better); improvement: passive / active.',
                  '']
        for comparison in report.comparisons:
            lines += [f'### {comparison.active} against {comparison.passive}', '',
                      '| measure | passive | active | ratio | improvement |',
                      '|---|---|---|---|---|']
            for label, values in comparison.measures.items():
                scale, unit = _display_unit(label)
                lines.append(f'| {label} [{unit}] | {_number(values["passive"], scale)} | '
                             f'{_number(values["active"], scale)} | '
                             f'{_number(values["ratio"])} | '
                             f'{_factor(values["improvement"])} |')
            lines.append('')
    lines += _loop_section(runs)
    for sweep in report.sweeps:
        points = list(sweep.factors)
        lines += [f'## Loop delay sweep ({sweep.label})', '',
                  '| loop delay [ms] | ' + ' | '.join(points) + ' |',
                  '|---|' + '---|' * len(points)]
        for k, delay in enumerate(sweep.delays):
            lines.append(f'| {delay * 1e3:.4g} | '
                         + ' | '.join(_factor(sweep.factors[p][k]) for p in points) + ' |')
        best = _largest_delay(sweep)
        lines += ['', 'Largest loop delay with every peak |z| ten times smaller: '
                  + ('none' if best is None else f'**{best * 1e3:.4g} ms**'), '']
    if report.figures:
        lines += ['## Figures', '']
        for info in report.figures:
            name = Path(info.path).name
            lines += [f'![{info.caption}]({name})', '', f'*{name}*: {info.caption}', '']
    return '\n'.join(lines)


#: What a lockstep bag's recording times are, said instead of a latency.
LOCKSTEP_NOTE = ('a lockstep run (the bag holds /clock): its recording times are the '
                 'simulated time at which the recorder received each message, transport and '
                 'scheduling, not loop time. A lockstep loop waits for each message, so its '
                 'delay is the configured one, exact in whole steps: the plant and the '
                 'controller log it at start-up ("loop delay N steps"), an offline run of '
                 'the same scenario states it (loop delay, above).')


def _loop_section(runs):
    """Return the lines on loop delays and latencies: configured, measured where it is."""
    configured = [run for run in runs if run.summary.get('loop_delay') is not None]
    lockstep = [run for run in runs if run.clock_mode == 'lockstep']
    realtime = [run for run in runs if run.loop_latency]
    if not (configured or lockstep or realtime):
        return []
    lines = ['## Loop delay and latency', '']
    if configured:
        lines += ['Configured loop delay of the offline runs (sensor, processing and '
                  'actuator delays, in whole steps: the delay the law works with):', '',
                  '| run | law | loop delay [ms] | steps |', '|---|---|---|---|']
        for run in configured:
            delay, dt = run.summary['loop_delay'], run.summary.get('dt')
            steps = f'{delay / dt:.0f}' if dt else ''
            lines.append(f'| {run.label} | {run.summary.get("law", "")} | '
                         f'{_number(delay, 1e3)} | {steps} |')
        lines.append('')
    for run in lockstep:
        lines += [f'{run.label}: {LOCKSTEP_NOTE}', '']
    if realtime:
        lines += ['Loop latency of the realtime runs, from the stamps of `actuator/command` '
                  '(each carries the stamp of the measurement it was computed from) and the '
                  "recording times (the recorder's clock, the plant's wall clock).", '',
                  '| latency [ms] | ' + ' | '.join(r.label for r in realtime) + ' |',
                  '|---|' + '---|' * len(realtime)]
        for label, keys in LATENCY_ROWS:
            lines.append(f'| {label} | ' + ' | '.join(
                _number(lookup(r.loop_latency, keys), 1e3) for r in realtime) + ' |')
        lines.append('')
    return lines


def _metrics_document(report):
    return {
        'runs': {run.label: {'path': str(run.path), 'kind': run.kind, 'mode': run.mode,
                             'notes': run.notes, 'topics': run.topics,
                             'clock_mode': run.clock_mode, 'latency': run.loop_latency,
                             'metrics': report.metrics[run.label]}
                 for run in report.runs},
        'comparisons': [asdict(c) for c in report.comparisons],
        'sweeps': {s.label: {'loop_delay': s.delays.tolist(),
                             'improvement': {p: v.tolist() for p, v in s.factors.items()},
                             'largest_delay_10x': _largest_delay(s)} for s in report.sweeps},
        'figures': [{'path': f.path, 'caption': f.caption} for f in report.figures],
    }
