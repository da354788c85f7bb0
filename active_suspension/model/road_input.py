# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The road as the plant sees it over each step: samples for the sensors, forcing for the state.

A :class:`RoadInput` holds, for a run of ``T`` steps of a :class:`VehiclePlant`, the road at
the samples (height and rate under each axle at ``t[k]+``, what the sensors and the road
columns use) and the road's contribution to each step of the linear plant::

    x[k+1] = Ad x[k] + B_act F_act[k] + forcing[k]

with the actuator force held over the step (zero-order hold, as a real actuator command is).

"""

from dataclasses import dataclass

import numpy as np


@dataclass
class RoadInput:
    """
    The road of a run, per step.

    Attributes
    ----------
    t : ndarray, shape (T,)
        Sample times ``k dt`` [s].
    height, rate : ndarray, shape (T, 2)
        Road height [m] and rate [m/s] under (front, rear) at ``t[k]+``.
    forcing : ndarray, shape (T, n)
        The road's part of ``x[k+1]`` (last row zero: no step follows it).

    """

    t: np.ndarray
    height: np.ndarray
    rate: np.ndarray
    forcing: np.ndarray

    @property
    def steps(self):
        """Number of samples ``T``."""
        return len(self.t)


def sampled_road_input(plant, t, height, rate):
    """
    Return the :class:`RoadInput` of a road known only at its samples, held over each step.

    Parameters
    ----------
    plant : VehiclePlant
    t : ndarray, shape (T,)
    height, rate : ndarray, shape (T, 2)

    """
    height = np.asarray(height, dtype=float)
    rate = np.asarray(rate, dtype=float)
    forcing = plant.inputs(height, rate, np.zeros_like(height)) @ plant.discrete.B0.T
    forcing[-1] = 0.0
    return RoadInput(np.asarray(t, dtype=float), height, rate, forcing)
