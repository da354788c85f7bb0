# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The package's layers hold: no module imports from a layer above its own, no import cycles.

The order is read from the table between ``<!-- BEGIN layers -->`` and ``<!-- END layers
-->`` in docs/architecture.md (first row the bottom). Every import of ``active_suspension``
counts, also one inside a function, a relative one and ``importlib.import_module`` of a
literal name.

"""

import ast
from pathlib import Path
import re

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGE = 'active_suspension'
ARCHITECTURE = REPO / 'docs' / 'architecture.md'
#: Top-level packages that need a ROS installation: rclpy and the message packages.
ROS_PACKAGES = r'rclpy|\w+_(msgs|srvs|interfaces)'
#: The layers that may use them: nodes/ anywhere, ros/ only inside functions.
ROS_LAYERS = {'nodes': True, 'ros': False}


def read_layers(text):
    """Return the layer names in order, bottom first, from the architecture document."""
    match = re.search(r'<!-- BEGIN layers -->\n(.*?)<!-- END layers -->', text, re.S)
    assert match, 'docs/architecture.md has no <!-- BEGIN layers --> ... <!-- END layers -->'
    layers = []
    for line in match.group(1).splitlines():
        cells = [cell.strip() for cell in line.strip().strip('|').split('|')]
        if len(cells) < 2 or not cells[0].isdigit():
            continue    # the header, its separator
        assert int(cells[0]) == len(layers) + 1, f'layers out of order at: {line}'
        layers.append(tuple(re.sub(r'(\.py|/)$', '', name.strip(' `'))
                            for name in cells[1].split(',')))
    return layers


def module_name(path):
    """Return the dotted module name of a file of the package."""
    parts = list(path.relative_to(REPO).with_suffix('').parts)
    if parts[-1] == '__init__':
        parts.pop()
    return '.'.join(parts)


def imports(source, module, is_package=False, known=()):
    """
    Return ``[(line, imported module)]`` of ``active_suspension`` in a module's source.

    ``from X import name`` imports ``X.name`` when that is a module (``known``), else ``X``.

    """
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ''
            if node.level:
                anchor = module.split('.')
                anchor = anchor[:len(anchor) - node.level + bool(is_package)]
                base = '.'.join(anchor + ([base] if base else []))
            for alias in node.names:
                name = f'{base}.{alias.name}'
                found.append((node.lineno, name if name in known else base))
        elif isinstance(node, ast.Call) and node.args and \
                isinstance(node.args[0], ast.Constant) and \
                isinstance(node.args[0].value, str) and \
                getattr(node.func, 'attr', getattr(node.func, 'id', '')) == 'import_module':
            found.append((node.lineno, node.args[0].value))
    return sorted({(line, name) for line, name in found
                   if name == PACKAGE or name.startswith(PACKAGE + '.')})


def ros_imports(source):
    """Return ``[(line, ROS package, inside a function)]`` a module's source imports."""
    found = []

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            inside = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef))
            names = []
            if isinstance(child, ast.Import):
                names = [alias.name for alias in child.names]
            elif isinstance(child, ast.ImportFrom) and not child.level:
                names = [child.module]
            found.extend((child.lineno, name, inside) for name in names
                         if re.fullmatch(ROS_PACKAGES, name.split('.')[0]))
            visit(child, inside)

    visit(ast.parse(source), False)
    return found


def layer_of(name):
    """Return the layer name of a module: the first name below the package (None: root)."""
    parts = name.split('.')
    return parts[1] if len(parts) > 1 else None


def package_modules():
    """Return ``{module: (path, [(line, imported module)])}`` for the whole package."""
    paths = sorted((REPO / PACKAGE).rglob('*.py'))
    known = {module_name(path) for path in paths}
    return {module_name(path): (path, imports(path.read_text(), module_name(path),
                                              path.name == '__init__.py', known))
            for path in paths}


LAYERS = read_layers(ARCHITECTURE.read_text())
RANK = {name: rank for rank, names in enumerate(LAYERS) for name in names}
MODULES = package_modules()


def where(module, line):
    return f'{MODULES[module][0].relative_to(REPO)}:{line}'


def test_the_layer_order_is_written_once():
    names = [name for names in LAYERS for name in names]
    assert len(names) > 10 and len(set(names)) == len(names), names


def test_every_module_sits_in_a_layer():
    homeless = {layer_of(module) for module in MODULES} - set(RANK) - {None}
    assert not homeless, f'not in the layer table of docs/architecture.md: {sorted(homeless)}'


def test_no_module_imports_from_a_layer_above_its_own():
    upward = []
    for module, (_, found) in sorted(MODULES.items()):
        own = layer_of(module)
        for line, name in found:
            target = layer_of(name)
            if own is None or target is None or target not in RANK or own not in RANK:
                continue
            if RANK[target] > RANK[own]:
                upward.append(f'{where(module, line)}: {module} (layer {own}) imports {name} '
                              f'from the layer above, {target}')
    assert not upward, '\n'.join(upward)


def test_only_nodes_and_ros_touch_ros():
    found = []
    for module, (path, _) in sorted(MODULES.items()):
        anywhere = ROS_LAYERS.get(layer_of(module))
        for line, name, inside in ros_imports(path.read_text()):
            if anywhere is None or (not anywhere and not inside):
                found.append(f'{where(module, line)}: {module} imports {name}' +
                             ('' if anywhere is None else ' outside a function'))
    assert not found, '\n'.join(found)


def cycles(graph):
    """Return the strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on_stack, components = {}, {}, [], set(), []

    def visit(node):
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for other in graph.get(node, ()):
            if other not in index:
                visit(other)
                low[node] = min(low[node], low[other])
            elif other in on_stack:
                low[node] = min(low[node], index[other])
        if low[node] == index[node]:
            component = set()
            while True:
                other = stack.pop()
                on_stack.discard(other)
                component.add(other)
                if other == node:
                    break
            if len(component) > 1:
                components.append(component)

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return components


def test_no_import_cycles():
    graph = {module: {name for _, name in found if name in MODULES and name != module}
             for module, (_, found) in MODULES.items()}
    found = []
    for component in cycles(graph):
        edges = [f'{where(module, line)}: {module} imports {name}'
                 for module in sorted(component)
                 for line, name in MODULES[module][1] if name in component and name != module]
        found.append('cycle of ' + ', '.join(sorted(component)) + ':\n  ' +
                     '\n  '.join(edges))
    assert not found, '\n'.join(found)


# The checker itself ----------------------------------------------------------------------

def test_imports_inside_functions_relative_and_by_name_count():
    source = '\n'.join([
        'from active_suspension.params import Param',
        'import active_suspension.road.profiles as profiles',
        'import numpy',
        'def f():',
        '    from active_suspension.report import bag',
        '    from . import sibling',
        '    from ..control.laws import make_law',
        "    importlib.import_module('active_suspension.cli.bringup')",
    ])
    known = {'active_suspension.report.bag', 'active_suspension.sim.sibling'}
    assert sorted(imports(source, 'active_suspension.sim.offline', known=known)) == [
        (1, 'active_suspension.params'), (2, 'active_suspension.road.profiles'),
        (5, 'active_suspension.report.bag'), (6, 'active_suspension.sim.sibling'),
        (7, 'active_suspension.control.laws'), (8, 'active_suspension.cli.bringup')]


def test_ros_imports_know_where_they_are():
    source = '\n'.join([
        'import rclpy',
        'from sensor_msgs.msg import JointState',
        'import numpy',
        'def f():',
        '    from rcl_interfaces.srv import GetParameters',
    ])
    assert ros_imports(source) == [(1, 'rclpy', False), (2, 'sensor_msgs.msg', False),
                                   (5, 'rcl_interfaces.srv', True)]


def test_the_cycle_finder_names_only_cycles():
    assert cycles({'a': {'b'}, 'b': {'c'}, 'c': {'a'}, 'd': {'a'}}) == [{'a', 'b', 'c'}]
    assert cycles({'a': {'b'}, 'b': set()}) == []


@pytest.mark.parametrize('table, error', [
    ('no markers', 'has no'),
    ('<!-- BEGIN layers -->\n| 2 | `params` |\n<!-- END layers -->', 'out of order'),
])
def test_a_broken_layer_table_is_refused(table, error):
    with pytest.raises(AssertionError, match=error):
        read_layers(table)


def test_a_graph_node_starts_without_scipy_signal():
    # scipy.signal (the comfort filters) costs a process about a second of CPU to import
    # (0.65 of 1.2 s for a node's imports here); the graph's four nodes never filter, so
    # their modules, the contract and the parameter tables must not pull it in (the ride
    # monitor and the reports do, when they need it).
    import subprocess
    import sys
    modules = ['active_suspension.contract', 'active_suspension.scenario'] + [
        f'active_suspension.nodes.{name}'
        for name in ('road_profile', 'plant', 'estimator', 'controller', 'composed')]
    code = ('import sys\n' + ''.join(f'import {m}\n' for m in modules)
            + "print('scipy.signal' in sys.modules)")
    result = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                            timeout=120, cwd=REPO)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == 'False', 'a graph node imports scipy.signal at start-up'
