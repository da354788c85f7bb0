# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Who publishes a node's inputs: one expected publisher per input, everything else foreign.

Each input of the graph has one publisher in a run: ``road/profile`` the road_profile node,
``actuator/command`` the controller, the sensors the plant, the estimates the estimator. A
second publisher (a stranger on the domain, a second graph, a test's injector) cannot be
told apart message by message: rclpy's message info carries no publisher identity. So the
guard works on the publishers themselves, from what DDS tells the subscription (the
*matched* status: how many publishers were ever matched and are matched now; the
*liveliness* status: how many of them are alive):

- **a conflict** is more than one alive publisher on an input at a moment;
- **foreign** is a publisher that matched while the input already had its alive publisher
  (a conflict, however short: the matched total counts it even when it left before the
  node looked);
- **a replacement** is a publisher that matched while a matched publisher of the input was
  no longer alive (a restarted controller whose killed predecessor DDS has not yet removed,
  its liveliness lease run out): not foreign. The package's publishers of single-publisher
  topics offer a liveliness lease (``contract.LIVELINESS_LEASE``) for this; a publisher
  without one stays alive until DDS removes it, and its replacement counts as foreign.

Plain Python, no ROS: the nodes feed it the statuses and the publishers' names
(``get_publishers_info_by_topic``), the tests feed it numbers.

"""

from dataclasses import dataclass, field
from typing import Dict, List


#: The line a node logs (at ERROR) when a foreign publisher is matched on one of its inputs;
#: bringup reads it from the node's output.
FOREIGN_LOG = 'foreign publisher on'
#: What rmw gives as a node's name before discovery has told it.
UNKNOWN_NAME = '_NODE_NAME_UNKNOWN_'


@dataclass
class InputPublishers:
    """What one input's subscription knows of its publishers."""

    topic: str
    #: the node expected to publish it (a node name without namespace, e.g. ``road_profile``)
    expected: str
    matched_total: int = 0      # publishers ever matched (DDS's cumulative count)
    matched_now: int = 0        # matched now
    not_alive: int = 0          # matched but no longer alive (their lease ran out)
    seen_total: int = 0         # the matched total the guard has accounted for
    foreign: int = 0            # foreign publishers matched
    replaced: int = 0           # publishers that replaced one no longer alive
    open_replacements: int = 0  # replacements whose dead predecessor is still matched
    conflict: bool = False      # more than one alive publisher now
    names: List[str] = field(default_factory=list)  # the publishers last listed

    @property
    def alive_now(self):
        """Return the publishers alive now: matched and not reported no longer alive."""
        return max(self.matched_now - self.not_alive, 0)


class PublisherGuard:
    """
    The publishers of a node's inputs: conflicts, foreign and replaced publishers.

    Parameters
    ----------
    expected : dict
        Input topic -> the node name expected to publish it.
    log : object
        ``error(text)``, ``info(text)``.
    describe : callable, optional
        ``describe(topic)`` -> list of str: the publishers of ``topic`` now, by node and
        identity, for the messages (the node asks ROS; tests give a list).

    """

    def __init__(self, expected: Dict[str, str], log, describe=None):
        self.inputs = {topic: InputPublishers(topic, node) for topic, node in expected.items()}
        self.log = log
        self.describe = describe or (lambda topic: [])
        #: called with no argument when a foreign publisher is found (the plant reports at
        #: once)
        self.on_foreign = None

    def matched(self, topic, total, current):
        """Take a subscription's matched status: ``total`` ever, ``current`` now."""
        entry = self.inputs[topic]
        gone = max(entry.matched_now - int(current) + (int(total) - entry.matched_total), 0)
        entry.open_replacements = max(entry.open_replacements - gone, 0)
        entry.matched_total, entry.matched_now = int(total), int(current)
        self._account(entry)

    def liveliness(self, topic, alive, not_alive):
        """
        Take a subscription's liveliness status: publishers ``alive`` and ``not_alive``.

        Only ``not_alive`` is kept: a publisher counts as alive from its match until DDS says
        otherwise (its first liveliness report may come after its matched status).

        """
        entry = self.inputs[topic]
        entry.not_alive = int(not_alive)
        self._account(entry)

    def poll(self, topic, current):
        """Take a publisher count read now (a node without the matched event: ``/clock``)."""
        entry = self.inputs[topic]
        current = int(current)
        if current > entry.matched_now:
            entry.matched_total += current - entry.matched_now
        entry.matched_now = current
        self._account(entry)

    def _account(self, entry):
        new = entry.matched_total - entry.seen_total
        if new > 0:
            # The first publisher of an input is the expected one; a later one replaces a
            # matched publisher that is no longer alive, or is foreign.
            first = 1 if entry.seen_total == 0 else 0
            replaced = min(new - first, max(entry.not_alive - entry.open_replacements, 0))
            foreign = new - first - replaced
            entry.open_replacements += replaced
            entry.seen_total = entry.matched_total
            entry.replaced += replaced
            if replaced:
                self.log.info(f'{entry.topic}: a new publisher replaced one that is no longer '
                              'alive (a restarted node): not a conflict')
            if foreign:
                entry.foreign += foreign
                entry.names = self.describe(entry.topic)
                self.log.error(self.foreign_text(entry))
                if self.on_foreign is not None:
                    self.on_foreign()
        entry.conflict = entry.alive_now > 1

    def foreign_text(self, entry):
        """Return the line about ``entry``'s foreign publishers."""
        names = ', '.join(entry.names) if entry.names else 'no longer listed'
        return (f'{FOREIGN_LOG} {entry.topic}: {entry.matched_now} publishers matched, one '
                f'expected (from {entry.expected}); publishers: {names} (another graph or '
                'node on this ROS_DOMAIN_ID?)')

    def refresh(self):
        """
        Name foreign publishers again where DDS had not yet told their node's name.

        A publisher is often matched before its participant's names are discovered
        (``_NODE_NAME_UNKNOWN_``); the line about it is logged again once they are.

        """
        for entry in self.inputs.values():
            if entry.foreign and any(UNKNOWN_NAME in name for name in entry.names):
                names = self.describe(entry.topic)
                if names and names != entry.names and \
                        not any(UNKNOWN_NAME in name for name in names):
                    entry.names = names
                    self.log.error(self.foreign_text(entry))

    # What the node reports ----------------------------------------------------------

    def conflicting(self):
        """Return the input topics with more than one alive publisher now."""
        return [topic for topic, entry in self.inputs.items() if entry.conflict]

    def foreign_topics(self):
        """Return the input topics on which a foreign publisher was matched in the run."""
        return [topic for topic, entry in self.inputs.items() if entry.foreign]

    def trouble(self):
        """Return one line on foreign publishers and conflicts now, or ''."""
        parts = []
        for topic, entry in self.inputs.items():
            if entry.conflict:
                parts.append(f'{entry.alive_now} publishers on {topic} (one expected, from '
                             f'{entry.expected})')
            elif entry.foreign:
                parts.append(f'{entry.foreign} foreign publisher(s) were matched on {topic}')
        return '; '.join(parts)

    def values(self):
        """Return the /diagnostics values: per input, publishers now, foreign, replaced."""
        values = {}
        for topic, entry in self.inputs.items():
            values[f'{topic} publishers'] = entry.alive_now
            values[f'{topic} foreign publishers'] = entry.foreign
            if entry.replaced:
                values[f'{topic} replaced publishers'] = entry.replaced
        return values


#: Wall time a node on simulated time waits for a ``/clock`` publisher before it reports
#: that none is there [s].
CLOCK_MISSING_AFTER = 3.0
#: The start of the line a node on simulated time logs (at ERROR) when nothing publishes
#: ``/clock``; bringup reads it from the node's output.
NO_CLOCK_LOG = 'use_sim_time is true but nothing publishes /clock'


class ClockWatch:
    """
    A node on simulated time (``use_sim_time``): whether anything publishes ``/clock``.

    Without a ``/clock`` publisher the node's time stands at zero and it never works (a
    realtime plant publishes no clock; only a lockstep plant does, and it creates its
    ``/clock`` publisher first thing). :meth:`check`, given the ``/clock`` publisher count,
    whether the graph's plant node is there and the wall time, returns the problem once the
    plant has been there without a ``/clock`` publisher for :data:`CLOCK_MISSING_AFTER`
    (logged once at ERROR), else '' (a plant not started yet is no clock problem: a slow
    start-up is not reported as one).

    """

    def __init__(self, log, since, after=CLOCK_MISSING_AFTER):
        self.log, self.since, self.after = log, float(since), float(after)
        self.seen = False
        self.reported = False

    def check(self, publishers, now, plant=True):
        """Return the problem with ``/clock`` now, or '' (``plant``: the plant node is up)."""
        if publishers > 0 or not plant:
            self.seen = True
            self.since = now
            if self.reported:
                self.log.info('/clock is published again')
                self.reported = False
            return ''
        if now - self.since < self.after:
            return ''
        text = (f'{NO_CLOCK_LOG} (for {now - self.since:.1f} s): the time of this node '
                'stands still; a lockstep plant publishes /clock, a realtime one does not (set '
                'use_sim_time false with a realtime plant)')
        if not self.reported:
            self.log.error(text)
            self.reported = True
        return text
