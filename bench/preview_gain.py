# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The gain of road preview from perception, offline: the README's table.

For the sedan on ISO C (``config/sedan_iso_c.yaml``) and over the bump
(``config/sedan_bump.yaml``): skyhook (no preview), wheelbase preview (the rear from the
front's estimate), preview from perception at the front (the rear from the wheelbase) and
at both axles; then the front-from-perception preview with height noise and with latency.
Each row: the Wk-weighted r.m.s. acceleration ``a_w`` of the mass centre and its ratio to
passive, the r.m.s. suspension travel and tire load (front, rear). Run::

    python bench/preview_gain.py            # prints the markdown table (a few minutes)

"""

import argparse
from pathlib import Path
import sys

from active_suspension.sim.offline import simulate

REPO = Path(__file__).resolve().parent.parent
ROADS = (('ISO C, 20 m/s', REPO / 'config' / 'sedan_iso_c.yaml'),
         ('bump, 10 m/s', REPO / 'config' / 'sedan_bump.yaml'))
#: The sedan's a_front: where the road_profile node's distance (the front axle's) is.
SEDAN_A_FRONT = 1.13


def _preview(front, rear, **road):
    return {'road_profile': {'perception.enabled': True,
                             'perception.front_offset': SEDAN_A_FRONT, **road},
            'suspension_controller': {'law': 'preview', 'preview.front_source': front,
                                      'preview.rear_source': rear}}


#: (name, overrides) of each row.
CASES = [
    ('skyhook (no preview)', {'suspension_controller': {'law': 'skyhook'}}),
    ('wheelbase preview', {'suspension_controller': {'law': 'preview'}}),
    ('perception front', _preview('perception', 'wheelbase')),
    ('perception front and rear', _preview('perception', 'perception')),
    ('front, noise 1 mm', _preview('perception', 'wheelbase', **{'perception.noise': 0.001})),
    ('front, noise 3 mm', _preview('perception', 'wheelbase', **{'perception.noise': 0.003})),
    ('front, latency 50 ms', _preview('perception', 'wheelbase',
                                      **{'perception.latency': 0.05})),
    ('front, latency 80 ms, max_age 0.1 s', _preview('perception', 'wheelbase',
                                                     **{'perception.latency': 0.08})),
]


def rows(duration=None):
    """Yield (road, case, a_w, a_w / passive, travel rms, tire load rms) of every case."""
    for road, path in ROADS:
        extra = {} if duration is None else {'suspension_plant': {'duration': duration}}
        passive = simulate(path, 'passive', extra).summary['comfort']['a_w']
        for name, overrides in CASES:
            merged = {node: dict(values) for node, values in overrides.items()}
            for node, values in extra.items():
                merged.setdefault(node, {}).update(values)
            summary = simulate(path, 'active', merged).summary
            a_w = summary['comfort']['a_w']
            yield (road, name, a_w, a_w / passive,
                   tuple(summary['travel'][a]['rms'] for a in ('front', 'rear')),
                   tuple(summary['tire_load'][a]['rms'] for a in ('front', 'rear')))


def table(duration=None):
    """Return the markdown table of :func:`rows`."""
    lines = ['| road | controller | a_w [m/s²] | / passive | travel r.m.s. front, rear [mm] '
             '| tire load r.m.s. front, rear [N] |', '|---|---|---|---|---|---|']
    for road, name, a_w, ratio, travel, tire in rows(duration):
        lines.append(f'| {road} | {name} | {a_w:.3f} | {ratio:.3f} | '
                     f'{travel[0] * 1e3:.1f}, {travel[1] * 1e3:.1f} | '
                     f'{tire[0]:.0f}, {tire[1]:.0f} |')
    return '\n'.join(lines)


def main(argv=None):
    """Print the table; ``--duration`` shortens every run [s]."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--duration', type=float, help='simulated time of every run [s]')
    args = parser.parse_args(argv)
    print(table(args.duration), flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
