# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The plant is exact to the continuous road, whatever the step.

References are computed here from Newton's laws of the half car (heave and pitch of the
body, the wheels' vertical motion) with scipy's ``solve_ivp`` at tight tolerances,
integrated piece by piece between the road's edges, a height jump through a damper applied
as the impulse it is; not from the package's network model.
"""

from active_suspension.scenario import load_scenario
from active_suspension.sim.offline import simulate
import numpy as np
import pytest
from scipy.integrate import solve_ivp

PAPER = 'config/paper_bump.yaml'
SEDAN = 'config/sedan_bump.yaml'

#: The issue's geometry at 15 m/s: the pulse edges fall between 1 kHz samples.
GEOMETRY = {
    'road_profile': {'speed': 15.0, 'wheelbase': 3.5,
                     'pulse.amplitude': 0.05, 'pulse.length': 1.0,
                     'pulse.start_distance': 1.0},
    'suspension_plant': {'duration': 2.0, 'vehicle.mass': 1200.0, 'vehicle.inertia': 2000.0,
                         'vehicle.a_front': 1.2, 'vehicle.a_rear': 2.3,
                         'vehicle.k_front': 25000.0, 'vehicle.k_rear': 30000.0,
                         'vehicle.b_front': 1500.0, 'vehicle.b_rear': 1800.0},
}


def _scenario(path, overrides):
    scenario = load_scenario(path)
    for node, values in overrides.items():
        section = scenario.sections.setdefault(node, {})
        for key, value in values.items():
            section[key] = value
    return scenario


def _params(scenario):
    from active_suspension.model.parameters import PLANT_PARAMS
    from active_suspension.road import ROAD_PROFILE_PARAMS
    return scenario.params(ROAD_PROFILE_PARAMS), scenario.params(PLANT_PARAMS)


def newton(road, plant, t_eval, actuator=None):
    """
    Return z_front, z_rear at ``t_eval`` of the half car from Newton's laws.

    Body: heave z_c and pitch theta (rear up), ``z_f = z_c - a_f theta``,
    ``z_r = z_c + a_r theta``. Per axle, the suspension (k, b) between the body point and
    the wheel (or the road without a wheel); the wheel on its tire (k_t, b_t) on the road.
    Road force mode (the paper's Eq. 2): the force ``K z_road`` acts on the first mass
    instead of the road moving. Displacement mode: the road moves the spring and damper's
    lower end; a height jump ``h`` through a damper ``b`` is an impulse ``b h`` on the mass
    above it. ``actuator`` (T, 2): forces held over each step, lifting the body and pushing
    the wheel (or the road) down.
    """
    from active_suspension.road import profile_from_params
    v = plant['vehicle.mass']
    m, inertia = v, plant['vehicle.inertia']
    a = {'front': plant['vehicle.a_front'], 'rear': plant['vehicle.a_rear']}
    k = {x: plant[f'vehicle.k_{x}'] for x in a}
    b = {x: plant[f'vehicle.b_{x}'] for x in a}
    mw = {x: plant[f'vehicle.wheel_mass_{x}'] for x in a}
    kt = {x: plant[f'vehicle.k_tire_{x}'] for x in a}
    bt = {x: plant[f'vehicle.b_tire_{x}'] for x in a}
    wheels = all(mw[x] > 0 for x in a)
    force_mode = plant['road_input'] == 'force'
    profile = profile_from_params(road)
    speed, base, d0 = road['speed'], road['wheelbase'], road['initial_distance']
    offset = {'front': 0.0, 'rear': base}

    def road_at(axle, t):
        return profile.sample(np.asarray(d0 + speed * t - offset[axle]))

    held = {'force': np.zeros(2)}

    # y = [z_c, th, w_c, w_th, (z_wf, v_wf, z_wr, v_wr)]
    def rhs(t, y):
        zc, th, vc, om = y[:4]
        force = {}
        for i, axle in enumerate(a):
            sign = -1.0 if axle == 'front' else 1.0
            zb = zc + sign * a[axle] * th
            vb = vc + sign * a[axle] * om
            zr, slope = road_at(axle, t)
            vr = slope * speed
            if wheels:
                zw, vw = y[4 + 2 * i], y[5 + 2 * i]
                force[axle] = -k[axle] * (zb - zw) - b[axle] * (vb - vw)
            elif force_mode:
                force[axle] = -k[axle] * zb - b[axle] * vb + k[axle] * zr
            else:
                force[axle] = -k[axle] * (zb - zr) - b[axle] * (vb - vr)
            force[axle] += held['force'][i]
        dy = [vc, om, (force['front'] + force['rear']) / m,
              (a['rear'] * force['rear'] - a['front'] * force['front']) / inertia]
        if wheels:
            for i, axle in enumerate(a):
                zw, vw = y[4 + 2 * i], y[5 + 2 * i]
                zr, slope = road_at(axle, t)
                vr = slope * speed
                if force_mode:
                    tire = -kt[axle] * zw - bt[axle] * vw + kt[axle] * zr
                else:
                    tire = kt[axle] * (zr - zw) + bt[axle] * (vr - vw)
                dy += [vw, (tire - force[axle]) / mw[axle]]    # strut and actuator
        return dy

    events = []
    for axle in a:
        span = (d0 - offset[axle], d0 - offset[axle] + speed * t_eval[-1])
        for position, jump in zip(*profile.breakpoints(*span)):
            events.append(((position - d0 + offset[axle]) / speed, axle, jump))
    if actuator is not None:    # the force changes at every sample
        events += [(t, None, 0.0) for t in t_eval[1:-1]]
    events = sorted((e for e in events if 0.0 < e[0] < t_eval[-1]), key=lambda e: e[0])
    y = np.zeros(8 if wheels else 4)
    out = np.zeros((len(t_eval), len(y)))
    start = 0.0
    for end, axle, jump in events + [(t_eval[-1], None, 0.0)]:
        if actuator is not None:
            held['force'] = actuator[min(int(np.floor(start / (t_eval[1]) + 1e-6)),
                                         len(actuator) - 1)]
        inside = (t_eval >= start) & (t_eval <= end)
        if end > start:
            times = t_eval[inside]
            count = len(times)
            if not count or times[-1] < end:
                times = np.append(times, end)
            sol = solve_ivp(rhs, (start, end), y, method='DOP853', rtol=1e-12, atol=1e-15,
                            t_eval=times, max_step=2e-3)
            out[inside] = sol.y[:, :count].T
            y = sol.y[:, -1].copy()
        if axle is not None and jump != 0.0 and not force_mode:
            sign = -1.0 if axle == 'front' else 1.0
            if wheels:      # the tire damper's impulse on the wheel
                i = 0 if axle == 'front' else 1
                y[5 + 2 * i] += bt[axle] * jump / mw[axle]
            else:           # the suspension damper's impulse on the body point
                impulse = b[axle] * jump
                y[2] += impulse / m
                y[3] += sign * a[axle] * impulse / inertia
        start = end
    zc, th = out[:, 0], out[:, 1]
    return zc - a['front'] * th, zc + a['rear'] * th


def _check_against_newton(path, overrides, tolerance=1e-6):
    scenario = _scenario(path, overrides)
    run = simulate(scenario, 'passive')
    road, plant = _params(scenario)
    z_front, z_rear = newton(road, plant, run.columns['t'])
    for name, reference in (('z_front', z_front), ('z_rear', z_rear)):
        peak = np.max(np.abs(reference))
        error = np.max(np.abs(run.columns[name] - reference))
        assert error <= tolerance * peak, (name, error / peak)
    return run


def test_the_15_m_s_geometry_matches_newton_with_edges_between_samples():
    """The issue's case: 67 ms instead of 66.67 ms of road force, before exact edges."""
    _check_against_newton(PAPER, GEOMETRY)


def test_the_sedan_over_a_haversine_as_a_displacement_with_wheels():
    _check_against_newton(SEDAN, {
        'road_profile': {'profile': 'haversine', 'speed': 13.0, 'haversine.amplitude': 0.05,
                         'haversine.length': 1.7, 'haversine.start_distance': 1.03},
        'suspension_plant': {'road_input': 'displacement', 'duration': 1.5,
                             'vehicle.b_tire_front': 150.0, 'vehicle.b_tire_rear': 150.0}})


def test_the_rectangular_pulse_as_a_displacement_moves_the_car():
    """Before exact edges the car did not move at all (the pulse's slope is zero)."""
    run = _check_against_newton(SEDAN, {
        'road_profile': {'speed': 13.0, 'pulse.start_distance': 1.03},
        'suspension_plant': {'road_input': 'displacement', 'duration': 1.5,
                             'vehicle.b_tire_front': 150.0, 'vehicle.b_tire_rear': 150.0}})
    assert np.max(np.abs(run.columns['z_front'])) > 5e-3


#: Columns compared between step sizes: the body, the pitch, the suspension and the tires.
COMPARED = ('z_front', 'z_center', 'z_rear', 'pitch', 'v_front', 'v_rear', 'deflection_front',
            'deflection_rear')

#: Each road of the rate-independence test, with its edges off the 1 kHz samples at 13 m/s.
ROADS = {
    'pulse': {'profile': 'pulse', 'pulse.start_distance': 1.03},
    'step': {'profile': 'step', 'step.start_distance': 1.03},
    'haversine': {'profile': 'haversine', 'haversine.start_distance': 1.03,
                  'haversine.length': 1.7},
    'trapezoid': {'profile': 'trapezoid', 'trapezoid.start_distance': 1.03,
                  'trapezoid.ramp_length': 0.77, 'trapezoid.plateau_length': 1.31},
    'pothole': {'profile': 'pothole', 'pothole.start_distance': 1.03, 'pothole.length': 0.61},
    'composite': {'profile': 'composite', 'composite.segments': 'pulse, trapezoid, step',
                  'composite.starts': [0.0, 4.07, 9.91], 'pulse.start_distance': 1.03,
                  'trapezoid.start_distance': 0.3, 'trapezoid.ramp_length': 0.77,
                  'trapezoid.plateau_length': 1.31, 'step.start_distance': 0.21},
}


def _at_rate(path, road, plant, rate_hz):
    return simulate(_scenario(path, {
        'road_profile': {'speed': 13.0, 'rate_hz': rate_hz, **road},
        'suspension_plant': {'rate_hz': rate_hz, **plant}}), 'passive').columns


def _rate_error(path, road, plant, columns=COMPARED, factor=10):
    """Largest difference of 1 kHz against ``factor`` kHz at the common samples / peak."""
    coarse = _at_rate(path, road, plant, 1000.0)
    fine = _at_rate(path, road, plant, 1000.0 * factor)
    errors = {}
    for name in columns + tuple(c for c in ('tire_load_front', 'tire_load_rear')
                                if c in coarse):
        peak = np.max(np.abs(fine[name]))
        errors[name] = np.max(np.abs(coarse[name] - fine[name][::factor])) / peak
    return errors


@pytest.mark.parametrize('road', sorted(ROADS))
@pytest.mark.parametrize('road_input', ['force', 'displacement'])
@pytest.mark.parametrize('path', [PAPER, SEDAN], ids=['no_wheels', 'wheels'])
def test_edge_roads_are_rate_independent(road, road_input, path):
    """1 kHz and 10 kHz agree at the common samples to 1e-9 of the peak."""
    plant = {'road_input': road_input, 'duration': 1.0}
    if path == SEDAN:
        plant.update({'vehicle.b_tire_front': 150.0, 'vehicle.b_tire_rear': 150.0})
    errors = _rate_error(path, ROADS[road], plant)
    assert max(errors.values()) <= 1e-9, errors


@pytest.mark.parametrize('road_input', ['force', 'displacement'])
def test_an_iso_road_against_a_ten_times_finer_step(road_input):
    """A sum of sinusoids under the cubic hold: stated at most 1e-6 of the peak."""
    road = {'profile': 'iso8608', 'speed': 20.0, 'iso8608.frequency_count': 200,
            'iso8608.seed': 3}
    errors = _rate_error(SEDAN, road, {'road_input': road_input, 'duration': 1.0})
    assert max(errors.values()) <= 1e-6, errors


def test_a_csv_road_against_a_ten_times_finer_step(tmp_path):
    """Piecewise linear in its own samples (every 7 cm, a kink every 5.4 ms): exact."""
    x = np.arange(0.0, 60.0, 0.07)
    z = 0.01 * np.sin(0.9 * x) + 0.004 * np.sin(5.3 * x + 1.0)
    path = tmp_path / 'road.csv'
    rows = (f'{float(a)!r},{float(b)!r}' for a, b in zip(x, z))
    path.write_text('distance,height\n' + '\n'.join(rows) + '\n')
    road = {'profile': 'csv', 'csv.file': str(path), 'speed': 13.0}
    for road_input in ('force', 'displacement'):
        errors = _rate_error(SEDAN, road, {'road_input': road_input, 'duration': 1.0})
        assert max(errors.values()) <= 1e-9, (road_input, errors)


def test_the_paper_scenario_is_unchanged():
    """Its edges fall on the 1 ms samples: the same peaks and 83.7x / 123x / 92.6x."""
    passive, active = simulate(PAPER, 'passive'), simulate(PAPER, 'active')
    factors = [passive.summary['peak_abs'][n] / active.summary['peak_abs'][n]
               for n in ('z_front', 'z_center', 'z_rear')]
    assert [f'{f:.3g}' for f in factors] == ['83.7', '123', '92.6']
    assert round(passive.summary['peak_abs']['z_front'] * 1e3, 3) == 13.409


@pytest.mark.parametrize('road_input', ['force', 'displacement'])
@pytest.mark.parametrize('mode', ['passive', 'active'])
def test_energy_balances_with_edges_inside_steps(road_input, mode):
    """Stored energy = road work + actuator work - dissipation, to 1e-9 J."""
    overrides = {'road_profile': {'speed': 13.0, 'pulse.start_distance': 1.03},
                 'suspension_plant': {'road_input': road_input, 'duration': 2.0,
                                      'vehicle.b_tire_front': 150.0,
                                      'vehicle.b_tire_rear': 150.0}}
    c = simulate(_scenario(SEDAN, overrides), mode).columns
    balance = c['E_stored'] - (c['W_road'] + c['W_actuator'] - c['W_dissipated'])
    assert np.max(np.abs(balance)) <= 1e-9, np.max(np.abs(balance))
    assert np.max(c['E_stored']) > 1.0          # joules moved: the check is not empty


def test_an_active_run_is_exact_between_the_held_commands():
    """The 15 m/s geometry in the loop: Newton's laws fed the run's held forces agree."""
    overrides = {node: dict(values) for node, values in GEOMETRY.items()}
    overrides['suspension_plant']['duration'] = 0.4
    scenario = _scenario(PAPER, overrides)
    run = simulate(scenario, 'active')
    road, plant = _params(scenario)
    actuator = np.column_stack([run.columns['F_act_front'], run.columns['F_act_rear']])
    z_front, z_rear = newton(road, plant, run.columns['t'], actuator)
    assert np.max(np.abs(actuator)) > 100.0         # the actuators work
    for name, reference in (('z_front', z_front), ('z_rear', z_rear)):
        peak = np.max(np.abs(reference))
        assert np.max(np.abs(run.columns[name] - reference)) <= 1e-6 * peak, name


@pytest.mark.parametrize('road_input', ['force', 'displacement'])
def test_a_road_linear_between_its_samples_is_exact_with_kinks_on_them(road_input):
    """road_model linear: a trapezoid whose kinks fall on the samples, from samples alone."""
    from active_suspension.model.plant import PlantConfig, VehiclePlant
    from active_suspension.model.road_input import linear_road_input
    from active_suspension.sim.offline import plant_road, road_under_axles
    scenario = _scenario(SEDAN, {
        'road_profile': {'profile': 'trapezoid', 'speed': 10.0, 'wheelbase': 2.6,
                         'trapezoid.start_distance': 1.0, 'trapezoid.ramp_length': 0.8,
                         'trapezoid.plateau_length': 1.2},
        'suspension_plant': {'road_input': road_input, 'duration': 1.0}})
    road, plant_params = _params(scenario)
    plant = VehiclePlant(PlantConfig.from_params(plant_params))
    exact = plant_road(plant, road, 1.0)
    t, height, rate = road_under_axles(road, 1.0, plant.dt)
    linear = linear_road_input(plant, t, height, rate)
    scale = np.max(np.abs(exact.forcing), axis=0)
    assert np.all(np.abs(linear.forcing - exact.forcing) <= 1e-12 * scale + 1e-300)
