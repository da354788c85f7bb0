# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The lockstep node graph in one process, over a simulated message bus.

The four nodes' step protocols (:mod:`active_suspension.protocol`), their physics cores and
their message conversions (the same objects the rclpy nodes wire: ``PlantMessages``,
``take_road``, ``EstimatorStep``, ``ControllerStep``, ``road_message``), without rclpy or
DDS. Time is virtual: :class:`Bus` delivers messages and fires timers in time order, and
can drop, duplicate, delay and reorder messages, pause a node and match a subscriber late.
A test builds a graph with :func:`build_graph`, runs it with :meth:`Bus.run` and compares
what it recorded with the offline simulator.

"""

import collections
import copy
import dataclasses
from dataclasses import dataclass, field
import heapq
import itertools
import random

from active_suspension.control.parameters import CONTROLLER_PARAMS, ESTIMATOR_PARAMS
from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.model.plant import PlantConfig, VehiclePlant
from active_suspension.nodes.cdr import read_clock, read_imu, read_joint_state
from active_suspension.nodes.controller import ControllerStep, estimate_topics
from active_suspension.nodes.estimator import EstimatorStep, SENSOR_INPUTS
from active_suspension.nodes.messages import clock_message, estimate_parsers, SENSOR_PARSERS
from active_suspension.nodes.messages import stamp_ns
from active_suspension.nodes.plant import PlantMessages, take_command, take_road
from active_suspension.nodes.road_profile import road_message
from active_suspension.protocol.inputs import StepInput
from active_suspension.protocol.plant import PlantProtocol, WATCHDOG_PERIOD
from active_suspension.protocol.road import RoadClock
from active_suspension.protocol.stamps import StampWindow
from active_suspension.protocol.step import StepProtocol
from active_suspension.road import (
    AxleSampler, DistanceIntegrator, profile_from_params, ROAD_PROFILE_PARAMS)
from active_suspension.scenario import load_scenario
from active_suspension.sim.closed_loop import LoopConfig, PlantCore
from active_suspension.sim.offline import plant_road
import numpy as np


@dataclass
class Faults:
    """
    What the bus does to messages: each delivery to each subscriber is drawn on its own.

    ``drop``: probability a delivery is lost; ``duplicate``: that it arrives twice;
    ``latency`` + uniform(0, ``jitter``): its delay [s of virtual time]; ``reorder``:
    deliveries of one topic to one subscriber may overtake each other (otherwise they keep
    their order, as DDS reliable delivery does); ``topics``: the topics faults apply to
    (None: every topic); ``lose(topic, receiver, message)``: a delivery to lose besides
    (the message as published; its stamp says which); ``delay``: topic -> a further
    delay of its deliveries [s]; ``cost``: the virtual time a node is busy with each
    message or timer it handles [s] (its CPU; zero, everything is instantaneous), one for
    every node or a dict by node.

    """

    drop: float = 0.0
    duplicate: float = 0.0
    latency: float = 20e-6
    jitter: float = 0.0
    reorder: bool = False
    topics: tuple = None
    lose: object = None
    delay: dict = field(default_factory=dict)
    cost: object = 0.0


class Log:
    """A node's log kept as ``(level, text)`` lines."""

    def __init__(self):
        self.lines = []

    def info(self, text):
        """Keep an INFO line."""
        self.lines.append(('info', text))

    def warning(self, text, throttle=None):
        """Keep a WARN line."""
        self.lines.append(('warning', text))

    def error(self, text):
        """Keep an ERROR line."""
        self.lines.append(('error', text))


class Bus:
    """
    A deterministic message bus with a virtual clock (:attr:`now`, seconds).

    Publishing copies the message (as a publisher serializes it) and schedules one delivery
    per subscriber matched then; a subscription matched later (``matched_at``) gets only
    what is published from then on. A paused node gets its deliveries and timers when it
    resumes.

    """

    def __init__(self, faults=None, seed=0):
        self.faults = faults or Faults()
        self.rng = random.Random(seed)
        self.now = 0.0
        self._events = []
        self._order = itertools.count()
        self.subscriptions = collections.defaultdict(list)   # topic -> [(node, callback, t)]
        self.publishing = collections.defaultdict(set)       # topic -> {node}
        self.paused_until = {}
        self.busy_until = collections.defaultdict(float)
        self._mailboxes = collections.defaultdict(collections.deque)
        self.held = {}
        self._last_delivery = {}
        self.sent = collections.Counter()
        self.dropped = collections.Counter()
        self.duplicated = collections.Counter()

    def at(self, time, callback, *args):
        """Call ``callback(*args)`` at virtual ``time``."""
        heapq.heappush(self._events, (time, next(self._order), callback, args))

    def every(self, node, period, callback, start=0.0):
        """Call ``callback()`` every ``period`` from ``start`` (not while ``node`` is paused)."""
        def fire():
            self._run_as(node, callback)
            self.at(self.now + period, fire)
        self.at(start, fire)

    def _run_as(self, node, callback, *args):
        # Each node handles its events one at a time, in arrival order, while not paused
        # and not busy with the one before (``Faults.cost``).
        mailbox = self._mailboxes[node]
        mailbox.append((callback, args))
        if len(mailbox) == 1:
            self._handle(node)

    def _handle(self, node):
        mailbox = self._mailboxes[node]
        until = max(self.paused_until.get(node, -1.0), self.busy_until[node])
        if until > self.now:
            self.at(until, self._handle, node)
            return
        callback, args = mailbox[0]
        callback(*args)
        mailbox.popleft()
        cost = self.faults.cost
        self.busy_until[node] = self.now + (cost.get(node, 0.0) if isinstance(cost, dict)
                                            else cost)
        if mailbox:
            self.at(self.busy_until[node], self._handle, node)

    def hold(self, node, topic, until):
        """Deliver what ``topic`` sends to ``node`` no sooner than ``until`` (a repair lag)."""
        self.held[(node, topic)] = until

    def pause(self, node, start, duration):
        """Pause ``node`` (SIGSTOP) from ``start`` for ``duration`` [s]."""
        self.at(start, lambda: self.paused_until.__setitem__(node, start + duration))

    def subscribe(self, node, topic, callback, matched_at=0.0):
        """Subscribe ``node`` to ``topic``; discovery matches it at ``matched_at``."""
        self.subscriptions[topic].append((node, callback, matched_at))

    def publisher(self, node, topic):
        """Return ``node``'s publisher of ``topic`` (an object with ``publish``)."""
        self.publishing[topic].add(node)
        return _Publisher(self, node, topic)

    def publishers(self, node, topic):
        """Return how many publishers ``node``'s subscription of ``topic`` has matched."""
        matched = [t for n, _, t in self.subscriptions[topic] if n == node]
        if not matched or min(matched) > self.now:
            return 0
        return len(self.publishing[topic] - {node})

    def subscribers(self, topic):
        """Return how many subscriptions of ``topic`` are matched now."""
        return sum(1 for _, _, t in self.subscriptions[topic] if t <= self.now)

    def publish(self, node, topic, message):
        """Send ``message`` on ``topic`` to every subscription matched now."""
        self.sent[topic] += 1
        message = _copy(message, topic)
        faults = self.faults
        faulty = faults.topics is None or topic in faults.topics
        for receiver, callback, matched_at in self.subscriptions[topic]:
            if matched_at > self.now or receiver == node:
                continue
            copies = 1
            if faults.lose is not None and faults.lose(topic, receiver, message):
                copies = 0
                self.dropped[topic] += 1
            elif faulty and self.rng.random() < faults.drop:
                copies = 0
                self.dropped[topic] += 1
            if faulty and self.rng.random() < faults.duplicate:
                copies += 1
                self.duplicated[topic] += 1
            for _ in range(copies):
                delay = faults.latency + faults.delay.get(topic, 0.0) + (
                    self.rng.uniform(0.0, faults.jitter) if faulty else 0.0)
                time = max(self.now + delay, self.held.get((receiver, topic), 0.0))
                key = (topic, receiver, id(callback))
                if not (faulty and faults.reorder):
                    time = max(time, self._last_delivery.get(key, 0.0))
                    self._last_delivery[key] = time
                self.at(time, self._run_as, receiver, callback, message)

    def run(self, done, limit):
        """Run events until ``done()`` or virtual time ``limit`` [s]; return ``done()``."""
        while self._events and not done():
            time, _, callback, args = heapq.heappop(self._events)
            if time > limit:
                heapq.heappush(self._events, (time, 0, callback, args))
                break
            self.now = max(self.now, time)
            callback(*args)
        return done()


def _copy(message, topic):
    # What the subscribers get: a copy the publisher's next fill does not change. Bytes
    # (what the nodes' outboxes serialize: /clock, the JointStates, the Imu) are read as the nodes'
    # fast subscriptions read them (nodes/cdr.py). The
    # package's JointState builders assign new arrays and a new stamp at every fill (the
    # names stay), so a copy of the message and its header serves; anything else in full.
    if isinstance(message, bytes):
        return read_clock(message) if topic == '/clock' else \
            read_imu(message) if topic == 'sensors/imu' else read_joint_state(message)
    kind = type(message).__name__
    if kind == 'JointState':
        duplicate = copy.copy(message)
        duplicate.header = copy.copy(message.header)
        return duplicate
    if kind == 'Imu':
        duplicate = copy.copy(message)
        for part in ('header', 'orientation', 'angular_velocity', 'linear_acceleration'):
            setattr(duplicate, part, copy.copy(getattr(message, part)))
        for part in ('orientation_covariance', 'angular_velocity_covariance',
                     'linear_acceleration_covariance'):
            setattr(duplicate, part, getattr(message, part).copy())
        return duplicate
    return copy.deepcopy(message)


class _Publisher:
    def __init__(self, bus, node, topic):
        self.bus, self.node, self.topic = bus, node, topic

    def publish(self, message):
        self.bus.publish(self.node, self.topic, message)

    def get_subscription_count(self):
        return self.bus.subscribers(self.topic)


class _GraphView:
    # What the plant protocol asks of the graph, answered by the bus.
    def __init__(self, bus, node):
        self.bus, self.node = bus, node

    def publisher_count(self, topic):
        return self.bus.publishers(self.node, topic)

    def subscriber_count(self, topic):
        return self.bus.subscribers(topic)


@dataclass
class Graph:
    """A built graph: its bus, nodes' protocols and logs, and what it recorded."""

    bus: Bus
    plant: PlantProtocol
    estimator: StepProtocol
    controller: StepProtocol
    road: RoadClock
    logs: dict
    states: list = field(default_factory=list)      # suspension/state, as received
    finished: list = field(default_factory=list)

    def run(self, limit=60.0, drain=0.05):
        """
        Run until the plant ends its scenario (or ``limit`` [s] of virtual time).

        Then ``drain`` [s] more, for the messages still on their way; returns whether the
        scenario ended.

        """
        if not self.bus.run(lambda: bool(self.finished), limit):
            return False
        self.bus.run(lambda: False, self.bus.now + drain)
        return True

    def unique_states(self):
        """Return suspension/state once per stamp, in stamp order."""
        by_stamp = {}
        for message in self.states:
            by_stamp.setdefault(stamp_ns(message.header.stamp), message)
        return [by_stamp[stamp] for stamp in sorted(by_stamp)]


def build_graph(scenario, mode='active', faults=None, seed=0, plant=None, controller=None,
                estimator=None, matched_at=None, recorder_at=None, wait_for_recorder=False):
    """
    Build the lockstep graph of ``scenario`` (a path or Scenario) on a :class:`Bus`.

    ``plant``, ``controller``, ``estimator``: parameter overrides of those sections.
    ``matched_at``: ``{(node, topic): t}``, when discovery matches that subscription (a
    late reader). ``recorder_at``: the time a recorder of ``suspension/state`` appears (it
    reports ``recorder/progress``); without it the test's own reader records from the start.

    """
    scenario = load_scenario(scenario) if not hasattr(scenario, 'params') else scenario
    bus = Bus(faults, seed)
    matched_at = matched_at or {}
    road_params = scenario.params(ROAD_PROFILE_PARAMS)
    plant_params = dict(scenario.params(PLANT_PARAMS), **(plant or {}))
    estimator_params = dict(scenario.params(ESTIMATOR_PARAMS), **(estimator or {}))
    controller_params = dict(scenario.params(CONTROLLER_PARAMS), active=(mode == 'active'),
                             **(controller or {}))
    vehicle = VehiclePlant(PlantConfig.from_params(plant_params))
    loop = LoopConfig.from_params(vehicle.dt, plant_params, estimator_params,
                                  controller_params)
    logs = {name: Log() for name in ('plant', 'estimator', 'controller', 'road')}

    def subscribe(node, topic, callback):
        bus.subscribe(node, topic, callback, matched_at.get((node, topic), 0.0))

    graph = Graph(bus, None, None, None, None, logs)

    # road_profile: one sample per /clock tick and the road ahead
    sampler = AxleSampler(profile_from_params(road_params), road_params['wheelbase'])
    integrator = DistanceIntegrator(road_params['initial_distance'])
    integrator.add(0.0, road_params['speed'])
    road_publisher = bus.publisher('road', 'road/profile')

    def sample(nanoseconds):
        message = road_message(sampler, integrator, nanoseconds * 1e-9, nanoseconds)[0]
        road_publisher.publish(message)
        return message

    graph.road = RoadClock(int(round(1e9 / road_params['rate_hz'])),
                           road_params['lockstep_lookahead'], sample, road_publisher.publish,
                           logs['road'])
    subscribe('road', '/clock', lambda m: graph.road.tick(stamp_ns(m.clock)))

    # the estimator and controller: their step logic behind the step protocol
    def step_node(name, logic, topics, parsers, params, what):
        clock = {'ns': 0}
        inputs = StepInput({t: parsers[t] for t in topics}, True, vehicle.dt,
                           params['input_max_ahead'], params['input_max_age'],
                           hold=params['input_timeout'])
        protocol = StepProtocol(inputs, logic.compute, logic, logic.restart,
                                params['input_timeout'], what, logs[name])
        subscribe(name, '/clock', lambda m: clock.__setitem__('ns', stamp_ns(m.clock)))
        for topic in topics:
            subscribe(name, topic, lambda m, topic=topic: protocol.take(
                topic, m, lambda: clock['ns'], bus.now))
        return protocol

    estimator_logic = EstimatorStep(vehicle, dataclasses.replace(loop, controller_steps=0), {
        topic: bus.publisher('estimator', topic)
        for topic in ('estimate/road_force', 'estimate/state')}, estimator_params['method'])
    graph.estimator = step_node('estimator', estimator_logic, tuple(SENSOR_INPUTS),
                                SENSOR_PARSERS, estimator_params, 'sensors')
    controller_logic = ControllerStep(vehicle, loop, road_params['speed'],
                                      bus.publisher('controller', 'actuator/command'))
    graph.controller = step_node(
        'controller', controller_logic, estimate_topics(controller_params['law']),
        estimate_parsers(list(vehicle.model.states)), controller_params, 'estimates')

    # the plant
    publishers = {topic: bus.publisher('plant', topic) for topic in (
        '/clock', 'sensors/imu', 'sensors/suspension', 'sensors/road_force',
        'suspension/state', 'actuator/state')}
    outbox = PlantMessages(vehicle, loop.noise, publishers,
                           lambda: graph.finished.append(bus.now))
    core = PlantCore(vehicle, dataclasses.replace(loop, sensor_steps=0, actuator_steps=0))
    steps = int(round(plant_params['duration'] / vehicle.dt)) + 1
    graph.plant = PlantProtocol(
        core, steps, plant_params['rate_hz'], True, loop.sensor_steps, loop.actuator_steps,
        plant_params['command_timeout'],
        StampWindow(plant_params['input_max_ahead'], plant_params['input_max_age']),
        _GraphView(bus, 'plant'), outbox, logs['plant'], wait_for_recorder=wait_for_recorder,
        road_table=(plant_road(vehicle, road_params, plant_params['duration'])
                    if plant_params['road_model'] == 'profile'
                    and road_params['speed_source'] == 'parameter' else None))
    graph.plant.road_linear = plant_params['road_model'] == 'linear'
    subscribe('plant', 'road/profile', lambda m: take_road(graph.plant, m, bus.now))
    subscribe('plant', 'actuator/command', lambda m: take_command(graph.plant, m, bus.now))
    subscribe('plant', 'recorder/progress',
              lambda m: graph.plant.recorder_progress(stamp_ns(m.clock), bus.now))
    bus.every('plant', WATCHDOG_PERIOD, lambda: graph.plant.tick(bus.now))

    # who records suspension/state: a recorder appearing at recorder_at, or the test
    if recorder_at is None:
        subscribe('probe', 'suspension/state', graph.states.append)
    else:
        # discovered at recorder_at: its subscription, and its recorder/progress publisher
        def appear():
            progress = bus.publisher('recorder', 'recorder/progress')

            def record(message):
                graph.states.append(message)
                progress.publish(clock_message(stamp_ns(message.header.stamp)))

            bus.subscribe('recorder', 'suspension/state', record, bus.now)
            progress.publish(clock_message(0))
        bus.at(recorder_at, appear)
    return graph


def offline_columns(scenario, mode='active', plant=None, controller=None, estimator=None):
    """Return the offline run's columns of ``scenario`` with the same overrides."""
    from active_suspension.sim.offline import simulate
    overrides = {'suspension_plant': plant or {}, 'suspension_controller': controller or {},
                 'bump_estimator': estimator or {}}
    return simulate(scenario, mode=mode, overrides=overrides).columns


def state_arrays(messages):
    """Return (stamps [ns], position, velocity, effort) arrays of suspension/state messages."""
    return (np.array([stamp_ns(m.header.stamp) for m in messages]),
            np.array([m.position for m in messages]), np.array([m.velocity for m in messages]),
            np.array([m.effort for m in messages]))
