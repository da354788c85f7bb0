# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
What a study varies, and its points, each checked before anything runs.

A study is a scenario file and a list of variations, one per parameter ``NODE.KEY`` of a
node section (``road_profile``, ``suspension_plant``, ``bump_estimator``,
``suspension_controller``). A variation's values are written

==============  ===============================================================
``a,b,c``       a list (``passive,skyhook``, ``10,20``); one value: fixed
``a:b:s``       a range from a by s, b included when it falls on the grid
``a..b``        the integers from a to b, both included (seeds: ``0..49``)
``a:b``         an interval, sampled (``--sample N``: Sobol or random, seeded)
==============  ===============================================================

The points are the full factorial of the lists and ranges (the first variation slowest),
each crossed with the N samples of the intervals. Every value is checked with the node's
parameter table, then every point as a whole as ``suspension simulate`` would (its sections,
their consistency, delays in whole steps); a bad one is refused with one line naming the
key and the problem (:class:`StudyError`, exit code 2). A point's key is a hash of its full
scenario: the four sections, defaults included, and the mode.

"""

from dataclasses import dataclass, field
import difflib
import hashlib
import itertools
import json
import math
from pathlib import Path
import re
from typing import Dict, List, Optional, Tuple
import warnings

from active_suspension.control.delay import DelayError
from active_suspension.control.parameters import CONTROLLER_PARAMS, ESTIMATOR_PARAMS
from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.params import flatten, ParameterError
from active_suspension.road import ROAD_PROFILE_PARAMS
from active_suspension.scenario import load_scenario, Scenario, yaml_problem
from active_suspension.sim.closed_loop import LoopConfig
from active_suspension.sim.offline import check_consistency
import numpy as np
import yaml

#: The sections a study can vary, by node name: the nodes of an offline run.
SECTIONS = {table.node: table for table in (ROAD_PROFILE_PARAMS, PLANT_PARAMS,
                                            ESTIMATOR_PARAMS, CONTROLLER_PARAMS)}
#: The key of the control law; its value ``passive`` makes a point a passive run.
LAW_KEY = 'suspension_controller.law'
SAMPLERS = ('sobol', 'random')


class StudyError(ParameterError):
    """A study that cannot run: one line naming the key (or the file) and the problem."""


@dataclass(frozen=True)
class Variation:
    """
    One varied parameter.

    Attributes
    ----------
    key : str
        ``NODE.PARAMETER`` (``'road_profile.speed'``).
    text : str
        The values as written, for messages.
    values : tuple
        The values of a list or range, checked and converted to the parameter's type;
        empty for an interval.
    interval : tuple of two numbers, optional
        ``(low, high)`` of an interval to sample.

    """

    key: str
    text: str
    values: tuple = ()
    interval: Optional[Tuple[float, float]] = None

    @property
    def node(self):
        """Return the node: the section the parameter is in."""
        return self.key.split('.', 1)[0]

    @property
    def name(self):
        """Return the parameter's name in its node's table."""
        return self.key.split('.', 1)[1]


@dataclass
class StudySpec:
    """
    A study as given: the scenario file, the variations, the sampling.

    Attributes
    ----------
    scenario : Path
        The scenario file.
    variations : list of Variation
        In the order given (the first one varies slowest).
    sample : int
        Samples of the intervals (0: no intervals).
    sampler : str
        ``'sobol'`` (scrambled, scipy.stats.qmc) or ``'random'`` (numpy), seeded.
    seed : int
        Seed of the sampler.

    """

    scenario: Path
    variations: List[Variation] = field(default_factory=list)
    sample: int = 0
    sampler: str = 'sobol'
    seed: int = 0

    @property
    def keys(self):
        """Return the varied keys, in order."""
        return [variation.key for variation in self.variations]

    def describe(self):
        """Return the study as JSON-ready data (``study.json``)."""
        return {'scenario': str(self.scenario),
                'vary': {v.key: v.text for v in self.variations},
                'sample': self.sample, 'sampler': self.sampler, 'seed': self.seed}


@dataclass(frozen=True)
class Point:
    """
    One point of a study.

    Attributes
    ----------
    index : int
        Its row in the study's table.
    values : dict
        Varied key -> value.
    overrides : dict
        Node -> {parameter: value}, over the scenario file (``simulate(..., overrides)``).
    mode : str
        ``'passive'`` when the law is ``passive`` or the controller's ``active`` is false
        (the passive run, as ``suspension simulate --mode passive``), else ``'active'``.
    key : str
        Hash of the point's full scenario: its four sections (defaults included) and mode.
    steps : int
        Steps of its run, for the cost of a batch.
    group : tuple
        ``(mode, law, estimator method)``: the points a batch takes together.

    """

    index: int
    values: Dict[str, object]
    overrides: Dict[str, Dict[str, object]]
    mode: str
    key: str
    steps: int
    group: tuple = ()


def _check(key, text, value, table, name):
    try:
        return table[name].check(value)
    except ParameterError as error:
        raise StudyError(f'study: {key}={text}: {error}') from None


def parameter_of(key):
    """
    Return ``(table, name)`` of a varied key ``NODE.PARAMETER``, or refuse it.

    Raises
    ------
    StudyError
        For a key without a node, an unknown node or an unknown parameter.

    """
    node, _, name = key.partition('.')
    if not name:
        raise StudyError(f'study: {key}: expected NODE.PARAMETER '
                         f'(a node of: {", ".join(SECTIONS)})')
    if node not in SECTIONS:
        raise StudyError(f'study: {key}: unknown node {node!r} (known: {", ".join(SECTIONS)})')
    table = SECTIONS[node]
    if name not in table:
        names = [p.name for p in table]
        close = difflib.get_close_matches(name, names, n=3)
        hint = f'did you mean {", ".join(close)}?' if close else f'known: {", ".join(names)}'
        raise StudyError(f'study: {key}: unknown parameter of {node} ({hint})')
    return table, name


def scalar(text):
    """Read one value as written on a command line: an int, a float, true/false, a string."""
    text = text.strip()
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    lowered = text.lower()
    if lowered in ('true', 'false'):
        return lowered == 'true'
    return text


def _number(key, text, part):
    value = scalar(part)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not math.isfinite(value):
        raise StudyError(f'study: {key}={text}: {part.strip()!r} is not a number')
    return value


_INTEGERS = re.compile(r'^\s*([-+]?\d+)\s*\.\.\s*([-+]?\d+)\s*$')
_RANGE = re.compile(r'^[^,\[]*:[^,\[]*$')


def variation(key, written):
    """
    Read the values of one varied key (a ``--vary`` text, or a study file's value).

    Parameters
    ----------
    key : str
        ``NODE.PARAMETER``.
    written : str, list or scalar
        ``'a,b,c'``, ``'a:b:s'``, ``'a..b'``, ``'a:b'`` (see the module), a list of
        values, or one value.

    Raises
    ------
    StudyError
        For an unknown key, a malformed or empty range or list, a value of the wrong type
        or out of range.

    """
    table, name = parameter_of(key)
    if isinstance(written, (list, tuple)):
        text = json.dumps(list(written))
        items = list(written)
    elif isinstance(written, str):
        text = written.strip()
        items = _parse_text(key, text, numeric=table[name].type in (int, float))
    else:
        text = json.dumps(written)
        items = [written]
    if isinstance(items, tuple):          # an interval
        low, high = (_check(key, text, v, table, name) for v in items)
        if not low < high:
            raise StudyError(f'study: {key}={text}: empty interval (low must be below high)')
        return Variation(key, text, interval=(low, high))
    if not items:
        raise StudyError(f'study: {key}={text or "(nothing)"}: empty grid, no values')
    return Variation(key, text, tuple(_check(key, text, v, table, name) for v in items))


def _parse_text(key, text, numeric):
    """Return the list of values of a text, or ``(low, high)`` for an interval."""
    if text.startswith('['):
        try:
            items = yaml.load(text, Loader=StudyLoader)
        except yaml.YAMLError as error:
            raise StudyError(f'study: {key}={text}: {yaml_problem(error)}') from None
        if not isinstance(items, list):
            raise StudyError(f'study: {key}={text}: expected a list')
        return items
    match = _INTEGERS.match(text) if numeric else None
    if match:
        low, high = int(match.group(1)), int(match.group(2))
        return list(range(low, high + 1))
    if numeric and _RANGE.match(text):
        parts = text.split(':')
        if len(parts) == 2:
            return tuple(_number(key, text, part) for part in parts)
        if len(parts) != 3:
            raise StudyError(f'study: {key}={text}: a range is start:stop:step')
        start, stop, step = (_number(key, text, part) for part in parts)
        if step <= 0:
            raise StudyError(f'study: {key}={text}: the step must be positive')
        if start > stop:
            raise StudyError(f'study: {key}={text}: empty grid (start above stop)')
        count = int(math.floor((stop - start) / step * (1 + 1e-12) + 1e-9)) + 1
        if all(isinstance(v, int) for v in (start, stop, step)):
            return [start + k * step for k in range(count)]
        return [float(f'{start + k * step:.12g}') for k in range(count)]
    if not text:
        return []
    items = [part.strip() for part in text.split(',')]
    if any(not part for part in items):
        raise StudyError(f'study: {key}={text}: an empty value in the list')
    return [scalar(part) for part in items]


class StudyLoader(yaml.SafeLoader):
    """
    YAML for study files: numbers as written, ``10:30:5`` stays a string.

    PyYAML (YAML 1.1) reads ``10:30`` as the base-60 integer 630 and ``1e-3`` as a string;
    a study file means the range and the number.

    """


StudyLoader.yaml_implicit_resolvers = {
    first: [(tag, regexp) for tag, regexp in resolvers
            if tag not in ('tag:yaml.org,2002:int', 'tag:yaml.org,2002:float')]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()}
StudyLoader.add_implicit_resolver(
    'tag:yaml.org,2002:int', re.compile(r'^[-+]?(0|[1-9][0-9]*)$'), list('-+0123456789'))
StudyLoader.add_implicit_resolver(
    'tag:yaml.org,2002:float',
    re.compile(r'^[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?$|^[-+]?\.(inf|Inf)$'
               r'|^\.(nan|NaN)$'), list('-+0123456789.'))


def load_study_file(path):
    """
    Read a study file: ``scenario``, ``vary`` and optionally ``sample``.

    ``scenario`` is relative to the study file; ``vary`` maps ``NODE.PARAMETER`` (or a node
    to a mapping of its parameters) to values as in :func:`variation`; ``sample`` is a
    count or ``{count, method, seed}``.

    Returns
    -------
    dict
        ``scenario`` (Path or None), ``vary`` (key -> written values, in order),
        ``sample``, ``sampler``, ``seed`` (absent when the file does not say).

    Raises
    ------
    StudyError
        Naming the file and the key.

    """
    path = Path(path)
    try:
        document = yaml.load(path.read_text(), Loader=StudyLoader)
    except OSError as error:
        raise StudyError(f'{path}: cannot read the study file: {error.strerror}') from None
    except yaml.YAMLError as error:
        raise StudyError(f'{path}: {yaml_problem(error)}') from None
    if not isinstance(document, dict):
        raise StudyError(f'{path}: expected a mapping with scenario and vary')
    unknown = sorted(set(document) - {'scenario', 'vary', 'sample'})
    if unknown:
        raise StudyError(f'{path}: {unknown[0]}: unknown key (known: scenario, vary, sample)')
    study = {'vary': {}}
    if document.get('scenario') is not None:
        study['scenario'] = path.parent / str(document['scenario'])
    vary = document.get('vary') or {}
    if not isinstance(vary, dict):
        raise StudyError(f'{path}: vary: expected a mapping of NODE.PARAMETER to values')
    for key, values in vary.items():
        if isinstance(values, dict):      # a node and its parameters, nested
            for name, inner in flatten(values).items():
                study['vary'][f'{key}.{name}'] = inner
        else:
            study['vary'][str(key)] = values
    sample = document.get('sample')
    if isinstance(sample, dict):
        extra = sorted(set(sample) - {'count', 'method', 'seed'})
        if extra:
            raise StudyError(f'{path}: sample.{extra[0]}: unknown key (known: count, method, '
                             'seed)')
        study.update({name: sample[key] for key, name in
                      (('count', 'sample'), ('method', 'sampler'), ('seed', 'seed'))
                      if key in sample})
    elif sample is not None:
        study['sample'] = sample
    return study


def make_spec(scenario, vary, sample=0, sampler='sobol', seed=0):
    """
    Build and check a :class:`StudySpec`.

    Parameters
    ----------
    scenario : path
        The scenario file (checked when the points are built).
    vary : sequence of (key, written values)
        In order; a key given twice is refused.
    sample, sampler, seed
        The sampling of the intervals.

    Raises
    ------
    StudyError
        For a bad variation, an interval without ``sample`` or the other way round.

    """
    for name, value in (('sample', sample), ('seed', seed)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise StudyError(f'study: {name}: expected a whole number >= 0, got {value!r}')
    if sampler not in SAMPLERS:
        raise StudyError(f'study: sampler: {sampler!r} is not one of: {", ".join(SAMPLERS)}')
    variations, seen = [], set()
    for key, written in vary:
        if key in seen:
            raise StudyError(f'study: {key}: given twice')
        seen.add(key)
        variations.append(variation(key, written))
    intervals = [v for v in variations if v.interval is not None]
    if intervals and not sample:
        raise StudyError(f'study: {intervals[0].key}={intervals[0].text}: an interval is '
                         'sampled: give --sample N (or a step, start:stop:step)')
    if sample and not intervals:
        raise StudyError('study: sample: nothing to sample (no interval low:high given)')
    return StudySpec(Path(scenario), variations, sample, sampler, seed)


def assignments(spec: StudySpec):
    """
    Return the varied values of every point: a list of {key: value}, in table order.

    The full factorial of the lists and ranges (the first variation slowest), each with
    every sample of the intervals.

    """
    grid = [v for v in spec.variations if v.interval is None]
    intervals = [v for v in spec.variations if v.interval is not None]
    samples = [{}]
    if intervals:
        unit = _unit_samples(spec, len(intervals))
        samples = [{v.key: _scale(v, u[j]) for j, v in enumerate(intervals)} for u in unit]
    points = []
    for combination in itertools.product(*(v.values for v in grid)):
        fixed = dict(zip((v.key for v in grid), combination))
        for sample in samples:
            values = {**fixed, **sample}
            points.append({key: values[key] for key in spec.keys})
    return points


def _unit_samples(spec, dimensions):
    if spec.sampler == 'random':
        return np.random.default_rng(spec.seed).random((spec.sample, dimensions))
    from scipy.stats import qmc
    with warnings.catch_warnings():       # balance is best for a power of two; any N works
        warnings.simplefilter('ignore', UserWarning)
        return qmc.Sobol(dimensions, scramble=True, seed=spec.seed).random(spec.sample)


def _scale(variation_, u):
    table, name = parameter_of(variation_.key)
    low, high = variation_.interval
    if table[name].type is int:
        return int(min(high, low + math.floor(u * (high - low + 1))))
    return float(low + u * (high - low))


def mode_of(controller):
    """Return the mode of a point from its validated controller section."""
    return 'passive' if controller['law'] == 'passive' or not controller['active'] else 'active'


def section_digest(params):
    """Return the hash of one validated section (parameter -> value)."""
    text = json.dumps(params, sort_keys=True, separators=(',', ':'))
    return hashlib.sha256(text.encode()).hexdigest()


def point_key(sections, mode):
    """Return the hash of a full scenario: its validated sections (node -> params) and mode."""
    return _key({node: section_digest(params) for node, params in sections.items()}, mode)


def _key(digests, mode):
    text = ';'.join([f'mode={mode}'] + [f'{node}={digests[node]}' for node in sorted(digests)])
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def build_points(scenario: Scenario, values_list):
    """
    Check every point of a study against the parameter tables; return the :class:`Point` s.

    A section is validated once per distinct set of values it is given, and the delays once
    per distinct plant, estimator and controller (100,000 points of a grid in seconds).

    Parameters
    ----------
    scenario : Scenario
        The scenario file, loaded.
    values_list : list of dict
        The varied values of each point (:func:`assignments`). A point that does not give
        a key that others give (a sweep's passive reference) shows its scenario's value.

    Raises
    ------
    StudyError
        Naming the point, the key and the problem, for the first point that would not run.

    """
    checker = _Checker(scenario)
    shown_keys = list(dict.fromkeys(key for values in values_list for key in values))
    points = []
    for index, values in enumerate(values_list):
        overrides = {}
        for key, value in values.items():
            node, _, name = key.partition('.')
            overrides.setdefault(node, {})[name] = value
        sections, digests = checker.point(overrides, values)
        plant, controller = sections['suspension_plant'], sections['suspension_controller']
        mode = mode_of(controller)
        steps = int(round(plant['duration'] * plant['rate_hz'])) + 1
        shown = {key: sections[key.split('.', 1)[0]][key.split('.', 1)[1]]
                 for key in shown_keys}
        group = (mode, controller['law'], sections['bump_estimator']['method'])
        points.append(Point(index, shown, overrides, mode, _key(digests, mode), steps,
                            group if mode == 'active' else (mode,)))
    return points


def _where(values):
    if not values:
        return 'the scenario'
    return 'study point ' + ', '.join(f'{key}={value}' for key, value in values.items())


class _Checker:
    """Validates the sections of points and their agreement, each distinct one once."""

    def __init__(self, scenario):
        self.scenario = scenario
        self.base = {node: scenario.raw(node) for node in SECTIONS}
        self.sections = {}      # (node, values as JSON) -> (validated, digest)
        self.checked = set()    # digests of (plant, estimator, controller) checked, and roads
        self.plain = {node: self.section(node, {}, None) for node in SECTIONS}

    def section(self, node, changed, values):
        key = (node, tuple(sorted((name, type(v).__name__, tuple(v) if isinstance(v, list)
                                   else v) for name, v in changed.items())))
        if key not in self.sections:
            try:
                params = SECTIONS[node].validate({**self.base[node], **changed},
                                                 source=str(self.scenario.path))
            except ParameterError as error:
                raise StudyError(f'{_where(values)}: {error}') from None
            self.sections[key] = (params, section_digest(params))
        return self.sections[key]

    def point(self, overrides, values):
        """Return (sections, digests) of a point, or raise naming the point."""
        found = dict(self.plain)
        for node, changed in overrides.items():
            found[node] = self.section(node, changed, values)
        sections = {node: entry[0] for node, entry in found.items()}
        digests = {node: entry[1] for node, entry in found.items()}
        road, plant = sections['road_profile'], sections['suspension_plant']
        loop = (digests['suspension_plant'], digests['bump_estimator'],
                digests['suspension_controller'])
        agreement = (road['wheelbase'], road['speed_source'], digests['suspension_plant'])
        if loop not in self.checked or agreement not in self.checked:
            try:
                check_consistency(self.scenario, road, plant)
                LoopConfig.from_params(1.0 / plant['rate_hz'], plant, sections['bump_estimator'],
                                       sections['suspension_controller'],
                                       source=str(self.scenario.path))
            except (ParameterError, DelayError) as error:
                raise StudyError(f'{_where(values)}: {error}') from None
            self.checked.update((loop, agreement))
        return sections, digests


def load(spec: StudySpec):
    """
    Load the scenario of a spec and build its points.

    Returns
    -------
    (Scenario, list of Point)

    Raises
    ------
    StudyError
        For a scenario file that does not load or a point that would not run.

    """
    try:
        scenario = load_scenario(spec.scenario)
    except ParameterError as error:
        raise StudyError(str(error)) from None
    return scenario, build_points(scenario, assignments(spec))
