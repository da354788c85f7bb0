# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Benchmark of the batched engine (issue 14): closed-loop points of the sedan on ISO roads.

``config/sedan_iso_c.yaml`` at 10 s and 1 kHz (10001 steps), its observer, noise, delays
and lagged, limited actuators; the points cycle through ``--laws`` with a new road seed and
sensor seed each. The same run times

* ``simulate_batch`` over ``--points`` points in one call (it batches them itself), the
  runs keeping their summaries (the study's table) and only the looped points their
  columns (``keep_columns``, for the check below), as a study without time series; with
  ``--keep-runs``, every run its columns (4.5 MB a point in memory); once for each of
  ``--paths``: the batch's closed loop compiled (numba, ``sim/batch_kernel.py``; its
  compilation or cache load done before, by a short batch, and timed on its own line) and
  in numpy (``ACTIVE_SUSPENSION_COMPILED=off``), each checked to have run that loop, after
  a batch of the largest size has made the thread's workspace (timed on its own line);
  ``--rounds N``: the paths timed in turn N times, the table's rows their means;
* a loop of ``simulate()`` over the first ``--loop-points`` of those points, scaled to
  ``--points`` (said so in the table), shared out over the rounds (each round's share
  timed after its batches: the loop and the batch measured on the machine of the same
  minutes);

and checks that the looped points equal their batched runs of each path (largest column
difference relative to the column's peak). Wall and CPU time; per point, throughput in points and
scenario-steps per second, and the ratio loop / batch of CPU time (``process_time``: on a
machine shared with other work, wall time counts theirs too), on one process. With
``--dask-points N``, also N such points as a study on a local Dask cluster (the study runner,
``active_suspension/study/runner.py``: ``run_points`` with ``--workers`` single-threaded
workers and batches of the runner's size or ``--dask-batch`` points, summaries written to
a temporary study directory), its wall time from the cluster's start to the last batch
written.

Run: ``.venv/bin/python bench/bench_study.py [--points 1000] [--loop-points 20]
[--keep-runs] [--paths compiled,numpy] [--rounds 1] [--dask-points 10000]``.

"""

import argparse
import os
import platform
import time

# One thread, as simulate() runs and as the study's Dask workers run (distributed sets
# these in its workers): the engines compared per core, and threaded BLAS kept from
# spinning against other work on this 2-core machine.
for _name in ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS'):
    os.environ.setdefault(_name, '1')

from active_suspension.scenario import load_scenario  # noqa: E402 (after the thread settings)
from active_suspension.sim import batch_kernel  # noqa: E402 (after the thread settings)
from active_suspension.sim.batch import (BATCH_POINTS, loop_paths,  # noqa: E402 (the same)
                                         simulate_batch)
from active_suspension.sim.offline import simulate  # noqa: E402 (after the thread settings)
import numpy as np  # noqa: E402 (after the thread settings)

SCENARIO = os.path.join(os.path.dirname(__file__), '..', 'config', 'sedan_iso_c.yaml')
LAWS = ('passive', 'skyhook', 'lqr', 'preview', 'groundhook')


def points(count, laws, duration):
    """Return the study's points: laws in turn, a road seed and a sensor seed per point."""
    return [{'suspension_plant': {'duration': duration, 'sensors.seed': 1000 + k},
             'road_profile': {'iso8608.seed': k},
             'suspension_controller': {'law': laws[k % len(laws)]}} for k in range(count)]


def dask_study(scenario, count, laws, duration, workers, batch_size):
    """Run ``count`` points as a study on a local Dask cluster; return seconds, batches."""
    import tempfile

    from active_suspension.study.results import StudyStore
    from active_suspension.study.runner import run_points
    from active_suspension.study.spec import build_points
    values = [{'suspension_plant.duration': duration,
               'suspension_plant.sensors.seed': 1000 + k, 'road_profile.iso8608.seed': k,
               'suspension_controller.law': laws[k % len(laws)]} for k in range(count)]
    study = build_points(scenario, values)
    with tempfile.TemporaryDirectory() as directory:
        store = StudyStore(directory)
        store.prepare({'bench': 'bench_study', 'points': count})
        start = time.perf_counter()
        batches = run_points(scenario, study, store, workers=workers, batch_size=batch_size,
                             log=lambda line: None)
        seconds = time.perf_counter() - start
        assert len(store.done()) == count
    return seconds, batches


def timed(run):
    """Return ``run()``, its wall time and its CPU time (this process) [s]."""
    wall, cpu = time.perf_counter(), time.process_time()
    result = run()
    return result, time.perf_counter() - wall, time.process_time() - cpu


def machine_description():
    """One line naming the machine and the libraries."""
    model = '?'
    try:
        with open('/proc/cpuinfo') as stream:
            model = next(line.split(':', 1)[1].strip() for line in stream
                         if line.startswith('model name'))
    except (OSError, StopIteration):
        pass
    return (f'Python {platform.python_version()}, numpy {np.__version__}, '
            f'{os.cpu_count()} CPUs ({model}), {platform.system()} {platform.release()}')


def largest_difference(run, reference):
    """Largest column difference relative to the column's peak."""
    worst = 0.0
    for name, expected in reference.columns.items():
        scale = float(np.max(np.abs(expected), initial=0.0))
        if scale:
            worst = max(worst, float(np.max(np.abs(run.columns[name] - expected))) / scale)
    return worst


def main(argv=None):
    """Time the batch and the loop; print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--points', type=int, default=1000)
    parser.add_argument('--loop-points', type=int, default=20)
    parser.add_argument('--duration', type=float, default=10.0)
    parser.add_argument('--laws', default=','.join(LAWS))
    parser.add_argument('--keep-runs', action='store_true',
                        help='every batched run keeps its columns')
    parser.add_argument('--paths', default='compiled,numpy',
                        help="the batch's closed loops timed: compiled, numpy or both")
    parser.add_argument('--rounds', type=int, default=1,
                        help='times each path is timed, in turn (the table: their means)')
    parser.add_argument('--dask-points', type=int, default=0)
    parser.add_argument('--workers', type=int, default=2)
    parser.add_argument('--dask-batch', type=int, default=0,
                        help="points per batch (default 0: the study runner's size)")
    args = parser.parse_args(argv)
    scenario = load_scenario(SCENARIO)
    study = points(args.points, tuple(args.laws.split(',')), args.duration)
    steps = int(round(args.duration * 1000.0)) + 1
    print(machine_description())
    simulate(scenario, 'active', study[0])          # warm-up: imports, filter gain cache
    looped = min(args.loop_points, args.points)
    keep = True if args.keep_runs else range(looped)
    how = 'every run its columns' if args.keep_runs else 'summaries, the looped columns'
    paths = args.paths.split(',')
    batches = {}
    if 'compiled' in paths:         # the kernel's compilation (or cache load), on its own
        os.environ[batch_kernel.SWITCH] = 'on'
        _, warm_wall, warm_cpu = timed(lambda: simulate_batch(scenario, points(
            1, ('skyhook',), 0.01), keep_columns=False))
        print(f'compiled kernel ready (compiled or loaded from its cache, cached='
              f'{batch_kernel.cached()}): {warm_wall:.2f} s wall, {warm_cpu:.2f} s CPU')
    # the thread's workspace (the closed loop's histories) made before either path is
    # timed, by a batch of the largest size: the first path timed would otherwise pay its
    # new pages and the second not
    _, warm_wall, warm_cpu = timed(lambda: simulate_batch(scenario, study[:BATCH_POINTS],
                                                          keep_columns=False))
    print(f'workspace made by a batch of {min(BATCH_POINTS, len(study))} points: '
          f'{warm_wall:.1f} s wall, {warm_cpu:.1f} s CPU')
    rounds = {path: [] for path in paths}
    references, loop_times = [], []
    # the looped points shared out over the rounds: each round times the batch and then its
    # share of the loop, so both see the machine of that round
    shares = np.array_split(np.arange(looped), args.rounds)
    for share in shares:        # the paths in turn, round after round
        for path in paths:
            os.environ[batch_kernel.SWITCH] = 'on' if path == 'compiled' else 'off'
            batches[path] = timed(lambda: simulate_batch(scenario, study, keep_columns=keep))
            taken = {taken for taken, _ in loop_paths()}
            assert taken == {path}, f'asked for the {path} loop, ran {taken}'
            rounds[path].append(batches[path][1:])
        found, wall, cpu = timed(
            lambda: [simulate(scenario, 'active', study[k]) for k in share])
        references += found
        loop_times.append((wall, cpu, len(share)))
    for path, times in rounds.items():      # the table's row: the rounds' means
        batches[path] = (batches[path][0],) + tuple(float(np.mean(t)) for t in zip(*times))
    loop_wall, loop_cpu = (sum(t[0] for t in loop_times), sum(t[1] for t in loop_times))
    scale = args.points / looped
    rows = [
        (f'loop of simulate() ({looped} points, scaled to {args.points})',
         loop_wall * scale, loop_cpu * scale, args.points),
    ]
    worst = {}
    for path, (batched, batch_wall, batch_cpu) in batches.items():
        worst[path] = max(largest_difference(run, reference)
                          for run, reference in zip(batched, references))
        rows.append((f'simulate_batch, {path} loop ({args.points} points, {how})',
                     batch_wall, batch_cpu, args.points))
    if args.dask_points:
        seconds, batches = dask_study(scenario, args.dask_points, tuple(args.laws.split(',')),
                                      args.duration, args.workers, args.dask_batch or None)
        size = args.dask_batch or "the runner's size"
        rows.append((f'study on a local Dask cluster ({args.dask_points} points, '
                     f'{args.workers} workers, {batches} batches of {size}, '
                     'from the cluster start; wall time)', seconds, None, args.dask_points))
    print(f'{args.points} closed-loop points, sedan_iso_c, {args.duration:g} s at 1 kHz, '
          f'laws {args.laws}, a road and sensor seed each; one process, '
          f'OPENBLAS_NUM_THREADS={os.environ["OPENBLAS_NUM_THREADS"]}; per point, '
          'throughput and ratio of CPU time (process_time), the Dask row of wall time')
    print('| engine | wall time [s] | CPU time [s] | per point [ms] | points/s |'
          ' scenario-steps/s | loop / this |')
    print('|---|---|---|---|---|---|---|')
    loop_per_point = loop_cpu * scale / args.points
    for name, wall, cpu, count in rows:
        seconds = wall if cpu is None else cpu
        print(f'| {name} | {wall:.1f} | {"-" if cpu is None else f"{cpu:.1f}"} | '
              f'{1e3 * seconds / count:.1f} | {count / seconds:.1f} | '
              f'{count * steps / seconds:.3g} | {loop_per_point * count / seconds:.1f} |')
    for path, times in rounds.items():
        per_point = ', '.join(f'{1e3 * cpu / args.points:.1f}' for _, cpu in times)
        print(f'{path} loop, CPU time a point in each round [ms]: {per_point}')
    print('loop of simulate(), CPU time a point in each round [ms]: ' + ', '.join(
        f'{1e3 * cpu / count:.1f}' for _, cpu, count in loop_times if count))
    for path, difference in worst.items():
        print(f'largest column difference batch ({path} loop) / simulate over the looped '
              f'points: {difference:.1e} of the column peak')


if __name__ == '__main__':
    main()
