# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The observer on a known bump, bit-for-bit repeatable noisy runs, the estimators' registry.

The measurement noise floor is keyed by measurement name.

"""

from pathlib import Path

from active_suspension.control.estimators import (
    ESTIMATORS, EstimatorSpec, KalmanEstimator, make_estimator, register_estimator)
from active_suspension.control.parameters import CONTROLLER_PARAMS, ESTIMATOR_PARAMS
from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.model.plant import PlantConfig, VehiclePlant
from active_suspension.model.sensors import (
    by_measurement, check_measurements, MEASUREMENTS, NOISE_FLOOR, NOISE_PARAMETER)
from active_suspension.road import ROAD_PROFILE_PARAMS
from active_suspension.scenario import load_scenario
from active_suspension.sim.closed_loop import (ControllerCore, EstimatorCore, LoopConfig,
                                               PlantCore)
from active_suspension.sim.offline import road_under_axles, simulate
import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / 'config' / 'paper_bump.yaml'
SEDAN = REPO / 'config' / 'sedan_iso_c.yaml'

#: The paper's bump with the observer and realistic IMU and suspension sensors (no road
#: force sensor): 0.01 m/s^2, 0.1 mrad, 0.1 mm, 1 mm/s, 1 N.
OBSERVED_PAPER = {
    'bump_estimator': {'method': 'observer'},
    'suspension_plant': {'sensors.accel_noise': 0.01, 'sensors.pitch_noise': 1e-4,
                         'sensors.pitch_rate_noise': 1e-3, 'sensors.deflection_noise': 1e-4,
                         'sensors.deflection_rate_noise': 1e-3,
                         'sensors.strut_force_noise': 1.0, 'sensors.seed': 3},
}


def _estimates(path, overrides):
    """Run the closed loop step by step; return the true and estimated road forces."""
    scenario = load_scenario(path)
    for node, values in overrides.items():
        scenario.sections.setdefault(node, {}).update(values)
    road, plant_params, estimator, controller = (
        scenario.params(t) for t in (ROAD_PROFILE_PARAMS, PLANT_PARAMS, ESTIMATOR_PARAMS,
                                     CONTROLLER_PARAMS))
    plant = VehiclePlant(PlantConfig.from_params(plant_params))
    loop = LoopConfig.from_params(plant.dt, plant_params, estimator, controller)
    t, height, rate = road_under_axles(road, plant_params['duration'], plant.dt)
    plant_core, estimator_core = PlantCore(plant, loop), EstimatorCore(plant, loop)
    controller_core = ControllerCore(plant, loop, road['speed'])
    true, estimated = [], []
    for k in range(len(t)):
        estimate = estimator_core.step(plant_core.sense(height[k], rate[k]))
        plant_core.actuate(controller_core.step(estimate))
        true.append(plant.inputs(height[k], rate[k], np.zeros(2))[plant.road_columns])
        estimated.append(estimate.road_force)
    lag = loop.sensor_steps + loop.estimator_steps
    return np.array(true)[:len(t) - lag], np.array(estimated)[lag:]


def test_observer_road_force_converges_on_the_paper_bump():
    """
    The observer finds the paper's 100 N bump force from the IMU and suspension alone.

    Compared with the true force of the sample it was computed from (the estimate is
    ``sensor_delay + processing_delay`` = 2 ms late), on each axle: from the 2nd ms on the
    bump |F_hat - F| < 2 % of F = K A = 100 N, over the 20th to the last ms on the bump
    (the steady part) < 1 %, and off the bump, from 30 ms after it to 1 s after, < 1.5 N.
    The body is the first mass (no wheel), so the force shows at once in the body
    acceleration; with the noise above the error is some 0.5 N.
    """
    true, estimated = _estimates(PAPER, OBSERVED_PAPER)
    force = 100.0
    for axle in (0, 1):
        on = np.flatnonzero(true[:, axle] > 0.0)
        assert len(on) == 100                                 # 1 m at 10 m/s, 1 kHz
        error = np.abs(estimated[:, axle] - true[:, axle])
        assert np.max(error[on[1:]]) < 0.02 * force, axle
        assert np.max(error[on[19:]]) < 0.01 * force, axle
        assert np.max(error[on[-1] + 30:on[-1] + 1000]) < 1.5, axle


def test_same_seed_same_noisy_sedan_run_bit_for_bit():
    short = {'suspension_plant': {'duration': 2.0}, 'suspension_controller': {'law': 'lqr'}}
    first = simulate(load_scenario(SEDAN), 'active', short).columns
    second = simulate(load_scenario(SEDAN), 'active', short).columns
    for name in first:
        np.testing.assert_array_equal(first[name], second[name], err_msg=name)
    reseeded = {node: dict(values) for node, values in short.items()}
    reseeded['suspension_plant']['sensors.seed'] = 8
    other = simulate(load_scenario(SEDAN), 'active', reseeded).columns
    assert not np.array_equal(first['F_act_front'], other['F_act_front'])


# --- the registry and the noise floor ---------------------------------------------------

def test_every_registered_method_is_a_choice_of_the_table_with_its_parameter_group():
    method = ESTIMATOR_PARAMS['method']
    assert method.choices == tuple(ESTIMATORS) and method.default in ESTIMATORS
    for name, spec in ESTIMATORS.items():
        assert spec.name == name and f"'{name}' ({spec.summary})" in method.description
        for param in spec.parameters:
            assert ESTIMATOR_PARAMS[param.name] is param, param.name
    assert ESTIMATORS['direct'].reads_road_force and not ESTIMATORS['observer'].reads_road_force


@pytest.mark.parametrize('method', list(ESTIMATORS))
def test_the_registered_factory_is_what_the_loop_runs(method):
    """make_estimator and the closed loop's EstimatorCore give the same estimates."""
    scenario = load_scenario(PAPER)
    scenario.sections.setdefault('bump_estimator', {}).update(
        {'method': method, 'processing_delay': 0.0, 'observer.road_rate': 3e4})
    plant_params, estimator = (scenario.params(t) for t in (PLANT_PARAMS, ESTIMATOR_PARAMS))
    plant = VehiclePlant(PlantConfig.from_params(plant_params))
    loop = LoopConfig.from_params(plant.dt, plant_params, estimator, CONTROLLER_PARAMS.defaults())
    built, core = make_estimator(method, estimator, plant), EstimatorCore(plant, loop)
    rng = np.random.default_rng(5)
    for _ in range(20):
        sample = rng.standard_normal(len(MEASUREMENTS))
        first, second = built.update(sample), core.step(sample)
        np.testing.assert_array_equal(first.to_vector(), second.to_vector())


def test_an_unknown_or_second_method_is_refused_by_name():
    plant = VehiclePlant(PlantConfig.from_params(load_scenario(PAPER).params(PLANT_PARAMS)))
    with pytest.raises(ValueError, match=r"^method: unknown method 'psychic' \(known: direct"):
        make_estimator('psychic', ESTIMATOR_PARAMS.defaults(), plant)
    with pytest.raises(ValueError, match=r"^method: unknown method 'psychic'"):
        KalmanEstimator(plant, 'psychic')
    with pytest.raises(ValueError, match="method 'direct': registered twice"):
        register_estimator(EstimatorSpec('direct', None, 'again', True))


def test_every_measurement_has_its_noise_floor_and_noise_parameter_by_name():
    check_measurements(NOISE_FLOOR, 'NOISE_FLOOR')
    check_measurements(NOISE_PARAMETER, 'NOISE_PARAMETER')
    floor = by_measurement(NOISE_FLOOR, 'NOISE_FLOOR')
    assert floor[MEASUREMENTS.index('accel_z')] == NOISE_FLOOR['accel_z'] == 1e-4
    for name, parameter in NOISE_PARAMETER.items():
        assert parameter in PLANT_PARAMS, name
    without = {name: value for name, value in NOISE_FLOOR.items() if name != 'pitch_rate'}
    with pytest.raises(ValueError, match='^NOISE_FLOOR: no entry for pitch_rate$'):
        by_measurement(without, 'NOISE_FLOOR')
    with pytest.raises(ValueError, match='^NOISE_FLOOR: yaw: not a measurement$'):
        by_measurement(dict(NOISE_FLOOR, yaw=1e-6), 'NOISE_FLOOR')
