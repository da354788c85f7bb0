# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The closed loop, step by step: sensors, delays, estimator, controller, actuator, plant.

Step k (the same order the node graph follows):

1. the plant holds ``x[k]``; the road at ``t[k]`` is known;
2. the sensors sample (:mod:`active_suspension.model.sensors`: IMU, suspension, the paper's
   road-force "DAQ current sensor", the actuator's force), with seeded noise; the sample
   enters the sensor delay line;
3. the estimator (:mod:`active_suspension.control.estimators`) takes what leaves that line;
   its estimate enters its processing delay line;
4. the control law (:mod:`active_suspension.control.laws`) turns what leaves that line into
   a command, which enters the controller's processing delay line;
5. the actuator takes what leaves that line, delays, lags and limits it; the result is held
   over ``[t[k], t[k+1])`` with the road, and ``x[k+1]`` follows exactly.

With every delay zero, the command computed from the sample of step k acts over step k.
The loop delay is ``sensor_delay + estimator and controller processing_delay +
actuator_delay``.

"""

from dataclasses import dataclass, field

from active_suspension.control.actuator import Actuator
from active_suspension.control.delay import delay_steps, DelayLine
from active_suspension.control.estimators import Estimate, make_estimator
from active_suspension.control.laws import make_law
from active_suspension.control.parameters import ESTIMATOR_PARAMS
from active_suspension.model.limits import HybridResponse, LimitStepper
from active_suspension.model.road_input import RoadResponse
from active_suspension.model.sensors import (
    as_received, AT_REST, MEASUREMENTS, noise_levels, sensor_matrices)
from active_suspension.vehicle import AXLES
import numpy as np


@dataclass(frozen=True)
class LoopConfig:
    """Delays (in steps), actuator limits, sensor noise, estimator and law of the loop."""

    sensor_steps: int = 0
    estimator_steps: int = 0
    controller_steps: int = 0
    actuator_steps: int = 0
    bandwidth: float = 0.0
    max_force: float = np.inf
    max_rate: float = np.inf
    noise: tuple = (0.0,) * len(MEASUREMENTS)
    seed: int = 0
    method: str = 'direct'
    estimator: dict = field(default_factory=dict, compare=False)
    law: str = 'counter_force'
    active: bool = True
    controller: dict = field(default_factory=dict, compare=False)

    @property
    def loop_steps(self):
        """Total loop delay in steps."""
        return self.sensor_steps + self.estimator_steps + self.controller_steps + \
            self.actuator_steps

    @classmethod
    def from_params(cls, dt, plant, estimator, controller, source='scenario'):
        """
        Build from the validated parameters of the plant, estimator and controller.

        Raises
        ------
        DelayError
            A delay that is not a whole number of steps, naming the node and parameter.

        """
        return cls(
            sensor_steps=delay_steps(plant['sensor_delay'], dt,
                                     f'{source}: suspension_plant.sensor_delay'),
            estimator_steps=delay_steps(estimator['processing_delay'], dt,
                                        f'{source}: bump_estimator.processing_delay'),
            controller_steps=delay_steps(controller['processing_delay'], dt,
                                         f'{source}: suspension_controller.processing_delay'),
            actuator_steps=delay_steps(plant['actuator_delay'], dt,
                                       f'{source}: suspension_plant.actuator_delay'),
            bandwidth=plant['actuator.bandwidth'],
            max_force=plant['actuator.max_force'] or np.inf,
            max_rate=plant['actuator.max_rate'] or np.inf,
            noise=tuple(noise_levels(plant)),
            seed=plant['sensors.seed'],
            method=estimator['method'],
            estimator=dict(estimator),
            law=controller['law'],
            active=controller['active'],
            controller=dict(controller),
        )


class PlantCore:
    """
    The plant's side of one step: road in, sensors out, actuator command in, state on.

    The plant node and :func:`run_closed_loop` both drive it: :meth:`sense` at step k (with
    the road sampled at ``t[k]``) returns what the sensors publish (the sample of step
    ``k - sensor_steps``); :meth:`actuate` takes the command that arrived for step k and
    advances the state to ``k + 1``.

    With physical limits (``plant.limits``,
    :class:`~active_suspension.model.limits.PhysicalLimits`)
    the state advances through a :class:`~active_suspension.model.limits.LimitStepper`: the
    linear step bit for bit while no limit is reached, the exact hybrid step otherwise.
    :meth:`limit_counts` reports lift-offs, air time, bump-stop time and actuator saturation.

    """

    def __init__(self, plant, loop: LoopConfig, steps_hint=0, record=False):
        self.plant, self.loop = plant, loop
        discrete = plant.discrete
        self._Ad, self._B0 = discrete.Ad, discrete.B0
        self._B_act = discrete.B0[:, plant.actuator_columns]
        self._forcing = np.zeros(self._Ad.shape[0])
        self._H = sensor_matrices(plant)
        self._noise = np.asarray(loop.noise, dtype=float)
        self._rng = np.random.default_rng(loop.seed)
        self._sensor = DelayLine(loop.sensor_steps, len(MEASUREMENTS), AT_REST)
        self._actuator = Actuator(plant.dt, loop.actuator_steps, loop.bandwidth,
                                  loop.max_force, loop.max_rate)
        self.state = np.zeros(self._Ad.shape[0])
        self.previous = np.zeros(plant.model.ninputs)
        self.input = np.zeros(plant.model.ninputs)
        self.step_index = 0
        self.truth = np.zeros(len(MEASUREMENTS))
        limits = plant.limits
        self.stepper = None if limits is None else LimitStepper(limits, record=record)
        if limits is not None:
            model, vehicle = plant.model, plant.vehicle
            l_, a_f, a_r = vehicle.wheelbase, vehicle.a_front, vehicle.a_rear
            v_center = (a_r * model.C[model.output_index('v_front')]
                        + a_f * model.C[model.output_index('v_rear')]) / l_
            self._accel_limits = v_center @ limits.B_limits     # IMU row of the limit forces
            self._accel = MEASUREMENTS.index('accel_z')

    def sense(self, road_height, road_rate, forcing=None, pieces=None):
        """
        Sample the sensors at this step (road at ``t[k]``); return the delayed sample.

        ``forcing`` is the road's part of the step and ``pieces`` the road over it (of a
        :class:`~active_suspension.model.road_input.RoadInput`); without them the road
        sampled at ``t[k]`` is held over the step.

        Returns
        -------
        ndarray, shape (len(MEASUREMENTS),)
            The sample taken ``sensor_steps`` steps ago (zeros before the first one).

        """
        self.input = self.plant.inputs(road_height, road_rate, np.zeros(2))
        self._forcing = self._B0 @ self.input if forcing is None else forcing
        self._pieces = pieces
        H = self._H
        self.truth = H.H_x @ self.state + H.H_prev @ self.previous + H.H_now @ self.input
        stepper = self.stepper
        if stepper is not None and stepper.mode != stepper.limits.nominal:
            z = stepper.limits.z_of(self.state, self.previous)
            self.truth[self._accel] += self._accel_limits @ stepper.limits.limit_forces(
                stepper.mode, z)
        sample = self.truth + self._rng.standard_normal(len(MEASUREMENTS)) * self._noise \
            + AT_REST
        return self._sensor.push(sample)

    def actuate(self, command):
        """
        Apply this step's command through the actuator model and advance the state.

        Returns
        -------
        ndarray, shape (2,)
            The force applied over this step [N].

        """
        force = self._actuator.step(np.asarray(command, dtype=float))
        self.input[self.plant.actuator_columns] = force
        if self.stepper is None:
            self.state = self._Ad @ self.state + self._B_act @ force + self._forcing
        else:
            self.state = self.stepper.step(self.state, self.input, self._forcing, self._pieces)
        self.previous = self.input
        self.step_index += 1
        return force

    def limit_counts(self):
        """
        Return the physical-limit and actuator-saturation counters so far (JSON-ready).

        Returns
        -------
        dict
            ``steps``; ``actuator``: per axle ``saturated_steps``, ``rate_limited_steps``
            and their fractions of the steps; with limits, per axle ``contact_<axle>``
            (``air_time`` [s], ``lift_offs``, ``landings``) and ``stop_<axle>``
            (``compression_time``, ``extension_time`` [s], engagements, ``max_excess`` [m]
            at step ends), and ``hybrid_steps`` (steps that left the linear model).

        """
        steps = max(self._actuator.steps, 1)
        result = {'steps': self._actuator.steps, 'actuator': {}}
        for k, axle in enumerate(AXLES):
            saturated = int(self._actuator.saturated_steps[k])
            rate = int(self._actuator.rate_limited_steps[k])
            result['actuator'][axle] = {
                'saturated_steps': saturated, 'saturated_fraction': saturated / steps,
                'rate_limited_steps': rate, 'rate_limited_fraction': rate / steps}
        if self.stepper is not None:
            result.update(self.stepper.counts())
        return result


class BodyPoints:
    """
    Ground truth at the body's front, centre and rear, the wheels (when modelled), and pitch.

    ``points(x, u)`` returns the displacement and velocity at :attr:`names` for the state
    ``x[k]`` and the input ``u[k]`` of one step, as the offline simulator's ``z_*`` and
    ``v_*`` columns: [m] and [m/s] at the points; the centre is the mass centre,
    ``(a_r z_front + a_f z_rear) / l``; the last name, ``pitch``, holds the pitch
    ``(z_rear - z_front) / l`` [rad] and its rate [rad/s] (the offline ``pitch`` columns).

    """

    def __init__(self, plant):
        model, vehicle = plant.model, plant.vehicle
        self.wheel_axles = tuple(axle for axle in AXLES if vehicle.has_wheel(axle))
        self.names = ('front', 'center', 'rear') + tuple(
            f'wheel_{axle}' for axle in self.wheel_axles) + ('pitch',)

        def row(name):
            if name in model.outputs:
                k = model.output_index(name)
                return np.concatenate([model.C[k], model.D[k]])
            unit = np.zeros(model.nstates + model.ninputs)
            unit[model.state_index(name)] = 1.0
            return unit

        self._geometry = vehicle.wheelbase, vehicle.a_front, vehicle.a_rear
        # front, rear and the wheels per kind; the centre and the pitch from the first two
        # as the offline columns compute them (state_columns), so they are the same numbers
        self._rows = np.array([row(f'{kind}_{point}') for kind in ('z', 'v') for point in
                               ('front', 'rear') + tuple(f'wheel_{a}' for a in self.wheel_axles)])

    def __call__(self, x, u):
        """Return (displacement, velocity) at :attr:`names` for ``x[k]``, ``u[k]``."""
        values = self._rows @ np.concatenate([x, u])
        l_, a_f, a_r = self._geometry
        half = len(values) // 2
        result = []
        for part in (values[:half], values[half:]):
            front, rear = part[0], part[1]
            result.append(np.concatenate([[front, (a_r * front + a_f * rear) / l_, rear],
                                          part[2:], [(rear - front) / l_]]))
        return result[0], result[1]


class EstimatorCore:
    """The estimator's side of one step: a sensor sample in, the delayed estimate out."""

    def __init__(self, plant, loop: LoopConfig):
        self._filter = make_estimator(loop.method, loop.estimator or ESTIMATOR_PARAMS.defaults(),
                                      plant, np.asarray(loop.noise, float))
        width = len(Estimate.zero(plant.model.nstates).to_vector())
        self._delay = DelayLine(loop.estimator_steps, width)

    def step(self, sample):
        """Return the estimate computed ``processing_delay`` steps ago."""
        estimate = self._filter.update(sample)
        return Estimate.from_vector(self._delay.push(estimate.to_vector()))


class ControllerCore:
    """
    The controller's side of one step: an estimate in, the delayed command out.

    ``preview``: the :class:`~active_suspension.control.preview.PreviewBuffer` the
    ``preview`` law's perception sources read (``road/preview``; kept across
    :meth:`set_active`). Such a law needs each step's stamp (:meth:`step`).

    """

    def __init__(self, plant, loop: LoopConfig, speed=None, preview=None):
        self.plant, self.loop, self.speed, self.preview = plant, loop, speed, preview
        self._delay = DelayLine(loop.controller_steps, 2)
        self.set_active(loop.active)

    def set_active(self, active):
        """Switch (the paper's switch): the configured law when ON, no force when OFF."""
        self.active = bool(active)
        name = self.loop.law if self.active else 'passive'
        self._law = make_law(name, self.loop.controller, self.plant, self.loop.loop_steps,
                             self.speed, self.preview,
                             self.loop.controller_steps + self.loop.actuator_steps)
        self._timed = getattr(self._law, 'timed', False)

    @property
    def law(self):
        """Return the law in use (the configured one when ON, passive when OFF)."""
        return self._law

    def step(self, estimate, stamp_ns=None):
        """
        Return the command computed ``processing_delay`` steps ago [N].

        ``stamp_ns``: the step's stamp (its sensor set's), needed by a law that reads
        ``road/preview``.

        """
        if self._timed:
            return self._delay.push(self._law.command(estimate, stamp_ns))
        return self._delay.push(self._law.command(estimate))


def run_closed_loop(plant, road, loop: LoopConfig, speed=None, previews=None):
    """
    Simulate the plant with the active system in the loop.

    Parameters
    ----------
    plant : VehiclePlant
        The vehicle, compiled and discretised.
    road : RoadInput
        The road under (front, rear): samples and the forcing of each step
        (:mod:`active_suspension.model.road_input`).
    loop : LoopConfig
        Delays, actuator, noise, estimator and law.
    speed : float, optional
        Driving speed [m/s], for the preview law (default: its parameter).
    previews : PreviewFeed, optional
        ``road/preview`` as the controller gets it (:class:`PreviewFeed`): before the
        controller's step ``k`` every preview available at ``t[k]`` is in its buffer, as
        the lockstep graph delivers them.

    Returns
    -------
    Response
        States and inputs at every sample, as the open-loop simulator returns them; with
        physical limits a :class:`~active_suspension.model.limits.HybridResponse`. Its
        ``counts`` holds :meth:`PlantCore.limit_counts` and ``saturated`` /
        ``rate_limited`` (shape (T, 2), bool) whether each actuator limit acted in step k.

    """
    steps = road.steps
    plant_core = PlantCore(plant, loop, record=True)
    estimator = EstimatorCore(plant, loop)
    controller = ControllerCore(plant, loop, speed,
                                None if previews is None else previews.buffer)
    x = np.zeros((steps, plant.model.nstates))
    u = np.zeros((steps, plant.model.ninputs))
    saturated = np.zeros((steps, 2), dtype=bool)
    rate_limited = np.zeros((steps, 2), dtype=bool)
    actuator = plant_core._actuator
    for k in range(steps):
        x[k] = plant_core.state
        sample = plant_core.sense(road.height[k], road.rate[k], road.forcing[k],
                                  road.step_pieces(k, plant.dt))
        stamp = None
        if previews is not None:
            stamp = previews.step_stamp(k)
            previews.deliver(stamp)
        plant_core.actuate(controller.step(estimator.step(as_received(sample)), stamp))
        u[k] = plant_core.previous
        saturated[k] = actuator.saturated
        rate_limited[k] = actuator.rate_limited
    t = np.arange(steps) * plant.dt
    linear = RoadResponse(t, x, u, plant, road)
    if plant_core.stepper is None:
        response = linear
    else:
        response = HybridResponse(t, x, u, plant.model, plant.discrete, plant.limits,
                                  plant_core.stepper, linear_work=linear.step_work())
    response.counts = plant_core.limit_counts()
    response.saturated, response.rate_limited = saturated, rate_limited
    if previews is not None:
        response.counts['preview'] = previews.counts(controller.law)
    return response


class PreviewFeed:
    """
    ``road/preview`` offline: the sensor's captures, handed to a buffer as they arrive.

    Parameters
    ----------
    sensor : PerceptionSensor
        The road sensor (:class:`~active_suspension.road.perception.PerceptionSensor`).
    front_distance : callable
        ``front_distance(t)``: the front axle's distance along the road at ``t`` [s].
    buffer : PreviewBuffer
        The controller's buffer.
    rate_hz : float
        The plant's ``rate_hz``: step ``k`` is stamped as the lockstep graph stamps it.

    """

    def __init__(self, sensor, front_distance, buffer, rate_hz):
        self.sensor, self.front_distance, self.buffer = sensor, front_distance, buffer
        self.rate_hz = float(rate_hz)
        self._next = 0

    def step_stamp(self, k):
        """Return the stamp of step ``k`` [ns] (``protocol.stamps.step_time_ns``)."""
        return int(round(k * 1e9 / self.rate_hz))

    def deliver(self, now_ns):
        """Put every capture available at ``now_ns`` (not yet given) into the buffer."""
        for j in self.sensor.schedule.available_until(self._next, now_ns):
            stamp = self.sensor.schedule.stamp(j)
            _, x, z = self.sensor.capture(j, self.front_distance(stamp / 1e9))
            self.buffer.add(stamp, x, z)
            self._next = j + 1

    def counts(self, law):
        """Return the previews given and the steps that fell back to wheelbase preview."""
        road = getattr(law, 'road', None)
        return {'previews': self.buffer.received,
                'fallback_steps': dict(zip(AXLES, road.fallbacks)) if road else None}
