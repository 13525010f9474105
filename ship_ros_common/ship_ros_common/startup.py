"""The start-up handshake: no sample is sent before both ends of every link have matched.

A writer counting a reader (:func:`wait_for_subscribers`) is not enough: DDS discovery is two
one-way announcements, and a reader may learn of a writer up to one discovery heartbeat
(about 3 s with Fast DDS's defaults) after the writer learned of it; a RELIABLE writer then
sends to a reader that drops the data as coming from an unknown writer. So every node that
reads the loop's topics waits until its own readers have matched their writers
(:func:`wait_for_publishers`) and then says so on ``sil/ready`` (:class:`ReadySignal`,
repeated until the plant has started, since the plant's reader of the word may match late
too); the plant publishes sample 0 only when every reader node of the run has
(:class:`ReadyGate`). The planner also waits for the controller's and the recorder's words,
and for their acknowledgement of its first window, before it sends its own.

Against a vessel (``mode: external``) there is no plant to wait for: the gates are off
(``ready_nodes`` empty) and each node waits only for the subscribers it is told to.
"""

import time

from rclpy.clock import Clock as RosClock, ClockType
import rclpy.duration
from ship_ros_common.parameters import declare_simple
from ship_ros_common.topics import QOS_READY, TOPIC_READY
from std_msgs.msg import String


def wait_for_subscribers(node, gates, timeout: float = 30.0) -> None:
    """Block until each (publisher, count) of gates has at least count matched subscribers.

    A RELIABLE writer delivers every sample to a reader it has matched; a reader matched
    later misses what came before. So no node publishes its first sample before its
    publishers have matched every subscriber of the run. This waits on wall time (start-up
    only; nothing is published meanwhile) without spinning, so no callback runs before.
    """
    deadline = time.monotonic() + timeout
    while True:
        missing = [(pub, n) for pub, n in gates if pub.get_subscription_count() < n]
        if not missing:
            return
        if time.monotonic() > deadline:
            pub, n = missing[0]
            raise TimeoutError(f'{pub.topic_name}: {pub.get_subscription_count()} of {n} '
                               f'subscribers matched within {timeout:g} s')
        time.sleep(0.002)


def wait_for_publishers(subscription, count: int, timeout: float = 30.0) -> None:
    """Block until subscription has matched at least count publishers (wall time, start-up)."""
    deadline = time.monotonic() + timeout
    while subscription.get_publisher_count() < count:
        if time.monotonic() > deadline:
            raise TimeoutError(f'{subscription.topic_name}: {subscription.get_publisher_count()} '
                               f'of {count} publishers matched within {timeout:g} s')
        time.sleep(0.002)


class ReadySignal:
    """A reader node's half of the start-up handshake (see the module documentation).

    Made in the node's constructor, with its other endpoints (an endpoint created later is
    announced to the other processes only with the next discovery heartbeat). The word is
    repeated every ``repeat`` seconds of steady time until the node sees that the plant has
    started (:meth:`stop`, at its first /clock or odometry): the plant's reader may not have
    matched this writer yet when the word is first sent, and even TRANSIENT_LOCAL does not
    always deliver such a sample to a reader that matches late (docs/reliability.md).
    """

    def __init__(self, node, repeat: float = 0.1):
        self.node = node
        self.msg = String(data=node.get_name())
        self.pub = node.create_publisher(String, TOPIC_READY, QOS_READY)
        self.repeat = repeat
        self.timer = None
        self.sent = False

    def send(self) -> None:
        """Say that every reader of this node has matched its writers; repeat until stop()."""
        if self.sent:
            return
        self.pub.publish(self.msg)
        self.sent = True
        self.node.get_logger().info(f'start-up: readers matched; said so on '
                                    f'{self.pub.topic_name}')
        self.timer = self.node.create_timer(self.repeat, lambda: self.pub.publish(self.msg),
                                            clock=RosClock(clock_type=ClockType.STEADY_TIME))

    def stop(self) -> None:
        """Stop repeating the word (the plant has started)."""
        if self.timer is not None:
            self.timer.cancel()
            self.node.destroy_timer(self.timer)
            self.timer = None


class ReadyGate:
    """The waiting half of the handshake: hears ``sil/ready`` from the named nodes.

    Used by the plant (before sample 0), the planner (before its first window) and
    resim_controller.py (before it drives the controller).
    """

    def __init__(self, node, names, timeout: float = 30.0):
        self.expected = set(names)
        self.timeout = timeout
        self.heard = set()
        self.sub = node.create_subscription(String, TOPIC_READY,
                                            lambda m: self.heard.add(m.data), QOS_READY)

    @classmethod
    def declare(cls, node, what: str) -> 'ReadyGate':
        """Declare the node's ``ready_nodes`` and ``startup_timeout``; return their gate.

        what: what waits for the named nodes (for the parameter's description).
        """
        names = declare_simple(node, 'ready_nodes', '', f'comma-separated names of the reader '
                               f'nodes whose word on sil/ready (their readers have matched) '
                               f'{what} waits for; empty: none')
        timeout = declare_simple(node, 'startup_timeout', 20.0, 'how long the start-up gates '
                                 'may take', 's', gt=0.0)
        return cls(node, [n.strip() for n in names.split(',') if n.strip()], timeout)

    def missing(self) -> list:
        """Return the names of the expected nodes not heard yet, sorted."""
        return sorted(self.expected - self.heard)

    def wait(self, executor) -> float:
        """Spin executor until every expected node has said it is ready; return the wait [s].

        Called from start(), before the first sample: the only callbacks that can run are
        this gate's (nothing else has been sent to the node yet).
        """
        start = time.monotonic()
        deadline = start + self.timeout
        while self.missing():
            if time.monotonic() > deadline:
                raise TimeoutError(f'{self.sub.topic_name}: no word from '
                                   f'{", ".join(self.missing())} within {self.timeout:g} s (not '
                                   f'running, or its subscriptions have not matched their '
                                   f'publishers; {self.sub.get_publisher_count()} writers of '
                                   f'{self.sub.topic_name} matched, heard from '
                                   f'{", ".join(sorted(self.heard)) or "none"})')
            executor.spin_once(timeout_sec=0.01)
        return time.monotonic() - start


def finish_publishers(publishers, timeout: float = 10.0) -> bool:
    """Wait until every subscriber has acknowledged every sample of the publishers."""
    ok = True
    for pub in publishers:
        ok = pub.wait_for_all_acked(rclpy.duration.Duration(seconds=timeout)) and ok
    return ok
