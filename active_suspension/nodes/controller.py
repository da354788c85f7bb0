# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The suspension_controller node: estimates in, actuator force commands out.

A thin adapter over :class:`~active_suspension.sim.closed_loop.ControllerCore`. Subscribes
``estimate/road_force``, and ``estimate/state`` too when its law reads the full state
(``lqr``, :data:`~active_suspension.control.laws.STATE_LAWS`; the others read only the
per-axle values, so one message a step fewer crosses between processes); when the messages
of one step (one stamp) are in, it runs the control law once and publishes
``actuator/command`` (JointState ``front``, ``rear``, effort: commanded force [N]) with that
stamp, the stamp of the measurement the command was computed from. What it publishes at a
step is what its ``processing_delay`` line releases then. A repeated stamp is answered with
the same command.

The paper's switch: the service ``controller/set_active`` (std_srvs/SetBool) and the
parameter ``active`` (the service sets the parameter) switch the law ON or OFF (zero force)
from the next step on. ``gain`` and the damping parameters may change at run time too; an
invalid value is refused with the reason.

Bad input (:class:`~active_suspension.nodes.messages.StepInput`): an estimate message that
is not finite, has arrays of the wrong size, names other than the estimator's, values beyond
:data:`~active_suspension.nodes.messages.VALUE_LIMIT`, or a stamp outside the window
(``input_max_ahead``, ``input_max_age``) is dropped and counted per topic and reason on
``/diagnostics`` (WARN).

Stale estimates, realtime mode: without a complete step for ``input_timeout`` (wall time)
the controller falls back to passive: it publishes zero force on ``actuator/command`` every
:data:`WATCHDOG_PERIOD`, stamped with its clock, and ``/diagnostics`` is ERROR naming the
stale topics (``'estimate/road_force stale for 0.35 s'``). Zero commands rather than
silence: the plant holds the newest command until its ``command_timeout``, so silence would
leave the last force pushing for that long, and a plant without a timeout would hold it for
ever; zero is the passive car the plant's own fallback gives too, and it goes through the
actuator's rate limit. When estimates return the law and the processing delay line restart
from zero (their memory is of the car before the gap) and commands resume. Lockstep mode:
no step can be taken without the estimates (the plant waits, then steps with zero force
after its ``command_timeout``); ``/diagnostics`` is ERROR, ``'waiting for estimates of step
k for N s'``, while a step is due for longer than ``input_timeout``.

The vehicle model is the plant's, read at start-up from the ``suspension_plant`` node's
``get_parameters`` service; the loop delay (for the ``preview`` law) needs the
``bump_estimator``'s ``processing_delay``, and ``preview`` drives at the ``road_profile``
node's ``speed`` (its ``preview.speed`` when the road follows odometry), as offline.

Run: ``ros2 run active_suspension controller --ros-args --params-file config/X.yaml``.

"""

import dataclasses
import sys
import time

from active_suspension.control.laws import STATE_LAWS
from active_suspension.control.parameters import CONTROLLER_PARAMS, ESTIMATOR_PARAMS
from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.model.plant import PlantConfig, VehiclePlant
from active_suspension.nodes.common import (
    changed_values, declare_parameters, diagnostic_array, fetch_parameters, lean_publisher,
    lean_subscription, parameter_values, run_node)
from active_suspension.nodes.messages import (
    command_message, estimate_from_values, estimate_parsers, queue_depth, StepInput,
    take_step_input)
from active_suspension.params import Param, ParameterError, ParamTable
from active_suspension.sim.closed_loop import ControllerCore, LoopConfig
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool

#: Wall-time period of the /diagnostics status [s].
DIAGNOSTICS_PERIOD = 1.0
#: Wall-time period of the realtime stale-input watchdog, and of the zero commands in
#: fall-back [s].
WATCHDOG_PERIOD = 0.01
#: The estimate topics of one step: the per-axle values, and the full state (read by the
#: laws of :data:`~active_suspension.control.laws.STATE_LAWS` only).
ESTIMATE_TOPICS = ('estimate/road_force', 'estimate/state')


def estimate_topics(law):
    """Return the estimate topics the controller subscribes for ``law``."""
    return ESTIMATE_TOPICS if law in STATE_LAWS else ESTIMATE_TOPICS[:1]


#: What the preview law reads from the road_profile node.
_ROAD_SPEED = ParamTable('road_profile', [
    Param('speed_source', str, 'parameter', 'Where the speed comes from'),
    Param('speed', float, 10.0, 'Vehicle speed [m/s]'),
])


class ControllerNode(Node):
    """Runs the control law on each step's estimate and commands the actuators."""

    def __init__(self):
        super().__init__('suspension_controller')
        self.params = declare_parameters(self, CONTROLLER_PARAMS)
        plant_params = fetch_parameters(self, 'suspension_plant', PLANT_PARAMS)
        estimator_params = fetch_parameters(self, 'bump_estimator', ESTIMATOR_PARAMS)
        speed = None
        if self.params['law'] == 'preview':
            road = fetch_parameters(self, 'road_profile', _ROAD_SPEED)
            speed = road['speed'] if road['speed_source'] == 'parameter' else None
        try:
            self.plant = VehiclePlant(PlantConfig.from_params(plant_params))
            loop = LoopConfig.from_params(self.plant.dt, plant_params, estimator_params,
                                          self.params, source=self.get_fully_qualified_name())
            self.core = ControllerCore(self.plant, loop, speed)
        except ValueError as error:
            raise ParameterError(str(error)) from None
        self.speed = speed
        self.state_names = list(self.plant.model.states)
        self.lockstep = plant_params['clock_mode'] == 'lockstep'
        self.depth = queue_depth(self.lockstep)
        parsers = estimate_parsers(self.state_names)
        self.topics = estimate_topics(self.params['law'])
        # Without estimate/state the laws get a zero state, which they do not read.
        self.no_state = np.zeros(len(self.state_names))
        self.step_input = StepInput(
            {topic: parsers[topic] for topic in self.topics}, self.lockstep,
            self.plant.dt, self.params['input_max_ahead'], self.params['input_max_age'])
        self.synchronizer = self.step_input.synchronizer
        self.input_timeout = self.params['input_timeout']
        self.fallback = False
        self.fallbacks = 0
        self.fallback_commands = 0
        self.steps = 0
        self.last_stamp = None
        self.answer = None
        self.add_on_set_parameters_callback(self.on_set_parameters)
        self.add_post_set_parameters_callback(self.on_parameters_set)

        self.command_publisher = lean_publisher(
            self, JointState, 'actuator/command', self.depth)
        self.diagnostics_publisher = lean_publisher(
            self, DiagnosticArray, '/diagnostics', self.depth)
        self.set_active_service = self.create_service(
            SetBool, 'controller/set_active', self.on_set_active)
        self.estimate_subscriptions = [
            lean_subscription(self, JointState, 'estimate/road_force', self.on_road_force,
                              self.depth)]
        if 'estimate/state' in self.topics:
            self.estimate_subscriptions.append(lean_subscription(
                self, JointState, 'estimate/state', self.on_state, self.depth))
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.diagnostics_timer = self.create_timer(
            DIAGNOSTICS_PERIOD, self.on_diagnostics, clock=steady)
        if not self.lockstep:
            self.watchdog_timer = self.create_timer(WATCHDOG_PERIOD, self.on_watchdog,
                                                    clock=steady)
        self._window = (time.monotonic(), self.steps)
        self.get_logger().info(
            f'law {self.params["law"]!r}, {"ON" if self.core.active else "OFF"}, processing '
            f'delay {loop.controller_steps} steps, loop delay {loop.loop_steps} steps')

    def on_road_force(self, message):
        """Take the road-force estimate of a step."""
        self._add('estimate/road_force', message)

    def on_state(self, message):
        """Take the state estimate of a step."""
        self._add('estimate/state', message)

    def _add(self, topic, message):
        rejected = self.step_input.rejected
        step = take_step_input(self, topic, message, self._republish)
        if self.step_input.rejected != rejected:
            bad_topic, error = self.step_input.last_error
            self.get_logger().warning(f'dropped a {bad_topic} message ({error.reason}): '
                                      f'{error}', throttle_duration_sec=5.0)
        if step is None:
            return
        stamp, values = step
        if self.fallback:
            self._resume()
        estimate = estimate_from_values(values['estimate/road_force'],
                                        values.get('estimate/state', self.no_state))
        # the same message filled again (a publisher sends a copy): the last step's answer
        self.answer = command_message(stamp, self.core.step(estimate), into=self.answer)
        self.last_stamp = stamp
        self.steps += 1
        self.command_publisher.publish(self.answer)

    def _restart_law(self):
        # A fresh law and processing delay line, switched as the running one was.
        core = ControllerCore(self.plant, self.core.loop, self.speed)
        core.set_active(self.core.active)
        self.core = core

    def _resume(self):
        self.fallback = False
        self._restart_law()
        self.get_logger().info('estimates are back: the law restarted')
        self.on_diagnostics(window=False)

    def on_watchdog(self):
        """Realtime mode: fall back to zero force while estimates are stale."""
        if not self.fallback:
            report = self._stale_report()
            if not report:
                return
            self.fallback = True
            self.fallbacks += 1
            self.get_logger().warning(f'{report}: zero force until estimates return')
            self.on_diagnostics(window=False)
        self.fallback_commands += 1
        self.command_publisher.publish(
            command_message(max(self.get_clock().now().nanoseconds, 0), (0.0, 0.0)))

    def _stale_report(self):
        return self.step_input.stale_report(
            time.monotonic(), self.input_timeout, self.get_clock().now().nanoseconds,
            'estimates')

    def _republish(self):
        if self.answer is not None:
            self.command_publisher.publish(self.answer)

    def on_set_active(self, request, response):
        """Switch the active system ON or OFF (sets the ``active`` parameter)."""
        result = self.set_parameters([Parameter('active', value=bool(request.data))])[0]
        response.success = result.successful
        if result.successful:
            after = 'the first step' if self.last_stamp is None else \
                f'the step after {self.last_stamp * 1e-9:.9f} s'
            response.message = f'active system {"ON" if request.data else "OFF"} from {after}'
        else:
            response.message = result.reason
        return response

    def on_set_parameters(self, parameters):
        """Accept a change only if every value is valid (the reason otherwise)."""
        try:
            changed_values(self, CONTROLLER_PARAMS, parameters)
        except ParameterError as error:
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    def on_parameters_set(self, parameters):
        """Use the accepted values from the next step on."""
        self.params = CONTROLLER_PARAMS.validate(parameter_values(self, CONTROLLER_PARAMS))
        self.core.loop = dataclasses.replace(self.core.loop, controller=dict(self.params))
        self.core.set_active(self.params['active'])
        self.get_logger().info(
            f'law {self.params["law"]!r} {"ON" if self.core.active else "OFF"}, gain '
            f'{self.params["gain"]:g}')

    def on_diagnostics(self, window=True):
        """Publish the controller's health: step rate, input latencies, misses, drops."""
        start, steps = self._window
        now = time.monotonic()
        values = {'law': self.params['law'], 'active': self.core.active, 'steps': self.steps,
                  'step rate [Hz]': (self.steps - steps) / max(now - start, 1e-9)}
        values.update(self.step_input.report_values(window))
        if window:
            self._window = (now, self.steps)
        values['fallbacks to passive'] = self.fallbacks
        values['zero commands in fallback'] = self.fallback_commands
        stale = self._stale_report()
        values['stale'] = stale or 'no'
        level = DiagnosticStatus.OK
        message = ('ON' if self.core.active else 'OFF') + (
            ', waiting for estimates' if self.steps == 0 else '')
        if self.step_input.rejected or self.synchronizer.dropped or \
                self.synchronizer.evicted:
            level = DiagnosticStatus.WARN
            message += ', estimates dropped: ' + self.step_input.drop_summary()
        if stale:
            level = DiagnosticStatus.ERROR
            message = stale + (', zero force (passive)' if self.fallback else '')
        self.diagnostics_publisher.publish(
            diagnostic_array(self, 'controller', level, message, values))


def main(args=None):
    """Run the suspension_controller node; return the process exit code."""
    return run_node(ControllerNode, args=args, node_name='suspension_controller')


if __name__ == '__main__':
    sys.exit(main())
