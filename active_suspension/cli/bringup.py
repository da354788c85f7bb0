# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
``suspension bringup FILE``: the node graph of a scenario, as separate processes.

Starts ``road_profile``, ``estimator``, ``plant`` and ``controller`` exactly as
``ros2 run active_suspension X --ros-args --params-file FILE`` would (the executables found
through the ament index when the package is installed by colcon, else the entry points next
to this Python), plus ``-p use_sim_time:=true`` for every node but the plant in lockstep
mode, ``-p active:=...`` for the controller with ``--mode`` and ``-p duration:=...`` for the
plant with ``--duration``. The processes run on a private ``ROS_DOMAIN_ID`` (101-232) unless
one is given (``--domain-id`` or the environment), discovery limited to this machine
(see :func:`graph_environment` for what that does and does not bind). The
run ends when the plant ends the scenario; every process is then stopped (SIGINT, then
SIGKILL), also on Ctrl-C or when a node dies, and a failing node's output is printed with a
non-zero exit code. ``--record BAG`` adds the recorder node. Processes are started and
stopped by :mod:`active_suspension.cli.processes`, as the tests start them. ``--composed``
runs the four nodes in one process instead (``ros2 run active_suspension composed``, see
:mod:`active_suspension.nodes.composed`), each with its own name, parameters and topics: the
same graph, the settings above given to each node by name (``-p road_profile:use_sim_time:=
true``); the recorder stays a process of its own.

Before anything starts, every section of the file is checked against its node's parameter
table (the nodes check the same again): a bad file stops bringup with one line naming the
file, the key and the problem (exit code 2), no node started.

``--timeout S`` bounds the wall time of each run, from the start of the processes to the
plant's end of the scenario (default: 60 s + 20 s per simulated second; 0: no limit). A
lockstep graph runs only as fast as its slowest node, so a node that stops answering stalls
the plant (or makes it step with zero force, see the plant's ``command_timeout``); on the
timeout bringup stops every process and ends with exit code 3 and one line that names the
input the plant waits for and the node behind it, from the processes' states (a node
paused with SIGSTOP, or dead) and the plant's last log message. A node that dies ends the run at
once (its exit code, its output).

Plain Python: it never imports rclpy.

"""

import json
import math
import os
from pathlib import Path
import random
import signal
import subprocess
import sys
import tempfile
import time

from active_suspension import contract
from active_suspension.cli.processes import (  # noqa: F401 (find_executable: for bench/)
    find_executable, node_environment, NodeProcess, require_executable, ros_command,
    stop_all)
from active_suspension.contract import (
    EXIT_UNTRUSTED, PEAK_LOG, PROGRESS_LOG, PROGRESS_PERIOD, REALTIME_PRIORITY_VARIABLE,
    UNTRUSTED_LOG)
from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.params import ParameterError
from active_suspension.protocol.publishers import FOREIGN_LOG, NO_CLOCK_LOG, UNKNOWN_NAME
from active_suspension.report.repair import bag_state, mark_run
from active_suspension.road import profile_from_params, ROAD_PROFILE_PARAMS
from active_suspension.scenario import load_scenario, ScenarioError, sections_needed

#: Start order of a run's four nodes (the controller last, so the lockstep plant starts once
#: the others listen), by executable.
NODES = tuple(spec.executable for spec in contract.GRAPH)
#: Wall time a node gets to stop after SIGINT before SIGKILL [s].
STOP_TIMEOUT = 10.0
POLL_PERIOD = 0.1  # [s]
#: Every node's parameter table, by executable.
PARAMETER_TABLES = {executable: spec.parameters for executable, spec in contract.NODES.items()}
#: Default ``--timeout``: a start-up allowance plus wall seconds per simulated second (the
#: lockstep paper scenario runs at a real-time factor of about 0.25 on a loaded 2-core
#: machine, 40 s for its 10 s).
TIMEOUT_BASE, TIMEOUT_PER_SECOND = 60.0, 20.0
#: Exit code of a run that failed or cannot be trusted: ended by ``--timeout``, a node that
#: died, foreign publishers on the graph's inputs, no ``/clock``, steps without their
#: command (the reason is printed, and in the ``--summary``).
EXIT_TIMEOUT = EXIT_FAILED = EXIT_UNTRUSTED
#: Exit code of a run stopped by Ctrl-C (the shell's for SIGINT).
EXIT_INTERRUPTED = 130
#: Log lines of a node that end a run at once: a foreign publisher, no /clock.
STOP_LOGS = (FOREIGN_LOG, NO_CLOCK_LOG)
#: Longest wall time bringup lets such a node go on, to name the publisher it found [s].
STOP_NAMING_WAIT = 5.0
#: What the plant waits for from each node, in the graph's lockstep order.
WAITS_FOR = contract.waits_for()


def add_arguments(parser):
    """Add the bringup options to an ``argparse`` (sub)parser."""
    parser.add_argument('file', help='scenario (ROS 2 parameters file)')
    parser.add_argument('--mode', choices=['passive', 'active', 'both'], default=None,
                        help="switch the active system OFF or ON (default: the file's "
                             "'active'); 'both' runs passive, then active, and prints the "
                             'peak displacement ratios')
    parser.add_argument('--duration', type=float, default=None,
                        help="simulated time to run [s] (default: the file's duration)")
    parser.add_argument('--record', metavar='BAG', default=None,
                        help='record the run into the bag directory BAG (the recorder node)')
    parser.add_argument('--domain-id', type=int, default=None,
                        help='ROS_DOMAIN_ID (default: $ROS_DOMAIN_ID, else a private one)')
    parser.add_argument('--log-dir', default=None,
                        help="directory for the nodes' output (default: a temporary one)")
    parser.add_argument('--summary', default=None,
                        help="write the run's summary (peaks, exit codes) as JSON to this file")
    parser.add_argument('--defaults', action='store_true',
                        help='run a node the scenario has no section for on its defaults '
                             '(without it such a scenario is refused: a missing section '
                             "silently gives another car's numbers)")
    parser.add_argument('--shared-domain', action='store_true',
                        help='start even if the domain has a graph of the package running '
                             '(its nodes would see each other: the runs stop, naming the '
                             'foreign publishers)')
    parser.add_argument('--composed', action='store_true',
                        help='run the four nodes in one process, in one executor (the '
                             'composed executable): the same nodes and topics, less CPU')
    parser.add_argument('--realtime-priority', type=int, default=None, metavar='N',
                        help='run every node process with the realtime scheduling policy '
                             'SCHED_FIFO at priority N (1-99), as ros2_control runs its '
                             'loop: a step wakes before the normal processes that keep a '
                             f'core busy (sets {REALTIME_PRIORITY_VARIABLE}; needs '
                             'CAP_SYS_NICE or an rtprio limit)')
    parser.add_argument('--timeout', type=float, default=None, metavar='S',
                        help='wall time a run may take, start-up included, before bringup '
                             'stops it and names what the plant waits for (default: '
                             f'{TIMEOUT_BASE:g} s + {TIMEOUT_PER_SECOND:g} s per simulated '
                             'second; 0: no limit)')


#: The executable that runs the graph's nodes in one process (``--composed``).
COMPOSED = 'composed'


def node_parameters(name, lockstep, mode=None, duration=None, record=None):
    """Return the parameters bringup gives the node of executable ``name`` (a dict)."""
    parameters = {}
    if lockstep and name != 'plant':
        parameters['use_sim_time'] = True
    if name == 'controller' and mode is not None:
        parameters['active'] = mode == 'active'
    if name == 'plant' and duration is not None:
        parameters['duration'] = float(duration)
    if name == 'recorder':
        parameters['bag'] = str(record)
    if name == 'plant' and record:
        # the plant waits for the recorder's first report, however slow discovery is
        parameters['wait_for_recorder'] = True
    return parameters


def node_commands(file, lockstep, mode=None, duration=None, record=None, composed=False):
    """
    Return the command line of every node of the graph, by executable name.

    ``composed``: the four nodes as one ``composed`` process (key :data:`COMPOSED`), each
    node's parameters given with its name (``-p suspension_plant:duration:=3.0``), the
    recorder (with ``record``) as a process of its own.

    Raises
    ------
    FileNotFoundError
        An executable that is not installed.

    """
    commands = {}
    if composed:
        parameters = {f'{contract.node(name).name}:{key}': value for name in NODES
                      for key, value in node_parameters(
                          name, lockstep, mode, duration, record).items()}
        command = ros_command(require_executable(COMPOSED), file, parameters)
        commands[COMPOSED] = command[:1] + ['--nodes', ','.join(NODES)] + command[1:]
    for name in (() if composed else NODES) + (('recorder',) if record else ()):
        commands[name] = ros_command(require_executable(name), file,
                                     node_parameters(name, lockstep, mode, duration, record))
    return commands


def graph_environment(domain_id=None, priority=None):
    """
    Return the nodes' environment: the domain, discovery on this machine only.

    ``priority``: the nodes' ``SCHED_FIFO`` priority (:data:`REALTIME_PRIORITY_VARIABLE`);
    None: the normal scheduling policy (also when this process's environment sets one).

    ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``: rmw_fastrtps (Jazzy) then listens to no
    multicast, announces to 127.0.0.1 only (initial peers) and uses shared memory for data
    between processes, but binds its UDP sockets to 0.0.0.0: the domain's discovery and user
    unicast ports (7400 + 250 domain + 10 + 2 i and + 11 + 2 i), port 7010, and two
    ephemeral sending ports. test_fault_containment.py measures this.

    """
    if domain_id is None:
        domain_id = os.environ.get('ROS_DOMAIN_ID') or random.randint(101, 232)
    environment = node_environment(domain_id)
    environment.pop(REALTIME_PRIORITY_VARIABLE, None)
    if priority is not None:
        environment[REALTIME_PRIORITY_VARIABLE] = str(priority)
    return environment


#: Longest wait for the recorder to come up before the nodes start [s] (wall time).
RECORDER_START_TIMEOUT = 30.0


class Graph:
    """
    The node processes of one run; their output goes to files in ``log_dir``.

    :attr:`plant`: the name of the process the plant runs in (``plant``, or
    :data:`COMPOSED` when the commands have it): its end ends the run.

    """

    def __init__(self, commands, environment, log_dir):
        self.commands, self.environment = commands, environment
        self.log_dir = Path(log_dir)
        self.processes = {}
        self.plant = COMPOSED if COMPOSED in commands else 'plant'

    def start(self):
        """
        Start every process, the recorder first and the controller last.

        The nodes start once the recorder is up (its first line, ``recording ... to BAG``,
        at most :data:`RECORDER_START_TIMEOUT`), and the plant runs with
        ``wait_for_recorder``: a lockstep plant waits for the recorder's first
        ``recorder/progress`` before the first step, so the bag misses nothing of the start
        however long discovery takes (a make demo run saw the recorder match the plant's
        topics 1.4 s after the plant had started).

        """
        order = [name for name in contract.START_ORDER if name in self.commands] + \
            [name for name in self.commands if name not in contract.START_ORDER]
        for name in order:
            self.processes[name] = NodeProcess(
                self.commands[name], self.environment, self.log_dir / f'{name}.log',
                new_session=True).start()
            if name == 'recorder':
                deadline = time.monotonic() + RECORDER_START_TIMEOUT
                while time.monotonic() < deadline and ' to ' not in self.output(name) and \
                        self.processes[name].poll() is None:
                    time.sleep(POLL_PERIOD)

    def output(self, name):
        """Return what a node printed."""
        return (self.log_dir / f'{name}.log').read_text(errors='replace')

    def wait(self, timeout=None, progress=None):
        """
        Wait until the plant ends, a node dies or ``timeout`` [s] of wall time passes.

        ``progress(text)`` is called with the plant's newest progress line every
        :data:`~active_suspension.contract.PROGRESS_PERIOD` (or what the plant waits for
        before it runs).

        Returns
        -------
        (str, int) or None
            The failing node and its exit code (``('timeout', EXIT_TIMEOUT)`` after the
            timeout; ``(node, 'stop')`` for a node that logged one of :data:`STOP_LOGS`),
            or None when the plant ended the scenario.

        """
        deadline = None if not timeout else time.monotonic() + timeout
        said = time.monotonic()
        while True:
            for name, process in self.processes.items():
                code = process.poll()
                if code is None:
                    continue
                if name == self.plant and code == 0:
                    return None
                return name, code
            if self.stop_line() is not None:
                # a moment for the node to name the publisher (discovery may tell its
                # node's name a little after it matched: the node logs it again then)
                named = time.monotonic() + STOP_NAMING_WAIT
                while UNKNOWN_NAME in self.stop_line()[1] and time.monotonic() < named:
                    time.sleep(POLL_PERIOD)
                return self.stop_line()[0], 'stop'
            if deadline is not None and time.monotonic() > deadline:
                return 'timeout', EXIT_TIMEOUT
            if progress is not None and time.monotonic() - said >= PROGRESS_PERIOD:
                said = time.monotonic()
                progress(self.progress_line())
            time.sleep(POLL_PERIOD)

    def stop_line(self):
        """Return ``(node, text)`` of a node that logged a STOP_LOGS line (its last), or None."""
        for name in self.processes:
            try:
                text = self.output(name)
            except OSError:
                continue
            lines = [line for line in text.splitlines()
                     if any(marker in line for marker in STOP_LOGS)]
            if lines:
                return name, lines[-1].split(']: ', 1)[-1].strip()
        return None

    def last_line(self, name, marker):
        """Return the text after ``marker`` in the last line of ``name`` that has it, or None."""
        try:
            lines = self.output(name).splitlines()
        except OSError:
            return None
        for line in reversed(lines):
            if marker in line:
                return line.split(marker, 1)[1].strip()
        return None

    def progress_line(self):
        """Return the plant's newest progress line, or what it says it waits for."""
        text = self.last_line(self.plant, PROGRESS_LOG)
        if text is not None:
            return text
        last = self.plant_last_message()
        return f'starting: {last}' if last else 'starting the nodes'

    def states(self):
        """Return each running process's state letter from /proc (``'T'``: stopped)."""
        states = {}
        for name, process in self.processes.items():
            if process.poll() is not None:
                continue
            try:
                stat = Path(f'/proc/{process.pid}/stat').read_text()
            except OSError:
                continue
            states[name] = stat.rsplit(')', 1)[1].split()[0]
        return states

    def stall_report(self, timeout):
        """Return the one-line diagnosis of a run that did not end within ``timeout``."""
        states = self.states()
        stopped = [name for name, state in states.items() if state in 'Tt']
        dead = [name for name, process in self.processes.items()
                if process.poll() is not None]
        parts = [f'timeout: the scenario did not end within {timeout:g} s (wall time)']
        if self.plant in stopped:
            parts.append(f'the plant itself (pid {self.processes[self.plant].pid}) is stopped '
                         '(SIGSTOP)')
        for name in (n for n in WAITS_FOR if n in stopped or n in dead):
            how = 'is stopped (SIGSTOP)' if name in stopped else 'is gone'
            parts.append(f'the plant waits for {WAITS_FOR[name]}: {name} (pid '
                         f'{self.processes[name].pid}) {how}')
        if len(parts) == 1:
            parts.append('no node is stopped or dead (a node that hangs, or a transport '
                         'that loses messages)')
        last = self.plant_last_message()
        if last:
            parts.append(f"the plant's last message: {last}")
        return '; '.join(parts)

    def plant_last_message(self):
        """Return the plant's last log message (level and text), or None."""
        try:
            lines = self.output(self.plant).splitlines()
        except OSError:
            return None
        for line in reversed(lines):
            if line.startswith('[') and ']: ' in line:
                level = line[1:line.index(']')]
                return f'{level} {line.split("]: ", 1)[1].strip()}'
        return None

    def stop(self):
        """Stop every process still running (SIGINT; SIGKILL after STOP_TIMEOUT)."""
        stop_all(self.processes.values(), STOP_TIMEOUT)
        return {name: process.returncode for name, process in self.processes.items()}


def _peaks(plant_output):
    for line in reversed(plant_output.splitlines()):
        if PEAK_LOG in line:
            pairs = line.split(PEAK_LOG, 1)[1].split(',')
            return {name: float(value) for name, value in (p.split() for p in pairs)}
    return {}


def bag_note(record, verdict=None):
    """
    Return what is known of the bag ``record`` after a run: closed (its messages) or cut.

    ``verdict`` (``'ok'`` or the reason the run failed) goes into its ``metadata.yaml``
    (:func:`~active_suspension.report.repair.mark_run`), so that the bag says it too.

    """
    state = bag_state(record)
    if state.cut or state.metadata is None:
        return (f'bag {record} cut ({state.reason or "no metadata.yaml"}): '
                f'`suspension reindex {record}` rebuilds it')
    if verdict is not None:
        mark_run(record, verdict)
    return f'bag closed: {int(state.metadata.get("message_count") or 0)} messages in {record}'


def failure_reason(graph, failure):
    """
    Return the one-line reason of a failed run (``failure``: what Graph.wait returned).

    A timeout's reason is the stall report, taken while the processes still run.

    """
    name, code = failure
    if name == 'Ctrl-C':
        return 'stopped by Ctrl-C'
    if code == 'stop':
        return f'{name}: {graph.stop_line()[1]}'
    if name == graph.plant and code == EXIT_UNTRUSTED:
        reasons = graph.last_line(graph.plant, UNTRUSTED_LOG)
        return f'the plant ran, but {UNTRUSTED_LOG} {reasons or "(see its output)"}'
    how = f'exit code {code}'
    if code is not None and code < 0:
        how += f', killed by {signal.Signals(-code).name}'
    return f'{name} failed ({how})'


def run_graph(file, lockstep, mode, args, log_dir):
    """
    Run the graph once; return (exit code, summary).

    The summary (peaks, exit codes, wall time, the bag) is written also for a run that
    failed, with ``failure``: the reason in one line. The exit code is 0, or
    :data:`EXIT_FAILED` for a run that failed or cannot be trusted (the reason printed),
    or :data:`EXIT_INTERRUPTED` after Ctrl-C.

    """
    record = args.record
    if record and args.mode == 'both':
        record = f'{record}_{mode}'
    graph = Graph(node_commands(file, lockstep, mode, args.duration, record,
                                getattr(args, 'composed', False)),
                  graph_environment(args.domain_id, getattr(args, 'realtime_priority', None)),
                  log_dir)
    timeout = args.timeout
    started = time.monotonic()
    label = mode or 'scenario'
    print(f'{label}: starting {", ".join(graph.commands)} on ROS_DOMAIN_ID '
          f'{graph.environment["ROS_DOMAIN_ID"]} (output in {log_dir})', flush=True)

    def progress(text):
        print(f'{label}: {time.monotonic() - started:.0f} s: {text}', flush=True)

    failure = stall = None
    try:
        graph.start()
        failure = graph.wait(timeout, progress)
        if failure is not None and failure[0] == 'timeout':
            stall = graph.stall_report(timeout)     # before the processes are stopped
    except KeyboardInterrupt:
        failure = ('Ctrl-C', EXIT_INTERRUPTED)
    finally:
        try:
            codes = graph.stop()
        except KeyboardInterrupt:     # a second Ctrl-C: stop harder, say so
            codes = graph.stop()
    elapsed = time.monotonic() - started
    summary = {'mode': mode, 'exit_codes': codes, 'wall_time': elapsed,
               'peak_abs_displacement': _peaks(graph.output(graph.plant)), 'log_dir': str(log_dir)}
    if record:
        summary['bag'] = record
    if failure is not None:
        reason = stall or failure_reason(graph, failure)
        summary['failure'] = reason
        if failure[0] == 'timeout':
            summary['timeout'] = reason
        if failure[0] == 'Ctrl-C':
            print('suspension bringup: stopped by Ctrl-C'
                  + (f'; {bag_note(record, reason)}' if record else ''), file=sys.stderr)
            return EXIT_INTERRUPTED, summary
        print(f'suspension bringup: {reason}; every process stopped; no result'
              + (f'; {bag_note(record, reason)}' if record else ''), file=sys.stderr)
        name = failure[0]
        if name in graph.processes and failure[1] != 'stop' and \
                not (name == graph.plant and failure[1] == EXIT_UNTRUSTED):
            print(f'--- output of {name} ---\n{graph.output(name)}', file=sys.stderr)
        return EXIT_FAILED, summary
    failed = {name: code for name, code in codes.items()
              if name != graph.plant and code not in (0, -signal.SIGINT)}
    for name, code in failed.items():
        print(f'suspension bringup: {name} did not stop cleanly (exit code {code})\n'
              f'--- output of {name} ---\n{graph.output(name)}', file=sys.stderr)
    if failed:
        summary['failure'] = ', '.join(f'{name} did not stop cleanly (exit code {code})'
                                       for name, code in failed.items())
    peaks = summary['peak_abs_displacement']
    print(f'{label}: finished in {elapsed:.1f} s; peak |z| ' + ', '.join(
        f'{name} {value * 1e3:.3f} mm' for name, value in peaks.items())
        + (f'; {bag_note(record, summary.get("failure", "ok"))}' if record else ''),
        flush=True)
    return (EXIT_FAILED if failed else 0), summary


def check_scenario(scenario):
    """
    Check every section of the scenario with its node's table; return the plant's values.

    Raises
    ------
    ScenarioError
        Naming the file, the node's key and the problem.

    """
    checked = {name: scenario.params(table) for name, table in PARAMETER_TABLES.items()}
    return checked['plant']


def default_timeout(duration):
    """Return the default ``--timeout`` [s] for a run of ``duration`` simulated seconds."""
    return TIMEOUT_BASE + TIMEOUT_PER_SECOND * duration


def write_summary(path, summaries, modes):
    """Write the ``--summary`` JSON: the one run's, or both runs' and their ratios."""
    if not path:
        return
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps(
        summaries if len(modes) > 1 else summaries.get(modes[0] or 'scenario', {}),
        indent=2) + '\n')


def other_graph(environment):
    """
    Return the package's nodes already running on the domain of ``environment`` (names).

    Asked of the domain by :mod:`active_suspension.nodes.domain_probe`, a process of its
    own (bringup itself imports no rclpy); an empty list when the probe cannot run.

    """
    try:
        result = subprocess.run(
            [sys.executable, '-m', 'active_suspension.nodes.domain_probe'],
            env=environment, capture_output=True, text=True, timeout=30.0)
    except (OSError, subprocess.TimeoutExpired):
        return []
    return [line.strip() for line in result.stdout.splitlines() if line.strip()]


def check_road(scenario):
    """Build the scenario's road as road_profile will (a CSV or OpenCRG file is read)."""
    road = scenario.params(ROAD_PROFILE_PARAMS)
    try:
        profile_from_params(road)
    except (OSError, ValueError) as error:
        raise ScenarioError(f'{scenario.path}: road_profile: {error}') from None


def run(args):
    """Run ``suspension bringup``; return the exit code."""
    scenario = load_scenario(args.file)
    # a run with no --mode starts all four nodes (the file says ON or OFF): active's needs
    scenario.require(sections_needed(['passive'] if args.mode == 'passive' else ['active']),
                     allow_defaults=args.defaults)
    plant = check_scenario(scenario)
    check_road(scenario)
    lockstep = plant['clock_mode'] == 'lockstep'
    if args.duration is not None:
        try:
            plant['duration'] = PLANT_PARAMS['duration'].check(args.duration)
        except ParameterError as error:
            raise ParameterError(f'--duration: {error}') from None
    if args.timeout is None:
        args.timeout = default_timeout(plant['duration'])
    elif not math.isfinite(args.timeout) or args.timeout < 0:
        print(f'suspension bringup: error: --timeout: {args.timeout:g} is not a number of '
              'seconds >= 0', file=sys.stderr)
        return 2
    if args.realtime_priority is not None and not 1 <= args.realtime_priority <= 99:
        print(f'suspension bringup: error: --realtime-priority: {args.realtime_priority} '
              'is not a SCHED_FIFO priority (1-99)', file=sys.stderr)
        return 2
    if (args.domain_id is not None or os.environ.get('ROS_DOMAIN_ID')) and \
            not args.shared_domain:
        environment = graph_environment(args.domain_id)
        running = other_graph(environment)
        if running:
            print(f'suspension bringup: ROS_DOMAIN_ID {environment["ROS_DOMAIN_ID"]} has a '
                  f'graph of the package running ({", ".join(running)}): a second one '
                  'would take its inputs; not starting (another --domain-id, unset '
                  'ROS_DOMAIN_ID for a private one, or --shared-domain)', file=sys.stderr)
            return EXIT_FAILED
    file = Path(args.file).resolve()
    modes = ['passive', 'active'] if args.mode == 'both' else [args.mode]
    base = Path(args.log_dir) if args.log_dir else Path(tempfile.mkdtemp(prefix='bringup_'))
    summaries = {}
    for mode in modes:
        log_dir = base / mode if len(modes) > 1 else base
        log_dir.mkdir(parents=True, exist_ok=True)
        code, summaries[mode or 'scenario'] = run_graph(file, lockstep, mode, args, log_dir)
        if code:
            write_summary(args.summary, summaries, modes)
            return code
    if len(modes) > 1:
        passive, active = summaries['passive'], summaries['active']
        ratios = {name: passive['peak_abs_displacement'][name] / value if value else None
                  for name, value in active['peak_abs_displacement'].items()}
        summaries['passive_over_active_peak'] = ratios
        print('node graph: active peak |z| smaller by: ' + ', '.join(
            f'{name} {ratio:.1f}x' for name, ratio in ratios.items() if ratio is not None))
    write_summary(args.summary, summaries, modes)
    return 0
