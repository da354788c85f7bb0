# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The bump_estimator node: the road (bump) force on each axle, and the state, from sensors.

Wiring of :class:`~active_suspension.sim.closed_loop.EstimatorCore` into the step protocol
(:class:`~active_suspension.nodes.step_node.StepNode`): ``sensors/imu``,
``sensors/suspension`` (and ``sensors/road_force`` for the ``direct`` method, the only one
that reads a road-force sensor) of one stamp in, ``estimate/road_force`` and
``estimate/state`` with that stamp out (see
:func:`~active_suspension.nodes.messages.estimate_messages`). The vehicle model is the
plant's, read from the ``suspension_plant`` node's ``get_parameters`` service when it
configures, or from the ``model_file`` on a car without the simulator (whose IMU driver and
joint_state_broadcaster the remapped sensor topics are: ``sensors.suspension_joints``).
A managed node (:class:`~active_suspension.nodes.step_node.StepNode`): while inactive it
reads no sensors and publishes no estimates, so the controller falls back to passive and
says so (realtime: its estimates are stale; lockstep: the plant goes on with zero
force after its ``command_timeout``), rather than acting on estimates of a filter that no
longer follows the car; activated again, it starts its filter afresh.

Run: ``ros2 run active_suspension estimator --ros-args --params-file config/X.yaml``.

"""

import sys

from active_suspension.control.estimators import ESTIMATORS
from active_suspension.control.parameters import CONTROLLER_PARAMS, ESTIMATOR_PARAMS
from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.model.plant import PlantConfig, VehiclePlant
from active_suspension.nodes.common import peer_parameters, run_node
from active_suspension.nodes.guard import leased_publisher
from active_suspension.nodes.messages import (
    estimate_road_force_bytes, estimate_state_bytes, measurement_from_values,
    named_suspension_parser, queue_depth, SENSOR_PARSERS)
from active_suspension.nodes.step_node import AnswerMemory, StepNode, StepSetup
from active_suspension.params import ParameterError
from active_suspension.protocol.status import OK, WARN
from active_suspension.sim.closed_loop import EstimatorCore, LoopConfig
import numpy as np
from sensor_msgs.msg import Imu, JointState

#: The sensor topics of one step, and their message types.
SENSOR_INPUTS = {'sensors/imu': Imu, 'sensors/suspension': JointState,
                 'sensors/road_force': JointState}
#: No road-force sensor (a car has none; only the ``direct`` method reads one): zeros.
_NO_ROAD_FORCE = np.zeros(2)


def sensor_inputs(method):
    """
    Return the sensor topics the estimator subscribes for ``method``, in that order.

    sensors/road_force, when the method reads it, first: a lockstep plant starts once the
    other two have a reader (the last subscribed), with the road force's matched before.

    """
    inputs = {topic: kind for topic, kind in SENSOR_INPUTS.items()
              if topic != 'sensors/road_force'}
    if ESTIMATORS[method].reads_road_force:
        inputs = {'sensors/road_force': JointState, **inputs}
    return inputs


class EstimatorStep:
    """
    The estimator's step: the filter on one step's sensors, its estimate as two messages.

    ``publishers``: ``estimate/road_force`` and ``estimate/state`` -> an object with
    ``publish(message)``.

    """

    def __init__(self, plant, loop, publishers, method):
        self.plant, self.loop, self.method = plant, loop, method
        self.core = EstimatorCore(plant, loop)
        self.state_names = list(plant.model.states)
        self.publishers = (publishers['estimate/road_force'], publishers['estimate/state'])
        self.answer = (None, None)
        self.answers = AnswerMemory()
        self.restarts = 0

    def compute(self, stamp, values):
        """Return the estimate of one step's checked sensor values."""
        return self.core.step(measurement_from_values(
            values['sensors/imu'], values['sensors/suspension'],
            values.get('sensors/road_force', _NO_ROAD_FORCE)))

    def send(self, stamp, estimate):
        """Publish a step's estimate (estimate/road_force first: the controller waits for it)."""
        road_force = estimate_road_force_bytes(stamp, estimate, self.state_names)
        self.publishers[0].publish(road_force)
        state = estimate_state_bytes(stamp, estimate, self.state_names)
        self.publishers[1].publish(state)
        self.answer = (road_force, state)
        self.answers.keep(stamp, estimate)

    def resend(self, stamp):
        """Publish the estimate of a step answered before again (the plant resends it)."""
        estimate = self.answers.get(stamp)
        if estimate is None:
            return
        answer = self.answer if stamp == self.answers.last else (
            estimate_road_force_bytes(stamp, estimate, self.state_names),
            estimate_state_bytes(stamp, estimate, self.state_names))
        for publisher, message in zip(self.publishers, answer):
            publisher.publish(message)

    def stale(self, clock_ns):
        """Realtime, sensors stale: nothing to send (the controller goes passive)."""

    def report(self):
        """Publish the status now (the node sets this)."""

    def restart(self):
        """Sensors back after a stale period: the filter and delay line start again."""
        self.restarts += 1
        self.core = EstimatorCore(self.plant, self.loop)

    #: What the estimator does while inactive (lifecycle), for /diagnostics.
    inactive = 'sensors not read, no estimates (the controller falls back to passive)'

    def activate(self):
        """Active (lifecycle): the filter and delay line start afresh (what they held is old)."""
        self.core = EstimatorCore(self.plant, self.loop)

    def deactivate(self, clock_ns):
        """Inactive (lifecycle): nothing to do, its sensors are unsubscribed."""

    def describe(self, level, stale, protocol):
        """Return the estimator's task, summary line and own /diagnostics values."""
        message = 'estimating' if protocol.steps else 'waiting for sensors'
        if level == WARN:
            message = 'sensor messages dropped: ' + protocol.step_input.drop_summary()
        elif level != OK:
            message = stale
        return 'estimator', message, {'method': self.method,
                                      'restarts after stale sensors': self.restarts}


class EstimatorNode(StepNode):
    """Estimates the road force per axle from the plant's sensors, one step per stamp."""

    TABLE = ESTIMATOR_PARAMS

    def __init__(self, **options):
        super().__init__('bump_estimator', **options)

    def configure_steps(self, params, timeout):
        """Read the plant's parameters, build the filter and the estimate publishers."""
        plant_params = peer_parameters(self, 'suspension_plant', PLANT_PARAMS,
                                       params['model_file'], timeout)
        try:
            joints = [name.strip() for name in params['sensors.suspension_joints'].split(',')]
            parsers = dict(SENSOR_PARSERS, **{
                'sensors/suspension': named_suspension_parser(joints)})
        except ValueError as error:
            raise ParameterError(f'sensors.suspension_joints: {error}') from None
        try:
            self.plant = VehiclePlant(PlantConfig.from_params(plant_params))
            self.loop = LoopConfig.from_params(
                self.plant.dt, plant_params, params,
                dict(CONTROLLER_PARAMS.defaults(), processing_delay=0.0),
                source=self.get_fully_qualified_name())
        except ValueError as error:
            raise ParameterError(str(error)) from None
        lockstep = plant_params['clock_mode'] == 'lockstep'
        publishers = {topic: self.own(leased_publisher(self, JointState, topic,
                                                       queue_depth(lockstep)))
                      for topic in ('estimate/road_force', 'estimate/state')}
        logic = EstimatorStep(self.plant, self.loop, publishers, params['method'])
        self.get_logger().info(
            f'{params["method"]} estimator, processing delay '
            f'{self.loop.estimator_steps} steps, on the plant model of '
            f'{len(logic.state_names)} states')
        return StepSetup(logic, sensor_inputs(params['method']), parsers, lockstep,
                         self.plant.dt, 'sensors', 'suspension_plant')


def main(args=None):
    """Run the bump_estimator node; return the process exit code."""
    return run_node(EstimatorNode, args=args, node_name='bump_estimator')


if __name__ == '__main__':
    sys.exit(main())
