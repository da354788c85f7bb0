# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Benchmark of the batched engine (issue 14): closed-loop points of the sedan on ISO roads.

``config/sedan_iso_c.yaml`` at 10 s and 1 kHz (10001 steps), its observer, noise, delays
and lagged, limited actuators; the points cycle through ``--laws`` with a new road seed and
sensor seed each. The same run times

* ``simulate_batch`` over ``--points`` points (one call; it batches them itself);
* a loop of ``simulate()`` over the first ``--loop-points`` of those points, scaled to
  ``--points`` (said so in the table);

and checks that the looped points equal their batched runs (largest column difference
relative to the column's peak). Time per point, throughput in points and scenario-steps
per second, and the ratio loop / batch, on one process. The Dask throughput of a study is
the study runner's (``active_suspension/study``), not measured here.

Run: ``.venv/bin/python bench/bench_study.py [--points 1000] [--loop-points 20]``.

"""

import argparse
import os
import platform
import time

from active_suspension.scenario import load_scenario
from active_suspension.sim.batch import simulate_batch
from active_suspension.sim.offline import simulate
import numpy as np

SCENARIO = os.path.join(os.path.dirname(__file__), '..', 'config', 'sedan_iso_c.yaml')
LAWS = ('passive', 'skyhook', 'lqr', 'preview', 'groundhook')


def points(count, laws, duration):
    """Return the study's points: laws in turn, a road seed and a sensor seed per point."""
    return [{'suspension_plant': {'duration': duration, 'sensors.seed': 1000 + k},
             'road_profile': {'iso8608.seed': k},
             'suspension_controller': {'law': laws[k % len(laws)]}} for k in range(count)]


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
    args = parser.parse_args(argv)
    scenario = load_scenario(SCENARIO)
    study = points(args.points, tuple(args.laws.split(',')), args.duration)
    steps = int(round(args.duration * 1000.0)) + 1
    print(machine_description())
    simulate(scenario, 'active', study[0])          # warm-up: imports, filter gain cache
    start = time.perf_counter()
    batched = simulate_batch(scenario, study)
    batch_time = time.perf_counter() - start
    looped = min(args.loop_points, args.points)
    start = time.perf_counter()
    references = [simulate(scenario, 'active', point) for point in study[:looped]]
    loop_time = (time.perf_counter() - start) * args.points / looped
    worst = max(largest_difference(run, reference)
                for run, reference in zip(batched, references))
    rows = [
        (f'loop of simulate() ({looped} points, scaled to {args.points})', loop_time),
        (f'simulate_batch ({args.points} points)', batch_time),
    ]
    print(f'{args.points} closed-loop points, sedan_iso_c, {args.duration:g} s at 1 kHz, '
          f'laws {args.laws}, a road and sensor seed each; one process')
    print('| engine | wall time [s] | per point [ms] | points/s | scenario-steps/s |'
          ' loop / this |')
    print('|---|---|---|---|---|---|')
    for name, seconds in rows:
        print(f'| {name} | {seconds:.1f} | {1e3 * seconds / args.points:.1f} | '
              f'{args.points / seconds:.1f} | {args.points * steps / seconds:.3g} | '
              f'{loop_time / seconds:.1f} |')
    print(f'largest column difference batch / simulate over the looped points: {worst:.1e} '
          'of the column peak')


if __name__ == '__main__':
    main()
