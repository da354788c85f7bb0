# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The inputs of a report, read into one shape: a run's columns over time, or a delay sweep.

An input is

* a rosbag2 bag (a directory with ``metadata.yaml``, MCAP or sqlite3 storage, written by the
  ``recorder`` node, by ``ros2 bag record`` or by any rosbag2 writer), or one of its storage
  files; :mod:`active_suspension.report.bag` (below this module) reads its topics;
* an offline run directory (``timeseries.csv`` + ``summary.json`` of ``suspension simulate``),
  or the directory of ``suspension simulate --mode both`` (its ``passive`` and ``active``
  runs);
* a delay sweep: ``sweep.csv`` of ``suspension sweep``, or its directory.

Every run's columns then go through
:func:`~active_suspension.metrics.summary.complete_columns`, which derives what the input
lacks (a bag's acceleration, deflection, powers; an offline run lacks nothing). A run's mode
(passive or active) comes from its summary (offline), from the actuator force being zero
throughout or not (bag), or else from the input's name (``passive``, ``active``).

"""

import csv
from dataclasses import dataclass, field
import json
from pathlib import Path
import re
from typing import Dict, Optional

from active_suspension.metrics.summary import complete_columns
from active_suspension.report.bag import bag_columns, BagError, loop_latency, read_topics
from active_suspension.ros.deserialize import MessageDecoder
from active_suspension.vehicle import AXLES
import numpy as np


class ReportError(ValueError):
    """An input that cannot be reported; names the input and the problem."""


@dataclass
class RunData:
    """
    One run, ready for the metrics.

    Attributes
    ----------
    label : str
        Short name shown in tables and legends (from the input's path).
    path : Path
        The input.
    kind : str
        ``'offline'`` or ``'bag'``.
    mode : str
        ``'passive'``, ``'active'`` or ``'unknown'``.
    columns : dict of str -> ndarray
        Time series on one time base, the columns of
        :mod:`active_suspension.metrics.summary` (``t``, ``z_front``, ``v_front``,
        ``P_front``, ``F_act_front``, ...) [SI].
    summary : dict
        The offline run's ``summary.json`` (empty for a bag).
    latency : dict, optional
        What :func:`bag.loop_latency` measures of a bag's stamps and recording times: the
        loop latency of a realtime run only (see ``clock_mode``).
    clock_mode : str, optional
        A bag's: ``'lockstep'`` when it holds ``/clock`` (the lockstep plant publishes it;
        the recording times are then simulated time, when the recorder received each
        message: transport and scheduling, not loop time), else ``'realtime'``.
    notes : list of str
        Where columns came from, what was missing.

    """

    label: str
    path: Path
    kind: str
    mode: str
    columns: Dict[str, np.ndarray]
    summary: Dict[str, object] = field(default_factory=dict)
    latency: Optional[Dict[str, object]] = None
    notes: list = field(default_factory=list)
    topics: Dict[str, int] = field(default_factory=dict)
    clock_mode: Optional[str] = None

    @property
    def loop_latency(self):
        """Return the loop latencies of a realtime bag, None otherwise (lockstep, offline)."""
        return self.latency if self.clock_mode == 'realtime' else None


@dataclass
class SweepData:
    """
    A loop-delay sweep: improvement factors (passive / active peak |z|) per point.

    Attributes
    ----------
    delays : ndarray
        Loop delays [s].
    factors : dict of str -> ndarray
        Point (``'z_front'``, ...) -> improvement factor at each delay [-].

    """

    label: str
    path: Path
    delays: np.ndarray
    factors: Dict[str, np.ndarray]


def mode_from_name(path):
    """Return ``'passive'`` or ``'active'`` when the path's last part says so, else None."""
    words = set(re.split(r'[^a-z]+', Path(path).name.lower()))
    found = words & {'passive', 'active'}
    return found.pop() if len(found) == 1 else None


def read_timeseries(path):
    """
    Read an offline run's ``timeseries.csv`` into columns (units stripped from the header).

    Raises
    ------
    ReportError
        When the file has no rows or a malformed header.

    """
    path = Path(path)
    with open(path, newline='') as stream:
        rows = list(csv.reader(stream))
    if len(rows) < 2:
        raise ReportError(f'{path}: no samples')
    names = [re.sub(r'\s*\[.*\]\s*$', '', name).strip() for name in rows[0]]
    try:
        data = np.array(rows[1:], dtype=float)
    except ValueError as error:
        raise ReportError(f'{path}: not a table of numbers ({error})') from None
    if data.shape[1] != len(names) or 't' not in names:
        raise ReportError(f'{path}: expected a header with t and one name per column')
    return {name: data[:, k] for k, name in enumerate(names)}


def static_loads(run):
    """
    Return the static tire load per axle [N] of a run, or None when it does not say.

    An offline run's ``summary.json`` holds them in its ``tire_load`` block
    (``static_load``); a bag does not carry the vehicle's masses.

    """
    block = run.summary.get('tire_load') or {}
    loads = {axle: block[axle].get('static_load') for axle in AXLES if axle in block}
    return loads if loads and all(v is not None for v in loads.values()) else None


def load_offline(directory, label=None):
    """Read an offline run directory (``timeseries.csv`` and ``summary.json``)."""
    directory = Path(directory)
    columns = read_timeseries(directory / 'timeseries.csv')
    summary_path = directory / 'summary.json'
    summary = json.loads(summary_path.read_text()) if summary_path.exists() else {}
    if summary.get('law') == 'passive':
        mode = 'passive'
    elif 'law' in summary:
        mode = 'active'
    else:
        mode = mode_from_name(directory) or 'unknown'
    return RunData(label or directory.name, directory, 'offline', mode, columns, summary,
                   topics={'timeseries.csv': len(columns['t'])})


def read_sweep(path, label=None):
    """Read ``sweep.csv`` of ``suspension sweep``: loop delay [s], factor per point."""
    path = Path(path)
    with open(path, newline='') as stream:
        rows = [row for row in csv.reader(stream) if row]
    if len(rows) < 2:
        raise ReportError(f'{path}: no sweep rows')
    header = rows[0]
    points = [name.split()[-1] for name in header[1:]]
    try:
        data = np.array(rows[1:], dtype=float)
    except ValueError as error:
        raise ReportError(f'{path}: not a table of numbers ({error})') from None
    factors = {point: data[:, k + 1] for k, point in enumerate(points)}
    return SweepData(label or path.parent.name, path, data[:, 0], factors)


def load_bag(path, namespace=None, decoder=None, label=None):
    """
    Read a bag (:mod:`active_suspension.report.bag`) into a :class:`RunData`.

    The mode is ``'passive'`` when the actuator force is zero throughout (or there is no
    actuator topic and the bag's name does not say ``active``), ``'active'`` otherwise.

    Raises
    ------
    ReportError
        Naming the bag, when it cannot be read or holds no ``suspension/state``.

    """
    path = Path(path)
    decoder = decoder or MessageDecoder()
    try:
        series, counts = read_topics(path, namespace=namespace, decoder=decoder)
        columns, notes = bag_columns(series)
    except BagError as error:
        raise ReportError(f'{path}: {error}') from None
    forces = [columns[f'F_act_{axle}'] for axle in AXLES if f'F_act_{axle}' in columns]
    if forces:
        mode = 'active' if any(np.any(f != 0.0) for f in forces) else 'passive'
    else:
        mode = mode_from_name(path) or 'passive'
        notes.append(f'no actuator topic: mode {mode} from the name')
    backends = sorted({decoder.backend(s.msgtype) for s in series.values()} - {None})
    notes.append(f'deserialized with {", ".join(backends)}')
    return RunData(label or path.name, path, 'bag', mode, columns, latency=loop_latency(series),
                   notes=notes, topics=counts, clock_mode=clock_mode(counts))


def clock_mode(topics):
    """
    Return a bag's clock mode from its topics: ``'lockstep'`` with ``/clock``, else realtime.

    Only the lockstep plant publishes ``/clock`` (a namespaced graph's ``/car1/clock`` when
    remapped); a realtime run follows the wall clock and publishes none.

    """
    clocked = any(topic == '/clock' or topic.endswith('/clock') for topic, count in
                  topics.items() if count)
    return 'lockstep' if clocked else 'realtime'


def complete(run, wheelbase=None):
    """
    Derive the columns ``run`` lacks (:func:`~active_suspension.metrics.summary.complete_columns`).

    Each derived column is named in the run's notes, and a run left without a pitch says so.

    Raises
    ------
    ReportError
        Naming the input, when its time base is not evenly spaced.

    """
    try:
        run.columns, derived = complete_columns(run.columns, wheelbase)
    except ValueError as error:
        raise ReportError(f'{run.path}: {error}') from None
    run.notes += [f'derived {line}' for line in derived]
    if 'pitch' not in run.columns:
        run.notes.append('no pitch: no pitch joint, no IMU and no wheelbase given')
    return run


def _is_bag(path):
    # or the MCAP file a killed recorder left without metadata.yaml (report/repair.py)
    return (path / 'metadata.yaml').exists() or any(path.glob('*.mcap'))


def load_inputs(paths, namespace=None, wheelbase=None):
    """
    Read every input; return (runs, sweeps).

    Parameters
    ----------
    paths : sequence of path
        Bags, offline run directories, ``suspension simulate --mode both`` directories,
        sweeps (see the module's description).
    namespace : str, optional
        For bags holding several vehicles: the namespace of the one to report
        (``'/car1'``).
    wheelbase : float, optional
        For runs without pitch (a bag with no pitch joint and no IMU): the pitch is then
        ``(z_rear - z_front) / wheelbase`` [m].

    Raises
    ------
    ReportError
        For an input that is none of these, naming it.

    """
    runs, sweeps = [], []
    for given in paths:
        path = Path(given)
        if path.is_file() and path.name.endswith('.csv') and path.name.startswith('sweep'):
            sweeps.append(read_sweep(path))
        elif path.is_file() and _is_bag(path.parent):
            runs.append(load_bag(path.parent, namespace=namespace))
        elif not path.is_dir():
            raise ReportError(f'{path}: no such bag, run directory or sweep.csv')
        elif _is_bag(path):
            runs.append(load_bag(path, namespace=namespace))
        elif (path / 'timeseries.csv').exists():
            runs.append(load_offline(path))
        elif (path / 'sweep.csv').exists():
            sweeps.append(read_sweep(path / 'sweep.csv'))
        elif all((path / mode / 'timeseries.csv').exists() for mode in ('passive', 'active')):
            for mode in ('passive', 'active'):
                runs.append(load_offline(path / mode, label=f'{path.name}/{mode}'))
        else:
            raise ReportError(f'{path}: not a bag (no metadata.yaml), an offline run (no '
                              'timeseries.csv) or a sweep (no sweep.csv)')
    _unique_labels(runs)
    return [complete(run, wheelbase) for run in runs], sweeps


def _unique_labels(runs):
    seen = {}
    for run in runs:
        seen.setdefault(run.label, []).append(run)
    for label, same in seen.items():
        if len(same) > 1:
            for run in same:
                run.label = f'{run.path.parent.name}/{run.path.name}'
