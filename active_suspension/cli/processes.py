# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Node processes started as ``ros2 run`` starts them and stopped as Ctrl-C stops them.

The one implementation behind ``suspension bringup`` and the tests' process fixtures: find
an executable where ``ros2 run`` finds it, build its ``--ros-args`` command line, give it
an environment on a ROS domain with discovery on this machine, start it with its output in a
file, and stop it with SIGINT (and SIGCONT, so a paused node takes it), then SIGKILL once its
grace is over.

Plain Python: it never imports rclpy.

"""

import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import time

from active_suspension.contract import PACKAGE

#: Default wall time a node gets to stop after SIGINT before SIGKILL [s].
STOP_GRACE = 10.0
#: Linux prctl option: the signal a process gets when its parent dies.
_PR_SET_PDEATHSIG = 1


def find_executable(name, package=PACKAGE):
    """
    Return the executable ``ros2 run package name`` would run, or None.

    ``<prefix>/lib/<package>/<name>`` for the prefix the ament index gives (the package
    installed by colcon), else the console script next to this Python (a venv), else PATH.

    """
    for prefix in filter(None, os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep)):
        marker = Path(prefix, 'share', 'ament_index', 'resource_index', 'packages', package)
        candidate = Path(prefix, 'lib', package, name)
        if marker.exists() and os.access(candidate, os.X_OK):
            return str(candidate)
    candidate = Path(sys.prefix, 'bin', name)
    if os.access(candidate, os.X_OK):
        return str(candidate)
    return shutil.which(name)


def require_executable(name, package=PACKAGE):
    """
    Return :func:`find_executable`'s answer.

    Raises
    ------
    FileNotFoundError
        When the executable is nowhere.

    """
    found = find_executable(name, package)
    if found is None:
        raise FileNotFoundError(f'executable {name!r} of {package} not found (ament index, '
                                f'{Path(sys.prefix, "bin")}, PATH)')
    return found


def parameter_argument(name, value):
    """Return the ``name:=value`` text of a ``-p`` argument (YAML value, strings quoted)."""
    if isinstance(value, bool):
        text = 'true' if value else 'false'
    elif isinstance(value, str):
        text = "'" + value.replace("'", "''") + "'"
    elif isinstance(value, (list, tuple)):
        text = '[' + ', '.join(repr(float(v)) for v in value) + ']'
    else:
        text = repr(value)
    return f'{name}:={text}'


def ros_command(executable, params_file=None, parameters=None, remappings=None):
    """
    Return ``executable --ros-args [--params-file F] [-p k:=v ...] [-r from:=to ...]``.

    ``parameters`` (given after the file, so they win) and ``remappings`` are mappings.

    """
    command = [str(executable), '--ros-args']
    if params_file is not None:
        command += ['--params-file', str(params_file)]
    for name, value in (parameters or {}).items():
        command += ['-p', parameter_argument(name, value)]
    for source, target in (remappings or {}).items():
        command += ['-r', f'{source}:={target}']
    return command


def node_environment(domain_id, base=None, log_dir=None):
    """
    Return a copy of ``base`` (default ``os.environ``) for a node process on ``domain_id``.

    Discovery on this machine only (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, no static
    peers), unbuffered output, and ``ROS_LOG_DIR`` when ``log_dir`` is given.

    """
    environment = dict(os.environ if base is None else base)
    environment.update({'ROS_DOMAIN_ID': str(domain_id),
                        'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
                        'PYTHONUNBUFFERED': '1', 'RCUTILS_LOGGING_BUFFERED_STREAM': '0'})
    environment.pop('ROS_STATIC_PEERS', None)
    if log_dir is not None:
        environment['ROS_LOG_DIR'] = str(log_dir)
    return environment


def die_with_parent(sig=signal.SIGTERM):
    """
    Ask the kernel to send ``sig`` to this process when its parent dies (Linux).

    For ``subprocess.Popen(preexec_fn=...)``: a node started by ``suspension bringup`` (or a
    test) that is killed with SIGKILL, so it cannot stop its nodes, still stops them; its
    own session keeps Ctrl-C in the terminal for bringup alone. Does nothing elsewhere.

    """
    try:
        import ctypes
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(sig), 0, 0, 0)
    except (OSError, AttributeError):
        pass


class NodeProcess:
    """
    One node process; its stdout and stderr go to a file.

    Parameters
    ----------
    command : list of str
        The executable and its arguments (see :func:`ros_command`).
    environment : dict
        Its environment (see :func:`node_environment`).
    output_path : path
        File receiving its output.
    new_session : bool
        Start it in a session of its own (Ctrl-C in a terminal then reaches only the
        parent, which stops it).

    """

    def __init__(self, command, environment, output_path, new_session=False):
        self.command = list(command)
        self.environment = environment
        self.output_path = Path(output_path)
        self.new_session = new_session
        self.process = None

    def start(self):
        """Start the process; return self."""
        with open(self.output_path, 'wb') as output:
            self.process = subprocess.Popen(
                self.command, env=self.environment, stdout=output, stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL, start_new_session=self.new_session,
                preexec_fn=die_with_parent)
        return self

    @property
    def pid(self):
        """Return the process id (None before :meth:`start`)."""
        return None if self.process is None else self.process.pid

    @property
    def returncode(self):
        """Return the exit code once the process ended, else None."""
        return None if self.process is None else self.process.poll()

    def poll(self):
        """Return the exit code if the process ended, else None."""
        return self.returncode

    @property
    def running(self):
        """Return True while the process runs."""
        return self.process is not None and self.process.poll() is None

    @property
    def output(self):
        """Return everything the process printed so far."""
        try:
            return self.output_path.read_text(errors='replace')
        except FileNotFoundError:
            return ''

    def wait(self, timeout=None):
        """Wait for the process to exit; return its exit code (raise on timeout)."""
        return self.process.wait(timeout=timeout)

    def interrupt(self):
        """Send SIGINT, as Ctrl-C does, and SIGCONT, so that a paused node takes it now."""
        if self.running:
            self.process.send_signal(signal.SIGINT)
            self.process.send_signal(signal.SIGCONT)

    def stop(self, grace=STOP_GRACE):
        """Stop the process (SIGINT, then SIGKILL after ``grace`` [s]); return its exit code."""
        stop_all([self], grace)
        return self.returncode


def stop_all(processes, grace=STOP_GRACE):
    """
    Stop every process still running: SIGINT to all, then SIGKILL to those left after ``grace``.

    The processes are interrupted in the given order and share one deadline, so stopping
    many takes at most ``grace`` [s] (plus the kills).

    """
    running = [p for p in processes if p.running]
    for process in running:
        process.interrupt()
    deadline = time.monotonic() + grace
    for process in running:
        try:
            process.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            process.process.kill()
            process.wait()
