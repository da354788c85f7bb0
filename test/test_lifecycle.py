# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The estimator and controller as managed (lifecycle) nodes, driven through their services.

In one process, over real DDS on a private domain: the real ``EstimatorNode`` and
``ControllerNode`` with ``autostart: false`` spin in the package's ``LeanExecutor``; the
test's side spins in a second executor: a lifecycle client (``change_state``,
``get_state``, ``<node>/transition_event``, as ``ros2 lifecycle set`` and a lifecycle
manager use them) and a node named ``suspension_plant`` that serves the plant's parameters
(the real ``PLANT_PARAMS`` table declared by the package's ``declare_parameters``, read by
the nodes' configure through ``get_parameters``, as from the real plant) and plays the
lockstep plant's side of the loop: ``/clock`` and one sensor set a step (a constant road
force), the command of that step awaited. The real plant node is not used: it steps only
with a road_profile node, and its run loop is not under test here. Each managed node spins
in a LeanExecutor of its own (as in a process of its own).

Each transition is checked by its result, the state ``get_state`` then gives, the
transition event, and what the nodes publish in that state: ``actuator/command`` (every
step answered: by the law when active, with zero force when inactive), the estimates, and
``/diagnostics`` (the lifecycle state named).

"""

import os
import threading

from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.model.sensors import AT_REST, MEASUREMENTS
from active_suspension.nodes.common import declare_parameters, init
from active_suspension.nodes.controller import ControllerNode
from active_suspension.nodes.estimator import EstimatorNode
from active_suspension.nodes.executor import LeanExecutor
from active_suspension.nodes.messages import clock_message, sensor_messages
from active_suspension.protocol.stamps import step_time_ns
from diagnostic_msgs.msg import DiagnosticArray
from lifecycle_msgs.msg import State, Transition, TransitionEvent
from lifecycle_msgs.srv import ChangeState, GetState
import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ros_process import private_domain_id, wait_for
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState

TIMEOUT = 30.0      # [s] for a service call or a message on a loaded machine
RATE_HZ = PLANT_PARAMS['rate_hz'].default
ROAD_FORCE = 500.0  # [N] the constant road force the sensors read on both axles
#: As bringup starts them in lockstep (the plant's /clock), but managed.
MANAGED = [Parameter('autostart', value=False), Parameter('use_sim_time', value=True)]
ESTIMATOR, CONTROLLER = 'bump_estimator', 'suspension_controller'


class Loop:
    """The test's side: lifecycle client, the plant's parameters and its part of the loop."""

    def __init__(self, context):
        self.context = context
        # The plant's parameters, served as the real plant serves them.
        self.plant = rclpy.create_node('suspension_plant', context=context)
        declare_parameters(self.plant, PLANT_PARAMS)
        self.client = rclpy.create_node('lifecycle_client', context=context)
        reliable = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        self.sensors = [self.plant.create_publisher(kind, topic, reliable) for kind, topic in (
            (Imu, 'sensors/imu'), (JointState, 'sensors/suspension'),
            (JointState, 'sensors/road_force'))]
        self.clock = self.plant.create_publisher(Clock, '/clock', reliable)
        self.lock = threading.Lock()
        self.received = {'commands': [], 'estimates': [], 'diagnostics': [], 'events': []}

        def keep(kind):
            def on_message(message):
                with self.lock:
                    self.received[kind].append(message)
            return on_message
        self.commands = self.client.create_subscription(
            JointState, 'actuator/command', keep('commands'), reliable)
        self.client.create_subscription(JointState, 'estimate/road_force',
                                        keep('estimates'), reliable)
        self.client.create_subscription(DiagnosticArray, '/diagnostics', keep('diagnostics'),
                                        reliable)
        for node in (ESTIMATOR, CONTROLLER):
            self.client.create_subscription(TransitionEvent, f'{node}/transition_event',
                                            keep('events'), QoSProfile(depth=100))
        self.services = {node: (self.client.create_client(ChangeState, f'{node}/change_state'),
                                self.client.create_client(GetState, f'{node}/get_state'))
                         for node in (ESTIMATOR, CONTROLLER)}
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.plant)
        self.executor.add_node(self.client)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()
        self.step = 0

    def messages(self, kind, since=0):
        """Return the messages of ``kind`` received, from index ``since`` on."""
        with self.lock:
            return list(self.received[kind][since:])

    def count(self, kind):
        with self.lock:
            return len(self.received[kind])

    def call(self, client, request):
        assert client.wait_for_service(timeout_sec=TIMEOUT), client.srv_name
        future = client.call_async(request)
        assert wait_for(future.done, TIMEOUT), client.srv_name
        return future.result()

    def change(self, node, transition):
        """Request ``transition`` (a Transition id) of ``node``; return success."""
        return self.call(self.services[node][0], ChangeState.Request(
            transition=Transition(id=transition))).success

    def state(self, node):
        """Return ``node``'s lifecycle state label through its get_state service."""
        return self.call(self.services[node][1], GetState.Request()).current_state.label

    def status(self, node, since, predicate=lambda status: True):
        """Return a /diagnostics status of ``node`` after ``since`` (and its values)."""
        def find():
            for array in self.messages('diagnostics', since):
                for status in array.status:
                    if status.name.startswith(f'/{node}:') and predicate(status):
                        return status
        status = wait_for(find, TIMEOUT)
        assert status is not None, f'no such /diagnostics status of {node}'
        return status, {kv.key: kv.value for kv in status.values}

    def run_steps(self, steps, answered=True):
        """
        Send ``steps`` lockstep sensor sets; return the command (front, rear) of each.

        ``answered`` False: the sets are sent (a little apart) and no command is expected.

        """
        sample = np.array(AT_REST, float)
        sample[MEASUREMENTS.index('road_force_front')] = ROAD_FORCE
        sample[MEASUREMENTS.index('road_force_rear')] = ROAD_FORCE
        noise = np.zeros(len(MEASUREMENTS))
        commands = []
        for _ in range(steps):
            stamp = step_time_ns(self.step, RATE_HZ)
            self.step += 1
            self.clock.publish(clock_message(stamp))
            for publisher, message in zip(self.sensors, sensor_messages(stamp, sample, noise)):
                publisher.publish(message)
            if not answered:
                continue

            def command():
                return next((list(m.effort) for m in self.messages('commands')
                             if m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec
                             == stamp), None)
            found = wait_for(command, TIMEOUT)
            assert found is not None, f'no actuator/command for step {self.step - 1}'
            commands.append(found)
        return commands

    def shutdown(self):
        self.executor.shutdown(timeout_sec=2.0)
        self.plant.destroy_node()
        self.client.destroy_node()


@pytest.fixture
def loop():
    """
    Yield ``(loop, spin)``: the test's side, and ``spin(*nodes)``.

    ``spin`` gives each node a LeanExecutor in a thread of its own, as each runs in a
    process of its own: a configure waits in its executor's thread for its peers' answers.

    """
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    context = rclpy.Context()
    init(args=['test_lifecycle'], context=context, domain_id=private_domain_id())
    test_side = Loop(context)
    spinning = []

    def spin(*managed):
        for node in managed:
            executor = LeanExecutor(context=context)
            executor.add_node(node)
            thread = threading.Thread(target=executor.spin, daemon=True)
            thread.start()
            spinning.append((executor, thread, node))
    try:
        yield test_side, spin
    finally:
        for executor, thread, node in spinning:
            executor.shutdown(timeout_sec=2.0)
            thread.join(timeout=2.0)
            node.destroy_node()
        test_side.shutdown()
        context.try_shutdown()


def test_managed_estimator_and_controller_through_their_lifecycle_services(loop):
    loop, spin = loop
    estimator = EstimatorNode(context=loop.context, parameter_overrides=MANAGED)
    controller = ControllerNode(context=loop.context, parameter_overrides=MANAGED)
    spin(estimator, controller)

    def transition(node, transition_id, goal):
        # the result, the state then, and the transition event (rcl_lifecycle's)
        before = loop.count('events')
        assert loop.change(node, transition_id), (node, transition_id)
        assert loop.state(node) == goal
        assert wait_for(lambda: any(e.goal_state.label == goal
                                    for e in loop.messages('events', before)), TIMEOUT), \
            (node, goal)

    # Unconfigured: the lifecycle services answer, nothing else is there.
    assert loop.state(ESTIMATOR) == 'unconfigured'
    assert loop.state(CONTROLLER) == 'unconfigured'
    assert controller.count_publishers('/actuator/command') == 0
    assert not controller.has_parameter('law')

    # configure: parameters, the plant's read from its get_parameters; inactive.
    since = loop.count('diagnostics')
    transition(ESTIMATOR, Transition.TRANSITION_CONFIGURE, 'inactive')
    status, values = loop.status(ESTIMATOR, since)
    assert values['lifecycle state'] == 'inactive'
    assert status.message.startswith('inactive (lifecycle): sensors not read')
    assert status.level == b'\x01'      # WARN: the car is passive
    # an inactive estimator reads no sensors (a lockstep plant would not start on it)
    assert all(publisher.get_subscription_count() == 0 for publisher in loop.sensors)
    transition(CONTROLLER, Transition.TRANSITION_CONFIGURE, 'inactive')
    status, values = loop.status(CONTROLLER, since)
    assert status.message == 'inactive (lifecycle): zero force (passive)'
    assert values['active'] == 'False'

    # activate the estimator: estimates flow; the inactive controller answers every step
    # with zero force (a lockstep run goes on passive instead of waiting)
    transition(ESTIMATOR, Transition.TRANSITION_ACTIVATE, 'active')
    assert wait_for(lambda: all(p.get_subscription_count() == 1 for p in loop.sensors),
                    TIMEOUT)
    # matched: the controller's estimates input, the test's commands input
    estimates_input = next(s for s in controller.subscriptions
                           if s.topic_name == '/estimate/road_force')
    assert wait_for(lambda: estimates_input.get_publisher_count() == 1, TIMEOUT)
    assert wait_for(lambda: loop.commands.get_publisher_count() == 1, TIMEOUT)
    commands = loop.run_steps(5)
    assert commands == [[0.0, 0.0]] * 5
    estimates = loop.messages('estimates')
    assert len(estimates) >= 5 and estimates[-1].effort[0] == pytest.approx(ROAD_FORCE)

    # activate the controller: the law (counter_force: minus the estimated road force,
    # after its processing delay of one step)
    since = loop.count('diagnostics')
    transition(CONTROLLER, Transition.TRANSITION_ACTIVATE, 'active')
    commands = loop.run_steps(4)
    assert commands[0] == [0.0, 0.0]            # the delay line starts empty
    assert commands[1:] == [[-ROAD_FORCE, -ROAD_FORCE]] * 3
    status, values = loop.status(CONTROLLER, since, lambda s: s.message.startswith('ON'))
    assert values['lifecycle state'] == 'active'
    assert values['active'] == 'True'

    # deactivate: zero force at once, every step still answered, reported passive
    since = loop.count('diagnostics')
    transition(CONTROLLER, Transition.TRANSITION_DEACTIVATE, 'inactive')
    assert loop.run_steps(3) == [[0.0, 0.0]] * 3
    status, values = loop.status(CONTROLLER, since)
    assert status.message == 'inactive (lifecycle): zero force (passive)'
    assert values['lifecycle state'] == 'inactive'

    # the paper's switch while inactive: OFF; activate again: the law as switched (OFF,
    # zero force), then ON again from the next step
    controller.set_parameters([Parameter('active', value=False)])
    transition(CONTROLLER, Transition.TRANSITION_ACTIVATE, 'active')
    assert loop.run_steps(2) == [[0.0, 0.0]] * 2
    controller.set_parameters([Parameter('active', value=True)])
    commands = loop.run_steps(3)
    assert commands[-1] == [-ROAD_FORCE, -ROAD_FORCE]
    since = loop.count('diagnostics')
    status, values = loop.status(CONTROLLER, since, lambda s: s.message.startswith('ON'))
    assert values['law'] == 'counter_force'

    # deactivate the estimator: it unsubscribes and publishes no estimates; the controller
    # gets no step to answer (its fallback to passive is the plant's command_timeout)
    since = loop.count('diagnostics')
    transition(ESTIMATOR, Transition.TRANSITION_DEACTIVATE, 'inactive')
    assert wait_for(lambda: all(p.get_subscription_count() == 0 for p in loop.sensors),
                    TIMEOUT)
    estimates, commands = loop.count('estimates'), loop.count('commands')
    loop.run_steps(3, answered=False)
    assert loop.status(ESTIMATOR, since)[0].message.startswith('inactive (lifecycle)')
    assert loop.count('estimates') == estimates and loop.count('commands') == commands

    # cleanup (from inactive): everything released, unconfigured; nothing published
    transition(CONTROLLER, Transition.TRANSITION_DEACTIVATE, 'inactive')
    transition(CONTROLLER, Transition.TRANSITION_CLEANUP, 'unconfigured')
    assert wait_for(lambda: loop.client.count_publishers('/actuator/command') == 0, TIMEOUT)
    assert controller.count_publishers('/actuator/command') == 0
    assert not [s for s in controller.services if s.srv_name.endswith('set_active')]
    assert not list(controller.timers)
    assert [s.topic_name for s in controller.subscriptions] == ['/clock']    # use_sim_time
    assert [p.topic_name for p in controller.publishers] == ['/parameter_events']
    # configure again after a cleanup works (parameters stay declared)
    transition(CONTROLLER, Transition.TRANSITION_CONFIGURE, 'inactive')
    transition(CONTROLLER, Transition.TRANSITION_CLEANUP, 'unconfigured')

    # shutdown, from unconfigured and from inactive: finalized, the process would end
    transition(CONTROLLER, Transition.TRANSITION_UNCONFIGURED_SHUTDOWN, 'finalized')
    transition(ESTIMATOR, Transition.TRANSITION_INACTIVE_SHUTDOWN, 'finalized')
    assert controller.finished.done() and estimator.finished.done()
    assert not list(estimator.timers)
    assert [s.topic_name for s in estimator.subscriptions] == ['/clock']
    assert wait_for(lambda: loop.client.count_publishers('/estimate/road_force') == 0,
                    TIMEOUT)


def test_a_refused_parameter_fails_the_configure_and_leaves_the_node_unconfigured(loop, capfd):
    # The reasons are read from the nodes' log output (stderr), not /rosout: rcl keeps one
    # rosout publisher per logger name for the whole process, so after another test module
    # made a bump_estimator in this pytest process (test_contract), this one's /rosout lines
    # went to that one's publisher and never arrived (each node has a process of its own
    # outside the tests)
    logged = []

    def log_output():
        logged.append(capfd.readouterr().err)
        return ''.join(logged)

    loop, spin = loop
    estimator = EstimatorNode(context=loop.context, parameter_overrides=MANAGED)
    controller = ControllerNode(context=loop.context, parameter_overrides=MANAGED + [
        Parameter('gain', value=99.0)])
    spin(estimator, controller)
    assert loop.change(ESTIMATOR, Transition.TRANSITION_CONFIGURE)
    before = loop.count('events')
    assert not loop.change(CONTROLLER, Transition.TRANSITION_CONFIGURE)
    assert loop.state(CONTROLLER) == 'unconfigured'
    # the event: configuring, back to unconfigured
    assert wait_for(lambda: any(e.start_state.id == State.TRANSITION_STATE_CONFIGURING and
                                e.goal_state.id == State.PRIMARY_STATE_UNCONFIGURED
                                for e in loop.messages('events', before)), TIMEOUT)
    # the reason, one line
    reason = 'configure failed, unconfigured: suspension_controller.gain: 99 is above the ' \
        'maximum 10'
    assert wait_for(lambda: f'[{CONTROLLER}]: {reason}' in log_output(), TIMEOUT), \
        log_output()
    # nothing published, nothing left: no command publisher, no /diagnostics of it
    assert controller.count_publishers('/actuator/command') == 0
    assert not list(controller.timers)
    assert [s.topic_name for s in controller.subscriptions] == ['/clock']    # use_sim_time
    assert [p.topic_name for p in controller.publishers] == ['/parameter_events']
    assert not [s for array in loop.messages('diagnostics') for s in array.status
                if s.name.startswith(f'/{CONTROLLER}:')]
    # a configure again fails the same way (the refused value is the node's override)
    assert not loop.change(CONTROLLER, Transition.TRANSITION_CONFIGURE)
    assert loop.state(CONTROLLER) == 'unconfigured'
    # an exception in a transition: logged, error processing releases everything, and the
    # node ends unconfigured (rclpy's on_error path)
    assert loop.state(ESTIMATOR) == 'inactive'

    def broken():
        raise RuntimeError('filter broke')
    estimator.logic.activate = broken
    assert not loop.change(ESTIMATOR, Transition.TRANSITION_ACTIVATE)
    assert loop.state(ESTIMATOR) == 'unconfigured'
    reason = 'activate failed: RuntimeError: filter broke; error processing releases ' \
        'everything (unconfigured)'
    assert wait_for(lambda: f'[{ESTIMATOR}]: {reason}' in log_output(), TIMEOUT), \
        log_output()
    assert [p.topic_name for p in estimator.publishers] == ['/parameter_events']
    assert estimator.logic is None
