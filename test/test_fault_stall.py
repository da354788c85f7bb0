# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Lockstep stalls at the command line: ``suspension bringup --timeout``.

A lockstep graph runs only as fast as its slowest node. A node paused mid-run (SIGSTOP)
stalls the plant: bringup stops every process after ``--timeout`` and ends with exit code 3
and one line naming the input the plant waits for and the node behind it. A node killed
mid-run ends the run at once, with its exit code and the signal.

The paused run waits for bringup's timeout with its graph stopped: it runs beside the
killed runs (a thread started by a module fixture with the first of them, its result
checked by the module's last test), so that wait overlaps their graphs' runs.

"""

import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import threading
import time

from active_suspension.cli import bringup as bringup_cli
import pytest
from ros_process import (
    child_pid, ON_PRIVATE_DOMAIN, private_domain_id, processes_on_domain, wait_for)

pytestmark = pytest.mark.slow

PAPER = Path(__file__).resolve().parents[1] / 'config' / 'paper_bump.yaml'
SUSPENSION = str(Path(sys.prefix) / 'bin' / 'suspension')
# [s] bringup's --timeout in the paused test, reached on its success path: past the graph's
# start-up (its timeout runs from the nodes' start; connected 4.5 s later on a quiet
# machine, about twice that beside another graph: the paused run starts beside the killed
# controller's)
TIMEOUT = 20.0
# [s] for bringup's own start and stopping the processes, on a loaded machine
MARGIN = 30.0


def start_bringup(tmp_path, domain_id, *extra):
    return subprocess.Popen(
        [SUSPENSION, 'bringup', str(PAPER), '--duration', '600', '--domain-id', str(domain_id),
         ON_PRIVATE_DOMAIN, '--log-dir', str(tmp_path / 'logs'), *map(str, extra)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL)


def wait_connected(tmp_path, process):
    plant_log = tmp_path / 'logs' / 'plant.log'
    assert wait_for(lambda: process.poll() is not None or (
        plant_log.exists() and 'graph connected' in plant_log.read_text()), 60.0,
        interval=0.1), 'the graph did not connect'
    assert process.poll() is None, process.communicate()
    time.sleep(1.0)   # mid-run


def finish(process, timeout):
    try:
        return process.communicate(timeout=timeout)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()


class PausedRun:
    """
    A bringup whose road_profile is paused mid-run (SIGSTOP), run in a thread.

    :meth:`result` waits for it and returns ``(stdout, stderr, seconds from the start to
    the end, seconds from the SIGSTOP to the end, the paused pid)``, or raises what the
    thread raised (a graph that did not connect, no road_profile found).

    """

    def __init__(self, tmp_path):
        self.tmp_path = tmp_path
        self.domain_id = 100 + private_domain_id()
        self.started = time.monotonic()
        self.process = start_bringup(tmp_path, self.domain_id, '--timeout', TIMEOUT)
        self._outcome = None
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self):
        try:
            wait_connected(self.tmp_path, self.process)
            paused = child_pid(self.process.pid, 'road_profile')
            assert paused is not None, 'no road_profile child of bringup'
            signal_sent = time.monotonic()
            os.kill(paused, signal.SIGSTOP)
            stdout, stderr = finish(self.process, TIMEOUT + MARGIN)
            ended = time.monotonic()
            self._outcome = (stdout, stderr, ended - self.started, ended - signal_sent, paused)
        except BaseException as error:      # an assertion: raised again by result()
            self._outcome = error

    def result(self):
        self._thread.join(60.0 + TIMEOUT + MARGIN)
        assert not self._thread.is_alive(), 'the paused run did not end'
        if isinstance(self._outcome, BaseException):
            raise self._outcome
        return self._outcome

    def stop(self):
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()
        self._thread.join(10.0)


@pytest.fixture(scope='module')
def paused_run(tmp_path_factory):
    """
    Start the paused run; kill it if it still runs at the module's end.

    The tests before the paused one ask for it too, unused: it starts with the first of them.

    """
    run = PausedRun(tmp_path_factory.mktemp('paused'))
    yield run
    run.stop()


def test_default_timeout_grows_with_the_scenario():
    assert bringup_cli.default_timeout(10.0) == 260.0
    assert bringup_cli.default_timeout(0.2) == pytest.approx(64.0)


def test_a_killed_controller_ends_bringup_at_once_with_the_signal(tmp_path, paused_run):
    domain_id = 100 + private_domain_id()
    process = start_bringup(tmp_path, domain_id, '--timeout', 120, '--summary',
                            tmp_path / 'summary.json')
    try:
        wait_connected(tmp_path, process)
        controller = child_pid(process.pid, 'controller')
        assert controller is not None
        killed = time.monotonic()
        os.kill(controller, signal.SIGKILL)
        stdout, stderr = finish(process, 30.0)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    print(f'\nbringup ended {time.monotonic() - killed:.1f} s after SIGKILL: {stderr[:200]}')
    # the failure by name (exit 3), not the signal's number as an exit status (247)
    assert process.returncode == bringup_cli.EXIT_FAILED == 3, stdout + stderr
    assert 'controller failed (exit code -9, killed by SIGKILL)' in stderr
    summary = json.loads((tmp_path / 'summary.json').read_text())
    assert summary['failure'] == 'controller failed (exit code -9, killed by SIGKILL)'
    assert 'Traceback' not in stderr
    assert processes_on_domain(domain_id) == []


def test_a_killed_recorder_ends_bringup_with_its_summary_and_a_bag_that_reindexes(
        tmp_path, paused_run):
    domain_id = 100 + private_domain_id()
    bag = tmp_path / 'bag'
    process = start_bringup(tmp_path, domain_id, '--record', bag, '--summary',
                            tmp_path / 'summary.json')
    try:
        wait_connected(tmp_path, process)
        time.sleep(1.0)         # a part of the run in the bag (2 s of it with the one above)
        recorder = child_pid(process.pid, 'recorder')
        assert recorder is not None
        os.kill(recorder, signal.SIGKILL)
        stdout, stderr = finish(process, 60.0)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == 3, stdout + stderr
    assert 'recorder failed (exit code -9, killed by SIGKILL)' in stderr, stderr
    assert f'`suspension reindex {bag}` rebuilds it' in stderr, stderr
    summary = json.loads((tmp_path / 'summary.json').read_text())
    assert summary['failure'] == 'recorder failed (exit code -9, killed by SIGKILL)'
    assert summary['bag'] == str(bag)
    assert processes_on_domain(domain_id) == []
    # the repair, then an independent reader and the report
    reindex = subprocess.run([SUSPENSION, 'reindex', str(bag)], capture_output=True,
                             text=True, timeout=120.0)
    assert reindex.returncode == 0, reindex.stdout + reindex.stderr
    from rosbags.highlevel import AnyReader
    with AnyReader([bag]) as reader:
        topics = {connection.topic for connection in reader.connections}
        assert {'/suspension/state', '/road/profile', '/actuator/command'} <= topics, topics
        assert sum(1 for _ in reader.messages()) > 100
    report = subprocess.run([SUSPENSION, 'report', str(bag), '--out', str(tmp_path / 'r')],
                            capture_output=True, text=True, timeout=300.0)
    assert report.returncode == 0, report.stdout + report.stderr
    assert 'cut' in (tmp_path / 'r' / 'report.md').read_text()


def test_a_paused_road_profile_stalls_the_plant_and_bringup_names_it(paused_run):
    # the module's last test: the run started with its first one (paused_run)
    stdout, stderr, elapsed, after_stop, paused = paused_run.result()
    code = paused_run.process.returncode
    print(f'\nbringup ended {elapsed:.1f} s after its start ({after_stop:.1f} s after SIGSTOP),'
          f' exit code {code}:\n{stderr}')
    assert code == bringup_cli.EXIT_TIMEOUT, stdout + stderr
    assert TIMEOUT <= elapsed < TIMEOUT + MARGIN
    assert 'Traceback' not in stderr
    line = [text for text in stderr.splitlines() if 'timeout' in text]
    assert len(line) == 1, stderr
    assert f'did not end within {TIMEOUT:g} s' in line[0]
    assert 'the plant waits for road/profile' in line[0]
    assert f'road_profile (pid {paused}) is stopped (SIGSTOP)' in line[0]
    assert 'every process stopped' in line[0]
    assert processes_on_domain(paused_run.domain_id) == []
