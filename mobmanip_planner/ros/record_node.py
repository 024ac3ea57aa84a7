"""``mobmanip-record``: records topics, as serialized CDR, into one MCAP file (rosbag2 layout).

Subscriptions are raw (``raw=True``: the serialized bytes are written without deserializing)
and match any publisher (``qos.AnySubscription``: reliable/best-effort, volatile/transient-local;
``/obstacles`` is taken transient-local so the latched set is recorded even when it was
published before the recorder started). Message timestamps are the receive time (wall clock,
ns since the epoch); the file's metadata says ``time_source: wall``. The file is written by
:class:`~mobmanip_planner.recording.mcap_io.RunRecorder`, so ``read_run``, ``rosbags`` and
``mcap-ros2-support`` read it, and ``mobmanip-replay`` plays it back.

Usage::

    mobmanip-record --output run.mcap [--topics /joint_states /goal ...] [--duration S]

Topics default to the contract topics (their types are known). Another topic is subscribed as
soon as it appears in the ROS graph (its type must be installed). Stops on Ctrl-C, SIGTERM or
after ``--duration`` seconds and always closes the file (summary and footer written).
"""
from __future__ import annotations

import argparse
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PointStamped
from rclpy.node import Node
from rclpy.utilities import remove_ros_args
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from visualization_msgs.msg import MarkerArray

from ..recording.mcap_io import RunRecorder
from . import qos
from .conversions import message_class, type_name
from .runtime import guarded_setup, run_node

#: the contract topics and their types
CONTRACT_TOPICS = {
    "/goal": PointStamped,
    "/obstacles": MarkerArray,
    "/joint_states": JointState,
    "/planner/reference": JointState,
    "/effort_controller/commands": Float64MultiArray,
    "/planner/status": DiagnosticStatus,
    "/planner/robot_markers": MarkerArray,
}
#: topics recorded (and replayed) with transient-local durability
LATCHED_TOPICS = ("/obstacles",)


class RecordNode(Node):
    """Writes every message of ``topics`` to ``output`` (an ``.mcap`` path) until :meth:`close`."""

    def __init__(self, output: str, topics=None, **kwargs):
        super().__init__("mobmanip_record", **kwargs)
        self.recorder = None
        self.counts: dict[str, int] = {}
        guarded_setup(self, self._setup, output, topics)

    def _setup(self, output: str, topics) -> None:
        wanted = list(topics) if topics else list(CONTRACT_TOPICS)
        self.topics = [self.resolve_topic_name(t) for t in wanted]
        self.counts = {t: 0 for t in self.topics}
        self.recorder = RunRecorder(output, latched_topics=LATCHED_TOPICS,
                                    metadata={"time_source": "wall", "recorded_by": "mobmanip-record"})
        self._subs = {}
        self._pending = []
        for topic in self.topics:
            msg_type = CONTRACT_TOPICS.get(topic)
            if msg_type is None:
                self._pending.append(topic)
            else:
                self._subscribe(topic, msg_type)
        self._discovery = self.create_timer(1.0, self._discover) if self._pending else None
        self.get_logger().info(f"recording {', '.join(self.topics)} to {output}")

    def _subscribe(self, topic: str, msg_type) -> None:
        typename = type_name(msg_type)

        def write(data: bytes, info, _topic=topic, _type=typename):
            if self.recorder is None or self.recorder.closed:
                return
            ns = info.get("received_timestamp") or time.time_ns()
            self.recorder.write_raw(_topic, _type, ns / 1e9, data)
            self.counts[_topic] += 1

        self._subs[topic] = qos.AnySubscription(self, msg_type, topic, write, latched=topic in LATCHED_TOPICS,
                                                raw=True, with_info=True, depth=100)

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
            if self.context.ok():
                self.get_logger().info(text)
            else:  # after Ctrl-C / SIGTERM the context is shut down: no /rosout any more
                print(f"[mobmanip_record] {text}", file=sys.stderr)

    def destroy_node(self):
        self.close()
        return super().destroy_node()


def _parse(argv):
    parser = argparse.ArgumentParser(prog="mobmanip-record", description=__doc__.split("\n")[0])
    parser.add_argument("--output", "-o", required=True, help="output file, must end in .mcap")
    parser.add_argument("--topics", nargs="+", help="topics to record (default: the contract topics)")
    parser.add_argument("--duration", type=float, default=0.0, help="stop after S seconds (default: until Ctrl-C)")
    return parser.parse_args(argv)


def main(args=None) -> int:
    options = _parse(remove_ros_args(args=sys.argv if args is None else args)[1:])
    if not options.output.endswith(".mcap"):
        print(f"mobmanip-record: --output {options.output!r} must end in .mcap", file=sys.stderr)
        return 2

    def record(node) -> None:
        deadline = time.monotonic() + options.duration if options.duration > 0 else float("inf")
        while rclpy.ok() and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)

    return run_node(lambda: RecordNode(options.output, options.topics), "mobmanip_record", args,
                    run=record, errors=(OSError, ValueError))


if __name__ == "__main__":
    sys.exit(main())
