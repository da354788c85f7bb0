# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
``suspension report INPUT... --out DIR``: bags and offline runs into numbers and figures.

INPUT is a rosbag2 bag (MCAP or sqlite3; the recorder's or ``ros2 bag record``'s), an
offline run directory of ``suspension simulate`` (``--mode both`` directories give both
runs), or a delay sweep (``sweep.csv`` of ``suspension sweep``, or its directory). Writes
``DIR/report.md``, ``DIR/metrics.json`` and the figures, and prints the headline numbers.
A study directory of ``suspension study``, given alone, gives the study's report
(:mod:`active_suspension.study.document`): ``DIR/report.md`` and ``DIR/figures/``.

"""

import sys


def add_arguments(parser):
    """Add the arguments of ``suspension report``."""
    parser.add_argument('inputs', nargs='+', metavar='INPUT',
                        help='bag directory, offline run directory, sweep.csv or a study '
                             'directory')
    parser.add_argument('--out', required=True, help='output directory')
    parser.add_argument('--namespace', help='vehicle namespace in a bag of several (/car1)')
    parser.add_argument('--wheelbase', type=float,
                        help='wheelbase [m] for the pitch of bags without pitch or IMU')


def run(args):
    """Write the report; return the exit code (2 for an input that cannot be reported)."""
    from active_suspension.report.bag import CUT_NOTE
    from active_suspension.report.document import write_report
    from active_suspension.report.runs import ReportError
    from active_suspension.study.results import is_study
    try:
        if any(is_study(path) for path in args.inputs):
            if len(args.inputs) > 1:
                raise ReportError('a study directory is reported on its own: '
                                  + ', '.join(args.inputs))
            from active_suspension.cli.study import report_study
            return report_study(args.inputs[0], args.out)
        report = write_report(args.inputs, args.out, namespace=args.namespace,
                              wheelbase=args.wheelbase)
    except ReportError as error:
        print(f'suspension report: error: {error}', file=sys.stderr)
        return 2
    for run_data in report.runs:
        peaks = report.metrics[run_data.label]['peak_abs']
        text = ', '.join(f'{name[2:]} {peaks[name] * 1e3:.3f} mm'
                         for name in ('z_front', 'z_center', 'z_rear') if name in peaks)
        print(f'{run_data.label} ({run_data.kind}, {run_data.mode}): peak |z| {text}')
        for note in run_data.notes:
            if note.startswith(CUT_NOTE):
                print(f'{run_data.label}: the recording was cut: {note}')
    for line in report.headline():
        print(line)
    print(f'report: {report.markdown_path} ({len(report.figures)} figures)')
    return 0
