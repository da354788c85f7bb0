# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Intra-process delivery between the nodes of a composed process.

rclcpp's component containers hand a message from a publisher to the subscriptions of the
same process directly (intra-process communication) and use DDS only for the readers of
other processes. rclpy has no such path: a message between two nodes of one process goes
through Fast DDS (the writer, the reader's history, the take), about 16 us a message here
against 5 us for a publish that no reader matched. :class:`IntraProcess` gives the composed
process that path for the messages a node takes as bytes (every per-step input of the
package, :func:`~active_suspension.nodes.cdr.fast_reader`).

What it links: a publisher of a node of the executor and each subscription of a node of the
executor on the same topic (fully resolved names, remappings applied), of the same type,
taking bytes with a callback of the message only, whose QoS DDS would match (a reliable
subscription does not match a best-effort publisher, a transient-local one a volatile
publisher). The publisher's ``publish`` then queues the bytes (a message is serialized, as
rclpy would for DDS) for each linked subscription, and the executor calls their callbacks
from the queue, in the order published, after the callback that published returns (never
inside it). Only when the publisher has more matched subscriptions than linked ones (a
recorder, ``ros2 topic echo``, a node of another process or outside the executor, a
subscription that takes messages as objects) does the message also go to DDS, and its topic
is noted (``dds_topics``) so that the executor takes from the process's readers of it in the
same wake-up; the copy that DDS delivers to a linked subscription is recognised by its bytes
and dropped (:meth:`Link.on_dds`), so each subscription gets each message once.

Everything else is as without it: the publishers and subscriptions are DDS entities (the
graph, ``ros2 topic info`` and the QoS checks see them), messages of other processes come
through DDS, and a subscription or publisher that is not linked keeps rclpy's path.
:meth:`IntraProcess.link` is called with the executor's nodes whenever an entity is
created or destroyed; it undoes the links it made before.

"""

import collections

from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rclpy.subscription import Subscription

#: Copies sent to DDS and not yet seen back, kept per linked subscription (more than the
#: messages a node publishes to one topic between two wake-ups).
RECENT = 64


def qos_matches(publisher_qos, subscription_qos):
    """Return whether DDS matches a publisher of ``publisher_qos`` with the subscription."""
    if subscription_qos.reliability == ReliabilityPolicy.RELIABLE and \
            publisher_qos.reliability != ReliabilityPolicy.RELIABLE:
        return False
    if subscription_qos.durability == DurabilityPolicy.TRANSIENT_LOCAL and \
            publisher_qos.durability != DurabilityPolicy.TRANSIENT_LOCAL:
        return False
    return True


class Link:
    """A subscription that linked publishers deliver to: its callback and its owner."""

    __slots__ = ('subscription', 'callback', 'owner', 'recent')

    def __init__(self, subscription, owner):
        self.subscription = subscription
        self.callback = subscription.callback
        self.owner = owner      # the node's after_messages, or None
        self.recent = collections.deque(maxlen=RECENT)

    def on_dds(self, data):
        """Take a message from DDS: a copy of one delivered in the process is dropped."""
        recent = self.recent
        if recent and data in recent:
            recent.remove(data)
            return
        self.callback(data)


class IntraProcess:
    """The links of a composed process's nodes, and the queue of delivered messages."""

    def __init__(self):
        self.queue = collections.deque()    # (Link, bytes), in the order published
        self.dds_topics = set()     # topics published to DDS that a node of the process reads
        self.readers = {}           # topic -> the subscriptions of the process's nodes
        self._publishers = []
        self._links = []

    def link(self, nodes):
        """
        Link the publishers and subscriptions of ``nodes`` (the previous links undone).

        Messages queued for a subscription that still exists stay queued (a node made or
        destroyed an entity meanwhile); those for one that is gone are dropped.

        """
        self.unlink()
        by_topic = collections.defaultdict(list)
        alive = set()
        for node in nodes:
            owner = getattr(node, 'after_messages', None)
            for subscription in node.subscriptions:
                alive.add(id(subscription))
                by_topic[subscription.topic_name].append((subscription, owner))
        self.readers = {topic: [entry[0] for entry in entries]
                        for topic, entries in by_topic.items()}
        links = {}
        for node in nodes:
            for publisher in node.publishers:
                targets, others = [], 0
                for subscription, owner in by_topic.get(publisher.topic_name, ()):
                    if not (subscription.msg_type is publisher.msg_type and qos_matches(
                            publisher.qos_profile, subscription.qos_profile)):
                        continue        # DDS would not match them either
                    if subscription.raw and subscription._callback_type is \
                            Subscription.CallbackType.MessageOnly:
                        targets.append(links.setdefault(
                            id(subscription), Link(subscription, owner)))
                    else:
                        others += 1     # a reader in the process that DDS serves
                if targets or others:
                    publisher.publish = self._publish_function(publisher, tuple(targets))
                    self._publishers.append(publisher)
        for link in links.values():
            link.subscription.callback = link.on_dds
            self._links.append(link)
        kept = [entry for entry in self.queue if id(entry[0].subscription) in alive]
        self.queue.clear()
        self.queue.extend(kept)

    def unlink(self):
        """Undo every link: rclpy's own path for every publisher and subscription."""
        for publisher in self._publishers:
            del publisher.publish
        for link in self._links:
            link.subscription.callback = link.callback
        self._publishers, self._links = [], []

    def _publish_function(self, publisher, targets):
        # publish() for a publisher that a reader of the process reads: those it links get
        # the bytes queued; DDS gets the message when another reader matched, and its topic
        # is noted, so that the executor takes from this process's readers of it
        queue = self.queue
        to_dds = type(publisher).publish.__get__(publisher)
        count = publisher.get_subscription_count
        linked = len(targets)
        topic = publisher.topic_name
        dds_topics = self.dds_topics

        def publish(message):
            if not targets:
                dds_topics.add(topic)
                to_dds(message)
                return
            data = message if isinstance(message, bytes) else serialize_message(message)
            for link in targets:
                queue.append((link, data))
            if count() > linked:        # a reader that is not linked: DDS too
                for link in targets:
                    link.recent.append(data)
                dds_topics.add(topic)
                to_dds(data)

        return publish
