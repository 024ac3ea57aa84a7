"""Hostile live input, table-driven: bad goals, obstacle arrays, measurements and commands sent
over real DDS to one shared planner + plant (processes, as users run them), each row with the
outcome it must get; then 10,000 obstacle markers against the control rate, a spoofed
``/joint_states`` against the robot's limits, and 20 SIGINT shutdowns of every node.

Outcomes are judged from the topics (``planner/status``, ``diagnostics``, the plant's
``joint_states``, the command stream's DDS source timestamps), not from the node's logs.
The offline rows of the matrix (scenario files, CLI, plot, replay) are in test_hostile.py.
"""

from __future__ import annotations

import math
import os
import signal
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy", reason="rclpy (ROS 2 Jazzy) is not installed")

from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402
from visualization_msgs.msg import Marker, MarkerArray  # noqa: E402

from mobmanip_planner.ros import qos  # noqa: E402
from mobmanip_planner.ros.conversions import JOINT_NAMES, joint_state_msg, point_stamped_msg  # noqa: E402
from test_ros_nodes import (  # noqa: E402
    FREE_SPACE,
    NodeProcess,
    Probe,
    Stack,
    assert_clean_exit,
    command_gaps,
    goal_is,
)

DOMAIN_ID = 2 + (os.getpid() + 37) % 98  # apart from test_ros_nodes' 100..199
SHUTDOWN_ROUNDS = 20


@pytest.fixture(scope="module")
def ros_context():
    context = rclpy.Context()
    try:
        rclpy.init(context=context, domain_id=DOMAIN_ID)
    except Exception as exc:  # noqa: BLE001
        pytest.skip(f"rclpy cannot initialise DDS: {exc!r}")
    yield context
    rclpy.try_shutdown(context=context)


class Hostile(Probe):
    """The probe with publishers of hostile input (each a second source next to the real one)."""

    def __init__(self, context):
        super().__init__(context)
        n = self.node
        self.obstacles = n.create_publisher(MarkerArray, "obstacles", qos.RELIABLE)
        self.spoof = n.create_publisher(JointState, "joint_states", qos.RELIABLE)
        self.command = n.create_publisher(Float64MultiArray, "effort_controller/commands", qos.RELIABLE)

    def values(self, after: int = 0, where=None, timeout: float = 2.0, state: str | None = None):
        def find():
            for _, msg in list(self.status[after:]):
                v = {kv.key: kv.value for kv in msg.values}
                if (state is None or msg.message == state) and (where is None or where(v)):
                    return v
            return None

        return self.wait(find, timeout)

    def plant_diag(self, after: int = 0, timeout: float = 3.0, where=None):
        def find():
            for d in list(self.diagnostics[after:]):
                for s in d.status:
                    v = {kv.key: kv.value for kv in s.values}
                    if "plant" in s.name and (where is None or where(v)):
                        return v
            return None

        return self.wait(find, timeout)

    def plant_diag_all(self):
        return [
            {kv.key: kv.value for kv in s.values}
            for d in list(self.diagnostics)
            for s in d.status
            if "plant" in s.name
        ]

    def plant_states(self, since: float, until: float = math.inf):
        """The plant's own /joint_states received in [since, until) (the spoofs are told apart by
        their empty effort)."""
        return [m for t, m in list(self.joint_states) if since <= t < until and len(m.effort) == len(m.name)]


@pytest.fixture(scope="module")
def live(ros_context):
    stack = Stack()
    probe = Hostile(ros_context)
    stack.start("plant", "plant_node", "plant up", domain_id=DOMAIN_ID, params={"scenario": FREE_SPACE})
    stack.start(
        "planner",
        "planner_node",
        "planner up",
        domain_id=DOMAIN_ID,
        params={"scenario": FREE_SPACE, "use_scenario_obstacles": "false"},
    )
    assert probe.wait_status("idle", 30.0), f"planner not idle: {probe.last_values()}"
    for pub in (probe.goal, probe.obstacles, probe.spoof, probe.command):
        assert probe.wait(lambda p=pub: p.get_subscription_count() > 0, 10.0)
    yield probe, stack
    probe.close()
    try:
        for name, node in stack.nodes.items():
            assert_clean_exit(node)
    finally:
        stack.close()


# --- the table ----------------------------------------------------------------------------------
def marker(
    kind=Marker.SPHERE,
    position=(2.0, 2.0, 1.0),
    scale=(0.4, 0.4, 0.4),
    frame="world",
    ns="obstacles",
    mid=0,
    action=Marker.ADD,
    orientation=(0.0, 0.0, 0.0, 1.0),
) -> Marker:
    m = Marker(ns=ns, id=mid, type=kind, action=action)
    m.header.frame_id = frame
    m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(v) for v in position)
    o = m.pose.orientation
    o.x, o.y, o.z, o.w = (float(v) for v in orientation)
    m.scale.x, m.scale.y, m.scale.z = (float(v) for v in scale)
    return m


@dataclass
class Row:
    name: str
    send: Callable  # (probe) -> None
    expect: Callable  # (probe, status index before, plant diagnostics index before) -> str ('' = ok)


def goal_row(name, xyz, frame="world", state="rejected", reason="", within_s=1.0):
    def send(p):
        p.goal.publish(point_stamped_msg(xyz, frame))

    def expect(p, n, _):
        shown = [x if math.isfinite(x) else None for x in xyz]

        def same(v):
            got = [float(v[f"goal_{c}"]) for c in "xyz"]
            return all(
                (s is None and not math.isfinite(g)) or (s is not None and math.isclose(g, s, rel_tol=1e-9))
                for s, g in zip(shown, got)
            )

        v = p.values(n, where=lambda v: same(v) and reason in v["reason"], state=state, timeout=within_s)
        if v is None:
            return (
                f"no `{state}` with the goal's coordinates and {reason!r} in the reason within "
                f"{within_s:g} s; "
                f"last {p.last_values()}"
            )
        if state == "rejected" and not v["reason"]:
            return "rejected without a reason"
        return ""

    return Row(name, send, expect)


def obstacles_row(name, markers, error: str):
    def send(p):
        p.obstacles.publish(MarkerArray(markers=markers))

    def expect(p, n, _):
        # an unusable marker is skipped and reported by its (ns, id) with the reason; the rest is kept
        v = p.values(n, where=lambda v: error in v["obstacles_skipped"], timeout=2.0)
        if v is None:
            return f"no obstacles_skipped with {error!r}; last {p.last_values().get('obstacles_skipped')!r}"
        if v["obstacles"] != "1":
            return f"the previous set of 1 obstacle was not kept ({v['obstacles']})"
        return ""

    return Row(name, send, expect)


def measurement_row(name, build, error: str):
    def send(p):
        for _ in range(3):  # next to the plant's own 100 Hz stream
            p.spoof.publish(build())
            time.sleep(0.02)

    def expect(p, n, _):
        v = p.values(n, where=lambda v: error in v["measurement_error"], timeout=2.0)
        if v is None:
            return f"no measurement_error with {error!r}; last {p.last_values().get('measurement_error')!r}"
        return ""

    return Row(name, send, expect)


def command_row(name, data):
    base = {}

    def send(p):
        latest = p.plant_diag(0, timeout=3.0)
        base["ignored"] = (
            max((int(v["commands_ignored"]) for v in p.plant_diag_all()), default=0) if latest else 0
        )
        for _ in range(3):  # next to the planner's own 100 Hz commands
            p.command.publish(Float64MultiArray(data=data))
            time.sleep(0.02)

    def expect(p, _, d):
        v = p.plant_diag(d, timeout=3.0, where=lambda v: int(v["commands_ignored"]) > base["ignored"])
        return "" if v else "the plant did not count the command as ignored"

    return Row(name, send, expect)


def js(names=JOINT_NAMES, position=None, velocity=None):
    position = [0.0, 0.0, math.pi / 2, 0.0, 0.0, 0.0, 0.5, 0.3] if position is None else position
    velocity = [0.0] * len(position) if velocity is None else velocity
    return lambda: joint_state_msg(names, position, velocity)


SPHERE = marker()
ROWS = [
    goal_row("goal NaN", (math.nan, 1.0, 1.0), reason="finite"),
    goal_row("goal +inf", (math.inf, 1.5, 1.0), reason="finite"),
    goal_row("goal 1e300", (1e300, 1.0, 1.0)),
    goal_row("goal in frame map", (1.0, 1.0, 1.0), frame="map", reason="'map'"),
    goal_row("goal in frame camera_link", (1.1, 1.0, 1.0), frame="camera_link", reason="'camera_link'"),
    goal_row("goal above the reach (z = 5 m)", (1.0, 1.0, 5.0)),
    goal_row("goal above the reach (z = 3 m)", (1.0, 1.0, 3.0)),
    goal_row("goal below the reach (z = 0.05 m)", (1.0, 1.0, 0.05)),
    goal_row("goal below the floor", (1.0, 1.0, -1.0)),
    goal_row("a valid goal still starts", (0.2, 0.9, 0.6), state="moving", within_s=2.0),
    Row(
        "one sphere obstacle is accepted",
        lambda p: p.obstacles.publish(MarkerArray(markers=[SPHERE])),
        lambda p, n, _: (
            ""
            if p.values(n, where=lambda v: v["obstacles"] == "1" and not v["obstacle_error"])
            else f"not accepted: {p.last_values()}"
        ),
    ),
    goal_row("goal inside the obstacle", (2.0, 2.0, 1.0), reason="inside"),
    obstacles_row("elliptic cylinder", [marker(Marker.CYLINDER, scale=(0.5, 0.3, 0.2), mid=5)], "scale.x"),
    obstacles_row("ellipsoid sphere", [marker(scale=(0.5, 0.3, 0.3), mid=5)], "equal x, y, z"),
    obstacles_row("ARROW type", [marker(Marker.ARROW, mid=5)], "ARROW"),
    obstacles_row("MESH_RESOURCE type", [marker(Marker.MESH_RESOURCE, mid=5)], "MESH_RESOURCE"),
    obstacles_row("NaN position", [marker(position=(math.nan, 0.0, 0.5), mid=5)], "not finite"),
    obstacles_row("infinite scale", [marker(scale=(math.inf,) * 3, mid=5)], "not finite"),
    obstacles_row("negative diameter", [marker(scale=(-0.4, -0.4, -0.4), mid=5)], "must be positive"),
    obstacles_row(
        "zero height cylinder", [marker(Marker.CYLINDER, scale=(0.4, 0.4, 0.0), mid=5)], "must be positive"
    ),
    obstacles_row("frame map", [marker(frame="map", mid=5)], "'map'"),
    obstacles_row(
        "tilted cylinder",
        [marker(Marker.CYLINDER, mid=5, scale=(0.4, 0.4, 0.3), orientation=(0.3826834, 0.0, 0.0, 0.9238795))],
        "tilts",
    ),
    obstacles_row("unknown action 7", [marker(mid=5, action=7)], "unknown action"),
    measurement_row("joint_states without base_x", js(JOINT_NAMES[1:], [0.0] * 7), "missing joint"),
    measurement_row("joint_states with NaN", js(position=[math.nan] + [0.0] * 7), "non-finite"),
    measurement_row("joint_states with 3 positions", js(position=[0.0] * 3), "3 positions"),
    measurement_row(
        "joint_states without velocities", lambda: joint_state_msg(JOINT_NAMES, [0.0] * 8, []), "velocit"
    ),
    measurement_row("joint_states naming a joint twice", js(JOINT_NAMES + ("base_x",), [0.0] * 9), "twice"),
    command_row("command of 3 values", [1.0, 2.0, 3.0]),
    command_row("command with NaN", [math.nan, 0.0, 0.0, 200.0, 10.0]),
    command_row("empty command", []),
]


@pytest.mark.parametrize("row", ROWS, ids=[r.name for r in ROWS])
def test_hostile_live_input_gets_its_expected_outcome(live, row):
    probe, stack = live
    n, d = len(probe.status), len(probe.diagnostics)
    row.send(probe)
    problem = row.expect(probe, n, d)
    assert not problem, f"{row.name}: {problem}"
    assert stack.nodes["planner"].proc.poll() is None and stack.nodes["plant"].proc.poll() is None, (
        "a node died"
    )


# --- 10,000 obstacle markers ------------------------------------------------------------------------
def test_ten_thousand_markers_keep_the_control_rate_and_deleteall_is_prompt(live):
    """10,000 small spheres in one array: commands stay >= 90 Hz with no gap over 50 ms while the
    array is processed; the nearest 256 of those not culled are kept; a DELETEALL empties it as
    soon as it is processed."""
    probe, _ = live
    rng = np.random.default_rng(12)
    xy = rng.uniform(-15.0, 15.0, size=(10_000, 2))
    markers = [
        marker(position=(x, y, rng.uniform(0.1, 2.5)), scale=(0.05, 0.05, 0.05), ns="clutter", mid=i)
        for i, (x, y) in enumerate(xy)
    ]
    n = len(probe.status)
    start = time.monotonic()
    probe.obstacles.publish(MarkerArray(markers=markers))
    v = probe.values(n, where=lambda v: int(v["obstacles_received"]) >= 10_000, timeout=20.0)
    assert v, f"the 10,000 markers were not taken: {probe.last_values()}"
    done = time.monotonic()
    time.sleep(0.5)
    gaps = command_gaps(probe.commands, start, time.monotonic())
    rate = gaps.size / gaps.sum()
    print(
        f"\n10,000 markers: processed in {v['obstacles_processing_ms']} ms (in the node), status after "
        f"{done - start:.2f} s; kept {v['obstacles']} (culled {v['obstacles_culled']}, capped "
        f"{v['obstacles_capped']}); commands {rate:.1f} Hz, max gap {1e3 * gaps.max():.1f} ms"
    )
    # those not culled as out of range, the nearest max_obstacles (256) of them
    kept, received = int(v["obstacles"]), int(v["obstacles_received"])
    assert kept == received - int(v["obstacles_culled"]) - int(v["obstacles_capped"]) and 48 < kept <= 256
    assert rate >= 90.0, f"commands at {rate:.1f} Hz while the array was processed"
    assert gaps.max() <= 0.05, f"a gap of {1e3 * gaps.max():.1f} ms between commands"

    n = len(probe.status)
    sent = time.monotonic()
    probe.obstacles.publish(MarkerArray(markers=[marker(ns="", action=Marker.DELETEALL)]))
    v = probe.values(n, where=lambda v: v["obstacles"] == "0" and v["obstacles_received"] == "0", timeout=5.0)
    took = time.monotonic() - sent
    assert v, f"DELETEALL not applied: {probe.last_values()}"
    print(
        f"DELETEALL: applied and reported {1e3 * took:.0f} ms after it was sent "
        f"(processing {v['obstacles_processing_ms']} ms)"
    )
    assert took < 0.5, f"DELETEALL took {took:.2f} s"


# --- spoofed measurements ---------------------------------------------------------------------------
def spoof_for(probe, seconds: float, position, velocity=None) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        probe.spoof.publish(
            joint_state_msg(JOINT_NAMES, position, velocity if velocity is not None else [0.0] * 8)
        )
        time.sleep(0.01)


@pytest.mark.parametrize(
    "what, position, velocity, reason",
    [
        ("positions of 1e300", [1e300] * 8, None, "beyond its limits"),
        (
            "arm_joint2 at 3 m (limit 2 m)",
            [0.0, 0.0, math.pi / 2, 0.0, 0.0, 0.0, 3.0, 0.3],
            None,
            "arm_joint2",
        ),
        ("velocities of 1e6", [0.0, 0.0, math.pi / 2, 0.0, 0.0, 0.0, 0.5, 0.3], [1e6] * 8, "velocity"),
    ],
)
def test_spoofed_joint_states_hold_the_robot_within_its_limits(live, law, what, position, velocity, reason):
    """A second publisher on joint_states for 1 s while the robot moves to a goal: `fault` with the
    reason, the plant's own measurements stay within the joint limits (+-5 cm) and the platform
    does not run away; once the spoof stops the goal resumes."""
    probe, _ = live
    model = law.model
    goal = (0.6, 1.2, 0.6)
    n = probe.publish_goal(goal)
    assert probe.wait_status("moving", 2.0, after=n, where=goal_is(goal)), probe.last_values()
    time.sleep(0.3)
    n = len(probe.status)
    start = time.monotonic()
    before = probe.plant_states(start - 0.2)[-1]
    spoof_for(probe, 1.0, position, velocity)
    stopped = time.monotonic()
    v = probe.values(n, state="fault", where=lambda v: "implausible" in v["reason"], timeout=1.0)
    assert v and reason in v["reason"], f"no implausible fault ({reason!r}): {probe.last_values()}"
    time.sleep(0.5)
    states = probe.plant_states(start)
    q = np.array([m.position for m in states])
    lo, hi = model.q_min - 0.05, model.q_max + 0.05
    assert np.all(q >= lo) and np.all(q <= hi), f"the robot left its limits: {q.min(axis=0)}, {q.max(axis=0)}"
    drift = np.abs(q[:, :2] - np.array(before.position[:2])).max()
    # the fault hold has no feedback on the untrusted measurement: the platform coasts, never runs away
    assert drift < 0.5, f"the platform moved {drift:.3f} m during the spoof"
    faulted = next(i for i in range(n, len(probe.status)) if probe.status[i][1].message == "fault")
    resumed = probe.values(faulted, state="moving", where=goal_is(goal), timeout=3.0)
    assert resumed, f"the goal did not resume after the spoof: {probe.last_values()}"
    again = next(t for t, m in probe.status[faulted:] if m.message == "moving")
    assert again > stopped, "`moving` again while the spoof went on"
    print(
        f"\nspoof ({what}): fault '{v['reason'][:70]}...'; platform drift {1e3 * drift:.1f} mm; "
        f"resumed {again - stopped:.2f} s after it ended"
    )


# --- a stalled controller: the plant pauses instead of holding an old command ----------------------
@pytest.mark.parametrize(
    "last_tick, now, command, expected",
    [
        (0.00, 0.01, 0.005, 0.01),  # the normal tick: the elapsed time
        (0.00, 0.10, 0.095, 0.02),  # this process stalled: at most max_step_s per tick
        (0.03, 0.04, 0.000, 0.00),  # no command for 40 ms: paused (held 20 ms past its arrival)
        (0.01, 0.02, 0.000, 0.01),  # ... up to 20 ms past it
        (0.015, 0.025, 0.000, 0.005),  # ... and not one millisecond more
    ],
)
def test_a_command_is_held_for_at_most_max_step_s(last_tick, now, command, expected):
    from mobmanip_planner.ros.plant_node import held_interval

    assert held_interval(last_tick, now, command, 0.02) == pytest.approx(expected, abs=1e-12)


def test_a_stalled_planner_pauses_the_plant(live):
    """SIGSTOP the planner for 0.4 s while the robot moves: the plant holds its last command for
    ``max_step_s`` (0.02 s) of simulated time and then pauses (its published state stops changing),
    instead of integrating an old command for up to ``command_timeout_s`` (0.5 s), a hold under
    which the feedback loop runs away; after SIGCONT the goal goes on."""
    probe, stack = live
    goal = (0.6, 1.2, 0.6)
    n = probe.publish_goal(goal)
    assert probe.wait_status("moving", 2.0, after=n, where=goal_is(goal)), probe.last_values()
    time.sleep(0.3)
    planner = stack.nodes["planner"].proc
    os.kill(planner.pid, signal.SIGSTOP)
    stopped = time.monotonic()
    try:
        time.sleep(0.4)
    finally:
        os.kill(planner.pid, signal.SIGCONT)
    before = np.array([m.position for m in probe.plant_states(stopped - 0.3, stopped)])
    assert np.ptp(before, axis=0).max() > 1e-4, "the robot was not moving before the stop"
    paused = [np.array(m.position) for m in probe.plant_states(stopped + 0.1, stopped + 0.4)]
    assert len(paused) > 10, f"only {len(paused)} joint_states while the planner was stopped"
    change = max(float(np.abs(q - paused[0]).max()) for q in paused)
    assert change == 0.0, f"the plant went on integrating an old command: moved {change:.3g} while paused"
    reached = probe.wait_status("reached", 20.0, after=n, where=goal_is(goal))
    assert reached, {k: probe.last_values().get(k) for k in ("state", "reason", "error_norm", "replans")}


# --- 20 SIGINT shutdowns of every node ----------------------------------------------------------------
def wait_mapped(node, library: str, timeout: float) -> bool:
    """Wait until the node's process has loaded ``library`` (read from /proc/PID/maps)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end and node.proc.poll() is None:
        try:
            with open(f"/proc/{node.proc.pid}/maps") as maps:
                if library in maps.read():
                    return True
        except OSError:
            return False
        time.sleep(0.01)
    return False


@pytest.mark.slow
def test_twenty_sigint_shutdowns_of_every_node_end_within_two_seconds(tmp_path):
    """Rounds of planner, plant, scenario and recorder started together; each gets SIGINT (to its
    process group, as Ctrl-C in a terminal does) at a different moment: while its modules load
    (once rclpy's C library is in the process), 0.3 s later, as it comes up, 1 s after: exit
    status 0, no traceback, within 2 s, every time. (A signal before the interpreter has started
    the node's code at all ends it as the operating system's default does.)"""
    domain = (DOMAIN_ID + 50) % 100 + 1
    modules = {"planner_node": [], "plant_node": [], "scenario_node": [], "record_node": ["--output"]}
    times = {m: [] for m in modules}
    failures = []
    for i in range(SHUTDOWN_ROUNDS):
        nodes = {}
        for module, args in modules.items():
            extra = [str(tmp_path / f"r{i}.mcap")] if args else []
            nodes[module] = NodeProcess(module, domain, args=args + extra)
        phase = i % 4
        for node in nodes.values():
            if phase < 2:  # mid-start-up: the node's code runs (rclpy's C library is loaded)
                wait_mapped(node, "librcl", 60.0)
            else:  # running
                node.wait_line(" up" if node.module in ("planner_node", "plant_node") else "INFO", 60.0)
        time.sleep((0.0, 0.3, 0.0, 1.0)[phase])
        for module, node in nodes.items():
            start = time.monotonic()
            try:
                os.killpg(node.proc.pid, signal.SIGINT)
            except ProcessLookupError:
                failures.append(f"round {i} {module}: died before the signal\n{node.output[-2000:]}")
                continue
            try:
                node.proc.wait(timeout=10.0)
            except Exception:  # noqa: BLE001
                node.kill()
            took = time.monotonic() - start
            node._reader.join(2.0)
            times[module].append(took)
            out = node.output
            if node.proc.returncode != 0 or took >= 2.0 or "Traceback" in out:
                failures.append(
                    f"round {i} {module}: status {node.proc.returncode}, {took:.2f} s\n{out[-4000:]}"
                )
            node.kill()
    summary = ", ".join(f"{m} max {max(t):.3f} s" for m, t in times.items())
    print(f"\n{SHUTDOWN_ROUNDS} SIGINT shutdowns per node: {summary}")
    assert not failures, "\n".join(failures[:5])
    assert all(len(t) == SHUTDOWN_ROUNDS for t in times.values())
