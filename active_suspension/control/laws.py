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
  the road arrives (the lead lets the command anticipate the actuator's lag). With
  ``preview.front_source`` (and ``preview.rear_source``) ``perception`` an axle's
  feed-forward comes from ``road/preview`` instead: ``-gain * b * v_road`` with the road
  velocity its wheel meets when the command acts (wheelbase preview while there is none);
- ``passive``: no force.

A law is one :class:`ControlLaw` subclass and its registration, the :func:`register_law`
decorator on it: its name (the controller's ``law`` parameter), a summary, the parameters
of its group (``skyhook.*``) and whether it reads the full state estimate. The
suspension_controller parameter table (:mod:`active_suspension.control.parameters`), the
README generated from it and :func:`make_law` take every law from :data:`LAWS`.

"""

from dataclasses import dataclass
import math
from typing import Tuple

from active_suspension.control.delay import DelayLine
from active_suspension.control.preview import PerceivedRoad
from active_suspension.params import Param
from active_suspension.vehicle import AXLES
import numpy as np
from scipy.linalg import solve_continuous_are


@dataclass(frozen=True)
class LawSpec:
    """
    The registration of a control law.

    Attributes
    ----------
    name : str
        The value of the controller's ``law`` parameter.
    law : type
        The :class:`ControlLaw` subclass; its :meth:`~ControlLaw.from_params` builds it.
    summary : str
        What it does, in a few words (for the ``law`` parameter's description).
    parameters : tuple of Param
        Its parameter group: the ``<name>.*`` parameters of the suspension_controller table.
    reads_state : bool
        True: it reads the full state estimate (``Estimate.state``, the estimator's
        ``estimate/state``); False: only the per-axle values (``estimate/road_force``).

    """

    name: str
    law: type
    summary: str
    parameters: Tuple[Param, ...] = ()
    reads_state: bool = False


#: Every control law by name, in registration order (the order of their parameter groups
#: in the suspension_controller table).
LAWS = {}


def register_law(name, summary, parameters=(), reads_state=False):
    """
    Register the decorated :class:`ControlLaw` subclass as the law ``name``.

    Parameters
    ----------
    name : str
        The law's name, the value of the controller's ``law`` parameter.
    summary : str
        What it does, in a few words.
    parameters : sequence of Param
        Its parameter group; every name starts with ``name + '.'``.
    reads_state : bool
        Whether it reads the full state estimate (see :class:`LawSpec`).

    Raises
    ------
    ValueError
        A name registered twice, or a parameter outside the law's group (naming it).

    """
    def register(cls):
        if name in LAWS:
            raise ValueError(f'law {name!r}: registered twice ({LAWS[name].law.__name__}, '
                             f'{cls.__name__})')
        for param in parameters:
            if not param.name.startswith(name + '.'):
                raise ValueError(f'law {name!r}: parameter {param.name!r} is not in its '
                                 f'group {name}.*')
        LAWS[name] = LawSpec(name, cls, summary, tuple(parameters), bool(reads_state))
        return cls
    return register


class ControlLaw:
    """Base: ``command(estimate) -> ndarray (2,)`` once per step."""

    @classmethod
    def from_params(cls, params, plant=None, loop_steps=0, speed=None):
        """
        Build the law from the validated suspension_controller parameters.

        Parameters
        ----------
        params : dict
            The controller's parameters (gains, weights, preview settings).
        plant : VehiclePlant, optional
            The model (needed by ``lqr`` and ``preview``).
        loop_steps : int
            The loop delay in steps (``preview``).
        speed : float, optional
            Driving speed [m/s] (``preview``; default ``preview.speed``).

        """
        raise NotImplementedError

    def command(self, estimate):
        """Return the force commands (front, rear) [N] for this step's estimate."""
        raise NotImplementedError


@register_law('counter_force', 'the paper: minus gain times the estimated road force on '
              'each axle')
class CounterForce(ControlLaw):
    """The seed paper's law: minus ``gain`` times the estimated road force, per axle."""

    def __init__(self, gain=1.0):
        self.gain = float(gain)

    @classmethod
    def from_params(cls, params, plant=None, loop_steps=0, speed=None):
        """Return the law with the controller's ``gain``."""
        return cls(params['gain'])

    def command(self, estimate):
        """Return ``-gain * road_force``."""
        return -self.gain * estimate.road_force


@register_law('skyhook', 'a damper to the sky on the body at each axle', [
    Param('skyhook.damping', float, 4000.0, 'Skyhook damping per axle [N s/m]', 0.0, 1e6),
    Param('skyhook.damper_compensation', float, 0.0,
          'Part of the passive damper the skyhook (and preview) law cancels, a force '
          'c (v_body - v_wheel) per axle [N s/m]', 0.0, 1e6),
])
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

    @classmethod
    def from_params(cls, params, plant=None, loop_steps=0, speed=None):
        """Return the law with ``skyhook.damping`` and ``skyhook.damper_compensation``."""
        return cls(params['skyhook.damping'], params['skyhook.damper_compensation'])

    def command(self, estimate):
        """Return ``-c_sky * v_body + c_comp * (v_body - v_wheel)``."""
        return -self.damping * estimate.body_velocity + self.compensation * (
            estimate.body_velocity - estimate.wheel_velocity)


@register_law('groundhook', 'a damper to the ground on each wheel', [
    Param('groundhook.damping', float, 2000.0, 'Groundhook damping per axle [N s/m]', 0.0,
          1e6),
])
class Groundhook(ControlLaw):
    """A damper of ``damping`` [N s/m] between each wheel and the ground."""

    def __init__(self, damping):
        self.damping = float(damping)

    @classmethod
    def from_params(cls, params, plant=None, loop_steps=0, speed=None):
        """Return the law with ``groundhook.damping``."""
        return cls(params['groundhook.damping'])

    def command(self, estimate):
        """Return ``c_gnd * v_wheel`` (the actuator pushes the wheel down by F)."""
        return self.damping * estimate.wheel_velocity


@register_law('lqr', 'full-state feedback from the linear-quadratic regulator', [
    Param('lqr.weight_accel', float, 1.0,
          'LQR weight on the vertical acceleration of the mass centre [1/(m/s^2)^2]', 0.0,
          1e9, read_only=True),
    Param('lqr.weight_pitch', float, 1000.0, 'LQR weight on pitch [1/rad^2]', 0.0, 1e12,
          read_only=True),
    Param('lqr.weight_travel', float, 1000.0, 'LQR weight on suspension travel [1/m^2]',
          0.0, 1e12, read_only=True),
    Param('lqr.weight_force', float, 1e-8, 'LQR weight on actuator force [1/N^2]', 1e-15,
          1.0, read_only=True),
    Param('lqr.actuator_bandwidth', float, 0.0,
          "Actuator lag corner the LQR design includes (the plant's actuator.bandwidth); "
          '0 designs for an ideal actuator [Hz]', 0.0, 10000.0, read_only=True),
], reads_state=True)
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

    @classmethod
    def from_params(cls, params, plant=None, loop_steps=0, speed=None):
        """Return the law designed on ``plant`` with the ``lqr.*`` weights."""
        return cls(plant, params['lqr.weight_accel'], params['lqr.weight_pitch'],
                   params['lqr.weight_travel'], params['lqr.weight_force'],
                   params['lqr.actuator_bandwidth'])

    def command(self, estimate):
        """Return ``-K x_estimate`` (with the tracked actuator force, when lagged)."""
        x = estimate.state[self._states]
        if self._lag is None:
            return -self.K @ x
        command = -self.K[:, :self._n] @ x - self.K[:, self._n:] @ self._force
        self._force = self._lag * self._force + (1.0 - self._lag) * command
        return command


#: Where the preview law's feed-forward of an axle comes from: ``wheelbase`` (the front:
#: none, feedback only; the rear: the front's estimated road velocity a wheelbase later) or
#: ``perception`` (``road/preview``: the road the wheel will meet when the command acts).
PREVIEW_SOURCES = ('wheelbase', 'perception')


@register_law('preview', 'wheelbase preview at the rear, or the road ahead from perception', [
    Param('preview.speed', float, 10.0,
          'Driving speed the preview assumes when the road follows odometry (otherwise the '
          "road_profile's speed), for the wheelbase time [m/s]", 0.1, 100.0,
          read_only=True),
    Param('preview.lead', float, 0.0,
          "With wheels: how much earlier than the loop delay the rear's wheelbase "
          "feed-forward is sent, to lead the actuator's lag (about 1 / (2 pi "
          'actuator.bandwidth)) [s]',
          0.0, 1.0, read_only=True),
    Param('preview.front_source', str, 'wheelbase',
          "With wheels: the front's feed-forward; wheelbase: none (feedback only), "
          'perception: from road/preview, the road velocity the front wheel meets when the '
          'command acts (wheelbase while no fresh preview)', choices=PREVIEW_SOURCES,
          read_only=True),
    Param('preview.rear_source', str, 'wheelbase',
          "With wheels: the rear's feed-forward; wheelbase: the front's estimated road "
          'velocity a wheelbase later, perception: from road/preview (wheelbase while no '
          'fresh preview covers the rear)', choices=PREVIEW_SOURCES, read_only=True),
    Param('preview.perception_lead', float, 0.0,
          'How much earlier than its act time a feed-forward from road/preview is sent '
          '(preview.lead is for the wheelbase feed-forward, whose estimate lags the road) '
          '[s]', 0.0, 1.0, read_only=True),
    Param('preview.max_age', float, 0.1,
          'A road/preview older than this (now - its capture stamp) is not used: wheelbase '
          'preview instead, counted [s]', 0.001, 10.0, read_only=True),
    Param('preview.span', float, 1.0,
          'Length of road over which the road velocity is taken from the previewed heights '
          '(longer: less noise, less detail) [m]', 0.001, 10.0, read_only=True),
    Param('preview.frame_id', str, 'base_footprint',
          'The vehicle frame road/preview must be in (others are dropped, counted)',
          read_only=True),
])
class Preview(ControlLaw):
    """
    Wheelbase preview: what the front meets drives the rear in advance; or perception.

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
    road : PerceivedRoad, optional
        With wheels: the road ahead from ``road/preview``
        (:class:`~active_suspension.control.preview.PerceivedRoad`); its wheels 0 (front)
        and 1 (rear) are asked for those of ``sources`` that are ``'perception'``.
    sources : tuple of str
        Per axle one of :data:`PREVIEW_SOURCES`.
    front_damping : float
        The front's suspension damping ``b_front`` [N s/m] (the front's feed-forward).

    Notes
    -----
    The feed-forward of an axle is ``-gain * b * v_road``: the damper force the road
    velocity the wheel meets would pass on, cancelled as it arrives. From perception the
    velocity is the one the wheel meets when the command acts (the controller's step plus
    its processing and the actuator delay, less ``perception_lead``); from the wheelbase the
    front's estimate of a wheelbase earlier, less ``lead``.

    """

    def __init__(self, gain, advance_steps, rear_over_front, feedback=None, road=None,
                 sources=('wheelbase', 'wheelbase'), front_damping=0.0):
        if advance_steps < 0:
            raise ValueError('preview: the loop delay is longer than the wheelbase time; '
                             'the rear cannot be served in advance')
        self.gain = float(gain)
        self.rear_over_front = float(rear_over_front)
        self.feedback = feedback
        self._front = DelayLine(int(advance_steps), 1)
        self.road = road
        self.front_damping = float(front_damping)
        self._wheels = [k for k, source in enumerate(sources) if source == 'perception']
        if self._wheels and (road is None or feedback is None):
            raise ValueError('preview: a perception source needs wheels and road/preview')
        #: True: :meth:`command` needs the step's stamp.
        self.timed = bool(self._wheels)

    @classmethod
    def from_params(cls, params, plant=None, loop_steps=0, speed=None, preview=None,
                    act_steps=0):
        """
        Return the law for ``plant`` at ``speed`` (default ``preview.speed``).

        Without a rear wheel, the paper's form; with one, :class:`Skyhook` feedback (its
        parameters) plus the feed-forward, ``preview.lead`` earlier. ``preview``: the
        :class:`~active_suspension.control.preview.PreviewBuffer` of ``road/preview``
        (needed by a ``perception`` source); ``act_steps``: the steps from the
        controller's step to when its command acts (its processing and actuator delay).

        """
        vehicle = plant.vehicle
        speed = params['preview.speed'] if speed is None else speed
        wheelbase_steps = int(round(vehicle.wheelbase / (speed * plant.dt)))
        sources = (params['preview.front_source'], params['preview.rear_source'])
        if not vehicle.has_wheel('rear'):
            if 'perception' in sources:
                raise ValueError('preview: preview.front_source and preview.rear_source '
                                 'perception need a vehicle with wheels')
            return cls(params['gain'], wheelbase_steps - loop_steps,
                       vehicle.road_stiffness('rear') / vehicle.road_stiffness('front'))
        lead_steps = int(round(params['preview.lead'] / plant.dt))
        road = None
        if 'perception' in sources:
            if preview is None:
                raise ValueError('preview: a perception source needs road/preview (no '
                                 'preview buffer given)')
            act = act_steps * plant.dt - params['preview.perception_lead']
            road = PerceivedRoad(preview, (vehicle.a_front, -vehicle.a_rear), speed,
                                 int(round(act * 1e9)), params['preview.span'])
        return cls(params['gain'], wheelbase_steps - loop_steps - lead_steps,
                   vehicle.b('rear'), Skyhook.from_params(params), road, sources,
                   vehicle.b('front'))

    def command(self, estimate, stamp_ns=None):
        """Return the feedback's command plus the feed-forward (``stamp_ns``: the step's)."""
        if self.feedback is None:
            front = estimate.road_force[0]
            earlier_front = self._front.push([front])[0]
            return -self.gain * np.array([front, self.rear_over_front * earlier_front])
        rear_road = self._front.push([estimate.road_velocity[0]])[0]
        command = self.feedback.command(estimate)
        if self._wheels:
            if stamp_ns is None:
                raise ValueError('preview: the perception feed-forward needs the stamp')
            for wheel, value in zip(self._wheels,
                                    self.road.velocities(stamp_ns, self._wheels)):
                if value is None:
                    continue
                if wheel == 0:
                    command[0] -= self.gain * self.front_damping * value
                else:
                    rear_road = value
        command[1] -= self.gain * self.rear_over_front * rear_road
        return command


@register_law('passive', 'no force')
class Passive(ControlLaw):
    """No force."""

    @classmethod
    def from_params(cls, params, plant=None, loop_steps=0, speed=None):
        """Return the law (it has no parameters)."""
        return cls()

    def command(self, estimate):
        """Return zero force."""
        return np.zeros(2)


def make_law(name, controller_params, plant=None, loop_steps=0, speed=None, preview=None,
             act_steps=0):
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
    preview : PreviewBuffer, optional
        ``road/preview`` for the ``preview`` law's perception sources.
    act_steps : int
        Steps from the controller's step to when its command acts (``preview``).

    Raises
    ------
    ValueError
        ``'law: unknown law ...'`` for a name that is not registered.

    """
    spec = LAWS.get(name)
    if spec is None:
        raise ValueError(f'law: unknown law {name!r} (known: {", ".join(LAWS)})')
    if spec.law is Preview:
        return Preview.from_params(controller_params, plant, loop_steps, speed, preview,
                                   act_steps)
    return spec.law.from_params(controller_params, plant, loop_steps, speed)


#: The laws that read the full state estimate (``Estimate.state``, the estimator's
#: ``estimate/state``); the others read only the per-axle values (``estimate/road_force``).
#: Derived from the registrations above (the controller node subscribes by it).
STATE_LAWS = frozenset(name for name, spec in LAWS.items() if spec.reads_state)
