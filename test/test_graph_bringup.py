# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
``suspension bringup``: the four nodes as processes, to the scenario's end, and stopped.

Checked: the run's peaks equal the offline simulator's, every process is gone afterwards
(found by the private ROS_DOMAIN_ID in its environment), a node that fails at start-up
makes bringup fail with that node's output, and Ctrl-C stops everything.

"""

import json
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import time
from types import SimpleNamespace

from active_suspension.cli.bringup import node_commands, PEAK_LOG
from active_suspension.contract import PROGRESS_PERIOD
from active_suspension.nodes import plant as plant_node
from active_suspension.sim.offline import simulate
import numpy as np
import pytest
from ros_process import (
    lines_over_time, ON_PRIVATE_DOMAIN, private_domain_id, processes_on_domain, scenario_copy,
    sigint_as_in_a_terminal, wait_for)

pytestmark = pytest.mark.slow

PAPER = Path(__file__).resolve().parents[1] / 'config' / 'paper_bump.yaml'
SUSPENSION = str(Path(sys.prefix) / 'bin' / 'suspension')
RUN_TIMEOUT = 120.0  # [s]


def bringup(*arguments, timeout=RUN_TIMEOUT):
    return subprocess.run([SUSPENSION, 'bringup', *map(str, arguments)], capture_output=True,
                          text=True, timeout=timeout, stdin=subprocess.DEVNULL)


def test_the_bringup_parser_names_the_plant_log():
    assert PEAK_LOG == plant_node.PEAK_LOG


def test_commands_are_ros2_run_commands(tmp_path):
    commands = node_commands(PAPER, lockstep=True, mode='passive', duration=2.0)
    assert list(commands) == ['road_profile', 'estimator', 'plant', 'controller']
    for name, command in commands.items():
        assert Path(command[0]).name == name and os.access(command[0], os.X_OK)
        assert command[1:4] == ['--ros-args', '--params-file', str(PAPER)]
    assert commands['plant'][4:] == ['-p', 'duration:=2.0']
    assert commands['controller'][4:] == ['-p', 'use_sim_time:=true', '-p', 'active:=false']


@pytest.fixture(scope='module')
def both_modes(tmp_path_factory):
    """
    Run ``bringup --mode both`` (1 s each) once, under a pseudo-terminal as a person runs it.

    Returns its directory, lines (see :func:`lines_over_time`), exit code, and the processes
    left on its domain right after it ended; the two tests below read the one run.

    """
    directory = tmp_path_factory.mktemp('both_modes')
    scenario = scenario_copy(PAPER, directory / 'paper.yaml')
    domain_id = 100 + private_domain_id()
    lines, code = lines_over_time(
        [SUSPENSION, 'bringup', str(scenario), '--mode', 'both', '--duration', '1.0',
         '--domain-id', str(domain_id), ON_PRIVATE_DOMAIN, '--log-dir', str(directory / 'logs'),
         '--summary', str(directory / 'summary.json')], RUN_TIMEOUT)
    return SimpleNamespace(directory=directory, lines=lines, code=code,
                           left=processes_on_domain(domain_id))


def test_bringup_runs_both_modes_to_the_end_and_stops_every_process(both_modes):
    directory, lines = both_modes.directory, both_modes.lines
    assert both_modes.code == 0, lines
    assert any('active peak |z| smaller by' in text for _, text, _ in lines), lines
    assert both_modes.left == []
    summary = json.loads((directory / 'summary.json').read_text())
    short = scenario_copy(PAPER, directory / 'paper_1s.yaml',
                          {'suspension_plant': {'duration': 1.0}})
    for mode in ('passive', 'active'):
        codes = summary[mode]['exit_codes']
        # the plant ends the run (0); bringup stops the others with SIGINT: 0, or -2 when a
        # node's teardown outlived its bound (run_node's TEARDOWN_TIMEOUT: Fast DDS can wait
        # for ever destroying a participant while the graph's others leave; the kernel then
        # ends it as Ctrl-C does; seen once under load 8), a stop bringup counts as clean.
        # A KeyboardInterrupt that escaped a node ends it with -2 as well, with a traceback.
        assert codes.pop('plant') == 0, summary[mode]
        assert set(codes.values()) <= {0, -signal.SIGINT}, summary[mode]
        for name, code in codes.items():
            log = (directory / 'logs' / mode / f'{name}.log').read_text()
            assert 'Traceback' not in log, (name, code, log)
        offline = simulate(short, mode).summary['peak_abs']
        peaks = summary[mode]['peak_abs_displacement']
        for point in ('front', 'center', 'rear'):
            np.testing.assert_allclose(peaks[point], offline[f'z_{point}'], rtol=1e-8)
    assert summary['passive_over_active_peak']['front'] > 10.0


def test_bringup_shows_progress_at_least_every_10_s(both_modes):
    # Under a pseudo-terminal, as a person runs it: a line at each start, one every few
    # seconds while a graph starts or runs (simulated time, real-time factor), one at each
    # end, then the comparison of the modes.
    lines = both_modes.lines
    assert both_modes.code == 0, lines
    times = [t for t, _, _ in lines]
    gaps = np.diff(times)
    print(f'\nbringup under a terminal: {len(lines)} lines over {times[-1] - times[0]:.1f} s, '
          f'longest gap {gaps.max():.1f} s')
    assert gaps.max() <= 10.0, lines
    if times[-1] - times[0] > PROGRESS_PERIOD + 2.0:    # (a machine fast enough may not)
        assert any('s simulated, real-time factor' in text or 'starting:' in text
                   for _, text, _ in lines[1:-1]), lines
    for mode in ('passive', 'active'):
        assert sum(text.startswith(f'{mode}: finished in') for _, text, _ in lines) == 1, lines
    assert 'active peak |z| smaller by' in lines[-1][1], lines


def test_a_node_that_fails_fails_bringup_with_its_output(tmp_path):
    scenario = scenario_copy(PAPER, tmp_path / 'bad.yaml',
                             {'bump_estimator': {'processing_delay': 0.0005}})
    domain_id = 100 + private_domain_id()
    result = bringup(scenario, '--domain-id', domain_id, ON_PRIVATE_DOMAIN,
                     '--log-dir', tmp_path / 'logs')
    assert result.returncode != 0
    # the estimator refuses its delay, and so does the controller, which reads it for the
    # loop delay: whichever of the two stops first is the one bringup names
    assert re.search(r'(estimator|controller) failed \(exit code 1\)', result.stderr), \
        result.stderr
    assert 'bump_estimator.processing_delay: 0.0005 s is not a whole number' in result.stderr
    assert processes_on_domain(domain_id) == []


def test_ctrl_c_stops_every_process(tmp_path):
    domain_id = 100 + private_domain_id()
    process = subprocess.Popen(
        [SUSPENSION, 'bringup', str(PAPER), '--duration', '600', '--domain-id', str(domain_id),
         ON_PRIVATE_DOMAIN, '--log-dir', str(tmp_path / 'logs'), '--record',
         str(tmp_path / 'bag'), '--summary', str(tmp_path / 'summary.json')],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL,
        preexec_fn=sigint_as_in_a_terminal)
    try:
        plant_log = tmp_path / 'logs' / 'plant.log'
        assert wait_for(lambda: plant_log.exists() and 'graph connected' in
                        plant_log.read_text(), 60.0, interval=0.1)
        time.sleep(1.0)
        process.send_signal(signal.SIGINT)
        stdout, stderr = process.communicate(timeout=40.0)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == 130, stdout + stderr
    # the last line says what happened: stopped, and the bag closed with its messages
    last = stderr.strip().splitlines()[-1]
    found = re.fullmatch(r'suspension bringup: stopped by Ctrl-C; bag closed: (\d+) messages '
                         r'in .*', last)
    assert found and int(found.group(1)) > 0, stderr
    assert 'failed' not in stderr, stderr
    assert json.loads((tmp_path / 'summary.json').read_text())['failure'] == 'stopped by Ctrl-C'
    assert processes_on_domain(domain_id) == []


def test_a_killed_bringup_takes_its_nodes_with_it(tmp_path):
    # SIGKILL gives bringup no chance to stop its nodes: the kernel does (PR_SET_PDEATHSIG),
    # so no orphaned graph keeps the cores busy.
    domain_id = 100 + private_domain_id()
    process = subprocess.Popen(
        [SUSPENSION, 'bringup', str(PAPER), '--duration', '600', '--domain-id', str(domain_id),
         ON_PRIVATE_DOMAIN, '--log-dir', str(tmp_path / 'logs')], stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL)
    try:
        plant_log = tmp_path / 'logs' / 'plant.log'
        assert wait_for(lambda: plant_log.exists() and 'graph connected' in
                        plant_log.read_text(), 60.0, interval=0.1)
        assert len(processes_on_domain(domain_id)) == 4
        process.kill()
        process.wait()
        assert wait_for(lambda: processes_on_domain(domain_id) == [], 15.0, interval=0.1), \
            processes_on_domain(domain_id)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
