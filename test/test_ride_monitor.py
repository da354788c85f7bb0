# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The streaming ride monitor against the batch measures of the same signal, and a closed form.

The monitor (:mod:`active_suspension.metrics.ride`) filters causally at the sampling rate;
at the end of a record its numbers must equal the batch measures of
:mod:`active_suspension.metrics.comfort` with the same causal filter (``oversample=1``) to
rounding, and those ``suspension simulate`` writes (the oversampled filter) within the
causal filter's error: for the sedan over the bump at 1 kHz, 2e-5 on a_w, 6e-5 on VDV,
1.1e-4 on the weighted peak (the bump's edges reach the frequencies where the bilinear
filter is low).

"""

import math
from pathlib import Path

from active_suspension.metrics import comfort_metrics, frequency_weighting, running_rms
from active_suspension.metrics import weight_signal
from active_suspension.metrics.ride import AxleTravel, RIDE_FIELDS, RideMonitor
from active_suspension.metrics.summary import comfort_acceleration
from active_suspension.model.limits import static_axle_loads
from active_suspension.scenario import load_scenario
from active_suspension.sim.offline import run_setup, simulate
import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
AXLES = ('front', 'rear')


@pytest.fixture(scope='module')
def bump_run():
    """Return the sedan over the bump, passive (5 s at 1 kHz), and its static loads."""
    path = REPO / 'config' / 'sedan_bump.yaml'
    run = simulate(path, 'passive')
    return run, static_axle_loads(run_setup(load_scenario(path)).plant.vehicle)


def _stream(run, loads, travel=None):
    columns = run.columns
    _, accel, _ = comfort_acceleration(columns)
    fs = 1.0 / (columns['t'][1] - columns['t'][0])
    monitor = RideMonitor(fs, travel=travel, static_loads=loads)
    # the step means sit between samples k and k + 1: pair each with sample k + 1
    deflection = np.column_stack([columns[f'deflection_{a}'] for a in AXLES])[1:]
    tire = np.column_stack([columns[f'tire_load_{a}'] for a in AXLES])[1:]
    for k in range(accel.size):
        monitor.update(accel[k], deflection[k], tire[k])
    return monitor, accel, fs


def test_end_equals_batch(bump_run):
    """At the end: a_w, VDV, MTVV, peaks, window, travel, tire load equal the batch ones."""
    run, loads = bump_run
    monitor, accel, fs = _stream(run, loads)
    state = monitor.state()
    causal = comfort_metrics('Wk', accel, fs, oversample=1)
    for name, batch in (('a_w', causal.rms), ('vdv', causal.vdv), ('mtvv', causal.mtvv),
                        ('peak_weighted', causal.peak)):
        assert getattr(state, name) == pytest.approx(batch, rel=1e-12), name
    weighted = weight_signal('Wk', accel, fs, oversample=1)
    window = running_rms(weighted, fs)
    # the last window's mean square, to the rounding of the running sum of the ride
    assert abs(state.a_w_window ** 2 - window[-1] ** 2) < 1e-12 * np.max(window) ** 2
    summary = run.summary
    comfort = summary['comfort']
    assert state.a_w == pytest.approx(comfort['a_w'], rel=1e-4)
    assert state.vdv == pytest.approx(comfort['vdv'], rel=2e-4)
    assert state.mtvv == pytest.approx(comfort['mtvv'], rel=1e-4)
    assert state.peak_weighted == pytest.approx(comfort['peak'], rel=5e-4)
    assert state.peak_unweighted == comfort['peak_unweighted']
    for k, axle in enumerate(AXLES):
        travel = summary['travel'][axle]
        assert max(state.extension[k], state.compression[k]) == travel['max_abs']
        total = loads[axle] + run.columns[f'tire_load_{axle}'][1:]
        assert state.min_tire_load[k] == pytest.approx(np.min(total), rel=1e-12)
        assert state.min_tire_load_ratio[k] == pytest.approx(np.min(total) / loads[axle])
    # the bump lifts the sedan's wheels off (the linear model pulls on the road)
    assert max(state.min_tire_load_ratio) < 0.0
    assert set(state.values()) == set(RIDE_FIELDS)


def test_travel_used_against_available(bump_run):
    """Travel used: the larger of extension and compression over what each side has."""
    run, loads = bump_run
    travel = {'front': AxleTravel(compression=0.08, extension=0.05),
              'rear': AxleTravel(compression=math.inf, extension=0.1)}
    state = _stream(run, loads, travel)[0].state()
    front = max(state.extension[0] / 0.05, state.compression[0] / 0.08)
    assert state.travel_used[0] == pytest.approx(front, rel=1e-15)
    assert state.travel_used[1] == pytest.approx(state.extension[1] / 0.1, rel=1e-15)
    assert math.isnan(RideMonitor(1000.0).state().travel_used[0])   # none given


def test_sine_window_is_the_closed_form():
    """A 2 Hz sine: the 1 s window's r.m.s. is |Wk(2 Hz)| A / sqrt(2) once settled."""
    fs, f, amplitude = 1000.0, 2.0, 0.7
    t = np.arange(int(8 * fs)) / fs
    monitor = RideMonitor(fs)
    monitor.update_many(amplitude * np.sin(2 * np.pi * f * t))
    expected = abs(frequency_weighting('Wk', f)) * amplitude / math.sqrt(2.0)
    # bilinear filter at fs/500: 1e-5; the 0.4 Hz high pass has settled to 1e-4 after 8 s
    assert monitor.state().a_w_window == pytest.approx(expected, rel=2e-4)
    assert monitor.state().window_full


def test_bad_sample_refused_unchanged():
    """A non-finite or misshapen sample raises and leaves the monitor as it was."""
    monitor = RideMonitor(100.0, static_loads={'front': 5000.0, 'rear': 5000.0})
    monitor.update(0.3, (0.01, -0.02), (100.0, -200.0))
    before = monitor.state()
    for bad in ((math.nan, (0.0, 0.0), None), (0.1, (0.0, math.inf), None),
                (0.1, (0.0,), None), (0.1, None, (1.0, math.nan))):
        with pytest.raises(ValueError):
            monitor.update(*bad)
        assert repr(monitor.state()) == repr(before)     # nan != nan: compare the text
    with pytest.raises(ValueError, match='static_loads'):
        RideMonitor(100.0).update(0.0, None, (0.0, 0.0))
    with pytest.raises(ValueError, match='window'):
        RideMonitor(100.0, window=0.0)
