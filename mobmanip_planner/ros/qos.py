"""QoS profiles of the contract topics, and a subscription that matches any publisher.

DDS matches a subscription to a publisher only when the publisher offers at least what the
subscription requests: a RELIABLE subscription ignores BEST_EFFORT publishers, and a
TRANSIENT_LOCAL subscription (the only kind that receives a latched message published before
it joined) ignores VOLATILE publishers. No single profile therefore matches every publisher
*and* receives latched data. :class:`AnySubscription` holds two subscriptions on the topic:

* the *strict* one: RELIABLE (+ TRANSIENT_LOCAL when ``latched``), so messages from reliable
  publishers are not lost and a late joiner gets the latched ``/obstacles``;
* the *permissive* one: BEST_EFFORT + VOLATILE, which matches every publisher.

A message from a publisher that matches both arrives twice; the copy is dropped by its
identity (source timestamp, publication sequence number), which both copies share. The
expected "incompatible QoS" event of the strict subscription is logged at debug level only.
"""
from __future__ import annotations

from collections import deque
from typing import Callable

from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

#: ordinary topics (what a default ``ros2 topic pub`` offers): reliable, volatile, keep last 10
RELIABLE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
#: the project's ``/obstacles`` publishers: reliable, transient-local (latched), keep last 1
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: matches every publisher (no latched data): best effort, volatile
PERMISSIVE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.BEST_EFFORT,
                        durability=DurabilityPolicy.VOLATILE)
#: fast streams where only the latest sample matters (measurements, commands)
LATEST = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                    durability=DurabilityPolicy.VOLATILE)


class AnySubscription:
    """Two subscriptions on one topic (strict + permissive, see the module doc), duplicates dropped.

    ``callback(msg)`` or, with ``with_info=True``, ``callback(msg, info)`` where ``info`` is
    rclpy's message-info dict (``source_timestamp``, ``received_timestamp`` in ns...).
    ``raw=True`` delivers the serialized CDR bytes instead of a message object.
    """

    def __init__(self, node, msg_type, topic: str, callback: Callable, *, latched: bool = False,
                 depth: int = 10, raw: bool = False, with_info: bool = False, callback_group=None,
                 memory: int = 256):
        self._callback = callback
        self._with_info = with_info
        self._seen: deque = deque(maxlen=memory)
        self._seen_set: set = set()
        self.duplicates = 0
        self.received = 0
        strict = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1 if latched else depth,
                            reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
        permissive = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                                reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE)
        logger = node.get_logger()

        def quiet(event, _topic=topic):
            logger.debug(f"{_topic}: a publisher matches only the permissive subscription "
                         f"({event.last_policy_kind}); its messages arrive there")

        self.subscriptions = (
            node.create_subscription(msg_type, topic, self._on_message, strict, raw=raw,
                                     callback_group=callback_group,
                                     event_callbacks=SubscriptionEventCallbacks(incompatible_qos=quiet)),
            node.create_subscription(msg_type, topic, self._on_message, permissive, raw=raw,
                                     callback_group=callback_group),
        )

    def _on_message(self, msg, info) -> None:
        key = (info.get("source_timestamp"), info.get("publication_sequence_number"))
        if key[0]:                                   # 0 / None: no identity, deliver every copy
            if key in self._seen_set:
                self.duplicates += 1
                return
            if len(self._seen) == self._seen.maxlen:
                self._seen_set.discard(self._seen[0])
            self._seen.append(key)
            self._seen_set.add(key)
        self.received += 1
        if self._with_info:
            self._callback(msg, info)
        else:
            self._callback(msg)

    def get_publisher_count(self) -> int:
        """Publishers on the topic (the permissive subscription matches every one)."""
        return self.subscriptions[1].get_publisher_count()

    def destroy(self, node) -> None:
        for s in self.subscriptions:
            node.destroy_subscription(s)
