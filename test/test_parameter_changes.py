# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Run-time parameter changes, as ``ros2 param set`` sends them (nodes/common.py).

Through the node's own ``set_parameters`` service, in process: an integer for a float
parameter is taken as a file takes it (``gain: 10``); a refusal gives the value as sent
(``10.000001 is above the maximum 10``, which ``%g`` printed as ``10``); an unknown name is
named with the node (rclpy's own answer is "Invalid access to undeclared parameter(s): []").

"""

from active_suspension.control.parameters import CONTROLLER_PARAMS
from active_suspension.nodes.common import changed_values, declare_parameters, init
from active_suspension.params import ParameterError
import pytest
from rcl_interfaces.msg import SetParametersResult
from rcl_interfaces.srv import SetParameters
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from ros_process import private_domain_id

TIMEOUT = 30.0  # [s] for one service call on a loaded machine


@pytest.fixture
def controller():
    """Return ``set(name, value) -> SetParametersResult`` on a node with the controller's table."""
    context = rclpy.Context()
    init(args=['controller'], context=context, domain_id=private_domain_id())
    node = Node('suspension_controller', context=context)
    declare_parameters(node, CONTROLLER_PARAMS)

    def on_set_parameters(parameters):      # as the controller node checks a change
        try:
            changed_values(node, CONTROLLER_PARAMS, parameters)
        except ParameterError as error:
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)
    node.add_on_set_parameters_callback(on_set_parameters)
    caller = Node('caller', context=context)
    client = caller.create_client(SetParameters, '/suspension_controller/set_parameters')
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(caller)
    assert client.wait_for_service(timeout_sec=TIMEOUT)

    def set_parameter(name, value):
        request = SetParameters.Request(parameters=[Parameter(name, value=value)
                                                    .to_parameter_msg()])
        future = client.call_async(request)
        executor.spin_until_future_complete(future, timeout_sec=TIMEOUT)
        assert future.done()
        return future.result().results[0]
    set_parameter.node = node
    yield set_parameter
    executor.shutdown()
    caller.destroy_node()
    node.destroy_node()
    context.try_shutdown()


def test_an_integer_for_a_float_parameter_is_taken(controller):
    result = controller('gain', 10)
    assert result.successful, result.reason
    value = controller.node.get_parameter('gain').value
    assert value == 10.0 and isinstance(value, float)


def test_a_refusal_gives_the_value_as_sent(controller):
    result = controller('gain', 10.000001)
    assert not result.successful
    assert result.reason == 'gain: 10.000001 is above the maximum 10'
    assert controller.node.get_parameter('gain').value == 1.0


def test_an_unknown_name_is_named_with_the_node(controller):
    result = controller('gian', 2.0)
    assert not result.successful
    assert result.reason.startswith('/suspension_controller: gian: unknown parameter (known: ')
    assert 'gain' in result.reason
