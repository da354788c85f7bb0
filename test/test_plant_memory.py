# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The plant's memory does not grow with its run (issue 18), in both clock modes, without rclpy.

The plant protocol and its core run N steps with the node's own road (an outbox that sends
nowhere); what they hold at the end (tracemalloc) is the same for 2,000 and 10,000 steps.
The lockstep road, computed a block at a time, equals the whole run's road bit for bit.

"""

import gc
from pathlib import Path
import tracemalloc

from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.model.plant import PlantConfig, VehiclePlant
from active_suspension.model.road_input import configured_road, ROAD_BLOCK
from active_suspension.protocol import plant as protocol
from active_suspension.protocol.plant import PlantProtocol
from active_suspension.protocol.stamps import StampWindow, step_time_ns
from active_suspension.road import ROAD_PROFILE_PARAMS
from active_suspension.scenario import load_scenario
from active_suspension.sim.closed_loop import LoopConfig, PlantCore
import numpy as np
import pytest

CONFIG = Path(__file__).resolve().parents[1] / 'config'
#: Most the plant may hold per step of its run [bytes]: a history of one float a step is 24.
BYTES_PER_STEP = 10.0


class Graph:
    """Every peer matched, no recorder."""

    def publisher_count(self, topic):
        return 0 if topic == 'recorder/progress' else 1

    def subscriber_count(self, topic):
        return 1


class Log:
    """A log that keeps nothing (the node's goes to its output)."""

    def info(self, text):
        pass

    def warning(self, text, throttle=None):
        pass

    def error(self, text):
        pass


class Outbox:
    """The plant's outbox, sending nowhere."""

    def clock(self, stamp):
        pass

    def sensors(self, stamp, sample, resend=False):
        pass

    def step(self, stamp, state, previous, truth, applied):
        pass

    def finished_run(self):
        pass


def paper_plant(duration, lockstep):
    """
    Return (plant protocol, road) of the paper's scenario, as the plant node builds them.

    The road is the configured road in lockstep, None in realtime (the node holds the
    samples).

    """
    scenario = load_scenario(CONFIG / 'paper_bump.yaml')
    params = dict(scenario.params(PLANT_PARAMS), duration=duration)
    vehicle = VehiclePlant(PlantConfig.from_params(params))
    core = PlantCore(vehicle, LoopConfig())
    steps = int(round(duration / vehicle.dt)) + 1
    plant = PlantProtocol(core, steps, 1000.0, lockstep, 0, 0, 1.0, StampWindow(0.1, 1.0),
                          Graph(), Outbox(), Log(), now=0.0, max_lag=3600.0)
    road = configured_road(vehicle, scenario.params(ROAD_PROFILE_PARAMS), duration,
                           block=ROAD_BLOCK) if lockstep else None
    return plant, road


def run(plant, road, lockstep):
    """Run the plant's scenario to its end, each step's road sample and command given."""
    force = np.array([10.0, -10.0])
    if lockstep:
        plant.set_road_table(road)
        plant.tick(0.0)
        plant.tick(protocol.DISCOVERY_SETTLE)
        for k in range(plant.steps):
            plant.road(step_time_ns(k, 1000.0), road.height[k], road.rate[k], 1.0)
            plant.command(step_time_ns(k, 1000.0), force, 1.0)
    else:
        assert not plant.start_realtime(-protocol.DISCOVERY_SETTLE)
        assert plant.start_realtime(0.0)
        clock = 10 ** 12
        for k in range(plant.steps):
            now, stamp = plant.deadline(), clock + step_time_ns(k, 1000.0)
            plant.road(stamp, np.array([0.01, 0.0]), np.zeros(2), now, stamp)
            plant.command(stamp, force, now, stamp)
            plant.realtime_step(now, stamp)
            if k % 1000 == 0:       # the node's /diagnostics, once a second
                plant.status(now, 'realtime')
    assert plant.phase is protocol.Phase.FINISHED


def held_bytes(steps, lockstep):
    """Return what the plant of a run of ``steps`` steps holds once it ran them [bytes]."""
    run(*paper_plant(0.1, lockstep), lockstep)     # what is made once (imports, caches)
    gc.collect()
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        plant, road = paper_plant((steps - 1) / 1000.0, lockstep)
        run(plant, road, lockstep)
        gc.collect()
        return tracemalloc.get_traced_memory()[0] - before
    finally:
        tracemalloc.stop()


@pytest.mark.parametrize('lockstep', [True, False], ids=['lockstep', 'realtime'])
def test_what_the_plant_holds_does_not_grow_with_its_run(lockstep):
    short, long = held_bytes(2_000, lockstep), held_bytes(10_000, lockstep)
    per_step = (long - short) / 8_000
    assert per_step < BYTES_PER_STEP, \
        f'the plant holds {per_step:.0f} bytes more per step ({short} and {long} bytes)'


def _road_params(**changes):
    scenario = load_scenario(CONFIG / changes.pop('file', 'paper_bump.yaml'))
    road = scenario.params(ROAD_PROFILE_PARAMS)
    plant_params = dict(scenario.params(PLANT_PARAMS), **changes.pop('plant', {}))
    road.update(changes)
    return VehiclePlant(PlantConfig.from_params(plant_params)), road


@pytest.mark.parametrize('file, plant_changes, road_changes', [
    ('paper_bump.yaml', {}, {}),
    # edges on samples: height jumps at the ends of steps (impulses of a displacement road)
    ('paper_bump.yaml', {'road_input': 'displacement'}, {}),
    # edges inside steps: split steps
    ('paper_bump.yaml', {'road_input': 'displacement'},
     {'pulse.start_distance': 1.0037, 'pulse.length': 1.00113}),
    ('sedan_lift_off.yaml', {}, {}),
], ids=['pulse', 'jumps_on_samples', 'edges_inside_steps', 'haversine_wheels'])
@pytest.mark.parametrize('block', [1, 7, ROAD_BLOCK])
def test_the_road_a_block_at_a_time_is_the_whole_runs_bit_for_bit(
        file, plant_changes, road_changes, block):
    vehicle, road = _road_params(file=file, plant=plant_changes, **road_changes)
    whole = configured_road(vehicle, road, 1.0)
    blocks = configured_road(vehicle, road, 1.0, block=block)
    assert blocks.steps == whole.steps
    if road_changes:
        assert whole.pieces      # the case has split steps
    for k in range(whole.steps):
        for name in ('height', 'rate', 'forcing'):
            np.testing.assert_array_equal(getattr(blocks, name)[k], getattr(whole, name)[k])
        pieces, expected = blocks.step_pieces(k, vehicle.dt), whole.step_pieces(k, vehicle.dt)
        assert len(pieces) == len(expected)
        for piece, piece_expected in zip(pieces, expected):
            assert piece[:2] == piece_expected[:2]
            np.testing.assert_array_equal(piece[2], piece_expected[2])
            np.testing.assert_array_equal(piece[3], piece_expected[3])


def test_an_iso_road_a_block_at_a_time_agrees_to_the_rounding_of_its_evaluations():
    # ISO 8608 is evaluated about anchors grouped from the first of the range asked (or
    # directly beyond MAX_ANGLE of it): a block and the whole run differ by that rounding
    vehicle, road = _road_params(file='sedan_iso_c.yaml')
    whole = configured_road(vehicle, road, 5.0)
    blocks = configured_road(vehicle, road, 5.0, block=ROAD_BLOCK)
    for name in ('height', 'rate', 'forcing'):
        expected = getattr(whole, name)
        rows = np.array([getattr(blocks, name)[k] for k in range(whole.steps)])
        np.testing.assert_allclose(rows, expected, rtol=0.0,
                                   atol=1e-12 * np.max(np.abs(expected)))
