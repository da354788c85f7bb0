# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Helpers for tests that run the package's nodes as real processes.

* :func:`find_executable` finds an executable where ``ros2 run active_suspension X`` would
  (the ament index: ``<prefix>/lib/active_suspension/X``), or the console script of the
  environment the tests run in (``sys.prefix/bin``);
* :class:`ProcessLauncher` starts them with ``--ros-args`` (parameters file, ``-p k:=v``,
  remappings) on a test-private ROS domain, discovery limited to this machine, output
  captured to a file for failure messages, and stops them all (SIGINT, then SIGKILL):
  create it in a fixture and call :meth:`ProcessLauncher.stop_all` in its finalizer.
  The processes are started and stopped by :mod:`active_suspension.cli.processes`, the
  code ``suspension bringup`` uses, so the tests run the nodes as bringup does;
* :func:`processes_on_domain` and :func:`child_pid` find processes in ``/proc``;
* :class:`GraphProbe` is the test's own side of the graph: a private ``rclpy.Context`` on
  the same domain, one node, an executor spinning in a daemon thread;
* :func:`wait_for` polls a condition until a timeout.
* :func:`sigint_as_in_a_terminal`: a ``preexec_fn`` for a command the test stops with SIGINT.

The fixtures ``domain_id``, ``launcher`` and ``probe`` that use these are in conftest.py.

"""

import fcntl
import itertools
import os
from pathlib import Path
import select
import signal
import struct
import subprocess
import termios
import threading
import time

from active_suspension.cli import processes as node_processes
from active_suspension.cli.processes import parameter_argument  # noqa: F401 (for the tests)
from active_suspension.nodes.executor import LeanExecutor
import rclpy
from rclpy.duration import Duration
import yaml

PACKAGE = 'active_suspension'

_domain_counter = itertools.count()


#: Domains for the tests: 1..100 (the bringup tests add 100). Under pytest-xdist each of
#: ``PYTEST_XDIST_WORKER_COUNT`` workers takes its own share of them.
DOMAINS = 100


#: The ``suspension bringup`` option for a graph on a domain of :func:`private_domain_id`
#: (no other graph there): ``--shared-domain`` skips bringup's look for another graph on
#: the domain, a process of its own that waits 3 s for discovery (4-5 s a bringup, the
#: look that test_graph_domain.py tests). A test's private domain has no other graph: the
#: tests check that every process on it is gone at their end (processes_on_domain).
ON_PRIVATE_DOMAIN = '--shared-domain'


def private_domain_id():
    """
    Return a ROS domain id in 1..100 for one test.

    Consecutive tests of a process take consecutive domains from a start its process id
    gives, so that concurrent test runs rarely share one (0, the default, is never used).
    Under pytest-xdist, worker ``gwN`` of ``M`` takes only the domains ``d`` with
    ``(d - 1) % M == N``: tests of two workers never share a domain.

    """
    workers = min(int(os.environ.get('PYTEST_XDIST_WORKER_COUNT') or 1), DOMAINS)
    worker = int((os.environ.get('PYTEST_XDIST_WORKER') or 'gw0')[2:] or 0)
    share = DOMAINS // workers
    return 1 + worker + workers * ((os.getpid() * 7 + next(_domain_counter)) % share)


def find_executable(name, package=PACKAGE):
    """
    Return the path of an executable of ``package``, found as ``ros2 run`` finds it.

    Searched in order: ``<prefix>/lib/<package>/<name>`` for every prefix of
    ``AMENT_PREFIX_PATH`` that has the package in its ament index, ``sys.prefix/bin/<name>``
    (the console script of a pip-installed package), then ``PATH``.

    Raises
    ------
    FileNotFoundError
        When it is nowhere.

    """
    return node_processes.require_executable(name, package)


def ros_environment(domain_id, log_dir=None):
    """Return a copy of the environment for a node process on ``domain_id``, local only."""
    return node_processes.node_environment(domain_id, log_dir=log_dir)


def write_params_file(path, node_name, parameters):
    """
    Write a ROS 2 parameters file with one node section and return its path.

    ``parameters`` holds flat names (``'pulse.amplitude'``), written nested as a scenario
    file would have them.

    """
    nested = {}
    for name, value in parameters.items():
        *parents, leaf = name.split('.')
        level = nested
        for parent in parents:
            level = level.setdefault(parent, {})
        level[leaf] = list(value) if isinstance(value, tuple) else value
    path = Path(path)
    path.write_text(yaml.safe_dump({node_name: {'ros__parameters': nested}},
                                   default_flow_style=False, sort_keys=False))
    return path


class RosProcess(node_processes.NodeProcess):
    """
    One node process (:class:`~active_suspension.cli.processes.NodeProcess`), for a test.

    ``process`` is its ``subprocess.Popen`` (to send it SIGSTOP, SIGKILL);
    :meth:`describe` is for assertion messages.

    """

    def stop(self, timeout=5.0):
        """Stop the process like Ctrl-C (SIGINT), then SIGKILL after ``timeout``; return code."""
        return super().stop(timeout)

    def describe(self):
        """Return the command, exit code and output, for an assertion message."""
        return (f'command: {" ".join(self.command)}\nexit code: {self.returncode}\n'
                f'output:\n{self.output}')


class ProcessLauncher:
    """
    Starts node processes for one test and stops them all afterwards.

    Parameters
    ----------
    directory : Path
        A test-private directory (``tmp_path``): parameters files, logs, output.
    domain_id : int
        ROS domain of the test (see :func:`private_domain_id`).

    """

    def __init__(self, directory, domain_id):
        self.directory = Path(directory)
        self.domain_id = domain_id
        self.processes = []
        self._count = itertools.count()

    def command(self, executable, params_file=None, parameters=None, remappings=None,
                package=PACKAGE):
        """Return the command line ``ros2 run package executable --ros-args ...`` runs."""
        return node_processes.ros_command(find_executable(executable, package),
                                          params_file, parameters, remappings)

    def start(self, executable, params_file=None, parameters=None, remappings=None,
              package=PACKAGE):
        """
        Start ``executable`` of ``package`` and return its :class:`RosProcess`.

        Parameters
        ----------
        executable : str
            Name as given to ``ros2 run``.
        params_file : path, optional
            Given as ``--params-file``.
        parameters : dict, optional
            Given as ``-p name:=value`` each, after the file (so they win).
        remappings : dict, optional
            Given as ``-r from:=to`` each (``{'__ns': '/car1'}``).
        package : str
            The package of the executable.

        """
        number = next(self._count)
        log_dir = self.directory / f'ros_log_{number}'
        log_dir.mkdir(parents=True, exist_ok=True)
        process = RosProcess(
            self.command(executable, params_file, parameters, remappings, package),
            ros_environment(self.domain_id, log_dir),
            self.directory / f'{executable}_{number}.out')
        self.processes.append(process)
        return process.start()

    def start_command(self, label, command, environment):
        """
        Start any command as one of this test's processes; return its :class:`RosProcess`.

        For commands :meth:`start` does not build, e.g. an executable of a colcon install
        tree run through ``bash -c 'source setup.bash && exec ...'``. ``environment`` is
        completed with the test's domain and a private ``ROS_LOG_DIR``
        (see :func:`ros_environment`).

        """
        number = next(self._count)
        log_dir = self.directory / f'ros_log_{number}'
        log_dir.mkdir(parents=True, exist_ok=True)
        ros = ros_environment(self.domain_id, log_dir)
        environment = dict(environment, **{
            name: ros[name] for name in ros if name.startswith(('ROS_', 'RCUTILS_', 'PYTHONUN'))})
        environment.pop('ROS_STATIC_PEERS', None)
        process = RosProcess(command, environment, self.directory / f'{label}_{number}.out')
        self.processes.append(process)
        return process.start()

    def stop_all(self, timeout=5.0):
        """Stop every process started, the last one first (the fixture finalizer)."""
        node_processes.stop_all(reversed(self.processes), timeout)


def sigint_as_in_a_terminal():
    """
    Give the child SIGINT's default action, as a terminal's foreground job has it (preexec_fn).

    For a command a test stops with SIGINT as Ctrl-C would: a shell starts a background job
    with SIGINT ignored (``make test &`` in a script), the tests inherit that, and Python
    keeps an ignored SIGINT ignored. ``suspension bringup`` then never took the test's
    Ctrl-C (its nodes, which take SIGINT themselves, ran on until the test killed it).

    """
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def wait_for(predicate, timeout, interval=0.005):
    """Poll ``predicate`` until it returns true or ``timeout`` [s] passes; return the result."""
    deadline = time.monotonic() + timeout
    while True:
        result = predicate()
        if result or time.monotonic() >= deadline:
            return result
        time.sleep(interval)


class GraphProbe:
    """
    The test's own node in a private ``rclpy.Context``, spun in a daemon thread.

    Parameters
    ----------
    domain_id : int
        The ROS domain (the processes' one).
    name : str
        Name of the test's node.

    Notes
    -----
    Discovery is limited to this machine (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` is set
    in this process's environment, as for the node processes). Call :meth:`shutdown` at the
    end (a fixture finalizer).

    """

    def __init__(self, domain_id, name='test_probe'):
        os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node(name, context=self.context)
        # The nodes' executor: it takes a message for about a third of rclpy's CPU, so
        # the probe keeps up with a lockstep plant running faster than real time.
        self.executor = LeanExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        try:
            self.executor.spin()
        except Exception:  # the context shut down under the executor
            pass

    def shutdown(self):
        """Stop spinning, destroy the node and shut the context down."""
        self.executor.shutdown(timeout_sec=2.0)
        self.node.destroy_node()
        self.context.try_shutdown()
        self._thread.join(timeout=2.0)


def scenario_copy(source, path, overrides=None):
    """
    Copy a scenario file to ``path`` with some parameters changed; return ``path``.

    ``overrides`` maps a node section to flat parameter names and values
    (``{'suspension_plant': {'duration': 2.0}}``), written nested.

    """
    document = yaml.safe_load(Path(source).read_text())
    for node, values in (overrides or {}).items():
        section = document.setdefault(node, {'ros__parameters': {}})['ros__parameters']
        for name, value in values.items():
            *parents, leaf = name.split('.')
            level = section
            for parent in parents:
                level = level.setdefault(parent, {})
            level[leaf] = value
    path = Path(path)
    path.write_text(yaml.safe_dump(document, default_flow_style=False, sort_keys=False))
    return path


#: [s] :meth:`TopicRecorder.settled` waits with no message once the expected number is in.
EXPECTED_QUIET = 0.2


class TopicRecorder:
    """
    Collects the messages of one topic on a :class:`GraphProbe`, with their stamps [ns].

    Parameters
    ----------
    probe : GraphProbe
    message_type : type
    topic : str
        Absolute topic name.
    depth : int
        Subscription history (reliable): large enough for the whole run.
    raw : bool
        Take the serialized bytes (a fast callback, for a 1 kHz topic that must be complete
        while a lockstep plant runs faster than real time); :meth:`snapshot` deserializes.

    """

    def __init__(self, probe, message_type, topic, depth=20000, raw=False):
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        self.messages = []
        self.condition = threading.Condition()
        self.message_type, self.raw = message_type, raw
        self.subscription = probe.node.create_subscription(
            message_type, topic, self.on_message,
            QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE), raw=raw)

    def on_message(self, message):
        with self.condition:
            self.messages.append(message)
            self.condition.notify_all()

    @property
    def connected(self):
        """Return True once a publisher is matched."""
        return self.subscription.get_publisher_count() > 0

    def wait_count(self, count, timeout):
        """Wait until ``count`` messages are in; return True if they are."""
        with self.condition:
            return self.condition.wait_for(lambda: len(self.messages) >= count, timeout)

    def snapshot(self):
        """Return a copy of the messages received so far (deserialized when ``raw``)."""
        with self.condition:
            messages = list(self.messages)
        if self.raw:
            from rclpy.serialization import deserialize_message
            messages = [deserialize_message(data, self.message_type) for data in messages]
        return messages

    def settled(self, quiet=1.0, timeout=60.0, expected=None):
        """
        Return :meth:`snapshot` once no message came in for ``quiet`` [s] (at most ``timeout``).

        For after the publisher finished: a reliable publisher's last messages are
        acknowledged once they are in this reader's history, which the probe's executor
        may still be working through (a probe read at once got 1097 of 2001 states).
        ``expected``: the number the run publishes; once that many are in, a quiet of
        :data:`EXPECTED_QUIET` is enough (a message more still shows, as more than
        ``expected``).

        """
        deadline = time.monotonic() + timeout
        count, since = self.count(), time.monotonic()
        while time.monotonic() < deadline:
            time.sleep(0.05)
            now_count = self.count()
            if now_count != count:
                count, since = now_count, time.monotonic()
            elif time.monotonic() - since >= (
                    EXPECTED_QUIET if expected is not None and count >= expected else quiet):
                break
        return self.snapshot()

    def count(self):
        """Return how many messages came in so far."""
        with self.condition:
            return len(self.messages)


def statuses(diagnostics, node):
    """
    Return the key -> value dicts of every /diagnostics status of ``node``, oldest first.

    ``diagnostics`` is a :class:`TopicRecorder` of ``/diagnostics``; ``node`` the node's
    name without the leading slash (its statuses are named ``/node: ...``).

    """
    found = []
    for array in diagnostics.snapshot():
        for status in array.status:
            if status.name.startswith(f'/{node}:'):
                found.append({kv.key: kv.value for kv in status.values})
    return found


def inject(publishers, messages, rounds=2, pause=0.05, timeout=20.0):
    """
    Publish injected messages into a running graph; return once every reader has them.

    ``messages`` maps a topic to ``[(reason, message)]``, ``publishers`` a topic to its
    (reliable) publisher. Waits until each publisher is matched (nothing is lost to
    discovery), publishes every message ``rounds`` times ``pause`` [s] apart, then waits
    until every matched reader acknowledged them all; an assertion names the topic that
    failed.

    """
    assert wait_for(lambda: all(publishers[t].get_subscription_count() >= 1
                                for t in messages), timeout), \
        [t for t in messages if publishers[t].get_subscription_count() < 1]
    for _ in range(rounds):
        for topic, bad in messages.items():
            for _, message in bad:
                publishers[topic].publish(message)
        time.sleep(pause)
    for topic in messages:
        assert publishers[topic].wait_for_all_acked(Duration(seconds=timeout)), topic


def stamp_of(message):
    """Return ``header.stamp`` of a message in nanoseconds."""
    return message.header.stamp.sec * 10 ** 9 + message.header.stamp.nanosec


def namespaced_copy(scenario, namespace):
    """
    Write the scenario with its sections keyed ``<namespace>/<node>``; return the copy.

    A parameters file section ``suspension_plant`` is for the node ``/suspension_plant``
    only; a node started with ``-r __ns:=/car1`` reads ``/car1/suspension_plant``.

    """
    scenario = Path(scenario)
    document = yaml.safe_load(scenario.read_text())
    document = {f'{namespace}/{node.lstrip("/")}': section for node, section in document.items()}
    path = scenario.with_name(f'{scenario.stem}{namespace.replace("/", "_")}.yaml')
    path.write_text(yaml.safe_dump(document, default_flow_style=False, sort_keys=False))
    return path


GRAPH_NODES = ('road_profile', 'estimator', 'controller', 'plant')


def start_graph(launcher, scenario, mode='active', namespace=None, before_controller=None,
                lockstep=True, plant_parameters=None):
    """
    Start the four nodes of a scenario as ``suspension bringup`` does; return them by name.

    The controller starts last (after ``before_controller()``, which may wait for the test's
    own subscriptions to connect): the lockstep plant does not step before a command
    publisher is matched, so nothing is published before the test listens.

    """
    sim_time = {'use_sim_time': True} if lockstep else {}
    remappings = {}
    if namespace is not None:
        remappings = {'__ns': namespace, '/clock': f'{namespace}/clock'}
        scenario = namespaced_copy(scenario, namespace)
    processes = {}
    processes['road_profile'] = launcher.start('road_profile', scenario, sim_time, remappings)
    processes['estimator'] = launcher.start('estimator', scenario, sim_time, remappings)
    processes['plant'] = launcher.start('plant', scenario, plant_parameters, remappings)
    if before_controller is not None:
        before_controller(processes)
    processes['controller'] = launcher.start(
        'controller', scenario, dict(sim_time, active=(mode == 'active')), remappings)
    return processes


def describe_all(processes):
    """Return every process's description, for an assertion message."""
    return '\n\n'.join(process.describe() for process in processes.values())


def _socket_inodes(pid):
    inodes = set()
    fd_dir = Path(f'/proc/{pid}/fd')
    for fd in fd_dir.iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith('socket:['):
            inodes.add(target[len('socket:['):-1])
    return inodes


def _address(text, version):
    import ipaddress
    raw = bytes.fromhex(text)
    if version == 4:
        return str(ipaddress.IPv4Address(raw[::-1]))
    words = [raw[i:i + 4][::-1] for i in range(0, 16, 4)]
    return str(ipaddress.IPv6Address(b''.join(words)))


def process_sockets(pid):
    """
    Return the internet sockets process ``pid`` holds, from /proc.

    Each entry is a dict: ``protocol`` (``'udp'``, ``'tcp'``, ``'udp6'``, ``'tcp6'``),
    ``address`` and ``port`` (local), ``state`` (the kernel's hex state: ``'0A'`` is a
    listening TCP socket, ``'07'`` an unconnected UDP one) and ``inode``. The tables
    ``/proc/<pid>/net/*`` list the whole network namespace; the process's own sockets are
    those whose inode is one of its ``/proc/<pid>/fd`` links.

    """
    inodes = _socket_inodes(pid)
    found = []
    for protocol in ('udp', 'tcp', 'udp6', 'tcp6'):
        version = 6 if protocol.endswith('6') else 4
        try:
            rows = Path(f'/proc/{pid}/net/{protocol}').read_text().splitlines()[1:]
        except OSError:
            continue
        for row in rows:
            fields = row.split()
            if fields[9] not in inodes:
                continue
            address, port = fields[1].split(':')
            found.append({'protocol': protocol, 'address': _address(address, version),
                          'port': int(port, 16), 'state': fields[3], 'inode': fields[9]})
    return found


def rtps_ports(domain_id, participants=120):
    """
    Return the RTPS well-known UDP ports of ``domain_id`` (RTPS 2.x spec section 9.6.1.1).

    ``PB + DG * domain + d0`` (discovery multicast), ``+ d2`` (user multicast), and per
    participant ``PB + DG * domain + d1 + PG * i`` (discovery unicast) and ``+ d3``
    (user unicast), with PB = 7400, DG = 250, PG = 2, d0 = 0, d1 = 10, d2 = 1, d3 = 11.

    """
    base = 7400 + 250 * domain_id
    ports = {'discovery multicast': {base}, 'user multicast': {base + 1},
             'discovery unicast': {base + 10 + 2 * i for i in range(participants)},
             'user unicast': {base + 11 + 2 * i for i in range(participants)}}
    return ports


def processes_on_domain(domain_id):
    """Return the command lines of the processes whose environment has this domain."""
    found = []
    marker = f'ROS_DOMAIN_ID={domain_id}'.encode()
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            environment = (entry / 'environ').read_bytes().split(b'\0')
            command = (entry / 'cmdline').read_bytes().replace(b'\0', b' ').decode()
        except OSError:
            continue
        if marker in environment and 'ros-args' in command:
            found.append(command)
    return found


def child_pid(parent, executable):
    """Return the pid of the child of ``parent`` running ``executable``, or None."""
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / 'stat').read_text()
            command = (entry / 'cmdline').read_bytes().split(b'\0')
        except OSError:
            continue
        ppid = int(stat.rsplit(')', 1)[1].split()[1])
        # A console script's command line is the interpreter, then the script.
        names = [Path(argument.decode()).name for argument in command[:2]]
        if ppid == parent and executable in names:
            return int(entry.name)
    return None


def lines_over_time(command, timeout, cwd=None):
    """
    Run ``command`` under a pseudo-terminal (100 columns), as a person runs it.

    Returns ``([(time, line, running)], exit code)``: each non-empty line with the wall
    time since the start it arrived at [s] and whether the process still ran then. A
    process still running after ``timeout`` [s] is killed.

    """
    master, slave = os.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack('HHHH', 24, 100, 0, 0))
    process = subprocess.Popen(command, stdin=slave, stdout=slave, stderr=slave, cwd=cwd)
    os.close(slave)
    start, pending, lines = time.monotonic(), b'', []
    try:
        while time.monotonic() - start < timeout:
            ready, _, _ = select.select([master], [], [], 0.5)
            if not ready:
                if process.poll() is not None:
                    break
                continue
            try:
                data = os.read(master, 65536)
            except OSError:     # the terminal closed: the process ended
                break
            if not data:
                break
            pending += data.replace(b'\r\n', b'\n').replace(b'\r', b'\n')
            *complete, pending = pending.split(b'\n')
            now, running = time.monotonic() - start, process.poll() is None
            lines += [(now, line.decode(errors='replace'), running)
                      for line in complete if line.strip()]
    finally:
        if process.poll() is None:
            process.kill()
        code = process.wait()
        os.close(master)
    return lines, code
