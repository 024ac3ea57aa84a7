"""ros/qos.py: the contract's QoS profiles, and the goal's two subscriptions passing each
sample once (a fake node: no DDS)."""

from types import SimpleNamespace

import pytest

pytest.importorskip("rclpy")

from fake_node import FakeNode  # noqa: E402
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy  # noqa: E402

from mobmanip_planner.ros import qos  # noqa: E402

RELIABLE, BEST_EFFORT = ReliabilityPolicy.RELIABLE, ReliabilityPolicy.BEST_EFFORT
VOLATILE, LATCHED = DurabilityPolicy.VOLATILE, DurabilityPolicy.TRANSIENT_LOCAL


@pytest.mark.parametrize(
    "profile, reliability, durability, depth",
    [
        (qos.COMMAND_INPUT, RELIABLE, VOLATILE, 10),
        (qos.STREAM_INPUT, BEST_EFFORT, VOLATILE, 10),
        (qos.MEASUREMENT_INPUT, BEST_EFFORT, VOLATILE, 10),
        (qos.GOAL_LATCHED_INPUT, RELIABLE, LATCHED, 1),
        (qos.LATCHED, RELIABLE, LATCHED, 1),
        (qos.STATUS, RELIABLE, VOLATILE, 100),
        (qos.RECORDING, RELIABLE, VOLATILE, 200),
        (qos.RECORDING_LATCHED, RELIABLE, LATCHED, 10),
    ],
)
def test_the_profiles_are_the_contracts(profile, reliability, durability, depth):
    assert (profile.reliability, profile.durability, profile.depth) == (reliability, durability, depth)


def info(stamp, sequence, gid=b"\x01"):
    return {"source_timestamp": stamp, "publication_sequence_number": sequence, "publisher_gid": gid}


def test_the_goal_has_two_subscriptions_and_each_sample_passes_once():
    node, got = FakeNode(), []
    volatile, latched = qos.subscribe_goal(node, "Point", "goal", got.append, raw=True)
    assert (volatile.topic, volatile.profile, volatile.raw) == ("goal", qos.COMMAND_INPUT, True)
    assert latched.profile is qos.GOAL_LATCHED_INPUT and "event_callbacks" not in vars(latched)
    volatile.callback("g1", info(1, 1))
    latched.callback("g1", info(1, 1))  # the same sample on the other reader
    latched.callback("g2", info(2, 2))
    volatile.callback("g2 of another writer", info(2, 2, gid=b"\x02"))
    assert got == ["g1", "g2", "g2 of another writer"]
    assert volatile.callback.duplicates == 1 and latched.callback is volatile.callback


def test_the_memory_of_samples_seen_is_bounded():
    got = []
    once = qos._Once(got.append, memory=2)
    for k in (1, 2, 3):
        once(k, info(k, k))
    once(1, info(1, 1))  # forgotten: passed again
    once(3, info(3, 3))  # remembered: dropped
    assert got == [1, 2, 3, 1] and once.duplicates == 1


def test_a_publisher_that_cannot_match_is_warned_about_once_per_policy():
    node = FakeNode()
    sub = qos.subscribe(node, "Point", "obstacles", print, qos.COMMAND_INPUT)
    incompatible = sub.event_callbacks.incompatible_qos
    for kind in ("RELIABILITY", "RELIABILITY", "DURABILITY"):
        incompatible(SimpleNamespace(last_policy_kind=kind))
    warnings = [text for level, text in node.logger.lines if level == "warn"]
    assert len(warnings) == 2 and warnings[0].startswith("/obstacles: a publisher's QoS does not match")
    assert "(RELIABILITY)" in warnings[0] and "(DURABILITY)" in warnings[1]
