# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The suspension_controller node: estimates in, actuator force commands out.

Wiring of :class:`~active_suspension.sim.closed_loop.ControllerCore` into the step protocol
(:class:`~active_suspension.nodes.step_node.StepNode`): ``estimate/road_force`` (and
``estimate/state`` for a law that reads the whole state) of one stamp in, one
``actuator/command`` with that stamp out. Realtime, with stale estimates it sends zero
force every watchdog period (the passive car) until they return. The paper's switch is the
service ``controller/set_active`` (std_srvs/SetBool) and the parameter ``active``; ``gain``
and the damping parameters may change at run time. The vehicle comes from the
``suspension_plant`` node, the loop delay from ``bump_estimator``, the preview law's speed
from ``road_profile``, when it configures. A managed node
(:class:`~active_suspension.nodes.step_node.StepNode`): from its configure on it reads its
estimates; while inactive it answers every step with zero force (the passive car: in
lockstep the run goes on instead of waiting for commands), reported on ``/diagnostics``;
activated again, its law starts afresh, switched as ``active`` says.

With a ``preview`` law whose ``preview.front_source`` or ``rear_source`` is
``perception`` it also reads ``road/preview`` (sensor_msgs/PointCloud2,
:func:`~active_suspension.nodes.cloud.preview_points`) into a
:class:`~active_suspension.control.preview.PreviewBuffer` (a bad preview dropped and
counted by reason, WARN on ``/diagnostics`` while the drops grow); road_profile's
``perception.*`` parameters must say it publishes it. In lockstep a complete step waits
for the capture it needs (:class:`~active_suspension.protocol.preview.PreviewGate`; after
``input_timeout`` it goes on without, counted), so that the run equals ``suspension
simulate``; in realtime a preview is used as it comes.

On a car without the simulator the peers' parameters come from the ``model_file``, and
``effort_command.joints`` sends every command also in ros2_control's effort convention, on
``effort_controller/commands`` (remap it to the forward command controller's
``<name>/commands``).

Run: ``ros2 run active_suspension controller --ros-args --params-file config/X.yaml``.

"""

import dataclasses
import sys
import time

from active_suspension.control.laws import STATE_LAWS
from active_suspension.control.parameters import CONTROLLER_PARAMS, ESTIMATOR_PARAMS
from active_suspension.control.preview import (
    preview_buffer, PREVIEW_DROP_REASONS, PreviewError, uses_perception)
from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.model.plant import PlantConfig, VehiclePlant
from active_suspension.nodes.cdr import read_joint_state
from active_suspension.nodes.cloud import preview_points
from active_suspension.nodes.common import (
    changed_values, parameter_values, peer_parameters, run_node)
from active_suspension.nodes.guard import leased_publisher
from active_suspension.nodes.messages import (
    command_bytes, effort_command_message, estimate_from_values, estimate_parsers,
    queue_depth, stamp_ns)
from active_suspension.nodes.step_node import AnswerMemory, StepNode, StepSetup
from active_suspension.params import Param, ParameterError, ParamTable
from active_suspension.protocol.preview import PreviewGate
from active_suspension.protocol.status import OK, WARN
from active_suspension.road.parameters import ROAD_PROFILE_PARAMS
from active_suspension.road.perception import PreviewSchedule
from active_suspension.sim.closed_loop import ControllerCore, LoopConfig
from active_suspension.vehicle import AXLES
import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState, PointCloud2
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool

#: The ros2_control effort command (a forward command controller's ``commands``).
EFFORT_TOPIC = 'effort_controller/commands'

#: The estimate topics of one step: the per-axle values, and the full state (read by the
#: laws of :data:`~active_suspension.control.laws.STATE_LAWS` only).
ESTIMATE_TOPICS = ('estimate/road_force', 'estimate/state')
#: Longest realtime gap between two estimates whose missing steps are computed on the one
#: before (:meth:`ControllerStep.compute`) [steps]: the steps an estimator computes in one
#: wake-up and answers the newest of are fewer than the synchronizer's pending steps (64).
#: A longer gap is a silence of the estimates, not answers skipped: the law goes on from
#: where it was, and a silence of ``input_timeout`` is a stale input.
MAX_FILL = 64


def estimate_topics(law):
    """Return the estimate topics the controller subscribes for ``law``."""
    return ESTIMATE_TOPICS if law in STATE_LAWS else ESTIMATE_TOPICS[:1]


#: What the preview law reads from the road_profile node.
_ROAD_SPEED = ParamTable('road_profile', [
    Param('speed_source', str, 'parameter', 'Where the speed comes from'),
    Param('speed', float, 10.0, 'Vehicle speed [m/s]'),
])

#: What a preview law that reads ``road/preview`` reads from the road_profile node: its
#: speed, wheelbase, and whether and how it publishes the preview.
_ROAD_PERCEPTION = ParamTable('road_profile', [ROAD_PROFILE_PARAMS[name] for name in (
    'speed_source', 'speed', 'wheelbase', 'perception.enabled', 'perception.rate',
    'perception.latency', 'perception.front_offset')])


def perception_problem(road, plant_params):
    """
    Return why road_profile's parameters ``road`` cannot feed the perception law, or None.

    As the offline simulator refuses the scenario: no ``road/preview`` (``perception.
    enabled`` false), or a sensor whose front axle is not the plant's.

    """
    if not road['perception.enabled']:
        return ('preview.front_source, preview.rear_source: a perception source reads '
                'road/preview, but road_profile perception.enabled is false')
    if road['perception.front_offset'] != plant_params['vehicle.a_front']:
        return (f"road_profile perception.front_offset {road['perception.front_offset']:g} m "
                f"is not suspension_plant vehicle.a_front ({plant_params['vehicle.a_front']:g}"
                ' m): the preview would be of another place')
    return None


def effort_order(params):
    """
    Return, per joint of ``effort_command.joints`` in its order, the axle index it takes.

    Empty when ``effort_command.joints`` is empty (no effort command sent).

    Raises
    ------
    ParameterError
        A joint that is neither ``effort_command.front_joint`` nor ``rear_joint``, one of
        them missing or repeated, or the two the same name.

    """
    text = params['effort_command.joints'].strip()
    if not text:
        return []
    joints = [name.strip() for name in text.split(',')]
    axles = {params['effort_command.front_joint']: 0, params['effort_command.rear_joint']: 1}
    problem = None
    if len(axles) != 2:
        problem = 'effort_command.front_joint and rear_joint are the same name'
    elif sorted(joints) != sorted(axles):
        problem = (f'{joints} must name effort_command.front_joint '
                   f'{params["effort_command.front_joint"]!r} and rear_joint '
                   f'{params["effort_command.rear_joint"]!r}, once each')
    if problem:
        raise ParameterError(f'effort_command.joints: {problem}')
    return [axles[name] for name in joints]


class CommandPublisher:
    """
    Publishes each ``actuator/command`` and, configured, its ros2_control effort twin.

    ``commands``: the JointState publisher; ``efforts``: the Float64MultiArray publisher of
    ``effort_controller/commands`` (or None) and ``order`` its joints' axles
    (:func:`effort_order`): every command, resend and zero force goes out on both.

    """

    def __init__(self, commands, efforts=None, order=()):
        self.commands, self.efforts, self.order = commands, efforts, list(order)
        self._effort = None

    def publish(self, message):
        """Publish a command (a JointState, or its bytes: effort per axle) on every output."""
        self.commands.publish(message)
        if self.efforts is not None:
            effort = read_joint_state(message).effort if isinstance(message, bytes) \
                else message.effort
            self._effort = effort_command_message(effort, self.order, into=self._effort)
            self.efforts.publish(self._effort)


class ControllerStep:
    """
    The controller's step: the law on one step's estimates, its command as a message.

    ``publisher``: ``actuator/command`` (an object with ``publish(message)``); ``lockstep``:
    the plant's clock mode; ``passive``: inactive (lifecycle), every step answered with zero
    force until :meth:`activate`; ``preview``: the
    :class:`~active_suspension.control.preview.PreviewBuffer` of ``road/preview`` (a law
    that reads it; kept across restarts) and ``gate`` its lockstep
    :class:`~active_suspension.protocol.preview.PreviewGate`.

    """

    def __init__(self, plant, loop, speed, publisher, lockstep=True, passive=False,
                 preview=None, gate=None, frame_id=None):
        self.plant, self.speed, self.publisher = plant, speed, publisher
        self.preview, self.gate, self.frame_id = preview, gate, frame_id
        self.core = ControllerCore(plant, loop, speed, preview)
        self._drops_seen = (0, 0)   # preview drops and give-ups at the last periodic status
        # Without estimate/state the laws get a zero state, which they do not read.
        self.no_state = np.zeros(plant.model.nstates)
        self.answer = None
        self.answers = AnswerMemory()
        self.passive = passive      # inactive (lifecycle): zero force
        self.lockstep = lockstep
        self.zero = np.zeros(2)
        self._dt_ns = round(plant.dt * 1e9)
        self._last = None       # (stamp, estimate) of the step computed last
        self.filled = 0         # steps computed on the estimate before (see compute)

    def compute(self, stamp, values):
        """
        Return the command of one step's checked estimates [N] (inactive: zero).

        Realtime: an estimator that fell behind answers only the newest of the steps it
        computed in one wake-up, so steps between two estimates can be missing. The law
        and the processing delay line step once per step of time, not per estimate (else
        the delay would stretch, and a law with memory run slow): each missing step of a
        gap of at most :data:`MAX_FILL` steps is computed on the estimate before it, as a
        controller at its own rate holds its newest input, and counted (``filled``).
        In lockstep every step comes.

        """
        if self.passive:
            return self.zero
        estimate = estimate_from_values(
            values['estimate/road_force'], values.get('estimate/state', self.no_state))
        last = self._last
        if last is not None and not self.lockstep:
            gap = (stamp - last[0]) // self._dt_ns
            if gap <= MAX_FILL:
                for j in range(1, gap):
                    self.core.step(last[1], last[0] + j * self._dt_ns)
                    self.filled += 1
        self._last = (stamp, estimate)
        return self.core.step(estimate, stamp)

    def take_preview(self, message, now_ns=None):
        """
        Put a ``road/preview`` into the buffer; return the PreviewError it was dropped for.

        ``now_ns``: the node's clock (realtime: a preview older than ``preview.max_age`` on
        arrival is dropped); None in lockstep. None returned: taken (or a repeat).

        """
        try:
            stamp, x, z = preview_points(message, self.frame_id)
        except PreviewError as error:
            self.preview.drop(error, stamp_ns(message.header.stamp))
            return error
        try:
            self.preview.add(stamp, x, z, now_ns=now_ns)
        except PreviewError as error:     # counted by the buffer
            return error
        return None

    def may_compute(self, stamp, wall):
        """Lockstep: whether the step at ``stamp`` has its preview (or waited for it)."""
        return self.gate.ready(stamp, wall)

    def send(self, stamp, force):
        """Publish a step's command (serialized: :func:`~.messages.command_bytes`)."""
        self.answer = command_bytes(stamp, force)
        self.publisher.publish(self.answer)
        self.answers.keep(stamp, force)

    def resend(self, stamp):
        """Publish the command of a step answered before again (the plant resends it)."""
        force = self.answers.get(stamp)
        if force is not None:
            self.publisher.publish(self.answer if stamp == self.answers.last
                                   else command_bytes(stamp, force))

    def stale(self, clock_ns):
        """Realtime, estimates stale: zero force, stamped with the node's clock."""
        self.publisher.publish(command_bytes(max(clock_ns, 0), (0.0, 0.0)))

    def report(self):
        """Publish the status now (the node sets this)."""

    def restart(self):
        """Estimates back: a fresh law and processing delay line, switched as before."""
        core = ControllerCore(self.plant, self.core.loop, self.speed, self.preview)
        core.set_active(self.core.active)
        self.core = core
        self._last = None

    #: What the controller does while inactive (lifecycle), for /diagnostics.
    inactive = 'zero force (passive)'

    def activate(self):
        """Active (lifecycle): the configured law afresh, the paper's switch as it is set."""
        self.passive = False
        self.restart()

    def deactivate(self, clock_ns):
        """
        Inactive (lifecycle): every step is answered with zero force from now on.

        Realtime: one zero command at once too, so that the plant does not hold the last
        force until the next step's answer.

        """
        self.passive = True
        if not self.lockstep:
            self.stale(clock_ns)

    def describe(self, level, stale, protocol):
        """Return the controller's task, summary line and own /diagnostics values."""
        active = self.core.active and not self.passive
        message = ('ON' if active else 'OFF') + (
            ', waiting for estimates' if protocol.steps == 0 else '')
        if level == WARN:
            message += ', estimates dropped: ' + protocol.step_input.drop_summary()
        elif level != OK:
            message = stale + (', zero force (passive)' if protocol.stale else '')
        return 'controller', message, {
            'law': self.core.loop.law, 'active': active,
            'fallbacks to passive': protocol.stale_periods,
            'zero commands in fallback': protocol.stale_ticks,
            'steps on the estimate before (a newer one came)': self.filled,
            **self.preview_values(protocol)}

    def preview_values(self, protocol):
        """Return the /diagnostics values of ``road/preview`` (none without a buffer)."""
        buffer = self.preview
        if buffer is None:
            return {}
        road = getattr(self.core.law, 'road', None)
        fallbacks = road.fallbacks if road is not None else (0, 0)
        values = {'previews received': buffer.received,
                  'previews repeated': buffer.repeated,
                  'previews dropped': sum(buffer.dropped.values()),
                  **{f'previews dropped {reason}': buffer.dropped[reason]
                     for reason in PREVIEW_DROP_REASONS},
                  **{f'preview fallback steps {axle}': int(count)
                     for axle, count in zip(AXLES, fallbacks)}}
        if self.gate is not None:
            values['preview steps given up'] = self.gate.given_up
            values['steps waiting for a preview'] = protocol.held
        return values

    def side_status(self, window=True):
        """
        Return ``(level, text)`` of ``road/preview``: WARN while its drops grow.

        Growing: more dropped (or, lockstep, steps gone on without their preview) than at
        the last periodic status (``window``: this is one, the counts roll).

        """
        if self.preview is None:
            return OK, ''
        dropped = sum(self.preview.dropped.values())
        given_up = self.gate.given_up if self.gate is not None else 0
        seen = self._drops_seen
        if window:
            self._drops_seen = (dropped, given_up)
        parts = []
        if dropped > seen[0]:
            parts.append('road/preview dropped: ' + ', '.join(
                f'{count} {reason}' for reason, count in self.preview.dropped.items()
                if count))
        if given_up > seen[1]:
            parts.append(f'{given_up} steps computed without their preview (not in within '
                         'input_timeout)')
        return (WARN, '; '.join(parts)) if parts else (OK, '')


class ControllerNode(StepNode):
    """Runs the control law on each step's estimate and commands the actuators."""

    TABLE = CONTROLLER_PARAMS
    INPUTS_WHILE_INACTIVE = True

    def __init__(self, **options):
        self._callbacks_added = False
        super().__init__('suspension_controller', **options)

    def configure_steps(self, params, timeout):
        """Read the peers' parameters; build the law, the command publisher, the switch."""
        if not self._callbacks_added:   # once: a later configure finds them in place
            self.add_on_set_parameters_callback(self.on_set_parameters)
            self.add_post_set_parameters_callback(self.on_parameters_set)
            self._callbacks_added = True
        order = effort_order(params)
        model_file = params['model_file']
        plant_params = peer_parameters(self, 'suspension_plant', PLANT_PARAMS, model_file,
                                       timeout)
        estimator_params = peer_parameters(self, 'bump_estimator', ESTIMATOR_PARAMS,
                                           model_file, timeout)
        speed = None
        perception = uses_perception(params)
        if params['law'] == 'preview':
            road = peer_parameters(self, 'road_profile',
                                   _ROAD_PERCEPTION if perception else _ROAD_SPEED,
                                   model_file, timeout)
            speed = road['speed'] if road['speed_source'] == 'parameter' else None
        lockstep = plant_params['clock_mode'] == 'lockstep'
        buffer = gate = None
        if perception:
            problem = perception_problem(road, plant_params)
            if problem:
                raise ParameterError(problem)
            # as suspension simulate builds it (sim/offline.py preview_feed); in realtime a
            # preview is used as it arrives
            buffer = preview_buffer(params, road['perception.latency'] if lockstep else 0.0,
                                    params['preview.speed'] if speed is None else speed,
                                    road['wheelbase'])
            if lockstep:
                gate = PreviewGate(PreviewSchedule(road['perception.rate'],
                                                   road['perception.latency']),
                                   buffer, params['input_timeout'])
        try:
            plant = VehiclePlant(PlantConfig.from_params(plant_params))
            loop = LoopConfig.from_params(plant.dt, plant_params, estimator_params,
                                          params, source=self.get_fully_qualified_name())
        except ValueError as error:
            raise ParameterError(str(error)) from None
        publisher = CommandPublisher(self.own(leased_publisher(
            self, JointState, 'actuator/command', queue_depth(lockstep))))
        if order:
            publisher = CommandPublisher(publisher.commands, self.own(leased_publisher(
                self, Float64MultiArray, EFFORT_TOPIC, queue_depth(lockstep))), order)
        logic = ControllerStep(plant, loop, speed, publisher, lockstep, passive=True,
                               preview=buffer, gate=gate, frame_id=params['preview.frame_id'])
        self.own(self.create_service(SetBool, 'controller/set_active', self.on_set_active))
        self.get_logger().info(
            f'law {params["law"]!r}, {"ON" if logic.core.active else "OFF"}, processing '
            f'delay {loop.controller_steps} steps, loop delay {loop.loop_steps} steps')
        if buffer is not None:
            self.get_logger().info(
                f'road/preview in {params["preview.frame_id"]!r}, '
                + (f'lockstep: each step waits for its capture '
                   f'({road["perception.rate"]:g} Hz, {road["perception.latency"]:g} s '
                   'latency)' if lockstep else 'used as it arrives'))
        return StepSetup(logic, dict.fromkeys(estimate_topics(params['law']), JointState),
                         estimate_parsers(list(plant.model.states)), lockstep, plant.dt,
                         'estimates', 'bump_estimator',
                         logic.may_compute if gate is not None else None)

    def side_inputs(self):
        """``road/preview`` for a law that reads it (sensor QoS, as the estimates')."""
        if self.logic is None or self.logic.preview is None:
            return []
        return [(PointCloud2, 'road/preview', self.on_preview,
                 self.input_qos('road/preview'))]

    def on_preview(self, message):
        """Take a ``road/preview``; in lockstep a step held for it may go now."""
        logic = self.logic
        if logic is None or logic.preview is None:
            return
        error = logic.take_preview(message, None if self.lockstep else self._clock_ns())
        if error is not None:
            self.log.warning(f'dropped a road/preview ({error.reason}): {error}',
                             throttle=5.0)
        if self.setup.may_compute is not None:
            self.protocol.retry(time.monotonic())

    def on_set_active(self, request, response):
        """Switch the active system ON or OFF (sets the ``active`` parameter)."""
        result = self.set_parameters([Parameter('active', value=bool(request.data))])[0]
        response.success = result.successful
        if result.successful:
            last = self.protocol.last_stamp
            after = 'the first step' if last is None else f'the step after {last * 1e-9:.9f} s'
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
        """Use the accepted values from the next step on (unconfigured: at configure)."""
        self.params = CONTROLLER_PARAMS.validate(parameter_values(self, CONTROLLER_PARAMS))
        if self.logic is None:
            return
        core = self.logic.core
        core.loop = dataclasses.replace(core.loop, controller=dict(self.params))
        core.set_active(self.params['active'])
        self.get_logger().info(
            f'law {self.params["law"]!r} {"ON" if core.active else "OFF"}, gain '
            f'{self.params["gain"]:g}')


def main(args=None):
    """Run the suspension_controller node; return the process exit code."""
    return run_node(ControllerNode, args=args, node_name='suspension_controller')


if __name__ == '__main__':
    sys.exit(main())
