# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The rclpy side shared by the estimator and controller: a managed node answering each step.

Inputs come in and answers go out one step at a time (the step protocol).

The lifecycle (``rclpy.lifecycle``; ``ros2 lifecycle set``, a lifecycle manager):

* unconfigured: the node has only its ``autostart`` parameter, its parameter and lifecycle
  services; it publishes nothing;
* configure: declares and checks its parameters, reads its peers' (``fetch_parameters``,
  from a hidden helper node: the transition runs inside the executor's callback), builds
  the step logic and its publishers, ``/diagnostics`` and its timer. A refused parameter or
  a peer that does not answer: FAILURE, back to unconfigured, the reason logged as one
  line;
* activate: the input subscriptions and the realtime watchdog (subscribed last: a matched
  subscription tells a lockstep plant the node is ready), the logic started afresh;
* deactivate: the logic goes inactive (:attr:`StepNode.INPUTS_WHILE_INACTIVE`: the
  controller keeps its inputs and answers every step with zero force, the estimator
  unsubscribes and publishes nothing), reported on ``/diagnostics``;
* cleanup, shutdown (from any state), and error processing after an exception in a
  transition (logged, one line): everything the configure made is released; after error
  processing the node is unconfigured, after shutdown finalized (its process then ends).

With ``autostart`` (the default) the node configures and activates itself while it is
created, as a node that is no managed node starts; a refused parameter then stops it with
one error line and exit code 1 (:func:`~active_suspension.nodes.common.run_node`).

"""

import collections
from dataclasses import dataclass
import functools
import time
from typing import Callable, Mapping, Optional

from active_suspension.contract import NODES, qos_reliable
from active_suspension.nodes.common import (
    clock_reader, declare_parameters, diagnostic_array, lean_publisher, NodeLog, WaitStopped)
from active_suspension.nodes.guard import (
    describe_publishers, guarded_subscription, input_qos, plant_is_up, QosProblems)
from active_suspension.nodes.messages import queue_depth
from active_suspension.params import ParameterError
from active_suspension.protocol.inputs import MAX_PENDING, StepInput
from active_suspension.protocol.publishers import ClockWatch, PublisherGuard
from active_suspension.protocol.status import ERROR, WARN
from active_suspension.protocol.step import StepProtocol, WATCHDOG_PERIOD
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn
from rclpy.task import Future

#: Wall-time period of the /diagnostics status [s].
DIAGNOSTICS_PERIOD = 1.0
#: A managed configure (autostart false) gives up on a peer's parameters after this [s] of
#: wall time (FAILURE, the peer named); an autostart waits as long as it takes.
PEER_TIMEOUT = 10.0
#: How an inactive node's /diagnostics message starts.
INACTIVE = 'inactive (lifecycle)'

SUCCESS = TransitionCallbackReturn.SUCCESS
FAILURE = TransitionCallbackReturn.FAILURE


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


@dataclass
class StepSetup:
    """
    What a configured step node runs: built by :meth:`StepNode.configure_steps`.

    ``logic``: the step logic (``compute``, ``send``, ``resend``, ``stale``, ``restart``,
    ``describe``, ``activate``, ``deactivate``, ``inactive``: see :class:`StepNode`);
    ``inputs``: topic -> message type, the inputs of one step; ``parsers``: topic -> checked
    reader; ``lockstep``: the plant's clock mode; ``dt``: its step [s]; ``what``: the inputs
    in the texts (``'sensors'``); ``publisher``: the node expected to publish every input;
    ``may_compute``: ``(stamp, wall) -> bool``, whether a complete step may be computed yet
    (:class:`~active_suspension.protocol.step.StepProtocol`; a lockstep controller's road
    preview), re-checked when a side input comes (:meth:`StepNode.retry_steps`) and every
    :data:`~active_suspension.protocol.step.WATCHDOG_PERIOD`; None: at once.

    """

    logic: object
    inputs: Mapping[str, type]
    parsers: Mapping[str, Callable]
    lockstep: bool
    dt: float
    what: str
    publisher: str
    may_compute: Optional[Callable] = None


def _transition(name):
    # A transition callback that logs an exception (rclpy's own path swallows it) and
    # returns ERROR, so that rclpy runs on_error, which releases everything.
    def wrap(method):
        @functools.wraps(method)
        def run(self, state):
            try:
                return method(self, state)
            except Exception as error:      # noqa: B902 - any exception ends in on_error
                if self._autostarting:
                    self._start_error = error
                else:
                    self.get_logger().error(
                        f'{name} failed: {type(error).__name__}: {error}; error processing '
                        'releases everything (unconfigured)')
                return TransitionCallbackReturn.ERROR
        return run
    return wrap


class StepNode(LifecycleNode):
    """
    A managed node driven by the plant's steps: subscribes its inputs, answers each step once.

    Subclasses give :attr:`TABLE` (their parameter table, with ``autostart``) and
    :meth:`configure_steps`, which reads the peers, builds the step logic and its
    publishers (through :meth:`own`, so that a cleanup releases them) and returns a
    :class:`StepSetup`. The logic: ``compute(stamp, values)``, the outbox ``send``,
    ``resend``, ``stale``, ``restart()`` and ``describe()`` (see
    :class:`~active_suspension.protocol.step.StepProtocol`), and for the lifecycle
    ``activate()`` (start afresh), ``deactivate()`` and ``inactive`` (what it does while
    inactive, for ``/diagnostics``).

    """

    #: The node's parameter table (a subclass's).
    TABLE = None
    #: Whether the inputs stay subscribed while the node is inactive (from its configure
    #: on): the controller, which answers each step with zero force then, so that a lockstep
    #: run goes on passive instead of waiting for a command.
    INPUTS_WHILE_INACTIVE = False

    def __init__(self, node_name, **options):
        super().__init__(node_name, **options)
        self.log = NodeLog(self)
        self.finished = Future()    # done once the node is finalized: its process ends
        self.lifecycle = 'unconfigured'
        self.logic = None
        self._owned = []
        self._inputs = []
        self._autostarting = False
        self._start_error = None
        autostart = declare_parameters(self, self.TABLE, names=('autostart',))['autostart']
        if autostart:
            self._autostart()

    def _autostart(self):
        # Configure and activate now, as a node that is not managed starts: a refusal is
        # raised to run_node (one error line, exit code 1), not logged here.
        self._autostarting = True
        try:
            for trigger in (self.trigger_configure, self.trigger_activate):
                try:
                    result = trigger()
                except RuntimeError:
                    # SIGINT or SIGTERM shut the context down while it waited for a peer:
                    # rcl_lifecycle cannot publish the transition; the wait's end says why
                    if self._start_error is None:
                        raise
                    result = FAILURE
                if result != SUCCESS:
                    raise self._start_error or RuntimeError(
                        f'{trigger.__name__} did not succeed')
        finally:
            self._autostarting = False

    # The entities a configuration makes -------------------------------------------------

    def own(self, entity):
        """Keep ``entity`` (publisher, timer, service, client) to release at cleanup."""
        self._owned.append(entity)
        return entity

    def _destroy(self, entity):
        for kind in ('publisher', 'subscription', 'timer', 'service', 'client'):
            if entity in getattr(self, f'{kind}s'):
                getattr(self, f'destroy_{kind}')(entity)
                return

    def _release(self):
        # Everything the configure and activate made, back to unconfigured.
        self._close_inputs()
        for entity in reversed(self._owned):
            self._destroy(entity)
        self._owned = []
        self.logic = None
        self.protocol = None
        self.lifecycle = 'unconfigured'

    # Transitions ------------------------------------------------------------------------

    @_transition('configure')
    def on_configure(self, state):
        """Read and check the parameters, read the peers', build the logic and publishers."""
        try:
            self.params = declare_parameters(self, self.TABLE)
            setup = self.configure_steps(self.params,
                                         None if self._autostarting else PEER_TIMEOUT)
            self._build(setup)
        except (ParameterError, WaitStopped) as error:
            self._release()
            if self._autostarting:
                self._start_error = error
            else:
                self.get_logger().error(f'configure failed, unconfigured: {error}')
            return FAILURE
        self.lifecycle = 'inactive'
        if self.INPUTS_WHILE_INACTIVE:
            self._open_inputs()
        self.report()
        return SUCCESS

    @_transition('activate')
    def on_activate(self, state):
        """Subscribe the inputs (if not yet), start the logic afresh: the node steps."""
        self.logic.activate()
        self.protocol.resume()
        self._open_inputs()
        self.lifecycle = 'active'
        self.report()
        self.get_logger().info('active')
        return SUCCESS

    @_transition('deactivate')
    def on_deactivate(self, state):
        """Make the logic inactive (see :attr:`INPUTS_WHILE_INACTIVE`) and report it."""
        if not self.INPUTS_WHILE_INACTIVE:
            self._close_inputs()
        self.logic.deactivate(self._clock_ns())
        self.lifecycle = 'inactive'
        self.report()
        self.get_logger().info(f'{INACTIVE}: {self.logic.inactive}')
        return SUCCESS

    @_transition('cleanup')
    def on_cleanup(self, state):
        """Release everything the configure made: unconfigured."""
        self._release()
        self.get_logger().info('cleaned up: unconfigured')
        return SUCCESS

    @_transition('shutdown')
    def on_shutdown(self, state):
        """Release everything (from any state): finalized, and the node's process ends."""
        self._release()
        self.lifecycle = 'finalized'
        self.get_logger().info('shut down: finalized')
        if not self.finished.done():
            self.finished.set_result(0)
        return SUCCESS

    def on_error(self, state):
        """After an exception in a transition: release everything, unconfigured."""
        try:
            self._release()
        except Exception as error:          # noqa: B902 - then the node is finalized
            self.get_logger().error(f'error processing failed: {error}: finalized')
            self.lifecycle = 'finalized'
            return FAILURE
        return SUCCESS

    def configure_steps(self, params, timeout):
        """
        Build the node's step logic from its checked ``params``; return a :class:`StepSetup`.

        ``timeout``: the longest wait for a peer's parameters [s] (None: as long as it
        takes). Raises ``ParameterError`` for a refused combination.

        """
        raise NotImplementedError

    # The step side ----------------------------------------------------------------------

    def _build(self, setup):
        self.logic = logic = setup.logic
        logic.report = self.report
        self.lockstep = lockstep = setup.lockstep
        self.depth = queue_depth(lockstep)
        self.setup = setup
        self.diagnostics_publisher = self.own(lean_publisher(
            self, DiagnosticArray, '/diagnostics', self.depth))
        params = self.params
        self.step_input = StepInput(
            {topic: setup.parsers[topic] for topic in setup.inputs}, lockstep, setup.dt,
            params['input_max_ahead'], params['input_max_age'], hold=params['input_timeout'])
        self.protocol = StepProtocol(self.step_input, logic.compute, logic, logic.restart,
                                     params['input_timeout'], setup.what, self.log,
                                     setup.may_compute)
        self._clock_ns = clock_reader(self)
        self._window = (time.monotonic(), 0)
        self.qos_problems = QosProblems(self, self.log)
        self.guard = PublisherGuard({topic: setup.publisher for topic in setup.inputs},
                                    self.log, lambda topic: describe_publishers(self, topic))
        self.clock_watch = ClockWatch(self.log, time.monotonic()) \
            if self.get_parameter('use_sim_time').value else None
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.own(self.create_timer(DIAGNOSTICS_PERIOD, self.on_diagnostics, clock=steady))

    def input_qos(self, topic):
        """
        Return the QoS of the input ``topic`` as the contract gives it.

        Best effort in realtime (a step uses the newest). The sensors without a liveliness
        lease, so that a car's sensor drivers match; the estimates (only the estimator
        publishes them) in realtime with one, so that a restarted estimator replaces its
        killed predecessor instead of looking foreign (lockstep asks for none: a paused
        estimator must lose nothing when it resumes).

        """
        spec = next(spec for spec in NODES.values() if spec.name == self.get_name())
        endpoint = next((e for e in spec.subscribes if e.name == topic), None)
        kind = endpoint.qos if endpoint is not None else 'graph'
        return input_qos(self.depth, qos_reliable(kind, self.lockstep),
                         lease=kind in ('graph', 'loop') and not self.lockstep)

    def side_inputs(self):
        """
        Return the node's inputs besides the step's: ``[(type, topic, callback, qos)]``.

        Subscribed and released with the step's inputs (none here; a subclass's, such as
        a preview of the road at its own rate).

        """
        return []

    def _open_inputs(self):
        # Every input subscription, and the realtime watchdog: all made here. Subscribed
        # last: a matched subscription tells the plant this node is ready.
        if self._inputs:
            return
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if not self.lockstep:
            self._inputs.append(self.create_timer(WATCHDOG_PERIOD, self.on_watchdog,
                                                  clock=steady))
        elif self.setup.may_compute is not None:
            self._inputs.append(self.create_timer(WATCHDOG_PERIOD, self.retry_steps,
                                                  clock=steady))
        for message_type, topic, callback, qos in self.side_inputs():
            self._inputs.append(guarded_subscription(self, message_type, topic, callback, qos,
                                                     None, self.qos_problems))
        for topic, message_type in self.setup.inputs.items():
            self._inputs.append(guarded_subscription(
                self, message_type, topic, functools.partial(self.on_input, topic),
                self.input_qos(topic), self.guard, self.qos_problems, fast=True))

    def _close_inputs(self):
        for entity in reversed(self._inputs):
            self._destroy(entity)
        self._inputs = []

    def on_input(self, topic, message):
        """Take one input message of a step."""
        self.protocol.take(topic, message, self._clock_ns, time.monotonic())

    def after_messages(self):
        """
        Send the newest step computed (realtime): the executor took what was waiting.

        Called by :class:`~active_suspension.nodes.executor.LeanExecutor` after each wake-up
        that took messages of the node; the first call makes the realtime protocol send only
        the newest of the steps computed in a wake-up (in rclpy's own executor, which does
        not call it, every step is sent).

        """
        protocol = getattr(self, 'protocol', None)
        if protocol is not None:
            protocol.newest_only = True     # the protocol holds lockstep to every step
            protocol.flush()

    def retry_steps(self):
        """Compute the steps held for ``may_compute`` that it lets go now."""
        self.protocol.retry(time.monotonic())

    def on_watchdog(self):
        """Realtime mode: notice stale inputs and act on them."""
        self.protocol.watchdog(time.monotonic(), self._clock_ns())

    def report(self):
        """Publish the status now (out of its period: the latency window stays)."""
        if self.logic is not None:
            self.on_diagnostics(window=False)

    def on_diagnostics(self, window=True):
        """Publish the node's health: lifecycle, step rate, input latencies, drops, staleness."""
        now = time.monotonic()
        start, steps = self._window
        steps_now = self.protocol.steps
        values = {'lifecycle state': self.lifecycle, 'steps': steps_now,
                  'step rate [Hz]': (steps_now - steps) / max(now - start, 1e-9)}
        level, stale, inputs = self.protocol.status(now, self._clock_ns(), window)
        if window:
            self._window = (now, steps_now)
        self.guard.refresh()
        task, message, own = self.logic.describe(level, stale, self.protocol)
        side = getattr(self.logic, 'side_status', None)
        if side is not None:
            # the side inputs' health (window: drops since the last periodic status)
            side_level, side_text = side(window)
            if side_text and self.lifecycle == 'active':
                level, message = max(level, side_level), f'{message}; {side_text}'
        if self.lifecycle != 'active':
            # on purpose, not a fault: the car is passive (a warning), whatever the inputs
            level, message = WARN, f'{INACTIVE}: {self.logic.inactive}'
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
