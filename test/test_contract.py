# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The contract (active_suspension/contract.py) agrees with the package.

Static: every parameter table is its node's, every executable a console script of setup.py,
every endpoint a topic of the catalogue, the recorder's default topics what the graph
publishes, bringup and the scenario reader take the contract's lists. In one process: each
node, created with rclpy from a scenario file, has exactly the publishers, subscriptions
(names, types, reliability, depth), services and service clients the contract gives for
its settings.

"""

import inspect
from pathlib import Path
import re
import threading

from active_suspension import contract
from active_suspension.cli import bringup
from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.params import flatten
from active_suspension.scenario import load_scenario, NODE_NAMES
from active_suspension.vehicle import AXLES
import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / 'config' / 'paper_bump.yaml'


def console_scripts():
    """Return ``{executable: 'module:function'}`` of setup.py's console scripts."""
    text = (REPO / 'setup.py').read_text()
    return dict(re.findall(r"'(\w+) = (active_suspension\.[\w.]+:\w+)'", text))


# Static ---------------------------------------------------------------------------------

def test_every_parameter_table_is_its_nodes():
    for executable, spec in contract.NODES.items():
        assert spec.executable == executable
        assert spec.parameters.node == spec.name, executable
    assert contract.parameter_tables() == {s.name: s.parameters for s in contract.NODES.values()}


def test_a_node_with_another_nodes_table_is_refused():
    with pytest.raises(ValueError, match="node 'plant': its parameter table is for "
                                         "'bump_estimator', not 'suspension_plant'"):
        contract.NodeSpec('plant', 'suspension_plant', contract.node('estimator').parameters,
                          'active_suspension.nodes.plant:main')


def test_every_executable_is_a_console_script():
    scripts = console_scripts()
    for spec in contract.NODES.values():
        assert scripts.get(spec.executable) == spec.entry_point, spec.executable
    for executable, entry_point in contract.CONTAINERS.items():
        assert scripts.get(executable) == entry_point, executable
    node_scripts = {name for name, target in scripts.items() if '.nodes.' in target}
    assert node_scripts == set(contract.NODES) | set(contract.CONTAINERS)


def test_node_lookup_names_the_executable():
    assert contract.node('plant').name == 'suspension_plant'
    with pytest.raises(KeyError, match="executable 'plnt': not a node of active_suspension "
                                       r'\(known: road_profile, estimator, plant'):
        contract.node('plnt')


def test_every_endpoint_is_a_topic_of_the_catalogue_with_a_known_qos():
    used = set()
    for spec in contract.NODES.values():
        for endpoint in spec.publishes + spec.subscribes:
            assert contract.TOPICS[endpoint.name] is endpoint.topic, endpoint.name
            assert endpoint.qos in contract.QOS, (spec.executable, endpoint.name)
            used.add(endpoint.name)
    assert used == set(contract.topics()), 'topics of the catalogue no node uses'


def test_every_graph_input_has_one_publisher_in_the_graph():
    # The lockstep protocol pairs inputs by stamp: one node of the graph publishes each.
    for spec in contract.GRAPH:
        for endpoint in spec.subscribes:
            if endpoint.qos != 'graph':
                continue
            publishers = [other.executable for other in contract.GRAPH
                          if endpoint.name in (e.name for e in other.publishes)]
            assert len(publishers) == 1, (spec.executable, endpoint.name, publishers)


def test_recorder_records_by_default_what_the_graph_publishes():
    default = contract.split_topics(contract.RECORDER_PARAMS['topics'].default)
    published = {e.name for spec in contract.GRAPH for e in spec.publishes}
    assert set(default) == published and len(default) == len(published)
    assert [name for name, _ in contract.RECORDED_TOPICS] == default
    for name, msgtype in contract.RECORDED_TOPICS:
        assert contract.TOPICS[name].type == msgtype
    assert 'recorder/progress' not in default and 'odom' not in default


def test_joint_names_are_the_nodes():
    from active_suspension.nodes import messages
    from active_suspension.road import AxleSampler
    from active_suspension.vehicle import AXLES
    topics = contract.topics()
    assert topics['road/profile'].joints == tuple(AxleSampler.AXLES)
    assert topics['sensors/suspension'].joints == tuple(messages.SUSPENSION_NAMES)
    assert topics['sensors/imu'].frame_id == messages.IMU_FRAME
    for name in ('sensors/road_force', 'actuator/state', 'actuator/command'):
        assert topics[name].joints == AXLES, name
    assert contract.GRAPH_DEPTH == {'lockstep': messages.queue_depth(True),
                                    'realtime': messages.queue_depth(False)}


def test_bringup_and_the_scenario_reader_take_the_contracts_lists():
    assert bringup.NODES == tuple(spec.executable for spec in contract.GRAPH)
    assert bringup.NODES[-1] == 'controller'     # the lockstep plant starts once all listen
    assert contract.START_ORDER == ('recorder',) + bringup.NODES
    assert {name: table.node for name, table in bringup.PARAMETER_TABLES.items()} == {
        name: spec.name for name, spec in contract.NODES.items()}
    # the ride monitor listens beside a graph: a lockstep plant waits for nothing of it
    assert set(bringup.WAITS_FOR) == set(contract.NODES) - {'plant', 'ride_monitor'}
    assert bringup.PEAK_LOG == contract.PEAK_LOG
    assert NODE_NAMES == contract.node_names()
    assert set(load_scenario(PAPER).sections) < set(NODE_NAMES)


def test_the_estimators_wait_names_the_laws_that_read_the_state():
    from active_suspension.control.laws import STATE_LAWS
    assert STATE_LAWS and all(f'with law {law}' in contract.waits_for()['estimator']
                              for law in STATE_LAWS)


def test_qos_depth():
    assert contract.qos_depth('graph', lockstep=True) == 5000
    assert contract.qos_depth('graph', lockstep=False) == 100
    assert contract.qos_depth('recording', True, queue_depth=7) == 7
    assert contract.qos_depth('recording', True) == contract.RECORDER_PARAMS[
        'queue_depth'].default
    with pytest.raises(KeyError, match="QoS kind 'fast': unknown"):
        contract.qos_depth('fast', True)


# The nodes, created in one process ------------------------------------------------------

_RCLPY_SERVICES = ('describe_parameters', 'get_parameter_types', 'get_parameters',
                   'list_parameters', 'set_parameters', 'set_parameters_atomically',
                   'get_type_description')


def _type_name(cls, kind):
    return f'{cls.__module__.split(".")[0]}/{kind}/{cls.__name__}'


def _node_class(executable):
    import importlib
    from rclpy.node import Node
    module = importlib.import_module(contract.node(executable).entry_point.split(':')[0])
    classes = [c for c in vars(module).values() if inspect.isclass(c) and
               issubclass(c, Node) and c.__module__ == module.__name__]
    assert len(classes) == 1, (executable, classes)
    return classes[0]


def _actual(node, clients):
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy
    # rclpy's own lists (a node class may give the names another meaning)
    publishers, subscriptions, services = (
        list(getattr(Node, name).fget(node)) for name in ('publishers', 'subscriptions',
                                                          'services'))

    def endpoint(entity):
        qos = entity.qos_profile
        assert qos.history == HistoryPolicy.KEEP_LAST, entity.topic_name
        assert qos.durability == DurabilityPolicy.VOLATILE, entity.topic_name
        return (entity.topic_name, _type_name(entity.msg_type, 'msg'),
                qos.reliability == ReliabilityPolicy.RELIABLE, qos.depth)

    services = sorted((node.resolve_service_name(s.srv_name), _type_name(s.srv_type, 'srv'))
                      for s in services
                      if s.srv_name.rsplit('/', 1)[-1] not in _RCLPY_SERVICES)
    return {'publishes': sorted(endpoint(p) for p in publishers
                                if p.topic_name != '/parameter_events'),
            'subscribes': sorted(endpoint(s) for s in subscriptions),
            'services': services, 'clients': sorted(clients)}


def _expected(node, spec, settings):
    def endpoint(e):
        depth = contract.qos_depth(e.qos, settings['lockstep'], settings.get('queue_depth'))
        return (node.resolve_topic_name(e.name), e.topic.type,
                contract.qos_reliable(e.qos, settings['lockstep']), depth)

    def applies(service):
        return service.when is None or service.when.holds(settings)

    return {'publishes': sorted(endpoint(e) for e in spec.publishers(settings)),
            'subscribes': sorted(endpoint(e) for e in spec.subscriptions(settings)),
            'services': sorted((node.resolve_service_name(s.name), s.type)
                               for s in spec.services if applies(s)),
            'clients': sorted((node.resolve_service_name(s.name), s.type)
                              for s in spec.clients if applies(s))}


def _settings(spec, sections):
    # The node's parameters, use_sim_time and the graph's mode as the node knows it: the
    # plant's clock_mode (the estimator and controller read it from the plant), else
    # use_sim_time (see contract.Condition).
    section = dict(sections.get(spec.name, {}))
    use_sim_time = bool(section.pop('use_sim_time', False))
    settings = spec.parameters.validate(section, source='test')
    plant = PLANT_PARAMS.validate(sections.get('suspension_plant', {}))
    lockstep = plant['clock_mode'] == 'lockstep' if spec.executable in (
        'plant', 'estimator', 'controller', 'ride_monitor') else use_sim_time
    settings.update(use_sim_time=use_sim_time, lockstep=lockstep,
                    wheels=all(plant[f'vehicle.wheel_mass_{a}'] > 0.0 for a in AXLES))
    return settings


def _graph_case(tmp_path, overrides):
    """Write the paper's scenario with ``overrides`` (node -> flat values); return it."""
    document = yaml.safe_load(PAPER.read_text())
    for node, values in overrides.items():
        section = document.setdefault(node, {'ros__parameters': {}})['ros__parameters']
        section.update(values)
    path = tmp_path / 'scenario.yaml'
    path.write_text(yaml.safe_dump(document))
    sections = {name: flatten(body['ros__parameters']) for name, body in document.items()}
    return path, sections


CASES = {
    'lockstep': ({
        'road_profile': {'use_sim_time': True},
        'bump_estimator': {'use_sim_time': True},
        'suspension_controller': {'use_sim_time': True, 'law': 'lqr'},
        'recorder': {'use_sim_time': True},
    }, ('plant', 'road_profile', 'estimator', 'controller', 'recorder')),
    'realtime': ({
        'suspension_plant': {'clock_mode': 'realtime'},
        'suspension_controller': {'law': 'preview'},
    }, ('plant', 'road_profile', 'estimator', 'controller')),
    'odometry': ({'road_profile': {'speed_source': 'odom', 'use_sim_time': True}},
                 ('road_profile',)),
    # road preview from perception: road_profile publishes road/preview, the controller
    # reads it (and road_profile's perception parameters)
    'perception': ({
        'suspension_plant': {'road_input': 'displacement', **{
            f'vehicle.{name}_{axle}': value for axle in AXLES
            for name, value in (('wheel_mass', 40.0), ('k_tire', 2e5))}},
        'road_profile': {'use_sim_time': True, 'perception.enabled': True,
                         'perception.front_offset': 2.0},
        'bump_estimator': {'use_sim_time': True},
        'suspension_controller': {'use_sim_time': True, 'law': 'preview',
                                  'preview.front_source': 'perception'},
    }, ('plant', 'road_profile', 'estimator', 'controller')),
    # the ride monitor on a car with wheels (its tire-load inputs), driving (odom)
    'ride': ({'suspension_plant': {f'vehicle.{name}_{axle}': value for axle in AXLES
                                   for name, value in (('wheel_mass', 40.0),
                                                       ('k_tire', 2e5))},
              'ride_monitor': {'drive.enabled': True}}, ('plant', 'ride_monitor')),
}


@pytest.mark.parametrize('case', list(CASES))
def test_every_node_has_exactly_the_contracts_endpoints(case, tmp_path, monkeypatch):
    from ros_process import private_domain_id
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    overrides, executables = CASES[case]
    overrides = {node: dict(values) for node, values in overrides.items()}
    if 'recorder' in executables:
        overrides['recorder']['bag'] = str(tmp_path / 'bag')
    path, sections = _graph_case(tmp_path, overrides)
    monkeypatch.setenv('ROS_DOMAIN_ID', str(private_domain_id()))
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    # The service clients a node creates while it starts (fetch_parameters destroys them),
    # its own or its hidden helper's (a PeerReader: its owner's, in the owner's namespace).
    clients, create_client = {}, Node.create_client

    def recording_client(node, srv_type, srv_name, *args, **kwargs):
        clients.setdefault(getattr(node, 'owner', node).get_name(), []).append(
            (node.resolve_service_name(srv_name), _type_name(srv_type, 'srv')))
        return create_client(node, srv_type, srv_name, *args, **kwargs)

    monkeypatch.setattr(Node, 'create_client', recording_client)
    rclpy.init(args=['--ros-args', '--params-file', str(path)])
    executor = SingleThreadedExecutor()
    spinner = threading.Thread(target=executor.spin, daemon=True)
    nodes = {}
    try:
        spinner.start()
        # Each node's endpoints as it starts (road_profile drops suspension/state once the
        # plant's first state is in); then it spins, so that the plant and the estimator
        # answer get_parameters while the later ones start.
        for executable in executables:
            spec = contract.node(executable)
            node = nodes[executable] = _node_class(executable)()
            assert node.get_name() == spec.name
            assert _actual(node, clients.get(spec.name, [])) == \
                _expected(node, spec, _settings(spec, sections)), executable
            executor.add_node(node)
    finally:
        # the spin ends before a node goes: the graph is complete here, and a plant that
        # started stepping must not publish through a destroyed publisher
        executor.shutdown(timeout_sec=5.0)
        spinner.join(timeout=5.0)
        for node in nodes.values():
            node.destroy_node()
        rclpy.try_shutdown()
