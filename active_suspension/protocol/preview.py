# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The road preview a lockstep controller must have before it computes a step.

Offline the controller's step ``k`` (stamp ``t[k]``) sees every capture of the road sensor
available at ``t[k]`` (stamp plus latency, :class:`~active_suspension.road.perception.
PreviewSchedule`), and :class:`~active_suspension.control.preview.PreviewBuffer` uses the
newest of them. A lockstep controller node equals it bit for bit if it computes step ``k``
only once that capture has come (or was dropped as bad): :class:`PreviewGate` says when.
A capture that never comes (the road_profile node gone) must not stop the loop: after
``input_timeout`` of wall time the step goes on without it (wheelbase preview, counted),
and so do the steps after it, without waiting, until a preview comes again (a silent
source costs one timeout, not one per step).

"""


class PreviewGate:
    """
    Whether a lockstep step may be computed: the preview it needs is in (or given up on).

    Parameters
    ----------
    schedule : PreviewSchedule
        The road sensor's captures (``perception.rate``, ``perception.latency`` of the
        road_profile node).
    buffer : PreviewBuffer
        The controller's previews (``newest_seen``: taken or dropped).
    timeout : float
        [s] of wall time a step waits for its preview before it goes on without it.

    """

    def __init__(self, schedule, buffer, timeout):
        self.schedule, self.buffer, self.timeout = schedule, buffer, float(timeout)
        self._waiting = None        # (stamp of the step, wall time it started waiting)
        self._silent = None         # (newest_seen,) when it gave up: no wait until it moves
        #: Steps computed without the preview they needed: the one that waited ``timeout``
        #: for it, and those after it until a preview came again.
        self.given_up = 0

    def needed(self, stamp_ns):
        """Return the capture stamp [ns] step ``stamp_ns`` needs, or None (none yet)."""
        return self.schedule.needed(stamp_ns)

    def ready(self, stamp_ns, now):
        """
        Return whether the step stamped ``stamp_ns`` may be computed at wall time ``now``.

        True when it needs no preview, its preview (or a later one) has come, or it has
        waited ``timeout`` for it, or a step before it did and no preview came since
        (counted in :attr:`given_up`).

        """
        needed = self.needed(stamp_ns)
        seen = self.buffer.newest_seen
        if needed is None or (seen is not None and seen >= needed):
            self._waiting = None
            return True
        if self._silent is not None:
            if self._silent == (seen,):
                self.given_up += 1
                return True
            self._silent = None     # previews come again: wait for them
        if self._waiting is None or self._waiting[0] != stamp_ns:
            self._waiting = (stamp_ns, now)
            return False
        if now - self._waiting[1] >= self.timeout:
            self._waiting = None
            self._silent = (seen,)
            self.given_up += 1
            return True
        return False
