# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The bump_estimator node: the road (bump) force on each axle, and the state, from sensors.

A thin adapter over :class:`~active_suspension.sim.closed_loop.EstimatorCore`. Subscribes
``sensors/imu``, ``sensors/suspension`` and ``sensors/road_force``; when the three messages
of one step (one stamp) are in, it runs one estimator step and publishes, with that stamp:

* ``estimate/road_force`` (JointState ``front``, ``rear``: position the body displacement
  estimate [m], velocity the body velocity estimate [m/s], effort the road-force estimate
  [N]; with wheels also ``wheel_front``, ``wheel_rear``: wheel displacement and velocity,
  and ``road_front``, ``road_rear``: velocity the road-rate estimate [m/s]);
* ``estimate/state`` (JointState, names: the plant model's states, position: the estimated
  state), for laws that feed back the whole state (lqr).

What it publishes at a step is what its ``processing_delay`` line releases then. A repeated
stamp (the plant resending an unanswered step) is answered with the same messages again.

Bad input (:class:`~active_suspension.nodes.messages.StepInput`): a sensor message that is
not finite, has arrays of the wrong size, missing, unknown or repeated names, values beyond
:data:`~active_suspension.nodes.messages.VALUE_LIMIT`, or a stamp outside the window
(``input_max_ahead``, ``input_max_age``) is dropped and counted per topic and reason on
``/diagnostics`` (WARN). Stale sensors: without a complete step for ``input_timeout`` (wall
time) ``/diagnostics`` is ERROR, naming the sensor topics without a valid message for that
long (lockstep mode: only while a step is due, ``/clock`` ahead of the last step); in
realtime mode the filter and delay line restart when sensors return (what they held is old).

The vehicle model is the plant's: at start-up the node reads the ``suspension_plant``
node's parameters through its ``get_parameters`` service (a relative name, so a namespaced
graph asks its own plant) and builds the same model; one scenario file configures both.

Run: ``ros2 run active_suspension estimator --ros-args --params-file config/X.yaml``.

"""

import sys
import time

from active_suspension.control.parameters import CONTROLLER_PARAMS, ESTIMATOR_PARAMS
from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.model.plant import PlantConfig, VehiclePlant
from active_suspension.nodes.common import (
    declare_parameters, diagnostic_array, fetch_parameters, lean_publisher, lean_subscription,
    run_node)
from active_suspension.nodes.messages import (
    estimate_road_force_message, estimate_state_message, measurement_from_values, queue_depth,
    SENSOR_PARSERS, StepInput, take_step_input)
from active_suspension.params import ParameterError
from active_suspension.sim.closed_loop import EstimatorCore, LoopConfig
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import Imu, JointState

#: Wall-time period of the /diagnostics status [s].
DIAGNOSTICS_PERIOD = 1.0
#: Wall-time period of the realtime stale-input watchdog [s].
WATCHDOG_PERIOD = 0.01
#: The sensor topics of one step.
SENSOR_TOPICS = ('sensors/imu', 'sensors/suspension', 'sensors/road_force')


class EstimatorNode(Node):
    """Estimates the road force per axle from the plant's sensors, one step per stamp."""

    def __init__(self):
        super().__init__('bump_estimator')
        self.params = declare_parameters(self, ESTIMATOR_PARAMS)
        self.plant_params = fetch_parameters(self, 'suspension_plant', PLANT_PARAMS)
        try:
            plant = VehiclePlant(PlantConfig.from_params(self.plant_params))
            loop = LoopConfig.from_params(
                plant.dt, self.plant_params, self.params,
                dict(CONTROLLER_PARAMS.defaults(), processing_delay=0.0),
                source=self.get_fully_qualified_name())
        except ValueError as error:
            raise ParameterError(str(error)) from None
        self.plant, self.loop = plant, loop
        self.core = EstimatorCore(plant, loop)
        self.state_names = list(plant.model.states)
        self.lockstep = self.plant_params['clock_mode'] == 'lockstep'
        self.depth = queue_depth(self.lockstep)
        self.step_input = StepInput(
            {topic: SENSOR_PARSERS[topic] for topic in SENSOR_TOPICS}, self.lockstep,
            plant.dt, self.params['input_max_ahead'], self.params['input_max_age'])
        self.synchronizer = self.step_input.synchronizer
        self.input_timeout = self.params['input_timeout']
        self.steps = 0
        self.restarts = 0
        self.stale = False
        self.answer = ()
        self.level = None

        self.road_force_publisher = lean_publisher(
            self, JointState, 'estimate/road_force', self.depth)
        self.state_publisher = lean_publisher(self, JointState, 'estimate/state', self.depth)
        self.diagnostics_publisher = lean_publisher(
            self, DiagnosticArray, '/diagnostics', self.depth)
        # Subscribed last: a matched subscription tells the plant this node is ready.
        self.sensor_subscriptions = [
            lean_subscription(self, message_type, topic, callback, self.depth)
            for message_type, topic, callback in (
                (Imu, 'sensors/imu', self.on_imu),
                (JointState, 'sensors/suspension', self.on_suspension),
                (JointState, 'sensors/road_force', self.on_road_force))]
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.diagnostics_timer = self.create_timer(
            DIAGNOSTICS_PERIOD, self.on_diagnostics, clock=steady)
        if not self.lockstep:
            self.watchdog_timer = self.create_timer(WATCHDOG_PERIOD, self.on_watchdog,
                                                    clock=steady)
        self._window = (time.monotonic(), self.steps)
        self.get_logger().info(
            f'{self.params["method"]} estimator, processing delay {loop.estimator_steps} '
            f'steps, on the plant model of {len(self.state_names)} states')

    def on_imu(self, message):
        """Take the IMU of a step."""
        self._add('sensors/imu', message)

    def on_suspension(self, message):
        """Take the suspension sensors of a step."""
        self._add('sensors/suspension', message)

    def on_road_force(self, message):
        """Take the road-force measurement of a step."""
        self._add('sensors/road_force', message)

    def _add(self, topic, message):
        rejected = self.step_input.rejected
        step = take_step_input(self, topic, message, lambda: self._publish(self.answer))
        if self.step_input.rejected != rejected:
            bad_topic, error = self.step_input.last_error
            self.get_logger().warning(f'dropped a {bad_topic} message ({error.reason}): '
                                      f'{error}', throttle_duration_sec=5.0)
        if step is None:
            return
        stamp, values = step
        if self.stale:
            self._resume()
        sample = measurement_from_values(*(values[t] for t in SENSOR_TOPICS))
        estimate = self.core.step(sample)
        # estimate/road_force first: the controller waits for it (for estimate/state only
        # with the lqr law). The same two messages are filled again at every step (a
        # publisher sends a copy); they hold the last step's answer, sent again by
        # _publish on a repeat of that step.
        last = self.answer or (None, None)
        road_force = estimate_road_force_message(stamp, estimate, self.state_names,
                                                 into=last[0])
        self.road_force_publisher.publish(road_force)
        state = estimate_state_message(stamp, estimate, self.state_names, into=last[1])
        self.state_publisher.publish(state)
        self.answer = (road_force, state)
        self.steps += 1

    def _publish(self, answer):
        for publisher, message in zip((self.road_force_publisher, self.state_publisher),
                                      answer):
            publisher.publish(message)

    def _resume(self):
        # Realtime mode, sensors back after a stale period: what the filter and the
        # processing delay line hold is old; start them again from this sample on.
        self.stale = False
        self.restarts += 1
        self.core = EstimatorCore(self.plant, self.loop)
        self.get_logger().info('sensors are back: estimator restarted')
        self.on_diagnostics(window=False)

    def on_watchdog(self):
        """Realtime mode: notice stale sensors (ERROR on /diagnostics at once)."""
        if self.stale:
            return
        report = self._stale_report()
        if report:
            self.stale = True
            self.get_logger().warning(f'sensors stale: {report}')
            self.on_diagnostics(window=False)

    def _stale_report(self):
        return self.step_input.stale_report(
            time.monotonic(), self.input_timeout, self.get_clock().now().nanoseconds,
            'sensors')

    def on_diagnostics(self, window=True):
        """Publish the estimator's health: step rate, input latencies, misses, drops."""
        start, steps = self._window
        now = time.monotonic()
        values = {'method': self.params['method'], 'steps': self.steps,
                  'step rate [Hz]': (self.steps - steps) / max(now - start, 1e-9)}
        values.update(self.step_input.report_values(window))
        if window:
            self._window = (now, self.steps)
        values['restarts after stale sensors'] = self.restarts
        stale = self._stale_report()
        values['stale'] = stale or 'no'
        level, message = DiagnosticStatus.OK, 'estimating'
        if self.steps == 0:
            message = 'waiting for sensors'
        if self.step_input.rejected or self.synchronizer.dropped or \
                self.synchronizer.evicted:
            level, message = DiagnosticStatus.WARN, 'sensor messages dropped: ' + \
                self.step_input.drop_summary()
        if stale:
            level, message = DiagnosticStatus.ERROR, stale
        self.level = level
        self.diagnostics_publisher.publish(
            diagnostic_array(self, 'estimator', level, message, values))


def main(args=None):
    """Run the bump_estimator node; return the process exit code."""
    return run_node(EstimatorNode, args=args, node_name='bump_estimator')


if __name__ == '__main__':
    sys.exit(main())
