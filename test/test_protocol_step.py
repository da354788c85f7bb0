# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The estimator's and controller's step protocol (``active_suspension.protocol.step``).

A realtime node that finds several steps waiting computes every one of them (its filter and
delay lines see every sample) and sends only the newest, once the executor has taken what
was waiting (``flush``): a loop that fell behind answers with what is newest instead of
working through answers already late. Lockstep sends every step, as does a realtime node in
an executor that never calls ``flush`` (rclpy's own). A realtime controller whose estimates
skip steps so still steps its law and delay once per step (``ControllerStep``).

"""

from pathlib import Path

from active_suspension.control.parameters import CONTROLLER_PARAMS, ESTIMATOR_PARAMS
from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.model.plant import PlantConfig, VehiclePlant
from active_suspension.model.sensors import MEASUREMENTS
from active_suspension.nodes.controller import ControllerStep, MAX_FILL
from active_suspension.nodes.messages import sensor_messages, SENSOR_PARSERS
from active_suspension.protocol.inputs import StepInput
from active_suspension.protocol.step import StepProtocol
from active_suspension.scenario import load_scenario
from active_suspension.sim.closed_loop import LoopConfig
import numpy as np

SENSOR_TOPICS = ('sensors/imu', 'sensors/suspension', 'sensors/road_force')
SEDAN = Path(__file__).resolve().parents[1] / 'config' / 'sedan_iso_c.yaml'
DT_NS = 1_000_000
#: The clock a little past the steps: every stamp is in the realtime window.
CLOCK_NS = 50 * DT_NS


class Outbox:
    """What the protocol sends, by stamp."""

    def __init__(self):
        self.sent = []

    def send(self, stamp, answer):
        self.sent.append((stamp, answer))

    def resend(self, stamp):
        self.sent.append((stamp, 'again'))

    def stale(self, clock_ns):
        pass

    def report(self):
        pass


class Log:
    def info(self, text):
        pass

    def warning(self, text, throttle=None):
        raise AssertionError(text)


def protocol(lockstep):
    inputs = StepInput({t: SENSOR_PARSERS[t] for t in SENSOR_TOPICS}, lockstep, 1e-3,
                       0.1, 0.5)
    computed = []

    def compute(stamp, values):
        computed.append(stamp)
        return float(np.sum(values['sensors/imu']))   # what this step's sample gives

    outbox = Outbox()
    step = StepProtocol(inputs, compute, outbox, lambda: None, 0.5, 'sensors', Log())
    return step, outbox, computed


def take_step(step, k, wall=0.0):
    sample = np.full(len(MEASUREMENTS), 0.01 * k)
    messages = sensor_messages(k * DT_NS, sample, np.zeros(len(MEASUREMENTS)))
    for topic, message in zip(SENSOR_TOPICS, messages):
        step.take(topic, message, CLOCK_NS, wall)


def test_realtime_sends_only_the_newest_of_the_steps_computed_before_a_flush():
    step, outbox, computed = protocol(lockstep=False)
    step.newest_only = True
    for k in range(1, 4):
        take_step(step, k)
    assert computed == [DT_NS, 2 * DT_NS, 3 * DT_NS]    # every sample went through
    assert outbox.sent == []                            # nothing yet: more may be waiting
    step.flush()
    assert [stamp for stamp, _ in outbox.sent] == [3 * DT_NS]
    assert step.superseded == 2 and step.steps == 3
    step.flush()                                        # nothing new: nothing sent again
    assert len(outbox.sent) == 1
    take_step(step, 4)
    step.flush()                                        # one step a wake-up: each one sent
    assert [stamp for stamp, _ in outbox.sent] == [3 * DT_NS, 4 * DT_NS]
    assert step.superseded == 2
    _, _, values = step.status(0.0, CLOCK_NS, window=False)
    assert values['steps not sent (a newer one was ready)'] == 2


def test_the_answer_sent_is_the_newest_steps_own():
    step, outbox, _ = protocol(lockstep=False)
    step.newest_only = True
    answers = {}
    original = step.compute

    def compute(stamp, values):
        answers[stamp] = original(stamp, values)
        return answers[stamp]

    step.compute = compute
    take_step(step, 1)
    take_step(step, 2)
    step.flush()
    assert outbox.sent == [(2 * DT_NS, answers[2 * DT_NS])]
    assert answers[1 * DT_NS] != answers[2 * DT_NS]


def test_realtime_without_flushes_sends_every_step():
    step, outbox, computed = protocol(lockstep=False)     # newest_only off: rclpy's executor
    for k in range(1, 4):
        take_step(step, k)
    assert [stamp for stamp, _ in outbox.sent] == computed == [DT_NS, 2 * DT_NS, 3 * DT_NS]


def test_lockstep_sends_every_step_whatever_the_executor():
    step, outbox, computed = protocol(lockstep=True)
    step.newest_only = True
    for k in range(1, 4):
        take_step(step, k)
        step.flush()
    take_step(step, 4)
    take_step(step, 5)
    assert [stamp for stamp, _ in outbox.sent] == computed == [k * DT_NS for k in range(1, 6)]
    assert step.superseded == 0
    _, _, values = step.status(0.0, CLOCK_NS, window=False)
    assert 'steps not sent (a newer one was ready)' not in values


def test_a_step_computed_before_the_node_resumes_is_not_sent_after_it():
    step, outbox, _ = protocol(lockstep=False)
    step.newest_only = True
    take_step(step, 1)
    step.resume()           # deactivated and active again: what it held is of before
    step.flush()
    assert outbox.sent == []


def controller_step(law, lockstep, processing_delay=0.003):
    """Return a ControllerStep of the sedan (wheels) with ``law``, the given loop delay."""
    scenario = load_scenario(SEDAN)
    plant_params = scenario.params(PLANT_PARAMS)
    controller_params = dict(scenario.params(CONTROLLER_PARAMS), law=law, active=True,
                             processing_delay=processing_delay)
    vehicle = VehiclePlant(PlantConfig.from_params(plant_params))
    loop = LoopConfig.from_params(vehicle.dt, plant_params, scenario.params(ESTIMATOR_PARAMS),
                                  controller_params)
    sent = []
    publisher = type('Publisher', (), {'publish': lambda self, data: sent.append(data)})()
    return ControllerStep(vehicle, loop, 10.0, publisher, lockstep=lockstep), vehicle


def test_a_realtime_controller_steps_its_law_and_delay_once_per_step_not_per_estimate():
    # The estimator answers only the newest step of a wake-up, so estimates can skip steps;
    # the law (lagged LQR: it has memory) and the 3-step processing delay must still move
    # once per step: the commands equal those of a controller given every step, with the
    # estimate before held over the missing ones. Lockstep takes the stamps as they come.
    rng = np.random.default_rng(3)
    realtime, vehicle = controller_step('lqr', lockstep=False)
    every, _ = controller_step('lqr', lockstep=False)
    nstates = vehicle.model.nstates
    present = sorted(set(range(200)) - set(rng.choice(range(1, 200), 60, replace=False)))
    values = {k: ((rng.normal(size=2) * 1e-2, rng.normal(size=2) * 0.1,
                   rng.normal(size=2) * 1e3, rng.normal(size=2) * 0.1,
                   rng.normal(size=2) * 0.1), rng.normal(size=nstates) * 1e-2)
              for k in present}
    expected, held = {}, None
    for k in range(200):
        held = values.get(k, held)
        command = every.compute(k * DT_NS, {'estimate/road_force': held[0],
                                            'estimate/state': held[1]})
        if k in values:
            expected[k] = np.array(command)
    got = {k: np.array(realtime.compute(k * DT_NS, {'estimate/road_force': values[k][0],
                                                    'estimate/state': values[k][1]}))
           for k in present}
    assert max(np.max(np.abs(got[k] - expected[k])) for k in present) == 0.0
    assert realtime.filled == 200 - len(present) and every.filled == 0
    assert np.max(np.abs(np.array(list(got.values())))) > 1.0     # the law commands force
    # a gap longer than MAX_FILL is a silence of the estimator, not answers it skipped:
    # nothing filled in (the law goes on); nor after a restart (stale estimates)
    realtime.compute((199 + MAX_FILL + 1) * DT_NS, {'estimate/road_force': values[0][0],
                                                    'estimate/state': values[0][1]})
    assert realtime.filled == 200 - len(present)
    realtime.restart()
    realtime.compute(500 * DT_NS, {'estimate/road_force': values[0][0],
                                   'estimate/state': values[0][1]})
    assert realtime.filled == 200 - len(present)
    # lockstep: every step comes, nothing is filled in whatever the stamps
    lockstep, _ = controller_step('lqr', lockstep=True)
    for k in (0, 5, 9):
        lockstep.compute(k * DT_NS, {'estimate/road_force': values[0][0],
                                     'estimate/state': values[0][1]})
    assert lockstep.filled == 0
