# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Benchmark of the offline engine on the paper's passive scenario (issue 2).

The scenario of ``config/paper_bump.yaml``: 10 s of simulated time at 1 kHz, 10001 samples.
One exact zero-order-hold discretisation ``(Ad, B0, C, D, dt)`` of the plant is simulated by

* the package's engine, ``DiscreteStateSpace.simulate(u).y`` (blocked exact recurrence);
* the whole ``simulate(scenario)``, end to end (reading the file, sampling the road,
  compiling and discretising the network, energy and work columns);
* the plain Python loop ``x = Ad @ x + B0 @ u[k]`` a user would write;
* ``scipy.signal.dlsim((Ad, B0, C, D, dt), u)``;
* ``control.forced_response(sys, T=t, U=u.T)`` with ``sys = control.ss(Ad, B0, C, D, dt)``
  built once, outside the timing.

Each method is timed with ``time.perf_counter`` in this process, as the best of ``repeats``
calls after a warm-up call, with the garbage collector off during a call (as :mod:`timeit`
does). The answers are compared with the engine's: the largest absolute difference in
``z_front`` and, over all outputs, the largest difference relative to that output's peak.
A second table times the engine's ``block`` parameter. A third the road between samples
(issue 13): for roads with and without edges inside the steps, the exact road of a run
(``plant_road``: breakpoints, the cubic hold, split steps) against the road held from its
samples, as the engine took it before (``road_under_axles`` and the held forcing), with how
far the held road is from the exact one.

Run: ``.venv/bin/python bench/bench_offline.py [--repeats N]`` (or ``make bench``).

"""

import argparse
import functools
import gc
import inspect
import os
from pathlib import Path
import platform
import resource
import sys
import time

from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.model.plant import PlantConfig, VehiclePlant
from active_suspension.model.road_input import sampled_road_input
from active_suspension.network.model import DiscreteStateSpace
from active_suspension.road import ROAD_PROFILE_PARAMS
from active_suspension.scenario import load_scenario
from active_suspension.sim.offline import (check_consistency, COLUMNS, plant_road,
                                           road_under_axles, simulate)
import control
import numpy as np
import scipy
import scipy.signal

SCENARIO_FILE = Path(__file__).resolve().parents[1] / 'config' / 'paper_bump.yaml'
#: Largest accepted difference from the engine, relative to each output's peak.
RELATIVE_TOLERANCE = 1e-10
#: The engine's default block size, read from its signature so the table stays true.
DEFAULT_BLOCK = inspect.signature(DiscreteStateSpace.simulate).parameters['block'].default
BLOCK_SIZES = (8, 16, 32, 64, 128, 256)


class PaperProblem:
    """
    The passive paper scenario as ``simulate`` builds it: scenario, plant, ``t`` and ``u``.

    Attributes
    ----------
    scenario : Scenario
    plant : VehiclePlant
    discrete : DiscreteStateSpace
        The plant's exact zero-order-hold model (``Ad, B0, C, D, dt``).
    t : ndarray, shape (T,)
        Sample times [s].
    road_inputs : ndarray, shape (T, m)
        The model's inputs: road forces ``F = K z_road`` and zero actuator forces.

    """

    def __init__(self, path=SCENARIO_FILE):
        self.scenario = load_scenario(path)
        road_params = self.scenario.params(ROAD_PROFILE_PARAMS)
        plant_params = self.scenario.params(PLANT_PARAMS)
        check_consistency(self.scenario, road_params, plant_params)
        self.plant = VehiclePlant(PlantConfig.from_params(plant_params))
        self.discrete = self.plant.discrete
        self.t, height, rate = road_under_axles(road_params, plant_params['duration'],
                                                self.plant.dt)
        self.road_inputs = self.plant.inputs(height, rate, np.zeros_like(height))


# -- the methods: each returns the outputs y, shape (T, p) -----------------------------------

def engine_outputs(discrete, road_inputs, block=DEFAULT_BLOCK):
    """Simulate with the package's blocked exact recurrence."""
    return discrete.simulate(road_inputs, block=block).y


def python_loop_outputs(discrete, road_inputs):
    """Simulate with the plain per-sample loop ``x[k+1] = Ad x[k] + B0 u[k]``."""
    Ad, B0 = discrete.Ad, discrete.B0
    states = np.empty((road_inputs.shape[0], Ad.shape[0]))
    state = np.zeros(Ad.shape[0])
    for k, u_k in enumerate(road_inputs):
        states[k] = state
        state = Ad @ state + B0 @ u_k
    return states @ discrete.C.T + road_inputs @ discrete.D.T


def dlsim_outputs(discrete, road_inputs):
    """Simulate with ``scipy.signal.dlsim``."""
    system = (discrete.Ad, discrete.B0, discrete.C, discrete.D, discrete.dt)
    _, outputs, _ = scipy.signal.dlsim(system, road_inputs)
    return outputs


def forced_response_outputs(system, t, road_inputs):
    """Simulate with python-control's ``forced_response`` of a discrete ``system``."""
    return control.forced_response(system, T=t, U=road_inputs.T).outputs.T


def end_to_end_outputs(scenario, output_names):
    """Run ``simulate(scenario)`` and return its columns that are outputs of the model."""
    columns = simulate(scenario).columns
    return np.column_stack([columns[name] for name in output_names])


# -- measuring ---------------------------------------------------------------------------------

def best_times(runs, repeats):
    """
    Best wall time [s] of each of ``runs`` over ``repeats`` interleaved rounds.

    Every run is called once to warm up, then once per round, all runs in turn, with the
    garbage collector off during a call (as :mod:`timeit` does). Interleaving gives every run
    the same state of the machine and of the memory allocator, whatever ran before.

    Parameters
    ----------
    runs : dict of str -> callable
        The calls to time, by label; each returns its answer.
    repeats : int
        Number of timed rounds.

    Returns
    -------
    seconds : dict of str -> float
    results : dict of str -> object
        Each run's return value from its warm-up call.
    faults : dict of str -> int
        Minor page faults of each run's last call (memory the allocator had to map anew).

    """
    results = {name: run() for name, run in runs.items()}
    seconds = dict.fromkeys(runs, np.inf)
    faults = {}
    gc_was_enabled = gc.isenabled()
    try:
        for _ in range(repeats):
            for name, run in runs.items():
                faults_before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
                gc.disable()
                start = time.perf_counter()
                run()
                seconds[name] = min(seconds[name], time.perf_counter() - start)
                if gc_was_enabled:
                    gc.enable()
                faults[name] = resource.getrusage(resource.RUSAGE_SELF).ru_minflt - faults_before
    finally:
        if gc_was_enabled:
            gc.enable()
    return seconds, results, faults


def differences(outputs, reference, columns):
    """
    Compare ``outputs`` with ``reference`` (both shape (T, p)) column by column.

    Returns
    -------
    z_front_abs : float
        ``max |dy|`` of the output ``columns['z_front']`` [m].
    relative : float
        Over all outputs, ``max |dy_j| / max |y_j|`` (an output that is zero throughout in
        ``reference`` counts its absolute difference).

    """
    error = np.max(np.abs(outputs - reference), axis=0)
    peak = np.max(np.abs(reference), axis=0)
    relative = error / np.where(peak > 0.0, peak, 1.0)
    return float(error[columns['z_front']]), float(np.max(relative))


def time_methods(problem, repeats):
    """
    Time every method and compare its outputs with the engine's.

    Returns
    -------
    list of tuple
        Per method: label, best time [s], ratio to the engine's time, ``max |dz_front|``
        [m], largest relative difference over the outputs it gives, page faults per call.

    """
    discrete, road_inputs, t = problem.discrete, problem.road_inputs, problem.t
    outputs = discrete.outputs
    system = control.ss(discrete.Ad, discrete.B0, discrete.C, discrete.D, discrete.dt)
    every = list(range(len(outputs)))
    shared = [name for name in outputs if name in COLUMNS]
    methods = {
        'engine: discrete.simulate(u).y': (lambda: engine_outputs(discrete, road_inputs),
                                           every),
        'end to end: simulate(scenario)': (
            lambda: end_to_end_outputs(problem.scenario, shared),
            [outputs.index(name) for name in shared]),
        'Python loop x = Ad x + B0 u': (lambda: python_loop_outputs(discrete, road_inputs),
                                        every),
        'scipy.signal.dlsim': (lambda: dlsim_outputs(discrete, road_inputs), every),
        'control.forced_response': (
            lambda: forced_response_outputs(system, t, road_inputs), every),
    }
    seconds, results, faults = best_times(
        {label: run for label, (run, _) in methods.items()}, repeats)
    engine_label = next(iter(methods))
    reference = results[engine_label]
    rows = []
    for label, (_, indices) in methods.items():
        compared = {outputs[i]: k for k, i in enumerate(indices)}
        z_front_abs, relative = differences(results[label], reference[:, indices], compared)
        rows.append((label, seconds[label], seconds[label] / seconds[engine_label],
                     z_front_abs, relative, faults[label]))
    return rows


def time_blocks(problem, repeats, blocks=BLOCK_SIZES):
    """
    Time the engine per ``block``, and compare its outputs with those of the default block.

    Returns
    -------
    list of tuple
        Per block: block, best time [s], ratio to the default block's time, largest
        relative difference over the outputs, page faults per call.

    """
    discrete, road_inputs = problem.discrete, problem.road_inputs
    columns = {name: k for k, name in enumerate(discrete.outputs)}
    seconds, results, faults = best_times(
        {block: functools.partial(engine_outputs, discrete, road_inputs, block)
         for block in blocks}, repeats)
    reference = results[DEFAULT_BLOCK]
    return [(block, seconds[block], seconds[block] / seconds[DEFAULT_BLOCK],
             differences(results[block], reference, columns)[1], faults[block])
            for block in blocks]


#: Roads of the third table: scenario file, overrides, what they are.
ROAD_CASES = (
    ('paper bump, 10 m/s (edges on samples)', 'paper_bump.yaml', {}),
    ('paper bump, 15 m/s (edges inside steps)', 'paper_bump.yaml',
     {'road_profile': {'speed': 15.0}}),
    ('sedan pulse as displacement, 13 m/s', 'sedan_bump.yaml',
     {'road_profile': {'speed': 13.0, 'pulse.start_distance': 1.03},
      'suspension_plant': {'road_input': 'displacement'}}),
    ('sedan ISO C, 30 s (no edge inside a step)', 'sedan_iso_c.yaml', {}),
)


def time_roads(repeats):
    """
    Time the exact road of a run against the road held from its samples.

    Returns
    -------
    list of tuple
        Per road: label, steps, split steps, exact [ms], held [ms], ratio, and the held
        road's largest error in ``x[k]`` relative to the exact one's peak (the error
        issue 13 removed).

    """
    rows = []
    for label, name, overrides in ROAD_CASES:
        scenario = load_scenario(SCENARIO_FILE.parent / name)
        for node, values in overrides.items():
            scenario.sections.setdefault(node, {}).update(values)
        road_params = scenario.params(ROAD_PROFILE_PARAMS)
        plant_params = scenario.params(PLANT_PARAMS)
        plant = VehiclePlant(PlantConfig.from_params(plant_params))
        duration = plant_params['duration']

        def exact():
            return plant_road(plant, road_params, duration)

        def held():
            t, height, rate = road_under_axles(road_params, duration, plant.dt)
            return sampled_road_input(plant, t, height, rate)

        seconds, results, _ = best_times({'exact': exact, 'held': held}, repeats)
        x = {key: plant.discrete.forced_response(road.forcing, np.zeros(
            (road.steps, plant.model.ninputs))).x for key, road in results.items()}
        peak = np.max(np.abs(x['exact']), axis=0)
        error = np.max(np.max(np.abs(x['held'] - x['exact']), axis=0)
                       / np.where(peak > 0.0, peak, 1.0))
        rows.append((label, results['exact'].steps, len(results['exact'].pieces),
                     seconds['exact'], seconds['held'], seconds['exact'] / seconds['held'],
                     error))
    return rows


# -- reporting ---------------------------------------------------------------------------------

def machine_description():
    """Python, numpy, scipy and python-control versions, CPU and BLAS thread settings."""
    threads = ', '.join(f'{name}={os.environ[name]}' for name in
                        ('OMP_NUM_THREADS', 'OPENBLAS_NUM_THREADS', 'MKL_NUM_THREADS')
                        if name in os.environ) or 'BLAS threads not set'
    return (f'Python {platform.python_version()}, numpy {np.__version__}, '
            f'scipy {scipy.__version__}, control {control.__version__}; '
            f'{os.cpu_count()} CPUs ({platform.machine()}, {platform.processor() or "?"}), '
            f'{threads}')


def markdown_table(header, rows):
    """Format ``rows`` (tuples of str) under ``header`` as a Markdown table."""
    widths = [max(len(cell) for cell in column) for column in zip(header, *rows)]
    lines = ['| ' + ' | '.join(cell.ljust(w) for cell, w in zip(line, widths)) + ' |'
             for line in (header, *rows)]
    lines.insert(1, '|' + '|'.join('-' * (w + 2) for w in widths) + '|')
    return '\n'.join(lines)


def main(argv=None):
    """Run the benchmark, print its tables; return 1 if a method disagrees with the engine."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--repeats', type=int, default=20,
                        help='timed calls per method, the best counts (default 20)')
    args = parser.parse_args(argv)
    problem = PaperProblem()
    samples, inputs = problem.road_inputs.shape
    print(f'## Offline engine: {SCENARIO_FILE.name}, passive, {samples} samples '
          f'(dt = {problem.discrete.dt:g} s), {problem.discrete.Ad.shape[0]} states, '
          f'{inputs} inputs, {len(problem.discrete.outputs)} outputs')
    print(machine_description())
    print(f'time.perf_counter, best of {args.repeats} interleaved rounds after a warm-up call\n')

    rows = time_methods(problem, args.repeats)
    print(markdown_table(
        ('method', 'wall time [ms]', 'ratio to engine', 'max abs diff z_front [m]',
         'max abs diff / peak, all outputs', 'page faults / call'),
        [(label, f'{1e3 * seconds:.2f}', f'{ratio:.2f}', f'{z_abs:.1e}', f'{relative:.1e}',
          str(faults)) for label, seconds, ratio, z_abs, relative, faults in rows]))

    print(f'\n### Engine block size (default {DEFAULT_BLOCK})\n')
    block_rows = time_blocks(problem, args.repeats)
    print(markdown_table(
        ('block', 'wall time [ms]', f'ratio to block {DEFAULT_BLOCK}',
         f'max abs diff / peak vs block {DEFAULT_BLOCK}', 'page faults / call'),
        [(str(block), f'{1e3 * seconds:.2f}', f'{ratio:.2f}', f'{relative:.1e}', str(faults))
         for block, seconds, ratio, relative, faults in block_rows]))

    print('\n### The road between samples: exact against held from its samples\n')
    road_rows = time_roads(max(1, min(args.repeats, 5)))
    print(markdown_table(
        ('road', 'steps', 'split steps', 'exact [ms]', 'held [ms]', 'ratio exact / held',
         'held road: max |dx| / peak'),
        [(label, str(steps), str(split), f'{1e3 * exact:.1f}', f'{1e3 * held:.1f}',
          f'{ratio:.2f}', f'{error:.1e}')
         for label, steps, split, exact, held, ratio, error in road_rows]))

    print('\nPage faults / call: memory the allocator mapped anew in a call. The first table runs '
          'in a fresh process,\nwhere glibc returns freed arrays to the system and maps them '
          'again on the next call; the block sweep\nruns after block 256 has raised the glibc '
          'dynamic mmap threshold, so its arrays stay mapped (0 faults).')
    worst = max(max(row[4] for row in rows), max(row[3] for row in block_rows))
    agree = worst <= RELATIVE_TOLERANCE
    print(f'\nsame answer: {"yes" if agree else "NO"} (largest relative difference '
          f'{worst:.1e}, tolerance {RELATIVE_TOLERANCE:.0e})')
    return 0 if agree else 1


if __name__ == '__main__':
    sys.exit(main())
