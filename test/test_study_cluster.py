# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
A study on a real Dask cluster: a worker killed mid-study, the study itself interrupted.

The cluster is a ``dask scheduler`` and two ``dask worker`` processes (the venv's ``dask``
command, single-threaded, no nanny, so SIGKILL kills the worker itself) on free ports of
localhost; ``suspension study --scheduler ADDRESS`` runs against it as its own process,
as a user would start it. Both tables must equal the table of the same study run in one
process (``--workers 0``). No ROS here: the kind is unit, the tests are slow.

"""

import contextlib
import io
import os
from pathlib import Path
import re
import signal
import socket
import subprocess
import sys
import time

from active_suspension.cli.main import main
import pyarrow.parquet as pq
import pytest

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / 'config' / 'paper_bump.yaml'
BIN = Path(sys.prefix) / 'bin'
#: 12 points of 1.5 s, one batch each: about 0.3 s of compute per active batch here.
VARY = ['suspension_controller.law=passive,counter_force', 'road_profile.speed=6:11:1',
        'suspension_plant.duration=1.5']
POINTS = 12
READY_TIMEOUT = 60.0


def _free_port():
    with socket.socket() as probe:
        probe.bind(('127.0.0.1', 0))
        return probe.getsockname()[1]


class Cluster:
    """A scheduler and its workers as processes, their output in files; stopped at the end."""

    def __init__(self, directory):
        self.directory = directory
        self.address = f'tcp://127.0.0.1:{_free_port()}'
        self.processes = []
        self.scheduler = self._start('scheduler', 'scheduler', '--host', '127.0.0.1', '--port',
                                     self.address.rsplit(':', 1)[1], '--no-dashboard')
        self.workers = [self._start(f'worker{k}', 'worker', self.address, '--nthreads', '1',
                                    '--no-nanny', '--no-dashboard', '--host', '127.0.0.1',
                                    '--death-timeout', '60') for k in range(2)]

    def _start(self, name, *args):
        log = open(self.directory / f'{name}.log', 'w')
        process = subprocess.Popen([str(BIN / 'dask'), *args], stdout=log,
                                   stderr=subprocess.STDOUT, start_new_session=True)
        log.close()
        self.processes.append(process)
        return process

    def wait_ready(self, workers):
        from dask.distributed import Client
        with Client(self.address, timeout=READY_TIMEOUT) as client:
            client.wait_for_workers(workers, timeout=READY_TIMEOUT)
            # every worker imports the package before the study's clock starts
            client.run(lambda: __import__('active_suspension.sim.batch') and None)

    def stop(self):
        for process in self.processes:
            if process.poll() is None:
                process.kill()
        for process in self.processes:
            process.wait(timeout=30)


@pytest.fixture(scope='module')
def cluster(tmp_path_factory):
    cluster = Cluster(tmp_path_factory.mktemp('cluster'))
    try:
        cluster.wait_ready(2)
        yield cluster
    finally:
        cluster.stop()


@pytest.fixture(scope='module')
def one_process_table(tmp_path_factory):
    """Return the study's table computed in this process, without Dask."""
    out = tmp_path_factory.mktemp('one_process')
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(_arguments(out, '--workers', '0')) == 0
    return pq.read_table(out / 'results.parquet')


def _arguments(out, *extra):
    return ['study', str(PAPER), *(f'--vary={v}' for v in VARY), '--out', str(out),
            '--batch-size', '1', '--no-figures', '--no-progress', *extra]


def _study_process(out, cluster):
    log = open(out.parent / f'{out.name}.log', 'a')
    command = [str(BIN / 'suspension'), *_arguments(out, '--scheduler', cluster.address)]
    process = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT)
    log.close()
    return process


def _batch_files(out):
    return sorted((out / 'batches').glob('*.parquet')) if (out / 'batches').is_dir() else []


def _wait_for_batches(out, process, count, timeout=120.0):
    deadline = time.monotonic() + timeout
    while len(_batch_files(out)) < count:
        assert process.poll() is None, 'the study ended before it wrote a batch'
        assert time.monotonic() < deadline, 'no batch written in time'
        time.sleep(0.02)
    return _batch_files(out)


def _rows(paths):
    return sum(pq.read_metadata(path).num_rows for path in paths)


def test_a_killed_worker_loses_no_point(cluster, one_process_table, tmp_path):
    out = tmp_path / 'study'
    process = _study_process(out, cluster)
    written = _wait_for_batches(out, process, 1)
    cluster.workers[0].send_signal(signal.SIGKILL)          # mid-study: it holds batches
    assert process.wait(timeout=180) == 0, (tmp_path / 'study.log').read_text()
    assert cluster.workers[0].wait(timeout=10) == -signal.SIGKILL
    assert len(written) <= POINTS - 4 < len(_batch_files(out))
    table = pq.read_table(out / 'results.parquet')
    assert table.num_rows == POINTS
    assert table.equals(one_process_table)


def test_an_interrupted_study_run_again_computes_only_what_is_missing(
        cluster, one_process_table, tmp_path):
    out = tmp_path / 'study'
    process = _study_process(out, cluster)
    _wait_for_batches(out, process, 2)
    process.send_signal(signal.SIGINT)
    assert process.wait(timeout=60) == 130
    first_log = (tmp_path / 'study.log').read_text()
    assert 'study: interrupted:' in first_log and not (out / 'results.parquet').exists()
    before = {path: os.stat(path).st_mtime_ns for path in _batch_files(out)}
    done = _rows(before)
    assert 2 <= done < POINTS
    again = _study_process(out, cluster)
    assert again.wait(timeout=180) == 0
    log = (tmp_path / 'study.log').read_text()[len(first_log):]
    counted = re.search(r'study: (\d+) points, (\d+) done before, (\d+) to compute', log)
    assert counted and tuple(map(int, counted.groups())) == (POINTS, done, POINTS - done), log
    after = _batch_files(out)
    assert {path: os.stat(path).st_mtime_ns for path in before} == before   # untouched
    assert _rows(set(after) - set(before)) == POINTS - done                # only the rest
    assert pq.read_table(out / 'results.parquet').equals(one_process_table)


def test_a_lost_scheduler_stops_the_study_with_what_it_wrote(cluster, tmp_path):
    # last in this module: it ends the module's cluster
    out = tmp_path / 'study'
    process = _study_process(out, cluster)
    _wait_for_batches(out, process, 1)
    cluster.scheduler.send_signal(signal.SIGKILL)
    assert process.wait(timeout=120) == 3
    log = (tmp_path / 'study.log').read_text()
    written = _rows(_batch_files(out))
    assert re.search(rf'study: stopped: .*: {written} of {POINTS} points computed and written',
                     log), log
    assert 'Traceback' not in log and 1 <= written < POINTS
