# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Who publishes an input: the expected publisher, foreign ones, conflicts and replacements.

:class:`~active_suspension.protocol.publishers.PublisherGuard` fed the statuses DDS gives a
subscription (matched: ever and now; liveliness: alive and no longer alive), as the nodes
feed it, in the orders they can come in.

"""

from active_suspension.protocol.publishers import FOREIGN_LOG, PublisherGuard


class Log:
    def __init__(self):
        self.errors, self.infos = [], []

    def error(self, text):
        self.errors.append(text)

    def info(self, text):
        self.infos.append(text)


def make_guard():
    log = Log()
    guard = PublisherGuard({'actuator/command': 'suspension_controller'}, log,
                           lambda topic: ['/stranger (gid 01)', '/suspension_controller'])
    found = []
    guard.on_foreign = lambda: found.append(True)
    return guard, log, found


TOPIC = 'actuator/command'


def test_the_first_publisher_is_the_expected_one():
    guard, log, found = make_guard()
    guard.matched(TOPIC, 1, 1)
    guard.liveliness(TOPIC, 1, 0)
    assert guard.trouble() == '' and not found and not log.errors
    assert guard.values() == {'actuator/command publishers': 1,
                              'actuator/command foreign publishers': 0}


def test_a_second_live_publisher_is_foreign_and_a_conflict_while_it_is_there():
    guard, log, found = make_guard()
    guard.matched(TOPIC, 1, 1)
    guard.liveliness(TOPIC, 1, 0)
    guard.matched(TOPIC, 2, 2)
    assert found == [True] and guard.conflicting() == [TOPIC]
    assert log.errors[0].startswith(f'{FOREIGN_LOG} {TOPIC}: 2 publishers matched')
    assert '/stranger (gid 01)' in log.errors[0]
    guard.matched(TOPIC, 2, 1)      # it left
    assert guard.conflicting() == [] and guard.foreign_topics() == [TOPIC]
    assert guard.trouble() == f'1 foreign publisher(s) were matched on {TOPIC}'


def test_a_stranger_that_came_and_went_between_two_looks_is_still_foreign():
    guard, log, found = make_guard()
    guard.matched(TOPIC, 1, 1)
    guard.matched(TOPIC, 2, 1)      # the matched total counts it
    assert found == [True] and guard.foreign_topics() == [TOPIC]


def test_a_restarted_publisher_replaces_one_no_longer_alive():
    guard, log, found = make_guard()
    guard.matched(TOPIC, 1, 1)
    guard.liveliness(TOPIC, 1, 0)
    guard.liveliness(TOPIC, 0, 1)   # killed: its lease ran out, DDS still matches it
    guard.matched(TOPIC, 2, 2)      # the restarted node
    assert not found and not log.errors and guard.conflicting() == []
    assert 'replaced one that is no longer alive' in log.infos[0]
    guard.liveliness(TOPIC, 1, 1)
    guard.matched(TOPIC, 2, 1)      # DDS removes the dead one
    guard.liveliness(TOPIC, 1, 0)
    assert guard.trouble() == '' and guard.values()[f'{TOPIC} replaced publishers'] == 1
    # a stranger after that is foreign again
    guard.matched(TOPIC, 3, 2)
    assert found == [True] and guard.conflicting() == [TOPIC]


def test_a_second_publisher_while_the_first_is_alive_is_foreign_whatever_the_order():
    # the liveliness status of the newcomer may come before its matched status
    guard, log, found = make_guard()
    guard.matched(TOPIC, 1, 1)
    guard.liveliness(TOPIC, 1, 0)
    guard.liveliness(TOPIC, 2, 0)
    guard.matched(TOPIC, 2, 2)
    assert found == [True]


def test_polled_counts_find_a_second_publisher_too():
    guard, log, found = make_guard()
    guard.poll(TOPIC, 1)
    guard.poll(TOPIC, 1)
    assert not found
    guard.poll(TOPIC, 2)
    assert found == [True] and guard.conflicting() == [TOPIC]
