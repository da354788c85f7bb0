# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The rclpy glue every node of the package shares.

* :func:`declare_parameters` declares a node's parameters from its
  :class:`~active_suspension.params.ParamTable` (description with unit, range, read-only),
  warns when no section of its parameters files applies to it, and makes ``set_parameters``
  take what files take (an integer for a float) and name an unknown parameter;
* :func:`parameter_values` reads them back as a flat dict;
* :func:`changed_values` checks a ``set_parameters`` request against the table, for a node's
  ``on_set_parameters`` callback;
* :func:`diagnostic_array` builds a one-status ``/diagnostics`` message;
* :func:`lean_publisher` and :func:`lean_subscription` create the reliable publishers and
  subscriptions of the node graph without rclpy's default QoS event handlers (each one is
  a wait-set entry on every spin; at 1 kHz they cost more than the messages);
* :func:`fetch_parameters` reads another node's parameters through its standard
  ``get_parameters`` service (how the estimator and controller get the plant's vehicle),
  from a hidden :class:`PeerReader` node, so also inside a callback of the node's executor;
* :func:`init` is ``rclpy.init`` keeping the arguments (the ``--params-file`` paths);
* :func:`run_node` is the standard ``main``: ``--help``, init, spin (in the
  :class:`~active_suspension.nodes.executor.LeanExecutor`), a stop on SIGINT or SIGTERM
  within its grace also on a loaded machine, and a start-up
  :class:`~active_suspension.params.ParameterError` logged as one line with exit code 1.

"""

import array
import ctypes
import gc
import math
from pathlib import Path
import re
import signal
import sys
import time

from active_suspension.contract import NODES, PACKAGE
from active_suspension.nodes.executor import (
    make_executor, middleware_priority, realtime_priority, REALTIME_PRIORITY_VARIABLE,
    use_loop_priority, use_realtime_priority)
from active_suspension.params import Param, ParameterError, ParamTable
from active_suspension.scenario import (
    load_scenario, looked_for, merge_keys, read_keys, ScenarioError, TABLES)
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rcl_interfaces.msg import ParameterType
from rcl_interfaces.srv import GetParameters
import rclpy
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.exceptions import ParameterNotDeclaredException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.qos import QoSProfile, ReliabilityPolicy

_PARAMETER_TYPES = {
    float: ParameterType.PARAMETER_DOUBLE,
    int: ParameterType.PARAMETER_INTEGER,
    bool: ParameterType.PARAMETER_BOOL,
    str: ParameterType.PARAMETER_STRING,
    list: ParameterType.PARAMETER_DOUBLE_ARRAY,
}

#: Exit code of a node that could not start because of its parameters.
EXIT_PARAMETER_ERROR = 1


def parameter_descriptor(param: Param):
    """
    Return the ROS ``ParameterDescriptor`` of one table entry.

    The description carries the unit; a numeric range becomes a ``FloatingPointRange`` or
    ``IntegerRange`` (an open end is +-inf for floats, the int64 limit for integers);
    choices go to ``additional_constraints``.

    """
    descriptor = ParameterDescriptor(
        name=param.name, type=_PARAMETER_TYPES[param.type], description=param.description,
        read_only=param.read_only)
    if param.choices:
        descriptor.additional_constraints = f'one of: {", ".join(param.choices)}'
    elif param.type is list and (param.min is not None or param.max is not None):
        descriptor.additional_constraints = f'every element in {param.range_text()}'
    has_range = param.min is not None or param.max is not None
    if param.type is float and has_range:
        descriptor.floating_point_range = [FloatingPointRange(
            from_value=-math.inf if param.min is None else float(param.min),
            to_value=math.inf if param.max is None else float(param.max), step=0.0)]
    elif param.type is int and has_range:
        descriptor.integer_range = [IntegerRange(
            from_value=-2 ** 63 if param.min is None else int(param.min),
            to_value=2 ** 63 - 1 if param.max is None else int(param.max), step=1)]
    return descriptor


def declare_parameters(node: Node, table: ParamTable, names=None):
    """
    Declare every parameter of ``table`` on ``node`` and return their checked values.

    Values given on the command line or in a parameters file override the defaults; they
    are checked as the offline simulator checks a scenario file: an unknown name is an
    error (but for a name a wildcard key such as ``/**`` gives every node: one of another
    node's), and an integer given for a float parameter (``speed: 10``) is taken as that
    float. When the node was given parameters files of which no section applies to it
    (:func:`parameter_files`), a WARN names the files and the keys looked for: the node
    runs on its defaults. A later ``set_parameters`` takes an integer for a float too, and
    refuses an unknown name naming it (:func:`_prepare_change`).

    It may be called again (a managed node's configure after a cleanup, or after a
    configure that failed): parameters already declared keep their value, the others are
    declared. ``names``: declare (and check the overrides of) only these, before the rest
    (a managed node's ``autostart``, read before it configures).

    Returns
    -------
    dict
        Flat parameter name -> value, checked by ``table`` (with ``names``: of those).

    Raises
    ------
    ParameterError
        ``'<node>.<parameter>: <problem>'`` for an unknown parameter, a value of the wrong
        type, out of its range, or not one of the choices.

    """
    if names is None:
        _check_overrides(node, table, _files_check(node, table))
    else:
        _check_overrides(node, table, names=names)
    prepared = node.__dict__.setdefault('_declared_tables', set())
    if table.node not in prepared:
        node.add_pre_set_parameters_callback(
            lambda parameters: _prepare_change(node, table, parameters))
        prepared.add(table.node)
    for param in table:
        if (names is not None and param.name not in names) or node.has_parameter(param.name):
            continue
        default = list(map(float, param.default)) if param.type is list else param.default
        try:
            node.declare_parameter(param.name, default, parameter_descriptor(param))
        except InvalidParameterTypeException:
            raise ParameterError(
                f'{table.node}.{param.name}: wrong type, expected a {param.type_name} '
                f'({param.description})') from None
        except InvalidParameterValueException as error:
            raise ParameterError(f'{table.node}.{param.name}: {_reason(error)}') from None
    if names is not None:
        return {name: table[name].check(_python_value(node.get_parameter(name).value))
                for name in names}
    return table.validate(parameter_values(node, table), source=node.get_fully_qualified_name())


# Parameters rclpy itself declares, or reads from the overrides, on every node.
_RCLPY_PARAMETERS = ('use_sim_time', 'start_type_description_service')


def parameter_files(arguments):
    """
    Return the ``--params-file`` paths of a command line, in order.

    Only those among ROS arguments count: after ``--ros-args``, up to ``--`` (rcl's rule).

    """
    files, ros = [], False
    arguments = list(arguments or ())
    for index, argument in enumerate(arguments):
        if argument == '--ros-args':
            ros = True
        elif argument == '--':
            ros = False
        elif ros and argument == '--params-file' and index + 1 < len(arguments):
            files.append(arguments[index + 1])
    return files


def _files_check(node, table):
    # The parameters files the node was started with (init keeps the arguments on the
    # context): warn when no section of them applies to the node; return the names only a
    # wildcard key gives it (they may be another node's parameters)
    files = parameter_files(getattr(node.context, 'ros_arguments', None))
    if not files:
        return set()
    try:
        keys = merge_keys(*(read_keys(path) for path in files))
    except ParameterError as error:      # rcl read it: a file it reads another way
        raise ParameterError(f'{table.node}: {error}') from None
    name = node.get_fully_qualified_name()
    applying = [entry for entry in keys if entry.matches(name)]
    specific = [entry for entry in applying if not entry.wildcard]
    if not specific and not any(parameter in table for entry in applying
                                for parameter in entry.parameters):
        namespace = node.get_namespace()
        node.get_logger().warning(
            f'no section of {", ".join(files)} applies to {name} (looked for '
            f'{", ".join(looked_for(node.get_name(), namespace))} or a wildcard such as /**): '
            'running on the defaults')
    named = {parameter for entry in specific for parameter in entry.parameters}
    return {parameter for entry in applying if entry.wildcard
            for parameter in entry.parameters} - named


def _check_overrides(node, table, wildcard_only=(), names=None):
    # The values given on the command line or in a parameters file are checked against the
    # table first, so that a problem reads as it does in the offline simulator (and an
    # unknown name, a typo, is refused instead of silently ignored). rclpy refuses an
    # INTEGER value for a DOUBLE parameter, but a scenario file may say `speed: 10`: such
    # values are widened to float. The overrides are rclpy's private store, read by
    # declare_parameter; nothing is done if it is not there.
    overrides = getattr(node, '_parameter_overrides', None)
    if not isinstance(overrides, dict):
        return
    for name, given in list(overrides.items()):
        if names is not None and name not in names:
            continue
        if name not in table:
            if name in _RCLPY_PARAMETERS or name.startswith('qos_overrides.') or \
                    name in wildcard_only:
                continue
            raise ParameterError(
                f'{table.node}.{name}: unknown parameter '
                f'(known: {", ".join(sorted(p.name for p in table))})')
        param = table[name]
        try:
            param.check(_python_value(given.value))
        except ParameterError as error:
            raise ParameterError(f'{table.node}.{name}: {error}') from None
        if param.type is float and given.type_ == Parameter.Type.INTEGER:
            overrides[name] = Parameter(name, Parameter.Type.DOUBLE, float(given.value))
        elif param.type is list and given.type_ == Parameter.Type.INTEGER_ARRAY:
            overrides[name] = Parameter(name, Parameter.Type.DOUBLE_ARRAY,
                                        [float(v) for v in given.value])


class UnknownParameter(ParameterNotDeclaredException):
    """A ``set_parameters`` request for a name the node does not have, naming it."""

    def __init__(self, text):
        Exception.__init__(self, text)


def _prepare_change(node, table, parameters):
    # rclpy's pre-set callback: an integer for a float parameter becomes that float (as a
    # file's `gain: 10` does); an undeclared name is refused with the name and the node
    # (rclpy's own message lists none: "Invalid access to undeclared parameter(s): []")
    unknown = [p.name for p in parameters if not node.has_parameter(p.name)]
    if unknown:
        raise UnknownParameter(
            f'{node.get_fully_qualified_name()}: {", ".join(unknown)}: unknown parameter '
            f'(known: {", ".join(sorted(p.name for p in table))})')
    return [_widened(table, parameter) for parameter in parameters]


def _widened(table, parameter):
    if parameter.name not in table:
        return parameter
    kind = table[parameter.name].type
    if kind is float and parameter.type_ == Parameter.Type.INTEGER:
        return Parameter(parameter.name, Parameter.Type.DOUBLE, float(parameter.value))
    if kind is list and parameter.type_ == Parameter.Type.INTEGER_ARRAY:
        return Parameter(parameter.name, Parameter.Type.DOUBLE_ARRAY,
                         [float(v) for v in parameter.value])
    return parameter


def _reason(error):
    text = str(error.args[0]) if error.args else str(error)
    return text.split('Reason: ', 1)[-1]


def _python_value(value):
    if isinstance(value, (array.array, tuple)) or type(value).__name__ == 'ndarray':
        return list(value)
    return value


def parameter_values(node: Node, table: ParamTable):
    """Return the current values of the table's parameters on ``node``, as a flat dict."""
    return {param.name: _python_value(node.get_parameter(param.name).value)
            for param in table}


def changed_values(node: Node, table: ParamTable, parameters):
    """
    Return the node's parameters as they would be after a ``set_parameters`` request.

    Call it from the node's ``on_set_parameters`` callback; check the combination (build
    the core objects from the returned dict) before accepting it.

    Parameters
    ----------
    node : Node
        The node, with the table's parameters declared.
    table : ParamTable
        Its parameters.
    parameters : list of rclpy.parameter.Parameter
        The requested changes; parameters outside the table (``use_sim_time``) are left to
        rclpy.

    Raises
    ------
    ParameterError
        ``'<parameter>: <problem>'`` for the first change the table refuses.

    """
    candidate = parameter_values(node, table)
    for parameter in parameters:
        if parameter.name not in table:
            continue
        try:
            candidate[parameter.name] = table[parameter.name].check(
                _python_value(parameter.value))
        except ParameterError as error:
            raise ParameterError(f'{parameter.name}: {error}') from None
    return candidate


def clock_reader(node: Node):
    """
    Return a function giving ``node``'s clock's time in integer nanoseconds.

    The same time as ``node.get_clock().now().nanoseconds`` (the ROS clock: simulated time
    under ``use_sim_time``, which rclpy sets on this clock's handle), read from the clock's
    handle without building an rclpy ``Time``: 2.0 us a call here against 5.5, and the
    nodes read the clock several times a step.

    """
    handle = node.get_clock().handle

    def now_ns():
        with handle:
            return handle.get_now().nanoseconds

    return now_ns


def lean_publisher(node: Node, message_type, topic: str, depth: int):
    """Create a reliable, keep-last ``depth`` publisher without QoS event handlers."""
    return node.create_publisher(
        message_type, topic, QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE),
        event_callbacks=PublisherEventCallbacks(use_default_callbacks=False))


def lean_subscription(node: Node, message_type, topic: str, callback, depth: int):
    """Create a reliable, keep-last ``depth`` subscription without QoS event handlers."""
    return node.create_subscription(
        message_type, topic, callback,
        QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE),
        event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False))


class PeerReader(Node):
    """
    A hidden, short-lived node that reads peers' parameters for its ``owner``.

    Named ``_<owner>_peers`` (a leading underscore: ``ros2 node list`` shows it only with
    ``--all``), in the owner's namespace and context, without the command line's arguments
    (a ``__node:=`` remapping is the owner's), rosout or parameter services; it spins in an
    executor of its own. So a managed node can read its peers inside its configure
    transition, which runs in a callback of the owner's executor: spinning the owner itself
    there would take it out of that executor. :attr:`owner` is the node it reads for.

    """

    def __init__(self, owner: Node):
        super().__init__(f'_{owner.get_name()}_peers', namespace=owner.get_namespace(),
                         context=owner.context, use_global_arguments=False,
                         enable_rosout=False, start_parameter_services=False)
        self.owner = owner
        self.executor_of_its_own = SingleThreadedExecutor(context=owner.context)
        self.executor_of_its_own.add_node(self)

    def close(self):
        """Destroy the node and its executor (nothing is left behind in the graph)."""
        try:
            self.executor_of_its_own.shutdown(timeout_sec=0.0)
            self.destroy_node()
        except RuntimeError:    # the context is gone already
            pass


#: How many of its clients :func:`fetch_parameters` keeps asking at once.
KEEP_ASKING = 3


def fetch_parameters(node: Node, peer: str, table: ParamTable, log_period=5.0, timeout=None):
    """
    Read the parameters of ``table`` from the node ``peer`` and return them checked.

    Calls ``<peer>/get_parameters`` (a relative name: ``-r __ns:=/car1`` asks the peer in
    the same namespace) from a :class:`PeerReader` of ``node``, never spinning ``node``
    itself: it may be called from ``__init__`` or from a callback of the executor ``node``
    spins in (a lifecycle configure). It waits for the service as long as it takes
    (``timeout`` None) or ``timeout`` seconds, logging every ``log_period`` seconds while
    it waits.

    Raises
    ------
    ParameterError
        The peer's answer does not satisfy ``table`` (it runs another version), or no
        answer came within ``timeout``.
    WaitStopped
        The context was shut down, or SIGINT or SIGTERM came, while waiting.

    """
    reader = PeerReader(node)
    executor = reader.executor_of_its_own
    client = reader.create_client(GetParameters, f'{peer}/get_parameters')
    names = [param.name for param in table]
    waiting = f'{client.srv_name} (the {peer} node)'
    deadline = None if timeout is None else time.monotonic() + timeout

    def left():
        remaining = log_period if deadline is None else deadline - time.monotonic()
        if remaining <= 0:
            raise ParameterError(f'{peer}: no answer from {client.srv_name} within '
                                 f'{timeout:g} s')
        return min(log_period, remaining)

    def check_stop():
        if not node.context.ok() or _stopping():
            raise ExternalShutdownException()
    stopped = False
    if _STOP is not None:
        # this wait looks at the stop itself: a signal does not raise into it (see _StopRequest)
        _STOP.waiting = waiting
    asked = []      # (client, future) of the requests not answered yet, oldest first

    def answered():
        return any(request.done() for _, request in asked)

    def spin_until(condition, seconds):
        # the reader's executor spun meanwhile: the answers to the clients asked before
        end = time.monotonic() + seconds
        while not condition() and time.monotonic() < end:
            executor.spin_once(timeout_sec=min(0.05, max(0.0, end - time.monotonic())))
            check_stop()
        return condition()
    try:
        while True:
            while not spin_until(lambda: answered() or client.service_is_ready(), left()):
                node.get_logger().info(f'waiting for {waiting}')
            check_stop()
            if not answered():
                asked.append((client, client.call_async(GetParameters.Request(names=names))))
                spin_until(answered, left())
            future = next((request for _, request in asked if request.done()), None)
            if future is not None:
                break
            # No answer: ask again with a new client, matched afresh (a restarted node once
            # waited for ever with one whose replies never arrived), keeping the clients
            # asked before and their requests (a peer slow to match a new client, loaded,
            # may answer an older one first: the first answer is taken)
            node.get_logger().info(f'no answer from {client.srv_name} yet: asking again')
            if len(asked) >= KEEP_ASKING:
                reader.destroy_client(asked.pop(0)[0])
            client = reader.create_client(GetParameters, f'{peer}/get_parameters')
    except (KeyboardInterrupt, ExternalShutdownException, RuntimeError) as error:
        # SIGINT or SIGTERM (or the context shut down under rclpy's wait: an RCLError)
        if isinstance(error, RuntimeError) and node.context.ok() and not _stopping():
            raise
        stopped = True
        raise WaitStopped(f'stopped while waiting for {waiting}') from None
    finally:
        reader.close()
        if _STOP is not None and not stopped:
            _STOP.waiting = None
    return answered_parameters(future.result().values, table, peer)


#: The ROS resource URI of a file installed with a package (as robot_description and
#: camera_info_url take them): ``package://PACKAGE/RELATIVE/PATH``.
PACKAGE_URI = 'package://'


def resolve_model_file(text):
    """
    Return the path of a ``model_file``: a path, or ``package://PACKAGE/PATH``.

    ``package://active_suspension/config/real_car.yaml`` is that file in the package's
    share directory (ament index: a colcon or ROS installation), wherever the package is
    installed; this package outside an ament index (``pip install -e``, ``make``): its
    source checkout, whose files the share directory installs.

    Raises
    ------
    ScenarioError
        A package URI without a path, or of a package the ament index does not know.

    """
    if not text.startswith(PACKAGE_URI):
        return text
    package, _, relative = text[len(PACKAGE_URI):].partition('/')
    if not package or not relative:
        raise ScenarioError(f'model_file {text!r}: a package URI is '
                            f'{PACKAGE_URI}PACKAGE/PATH/IN/ITS/SHARE')
    from ament_index_python.packages import (
        get_package_share_directory, PackageNotFoundError)
    try:
        return str(Path(get_package_share_directory(package)) / relative)
    except (PackageNotFoundError, OSError) as error:    # OSError: AMENT_PREFIX_PATH unset
        checkout = Path(__file__).resolve().parents[2]
        if package == PACKAGE and (checkout / 'package.xml').is_file():
            return str(checkout / relative)
        raise ScenarioError(f'model_file {text!r}: no package {package!r} in the ament '
                            f'index ({error})') from None


def peer_parameters(node: Node, peer: str, table: ParamTable, model_file='', timeout=None):
    """
    Return the parameters of ``table`` of the node ``peer``, from it or from a model file.

    ``model_file`` empty: :func:`fetch_parameters` (asks the running node). Otherwise the
    ``peer``'s section of that scenario file as the node's namespace reads it (a car
    without the simulator: no plant node to ask), checked against the peer's whole table.

    Raises
    ------
    ParameterError
        As :func:`fetch_parameters`; for a file, a :class:`ScenarioError` naming the file
        and the problem (it does not load, it has no section for ``peer``, a value is
        refused).

    """
    if not model_file:
        return fetch_parameters(node, peer, table, timeout=timeout)
    model_file = resolve_model_file(model_file)
    scenario = load_scenario(model_file, node.get_namespace())
    if not scenario.configures(peer):
        raise ScenarioError(f'{model_file}: no section for {peer} (looked for '
                            f'{", ".join(looked_for(peer, node.get_namespace()))}): the '
                            'model_file must hold the sections of the nodes it stands for')
    values = scenario.params(TABLES[peer])
    return {param.name: values[param.name] for param in table}


class WaitStopped(ExternalShutdownException):
    """A node stopped (SIGINT, SIGTERM) while it waited for a peer: what it waited for."""


def scheduling(name):
    """
    Give this process the scheduling its environment asks for, before ``rclpy.init``.

    :data:`~active_suspension.nodes.executor.REALTIME_PRIORITY_VARIABLE`: ``SCHED_FIFO`` at
    that priority (see :func:`~active_suspension.nodes.executor.use_realtime_priority`),
    logged by the logger ``name``.

    Return the priority (None: the normal policy); the thread that spins the executor is
    raised to it by :func:`~active_suspension.nodes.executor.use_loop_priority` once the
    process's nodes exist, the other threads stay one below.

    Raises
    ------
    ValueError
        The variable is not a priority.
    OSError
        The process may not have that priority.

    """
    priority = realtime_priority()
    if priority is not None:
        use_realtime_priority(priority)
        rclpy.logging.get_logger(name).info(
            f'realtime scheduling: SCHED_FIFO priority {priority} ({REALTIME_PRIORITY_VARIABLE})'
            f' for the executor, {middleware_priority(priority)} for the middleware threads')
    return priority


def _stopping():
    return _STOP is not None and _STOP.requested


def answered_parameters(values, table: ParamTable, peer: str):
    """
    Return a ``get_parameters`` answer (values in the table's order) as a checked dict.

    Raises
    ------
    ParameterError
        Too few values, or values the table refuses (the peer runs another version).

    """
    names = [param.name for param in table]
    if len(values) != len(names):
        raise ParameterError(f'{peer}: answered {len(values)} of {len(names)} parameters')
    missing = [name for name, value in zip(names, values)
               if value.type == ParameterType.PARAMETER_NOT_SET]
    if missing:
        # a managed node declares its parameters when it configures
        raise ParameterError(f'{peer}: has no parameter {", ".join(missing)} (not '
                             'configured yet, or another version)')
    return table.validate({name: _python_value(parameter_value_to_python(value))
                           for name, value in zip(names, values)}, source=peer)


def diagnostic_array(node: Node, task: str, level, message: str, values):
    """
    Return a ``DiagnosticArray`` holding one status of ``node``, stamped with its clock.

    Parameters
    ----------
    node : Node
        The reporting node.
    task : str
        What is reported; the status is named ``'<fully qualified node name>: <task>'``.
    level : bytes or int
        ``DiagnosticStatus.OK``, ``WARN``, ``ERROR`` or ``STALE`` (or the numbers of
        :mod:`active_suspension.protocol.status`).
    message : str
        One-line summary.
    values : mapping
        Key -> value, shown as text.

    """
    status = DiagnosticStatus(
        level=bytes([level]) if isinstance(level, int) else level,
        name=f'{node.get_fully_qualified_name()}: {task}', message=message,
        hardware_id=node.get_fully_qualified_name(),
        values=[KeyValue(key=str(key), value=_text(value)) for key, value in values.items()])
    diagnostics = DiagnosticArray(status=[status])
    diagnostics.header.stamp = node.get_clock().now().to_msg()
    return diagnostics


class NodeLog:
    """
    A node's logger as the protocol objects call it: ``info``, ``warning``, ``error``.

    ``warning(text, throttle=S)`` logs at most once every ``S`` seconds from each place that
    calls it. The throttle is checked here, before rclpy is called: rclpy finds its caller
    (``inspect``, reading the source file) for every call, throttled or not, about 50-100
    us, which a node dropping a message every step (an overloaded realtime loop) paid on
    each one.

    """

    def __init__(self, node: Node):
        self._logger = node.get_logger()
        self._last = {}     # (code, line) of the caller -> time.monotonic() of its last log

    def info(self, text):
        """Log ``text`` at INFO."""
        self._logger.info(text)

    def warning(self, text, throttle=None):
        """Log ``text`` at WARN (at most once every ``throttle`` seconds)."""
        if throttle:
            caller = sys._getframe(1)
            place = (caller.f_code, caller.f_lineno)
            now = time.monotonic()
            last = self._last.get(place)
            if last is not None and now - last < throttle:
                return
            self._last[place] = now
        self._logger.warning(text)

    def error(self, text):
        """Log ``text`` at ERROR."""
        self._logger.error(text)


def _text(value):
    if isinstance(value, float):
        return f'{value:.6g}'
    return str(value)


def rcl_reason(error):
    """
    Return an rcl error message as one line, without rcl's source locations.

    ``failed to initialize rcl: Couldn't parse params file: '--params-file x.yaml'. Error:
    Error opening YAML file, at /project/src/parser.c:271, at ...`` becomes ``Couldn't parse
    params file: '--params-file x.yaml'. Error: Error opening YAML file``.

    """
    text = ' '.join(str(error).split())
    text = re.sub(r', at [^ ,]+:\d+', '', text)
    return text.split('failed to initialize rcl: ', 1)[-1]


#: Wall time the node's teardown (destroying the node, shutting rclpy down) may take after
#: its spin ended, before the process ends as Ctrl-C ends a program [s].
TEARDOWN_TIMEOUT = 3.0
#: Longest wait of one spin, so a stop request is seen this soon [s].
SPIN_PERIOD = 0.1


#: The stop request of the running node (see :func:`run_node`), for the waits that end by it.
_STOP = None


class _StopRequest:
    """
    SIGINT and SIGTERM as a request to stop: once the node spins, a flag, never an exception.

    Python's default handler makes Ctrl-C a ``KeyboardInterrupt`` raised wherever Python code
    runs at that moment, also inside rclpy (a message taken and converted: pybind11 turns it
    into a ``RuntimeError``, a crash with exit code 1). Installed before ``rclpy.init``, these
    handlers are the ones rclpy's signal handlers chain to, after they woke every rclpy wait.
    A signal sets :attr:`requested`, which the spin loop reads, and gives the signal back its
    default action, so a second Ctrl-C ends the process at once. Before :attr:`spinning` it
    still raises ``KeyboardInterrupt``, which ends a long start-up, unless the start-up is
    in a wait that looks at the flag itself (:attr:`waiting`, what it waits for: a peer's
    parameters). That wait ends with :class:`WaitStopped`, which names what it waited for.

    A signal delivered to another thread than the main one (a DDS thread) runs the handler
    on the main thread later, at any point of the Python code: once rclpy's own handler has
    shut the context down and the wait has ended, possibly inside the ``except`` or
    ``finally`` that report it. A ``KeyboardInterrupt`` raised there replaced the
    :class:`WaitStopped`, and the node ended silently with exit code 0 (seen once in CI,
    under load). So :attr:`waiting` stays set after a wait that was stopped.

    """

    def __init__(self):
        global _STOP
        self.requested = False
        self.spinning = False
        self.signal = None
        self.waiting = None
        for number in (signal.SIGINT, signal.SIGTERM):
            signal.signal(number, self._handle)
        _STOP = self

    def describe_wait(self):
        """One line: what a start-up stopped while waiting for, and by which signal."""
        by = f' by {self.signal}' if self.signal else ''
        return f'stopped while waiting for {self.waiting}{by}: not started'

    def _handle(self, number, frame):
        self.requested = True
        self.signal = signal.Signals(number).name
        signal.signal(number, signal.SIG_DFL)
        if not self.spinning and self.waiting is None:
            raise KeyboardInterrupt


class _Timespec(ctypes.Structure):
    _fields_ = [('tv_sec', ctypes.c_long), ('tv_nsec', ctypes.c_long)]


class _Itimerspec(ctypes.Structure):
    _fields_ = [('it_interval', _Timespec), ('it_value', _Timespec)]


class _Sigevent(ctypes.Structure):
    # Linux: sigev_value, sigev_signo, sigev_notify, then a union padding it to 64 bytes
    _fields_ = [('sigev_value', ctypes.c_void_p), ('sigev_signo', ctypes.c_int),
                ('sigev_notify', ctypes.c_int), ('_pad', ctypes.c_int * 12)]


def _interrupt_after(seconds):
    """
    Make the kernel end this process with SIGINT's default action in ``seconds`` [s].

    A POSIX timer, so it fires even while the main thread is stuck in native code that holds
    the GIL (where no Python watchdog could run): Fast DDS destroying the node's participant
    can wait for ever for a discovery callback of a participant that is leaving at the same
    moment. Returns a function that disarms it and gives SIGINT its previous handler (a
    no-op where POSIX timers are not available: the teardown is then unbounded).

    """
    previous = signal.signal(signal.SIGINT, signal.SIG_DFL)
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        timer = ctypes.c_void_p()
        event = _Sigevent(sigev_signo=signal.SIGINT, sigev_notify=0)   # SIGEV_SIGNAL
        if libc.timer_create(time.CLOCK_MONOTONIC, ctypes.byref(event), ctypes.byref(timer)):
            timer = None
        else:
            whole = int(seconds)
            deadline = _Itimerspec(it_value=_Timespec(whole, int((seconds - whole) * 1e9)))
            libc.timer_settime(timer, 0, ctypes.byref(deadline), None)
    except (OSError, AttributeError):
        timer = None

    def disarm():
        if timer is not None:
            libc.timer_delete(timer)
        signal.signal(signal.SIGINT, previous)
    return disarm


def init(args=None, context=None, **options):
    """
    Initialise rclpy (``rclpy.init``) and keep the arguments on the context.

    :func:`declare_parameters` reads the ``--params-file`` paths from them
    (``context.ros_arguments``); rclpy keeps none of them where Python can read them.

    """
    rclpy.init(args=args, context=context, **options)
    target = context if context is not None else rclpy.utilities.get_default_context()
    target.ros_arguments = list(sys.argv if args is None else args)


def help_requested(args=None):
    """Return True when ``-h`` or ``--help`` comes before ``--ros-args`` (or without it)."""
    arguments = list(sys.argv if args is None else args)[1:]
    before = arguments[:arguments.index('--ros-args')] if '--ros-args' in arguments \
        else arguments
    return '-h' in before or '--help' in before


def usage(node_name, job=''):
    """Return the ``--help`` text of a node: its job, how to run it, its parameters."""
    spec = next(spec for spec in NODES.values() if spec.name == node_name)
    lines = [
        f'usage: {spec.executable} [-h] [--ros-args --params-file FILE [-r __ns:=/NS] '
        '[-p NAME:=VALUE ...]]', '',
        f'The {node_name} node of active_suspension' + (f': {job}' if job else '.'), '',
        'Run it as ROS 2 runs any node, with a scenario file (or give parameters with -p):',
        f'  ros2 run active_suspension {spec.executable} --ros-args --params-file '
        'config/paper_bump.yaml', '',
        f'The file configures it in a section {node_name}: (in a namespace /NS: /NS/{node_name}:'
        f' or /**/{node_name}:, or /**: for every node); with no section it warns and runs on '
        'its defaults.', '',
        f'Parameters of {node_name} (README.md, "Parameters", has the full table):']
    for param in spec.parameters:
        default = param.default if not isinstance(param.default, str) else repr(param.default)
        extra = ', '.join(part for part in (
            f'default {default}', param.range_text(), 'read-only' if param.read_only else '')
            if part)
        lines.append(f'  {param.name} ({param.type_name}; {extra}): {param.description}')
    return '\n'.join(lines) + '\n'


def _job(node_class):
    text = (getattr(node_class, '__doc__', None) or '').strip()
    return ' '.join(text.split('\n\n')[0].split()).rstrip('.') if text else ''


def settle_memory():
    """
    Keep what start-up made out of the garbage collector's passes, once a process's nodes exist.

    Python's cyclic collector goes through every object of the generations it collects; after
    start-up (rclpy, numpy, the model, the nodes) a collection of the whole heap took 45 ms
    of the composed process here (45 steps at 1 kHz), and one comes whenever the objects that
    outlived younger collections grew by a quarter. ``gc.freeze()`` moves every object alive
    now to a generation no collection visits (what start-up made lives as long as the
    process); the objects made while running are collected as before (six young collections
    in 5 s of the realtime composed graph here).

    """
    gc.freeze()


def run_node(node_class, args=None, node_name=None):
    """
    Run one node until Ctrl-C or shutdown: the body of every node's ``main``.

    Parameters
    ----------
    node_class : callable
        Creates the node (its class).
    args : list of str, optional
        Command line arguments for ``rclpy.init`` (``None``: ``sys.argv``).
    node_name : str, optional
        Logger name for a start-up error (default: the class name).

    Returns
    -------
    int
        0 after ``--help`` (or ``-h``) before any ``--ros-args``: the usage printed, no ROS
        started; 0 after a normal shutdown, :data:`EXIT_PARAMETER_ERROR` when rcl refused the
        arguments (a params file it cannot read) or the node refused its parameters (the
        problem is logged as one error line, without a traceback), or the
        integer result of the node's ``finished`` future.

    Notes
    -----
    A node with a ``finished`` attribute (an ``rclpy.task.Future``) runs until it is done:
    the plant ends at the end of its scenario. SIGINT or SIGTERM (see :class:`_StopRequest`)
    ends the spin within :data:`SPIN_PERIOD` plus the callbacks of one wake-up, whatever
    else is pending; the teardown then gets :data:`TEARDOWN_TIMEOUT` before the process
    ends with SIGINT's default action (exit status -2, what a stop by Ctrl-C gives).

    """
    if help_requested(args) and node_name is not None:
        sys.stdout.write(usage(node_name, _job(node_class)))
        return 0
    stop = _StopRequest()
    try:
        priority = scheduling(node_name or getattr(node_class, '__name__', 'node'))
    except (ValueError, OSError) as error:
        rclpy.logging.get_logger(node_name or getattr(node_class, '__name__', 'node')).error(
            f'invalid environment, not starting: {error.args[-1]}')
        return EXIT_PARAMETER_ERROR
    try:
        # after _StopRequest: rclpy's handlers wake its waits, then call ours
        init(args=args)
    except RuntimeError as error:   # rcl's RCLError: e.g. a params file it cannot read
        rclpy.logging.get_logger(node_name or getattr(node_class, '__name__', 'node')).error(
            f'invalid arguments, not starting: {rcl_reason(error)}')
        return EXIT_PARAMETER_ERROR
    try:
        executor = make_executor()
    except ValueError as error:     # a bad ACTIVE_SUSPENSION_EXECUTOR
        rclpy.logging.get_logger(node_name or getattr(node_class, '__name__', 'node')).error(
            f'invalid environment, not starting: {error}')
        rclpy.try_shutdown()
        return EXIT_PARAMETER_ERROR
    node = None
    code = 0

    def say_stopped_wait():
        if stop.waiting is not None:
            rclpy.logging.get_logger(node_name or getattr(node_class, '__name__', 'node')).info(
                stop.describe_wait())
    try:
        node = node_class()
        finished = getattr(node, 'finished', None)
        executor.add_node(node)
        settle_memory()
        if priority is not None:
            use_loop_priority(priority)     # the node and its DDS threads made
        stop.spinning = True
        while not stop.requested and executor.context.ok() and \
                not (finished is not None and finished.done()):
            executor.spin_once(timeout_sec=SPIN_PERIOD)
        if finished is not None and finished.done() and isinstance(finished.result(), int):
            code = finished.result()
    except ParameterError as error:
        logger = rclpy.logging.get_logger(node_name or getattr(node_class, '__name__', 'node'))
        logger.error(f'invalid parameters, not starting: {error}')
        code = EXIT_PARAMETER_ERROR
    except (KeyboardInterrupt, ExternalShutdownException):
        # WaitStopped, or another exception a stop in a wait for a peer ended in (the
        # lifecycle transition it waited in, refused)
        say_stopped_wait()
    except RuntimeError:
        # rclpy taking a message while the context shuts down or Ctrl-C interrupts it
        # ("Unable to convert call argument"): a shutdown, not a failure; anything else is
        # re-raised
        if not stop.requested and (node is None or node.context.ok()):
            raise
        say_stopped_wait()
    finally:
        disarm = _interrupt_after(TEARDOWN_TIMEOUT)
        if node is not None:
            executor.remove_node(node)
            node.destroy_node()
        rclpy.try_shutdown()
        disarm()
    return code
