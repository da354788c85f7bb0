# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Parameters files the ROS 2 way: exact, namespaced and wildcard keys, as rcl reads them.

rcl and rclpy are the truth: each file below is given to a real rclpy context (``--ros-args
--params-file F -r __ns:=NS``) and the values its nodes get are compared with what
:mod:`active_suspension.scenario` resolves for the same node and namespace (precedence is the
order in which keys first appear, a later one over an earlier one, across files). Then the
offline side: a scenario written with ``/**`` and ``/car1/...`` keys simulates in ``/car1``
exactly as the plain file does; a node whose files hold no section for it warns; a scenario
without a section a run needs is refused unless ``--defaults`` says defaults are wanted.

"""

import json
from pathlib import Path
import re

from active_suspension.cli.main import main
from active_suspension.control.parameters import CONTROLLER_PARAMS
from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.nodes.common import declare_parameters, init
from active_suspension.scenario import load_scenario, merge_keys, read_keys, resolve
from active_suspension.scenario import ScenarioError, TABLES
import pytest
import rclpy
from rclpy.node import Node
from ros_process import private_domain_id
import yaml

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / 'config' / 'paper_bump.yaml'

PLANT = 'suspension_plant:\n  ros__parameters: {duration: 2.0, rate_hz: 500.0}\n'
# (id, files (YAML texts, given in order), namespace)
CASES = [
    ('plain-root', [PLANT], '/'),
    ('plain-in-namespace', [PLANT], '/car1'),
    ('slash-plain', ['/suspension_plant:\n  ros__parameters: {duration: 2.0}\n'], '/'),
    ('wildcard-every-node', ['/**:\n  ros__parameters: {duration: 2.0, gain: 3}\n'], '/car1'),
    ('namespaced', ['/car1/suspension_plant:\n  ros__parameters: {duration: 2.0}\n'], '/car1'),
    ('namespaced-elsewhere', ['/car1/suspension_plant:\n  ros__parameters: {duration: 2.0}\n'],
     '/car2'),
    ('nested-namespace', ['car1:\n  suspension_plant:\n    ros__parameters: {duration: 2.0}\n'
                          '  suspension_controller:\n    ros__parameters: {gain: 0.5}\n'],
     '/car1'),
    ('any-namespace-one-node', ['/**/suspension_plant:\n  ros__parameters: {duration: 2.0}\n'],
     '/a/b'),
    ('nested-wildcard', ['/**:\n  suspension_plant:\n    ros__parameters: {duration: 2.0}\n'],
     '/car1'),
    ('one-name-wildcard-root', ['/*:\n  ros__parameters: {duration: 2.0}\n'], '/'),
    ('one-name-wildcard-namespace', ['/*:\n  ros__parameters: {duration: 2.0}\n'], '/car1'),
    ('namespace-any-node', ['/car1/*:\n  ros__parameters: {duration: 2.0, gain: 2.5}\n'],
     '/car1'),
    # order decides, not how specific a key is: the later key wins
    ('wildcard-after-exact', ['/car1/suspension_plant:\n  ros__parameters: {duration: 2.0}\n'
                              '/**:\n  ros__parameters: {duration: 3.0}\n'], '/car1'),
    ('exact-after-wildcard', ['/**:\n  ros__parameters: {duration: 3.0}\n'
                              '/car1/suspension_plant:\n  ros__parameters: {duration: 2.0}\n'],
     '/car1'),
    ('plain-and-slash', ['suspension_plant:\n  ros__parameters: {duration: 2.0}\n'
                         '/suspension_plant:\n  ros__parameters: {duration: 4.0}\n'], '/'),
    # a key seen again in a later file keeps its first place: here /** before the node's
    ('two-files', ['/**:\n  ros__parameters: {duration: 2.0, rate_hz: 500.0}\n',
                   'suspension_plant:\n  ros__parameters: {duration: 4.0}\n'
                   '/**:\n  ros__parameters: {rate_hz: 800.0, duration: 5.0}\n'], '/'),
]


def _files(tmp_path, texts):
    paths = []
    for index, text in enumerate(texts):
        path = tmp_path / f'params_{index}.yaml'
        path.write_text(text)
        paths.append(path)
    return paths


def _ros_values(paths, namespace, tables):
    """Return what rclpy gives each table's node: {node: {parameter: value}}."""
    args = ['node', '--ros-args']
    for path in paths:
        args += ['--params-file', str(path)]
    if namespace != '/':
        args += ['-r', f'__ns:={namespace}']
    context = rclpy.Context()
    init(args=args, context=context, domain_id=private_domain_id())
    try:
        values = {}
        for table in tables:
            node = Node(table.node, context=context)
            try:
                declare_parameters(node, table)
                values[table.node] = {p.name: node.get_parameter(p.name).value for p in table}
            finally:
                node.destroy_node()
        return values
    finally:
        context.try_shutdown()


@pytest.mark.parametrize('texts, namespace', [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_rcl_and_the_scenario_give_a_node_the_same_values(tmp_path, texts, namespace):
    paths = _files(tmp_path, texts)
    tables = (PLANT_PARAMS, CONTROLLER_PARAMS)
    from_ros = _ros_values(paths, namespace, tables)
    keys = merge_keys(*(read_keys(path) for path in paths))
    for table in tables:
        ours = table.validate(resolve(keys, table.node, namespace))
        assert from_ros[table.node] == ours, table.node
    if len(paths) == 1:     # the same through a loaded scenario
        scenario = load_scenario(paths[0], namespace=namespace)
        assert scenario.params(PLANT_PARAMS) == from_ros['suspension_plant']
        assert load_scenario(paths[0]).params(PLANT_PARAMS, namespace) == \
            from_ros['suspension_plant']


def test_the_cases_cover_a_value_from_the_file_and_the_defaults(tmp_path):
    # a test that could not fail: if every case gave the defaults, or none did
    durations = set()
    for _, texts, namespace in CASES:
        keys = merge_keys(*(read_keys(p) for p in _files(tmp_path, texts)))
        durations.add(resolve(keys, 'suspension_plant', namespace).get('duration'))
    assert {None, 2.0, 3.0, 4.0} <= durations
    # two files: /** keeps its first place, so the node's own key (later) wins its duration
    texts, namespace = {c[0]: c[1:] for c in CASES}['two-files']
    keys = merge_keys(*(read_keys(p) for p in _files(tmp_path, texts)))
    assert resolve(keys, 'suspension_plant', namespace) == {'duration': 4.0, 'rate_hz': 800.0}


def _namespaced_paper(tmp_path):
    """Write the paper's scenario with namespaced, nested and wildcard keys for /car1."""
    sections = yaml.safe_load(PAPER.read_text())
    controller = sections['suspension_controller']['ros__parameters']
    # /** holds the controller's own parameters (no other node has them)
    common = {name: controller.pop(name) for name in ('law', 'gain', 'active')}
    assert not any(name in table for name in common for node, table in TABLES.items()
                   if node != 'suspension_controller')
    document = {
        '/**': {'ros__parameters': common},
        '/car1/suspension_plant': sections['suspension_plant'],
        '/**/road_profile': sections['road_profile'],
        'car1': {'bump_estimator': sections['bump_estimator']},
        '/car1/suspension_controller': {'ros__parameters': controller},
        'suspension_plant': {'ros__parameters': {'duration': 1.0}},   # not in /car1
    }
    path = tmp_path / 'car1.yaml'
    path.write_text(yaml.safe_dump(document))
    return path


def test_a_namespaced_wildcard_scenario_simulates_as_the_plain_file(tmp_path):
    plain, namespaced = tmp_path / 'plain', tmp_path / 'car1'
    assert main(['simulate', str(PAPER), '--mode', 'active', '--out', str(plain)]) == 0
    assert main(['simulate', str(_namespaced_paper(tmp_path)), '--namespace', '/car1',
                 '--mode', 'active', '--out', str(namespaced)]) == 0
    expected = json.loads((plain / 'summary.json').read_text())
    assert json.loads((namespaced / 'summary.json').read_text()) == expected
    assert (namespaced / 'timeseries.csv').read_text() == (plain / 'timeseries.csv').read_text()


def test_unknown_node_names_are_refused_in_any_key_but_a_wildcard(tmp_path):
    for key in ('suspension_plnt', '/car1/suspension_plnt', '/**/suspension_plnt'):
        path = tmp_path / 'bad.yaml'
        path.write_text(f'{key}:\n  ros__parameters: {{}}\n')
        with pytest.raises(ScenarioError, match=rf'^{re.escape(f"{path}: {key}")}: unknown node'):
            load_scenario(path)
    path.write_text('/**:\n  ros__parameters: {durration: 1.0}\n')
    with pytest.raises(ScenarioError, match=rf'^{path}: /\*\*\.durration: unknown parameter'):
        load_scenario(path)


def test_a_bad_value_names_the_key_it_came_from(tmp_path):
    path = tmp_path / 'bad.yaml'
    path.write_text('/car1/suspension_plant:\n  ros__parameters: {duration: -1.0}\n')
    with pytest.raises(ScenarioError,
                       match=rf'^{path}: /car1/suspension_plant\.duration: -1 is below'):
        load_scenario(path, namespace='/car1').params(PLANT_PARAMS)


def _started_with(tmp_path, capfd, text, namespace):
    path = tmp_path / 'scenario.yaml'
    path.write_text(text)
    capfd.readouterr()
    _ros_values([path], namespace, (PLANT_PARAMS,))
    return path, capfd.readouterr().err


def test_a_node_warns_when_no_section_of_its_files_applies(tmp_path, capfd):
    path, log = _started_with(tmp_path, capfd, PAPER.read_text(), '/car1')
    warnings = [line for line in log.splitlines() if '[WARN]' in line]
    assert len(warnings) == 1, log
    assert f'no section of {path} applies to /car1/suspension_plant' in warnings[0]
    assert '/car1/suspension_plant, /**/suspension_plant' in warnings[0]
    # a section that applies, or a wildcard that sets its parameters: no warning
    for text, namespace in ((PAPER.read_text(), '/'),
                            ('/**:\n  ros__parameters: {duration: 2.0}\n', '/car1')):
        _, log = _started_with(tmp_path, capfd, text, namespace)
        assert '[WARN]' not in log, log
    # a wildcard with only use_sim_time does not configure the plant
    _, log = _started_with(tmp_path, capfd, '/**:\n  ros__parameters: {use_sim_time: false}\n',
                           '/')
    assert 'no section of' in log


def test_a_wildcard_may_hold_another_nodes_parameters(tmp_path):
    path = tmp_path / 'common.yaml'
    path.write_text('/**:\n  ros__parameters: {gain: 2.0, duration: 3.0}\n')
    values = _ros_values([path], '/', (PLANT_PARAMS, CONTROLLER_PARAMS))
    assert values['suspension_plant']['duration'] == 3.0
    assert values['suspension_controller']['gain'] == 2.0


def _without(tmp_path, node):
    sections = yaml.safe_load(PAPER.read_text())
    del sections[node]
    path = tmp_path / f'without_{node}.yaml'
    path.write_text(yaml.safe_dump(sections))
    return path


@pytest.mark.parametrize('node, mode', [('suspension_plant', 'passive'),
                                        ('road_profile', 'passive'),
                                        ('suspension_controller', 'active'),
                                        ('bump_estimator', 'active')])
def test_simulate_refuses_a_missing_section_unless_defaults_are_wanted(
        tmp_path, capsys, node, mode):
    path = _without(tmp_path, node)
    capsys.readouterr()
    assert main(['simulate', str(path), '--mode', mode, '--out', str(tmp_path / 'o')]) == 2
    error = capsys.readouterr().err.strip()
    assert error.startswith(f'suspension: error: {path}: no section for {node} '), error
    assert '--defaults' in error and len(error.splitlines()) == 1
    assert main(['simulate', str(path), '--mode', mode, '--defaults',
                 '--out', str(tmp_path / 'o')]) == 0


def test_a_passive_run_needs_no_estimator_or_controller(tmp_path):
    path = _without(tmp_path, 'suspension_controller')
    assert main(['simulate', str(path), '--out', str(tmp_path / 'o')]) == 0


def test_sweep_and_study_refuse_a_missing_section_too(tmp_path, capsys):
    path = _without(tmp_path, 'suspension_controller')
    capsys.readouterr()
    assert main(['sweep', str(path), '--max', '0.001', '--workers', '0',
                 '--out', str(tmp_path / 'sweep')]) == 2
    assert 'no section for suspension_controller' in capsys.readouterr().err
    assert main(['study', str(path), '--vary', 'suspension_controller.gain=0.5,1',
                 '--workers', '0', '--no-figures', '--out', str(tmp_path / 'study')]) == 2
    assert 'no section for suspension_controller' in capsys.readouterr().err
