# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The suspension command: offline runs, studies and the node graph of a scenario file.

``suspension simulate FILE --mode passive|active|both --out DIR``: run a scenario offline,
write ``DIR/timeseries.csv`` and ``DIR/summary.json`` (``both``: ``DIR/passive``,
``DIR/active`` and the ratios in ``DIR/summary.json``).
``suspension sweep FILE --out DIR``: the active system's benefit against the loop delay.
``suspension study FILE --vary NODE.KEY=VALUES... --out DIR``: a design study, a table of
every point's measures (:mod:`active_suspension.cli.study`).
``suspension netlist FILE --body coupled|star|levers [--out F]``: write the scenario's vehicle
as a YAML netlist; ``suspension netlist --check NETLIST``: load and compile a netlist file.
A bad input (scenario, netlist, missing file) ends with one line naming the file, the key
and the problem, and exit code 2.
``suspension demo``: the paper's scenario, with its headline numbers.
``suspension bringup FILE``: the node graph of a scenario as processes
(:mod:`active_suspension.cli.bringup`); ``suspension report``: bags or offline runs into
numbers and figures (:mod:`active_suspension.cli.report`); ``suspension reindex BAG``:
rebuild a bag whose recording was cut (:mod:`active_suspension.cli.bag`).
``suspension readme [--check]``: regenerate (or check) README's parameter tables.

"""

import argparse
from pathlib import Path
import sys

from active_suspension.cli import bag, bringup, report, study
from active_suspension.network import NetworkError
from active_suspension.params import ParameterError


def _package_config(name):
    """Find a scenario shipped with the package (source tree or install share/ directory)."""
    here = Path(__file__).resolve().parents[2] / 'config' / name
    if here.exists():
        return here
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory('active_suspension')) / 'config' / name
    except (ImportError, LookupError, ValueError):
        return here


def limits_line(summary):
    """
    Return the physical limits a run reached, as one line ('' when it reached none).

    From the ``limits`` block of :func:`~active_suspension.metrics.summary.summarize`: per axle
    the time a tire spent off the road and its lift-offs, the time on a bump stop and how far
    beyond its travel, the fraction of steps an actuator limit acted.

    """
    limits = summary.get('limits') or {}
    parts = []
    for axle, contact in (limits.get('tire_contact') or {}).items():
        if contact['lift_offs']:
            parts.append(f'{axle} tire in the air {contact["air_time"] * 1e3:.1f} ms '
                         f'({contact["lift_offs"]} lift-offs)')
    for axle, stop in (limits.get('bump_stops') or {}).items():
        on = stop['compression_time'] + stop['extension_time']
        if on > 0.0:
            parts.append(f'{axle} on its stops {on * 1e3:.1f} ms, up to '
                         f'{stop["max_excess"] * 1e3:.1f} mm beyond the travel')
    for axle, actuator in (limits.get('actuator') or {}).items():
        if actuator['saturated_steps'] or actuator['rate_limited_steps']:
            parts.append(f'{axle} actuator saturated {100 * actuator["saturated_fraction"]:.1f}'
                         f' %, rate-limited {100 * actuator["rate_limited_fraction"]:.1f} % '
                         'of the steps')
    return '; '.join(parts)


def cmd_simulate(args):
    """Run a scenario offline and write its time series and summary."""
    import json
    from active_suspension.scenario import load_scenario, sections_needed
    from active_suspension.sim.offline import compare, simulate
    out = Path(args.out)
    modes = ['passive', 'active'] if args.mode == 'both' else [args.mode]
    scenario = load_scenario(args.file, namespace=args.namespace)
    scenario.require(sections_needed(modes), allow_defaults=args.defaults)
    runs = {}
    for mode in modes:
        runs[mode] = simulate(scenario, mode=mode)
        directory = out / mode if args.mode == 'both' else out
        runs[mode].write(directory)
        peaks = runs[mode].summary['peak_abs']
        print(f'{mode}: peak |z| front {peaks["z_front"] * 1e3:.3f} mm, center '
              f'{peaks["z_center"] * 1e3:.3f} mm, rear {peaks["z_rear"] * 1e3:.3f} mm '
              f'-> {directory / "timeseries.csv"}, {directory / "summary.json"}')
        limits = limits_line(runs[mode].summary)
        if limits:
            print(f'{mode}: {limits}')
    if args.mode == 'both':
        ratios = compare(runs['passive'], runs['active'])
        summary = {'passive': runs['passive'].summary, 'active': runs['active'].summary,
                   'ratio_active_to_passive': ratios}
        (out / 'summary.json').write_text(json.dumps(summary, indent=2) + '\n')
        factors = ', '.join(f'{p} {1 / ratios["peak_abs"]["z_" + p]:.1f}x'
                            for p in ('front', 'center', 'rear'))
        print(f'active peak |z| smaller by: {factors} -> {out / "summary.json"}')
    return 0


def cmd_netlist(args):
    """Write the scenario's vehicle network as a YAML netlist (or check a netlist file)."""
    if args.check:
        return _check_netlist(args.file)
    from active_suspension.scenario import load_scenario
    from active_suspension.model.parameters import PLANT_PARAMS
    from active_suspension.vehicle import bicycle_network, BicycleParameters
    params = load_scenario(args.file).params(PLANT_PARAMS)
    network = bicycle_network(BicycleParameters.from_params(params), body=args.body,
                              road_input=params['road_input'])
    text = network.to_yaml(args.out)
    if args.out is None:
        sys.stdout.write(text)
    return 0


def _check_netlist(path):
    """Load and compile a netlist file; print its size and states."""
    from active_suspension.network import compile_network, load_netlist
    network = load_netlist(path)
    model = compile_network(network)
    print(f'{path}: network {network.name!r}: {len(network.nodes)} nodes, '
          f'{len(network.elements)} elements, {len(model.states)} states '
          f'({", ".join(model.states)}), inputs {", ".join(model.inputs) or "none"}')
    return 0


def cmd_demo(args):
    """Run the paper's scenario offline, passive, and print its headline numbers."""
    from active_suspension.sim.offline import simulate
    from active_suspension.vehicle import BicycleParameters, star_capacitances
    vehicle = BicycleParameters()
    m_f, m_r, m_m = vehicle.mass_split()
    c_f, c_r, c_m = star_capacitances(m_f, m_r, m_m)
    print('Seed paper, Section 3 (m = 1500 kg, l = 4 m, I = m l^2 / 12):')
    print(f'  Eq. 12: m_f = {m_f:g} kg, m_m = {m_m:g} kg, m_r = {m_r:g} kg')
    print(f"  Eq. 17: C'_f = {c_f:g}, C'_r = {c_r:g}, C'_m = {c_m:g}")
    scenario = _package_config('paper_bump.yaml')
    out = Path(args.out)
    run = simulate(scenario, mode='passive')
    run.write(out / 'passive')
    peaks = run.summary['peak_abs']
    energy = run.summary['energy']
    print(f'Bump scenario ({scenario}), passive suspension:')
    for point in ('front', 'center', 'rear'):
        print(f'  peak |z_{point}| = {peaks["z_" + point] * 1e3:7.3f} mm, '
              f'rms = {run.summary["rms"]["z_" + point] * 1e3:6.3f} mm')
    print(f'  road work {energy["road_work"]:.4f} J = dissipated {energy["dissipated"]:.4f} J'
          f' + stored {energy["stored_final"]:.4f} J (residual '
          f'{energy["balance_residual"]:.1e} J)')
    from active_suspension.report.figures import plot_displacements
    figure = out / 'passive' / 'displacements.png'
    plot_displacements(run.columns, figure, 'Paper bump scenario, passive suspension')
    print(f'  time series: {out / "passive" / "timeseries.csv"}; figure: {figure}')
    return 0


def cmd_readme(args):
    """Regenerate README's parameter tables, or check that they are current."""
    from active_suspension.docs import render
    path = Path(args.file)
    text = path.read_text()
    fresh = render(text)
    if args.check:
        if fresh != text:
            print(f'{path}: parameter tables are out of date; run `suspension readme`',
                  file=sys.stderr)
            return 1
        return 0
    path.write_text(fresh)
    return 0


#: What ``suspension --help`` says after the list of commands.
EPILOG = ('A bad input (scenario, netlist, missing file) ends with one line naming the file, '
          'the key and the problem, and exit code 2. "suspension COMMAND --help" describes '
          'each command.')


def add_defaults_argument(parser):
    """Add ``--defaults``: run nodes whose section the scenario lacks on their defaults."""
    parser.add_argument('--defaults', action='store_true',
                        help='run a node the scenario has no section for on its defaults '
                             '(without it such a scenario is refused: a missing section '
                             "silently gives another car's numbers)")


def build_parser():
    """Build the argument parser of ``suspension``."""
    parser = argparse.ArgumentParser(prog='suspension', description=__doc__.split('\n\n')[0],
                                     epilog=EPILOG)
    sub = parser.add_subparsers(dest='command', required=True, metavar='COMMAND')
    p = sub.add_parser('simulate', help='run a scenario file offline',
                       description='Run a scenario file offline: DIR/timeseries.csv and '
                                   'DIR/summary.json (with --mode both, DIR/passive, '
                                   'DIR/active and the ratios in DIR/summary.json).')
    p.add_argument('file', help='scenario (ROS 2 parameters file)')
    p.add_argument('--mode', choices=['passive', 'active', 'both'], default='passive',
                   help='passive: the active system OFF (zero actuator force); active: the '
                        "scenario's estimator and controller in the loop; both: one run of "
                        'each and their ratios (default: passive)')
    p.add_argument('--namespace', default='/', metavar='NS',
                   help='read the file as the nodes in this namespace get it (as '
                        'ros2 run ... -r __ns:=NS does: /NS/node and wildcard keys; '
                        'default: /)')
    add_defaults_argument(p)
    p.add_argument('--out', required=True, help='output directory')
    p.set_defaults(run=cmd_simulate)
    p = sub.add_parser('sweep', help='sweep the loop delay of the active system',
                       description='The active system against its loop delay: the passive '
                                   'run and one active run per delay (the whole delay at the '
                                   'actuator), each row printed as its point completes; '
                                   'OUT/sweep.csv and the study in OUT/study.')
    p.add_argument('file', help='scenario (ROS 2 parameters file)')
    p.add_argument('--step', type=float, default=0.001,
                   help='loop delay step: the delays are STEP, 2 STEP, ... up to MAX [s] '
                        '(default 0.001)')
    p.add_argument('--max', type=float, default=0.1,
                   help='largest loop delay [s] (default 0.1)')
    p.add_argument('--factor', type=float, default=10.0,
                   help='improvement to look for: the last line names the largest delay '
                        'with every peak |z| this many times smaller than passive '
                        '(default 10)')
    add_defaults_argument(p)
    p.add_argument('--out', required=True, help='output directory')
    study.add_cluster_arguments(p)
    p.set_defaults(run=study.run_sweep)
    p = sub.add_parser('study', help='a design study: a scenario and what varies, on Dask')
    study.add_arguments(p)
    p.set_defaults(run=study.run)
    p = sub.add_parser('netlist', help="write a scenario's vehicle as a YAML netlist")
    p.add_argument('file', help='scenario (ROS 2 parameters file)')
    p.add_argument('--body', choices=['coupled', 'star', 'levers'], default='coupled',
                   help="how the body's inertia is written: coupled (the Eq. 11 mass "
                        'matrix), star (Fig. 3b) or levers (rigid body, Eqs. 5-6); '
                        'default: coupled')
    p.add_argument('--out', help='netlist file (default: standard output)')
    p.add_argument('--check', action='store_true',
                   help='FILE is a netlist: load and compile it, print its states')
    p.set_defaults(run=cmd_netlist)
    p = sub.add_parser('demo', help="the paper's scenario and its numbers")
    p.add_argument('--out', default='out/demo', help='output directory')
    p.set_defaults(run=cmd_demo)
    p = sub.add_parser('bringup', help='start the node graph of a scenario as separate processes')
    bringup.add_arguments(p)
    p.set_defaults(run=bringup.run)
    p = sub.add_parser('report', help='turn bags or offline runs into numbers and figures')
    report.add_arguments(p)
    p.set_defaults(run=report.run)
    p = sub.add_parser('reindex', help='rebuild a bag whose recording was cut (killed recorder)')
    bag.add_arguments(p)
    p.set_defaults(run=bag.run)
    p = sub.add_parser('readme', help="regenerate README's parameter tables")
    p.add_argument('--file', default='README.md', help='the README (default: README.md)')
    p.add_argument('--check', action='store_true', help='only check; exit 1 when stale')
    p.set_defaults(run=cmd_readme)
    return parser


def main(argv=None):
    """Entry point of the ``suspension`` console script."""
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except (ParameterError, NetworkError) as error:
        print(f'suspension: error: {error}', file=sys.stderr)
        return 2
    except OSError as error:     # an output that cannot be written, a vanished input
        where = ' -> '.join(str(f) for f in (error.filename, error.filename2) if f)
        print(f'suspension: error: {where or args.command}: '
              f'{error.strerror or error}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
