# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Scenario files: one ROS 2 parameters file, one section per node.

The same file is given to ``ros2 run ... --ros-args --params-file FILE``, to the launch file
and to the offline simulator, so an offline run and a node-graph run of one file are the same
experiment. This module reads such a file without ROS and hands each node's section to the
parameter table that validates it.

"""

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict

from active_suspension.contract import node_names
from active_suspension.params import flatten, ParameterError, ParamTable
import yaml

#: The nodes a scenario file may configure, by node name: every node of the package
#: (docs/architecture.md, "The node graph").
NODE_NAMES = node_names()


class ScenarioError(ParameterError):
    """A scenario file that cannot be used: names the file, the key and the problem."""


@dataclass
class Scenario:
    """
    A parsed scenario file.

    Attributes
    ----------
    path : Path
        The file.
    sections : dict
        Node name -> flat parameter dict, as written in the file (not yet validated).

    """

    path: Path
    sections: Dict[str, Dict[str, Any]] = field(default_factory=dict)

    def raw(self, node: str):
        """Return the flat parameters written for ``node`` (empty when the file has no section)."""
        return dict(self.sections.get(node, {}))

    def params(self, table: ParamTable):
        """Return the validated parameters of ``table.node`` (file over defaults)."""
        try:
            return table.validate(self.raw(table.node), source=str(self.path))
        except ScenarioError:
            raise
        except ParameterError as error:
            raise ScenarioError(str(error)) from None

    def error(self, node: str, key: str, problem: str):
        """Make a :class:`ScenarioError` naming this file, ``node.key`` and the problem."""
        return ScenarioError(f'{self.path}: {node}.{key}: {problem}')


def yaml_problem(error):
    """
    Return a one-line description of a YAML syntax error: where and what.

    ``'line 3, column 7: not valid YAML: mapping values are not allowed here'``.

    """
    where = getattr(error, 'problem_mark', None) or getattr(error, 'context_mark', None)
    problem = getattr(error, 'problem', None) or str(error).splitlines()[0]
    place = f'line {where.line + 1}, column {where.column + 1}: ' if where is not None else ''
    return f'{place}not valid YAML: {problem}'


def load_scenario(path) -> Scenario:
    """
    Read a ROS 2 parameters file.

    Parameters
    ----------
    path : str or Path
        The file: a mapping of node names to ``{ros__parameters: {...}}``.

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
    if not isinstance(document, dict):
        raise ScenarioError(f'{path}: expected a mapping of node names to sections')
    scenario = Scenario(path=path)
    for node, section in document.items():
        name = str(node).lstrip('/')
        if name not in NODE_NAMES:
            raise ScenarioError(
                f'{path}: {node}: unknown node (known: {", ".join(NODE_NAMES)})')
        if not isinstance(section, dict) or set(section) != {'ros__parameters'}:
            raise ScenarioError(f'{path}: {node}: a section must hold exactly one key, '
                                'ros__parameters')
        parameters = section['ros__parameters']
        if parameters is None:
            parameters = {}
        if not isinstance(parameters, dict):
            raise ScenarioError(f'{path}: {node}.ros__parameters: expected a mapping')
        scenario.sections[name] = flatten(parameters)
    return scenario
