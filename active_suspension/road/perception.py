# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
A forward-looking road sensor: what a perception pipeline sees of the configured road.

At capture times on a fixed rate (``perception.rate``) the sensor sees the road height at
bins from ``perception.near`` to ``perception.range`` metres ahead of the mass centre, every
``perception.resolution`` metres, with seeded Gaussian height noise (``perception.noise``);
the preview of a capture arrives ``perception.latency`` after its capture stamp. The
road_profile node publishes these previews (``road/preview``) and the offline simulator
feeds the same ones to the controller at the same steps, so both see the same values bit
for bit: the capture stamps are integer nanoseconds, the noise of capture ``j`` comes from
its own generator seeded ``(seed, j)`` (whatever was published before), and the points are
rounded to float32 as the message carries them. Plain numpy, no ROS.

"""

from dataclasses import dataclass
import math

from active_suspension.params import Param, ParameterError
import numpy as np

#: The perception sensor's parameters, in the road_profile table.
PERCEPTION_PARAMS = [
    Param('perception.enabled', bool, False,
          'Publish road/preview: the road ahead as a forward-looking perception sensor '
          'sees it (sensor_msgs/PointCloud2 in base_footprint)', read_only=True),
    Param('perception.rate', float, 100.0,
          'Capture rate of the road preview; captures at multiples of 1 / rate [Hz]',
          min=1.0, max=10000.0, read_only=True),
    Param('perception.near', float, 0.5,
          'Distance of the first bin ahead of the mass centre [m]', min=-50.0, max=200.0,
          read_only=True),
    Param('perception.range', float, 10.0,
          'Distance of the last bin ahead of the mass centre (at most) [m]', min=-50.0,
          max=200.0, read_only=True),
    Param('perception.resolution', float, 0.05, 'Spacing of the bins [m]', min=0.001,
          max=10.0, read_only=True),
    Param('perception.latency', float, 0.02,
          'Time from capture (the stamp) to the message being available; in lockstep a '
          'preview is sent at the first /clock tick at or after it [s]', min=0.0, max=10.0,
          read_only=True),
    Param('perception.noise', float, 0.0,
          'Standard deviation of the Gaussian noise on each height [m]', min=0.0, max=1.0,
          read_only=True),
    Param('perception.seed', int, 0, 'Seed of the height noise', min=0, max=2**31 - 1,
          read_only=True),
    Param('perception.front_offset', float, 2.0,
          'Distance of the front axle ahead of the mass centre, equal to the plant '
          'vehicle.a_front (road distances are those of the front axle) [m]', min=0.0,
          max=50.0, read_only=True),
]


def bin_distances(near, range_, resolution):
    """
    Return the bins ``near, near + resolution, ...`` up to ``range_`` [m] (float64).

    Raises
    ------
    ParameterError
        Fewer than two bins (``range_`` not at least one ``resolution`` beyond ``near``).

    """
    count = int(math.floor((range_ - near) / resolution + 1e-9)) + 1
    if count < 2:
        raise ParameterError(
            f'perception.range: {range_:g} m gives {max(count, 0)} bin(s) from perception.near '
            f'{near:g} m every {resolution:g} m; at least 2 are needed')
    return near + resolution * np.arange(count)


@dataclass(frozen=True)
class PreviewSchedule:
    """
    When previews are captured and when each is available.

    Capture ``j`` is stamped ``round(j * 1e9 / rate_hz)`` ns; it is available ``latency``
    later. The controller's step at ``now`` uses the newest capture available then
    (:meth:`needed`); the road_profile node sends a capture at the first tick at or after
    its availability (:meth:`available_until`).

    """

    rate_hz: float
    latency: float

    @property
    def latency_ns(self):
        """Return the latency in integer nanoseconds."""
        return int(round(self.latency * 1e9))

    def stamp(self, j):
        """Return the capture stamp of capture ``j`` [ns]."""
        return int(round(j * 1e9 / self.rate_hz))   # as protocol.stamps.step_time_ns

    def last_capture(self, now_ns):
        """Return the index of the newest capture available at ``now_ns``, or -1 (none)."""
        t = now_ns - self.latency_ns
        if t < 0:
            return -1
        j = int(math.floor(t * self.rate_hz / 1e9))
        # the stamps are rounded: step to the exact last j with stamp <= t
        while self.stamp(j + 1) <= t:
            j += 1
        while j >= 0 and self.stamp(j) > t:
            j -= 1
        return j

    def needed(self, now_ns):
        """Return the stamp [ns] of the newest capture available at ``now_ns``, or None."""
        j = self.last_capture(now_ns)
        return None if j < 0 else self.stamp(j)

    def available_until(self, first, now_ns):
        """Return the captures ``first, first + 1, ...`` available at ``now_ns`` (a range)."""
        return range(first, self.last_capture(now_ns) + 1)


class PerceptionSensor:
    """
    The road ahead of the mass centre as the sensor sees it at each capture.

    Parameters
    ----------
    profile : RoadProfile
        The road.
    params : mapping
        The validated road_profile parameters (``perception.*``).

    """

    def __init__(self, profile, params):
        self.profile = profile
        self.schedule = PreviewSchedule(params['perception.rate'], params['perception.latency'])
        self.bins = bin_distances(params['perception.near'], params['perception.range'],
                                  params['perception.resolution'])
        # what the message carries: the distances as float32
        self.x = self.bins.astype(np.float32).astype(float)
        self.noise = float(params['perception.noise'])
        self.seed = int(params['perception.seed'])
        self.front_offset = float(params['perception.front_offset'])

    def capture(self, j, front_distance):
        """
        Return capture ``j`` when the front axle is at ``front_distance`` [m] along the road.

        Returns
        -------
        stamp : int
            The capture stamp [ns].
        x, z : ndarray
            Bin distances ahead of the mass centre [m] and the heights seen there [m]
            (profile plus noise), float64 holding their float32 values.

        """
        centre = float(front_distance) - self.front_offset
        heights, _ = self.profile.sample(centre + self.bins)
        if self.noise > 0.0:
            rng = np.random.default_rng([self.seed, int(j)])
            heights = heights + self.noise * rng.standard_normal(len(self.bins))
        return (self.schedule.stamp(j), self.x,
                np.asarray(heights, dtype=np.float32).astype(float))


def perception_problem(params):
    """Return the first problem of the ``perception.*`` parameters as text, or None."""
    if not params.get('perception.enabled', False):
        return None
    try:
        bin_distances(params['perception.near'], params['perception.range'],
                      params['perception.resolution'])
    except ParameterError as error:
        return str(error)
    return None
