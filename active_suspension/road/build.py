# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The road profile types: each registered with its builder and its parameter group.

A type is one :class:`~active_suspension.road.profiles.RoadProfile` (in
:mod:`active_suspension.road.profiles`) and its registration here, :func:`register_profile`:
its name (the road_profile node's ``profile`` parameter), the builder that makes it from
the node's flat parameters, and the parameters of its group (``pulse.*``). The node's
parameter table (:mod:`active_suspension.road.parameters`), the README generated from it
and :func:`build_profile` take every type from :data:`PROFILE_TYPES`. Plain Python, no ROS.

"""

from dataclasses import dataclass
from typing import Callable, Tuple

from active_suspension.params import Param, ParameterError
from active_suspension.road import profiles
from active_suspension.road.files import load_csv_profile, load_opencrg_profile
from active_suspension.road.iso8608 import Iso8608Road, ROAD_CLASSES

LENGTH_MIN = 1e-3  # [m] shortest bump, ramp, wavelength or sweep
DISTANCE_LIMIT = 1e7  # [m] largest distance a parameter may give
HEIGHT_LIMIT = 1.0  # [m] largest bump height, step or amplitude


@dataclass(frozen=True)
class ProfileType:
    """
    The registration of a road profile type.

    Attributes
    ----------
    name : str
        The value of the ``profile`` parameter.
    build : callable
        ``build(params) -> RoadProfile`` from the node's complete, validated parameters.
    parameters : tuple of Param
        Its parameter group: the ``<name>.*`` parameters of the road_profile table.
    segment : bool
        Whether it may be a segment of a ``composite`` road.

    """

    name: str
    build: Callable
    parameters: Tuple[Param, ...] = ()
    segment: bool = True


#: Every road profile type by name, in registration order (the order of their parameter
#: groups in the road_profile table).
PROFILE_TYPES = {}


def register_profile(name, build, parameters=(), segment=True):
    """
    Register the road profile type ``name`` (see :class:`ProfileType`); return it.

    Raises
    ------
    ValueError
        A name registered twice, or a parameter outside the type's group (naming it).

    """
    if name in PROFILE_TYPES:
        raise ValueError(f'profile {name!r}: registered twice')
    for param in parameters:
        if not param.name.startswith(name + '.'):
            raise ValueError(f'profile {name!r}: parameter {param.name!r} is not in its '
                             f'group {name}.*')
    PROFILE_TYPES[name] = ProfileType(name, build, tuple(parameters), segment)
    return PROFILE_TYPES[name]


def build_profile(kind, params):
    """
    Return the road profile of type ``kind`` from complete, validated parameters.

    Raises
    ------
    ParameterError
        ``'profile: unknown profile type ...'``, or what the type's builder refuses.

    """
    if kind not in PROFILE_TYPES:
        raise ParameterError(f'profile: unknown profile type {kind!r} '
                             f'(known: {", ".join(PROFILE_TYPES)})')
    return PROFILE_TYPES[kind].build(params)


register_profile('flat', lambda p: profiles.Flat())

register_profile('pulse', lambda p: profiles.Pulse(
    p['pulse.amplitude'], p['pulse.length'], p['pulse.start_distance']), [
    Param('pulse.amplitude', float, 0.05,
          'Height of the rectangular bump; negative for a dip [m]',
          min=-HEIGHT_LIMIT, max=HEIGHT_LIMIT),
    Param('pulse.length', float, 1.0, 'Length of the rectangular bump [m]',
          min=LENGTH_MIN, max=DISTANCE_LIMIT),
    Param('pulse.start_distance', float, 1.0, 'Distance where the bump starts [m]',
          min=-DISTANCE_LIMIT, max=DISTANCE_LIMIT),
])

register_profile('haversine', lambda p: profiles.Haversine(
    p['haversine.amplitude'], p['haversine.length'], p['haversine.start_distance']), [
    Param('haversine.amplitude', float, 0.05,
          'Peak height of the (1 - cos) bump; negative for a dip [m]',
          min=-HEIGHT_LIMIT, max=HEIGHT_LIMIT),
    Param('haversine.length', float, 1.0, 'Length of the (1 - cos) bump [m]',
          min=LENGTH_MIN, max=DISTANCE_LIMIT),
    Param('haversine.start_distance', float, 1.0, 'Distance where the bump starts [m]',
          min=-DISTANCE_LIMIT, max=DISTANCE_LIMIT),
])

register_profile('trapezoid', lambda p: profiles.Trapezoid(
    p['trapezoid.height'], p['trapezoid.ramp_length'], p['trapezoid.plateau_length'],
    p['trapezoid.start_distance']), [
    Param('trapezoid.height', float, 0.075,
          'Plateau height of the speed table (ITE 22 ft table: 3-3.5 in) [m]',
          min=-HEIGHT_LIMIT, max=HEIGHT_LIMIT),
    Param('trapezoid.ramp_length', float, 1.8,
          'Length of each straight ramp (ITE 22 ft table: 6 ft) [m]',
          min=0.01, max=1000.0),
    Param('trapezoid.plateau_length', float, 3.0,
          'Length of the flat top (ITE 22 ft table: 10 ft); 0 for a triangular hump [m]',
          min=0.0, max=1000.0),
    Param('trapezoid.start_distance', float, 1.0, 'Distance where the up ramp starts [m]',
          min=-DISTANCE_LIMIT, max=DISTANCE_LIMIT),
])

register_profile('pothole', lambda p: profiles.pothole(
    p['pothole.depth'], p['pothole.length'], p['pothole.start_distance']), [
    Param('pothole.depth', float, 0.05, 'Depth of the haversine-shaped hole [m]',
          min=0.0, max=HEIGHT_LIMIT),
    Param('pothole.length', float, 0.6, 'Length of the hole along the road [m]',
          min=LENGTH_MIN, max=1000.0),
    Param('pothole.start_distance', float, 1.0, 'Distance where the hole starts [m]',
          min=-DISTANCE_LIMIT, max=DISTANCE_LIMIT),
])

register_profile('step', lambda p: profiles.Step(p['step.height'], p['step.start_distance']), [
    Param('step.height', float, 0.05, 'Height of the step; negative for a step down [m]',
          min=-HEIGHT_LIMIT, max=HEIGHT_LIMIT),
    Param('step.start_distance', float, 1.0, 'Distance of the step [m]',
          min=-DISTANCE_LIMIT, max=DISTANCE_LIMIT),
])

register_profile('sine', lambda p: profiles.Sine(
    p['sine.amplitude'], p['sine.wavelength'], p['sine.start_distance']), [
    Param('sine.amplitude', float, 0.01, 'Amplitude of the sinusoidal road [m]',
          min=0.0, max=HEIGHT_LIMIT),
    Param('sine.wavelength', float, 10.0,
          'Wavelength; the excitation is speed / wavelength [m]',
          min=LENGTH_MIN, max=DISTANCE_LIMIT),
    Param('sine.start_distance', float, 0.0, 'Distance where the undulation starts [m]',
          min=-DISTANCE_LIMIT, max=DISTANCE_LIMIT),
])

register_profile('chirp', lambda p: profiles.Chirp(
    p['chirp.amplitude'], p['chirp.start_frequency'], p['chirp.end_frequency'],
    p['chirp.length'], p['chirp.start_distance']), [
    Param('chirp.amplitude', float, 0.01, 'Amplitude of the swept sine [m]',
          min=0.0, max=HEIGHT_LIMIT),
    Param('chirp.start_frequency', float, 0.05,
          'Spatial frequency at the start of the sweep [cycles/m]', min=0.0, max=100.0),
    Param('chirp.end_frequency', float, 2.0,
          'Spatial frequency at the end of the sweep [cycles/m]', min=0.0, max=100.0),
    Param('chirp.length', float, 200.0, 'Length of the sweep [m]',
          min=LENGTH_MIN, max=DISTANCE_LIMIT),
    Param('chirp.start_distance', float, 0.0, 'Distance where the sweep starts [m]',
          min=-DISTANCE_LIMIT, max=DISTANCE_LIMIT),
])


def _iso8608(params):
    if params['iso8608.max_frequency'] <= params['iso8608.min_frequency']:
        raise ParameterError(
            f'iso8608.max_frequency: {params["iso8608.max_frequency"]:g} cycles/m must be '
            f'above iso8608.min_frequency, {params["iso8608.min_frequency"]:g} cycles/m')
    return Iso8608Road(params['iso8608.road_class'], params['iso8608.seed'],
                       params['iso8608.min_frequency'], params['iso8608.max_frequency'],
                       params['iso8608.frequency_count'], params['iso8608.start_distance'])


register_profile('iso8608', _iso8608, [
    Param('iso8608.road_class', str, 'C',
          'ISO 8608 road class, A (very good) to H (very poor)', choices=ROAD_CLASSES),
    Param('iso8608.seed', int, 0, 'Seed of the random road; the same seed, the same road',
          min=0, max=2 ** 31 - 1),
    Param('iso8608.min_frequency', float, 0.011,
          'Lowest spatial frequency of the road [cycles/m]', min=1e-4, max=100.0),
    Param('iso8608.max_frequency', float, 2.83,
          'Highest spatial frequency of the road [cycles/m]', min=1e-4, max=100.0),
    Param('iso8608.frequency_count', int, 1000,
          'Number of sinusoids; resolution (max - min) / count [cycles/m]',
          min=1, max=100000),
    Param('iso8608.start_distance', float, 0.0,
          'Distance where the random road starts, at zero height; flat before [m]',
          min=-DISTANCE_LIMIT, max=DISTANCE_LIMIT),
])

register_profile('csv', lambda p: load_csv_profile(p['csv.file'], parameter='csv.file'), [
    Param('csv.file', str, '',
          'CSV file of distance [m], height [m] rows, linearly interpolated (header allowed)'),
])

register_profile('opencrg', lambda p: load_opencrg_profile(
    p['opencrg.file'], p['opencrg.lateral_offset'], parameter='opencrg.file'), [
    Param('opencrg.file', str, '', 'ASAM OpenCRG road file (.crg)'),
    Param('opencrg.lateral_offset', float, 0.0,
          'Lateral position of the wheel track on the road, v, positive to the left [m]',
          min=-100.0, max=100.0),
])


def _composite(params):
    kinds = [kind.strip() for kind in params['composite.segments'].split(',')]
    starts = params['composite.starts']
    if not kinds or any(not kind for kind in kinds):
        raise ParameterError(f'composite.segments: {params["composite.segments"]!r} is not a '
                             'comma-separated list of profile types')
    for kind in kinds:
        if kind not in PROFILE_TYPES:
            segments = (name for name, spec in PROFILE_TYPES.items() if spec.segment)
            raise ParameterError(f'composite.segments: unknown profile type {kind!r} '
                                 f'(known: {", ".join(segments)})')
        if not PROFILE_TYPES[kind].segment:
            raise ParameterError(f'composite.segments: a composite cannot contain a {kind}')
    if len(starts) != len(kinds):
        raise ParameterError(
            f'composite.starts: {len(starts)} start distances for {len(kinds)} segments '
            f'({", ".join(kinds)}); give one per segment')
    for earlier, later in zip(starts, starts[1:]):
        if later <= earlier:
            raise ParameterError(
                f'composite.starts: {later:g} m does not come after {earlier:g} m '
                '(starts must be strictly increasing)')
    built = {}
    for kind in kinds:
        if kind not in built:
            built[kind] = build_profile(kind, params)
    return profiles.Composite([(start, built[kind]) for start, kind in zip(starts, kinds)])


register_profile('composite', _composite, [
    Param('composite.segments', str, 'flat, pulse',
          'Comma-separated profile types laid end to end, each configured by its own '
          'parameters and evaluated at the distance from its segment start'),
    Param('composite.starts', list, [0.0, 10.0],
          'Distance where each segment starts, strictly increasing, one per segment [m]',
          min=-DISTANCE_LIMIT, max=DISTANCE_LIMIT),
], segment=False)
