# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The batched engine: every point of a batch equals its own ``simulate`` run.

Tolerances: batch_checks.py.

"""

from pathlib import Path
import platform
import sys

from active_suspension.control.estimators import ESTIMATORS
from active_suspension.control.laws import LAWS, make_law
from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.road.iso8608 import Iso8608Road
from active_suspension.scenario import load_scenario
from active_suspension.sim import batch as batch_module
from active_suspension.sim import batch_kernel, batch_laws, batch_road
from active_suspension.sim.batch import simulate_batch
from active_suspension.sim.offline import plant_road, run_setup, simulate
from batch_checks import assert_same_run
import numpy as np
import pytest

CONFIG = Path(__file__).resolve().parents[1] / 'config'
SEDAN = CONFIG / 'sedan_iso_c.yaml'


def _short(duration=0.6, **sections):
    point = {'suspension_plant': {'duration': duration}}
    for node, values in sections.items():
        point.setdefault(node, {}).update(values)
    return point


def _check(scenario, points, mode='active'):
    scenario = load_scenario(scenario)
    runs = simulate_batch(scenario, points, mode)
    assert len(runs) == len(points)
    for run, point in zip(runs, points):
        assert_same_run(run, simulate(scenario, mode, point))


def _noise_off():
    params = load_scenario(SEDAN).params(PLANT_PARAMS)
    return {name: 0.0 for name in params if name.startswith('sensors.') and
            name.endswith('_noise')}


def test_every_law_and_estimator_in_one_mixed_batch():
    """Laws from the registry, both estimators, seeds, gains, speed and mass differ."""
    points = []
    for k, law in enumerate(LAWS):
        method = list(ESTIMATORS)[k % len(ESTIMATORS)]
        points.append(_short(
            suspension_plant={'sensors.seed': k},
            road_profile={'iso8608.seed': k % 2},
            bump_estimator={'method': method},
            suspension_controller={'law': law, 'gain': 1.0 - 0.1 * k,
                                   'skyhook.damping': 1500.0 + 100 * k}))
    points.append(_short(road_profile={'speed': 15.0},
                         suspension_controller={'law': 'preview'}))
    points.append(_short(suspension_controller={'law': 'lqr', 'lqr.actuator_bandwidth': 0.0}))
    _check(SEDAN, points)


def test_loop_delays_and_noise_off_with_the_direct_estimator():
    noise_off = _noise_off()
    assert noise_off
    points = [
        _short(suspension_plant={'sensor_delay': 0.0, 'actuator_delay': 0.0, **noise_off},
               bump_estimator={'method': 'direct', 'processing_delay': 0.0},
               suspension_controller={'law': 'counter_force', 'processing_delay': 0.0}),
        _short(suspension_plant={'sensor_delay': 0.003, 'actuator_delay': 0.002},
               bump_estimator={'processing_delay': 0.002},
               suspension_controller={'law': 'skyhook', 'processing_delay': 0.0}),
        _short(suspension_plant={'actuator.max_force': 0.0, 'actuator.max_rate': 0.0,
                                 'actuator.bandwidth': 0.0, **noise_off},
               bump_estimator={'method': 'direct'},
               suspension_controller={'law': 'groundhook'}),
    ]
    _check(SEDAN, points)


def _delayed(law, **controller):
    return _short(0.4, suspension_plant={'sensor_delay': 0.001, 'actuator_delay': 0.002},
                  bump_estimator={'processing_delay': 0.003},
                  suspension_controller={'law': law, 'processing_delay': 0.001, **controller})


def test_laws_with_a_state_and_every_delay_when_the_delays_are_one_line():
    """The laws' delays as one line of commands: lagged LQR, preview, distinct gains."""
    points = [_delayed('lqr', **{'lqr.actuator_bandwidth': 30.0}), _delayed('preview'),
              _delayed('lqr'), _delayed('passive')]
    points += [_delayed('counter_force', gain=0.5 + 0.1 * k) for k in range(3)]
    _check(SEDAN, points)


def test_many_distinct_gains_in_one_batch():
    """More distinct gains than BatchLinear.SHARED: the batched product of each point's."""
    count = batch_laws.BatchLinear.SHARED + 2
    _check(SEDAN, [_short(0.2, suspension_controller={
        'law': 'skyhook', 'skyhook.damping': 1000.0 + 50.0 * k}) for k in range(count)])


def test_laws_without_a_batched_form_keep_every_delay_line(monkeypatch):
    """A law subclass steps point by point, after the estimator's and the controller's delays."""
    def subclassed(*args, **kwargs):
        law = make_law(*args, **kwargs)
        law.__class__ = type('Own' + type(law).__name__, (type(law),), {})
        return law
    monkeypatch.setattr(batch_module, 'make_law', subclassed)
    _check(SEDAN, [_delayed('skyhook'), _delayed('lqr', **{'lqr.actuator_bandwidth': 30.0})])


def test_without_wheels_the_paper_scenario():
    """The paper's car (no wheels, road as a force, a pulse): delays, laws, vehicles differ."""
    points = [
        _short(1.0, suspension_controller={'law': 'counter_force'}),
        _short(1.0, suspension_plant={'actuator_delay': 0.01},
               suspension_controller={'law': 'counter_force', 'gain': 0.5}),
        _short(1.0, suspension_controller={'law': 'preview'}),
        _short(1.0, suspension_plant={'vehicle.mass': 1600.0, 'vehicle.k_front': 2500.0},
               suspension_controller={'law': 'skyhook'}),
    ]
    _check(CONFIG / 'paper_bump.yaml', points)


def test_haversine_and_pulse_roads_on_the_sedan():
    points = [
        _short(1.0, road_profile={'profile': 'haversine'},
               suspension_controller={'law': 'skyhook'}),
        _short(1.0, road_profile={'profile': 'pulse'},
               suspension_controller={'law': 'lqr'}),
    ]
    _check(SEDAN, points)


def test_passive_batch():
    _check(SEDAN, [_short(road_profile={'iso8608.seed': s}) for s in range(2)], 'passive')


def test_points_with_limits_leave_the_batch(monkeypatch):
    """Tire lift-off and bump stops: each such point is its own simulate run."""
    calls = []

    def spy(scenario, mode, overrides):
        calls.append(overrides)
        return simulate(scenario, mode, overrides)
    monkeypatch.setattr(batch_module, 'simulate', spy)
    scenario = load_scenario(CONFIG / 'sedan_lift_off.yaml')
    points = [_short(0.3, suspension_controller={'law': law}) for law in ('skyhook', 'lqr')]
    runs = simulate_batch(scenario, points)
    assert calls == points
    for run, point in zip(runs, points):
        assert_same_run(run, simulate(scenario, 'active', point))


def test_bessel_functions_against_scipy():
    """Miller's recurrence: J_m(x) to 4e-16 absolute (|J_m| <= 1) against scipy.special.jv."""
    from scipy.special import jv
    x = np.array([1e-3, 0.05, 0.5, 2.0, 9.0, 13.5, 30.0])
    orders = np.arange(60)
    np.testing.assert_allclose(batch_road.bessel_j(len(orders), x), jv(orders[:, None], x),
                               rtol=0, atol=4e-16)


def test_the_compiled_bessel_recurrence_gives_the_numpy_numbers():
    """bessel_j(compiled=True): the same operations on each value, the same numbers."""
    assert batch_kernel.bessel_kernel() is not None, 'numba (requirements.txt) must compile it'
    x = np.concatenate([[1e-4, 1e-3, 0.05, 300.0],
                        np.random.default_rng(2).uniform(0.01, 40.0, 500)])
    for count in (1, 48, 60):
        np.testing.assert_array_equal(batch_road.bessel_j(count, x, compiled=True),
                                      batch_road.bessel_j(count, x))


def test_the_compiled_turns_and_order_weights_give_the_numpy_numbers():
    """anchor_turns(turned=) and the compiled weights: numpy's operations, the same numbers."""
    from active_suspension.road.iso8608 import anchor_turns
    assert batch_kernel.turns_kernel() is not None, 'numba (requirements.txt) must compile it'
    roads = [Iso8608Road('C', seed=seed) for seed in (3, 4, 5)]
    w = np.array([road._wavenumbers for road in roads])
    phases = np.array([road.phases for road in roads])
    numpy_parts = anchor_turns(w, phases, 7, 70, 0.25)
    compiled_parts = anchor_turns(w, phases, 7, 70, 0.25, turned=batch_kernel.turns_kernel())
    for numpy_part, compiled_part in zip(numpy_parts, compiled_parts):
        np.testing.assert_array_equal(compiled_part, numpy_part)
    order = 49
    weight = np.random.default_rng(6).standard_normal((3, order, w.shape[1]))
    cos_t, sin_t = np.cos(w * 0.8), np.sin(w * 0.8)
    quarter_cos = np.array([1.0, 0.0, -1.0, 0.0])[np.arange(order) % 4]
    quarter_sin = np.array([0.0, 1.0, 0.0, -1.0])[np.arange(order) % 4]
    on_cos, on_sin = np.empty((2,) + w.shape + (order,))
    batch_kernel.weights_kernel()(weight, cos_t, sin_t, quarter_cos, quarter_sin, on_cos,
                                  on_sin)
    c, s = cos_t[:, None], sin_t[:, None]
    qc, qs = quarter_cos[:, None], quarter_sin[:, None]
    np.testing.assert_array_equal(on_cos, (weight * (c * qc - s * qs)).transpose(0, 2, 1))
    np.testing.assert_array_equal(on_sin, (-weight * (s * qc + c * qs)).transpose(0, 2, 1))


def test_iso_roads_sampled_together_against_their_sinusoids():
    """
    Every road of a batch, against its sinusoids summed directly and its own sample_offsets.

    Against the direct sum, to the rounding of the angles both share (up to 1e-16 of 4e3
    rad per sinusoid over 200 m: measured 1.4e-14 of the peak height, 2.2e-13 of the peak
    slope, as sample_offsets'): 5e-14 and 5e-13. Against sample_offsets, whose anchors'
    angles are the same numbers: 3e-14 of the peaks (measured 3e-15 and 8e-15). Before the
    road's start (the rear axle, 2.6 m behind, and a start at 3 m) both are zero.

    """
    speed, dt, steps = 20.0, 1e-3, 10001
    distance = speed * dt * np.arange(0, steps, 37)
    axles = np.stack([distance, distance - 2.6], axis=1)
    offsets = speed * dt * np.concatenate([[0.0], batch_road.HOLD_NODES])
    for start in (0.0, 3.0):
        profiles = [Iso8608Road('C', seed=seed, frequency_count=1000, start_distance=start)
                    for seed in (0, 1)]
        heights, slopes = batch_road.sample_iso_roads(profiles, axles, offsets)
        assert heights.shape == axles.shape + offsets.shape + (2,)
        for k, profile in enumerate(profiles):
            height, slope = heights[..., k], slopes[..., k]
            direct = profile.sample(axles[..., None] + offsets)
            own = profile.sample_offsets(axles, offsets)
            for got, truth, reference, tolerance in ((height, direct[0], own[0], 5e-14),
                                                     (slope, direct[1], own[1], 5e-13)):
                scale = np.max(np.abs(truth))
                np.testing.assert_allclose(got, truth, rtol=0, atol=tolerance * scale)
                np.testing.assert_allclose(got, reference, rtol=0, atol=3e-14 * scale)
            before = axles[..., None] + offsets < start - 1e-9
            assert before.any() and not np.any(height[before]) and not np.any(slope[before])


def _assert_same_roads(roads, references, error=0.0):
    """Each road's arrays to 1e-13 of their peak (``error``: a relative error added first)."""
    for road, reference in zip(roads, references):
        for name in ('height', 'rate', 'forcing', 'coefficients', 'end_jumps'):
            expected = getattr(reference, name)
            np.testing.assert_allclose(getattr(road, name) * (1.0 + error), expected, rtol=0,
                                       atol=1e-13 * np.max(np.abs(expected)), err_msg=name)
        assert road.pieces.keys() == reference.pieces.keys()
        assert all(np.array_equal(a[2], b[2]) for k in road.pieces
                   for a, b in zip(road.pieces[k], reference.pieces[k]))


#: Road overrides of a batch: ISO roads of two speeds (the compiled grid twice), one
#: starting inside a step (its grid in numpy: a breakpoint splits the step), one starting
#: ahead of the front axle, two classes, a pulse road and a haversine.
ROADS = ({'iso8608.seed': 3}, {'iso8608.seed': 4}, {'iso8608.seed': 3},
         {'iso8608.seed': 5}, {'iso8608.seed': 6}, {'iso8608.seed': 4, 'speed': 12.5},
         {'iso8608.seed': 7, 'iso8608.start_distance': 0.0105},
         {'iso8608.seed': 8, 'iso8608.start_distance': 4.0, 'iso8608.road_class': 'D'},
         {'profile': 'pulse'}, {'profile': 'haversine'})


@pytest.mark.parametrize('compiled', ['on', 'off'])
@pytest.mark.parametrize('road_points', [batch_road.ROAD_POINTS, 2])
def test_batch_roads_equal_plant_road(monkeypatch, road_points, compiled):
    """
    ISO roads of every grid kind, pulse and haversine roads: each equals its own plant_road.

    With 2 roads sampled at once, a grid's basis serves three groups of its roads. The
    compiled roads (numba, ``batch_kernel._iso_road_block``) and the numpy path alike;
    a 0.1 % error of a road's arrays fails.

    """
    monkeypatch.setattr(batch_road, 'ROAD_POINTS', road_points)
    monkeypatch.setenv(batch_kernel.SWITCH, compiled)
    scenario = load_scenario(SEDAN)
    params = [run_setup(scenario, _short(1.0, road_profile=overrides)).road_params
              for overrides in ROADS]
    plant = run_setup(scenario, _short(1.0)).plant
    roads = batch_road.batch_roads(plant, params, 1.0)
    paths = batch_road.road_paths()
    if compiled == 'on':        # the start inside a step: its grid's group in numpy
        assert paths.count('numpy') == 1 and 'compiled' in paths
    else:
        assert set(paths) == {'numpy'}
    references = [plant_road(plant, road_params, 1.0) for road_params in params]
    assert references[6].pieces and not references[0].pieces
    _assert_same_roads(roads, references)
    with pytest.raises(AssertionError):
        _assert_same_roads(roads[:1], references[:1], error=1e-3)


def test_compiled_roads_in_force_mode_and_before_the_start():
    """The compiled rows in force mode (K z at the nodes) and of samples before the start."""
    scenario = load_scenario(CONFIG / 'paper_bump.yaml')
    points = [_short(1.0, road_profile={'profile': 'iso8608', 'iso8608.seed': seed,
                                        'iso8608.start_distance': 1.0})
              for seed in (1, 2)]
    setups = [run_setup(scenario, point) for point in points]
    plant = setups[0].plant
    assert plant.config.road_input == 'force'
    params = [setup.road_params for setup in setups]
    roads = batch_road.batch_roads(plant, params, 1.0)
    assert batch_road.road_paths() == ['compiled']
    _assert_same_roads(roads, [plant_road(plant, p, 1.0) for p in params])


def test_quadratic_forms_by_their_covers_against_the_direct_sum():
    """
    The work's forms as one product over their covers, against ``z' Q z`` summed directly.

    Random forms: one reading a single entry against all (as an actuator's work), one
    reading a block of entries (as the roads'), one full (as the dissipation), one zero;
    to 1e-14 of ``sum |Q_ij z_i z_j|`` (rounding of sums of 24 to 48 products).

    """
    from active_suspension.model.road_input import RoadHold
    from active_suspension.sim.batch_columns import _cover_forms
    rng = np.random.default_rng(7)
    size = 12
    forms = [np.zeros((size, size)) for _ in range(4)]
    forms[0][3, :] = forms[0][:, 3] = rng.standard_normal(size)
    forms[1][8:, :] = rng.standard_normal((4, size))
    forms[1] += forms[1].T
    forms[2] = rng.standard_normal((size, size))
    hold = RoadHold.of(run_setup(load_scenario(SEDAN), _short()).plant)
    products, covers, sums = _cover_forms(hold, forms)
    assert products.shape == (size, 1 + 4 + size)     # the covers: 1, 4, 12 and no entry
    z = rng.standard_normal((size, 50))
    y = products.T @ z
    for columns, entries in covers:
        y[columns] *= z[entries]
    got = sums.T @ y
    for e, Q in enumerate(forms):
        expected = np.einsum('it,ij,jt->t', z, Q, z)
        scale = np.einsum('it,ij,jt->t', np.abs(z), np.abs(Q), np.abs(z))
        np.testing.assert_array_less(np.abs(got[e] - expected), 1e-14 * scale + 1e-300)


def test_runs_keep_their_columns_when_the_workspace_serves_the_next_call():
    """The closed loop's buffers serve call after call; no run of one call shares them."""
    scenario = load_scenario(SEDAN)
    first = [_short(0.3, suspension_controller={'law': 'skyhook'},
                    road_profile={'iso8608.seed': 1})]
    runs = simulate_batch(scenario, first)
    kept = {name: column.copy() for name, column in runs[0].columns.items()}
    simulate_batch(scenario, [_short(0.3, suspension_controller={'law': 'lqr'},
                                     road_profile={'iso8608.seed': 2})])
    for name, column in kept.items():
        np.testing.assert_array_equal(runs[0].columns[name], column, err_msg=name)
    assert_same_run(runs[0], simulate(scenario, 'active', first[0]))
    glibc = sys.platform.startswith('linux') and platform.libc_ver()[0] == 'glibc'
    with batch_module.freed_memory_kept() as made:
        assert made is glibc                                # mallopt took both settings


def test_malloc_settings_hold_only_inside_a_call(monkeypatch):
    """The batch's malloc settings are made for the call, then the process's come back."""
    made = []
    monkeypatch.setattr(batch_module, '_mallopt', lambda settings: made.append(settings) or True)
    monkeypatch.setenv('MALLOC_TRIM_THRESHOLD_', '65536')        # as Dask's nanny sets it
    with batch_module.freed_memory_kept():
        with batch_module.freed_memory_kept():                  # another thread's call
            assert made == [batch_module.MALLOC_SETTINGS]
        assert len(made) == 1
    assert made[1] == {'M_TRIM_THRESHOLD': 65536, 'M_MMAP_THRESHOLD': 128 << 10}


def test_a_workspace_above_its_bound_is_freed_after_the_call(monkeypatch):
    """The thread's workspace is kept for the next call only below WORKSPACE_BYTES."""
    scenario = load_scenario(SEDAN)
    point = [_short(0.3, suspension_controller={'law': 'skyhook'})]
    simulate_batch(scenario, point)
    assert batch_module._workspace()
    monkeypatch.setattr(batch_module, 'WORKSPACE_BYTES', 1000)
    simulate_batch(scenario, point)
    assert not batch_module._workspace()


def test_runs_without_their_columns_keep_their_summaries():
    """keep_columns: the summaries of every run, the columns of the points asked for."""
    scenario = load_scenario(SEDAN)
    points = [_short(0.3, suspension_controller={'law': law}, road_profile={'iso8608.seed': k})
              for k, law in enumerate(('skyhook', 'lqr', 'passive'))]
    full = simulate_batch(scenario, points)
    for keep, kept in ((False, ()), ([1], (1,))):
        runs = simulate_batch(scenario, points, keep_columns=keep)
        for p, (run, reference) in enumerate(zip(runs, full)):
            assert run.summary == reference.summary
            if p in kept:
                assert_same_run(run, reference)
            else:
                assert run.columns == {}


@pytest.mark.parametrize('scenario_file', ['sedan_iso_c.yaml', 'paper_bump.yaml'])
def test_chunks_without_kept_columns_make_only_the_summarys_and_the_same_summaries(
        monkeypatch, scenario_file):
    """
    A chunk of points none of whose columns are kept: SUMMARY_COLUMNS, the same summaries.

    The sedan (wheels, displacement input) and the paper's car (no wheels, force input).

    """
    from active_suspension.metrics.summary import SATURATION_COLUMNS
    from active_suspension.sim import batch_columns
    scenario = load_scenario(CONFIG / scenario_file)
    points = [_short(0.5, suspension_controller={'law': law},
                     suspension_plant={'sensors.seed': k})
              for k, law in enumerate(('skyhook', 'lqr', 'passive'))]
    full = simulate_batch(scenario, points)
    monkeypatch.setattr(batch_columns, 'COLUMN_POINTS', 1)      # a chunk a point
    made = []
    columns = batch_columns._columns
    monkeypatch.setattr(batch_columns, '_columns', lambda *args: made.append(
        columns(*args)[1]) or columns(*args))
    runs = simulate_batch(scenario, points, keep_columns=[2])
    # the chunks in the batch's order (by law): the kept point's every column
    summary_only = [set(names) <= batch_columns.SUMMARY_COLUMNS for names in made]
    assert sorted(summary_only) == [False, True, True]
    assert set(made[summary_only.index(False)]) == (set(full[2].columns)
                                                    - set(SATURATION_COLUMNS))
    for run, reference in zip(runs, full):
        assert run.summary == reference.summary
    assert_same_run(runs[2], full[2])


def test_a_smaller_batch_reuses_the_workspace_of_a_larger_one():
    """The closed loop's buffers of more points serve fewer: views of their first points."""
    scenario = load_scenario(SEDAN)
    points = [_short(0.3, suspension_controller={'law': law}, road_profile={'iso8608.seed': k})
              for k, law in enumerate(('skyhook', 'lqr', 'passive'))]
    simulate_batch(scenario, points)
    stored = dict(batch_module._workspace())
    runs = simulate_batch(scenario, points[1:])
    assert all(batch_module._workspace()[name] is array for name, array in stored.items())
    for run, point in zip(runs, points[1:]):
        assert_same_run(run, simulate(scenario, 'active', point))


def test_the_compiled_entries_are_the_numpy_copies(monkeypatch):
    """batch_columns._entries: the histories' compiled copies equal numpy's, entry by entry."""
    from types import SimpleNamespace

    from active_suspension.sim import batch_columns
    assert batch_kernel.entries_kernel() is not None, 'numba (requirements.txt) must compile it'
    plant = run_setup(load_scenario(SEDAN), {}, {}).plant
    n, m, steps, count, stored = plant.model.nstates, plant.model.ninputs, 700, 3, 5
    rng = np.random.default_rng(7)
    # views of histories stored time first, of more points than the chunk's
    x = np.moveaxis(rng.standard_normal((steps, stored, n)), 1, 0)[1:1 + count]
    u = np.moveaxis(rng.standard_normal((steps, stored, m)), 1, 0)[1:1 + count]
    roads = [SimpleNamespace(coefficients=rng.standard_normal((steps, 2, 4)))
             for _ in range(count)]
    compiled = batch_columns._entries(plant, x, u, roads)
    monkeypatch.setenv(batch_kernel.SWITCH, 'off')
    reference = batch_columns._entries(plant, x, u, roads)
    np.testing.assert_array_equal(compiled, reference)
    assert len(set(compiled[:m + n, :, 5].ravel().tolist())) == (m + n) * count
