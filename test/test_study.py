# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
A study in this process: its table is each point's own ``simulate`` run, it resumes, it reports.

The studies here run with ``--workers 0`` (no cluster; test_study_cluster.py runs one on a
real Dask cluster) on the paper's scenario cut to 1 s, which is cheap.

"""

import contextlib
import io
import json
from pathlib import Path

from active_suspension.cli.main import main
from active_suspension.scenario import load_scenario
from active_suspension.sim.batch import BATCH_POINTS
from active_suspension.sim.offline import simulate
from active_suspension.sim.sweep import delay_sweep, POINTS
from active_suspension.study.figures import pareto_front
from active_suspension.study.results import summary_row
from active_suspension.study.runner import BATCH_POINT_STEPS, Batcher
from active_suspension.study.spec import Point
import numpy as np
import pyarrow.parquet as pq
import pytest

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / 'config' / 'paper_bump.yaml'
VARY = ['suspension_controller.law=passive,counter_force,skyhook',
        'road_profile.speed=8:12:4', 'suspension_plant.duration=1.0']
MIN_PNG_BYTES = 10_000


def _study(out, *extra, vary=VARY):
    return ['study', str(PAPER), *(f'--vary={v}' for v in vary), '--out', str(out),
            '--workers', '0', '--no-progress', *extra]


@pytest.fixture(scope='module')
def study(tmp_path_factory):
    """Run a study of 6 points with figures once; return (its directory, its output)."""
    out = tmp_path_factory.mktemp('study')
    return out, _main(_study(out, '--keep-timeseries', '--batch-size', '1'))


def _main(argv):
    """Run ``suspension`` in this process; return its standard output."""
    stream = io.StringIO()
    with contextlib.redirect_stdout(stream):
        assert main(argv) == 0
    return stream.getvalue()


def test_each_row_is_the_points_own_simulate_run(study):
    out, log = study
    table = pq.read_table(out / 'results.parquet').to_pylist()
    assert 'study: 6 points, 0 done before, 6 to compute' in log
    assert [row['index'] for row in table] == list(range(6))
    scenario = load_scenario(PAPER)
    for row in table:
        law, speed = row['suspension_controller.law'], row['road_profile.speed']
        mode = 'passive' if law == 'passive' else 'active'
        run = simulate(scenario, mode, {'suspension_controller': {'law': law},
                                        'road_profile': {'speed': speed},
                                        'suspension_plant': {'duration': 1.0}})
        assert row['mode'] == mode and row['law'] == law
        expected = summary_row(run.summary)
        assert set(expected) <= set(row)
        for name, value in expected.items():     # the engine's own tests hold it to 1e-12
            if isinstance(value, float):
                assert row[name] == pytest.approx(value, rel=1e-9, abs=1e-12), name
            else:
                assert row[name] == value, name
        series = pq.read_table(out / 'timeseries' / f'{row["point"]}.parquet')
        np.testing.assert_allclose(series['z_front'].to_numpy(), run.columns['z_front'],
                                   rtol=1e-9, atol=1e-15)
    assert table[0]['actuator.total.energy_delivered'] == 0.0          # passive: no force
    assert table[3]['comfort.a_w'] < 0.5 * table[0]['comfort.a_w']     # the paper's law
    csv_header = (out / 'results.csv').read_text().splitlines()[0]
    assert csv_header.startswith('"index","point","mode","suspension_controller.law",'
                                 '"road_profile.speed","suspension_plant.duration","law"')


def test_a_study_run_again_computes_only_the_missing_points(study, tmp_path):
    out, _ = study
    again = tmp_path / 'again'
    again.mkdir()
    batches = sorted((out / 'batches').glob('*.parquet'))
    kept = batches[:-1]
    (again / 'batches').mkdir()
    for path in kept:
        (again / 'batches' / path.name).write_bytes(path.read_bytes())
    missing = pq.read_table(batches[-1]).num_rows
    log = _main(_study(again, '--no-figures', '--batch-size', '1'))
    assert f'6 points, {6 - missing} done before, {missing} to compute' in log
    assert pq.read_table(again / 'results.parquet').equals(pq.read_table(out /
                                                                         'results.parquet'))
    assert '6 points, 6 done before, 0 to compute' in _main(_study(again, '--no-figures'))


def test_the_study_report_shows_the_pareto_front_and_the_measures(study, tmp_path, capsys):
    out, log = study
    description = json.loads((out / 'study.json').read_text())
    assert description['varied'] == ['suspension_controller.law', 'road_profile.speed',
                                     'suspension_plant.duration'] and description['points'] == 6
    assert main(['report', str(out), '--out', str(tmp_path / 'report')]) == 0
    text = (tmp_path / 'report' / 'report.md').read_text()
    assert '| counter_force | 2 |' in text and 'figures/pareto.png' in text
    for name in ('pareto', 'measures_speed', 'heat_map'):
        path = tmp_path / 'report' / 'figures' / f'{name}.png'
        assert path.stat().st_size > MIN_PNG_BYTES, name
    assert 'counter_force: Wk a_w' in capsys.readouterr().out
    table = pq.read_table(out / 'results.parquet')
    a_w = np.array(table['comfort.a_w'])
    assert 'passive: Wk a_w' in log and f'{np.mean(a_w[:2]):.4g}' in log


def test_pareto_front_is_the_points_no_other_beats_in_both():
    points = [(1.0, 5.0), (2.0, 3.0), (3.0, 4.0), (4.0, 1.0), (2.5, 3.0), (np.nan, 0.0)]
    assert pareto_front(points) == [0, 1, 3]


def test_sweep_is_a_study_of_the_loop_delay(tmp_path, capsys):
    path = tmp_path / 'paper.yaml'
    path.write_text(PAPER.read_text().replace('duration: 10.0', 'duration: 1.0'))
    assert main(['sweep', str(path), '--step', '0.01', '--max', '0.02', '--out',
                 str(tmp_path / 'sweep'), '--no-progress']) == 0
    lines = (tmp_path / 'sweep' / 'sweep.csv').read_text().splitlines()
    expected = delay_sweep(path, [0.01, 0.02])
    assert lines[0] == 'loop_delay [s],' + ','.join(f'passive/active {p}' for p in POINTS)
    assert lines[1:] == [f'{d:.6g},' + ','.join(f'{f[p]:.6g}' for p in POINTS)
                         for d, f in expected]
    table = pq.read_table(tmp_path / 'sweep' / 'study' / 'results.parquet')
    assert table['mode'].to_pylist() == ['passive', 'active', 'active']
    assert table['suspension_plant.actuator_delay'].to_pylist()[1:] == [0.01, 0.02]
    assert 'largest loop delay with every peak |z| 10x smaller' in capsys.readouterr().out


@pytest.mark.parametrize('count, parallel, first, steps', [
    (10000, 2, 256, 1001),      # a large study: the engine's batch
    (1000, 2, 250, 1001),       # ceil(1000 / 4): every worker thread two batches at least
    (3, 4, 1, 1001),            # fewer points than threads: one point each
    (1000, 2, 21, 120001),      # points of 120 s: BATCH_POINT_STEPS // 120001
], ids=['large', 'medium', 'small', 'long'])
def test_batches_are_the_engines_size_or_what_keeps_every_worker_busy(count, parallel,
                                                                      first, steps):
    """Points per batch: min(BATCH_POINTS, ceil(remaining / (2 threads)), the group's left)."""
    groups = (('active', 'lqr', 'observer'), ('active', 'skyhook', 'observer'))
    points = [Point(k, {}, {}, 'active', f'key{k}', steps, groups[k % 2])
              for k in range(count)]
    left = {group: sum(point.group == group for point in points) for group in groups}
    batcher = Batcher(points)
    sizes, remaining = [], count
    while True:
        batch = batcher.next_batch(parallel=parallel)
        if batch is None:
            break
        group = batch[0].group
        assert all(point.group == group for point in batch)
        assert len(batch) == min(BATCH_POINTS, -(-remaining // (2 * parallel)), left[group],
                                 BATCH_POINT_STEPS // steps)
        remaining -= len(batch)
        left[group] -= len(batch)
        sizes.append(len(batch))
    assert remaining == 0 and sizes[0] == first
    assert sizes[-1] < 2 * parallel or sizes[-1] == BATCH_POINT_STEPS // steps
    assert len(Batcher(points, size=7).next_batch(parallel)) == min(7, (count + 1) // 2)
