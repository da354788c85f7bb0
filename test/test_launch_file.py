# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The launch file, checked statically (launch and launch_ros are not installable here).

Every ``executable=`` it names is a console script of setup.py, every ``name=`` the node
that executable creates, and every file it names (``os.path.join`` of literals) exists in
the source tree, which setup.py installs into the share directory.

"""

import ast
from pathlib import Path
import re

from active_suspension.contract import GRAPH
import pytest

ROOT = Path(__file__).resolve().parents[1]
LAUNCH_FILES = sorted((ROOT / 'launch').glob('*.launch.py'))
#: The graph's node name by executable, from the contract.
NODE_NAMES = {spec.executable: spec.name for spec in GRAPH}


def console_scripts():
    text = (ROOT / 'setup.py').read_text()
    return set(re.findall(r"'(\w+) = active_suspension\.[\w.]+:main'", text))


def node_calls(tree):
    for call in ast.walk(tree):
        if isinstance(call, ast.Call) and getattr(call.func, 'id', None) == 'Node':
            yield {k.arg: k.value.value for k in call.keywords
                   if isinstance(k.value, ast.Constant)}


def joined_paths(tree):
    for call in ast.walk(tree):
        if (isinstance(call, ast.Call) and isinstance(call.func, ast.Attribute)
                and call.func.attr == 'join' and call.args
                and all(isinstance(a, ast.Constant) for a in call.args)):
            yield Path(*[a.value for a in call.args])


def test_there_is_the_paper_launch_file():
    assert ROOT / 'launch' / 'paper_bump.launch.py' in LAUNCH_FILES


@pytest.mark.parametrize('launch_file', LAUNCH_FILES, ids=lambda p: p.name)
def test_launch_file_names_only_entry_points_and_existing_files(launch_file):
    tree = ast.parse(launch_file.read_text())
    nodes = list(node_calls(tree))
    assert {n['executable'] for n in nodes} == set(NODE_NAMES)
    assert {n['executable'] for n in nodes} <= console_scripts()
    for node in nodes:
        assert node['name'] == NODE_NAMES[node['executable']], node
    paths = list(joined_paths(tree))
    assert paths, 'the launch file names no file'
    for path in paths:
        assert (ROOT / path).is_file(), path


@pytest.mark.parametrize('launch_file', LAUNCH_FILES, ids=lambda p: p.name)
def test_launch_file_puts_every_node_in_its_namespace_argument(launch_file):
    # ros2 launch ... namespace:=car1: rcl then applies the file's /car1/..., /**/... keys
    tree = ast.parse(launch_file.read_text())
    declared = {call.args[0].value for call in ast.walk(tree) if isinstance(call, ast.Call)
                and getattr(call.func, 'id', None) == 'DeclareLaunchArgument'}
    assert 'namespace' in declared
    bound = {target.id for node in ast.walk(tree) if isinstance(node, ast.Assign)
             and isinstance(node.value, ast.Call)
             and getattr(node.value.func, 'id', None) == 'LaunchConfiguration'
             and node.value.args[0].value == 'namespace' for target in node.targets}
    for call in ast.walk(tree):
        if isinstance(call, ast.Call) and getattr(call.func, 'id', None) == 'Node':
            given = {k.arg: k.value for k in call.keywords}
            assert isinstance(given.get('namespace'), ast.Name), ast.dump(call)
            assert given['namespace'].id in bound
