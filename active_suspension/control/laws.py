# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Control laws: from an estimate to the actuator force commands per axle [N].

The actuator force lifts the body and pushes the wheel (or road) down. Laws:

- ``counter_force`` (the seed paper): ``F = -gain * F_road_estimate`` per axle;
- ``skyhook``: a damper to the sky on the body, ``F = -c_sky * v_body``, optionally
  cancelling part of the passive damper, ``+ c_comp * (v_body - v_wheel)``;
- ``groundhook``: a damper to the ground on the wheel, ``F = c_gnd * v_wheel``;
- ``lqr``: ``F = -K x``, K from the continuous Riccati equation (scipy) with weights on the
  body's vertical acceleration, pitch, suspension travel and actuator force; optionally
  designed on the plant with the actuator's first-order lag (its force a state the law
  tracks from its own commands);
- ``preview``: without wheels (the seed paper) the paper's counter-force at the front and at
  the rear the front's estimate, delayed by ``wheelbase / speed`` minus the loop delay and
  scaled by ``K_rear / K_front``, so the rear's counter-force arrives with the rear's bump
  and the loop delay cancels there. With wheels, skyhook feedback on both axles plus, at
  the rear, ``-gain * b_rear * v_road_front`` delayed by the wheelbase time minus the loop
  delay and ``preview.lead``: the damper force the rear road would pass on, cancelled as
  the road arrives (the lead lets the command anticipate the actuator's lag);
- ``passive``: no force.

"""

import math

from active_suspension.control.delay import DelayLine
from active_suspension.vehicle import AXLES
import numpy as np
from scipy.linalg import solve_continuous_are

LAWS = ('counter_force', 'skyhook', 'groundhook', 'lqr', 'preview', 'passive')
#: The laws that read the full state estimate (``Estimate.state``, the estimator's
#: ``estimate/state``); the others read only the per-axle values (``estimate/road_force``).
STATE_LAWS = frozenset({'lqr'})


class ControlLaw:
    """Base: ``command(estimate) -> ndarray (2,)`` once per step."""

    def command(self, estimate):
        """Return the force commands (front, rear) [N] for this step's estimate."""
        raise NotImplementedError


class Passive(ControlLaw):
    """No force."""

    def command(self, estimate):
        """Return zero force."""
        return np.zeros(2)


class CounterForce(ControlLaw):
    """The seed paper's law: minus ``gain`` times the estimated road force, per axle."""

    def __init__(self, gain=1.0):
        self.gain = float(gain)

    def command(self, estimate):
        """Return ``-gain * road_force``."""
        return -self.gain * estimate.road_force


class Skyhook(ControlLaw):
    """
    A damper of ``damping`` [N s/m] between each axle's body point and the sky.

    Parameters
    ----------
    damping : float
        Skyhook damping ``c_sky`` [N s/m].
    compensation : float
        ``c_comp`` [N s/m]: the part of the passive damper the actuator cancels, a force
        ``c_comp * (v_body - v_wheel)``. The passive damper passes the road's high
        frequencies (4-8 Hz, where ISO 2631-1 Wk weighs most) to the body; cancelling part
        of it is where an active system gains comfort above the body modes.

    """

    def __init__(self, damping, compensation=0.0):
        self.damping = float(damping)
        self.compensation = float(compensation)

    def command(self, estimate):
        """Return ``-c_sky * v_body + c_comp * (v_body - v_wheel)``."""
        return -self.damping * estimate.body_velocity + self.compensation * (
            estimate.body_velocity - estimate.wheel_velocity)


class Groundhook(ControlLaw):
    """A damper of ``damping`` [N s/m] between each wheel and the ground."""

    def __init__(self, damping):
        self.damping = float(damping)

    def command(self, estimate):
        """Return ``c_gnd * v_wheel`` (the actuator pushes the wheel down by F)."""
        return self.damping * estimate.wheel_velocity


class Preview(ControlLaw):
    """
    Wheelbase preview: what the front meets drives the rear in advance.

    Parameters
    ----------
    gain : float
        Counter-force (feed-forward) gain.
    advance_steps : int
        ``wheelbase / (speed dt)`` minus the loop delay (and the lead) in steps; >= 0.
    rear_over_front : float
        Without wheels: ``K_rear / K_front``, the same bump gives this much more force at
        the rear. With wheels: the rear's suspension damping ``b_rear`` [N s/m].
    feedback : ControlLaw, optional
        With wheels: the feedback law on both axles (skyhook), whose command the
        feed-forward adds to. None: the seed paper's form (no wheels).

    """

    def __init__(self, gain, advance_steps, rear_over_front, feedback=None):
        if advance_steps < 0:
            raise ValueError('preview: the loop delay is longer than the wheelbase time; '
                             'the rear cannot be served in advance')
        self.gain = float(gain)
        self.rear_over_front = float(rear_over_front)
        self.feedback = feedback
        self._front = DelayLine(int(advance_steps), 1)

    def command(self, estimate):
        """Return the feedback's command plus the rear's feed-forward from the front."""
        if self.feedback is None:
            front = estimate.road_force[0]
            earlier_front = self._front.push([front])[0]
            return -self.gain * np.array([front, self.rear_over_front * earlier_front])
        earlier_front = self._front.push([estimate.road_velocity[0]])[0]
        command = self.feedback.command(estimate)
        command[1] -= self.gain * self.rear_over_front * earlier_front
        return command


class Lqr(ControlLaw):
    """
    State feedback ``F = -K x`` from the linear-quadratic regulator of the plant model.

    The cost is ``int w_a a_c^2 + w_p theta^2 + w_t sum(d_i^2) + w_f sum(F_i^2) dt`` with
    a_c the mass centre's vertical acceleration, theta the pitch relative to the road, d_i
    the suspension travel; it uses only the network's own states (the integrated
    displacements are outputs, not dynamics), which are controllable.

    With ``actuator_bandwidth`` f_a > 0 the design model includes the actuator's lag,
    ``dF/dt = 2 pi f_a (u - F)``: the cost's acceleration uses the applied force F, the
    force weight the command u, and the law is ``u = -K_x x - K_F F`` with F tracked from
    its own commands by the same lag, ``F[k] = a F[k-1] + (1 - a) u[k]``,
    ``a = exp(-2 pi f_a dt)`` (as :class:`~active_suspension.control.actuator.Actuator`,
    without its delay and limits). A design that ignores a lag of a few Hz asks for force
    it cannot get in time and loses most of the gain.

    """

    def __init__(self, plant, weight_accel, weight_pitch, weight_travel, weight_force,
                 actuator_bandwidth=0.0):
        model, vehicle = plant.model, plant.vehicle
        network_states = [k for k, s in enumerate(model.states) if not s.startswith('z_')]
        A = model.A[np.ix_(network_states, network_states)]
        B = model.B[np.ix_(network_states, plant.actuator_columns)]
        index = {s: k for k, s in enumerate(model.states[i] for i in network_states)}
        n = len(network_states)
        l_, a_f, a_r = vehicle.wheelbase, vehicle.a_front, vehicle.a_rear

        def velocity_row(axle):
            k = model.output_index(f'v_{axle}')
            return model.C[k, network_states]

        def travel_row(axle):
            row = np.zeros(n)
            row[index[f'F_spring_{axle}']] = 1.0 / vehicle.k(axle)
            return row

        def height_row(axle):
            row = travel_row(axle)
            if vehicle.has_wheel(axle):
                row[index[f'F_tire_{axle}']] = 1.0 / vehicle.k(axle, tire=True)
            return row
        v_c = (a_r * velocity_row('front') + a_f * velocity_row('rear')) / l_
        accel_x, accel_u = v_c @ A, v_c @ B
        pitch = (height_row('rear') - height_row('front')) / l_
        rows = [(math.sqrt(weight_accel), accel_x, accel_u),
                (math.sqrt(weight_pitch), pitch, np.zeros(2))]
        rows += [(math.sqrt(weight_travel), travel_row(a), np.zeros(2)) for a in AXLES]
        C = np.array([w * c for w, c, _ in rows])
        D = np.array([w * d for w, _, d in rows])
        self._lag = None
        if actuator_bandwidth > 0.0:
            omega = 2.0 * math.pi * actuator_bandwidth
            A = np.block([[A, B], [np.zeros((2, n)), -omega * np.eye(2)]])
            B = np.vstack([np.zeros((n, 2)), omega * np.eye(2)])
            C, D = np.hstack([C, D]), np.zeros_like(D)
            self._lag = math.exp(-omega * plant.dt)
        Q, N = C.T @ C, C.T @ D
        R = D.T @ D + weight_force * np.eye(2)
        P = solve_continuous_are(A, B, Q, R, s=N)
        self.K = np.linalg.solve(R, B.T @ P + N.T)
        self._states = network_states
        self._n = n
        self._force = np.zeros(2)

    def command(self, estimate):
        """Return ``-K x_estimate`` (with the tracked actuator force, when lagged)."""
        x = estimate.state[self._states]
        if self._lag is None:
            return -self.K @ x
        command = -self.K[:, :self._n] @ x - self.K[:, self._n:] @ self._force
        self._force = self._lag * self._force + (1.0 - self._lag) * command
        return command


def make_law(name, controller_params, plant=None, loop_steps=0, speed=None):
    """
    Build the law ``name`` from the validated suspension_controller parameters.

    Parameters
    ----------
    name : str
        One of :data:`LAWS`.
    controller_params : dict
        The controller's parameters (gains, weights, preview settings).
    plant : VehiclePlant, optional
        The model (needed by ``lqr`` and ``preview``).
    loop_steps : int
        The loop delay in steps (``preview``).
    speed : float, optional
        Driving speed [m/s] (``preview``; default ``preview.speed``).

    """
    p = controller_params
    if name == 'passive':
        return Passive()
    if name == 'counter_force':
        return CounterForce(p['gain'])
    if name == 'skyhook':
        return Skyhook(p['skyhook.damping'], p['skyhook.damper_compensation'])
    if name == 'groundhook':
        return Groundhook(p['groundhook.damping'])
    if name == 'lqr':
        return Lqr(plant, p['lqr.weight_accel'], p['lqr.weight_pitch'],
                   p['lqr.weight_travel'], p['lqr.weight_force'], p['lqr.actuator_bandwidth'])
    if name == 'preview':
        vehicle = plant.vehicle
        speed = p['preview.speed'] if speed is None else speed
        wheelbase_steps = int(round(vehicle.wheelbase / (speed * plant.dt)))
        if not vehicle.has_wheel('rear'):
            return Preview(p['gain'], wheelbase_steps - loop_steps,
                           vehicle.road_stiffness('rear') / vehicle.road_stiffness('front'))
        lead_steps = int(round(p['preview.lead'] / plant.dt))
        return Preview(p['gain'], wheelbase_steps - loop_steps - lead_steps,
                       vehicle.b('rear'),
                       Skyhook(p['skyhook.damping'], p['skyhook.damper_compensation']))
    raise ValueError(f'unknown law {name!r} (known: {", ".join(LAWS)})')
