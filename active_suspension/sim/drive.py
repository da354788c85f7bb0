# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
A drive whose speed follows the speed advice: the closed loop with a speed that changes.

:func:`drive` runs the plant (and, when active, the estimator and controller) step by step
as :func:`~active_suspension.sim.closed_loop.run_closed_loop` does, but the car's speed is
its own state: every ``advice_period`` the advisor
(:class:`~active_suspension.metrics.advice.SpeedAdvisor`) looks at the road ahead as a
``road/preview`` message would carry it (``x`` ahead of the mass centre from 0 to
``preview_range`` in ``preview_spacing`` bins, ``z`` the road there; with ``memory``, also
the road behind the preview's start down to a metre (and the advisor's ``lookback``) behind
the rear axle, as a car remembers it from its earlier previews located by its odometry:
without it the advisor cannot see the road under the rear axle and advises the top speed
again as soon as a hump has left the preview, while the rear wheels are still on it), and
the speed goes towards the advice with at most ``accel_limit`` of acceleration or braking.
The distance travelled is the trapezoid of the speed (as
:class:`~active_suspension.road.travel.DistanceIntegrator` integrates odometry); the road
under the axles at each sample comes from it (front at the distance, rear a wheelbase
behind), linear between samples (:func:`~active_suspension.model.road_input.linear_hold`).
Without an advisor the speed stays constant: the same road at the same step, for the
comparison.

"""

from dataclasses import dataclass
from typing import Dict

from active_suspension.metrics.summary import summarize
from active_suspension.model.limits import static_axle_loads
from active_suspension.model.road_input import linear_hold, RoadHold, RoadInput, RoadResponse
from active_suspension.model.sensors import as_received
from active_suspension.road.travel import AxleSampler
from active_suspension.sim.closed_loop import ControllerCore, EstimatorCore, PlantCore
from active_suspension.sim.offline import state_columns
import numpy as np


@dataclass
class Drive:
    """
    A drive: the run's columns and summary, and its speed and advice over time.

    Attributes
    ----------
    columns : dict of str -> ndarray
        The offline simulator's columns
        (:func:`~active_suspension.sim.offline.state_columns`) and ``distance`` [m] (of
        the front axle), ``speed`` [m/s], ``advice`` [m/s] (the newest advice at each
        sample; the constant speed without an advisor).
    summary : dict
        :func:`~active_suspension.metrics.summary.summarize` of the columns.
    advice_t, advice_speed, advice_distance : ndarray
        When each advice was taken [s], what it advised [m/s], and where the front axle was
        [m].

    """

    columns: Dict[str, np.ndarray]
    summary: dict
    advice_t: np.ndarray
    advice_speed: np.ndarray
    advice_distance: np.ndarray


def drive(plant, loop, profile, duration, speed, advisor=None, active=False,
          initial_distance=0.0, preview_range=30.0, preview_spacing=0.1,
          advice_period=0.2, accel_limit=2.0, memory=True):
    """
    Drive ``profile`` for ``duration``, at ``speed`` or following the advice.

    Parameters
    ----------
    plant : VehiclePlant
        The vehicle.
    loop : LoopConfig
        The active system (used with ``active``).
    profile : RoadProfile
        The road, by distance [m].
    duration : float
        Simulated time [s].
    speed : float
        Speed at the start (and throughout without an advisor) [m/s].
    advisor : SpeedAdvisor, optional
        The speed advice to follow; None: constant speed.
    active : bool
        The loop's estimator and controller in the loop (a law that needs no speed); else
        passive.
    initial_distance : float
        Distance of the front axle at the start [m].
    preview_range, preview_spacing : float
        The road ahead of the mass centre the advisor sees [m].
    advice_period : float
        Time between two advices [s].
    accel_limit : float
        Largest acceleration and braking [m/s^2].
    memory : bool
        The preview extends behind its start to 1 m behind the rear axle (the road seen
        before); else it starts at the mass centre.

    Returns
    -------
    Drive

    Raises
    ------
    ValueError
        For the ``preview`` law (its preview time needs a constant speed).

    """
    if active and loop.law == 'preview':
        raise ValueError("law 'preview' drives at a constant speed; choose another law")
    dt = plant.dt
    steps = int(round(duration / dt)) + 1
    sampler = AxleSampler(profile, plant.vehicle.wheelbase)
    offsets = np.arange(0.0, preview_range + 0.5 * preview_spacing, preview_spacing)
    if memory:
        back = plant.vehicle.a_rear + 1.0 + (advisor.config.lookback if advisor else 0.0)
        behind = np.arange(-preview_spacing, -back, -preview_spacing)
        offsets = np.concatenate([behind[::-1], offsets])
    plant_core = PlantCore(plant, loop)
    estimator = EstimatorCore(plant, loop) if active else None
    controller = ControllerCore(plant, loop) if active else None
    n, m = plant.model.nstates, plant.model.ninputs
    x, u = np.zeros((steps, n)), np.zeros((steps, m))
    forcing = np.zeros((steps, n))
    coefficients = np.zeros((steps, 2, 4))
    height, rate = np.zeros((steps, 2)), np.zeros((steps, 2))
    distance, speeds, advised = np.zeros(steps), np.zeros(steps), np.zeros(steps)
    advice_t, advice_speed, advice_distance = [], [], []
    every = max(1, int(round(advice_period / dt)))
    _, _, hold = RoadHold.of(plant).matrices(dt)          # a linear road: c_0 and c_1 only
    step_limit = accel_limit * dt
    target = float(speed)
    s, v = float(initial_distance), float(speed)
    h, r = sampler.sample(s, v)
    for k in range(steps):
        if advisor is not None and k % every == 0:
            ahead = s - plant.vehicle.a_front + offsets
            target = advisor.advise(offsets, profile.height(ahead)).speed
            advice_t.append(k * dt)
            advice_speed.append(target)
            advice_distance.append(s)
        distance[k], speeds[k], advised[k] = s, v, target
        height[k], rate[k] = h, r
        v_next = v + min(max(target - v, -step_limit), step_limit)
        s_next = s + 0.5 * (v + v_next) * dt
        h_next, r_next = sampler.sample(s_next, v_next)
        if k + 1 < steps:
            coefficients[k] = linear_hold(plant, h, h_next)
            forcing[k] = hold[0] @ coefficients[k, :, 0] + hold[1] @ coefficients[k, :, 1]
        x[k] = plant_core.state
        sample = plant_core.sense(h, r, forcing[k])
        command = controller.step(estimator.step(as_received(sample))) if active \
            else np.zeros(2)
        plant_core.actuate(command)
        u[k] = plant_core.previous
        s, v, h, r = s_next, v_next, h_next, r_next
    t = np.arange(steps) * dt
    road = RoadInput(t, height, rate, forcing, coefficients)
    columns = state_columns(plant, RoadResponse(t, x, u, plant, road), height)
    columns.update(distance=distance, speed=speeds, advice=advised)
    summary = summarize(columns, static_axle_loads(plant.vehicle))
    return Drive(columns, summary, np.array(advice_t), np.array(advice_speed),
                 np.array(advice_distance))
