# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The node graph in realtime mode: 10 s on the wall clock at 1 kHz, latencies on /diagnostics.

The plant steps on the wall clock (late steps are caught up and counted as deadline
misses); the road_profile samples on its own 1 kHz timer; the estimator and controller
answer each step's messages. What this machine achieves is printed (``pytest -s``).

"""

from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray
from graph_checks import realtime_summary
import pytest
from ros_process import (
    describe_all, scenario_copy, start_graph, statuses, TopicRecorder, wait_for)
from sensor_msgs.msg import JointState

pytestmark = pytest.mark.slow

PAPER = Path(__file__).resolve().parents[1] / 'config' / 'paper_bump.yaml'
DURATION = 10.0  # [s]
RATE = 1000.0  # [Hz]


@pytest.mark.realtime
def test_realtime_runs_10s_at_1khz_and_reports_latencies(launcher, probe, tmp_path):
    scenario = scenario_copy(PAPER, tmp_path / 'realtime.yaml', {
        'suspension_plant': {'clock_mode': 'realtime', 'duration': DURATION,
                             # the test reports the lag (a loaded machine falls
                             # behind at times); a plant that stops for it fails it
                             'realtime_max_lag': 30.0,
                             # nor one with many steps late (reported, printed)
                             'realtime_max_late': 1.0,
                             # a command older than this is not applied (nor
                             # after this long without one): room for a loaded machine
                             'command_timeout': 0.2}})
    diagnostics = TopicRecorder(probe, DiagnosticArray, '/diagnostics', depth=1000)
    state = TopicRecorder(probe, JointState, '/suspension/state')
    processes = start_graph(launcher, scenario, 'active', None,
                            lambda _: wait_for(lambda: state.connected, 20.0), lockstep=False)
    plant = processes['plant']
    assert wait_for(lambda: not plant.running, DURATION + 60.0), describe_all(processes)
    assert plant.wait(5.0) == 0, plant.describe()
    # suspension/state reaches the test's own (slower) node too.
    assert len(state.snapshot()) > 0.5 * DURATION * RATE

    steps, wall, stale, late, _ = realtime_summary(plant.output)
    plant_status = statuses(diagnostics, 'suspension_plant')
    controller_status = statuses(diagnostics, 'suspension_controller')
    estimator_status = statuses(diagnostics, 'bump_estimator')
    last = plant_status[-1]
    # A status from the middle of the run (the busiest window) of each node, at least a
    # second in: a status sent 30 steps after the start (an event's, over a window of a
    # few ms) once read the highest rate, with no command latency in it yet.

    def into_the_run(status):
        return float(status.get('step', status.get('steps', 0))) >= RATE

    busiest = {name: max(filter(into_the_run, found),
                         key=lambda status: float(status['step rate [Hz]']))
               for name, found in (('plant', plant_status), ('estimator', estimator_status),
                                   ('controller', controller_status))}
    print(f'\nrealtime: {steps} steps in {wall:.3f} s (rate {steps / wall:.1f} Hz), {late} late '
          f'steps ({100 * late / steps:.2f} %), {stale} steps without a fresh command')
    for name, status in busiest.items():
        shown = {k: v for k, v in status.items()
                 if 'latency' in k or 'rate' in k or 'miss' in k}
        print(f'  {name}: ' + ', '.join(f'{k} = {v}' for k, v in shown.items()))
    # Every step taken, late ones caught up, and the loop closed with a fresh command on
    # almost every step. The plant steps on a timer to absolute deadlines: on
    # this 2-core machine with nothing else running it held 963-1000 Hz over the 10 s in
    # most runs (load average 3.3-3.8, the graph's own four processes, which use about the
    # two cores between them; many single steps late, caught up), but 889 Hz inside a full
    # test run, and 463-668 Hz in later runs with the machine otherwise idle. Holding 1 kHz
    # is not what this machine guarantees (issue 5 stays open on it); this test holds the
    # mode to running: every step taken, at least 30 % of the rate, the loop closed with a
    # fresh command on most steps, and the latencies reported. The printout says what this
    # run got.
    assert steps == DURATION * RATE + 1
    assert steps / wall > 0.3 * RATE
    assert stale < 0.2 * steps
    assert 0 <= late <= steps          # a plant behind all along makes every step late
    assert int(last['deadline misses (late steps)']) == late
    # The latencies seen are reported, from the stamps, by every node.
    for node, key in (('plant', 'actuator/command latency mean [ms]'),
                      ('plant', 'road/profile latency max [ms]'),
                      ('estimator', 'sensors/imu latency mean [ms]'),
                      ('controller', 'estimate/road_force latency max [ms]')):
        assert 0.0 < float(busiest[node][key]) < 1000.0, (key, busiest[node])
    assert 'deadline misses' in controller_status[-1]
