"""``mobmanip-replay``: plays an MCAP file back onto its topics at the recorded timing.

Works on files of ``mobmanip-run`` (simulated time) and ``mobmanip-record`` (wall time), and
on any rosbag2 MCAP file with ``cdr`` messages of installed types. Messages are published
serialized (``Publisher.publish(bytes)``: no deserialization), in log-time order, message
``i`` at ``(log_time_i - log_time_0) / rate`` after the start; headers keep their recorded
stamps. Topics recorded as transient-local (``offered_qos_profiles`` metadata, ``/obstacles``)
are published transient-local (depth 1) so late joiners get the latest one; all others
reliable, volatile, depth 200 (a replay at full rate outruns a depth of 10 under load).

Usage::

    mobmanip-replay FILE.mcap [--rate R] [--topics /joint_states ...] [--wait S] [--linger S]

A file that was not closed (a crashed or killed recorder, a truncated copy) is replayed as
far as it can be read (``mcap``'s stream reader, ``recording.scan_mcap``); a warning says
what was lost. An empty or non-MCAP file ends the command with one line and exit status 2.

``--wait``: before starting, wait up to S seconds until every topic has a subscriber (default 2).
``--linger``: after the last message, keep the publishers alive S seconds (default 1) so that
reliable and latched data is delivered; ``--linger -1`` spins until Ctrl-C.
"""

from __future__ import annotations

import argparse
import sys
import threading
import time
from functools import partial
from pathlib import Path

import rclpy
import yaml
from rclpy.node import Node
from rclpy.utilities import remove_ros_args

from . import qos
from .conversions import message_class
from .runtime import guarded_setup, run_file_node


def _latched(metadata: dict) -> bool:
    """True when the channel's rosbag2 QoS metadata offers transient-local durability."""
    text = metadata.get("offered_qos_profiles", "")
    if not text:
        return False
    try:
        profiles = yaml.safe_load(text) or []
    except yaml.YAMLError:
        return False
    return any(
        str(p.get("durability", "")).lower() in ("transient_local", "1")
        for p in profiles
        if isinstance(p, dict)
    )


class ReplayNode(Node):
    """Publishers for the recorded topics and a thread that publishes at the recorded timing."""

    def __init__(self, path, rate: float = 1.0, topics=None, **kwargs):
        super().__init__("mobmanip_replay", **kwargs)
        guarded_setup(self, self._setup, path, rate, topics)

    def _setup(self, path, rate, topics) -> None:
        self._thread = None
        self._stop = threading.Event()
        if not rate > 0:
            raise ValueError(f"rate must be positive, got {rate}")
        from ..recording.mcap_io import scan_mcap

        self.path = Path(path)
        self.rate = float(rate)
        wanted = None if not topics else {self.resolve_topic_name(t) for t in topics}
        self.scan = None  # set when the file has no summary: replay what it holds
        summary = _summary(self.path)
        if summary is None:
            self.scan = scan_mcap(self.path)  # RecordingError (a ValueError) for empty / non-MCAP
            if not self.scan.messages:
                raise ValueError(f"{self.scan.lost}: nothing to replay")
            self.get_logger().warn(self.scan.lost)
        channels = summary.channels if summary is not None else self.scan.channels
        schemas = summary.schemas if summary is not None else self.scan.schemas
        self.publishers_by_topic = {}
        for channel in channels.values():
            if wanted is not None and channel.topic not in wanted:
                continue
            schema = schemas.get(channel.schema_id)
            if channel.message_encoding != "cdr" or schema is None:
                self.get_logger().warn(f"{channel.topic}: encoding {channel.message_encoding!r} not replayed")
                continue
            try:
                msg_type = message_class(schema.name)
            except ValueError as exc:
                self.get_logger().warn(f"{channel.topic}: not replayed: {exc}")
                continue
            profile = qos.LATCHED if _latched(channel.metadata) else qos.RECORDING
            self.publishers_by_topic[channel.topic] = self.create_publisher(msg_type, channel.topic, profile)
        if wanted is not None:
            for topic in sorted(wanted - set(self.publishers_by_topic)):
                self.get_logger().warn(f"{topic}: not in {self.path}")
        self.published = {t: 0 for t in self.publishers_by_topic}
        self.finished = threading.Event()

    def subscribers_matched(self) -> bool:
        return all(p.get_subscription_count() > 0 for p in self.publishers_by_topic.values())

    def start(self) -> None:
        """Start publishing in a background thread (returns at once; see :attr:`finished`)."""
        self._thread = threading.Thread(target=self._run, name="mobmanip_replay", daemon=True)
        self._thread.start()

    def _messages(self, f):
        """(channel, message) of the replayed topics in log-time order."""
        if self.scan is not None:
            for message in self.scan.messages:
                channel = self.scan.channels.get(message.channel_id)
                if channel is not None and channel.topic in self.publishers_by_topic:
                    yield channel, message
            return
        from mcap.reader import make_reader

        for _, channel, message in make_reader(f).iter_messages(
            topics=list(self.publishers_by_topic), log_time_order=True
        ):
            yield channel, message

    def _run(self) -> None:
        try:
            with open(self.path, "rb") as f:
                start_wall = None
                t0 = None
                for channel, message in self._messages(f):
                    if self._stop.is_set():
                        break
                    if t0 is None:
                        t0, start_wall = message.log_time, time.monotonic()
                    due = start_wall + (message.log_time - t0) * 1e-9 / self.rate
                    delay = due - time.monotonic()
                    if delay > 0 and self._stop.wait(delay):
                        break
                    self.publishers_by_topic[channel.topic].publish(bytes(message.data))
                    self.published[channel.topic] += 1
        except Exception as exc:  # noqa: BLE001 - report, then let main() finish
            self.get_logger().error(f"replay stopped: {exc!r}")
        finally:
            self.finished.set()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)

    def destroy_node(self):
        self.stop()
        return super().destroy_node()


def _summary(path: Path):
    """The summary section of an MCAP file, or None when it has none (not closed, truncated)."""
    from mcap.reader import make_reader

    from ..recording.mcap_io import check_mcap_file

    check_mcap_file(path)
    try:
        with open(path, "rb") as f:
            return make_reader(f).get_summary()
    except Exception:  # noqa: BLE001 - a damaged end of file: the stream scan decides
        return None


class _OneLineParser(argparse.ArgumentParser):
    """argparse with one line (no usage block) and exit 2 for a bad argument."""

    def error(self, message):
        self.exit(2, f"{self.prog}: {' '.join(str(message).split())[:400]} (see --help)\n")


def _parse(argv):
    parser = _OneLineParser(prog="mobmanip-replay", description=__doc__.split("\n")[0])
    parser.add_argument("input", help="MCAP file (mobmanip-run --bag or mobmanip-record --output)")
    parser.add_argument("--topics", nargs="+", help="replay only these topics")
    for flag, default, text in (
        ("--rate", 1.0, "playback speed factor (default 1)"),
        ("--wait", 2.0, "longest wait for subscribers before starting, s"),
        ("--linger", 1.0, "keep publishing latched data S s after the end; -1: until Ctrl-C"),
    ):
        parser.add_argument(flag, type=float, default=default, help=text)
    return parser.parse_args(argv)


def main(args=None) -> int:
    options = _parse(remove_ros_args(args=sys.argv if args is None else args)[1:])

    def replay(node) -> None:
        deadline = time.monotonic() + max(options.wait, 0.0)
        while not node.subscribers_matched() and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        node.start()
        while not node.finished.is_set():
            rclpy.spin_once(node, timeout_sec=0.1)
        node.get_logger().info("replayed " + ", ".join(f"{t}: {n}" for t, n in node.published.items()))
        end = float("inf") if options.linger < 0 else time.monotonic() + options.linger
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.1)

    factory = partial(ReplayNode, options.input, options.rate, options.topics)
    return run_file_node(factory, "mobmanip_replay", args, replay)


if __name__ == "__main__":
    sys.exit(main())
