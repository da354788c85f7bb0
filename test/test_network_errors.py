# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""Ill-posed networks and malformed files are refused with the file, key and problem named."""

import textwrap

from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.network import (
    capacitance, compile_network, conductance, coupled_capacitance, flow_source, inductance,
    load_netlist, Network, NetworkError, potential_source, transformer)
from active_suspension.scenario import load_scenario, ScenarioError
from active_suspension.sim.offline import simulate
import pytest


def _compile(nodes, *elements):
    return compile_network(Network('n', nodes, elements))


def test_node_without_a_path_for_its_flow():
    with pytest.raises(NetworkError, match=r'nodes \[\'a\'\] have no path.*\'push\''):
        _compile(['a', 'b'], capacitance('m', 'b', mass=1.0), flow_source('push', 'ground', 'a'))


def test_loop_of_capacitors_and_potential_sources():
    with pytest.raises(NetworkError, match=r'loop of capacitors and potential sources: '
                                           r'\'shaker\' closes a loop with \[\'mass\'\]'):
        _compile(['a'], capacitance('mass', 'a', mass=10.0), potential_source('shaker', 'ground',
                                                                              'a'))


def test_cut_set_of_inductors_and_flow_sources():
    """Two springs in series with a force at their joint and no mass there."""
    with pytest.raises(NetworkError, match=r'nodes \[\'joint\'\] are joined .* only by inductors '
                                           r'and flow sources .*\'upper\', \'lower\', \'push\''):
        _compile(['body', 'joint'], capacitance('m', 'body', mass=1.0),
                 inductance('upper', 'body', 'joint', stiffness=1.0),
                 inductance('lower', 'joint', stiffness=1.0),
                 flow_source('push', 'ground', 'joint'))


def test_element_on_an_unknown_node():
    with pytest.raises(NetworkError, match=r'element \'spring\': unknown node \'axle\''):
        Network('n', ['body'], [inductance('spring', 'axle', stiffness=1.0)])


def test_singular_mass_matrix():
    with pytest.raises(NetworkError, match=r'element \'body\': singular mass matrix'):
        coupled_capacitance('body', ['front', 'rear'], [[500.0, 500.0], [500.0, 500.0]])


def test_singular_network_mass_matrix():
    """An inerter between two nodes with no capacitance to ground: E_c is singular."""
    with pytest.raises(NetworkError, match=r'singular mass \(capacitance\) matrix over nodes '
                                           r'\[\'a\', \'b\'\] \(elements \[\'inerter\'\]\)'):
        _compile(['a', 'b'], capacitance('inerter', 'a', 'b', value=250.0),
                 conductance('da', 'a', damping=1.0), conductance('db', 'b', damping=1.0))


def test_capacitances_that_cancel():
    """+C and -C in parallel: no net mass, each capacitor's flow would need dF/dt."""
    with pytest.raises(NetworkError, match=r'element \'plus\': its potential follows an input '
                                           r'directly \(capacitances that cancel'):
        _compile(['a'], capacitance('plus', 'a', value=250.0),
                 capacitance('minus', 'a', value=-250.0), conductance('d', 'a', damping=2.0),
                 flow_source('push', 'ground', 'a'))


def test_lever_between_two_masses_is_not_index_one():
    with pytest.raises(NetworkError, match=r'not index 1.*\'lever\''):
        _compile(['a', 'b'], capacitance('ma', 'a', mass=1.0), capacitance('mb', 'b', mass=1.0),
                 transformer('lever', ('a', 'ground'), ('b', 'ground'), 2.0))


def test_duplicate_element_name():
    with pytest.raises(NetworkError, match="duplicate element name 'k'"):
        Network('n', ['a'], [inductance('k', 'a', stiffness=1.0),
                             inductance('k', 'a', stiffness=2.0)])


NETLIST = """\
name: quarter
nodes: [body]
elements:
  - {name: mass, kind: capacitance, nodes: [body, ground], mass: 400}
  - {name: spring, kind: inductance, nodes: [body, ground], stiffness: 20000}
"""

BAD_NETLISTS = {
    'unknown-key': (NETLIST.replace('stiffness: 20000', 'stifness: 20000'),
                    r'elements\[1\] \(spring\)\.stifness: unknown key for a inductance'),
    'wrong-type': (NETLIST.replace('mass: 400', "mass: 'heavy'"),
                   r'elements\[0\] \(mass\)\.mass: expected a number, got \'heavy\''),
    'missing-value': (NETLIST.replace(', stiffness: 20000', ''),
                      r'elements\[1\] \(spring\): give exactly one of inductance, stiffness '
                      r'\(missing value\)'),
    'unknown-node': (NETLIST.replace('[body, ground], stiffness', '[axle, ground], stiffness'),
                     r'elements\[1\] \(spring\): element \'spring\': unknown node \'axle\''),
    'unknown-kind': (NETLIST.replace('kind: inductance', 'kind: spring'),
                     r'elements\[1\] \(spring\)\.kind: unknown kind \'spring\''),
    'negative-stiffness': (NETLIST.replace('20000', '-20000'),
                           r'elements\[1\] \(spring\)\.stiffness: must be positive'),
    'missing-nodes': (NETLIST.replace('nodes: [body]\n', ''), r'nodes: missing'),
    'not-yaml': ('elements: [', r'not valid YAML'),
}


@pytest.mark.parametrize('text, message', BAD_NETLISTS.values(), ids=BAD_NETLISTS.keys())
def test_malformed_netlist_names_file_key_and_problem(tmp_path, text, message):
    path = tmp_path / 'car.yaml'
    path.write_text(text)
    with pytest.raises(NetworkError, match=message) as caught:
        load_netlist(path)
    assert str(caught.value).startswith(str(path))


def test_good_netlist_loads():
    import tempfile
    with tempfile.NamedTemporaryFile('w', suffix='.yaml') as stream:
        stream.write(NETLIST)
        stream.flush()
        network = load_netlist(stream.name)
    assert [e.name for e in network.elements] == ['mass', 'spring']
    assert network.element('spring').value == pytest.approx(1 / 20000.0)


SCENARIO = """\
suspension_plant:
  ros__parameters:
    rate_hz: 1000.0
    vehicle:
      mass: 1500.0
"""

BAD_SCENARIOS = {
    'unknown-key': (SCENARIO.replace('mass: 1500.0', 'mas: 1500.0'),
                    r'suspension_plant\.vehicle\.mas: unknown parameter'),
    'wrong-type': (SCENARIO.replace('mass: 1500.0', 'mass: heavy'),
                   r'suspension_plant\.vehicle\.mass: expected a number, got \'heavy\''),
    'missing-value': (SCENARIO.replace('mass: 1500.0', 'mass:'),
                      r'suspension_plant\.vehicle\.mass: expected a number, got None'),
    'out-of-range': (SCENARIO.replace('rate_hz: 1000.0', 'rate_hz: -5.0'),
                     r'suspension_plant\.rate_hz: -5 is below the minimum 1'),
    'unknown-node': ('suspension_plnt:\n  ros__parameters: {}\n',
                     r'suspension_plnt: unknown node'),
    'no-ros-parameters': ('suspension_plant:\n  rate_hz: 5\n',
                          r'suspension_plant: a section must hold exactly one key, '
                          r'ros__parameters'),
    'wrong-choice': (SCENARIO.replace('rate_hz: 1000.0', 'body_model: beam'),
                     r'suspension_plant\.body_model: \'beam\' is not one of: coupled, star, '
                     r'levers'),
}


@pytest.mark.parametrize('text, message', BAD_SCENARIOS.values(), ids=BAD_SCENARIOS.keys())
def test_malformed_scenario_names_file_key_and_problem(tmp_path, text, message):
    path = tmp_path / 'scenario.yaml'
    path.write_text(text)
    with pytest.raises(ScenarioError, match=message) as caught:
        load_scenario(path).params(PLANT_PARAMS)
    assert str(caught.value).startswith(str(path))


def test_missing_scenario_file(tmp_path):
    with pytest.raises(ScenarioError, match=r'nothere\.yaml: cannot read the scenario file'):
        load_scenario(tmp_path / 'nothere.yaml')


def test_contradicting_sections_are_refused(tmp_path):
    path = tmp_path / 'scenario.yaml'
    path.write_text(textwrap.dedent("""\
        road_profile:
          ros__parameters:
            wheelbase: 3.0
        suspension_plant:
          ros__parameters:
            vehicle: {a_front: 2.0, a_rear: 2.0}
        """))
    with pytest.raises(ScenarioError, match=r'road_profile\.wheelbase: 3 m differs from the '
                                            r'vehicle\'s a_front \+ a_rear = 4 m'):
        simulate(path)
