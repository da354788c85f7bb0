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

#: Each name of :data:`__all__`, by the module that defines it: imported when first used
#: (PEP 562), so that a module of the package (the ride's names, a parameter table) loads
#: without scipy.signal, which costs a node process about a second of CPU.
_EXPORTS = {
    'comfort_metrics': 'comfort',
    'ComfortMetrics': 'comfort',
    'crest_factor': 'comfort',
    'dynamic_tire_load': 'suspension',
    'energy_balance': 'signals',
    'EnergyBalance': 'signals',
    'frequency_weighting': 'weighting',
    'mtvv': 'comfort',
    'MTVV_RATIO_LIMIT': 'comfort',
    'peak': 'signals',
    'rms': 'signals',
    'running_rms': 'comfort',
    'suspension_travel': 'suspension',
    'SuspensionTravel': 'suspension',
    'TireLoad': 'suspension',
    'vdv': 'comfort',
    'VDV_RATIO_LIMIT': 'comfort',
    'weight_signal': 'weighting',
    'weighted_rms': 'comfort',
    'weighting_laplace': 'weighting',
    'weighting_parameters': 'weighting',
    'weighting_sos': 'weighting',
    'WeightingParameters': 'weighting',
    'WEIGHTINGS': 'weighting',
}

__all__ = [
    'ComfortMetrics', 'EnergyBalance', 'MTVV_RATIO_LIMIT', 'SuspensionTravel', 'TireLoad',
    'VDV_RATIO_LIMIT', 'WEIGHTINGS', 'WeightingParameters', 'comfort_metrics', 'crest_factor',
    'dynamic_tire_load', 'energy_balance', 'frequency_weighting', 'mtvv', 'peak', 'rms',
    'running_rms', 'suspension_travel', 'vdv', 'weight_signal', 'weighted_rms',
    'weighting_laplace', 'weighting_parameters', 'weighting_sos',
]


def __getattr__(name):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
    import importlib
    value = getattr(importlib.import_module(f'{__name__}.{module}'), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
