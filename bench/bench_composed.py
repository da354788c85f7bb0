# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Benchmark of the graph's CPU per lockstep step (issue 16): composed, separate, baseline.

The paper's scenario in lockstep at 1 kHz (shortened to ``--duration``), three ways, in turn
(a load that comes and goes on the machine falls on all three):

* ``baseline``: the four node processes of the commit ``--baseline`` (default: the main
  commit the issue was measured against), checked out into a temporary git worktree and run
  from it (``python -P -c 'from active_suspension.nodes.X import main'`` with that tree
  first on ``PYTHONPATH``);
* ``separate``: the four node processes of this tree (``suspension bringup``'s commands);
* ``composed``: the four nodes of this tree in one process (``composed``, ``bringup
  --composed``).

CPU: the user + system time of every process of the graph (``/proc/<pid>/stat``) from the
plant's "graph connected" line to its "scenario finished" line (start-up, imports and
discovery not counted), over the steps of the run: milliseconds of CPU per step. The
real-time factor is the plant's own (simulated time over its wall time). Medians and ranges
over ``--repeat`` rounds.

``python bench/bench_composed.py [--duration S] [--repeat N] [--baseline REV]`` prints the
table.

"""

import argparse
import os
from pathlib import Path
import statistics
import subprocess
import sys
import tempfile
import time

from active_suspension.cli.bringup import find_executable, Graph, node_commands
from bench_graph import cpu_seconds, environment_with, lockstep_factor, median_range, scenario

ROOT = Path(__file__).resolve().parents[1]
#: main when issue 16 was measured (stop 21): separate processes, no composed executable.
BASELINE = 'dccd1f2'
#: The module of each node executable (the baseline has no console scripts of its own).
MODULES = {'road_profile': 'road_profile', 'plant': 'plant', 'estimator': 'estimator',
           'controller': 'controller'}


def baseline_commands(commands, tree):
    """Return ``commands`` with each executable run from the module of ``tree``."""
    result = {}
    for name, command in commands.items():
        code = (f'import sys; from active_suspension.nodes.{MODULES[name]} import main; '
                'sys.exit(main())')
        result[name] = [sys.executable, '-P', '-c', code] + command[1:]
    return result


def run(commands, environment, log_dir):
    """Run a lockstep graph to its end; return (steps, plant wall [s], CPU of all [s])."""
    log_dir.mkdir(parents=True, exist_ok=True)
    graph = Graph(commands, environment, log_dir)
    graph.start()
    cpu, start = {}, None
    try:
        while graph.processes[graph.plant].poll() is None:
            connected = 'graph connected' in graph.output(graph.plant)
            for name, process in graph.processes.items():
                try:
                    cpu[name] = cpu_seconds(process.pid)
                except OSError:
                    pass
            if start is None and connected:
                start = dict(cpu)
            if 'scenario finished' in graph.output(graph.plant):
                break
            time.sleep(0.02)
    finally:
        graph.stop()
    steps, wall = lockstep_factor(graph.output(graph.plant))
    start = start or {}
    return steps, wall, sum(cpu[name] - start.get(name, 0.0) for name in cpu)


def main(argv=None):
    """Run the benchmark and print its table."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--duration', type=float, default=3.0, help='simulated time [s]')
    parser.add_argument('--repeat', type=int, default=3, help='rounds of the three graphs')
    parser.add_argument('--baseline', default=BASELINE, help='git revision of the baseline')
    args = parser.parse_args(argv)
    assert find_executable('plant') and find_executable('composed'), \
        'install the package first (make venv)'
    results = {kind: [] for kind in ('baseline', 'separate', 'composed')}
    with tempfile.TemporaryDirectory() as directory:
        directory = Path(directory)
        tree = directory / 'baseline'
        subprocess.run(['git', 'worktree', 'add', '--detach', '--quiet', str(tree),
                        args.baseline], cwd=ROOT, check=True)
        try:
            file = scenario(directory, args.duration, 'lockstep')
            separate = node_commands(file, True)
            kinds = {'baseline': (baseline_commands(separate, tree), tree),
                     'separate': (separate, None),
                     'composed': (node_commands(file, True, composed=True), None)}
            for repeat in range(args.repeat):
                for kind, (commands, path) in kinds.items():
                    environment = environment_with('lean')
                    if path is not None:
                        environment['PYTHONPATH'] = os.pathsep.join(
                            [str(path)] + [p for p in [environment.get('PYTHONPATH')] if p])
                    steps, wall, cpu = run(commands, environment,
                                           directory / f'{kind}_{repeat}')
                    results[kind].append((steps / wall / 1000.0, 1000.0 * cpu / steps))
                    print(f'{kind} {repeat}: real-time factor {steps / wall / 1000.0:.2f}, '
                          f'{1000.0 * cpu / steps:.3f} ms CPU per step', file=sys.stderr)
        finally:
            subprocess.run(['git', 'worktree', 'remove', '--force', str(tree)], cwd=ROOT,
                           check=False)
    steps = int(args.duration * 1000) + 1
    print(f'\nLockstep, 1 kHz, paper scenario active ({args.duration:g} s, {steps} steps), '
          f'{os.cpu_count()} cores, {args.repeat} rounds, median (range); CPU of every '
          'process of the graph per step, start-up not counted:\n')
    print('| graph | CPU per step [ms] | of the baseline | real-time factor |')
    print('|---|---|---|---|')
    base = statistics.median(cpu for _, cpu in results['baseline'])
    for kind, values in results.items():
        cpu = [c for _, c in values]
        factor = [f for f, _ in values]
        print(f'| {kind} | {median_range(cpu, "{:.3f}")} | '
              f'{statistics.median(cpu) / base:.2f} | {median_range(factor, "{:.2f}")} |')
    return 0


if __name__ == '__main__':
    sys.exit(main())
