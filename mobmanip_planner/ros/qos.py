"""QoS profiles of the contract topics, and the one subscription each node holds per input topic.

DDS matches a subscription to a publisher only when the publisher offers at least what the
subscription requests. A node therefore holds exactly **one** subscription per topic (so the
matched-subscription count that ``ros2 topic pub --once`` waits for is the node's own), with
the weakest request that still delivers what the topic needs:

* ``/goal``, ``/obstacles`` (:data:`COMMAND_INPUT`): reliable, volatile. A default
  ``ros2 topic pub`` (reliable, volatile) and every transient-local publisher match it, and a
  message written after the match is delivered even if it was published before the
  subscriber side finished discovery (reliable delivery to every reader matched at write
  time; a best-effort request would drop it). A best-effort publisher does not match; the
  node logs a warning that says so.
* ``/joint_states``, ``odom``, ``/effort_controller/commands`` (:data:`STREAM_INPUT`): best
  effort, volatile, so every publisher matches; depth 10, so that every sample of a second
  publisher next to the real one is seen (and checked) in order: the latest valid one wins.
* ``/goal``: the volatile subscription above **and** a transient-local one (:func:`subscribe_goal`,
  :data:`GOAL_LATCHED_INPUT`), each sample passed once: a goal from ``ros2 topic pub --once
  --qos-durability transient_local`` is taken even when another subscriber (a recorder) was the
  match the publisher waited for. The only exception to the one subscription per topic.
* latched data (``/obstacles`` from the project's publishers, ``/robot_description``,
  :data:`LATCHED`): reliable, transient-local, depth 1. A volatile subscriber does not receive
  what was written before it joined, so the project's ``/obstacles`` publishers also publish
  their set again whenever a new subscription matches (:func:`republish_on_match`).
"""

from __future__ import annotations

from typing import Callable

from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def _keep_last(depth: int, reliability: ReliabilityPolicy, durability: DurabilityPolicy) -> QoSProfile:
    """A keep-last profile of ``depth`` samples."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=reliability, durability=durability
    )


#: ordinary outputs (what a default ``ros2 topic pub`` offers): reliable, volatile, keep last 10
RELIABLE = _keep_last(10, ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE)
#: status outputs (``planner/status``, ``diagnostics``): reliable, volatile, keep last 100, so that
#: a subscriber that is slow to acknowledge still gets every goal's answer
STATUS = _keep_last(100, ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE)
#: latched outputs (``/obstacles``, ``/robot_description``): reliable, transient-local, keep last 1
LATCHED = _keep_last(1, ReliabilityPolicy.RELIABLE, DurabilityPolicy.TRANSIENT_LOCAL)
#: best effort, volatile (matches every publisher)
PERMISSIVE = _keep_last(10, ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE)
#: inputs that must not be lost: ``/goal``, ``/obstacles`` (reliable, volatile)
COMMAND_INPUT = RELIABLE
#: fast streams (measurements, commands): best effort, volatile, depth 10
STREAM_INPUT = _keep_last(10, ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE)
#: measurements (``joint_states``, ``odom``)
MEASUREMENT_INPUT = STREAM_INPUT
#: kept for older callers
LATEST = STREAM_INPUT
#: the goal from a transient-local publisher (``ros2 topic pub --once --qos-durability transient_local``, a
#: latched goal): reliable, transient-local, keep last 1. Beside :data:`COMMAND_INPUT`, never alone: a
#: transient-local subscription does not match a volatile publisher (the default of ``ros2 topic pub``)
GOAL_LATCHED_INPUT = _keep_last(1, ReliabilityPolicy.RELIABLE, DurabilityPolicy.TRANSIENT_LOCAL)
#: the recorder: reliable, volatile, deep queue (a burst is not lost)
RECORDING = _keep_last(200, ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE)
#: the recorder on latched topics
RECORDING_LATCHED = _keep_last(10, ReliabilityPolicy.RELIABLE, DurabilityPolicy.TRANSIENT_LOCAL)


def subscribe(
    node,
    msg_type,
    topic: str,
    callback: Callable,
    profile: QoSProfile,
    *,
    raw: bool = False,
    callback_group=None,
):
    """One subscription; a publisher it cannot match is reported once as a warning naming the fix."""
    logger = node.get_logger()
    warned = set()

    def incompatible(event, _topic=topic):
        kind = str(event.last_policy_kind)
        if kind not in warned:
            warned.add(kind)
            logger.warn(
                f"{node.resolve_topic_name(_topic)}: a publisher's QoS does not match this subscription "
                f"({kind}); publish it reliable (the default of `ros2 topic pub`)"
            )

    return node.create_subscription(
        msg_type,
        topic,
        callback,
        profile,
        raw=raw,
        callback_group=callback_group,
        event_callbacks=SubscriptionEventCallbacks(incompatible_qos=incompatible),
    )


class _Once:
    """Passes each sample once, whichever of a node's two subscriptions of a topic delivers it first
    (a transient-local publisher matches both): the key is the writer's source timestamp with the
    publisher's sequence number (the same sample carries the same pair on every reader)."""

    def __init__(self, callback: Callable, memory: int = 256):
        import threading
        from collections import deque

        self.callback, self.duplicates = callback, 0
        self._seen: set = set()
        self._order: deque = deque()
        self._memory = memory
        self._lock = threading.Lock()

    def __call__(self, msg, info) -> None:
        key = (
            info.get("source_timestamp"),
            info.get("publication_sequence_number"),
            bytes(info["publisher_gid"]) if info.get("publisher_gid") is not None else None,
        )
        with self._lock:
            if key in self._seen:
                self.duplicates += 1
                return
            self._seen.add(key)
            self._order.append(key)
            if len(self._order) > self._memory:
                self._seen.discard(self._order.popleft())
        self.callback(msg)


def subscribe_goal(node, msg_type, topic: str, callback: Callable, *, raw: bool = False, callback_group=None):
    """The goal input: two subscriptions, one ``callback``, each sample passed once.

    * :data:`COMMAND_INPUT` (reliable, volatile) matches every reliable publisher: the default
      ``ros2 topic pub`` and every volatile or transient-local one; a best-effort one is warned about;
    * :data:`GOAL_LATCHED_INPUT` (reliable, transient-local, depth 1) also receives the last goal a
      transient-local publisher wrote **before** this node matched it. ``ros2 topic pub --once`` waits
      for one matching subscription, publishes and leaves 0.1 s later: with a recorder running, the
      recorder's subscription may be the one it waited for, and a volatile planner subscription that
      matches a few ms later never hears the goal (measured: ``test/test_record_node.py``).

    Returns ``(volatile subscription, transient-local subscription)``; ``.callback.duplicates`` of
    either counts the samples dropped as already passed."""
    once = _Once(callback)
    volatile = subscribe(node, msg_type, topic, once, COMMAND_INPUT, raw=raw, callback_group=callback_group)
    latched = node.create_subscription(  # no QoS warning: a volatile publisher is the other's to match
        msg_type, topic, once, GOAL_LATCHED_INPUT, raw=raw, callback_group=callback_group
    )
    return volatile, latched


def republish_on_match(node, msg_type, topic: str, profile: QoSProfile, latest: Callable):
    """A publisher that publishes ``latest()`` (when not None) again whenever a new subscription
    matches, so volatile late joiners get latched data too. Returns the publisher."""
    state = {"count": 0}
    holder = {}

    def matched(event):
        count = int(event.current_count)
        grew = count > state["count"]
        state["count"] = count
        msg = latest()
        if grew and msg is not None and "pub" in holder:
            holder["pub"].publish(msg)

    pub = node.create_publisher(
        msg_type, topic, profile, event_callbacks=PublisherEventCallbacks(matched=matched)
    )
    holder["pub"] = pub
    return pub
