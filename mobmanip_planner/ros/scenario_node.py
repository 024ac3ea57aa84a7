"""``mobmanip-scenario``: publishes a scenario's obstacles and, optionally, its goal.

``/obstacles`` (visualization_msgs/MarkerArray) is published once at start-up with
TRANSIENT_LOCAL durability (depth 1): a DELETEALL of the ``obstacles`` and ``safety_zones``
namespaces followed by one marker per obstacle and per safety zone (``msg_docs/markers.md``),
so it replaces any earlier set. The array is published again whenever a new subscription
matches, so every subscriber that joins later, volatile ones too (the planner's), still
receives it while this node runs. Topic names are relative (``-r __ns:=/robot1``).

With ``--goal`` (parameter ``publish_goal``) the scenario's goal is published once on
``/goal`` (geometry_msgs/PointStamped, reliable, volatile) as soon as a subscriber is matched.
``--once``: exit after publishing (and a short wait for delivery); otherwise spin until
Ctrl-C so late joiners get the obstacles. Exit status with ``--once``: 0 when everything asked
for was delivered to at least one subscriber, 1 when ``--timeout`` passed first, 2 for bad input.

Usage::

    mobmanip-scenario [--scenario FILE] [--goal] [--once] [--timeout S] [--ros-args ...]
"""

from __future__ import annotations

import argparse
import sys
import time

from geometry_msgs.msg import PointStamped
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.utilities import remove_ros_args
from visualization_msgs.msg import MarkerArray

from ..core.io.scenario import load_scenario
from ..visual.markers import obstacle_markers
from . import qos
from .conversions import marker_array_msg, point_stamped_msg
from .params import declare_bool, declare_string
from .runtime import guarded_setup, run_node, spin_until


class ScenarioNode(Node):
    """Publishes ``/obstacles`` (latched) and, with ``publish_goal``, ``/goal`` once."""

    def __init__(self, **kwargs):
        super().__init__("mobmanip_scenario", **kwargs)
        guarded_setup(self, self._setup)

    def _setup(self) -> None:
        path = declare_string(self, "scenario", "", "scenario YAML file; empty: the paper's scenario")
        self.publish_goal = declare_bool(
            self,
            "publish_goal",
            False,
            "also publish the scenario's goal on /goal (once, when a subscriber is matched)",
        )
        frame = declare_string(
            self,
            "world_frame",
            "",
            "frame id of the messages; empty: the scenario's "
            "world_frame ('world' unless the file says otherwise)",
        )
        self.scenario = load_scenario(path or None)
        self.frame = frame or self.scenario.world_frame
        markers = obstacle_markers(
            self.scenario.obstacles, self.scenario.safety_zone, frame_id=self.frame, replace=True
        )
        self._obstacles_msg = marker_array_msg(markers, self.get_clock().now().to_msg(), self.frame)
        self._pub_obstacles = qos.republish_on_match(
            self, MarkerArray, "obstacles", qos.LATCHED, lambda: self._obstacles_msg
        )
        self._pub_goal = self.create_publisher(PointStamped, "goal", qos.RELIABLE)
        self._pub_obstacles.publish(self._obstacles_msg)
        self.goal_sent = False
        self._timer = self.create_timer(0.05, self._try_goal) if self.publish_goal else None
        self.get_logger().info(
            f"{self.scenario.source}: {len(self.scenario.obstacles)} obstacle(s) on /obstacles "
            "(transient-local)"
            + (f"; goal {list(self.scenario.goal)} on /goal once subscribed" if self.publish_goal else "")
        )

    def _try_goal(self) -> None:
        if self.goal_sent or self._pub_goal.get_subscription_count() == 0:
            return
        self._pub_goal.publish(
            point_stamped_msg(self.scenario.goal, self.frame, self.get_clock().now().to_msg())
        )
        self.goal_sent = True
        self._timer.cancel()
        self.get_logger().info(f"goal {list(self.scenario.goal)} published in '{self.frame}'")

    @property
    def obstacles_delivered(self) -> bool:
        """At least one subscriber is matched on /obstacles (it got, or gets, the latched set)."""
        return self._pub_obstacles.get_subscription_count() > 0

    @property
    def done(self) -> bool:
        return self.obstacles_delivered and (self.goal_sent or not self.publish_goal)


def _parse(argv):
    parser = argparse.ArgumentParser(prog="mobmanip-scenario", description=__doc__.split("\n")[0])
    parser.add_argument("--scenario", help="scenario YAML file (default: the paper's scenario)")
    parser.add_argument("--goal", action="store_true", help="also publish the scenario's goal on /goal once")
    parser.add_argument("--once", action="store_true", help="exit after publishing instead of spinning")
    for flag, default, text in (
        ("--timeout", 10.0, "longest wait for subscribers, s (default 10)"),
        ("--linger", 1.0, "wait after delivery so reliable/latched data arrives, s (default 1)"),
    ):
        parser.add_argument(flag, type=float, default=default, help="with --once: " + text)
    return parser.parse_args(argv)


def main(args=None) -> int:
    argv = remove_ros_args(args=sys.argv if args is None else args)[1:]
    options = _parse(argv)
    overrides = []
    if options.scenario:
        overrides.append(Parameter("scenario", value=options.scenario))
    if options.goal:
        overrides.append(Parameter("publish_goal", value=True))
    status = 0

    def run_once(node, executor, stop) -> None:
        nonlocal status
        deadline = time.monotonic() + options.timeout
        spin_until(executor, stop, until=lambda: node.done or time.monotonic() >= deadline)
        if stop.is_set():
            return
        if not node.done:
            missing = [
                what
                for what, ok in (
                    ("/obstacles", node.obstacles_delivered),
                    ("/goal", node.goal_sent or not node.publish_goal),
                )
                if not ok
            ]
            node.get_logger().error(f"no subscriber on {' and '.join(missing)} within {options.timeout:g} s")
            status = 1
        linger = time.monotonic() + options.linger
        spin_until(executor, stop, until=lambda: time.monotonic() >= linger)

    run_once.executor_aware = True

    return (
        run_node(
            lambda: ScenarioNode(parameter_overrides=overrides),
            "mobmanip_scenario",
            args,
            run=run_once if options.once else None,
        )
        or status
    )


if __name__ == "__main__":
    sys.exit(main())
