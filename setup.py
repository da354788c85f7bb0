# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""Packaging for active_suspension (ament_python)."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'active_suspension'

# Executables: `ros2 run active_suspension <name>` resolves lib/active_suspension/<name>.
NODE_EXECUTABLES = [
    'road_profile = active_suspension.nodes.road_profile:main',
    'plant = active_suspension.nodes.plant:main',
    'estimator = active_suspension.nodes.estimator:main',
    'controller = active_suspension.nodes.controller:main',
    'recorder = active_suspension.nodes.recorder:main',
    'ride_monitor = active_suspension.nodes.ride_monitor:main',
    # several of the nodes above in one process (a component container)
    'composed = active_suspension.nodes.composed:main',
]
TOOLS = [
    'suspension = active_suspension.cli.main:main',
]

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*', 'bench', 'bench.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/config/netlists', glob('config/netlists/*.yaml')),
        ('share/' + package_name + '/launch', glob('launch/*.py')),
    ],
    # ROS dependencies are declared in package.xml; the pinned wheels for machines without
    # ROS live in requirements.txt, so pip never pulls ROS wheels into a ROS installation.
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='active_suspension maintainers',
    maintainer_email='maintainers@active-suspension.org',
    description='Active vehicle suspension simulation and control as a physical network.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': NODE_EXECUTABLES + TOOLS,
    },
)
