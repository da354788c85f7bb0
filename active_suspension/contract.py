# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Every node of the package, written once.

For each executable: its node name, parameter table, the topics it publishes and
subscribes (relative names as the node uses them, message types, QoS, joint names), its
services, and what a lockstep plant waits for from it; for the graph: the start order. The
recorder's parameter table is here too, as its default topics are the graph's.
``suspension bringup``, the README generator, the scenario reader, the recorder and the
tests read this module instead of keeping lists of their own; the nodes declare what it
says. Plain Python: no rclpy, no message packages. The layers and the step protocol are in
docs/architecture.md.

"""

from dataclasses import dataclass
from typing import Callable, Optional, Tuple

from active_suspension.control.estimators import ESTIMATORS
from active_suspension.control.laws import STATE_LAWS
from active_suspension.control.parameters import CONTROLLER_PARAMS, ESTIMATOR_PARAMS
from active_suspension.control.preview import uses_perception
from active_suspension.metrics.ride_fields import RIDE_FIELDS
from active_suspension.metrics.ride_parameters import RIDE_MONITOR_PARAMS
from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.params import Param, ParamTable
from active_suspension.road import ROAD_PROFILE_PARAMS
from active_suspension.vehicle import AXLES

PACKAGE = 'active_suspension'
#: The environment variable that runs a node process with the realtime scheduling policy
#: ``SCHED_FIFO`` at this priority (1-99; unset, empty or ``0``: the normal policy); what
#: ``suspension bringup --realtime-priority`` sets for its nodes.
REALTIME_PRIORITY_VARIABLE = 'ACTIVE_SUSPENSION_REALTIME_PRIORITY'

#: The plant's last log line starts so, followed by ``name value`` pairs: the peak
#: |displacement| [m] of every body point (``suspension bringup`` reads it).
PEAK_LOG = 'peak |z| [m]:'
#: A run whose result is not the scenario's (foreign inputs, steps without the command they
#: needed, a realtime plant that fell behind) ends with a log line that starts so, the
#: reasons after it, and exit code :data:`EXIT_UNTRUSTED`.
UNTRUSTED_LOG = 'run not trusted:'
EXIT_UNTRUSTED = 3
#: Every PROGRESS_PERIOD of wall time while it steps, the plant logs a line that starts so:
#: ``progress: 3.000 of 10.000 s simulated, real-time factor 0.41`` (bringup prints it).
PROGRESS_LOG = 'progress:'
PROGRESS_PERIOD = 5.0


# Topics ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class TopicSpec:
    """
    One topic of the package.

    Attributes
    ----------
    name : str
        As the nodes name it: relative (``'road/profile'``, resolved in the node's
        namespace) or absolute (``'/clock'``, ``'/diagnostics'``).
    type : str
        Message type, ``'sensor_msgs/msg/JointState'``.
    description : str
        What it carries.
    joints : tuple of str, optional
        The joint names of a JointState topic when they are fixed; None when they depend
        on the model (wheels, states) or the topic is no JointState.
    frame_id : str, optional
        ``header.frame_id`` when it is fixed.

    """

    name: str
    type: str  # noqa: A003 - the ROS word
    description: str
    joints: Optional[Tuple[str, ...]] = None
    frame_id: Optional[str] = None


#: Joint names of ``sensors/suspension``: per axle the strut, then the actuator across it.
SUSPENSION_JOINTS = AXLES + tuple(f'actuator_{axle}' for axle in AXLES)
#: Frame of the body IMU (the mass centre).
IMU_FRAME = 'base_link'
#: Frame of the road preview (REP 120 ``base_footprint``: the mass centre projected onto
#: the ground plane of the car at rest; REP 103 axes, x forward, z up).
VEHICLE_FRAME = 'base_footprint'

_JOINT_STATE = 'sensor_msgs/msg/JointState'
_CLOCK = 'rosgraph_msgs/msg/Clock'

#: Every topic of the package by name: the graph's, in the order a recorder records them,
#: then those of the recorder and from outside the package.
TOPICS = {topic.name: topic for topic in (
    TopicSpec('road/profile', _JOINT_STATE,
              'position: road height under each axle [m], velocity: its rate [m/s]', AXLES),
    TopicSpec('road/preview', 'sensor_msgs/msg/PointCloud2',
              'the road ahead as a perception pipeline sees it: one point per bin in '
              'increasing x [m] ahead of the mass centre, y = 0, z the road height [m]; '
              'stamped with the capture time (nodes/cloud.py)', frame_id=VEHICLE_FRAME),
    TopicSpec('suspension/state', _JOINT_STATE,
              'ground truth at front, center (mass centre), rear (and wheel_front, '
              'wheel_rear with wheels), last pitch: position displacement [m] (pitch '
              '[rad]), velocity [m/s] (pitch rate [rad/s]), effort the true road force [N]'),
    TopicSpec('sensors/imu', 'sensor_msgs/msg/Imu',
              'at the mass centre: orientation the pitch about y, angular_velocity.y the '
              'pitch rate, linear_acceleration.z the vertical specific force (REP 145: '
              'gravity included, +9.80665 m/s^2 at rest)',
              frame_id=IMU_FRAME),
    TopicSpec('sensors/suspension', _JOINT_STATE,
              'position deflection [m], velocity its rate [m/s], effort strut force [N]; '
              "actuator_*: effort the actuator's own force reading [N]", SUSPENSION_JOINTS),
    TopicSpec('sensors/road_force', _JOINT_STATE,
              "effort: the paper's DAQ current sensor, the road force per axle [N]", AXLES),
    TopicSpec('actuator/state', _JOINT_STATE,
              'effort: the force the actuators applied over the step [N]', AXLES),
    TopicSpec('estimate/road_force', _JOINT_STATE,
              'front, rear: body displacement, velocity and road-force estimate; with '
              'wheels also wheel_front, wheel_rear and road_front, road_rear (velocity: the '
              'road-rate estimate)'),
    TopicSpec('estimate/state', _JOINT_STATE,
              "names: the plant model's states, position: their estimate"),
    TopicSpec('actuator/command', _JOINT_STATE,
              'effort: commanded force per axle [N], stamped with the measurement it came '
              'from', AXLES),
    TopicSpec('effort_controller/commands', 'std_msgs/msg/Float64MultiArray',
              "the command in ros2_control's effort convention, for a forward command "
              'controller: data one effort [N] per joint of effort_command.joints, in its '
              'order'),
    TopicSpec('/clock', _CLOCK, 'simulated time, from a lockstep plant'),
    TopicSpec('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray',
              "each node's status about once a second"),
    TopicSpec('recorder/progress', _CLOCK,
              'the stamp of the newest suspension/state in the bag (zero before the first, '
              'once every topic recorded is matched)'),
    TopicSpec('odom', 'nav_msgs/msg/Odometry',
              'from outside the package (or the ride_monitor with drive.enabled): '
              'twist.twist.linear.x, the forward speed [m/s]'),
    TopicSpec('ride/comfort', 'std_msgs/msg/Float64MultiArray',
              'the ride so far, for a planner: data in the order layout.dim[0].label names '
              f'them ({", ".join(RIDE_FIELDS)}); m/s^2, VDV m/s^1.75, travel used and '
              'minimum tire load as ratios (of the travel available, of the static load), '
              'duration s; nan where not available'),
    TopicSpec('ride/speed_advice', 'geometry_msgs/msg/TwistStamped',
              'twist.linear.x: the highest speed whose predicted Wk-weighted r.m.s. over '
              'the previewed road stays under the comfort limit [m/s]; stamped with the '
              "preview's capture time", frame_id=VEHICLE_FRAME),
)}


# QoS ------------------------------------------------------------------------------------

@dataclass(frozen=True)
class QosSpec:
    """
    A QoS profile: keep last ``depth``, volatile, reliable or best effort.

    ``depth`` None: :data:`GRAPH_DEPTH` of the run's mode (``'graph'``) or the recorder's
    ``queue_depth`` parameter (``'recording'``), see :func:`qos_depth`.

    """

    reliable: object    # True, False, or 'lockstep' (reliable in lockstep only)
    depth: Optional[int]
    description: str


#: History depth of the graph's topics: in lockstep as deep as a reader may fall behind a
#: graph faster than it (it loses nothing); in realtime a reader that falls behind drops
#: old messages instead of adding latency.
GRAPH_DEPTH = {'lockstep': 5000, 'realtime': 100}

#: The QoS profiles of the package's endpoints, by kind.
QOS = {
    'graph': QosSpec(True, None, 'the step-by-step topics of the graph, keep last '
                     'GRAPH_DEPTH of the mode'),
    'clock': QosSpec(False, 100, "road_profile's own /clock subscription: best effort, as "
                     "rclpy's, to match any clock publisher"),
    'sim_time': QosSpec(False, 1, "rclpy's /clock subscription of a node with use_sim_time"),
    'status': QosSpec(True, 10, 'few messages: a status, a progress report, a start signal'),
    'odometry': QosSpec(False, 50, 'odometry from outside the package: best effort, so '
                        'that a best-effort (sensor data) publisher matches as well as a '
                        'reliable one'),
    'loop': QosSpec('lockstep', None, "the loop's per-step inputs from the graph's own "
                    'nodes (road/profile and actuator/command at the plant, the estimates '
                    'at the controller): reliable in lockstep (a lost message stalls the '
                    'step), best effort in realtime (a step uses the newest, and a message '
                    'resent late is worth nothing there; a reliable publisher matches too), '
                    'keep last GRAPH_DEPTH of the mode'),
    'sensors': QosSpec('lockstep', None, 'the sensors as the estimator reads them: reliable '
                       'in lockstep (a lost sample stalls the step), best effort in '
                       "realtime (a car's sensor drivers publish best effort), keep last "
                       'GRAPH_DEPTH of the mode'),
    'recording': QosSpec(True, None, "the recorder's raw subscriptions: keep last its "
                         'queue_depth; best effort once a publisher of the topic is'),
    'ride': QosSpec(True, 10, "the ride monitor's outputs: reliable, keep last 10 (a "
                    'planner wants the newest; a best-effort reader matches too)'),
}


#: Liveliness lease [s] offered by the package's publishers of the graph's single-publisher
#: topics (road/profile, actuator/command, the sensors, the estimates): a subscriber sees a
#: killed publisher as no longer alive within it, so that a restarted node replaces it
#: instead of conflicting with it (protocol/publishers.py).
LIVELINESS_LEASE = 1.0


def qos_reliable(kind, lockstep):
    """Return whether the QoS ``kind`` is reliable in the graph's mode."""
    reliable = QOS[kind].reliable
    return bool(lockstep) if reliable == 'lockstep' else bool(reliable)


def qos_depth(kind, lockstep, queue_depth=None):
    """
    Return the history depth of the QoS ``kind``.

    Parameters
    ----------
    kind : str
        A key of :data:`QOS`.
    lockstep : bool
        The graph's mode (``'graph'``).
    queue_depth : int, optional
        The recorder's ``queue_depth`` parameter (``'recording'``).

    Raises
    ------
    KeyError
        An unknown kind, naming it.

    """
    if kind not in QOS:
        raise KeyError(f'QoS kind {kind!r}: unknown (known: {", ".join(QOS)})')
    if kind in ('graph', 'loop', 'sensors'):
        return GRAPH_DEPTH['lockstep' if lockstep else 'realtime']
    if kind == 'recording':
        return queue_depth if queue_depth is not None else RECORDER_PARAMS['queue_depth'].default
    return QOS[kind].depth


# Endpoints and services -----------------------------------------------------------------

@dataclass(frozen=True)
class Condition:
    """
    When a node has an endpoint: ``holds(settings)``.

    ``settings``: the node's parameters (validated, flat) plus ``use_sim_time`` and
    ``lockstep`` (the graph's mode: the plant's ``clock_mode``; road_profile and the
    recorder, which do not know it, take ``use_sim_time`` for it, as bringup sets it for a
    lockstep graph); for the ride_monitor also ``wheels`` (the plant's vehicle has a wheel
    on both axles).

    """

    text: str
    holds: Callable


LOCKSTEP = Condition('in lockstep', lambda s: s['lockstep'])
SIM_TIME = Condition('with use_sim_time', lambda s: s['use_sim_time'])
NO_MODEL_FILE = Condition('without model_file', lambda s: not s['model_file'])
PERCEPTION = Condition('with perception.enabled', lambda s: s['perception.enabled'])
STATE_LAW = Condition(f'with a law that reads the state ({", ".join(sorted(STATE_LAWS))})',
                      lambda s: s['law'] in STATE_LAWS)


@dataclass(frozen=True)
class Endpoint:
    """A publisher or subscription of a node: the topic, its QoS kind, when it exists."""

    topic: TopicSpec
    qos: str = 'graph'
    when: Optional[Condition] = None

    @property
    def name(self):
        """Return the topic's name."""
        return self.topic.name

    def applies(self, settings):
        """Return whether the node has this endpoint with ``settings`` (see Condition)."""
        return self.when is None or bool(self.when.holds(settings))


def _at(name, qos='graph', when=None):
    return Endpoint(TOPICS[name], qos, when)


@dataclass(frozen=True)
class ServiceSpec:
    """A service a node offers, or calls (``when``: see :class:`Condition`)."""

    name: str
    type: str  # noqa: A003 - the ROS word
    description: str
    when: Optional[Condition] = None


#: The lifecycle services of a managed node (rclpy.lifecycle): name, type, what for.
LIFECYCLE_SERVICES = (
    ('change_state', 'ChangeState', 'a lifecycle transition: configure, activate, '
     'deactivate, cleanup, shutdown (ros2 lifecycle set)'),
    ('get_state', 'GetState', 'the lifecycle state'),
    ('get_available_states', 'GetAvailableStates', 'the lifecycle states'),
    ('get_available_transitions', 'GetAvailableTransitions',
     'the transitions from the current state'),
    ('get_transition_graph', 'GetAvailableTransitions', 'every transition'),
)


def _lifecycle_services(node_name):
    return tuple(ServiceSpec(f'{node_name}/{name}', f'lifecycle_msgs/srv/{kind}', text)
                 for name, kind, text in LIFECYCLE_SERVICES)


def _parameters_of(node_name, when=None):
    return ServiceSpec(f'{node_name}/get_parameters', 'rcl_interfaces/srv/GetParameters',
                       f'at start-up, the {node_name} parameters', when)


# Nodes ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class NodeSpec:
    """
    One node of the package.

    Attributes
    ----------
    executable : str
        ``ros2 run active_suspension <executable>``.
    name : str
        The node's name: its section of a scenario file, its parameter table's node.
    parameters : ParamTable
        Its parameter table.
    entry_point : str
        ``module:function`` of the console script.
    publishes, subscribes : tuple of Endpoint
        Its topics.
    services, clients : tuple of ServiceSpec
        The services it offers and calls (besides the standard parameter services).
    waits_for : str, optional
        What a lockstep plant waits for from this node (None: the plant itself).
    lifecycle : bool
        A managed (lifecycle) node: its services include :data:`LIFECYCLE_SERVICES`, and
        rcl_lifecycle publishes :meth:`transition_event`.

    Raises
    ------
    ValueError
        When the parameter table is another node's (naming both).

    """

    executable: str
    name: str
    parameters: ParamTable
    entry_point: str
    publishes: Tuple[Endpoint, ...] = ()
    subscribes: Tuple[Endpoint, ...] = ()
    services: Tuple[ServiceSpec, ...] = ()
    clients: Tuple[ServiceSpec, ...] = ()
    waits_for: Optional[str] = None
    lifecycle: bool = False

    def __post_init__(self):
        if self.parameters.node != self.name:
            raise ValueError(f'node {self.executable!r}: its parameter table is for '
                             f'{self.parameters.node!r}, not {self.name!r}')

    def publishers(self, settings):
        """Return the endpoints it publishes with ``settings`` (see :class:`Condition`)."""
        return tuple(e for e in self.publishes if e.applies(settings))

    def subscriptions(self, settings):
        """Return the endpoints it subscribes with ``settings`` (see :class:`Condition`)."""
        return tuple(e for e in self.subscribes if e.applies(settings))

    def transition_event(self):
        """Return the ``<node>/transition_event`` topic of a managed node, or None."""
        if not self.lifecycle:
            return None
        return TopicSpec(f'{self.name}/transition_event', 'lifecycle_msgs/msg/TransitionEvent',
                         'each lifecycle transition: from, to, the transition (published by '
                         'rcl_lifecycle, not by a publisher of the node)')


def _entry(executable):
    return f'{PACKAGE}.nodes.{executable}:main'


_ROAD_PROFILE = NodeSpec(
    'road_profile', 'road_profile', ROAD_PROFILE_PARAMS, _entry('road_profile'),
    publishes=(_at('road/profile'), _at('road/preview', when=PERCEPTION),
               _at('/diagnostics', 'status')),
    subscribes=(
        _at('/clock', 'clock', SIM_TIME),
        _at('/clock', 'sim_time', SIM_TIME),
        _at('odom', 'odometry', Condition('with speed_source odom',
                                          lambda s: s['speed_source'] == 'odom')),
        _at('suspension/state', 'status', Condition(
            'on the wall clock with speed_source parameter and drive_start plant, until '
            "the first message: the drive starts at the plant's first step",
            lambda s: not s['use_sim_time'] and s['speed_source'] == 'parameter' and
            s['drive_start'] == 'plant'))),
    waits_for='road/profile (the road_profile node answers each /clock tick)')

_PLANT = NodeSpec(
    'plant', 'suspension_plant', PLANT_PARAMS, _entry('plant'),
    publishes=(_at('suspension/state'), _at('sensors/imu'), _at('sensors/suspension'),
               _at('sensors/road_force'), _at('actuator/state'), _at('/diagnostics'),
               _at('/clock', when=LOCKSTEP)),
    subscribes=(_at('road/profile', 'loop'), _at('actuator/command', 'loop'),
                _at('recorder/progress', 'status', LOCKSTEP)))

_ESTIMATOR = NodeSpec(
    'estimator', 'bump_estimator', ESTIMATOR_PARAMS, _entry('estimator'),
    publishes=(_at('estimate/road_force'), _at('estimate/state'), _at('/diagnostics')),
    subscribes=(_at('sensors/imu', 'sensors'), _at('sensors/suspension', 'sensors'),
                _at('sensors/road_force', 'sensors', Condition(
                    'with a method that reads the road-force sensor (direct)',
                    lambda s: ESTIMATORS[s['method']].reads_road_force)),
                _at('/clock', 'sim_time', SIM_TIME)),
    services=_lifecycle_services('bump_estimator'),
    clients=(_parameters_of('suspension_plant', NO_MODEL_FILE),),
    lifecycle=True,
    waits_for='actuator/command (the controller waits for estimate/road_force, and '
              f'estimate/state with law {" or ".join(sorted(STATE_LAWS))}, from the '
              'estimator)')

_CONTROLLER = NodeSpec(
    'controller', 'suspension_controller', CONTROLLER_PARAMS, _entry('controller'),
    publishes=(_at('actuator/command'), _at('/diagnostics'),
               _at('effort_controller/commands', when=Condition(
                   'with effort_command.joints',
                   lambda s: bool(s['effort_command.joints'].strip())))),
    subscribes=(_at('estimate/road_force', 'loop'),
                _at('estimate/state', 'loop', STATE_LAW),
                _at('road/preview', 'sensors', Condition(
                    'with a law that reads perception (law preview, preview.front_source '
                    'or rear_source perception)', uses_perception)),
                _at('/clock', 'sim_time', SIM_TIME)),
    services=(ServiceSpec('controller/set_active', 'std_srvs/srv/SetBool',
                          "the paper's switch: the law ON (true) or zero force (false) "
                          'from the next step on; sets the active parameter'),)
    + _lifecycle_services('suspension_controller'),
    clients=(_parameters_of('suspension_plant', NO_MODEL_FILE),
             _parameters_of('bump_estimator', NO_MODEL_FILE),
             _parameters_of('road_profile', Condition(
                 'with law preview (its speed), without model_file',
                 lambda s: s['law'] == 'preview' and not s['model_file']))),
    lifecycle=True,
    waits_for='actuator/command (from the controller)')

#: The four nodes of a run, in start order: the controller last, so that a lockstep plant
#: starts once the others listen.
GRAPH = (_ROAD_PROFILE, _ESTIMATOR, _PLANT, _CONTROLLER)

#: What the recorder records by default: every topic the graph publishes, with its type.
RECORDED_TOPICS = tuple((topic.name, topic.type) for topic in TOPICS.values()
                        if any(topic.name in (e.name for e in n.publishes) for n in GRAPH))

#: The recorded topics every graph publishes, whatever its scenario (no condition): those a
#: recorder must have matched before it tells a lockstep plant to start. A topic published
#: only in some scenarios (road/preview, effort_controller/commands, /clock) is
#: waited for once it has a publisher, not before.
ALWAYS_PUBLISHED = tuple(name for name, _ in RECORDED_TOPICS
                         if any(e.name == name and e.when is None
                                for n in GRAPH for e in n.publishes))

#: Storage plugins the recorder writes (rosbag2's identifiers).
STORAGE_IDS = ('mcap', 'sqlite3')


def split_topics(text):
    """
    Return the topic names of a comma-separated ``topics`` parameter, in order, once each.

    >>> split_topics('road/profile, /diagnostics,road/profile')
    ['road/profile', '/diagnostics']

    """
    names = []
    for name in (part.strip() for part in text.split(',')):
        if name and name not in names:
            names.append(name)
    return names


RECORDER_PARAMS = ParamTable('recorder', [
    Param('topics', str, ', '.join(name for name, _ in RECORDED_TOPICS),
          "Comma-separated topics to record; relative names resolve in the node's namespace "
          '(and through its remappings); a topic that appears later is picked up',
          read_only=True),
    Param('bag', str, '',
          'Bag directory to create (it must not exist); empty for '
          'recording_YYYY_MM_DD-HH_MM_SS in the working directory', read_only=True),
    Param('storage', str, 'mcap', 'Storage plugin of the bag', choices=STORAGE_IDS,
          read_only=True),
    Param('queue_depth', int, 5000,
          'History depth of each subscription: messages the middleware keeps while the '
          'recorder is busy (as deep as the publishers of a lockstep graph)', 1, 100000,
          read_only=True),
    Param('discovery_period', float, 0.1,
          'Period of the graph poll that finds the topics to record (wall time) [s]',
          0.01, 60.0, read_only=True),
    Param('drain_timeout', float, 2.0,
          'On shutdown, longest time spent writing the messages received before the stop '
          '[s]', 0.0, 60.0, read_only=True),
])


def _recorded(name):
    # the recorder subscribes a package topic in advance when its topics parameter names it
    return Condition('named in its topics parameter',
                     lambda s: name in split_topics(s['topics']))


_RECORDER = NodeSpec(
    'recorder', 'recorder', RECORDER_PARAMS, _entry('recorder'),
    publishes=(_at('recorder/progress', 'status'),),
    subscribes=tuple(_at(name, 'recording', _recorded(name)) for name, _ in RECORDED_TOPICS)
    + (_at('/clock', 'sim_time', SIM_TIME),),
    waits_for='the recorder to acknowledge its messages')

_SIMULATED_WHEELS = Condition(
    'with wheels on both axles (for the tire load), without model_file',
    lambda s: s['wheels'] and not s['model_file'])

_RIDE_MONITOR = NodeSpec(
    'ride_monitor', 'ride_monitor', RIDE_MONITOR_PARAMS, _entry('ride_monitor'),
    publishes=(_at('ride/comfort', 'ride'), _at('ride/speed_advice', 'ride'),
               _at('odom', 'ride', Condition('with drive.enabled',
                                             lambda s: s['drive.enabled'])),
               _at('/diagnostics', 'status')),
    # suspension/state and road/profile for the tire load, when the plant's vehicle has a
    # wheel on both axles (its parameters, read at start-up: settings['wheels']) and is
    # simulated (a car's model_file: no truth to read)
    subscribes=(_at('sensors/imu', 'sensors'), _at('sensors/suspension', 'sensors'),
                _at('suspension/state', 'sensors', _SIMULATED_WHEELS),
                _at('road/profile', 'sensors', _SIMULATED_WHEELS),
                _at('road/preview', 'sensors'), _at('/clock', 'sim_time', SIM_TIME)),
    clients=(_parameters_of('suspension_plant', NO_MODEL_FILE),))

#: Every node by executable: the graph's four, then the recorder and the ride monitor
#: (which ``suspension bringup`` does not start: run it beside a graph).
NODES = {spec.executable: spec for spec in GRAPH + (_RECORDER, _RIDE_MONITOR)}

#: The order ``suspension bringup`` starts the nodes in, by executable: the recorder (with
#: ``--record``) first, so that it misses nothing of the start, then the graph.
START_ORDER = (_RECORDER.executable,) + tuple(spec.executable for spec in GRAPH)

#: Executables that run several of the nodes above in one process (nodes/composed.py: one
#: executor, each node with its own name, parameters and topics), by name: the entry point.
CONTAINERS = {'composed': f'{PACKAGE}.nodes.composed:main'}


def node(executable):
    """
    Return the :class:`NodeSpec` of ``executable``.

    Raises
    ------
    KeyError
        Naming the executable and the known ones.

    """
    try:
        return NODES[executable]
    except KeyError:
        raise KeyError(f'executable {executable!r}: not a node of {PACKAGE} '
                       f'(known: {", ".join(NODES)})') from None


def node_names():
    """Return the node names (the sections a scenario file may have)."""
    return tuple(spec.name for spec in NODES.values())


def parameter_tables():
    """Return every node's parameter table, by node name."""
    return {spec.name: spec.parameters for spec in NODES.values()}


def topics():
    """Return every topic of the package (:class:`TopicSpec`) by name."""
    return dict(TOPICS)


def waits_for():
    """Return what a lockstep plant waits for from each node, by executable."""
    return {spec.executable: spec.waits_for for spec in NODES.values() if spec.waits_for}
