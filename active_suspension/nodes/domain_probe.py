# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Which nodes of the package are running on this ROS domain: ``suspension bringup``'s look.

``python -m active_suspension.nodes.domain_probe [SECONDS]`` joins the domain of its
environment (``ROS_DOMAIN_ID``) as a node of its own, waits up to SECONDS (default
:data:`DISCOVERY_WAIT`) for discovery, and prints one line per node of the package's graph
it sees (``/ns/name``), nothing when there is none. Bringup runs it before it starts a
graph on a domain it did not pick itself, and refuses to start a second graph there.

"""

import sys
import time

from active_suspension.contract import node_names
import rclpy

#: Wall time the probe waits for discovery [s]. Fast DDS on an idle machine lists a running
#: graph's nodes within 0.4 s; while that graph runs flat out in lockstep beside another busy
#: process its nodes answer late: 1.5 s found none of them in 1 of 2 tries (bringup then
#: started a second graph, stopped by the foreign publishers), 3 s found some in 5 of 5.
DISCOVERY_WAIT = 3.0


def graph_nodes(node):
    """Return the package's graph nodes ``node`` sees (``/ns/name``, sorted)."""
    names = set(node_names())
    return sorted(f'{namespace.rstrip("/")}/{name}'
                  for name, namespace in node.get_node_names_and_namespaces()
                  if name in names)


def main(argv=None):
    """Print the package's nodes on this domain; return 0."""
    argv = sys.argv[1:] if argv is None else argv
    wait = float(argv[0]) if argv else DISCOVERY_WAIT
    rclpy.init(args=[])
    try:
        node = rclpy.create_node('suspension_bringup_probe')
        deadline = time.monotonic() + wait
        found = []
        while time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
            if not found and graph_nodes(node):
                # one seen: a moment more for the rest of its graph to be listed
                deadline = min(deadline, time.monotonic() + 0.5)
            found = graph_nodes(node)
        for name in found:
            print(name)
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
