# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Benchmark of the node graph (issue 5): lockstep real-time factor and realtime CPU per node.

1. Lockstep: the four processes run the paper's scenario (shortened to ``--duration``) at
   1 kHz; the real-time factor is simulated time over the plant's wall time.
2. Baseline, measured in the same run: ``bench/relay_chain.py``, a bare relay chain of the
   same four processes, hops, QoS and message types that only forwards messages.
3. Realtime: the graph on the wall clock at 1 kHz; CPU time of every node process
   (``/proc/<pid>/stat``) over the run, in percent of one core.

Each with the nodes in rclpy's ``SingleThreadedExecutor`` and in the package's
``LeanExecutor`` (``ACTIVE_SUSPENSION_EXECUTOR``), the baseline chain in the same one. The
lockstep graph and its baseline run ``--repeat`` times, in turn (graph, chain, graph, ...),
so a load that comes and goes on the machine falls on both; the table gives the median and
the range, and the share of the chain is each graph run over the chain run after it.

``python bench/bench_graph.py [--duration S] [--repeat N]`` prints the tables.

"""

import argparse
import os
from pathlib import Path
import re
import statistics
import subprocess
import sys
import tempfile
import time

from active_suspension.cli.bringup import (
    find_executable, Graph, graph_environment, node_commands)
from active_suspension.nodes.executor import EXECUTOR_VARIABLE, EXECUTORS

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / 'config' / 'paper_bump.yaml'
RELAY = Path(__file__).resolve().parent / 'relay_chain.py'
TICKS = os.sysconf('SC_CLK_TCK')


def scenario(directory, duration, clock_mode, plant=(), name='paper'):
    """
    Write the paper's scenario with another duration and clock mode; return the file.

    ``plant``: more ``key: value`` lines for the plant's section; ``name``: the file's
    name before ``_<clock_mode>.yaml``.

    """
    text = PAPER.read_text().replace('duration: 10.0', f'duration: {duration}')
    lines = [f'clock_mode: {clock_mode}', *plant, 'body_model: coupled']
    text = text.replace('body_model: coupled', '\n    '.join(lines))
    path = Path(directory) / f'{name}_{clock_mode}.yaml'
    path.write_text(text)
    return path


def cpu_seconds(pid):
    """Return the user + system CPU time of a process so far [s]."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS


def environment_with(executor):
    """Return the graph's environment with the nodes spinning in ``executor``."""
    environment = graph_environment()
    environment[EXECUTOR_VARIABLE] = executor
    return environment


def run_graph(file, log_dir, lockstep, executor='lean'):
    """Run the graph to its end; return the plant's log and the CPU time of each node."""
    log_dir.mkdir(parents=True, exist_ok=True)
    graph = Graph(node_commands(file, lockstep), environment_with(executor), log_dir)
    graph.start()
    cpu, start = {}, None
    try:
        while graph.processes['plant'].poll() is None:
            if start is None and 'graph connected' in graph.output('plant'):
                start = dict(cpu)       # start-up (imports, discovery) not counted
            for name, process in graph.processes.items():
                try:
                    cpu[name] = cpu_seconds(process.pid)
                except OSError:
                    pass
            time.sleep(0.05)
    finally:
        graph.stop()
    start = start or {}
    return graph.output('plant'), {name: cpu[name] - start.get(name, 0.0) for name in cpu}


def lockstep_factor(plant_log):
    """Return (steps, wall seconds) from the plant's 'scenario finished' line."""
    found = re.search(r'scenario finished: (\d+) steps in ([0-9.]+) s wall time', plant_log)
    return int(found.group(1)), float(found.group(2))


def relay_chain(steps, executor='lean'):
    """Run the bare relay chain; return (steps, wall seconds)."""
    environment = environment_with(executor)
    others = [subprocess.Popen([sys.executable, str(RELAY), role, '0'], env=environment,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
              for role in ('road', 'estimator', 'controller')]
    try:
        result = subprocess.run([sys.executable, str(RELAY), 'plant', str(steps)],
                                env=environment, capture_output=True, text=True, timeout=600)
    finally:
        for process in others:
            process.send_signal(2)
        for process in others:
            try:
                process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                process.kill()
    done, seconds = result.stdout.split()
    return int(done), float(seconds)


def median_range(values, form):
    """Return ``'median (min-max)'`` of ``values``, each written with ``form``."""
    return (f'{form.format(statistics.median(values))} '
            f'({form.format(min(values))}-{form.format(max(values))})')


def main(argv=None):
    """Run the benchmark and print its tables."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--duration', type=float, default=3.0, help='simulated time [s]')
    parser.add_argument('--repeat', type=int, default=5,
                        help='lockstep runs of the graph and of its baseline, per executor')
    args = parser.parse_args(argv)
    assert find_executable('plant'), 'install the package first (make venv)'
    runs, cpu = {executor: [] for executor in EXECUTORS}, {}
    with tempfile.TemporaryDirectory() as directory:
        directory = Path(directory)
        for repeat in range(args.repeat):
            for executor in EXECUTORS:
                steps, wall = lockstep_factor(run_graph(
                    scenario(directory, args.duration, 'lockstep'),
                    directory / f'ls_{executor}_{repeat}', True, executor)[0])
                relay_steps, relay_wall = relay_chain(steps, executor)
                runs[executor].append((steps / wall, relay_steps / relay_wall))
        for executor in EXECUTORS:
            realtime_log, cpu[executor] = run_graph(
                scenario(directory, args.duration, 'realtime'), directory / f'rt_{executor}',
                False, executor)
            late = re.search(r'(\d+) late', realtime_log)
            cpu[executor]['late steps'] = late.group(1) if late else '?'
    steps = int(args.duration * 1000) + 1
    print(f'\nLockstep, 1 kHz, paper scenario ({args.duration:g} s, {steps} steps), '
          f'{os.cpu_count()} cores, {args.repeat} runs each, median (range); baseline: the '
          'bare relay chain (same processes, hops, types, executor):\n')
    print('| executor | graph real-time factor | relay chain steps/s | '
          'graph of the relay chain |')
    print('|---|---|---|---|')
    rates = {}
    for executor, pairs in runs.items():
        graph = [rate / 1000 for rate, _ in pairs]
        relay = [relay_rate for _, relay_rate in pairs]
        share = [100 * rate / relay_rate for rate, relay_rate in pairs]
        rates[executor] = statistics.median(graph)
        print(f'| {executor} | {median_range(graph, "{:.2f}")} | '
              f'{median_range(relay, "{:.0f}")} | {median_range(share, "{:.0f}")} % |')
    print(f'\nlean executor against rclpy\'s: {rates["lean"] / rates["rclpy"]:.2f}x '
          'the median lockstep rate')
    print(f'\nRealtime, 1 kHz for {args.duration:g} s: CPU per node [% of one core], and '
          'late steps (caught up):\n')
    print('| node | ' + ' | '.join(EXECUTORS) + ' |')
    print('|---|' + '---|' * len(EXECUTORS))
    for name in cpu[EXECUTORS[0]]:
        if name == 'late steps':
            continue
        print(f'| {name} | ' + ' | '.join(
            f'{100 * cpu[e].get(name, 0.0) / args.duration:.0f}' for e in EXECUTORS) + ' |')
    print('| all four | ' + ' | '.join(
        f'{100 * sum(v for k, v in cpu[e].items() if k != "late steps") / args.duration:.0f}'
        for e in EXECUTORS) + ' |')
    print('| late steps | ' + ' | '.join(str(cpu[e]['late steps']) for e in EXECUTORS) + ' |')
    return 0


if __name__ == '__main__':
    sys.exit(main())
