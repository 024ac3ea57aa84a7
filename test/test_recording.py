"""Round trips through mobmanip_planner.recording (mcap_io writes, mcap_reading reads, cdr encodes).

The file must read back through two independent decoders: rosbags (``read_run``, which
uses the definitions embedded in the file) and mcap_ros2 (its own CDR decoder). The
hand-written CDR encoders are also checked byte for byte against rosbags' serialiser.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from mobmanip_planner.core.model.paper_robot import PaperRobot
from mobmanip_planner.recording import MarkerSpec, RunRecorder, read_run
from mobmanip_planner.recording import cdr, mcap_reading

JOINTS = list(PaperRobot.joint_names)
N_STEPS = 25
DT = 0.01


@pytest.fixture
def rng():
    return np.random.default_rng(20160101)


def _markers() -> list[MarkerSpec]:
    return [
        MarkerSpec("obstacles", 0, "delete_all"),
        MarkerSpec(
            "obstacles",
            1,
            "cylinder",
            position=(0.7, 0.4, 0.1),
            scale=(0.5, 0.5, 0.2),
            color_rgba=(0.8, 0.1, 0.1, 1.0),
        ),
        MarkerSpec(
            "obstacles",
            2,
            "sphere",
            position=(0.5, 1.3, 0.7),
            orientation_xyzw=(0.0, 0.0, math.sin(0.25), math.cos(0.25)),
            scale=(0.5, 0.5, 0.5),
            color_rgba=(0.1, 0.8, 0.1, 0.5),
            frame_id="odom",
        ),
        MarkerSpec(
            "robot_path",
            7,
            "line_strip",
            scale=(0.02, 0.0, 0.0),
            color_rgba=(0.0, 0.0, 1.0, 1.0),
            points=[(0.0, 0.0, 0.0), (1.0, 0.5, 0.25), (2.0, 1.5, 0.75)],
            text="é",  # a non-ASCII, odd-length string shifts the alignment after it
            lifetime_s=1.5,
        ),
        MarkerSpec("robot", 3, "cube", action="delete"),
    ]


@pytest.fixture
def run(tmp_path, rng):
    """A small run on every helper; returns (path, what was written)."""
    path = tmp_path / "sub" / "run.mcap"  # the recorder creates missing folders
    written: dict = {"js": [], "cmd": [], "status": []}
    with RunRecorder(path, world_frame="world") as rec:
        rec.point("/goal", 0.0, (3.5, 2.0, 1.0))
        rec.markers("/obstacles", 0.0, _markers())
        for k in range(N_STEPS):
            t = k * DT
            q, qd, u = rng.normal(size=8), rng.normal(size=8), rng.normal(size=5)
            rec.joint_state("/joint_states", t, JOINTS, q, qd)
            rec.joint_state("/planner/reference", t, JOINTS, q, qd, np.r_[0.0, 0.0, 0.0, u])
            rec.float64_array("/effort_controller/commands", t, u)
            values = {"state": "moving", "error_norm": f"{0.1 * k:.6g}", "reason": ""}
            rec.status("/planner/status", t, k % 4, "mobmanip_planner", "moving", values)
            written["js"].append((t, q, qd))
            written["cmd"].append((t, u))
            written["status"].append((t, k % 4, values))
    return path, written


def test_read_run_values_and_timestamps(run):
    path, written = run
    data = read_run(path)
    assert set(data) == {
        "/goal",
        "/obstacles",
        "/joint_states",
        "/planner/reference",
        "/effort_controller/commands",
        "/planner/status",
    }
    js = data["/joint_states"]
    assert len(js) == N_STEPS
    for (t_read, msg), (t, q, qd) in zip(js, written["js"]):
        assert t_read == pytest.approx(t, abs=1e-9)
        assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == round(t * 1e9)
        assert list(msg.name) == JOINTS
        np.testing.assert_array_equal(msg.position, q)
        np.testing.assert_array_equal(msg.velocity, qd)
        assert len(msg.effort) == 0

    ref = data["/planner/reference"]
    np.testing.assert_array_equal(ref[3][1].effort[:3], 0.0)
    np.testing.assert_array_equal(ref[3][1].effort[3:], written["cmd"][3][1])

    for (t_read, msg), (t, u) in zip(data["/effort_controller/commands"], written["cmd"]):
        assert t_read == pytest.approx(t, abs=1e-9)
        np.testing.assert_array_equal(msg.data, u)
        assert list(msg.layout.dim) == []

    for (t_read, msg), (t, level, values) in zip(data["/planner/status"], written["status"]):
        assert msg.level == level
        assert msg.name == "mobmanip_planner"
        assert msg.message == "moving"
        assert {kv.key: kv.value for kv in msg.values} == values

    ((t_goal, goal),) = data["/goal"]
    assert t_goal == 0.0
    assert goal.header.frame_id == "world"
    assert (goal.point.x, goal.point.y, goal.point.z) == (3.5, 2.0, 1.0)


def test_read_run_topic_filter(run):
    path, _ = run
    data = read_run(path, topics=["/goal", "/nothing"])
    assert list(data) == ["/goal"]


def test_markers_round_trip(run):
    path, _ = run
    ((t, arr),) = read_run(path)["/obstacles"]
    assert t == 0.0
    specs = _markers()
    assert len(arr.markers) == len(specs)
    m = {(x.ns, x.id): x for x in arr.markers}

    clear = m[("obstacles", 0)]
    assert clear.action == 3  # DELETEALL

    cyl = m[("obstacles", 1)]
    assert (cyl.type, cyl.action) == (3, 0)  # CYLINDER, ADD
    assert cyl.header.frame_id == "world"
    assert (cyl.pose.position.x, cyl.pose.position.y, cyl.pose.position.z) == (0.7, 0.4, 0.1)
    assert (cyl.pose.orientation.w, cyl.scale.x, cyl.scale.z) == (1.0, 0.5, 0.2)
    assert cyl.color.r == pytest.approx(0.8, rel=1e-6)  # float32

    sph = m[("obstacles", 2)]
    assert sph.type == 2 and sph.header.frame_id == "odom"
    assert sph.pose.orientation.z == pytest.approx(math.sin(0.25))
    assert sph.color.a == 0.5

    line = m[("robot_path", 7)]
    assert line.type == 4
    assert [(p.x, p.y, p.z) for p in line.points] == [(0.0, 0.0, 0.0), (1.0, 0.5, 0.25), (2.0, 1.5, 0.75)]
    assert line.text == "é"
    assert (line.lifetime.sec, line.lifetime.nanosec) == (1, 500_000_000)

    assert m[("robot", 3)].action == 2  # DELETE


@pytest.mark.filterwarnings(
    "ignore::DeprecationWarning"
)  # mcap_ros2.reader says so, yet it is the documented entry
def test_mcap_ros2_decoder_agrees(run):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from mcap_ros2.reader import read_ros2_messages

    path, written = run
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        summary = reader.get_summary()
        assert header.profile == "ros2"
        assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
        assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
        by_topic = {c.topic: c for c in summary.channels.values()}
        assert summary.schemas[by_topic["/joint_states"].schema_id].name == "sensor_msgs/msg/JointState"
        assert "transient_local" in by_topic["/obstacles"].metadata["offered_qos_profiles"]
        assert "volatile" in by_topic["/joint_states"].metadata["offered_qos_profiles"]
        assert by_topic["/joint_states"].metadata["topic_type_hash"].startswith("RIHS01_")
        assert summary.statistics.message_count == 2 + 4 * N_STEPS
        assert summary.chunk_indexes, "messages should be in indexed chunks"
        got = {}
        for _schema, channel, message, ros_msg in reader.iter_decoded_messages():
            assert message.publish_time == message.log_time
            got.setdefault(channel.topic, []).append((message.log_time, ros_msg))

    for (ns, msg), (t, q, qd) in zip(got["/joint_states"], written["js"]):
        assert ns == round(t * 1e9)
        assert list(msg.name) == JOINTS
        np.testing.assert_array_equal(msg.position, q)
        np.testing.assert_array_equal(msg.velocity, qd)
    for (ns, msg), (t, u) in zip(got["/effort_controller/commands"], written["cmd"]):
        np.testing.assert_array_equal(msg.data, u)
    last_ns, last = got["/planner/status"][-1]
    assert last_ns == round((N_STEPS - 1) * DT * 1e9)
    assert last.values[1].key == "error_norm"
    line = [m for m in got["/obstacles"][0][1].markers if m.ns == "robot_path"][0]
    assert [(p.x, p.y, p.z) for p in line.points][-1] == (2.0, 1.5, 0.75)
    assert line.text == "é"

    # The high-level helper sees the same messages, in log-time order.
    msgs = list(read_ros2_messages(str(path), topics=["/joint_states"]))
    assert [m.log_time_ns for m in msgs] == [round(k * DT * 1e9) for k in range(N_STEPS)]


def test_rosbags_reader_opens_bare_file(run):
    """rosbags' Reader takes the bare .mcap (suffix-selected storage) without metadata.yaml."""
    from rosbags.rosbag2 import Reader

    path, _ = run
    with Reader(path) as reader:
        assert reader.message_count == 2 + 4 * N_STEPS
        assert reader.start_time == 0
        assert reader.topics["/joint_states"].msgtype == "sensor_msgs/msg/JointState"
        conn = next(c for c in reader.connections if c.topic == "/obstacles")
        assert conn.ext.serialization_format == "cdr"
        assert conn.ext.offered_qos_profiles[0].durability.name == "TRANSIENT_LOCAL"


def _encoded(tmp_path: Path, write) -> tuple[bytes, str]:
    """Raw CDR of the single message that ``write(recorder)`` records."""
    from mcap.reader import make_reader

    path = tmp_path / "one.mcap"
    with RunRecorder(path, compression="none") as rec:
        write(rec)
    with open(path, "rb") as f:
        reader = make_reader(f)
        ((schema, _channel, message),) = list(reader.iter_messages())
    return message.data, schema.name


@pytest.mark.parametrize("frame", ["", "w", "world", "odom_frame"])  # frame lengths hit every padding case
def test_encoders_match_rosbags_serializer(tmp_path, rng, frame):
    ts = cdr.typestore()
    cases = [
        lambda r: r.joint_state(
            "/a", 1.25, JOINTS, rng.normal(size=8), rng.normal(size=8), rng.normal(size=8), frame
        ),
        lambda r: r.joint_state("/a", 2.0, ["j"] * 3, rng.normal(size=3), (), rng.normal(size=3), frame),
        lambda r: r.joint_state("/a", 2.0, [], (), (), (), frame),
        lambda r: r.float64_array("/c", 0.5, rng.normal(size=5)),
        lambda r: r.float64_array("/c", 0.5, []),
        lambda r: r.point("/g", 3.0, (1.0, -2.0, 0.5), frame_id=frame),
        lambda r: r.status(
            "/s", 4.0, "warn", "n" + frame, "stuck", {"k" * len(frame): "v", "reason": frame + "x"}
        ),
        lambda r: r.status("/s", 4.0, 3, "", "", {}),
        lambda r: r.markers("/m", 5.0, [MarkerSpec("ns" + frame, 4, "sphere", frame_id=frame), *_markers()]),
        lambda r: r.markers("/m", 5.0, []),
        lambda r: r.string("/robot_description", 0.0, "<robot name='" + frame + "'/>"),
        lambda r: r.tf(
            "/tf",
            6.5,
            [
                (frame or None, "base_link", (1.0, -2.0, 0.0), (0.0, 0.0, 0.6, 0.8)),
                ("a", "b" + frame, (0.1, 0.2, 0.3), (0.5, 0.5, 0.5, 0.5)),
            ],
        ),
        lambda r: r.tf("/tf", 6.5, []),
    ]
    for write in cases:
        raw, typename = _encoded(tmp_path, write)
        msg = ts.deserialize_cdr(raw, typename)
        assert bytes(ts.serialize_cdr(msg, typename)) == raw, typename
        (tmp_path / "one.mcap").unlink()


def test_write_message_and_write_raw(tmp_path):
    ts = cdr.typestore()
    path = tmp_path / "generic.mcap"
    Vector3 = ts.types["geometry_msgs/msg/Vector3"]
    with RunRecorder(path) as rec:
        rec.write_message("/v", "geometry_msgs/msg/Vector3", 0.5, Vector3(x=1.0, y=2.0, z=3.0))
        raw = ts.serialize_cdr(Vector3(x=4.0, y=5.0, z=6.0), "geometry_msgs/msg/Vector3")
        rec.write_raw("/v", "geometry_msgs/msg/Vector3", 1.0, bytes(raw))
        with pytest.raises(ValueError, match="was recorded as"):
            rec.float64_array("/v", 1.0, [1.0])
    ((t0, v0), (t1, v1)) = read_run(path)["/v"]
    assert (t0, v0.x, t1, v1.z) == (0.5, 1.0, 1.0, 6.0)


def test_input_errors_name_the_value(tmp_path):
    with pytest.raises(ValueError, match=r"\.mcap"):
        RunRecorder(tmp_path / "run.bag")
    with RunRecorder(tmp_path / "e.mcap") as rec:
        with pytest.raises(ValueError, match="t_s=-1"):
            rec.float64_array("/c", -1.0, [1.0])
        with pytest.raises(ValueError, match="t_s=nan"):
            rec.float64_array("/c", float("nan"), [1.0])
        with pytest.raises(ValueError, match="velocity has 2 values for 8 names"):
            rec.joint_state("/j", 0.0, JOINTS, np.zeros(8), np.zeros(2))
        with pytest.raises(ValueError, match="unknown type 'torus'"):
            rec.markers("/m", 0.0, [MarkerSpec("a", 0, "torus")])
        with pytest.raises(ValueError, match="level 7"):
            rec.status("/s", 0.0, 7, "n", "m", {})


def test_close_is_idempotent_and_empty_run_readable(tmp_path):
    path = tmp_path / "empty.mcap"
    rec = RunRecorder(path)
    rec.close()
    rec.close()
    assert read_run(path) == {}


# --- crash safety and salvage ----------------------------------------------------------------
_KILLED_WRITER = """
import sys, time
import numpy as np
from mobmanip_planner.recording import RunRecorder
rec = RunRecorder(sys.argv[1])            # default flush period
names = [f"j{i}" for i in range(8)]
start = time.time()
print("started", flush=True)
while True:                               # a live recorder: messages stamped with wall time
    now = time.time()
    rec.joint_state("/joint_states", now, names, np.full(8, now - start), np.zeros(8))
    time.sleep(0.002)
"""


def test_a_recorder_killed_with_sigkill_loses_at_most_half_a_second(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    path = tmp_path / "killed.mcap"
    child = subprocess.Popen(
        [sys.executable, "-c", _KILLED_WRITER, str(path)],
        stdout=subprocess.PIPE,
        text=True,
        cwd=Path(__file__).resolve().parents[1],
    )
    assert child.stdout.readline().strip() == "started"
    time.sleep(2.3)  # the live recorder of the issue lost its last 2.3 s chunk
    killed_at = time.time()
    os.kill(child.pid, signal.SIGKILL)
    child.wait(timeout=10)
    scan = mcap_reading.scan_mcap(path)
    assert not scan.complete and scan.messages
    last = scan.messages[-1].log_time / 1e9
    assert killed_at - last <= 0.5, f"lost {killed_at - last:.3f} s"
    data, lost = mcap_reading.read_run_report(path)
    assert "incomplete recording" in lost and len(data["/joint_states"]) == len(scan.messages) > 100


def test_without_periodic_flushes_the_same_kill_loses_more(tmp_path):
    """The check above can fail: one 1 MiB chunk holds every message of a short run."""
    rec = RunRecorder(tmp_path / "open.mcap", flush_period_s=None)
    for i in range(2000):
        rec.joint_state("/joint_states", i * 0.002, JOINTS, np.zeros(8), np.zeros(8))
    rec._file.flush()  # what the OS has when the process dies now
    with pytest.raises(mcap_reading.RecordingError, match="nothing to read"):
        mcap_reading.read_run_report(tmp_path / "open.mcap")
    rec.flush()
    assert len(mcap_reading.read_run(tmp_path / "open.mcap")["/joint_states"]) == 2000
    rec.close()


@pytest.mark.parametrize(
    "content, message",
    [
        (b"", "empty file"),
        (b"PK\x03\x04 zip", "not an MCAP file"),
        (b"\x89MCAP0\r", "nothing recorded"),
    ],
)
def test_readers_refuse_files_that_are_not_recordings(tmp_path, content, message):
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(content)
    with pytest.raises(mcap_reading.RecordingError, match=message):
        read_run(bad)


def test_truncated_file_yields_a_prefix_and_says_what_was_lost(tmp_path, rng):
    path = tmp_path / "many_chunks.mcap"
    with RunRecorder(path, chunk_size=4000) as rec:
        rec.point("/goal", 0.0, (3.5, 2.0, 1.0))
        for i in range(3000):
            rec.joint_state("/joint_states", 0.01 * i, JOINTS, rng.normal(size=8), rng.normal(size=8))
            rec.float64_array("/effort_controller/commands", 0.01 * i, rng.normal(size=5))
    data = path.read_bytes()
    full, lost = mcap_reading.read_run_report(path)
    assert lost == ""
    for fraction in (0.5, 0.9):
        cut = tmp_path / f"cut_{int(fraction * 100)}.mcap"
        cut.write_bytes(data[: int(len(data) * fraction)])
        part, lost = mcap_reading.read_run_report(cut)
        assert "incomplete recording" in lost and "recovered" in lost
        n = len(part["/joint_states"])
        assert 0.8 * fraction * 3000 < n < 3000
        assert part["/goal"][0][1].point.x == 3.5
        for topic, messages in part.items():
            assert [t for t, _ in messages] == [t for t, _ in full[topic][: len(messages)]]
        last = len(part["/joint_states"]) - 1
        np.testing.assert_array_equal(
            part["/joint_states"][last][1].position, full["/joint_states"][last][1].position
        )


def test_a_damaged_chunk_is_skipped_and_the_rest_recovered(tmp_path, rng):
    from mcap.reader import make_reader

    path = tmp_path / "chunks.mcap"
    with RunRecorder(path, chunk_size=4000) as rec:
        for i in range(2000):
            rec.joint_state("/joint_states", 0.01 * i, JOINTS, rng.normal(size=8), rng.normal(size=8))
    with open(path, "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    assert len(chunks) > 10
    middle = chunks[len(chunks) // 2]
    data = bytearray(path.read_bytes())
    start = middle.chunk_start_offset + middle.chunk_length // 2
    data[start : start + 64] = bytes(64)  # zeros in the compressed data of one chunk
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(bytes(data))
    part, lost = mcap_reading.read_run_report(damaged)
    assert "damaged recording" in lost and "1 damaged chunk(s) skipped" in lost
    times = [t for t, _ in part["/joint_states"]]
    assert 1500 < len(times) < 2000 and times[-1] == pytest.approx(0.01 * 1999)  # chunks after it survive


def test_flush_if_due_writes_the_messages_of_a_quiet_spell(tmp_path):
    import time

    rec = RunRecorder(tmp_path / "quiet.mcap", flush_period_s=0.05)
    rec.flush()
    for i in range(3):
        rec.joint_state("/joint_states", 0.1 * i, JOINTS, np.zeros(8), np.zeros(8))
    time.sleep(0.06)
    rec.flush_if_due()
    assert len(mcap_reading.read_run(tmp_path / "quiet.mcap")["/joint_states"]) == 3  # on disk, not closed
    assert not rec.flush_if_due()  # nothing waits
    rec.close()
