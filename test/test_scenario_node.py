"""ros/scenario_node.py: the scenario's obstacles published latched at once, the goal once a
subscriber is matched, and when ``--once`` is done (the node's methods on a fake node: no DDS)."""

import pytest

pytest.importorskip("rclpy")

from fake_node import FakeNode  # noqa: E402

from mobmanip_planner.core.io.scenario import load_scenario  # noqa: E402
from mobmanip_planner.ros import qos, scenario_node  # noqa: E402
from mobmanip_planner.ros.scenario_node import ScenarioNode  # noqa: E402


class Scenarist(FakeNode):
    _setup, _try_goal = ScenarioNode._setup, ScenarioNode._try_goal
    obstacles_delivered, done = ScenarioNode.obstacles_delivered, ScenarioNode.done


def test_the_obstacles_are_published_latched_at_once_and_the_goal_waits_for_a_subscriber():
    node = Scenarist(publish_goal=True)
    node._setup()
    scenario = load_scenario(None)
    obstacles, goal = node._pub_obstacles, node._pub_goal
    assert (obstacles.topic, obstacles.profile, goal.topic, goal.profile) == (
        "obstacles",
        qos.LATCHED,
        "goal",
        qos.RELIABLE,
    )
    markers = obstacles.sent[0].markers
    assert len(obstacles.sent) == 1 and markers[0].action == markers[0].DELETEALL
    assert {m.header.frame_id for m in markers} == {scenario.world_frame}
    assert not node.done and not node.obstacles_delivered
    node._try_goal()
    assert goal.sent == [] and not node.goal_sent  # no subscriber yet
    goal.subscribers = obstacles.subscribers = 1
    node._try_goal()
    sent = goal.sent[0]
    assert [sent.point.x, sent.point.y, sent.point.z] == list(scenario.goal)
    assert node.goal_sent and node.timers[0].cancelled and node.done
    assert any("goal" in text and "published" in text for _, text in node.logger.lines)


def test_without_the_goal_it_is_done_when_the_obstacles_are_delivered():
    node = Scenarist(world_frame="map")
    node._setup()
    assert node.timers == [] and node.frame == "map" and not node.done
    node._pub_obstacles.subscribers = 1
    assert node.done


def test_a_late_subscriber_gets_the_obstacles_again():
    node = Scenarist()
    node._setup()
    matched = node._pub_obstacles.event_callbacks.matched
    matched(type("Event", (), {"current_count": 1})())
    matched(type("Event", (), {"current_count": 1})())  # no new subscription: nothing more
    assert len(node._pub_obstacles.sent) == 2


def test_the_options_and_their_defaults():
    options = scenario_node._parse([])
    assert (options.scenario, options.goal, options.once, options.timeout, options.linger) == (
        None,
        False,
        False,
        10.0,
        1.0,
    )
    options = scenario_node._parse(["--scenario", "s.yaml", "--goal", "--once", "--timeout", "3"])
    assert (options.scenario, options.goal, options.once, options.timeout) == ("s.yaml", True, True, 3.0)
