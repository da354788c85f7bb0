# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The batch's compiled closed loop (numba, sim/batch_kernel.py) against the numpy loop and simulate.

Every law and estimator the kernel covers, with delays of different lengths per point,
saturation and rate limits reached, sensor noise on: each point of the compiled batch
equals its numpy batch run and its own ``simulate`` run to 1e-12 of each column's peak
(the same operations in another order of summation; test_batch.py's tolerances, its
module docstring). The blocks of steps are made short, so the kernel's state (delay lines,
filters, tracked forces) is carried over several calls. The switch selects the loop, and
a batch the kernel does not cover, or a process without numba, runs the numpy loop.

"""

from pathlib import Path
import sys

from active_suspension.control.laws import make_law
from active_suspension.control.parameters import CONTROLLER_PARAMS
from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.params import flatten
from active_suspension.scenario import load_scenario
from active_suspension.sim import batch as batch_module
from active_suspension.sim import batch_kernel, batch_laws
from active_suspension.sim.batch import loop_paths, simulate_batch
from active_suspension.sim.offline import simulate
from batch_checks import assert_same_run
import numpy as np
import pytest


CONFIG = Path(__file__).resolve().parents[1] / 'config'
SEDAN = CONFIG / 'sedan_iso_c.yaml'
PAPER = CONFIG / 'paper_bump.yaml'


def _point(duration, plant=None, estimator=None, controller=None, road=None):
    return {'suspension_plant': {'duration': duration, **(plant or {})},
            'bump_estimator': dict(estimator or {}),
            'suspension_controller': dict(controller or {}),
            'road_profile': dict(road or {})}


#: Sedan points: every covered law, both estimators, each point's own delays (sensor,
#: estimator, controller, actuator: 0 to 5 steps), limits low enough to be reached.
SEDAN_POINTS = [
    _point(0.5, {'sensors.seed': 1, 'sensor_delay': 0.0, 'actuator_delay': 0.0},
           {'method': 'direct', 'processing_delay': 0.0},
           {'law': 'counter_force', 'processing_delay': 0.0, 'gain': 0.8}),
    _point(0.5, {'sensors.seed': 2, 'sensor_delay': 0.003, 'actuator.max_force': 300.0},
           {'method': 'observer'}, {'law': 'skyhook', 'processing_delay': 0.002}),
    _point(0.5, {'sensors.seed': 3, 'actuator.max_rate': 5000.0},
           {'method': 'direct', 'processing_delay': 0.004},
           {'law': 'groundhook'}, {'iso8608.seed': 1}),
    _point(0.5, {'sensors.seed': 4, 'actuator_delay': 0.005}, {'method': 'observer'},
           {'law': 'passive'}),
    _point(0.5, {'sensors.seed': 5, 'actuator.max_force': 200.0, 'actuator.max_rate': 8000.0},
           {'method': 'direct'},
           {'law': 'lqr', 'lqr.actuator_bandwidth': 0.0, 'processing_delay': 0.003}),
    _point(0.5, {'sensors.seed': 6, 'actuator.max_force': 250.0, 'sensor_delay': 0.002},
           {'method': 'observer', 'processing_delay': 0.002}, {'law': 'lqr'},
           {'iso8608.seed': 2}),
    _point(0.5, {'sensors.seed': 7, 'actuator.max_rate': 6000.0}, {'method': 'direct'},
           {'law': 'preview', 'gain': 0.7}),
    _point(0.5, {'sensors.seed': 8, 'actuator_delay': 0.002},
           {'method': 'observer', 'processing_delay': 0.0},
           {'law': 'preview', 'processing_delay': 0.004}, {'speed': 15.0}),
]

#: The paper's car (no wheels, the road as a force): the preview law without feedback.
PAPER_POINTS = [
    _point(1.0, {'actuator_delay': 0.004}, controller={'law': 'preview'}),
    _point(1.0, {'sensor_delay': 0.002, 'actuator.max_force': 150.0},
           controller={'law': 'counter_force', 'gain': 0.6}),
    _point(1.0, controller={'law': 'preview', 'gain': 0.9, 'processing_delay': 0.002}),
]


def _both_paths(monkeypatch, scenario, points):
    """Return the compiled and the numpy batch runs of ``points``, each checked to have run."""
    monkeypatch.setattr(batch_module, 'NOISE_BLOCK', 150)      # several kernel calls
    monkeypatch.setenv(batch_kernel.SWITCH, 'on')
    compiled = simulate_batch(scenario, points)
    assert loop_paths() == [('compiled', None)]
    monkeypatch.setenv(batch_kernel.SWITCH, 'off')
    reference = simulate_batch(scenario, points)
    assert loop_paths() == [('numpy', f'{batch_kernel.SWITCH}=off')]
    return compiled, reference


def _same_columns(run, reference):
    """Every column of ``run`` to 1e-12 of the reference column's peak."""
    assert list(run.columns) == list(reference.columns)
    for name, expected in reference.columns.items():
        floor = 1e-12 * float(np.max(np.abs(expected), initial=0.0))
        np.testing.assert_allclose(run.columns[name], expected, rtol=1e-12, atol=floor,
                                   err_msg=name)


@pytest.mark.parametrize('config, points', [(SEDAN, SEDAN_POINTS), (PAPER, PAPER_POINTS)],
                         ids=['sedan', 'paper'])
def test_compiled_loop_equals_the_numpy_loop_and_simulate(monkeypatch, config, points):
    scenario = load_scenario(config)
    compiled, reference = _both_paths(monkeypatch, scenario, points)
    for run, numpy_run, point in zip(compiled, reference, points):
        _same_columns(run, numpy_run)
        single = simulate(scenario, 'active', point)
        assert_same_run(run, single)
        assert_same_run(numpy_run, single)
    if config == SEDAN:         # the limits and noise the test claims are in play
        counts = [flatten(run.summary) for run in compiled]
        for kind in ('saturated_steps', 'rate_limited_steps'):
            assert sum(c[f'limits.actuator.{axle}.{kind}'] > 0 for c in counts
                       for axle in ('front', 'rear')) >= 2, kind
        params = scenario.params(PLANT_PARAMS)
        assert any(params[name] > 0.0 for name in params
                   if name.startswith('sensors.') and name.endswith('_noise'))


def test_the_switch_selects_the_loop(monkeypatch):
    """
    On: the kernel steps the batch and the numpy loop's steps never run; off: the reverse.

    The numpy loop's estimator step (BatchKalman.update) and the kernel are replaced by
    spies; either path silently taking the other would fail here.

    """
    scenario = load_scenario(SEDAN)
    points = SEDAN_POINTS[:2]
    calls = {'kernel': 0, 'numpy': 0}
    compiled = batch_kernel.kernel()

    def kernel_spy():
        def counted(*args):
            calls['kernel'] += 1
            return compiled(*args)
        return counted
    update = batch_laws.BatchKalman.update

    def update_spy(self, y):
        calls['numpy'] += 1
        return update(self, y)
    monkeypatch.setattr(batch_kernel, 'kernel', kernel_spy)
    monkeypatch.setattr(batch_laws.BatchKalman, 'update', update_spy)
    monkeypatch.delenv(batch_kernel.SWITCH, raising=False)     # on by default
    runs = simulate_batch(scenario, points)
    assert calls == {'kernel': 1, 'numpy': 0}
    assert loop_paths() == [('compiled', None)]
    monkeypatch.setenv(batch_kernel.SWITCH, 'off')
    reference = simulate_batch(scenario, points)
    steps = runs[0].columns['t'].size
    assert calls == {'kernel': 1, 'numpy': steps}
    for run, numpy_run in zip(runs, reference):
        _same_columns(run, numpy_run)


def test_a_law_without_a_compiled_form_runs_the_numpy_loop(monkeypatch):
    """A law subclass: loop_path says numpy and why; the runs equal simulate's."""
    def subclassed(*args, **kwargs):
        law = make_law(*args, **kwargs)
        law.__class__ = type('Own' + type(law).__name__, (type(law),), {})
        return law
    monkeypatch.setattr(batch_module, 'make_law', subclassed)
    scenario = load_scenario(SEDAN)
    points = SEDAN_POINTS[1:3]
    runs = simulate_batch(scenario, points)
    assert loop_paths() == [('numpy', 'law OwnGroundhook has no compiled form')]
    for run, point in zip(runs, points):
        assert_same_run(run, simulate(scenario, 'active', point))


def test_an_estimator_without_a_compiled_form_runs_the_numpy_loop():
    """loop_path reads the estimators' exact classes, as batch_estimator does."""
    from active_suspension.control.estimators import KalmanEstimator
    scenario = load_scenario(SEDAN)
    plant = batch_module.run_setup(scenario, SEDAN_POINTS[0]).plant
    law = make_law('skyhook', scenario.params(CONTROLLER_PARAMS), plant)
    own = type('OwnKalman', (KalmanEstimator,), {})(plant)
    assert batch_kernel.loop_path([KalmanEstimator(plant)], [law], 24) == ('compiled', None)
    assert batch_kernel.loop_path([own], [law], 24) == (
        'numpy', 'estimator OwnKalman has no compiled form')


def test_without_numba_the_numpy_loop_runs(monkeypatch):
    """Without an importable numba: no failure, the numpy loop, the same runs."""
    monkeypatch.setitem(sys.modules, 'numba', None)             # import numba fails
    monkeypatch.setattr(batch_kernel, '_compiled', {})
    assert batch_kernel.kernel() is None and not batch_kernel.cached()
    scenario = load_scenario(SEDAN)
    points = SEDAN_POINTS[:1]
    runs = simulate_batch(scenario, points)
    assert loop_paths() == [('numpy', 'numba does not import')]
    assert_same_run(runs[0], simulate(scenario, 'active', points[0]))


def test_without_a_writable_cache_the_kernel_compiles_uncached(monkeypatch):
    """
    No cache location for numba (RuntimeError at cache=True): compiled without one.

    A stand-in numba whose ``njit`` returns the Python function itself: the kernel then
    runs as plain Python, its source the one numba compiles, to the same runs (a short
    batch).

    """
    class Numba:
        def njit(self, function=None, cache=False):
            if cache:
                raise RuntimeError('cannot cache function: no locator available')
            return function
    monkeypatch.setitem(sys.modules, 'numba', Numba())
    monkeypatch.setattr(batch_kernel, '_compiled', {})
    assert batch_kernel.kernel() is batch_kernel._step_block
    assert not batch_kernel.cached()
    scenario = load_scenario(SEDAN)
    points = [dict(point, suspension_plant=dict(point['suspension_plant'], duration=0.05))
              for point in SEDAN_POINTS[5:7]]
    runs = simulate_batch(scenario, points)
    assert loop_paths() == [('compiled', None)]
    for run, point in zip(runs, points):
        assert_same_run(run, simulate(scenario, 'active', point))
