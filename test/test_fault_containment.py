# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Containment: ``suspension bringup`` keeps its graph on a private domain, discovery local.

What the nodes get (their /proc/<pid>/environ) and, while the graph runs, what their
processes bind (the inodes of /proc/<pid>/fd in /proc/<pid>/net/{udp,tcp,udp6,tcp6}).
Measured with rmw_fastrtps (Jazzy) and ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``: no TCP
socket, no multicast (nothing on the domain's multicast ports 7400 + 250 d and + 1), data
over shared memory; but the UDP sockets are bound to 0.0.0.0, not 127.0.0.1: the
participant's discovery and user unicast ports of the domain (7400 + 250 d + 10 + 2 i,
+ 11 + 2 i), a port from 7010 up (one per participant on the machine, whatever the domain;
bound when the node is created, not by rclpy.init), and two ephemeral sending sockets (one
on 0.0.0.0, one on the host's address). Those are exactly what this test allows. A Fast
DDS XML profile restricting UDP to 127.0.0.1 (interfaceWhiteList, unicast locators
127.0.0.1, no builtin transports, ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT) binds
every socket to loopback and three plain pub/sub processes found each other with it; in
the four-node graph two runs failed (a get_parameters reply never came), but at the same
time the graph failed so without the profile too (an executor change being made in the
nodes), so that result is open and bringup does not use the profile yet.

"""

from pathlib import Path
import subprocess
import sys

from active_suspension.contract import GRAPH
import pytest
from ros_process import (
    child_pid, ON_PRIVATE_DOMAIN, private_domain_id, process_sockets, rtps_ports,
    sigint_as_in_a_terminal, wait_for)

pytestmark = pytest.mark.slow

PAPER = Path(__file__).resolve().parents[1] / 'config' / 'paper_bump.yaml'
SUSPENSION = str(Path(sys.prefix) / 'bin' / 'suspension')
NODES = tuple(spec.executable for spec in GRAPH)
#: Ports rmw_fastrtps binds on 0.0.0.0 whatever the domain, one per participant on the
#: machine, the shared-memory transport's (fastrtps_port7xxx in /dev/shm), taken from 7000
#: up as they are free (measured: 7000 in a clean CI run, 7010 for a lone node, 7011,
#: 7014-7016 beside others), below the RTPS ports of domain 0 (7400).
FIXED_PORTS = range(7000, 7400)
#: Listening TCP state in /proc/net/tcp.
TCP_LISTEN = '0A'


def ephemeral_range():
    low, high = Path('/proc/sys/net/ipv4/ip_local_port_range').read_text().split()
    return int(low), int(high)


def environment_of(pid):
    entries = Path(f'/proc/{pid}/environ').read_bytes().split(b'\0')
    return dict(entry.decode(errors='replace').split('=', 1) for entry in entries
                if b'=' in entry)


def test_bringup_graph_is_private_and_binds_only_what_dds_needs(tmp_path):
    domain_id = 100 + private_domain_id()
    process = subprocess.Popen(
        [SUSPENSION, 'bringup', str(PAPER), '--duration', '600', '--domain-id', str(domain_id),
         ON_PRIVATE_DOMAIN, '--log-dir', str(tmp_path / 'logs'), '--timeout', '50'],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL,
        preexec_fn=sigint_as_in_a_terminal)
    try:
        plant_log = tmp_path / 'logs' / 'plant.log'
        assert wait_for(lambda: process.poll() is not None or (
            plant_log.exists() and 'graph connected' in plant_log.read_text()), 50.0,
            interval=0.1), 'the graph did not connect'
        pids = {name: child_pid(process.pid, name) for name in NODES}
        assert None not in pids.values(), pids
        environments = {name: environment_of(pid) for name, pid in pids.items()}
        sockets = {name: process_sockets(pid) for name, pid in pids.items()}
    finally:
        if process.poll() is None:
            process.send_signal(2)
        try:
            process.communicate(timeout=30.0)
        except subprocess.TimeoutExpired:
            process.kill()
            process.communicate()

    for name, environment in environments.items():
        assert environment['ROS_DOMAIN_ID'] == str(domain_id), name
        assert environment['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST', name
        assert 'ROS_STATIC_PEERS' not in environment, name

    ports = rtps_ports(domain_id)
    unicast = ports['discovery unicast'] | ports['user unicast']
    multicast = ports['discovery multicast'] | ports['user multicast']
    low, high = ephemeral_range()
    report = []
    for name, found in sockets.items():
        assert found, f'{name} holds no internet socket: not measured'
        for socket in found:
            report.append(f'{name} {socket["protocol"]} {socket["address"]}:{socket["port"]}')
            assert socket['protocol'] == 'udp', (name, socket)       # no TCP, no IPv6
            assert socket['port'] not in multicast, (name, socket)  # no multicast discovery
            loopback = socket['address'].startswith('127.')
            wildcard = socket['address'] == '0.0.0.0'
            allowed = (loopback or socket['port'] in unicast or socket['port'] in FIXED_PORTS
                       or low <= socket['port'] <= high)
            assert allowed, (name, socket)
            assert loopback or wildcard or low <= socket['port'] <= high, (name, socket)
        listening = [s for s in found if s['protocol'].startswith('tcp')
                     and s['state'] == TCP_LISTEN]
        assert listening == [], (name, listening)
        # Each participant has its discovery and user unicast ports of the domain (Fast DDS
        # opens a second one now and then: seen in a clean CI run).
        assert len([s for s in found if s['port'] in ports['discovery unicast']]) >= 1, name
        assert len([s for s in found if s['port'] in ports['user unicast']]) >= 1, name
    print('\nsockets of the graph (domain %d): ' % domain_id + '; '.join(report))


def test_graph_environment_sets_a_private_domain_and_local_discovery(monkeypatch):
    from active_suspension.cli.bringup import graph_environment
    monkeypatch.delenv('ROS_DOMAIN_ID', raising=False)
    monkeypatch.setenv('ROS_STATIC_PEERS', '192.0.2.99')
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'SUBNET')
    environment = graph_environment()
    assert 101 <= int(environment['ROS_DOMAIN_ID']) <= 232
    assert environment['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    assert 'ROS_STATIC_PEERS' not in environment
    assert graph_environment(7)['ROS_DOMAIN_ID'] == '7'
