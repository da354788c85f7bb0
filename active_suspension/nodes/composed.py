# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The composed graph: several of the package's nodes in one process, in one executor.

``ros2 run active_suspension composed [--nodes road_profile,estimator,plant,controller]
--ros-args --params-file FILE [-p NODE:NAME:=VALUE ...]`` runs the named nodes (executable
names, default the graph's four) in one process, the ROS 2 way of a component container.
Each stays a node of its own: its name, its parameters (a parameters file's sections apply
per node name, as rcl applies them; ``-p suspension_plant:duration:=3.0`` sets one node's
parameter, a plain ``-p duration:=3.0`` would be given to every node and refused by those
that have no such parameter), its topics, services and ``/diagnostics``, so ``ros2 topic
echo`` and a recorder see the same graph as of separate processes. Messages between them
are handed over in the process (:mod:`~active_suspension.nodes.intra`, as rclcpp's
intra-process communication), and go through DDS as well only for a reader the process
does not link (a recorder, ``ros2 topic echo``, a node of another process);
``ACTIVE_SUSPENSION_INTRA_PROCESS=off`` sends them all through DDS.

Start-up. The estimator and controller are managed nodes that configure themselves while
they are created (``autostart``), reading the plant's (and the estimator's) parameters
through its ``get_parameters`` service. In one process the plant must already be spinning
when they ask, and a node must not configure inside the executor that serves its peers (it
would wait for an answer only that executor's thread can give). So the main thread spins
:class:`ComposedExecutor` from the start, and a builder thread creates the nodes one by one
in :data:`BUILD_ORDER` (the plant first, the controller last), each added to the executor as
soon as it exists: a node's ``__init__`` (with its autostart configure and activate) then
waits, in the builder thread, for peers that the main thread already serves. A managed node
started with ``autostart: false`` stays unconfigured, as in its own process, until a
lifecycle manager triggers its transitions through its services.

The end. The process ends when the plant's ``finished`` future is done, with its result as
exit code (0, :data:`~active_suspension.contract.EXIT_UNTRUSTED`, ...: as ``ros2 run ...
plant``), or on SIGINT or SIGTERM (0). A node whose ``finished`` is done otherwise (a
managed node shut down: finalized) leaves the process; the others go on, and the process
ends with 0 when none is left. A node refused its parameters at start-up: one error line
naming it, exit code 1, as its own process. A callback of a node that raises: the node
cannot go on (its step was left half done), so it is reported (an ERROR log line naming the
node with the traceback, and an ERROR status of that node on ``/diagnostics``), every node
is stopped and the process exits with :data:`EXIT_NODE_FAILED`.

"""

import os
import sys
import threading
import time
import traceback

from active_suspension.contract import NODES
from active_suspension.nodes.common import (
    _interrupt_after, _StopRequest, diagnostic_array, EXIT_PARAMETER_ERROR, help_requested,
    init, rcl_reason, scheduling, settle_memory, SPIN_PERIOD, TEARDOWN_TIMEOUT)
from active_suspension.nodes.executor import LeanExecutor, make_executor, use_loop_priority
from active_suspension.nodes.intra import IntraProcess
from active_suspension.params import ParameterError
from active_suspension.protocol.status import ERROR
import rclpy
from rclpy.duration import Duration
from rclpy.exceptions import InvalidHandle
from rclpy.executors import ExternalShutdownException

#: The nodes a composed process can run, by executable: ``module:class``.
COMPOSABLE = {
    'road_profile': 'active_suspension.nodes.road_profile:RoadProfileNode',
    'plant': 'active_suspension.nodes.plant:PlantNode',
    'estimator': 'active_suspension.nodes.estimator:EstimatorNode',
    'controller': 'active_suspension.nodes.controller:ControllerNode',
    'ride_monitor': 'active_suspension.nodes.ride_monitor:RideMonitorNode',
}
#: The order the builder thread creates them in: the plant first (the others read its
#: parameters), the estimator before the controller (which reads the estimator's).
BUILD_ORDER = ('plant', 'road_profile', 'ride_monitor', 'estimator', 'controller')
#: The default ``--nodes``: the graph's four.
DEFAULT_NODES = ('road_profile', 'estimator', 'plant', 'controller')
#: Exit code of a composed process one of whose nodes raised in a callback.
EXIT_NODE_FAILED = 4
#: How long the failure report on /diagnostics may wait for its subscribers [s].
REPORT_TIMEOUT = 1.0
#: How often the main thread looks for the first node while none exists yet [s].
BUILD_POLL = 0.01
#: The logger of the process itself (a node's problems are logged with its own name).
LOGGER = 'composed'
#: The environment variable that turns intra-process delivery off (``off``; ``on`` default).
INTRA_PROCESS_VARIABLE = 'ACTIVE_SUSPENSION_INTRA_PROCESS'
#: Longest run of messages taken between two wake-ups of the executor [s] (see
#: :meth:`ComposedExecutor._take_chain`).
CHAIN_LIMIT = 0.002


class ComposedExecutor(LeanExecutor):
    """
    The :class:`~active_suspension.nodes.executor.LeanExecutor` for several nodes.

    It takes what the nodes published to each other within the process in the same
    wake-up (:class:`~active_suspension.nodes.intra.IntraProcess`, or DDS's readers of the
    process when intra-process delivery is off), and links the nodes' publishers and
    subscriptions anew whenever their entities change.

    """

    def __init__(self, *, context=None, intra_process=True):
        super().__init__(context=context)
        self.intra = IntraProcess() if intra_process else None

    def shutdown(self, timeout_sec=None):
        """Shut down; the publishers and subscriptions get rclpy's own path back."""
        if self.intra is not None:
            self.intra.unlink()
        return super().shutdown(timeout_sec)

    def _wait_and_take(self, wait_set, timeout, wait_condition):
        if self.intra is not None and self.intra.queue:
            timeout = 0.0       # messages of the process wait: take what DDS has, then them
        super()._wait_and_take(wait_set, timeout, wait_condition)
        told = []
        if self.intra is None:
            self._take_chain(wait_condition, told)
        else:
            self._deliver(wait_condition, told)
        for after_messages in told:     # as after a wake-up (LeanExecutor)
            after_messages()

    def _deliver(self, wait_condition, told):
        # The messages the process's nodes published to each other (IntraProcess), in the
        # order published, pass after pass: after each pass the nodes given messages send
        # their newest answers, which the next pass delivers. Bounded by CHAIN_LIMIT, as
        # the take chain. Then the process's readers of the topics its publishers also
        # wrote to DDS (IntraProcess.dds_topics) are taken from, as in the take chain (the
        # copies DDS brings back to linked readers are dropped by the links).
        intra = self.intra
        queue = intra.queue
        deadline = time.monotonic() + CHAIN_LIMIT
        while queue and not (self._is_shutdown or self._changed or wait_condition()):
            for _ in range(len(queue)):
                link, data = queue.popleft()
                owner = link.owner
                if owner is not None and owner not in told:
                    told.append(owner)
                link.callback(data)
                if self._changed or not queue:
                    break
            for after_messages in told:
                after_messages()
            told.clear()
            if time.monotonic() > deadline:
                break
        if intra.dds_topics and not self._changed:
            readers = {id(subscription) for topic in intra.dds_topics
                       for subscription in intra.readers.get(topic, ())}
            intra.dds_topics.clear()
            self._take_chain(wait_condition, told, [
                entry for entry in self._subscriptions if id(entry[0]) in readers])

    def _take_chain(self, wait_condition, told, subscriptions=None):
        # What the callbacks just published to the process's own nodes is in their readers
        # already (DDS delivers within a process as the publisher writes it): take it now,
        # pass after pass while a pass takes something, instead of a wake-up for each (an
        # empty take costs about 1.5 us, a wake-up 60-140 us). Bounded by CHAIN_LIMIT, so
        # that timers and services, which only a wake-up serves, get their turn. The nodes
        # whose messages it took are added to told.
        deadline = time.monotonic() + CHAIN_LIMIT
        subscriptions = self._subscriptions if subscriptions is None else subscriptions
        while not (self._is_shutdown or self._changed or wait_condition()):
            taken = False
            for subscription, handle, message_type, raw, message_only, owner in subscriptions:
                try:
                    message = handle.take_message(message_type, raw)
                except InvalidHandle:       # destroyed by a callback: rebuild, wait again
                    self._changed = True
                    return
                if message is None:
                    continue
                taken = True
                if owner is not None and owner not in told:
                    told.append(owner)
                if message_only:
                    subscription.callback(message[0])
                else:
                    subscription.callback(*message)
                if self._changed:           # an entity created or destroyed: rebuild
                    return
            # the nodes taken from send their newest answers now, so that the next node
            # of the loop takes them in this chain (a pass takes one message a topic)
            for after_messages in told:
                after_messages()
            told.clear()
            if not taken or time.monotonic() > deadline:
                return

    def _rebuilt(self):
        # the entities listed anew: the links follow them
        if self.intra is not None:
            self.intra.link(self.get_nodes())


def intra_process_choice(environment=None):
    """
    Return whether intra-process delivery is on (:data:`INTRA_PROCESS_VARIABLE`).

    ``on`` (the default, also when unset or empty) or ``off``, in any case.

    Raises
    ------
    ValueError
        Another value.

    """
    environment = os.environ if environment is None else environment
    choice = environment.get(INTRA_PROCESS_VARIABLE, 'on').strip().lower() or 'on'
    if choice not in ('on', 'off'):
        raise ValueError(f'{INTRA_PROCESS_VARIABLE}={choice!r}: not one of on, off')
    return choice == 'on'


def node_class(executable):
    """Return the node class of ``executable`` (a key of :data:`COMPOSABLE`)."""
    module, name = COMPOSABLE[executable].split(':')
    return getattr(__import__(module, fromlist=[name]), name)


def parse_nodes(args):
    """
    Return the executables of ``--nodes A,B`` (before ``--ros-args``), in build order.

    Raises
    ------
    ValueError
        An executable that is not composable, or none given.

    """
    arguments = list(args)[1:]
    before = arguments[:arguments.index('--ros-args')] if '--ros-args' in arguments \
        else arguments
    names = DEFAULT_NODES
    for index, argument in enumerate(before):
        if argument.startswith('--nodes='):
            names = argument.split('=', 1)[1]
        elif argument == '--nodes' and index + 1 < len(before):
            names = before[index + 1]
        else:
            continue
        names = [name.strip() for name in names.split(',') if name.strip()]
    unknown = [name for name in names if name not in COMPOSABLE]
    if unknown or not names:
        raise ValueError(f'--nodes: {", ".join(unknown) or "none given"}: not a node it can '
                         f'run (known: {", ".join(COMPOSABLE)})')
    return [name for name in BUILD_ORDER if name in names]


def usage():
    """Return the ``--help`` text."""
    lines = [
        'usage: composed [-h] [--nodes NODE,NODE,...] [--ros-args --params-file FILE '
        '[-p NODE_NAME:NAME:=VALUE ...]]', '',
        'Several nodes of active_suspension in one process, in one executor: each keeps its '
        'name, parameters and topics.', '',
        f'--nodes: executables to run (default {",".join(DEFAULT_NODES)}); of: '
        f'{", ".join(COMPOSABLE)}', '',
        'A parameters file configures each node in its own section, as for ros2 run of the '
        'node; -p NODE_NAME:NAME:=VALUE sets one parameter of one node:']
    lines += [f'  {executable}: node {NODES[executable].name}' for executable in COMPOSABLE]
    return '\n'.join(lines) + '\n'


class _Builder(threading.Thread):
    """Creates the nodes one by one and adds each to the executor (see the module doc)."""

    def __init__(self, classes, executor):
        super().__init__(name='composed-builder', daemon=True)
        self.classes, self.executor = classes, executor
        self.nodes = {}
        self.failure = None     # (executable, exception)

    def run(self):
        for executable, make in self.classes:
            try:
                node = make()
            except BaseException as error:      # noqa: B902 - reported by the main thread
                self.failure = (executable, error)
                return
            self.nodes[executable] = node
            self.executor.add_node(node)


def failing_node(error, nodes):
    """
    Return the node whose code raised ``error`` (the outermost frame of a node), or None.

    ``nodes``: executable -> node. A callback the executor called is a method of its node
    (or a function of the node's module: then None).

    """
    by_id = {id(node): node for node in nodes.values()}
    frame = error.__traceback__
    while frame is not None:
        owner = frame.tb_frame.f_locals.get('self')
        if id(owner) in by_id and owner is by_id[id(owner)]:
            return owner
        frame = frame.tb_next
    return None


def report_failure(node, error):
    """Log the node's exception (with the traceback) and publish its ERROR status."""
    text = f'{type(error).__name__}: {error}'
    detail = ''.join(traceback.format_exception(type(error), error, error.__traceback__))
    node.get_logger().error(
        f'raised in a callback, cannot go on: {text}; stopping every node of the process '
        f'(exit code {EXIT_NODE_FAILED})\n{detail}')
    publisher = getattr(node, 'diagnostics_publisher', None)
    try:
        if publisher is None:
            from diagnostic_msgs.msg import DiagnosticArray
            publisher = node.create_publisher(DiagnosticArray, '/diagnostics', 10)
        publisher.publish(diagnostic_array(
            node, 'composed', ERROR, f'raised in a callback, cannot go on: {text}',
            {'exception': text, 'process': 'composed', 'exit code': EXIT_NODE_FAILED}))
        publisher.wait_for_all_acked(Duration(seconds=REPORT_TIMEOUT))
    except Exception as problem:        # noqa: B902 - the log line above says it already
        node.get_logger().error(f'could not report it on /diagnostics: {problem}')


def _finished(node):
    finished = getattr(node, 'finished', None)
    return finished is not None and finished.done()


def _shutdown_error(error, stop, context):
    # rclpy taking a message while the context shuts down or Ctrl-C interrupts it
    return isinstance(error, RuntimeError) and (stop.requested or not context.ok())


def run_nodes(classes, args=None):
    """
    Run nodes in one process and one executor until the end: the body of ``composed``.

    Parameters
    ----------
    classes : list of (str, callable)
        ``(executable, node class)`` in the order to create them (see :data:`BUILD_ORDER`).
    args : list of str, optional
        Command line arguments for ``rclpy.init`` (``None``: ``sys.argv``).

    Returns
    -------
    int
        The exit code (see the module's doc).

    """
    stop = _StopRequest()
    logger = rclpy.logging.get_logger(LOGGER)
    try:
        priority = scheduling(LOGGER)
    except (ValueError, OSError) as error:
        logger.error(f'invalid environment, not starting: {error.args[-1]}')
        return EXIT_PARAMETER_ERROR
    try:
        init(args=args)
    except RuntimeError as error:   # rcl's RCLError: e.g. a params file it cannot read
        logger.error(f'invalid arguments, not starting: {rcl_reason(error)}')
        return EXIT_PARAMETER_ERROR
    try:
        kind = type(make_executor())
    except ValueError as error:     # a bad ACTIVE_SUSPENSION_EXECUTOR
        logger.error(f'invalid environment, not starting: {error}')
        rclpy.try_shutdown()
        return EXIT_PARAMETER_ERROR
    try:
        intra_process = intra_process_choice()
    except ValueError as error:
        logger.error(f'invalid environment, not starting: {error}')
        rclpy.try_shutdown()
        return EXIT_PARAMETER_ERROR
    executor = ComposedExecutor(intra_process=intra_process) if kind is LeanExecutor \
        else kind()
    context = executor.context
    builder = _Builder(classes, executor)
    plant = None
    code = 0
    settled = False
    stop.spinning = True    # from now on a signal is a request, also for the builder
    builder.start()
    try:
        while not stop.requested and context.ok():
            if builder.failure is not None:
                code = _start_failure(*builder.failure, stop)
                break
            plant = plant or builder.nodes.get('plant')
            if plant is not None and _finished(plant):
                result = plant.finished.result()
                code = result if isinstance(result, int) else 0
                break
            for executable, node in list(builder.nodes.items()):
                if node is not plant and _finished(node):
                    node.get_logger().info('finalized: it leaves the composed process')
                    executor.remove_node(node)
                    del builder.nodes[executable]
                    node.destroy_node()
            if not builder.nodes:
                if not builder.is_alive():
                    break
                time.sleep(BUILD_POLL)     # nothing to wait on yet
                continue
            if not settled and not builder.is_alive():
                settle_memory()             # every node built
                if priority is not None:
                    use_loop_priority(priority)     # above the builder's and DDS's threads
                settled = True
            try:
                executor.spin_once(timeout_sec=SPIN_PERIOD)
            except (KeyboardInterrupt, ExternalShutdownException):
                break
            except Exception as error:      # noqa: B902 - every callback's exception
                if _shutdown_error(error, stop, context):
                    break
                node = failing_node(error, builder.nodes)
                if node is None:
                    raise
                report_failure(node, error)
                code = EXIT_NODE_FAILED
                break
    finally:
        disarm = _interrupt_after(TEARDOWN_TIMEOUT)
        if builder.is_alive():
            # a node still waits for a peer: shutting the context down ends its wait
            rclpy.try_shutdown()
            builder.join(TEARDOWN_TIMEOUT)
        for node in reversed(list(builder.nodes.values())):
            try:
                executor.remove_node(node)
                node.destroy_node()
            except Exception:       # noqa: B902 - the context is gone already
                pass
        rclpy.try_shutdown()
        disarm()
    return code


def _start_failure(executable, error, stop):
    # A node that could not be created: as run_node says it for its own process
    name = NODES[executable].name
    logger = rclpy.logging.get_logger(name)
    if isinstance(error, ParameterError):
        logger.error(f'invalid parameters, not starting: {error}')
        return EXIT_PARAMETER_ERROR
    if isinstance(error, (KeyboardInterrupt, ExternalShutdownException)) or \
            (isinstance(error, RuntimeError) and stop.requested):
        # WaitStopped, or what a stop in a wait for a peer ended in (see _StopRequest)
        if stop.waiting is not None:
            logger.info(stop.describe_wait())
        return 0
    logger.error('could not be created: ' + ''.join(
        traceback.format_exception(type(error), error, error.__traceback__)))
    return EXIT_PARAMETER_ERROR


def main(args=None):
    """Run ``composed``; return the process exit code."""
    arguments = list(sys.argv if args is None else args)
    if help_requested(arguments):
        sys.stdout.write(usage())
        return 0
    try:
        executables = parse_nodes(arguments)
    except ValueError as error:
        sys.stderr.write(f'composed: error: {error}\n')
        return 2
    return run_nodes([(name, node_class(name)) for name in executables], args)


if __name__ == '__main__':
    sys.exit(main())
