# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Parameter tables: the single source of every node's parameters.

A node declares its ROS parameters from its table, the offline simulator validates the
scenario file's section with the same table, and the README's parameter tables are
generated from it (a test fails when they drift apart). Plain Python, no rclpy.

Parameter names are the flat ROS names; a nested mapping in a parameters file
(``pulse: {amplitude: 0.05}``) is the parameter ``pulse.amplitude``.

"""

from dataclasses import dataclass
import math
from typing import Any, Mapping, Optional, Sequence, Tuple


class ParameterError(ValueError):
    """A parameter value, or a parameters file, that cannot be used; names what is wrong."""


_TYPE_NAMES = {bool: 'bool', int: 'int', float: 'float', str: 'string', list: 'float[]'}


@dataclass(frozen=True)
class Param:
    """
    One parameter of a node.

    Parameters
    ----------
    name : str
        Flat ROS parameter name (``'pulse.amplitude'``).
    type : type
        ``float``, ``int``, ``bool``, ``str`` or ``list`` (a list of floats).
    default : object
        Value when the parameter is not given.
    description : str
        What it is, with its unit in brackets (``'[m]'``).
    min, max : float, optional
        Inclusive numeric range (for a list, the range of every element).
    choices : tuple of str, optional
        Allowed values of a string parameter.
    read_only : bool
        True where a change at run time makes no sense (rates, model structure).

    """

    name: str
    type: type  # noqa: A003 - the ROS word
    default: Any
    description: str
    min: Optional[float] = None  # noqa: A003
    max: Optional[float] = None  # noqa: A003
    choices: Optional[Tuple[str, ...]] = None
    read_only: bool = False

    @property
    def type_name(self):
        """Name of the ROS parameter type (``'float'``, ``'string'``, ...)."""
        return _TYPE_NAMES[self.type]

    def range_text(self):
        """Range or choices as README text (``'[0, 100]'``, ``'pulse, sine'``)."""
        if self.choices:
            return ', '.join(self.choices)
        if self.min is None and self.max is None:
            return ''
        low = '-inf' if self.min is None else _fmt(self.min)
        high = 'inf' if self.max is None else _fmt(self.max)
        return f'[{low}, {high}]'

    def check(self, value):
        """
        Return ``value`` converted to this parameter's type, or raise.

        Raises
        ------
        ParameterError
            With the reason only (the caller adds file and key): wrong type, not finite,
            out of range, not one of the choices.

        """
        if self.type is float:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(f'expected a number, got {value!r}')
            value = float(value)
            self._check_number(value)
        elif self.type is int:
            if isinstance(value, bool) or not isinstance(value, int):
                raise ParameterError(f'expected an integer, got {value!r}')
            self._check_number(value)
        elif self.type is bool:
            if not isinstance(value, bool):
                raise ParameterError(f'expected true or false, got {value!r}')
        elif self.type is str:
            if not isinstance(value, str):
                raise ParameterError(f'expected a string, got {value!r}')
            if self.choices and value not in self.choices:
                raise ParameterError(
                    f'{value!r} is not one of: {", ".join(self.choices)}')
        elif self.type is list:
            if not isinstance(value, (list, tuple)) or any(
                    isinstance(v, bool) or not isinstance(v, (int, float)) for v in value):
                raise ParameterError(f'expected a list of numbers, got {value!r}')
            value = [float(v) for v in value]
            for element in value:
                self._check_number(element)
        return value

    def _check_number(self, value):
        if not math.isfinite(value):
            raise ParameterError(f'{value!r} is not finite')
        if self.min is not None and value < self.min:
            raise ParameterError(f'{exact(value)} is below the minimum {exact(self.min)}')
        if self.max is not None and value > self.max:
            raise ParameterError(f'{exact(value)} is above the maximum {exact(self.max)}')


def _fmt(number):
    return f'{number:g}'


def exact(number):
    """
    Return a number as given, every digit it has (``10.000001``; ``10`` for ``10.0``).

    A refusal must show the value as sent: ``10.000001`` is above the maximum 10, which
    ``'%g'`` would print as ``10``.

    """
    text = repr(number)
    return text[:-2] if text.endswith('.0') else text


class ParamTable:
    """
    The parameters of one node, in declaration order.

    Parameters
    ----------
    node : str
        The node's name (the section of a scenario file).
    params : sequence of Param
        Its parameters; names must be unique.

    """

    def __init__(self, node: str, params: Sequence[Param]):
        self.node = node
        self.params = tuple(params)
        self._by_name = {p.name: p for p in self.params}
        if len(self._by_name) != len(self.params):
            raise ValueError(f'duplicate parameter names in the table of {node}')

    def __iter__(self):
        return iter(self.params)

    def __getitem__(self, name):
        return self._by_name[name]

    def __contains__(self, name):
        return name in self._by_name

    def defaults(self):
        """All defaults as a flat dict."""
        return {p.name: p.default for p in self.params}

    def validate(self, values: Mapping[str, Any], source: str = '<parameters>'):
        """
        Return the complete, checked flat parameter dict: ``values`` over the defaults.

        Parameters
        ----------
        values : mapping
            Flat parameter names to values (use :func:`flatten` on a nested section).
        source : str
            Where the values come from, for messages (a file name).

        Raises
        ------
        ParameterError
            Naming the source, the node, the key and the problem; unknown keys included.

        """
        checked = self.defaults()
        for key, value in values.items():
            if key in ('use_sim_time',):
                continue
            if key not in self._by_name:
                raise ParameterError(
                    f'{source}: {self.node}.{key}: unknown parameter '
                    f'(known: {", ".join(sorted(self._by_name))})')
            try:
                checked[key] = self._by_name[key].check(value)
            except ParameterError as error:
                raise ParameterError(f'{source}: {self.node}.{key}: {error}') from None
        return checked

    def markdown(self):
        """Return the README table of this node's parameters."""
        lines = ['| parameter | type | default | range | read-only | description |',
                 '|---|---|---|---|---|---|']
        for p in self.params:
            default = p.default
            if isinstance(default, bool):
                default = str(default).lower()
            elif isinstance(default, str):
                default = f"'{default}'" if default else "''"
            lines.append(f'| `{p.name}` | {p.type_name} | `{default}` | {p.range_text()} | '
                         f'{"yes" if p.read_only else ""} | {p.description} |')
        return '\n'.join(lines)


def flatten(section: Mapping[str, Any], prefix: str = ''):
    """
    Flatten a nested parameter mapping to ROS parameter names joined with dots.

    ``{'pulse': {'amplitude': 0.05}}`` becomes ``{'pulse.amplitude': 0.05}``.

    """
    flat = {}
    for key, value in section.items():
        name = f'{prefix}{key}'
        if isinstance(value, Mapping):
            flat.update(flatten(value, name + '.'))
        else:
            flat[name] = value
    return flat
