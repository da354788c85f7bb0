# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
``suspension study``: a scenario file and what varies, run on Dask, one table out.

``suspension study FILE --vary NODE.KEY=VALUES... --out DIR`` (or ``--study STUDY.yaml``):
every point checked first (one line and exit code 2 for a bad one), then computed in
batches on a local Dask cluster (``--workers N``; ``--scheduler tcp://HOST:8786`` for a
running one), each batch written to ``DIR`` as it completes; run again, it computes only
what is missing. Then ``DIR/results.parquet``, ``results.csv``, the figures and
``report.md``. ``suspension sweep`` is a study of the loop delay
(:func:`run_sweep`).

"""

import os
from pathlib import Path
import sys
import threading
import time

#: Longest a study stays silent where it cannot draw its progress bar [s].
STUDY_HEARTBEAT = 10.0
#: Longest a sweep stays silent: it prints how far it is when no row came for this long [s].
SWEEP_HEARTBEAT = 5.0
#: Exit code of a study stopped by Ctrl-C (128 + SIGINT), its finished batches written.
INTERRUPTED = 130
#: Exit code of a study the cluster failed (a lost scheduler), its finished batches written.
STOPPED = 3


def add_cluster_arguments(parser):
    """Add the arguments that say where a study's batches run."""
    parser.add_argument('--scheduler', metavar='ADDRESS',
                        help='a running Dask scheduler (tcp://HOST:8786) instead of a local '
                             'cluster')
    parser.add_argument('--workers', type=int, metavar='N',
                        help='worker processes of the local Dask cluster (default: one per '
                             'core, or this process for a study of a few seconds; 0: this '
                             'process)')
    parser.add_argument('--batch-size', type=int, metavar='N',
                        help="points per batch (default: the batched engine's 256, at most half "
                             'of what is left per worker thread)')
    parser.add_argument('--no-progress', action='store_true', help='no progress bar')


def add_arguments(parser):
    """Add the arguments of ``suspension study``."""
    from active_suspension.study.spec import SAMPLERS
    parser.add_argument('scenario', nargs='?',
                        help="scenario (ROS 2 parameters file); default: the study file's")
    parser.add_argument('--study', metavar='FILE',
                        help='study file (YAML): scenario, vary, sample')
    parser.add_argument('--vary', action='append', default=[], metavar='NODE.KEY=VALUES',
                        help='a parameter and its values: a,b,c | start:stop:step | a..b '
                             '(integers) | low:high (sampled, with --sample); repeatable')
    parser.add_argument('--sample', type=int, metavar='N',
                        help='samples of the low:high intervals')
    parser.add_argument('--sampler', choices=SAMPLERS, help='default: sobol')
    parser.add_argument('--seed', type=int, help='seed of the sampler (default 0)')
    parser.add_argument('--out', required=True, help='study directory')
    parser.add_argument('--keep-timeseries', action='store_true',
                        help="also write each point's time series (DIR/timeseries/)")
    parser.add_argument('--no-figures', action='store_true', help='no figures, no report.md')
    parser.add_argument('--defaults', action='store_true',
                        help='run a node the scenario has no section for on its defaults '
                             '(without it such a scenario is refused)')
    add_cluster_arguments(parser)


def spec_from_arguments(args):
    """Return the :class:`~active_suspension.study.spec.StudySpec` of the command line."""
    from active_suspension.study.spec import load_study_file, make_spec, StudyError
    given = load_study_file(args.study) if args.study else {'vary': {}}
    vary = dict(given['vary'])         # --vary over the study file's
    seen = set()
    for text in args.vary:
        key, equals, values = text.partition('=')
        key = key.strip()
        if not equals or not key:
            raise StudyError(f'study: --vary {text}: expected NODE.KEY=VALUES')
        if key in seen:
            raise StudyError(f'study: {key}: given twice')
        seen.add(key)
        vary[key] = values
    scenario = args.scenario or given.get('scenario')
    if scenario is None:
        raise StudyError('study: no scenario file (give FILE, or scenario: in the study file)')
    options = {name: getattr(args, name) if getattr(args, name) is not None
               else given.get(name, default)
               for name, default in (('sample', 0), ('sampler', 'sobol'), ('seed', 0))}
    return make_spec(scenario, list(vary.items()), **options)


def _require(scenario, points, args):
    # every section the study's points need (a missing one would run on its defaults)
    from active_suspension.scenario import sections_needed
    from active_suspension.study.spec import StudyError
    from active_suspension.params import ParameterError
    try:
        scenario.require(sections_needed(sorted({point.mode for point in points})),
                         allow_defaults=getattr(args, 'defaults', False))
    except ParameterError as error:
        raise StudyError(str(error)) from None


def _check_cluster(args):
    from active_suspension.study.spec import StudyError
    if args.scheduler and args.workers is not None:
        raise StudyError('study: --scheduler and --workers: give one (the workers of a '
                         'scheduler are its own)')
    for name in ('workers', 'batch_size'):
        value = getattr(args, name)
        if value is not None and value < (0 if name == 'workers' else 1):
            raise StudyError(f'study: --{name.replace("_", "-")}: {value} is too small')


def _run(scenario, points, varied, out, description, args, keep_timeseries=False,
         on_batch=None):
    """Run the study; return its table, or the exit code of a study that did not finish."""
    from active_suspension.study.runner import run_study, StudyInterrupted, StudyStopped
    try:
        return run_study(scenario, points, varied, out, description, scheduler=args.scheduler,
                         workers=args.workers, batch_size=args.batch_size,
                         keep_timeseries=keep_timeseries,
                         progress=not args.no_progress and on_batch is None,
                         on_batch=on_batch)
    except StudyInterrupted:
        return INTERRUPTED
    except StudyStopped:
        return STOPPED


def run(args):
    """Run ``suspension study``; return the exit code."""
    from active_suspension.study.spec import load
    spec = spec_from_arguments(args)
    _check_cluster(args)
    scenario, points = load(spec)
    _require(scenario, points, args)
    if args.no_progress or bar_visible():
        table = _run(scenario, points, spec.keys, args.out, spec.describe(), args,
                     args.keep_timeseries)
    else:       # no terminal to draw the bar on: a line after each silence instead
        heartbeat, computed = Heartbeat(STUDY_HEARTBEAT), []
        with heartbeat.running(lambda: f'study: {len(computed)} points computed'):
            table = _run(scenario, points, spec.keys, args.out, spec.describe(), args,
                         args.keep_timeseries, on_batch=lambda keys, rows: computed.extend(keys))
    if isinstance(table, int):
        return table
    if not args.no_figures:
        from active_suspension.study.document import write_study_report
        report = write_study_report(args.out, args.out)
        for line in report.headline:
            print(line)
        print(f'report: {report.markdown_path} ({len(report.figures)} figures)')
    print(f'{table.num_rows} points -> {Path(args.out) / "results.parquet"}')
    return 0


def run_sweep(args):
    """
    ``suspension sweep``: the loop delay as a study; print and write the improvement factors.

    The study (``OUT/study``) has the passive run of the file and one active run per loop
    delay, the whole delay at the actuator (:func:`~active_suspension.sim.sweep.
    loop_delay_overrides`); ``OUT/sweep.csv`` holds passive / active peak |z| per point.
    Each row is printed as soon as its point (and the passive one) is computed.

    """
    from active_suspension.scenario import load_scenario, sections_needed
    from active_suspension.sim.sweep import loop_delay_overrides, SweepRows
    from active_suspension.study.spec import build_points, LAW_KEY
    _check_cluster(args)
    delays = [k * args.step for k in range(1, int(round(args.max / args.step)) + 1)]
    scenario = load_scenario(args.file)
    scenario.require(sections_needed(['passive', 'active']),
                     allow_defaults=getattr(args, 'defaults', False))
    values = [{LAW_KEY: 'passive'}] + [
        {f'{node}.{name}': value for node, section in loop_delay_overrides(delay).items()
         for name, value in section.items()} for delay in delays]
    points = build_points(scenario, values)
    varied = list(dict.fromkeys(key for point in values for key in point))
    out = Path(args.out)
    description = {'scenario': str(args.file), 'sweep': 'loop delay',
                   'loop_delays': delays, 'points': len(points)}
    heartbeat = Heartbeat(SWEEP_HEARTBEAT)
    rows = SweepRows([point.key for point in points], delays, args.factor, heartbeat.say)
    rows.start()
    with heartbeat.running(lambda: f'sweep: {len(rows.peaks)} of {len(points)} points '
                                   'computed'):
        table = _run(scenario, points, varied, out / 'study', description, args,
                     on_batch=rows.take)
    if isinstance(table, int):
        return table
    rows.take([point.key for point in points], [
        {name: table[name][k].as_py() for name in table.column_names
         if name.startswith('peak_abs.')} for k in range(table.num_rows)])
    out.mkdir(parents=True, exist_ok=True)
    (out / 'sweep.csv').write_text('\n'.join(rows.lines) + '\n')
    best = rows.best()
    print(f'largest loop delay with every peak |z| {args.factor:g}x smaller: '
          f'{best if best is None else f"{best * 1e3:.0f} ms"} -> {out / "sweep.csv"}')
    return 0


def bar_visible():
    """Return True when standard error is a terminal with columns to draw a progress bar on."""
    try:
        return sys.stderr.isatty() and os.get_terminal_size(sys.stderr.fileno()).columns > 0
    except (OSError, ValueError, AttributeError):
        return False


class Heartbeat:
    """
    Lines to standard output, and one saying how far a run is whenever none came for a while.

    Parameters
    ----------
    period : float
        The longest silence [s].

    """

    def __init__(self, period):
        self.period = period
        self.last = time.monotonic()
        self.lock = threading.Lock()
        self.start = self.last

    def say(self, line):
        """Print ``line`` now."""
        with self.lock:
            print(line, flush=True)
            self.last = time.monotonic()

    def running(self, status):
        """Return a context in which ``status()`` is printed after each silence of a period."""
        heartbeat = self

        class _Running:
            def __enter__(self):
                self.stop = threading.Event()
                self.thread = threading.Thread(target=self.beat, daemon=True)
                self.thread.start()

            def beat(self):
                while not self.stop.wait(min(1.0, heartbeat.period / 5)):
                    if time.monotonic() - heartbeat.last >= heartbeat.period:
                        elapsed = time.monotonic() - heartbeat.start
                        heartbeat.say(f'{status()} ({elapsed:.0f} s)')

            def __exit__(self, *exc):
                self.stop.set()
                self.thread.join()
        return _Running()


def report_study(directory, out):
    """``suspension report STUDY_DIR``: the report of a study; return the exit code."""
    from active_suspension.study.document import write_study_report
    report = write_study_report(directory, out)
    for line in report.headline:
        print(line)
    print(f'report: {report.markdown_path} ({len(report.figures)} figures)')
    return 0
