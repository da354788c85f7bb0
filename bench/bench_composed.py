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
  --composed``), messages between them handed over in the process;
* with ``--dds-composed`` also ``composed-dds``: the same process with every message through
  DDS (``ACTIVE_SUSPENSION_INTRA_PROCESS=off``), what intra-process delivery saves;
* with ``--realtime``, ``floor``: the machine's own floor, no ROS at all: one thread of one
  process at the same policy stepping at 1 kHz on the wall clock as the plant does (a step's
  deadline a period after the last's, late if it starts more than a period after it, late
  steps run at once), each step spinning the CPU a step of the round's composed graph (or
  ``--floor-work`` ms). Its late steps are what the machine and its scheduler alone cost a
  loop of that weight: a graph can come near them, not below; ``floor-separate``: the
  same with the round's separate graph's CPU a step, spun by two such processes at once
  (half each), as the separate processes share out a step.

CPU: the user + system time of every process of the graph (``/proc/<pid>/stat``) from the
plant's "graph connected" line to its "scenario finished" line (start-up, imports and
discovery not counted), over the steps of the run: milliseconds of CPU per step. The
real-time factor is the plant's own (simulated time over its wall time). Medians and ranges
over ``--repeat`` rounds. Host steal: the time the virtual machine's host ran other work on
this machine's CPUs during the round (``/proc/stat``, all CPUs), which no policy in the guest
can win back.

``--realtime``: the same graphs on the wall clock (the plant's ``clock_mode realtime``,
``command_timeout`` 0.2 s), with the plant's counts: steps started more than a period late,
steps without a fresh command, the largest lag behind the wall clock. ``--busy``: a process
keeps one core busy (``while True: pass``) during every run.

``--realtime-priority N``: this tree's graphs with the realtime scheduling policy
(SCHED_FIFO at priority N, as ``bringup --realtime-priority`` runs them); the busy process
and the baseline keep the normal policy. The baseline cannot run so: in realtime its
estimator and controller poll without sleeping, and at the realtime policy two pollers
took both cores from the plant for good (the normal policy's time slices let it step).

``python bench/bench_composed.py [--duration S] [--repeat N] [--baseline REV] [--realtime]
[--busy] [--realtime-priority N] [--dds-composed] [--graphs KIND...] [--floor-work MS]``
prints the table.

"""

import argparse
import ctypes
import os
from pathlib import Path
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import time

from active_suspension.cli.bringup import find_executable, Graph, node_commands
from active_suspension.contract import REALTIME_PRIORITY_VARIABLE
from active_suspension.nodes.composed import INTRA_PROCESS_VARIABLE
from bench_graph import (cpu_seconds, environment_with, lockstep_factor, median_range,
                         scenario, TICKS)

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


def end_with_parent():
    """Have the kernel kill this (child) process when its parent ends (Linux; else nothing)."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)   # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def steal_seconds():
    """Return the time the host has run other work on this machine's CPUs [s], or 0.0."""
    try:
        with open('/proc/stat') as stat:
            fields = stat.readline().split()
        return int(fields[8]) / TICKS if fields[0] == 'cpu' and len(fields) > 8 else 0.0
    except OSError:
        return 0.0


def floor_run(work, duration, priority):
    """
    Step a loop at 1 kHz as the realtime plant does; return (steps, late steps, lag [s]).

    ``work`` [s] of CPU spun each step; ``priority``: ``SCHED_FIFO`` at it (None: the
    normal policy). Each step's deadline is a period after the last's; a step that starts
    more than a period after its deadline is late, and late steps follow at once.

    """
    if priority:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    period = 1e-3
    steps = int(round(duration / period)) + 1
    late, lag = 0, 0.0
    start = time.monotonic() + period
    for step in range(steps):
        deadline = start + step * period
        now = time.monotonic()
        if now < deadline:
            time.sleep(deadline - now)
            now = time.monotonic()
        if now - deadline > period:
            late += 1
        lag = max(lag, now - deadline)
        end = now + work
        while time.monotonic() < end:
            pass
    return steps, late, lag


def run_floor(work, duration, priority, timeout, processes=1):
    """
    Run :func:`floor_run` in ``processes`` processes at once, ``work / processes`` each.

    Return what :func:`run` returns: the steps, the wall time and late steps of the
    process with the most late steps, the CPU of all, the host steal.

    """
    code = ('import sys; sys.path.insert(0, sys.argv[1]); from bench_composed import floor_run; '
            'import time; t = time.monotonic(); c = time.process_time(); '
            'steps, late, lag = floor_run(*map(float, sys.argv[2:4]), int(sys.argv[4]) or None); '
            'print(steps, late, lag, time.monotonic() - t, time.process_time() - c)')
    steal = steal_seconds()
    children = [subprocess.Popen([sys.executable, '-c', code, str(Path(__file__).parent),
                                  str(work / processes), str(duration), str(priority or 0)],
                                 stdout=subprocess.PIPE, text=True)
                for _ in range(processes)]
    outputs = [child.communicate(timeout=timeout)[0].split() for child in children]
    assert all(child.returncode == 0 for child in children), 'a floor process failed'
    steps, late, lag, wall, _ = max(outputs, key=lambda output: int(output[1]))
    cpu = sum(float(output[4]) for output in outputs)
    log = (f'0 without a command, {late} late, 0 resends, largest lag {1e3 * float(lag):.1f} ms, '
           'the first command at step -')
    return int(steps), float(wall), cpu, log, steal_seconds() - steal


def run(commands, environment, log_dir, timeout):
    """
    Run a graph to its end (within ``timeout`` [s]).

    Return (steps, the plant's wall time [s], CPU [s], the plant's log, host steal [s]).

    """
    log_dir.mkdir(parents=True, exist_ok=True)
    graph = Graph(commands, environment, log_dir)
    graph.start()
    cpu, start, steal = {}, None, 0.0
    deadline = time.monotonic() + timeout
    try:
        while graph.processes[graph.plant].poll() is None:
            if time.monotonic() > deadline:
                raise RuntimeError(f'{log_dir.name}: not finished within {timeout:g} s '
                                   f'(logs: {log_dir})')
            connected = 'graph connected' in graph.output(graph.plant)
            for name, process in graph.processes.items():
                try:
                    cpu[name] = cpu_seconds(process.pid)
                except OSError:
                    pass
            if start is None and connected:
                start, steal = dict(cpu), steal_seconds()
            if 'scenario finished' in graph.output(graph.plant):
                steal = steal_seconds() - steal
                break
            time.sleep(0.02)
    finally:
        graph.stop()
    plant_log = graph.output(graph.plant)
    steps, wall = lockstep_factor(plant_log)
    start = start or {}
    return steps, wall, sum(cpu[name] - start.get(name, 0.0) for name in cpu), plant_log, steal


def realtime_counts(plant_log):
    """
    Return the counts of a realtime run's summary line.

    ``(steps without a command, late steps, largest lag [ms], the step of the first
    command, steps without a command for longer than command_timeout)``; the last two are
    None for a plant that does not say them (the baseline's).

    """
    found = re.search(r'(\d+) without a command, (\d+) late, \d+ resends, largest lag '
                      r'([0-9.]+) ms(?:, the first command at step (\w+), (\d+) steps '
                      r'without a command for longer than command_timeout)?', plant_log)
    first = found.group(4)
    return (int(found.group(1)), int(found.group(2)), float(found.group(3)),
            int(first) if first and first.isdigit() else None,
            int(found.group(5)) if found.group(5) else None)


def main(argv=None):
    """Run the benchmark and print its table."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--duration', type=float, default=3.0, help='simulated time [s]')
    parser.add_argument('--repeat', type=int, default=3, help='rounds of the three graphs')
    parser.add_argument('--baseline', default=BASELINE, help='git revision of the baseline')
    parser.add_argument('--realtime', action='store_true', help='on the wall clock')
    parser.add_argument('--busy', action='store_true',
                        help='another process keeps one core busy during the runs')
    parser.add_argument('--realtime-priority', type=int, default=None, metavar='N',
                        help="run this tree's graphs with SCHED_FIFO priority N "
                             f'({REALTIME_PRIORITY_VARIABLE}, as bringup '
                             '--realtime-priority; the baseline as it was)')
    parser.add_argument('--graphs', nargs='+', default=None, metavar='KIND',
                        help='run only these graphs (baseline, separate, composed, '
                             'composed-dds, floor, floor-separate)')
    parser.add_argument('--floor-work', type=float, default=0.85, metavar='MS',
                        help="the floors' CPU a step [ms] when no composed (separate) graph "
                             'ran before them in the round (default 0.85)')
    parser.add_argument('--dds-composed', action='store_true',
                        help='also the composed process with every message through DDS')
    args = parser.parse_args(argv)
    # SIGTERM (a timeout around the bench) as an exit, so the graphs' processes are stopped
    signal.signal(signal.SIGTERM, lambda number, frame: sys.exit(128 + number))
    assert find_executable('plant') and find_executable('composed'), \
        'install the package first (make venv)'
    mode = 'realtime' if args.realtime else 'lockstep'
    plant = ('command_timeout: 0.2', 'realtime_max_lag: 30.0') if args.realtime else ()
    names = ('baseline', 'separate', 'composed') + (('composed-dds',) if args.dds_composed
                                                    else ()) \
        + (('floor', 'floor-separate') if args.realtime else ())
    if args.graphs:
        unknown = set(args.graphs) - set(names)
        assert not unknown, f'--graphs: not among {", ".join(names)}: {", ".join(unknown)}'
        names = tuple(name for name in names if name in args.graphs)
    results = {kind: [] for kind in names}
    # the busy process ends with the bench, however the bench ends (PR_SET_PDEATHSIG)
    busy = subprocess.Popen([sys.executable, '-c', 'while True: pass'],
                            preexec_fn=end_with_parent) if args.busy else None
    with tempfile.TemporaryDirectory() as directory:
        directory = Path(directory)
        tree = directory / 'baseline'
        subprocess.run(['git', 'worktree', 'add', '--detach', '--quiet', str(tree),
                        args.baseline], cwd=ROOT, check=True)
        try:
            file = scenario(directory, args.duration, mode, plant)
            lockstep = not args.realtime
            separate = node_commands(file, lockstep)
            composed = node_commands(file, lockstep, composed=True)
            kinds = {'baseline': (baseline_commands(separate, tree), tree),
                     'separate': (separate, None),
                     'composed': (composed, None), 'composed-dds': (composed, None),
                     'floor': (None, None), 'floor-separate': (None, None)}
            for repeat in range(args.repeat):
                for kind in names:
                    commands, path = kinds[kind]
                    environment = environment_with('lean')
                    if args.realtime_priority and path is None:
                        environment[REALTIME_PRIORITY_VARIABLE] = str(args.realtime_priority)
                    environment[INTRA_PROCESS_VARIABLE] = 'off' if kind == 'composed-dds' \
                        else 'on'
                    if path is not None:
                        environment['PYTHONPATH'] = os.pathsep.join(
                            [str(path)] + [p for p in [environment.get('PYTHONPATH')] if p])
                    if kind.startswith('floor'):
                        graph = 'separate' if kind == 'floor-separate' else 'composed'
                        graph_cpu = [run['cpu'] for run in results.get(graph, ())]
                        work = graph_cpu[-1] if graph_cpu else args.floor_work
                        steps, wall, cpu, plant_log, steal = run_floor(
                            work * 1e-3, args.duration, args.realtime_priority,
                            60.0 + 10.0 * args.duration, 2 if graph == 'separate' else 1)
                    else:
                        steps, wall, cpu, plant_log, steal = run(
                            commands, environment, directory / f'{kind}_{repeat}',
                            60.0 + 10.0 * args.duration)
                    result = {'factor': steps / wall / 1000.0, 'cpu': 1000.0 * cpu / steps,
                              'steal': 1000.0 * steal}
                    extra = ''
                    if args.realtime:
                        stale, late, lag, first, timeouts = realtime_counts(plant_log)
                        result.update(late=100.0 * late / steps, stale=100.0 * stale / steps,
                                      lag=lag, first=first, timeouts=timeouts)
                        extra = (f', {late} late, {stale} without a command, largest lag '
                                 f'{lag:.1f} ms, the first command at step {first}, '
                                 f'{timeouts} without one for longer than command_timeout, '
                                 f'host steal {1000.0 * steal:.0f} ms')
                        at = re.search(r'the largest lag at step (\d+)', plant_log)
                        extra += f', the largest lag at step {at.group(1)}' if at else ''
                    results[kind].append(result)
                    print(f'{kind} {repeat}: real-time factor {steps / wall / 1000.0:.2f}, '
                          f'{1000.0 * cpu / steps:.3f} ms CPU per step{extra}',
                          file=sys.stderr)
        finally:
            subprocess.run(['git', 'worktree', 'remove', '--force', str(tree)], cwd=ROOT,
                           check=False)
            if busy is not None:
                busy.kill()
    steps = int(args.duration * 1000) + 1
    print(f'\n{mode.capitalize()}, 1 kHz, paper scenario active ({args.duration:g} s, '
          f'{steps} steps), {os.cpu_count()} cores'
          + (', one kept busy by another process' if args.busy else '')
          + f', {args.repeat} rounds, median (range); CPU of every process of the graph per '
          'step, start-up not counted:\n')
    if args.realtime:
        print('| graph | CPU per step [ms] | of the baseline | late steps [%] | steps '
              'without a command [%] | largest lag [ms] | the first command at step | '
              'steps without a command for longer than command_timeout | host steal [ms] |')
        print('|---|---|---|---|---|---|---|---|---|')
    else:
        print('| graph | CPU per step [ms] | of the baseline | real-time factor |')
        print('|---|---|---|---|')
    base = statistics.median(result['cpu'] for result in results['baseline']) \
        if results.get('baseline') else None
    columns = (('late', '{:.1f}'), ('stale', '{:.1f}'), ('lag', '{:.0f}'), ('first', '{:.0f}'),
               ('timeouts', '{:.0f}'), ('steal', '{:.0f}')) if args.realtime \
        else (('factor', '{:.2f}'),)
    for kind, runs in results.items():
        cpu = [run['cpu'] for run in runs]
        cells = []
        for key, form in columns:
            values = [run[key] for run in runs if run[key] is not None]
            cells.append(median_range(values, form) if values else '-')
        share = '-' if base is None else f'{statistics.median(cpu) / base:.2f}'
        print(f'| {kind} | {median_range(cpu, "{:.3f}")} | {share} | ' + ' | '.join(cells) + ' |')
    return 0


if __name__ == '__main__':
    sys.exit(main())
