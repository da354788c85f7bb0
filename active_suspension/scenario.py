# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Scenario files: one ROS 2 parameters file, one section per node.

The same file is given to ``ros2 run ... --ros-args --params-file FILE``, to the launch file
and to the offline simulator, so an offline run and a node-graph run of one file are the same
experiment. This module reads such a file without ROS, finds the sections that apply to a
node as rcl and rclpy do (:class:`SectionKey`: exact, namespaced and wildcard keys, in
rcl's order) and hands each node's parameters to the table that validates them.

"""

from dataclasses import dataclass, field
from pathlib import Path
import re
from typing import Any, Dict, Tuple

from active_suspension.contract import node_names, parameter_tables
from active_suspension.params import flatten, ParameterError, ParamTable
import yaml

#: The nodes a scenario file may configure, by node name: every node of the package
#: (docs/architecture.md, "The node graph").
NODE_NAMES = node_names()
#: Every node's parameter table, by node name.
TABLES = parameter_tables()
#: The key under which a section holds its node's parameters.
PARAMS_KEY = 'ros__parameters'
#: Parameters rclpy reads on every node, allowed in any section.
ROS_PARAMETERS = ('use_sim_time',)
#: The sections an offline run needs, by mode: the road and the car, and for an active run
#: the estimator and the controller.
RUN_SECTIONS = {
    'passive': ('road_profile', 'suspension_plant'),
    'active': ('road_profile', 'suspension_plant', 'bump_estimator', 'suspension_controller'),
}

_SEGMENT = re.compile(r'[A-Za-z_][A-Za-z0-9_]*\Z')


class ScenarioError(ParameterError):
    """A scenario file that cannot be used: names the file, the key and the problem."""


def fully_qualified_name(node: str, namespace: str = '/'):
    """Return ``/NAMESPACE/NODE`` (``'/car1/suspension_plant'``; ``'/suspension_plant'``)."""
    namespace = '/' + namespace.strip('/') if namespace.strip('/') else ''
    return f'{namespace}/{node}'


@dataclass(frozen=True)
class SectionKey:
    r"""
    One key of a parameters file and the parameters under it, as rcl keeps them.

    Attributes
    ----------
    key : str
        As written, nested namespaces joined with ``/`` (``'suspension_plant'``,
        ``'/car1/suspension_plant'``, ``'/**'``, ``'/**/suspension_plant'``, ``'/car1/*'``).
    parameters : dict
        Flat parameter name -> value.
    source : str
        The file.

    Notes
    -----
    rclpy gives a node the parameters of every key that matches its fully qualified name
    (a key without a leading ``/`` gets one; ``/*`` stands for one name ``(/\w+)``, ``/**``
    for any number ``(/\w+)*``), merged in the order the keys first appear in the files,
    a later key's value over an earlier's: order decides, not how specific a key is.

    """

    key: str
    parameters: Dict[str, Any]
    source: str = ''

    @property
    def name(self):
        """Return the key with its leading ``/``."""
        return self.key if self.key.startswith('/') else '/' + self.key

    @property
    def node(self):
        """Return the node part: the last name (``'*'``: any node; ``'**'`` for ``/**``)."""
        return self.name.rsplit('/', 1)[-1]

    @property
    def wildcard(self):
        """Return True for a key of any node name (``/**``, ``/car1/*``), not of one node."""
        return self.node in ('*', '**')

    def matches(self, fully_qualified):
        """Return True when rclpy gives this key's parameters to the node of that name."""
        pattern = self.name.replace('/*', r'(/\w+)')      # rclpy's own translation
        try:
            return re.fullmatch(pattern, fully_qualified, re.ASCII) is not None
        except re.error:        # not a name rcl takes
            return False

    def for_node(self, node):
        """Return the parameters this key gives ``node`` (a wildcard: only the node's own)."""
        if not self.wildcard:
            return dict(self.parameters)
        table = TABLES.get(node)
        return {name: value for name, value in self.parameters.items()
                if name in ROS_PARAMETERS or (table is not None and name in table)}

    def configures(self, node):
        """Return True when this key is the node's section, or sets one of its parameters."""
        return not self.wildcard or any(name not in ROS_PARAMETERS
                                        for name in self.for_node(node))


def merge_keys(*files):
    """
    Return the keys of several parameters files in rcl's order (``--params-file`` order).

    A key that appears again (in a later file) keeps its first place; its values are
    updated, as rcl fills one ``rcl_params_t`` from every file.

    """
    merged = {}
    for keys in files:
        for entry in keys:
            if entry.key in merged:
                first = merged[entry.key]
                merged[entry.key] = SectionKey(entry.key, {**first.parameters, **entry.parameters},
                                               first.source)
            else:
                merged[entry.key] = entry
    return tuple(merged.values())


def applying(keys, node, namespace='/'):
    """Return the keys that apply to ``node`` in ``namespace``, in rcl's order."""
    name = fully_qualified_name(node, namespace)
    return tuple(entry for entry in keys if entry.matches(name))


def resolve(keys, node, namespace='/'):
    """Return ``node``'s parameters from ``keys`` as rclpy gives them (flat dict)."""
    parameters = {}
    for entry in applying(keys, node, namespace):
        parameters.update(entry.for_node(node))
    return parameters


def looked_for(node, namespace='/'):
    """Return the keys that would configure ``node`` in ``namespace``, for messages."""
    name = fully_qualified_name(node, namespace)
    keys = [name, f'/**/{node}']
    if namespace.strip('/') == '':
        keys.insert(0, node)
    return keys


@dataclass
class Scenario:
    """
    A parsed scenario file.

    Attributes
    ----------
    path : Path
        The file.
    sections : dict
        Node name -> flat parameter dict that applies to the node in :attr:`namespace`
        (every key that matches it, merged in rcl's order; not yet validated).
    namespace : str
        The namespace the nodes run in (``-r __ns:=/car1``).
    keys : tuple of SectionKey
        The file's keys in rcl's order.

    """

    path: Path
    sections: Dict[str, Dict[str, Any]] = field(default_factory=dict)
    namespace: str = '/'
    keys: Tuple[SectionKey, ...] = ()

    def raw(self, node: str):
        """Return the flat parameters written for ``node`` (empty when the file has no section)."""
        return dict(self.sections.get(node, {}))

    def section(self, node: str, namespace=None):
        """Return the flat parameters of ``node`` in ``namespace`` (default: the scenario's)."""
        if namespace is None or namespace == self.namespace:
            return self.raw(node)
        return resolve(self.keys, node, namespace)

    def params(self, table: ParamTable, namespace=None):
        """Return the validated parameters of ``table.node`` (file over defaults)."""
        values = self.section(table.node, namespace)
        try:
            return table.validate(values, source=str(self.path))
        except ScenarioError:
            raise
        except ParameterError as error:
            raise ScenarioError(self._named(str(error), table.node, values, namespace)) from None

    def _named(self, message, node, values, namespace):
        # the key the refused value came from, where it is not the node's plain name
        prefix = f'{self.path}: {node}.'
        if not message.startswith(prefix):
            return message
        origin = None
        for name in values:
            if message.startswith(f'{prefix}{name}: '):
                for entry in applying(self.keys, node, namespace or self.namespace):
                    if name in entry.for_node(node):
                        origin = entry.key
        if origin is None or origin.lstrip('/') == node:
            return message
        return f'{self.path}: {origin}.{message[len(prefix):]}'

    def applying(self, node: str, namespace=None):
        """Return the keys of this file that apply to ``node`` (names as written)."""
        return [entry.key for entry in applying(self.keys, node, namespace or self.namespace)]

    def configures(self, node: str, namespace=None):
        """Return True when a section of the node applies, or a wildcard sets its parameters."""
        return any(entry.configures(node)
                   for entry in applying(self.keys, node, namespace or self.namespace))

    def require(self, nodes, allow_defaults=False, flag='--defaults'):
        """
        Refuse a scenario without a section for one of ``nodes``, unless defaults are wanted.

        A node without a section would run on its defaults: a number from another car with
        exit code 0. ``allow_defaults`` (the command's ``flag``) says that is wanted.

        Raises
        ------
        ScenarioError
            ``'<file>: no section for <node> (looked for <keys>): ...'`` for the first one;
            before that, a value one of the sections given refuses.

        """
        for node in nodes:      # a bad value in a section given says more than one missing
            if self.configures(node):
                self.params(TABLES[node])
        if allow_defaults:
            return
        for node in nodes:
            if not self.configures(node):
                raise ScenarioError(
                    f'{self.path}: no section for {node} (looked for '
                    f'{", ".join(looked_for(node, self.namespace))}): it would run on its '
                    f'defaults; add the section, or give {flag} if that is wanted')

    def error(self, node: str, key: str, problem: str):
        """Make a :class:`ScenarioError` naming this file, ``node.key`` and the problem."""
        return ScenarioError(f'{self.path}: {node}.{key}: {problem}')


def sections_needed(modes):
    """Return the node names a run in each of ``modes`` (passive, active) needs, in order."""
    return tuple(dict.fromkeys(node for mode in modes for node in RUN_SECTIONS[mode]))


def yaml_problem(error):
    """
    Return a one-line description of a YAML syntax error: where and what.

    ``'line 3, column 7: not valid YAML: mapping values are not allowed here'``.

    """
    where = getattr(error, 'problem_mark', None) or getattr(error, 'context_mark', None)
    problem = getattr(error, 'problem', None) or str(error).splitlines()[0]
    place = f'line {where.line + 1}, column {where.column + 1}: ' if where is not None else ''
    return f'{place}not valid YAML: {problem}'


def read_keys(path):
    """
    Read a ROS 2 parameters file into its keys (:class:`SectionKey`), in the file's order.

    A mapping that does not hold ``ros__parameters`` is a namespace: its keys are joined to
    its name with ``/`` (``car1: {suspension_plant: {ros__parameters: ...}}`` is the key
    ``car1/suspension_plant``), as rcl_yaml_param_parser reads it. Any node name is taken.

    Raises
    ------
    ScenarioError
        The file is missing, is not YAML, or a section is malformed; the message names the
        file and the key.

    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as error:
        raise ScenarioError(f'{path}: cannot read the scenario file: {error.strerror}') from None
    try:
        document = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise ScenarioError(f'{path}: {yaml_problem(error)}') from None
    if not isinstance(document, dict) or not document:
        raise ScenarioError(f'{path}: expected a mapping of node names to sections')
    keys = {}
    _read_mapping(path, document, '', keys)
    return tuple(keys.values())


def _read_mapping(path, mapping, prefix, keys):
    for name, value in mapping.items():
        key = f'{prefix}/{name}' if prefix else str(name)
        if not isinstance(value, dict) or not value or (
                PARAMS_KEY in value and len(value) != 1) or (
                PARAMS_KEY not in value and not all(isinstance(v, dict) for v in value.values())):
            raise ScenarioError(f'{path}: {key}: a section must hold exactly one key, '
                                f'{PARAMS_KEY} (or, for a namespace, the sections of its nodes)')
        if PARAMS_KEY not in value:
            _read_mapping(path, value, key, keys)
            continue
        parameters = value[PARAMS_KEY]
        if parameters is None:
            parameters = {}
        if not isinstance(parameters, dict):
            raise ScenarioError(f'{path}: {key}.{PARAMS_KEY}: expected a mapping')
        flat = flatten(parameters)
        if key in keys:
            flat = {**keys[key].parameters, **flat}
        keys[key] = SectionKey(key, flat, str(path))


def check_key(path, entry):
    """
    Refuse a key rcl would refuse, or one that names no node of the package.

    The node part must be a node of the package or ``*``, the namespace valid names (or
    ``/**``); a wildcard key may hold only parameters some node of the package has.

    """
    if entry.name != '/**':
        namespace, _, node = entry.name.rpartition('/')
        segments = namespace.split('/')[1:]
        if namespace != '/**' and not all(_SEGMENT.match(s) for s in segments):
            raise ScenarioError(f'{path}: {entry.key}: not a valid namespace {namespace!r} '
                                '(names of letters, digits and _, or /**)')
        if node != '*' and node not in NODE_NAMES:
            raise ScenarioError(
                f'{path}: {entry.key}: unknown node (known: {", ".join(NODE_NAMES)}, '
                'or the wildcards /** and /*)')
    if entry.wildcard:
        for name in entry.parameters:
            if name not in ROS_PARAMETERS and not any(name in t for t in TABLES.values()):
                raise ScenarioError(f'{path}: {entry.key}.{name}: unknown parameter (a '
                                    f'parameter of no node of the package)')


def load_scenario(path, namespace='/') -> Scenario:
    """
    Read a ROS 2 parameters file as the nodes in ``namespace`` get it.

    Parameters
    ----------
    path : str or Path
        The file: a mapping of node names (or namespaces, or the wildcards ``/**`` and
        ``/*``) to ``{ros__parameters: {...}}``.
    namespace : str
        The namespace of the nodes (``'/car1'`` for ``-r __ns:=/car1``).

    Raises
    ------
    ScenarioError
        The file is missing, is not YAML, a section is malformed, or a key names an unknown
        node; the message names the file and the key.

    """
    path = Path(path)
    keys = read_keys(path)
    for entry in keys:
        check_key(path, entry)
    sections = {node: resolve(keys, node, namespace) for node in NODE_NAMES
                if applying(keys, node, namespace)}
    return Scenario(path=path, sections=sections, namespace=namespace, keys=keys)
