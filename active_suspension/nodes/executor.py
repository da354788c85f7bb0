# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The executor the package's nodes spin in: rclpy's single-threaded one, with a fast path.

rclpy's ``SingleThreadedExecutor`` builds a new wait set from every entity of the node,
and runs every callback through a task and a coroutine, on each wake-up. A node of this
package wakes up several times per 1 ms step, one message at a time, so that overhead was
most of the graph's CPU: about 300 us per message taken, against about 100 us on this fast
path (measured with one reliable JointState a millisecond from another process; ``python
bench/bench_graph.py`` compares the two in the node graph).

:class:`LeanExecutor` is a ``SingleThreadedExecutor`` whose ``spin_once`` waits on one wait
set kept across wake-ups (rebuilt when the node's subscriptions, timers, services or
clients change) and calls ready subscriptions', timers' and services' callbacks directly
(services too: rclpy's path takes one ready entity at a time, subscriptions first, and
starved the services of a node whose subscriptions were always ready). A ready subscription
is taken from until it is empty (at most :data:`DRAIN` messages a wake-up), so that a node
that fell behind catches up in few wake-ups and reads the newest messages, not the oldest
of a full history; then each node that has an ``after_messages()`` method and had messages
taken is told so (the realtime estimator and controller send the newest of the steps they
computed meanwhile, :class:`~active_suspension.protocol.step.StepProtocol`). A node that is
busy (messages or timers within the last :data:`BUSY_HOLD`) waits without its services and
answers their requests every :data:`SERVICE_POLL` instead (a request waits at most that
long); an idle node waits on them too, so it sleeps until one comes. Everything else
goes through rclpy's own path, unchanged: clients as soon as one is ready (parameter
requests' answers), and guard conditions and QoS event
handlers at least every :data:`POLL` seconds, which also bounds how long a wait lasts (how
soon Ctrl-C ends the spin).

Callbacks must be plain functions (every callback of the package is); a coroutine callback
would not be awaited on the fast path.

``ACTIVE_SUSPENSION_EXECUTOR=rclpy`` in the environment makes :func:`make_executor` return
rclpy's own executor instead (``lean``, the default, this one); any other value is refused.

"""

import os
import time

from active_suspension.contract import REALTIME_PRIORITY_VARIABLE
from rclpy.exceptions import InvalidHandle
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.subscription import Subscription

#: Longest wait, and longest time between two passes of rclpy's own path [s].
POLL = 0.1
#: Most messages taken from one ready subscription in a wake-up (fewer than the steps a
#: step protocol holds incomplete, ``MAX_PENDING``: a node that drains one input far ahead of
#: the others would push out the steps it is completing).
DRAIN = 32
#: While a node is busy (a subscription or timer was ready within :data:`BUSY_HOLD` [s]), its
#: wake-ups wait on the subscriptions, timers and clients only, and its services are
#: looked at every :data:`SERVICE_POLL` [s] instead (an empty take of each costs 2-3 us):
#: rcl's wait attaches to and detaches from every entity it waits on, and the services
#: (parameters, lifecycle, type description: six to twelve a node, some sixty in a composed
#: process) doubled the cost of a wake-up (35 services: 87 us against 44 here), which a
#: 1 kHz node pays every step.
BUSY_HOLD = 0.05
SERVICE_POLL = 0.05
#: The environment variable that chooses the executor, and its values.
EXECUTOR_VARIABLE = 'ACTIVE_SUSPENSION_EXECUTOR'
EXECUTORS = ('lean', 'rclpy')


class LeanExecutor(SingleThreadedExecutor):
    """A ``SingleThreadedExecutor`` with a fast path for subscriptions and timers."""

    def __init__(self, *, context=None):
        super().__init__(context=context)
        self._key = None
        self._changed = True        # an entity or node added or removed since the last build
        self._wait_set = None
        self._subscriptions = self._timers = ()
        self._services = self._clients = self._handles = ()
        self._hooks = ()
        self._last_full = 0.0
        self._busy_wait_set = None
        self._busy_handles = ()
        self._busy_until = self._next_service_poll = 0.0
        self._busy = False          # this wake-up waits without the services
        self._serving = True        # this wake-up may serve the services (their handles held)
        self._woken = False     # rclpy woke the executor (an entity made or destroyed)

    def wake(self):
        """Note that an entity was created or destroyed (rclpy calls this), then wake."""
        self._woken = True
        self._changed = True
        super().wake()

    def add_node(self, node):
        """Add ``node``; the wait set is built anew."""
        self._changed = True
        return super().add_node(node)

    def remove_node(self, node):
        """Remove ``node``; the wait set is built anew."""
        self._changed = True
        super().remove_node(node)

    def _current_wait_set(self):
        # One wait set for as long as the nodes' entities stay the same: rclpy tells the
        # executor whenever a node of it creates or destroys an entity (wake) and whenever
        # a node is added or removed, so they are listed only after such a change (and on
        # each pass of rclpy's own path, every POLL, in case a change went untold). Listing
        # them cost more than a wake-up's wait (a composed process: some sixty entities).
        if self._changed or self._wait_set is None:
            # cleared before the entities are listed: a change while they are listed
            # leaves the flag set for the next wake-up
            self._changed = False
            self._build(told=True)
        return self._wait_set

    def _entities(self):
        # The nodes and their entities the fast path waits on: a node's
        # polled_subscriptions (see take_polled) are not among them.
        nodes = self.get_nodes()
        polled = {id(s) for node in nodes for s in getattr(node, 'polled_subscriptions', ())}
        subscriptions = [(node, s) for node in nodes for s in node.subscriptions
                         if id(s) not in polled]
        timers = [t for node in nodes for t in node.timers]
        services = [s for node in nodes for s in node.services]
        clients = [c for node in nodes for c in node.clients]
        return nodes, subscriptions, timers, services, clients

    def _build(self, told):
        # told: rclpy told of a change (a publisher too, which is not in the key)
        nodes, subscriptions, timers, services, clients = self._entities()
        key = tuple(id(s) for _, s in subscriptions) + tuple(map(id, timers + services + clients))
        changed = key != self._key or self._wait_set is None
        if changed:
            hooks = {node: getattr(node, 'after_messages', None) for node in nodes}
            with self._context.handle:
                self._wait_set = _rclpy.WaitSet(
                    len(subscriptions), 0, len(timers), len(clients), len(services), 0,
                    self._context.handle)
                self._busy_wait_set = _rclpy.WaitSet(
                    len(subscriptions), 0, len(timers), len(clients), 0, 0,
                    self._context.handle)
            self._subscriptions = [
                (s, s.handle, s.msg_type, s.raw,
                 s._callback_type is Subscription.CallbackType.MessageOnly, hooks[node])
                for node, s in subscriptions]
            self._timers = [(t, t.handle) for t in timers]
            self._services = [(s, s.handle) for s in services]
            self._clients = [c.handle for c in clients]
            self._handles = [self._context.handle] + [
                entry[1] for entry in self._subscriptions + self._timers + self._services] \
                + self._clients
            self._busy_handles = [self._context.handle] + [
                entry[1] for entry in self._subscriptions + self._timers] + self._clients
            self._hooks = [hook for hook in hooks.values() if hook is not None]
            self._key = key
        if changed or told:
            self._rebuilt()

    def _rebuilt(self):
        # called when the entities changed (a subclass links what it needs to them)
        pass

    def _full_pass(self, wait_condition):
        # rclpy's own path: guard conditions, QoS events, clients, whatever else is ready
        # (a subscription's message too: its node is told, as after a wake-up of its own)
        self._last_full = time.monotonic()
        super()._spin_once_impl(0.0, wait_condition)
        for after_messages in self._hooks:
            after_messages()

    def _spin_once_impl(self, timeout_sec=None, wait_condition=lambda: False):
        now = time.monotonic()
        if now - self._last_full >= POLL:
            told, self._changed = self._changed, False
            self._build(told)       # listed anew: a change rclpy did not tell is seen
            self._full_pass(wait_condition)
            return
        if wait_condition() or self._is_shutdown:
            return
        if self._context.handle is None:    # destroyed
            raise ExternalShutdownException()
        timeout = getattr(timeout_sec, 'timeout', timeout_sec)
        timeout = POLL if timeout is None or timeout < 0 else min(timeout, POLL)
        wait_set = self._current_wait_set()
        # Busy: the services are not waited on, and their handles are held only when this
        # wake-up may reach the time to look at them (SERVICE_POLL)
        self._busy = busy = bool(self._services) and now < self._busy_until
        self._serving = not busy or now + timeout >= self._next_service_poll
        # Every handle is held while it is waited on and taken from, as rclpy's own path
        # holds them: another thread destroying a node or shutting the context down then
        # waits for this wake-up to end instead of freeing what the wait set points to.
        held = []
        try:
            for handle in self._handles if self._serving else self._busy_handles:
                handle.__enter__()
                held.append(handle)
        except InvalidHandle:       # destroyed meanwhile: rebuild on the next wake-up
            self._key = None
            self._changed = True
            self._release(held)
            return
        try:
            # the context's own handle, held: its ok() costs 0.5 us, Context.ok() 6 us
            # (a lock, and the handle held and let go), which a wake-up paid twice
            if not held[0].ok():
                raise ExternalShutdownException()
            self._wait_and_take(wait_set, timeout, wait_condition)
        finally:
            self._release(held)

    @staticmethod
    def _release(held):
        for handle in reversed(held):
            handle.__exit__(None, None, None)

    def _wait_and_take(self, wait_set, timeout, wait_condition):
        busy = self._busy
        if busy:    # services not waited on, but looked at by SERVICE_POLL
            wait_set = self._busy_wait_set
            timeout = min(timeout, max(0.0, self._next_service_poll - time.monotonic()))
        wait_set.clear_entities()
        for entry in self._subscriptions:
            wait_set.add_subscription(entry[1])
        for entry in self._timers:
            wait_set.add_timer(entry[1])
        if not busy:
            for _, handle in self._services:
                wait_set.add_service(handle)
        for handle in self._clients:
            wait_set.add_client(handle)
        wait_set.wait(int(timeout * 1e9))
        if self._is_shutdown:
            return
        if not self._handles[0].ok():       # the context's handle, held by this wake-up
            raise ExternalShutdownException()
        ready = wait_set.get_ready_entities('subscription')
        if ready:
            self._busy_until = time.monotonic() + BUSY_HOLD
            told = []
            for subscription, handle, message_type, raw, message_only, owner in \
                    self._subscriptions:
                if handle.pointer not in ready:
                    continue
                # a callback that destroys an entity (its own subscription: the handle is
                # held, so rclpy destroys it after the wake-up) ends the drain
                self._woken = False
                for _ in range(DRAIN):
                    taken = handle.take_message(message_type, raw)
                    if taken is None:
                        break
                    if message_only:
                        subscription.callback(taken[0])
                    else:
                        subscription.callback(*taken)
                    if self._woken:
                        break
                if owner is not None and owner not in told:
                    told.append(owner)
            for after_messages in told:
                after_messages()
        ready = wait_set.get_ready_entities('timer')
        if ready:
            self._busy_until = time.monotonic() + BUSY_HOLD
            for timer, handle in self._timers:
                # is_timer_ready: a timer cancelled since the wait (by a callback above) is
                # reported ready by rcl but must not be called (rclpy's path checks too)
                if handle.pointer in ready and handle.is_timer_ready():
                    handle.call_timer()
                    timer.callback()
        # services served here: rclpy's own path takes one ready entity per call,
        # subscriptions first, so a node whose subscriptions are always ready (a realtime
        # plant behind its deadlines) never answered a get_parameters there (seen: a
        # restarted controller asked the plant for 35 s)
        if not busy:
            self._next_service_poll = time.monotonic() + SERVICE_POLL
            ready = wait_set.get_ready_entities('service')
            if ready:
                for service, handle in self._services:
                    if handle.pointer in ready:
                        self._serve(service, handle)
        elif self._serving and time.monotonic() >= self._next_service_poll:
            self._next_service_poll = time.monotonic() + SERVICE_POLL
            for service, handle in self._services:
                while self._serve(service, handle):
                    pass
        if wait_set.get_ready_entities('client'):
            self._full_pass(wait_condition)

    @staticmethod
    def _serve(service, handle):
        # Answer one request waiting for ``service``; return whether there was one.
        request, header = handle.service_take_request(service.srv_type.Request)
        if header is None:
            return False
        service.send_response(service.callback(request, service.srv_type.Response()), header)
        return True


def take_polled(subscriptions, limit=DRAIN):
    """
    Take the messages waiting in ``subscriptions`` (at most ``limit`` each), calling back.

    For a node's ``polled_subscriptions``: the subscriptions the :class:`LeanExecutor`
    does not wait on, because the node reads them only at its own times (the realtime
    plant at each step, which uses the newest road sample and command there: waking up
    for each message as it came cost two wake-ups a step, 60-140 us each here, for
    messages that waited for the step anyway). A node sets the attribute and calls its
    executor's ``wake()`` to change it; the subscriptions' callbacks run here, in the
    caller's callback, in the order of ``subscriptions``. Return how many were taken.

    """
    taken = 0
    for subscription in subscriptions:
        handle = subscription.handle
        message_type, raw = subscription.msg_type, subscription.raw
        message_only = subscription._callback_type is Subscription.CallbackType.MessageOnly
        with handle:
            for _ in range(limit):
                message = handle.take_message(message_type, raw)
                if message is None:
                    break
                taken += 1
                if message_only:
                    subscription.callback(message[0])
                else:
                    subscription.callback(*message)
    return taken


def make_executor(environment=None, context=None):
    """
    Return the executor a node spins in, as ``ACTIVE_SUSPENSION_EXECUTOR`` chooses.

    ``environment`` defaults to ``os.environ``, ``context`` to rclpy's default context.

    Raises
    ------
    ValueError
        The variable names no executor of :data:`EXECUTORS`.

    """
    environment = os.environ if environment is None else environment
    choice = environment.get(EXECUTOR_VARIABLE, 'lean').strip() or 'lean'
    if choice not in EXECUTORS:
        raise ValueError(f'{EXECUTOR_VARIABLE}={choice!r}: not one of {", ".join(EXECUTORS)}')
    kind = LeanExecutor if choice == 'lean' else SingleThreadedExecutor
    return kind(context=context)


def realtime_priority(environment=None):
    """
    Return the ``SCHED_FIFO`` priority :data:`REALTIME_PRIORITY_VARIABLE` asks for, or None.

    ``environment`` defaults to ``os.environ``.

    Raises
    ------
    ValueError
        Not an integer from 0 to 99.

    """
    environment = os.environ if environment is None else environment
    text = environment.get(REALTIME_PRIORITY_VARIABLE, '').strip()
    try:
        priority = int(text or '0')
    except ValueError:
        priority = -1
    if not 0 <= priority <= 99:
        raise ValueError(f'{REALTIME_PRIORITY_VARIABLE}={text!r}: a SCHED_FIFO priority '
                         'is an integer from 1 to 99 (0 or unset: normal scheduling)')
    return priority or None


def middleware_priority(priority):
    """Return the ``SCHED_FIFO`` priority of a process's other threads: one below its loop's."""
    return max(1, priority - 1)


def use_realtime_priority(priority):
    """
    Run this process with ``SCHED_FIFO``: every thread, and those it starts, below ``priority``.

    As ros2_control's controller manager runs its loop (``thread_priority``): a thread of
    the realtime policy runs before any thread of the normal one as soon as it is ready,
    so a step's wake-up does not wait for another process's time slice (beside a busy
    core, the normal policy starts a wake-up several milliseconds late now and then).
    Called before ``rclpy.init``, so that the threads rclpy and DDS start inherit it.
    Every thread is set to :func:`middleware_priority` (``priority - 1``, at least 1): the
    middleware's threads stay there, and :func:`use_loop_priority` raises the executor's
    thread to ``priority`` once the process's nodes exist. The loop's threads then preempt
    the middleware's work, of every node process: at one priority, middleware threads
    (not the executors': none was in a callback that long) held a realtime plant's step
    back for 56-85 ms at the start of every run of four processes here, at its first
    command or just before (the endpoints' discovery, most likely). The kernel still keeps
    5 % of each second for the normal policy (the fair server,
    ``/proc/sys/kernel/sched_rt_runtime_us`` before Linux 6.12): a runaway loop cannot take
    a core for good.

    Raises
    ------
    OSError
        The process may not (it needs ``CAP_SYS_NICE`` or an ``rtprio`` limit, such as
        ``ulimit -r 99`` or ``@realtime - rtprio 99`` in ``/etc/security/limits.conf``);
        the message says so.

    """
    try:
        # every thread there is (numpy's BLAS started its own on import); the threads
        # started later inherit it from the thread that starts them
        threads = [int(task) for task in os.listdir('/proc/self/task')]
    except OSError:
        threads = [0]
    try:
        # the loop's priority first: refused here, not later by use_loop_priority (an
        # rtprio limit of priority - 1 allows the middleware's but not the loop's)
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        for thread in threads:
            try:
                os.sched_setscheduler(thread, os.SCHED_FIFO,
                                      os.sched_param(middleware_priority(priority)))
            except ProcessLookupError:     # it ended
                pass
    except OSError as error:
        raise OSError(error.errno, f'{REALTIME_PRIORITY_VARIABLE}={priority}: SCHED_FIFO '
                      f'priority {priority} not allowed ({error.strerror}); it needs '
                      'CAP_SYS_NICE or an rtprio limit (ulimit -r, '
                      '/etc/security/limits.conf)') from None


def use_loop_priority(priority):
    """
    Raise the calling thread, the one that spins the executor, to ``SCHED_FIFO`` ``priority``.

    After :func:`use_realtime_priority` (the process may have it), once the process's nodes
    and their DDS threads exist; threads it starts from then on inherit ``priority``.

    """
    os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
