# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The rclpy side of knowing who publishes a node's inputs, and of QoS that does not match.

:func:`guarded_subscription` subscribes an input with the matched, liveliness and
incompatible-QoS events wired to a :class:`~active_suspension.protocol.publishers.
PublisherGuard` (foreign publishers, conflicts, replacements) and a :class:`QosProblems`
(mismatches named on ``/diagnostics``); :func:`leased_publisher` publishes a
single-publisher topic with the liveliness lease that lets a subscriber tell a dead
publisher from a live one (:data:`~active_suspension.contract.LIVELINESS_LEASE`).

"""

from active_suspension.contract import LIVELINESS_LEASE
from active_suspension.nodes.cdr import fast_reader
from active_suspension.protocol.publishers import UNKNOWN_NAME
from rclpy.duration import Duration
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.qos import (
    DurabilityPolicy, LivelinessPolicy, QoSPolicyKind, QoSProfile, ReliabilityPolicy)


#: The liveliness lease a leased input asks for [s]: the publishers' own
#: (LIVELINESS_LEASE) and any up to twice as long match.
REQUESTED_LEASE = 2.0 * LIVELINESS_LEASE


def _policy_name(enum, value):
    try:
        return enum(value).name
    except ValueError:
        return str(value)


def describe_publishers(node, topic):
    """Return the publishers of ``topic`` now: ``/ns/node (gid ..., reliable)`` each."""
    described = []
    for info in node.get_publishers_info_by_topic(node.resolve_topic_name(topic)):
        name = f'{info.node_namespace.rstrip("/")}/{info.node_name}'
        gid = ''.join(f'{byte:02x}' for byte in bytes(info.endpoint_gid)[:16]).rstrip('0')
        reliability = _policy_name(ReliabilityPolicy, info.qos_profile.reliability).lower()
        described.append(f'{name} (gid {gid or "0"}, {reliability})')
    return described


def plant_is_up(node, plant='suspension_plant'):
    """Return whether the graph's plant node (in ``node``'s namespace) is on the domain."""
    namespace = node.get_namespace()
    return any(name == plant and ns == namespace
               for name, ns in node.get_node_names_and_namespaces())


class QosProblems:
    """
    Incompatible QoS on a node's endpoints, as rmw reports them, for ``/diagnostics``.

    ``count[topic]``: how many incompatible endpoints were reported; ``text[topic]``: the
    policy and both sides (what this node asks or offers, what the other side has).

    """

    def __init__(self, node, log):
        self.node, self.log = node, log
        self.count, self.text = {}, {}
        self._found = {}    # topic -> (policy, this side's QoS, 'subscription'/'publisher')

    def incompatible(self, topic, total, policy, own, side):
        """Take an incompatible-QoS status of this node's ``side`` (subscription/publisher)."""
        if total <= self.count.get(topic, 0):
            return
        self.count[topic] = total
        self._found[topic] = (_policy_name_of(policy), own, side)
        self.text[topic] = self._describe(topic)
        self.log.error(self.text[topic])

    def _describe(self, topic):
        policy_name, own, side = self._found[topic]
        resolved = self.node.resolve_topic_name(topic)
        if side == 'subscription':
            others = self.node.get_publishers_info_by_topic(resolved)
            other_side = 'publisher'
        else:
            others = self.node.get_subscriptions_info_by_topic(resolved)
            other_side = 'subscription'
        offered = [f'{info.node_namespace.rstrip("/")}/{info.node_name} '
                   f'({_qos_text(info.qos_profile)})' for info in others] or ['(gone)']
        return (f'{resolved}: incompatible QoS ({policy_name}): this {side} '
                f'({_qos_text(own)}); each {other_side}: {"; ".join(offered)}')

    def refresh(self):
        """Describe the other sides again where discovery had not yet named their nodes."""
        for topic, text in self.text.items():
            if UNKNOWN_NAME in text:
                self.text[topic] = self._describe(topic)

    def values(self):
        """Return the /diagnostics values: per topic, the mismatch."""
        self.refresh()
        return {f'{topic} QoS incompatible': text for topic, text in self.text.items()}

    def trouble(self):
        """Return one line on the mismatches, or ''."""
        self.refresh()
        return '; '.join(self.text.values())


def _policy_name_of(policy):
    name = getattr(policy, 'name', None) or _policy_name(QoSPolicyKind, policy)
    return str(name).replace('RMW_QOS_POLICY_', '').lower()


def _qos_text(profile):
    lease = profile.liveliness_lease_duration
    nanoseconds = getattr(lease, 'nanoseconds', None)
    if nanoseconds is None:
        nanoseconds = lease.sec * 1_000_000_000 + lease.nsec if hasattr(lease, 'sec') else None
    infinite = nanoseconds is None or nanoseconds <= 0 or nanoseconds >= 0x7FFFFFFF * 10 ** 9
    return (f'{_policy_name(ReliabilityPolicy, profile.reliability).lower()}, '
            f'{_policy_name(DurabilityPolicy, profile.durability).lower()}, liveliness lease '
            + ('none' if infinite else f'{nanoseconds * 1e-9:g} s'))


def guarded_subscription(node, message_type, topic, callback, qos, guard=None, problems=None,
                         raw=False, fast=False):
    """
    Subscribe ``topic`` with its events to ``guard`` (its publishers) and ``problems`` (QoS).

    ``guard``: a PublisherGuard that has ``topic`` among its inputs (None: no guard);
    ``problems``: a :class:`QosProblems` (None: not reported); ``fast``: a message of a
    type :mod:`active_suspension.nodes.cdr` reads is read there from its bytes (the
    callback gets a read-only object with the message's fields).

    """
    if fast and not raw:
        raw, callback = fast_reader(message_type, callback)

    def on_matched(status):
        guard.matched(topic, status.total_count, status.current_count)

    def on_liveliness(status):
        guard.liveliness(topic, status.alive_count, status.not_alive_count)

    def on_incompatible(status):
        problems.incompatible(topic, status.total_count, status.last_policy_kind, qos,
                              'subscription')

    events = SubscriptionEventCallbacks(
        matched=on_matched if guard is not None else None,
        liveliness=on_liveliness if guard is not None else None,
        incompatible_qos=on_incompatible if problems is not None else None,
        use_default_callbacks=False)
    return node.create_subscription(message_type, topic, callback, qos,
                                    event_callbacks=events, raw=raw)


def input_qos(depth, reliable=True, lease=False):
    """
    Return keep-last ``depth`` QoS for an input subscription.

    ``lease`` False: no liveliness lease asked for (the default, infinite), so that it
    matches every publisher, with or without one (the estimator's and controller's inputs,
    which sensor drivers of a car may publish). ``lease`` True: a lease of
    :data:`REQUESTED_LEASE` asked for, which DDS needs to tell the subscription when a
    publisher is no longer alive (a killed controller, replaced by its restart); a
    publisher that offers none (or a longer one) does not match, and is reported as
    incompatible QoS by name (in realtime, the plant's road/profile and actuator/command and
    the controller's estimates, which only the graph's nodes publish).

    """
    qos = QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE if reliable
                     else ReliabilityPolicy.BEST_EFFORT)
    if lease:
        qos.liveliness = LivelinessPolicy.AUTOMATIC
        qos.liveliness_lease_duration = Duration(seconds=REQUESTED_LEASE)
    return qos


def leased_qos(depth, reliable=True):
    """Return keep-last ``depth`` QoS with the liveliness lease of single-publisher topics."""
    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE if reliable
                      else ReliabilityPolicy.BEST_EFFORT,
                      liveliness=LivelinessPolicy.AUTOMATIC,
                      liveliness_lease_duration=Duration(seconds=LIVELINESS_LEASE))


def leased_publisher(node, message_type, topic, depth, problems=None):
    """Create a reliable publisher of a single-publisher topic, with the liveliness lease."""
    qos = leased_qos(depth)

    def on_incompatible(status):
        problems.incompatible(topic, status.total_count, status.last_policy_kind, qos,
                              'publisher')

    events = PublisherEventCallbacks(
        incompatible_qos=on_incompatible if problems is not None else None,
        use_default_callbacks=False)
    return node.create_publisher(message_type, topic, qos, event_callbacks=events)
