# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Many runs of one scenario at once: the points of a study.

:func:`simulate_batch` returns, for each set of overrides, the :class:`Run` that
:func:`~active_suspension.sim.offline.simulate` returns for it.

"""

from active_suspension.scenario import load_scenario, Scenario
from active_suspension.sim.offline import simulate


def simulate_batch(scenario, overrides, mode='active'):
    """
    Run one scenario for each of ``overrides``.

    Parameters
    ----------
    scenario : Scenario or path
    overrides : list of dict
        Per point, node name -> {parameter: value} over the file (as for ``simulate``).
    mode : {'passive', 'active'}

    Returns
    -------
    list of Run
        In the order of ``overrides``; each equal to its own ``simulate`` run.

    """
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    return [simulate(scenario, mode, point) for point in overrides]
