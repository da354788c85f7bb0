# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Comfort and safety metrics for suspension studies (plain numpy/scipy, no rclpy).

* :mod:`.weighting`: ISO 2631-1 frequency weightings, analogue and digital.
* :mod:`.comfort`: weighted r.m.s., VDV, MTVV, crest factor (ISO 2631-1 clause 6).
* :mod:`.signals`: r.m.s., peak, energy of a power signal split by sign.
* :mod:`.suspension`: suspension travel, dynamic tire load.
* :mod:`.summary`: the columns of a run, and its summary: every measure above of a run, as
  ``suspension simulate`` and ``suspension report`` give it.

All quantities in SI units.

"""

from active_suspension.metrics.comfort import comfort_metrics
from active_suspension.metrics.comfort import ComfortMetrics
from active_suspension.metrics.comfort import crest_factor
from active_suspension.metrics.comfort import mtvv
from active_suspension.metrics.comfort import MTVV_RATIO_LIMIT
from active_suspension.metrics.comfort import running_rms
from active_suspension.metrics.comfort import vdv
from active_suspension.metrics.comfort import VDV_RATIO_LIMIT
from active_suspension.metrics.comfort import weighted_rms
from active_suspension.metrics.signals import energy_balance
from active_suspension.metrics.signals import EnergyBalance
from active_suspension.metrics.signals import peak
from active_suspension.metrics.signals import rms
from active_suspension.metrics.suspension import dynamic_tire_load
from active_suspension.metrics.suspension import suspension_travel
from active_suspension.metrics.suspension import SuspensionTravel
from active_suspension.metrics.suspension import TireLoad
from active_suspension.metrics.weighting import frequency_weighting
from active_suspension.metrics.weighting import weight_signal
from active_suspension.metrics.weighting import weighting_laplace
from active_suspension.metrics.weighting import weighting_parameters
from active_suspension.metrics.weighting import weighting_sos
from active_suspension.metrics.weighting import WeightingParameters
from active_suspension.metrics.weighting import WEIGHTINGS

__all__ = [
    'ComfortMetrics', 'EnergyBalance', 'MTVV_RATIO_LIMIT', 'SuspensionTravel', 'TireLoad',
    'VDV_RATIO_LIMIT', 'WEIGHTINGS', 'WeightingParameters', 'comfort_metrics', 'crest_factor',
    'dynamic_tire_load', 'energy_balance', 'frequency_weighting', 'mtvv', 'peak', 'rms',
    'running_rms', 'suspension_travel', 'vdv', 'weight_signal', 'weighted_rms',
    'weighting_laplace', 'weighting_parameters', 'weighting_sos',
]
