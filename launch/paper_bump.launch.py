# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Launch the paper's bump scenario: the four nodes of the graph, one parameters file.

``ros2 launch active_suspension paper_bump.launch.py [params_file:=F] [active:=true|false]
[namespace:=NS]`` starts ``road_profile``, ``estimator``, ``plant`` and ``controller`` with
the scenario file installed in the package's share directory (or ``params_file``), every
node but the plant on simulated time (the plant's lockstep ``/clock``), as ``suspension
bringup`` does. In a namespace the file's keys apply as rcl resolves them for
``/NS/<node>`` (``/NS/suspension_plant:``, ``/**/suspension_plant:``, ``/**:``; a plain
``suspension_plant:`` key does not, and the node warns that it runs on its defaults).

"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = 'active_suspension'
SCENARIO = os.path.join('config', 'paper_bump.yaml')


def generate_launch_description():
    """Return the four nodes of the paper's scenario."""
    default_file = os.path.join(get_package_share_directory(PACKAGE), SCENARIO)
    params_file = LaunchConfiguration('params_file')
    active = LaunchConfiguration('active')
    namespace = LaunchConfiguration('namespace')
    sim_time = {'use_sim_time': True}
    return LaunchDescription([
        DeclareLaunchArgument('params_file', default_value=default_file,
                              description='scenario (ROS 2 parameters file)'),
        DeclareLaunchArgument('active', default_value='true',
                              description="the paper's switch of the active system"),
        DeclareLaunchArgument('namespace', default_value='',
                              description='namespace of the four nodes (as -r __ns:=/NS)'),
        Node(package=PACKAGE, executable='road_profile', name='road_profile',
             namespace=namespace, parameters=[params_file, sim_time], output='screen'),
        Node(package=PACKAGE, executable='estimator', name='bump_estimator',
             namespace=namespace, parameters=[params_file, sim_time], output='screen'),
        Node(package=PACKAGE, executable='plant', name='suspension_plant',
             namespace=namespace, parameters=[params_file], output='screen'),
        Node(package=PACKAGE, executable='controller', name='suspension_controller',
             namespace=namespace, parameters=[params_file, sim_time, {'active': active}],
             output='screen'),
    ])
