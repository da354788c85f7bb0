# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Networks and their YAML netlists.

A netlist names the network's nodes (ground is implicit), their domain, and its elements::

    name: paper_fig3a
    domain: mechanical_translational      # default domain of the nodes
    nodes: [front, rear]                  # or a mapping node -> domain
    elements:
      - {name: body, kind: coupled_capacitance, nodes: [front, rear],
         matrix: [[500, 250], [250, 500]]}
      - {name: spring_front, kind: inductance, nodes: [front, ground], stiffness: 2000}
      - {name: damper_front, kind: conductance, nodes: [front, ground], damping: 10}
      - {name: road_front, kind: flow_source, nodes: [ground, front], input: F_road_front}

Value keys by kind: ``capacitance`` or ``mass``; ``matrix``; ``inductance`` or ``stiffness``
(L = 1/k); ``conductance``, ``damping`` (G = B) or ``resistance`` (G = 1/R); ``ratio`` for
transformers and gyrators (nodes ``[a1, b1, a2, b2]``); sources take an optional ``input``
name (default: the element's name). Every element may carry a ``description``.

"""

from pathlib import Path

from active_suspension.network.elements import (
    DOMAINS, Element, GROUND, GROUND_ALIASES, KINDS, NetworkError, SOURCE_KINDS)
import numpy as np
import yaml

_VALUE_KEYS = {
    'capacitance': {'capacitance': 1.0, 'mass': 1.0},
    'coupled_capacitance': {'matrix': None},
    'inductance': {'inductance': 'L', 'stiffness': 'k'},
    'conductance': {'conductance': 1.0, 'damping': 1.0, 'resistance': 'R'},
    'flow_source': {},
    'potential_source': {},
    'transformer': {'ratio': 1.0},
    'gyrator': {'ratio': 1.0},
}
_COMMON_KEYS = ('name', 'kind', 'nodes', 'description')


class Network:
    """
    A physical network: nodes with their domains, and elements.

    Parameters
    ----------
    name : str
        What the network models.
    nodes : dict or sequence
        Node name -> domain name, or node names (all of ``domain``). Ground is implicit.
    elements : sequence of Element
        The elements; their names must be unique and their nodes known.
    domain : str
        Default domain of the nodes.

    """

    def __init__(self, name, nodes, elements=(), domain='mechanical_translational'):
        self.name = name
        self.domain = _check_domain(domain, 'domain')
        if isinstance(nodes, dict):
            self.nodes = {str(n): _check_domain(d, f'nodes.{n}') for n, d in nodes.items()}
        else:
            self.nodes = {str(n): self.domain for n in nodes}
        for node in self.nodes:
            if node in GROUND_ALIASES:
                raise NetworkError(f'network {name!r}: {node!r} is the implicit ground node; '
                                   'do not list it')
        self.elements = []
        self._names = set()
        for element in elements:
            self.add(element)

    def add(self, element: Element):
        """Add an element; its name must be new and its nodes known."""
        if element.name in self._names:
            raise NetworkError(f'network {self.name!r}: duplicate element name '
                               f'{element.name!r}')
        for node in element.nodes:
            if node != GROUND and node not in self.nodes:
                raise NetworkError(f'element {element.name!r}: unknown node {node!r} '
                                   f'(nodes: {", ".join(self.nodes)}, ground)')
        self.elements.append(element)
        self._names.add(element.name)
        return element

    def element(self, name):
        """Return the element called ``name``."""
        for element in self.elements:
            if element.name == name:
                return element
        raise KeyError(name)

    @property
    def inputs(self):
        """Input names, in the order of the sources that take them (shared names once)."""
        names = []
        for element in self.elements:
            if element.kind in SOURCE_KINDS and element.input not in names:
                names.append(element.input)
        return names

    def domain_of(self, node):
        """Return the domain of ``node`` (ground takes the network's default domain)."""
        return self.nodes.get(node, self.domain)

    def to_dict(self):
        """Return the netlist as plain data (what :func:`network_from_dict` reads)."""
        elements = []
        for element in self.elements:
            entry = {'name': element.name, 'kind': element.kind, 'nodes': list(element.nodes)}
            if element.kind == 'coupled_capacitance':
                entry['matrix'] = np.asarray(element.value).tolist()
            elif element.kind in SOURCE_KINDS:
                entry['input'] = element.input
            else:
                entry[next(iter(_VALUE_KEYS[element.kind]))] = float(element.value)
            if element.meta.get('description'):
                entry['description'] = element.meta['description']
            elements.append(entry)
        nodes = dict(self.nodes)
        if all(d == self.domain for d in nodes.values()):
            nodes = list(nodes)
        return {'name': self.name, 'domain': self.domain, 'nodes': nodes, 'elements': elements}

    def to_yaml(self, path=None):
        """Write the netlist as YAML to ``path`` (and return the text)."""
        text = yaml.safe_dump(self.to_dict(), sort_keys=False, default_flow_style=None)
        if path is not None:
            Path(path).write_text(text)
        return text


def _check_domain(domain, key):
    if domain not in DOMAINS:
        raise NetworkError(f'{key}: unknown domain {domain!r} (known: {", ".join(DOMAINS)})')
    return domain


def load_netlist(path):
    """
    Read a YAML netlist file into a :class:`Network`.

    Raises
    ------
    NetworkError
        Naming the file, the key (``elements[2].stiffness``) and the problem.

    """
    path = Path(path)
    try:
        document = yaml.safe_load(path.read_text())
    except OSError as error:
        raise NetworkError(f'{path}: cannot read the netlist: {error.strerror}') from None
    except yaml.YAMLError as error:
        where = getattr(error, 'problem_mark', None) or getattr(error, 'context_mark', None)
        problem = getattr(error, 'problem', None) or str(error).splitlines()[0]
        place = f'line {where.line + 1}, column {where.column + 1}: ' if where else ''
        raise NetworkError(f'{path}: {place}not valid YAML: {problem}') from None
    return network_from_dict(document, source=str(path))


def network_from_dict(document, source='<netlist>'):
    """
    Build a :class:`Network` from netlist data (see the module docstring).

    Raises
    ------
    NetworkError
        Naming ``source``, the key and the problem.

    """
    if not isinstance(document, dict):
        raise NetworkError(f'{source}: a netlist is a mapping with name, nodes and elements')
    unknown = set(document) - {'name', 'domain', 'nodes', 'elements', 'description'}
    if unknown:
        raise NetworkError(f'{source}: {sorted(unknown)[0]}: unknown key (known: name, '
                           'domain, nodes, elements, description)')
    for key in ('nodes', 'elements'):
        if key not in document:
            raise NetworkError(f'{source}: {key}: missing')
    try:
        network = Network(str(document.get('name', Path(source).stem)),
                          _nodes(document['nodes'], source),
                          domain=document.get('domain', 'mechanical_translational'))
    except NetworkError as error:
        raise NetworkError(f'{source}: {error}') from None
    if not isinstance(document['elements'], list):
        raise NetworkError(f'{source}: elements: expected a list of elements')
    for index, entry in enumerate(document['elements']):
        where = f'{source}: elements[{index}]'
        if isinstance(entry, dict) and 'name' in entry:
            where += f' ({entry["name"]})'
        try:
            element = _element(entry, where)
            network.add(element)
        except NetworkError as error:
            message = str(error)
            if not message.startswith(source):
                message = f'{where}: {message}'
            raise NetworkError(message) from None
    return network


def _nodes(nodes, source):
    if isinstance(nodes, list):
        if not all(isinstance(n, str) for n in nodes):
            raise NetworkError(f'{source}: nodes: expected a list of node names')
        return nodes
    if isinstance(nodes, dict):
        return nodes
    raise NetworkError(f'{source}: nodes: expected a list of names or a mapping to domains')


def _element(entry, where):
    if not isinstance(entry, dict):
        raise NetworkError(f'{where}: expected a mapping with name, kind, nodes and a value')
    for key in ('name', 'kind', 'nodes'):
        if key not in entry:
            raise NetworkError(f'{where}.{key}: missing')
    name, kind, nodes = entry['name'], entry['kind'], entry['nodes']
    if kind not in KINDS:
        raise NetworkError(f'{where}.kind: unknown kind {kind!r} (known: {", ".join(KINDS)})')
    if not isinstance(nodes, list) or not all(isinstance(n, (str, int)) for n in nodes):
        raise NetworkError(f'{where}.nodes: expected a list of node names')
    allowed = _VALUE_KEYS[kind]
    extra_keys = ('input',) if kind in SOURCE_KINDS else ()
    for key in entry:
        if key not in _COMMON_KEYS and key not in allowed and key not in extra_keys:
            known = ', '.join(list(allowed) + list(extra_keys) + list(_COMMON_KEYS))
            raise NetworkError(f'{where}.{key}: unknown key for a {kind} (known: {known})')
    value = float('nan')
    if allowed:
        given = [k for k in allowed if k in entry]
        if len(given) != 1:
            raise NetworkError(f'{where}: give exactly one of {", ".join(allowed)}'
                               + ('' if given else ' (missing value)'))
        key = given[0]
        raw = entry[key]
        if kind == 'coupled_capacitance':
            value = _matrix(raw, f'{where}.{key}')
        else:
            value = _number(raw, f'{where}.{key}')
            if allowed[key] in ('k', 'R', 'L') and value <= 0.0:
                raise NetworkError(f'{where}.{key}: must be positive, got {value:g}')
            if allowed[key] in ('k', 'R'):
                value = 1.0 / value
    meta = {'description': entry['description']} if 'description' in entry else {}
    source_input = entry.get('input')
    if source_input is not None and not isinstance(source_input, str):
        raise NetworkError(f'{where}.input: expected an input name, got {source_input!r}')
    try:
        return Element(str(name), kind, tuple(str(n) for n in nodes), value,
                       input=source_input, meta=meta)
    except NetworkError as error:
        raise NetworkError(f'{where}: {error}') from None


def _number(raw, where):
    if isinstance(raw, bool) or not isinstance(raw, (int, float)):
        raise NetworkError(f'{where}: expected a number, got {raw!r}')
    return float(raw)


def _matrix(raw, where):
    if not isinstance(raw, list) or not all(isinstance(row, list) for row in raw):
        raise NetworkError(f'{where}: expected a list of rows')
    return np.array([[_number(v, where) for v in row] for row in raw])


__all__ = ['Network', 'load_netlist', 'network_from_dict', 'GROUND']
