# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
What a recording of the node graph holds: the package's topics and the recorder's parameters.

Plain Python, no rclpy: the ``recorder`` node declares its parameters from
:data:`RECORDER_PARAMS`, the README's table is generated from it, and the report reads the
topics named in :data:`PACKAGE_TOPICS`.

"""

from active_suspension.params import Param, ParamTable

#: The package's topics (relative names, as the nodes use them) and their message types.
PACKAGE_TOPICS = (
    ('road/profile', 'sensor_msgs/msg/JointState'),
    ('suspension/state', 'sensor_msgs/msg/JointState'),
    ('sensors/imu', 'sensor_msgs/msg/Imu'),
    ('sensors/suspension', 'sensor_msgs/msg/JointState'),
    ('sensors/road_force', 'sensor_msgs/msg/JointState'),
    ('actuator/state', 'sensor_msgs/msg/JointState'),
    ('estimate/road_force', 'sensor_msgs/msg/JointState'),
    ('estimate/state', 'sensor_msgs/msg/JointState'),
    ('actuator/command', 'sensor_msgs/msg/JointState'),
    ('clock', 'rosgraph_msgs/msg/Clock'),
    ('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray'),
)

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
    Param('topics', str, ', '.join(name for name, _ in PACKAGE_TOPICS),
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
