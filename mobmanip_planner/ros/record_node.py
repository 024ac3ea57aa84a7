"""``mobmanip-record``: records topics, as serialized CDR, into one MCAP file (rosbag2 layout).

Subscriptions are raw (``raw=True``: the serialized bytes are written without deserializing),
one per topic: reliable, volatile, depth 200 (``qos.RECORDING``), and transient-local for
``/robot_description`` so the latched URDF is recorded even when it was published before the
recorder started (the project's ``/obstacles`` publishers publish their set again for every new
subscriber). ``/goal`` is subscribed as the planner does (``qos.subscribe_goal``): volatile and
transient-local, each goal written once, so a goal from a volatile publisher (``ros2 topic pub``'s
default) and a latched one published before the recorder matched it are both recorded. Message
timestamps are the receive time (wall clock, ns since the epoch); the file's metadata says
``time_source: wall``. The file is written by
:class:`~mobmanip_planner.recording.mcap_io.RunRecorder`, so ``read_run``, ``rosbags`` and
``mcap-ros2-support`` read it, and ``mobmanip-replay`` plays it back.

``/tf``: recorded as published where ``tf2_msgs`` is installed; otherwise (the PyPI wheels)
the recorder writes ``world`` -> ``base_link`` itself from every recorded ``/joint_states`` (its
base_x, base_y, base_theta), so a recording always shows the URDF robot moving in Foxglove.

Usage::

    mobmanip-record --output run.mcap [--topics /joint_states /goal ...] [--duration S]

Topics default to the contract topics (their types are known); relative names under the
node's namespace. Another topic is subscribed as soon as it appears in the ROS graph (its
type must be installed). Stops on Ctrl-C, SIGTERM or after ``--duration`` seconds and always
closes the file (summary and footer written). The file is flushed every 0.25 s, so a SIGKILL
loses at most that much.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Odometry
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from rclpy.utilities import remove_ros_args
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String
from visualization_msgs.msg import MarkerArray

from ..recording.mcap_io import RunRecorder
from . import qos
from .conversions import message_class, type_name
from .runtime import guarded_setup, run_file_node, spin_until

#: the contract topics (relative names) and their types; /tf is added where tf2_msgs is installed
CONTRACT_TOPICS = {
    "goal": PointStamped,
    "obstacles": MarkerArray,
    "joint_states": JointState,
    "planner/reference": JointState,
    "effort_controller/commands": Float64MultiArray,
    "planner/status": DiagnosticStatus,
    "planner/robot_markers": MarkerArray,
    "robot_description": String,
    "diagnostics": DiagnosticArray,
    "odom": Odometry,
}
#: topics recorded (and replayed) with transient-local durability
LATCHED_TOPICS = ("robot_description",)
#: frames of the /tf the recorder writes when tf2_msgs is not installed
WORLD_FRAME, BASE_FRAME = "world", "base_link"


def _tf_class():
    try:
        from tf2_msgs.msg import TFMessage
    except ImportError:
        return None
    return TFMessage


class RecordNode(Node):
    """Writes every message of ``topics`` to ``output`` (an ``.mcap`` path) until :meth:`close`."""

    def __init__(self, output: str, topics=None, **kwargs):
        super().__init__("mobmanip_record", **kwargs)
        self.recorder = None
        self.counts: dict[str, int] = {}
        guarded_setup(self, self._setup, output, topics)

    def _setup(self, output: str, topics) -> None:
        known = {self.resolve_topic_name(t): c for t, c in CONTRACT_TOPICS.items()}
        tf_class = _tf_class()
        if tf_class is not None:
            known[self.resolve_topic_name("tf")] = tf_class
        wanted = list(topics) if topics else list(known)
        self.topics = [self.resolve_topic_name(t) for t in wanted]
        self.counts = {t: 0 for t in self.topics}
        latched = {self.resolve_topic_name(t) for t in LATCHED_TOPICS} | {
            self.resolve_topic_name("obstacles")
        }
        self._latched = {self.resolve_topic_name(t) for t in LATCHED_TOPICS}
        self._tf_topic = self.resolve_topic_name("tf")
        self._goal_topic = self.resolve_topic_name("goal")
        self._joint_topic = self.resolve_topic_name("joint_states")
        # /tf written from /joint_states when it cannot be subscribed
        self._synthesize_tf = tf_class is None and not topics
        self.recorder = RunRecorder(
            output,
            latched_topics=sorted(latched),
            metadata={"time_source": "wall", "recorded_by": "mobmanip-record"},
        )
        self._group = MutuallyExclusiveCallbackGroup()  # RunRecorder is not thread-safe
        self._subs = {}
        self._pending = []
        for topic in self.topics:
            msg_type = known.get(topic)
            if msg_type is None:
                self._pending.append(topic)
            else:
                self._subscribe(topic, msg_type)
        if self._synthesize_tf:
            self.counts[self._tf_topic] = 0
        self._discovery = (
            self.create_timer(1.0, self._discover, callback_group=self._group) if self._pending else None
        )
        self._flush_timer = self.create_timer(0.25, self._flush, callback_group=self._group)
        self.get_logger().info(
            f"recording {', '.join(self.topics)} to {output}"
            + ("; /tf from /joint_states (no tf2_msgs)" if self._synthesize_tf else "")
        )

    def _subscribe(self, topic: str, msg_type) -> None:
        typename = type_name(msg_type)
        synthesize = self._synthesize_tf and topic == self._joint_topic

        def write(data: bytes, _topic=topic, _type=typename):
            if self.recorder is None or self.recorder.closed:
                return
            t = time.time()
            self.recorder.write_raw(_topic, _type, t, data)
            self.counts[_topic] += 1
            if synthesize:
                self._write_tf(data, t)

        if topic == self._goal_topic:  # volatile and transient-local publishers, each goal once
            self._subs[topic] = qos.subscribe_goal(
                self, msg_type, topic, write, raw=True, callback_group=self._group
            )
            return
        profile = qos.RECORDING_LATCHED if topic in self._latched else qos.RECORDING
        self._subs[topic] = qos.subscribe(
            self, msg_type, topic, write, profile, raw=True, callback_group=self._group
        )

    def _write_tf(self, data: bytes, t: float) -> None:
        try:
            msg = deserialize_message(data, JointState)
            index = {n: i for i, n in enumerate(msg.name)}
            x, y, theta = (float(msg.position[index[n]]) for n in ("base_x", "base_y", "base_theta"))
        except (KeyError, IndexError, ValueError, TypeError):
            return  # no base pose in this message
        if not all(math.isfinite(v) for v in (x, y, theta)):
            return
        self.recorder.tf(
            self._tf_topic,
            t,
            [
                (
                    WORLD_FRAME,
                    BASE_FRAME,
                    (x, y, 0.0),
                    (0.0, 0.0, math.sin(0.5 * theta), math.cos(0.5 * theta)),
                )
            ],
        )
        self.counts[self._tf_topic] += 1

    def _flush(self) -> None:
        if self.recorder is not None and not self.recorder.closed:
            self.recorder.flush()

    def _discover(self) -> None:
        """Subscribe to requested topics of unknown type once they appear in the graph."""
        known = dict(self.get_topic_names_and_types())
        for topic in list(self._pending):
            types = known.get(topic)
            if not types:
                continue
            self._pending.remove(topic)
            try:
                self._subscribe(topic, message_class(types[0]))
                self.get_logger().info(f"{topic}: recording as {types[0]}")
            except ValueError as exc:
                self.get_logger().error(f"{topic} not recorded: {exc}")
        if not self._pending and self._discovery is not None:
            self._discovery.cancel()

    def close(self) -> None:
        """Stop recording and finish the file (idempotent)."""
        if self.recorder is not None and not self.recorder.closed:
            self.recorder.close()
            summary = ", ".join(f"{t}: {n}" for t, n in self.counts.items())
            text = f"wrote {self.recorder.message_count} messages to {self.recorder.path} ({summary})"
            print(f"[mobmanip_record] {text}", file=sys.stderr, flush=True)

    def destroy_node(self):
        self.close()
        return super().destroy_node()


def _parse(argv):
    parser = argparse.ArgumentParser(prog="mobmanip-record", description=__doc__.split("\n")[0])
    parser.add_argument("--output", "-o", required=True, help="output file, must end in .mcap")
    parser.add_argument("--topics", nargs="+", help="topics to record (default: the contract topics)")
    parser.add_argument(
        "--duration", type=float, default=0.0, help="stop after S seconds (default: until Ctrl-C)"
    )
    return parser.parse_args(argv)


def main(args=None) -> int:
    options = _parse(remove_ros_args(args=sys.argv if args is None else args)[1:])
    if not options.output.endswith(".mcap"):
        print(f"mobmanip-record: --output {options.output!r} must end in .mcap", file=sys.stderr)
        return 2

    def record(node, executor, stop) -> None:
        deadline = time.monotonic() + options.duration if options.duration > 0 else float("inf")
        spin_until(executor, stop, until=lambda: time.monotonic() >= deadline)

    record.executor_aware = True

    return run_file_node(lambda: RecordNode(options.output, options.topics), "mobmanip_record", args, record)


if __name__ == "__main__":
    sys.exit(main())
