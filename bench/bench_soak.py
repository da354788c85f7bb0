# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Soak benchmark of the node graph (issue 18): each node's resident memory over long runs.

1. Realtime: the paper's scenario on the wall clock at 1 kHz for ``--realtime-seconds``
   (default 600) after a warm-up of ``--warmup`` seconds.
2. Lockstep: ``--lockstep-steps`` steps (default 100,000) after a warm-up of
   ``--warmup-steps``.

Every ``--period`` seconds each node's ``VmRSS`` (``/proc/<pid>/status``) is read. The start
is the first sample after the warm-up, the end the last one before the plant ends the
scenario. The steps between them are the plant's, at its mean rate from its own log (the
wall time of its ``graph connected`` line and its ``scenario finished: N steps in W s``).
The realtime plant runs with ``realtime_max_lag`` 3600 s: on a loaded machine it falls
behind for a while and catches up rather than stopping the run.

``python bench/bench_soak.py [--realtime-seconds S] [--lockstep-steps N]`` prints a table
per mode and exits 1 if a node grew by more than 1 MiB. About 20 minutes with the defaults;
``make bench`` (bench/run_all.py) leaves it out.

"""

import argparse
import os
from pathlib import Path
import re
import sys
import tempfile
import time

from active_suspension.cli.bringup import (
    find_executable, Graph, graph_environment, node_commands)
from bench_graph import scenario

RATE_HZ = 1000.0
#: The soak's plant: a realtime plant behind the wall clock goes on (it catches up).
SOAK_PLANT = ('realtime_max_lag: 3600.0',)
#: Most a node's resident memory may grow over a run [MiB] (issue 18).
GROWTH_BUDGET = 1.0
_STAMP = r'\[(?:INFO|WARN|ERROR)\] \[([0-9.]+)\] \[suspension_plant\]: '


def resident_mib(pid):
    """Return a process's resident memory (``VmRSS``) [MiB]."""
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1]) / 1024.0
    raise OSError(f'no VmRSS for pid {pid}')


def plant_timing(plant_log):
    """Return (wall time of 'graph connected', steps, wall seconds) from the plant's log."""
    connected = re.search(_STAMP + 'graph connected', plant_log)
    finished = re.search(r'scenario finished: (\d+) steps in ([0-9.]+) s wall time', plant_log)
    if connected is None or finished is None:
        raise RuntimeError('the plant did not run its scenario to the end:\n' + plant_log)
    return float(connected.group(1)), int(finished.group(1)), float(finished.group(2))


def soak(file, log_dir, lockstep, period):
    """
    Run the graph to its end, sampling every node's memory.

    Returns
    -------
    (list of (wall time, {node: MiB}), str)
        The samples (``time.time()``) while the plant ran, and the plant's log.

    """
    log_dir.mkdir(parents=True, exist_ok=True)
    graph = Graph(node_commands(file, lockstep), graph_environment(), log_dir)
    graph.start()
    samples = []
    try:
        while graph.processes['plant'].poll() is None:
            if 'scenario finished' not in graph.output('plant'):
                row = {}
                for name, process in graph.processes.items():
                    try:
                        row[name] = resident_mib(process.pid)
                    except OSError:
                        pass
                samples.append((time.time(), row))
            time.sleep(period)
    finally:
        graph.stop()
    return samples, graph.output('plant')


def growth_rows(samples, plant_log, warmup_steps):
    """
    Return the table rows of a run: per node, RSS at start and end, growth, per 10k steps.

    The start is the first sample at or after ``warmup_steps`` of the plant; the steps of a
    sample follow from the plant's mean rate (:func:`plant_timing`).

    """
    connected, steps, wall = plant_timing(plant_log)

    def step_at(when):
        return steps * min(max(when - connected, 0.0), wall) / wall

    measured = [(when, row) for when, row in samples if step_at(when) >= warmup_steps]
    if len(measured) < 2:
        raise RuntimeError('fewer than two samples after the warm-up: a longer run or a '
                           'shorter --period')
    (start_time, start), (end_time, end) = measured[0], measured[-1]
    span = step_at(end_time) - step_at(start_time)
    rows = []
    for name in start:
        growth = end[name] - start[name]
        highest = max(row[name] for _, row in measured if name in row)
        rows.append((name, start[name], end[name], growth, growth / span * 1e4, highest))
    return rows, span, end_time - start_time


def print_table(title, rows, span, seconds):
    """Print one mode's table; return whether every node stayed within the budget."""
    print(f'\n{title}: {span:,.0f} steps over {seconds:.0f} s of wall time between the first '
          'and the last sample\n')
    print('| node | RSS at start [MiB] | at end [MiB] | growth [MiB] | per 10k steps [KiB] | '
          'highest [MiB] |')
    print('|---|---|---|---|---|---|')
    for name, start, end, growth, per_10k, highest in rows:
        print(f'| {name} | {start:.1f} | {end:.1f} | {growth:+.2f} | {per_10k * 1024:+.1f} | '
              f'{highest:.1f} |')
    worst = max(rows, key=lambda row: row[3])
    within = worst[3] <= GROWTH_BUDGET
    print(f'\nlargest growth: {worst[0]} {worst[3]:+.2f} MiB ({worst[3] / GROWTH_BUDGET:.2f} '
          f'of the {GROWTH_BUDGET:g} MiB budget): {"within" if within else "OVER"}')
    return within


def main(argv=None):
    """Run the benchmark and print its tables."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--realtime-seconds', type=float, default=600.0,
                        help='realtime run measured after the warm-up [s of wall time]')
    parser.add_argument('--lockstep-steps', type=int, default=100_000,
                        help='lockstep steps measured after the warm-up')
    parser.add_argument('--warmup', type=float, default=20.0,
                        help='realtime warm-up before the first sample counts [s]')
    parser.add_argument('--warmup-steps', type=int, default=5000,
                        help='lockstep warm-up before the first sample counts [steps]')
    parser.add_argument('--period', type=float, default=5.0, help='sampling period [s]')
    args = parser.parse_args(argv)
    assert find_executable('plant'), 'install the package first (make venv)'
    load = os.getloadavg()
    print(f'{os.cpu_count()} cores, load average {load[0]:.1f} {load[1]:.1f} {load[2]:.1f} '
          'at the start')
    within = True
    with tempfile.TemporaryDirectory() as directory:
        directory = Path(directory)
        runs = (('realtime', False, args.realtime_seconds + args.warmup,
                 int(args.warmup * RATE_HZ)),
                ('lockstep', True, (args.lockstep_steps + args.warmup_steps) / RATE_HZ,
                 args.warmup_steps))
        for mode, lockstep, duration, warmup_steps in runs:
            started = time.monotonic()
            file = scenario(directory, duration, mode, SOAK_PLANT, 'soak')
            samples, plant_log = soak(file, directory / mode, lockstep, args.period)
            rows, span, seconds = growth_rows(samples, plant_log, warmup_steps)
            finished = re.search(r'scenario finished: .*', plant_log).group(0)
            within &= print_table(
                f'{mode.capitalize()}, paper scenario at {RATE_HZ:g} Hz, {duration:g} s '
                f'simulated ({time.monotonic() - started:.0f} s in all)', rows, span, seconds)
            print(f'plant: {finished}')
    load = os.getloadavg()
    print(f'\nload average {load[0]:.1f} {load[1]:.1f} {load[2]:.1f} at the end')
    return 0 if within else 1


if __name__ == '__main__':
    sys.exit(main())
