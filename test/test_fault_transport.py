# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Transport faults in realtime mode: 10 % loss and 0-2 ms jitter on the sensor and command paths.

The paper scenario in realtime mode (4 s, the bump 1.5 s in), active, twice: the plain
graph, then with the relay of fault_relay.py (its own process) between the plant and the
estimator (the plant's ``sensors/*`` remapped to ``raw/sensors/*``) and between the
controller and the plant (the controller's ``actuator/command`` remapped to
``raw/actuator/command``): each message dropped with probability 0.1 (seeded), the others
delayed uniform(0, 2 ms) each, independently (so reordered now and then). The loop stays
stable and never much worse than passive (the offline passive run of the same file), the
degradation is printed (peak with relay / peak without), and /diagnostics shows the faults.

"""

import math
import os
from pathlib import Path
import re
import sys

from active_suspension.cli.bringup import PEAK_LOG
from active_suspension.contract import EXIT_UNTRUSTED, UNTRUSTED_LOG
from active_suspension.sim.offline import simulate
from diagnostic_msgs.msg import DiagnosticArray
from graph_checks import realtime_summary
import pytest
from ros_process import scenario_copy, statuses, TopicRecorder, wait_for

pytestmark = pytest.mark.slow

PAPER = Path(__file__).resolve().parents[1] / 'config' / 'paper_bump.yaml'
RELAY = Path(__file__).resolve().parent / 'fault_relay.py'
DURATION = 4.0  # [s]
#: The bump's start along the road [m]: 1.5 s in at 10 m/s, after the plant has started.
BUMP_AT = 15.0
DROP, JITTER, SEED = 0.1, 0.002, 7
SENSORS = (('Imu', 'sensors/imu'), ('JointState', 'sensors/suspension'),
           ('JointState', 'sensors/road_force'))
POINTS = ('front', 'center', 'rear')


def peaks(output):
    for line in reversed(output.splitlines()):
        if PEAK_LOG in line:
            pairs = line.split(PEAK_LOG, 1)[1].split(',')
            return {name: float(value) for name, value in (p.split() for p in pairs)}
    raise AssertionError(f'no peak line in:\n{output}')


def run_graph(launcher, scenario, relay):
    """Start the realtime graph (with the relay in between); return (plant, relay)."""
    plant_remaps, controller_remaps, relay_process = {}, {}, None
    if relay:
        plant_remaps = {topic: f'raw/{topic}' for _, topic in SENSORS}
        controller_remaps = {'actuator/command': 'raw/actuator/command'}
        pairs = [f'{kind}:raw/{topic}:{topic}' for kind, topic in SENSORS]
        pairs.append('JointState:raw/actuator/command:actuator/command')
        command = [sys.executable, str(RELAY), '--drop', str(DROP), '--jitter', str(JITTER),
                   '--seed', str(SEED)]
        for pair in pairs:
            command += ['--pair', pair]
        relay_process = launcher.start_command('fault_relay', command, dict(os.environ))
    launcher.start('estimator', scenario)
    plant = launcher.start('plant', scenario, remappings=plant_remaps)
    launcher.start('controller', scenario, {'active': True}, remappings=controller_remaps)
    # The road runs on its own wall clock from its start: last, with the bump BUMP_AT in.
    launcher.start('road_profile', scenario)
    assert wait_for(lambda: not plant.running, DURATION + 45.0, interval=0.1), \
        plant.describe()
    code = plant.wait(5.0)
    # An overloaded loop tends to passive; one that got no fresh command at all (a busy
    # machine) was passive throughout, and the plant says so: its run is not trusted as
    # the active scenario's, the only reason allowed here.
    assert code == 0 or (code == EXIT_UNTRUSTED and re.search(
        f'{re.escape(UNTRUSTED_LOG)} no actuator/command in the whole run', plant.output)), \
        plant.describe()
    return plant, relay_process


@pytest.mark.realtime
def test_loss_and_jitter_degrade_the_realtime_loop_gracefully(launcher, probe, tmp_path):
    scenario = scenario_copy(PAPER, tmp_path / 'realtime.yaml', {
        'suspension_plant': {'clock_mode': 'realtime', 'duration': DURATION,
                             # a fault test, not a timing one: room for a loaded machine
                             'realtime_max_lag': 30.0, 'realtime_max_late': 1.0,
                             'command_timeout': 0.05},
        'road_profile': {'pulse.start_distance': BUMP_AT}})
    passive = simulate(scenario, mode='passive').summary['peak_abs']
    clean, _ = run_graph(launcher, scenario, relay=False)
    clean_peaks = peaks(clean.output)
    launcher.stop_all()

    diagnostics = TopicRecorder(probe, DiagnosticArray, '/diagnostics', depth=1000)
    faulty, relay = run_graph(launcher, scenario, relay=True)
    faulty_peaks = peaks(faulty.output)
    launcher.stop_all()
    counters = re.findall(r'relay (\S+) -> \S+: received (\d+), dropped (\d+), forwarded '
                          r'(\d+), reordered (\d+), delay mean ([0-9.]+) ms', relay.output)
    assert len(counters) == 4, relay.describe()

    finished = {}
    for label, plant in (('clean', clean), ('relay', faulty)):
        finished[label] = realtime_summary(plant.output)[:4]
    print('\npassive offline peak |z| [mm]: ' + ', '.join(
        f'{p} {passive["z_" + p] * 1e3:.3f}' for p in POINTS))
    for label, values in (('clean', clean_peaks), ('relay', faulty_peaks)):
        steps, wall, stale, late = finished[label]
        print(f'{label}: peak |z| [mm] ' + ', '.join(
            f'{p} {values[p] * 1e3:.3f} (passive/this '
            f'{passive["z_" + p] / max(values[p], 1e-12):.1f}x)'
            for p in POINTS) + f'; {steps} steps in {wall} s, {stale} without a fresh command,'
            f' {late} late')
    print('relay / clean peak: ' + ', '.join(
        f'{p} {faulty_peaks[p] / max(clean_peaks[p], 1e-12):.2f}' for p in POINTS))
    for source, received, dropped, forwarded, reordered, delay in counters:
        print(f'  {source}: received {received}, dropped {dropped} '
              f'({100 * int(dropped) / max(int(received), 1):.1f} %), reordered {reordered}, '
              f'delay mean {delay} ms')
    plant_status = statuses(diagnostics, 'suspension_plant')
    estimator_status = statuses(diagnostics, 'bump_estimator')
    controller_status = statuses(diagnostics, 'suspension_controller')
    for name, found in (('plant', plant_status), ('estimator', estimator_status),
                        ('controller', controller_status)):
        if found:
            shown = {k: v for k, v in found[-1].items() if any(
                word in k for word in ('rate', 'latency', 'miss', 'drop', 'without',
                                       'incomplete', 'stale'))}
            print(f'  {name} (last status): ' + ', '.join(f'{k} = {v}' for k, v in
                                                          shown.items()))

    # The faults were injected: about 10 % of each path's messages dropped. Each path
    # carried enough for that share to mean something (at least 5 % of the steps: a
    # realtime controller that finds several estimates waiting, bunched by the jitter,
    # answers the newest only; 376 commands in 4 s in one fresh-clone run).
    for source, received, dropped, forwarded, reordered, delay in counters:
        received, dropped = int(received), int(dropped)
        assert received > 0.05 * DURATION * 1000, (source, received)
        assert 0.05 < dropped / received < 0.15, (source, received, dropped)
        assert 0.0 < float(delay) <= JITTER * 1e3
    # Stable: bounded, within a few times the passive peak (an unstable loop diverges by
    # orders of magnitude in 4 s). How much better than passive the loop stays depends on
    # the CPU left to the five processes on this 2-core machine: a command older than
    # command_timeout is not applied, so an overloaded loop tends to passive, and a
    # realtime plant behind its schedule steps through the road faster than it drives
    # (see the README); the ratios are printed.
    for point in POINTS:
        for values in (clean_peaks, faulty_peaks):
            assert math.isfinite(values[point])
            assert values[point] < 5.0 * passive[f'z_{point}'], (point, values, passive)
    # /diagnostics shows it: lost sensor messages leave steps incomplete at the estimator,
    # and the plant counts steps without a fresh command or its command input rate drops.
    assert plant_status and estimator_status, 'no /diagnostics from the graph'
    text = ' '.join(f'{k}={v}' for status in estimator_status + controller_status
                    for k, v in status.items() if 'drop' in k or 'incomplete' in k)
    assert any(int(v) > 0 for status in estimator_status for k, v in status.items()
               if ('drop' in k or 'incomplete' in k) and v.isdigit()), text
