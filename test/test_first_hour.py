# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The first hour of a new user: help everywhere, progress while it runs, clean stops.

* every node executable's ``--help`` prints its usage and exits 0 without starting ROS
  (before: it started a node and waited for ever);
* ``suspension --help`` and every command's help are plain text (no reST markup), and every
  option of every command says what it does;
* ``suspension sweep`` under a terminal prints each row as its point completes, never
  silent for more than 10 s (before: nothing, then every row at once at the end);
* a node stopped by SIGTERM while it waits for a peer ends with one line saying so.

"""

import argparse
import os
import signal
import subprocess
import sys

from active_suspension.cli.main import build_parser
from active_suspension.contract import GRAPH, NODES
import pytest
from ros_process import find_executable, lines_over_time, private_domain_id

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PAPER = os.path.join(ROOT, 'config', 'paper_bump.yaml')
HELP_TIMEOUT = 60.0     # [s]: an import on a loaded machine; a node that starts never ends
LONGEST_SILENCE = 10.0  # [s] between two lines of output
REST = ('``', ':mod:', ':func:', ':class:', ':data:', ':meth:')


@pytest.mark.parametrize('spec, flag', [(spec, '--help') for spec in NODES.values()] +
                         [(GRAPH[0], '-h')],
                         ids=lambda value: getattr(value, 'executable', value))
def test_every_node_executable_prints_its_usage_and_exits(spec, flag):
    result = subprocess.run([find_executable(spec.executable), flag], capture_output=True,
                            text=True, timeout=HELP_TIMEOUT)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith(f'usage: {spec.executable} '), result.stdout
    assert f'ros2 run active_suspension {spec.executable} --ros-args --params-file' \
        in result.stdout
    for param in spec.parameters:
        assert f'\n  {param.name} (' in result.stdout, param.name
    assert '[INFO]' not in result.stderr + result.stdout     # no node started


def _parsers(parser, path=('suspension',)):
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _parsers(sub, path + (name,))


def test_the_help_of_every_command_is_plain_text():
    parsers = list(_parsers(build_parser()))
    assert len(parsers) > 8
    for path, parser in parsers:
        text = parser.format_help()
        assert not [mark for mark in REST if mark in text], (' '.join(path), text)
    assert build_parser().format_help().split('\n\n')[1].startswith('The suspension command')


def test_every_option_of_every_command_has_help():
    for path, parser in _parsers(build_parser()):
        for action in parser._actions:
            if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
                continue
            assert action.help, f'{" ".join(path)} {action.option_strings or action.dest}'


def test_sweep_prints_each_row_as_its_point_completes(tmp_path):
    command = [find_executable('suspension'), 'sweep', PAPER, '--max', '0.004',
               '--workers', '0', '--batch-size', '1', '--out', str(tmp_path / 'sweep')]
    lines, code = lines_over_time(command, timeout=300.0, cwd=ROOT)
    assert code == 0, lines
    texts = [text for _, text, _ in lines]
    rows = [k for k, text in enumerate(texts) if text.startswith('0.00')]
    assert len(rows) == 4, texts
    done = next(k for k, text in enumerate(texts) if text.startswith('study: computed'))
    assert rows[0] < done, texts            # printed while the study ran, not after it
    assert lines[rows[0]][2], 'the first row came only when the sweep had ended'
    gaps = [b[0] - a[0] for a, b in zip(lines, lines[1:])]
    assert max(gaps) <= LONGEST_SILENCE, list(zip(gaps, texts[1:]))


def test_a_node_stopped_while_waiting_for_a_peer_says_so_in_one_line():
    # the estimator waits for the plant's parameters; no plant in this domain
    environment = dict(os.environ, ROS_DOMAIN_ID=str(private_domain_id()))
    process = subprocess.Popen(
        [find_executable('estimator'), '--ros-args', '-r', '__ns:=/first_hour'],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=environment)
    try:
        waited = ''
        while 'waiting for' not in waited:      # logged every 5 s while it waits
            line = process.stdout.readline()
            assert line, waited
            waited += line
        process.send_signal(signal.SIGTERM)
        rest, _ = process.communicate(timeout=30.0)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == 0, rest
    assert 'Traceback' not in rest and 'Error' not in rest, rest
    stopped = [line for line in rest.splitlines() if 'stopped while waiting for' in line]
    assert len(stopped) == 1, rest
    assert 'suspension_plant/get_parameters' in stopped[0] and 'SIGTERM' in stopped[0]


def test_the_python_that_runs_the_tests_runs_the_commands():
    # find_executable gives the commands of this environment (not another installation)
    assert os.path.dirname(find_executable('suspension')) == os.path.join(sys.prefix, 'bin')
