# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The check that a batched run equals its own ``simulate`` run (test_batch, test_batch_kernel).

Tolerances. Columns: ``rtol=1e-12`` and, per column, ``atol`` = 1e-12 of the column's
largest magnitude (2e-14 m on the sedan's 2 cm displacements, 1e-9 N on its kN forces):
a batch sums the same products in another order, and an ISO road evaluated another way
differs by the reference's own rounding of its angles (about 1e-16 of up to 1e4 rad per
sinusoid), so a sample near a zero crossing has no relative precision to keep. Summary:
``rtol=1e-12`` with the same floors, except the ISO 2631-1 comfort block, whose Wk
weighting (resampling and SOS filtering, metrics/comfort.py) moves by up to 4e-12 relative
when ``a_center`` is perturbed by 1e-15 relative (measured): 2e-11 there; the energy
balance residual, zero but for rounding, to 1e-12 of the energies that make it; and an
actuator's net energy, its delivered less its absorbed energy (10.62 J less 10.56 J is
0.069 J on a counter-force point, where the batch was 2e-12 relative off before and after
the loop's products were fused), to 1e-12 of the two.

"""

from active_suspension.params import flatten
import numpy as np


def assert_same_run(run, reference):
    """Hold a batched Run to its own simulate run (tolerances: the module docstring)."""
    assert run.mode == reference.mode
    assert list(run.columns) == list(reference.columns)
    for name, expected in reference.columns.items():
        floor = 1e-12 * float(np.max(np.abs(expected), initial=0.0))
        np.testing.assert_allclose(run.columns[name], expected, rtol=1e-12, atol=floor,
                                   err_msg=name)
    got, expected = flatten(run.summary), flatten(reference.summary)
    assert list(got) == list(expected)
    energies = max(abs(v) for k, v in expected.items() if k.startswith('energy.'))
    for key, value in expected.items():
        if not isinstance(value, float):
            assert got[key] == value, key
        elif key.startswith('comfort.'):
            np.testing.assert_allclose(got[key], value, rtol=2e-11, err_msg=key)
        elif key == 'energy.balance_residual':
            np.testing.assert_allclose(got[key], value, rtol=0, atol=1e-12 * energies)
        elif key.endswith('.energy_net'):        # delivered less absorbed
            parts = [abs(expected[key.replace('_net', f'_{part}')])
                     for part in ('delivered', 'absorbed')]
            np.testing.assert_allclose(got[key], value, rtol=0, atol=1e-12 * sum(parts),
                                       err_msg=key)
        else:
            np.testing.assert_allclose(got[key], value, rtol=1e-12, atol=1e-300, err_msg=key)
