# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""Realistic active laws on the sedan over an ISO 8608 class C road, against passive."""

from pathlib import Path

from active_suspension.control.laws import ControlLaw, LAWS, make_law, register_law, STATE_LAWS
from active_suspension.control.parameters import CONTROLLER_PARAMS
from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.params import Param
from active_suspension.scenario import load_scenario
from active_suspension.sim.offline import compare, simulate, static_axle_loads
from active_suspension.vehicle import BicycleParameters
import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
SEDAN = REPO / 'config' / 'sedan_iso_c.yaml'
#: Shorter than the file's 30 s to keep the suite quick; 10 s is 200 m of road, a dozen
#: periods of the body modes (the README numbers come from the file as shipped).
SHORT = {'suspension_plant': {'duration': 10.0}}

#: Largest Wk-weighted r.m.s. ratio, active / passive, each law must reach (10 s values:
#: skyhook 0.92, lqr 0.68, preview 0.85; an 8 Hz lag, 3 kN and the observer in the loop).
WK_RATIO = {'skyhook': 0.95, 'lqr': 0.80, 'preview': 0.90}


def _run(mode, law=None):
    overrides = {k: dict(v) for k, v in SHORT.items()}
    if law:
        overrides['suspension_controller'] = {'law': law}
    return simulate(load_scenario(SEDAN), mode, overrides)


@pytest.fixture(scope='module')
def passive():
    return _run('passive')


@pytest.fixture(scope='module')
def active(passive):
    return {law: _run('active', law) for law in WK_RATIO}


@pytest.mark.parametrize('law', list(WK_RATIO), ids=list(WK_RATIO))
def test_every_law_beats_passive_on_weighted_rms(passive, active, law):
    ratios = compare(passive, active[law])
    assert ratios['comfort']['a_w'] <= WK_RATIO[law], ratios['comfort']
    # and on VDV too (the same weighted signal, fourth power: the peaks count more)
    assert ratios['comfort']['vdv'] < 1.0


@pytest.mark.parametrize('law', list(WK_RATIO), ids=list(WK_RATIO))
def test_travel_and_tire_load_stay_near_passive(passive, active, law):
    """Comfort costs some travel and tire load: bounded at 1.4 and 1.3 times passive."""
    ratios = compare(passive, active[law])
    for axle in ('front', 'rear'):
        assert ratios['travel'][axle]['max_abs'] < 1.4, (axle, ratios['travel'])
        assert ratios['tire_load'][axle]['relative_rms'] < 1.3, (axle, ratios['tire_load'])
    # the actuators stay within their limits (3 kN, the plant's saturation)
    actuator = active[law].summary['actuator']
    assert max(actuator[a]['force_peak'] for a in ('front', 'rear')) <= 3000.0 + 1e-9


def test_actuator_energy_is_the_network_work(active):
    """The delivered and absorbed energies net to the exact work of the energy balance."""
    run = active['lqr']
    total = run.summary['actuator']['total']
    assert total['energy_delivered'] > total['energy_absorbed'] > 0.0
    assert total['energy_net'] == pytest.approx(run.columns['W_actuator'][-1], rel=1e-9)


def test_center_acceleration_is_the_derivative_of_its_velocity(passive):
    """``a_center`` at t[k]+ integrates to v_center: trapezoid rule within 0.5 % of rms."""
    col = passive.columns
    dt = col['t'][1] - col['t'][0]
    step = np.diff(col['v_center'])
    trapezoid = 0.5 * dt * (col['a_center'][:-1] + col['a_center'][1:])
    assert np.sqrt(np.mean((step - trapezoid) ** 2)) < 5e-3 * np.sqrt(np.mean(step ** 2))


def test_tire_load_is_the_tire_spring_compression(passive):
    """Static loads by the lever rule; the deviation from static averages to about zero."""
    col = passive.columns
    summary = passive.summary
    vehicle = BicycleParameters.from_params(load_scenario(SEDAN).params(PLANT_PARAMS))
    loads = static_axle_loads(vehicle)
    assert loads['front'] == pytest.approx((1210.0 * 1.47 / 2.6 + 90.0) * 9.81)
    for axle in ('front', 'rear'):
        assert summary['tire_load'][axle]['static_load'] == pytest.approx(loads[axle])
        # the road pushes the tire as much as it lets go: mean deviation about zero
        assert abs(np.mean(col[f'tire_load_{axle}'])) < 0.05 * np.std(col[f'tire_load_{axle}'])


# --- the registry -----------------------------------------------------------------------

def test_every_registered_law_is_a_choice_of_the_table_with_its_parameter_group():
    law = CONTROLLER_PARAMS['law']
    assert law.choices == tuple(LAWS)
    for name, spec in LAWS.items():
        assert spec.name == name and issubclass(spec.law, ControlLaw), name
        assert f"'{name}' ({spec.summary})" in law.description
        for param in spec.parameters:
            assert CONTROLLER_PARAMS[param.name] is param, param.name
    assert 'lqr' in STATE_LAWS
    assert STATE_LAWS == {name for name, spec in LAWS.items() if spec.reads_state}


@pytest.mark.parametrize('law', list(LAWS))
def test_every_registered_law_drives_the_sedan(law):
    """One second of the sedan with each law: finite forces within the actuator's 3 kN."""
    run = simulate(load_scenario(SEDAN), 'active', {'suspension_plant': {'duration': 1.0},
                                                    'suspension_controller': {'law': law}})
    forces = np.concatenate([run.columns[f'F_act_{axle}'] for axle in ('front', 'rear')])
    assert np.all(np.isfinite(forces)) and np.max(np.abs(forces)) <= 3000.0 + 1e-9
    assert (np.max(np.abs(forces)) == 0.0) == (law == 'passive'), law


def test_a_second_registration_and_a_parameter_outside_the_group_are_refused():
    class Again(ControlLaw):
        pass

    with pytest.raises(ValueError, match=r"law 'skyhook': registered twice \(Skyhook, Again\)"):
        register_law('skyhook', 'again')(Again)
    with pytest.raises(ValueError, match=r"law 'sketch': parameter 'gain2' is not in its group "
                                         r'sketch\.\*'):
        register_law('sketch', 'a sketch', [Param('gain2', float, 1.0, 'Gain [-]')])(Again)
    assert LAWS['skyhook'].law.__name__ == 'Skyhook' and 'sketch' not in LAWS


def test_an_unknown_law_is_named():
    with pytest.raises(ValueError, match=r"^law: unknown law 'wobbly' \(known: counter_force, "):
        make_law('wobbly', CONTROLLER_PARAMS.defaults())
