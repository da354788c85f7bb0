# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Physical limits: unilateral tire contact, bump stops, actuator saturation (issue 7).

The hybrid engine (:mod:`active_suspension.model.limits`) is checked against truth: an
independent integration (scipy's ``solve_ivp``) of the half car's nonlinear equations of
motion written out here from Newton's laws, with ``max(0, .)`` tire forces and piecewise
linear stops, not through the network compiler; the energy of the undamped car with gravity
across lift-offs and landings; and, without a limit reached, the linear engine bit for bit.

"""

from pathlib import Path

from active_suspension.model.limits import GRAVITY, static_axle_loads
from active_suspension.model.parameters import PLANT_PARAMS
from active_suspension.model.plant import PlantConfig
from active_suspension.road import profile_from_params, ROAD_PROFILE_PARAMS
from active_suspension.scenario import load_scenario, ScenarioError
from active_suspension.sim.offline import road_under_axles, simulate
import numpy as np
import pytest
from scipy.integrate import solve_ivp

REPO = Path(__file__).resolve().parents[1]
LIFT_OFF = REPO / 'config' / 'sedan_lift_off.yaml'
PAPER = REPO / 'config' / 'paper_bump.yaml'
SEDAN_BUMP = REPO / 'config' / 'sedan_bump.yaml'
SEDAN_ISO = REPO / 'config' / 'sedan_iso_c.yaml'
AXLES = ('front', 'rear')

#: Displacement agreement with the reference [m]. The reference integrates each 1 ms step
#: (split at the road's breakpoints) with DOP853 at rtol 1e-13 and stops at every switch
#: (its events located to about 1e-12 s); the engine is exact per mode (matrix
#: exponential) and locates switches to 1e-9 s, where the limit forces are continuous (an
#: error dt in a switch time moves the state by about (dF/dt) dt^2 / m, 1e-15 m here).
#: 1e-9 m is 1e-8 of the bump's height (at rtol 1e-11 the reference itself was 2e-9 m off
#: over the continuous haversine). Tire forces then agree to k_tire times it.
DISPLACEMENT_TOLERANCE = 1e-9


def scenario(path, duration=None, **plant):
    """Load ``path`` and set suspension_plant parameters (``limits_x`` for ``limits.x``)."""
    loaded = load_scenario(path)
    section = loaded.sections['suspension_plant']       # flat names
    for key, value in plant.items():
        group, name = key.split('_', 1)
        section[f'{group}.{name}'] = value
    if duration is not None:
        section['duration'] = duration
    # the road-force sensor, not the observer (whose gain design takes seconds here)
    loaded.sections.setdefault('bump_estimator', {})['method'] = 'direct'
    return loaded


class Reference:
    """
    The half car with limits, from Newton's laws, integrated by ``solve_ivp``.

    Coordinates from static equilibrium: body at the axles ``z_f, z_r``, wheels
    ``w_f, w_r``; heave ``z_c = (a_r z_f + a_f z_r) / l``, pitch ``(z_r - z_f) / l``.
    The strut force on the body ``S = -k d - b d' + stop(d)`` with ``d = z - w`` (the
    wheel gets ``-S``), the tire force on the wheel ``max(0, F_s + k_t (r - w)) - F_s``,
    gravity cancelled by the static loads. The road ``r`` is the continuous profile under
    each axle, its rate integrated with the state; the reference restarts at every step,
    at every breakpoint of the road and at every switch (terminal events).

    """

    def __init__(self, loaded):
        params = loaded.params(PLANT_PARAMS)
        config = PlantConfig.from_params(params)
        self.vehicle, self.limits, self.dt = config.vehicle, config.limits, config.dt
        road = loaded.params(ROAD_PROFILE_PARAMS)
        profile = profile_from_params(road)
        speed, base, start = road['speed'], road['wheelbase'], road['initial_distance']
        self.road_rate = lambda t: profile.slope(
            np.array([start + speed * t, start + speed * t - base])) * speed
        self.breaks = sorted(
            (position - start + offset) / speed for offset in (0.0, base)
            for position in profile.breakpoints(start - offset,
                                                start - offset + speed * params['duration'])[0])
        v = self.vehicle
        self.loads = static_axle_loads(v)
        self.l, self.a_f, self.a_r = v.wheelbase, v.a_front, v.a_rear
        self.k = [v.k(a) for a in AXLES]
        self.b = [v.b(a) for a in AXLES]
        self.k_t = [v.k(a, tire=True) for a in AXLES]
        self.m_w = [getattr(v, f'wheel_mass_{a}') for a in AXLES]
        self.static = [self.loads[a] for a in AXLES]

    def stop(self, d):
        """Stop force on the body for deflection ``d`` (positive in extension) [N]."""
        cfg = self.limits
        force = 0.0
        if cfg.travel_compression > 0.0 and -d > cfg.travel_compression:
            force += cfg.bump_stop_stiffness * (-d - cfg.travel_compression)
        if cfg.travel_extension > 0.0 and d > cfg.travel_extension:
            force -= cfg.bump_stop_stiffness * (d - cfg.travel_extension)
        return force

    def tire(self, i, r, w):
        """Tire force deviation from static on wheel ``i`` [N]."""
        total = self.static[i] + self.k_t[i] * (r - w)
        if self.limits.tire_contact:
            total = max(0.0, total)
        return total - self.static[i]

    def rhs(self, t, y, road_start, road_rate, t0):
        """``y = [z_f, z_r, w_f, w_r, r_f, r_r, v_f, v_r, vw_f, vw_r]``."""
        z, w, v, vw = y[0:2], y[2:4], y[6:8], y[8:10]
        r, road_rate = y[4:6], self.road_rate(t)
        strut = [-self.k[i] * (z[i] - w[i]) - self.b[i] * (v[i] - vw[i])
                 + self.stop(z[i] - w[i]) for i in range(2)]
        mass, inertia = self.vehicle.mass, self.vehicle.pitch_inertia
        heave = (strut[0] + strut[1]) / mass
        pitch = (self.a_r * strut[1] - self.a_f * strut[0]) / inertia
        acc_body = [heave - self.a_f * pitch, heave + self.a_r * pitch]
        acc_wheel = [(-strut[i] + self.tire(i, r[i], w[i])) / self.m_w[i] for i in range(2)]
        return np.concatenate([v, vw, road_rate, acc_body, acc_wheel])

    def guards(self, t, y, road_start, road_rate, t0):
        """Functions whose zeros are the switches: tire force, the stops' margins."""
        z, w, r = y[0:2], y[2:4], y[4:6]
        values = []
        for i in range(2):
            if self.limits.tire_contact:
                values.append(self.static[i] + self.k_t[i] * (r[i] - w[i]))
            d = z[i] - w[i]
            if self.limits.travel_compression > 0.0:
                values.append(self.limits.travel_compression + d)
            if self.limits.travel_extension > 0.0:
                values.append(self.limits.travel_extension - d)
        return values

    def run(self, steps):
        """Return the states at the samples, shape (steps, 10), and the switch count."""
        y = np.zeros(10)
        road = np.zeros(2)
        out = np.zeros((steps, 10))
        switches = 0
        count = len(self.guards(0.0, y, road, road, 0.0))
        events = []
        for j in range(count):
            def event(t, y_, r0, rr, t0, j=j):
                return self.guards(t, y_, r0, rr, t0)[j]
            event.terminal = True
            events.append(event)
        for k in range(steps):
            out[k] = y
            t0, t_end = k * self.dt, (k + 1) * self.dt
            t = t0
            for t1 in [b for b in self.breaks if t0 < b < t_end] + [t_end]:
                while t < t1:
                    solution = solve_ivp(self.rhs, (t, t1), y, method='DOP853', rtol=1e-13,
                                         atol=1e-16, args=(road, road, t0), events=events)
                    y = solution.y[:, -1].copy()
                    if solution.status != 1:
                        t = t1
                        continue
                    switches += 1               # an event: restart just past it
                    t = solution.t[-1]
                    if t1 - t < 1e-12:
                        t = t1
                        continue
                    # step over the zero so the event is not found again at the start
                    nudge = min(1e-12, t1 - t)
                    y = y + nudge * self.rhs(t, y, road, road, t0)
                    t += nudge
        return out, switches


def engine_states(run):
    """Return the body and wheel heights of an offline run (the reference's coordinates)."""
    c = run.columns
    z = np.column_stack([c['z_front'], c['z_rear']])
    w = z - np.column_stack([c['deflection_front'], c['deflection_rear']])
    return z, w


@pytest.mark.parametrize('case', ['lift_off', 'bump_stop', 'both'])
def test_hybrid_engine_matches_an_independent_integration(case):
    if case == 'lift_off':      # tires only: the wheels leave the road behind the bump
        loaded = scenario(LIFT_OFF, 0.6, limits_travel_compression=0.0,
                          limits_travel_extension=0.0)
    elif case == 'bump_stop':   # stops only, tires that may pull
        loaded = scenario(LIFT_OFF, 0.6, limits_tire_contact=False)
    else:                       # the preset: both
        loaded = scenario(LIFT_OFF, 0.6)
    run = simulate(loaded, 'passive')
    reference = Reference(loaded)
    truth, switches = reference.run(len(run.columns['t']))
    z, w = engine_states(run)
    error_z = np.max(np.abs(z - truth[:, 0:2]))
    error_w = np.max(np.abs(w - truth[:, 2:4]))
    assert error_z < DISPLACEMENT_TOLERANCE and error_w < DISPLACEMENT_TOLERANCE, \
        (error_z, error_w)
    # the same switches, in number
    assert switches == len(_response(loaded).stepper.switches) > 0
    limits = run.summary['limits']
    if case != 'bump_stop':
        assert limits['tire_contact']['front']['lift_offs'] >= 1
    if case != 'lift_off':
        assert limits['bump_stops']['front']['compression_engagements'] >= 1
    # total tire force: the engine's column against the reference's (max(0, .))
    for i, axle in enumerate(AXLES):
        road = truth[:, 4 + i]                  # the reference's road under the axle
        force = reference.static[i] + reference.k_t[i] * (road - truth[:, 2 + i])
        if reference.limits.tire_contact:
            force = np.maximum(0.0, force)
        engine = reference.static[i] + run.columns[f'tire_load_{axle}']
        assert np.max(np.abs(engine - force)) < reference.k_t[i] * DISPLACEMENT_TOLERANCE


@pytest.fixture(scope='module')
def lift_off_passive():
    return simulate(LIFT_OFF, 'passive')


def test_lift_off_preset_leaves_the_road_and_never_pulls(lift_off_passive):
    run = lift_off_passive
    loads = static_axle_loads(PlantConfig.from_params(
        load_scenario(LIFT_OFF).params(PLANT_PARAMS)).vehicle)
    contact = run.summary['limits']['tire_contact']
    for axle in AXLES:
        total = loads[axle] + run.columns[f'tire_load_{axle}']
        assert np.min(total) >= -1e-9, axle
        # in the air at a sample: no tire force at all
        airborne = run.columns[f'contact_{axle}'] == 0.0
        assert np.all(np.abs(total[airborne]) < 1e-9)
        assert contact[axle]['air_time'] > 0.0 and contact[axle]['lift_offs'] >= 1
        assert contact[axle]['landings'] == contact[axle]['lift_offs']
        # the sampled air time agrees with the exact one to a step per lift-off
        sampled = np.sum(airborne) * run.summary['dt']
        assert abs(sampled - contact[axle]['air_time']) <= \
            run.summary['dt'] * contact[axle]['lift_offs'] * 1.0001
    assert contact['front']['air_time'] > 0.03            # tens of ms, not a glitch
    assert abs(run.summary['energy']['balance_residual']) < 1e-6


def test_energy_is_conserved_across_lift_off_and_landing():
    # no dampers: after the bump (road still) the energy with gravity must stay constant
    loaded = scenario(LIFT_OFF, 1.0, vehicle_b_front=0.0, vehicle_b_rear=0.0)
    response = _response(loaded)
    cfg = PlantConfig.from_params(loaded.params(PLANT_PARAMS))
    v, limits = cfg.vehicle, cfg.limits
    loads = static_axle_loads(v)
    model = response.model

    def state(name):
        return response.x[:, model.state_index(name)]

    z = np.column_stack([state(f'z_{a}') for a in AXLES])
    w = np.column_stack([state(f'z_wheel_{a}') for a in AXLES])
    vz = np.column_stack([state(f'v_{a}') for a in AXLES])
    vw = np.column_stack([state(f'v_wheel_{a}') for a in AXLES])
    zr = np.column_stack([state(f'z_road_{a}') for a in AXLES])
    l_, a_f, a_r = v.wheelbase, v.a_front, v.a_rear
    heave_v = (a_r * vz[:, 0] + a_f * vz[:, 1]) / l_
    pitch_v = (vz[:, 1] - vz[:, 0]) / l_
    kinetic_body = 0.5 * v.mass * heave_v ** 2 + 0.5 * v.pitch_inertia * pitch_v ** 2
    energy = kinetic_body.copy()
    heave = (a_r * z[:, 0] + a_f * z[:, 1]) / l_
    energy += GRAVITY * v.mass * heave
    for i, axle in enumerate(AXLES):
        m_w = getattr(v, f'wheel_mass_{axle}')
        energy += 0.5 * m_w * vw[:, i] ** 2 + GRAVITY * m_w * w[:, i]
        spring_static = (loads[axle] - m_w * GRAVITY) / v.k(axle)
        d = z[:, i] - w[:, i]
        energy += 0.5 * v.k(axle) * (spring_static - d) ** 2
        tire_static = loads[axle] / v.k(axle, tire=True)
        compression = np.maximum(0.0, tire_static + zr[:, i] - w[:, i])
        energy += 0.5 * v.k(axle, tire=True) * compression ** 2
        k_s = limits.bump_stop_stiffness
        energy += 0.5 * k_s * np.maximum(0.0, -d - limits.travel_compression) ** 2
        energy += 0.5 * k_s * np.maximum(0.0, d - limits.travel_extension) ** 2
    after = response.t >= 0.47             # the rear has left the bump at 0.46 s
    window = energy[after]
    drift = np.max(np.abs(window - window[0]))
    switches_after = _switches_after(response, 0.47)
    assert switches_after >= 2, 'no lift-off and landing in the source-free window'
    # J: the energy moved around is some 1000 J (the bump's work, stored_max); rounding
    # of the 1e5 N tire and stop terms is some 1e-10 J a step
    print(f'energy drift {drift:.3e} J, {switches_after} switches after the bump')
    assert drift < 1e-6, drift
    assert response.counts['contact_front']['lift_offs'] >= 1


def _response(loaded):
    """Return the passive HybridResponse of a scenario (the run's states)."""
    from active_suspension.sim.offline import limited_response
    from active_suspension.model.plant import VehiclePlant
    params = loaded.params(PLANT_PARAMS)
    plant = VehiclePlant(PlantConfig.from_params(params))
    _, height, rate = road_under_axles(loaded.params(ROAD_PROFILE_PARAMS), params['duration'],
                                       plant.dt)
    linear = plant.discrete.simulate(plant.inputs(height, rate, np.zeros_like(height)))
    return limited_response(plant, linear)


def _switches_after(response, time):
    return sum(1 for step, start, _, _ in response.stepper.switches
               if step * response.limits.dt + start >= time)


def test_bump_stop_bounds_the_travel(lift_off_passive):
    free = simulate(scenario(LIFT_OFF, 1.0, limits_travel_compression=0.0,
                             limits_travel_extension=0.0), 'passive')
    run = lift_off_passive
    cfg = PlantConfig.from_params(load_scenario(LIFT_OFF).params(PLANT_PARAMS)).limits
    stops = run.summary['limits']['bump_stops']
    # the stored energy bounds how far a stop can be pressed: 0.5 k_s e^2 <= E
    bound = np.sqrt(2.0 * run.summary['energy']['road_work'] / cfg.bump_stop_stiffness)
    for axle in AXLES:
        compression = -np.min(run.columns[f'deflection_{axle}'])
        assert compression <= cfg.travel_compression + bound
        assert compression < -np.min(free.columns[f'deflection_{axle}'])
        excess = compression - cfg.travel_compression
        assert stops[axle]['compression_engagements'] >= 1
        assert stops[axle]['max_excess'] >= excess - 1e-12
        assert stops[axle]['compression_time'] > 0.0
        engaged = run.columns[f'stop_{axle}'] == 1.0
        assert np.all(run.columns[f'F_stop_{axle}'][engaged] >= 0.0)
        assert np.all(run.columns[f'F_stop_{axle}'][run.columns[f'stop_{axle}'] == 0.0]
                      == 0.0)


@pytest.mark.parametrize('path, mode, plant', [
    (PAPER, 'passive', {'limits_travel_compression': 1.0, 'limits_travel_extension': 1.0}),
    (PAPER, 'active', {'limits_travel_compression': 1.0, 'limits_travel_extension': 1.0}),
    (SEDAN_ISO, 'passive', {'limits_tire_contact': True, 'limits_travel_compression': 0.2,
                            'limits_travel_extension': 0.2}),
    (SEDAN_BUMP, 'active', {'limits_travel_compression': 0.2,
                            'limits_travel_extension': 0.2}),
])
def test_without_a_limit_reached_the_linear_engine_bit_for_bit(path, mode, plant):
    duration = 1.0
    linear = simulate(scenario(path, duration), mode)
    limited = simulate(scenario(path, duration, **plant), mode)
    assert limited.summary['limits']['hybrid_steps'] == 0
    for name, values in linear.columns.items():
        np.testing.assert_array_equal(limited.columns[name], values, err_msg=name)


def test_default_presets_are_linear():
    for path in (PAPER, SEDAN_BUMP, SEDAN_ISO):
        params = load_scenario(path).params(PLANT_PARAMS)
        config = PlantConfig.from_params(params)
        assert not config.limits.enabled(config.vehicle), path


def test_actuator_saturation_is_counted():
    loaded = scenario(SEDAN_BUMP, 0.6)
    loaded.sections['suspension_plant']['actuator.max_force'] = 50.0
    run = simulate(loaded, 'active')
    counts = run.summary['limits']['actuator']
    c = run.columns
    steps = len(c['t'])
    for k, axle in enumerate(AXLES):
        direct = int(np.sum(np.abs(c[f'F_act_{axle}']) >= 50.0))
        assert counts[axle]['saturated_steps'] == direct > 0
        assert counts[axle]['saturated_fraction'] == pytest.approx(direct / steps)
        assert run.summary['actuator'][axle]['saturated_fraction'] == \
            pytest.approx(direct / steps)
        np.testing.assert_array_equal(c[f'saturated_{axle}'] == 1.0,
                                      np.abs(c[f'F_act_{axle}']) >= 50.0)
        # the rate limit: 60 kN/s, 60 N a step
        change = np.abs(np.diff(np.concatenate([[0.0], c[f'F_act_{axle}']])))
        limited = c[f'rate_limited_{axle}'] == 1.0
        assert np.all(change[limited & ~(c[f'saturated_{axle}'] == 1.0)]
                      == pytest.approx(60.0, rel=1e-9))
        assert counts[axle]['rate_limited_steps'] == int(np.sum(limited))


def test_active_lift_off_counts_in_the_plant_core():
    run = simulate(scenario(LIFT_OFF, 0.6), 'active')
    limits = run.summary['limits']
    assert limits['tire_contact']['front']['lift_offs'] >= 1
    assert limits['tire_contact']['front']['min_tire_force'] >= -1e-9
    assert abs(run.summary['energy']['balance_residual']) < 1e-6
    assert set(limits['actuator']['front']) >= {'saturated_fraction', 'rate_limited_fraction'}


@pytest.mark.parametrize('key, value, problem', [
    ('travel_compression', -0.1, 'below the minimum 0'),
    ('tire_contact', 'yes', 'expected true or false'),
    ('bump_stop_stiffness', 0.0, 'below the minimum 1'),
])
def test_malformed_limits_are_refused_with_the_reason(key, value, problem):
    loaded = scenario(LIFT_OFF, **{f'limits_{key}': value})
    with pytest.raises(ScenarioError, match=f'suspension_plant.limits.{key}: .*{problem}'):
        simulate(loaded, 'passive')
