# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""The rclpy side shared by the estimator and controller: inputs in, one answer a step."""

import collections
import functools
import time

from active_suspension.contract import NODES, qos_reliable
from active_suspension.nodes.common import diagnostic_array, lean_publisher, NodeLog
from active_suspension.nodes.guard import (
    describe_publishers, guarded_subscription, input_qos, plant_is_up, QosProblems)
from active_suspension.nodes.messages import queue_depth
from active_suspension.protocol.inputs import MAX_PENDING, StepInput
from active_suspension.protocol.publishers import ClockWatch, PublisherGuard
from active_suspension.protocol.status import ERROR, WARN
from active_suspension.protocol.step import StepProtocol, WATCHDOG_PERIOD
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

#: Wall-time period of the /diagnostics status [s].
DIAGNOSTICS_PERIOD = 1.0


class AnswerMemory:
    """The answers of the last ``size`` steps by stamp, to answer a resend of one again."""

    def __init__(self, size=MAX_PENDING):
        self.size = size
        self.last = None
        self._answers = collections.OrderedDict()

    def keep(self, stamp, answer):
        """Keep the answer to the step at ``stamp`` [ns]."""
        self._answers[stamp] = answer
        self.last = stamp
        if len(self._answers) > self.size:
            self._answers.popitem(last=False)

    def get(self, stamp):
        """Return the answer to the step at ``stamp``, or None when it is not kept."""
        return self._answers.get(stamp)


class StepNode(Node):
    """
    A node driven by the plant's steps: subscribes its inputs and answers each step once.

    Subclasses call :meth:`start_steps` at the end of ``__init__`` with their step logic
    (:class:`~active_suspension.nodes.estimator.EstimatorStep`,
    :class:`~active_suspension.nodes.controller.ControllerStep`): ``compute(stamp, values)``,
    the outbox ``send``, ``resend``, ``stale``, and ``restart()`` and ``describe()``.

    """

    def start_steps(self, logic, inputs, parsers, lockstep, dt, params, what, publisher):
        """
        Subscribe ``inputs`` (topic -> message type) and start the step protocol.

        ``parsers``: topic -> checked reader of a message; ``params``: the node's
        ``input_*`` parameters; ``what``: its inputs in the texts (``'sensors'``);
        ``publisher``: the node expected to publish every input (``suspension_plant``).

        """
        self.logic = logic
        logic.report = self.report
        self.lockstep = lockstep
        self.depth = queue_depth(lockstep)
        self.diagnostics_publisher = lean_publisher(
            self, DiagnosticArray, '/diagnostics', self.depth)
        self.step_input = StepInput(
            {topic: parsers[topic] for topic in inputs}, lockstep, dt,
            params['input_max_ahead'], params['input_max_age'], hold=params['input_timeout'])
        self.protocol = StepProtocol(self.step_input, logic.compute, logic, logic.restart,
                                     params['input_timeout'], what, NodeLog(self))
        self._clock_ns = lambda: self.get_clock().now().nanoseconds
        self._window = (time.monotonic(), 0)
        self.log = NodeLog(self)
        self.qos_problems = QosProblems(self, self.log)
        self.guard = PublisherGuard({topic: publisher for topic in inputs}, self.log,
                                    lambda topic: describe_publishers(self, topic))
        self.clock_watch = ClockWatch(self.log, time.monotonic()) \
            if self.get_parameter('use_sim_time').value else None
        # The QoS of each input as the contract gives it: the sensors best effort in
        # realtime and without a liveliness lease, so that a car's sensor drivers match;
        # the estimates (only the estimator publishes them) in realtime with one, so that a
        # restarted estimator replaces its killed predecessor instead of looking foreign
        # (lockstep asks for none: a paused estimator must lose nothing when it resumes).
        spec = next(spec for spec in NODES.values() if spec.name == self.get_name())
        endpoints = {e.name: e for e in spec.subscribes}

        def qos(topic):
            endpoint = endpoints.get(topic)
            kind = endpoint.qos if endpoint is not None else 'graph'
            return input_qos(self.depth, qos_reliable(kind, lockstep),
                             lease=kind == 'graph' and not lockstep)

        # Subscribed last: a matched subscription tells the plant this node is ready.
        self.input_subscriptions = [
            guarded_subscription(self, message_type, topic,
                                 functools.partial(self.on_input, topic), qos(topic),
                                 self.guard, self.qos_problems)
            for topic, message_type in inputs.items()]
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.diagnostics_timer = self.create_timer(
            DIAGNOSTICS_PERIOD, self.on_diagnostics, clock=steady)
        if not lockstep:
            self.watchdog_timer = self.create_timer(WATCHDOG_PERIOD, self.on_watchdog,
                                                    clock=steady)

    def on_input(self, topic, message):
        """Take one input message of a step."""
        self.protocol.take(topic, message, self._clock_ns, time.monotonic())

    def on_watchdog(self):
        """Realtime mode: notice stale inputs and act on them."""
        self.protocol.watchdog(time.monotonic(), self._clock_ns())

    def report(self):
        """Publish the status now (out of its period: the latency window stays)."""
        self.on_diagnostics(window=False)

    def on_diagnostics(self, window=True):
        """Publish the node's health: step rate, input latencies, drops, staleness."""
        now = time.monotonic()
        start, steps = self._window
        steps_now = self.protocol.steps
        values = {'steps': steps_now,
                  'step rate [Hz]': (steps_now - steps) / max(now - start, 1e-9)}
        level, stale, inputs = self.protocol.status(now, self._clock_ns(), window)
        if window:
            self._window = (now, steps_now)
        self.guard.refresh()
        task, message, own = self.logic.describe(level, stale, self.protocol)
        trouble = [self.guard.trouble(), self.qos_problems.trouble()]
        if self.clock_watch is not None:
            trouble.append(self.clock_watch.check(self.count_publishers('/clock'), now,
                                                  plant_is_up(self)))
        trouble = '; '.join(t for t in trouble if t)
        if trouble:
            # a conflict now, a lockstep run that took foreign inputs, no clock, a QoS
            # mismatch: an error; a realtime stranger that has left: a warning
            settled = not self.lockstep and not self.guard.conflicting() and \
                trouble == self.guard.trouble()
            level = max(level, WARN) if settled else ERROR
            message = f'{trouble}; {message}'
        values = {**own, **values, **inputs, **self.guard.values(),
                  **self.qos_problems.values()}
        self.diagnostics_publisher.publish(diagnostic_array(self, task, level, message, values))
