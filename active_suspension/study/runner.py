# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
A study's points in batches on Dask, each batch written as it completes.

The points not yet in the study directory are grouped by what a batch shares (mode, law,
estimator; :attr:`~active_suspension.study.spec.Point.group`) and cut into batches of the
batched engine's size, fewer points where that keeps every worker busy (:class:`Batcher`).
One batch is one Dask task,
:func:`compute_batch`, which runs
:func:`~active_suspension.sim.batch.simulate_batch` and returns the summaries as rows; the
client writes each batch file as its result comes in (:class:`~.results.StudyStore`), so a
study stopped anywhere keeps every batch that finished, and a worker that dies has its
tasks run again by Dask on another.

Where the batches run: a ``dask.distributed`` cluster at a scheduler's address, or a
local one started here (``LocalCluster``, one single-threaded worker process per core, or
``workers``); with ``workers=0``, and by default when the points to compute are guessed at
under :data:`IN_PROCESS_SECONDS` of compute in all (less than starting a cluster takes),
in this process.

"""

from collections import deque
from dataclasses import dataclass
import logging
import math
import os
import sys
import time
from typing import List, Optional
import uuid

from active_suspension.study.results import StudyStore, summary_row

#: A study guessed to need less compute than this [s] runs in this process by default: a
#: local cluster of two workers takes about this long to start and import the package here.
IN_PROCESS_SECONDS = 5.0
#: Guess of the compute per step of one point, by mode [s], for where a study runs (the
#: batched engine on one point here: the paper's scenario 2e-5 passive, 1e-4 active).
FIRST_GUESS = {'passive': 2e-5, 'active': 1e-4}
#: How long to try to reach a scheduler given by its address [s].
CONNECT_TIMEOUT = 30.0


@dataclass
class BatchResult:
    """What a batch sends back: its points' keys, summary rows, time series, compute time."""

    keys: List[str]
    rows: List[dict]
    timeseries: Optional[list]
    seconds: float
    point_steps: int


def compute_batch(scenario, points, keep_timeseries=False):
    """
    Run one batch (on a worker): every point of ``points`` (one mode) of ``scenario``.

    Returns
    -------
    BatchResult

    """
    from active_suspension.sim.batch import simulate_batch
    start = time.perf_counter()
    runs = simulate_batch(scenario, [point.overrides for point in points], points[0].mode,
                          keep_columns=keep_timeseries)
    seconds = time.perf_counter() - start
    return BatchResult([point.key for point in points],
                       [summary_row(run.summary) for run in runs],
                       [run.columns for run in runs] if keep_timeseries else None,
                       seconds, sum(point.steps for point in points))


class Batcher:
    """
    Cuts the points to compute into batches the batched engine runs efficiently.

    ``simulate_batch`` steps up to :data:`~active_suspension.sim.batch.BATCH_POINTS` points
    at once and its cost per point falls with the batch up to there (numpy calls on rows of
    every point: their overhead shared), so a batch is that many points, and at most
    ``ceil(remaining / (2 parallel))``, half of what is left per worker thread, so every
    worker has work to the end (the last batches small), and at most
    :data:`BATCH_POINT_STEPS` point-steps (long points make smaller batches: the engine's
    memory grows with them).

    Parameters
    ----------
    points : list of Point
        To compute, in table order; grouped by ``Point.group``, groups in order of their
        first point.
    size : int, optional
        Points per batch, instead of the engine's size.

    """

    def __init__(self, points, size=None):
        self.groups = {}
        for point in points:
            self.groups.setdefault(point.group, deque()).append(point)
        self.size = size
        self.remaining = len(points)

    def next_batch(self, parallel=1):
        """Return the next batch (a list of points of one group), or None when none is left."""
        while self.groups:
            group, queue = next(iter(self.groups.items()))
            if queue:
                break
            del self.groups[group]
        else:
            return None
        size = self.size or batch_points(self.remaining, parallel)
        batch, steps = [], 0
        while queue and len(batch) < size:
            # the engine's memory grows with the point-steps of a batch: long points make
            # smaller batches (not a size given)
            if batch and self.size is None and steps + queue[0].steps > BATCH_POINT_STEPS:
                break
            steps += queue[0].steps
            batch.append(queue.popleft())
        self.remaining -= len(batch)
        return batch

    def guess_seconds(self, points):
        """Return the compute the points are guessed to need, by the first guesses [s]."""
        return sum(FIRST_GUESS[point.mode] * point.steps for point in points)


#: Most point-steps in a batch the runner sizes: BATCH_POINTS points of 10 s at 1 kHz (about
#: 0.8 GB of the engine's workspace and 1.2 GB of runs here); points of 120 s go 21 a batch.
BATCH_POINT_STEPS = 256 * 10_001


def batch_points(remaining, parallel):
    """Return the size of the next batch, ``min(BATCH_POINTS, ceil(remaining / (2 parallel)))``."""
    from active_suspension.sim.batch import BATCH_POINTS
    return max(1, min(BATCH_POINTS, math.ceil(remaining / (2 * max(1, parallel)))))


def cores():
    """Return the cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:      # not on Linux
        return os.cpu_count() or 1


class StudyInterrupted(Exception):
    """The study stopped before its end (Ctrl-C); what finished is written."""


class StudyStopped(Exception):
    """The cluster failed the study (a lost scheduler, a batch that killed its workers)."""


def unique_points(points):
    """Return the points to compute: one per key (points with the same scenario run once)."""
    seen, unique = set(), []
    for point in points:
        if point.key not in seen:
            seen.add(point.key)
            unique.append(point)
    return unique


def run_points(scenario, todo, store, scheduler=None, workers=None, batch_size=None,
               keep_timeseries=False, progress=None, log=print):
    """
    Compute ``todo`` (points not in ``store``), writing each batch as it completes.

    Parameters
    ----------
    scenario : Scenario
        The study's scenario file, loaded (sent with every batch).
    todo : list of Point
        One per key.
    store : StudyStore
        Where each finished batch is written.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://HOST:8786``).
    workers : int, optional
        Workers of the local cluster; 0: in this process; None: one per core, or in this
        process for a study guessed under :data:`IN_PROCESS_SECONDS`.
    batch_size : int, optional
        Points per batch instead of the engine's size (:class:`Batcher`).
    keep_timeseries : bool
        Also write each point's time series.
    progress : callable, optional
        Called with each batch written (its :class:`BatchResult`: keys, rows).
    log : callable
        For the lines that say where the study runs.

    Returns
    -------
    int
        Batches computed.

    Raises
    ------
    StudyInterrupted
        On KeyboardInterrupt; every batch that finished before is written.
    StudyStopped
        When the cluster fails: the scheduler is lost or cannot be reached, or Dask gave up
        on a batch whose workers died (``KilledWorker``); what finished is written.

    """
    batcher = Batcher(todo, size=batch_size)
    if scheduler is None and (workers == 0 or (workers is None and
                                               batcher.guess_seconds(todo) < IN_PROCESS_SECONDS)):
        log('study: in this process')
        return _in_process(scenario, batcher, store, keep_timeseries, progress)
    return _on_dask(scenario, batcher, store, scheduler, workers, keep_timeseries, progress,
                    log)


def _write(store, result, progress):
    store.write_batch(result.keys, result.rows, result.timeseries)
    if progress is not None:
        progress(result)


def _in_process(scenario, batcher, store, keep_timeseries, progress):
    count = 0
    try:
        while True:
            batch = batcher.next_batch()
            if batch is None:
                return count
            _write(store, compute_batch(scenario, batch, keep_timeseries), progress)
            count += 1
    except KeyboardInterrupt:
        raise StudyInterrupted() from None


def _cluster_failures():
    """Return the exceptions that mean the cluster, not a batch's own code, failed."""
    from concurrent.futures import CancelledError
    from distributed.scheduler import KilledWorker
    return (KilledWorker, CancelledError, OSError, TimeoutError)


class _QuietDistributed:
    """Keep distributed's own log (a reconnect's traceback) off the terminal until closed."""

    def __init__(self):
        names = ['distributed'] + [name for name in logging.root.manager.loggerDict
                                   if name.startswith('distributed.')]
        self.levels = {name: logging.getLogger(name).level for name in names}
        for name in names:
            logging.getLogger(name).setLevel(logging.CRITICAL)

    def close(self):
        for name, level in self.levels.items():
            logging.getLogger(name).setLevel(level)


def _on_dask(scenario, batcher, store, scheduler, workers, keep_timeseries, progress, log):
    from dask.distributed import as_completed, Client, LocalCluster
    failures = _cluster_failures()
    quiet = _QuietDistributed()      # the study says in one line what failed
    cluster = client = None
    try:
        if scheduler is None:
            cluster = LocalCluster(n_workers=workers or cores(), threads_per_worker=1,
                                   processes=True, dashboard_address=None,
                                   silence_logs=logging.ERROR)
            client = Client(cluster)
        else:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT)
        parallel = max(1, sum(client.nthreads().values()))
        log(f'study: on {"a local Dask cluster" if cluster else client.scheduler.address}, '
            f'{len(client.nthreads())} workers, {parallel} threads')
        return _submit_all(client, as_completed, scenario, batcher, store, parallel,
                           keep_timeseries, progress)
    except KeyboardInterrupt:
        raise StudyInterrupted() from None
    except failures as error:
        text = ' '.join(f'{type(error).__name__}: {error}'.split()).rstrip(':')
        raise StudyStopped(text) from None
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
        quiet.close()


def _submit_all(client, as_completed, scenario, batcher, store, parallel, keep_timeseries,
                progress):
    """Keep two batches per thread in flight; write each result as it comes."""
    pending = as_completed()
    count = 0

    def submit():
        batch = batcher.next_batch(parallel)
        if batch is not None:
            future = client.submit(compute_batch, scenario, batch, keep_timeseries,
                                   key=f'study-batch-{batch[0].key}-{uuid.uuid4().hex[:8]}',
                                   pure=False)
            pending.add(future)

    try:
        for _ in range(2 * parallel):
            submit()
        for future in pending:
            result = future.result()
            future.release()
            _write(store, result, progress)
            count += 1
            submit()
        return count
    finally:
        for future in list(pending.futures):
            future.cancel()


def run_study(scenario, points, varied, directory, description, scheduler=None, workers=None,
              batch_size=None, keep_timeseries=False, progress=True, log=print,
              on_batch=None):
    """
    Run a study into ``directory``: the points not done yet, then the table of all.

    Parameters
    ----------
    scenario : Scenario
        The study's scenario file, loaded.
    points : list of Point
        Every point of the study (:func:`~active_suspension.study.spec.build_points`).
    varied : list of str
        The varied keys, the table's parameter columns.
    directory : path
        The study directory (:class:`~active_suspension.study.results.StudyStore`); its
        finished batches count as done.
    description : dict
        Written as ``study.json``.
    scheduler, workers, batch_size, keep_timeseries
        As for :func:`run_points`.
    progress : bool
        Show a progress bar (tqdm, on standard error): points done, points per second,
        time left.
    log : callable
        Takes the lines that say what runs: ``study: N points, D done before, T to
        compute``, where, and the end.
    on_batch : callable, optional
        Called with the keys and summary rows of each batch as it is written (how
        ``suspension sweep`` prints its rows as they come).

    Returns
    -------
    pyarrow.Table
        The table (also written as ``results.parquet`` and ``results.csv``).

    Raises
    ------
    StudyInterrupted
        Stopped by Ctrl-C; the finished batches are written, the table is not.
    StudyStopped
        The cluster failed; likewise.

    """
    store = StudyStore(directory)
    store.prepare({**description, 'varied': list(varied), 'points': len(points)})
    done = store.done()
    todo = unique_points([point for point in points if point.key not in done])
    log(f'study: {len(points)} points, {sum(p.key in done for p in points)} done before, '
        f'{len(todo)} to compute')
    start = time.perf_counter()
    batches = 0
    if todo:
        from tqdm import tqdm
        bar = tqdm(total=len(todo), unit='point', desc='study', file=sys.stderr,
                   disable=not progress, mininterval=0.5, smoothing=0.1)

        def advance(result):
            bar.update(len(result.keys))
            if on_batch is not None:
                on_batch(result.keys, result.rows)
        try:
            batches = run_points(scenario, todo, store, scheduler, workers, batch_size,
                                 keep_timeseries, advance, log)
        except (StudyInterrupted, StudyStopped) as error:
            bar.close()
            why = f'stopped: {error}' if isinstance(error, StudyStopped) else 'interrupted'
            log(f'study: {why}: {len(store.done() & {p.key for p in todo})} of {len(todo)} '
                f'points computed and written to {store.batches}; the same command again '
                'computes the rest')
            raise
        bar.close()
    elapsed = time.perf_counter() - start
    table = store.assemble(points, varied)
    rate = f', {len(todo) / elapsed:.3g} points/s' if todo and elapsed > 0 else ''
    log(f'study: computed {len(todo)} points in {batches} batches in {elapsed:.1f} s{rate} '
        f'-> {store.directory / "results.parquet"}, {store.directory / "results.csv"}')
    return table
