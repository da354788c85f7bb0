# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The simulated vehicle: the bicycle network, compiled and discretised for one step.

Step semantics (shared by the offline engine and the plant node): at step ``k`` the plant
holds the state ``x[k]`` at time ``t[k] = k dt``; the road sampled at ``t[k]`` and the
actuator force commanded for step ``k`` are held constant over ``[t[k], t[k+1])`` (zero-order
hold, exact for the paper's rectangular bump), and ``x[k+1]`` follows exactly. Physical
limits are :mod:`active_suspension.model.limits`.

"""

from dataclasses import dataclass, field

from active_suspension.model.limits import LimitsConfig, PhysicalLimits
from active_suspension.network import compile_network
from active_suspension.vehicle import AXLES, bicycle_network, BicycleParameters
import numpy as np


@dataclass(frozen=True)
class PlantConfig:
    """What the plant is made of: vehicle, body description, road input, step."""

    vehicle: BicycleParameters
    body_model: str
    road_input: str
    dt: float
    limits: LimitsConfig = field(default_factory=LimitsConfig)

    @classmethod
    def from_params(cls, params):
        """From the validated flat parameters of the suspension_plant table."""
        return cls(BicycleParameters.from_params(params), params['body_model'],
                   params['road_input'], 1.0 / params['rate_hz'],
                   LimitsConfig.from_params(params))


class VehiclePlant:
    """
    The half-car as a discrete model with named inputs.

    Parameters
    ----------
    config : PlantConfig

    Attributes
    ----------
    network : Network
    model : StateSpace
        Continuous model; states include the body displacements ``z_front``, ``z_rear``.
    discrete : DiscreteStateSpace
        Its exact zero-order-hold discretisation for ``config.dt``.
    limits : PhysicalLimits or None
        The hybrid model of ``config.limits`` (built on first use); None without limits.

    """

    def __init__(self, config: PlantConfig):
        self.config = config
        self.vehicle = config.vehicle
        self.network = bicycle_network(self.vehicle, body=config.body_model,
                                       road_input=config.road_input)
        integrate = [n for n in self.network.nodes
                     if n in AXLES or n.startswith(('wheel_', 'road_'))]
        self.model = compile_network(self.network, integrate=integrate)
        self.discrete = self.model.discretize(config.dt)
        index = self.model.input_index
        self.road_columns = [index(self.road_input_name(axle)) for axle in AXLES]
        self.actuator_columns = [index(f'F_act_{axle}') for axle in AXLES]
        if config.road_input == 'force':
            self._road_gain = np.array([self.vehicle.road_stiffness(a) for a in AXLES])
        else:
            self._road_gain = None
        self._limits = None

    @property
    def limits(self):
        """Return the :class:`PhysicalLimits` of this plant, or None when no limit applies."""
        if self._limits is None and self.config.limits.enabled(self.vehicle):
            self._limits = PhysicalLimits(self)
        return self._limits

    def road_input_name(self, axle):
        """Return the model input that carries the road at ``axle`` (F_road or v_road)."""
        return f'F_road_{axle}' if self.config.road_input == 'force' else f'v_road_{axle}'

    @property
    def dt(self):
        """Step [s]."""
        return self.config.dt

    def inputs(self, road_height, road_rate, actuator_force):
        """
        Build the model's input vector(s) from road and actuator values per axle.

        Parameters
        ----------
        road_height, road_rate : array_like, shape (..., 2)
            Road height [m] and its rate [m/s] under (front, rear).
        actuator_force : array_like, shape (..., 2)
            Actuator force [N] (front, rear), positive lifting the body.

        Returns
        -------
        ndarray, shape (..., m)
            ``F_road = K z_road`` (Eq. 2) in force mode, ``v_road`` in displacement mode.

        """
        road_height = np.asarray(road_height, dtype=float)
        shape = road_height.shape[:-1] + (self.model.ninputs,)
        u = np.zeros(shape)
        u[..., self.road_columns] = self.road_values(road_height, road_rate)
        u[..., self.actuator_columns] = actuator_force
        return u

    def road_values(self, road_height, road_rate):
        """
        Return the model's road inputs (its ``road_columns`` of :meth:`inputs`), (..., 2).

        ``F_road = K z_road`` in force mode, else ``v_road`` (``road_rate`` itself).

        """
        if self._road_gain is not None:
            return np.asarray(road_height, dtype=float) * self._road_gain
        return road_rate
