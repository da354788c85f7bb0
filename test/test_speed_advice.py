# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The speed advice's prediction against scipy on the same linear system, and what it advises.

The prediction (:mod:`active_suspension.metrics.advice`) steps the plant's model for all
candidate speeds at once; ``scipy.signal.lsim`` integrates the continuous model (its own
matrix exponential) with the same held road, one speed at a time, and the package's batch
weighting (the oversampled filter) weights it: the accelerations agree to 1e-9 of their
peak, the comfort measure within 1 % (the causal filter at 500 Hz against the oversampled
one).

"""

from pathlib import Path

from active_suspension.metrics import mtvv
from active_suspension.metrics.advice import AdviceConfig, SpeedAdvisor
from active_suspension.road.profiles import Haversine
from active_suspension.scenario import load_scenario
from active_suspension.sim.offline import run_setup
import numpy as np
import pytest
from scipy import signal

REPO = Path(__file__).resolve().parents[1]
#: A round-top speed hump: 75 mm high, 3.7 m long (the UK's design).
HUMP = {'amplitude': 0.075, 'length': 3.7}
PREVIEW = np.arange(0.0, 30.0, 0.1)


@pytest.fixture(scope='module')
def advisor():
    """Return the sedan's advisor, 2 to 15 m/s."""
    plant = run_setup(load_scenario(REPO / 'config' / 'sedan_bump.yaml')).plant
    return SpeedAdvisor(plant, AdviceConfig(min_speed=2.0, max_speed=15.0, speed_step=0.5))


def _hump(start):
    return Haversine(HUMP['amplitude'], HUMP['length'], start).height(PREVIEW)


def test_prediction_equals_scipy(advisor):
    """The vectorised prediction at 3 speeds equals lsim's, speed by speed."""
    z = _hump(12.0)
    speeds = np.array([2.0, 8.0, 14.0])
    prediction = advisor.predict(PREVIEW, z, speeds)
    x, z_cut, steps = advisor.stretch(PREVIEW, z, speeds)
    _, _, u = advisor.road_inputs(x, z_cut, speeds, steps)
    model, vehicle = advisor.plant.model, advisor.plant.vehicle
    row = (vehicle.a_rear * model.C[model.output_index('v_front')]
           + vehicle.a_front * model.C[model.output_index('v_rear')]) / vehicle.wheelbase
    system = signal.StateSpace(model.A, model.B, row[None, :], np.zeros((1, model.ninputs)))
    dt = advisor.config.dt
    t = np.arange(steps) * dt
    fs = 1.0 / dt
    for i in range(speeds.size):
        x0, *_ = np.linalg.lstsq(model.A, -model.B @ u[0, i], rcond=None)
        assert np.max(np.abs(model.A @ x0 + model.B @ u[0, i])) < 1e-9     # at rest
        _, v_center, _ = signal.lsim(system, u[:, i], t, X0=x0, interp=False)
        accel = np.diff(v_center) / dt
        assert np.max(np.abs(accel - prediction.accel[:, i])) < 1e-9 * np.max(np.abs(accel))
        reference = mtvv('Wk', accel, fs)           # the oversampled batch weighting
        assert prediction.measure[i] == pytest.approx(reference, rel=0.01)
    assert prediction.measure[0] < 0.315 < prediction.measure[-1]


def test_advice_drops_before_the_hump_and_recovers(advisor):
    """Level road: the top speed; a hump ahead: the highest comfortable speed; past it: top."""
    level = advisor.advise(PREVIEW, np.zeros_like(PREVIEW))
    assert level.speed == 15.0 and level.measure == 0.0 and level.comfortable
    ahead = advisor.advise(PREVIEW, _hump(10.0))
    measure = ahead.prediction.measure
    index = int(np.flatnonzero(ahead.prediction.speeds == ahead.speed)[0])
    assert ahead.comfortable and measure[index] <= 0.315 < measure[index + 1]
    assert ahead.speed < 5.0                        # a speed hump: walking pace and a bit
    passed = advisor.advise(PREVIEW, _hump(-HUMP['length'] - 2.0))   # behind the rear axle
    assert passed.speed == 15.0
    # beyond the preview's end nothing is seen
    assert advisor.advise(PREVIEW, _hump(PREVIEW[-1] + 1.0)).speed == 15.0


def test_bad_preview_refused(advisor):
    """A preview with a non-finite point, one point, or x not increasing is refused."""
    for x, z, text in (([0.0, np.nan], [0.0, 0.0], 'non-finite'),
                       ([0.0], [0.0], 'at least 2'), ([0.0, 1.0, 1.0], [0.0] * 3, 'increase')):
        with pytest.raises(ValueError, match=text):
            advisor.advise(np.array(x), np.array(z))
    with pytest.raises(ValueError, match='min_speed'):
        AdviceConfig(min_speed=5.0, max_speed=3.0)
    with pytest.raises(ValueError, match='limit'):
        AdviceConfig(limit=-1.0)
