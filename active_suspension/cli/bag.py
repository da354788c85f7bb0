# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
``suspension reindex BAG``: rebuild a bag whose recording was cut, as ``ros2 bag reindex``.

A recorder killed with SIGKILL (or a machine that lost power) leaves an MCAP file without
its summary, index and footer, and a ``metadata.yaml`` that says it was still being recorded
(or none): rosbags and ``ros2 bag`` refuse it. This rebuilds it from what the file holds
(:func:`active_suspension.report.repair.reindex`): every message up to the cut in a new MCAP
file with its index, ``metadata.yaml`` saying the recording was cut and what was recovered;
the cut file is kept as ``NAME.mcap.cut``. A bag that ended cleanly is left as it is.
Exit code 0 (rebuilt, or nothing to do), 2 when nothing can be rebuilt (the file and the
problem named).

"""

import sys


def add_arguments(parser):
    """Add the arguments of ``suspension reindex``."""
    parser.add_argument('bag', metavar='BAG', help='bag directory (with its .mcap file)')


def run(args):
    """Rebuild the bag; print what was recovered; return the exit code."""
    from active_suspension.report.repair import reindex, RepairError
    try:
        result = reindex(args.bag)
    except RepairError as error:
        print(f'suspension reindex: error: {error}', file=sys.stderr)
        return 2
    if not result.repaired:
        print(f'{args.bag}: the recording ended cleanly; nothing to rebuild')
        return 0
    summary, scan = result.summary, result.scan
    span = ''
    if summary['first_time_ns'] is not None:
        span = (f', {(summary["last_time_ns"] - summary["first_time_ns"]) / 1e9:.3f} s of '
                'recording')
    print(f'{args.bag}: cut ({result.state.reason}; {scan.problem}); rebuilt with '
          f'{summary["messages_recovered"]} messages of {len(summary["topics"])} topics'
          f'{span} ({scan.recovered_end} of {scan.size} bytes); the cut file kept as '
          f'{result.kept}')
    for topic, count in sorted(summary['topics'].items()):
        print(f'  {topic}: {count}')
    return 0
