# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The parameter tables of the bump_estimator and suspension_controller nodes.

The ``method`` and ``law`` parameters take their choices and description from the
registries (:data:`~active_suspension.control.estimators.ESTIMATORS`,
:data:`~active_suspension.control.laws.LAWS`), and each registration's parameter group
(``observer.*``, ``skyhook.*``, ...) follows the node's own parameters in registration order.

"""

from active_suspension.control.estimators import ESTIMATORS
from active_suspension.control.laws import LAWS
from active_suspension.params import Param, ParamTable
from active_suspension.vehicle import AXLES

#: The package's own joints of sensors/suspension (the contract's SUSPENSION_JOINTS).
_SUSPENSION_JOINTS = AXLES + tuple(f'actuator_{axle}' for axle in AXLES)


def _choices_text(registry):
    # "'a' (what a does), 'b' (what b does) or 'c' (...)", in registration order
    items = [f"'{name}' ({spec.summary})" for name, spec in registry.items()]
    return items[0] if len(items) == 1 else ', '.join(items[:-1]) + ' or ' + items[-1]


def _groups(registry):
    return [param for spec in registry.values() for param in spec.parameters]


def _input_params(what, fallback):
    # The input checks of the estimator and controller nodes (not used offline).
    return [
        Param('input_timeout', float, 0.25,
              f'Wall time without a complete step of {what} after which they are stale: '
              f'/diagnostics ERROR naming them; in realtime mode {fallback} [s]', 0.001,
              60.0, read_only=True),
        Param('input_max_ahead', float, 0.1,
              'A message stamped further ahead than this of the node clock (lockstep: of '
              "the newer of /clock plus one step, as the plant sends a step's sensors "
              'before its /clock, and the last step) is dropped and counted [s]', 0.0,
              3600.0, read_only=True),
        Param('input_max_age', float, 0.5,
              'Realtime mode: a message older than this when it arrives is dropped and '
              'counted (lockstep: any stamp before the last step is) [s]', 0.001, 3600.0,
              read_only=True),
    ]


def _car_params(peers):
    # A car without the simulator (not used offline).
    return [
        Param('model_file', str, '',
              'A scenario file whose suspension_plant section describes the vehicle (and '
              f'its clock_mode), read at configure instead of asking the {peers} nodes, '
              'whose sections it also holds (a path, or package://PACKAGE/PATH in its share '
              'directory): a car without the simulator; empty: ask the '
              'nodes', read_only=True),
    ]


def _lifecycle_params(inactive):
    # The managed (lifecycle) node's start (not used offline).
    return [
        Param('autostart', bool, True,
              'Configure and activate at start-up, as a node that is not managed; false: '
              'wait unconfigured for a lifecycle manager (ros2 lifecycle set). Inactive, '
              f'the node {inactive}', read_only=True),
    ]


ESTIMATOR_PARAMS = ParamTable('bump_estimator', [
    Param('method', str, 'direct',
          'How the road (bump) force is estimated: ' + _choices_text(ESTIMATORS),
          choices=tuple(ESTIMATORS), read_only=True),
    Param('processing_delay', float, 0.0,
          'DAQ processing delay of the estimate; a whole number of plant steps [s]',
          0.0, 1.0, read_only=True),
    Param('sensors.suspension_joints', str, ', '.join(_SUSPENSION_JOINTS),
          'The joints of sensors/suspension: the front and rear struts, then the front and '
          "rear actuators, comma-separated; names other than the package's are read by "
          "name among all of the message's joints (a joint_state_broadcaster's), the "
          'others ignored', read_only=True),
] + _groups(ESTIMATORS) + _input_params(
    'sensors', 'the estimator restarts its filter when they return') + _car_params(
    'suspension_plant') + _lifecycle_params(
    'reads no sensors and publishes no estimates (the controller falls back to passive)'))

CONTROLLER_PARAMS = ParamTable('suspension_controller', [
    Param('law', str, 'counter_force', 'Control law: ' + _choices_text(LAWS),
          choices=tuple(LAWS), read_only=True),
    Param('active', bool, True, "The paper's ON/OFF switch of the active system"),
    Param('gain', float, 1.0, 'Gain of the counter-force on the estimated road force [-]',
          0.0, 10.0),
    Param('processing_delay', float, 0.001,
          'Controller processing delay; a whole number of plant steps [s]', 0.0, 1.0,
          read_only=True),
    Param('effort_command.joints', str, '',
          "Also send each command in ros2_control's effort convention: the joints of a "
          'forward command controller, comma-separated in its order (its joints '
          'parameter), each effort_command.front_joint or rear_joint; published on '
          'effort_controller/commands (std_msgs/Float64MultiArray, one effort per joint); '
          'empty: not sent', read_only=True),
    Param('effort_command.front_joint', str, 'actuator_front',
          "The front axle's actuator joint in effort_command.joints", read_only=True),
    Param('effort_command.rear_joint', str, 'actuator_rear',
          "The rear axle's actuator joint in effort_command.joints", read_only=True),
] + _groups(LAWS) + _input_params(
    'estimates', 'the controller commands zero force (passive) until they return, then '
    'restarts its law') + _car_params(
    'suspension_plant, bump_estimator (and, for the preview law, road_profile)'
) + _lifecycle_params('answers every step with zero force (passive)'))
