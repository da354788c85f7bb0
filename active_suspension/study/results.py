# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
A study's results on disk: batch files keyed by point, then one table.

A study directory holds

===========================  ============================================================
``study.json``               the study as run: scenario, what varies, the points' count
``batches/*.parquet``        each finished batch, written as it completes: per point its
                             key and the metrics of its run
``results.parquet``, ``.csv``  the table: a row per point, in order (``index``, ``point``
                             (the key), ``mode``, every varied parameter, the metrics)
``timeseries/KEY.parquet``   each point's time series (``--keep-timeseries`` only)
===========================  ============================================================

The metrics are a run's ``summary.json`` flattened: ``peak_abs.z_front``, ``comfort.a_w``,
``travel.front.max_abs``, ``tire_load.rear.relative_rms``, ``actuator.total.energy_delivered``,
``limits.tire_contact.front.air_time``, ``loop_delay``, ``law``..., numbers as float64 (a
measure a run does not have is null). The final table is assembled from the batch files by
pyarrow, whatever batches the points ran in, so an interrupted study run again gives the
table of an uninterrupted one.

"""

import json
import os
from pathlib import Path
import uuid

import numpy as np
import pyarrow as pa
import pyarrow.csv as pa_csv
import pyarrow.dataset as pa_dataset
import pyarrow.parquet as pq

#: The summary's blocks in the table's column order; a block not named sorts last.
BLOCKS = ('law', 'loop_delay', 'samples', 'dt', 'duration', 'peak_abs', 'rms', 'comfort',
          'travel', 'tire_load', 'actuator', 'road_power', 'energy', 'limits')
#: Parts of a metric's name in the order they sort (the rest alphabetically).
_PART_ORDER = {name: rank for rank, name in enumerate(
    ('front', 'center', 'rear', 'total', 'z_front', 'z_center', 'z_rear', 'v_front',
     'v_center', 'v_rear', 'pitch'))}
#: What the summary holds that is no measure of the run.
_LEFT_OUT = ('units', 'comfort.weighting')
POINT_COLUMNS = ('index', 'point', 'mode')


def summary_row(summary):
    """Return a run's summary flattened to ``{'block.key...': number, string or None}``."""
    row = {}

    def walk(value, name):
        if name in _LEFT_OUT:
            return
        if isinstance(value, dict):
            for key, inner in value.items():
                walk(inner, f'{name}.{key}' if name else key)
        elif isinstance(value, str) or value is None:
            row[name] = value
        else:
            row[name] = float(value)
    walk(summary, '')
    return row


def metric_order(name):
    """Sort key of a metric column: block (:data:`BLOCKS`), then its parts."""
    parts = name.split('.')
    block = BLOCKS.index(parts[0]) if parts[0] in BLOCKS else len(BLOCKS)
    return (block, [(_PART_ORDER.get(part, len(_PART_ORDER)), part) for part in parts[1:]])


def rows_table(keys, rows):
    """Return the Arrow table of a batch: ``point`` (the keys), then the metric columns."""
    names = sorted({name for row in rows for name in row}, key=metric_order)
    fields = [pa.field('point', pa.string())]
    for name in names:
        kinds = {type(row[name]) for row in rows if row.get(name) is not None}
        fields.append(pa.field(name, pa.string() if str in kinds else pa.float64()))
    schema = pa.schema(fields)
    return pa.Table.from_pylist([{'point': key, **row} for key, row in zip(keys, rows)],
                                schema=schema)


def _write_atomic(table, path, writer):
    temporary = path.with_name(f'.{path.name}.{uuid.uuid4().hex}.tmp')
    writer(table, temporary)
    os.replace(temporary, path)


class StudyStore:
    """
    The directory of a study: what is done, each finished batch, the final table.

    Parameters
    ----------
    directory : path
        Created when missing; batches already in it are kept and counted as done.

    """

    def __init__(self, directory):
        self.directory = Path(directory)
        self.batches = self.directory / 'batches'
        self.timeseries = self.directory / 'timeseries'

    def prepare(self, description):
        """Create the directory and write ``study.json``."""
        self.batches.mkdir(parents=True, exist_ok=True)
        (self.directory / 'study.json').write_text(json.dumps(description, indent=2) + '\n')

    def batch_files(self):
        """Return the finished batch files, by name."""
        return sorted(self.batches.glob('*.parquet')) if self.batches.is_dir() else []

    def done(self):
        """Return the set of point keys in the finished batch files."""
        keys = set()
        for path in self.batch_files():
            keys.update(pq.read_table(path, columns=['point'])['point'].to_pylist())
        return keys

    def write_batch(self, keys, rows, timeseries=None):
        """
        Write one finished batch (atomically: a batch file is whole or absent).

        Parameters
        ----------
        keys : list of str
            The points' keys.
        rows : list of dict
            Their :func:`summary_row`.
        timeseries : list of dict of ndarray, optional
            Their columns, each written to ``timeseries/KEY.parquet`` first.

        Returns
        -------
        Path
            The batch file.

        """
        if timeseries is not None:
            self.timeseries.mkdir(parents=True, exist_ok=True)
            for key, columns in zip(keys, timeseries):
                _write_atomic(pa.table({name: np.asarray(v) for name, v in columns.items()}),
                              self.timeseries / f'{key}.parquet', pq.write_table)
        path = self.batches / f'{keys[0]}-{len(keys)}.parquet'
        _write_atomic(rows_table(keys, rows), path, pq.write_table)
        return path

    def assemble(self, points, varied):
        """
        Build the table of ``points`` from the batch files; write it as Parquet and CSV.

        Parameters
        ----------
        points : list of Point
            In table order; every one must be done.
        varied : list of str
            The varied keys (columns after ``index``, ``point``, ``mode``).

        Returns
        -------
        pyarrow.Table

        Raises
        ------
        KeyError
            When a point has no result.

        """
        files = self.batch_files()
        schemas = [pq.read_schema(path) for path in files]
        schema = pa.unify_schemas(schemas, promote_options='permissive')
        order = ['point'] + sorted((n for n in schema.names if n != 'point'), key=metric_order)
        schema = pa.schema([schema.field(name) for name in order])
        metrics = pa_dataset.dataset([str(path) for path in files], schema=schema,
                                     format='parquet').to_table()
        keys = metrics['point'].to_numpy(zero_copy_only=False)
        unique, first = np.unique(keys, return_index=True)
        metrics = metrics.take(np.sort(first))     # a point written twice counts once
        wanted = [point.key for point in points]
        where = {key: k for k, key in enumerate(metrics['point'].to_pylist())}
        missing = [key for key in wanted if key not in where]
        if missing:
            raise KeyError(f'{len(missing)} points have no result (first {missing[0]})')
        rows = metrics.take(np.array([where[key] for key in wanted], dtype=np.int64))
        columns = {'index': pa.array([p.index for p in points], pa.int64()),
                   'point': rows['point'], 'mode': pa.array([p.mode for p in points])}
        for key in varied:
            columns[key] = pa.array([p.values.get(key) for p in points])
        for name in rows.column_names[1:]:
            columns[name] = rows[name]
        table = pa.table(columns)
        _write_atomic(table, self.directory / 'results.parquet', pq.write_table)
        _write_atomic(table, self.directory / 'results.csv', pa_csv.write_csv)
        return table


def read_results(directory):
    """Read a study's ``results.parquet`` and ``study.json``; return (table, description)."""
    directory = Path(directory)
    description = json.loads((directory / 'study.json').read_text())
    return pq.read_table(directory / 'results.parquet'), description


def is_study(directory):
    """Return whether a directory is a study's (it has ``study.json``)."""
    return (Path(directory) / 'study.json').is_file()
