# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The names and defaults of the ride for a planner, without the filters behind them.

Read by the contract, the parameter tables and every node process at start-up: numpy and
scipy.signal are not imported here (scipy.signal alone costs a node about a second of
CPU), :mod:`.ride` and :mod:`.advice` compute them.

"""

#: ISO 2631-1 Annex C: below 0.315 m/s^2 weighted r.m.s., "not uncomfortable" [m/s^2].
COMFORT_LIMIT = 0.315

#: Sliding window of the running r.m.s. unless told otherwise [s] (ISO 2631-1 6.3.1).
DEFAULT_WINDOW = 1.0

#: The measures of :meth:`~active_suspension.metrics.ride.RideMonitor.values`, in order (the
#: ``ride/comfort`` layout).
RIDE_FIELDS = (
    'a_w_window', 'mtvv', 'a_w', 'vdv', 'peak_weighted', 'peak_unweighted',
    'travel_used_front', 'travel_used_rear',
    'min_tire_load_front', 'min_tire_load_rear',
    'duration',
)

#: Unit of each of :data:`RIDE_FIELDS` ('' for a ratio).
RIDE_UNITS = {
    'a_w_window': 'm/s^2', 'mtvv': 'm/s^2', 'a_w': 'm/s^2', 'vdv': 'm/s^1.75',
    'peak_weighted': 'm/s^2', 'peak_unweighted': 'm/s^2',
    'travel_used_front': '', 'travel_used_rear': '',
    'min_tire_load_front': '', 'min_tire_load_rear': '', 'duration': 's',
}
