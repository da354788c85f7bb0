# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
A bare relay chain with the node graph's processes, hops and message types (no physics).

``python bench/relay_chain.py ROLE STEPS``, ROLE one of ``plant``, ``road``, ``estimator``,
``controller``: each process only forwards messages as the graph's node of that name does in
lockstep mode, with the same QoS and the same protocol: ``/clock`` t[k] -> ``road/profile``
samples up to ``LOOKAHEAD`` steps ahead; the plant sends step k's three sensor messages
stamped t[k + SENSOR_STEPS] -> two estimates (the controller reads ``estimate/road_force``
only, as the graph's does for the paper's law) -> ``actuator/command``, and finishes step k
(``suspension/state``, ``actuator/state``, the next ``/clock``) once the command stamped
t[k - ACTUATOR_STEPS] is in (the paper's 1 and 2 steps), after the first command has come
back. The road, estimator and controller relays run with ``use_sim_time`` (rclpy's own
``/clock`` subscription in each, as in the graph), every relay spins in the executor the
graph's nodes use (:func:`~active_suspension.nodes.executor.make_executor`), and the plant
sends a finished step's other messages after the next step's sensors and every relay fills
one message per topic again, as the graph's nodes do. So its rate is the rclpy and DDS limit
of the graph on this machine. The plant role prints ``steps seconds`` at the end; an
unanswered step is sent again after 0.1 s.

"""

import sys
import time

from active_suspension.contract import GRAPH_DEPTH
from active_suspension.nodes.common import lean_publisher, lean_subscription
from active_suspension.nodes.executor import make_executor
from active_suspension.nodes.messages import clock_message, joint_state, stamp_ns, time_message
import rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState

QUEUE_DEPTH = GRAPH_DEPTH['lockstep']

NAMES = ('front', 'rear')
#: The protocol's constants (the paper scenario's and road_profile's defaults).
SENSOR_STEPS, ACTUATOR_STEPS, LOOKAHEAD = 1, 2, 10
PERIOD_NS = 1_000_000
RESEND_PERIOD = 0.1  # [s]


class Relay(Node):
    """One process of the relay chain."""

    def __init__(self, role, steps):
        # The graph's estimator, controller and road run with use_sim_time: rclpy's own
        # /clock subscription in each, as there.
        super().__init__(f'relay_{role}', parameter_overrides=[
            Parameter('use_sim_time', value=role != 'plant')])
        self.role, self.steps, self.step = role, steps, 0
        self.done = False
        self.pending = {}
        self.deferred = []
        self.messages, self.imu = {}, Imu()
        self.roads, self.commands = set(), set()
        self.sensed = self.connected = False
        self.next_road = 0
        self.progress = time.monotonic()
        if role == 'plant':
            self.clock = lean_publisher(self, Clock, '/clock', QUEUE_DEPTH)
            self.sensors = [lean_publisher(self, Imu, 'sensors/imu', QUEUE_DEPTH),
                            lean_publisher(self, JointState, 'sensors/suspension', QUEUE_DEPTH),
                            lean_publisher(self, JointState, 'sensors/road_force', QUEUE_DEPTH)]
            self.state = lean_publisher(self, JointState, 'suspension/state', QUEUE_DEPTH)
            self.actuator = lean_publisher(self, JointState, 'actuator/state', QUEUE_DEPTH)
            self.road = lean_subscription(self, JointState, 'road/profile', self.on_road,
                                          QUEUE_DEPTH)
            self.command = lean_subscription(self, JointState, 'actuator/command',
                                             self.on_command, QUEUE_DEPTH)
            self.timer = self.create_timer(0.02, self.on_start)
            self.resend = self.create_timer(RESEND_PERIOD, self.on_resend)
        elif role == 'road':
            self.out = lean_publisher(self, JointState, 'road/profile', QUEUE_DEPTH)
            self.sub = lean_subscription(self, Clock, '/clock', self.on_clock, QUEUE_DEPTH)
        elif role == 'estimator':
            self.out = [lean_publisher(self, JointState, 'estimate/road_force', QUEUE_DEPTH),
                        lean_publisher(self, JointState, 'estimate/state', QUEUE_DEPTH)]
            self.subs = [lean_subscription(self, t, n, lambda m, n=n: self.on_set(n, m, 3),
                                           QUEUE_DEPTH)
                         for t, n in ((Imu, 'sensors/imu'), (JointState, 'sensors/suspension'),
                                      (JointState, 'sensors/road_force'))]
        else:
            self.out = lean_publisher(self, JointState, 'actuator/command', QUEUE_DEPTH)
            # The paper's law (counter_force) reads estimate/road_force only, so the graph's
            # controller subscribes only that (estimate/state has no reader in either).
            self.subs = [lean_subscription(self, JointState, 'estimate/road_force',
                                           lambda m: self.on_set('estimate/road_force', m, 1),
                                           QUEUE_DEPTH)]

    def on_start(self):
        if (self.road.get_publisher_count() and self.command.get_publisher_count()
                and self.clock.get_subscription_count()
                and all(p.get_subscription_count() for p in self.sensors)):
            self.timer.cancel()
            self.start = self.progress = time.monotonic()
            self.clock.publish(clock_message(0))
            self.publish_sensors(0)
            self.advance()

    def on_resend(self):
        if hasattr(self, 'start') and not self.done and \
                time.monotonic() - self.progress > RESEND_PERIOD:
            self.clock.publish(clock_message(self.step * PERIOD_NS))
            self.publish_sensors(max(self.step - ACTUATOR_STEPS, 0) if self.connected else 0)
            self.progress = time.monotonic()

    def on_clock(self, message):
        horizon = stamp_ns(message.clock) // PERIOD_NS + LOOKAHEAD
        while self.next_road <= horizon:
            self.out.publish(self.message('road', NAMES, self.next_road * PERIOD_NS))
            self.next_road += 1

    def publish_sensors(self, index):
        stamp = index * PERIOD_NS
        self.imu.header.stamp = time_message(stamp)
        self.sensors[0].publish(self.imu)
        self.sensors[1].publish(self.message('suspension', NAMES * 2, stamp))
        self.sensors[2].publish(self.message('road_force', NAMES, stamp))

    def on_road(self, message):
        self.roads.add(stamp_ns(message.header.stamp) // PERIOD_NS)
        self.advance()

    def advance(self):
        # As the graph's plant: a finished step's suspension/state, actuator/state and next
        # /clock go out after the next step's sensors (or when the plant waits).
        try:
            self.advance_steps()
        finally:
            deferred, self.deferred = self.deferred, []
            for publisher, what in deferred:
                publisher.publish(clock_message(what) if publisher is self.clock
                                  else self.message(*what))

    def advance_steps(self):
        while not self.done:
            k = self.step
            if not self.connected and (self.sensed or SENSOR_STEPS > 0):
                if 0 not in self.commands:
                    return
                self.connected = True
                for index in range(1, SENSOR_STEPS):
                    self.publish_sensors(index)
            if not self.sensed:
                if k not in self.roads:
                    return
                self.roads.discard(k)
                self.publish_sensors(k + SENSOR_STEPS)
                self.sensed = True
                continue
            needed = k - ACTUATOR_STEPS
            if needed >= 0 and needed not in self.commands:
                return
            self.commands.discard(needed)
            stamp = k * PERIOD_NS
            self.deferred += [(self.state, ('state', ('front', 'center', 'rear'), stamp)),
                              (self.actuator, ('actuator', NAMES, stamp))]
            self.step += 1
            self.sensed = False
            self.progress = time.monotonic()
            if self.step >= self.steps:
                print(self.step, time.monotonic() - self.start, flush=True)
                self.done = True
                return
            self.deferred.append((self.clock, self.step * PERIOD_NS))

    def on_set(self, topic, message, count):
        stamp = stamp_ns(message.header.stamp)
        entry = self.pending.setdefault(stamp, set())
        entry.add(topic)
        if len(entry) < count:
            return
        del self.pending[stamp]
        if self.role == 'estimator':
            self.out[0].publish(self.message('road_force', NAMES, stamp))
            self.out[1].publish(self.message('state', ['x'] * 6, stamp))
        else:
            self.out.publish(self.message('command', NAMES, stamp))

    def message(self, key, names, stamp):
        # as the graph's nodes: one message per topic, filled again (a publish copies it)
        self.messages[key] = joint_state(names, stamp, into=self.messages.get(key))
        return self.messages[key]

    def on_command(self, message):
        self.commands.add(stamp_ns(message.header.stamp) // PERIOD_NS)
        self.advance()


def main():
    """Run one relay process until its steps are done (plant) or Ctrl-C."""
    role, steps = sys.argv[1], int(sys.argv[2])
    rclpy.init()
    node = Relay(role, steps)
    executor = make_executor()      # the graph's (ACTIVE_SUSPENSION_EXECUTOR chooses)
    executor.add_node(node)
    try:
        while rclpy.ok() and not node.done:
            executor.spin_once(timeout_sec=0.1)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
