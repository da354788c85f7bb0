# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The offline simulator: one scenario file in, a time series and a summary out.

It reads the same sections of the scenario file as the nodes (road_profile and
suspension_plant) with the same parameter tables, and follows the plant's step semantics
(:mod:`active_suspension.model.limits`).

"""

import csv
import dataclasses
from dataclasses import dataclass, field
import json
from pathlib import Path
from typing import Dict

from active_suspension.control.delay import DelayError
from active_suspension.control.parameters import CONTROLLER_PARAMS, ESTIMATOR_PARAMS
from active_suspension.control.preview import preview_buffer, uses_perception
from active_suspension.metrics.summary import (COLUMNS, LIMIT_COLUMNS, summarize, TIRE_COLUMNS,
                                               UNITS, WHEEL_COLUMNS)
from active_suspension.model.limits import HybridResponse, LimitStepper, static_axle_loads
from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.model.plant import PlantConfig, VehiclePlant
from active_suspension.model.road_input import (configured_road, road_problem, RoadInput,
                                                RoadResponse)
from active_suspension.road import AxleSampler, profile_from_params, ROAD_PROFILE_PARAMS
from active_suspension.road.perception import PerceptionSensor
from active_suspension.scenario import load_scenario, Scenario, ScenarioError
from active_suspension.sim.closed_loop import LoopConfig, PreviewFeed, run_closed_loop
from active_suspension.vehicle import AXLES
import numpy as np

__all__ = ['check_consistency', 'compare', 'finish_run', 'limited_response', 'plant_road',
           'preview_feed', 'road_under_axles', 'Run', 'run_setup', 'RunSetup', 'simulate',
           'state_columns', 'static_axle_loads']


@dataclass
class Run:
    """
    An offline run: columns over time and its summary.

    Attributes
    ----------
    columns : dict of str -> ndarray
        The time series (the columns of :mod:`active_suspension.metrics.summary`).
    summary : dict
        :func:`~active_suspension.metrics.summary.summarize` of the columns, and the run's
        ``loop_delay`` [s] and ``law`` (JSON-ready).

    """

    mode: str
    columns: Dict[str, np.ndarray]
    summary: Dict[str, object] = field(default_factory=dict)

    def write(self, directory):
        """Write ``timeseries.csv`` and ``summary.json`` into ``directory``."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        names = list(self.columns)
        with open(directory / 'timeseries.csv', 'w', newline='') as stream:
            writer = csv.writer(stream)
            writer.writerow([f'{n} [{UNITS[n]}]' if UNITS[n] else n for n in names])
            data = np.column_stack([self.columns[n] for n in names])
            writer.writerows(data.tolist())
        (directory / 'summary.json').write_text(json.dumps(self.summary, indent=2) + '\n')


def road_under_axles(road_params, duration, dt):
    """
    Road height and rate under (front, rear) at the samples ``t = k dt``.

    Returns
    -------
    t, height, rate : ndarray
        ``t`` shape (T,), ``height`` and ``rate`` shape (T, 2).

    """
    steps = int(round(duration / dt)) + 1
    t = np.arange(steps) * dt
    speed = road_params['speed']
    distance = road_params['initial_distance'] + speed * t
    sampler = AxleSampler(profile_from_params(road_params), road_params['wheelbase'])
    height, rate = sampler.sample(distance, speed)
    return t, height.T, rate.T


def plant_road(plant: VehiclePlant, road_params, duration) -> RoadInput:
    """Return the road of a run of ``plant`` (validated road_profile parameters)."""
    return configured_road(plant, road_params, duration)


def check_consistency(scenario: Scenario, road_params, plant_params, controller_params=None):
    """Refuse a scenario whose sections contradict each other, naming both keys."""
    problem = road_problem(road_params, plant_params)
    if problem is not None:
        raise scenario.error('road_profile', *problem)
    if controller_params is None or not uses_perception(controller_params):
        return
    if not road_params['perception.enabled']:
        raise scenario.error('suspension_controller', 'preview.front_source',
                             'a perception source reads road/preview, but '
                             'road_profile.perception.enabled is false')
    if road_params['perception.front_offset'] != plant_params['vehicle.a_front']:
        raise scenario.error('road_profile', 'perception.front_offset',
                             f"{road_params['perception.front_offset']:g} m is not "
                             'suspension_plant.vehicle.a_front '
                             f"({plant_params['vehicle.a_front']:g} m)")
    if road_params['speed_source'] != 'parameter':
        raise scenario.error('road_profile', 'speed_source',
                             'offline, road/preview needs speed_source parameter')


def preview_feed(setup):
    """
    Return the :class:`~active_suspension.sim.closed_loop.PreviewFeed` of a run, or None.

    None unless the controller's law reads ``road/preview``; then the road sensor of the
    road_profile section (:class:`~active_suspension.road.perception.PerceptionSensor`)
    with the front axle at ``initial_distance + speed t``, as the road_profile node
    computes it, into the controller's buffer (latency: the sensor's, as in lockstep).

    """
    controller, road = setup.controller_params, setup.road_params
    if not uses_perception(controller):
        return None
    sensor = PerceptionSensor(profile_from_params(road), road)
    start, speed = road['initial_distance'], road['speed']
    buffer = preview_buffer(controller, road['perception.latency'], speed, road['wheelbase'])
    return PreviewFeed(sensor, lambda t: start + speed * t, buffer,
                       setup.plant_params['rate_hz'])


def simulate(scenario, mode='passive', overrides=None):
    """
    Run a scenario offline.

    Parameters
    ----------
    scenario : Scenario or path
        The scenario, or its file.
    mode : {'passive', 'active'}
        ``'passive'``: zero actuator force (the active system OFF); ``'active'``: the
        scenario's estimator and controller in the loop, switched ON.
    overrides : dict, optional
        Node name -> {parameter: value} applied over the file (for sweeps); the scenario
        given is not changed.

    Returns
    -------
    Run

    """
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    if mode not in ('passive', 'active'):
        raise ValueError(f'mode {mode!r}: expected passive or active')
    setup = run_setup(scenario, overrides)
    plant, loop, road_params = setup.plant, setup.loop, setup.road_params
    road = plant_road(plant, road_params, setup.plant_params['duration'])
    t, height = road.t, road.height
    if mode == 'passive':
        response = passive_response(plant, road)
        if plant.limits is not None:
            response = limited_response(plant, response, road)
        counts = {'steps': len(t), 'actuator': None}
        if isinstance(response, HybridResponse):
            counts.update(response.counts)
    else:
        loop = dataclasses.replace(loop, active=True)
        response = run_closed_loop(plant, road, loop, speed=road_params['speed'],
                                   previews=preview_feed(setup))
        counts = response.counts
    return finish_run(plant, loop, response, height, counts, mode,
                      setup.controller_params['law'])


@dataclass
class RunSetup:
    """A scenario's validated sections, its plant and its loop, as a run reads them."""

    road_params: dict
    plant_params: dict
    controller_params: dict
    plant: VehiclePlant
    loop: LoopConfig


def run_setup(scenario: Scenario, overrides=None, plants=None) -> RunSetup:
    """
    Read a run of ``scenario`` with ``overrides`` (node -> {parameter: value}) over it.

    Every section is validated with its node's table and the sections checked against each
    other (:class:`ScenarioError` naming the file and key). ``plants`` (a dict by
    :class:`PlantConfig`), when given, shares one plant between equal configurations.

    """
    if overrides:
        sections = {node: dict(values) for node, values in scenario.sections.items()}
        for node, values in overrides.items():
            sections[node] = {**sections.get(node, {}), **values}
        scenario = dataclasses.replace(scenario, sections=sections)
    road_params = scenario.params(ROAD_PROFILE_PARAMS)
    plant_params = scenario.params(PLANT_PARAMS)
    estimator_params = scenario.params(ESTIMATOR_PARAMS)
    controller_params = scenario.params(CONTROLLER_PARAMS)
    check_consistency(scenario, road_params, plant_params, controller_params)
    config = PlantConfig.from_params(plant_params)
    plant = None if plants is None else plants.get(config)
    if plant is None:
        plant = VehiclePlant(config)
        if plants is not None:
            plants[config] = plant
    try:
        loop = LoopConfig.from_params(plant.dt, plant_params, estimator_params,
                                      controller_params, source=str(scenario.path))
    except DelayError as error:
        raise ScenarioError(str(error)) from None
    return RunSetup(road_params, plant_params, controller_params, plant, loop)


def finish_run(plant, loop, response, road_height, counts, mode, law, columns=None) -> Run:
    """
    Return the :class:`Run` of a response: its columns, actuator flags and summary.

    ``columns``, when given, are the response's :func:`state_columns` (computed with
    others, :mod:`active_suspension.sim.batch_columns`); they are used as they are.

    """
    t = response.t
    if columns is None:
        columns = state_columns(plant, response, road_height)
    if np.isfinite(loop.max_force) or np.isfinite(loop.max_rate):
        for k, axle in enumerate(AXLES):
            for name in ('saturated', 'rate_limited'):
                flags = getattr(response, name, None)
                columns[f'{name}_{axle}'] = (np.zeros(len(t)) if flags is None
                                             else flags[:, k].astype(float))
    summary = summarize(columns, static_axle_loads(plant.vehicle), counts)
    summary['loop_delay'] = loop.loop_steps * plant.dt
    summary['law'] = law if mode == 'active' else 'passive'
    if counts and counts.get('preview'):
        summary['preview'] = counts['preview']
    return Run(mode, columns, summary)


def passive_response(plant: VehiclePlant, road: RoadInput):
    """Return the response of ``plant`` to ``road`` with zero actuator force (no limits)."""
    u = plant.inputs(road.height, road.rate, np.zeros_like(road.height))
    response = plant.discrete.forced_response(road.forcing, u)
    return RoadResponse(response.t, response.x, u, plant, road)


def limited_response(plant: VehiclePlant, response, road=None):
    """
    Redo a linear response of ``plant`` with its physical limits, from the first step one acts.

    Returns
    -------
    HybridResponse
        Equal to ``response`` (bit for bit) up to the first step where a guard of the
        linear (nominal) mode fails, at its start or its end; from there stepped by a
        :class:`~active_suspension.model.limits.LimitStepper`.

    """
    limits = plant.limits
    x, u = response.x, response.u
    steps = len(x)
    bad = ~limits.nominal_holds(x, u)
    u_end = u[:-1].copy()
    if road is not None:
        u_end[:, plant.road_columns] = road.end_inputs()[:-1]
    bad[:-1] |= ~limits.nominal_holds(x[1:], u_end)
    first = int(np.argmax(bad)) if np.any(bad) else steps
    stepper = LimitStepper(limits, record=True, step_index=first)
    if first < steps:
        x = x.copy()
        state = x[first]
        for k in range(first, steps):
            state = (stepper.step(state, u[k]) if road is None else
                     stepper.step(state, u[k], road.forcing[k], road.step_pieces(k, plant.dt)))
            if k + 1 < steps:
                x[k + 1] = state
    linear = RoadResponse(response.t, x, u, plant, road).step_work() if road else None
    return HybridResponse(response.t, x, u, plant.model, plant.discrete, limits, stepper,
                          linear_work=linear)


def compare(passive: Run, active: Run):
    """
    Return the active / passive ratios of the summary's measures (smaller is better).

    Returns
    -------
    dict
        ``peak_abs`` and ``rms`` per column (as in the summary), ``comfort`` (Wk-weighted
        r.m.s. and VDV of ``a_center``, its peak and r.m.s.), ``travel`` and ``tire_load``
        per axle and measure. A ratio is None where the passive value is zero (the passive
        actuator's force and energy, so the ``actuator`` block has no ratios).

    """
    ratios = {}
    for measure in ('peak_abs', 'rms', 'comfort'):
        ratios[measure] = _ratios(passive.summary[measure], active.summary[measure])
    for measure in ('travel', 'tire_load'):
        if measure in passive.summary and measure in active.summary:
            ratios[measure] = {axle: _ratios(value, active.summary[measure][axle])
                               for axle, value in passive.summary[measure].items()}
    return ratios


def _ratios(passive, active):
    return {name: (active[name] / value if value else None)
            for name, value in passive.items() if isinstance(value, (int, float))}


def state_columns(plant: VehiclePlant, response, road_height):
    """
    Compute the time-series columns of a response of ``plant``.

    Returns
    -------
    dict of str -> ndarray
        The ``COLUMNS`` of :mod:`active_suspension.metrics.summary`, the ``WHEEL_COLUMNS``
        of the axles with a wheel, the ``TIRE_COLUMNS`` when both axles have wheels, and
        with physical limits the ``LIMIT_COLUMNS``.

    Notes
    -----
    ``a_center`` is the exact vertical acceleration of the mass centre at ``t[k]+``, the
    model's derivative ``C_vc (A x[k] + B u[k])`` with the inputs held over step k (road
    and actuator force), not a finite difference; it jumps where the inputs do.
    ``deflection_<axle>`` is body minus wheel (minus road without a wheel), positive in
    extension. ``tire_load_<axle>`` is the tire's force deviation from static, positive in
    compression: minus the network's tire spring (and tire damper) through variable, plus
    the road force source in ``road_input='force'`` (the same correction as the sensors'
    strut force, :mod:`active_suspension.model.sensors`). ``P_act_<axle>`` is the power the
    actuator delivers at ``t[k]+`` (its element power, negated), ``W_act_<axle>`` the work
    it has delivered since t = 0, exactly per step; they sum to ``W_actuator``.

    """
    vehicle, model = plant.vehicle, response.model
    l_, a_f, a_r = vehicle.wheelbase, vehicle.a_front, vehicle.a_rear
    x, u = response.x, response.u
    col = {'t': response.t}
    for axle in AXLES:
        col[f'z_{axle}'] = response[f'z_{axle}']
        col[f'v_{axle}'] = response[f'v_{axle}']
    col['z_center'] = (a_r * col['z_front'] + a_f * col['z_rear']) / l_
    col['v_center'] = (a_r * col['v_front'] + a_f * col['v_rear']) / l_
    col['pitch'] = (col['z_rear'] - col['z_front']) / l_
    col['pitch_rate'] = (col['v_rear'] - col['v_front']) / l_
    v_center = (a_r * model.C[model.output_index('v_front')]
                + a_f * model.C[model.output_index('v_rear')]) / l_
    col['a_center'] = (x @ model.A.T + u @ model.B.T) @ v_center
    power = response.power()
    work = response.work()
    force_mode = plant.config.road_input == 'force'
    for k, axle in enumerate(AXLES):
        col[f'z_road_{axle}'] = road_height[:, k]
        col[f'F_road_{axle}'] = model.element_through(f'road_{axle}', x, u)[:, 0]
        col[f'P_{axle}'] = -power[f'road_{axle}']
        if vehicle.has_wheel(axle):
            lower = col[f'z_wheel_{axle}'] = response[f'z_wheel_{axle}']
            col[f'v_wheel_{axle}'] = response[f'v_wheel_{axle}']
        elif force_mode:
            lower = road_height[:, k]
        else:
            lower = response[f'z_road_{axle}']
        col[f'deflection_{axle}'] = col[f'z_{axle}'] - lower
        col[f'P_act_{axle}'] = -power[f'actuator_{axle}']
        col[f'W_act_{axle}'] = -work[f'actuator_{axle}']
    for axle in AXLES:
        col[f'F_act_{axle}'] = response[f'F_act_{axle}']
        col[f'F_spring_{axle}'] = response[f'F_spring_{axle}']
    hybrid = isinstance(response, HybridResponse)
    if hybrid:
        limits = response.limits
        forces = response.limit_forces()
        modes = response.mode_samples()
        col['a_center'] = col['a_center'] + forces @ (v_center @ limits.B_limits)
        component = {c: i for i, c in enumerate(limits.components)}
        for axle in AXLES:
            i = component.get(('contact', axle))
            if i is not None:
                col[f'contact_{axle}'] = 1.0 - modes[:, i]
            i = component.get(('stop', axle))
            if i is not None:
                col[f'stop_{axle}'] = modes[:, i].astype(float)
                col[f'F_stop_{axle}'] = forces[:, i]
        col['W_limits'] = response.limit_work()
    kinds = model.kinds
    col['E_stored'] = sum(response.energy().values())
    col['W_road'] = -sum(work[f'road_{axle}'] for axle in AXLES)
    col['W_dissipated'] = sum((w for name, w in work.items() if kinds[name] == 'conductance'),
                              np.zeros(len(response.t)))
    col['W_actuator'] = -sum(work[f'actuator_{axle}'] for axle in AXLES)
    names = list(COLUMNS) + [name for name in WHEEL_COLUMNS if name in col]
    if all(vehicle.has_wheel(axle) for axle in AXLES):
        for axle in AXLES:
            tension = model.element_through(f'tire_{axle}', x, u)[:, 0]
            if f'tire_damper_{axle}' in model.signals:
                tension = tension + model.element_through(f'tire_damper_{axle}', x, u)[:, 0]
            if force_mode:
                tension = tension - col[f'F_road_{axle}']
            col[f'tire_load_{axle}'] = -tension
            if hybrid and ('contact', axle) in component:
                # airborne: the limit force takes the static load and dynamic force off
                col[f'tire_load_{axle}'] = col[f'tire_load_{axle}'] + \
                    forces[:, component[('contact', axle)]]
        names += list(TIRE_COLUMNS)
    if hybrid:
        names += [name for name in LIMIT_COLUMNS if name in col]
    return {name: col[name] + 0.0 for name in names}     # + 0.0: no '-0.0' in the CSV
