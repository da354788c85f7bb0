# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The layout of the tests: each module has one kind, and no test module imports another one.

Kinds (unit, protocol, graph, packaging) are given to modules in conftest.py's ``KINDS``,
which marks their tests; a module missing there would run under no ``-m KIND``. A unit
module starts no rclpy context and uses none of the multi-process fixtures.

What several test modules share lives in a helpers module (ros_process.py for processes and
the probe, graph_checks.py for checks of a graph's output, simulated_graph.py for the
simulated bus), never in a test module: a test module imported by another one runs its
module-level code twice and its tests are collected under two names' marks.

"""

import ast
from pathlib import Path

from conftest import KIND_OF, KINDS
import pytest

TEST_DIR = Path(__file__).resolve().parent


def module_names():
    """Return the test modules' names (``test_*.py`` in this directory), without ``.py``."""
    return sorted(path.stem for path in TEST_DIR.glob('test_*.py'))


def imported_modules(tree):
    """Return the top-level names every import of the tree names, anywhere in it."""
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name.split('.')[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            found.add(node.module.split('.')[0])
        elif isinstance(node, ast.Call) and node.args and \
                isinstance(node.args[0], ast.Constant) and \
                isinstance(node.args[0].value, str) and \
                getattr(node.func, 'attr', getattr(node.func, 'id', None)) in (
                    'import_module', '__import__'):
            found.add(node.args[0].value.split('.')[0])
    return found


def test_imported_modules_finds_every_form_of_import():
    tree = ast.parse('import test_a\nimport os.path\nfrom test_b import x\n'
                     'def f():\n    from test_c.sub import y\n'
                     '    importlib.import_module("test_d")\n    __import__("test_e")\n'
                     'from . import test_f\n')
    assert imported_modules(tree) == {'test_a', 'os', 'test_b', 'test_c', 'test_d', 'test_e'}


def test_no_test_module_imports_another_test_module():
    modules = set(module_names())
    assert 'test_layout' in modules
    offenders = {}
    for name in sorted(modules):
        tree = ast.parse((TEST_DIR / f'{name}.py').read_text(), filename=f'{name}.py')
        imported = sorted((imported_modules(tree) & modules) - {name})
        if imported:
            offenders[name] = imported
    assert offenders == {}, (
        'test modules importing test modules (move the shared helpers to a helpers module: '
        f'ros_process.py, graph_checks.py): {offenders}')


def test_every_test_module_has_one_kind():
    modules = set(module_names())
    listed = [module for kind_modules in KINDS.values() for module in kind_modules]
    assert sorted(modules - set(listed)) == [], 'test modules with no kind in conftest.KINDS'
    assert sorted(set(listed) - modules) == [], 'conftest.KINDS names modules that are gone'
    assert len(listed) == len(set(listed)), 'a module listed under two kinds'


def test_the_kinds_are_the_registered_markers(pytestconfig):
    registered = {line.split(':')[0].strip() for line in pytestconfig.getini('markers')}
    assert set(KINDS) <= registered
    assert 'slow' in registered


def test_the_kind_marks_the_tests(request):
    assert request.node.get_closest_marker(KIND_OF['test_layout']) is not None
    assert request.node.get_closest_marker('unit') is None


MULTI_PROCESS_FIXTURES = {'launcher', 'probe', 'graph', 'domain_id'}


def uses_ros_graph(tree):
    """Return what in the tree starts an rclpy context or takes a multi-process fixture."""
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and \
                isinstance(node.func.value, ast.Name) and node.func.value.id == 'rclpy' and \
                node.func.attr in ('init', 'Context', 'create_node'):
            found.add(f'rclpy.{node.func.attr}')
        elif isinstance(node, ast.FunctionDef) and node.name.startswith('test'):
            found.update(a.arg for a in node.args.args if a.arg in MULTI_PROCESS_FIXTURES)
    return found


@pytest.mark.parametrize('module', KINDS['unit'])
def test_a_unit_module_needs_no_ros_graph(module):
    tree = ast.parse((TEST_DIR / f'{module}.py').read_text(), filename=f'{module}.py')
    assert uses_ros_graph(tree) == set()


def test_uses_ros_graph_finds_rclpy_and_the_fixtures():
    tree = ast.parse('def test_a(launcher, tmp_path):\n    rclpy.init()\n')
    assert uses_ros_graph(tree) == {'launcher', 'rclpy.init'}
