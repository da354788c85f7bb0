# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Bad configuration: every way in, one clear line, a non-zero exit code, no traceback.

The matrix: the ``suspension`` commands (``simulate``, ``bringup``, ``netlist``, ``report``)
on missing files, directories, YAML syntax errors, wrong structure, unknown nodes and keys,
wrong types, values out of range, malformed netlists and corrupt bags; the five node
executables started with a parameters file or ``-p`` value they must refuse; and parameter
service calls (rcl_interfaces SetParameters) at run time: wrong type, out of range,
read-only, unknown name, not one of the choices.

"""

from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
import shutil
import subprocess
import sys

from active_suspension.cli.main import main
from active_suspension.nodes import common
import pytest
from rcl_interfaces.msg import Parameter as ParameterMessage
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
from ros_process import (find_executable, parameter_argument, private_domain_id,
                         ros_environment, wait_for, write_params_file)
import yaml

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / 'config' / 'paper_bump.yaml'
NETLIST = ROOT / 'config' / 'netlists' / 'paper_fig3a.yaml'
SUSPENSION = str(Path(sys.prefix) / 'bin' / 'suspension')
NODE_TIMEOUT = 30.0  # [s] a node that refuses its parameters exits at once


def run(*arguments, timeout=60.0):
    return subprocess.run([SUSPENSION, *map(str, arguments)], capture_output=True, text=True,
                          timeout=timeout, stdin=subprocess.DEVNULL)


def paper_without(tmp_path, node):
    """Write the paper scenario without ``node``'s section."""
    document = yaml.safe_load(PAPER.read_text())
    del document[node]
    path = tmp_path / 'scenario.yaml'
    path.write_text(yaml.safe_dump(document, sort_keys=False))
    return path


def paper_with(tmp_path, node, key, value):
    """Write the paper scenario with ``node``'s ``key`` (flat, dotted) set to ``value``."""
    document = yaml.safe_load(PAPER.read_text())
    level = document.setdefault(node, {'ros__parameters': {}})['ros__parameters']
    *parents, leaf = key.split('.')
    for parent in parents:
        level = level.setdefault(parent, {})
    level[leaf] = value
    path = tmp_path / 'scenario.yaml'
    path.write_text(yaml.safe_dump(document, sort_keys=False))
    return path


def text_file(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def corrupt_bag(tmp_path, how):
    """Make a bag directory broken in one way: metadata, storage file content or presence."""
    bag = tmp_path / 'bag'
    bag.mkdir()
    if how == 'metadata':
        (bag / 'metadata.yaml').write_text('just a string\n')
        return bag
    metadata = {'rosbag2_bagfile_information': {
        'version': 8, 'storage_identifier': 'mcap', 'relative_file_paths': ['bag.mcap'],
        'duration': {'nanoseconds': 0}, 'starting_time': {'nanoseconds_since_epoch': 0},
        'message_count': 0, 'topics_with_message_count': [], 'compression_format': '',
        'compression_mode': '', 'files': [], 'custom_data': None, 'ros_distro': 'jazzy'}}
    (bag / 'metadata.yaml').write_text(yaml.safe_dump(metadata))
    if how == 'storage':
        (bag / 'bag.mcap').write_bytes(b'\x89MCAP0\r\n' + b'\0' * 50)
    return bag


def netlist_with(tmp_path, change):
    document = yaml.safe_load(NETLIST.read_text())
    change(document)
    return text_file(tmp_path, 'netlist.yaml', yaml.safe_dump(document, sort_keys=False))


def _set_element(document, key, value):
    document['elements'][0][key] = value


# (id, arguments builder (tmp_path -> argument list), words the message must contain)
CLI_CASES = [
    ('simulate-missing', lambda t: ['simulate', t / 'nope.yaml', '--out', t / 'o'],
     ['nope.yaml', 'No such file']),
    ('simulate-directory', lambda t: ['simulate', t, '--out', t / 'o'],
     ['Is a directory']),
    ('simulate-yaml-syntax', lambda t: ['simulate', text_file(
        t, 'bad.yaml', 'suspension_plant:\n  ros__parameters: {rate_hz: [1\n'), '--out', t],
     ['bad.yaml', 'line', 'not valid YAML']),
    ('simulate-not-a-mapping', lambda t: ['simulate', text_file(t, 'list.yaml', '- 1\n- 2\n'),
                                          '--out', t],
     ['list.yaml', 'expected a mapping']),
    ('simulate-empty', lambda t: ['simulate', text_file(t, 'empty.yaml', ''), '--out', t],
     ['empty.yaml', 'expected a mapping']),
    ('simulate-no-ros-parameters', lambda t: ['simulate', text_file(
        t, 'flat.yaml', 'suspension_plant:\n  rate_hz: 1000.0\n'), '--out', t],
     ['flat.yaml', 'suspension_plant', 'ros__parameters']),
    ('simulate-unknown-node', lambda t: ['simulate', text_file(
        t, 'node.yaml', 'suspension_plan:\n  ros__parameters: {}\n'), '--out', t],
     ['node.yaml', 'suspension_plan', 'unknown node']),
    ('simulate-unknown-key', lambda t: ['simulate', paper_with(
        t, 'suspension_plant', 'vehicle.mas', 1500.0), '--out', t],
     ['scenario.yaml', 'suspension_plant.vehicle.mas', 'unknown parameter']),
    ('simulate-wrong-type', lambda t: ['simulate', paper_with(
        t, 'suspension_plant', 'vehicle.mass', 'heavy'), '--out', t],
     ['scenario.yaml', 'suspension_plant.vehicle.mass', 'expected a number']),
    ('simulate-out-of-range', lambda t: ['simulate', paper_with(
        t, 'suspension_plant', 'vehicle.mass', -3), '--out', t],
     ['scenario.yaml', 'suspension_plant.vehicle.mass', 'below the minimum']),
    ('simulate-bad-choice', lambda t: ['simulate', paper_with(
        t, 'suspension_controller', 'law', 'magic'), '--out', t],
     ['scenario.yaml', 'suspension_controller.law', 'not one of']),
    ('simulate-out-unwritable', lambda t: ['simulate', PAPER, '--out',
                                           text_file(t, 'file', '') / 'sub'],
     ['file', 'Not a directory']),
    ('bringup-missing', lambda t: ['bringup', t / 'nope.yaml'], ['nope.yaml', 'No such file']),
    ('bringup-directory', lambda t: ['bringup', t], ['Is a directory']),
    ('bringup-yaml-syntax', lambda t: ['bringup', text_file(t, 'bad.yaml', 'a: b: c\n')],
     ['bad.yaml', 'line 1', 'not valid YAML']),
    ('bringup-estimator-out-of-range', lambda t: ['bringup', paper_with(
        t, 'bump_estimator', 'processing_delay', 5.0)],
     ['scenario.yaml', 'bump_estimator.processing_delay', 'above the maximum']),
    ('bringup-road-wrong-type', lambda t: ['bringup', paper_with(
        t, 'road_profile', 'speed', 'fast')],
     ['scenario.yaml', 'road_profile.speed', 'expected a number']),
    ('bringup-recorder-out-of-range', lambda t: ['bringup', paper_with(
        t, 'recorder', 'queue_depth', 0)],
     ['scenario.yaml', 'recorder.queue_depth', 'below the minimum']),
    ('bringup-missing-section', lambda t: ['bringup', paper_without(t, 'suspension_controller')],
     ['scenario.yaml', 'no section for suspension_controller', '--defaults']),
    ('bringup-duration', lambda t: ['bringup', PAPER, '--duration', -1],
     ['--duration', 'below the minimum']),
    ('bringup-timeout', lambda t: ['bringup', PAPER, '--timeout', -5], ['--timeout']),
    ('netlist-missing-scenario', lambda t: ['netlist', t / 'nope.yaml'],
     ['nope.yaml', 'No such file']),
    ('netlist-bad-scenario', lambda t: ['netlist', paper_with(
        t, 'suspension_plant', 'body_model', 'blob')],
     ['scenario.yaml', 'suspension_plant.body_model', 'not one of']),
    ('netlist-check-missing', lambda t: ['netlist', '--check', t / 'nope.yaml'],
     ['nope.yaml', 'No such file']),
    ('netlist-check-yaml-syntax', lambda t: ['netlist', '--check', text_file(
        t, 'n.yaml', 'name: x\nnodes: [a\n')], ['n.yaml', 'line', 'not valid YAML']),
    ('netlist-check-structure', lambda t: ['netlist', '--check', text_file(
        t, 'n.yaml', '[1, 2]\n')], ['n.yaml', 'a netlist is a mapping']),
    ('netlist-check-unknown-key', lambda t: ['netlist', '--check', netlist_with(
        t, lambda d: d.update(wires=[]))], ['netlist.yaml', 'wires', 'unknown key']),
    ('netlist-check-missing-key', lambda t: ['netlist', '--check', netlist_with(
        t, lambda d: d.pop('elements'))], ['netlist.yaml', 'elements', 'missing']),
    ('netlist-check-wrong-type', lambda t: ['netlist', '--check', netlist_with(
        t, lambda d: d['elements'].__setitem__(0, 'spring'))],
     ['netlist.yaml', 'elements[0]', 'expected a mapping']),
    ('netlist-check-unknown-kind', lambda t: ['netlist', '--check', netlist_with(
        t, lambda d: _set_element(d, 'kind', 'flux_capacitor'))],
     ['netlist.yaml', 'elements[0]', 'kind', 'unknown kind']),
    ('report-missing', lambda t: ['report', t / 'nope', '--out', t / 'o'],
     ['nope', 'no such bag']),
    ('report-empty-directory', lambda t: ['report', t, '--out', t / 'o'], ['not a bag']),
    ('report-bag-metadata', lambda t: ['report', corrupt_bag(t, 'metadata'), '--out', t / 'o'],
     ['bag', 'cannot read the bag']),
    ('report-bag-storage', lambda t: ['report', corrupt_bag(t, 'storage'), '--out', t / 'o'],
     ['bag', 'cannot be read', 'no MCAP header record']),
    ('report-bag-file-missing', lambda t: ['report', corrupt_bag(t, 'missing'),
                                           '--out', t / 'o'], ['bag', 'missing']),
    ('report-timeseries', lambda t: ['report', text_file(
        t, 'timeseries.csv', 't,z_front\nx,y\n').parent, '--out', t / 'o'],
     ['timeseries.csv', 'not a table of numbers']),
    ('report-sweep', lambda t: ['report', text_file(t, 'sweep.csv', 'a,b\n1,zz\n'),
                                '--out', t / 'o'], ['sweep.csv', 'not a table of numbers']),
]


@pytest.mark.parametrize('build, words', [case[1:] for case in CLI_CASES],
                         ids=[case[0] for case in CLI_CASES])
def test_cli_refuses_bad_input_with_one_line(tmp_path, capsys, build, words):
    # In this process (a Python start-up per case is a second on a loaded machine): an
    # exception escaping main() is what would be a traceback; the process contract itself
    # is the next test's.
    code = main([str(argument) for argument in build(tmp_path)])
    captured = capsys.readouterr()
    result = subprocess.CompletedProcess('suspension', code, captured.out, captured.err)
    assert result.returncode in (1, 2), result
    assert 'Traceback' not in result.stderr, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    for word in words:
        assert word in lines[0], (word, lines[0])


PROCESS_CASES = ('simulate-yaml-syntax', 'bringup-missing', 'netlist-check-unknown-kind',
                 'report-bag-storage')


def test_cli_processes_exit_non_zero_without_a_traceback(tmp_path):
    cases = {case[0]: case for case in CLI_CASES}

    def one(name):
        directory = tmp_path / name
        directory.mkdir()
        return name, run(*cases[name][1](directory))

    with ThreadPoolExecutor(max_workers=len(PROCESS_CASES)) as pool:
        results = dict(pool.map(one, PROCESS_CASES))
    for name, result in results.items():
        assert result.returncode == 2, (name, result)
        assert 'Traceback' not in result.stderr, (name, result.stderr)
        assert len(result.stderr.strip().splitlines()) == 1, (name, result.stderr)
        assert all(word in result.stderr for word in cases[name][2]), (name, result.stderr)


def test_bringup_on_a_bad_file_starts_no_node(tmp_path):
    log_dir = tmp_path / 'logs'
    result = run('bringup', paper_with(tmp_path, 'suspension_controller', 'gain', -1.0),
                 '--log-dir', log_dir)
    assert result.returncode == 2
    assert 'suspension_controller.gain' in result.stderr
    assert not log_dir.exists() or not list(log_dir.iterdir())


def test_netlist_check_accepts_the_papers_netlists(capsys):
    for name in ('paper_fig3a', 'paper_fig3b', 'paper_fig4'):
        code = main(['netlist', '--check', str(ROOT / 'config' / 'netlists' / f'{name}.yaml')])
        captured = capsys.readouterr()
        assert code == 0, captured.err
        assert 'states' in captured.out


# Node start-up: (executable, node section, flat key, value, in the file or with -p, words).
NODE_CASES = [
    ('road_profile', 'road_profile', 'speed', 500.0, 'file', ['speed', 'above the maximum']),
    ('road_profile', 'road_profile', 'speed', 'fast', '-p', ['speed', 'expected a number']),
    ('plant', 'suspension_plant', 'vehicle.mass', -3.0, 'file',
     ['vehicle.mass', 'below the minimum']),
    ('plant', 'suspension_plant', 'clock_mode', 'warp', '-p', ['clock_mode', 'not one of']),
    ('estimator', 'bump_estimator', 'processing_delay', -0.001, 'file',
     ['processing_delay', 'below the minimum']),
    ('estimator', 'bump_estimator', 'method', 5, '-p', ['method', 'expected a string']),
    ('controller', 'suspension_controller', 'gain', 'high', 'file',
     ['gain', 'expected a number']),
    ('controller', 'suspension_controller', 'law', 'magic', '-p', ['law', 'not one of']),
    ('recorder', 'recorder', 'queue_depth', 0, 'file', ['queue_depth', 'below the minimum']),
    ('recorder', 'recorder', 'storage', 'tape', '-p', ['storage', 'not one of']),
    ('road_profile', 'road_profile', 'spede', 10.0, '-p', ['spede', 'unknown parameter']),
]


def start_node(tmp_path, executable, arguments):
    environment = ros_environment(private_domain_id(), tmp_path / 'ros_log')
    return subprocess.run([find_executable(executable), '--ros-args', *arguments],
                          capture_output=True, text=True, timeout=NODE_TIMEOUT,
                          env=environment, cwd=tmp_path, stdin=subprocess.DEVNULL)


@pytest.mark.parametrize('executable, node, key, value, where, words', NODE_CASES,
                         ids=[f'{c[0]}-{c[2]}-{c[4]}' for c in NODE_CASES])
def test_node_refuses_bad_parameters_at_start_up(tmp_path, executable, node, key, value,
                                                 where, words):
    if where == 'file':
        arguments = ['--params-file', str(write_params_file(
            tmp_path / 'params.yaml', node, {key: value}))]
    else:
        arguments = ['-p', parameter_argument(key, value)]
    result = start_node(tmp_path, executable, arguments)
    output = result.stdout + result.stderr
    assert result.returncode == common.EXIT_PARAMETER_ERROR, output
    assert 'Traceback' not in output, output
    refusals = [line for line in output.splitlines() if 'invalid parameters' in line]
    assert len(refusals) == 1, output
    assert f'{node}.{key}' in refusals[0]
    for word in words:
        assert word in refusals[0], (word, refusals[0])


# A parameters file rcl itself cannot read fails in rclpy.init, before the node exists.
RCL_CASES = [
    ('missing', lambda t: t / 'nope.yaml'),
    ('directory', lambda t: t),
    ('yaml-syntax', lambda t: text_file(t, 'bad.yaml', 'road_profile: [\n')),
]


@pytest.mark.parametrize('make', [c[1] for c in RCL_CASES], ids=[c[0] for c in RCL_CASES])
def test_node_with_an_unreadable_params_file_says_so_in_one_line(tmp_path, make):
    path = make(tmp_path)
    result = start_node(tmp_path, 'road_profile', ['--params-file', str(path)])
    output = result.stdout + result.stderr
    assert result.returncode == common.EXIT_PARAMETER_ERROR, output
    assert 'Traceback' not in output, output
    assert str(path) in output


def _value(python):
    if isinstance(python, bool):
        return ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=python)
    if isinstance(python, float):
        return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=python)
    if isinstance(python, int):
        return ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=python)
    return ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=python)


# (name, value, words of the refusal); the road_profile node runs alone.
RUNTIME_CASES = [
    ('speed', 'fast', ['type']),
    ('speed', 500.0, ['speed', '100']),
    ('speed', float('nan'), ['speed']),
    ('rate_hz', 500.0, ['read-only']),
    ('wheelbase', 3.0, ['read-only']),
    ('spede', 12.0, ['/road_profile: spede: unknown parameter']),   # rclpy's: '...(s): []'
    ('speed', 100.0000001, ['speed: 100.0000001 is above the maximum 100']),
    ('profile', 'cobblestones', ['profile', 'not one of']),
]


def test_parameter_service_refuses_bad_changes_with_the_reason(launcher, probe):
    road = launcher.start('road_profile', PAPER)
    node = probe.node
    setter = node.create_client(SetParameters, '/road_profile/set_parameters')
    getter = node.create_client(GetParameters, '/road_profile/get_parameters')
    assert setter.wait_for_service(timeout_sec=30.0), road.describe()
    assert getter.wait_for_service(timeout_sec=10.0)

    def call(client, request):
        future = client.call_async(request)
        assert wait_for(future.done, 10.0), 'no answer'
        return future.result()

    results = call(setter, SetParameters.Request(parameters=[
        ParameterMessage(name=name, value=_value(value)) for name, value, _ in RUNTIME_CASES]
        + [ParameterMessage(name='speed', value=_value(12))])).results   # int, as files
    assert len(results) == len(RUNTIME_CASES) + 1
    for (name, value, words), result in zip(RUNTIME_CASES, results):
        assert not result.successful, (name, value)
        for word in words:
            assert word in result.reason, (name, value, result.reason)
    assert results[-1].successful, results[-1].reason
    values = call(getter, GetParameters.Request(names=['speed', 'rate_hz', 'profile'])).values
    assert [values[0].double_value, values[1].double_value, values[2].string_value] == [
        12.0, 1000.0, 'pulse']
    assert road.running, road.describe()
    assert 'Traceback' not in road.output
    print('\nrefusals: ' + '; '.join(f'{name}={value!r}: {result.reason}' for (
        name, value, _), result in zip(RUNTIME_CASES, results)))


def test_a_config_case_per_command_and_executable():
    commands = {case[0].split('-')[0] for case in CLI_CASES}
    assert commands == {'simulate', 'bringup', 'netlist', 'report'}
    assert {case[0] for case in NODE_CASES} == {
        'road_profile', 'plant', 'estimator', 'controller', 'recorder'}
    assert shutil.which(SUSPENSION)
