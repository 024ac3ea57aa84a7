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
* latched data (``/obstacles`` from the project's publishers, ``/robot_description``,
  :data:`LATCHED`): reliable, transient-local, depth 1. A volatile subscriber does not receive
  what was written before it joined, so the project's ``/obstacles`` publishers also publish
  their set again whenever a new subscription matches (:func:`republish_on_match`).
"""

from __future__ import annotations

from typing import Callable

from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

#: ordinary outputs (what a default ``ros2 topic pub`` offers): reliable, volatile, keep last 10
RELIABLE = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
#: status outputs (``planner/status``, ``diagnostics``): reliable, volatile, keep last 100, so that
#: a subscriber that is slow to acknowledge still gets every goal's answer
STATUS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
#: latched outputs (``/obstacles``, ``/robot_description``): reliable, transient-local, keep last 1
LATCHED = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
#: best effort, volatile (matches every publisher)
PERMISSIVE = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)
#: inputs that must not be lost: ``/goal``, ``/obstacles`` (reliable, volatile)
COMMAND_INPUT = RELIABLE
#: fast streams (measurements, commands): best effort, volatile, depth 10
STREAM_INPUT = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)
#: measurements (``joint_states``, ``odom``)
MEASUREMENT_INPUT = STREAM_INPUT
#: kept for older callers
LATEST = STREAM_INPUT
#: the recorder: reliable, volatile, deep queue (a burst is not lost)
RECORDING = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=200,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
#: the recorder on latched topics
RECORDING_LATCHED = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)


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
