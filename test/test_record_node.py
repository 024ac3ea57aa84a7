"""No goal lost with a recorder running (issue 19, item 2), over real DDS, each party its own process.

``ros2 topic pub --once`` (Jazzy) waits for one matching subscription, publishes, and leaves
``--keep-alive`` seconds later (0.1 s by default). With a recorder running, the recorder's
subscription may be the match it waited for; a planner subscription that matches later never hears
a volatile goal. The fix measured here: the goal published transient-local with a keep-alive that
covers Fast DDS's discovery of a new participant (up to about 2.4 s measured) and the goal input of
``qos.subscribe_goal`` (volatile and transient-local, each sample once), in the planner and in the
recorder: every goal is taken and recorded.
"""

from __future__ import annotations

import subprocess
import sys
import threading
import time

import pytest

pytest.importorskip("rclpy", reason="rclpy (ROS 2 Jazzy) is not installed")

from test_ros_nodes import DOMAIN_ID, ROOT, NodeProcess, assert_clean_exit, child_env  # noqa: E402

DOMAIN = DOMAIN_ID + 3 if DOMAIN_ID < 190 else DOMAIN_ID - 3
GOALS = 6
KEEP_ALIVE_S = 3.0

#: the planner's goal input (``qos.subscribe_goal``), alone in a process: READY, then GOT <x>
LISTENER = """
import rclpy
from geometry_msgs.msg import PointStamped
from rclpy.node import Node
from mobmanip_planner.ros import qos
rclpy.init()
node = Node("goal_listener")
qos.subscribe_goal(node, PointStamped, "goal", lambda msg: print(f"GOT {msg.point.x:g}", flush=True))
print("READY", flush=True)
try:
    rclpy.spin(node)
except KeyboardInterrupt:
    pass
"""

#: ``ros2 topic pub --once --keep-alive K --qos-durability transient_local /goal ...`` (ros2cli Jazzy)
PUB_ONCE = """
import sys, time, rclpy
from geometry_msgs.msg import PointStamped
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
rclpy.init()
node = Node("pub_once")
profile = QoSProfile(
    depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
pub = node.create_publisher(PointStamped, "goal", profile)
while pub.get_subscription_count() < 1:
    time.sleep(0.1)
msg = PointStamped()
msg.header.frame_id = "world"
msg.point.x, msg.point.y, msg.point.z = float(sys.argv[1]), 2.0, 1.0
pub.publish(msg)
time.sleep(float(sys.argv[2]))
node.destroy_node()
rclpy.shutdown()
"""


def test_every_goal_published_once_is_taken_and_recorded_with_a_recorder_running(tmp_path):
    from mobmanip_planner.recording.mcap_reading import read_run

    env = child_env(DOMAIN)
    path = tmp_path / "goals.mcap"
    listener = subprocess.Popen(
        [sys.executable, "-c", LISTENER], cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        text=True,
    )  # fmt: skip
    lines: list[str] = []
    threading.Thread(target=lambda: lines.extend(listener.stdout), daemon=True).start()
    record = NodeProcess("record_node", DOMAIN, args=["--output", str(path)])
    try:
        assert record.wait_line("recording", 60.0), record.output
        end = time.monotonic() + 30.0
        while time.monotonic() < end and not any("READY" in line for line in lines):
            time.sleep(0.05)
        time.sleep(1.0)
        for i in range(GOALS):
            subprocess.run(
                [sys.executable, "-c", PUB_ONCE, str(i + 1), str(KEEP_ALIVE_S)], cwd=ROOT, env=env, timeout=60
            )
        time.sleep(0.5)
        assert_clean_exit(record)
    finally:
        record.kill()
        listener.terminate()
        listener.wait(10)
    got = [float(line.split()[1]) for line in lines if line.startswith("GOT")]
    assert sorted(got) == [float(i + 1) for i in range(GOALS)], f"taken {len(set(got))} of {GOALS}: {got}"
    recorded = [msg.point.x for _, msg in read_run(path).get("/goal", [])]
    assert sorted(recorded) == [float(i + 1) for i in range(GOALS)], f"recorded /goal: {recorded}"
    print(
        f"\ngoals published once with a recorder running: taken {len(got)} of {GOALS}, "
        f"recorded {len(recorded)}"
    )


def test_subscribe_goal_passes_a_sample_delivered_by_both_subscriptions_once():
    from mobmanip_planner.ros.qos import _Once

    got = []
    once = _Once(got.append)
    info = {"source_timestamp": 17, "publication_sequence_number": 1}
    once("a", info)
    once("a", dict(info))  # the same sample through the other subscription
    once("b", {"source_timestamp": 18, "publication_sequence_number": 1})
    once("c", {"source_timestamp": 17, "publication_sequence_number": 2})
    assert got == ["a", "b", "c"] and once.duplicates == 1
