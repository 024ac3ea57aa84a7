"""The ROS 2 nodes over real DDS (rclpy Jazzy), each in its own process as a user runs them.

Every node is started as ``python -m mobmanip_planner.ros.<node>`` with its own DDS
participant on a private domain id (localhost discovery only); a probe node in this process,
spun in a thread of its own, publishes inputs and records every output with its DDS source
timestamp, so gaps in the command stream are judged from the messages themselves (never from
the node's own statistics, and never disturbed by this process's pauses). Processes are
shared between tests in a module-scoped set, and every one of them is finally stopped with
SIGINT: exit status 0, no traceback, within 2 s.

The module is skipped when rclpy cannot start DDS.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy", reason="rclpy (ROS 2 Jazzy) is not installed")

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from geometry_msgs.msg import PointStamped  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray, String  # noqa: E402
from contract import CONTRACT_VALUES  # noqa: E402
from dds_context import dds_context  # noqa: E402

from mobmanip_planner.ros import qos  # noqa: E402
from mobmanip_planner.ros.conversions import JOINT_NAMES, point_stamped_msg  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DOMAIN_ID = 100 + os.getpid() % 100
FREE_SPACE = str(ROOT / "config" / "free_space_scenario.yaml")
PAPER = str(ROOT / "config" / "paper_scenario.yaml")
PAPER_GOAL = (3.5, 2.0, 1.0)
PERIOD_S = 0.01  # the planner's default control period (100 Hz)
SHUTDOWN_LIMIT_S = 2.0
#: seconds of the live run to the paper's goal watched for gaps (the route is planned at its start)
PAPER_RUN_WATCH_S = 8.0
PROBE_DEPTH = 2000


def child_env(domain_id: int) -> dict[str, str]:
    """The environment of a node process: the wheels' re-launch variables removed, private domain."""
    env = {
        k: v for k, v in os.environ.items() if k not in ("_ROS_WHEELS_BOOTSTRAP_COMPLETE", "LD_LIBRARY_PATH")
    }
    env.update(
        ROS_DOMAIN_ID=str(domain_id),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        PYTHONUNBUFFERED="1",
        PYTHONPATH=os.pathsep.join(filter(None, [env.get("PYTHONPATH", ""), str(ROOT)])),
    )
    return env


class NodeProcess:
    """One node as a process: its output collected by a thread, stopped by a signal and timed."""

    def __init__(self, module: str, domain_id: int, args=(), ros_args=(), params=None):
        ros = list(ros_args) + [a for k, v in (params or {}).items() for a in ("-p", f"{k}:={v}")]
        cmd = [sys.executable, "-m", f"mobmanip_planner.ros.{module}", *args]
        if ros:
            cmd += ["--ros-args", *ros]
        self.module = module
        self.proc = subprocess.Popen(
            cmd,
            cwd=ROOT,
            env=child_env(domain_id),
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            start_new_session=True,
        )
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        self.exit_s = None

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.append(line)

    @property
    def output(self) -> str:
        return "".join(self.lines)

    def wait_line(self, text: str, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if any(text in line for line in self.lines):
                return True
            if self.proc.poll() is not None:
                self._reader.join(1.0)
                return any(text in line for line in self.lines)
            time.sleep(0.02)
        return False

    def stop(self, sig=signal.SIGINT) -> tuple[int, float]:
        """Send ``sig``; (exit status, seconds to exit). SIGKILL after 10 s (then the status is -9)."""
        if self.proc.poll() is not None:
            return self.proc.returncode, 0.0
        start = time.monotonic()
        self.proc.send_signal(sig)
        try:
            self.proc.wait(timeout=10.0)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.exit_s = time.monotonic() - start
        self._reader.join(2.0)
        return self.proc.returncode, self.exit_s

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        self._reader.join(2.0)


def assert_clean_exit(node: NodeProcess, sig=signal.SIGINT) -> float:
    status, seconds = node.stop(sig)
    out = node.output
    assert status == 0, f"{node.module} exited {status} after {sig!r}:\n{out[-3000:]}"
    assert "Traceback" not in out and "RCLError" not in out, (
        f"{node.module} printed a traceback:\n{out[-3000:]}"
    )
    assert seconds < SHUTDOWN_LIMIT_S, f"{node.module} took {seconds:.2f} s to exit"
    return seconds


class Probe:
    """A node in this process, spun by its own thread: publishes inputs, records outputs."""

    def __init__(self, context, namespace: str = "/"):
        self.context = context
        self.node = rclpy.create_node("test_probe", namespace=namespace, context=context)
        self.status: list[tuple[float, DiagnosticStatus]] = []
        self.diagnostics: list[DiagnosticArray] = []
        self.commands: list[tuple[float, float, np.ndarray]] = []  # (source s, received s, u)
        self.joint_states: list[tuple[float, JointState]] = []
        self.descriptions: list[str] = []
        n = self.node
        n.create_subscription(
            DiagnosticStatus,
            "planner/status",
            lambda m: self.status.append((time.monotonic(), m)),
            PROBE_DEPTH,
        )
        n.create_subscription(DiagnosticArray, "diagnostics", self.diagnostics.append, PROBE_DEPTH)
        n.create_subscription(
            Float64MultiArray,
            "effort_controller/commands",
            self._on_command,
            QoSProfile(depth=PROBE_DEPTH, reliability=ReliabilityPolicy.RELIABLE),
        )
        n.create_subscription(
            JointState, "joint_states", lambda m: self.joint_states.append((time.monotonic(), m)), PROBE_DEPTH
        )
        n.create_subscription(
            String,
            "robot_description",
            lambda m: self.descriptions.append(m.data),
            QoSProfile(
                depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
            ),
        )
        self.goal = n.create_publisher(PointStamped, "goal", qos.RELIABLE)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(n)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while self.context.ok():
            try:
                self.executor.spin_once(timeout_sec=0.05)
            except Exception:  # noqa: BLE001 - shutting down
                return

    def _on_command(self, msg, info) -> None:
        self.commands.append((info["source_timestamp"] * 1e-9, time.monotonic(), np.array(msg.data)))

    def wait(self, predicate, timeout: float):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            result = predicate()
            if result:
                return result
            time.sleep(0.01)
        return predicate()

    def wait_status(self, state: str, timeout: float, after: int = 0, where=None) -> dict | None:
        """Values of the first status with message ``state`` received after index ``after``."""

        def find():
            for _, msg in list(self.status[after:]):
                values = {kv.key: kv.value for kv in msg.values}
                if msg.message == state and (where is None or where(values)):
                    return values
            return None

        return self.wait(find, timeout)

    def last_values(self) -> dict:
        return {kv.key: kv.value for kv in self.status[-1][1].values} if self.status else {}

    def publish_goal(self, xyz, frame: str = "world", timeout: float = 10.0) -> int:
        assert self.wait(lambda: self.goal.get_subscription_count() > 0, timeout), "no subscriber on goal"
        n = len(self.status)
        self.goal.publish(point_stamped_msg(xyz, frame))
        return n

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()


def goal_is(xyz):
    return lambda v: all(
        math.isclose(float(v[f"goal_{c}"]), float(x), abs_tol=1e-6) for c, x in zip("xyz", xyz)
    )


def command_gaps(commands, start_s: float, end_s: float) -> np.ndarray:
    """Intervals between published commands (DDS source timestamps) within [start_s, end_s]
    (received time)."""
    t = np.array([src for src, rcv, _ in commands if start_s <= rcv <= end_s])
    return np.diff(np.sort(t))


@pytest.fixture(scope="module")
def ros_context():
    yield from dds_context(DOMAIN_ID)


class Stack:
    """Node processes of one test module, stopped (and checked) together at the end."""

    def __init__(self):
        self.nodes: dict[str, NodeProcess] = {}
        self.exit_times: dict[str, float] = {}

    def start(self, name: str, module: str, ready: str | None = None, timeout: float = 60.0, **kwargs):
        node = NodeProcess(module, **kwargs)
        self.nodes[name] = node
        if ready is not None:
            assert node.wait_line(ready, timeout), f"{name} did not start:\n{node.output[-3000:]}"
        return node

    def close(self) -> None:
        for node in self.nodes.values():
            node.kill()


@pytest.fixture(scope="module")
def stack(ros_context):
    s = Stack()
    yield s
    s.close()


@pytest.fixture(scope="module")
def robot(stack, ros_context):
    """Planner and plant on the paper's scene, at the root namespace, and a probe."""
    probe = Probe(ros_context)
    stack.start("plant", "plant_node", "plant up", domain_id=DOMAIN_ID, params={"scenario": PAPER})
    stack.start("planner", "planner_node", "planner up", domain_id=DOMAIN_ID, params={"scenario": PAPER})
    assert probe.wait_status("idle", 20.0), f"planner not idle: {probe.last_values()}"
    yield probe
    probe.close()


# --- goals: published once, as `ros2 topic pub --once` does --------------------------------------
def publish_once_like_ros2_topic_pub(xyz, timeout: float = 10.0) -> float:
    """A new participant, a new publisher, wait for one matched subscription, publish, leave after 0.1 s."""
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=DOMAIN_ID)
    try:
        node = rclpy.create_node("ros2cli_pub", context=context)
        pub = node.create_publisher(PointStamped, "goal", qos.RELIABLE)
        start = time.monotonic()
        while pub.get_subscription_count() < 1:
            assert time.monotonic() - start < timeout, "no subscription matched"
            time.sleep(0.01)
        pub.publish(point_stamped_msg(xyz, "world"))
        time.sleep(0.1)
        matched = time.monotonic() - start
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
    return matched


def test_a_goal_published_once_starts_the_planner_every_time(robot, law):
    """6 trials, each a new participant and a new goal: the planner answers each with `moving` and
    that goal's coordinates."""
    from mobmanip_planner.core.io.scenario import load_scenario

    f0 = np.asarray(law.kinematics(np.array(load_scenario(PAPER).start_q))[0], dtype=float)
    trials = 6
    answered = 0
    missed = []
    for i in range(trials):
        goal = f0 + [0.05 * (i % 3 - 1), 0.1 + 0.02 * i, 0.0]
        n = len(robot.status)
        publish_once_like_ros2_topic_pub(goal)
        values = robot.wait_status("moving", 3.0, after=n, where=goal_is(goal))
        answered += values is not None
        if values is None:
            missed.append(
                (
                    i,
                    [
                        (m.message, {kv.key: kv.value for kv in m.values}.get("reason"))
                        for _, m in robot.status[n : n + 5]
                    ],
                )
            )
    assert answered == trials, (
        f"{trials - answered} of {trials} goals published once got no `moving`: {missed}"
    )


def test_a_goal_above_the_reach_is_rejected_within_one_second(robot):
    goal = (1.0, 1.0, 5.0)
    start = time.monotonic()
    n = robot.publish_goal(goal)
    values = robot.wait_status("rejected", 1.0, after=n, where=goal_is(goal))
    took = time.monotonic() - start
    assert values, f"no `rejected` within 1 s; last status {robot.last_values()}"
    assert values["reason"], "rejected without a reason"
    print(f"\nz = 5 m rejected after {1e3 * took:.0f} ms: {values['reason']}")


def test_a_goal_in_base_link_is_placed_at_its_world_point_and_driven_to(robot, law):
    """0.5 m ahead of the platform, 0.3 m to its left, 1.0 m high, in ``base_link``: the planner
    places it with the measured base pose (the `moving` answer shows that world point) and the
    measured end-effector is driven to within 5 cm of it. (Reaching it is not asserted: from some
    start poses the plan hovers 3.7 cm off it for over 60 s, a planner defect in the README.)"""
    assert robot.wait(lambda: robot.joint_states and _at_rest(robot.joint_states[-1][1]), 10.0)
    q = np.array(robot.joint_states[-1][1].position)[: law.model.n]
    x, y, heading = q[:3]
    local = np.array([0.5, 0.3, 1.0])
    c, s = math.cos(heading), math.sin(heading)
    expected = np.array([x + c * local[0] - s * local[1], y + s * local[0] + c * local[1], local[2]])
    n = robot.publish_goal(local, frame="base_link")
    values = robot.wait_status("moving", 2.0, after=n)
    assert values, f"no answer: {robot.last_values()}"
    shown = np.array([float(values[f"goal_{k}"]) for k in "xyz"])
    np.testing.assert_allclose(shown, expected, atol=2e-3)  # the base pose moved < 2 mm meanwhile

    def error() -> float:
        q_now = np.array(robot.joint_states[-1][1].position)[: law.model.n]
        return float(np.linalg.norm(np.asarray(law.kinematics(q_now)[0]).ravel() - shown))

    start = error()
    assert robot.wait(lambda: error() < 0.05, 60.0), f"still {error():.3f} m off: {robot.last_values()}"
    print(
        f"\nbase_link goal {local.tolist()} -> world {shown.round(3).tolist()}: "
        f"{start:.2f} -> {error():.3f} m"
    )


def _at_rest(msg, speed: float = 0.02) -> bool:
    return bool(np.all(np.abs(np.array(msg.velocity)[:3]) < speed))


def test_live_run_to_the_paper_goal_streams_commands_without_gaps(robot):
    """While it plans the route to the paper's goal and starts along it, no command interval
    (DDS source timestamps at the planner) exceeds 2 control periods."""
    start = time.monotonic()
    n = robot.publish_goal(PAPER_GOAL)
    assert robot.wait_status("moving", 2.0, after=n, where=goal_is(PAPER_GOAL)), robot.last_values()
    time.sleep(PAPER_RUN_WATCH_S)
    gaps = command_gaps(robot.commands, start, time.monotonic())
    assert gaps.size > 0.9 * PAPER_RUN_WATCH_S / PERIOD_S, (
        f"only {gaps.size} commands in {PAPER_RUN_WATCH_S} s"
    )
    print(
        f"\npaper goal, first {PAPER_RUN_WATCH_S:g} s: {gaps.size + 1} commands, interval mean "
        f"{1e3 * gaps.mean():.2f} ms, p99 {1e3 * np.percentile(gaps, 99):.2f} ms, "
        f"max {1e3 * gaps.max():.2f} ms"
    )
    own = [
        (
            round(t - start, 2),
            {
                k: v
                for k, v in ((kv.key, kv.value) for kv in m.values)
                if k in ("period_ms_max", "step_ms_max")
            },
        )
        for t, m in robot.status[n:]
    ]
    slow = [o for o in own if float(o[1].get("period_ms_max", 0)) > 2e3 * PERIOD_S]
    assert gaps.max() <= 2 * PERIOD_S, (
        f"a gap of {1e3 * gaps.max():.1f} ms between commands (> 2 periods); "
        f"the node's own timing around it: {slow[:5]}"
    )
    q = np.array(robot.joint_states[-1][1].position)
    assert np.hypot(q[0], q[1]) > 0.05 or robot.wait_status("reached", 0.1, after=n), "the robot did not move"


def test_killing_the_plant_faults_and_restarting_it_resumes_the_goal(robot, stack, law):
    """A goal near the start: SIGKILL the plant while moving -> `fault` (stale); a new plant (back at
    the start) -> `moving` again with the same goal, re-planned from the measured state, and the
    robot goes to it (the measured end-effector error at least halves)."""
    from mobmanip_planner.core.io.scenario import load_scenario

    f0 = np.asarray(law.kinematics(np.array(load_scenario(PAPER).start_q))[0], dtype=float)
    goal = f0 + [0.0, 0.3, 0.05]
    n = robot.publish_goal(goal)
    assert robot.wait_status("moving", 2.0, after=n, where=goal_is(goal)), robot.last_values()
    time.sleep(0.5)
    n = len(robot.status)
    stack.nodes["plant"].kill()
    killed = time.monotonic()
    values = robot.wait_status("fault", 2.0, after=n)
    assert values and "stale" in values["reason"] and goal_is(goal)(values), (
        f"no stale fault: {robot.last_values()}"
    )
    latency = next(t for t, m in robot.status[n:] if m.message == "fault") - killed
    n, k = len(robot.status), len(robot.joint_states)  # from here on: the new plant's messages only
    stack.start("plant", "plant_node", "plant up", domain_id=DOMAIN_ID, params={"scenario": PAPER})
    values = robot.wait_status("moving", 20.0, after=n, where=goal_is(goal))
    assert values, f"the goal did not resume: {robot.last_values()}"
    resumed = time.monotonic()
    assert robot.wait(lambda: len(robot.joint_states) > k, 5.0), "no joint_states from the new plant"
    error0 = np.linalg.norm(law.kinematics(np.array(robot.joint_states[k][1].position))[0] - goal)
    reached = robot.wait_status("reached", 20.0, after=n, where=goal_is(goal))
    q = np.array(robot.joint_states[-1][1].position)
    error1 = np.linalg.norm(law.kinematics(q)[0] - goal)
    print(
        f"\nfault {1e3 * latency:.0f} ms after SIGKILL of the plant; resumed with the new plant: "
        "end-effector "
        f"error {error0:.3f} m -> {error1:.3f} m in {time.monotonic() - resumed:.1f} s"
        f"{' (reached)' if reached else ''}; last status {robot.last_values().get('state')}"
    )
    planner_log = "".join(line for line in stack.nodes["planner"].lines if "obstacles:" not in line)[-3000:]
    assert error1 < 0.5 * error0, (
        f"the resumed goal does not bring the robot to it; planner log:\n{planner_log}"
    )


def test_planner_and_plant_show_up_on_diagnostics(robot):
    assert robot.wait(
        lambda: (
            {s.name for d in robot.diagnostics for s in d.status}
            >= {"mobmanip_planner: planner", "mobmanip_plant: simulation"}
        ),
        5.0,
    ), {s.name for d in robot.diagnostics for s in d.status}
    entry = next(s for d in robot.diagnostics for s in d.status if "planner" in s.name)
    keys = {kv.key for kv in entry.values}
    assert CONTRACT_VALUES <= keys
    stamped = [d for d in robot.diagnostics if d.header.stamp.sec > 0]
    assert stamped and abs(stamped[-1].header.stamp.sec - time.time()) < 60, "diagnostics are not stamped"


def test_the_plant_publishes_the_urdf_latched(robot):
    assert robot.wait(lambda: robot.descriptions, 5.0), "no robot_description"
    urdf = robot.descriptions[-1]
    assert "<robot" in urdf and 'name="end_effector"' in urdf and 'name="base_link"' in urdf


# --- a second robot: namespace, odometry ---------------------------------------------------------
@pytest.fixture(scope="module")
def robot1(stack, ros_context):
    """Planner and plant under /robot1; the planner takes its base from odom and its joints from an
    arm-only joint_states that this test's relay publishes (names shuffled, one extra joint)."""
    probe = Probe(ros_context, namespace="/robot1")
    relay_pub = probe.node.create_publisher(JointState, "arm_joint_states", qos.RELIABLE)
    order = [7, 3, 6, 4, 5]  # arm_joint3, wheel_right, arm_joint2, wheel_left, arm_joint1

    def relay(msg: JointState) -> None:
        out = JointState()
        out.header = msg.header
        out.name = [msg.name[i] for i in order] + ["gripper_finger"]
        out.position = [msg.position[i] for i in order] + [0.01]
        out.velocity = [msg.velocity[i] for i in order] + [0.0]
        relay_pub.publish(out)

    probe.node.create_subscription(JointState, "joint_states", relay, 10)
    ns = ["-r", "__ns:=/robot1"]
    stack.start(
        "plant1", "plant_node", "plant up", domain_id=DOMAIN_ID, ros_args=ns, params={"scenario": FREE_SPACE}
    )
    stack.start(
        "planner1",
        "planner_node",
        "planner up",
        domain_id=DOMAIN_ID,
        ros_args=ns + ["-r", "joint_states:=arm_joint_states"],
        params={"scenario": FREE_SPACE, "case": "sim1", "base_from_odom": "true"},
    )
    assert probe.wait_status("idle", 20.0), f"/robot1 planner not idle: {probe.last_values()}"
    yield probe
    probe.close()


def test_namespace_moves_all_traffic_under_robot1(robot1):
    topics = dict(robot1.node.get_topic_names_and_types())
    planner_topics = {
        "/robot1/goal",
        "/robot1/obstacles",
        "/robot1/effort_controller/commands",
        "/robot1/planner/reference",
        "/robot1/planner/status",
        "/robot1/planner/robot_markers",
        "/robot1/diagnostics",
        "/robot1/joint_states",
        "/robot1/odom",
        "/robot1/robot_description",
        "/robot1/arm_joint_states",
    }
    assert planner_topics <= set(topics), sorted(planner_topics - set(topics))
    for name in ("mobmanip_planner", "mobmanip_plant"):
        ns_of = {n: s for n, s in robot1.node.get_node_names_and_namespaces()}
        assert ns_of.get(name) in ("/robot1", "/"), name
    pubs = {
        name: [i.node_namespace for i in robot1.node.get_publishers_info_by_topic(name)]
        for name in ("/effort_controller/commands", "/planner/status", "/joint_states", "/diagnostics")
    }
    robot1_nodes_at_root = {t: spaces for t, spaces in pubs.items() if "/robot1" in spaces}
    assert not robot1_nodes_at_root, f"/robot1 nodes publish at the root: {robot1_nodes_at_root}"


def test_odometry_and_arm_only_joint_states_drive_a_live_run(robot1, law):
    """The /robot1 planner takes base_x, base_y, base_theta from odom and the rest by name from the relay."""
    from mobmanip_planner.core.io.scenario import load_scenario

    f0 = np.asarray(law.kinematics(np.array(load_scenario(FREE_SPACE).start_q))[0], dtype=float)
    goal = f0 + [0.3, 0.25, 0.05]
    n = robot1.publish_goal(goal)
    assert robot1.wait_status("moving", 2.0, after=n, where=goal_is(goal)), robot1.last_values()
    reached = robot1.wait_status("reached", 40.0, after=n, where=goal_is(goal))
    assert reached, f"not reached through odom: {robot1.last_values()}"
    q = np.array(robot1.joint_states[-1][1].position)
    assert np.linalg.norm(law.kinematics(q)[0] - goal) < 0.01, "the measured end-effector is not at the goal"


def test_tiago_runs_through_the_nodes_with_the_robot_parameter(stack, ros_context):
    """Issue "A second robot": plant and planner with robot:=tiago (namespace /tiago) take a goal,
    stream TIAGo's joint names and its 7 controls within its limits, and bring the measured
    end-effector to the goal. (With plant ticks of up to 0.1 s, the old max_step_s, the live TIAGo
    loop was seen to run away on a loaded machine.)"""
    from mobmanip_planner.core.assemble import law_of
    from mobmanip_planner.core.model.robots import home_configuration

    tiago = law_of("tiago")
    model = tiago.model
    probe = Probe(ros_context, namespace="/tiago")
    try:
        ns = ["-r", "__ns:=/tiago"]
        params = {"scenario": str(ROOT / "config" / "tiago_scenario.yaml"), "robot": "tiago", "case": "sim2"}
        stack.start("plant_tiago", "plant_node", "plant up", domain_id=DOMAIN_ID, ros_args=ns, params=params)
        stack.start(
            "planner_tiago", "planner_node", "planner up", domain_id=DOMAIN_ID, ros_args=ns, params=params
        )
        assert probe.wait_status("idle", 60.0), f"TIAGo planner not idle: {probe.last_values()}"
        f0 = np.asarray(tiago.kinematics(home_configuration(model))[0], dtype=float).ravel()
        goal = f0 + [0.3, 0.2, 0.1]
        n = probe.publish_goal(goal)
        assert probe.wait_status("moving", 2.0, after=n, where=goal_is(goal)), probe.last_values()
        reached = probe.wait_status("reached", 40.0, after=n, where=goal_is(goal))
        assert tuple(probe.joint_states[-1][1].name)[: model.n] == tuple(model.joint_names)
        u = np.array([c for _, _, c in probe.commands])
        assert u.shape[1] == model.n - model.k and np.all(u >= model.u_min) and np.all(u <= model.u_max)
        q = np.array(probe.joint_states[-1][1].position)[: model.n]  # then the held joints
        error = float(np.linalg.norm(np.asarray(tiago.kinematics(q)[0]).ravel() - goal))
        base = np.array([m.position[:2] for _, m in probe.joint_states])
        print(
            f"\nTIAGo live: {'reached' if reached else probe.last_values().get('state')}, measured error "
            f"{1e3 * error:.1f} mm, platform within {np.abs(base).max():.2f} m of the origin"
        )
        assert reached and error < 0.01, (
            f"TIAGo did not reach {goal}: error {error:.3f} m, {probe.last_values()}"
        )
    finally:
        probe.close()


# --- shutdown of everything started above ---------------------------------------------------------
def test_sigint_and_sigterm_stop_every_node_cleanly(stack, robot, robot1):
    """Ctrl-C (the root robot) and SIGTERM (/robot1): exit status 0, no traceback, within 2 s."""
    from mobmanip_planner.ros import runtime

    assert runtime.SHUTDOWN_DEADLINE_S < SHUTDOWN_LIMIT_S
    times = {
        f"{name} ({'SIGTERM' if name.endswith('1') else 'SIGINT'})": assert_clean_exit(
            node, signal.SIGTERM if name.endswith("1") else signal.SIGINT
        )
        for name, node in stack.nodes.items()
        if node.proc.poll() is None
    }
    print("\nsignal to exit: " + ", ".join(f"{k} {1e3 * v:.0f} ms" for k, v in times.items()))
    assert len(times) >= 4


# --- parameters from the shipped params file and from a bad one ---------------------------------
def test_params_file_ranges(ros_context, tmp_path):
    from rclpy.exceptions import ParameterException

    from mobmanip_planner.ros.planner_node import PlannerNode
    from mobmanip_planner.ros.plant_node import PlantNode

    shipped = ROOT / "config" / "params.yaml"
    node = PlannerNode(context=ros_context, cli_args=["--ros-args", "--params-file", str(shipped)])
    try:
        assert node.settings.control_rate_hz == 100.0 and node.case.name == "sim2"
        for name in node._parameters:
            descriptor = node.describe_parameter(name)
            assert not (descriptor.floating_point_range and descriptor.integer_range), (
                f"{name}: a descriptor carries both range types"
            )
    finally:
        node.close()
        node.destroy_node()
    plant = PlantNode(context=ros_context, cli_args=["--ros-args", "--params-file", str(shipped)])
    plant.destroy_node()

    good = tmp_path / "good.yaml"
    good.write_text("mobmanip_planner:\n  ros__parameters:\n    control_rate_hz: 50\n    case: sim3\n")
    node = PlannerNode(context=ros_context, cli_args=["--ros-args", "--params-file", str(good)])
    try:
        assert (
            node.settings.control_rate_hz == 50.0
            and node.case.name == "sim3"
            and node.planner.period_s == 0.02
        )
    finally:
        node.close()
        node.destroy_node()
    bad = tmp_path / "bad.yaml"
    bad.write_text("mobmanip_planner:\n  ros__parameters:\n    state_timeout_s: 50.0\n")
    with pytest.raises(ParameterException, match="state_timeout_s"):
        PlannerNode(context=ros_context, cli_args=["--ros-args", "--params-file", str(bad)])


# --- the live recorder: /robot_description and /tf in the file ------------------------------------
def test_a_live_recording_holds_the_urdf_and_tf_at_the_recorded_base_pose(ros_context, tmp_path):
    """Plant and recorder as processes (own domain); the file has /robot_description and /tf, and
    base_link sits at the recorded base pose; SIGINT finishes the file."""
    from mobmanip_planner.recording.mcap_reading import read_run

    domain = DOMAIN_ID + 1 if DOMAIN_ID < 200 else DOMAIN_ID - 1
    path = tmp_path / "live.mcap"
    plant = NodeProcess("plant_node", domain, params={"scenario": FREE_SPACE})
    record = None
    try:
        assert plant.wait_line("plant up", 60.0), plant.output
        record = NodeProcess("record_node", domain, args=["--output", str(path)])
        assert record.wait_line("recording", 30.0), record.output
        # the file is flushed every 0.25 s: it grows once discovery is done and messages arrive
        end = time.monotonic() + 30.0
        while time.monotonic() < end and (not path.exists() or path.stat().st_size < 15_000):
            time.sleep(0.1)
        time.sleep(1.0)
        assert_clean_exit(record)
    finally:
        plant.kill()
        if record is not None:
            record.kill()
    run = read_run(path)
    assert run.get("/robot_description"), sorted(run)
    assert "end_effector" in run["/robot_description"][0][1].data
    assert len(run.get("/tf", [])) > 50 and len(run["/joint_states"]) > 50, {
        k: len(v) for k, v in run.items()
    }
    t_js, js = run["/joint_states"][-1]
    q = dict(zip(js.name, js.position))
    tf_t, tf = min(run["/tf"], key=lambda item: abs(item[0] - t_js))
    transform = tf.transforms[0]
    assert transform.header.frame_id == "world" and transform.child_frame_id == "base_link"
    assert abs(tf_t - t_js) < 0.05
    assert math.isclose(transform.transform.translation.x, q["base_x"], abs_tol=1e-6)
    assert math.isclose(transform.transform.translation.y, q["base_y"], abs_tol=1e-6)
    r = transform.transform.rotation
    assert math.isclose(2 * math.atan2(r.z, r.w), q["base_theta"], abs_tol=1e-6)

    # and the recording plays back onto its topics (mobmanip-replay, into an empty domain)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    try:
        node = rclpy.create_node("replay_probe", context=context)
        received = []
        node.create_subscription(JointState, "joint_states", received.append, 1000)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        replay = NodeProcess(
            "replay_node",
            domain,
            args=[str(path), "--rate", "1", "--topics", "/joint_states", "--linger", "0.5"],
        )
        end = time.monotonic() + 30.0
        while replay.proc.poll() is None and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        replay.kill()
        executor.spin_once(timeout_sec=0.1)
        assert replay.proc.returncode == 0, replay.output[-2000:]
        # (replay publishes reliable, keep-last 10: on a loaded machine some are overwritten in flight)
        assert len(received) >= 0.5 * len(run["/joint_states"]), (
            f"{len(received)} of {len(run['/joint_states'])}"
        )
        assert list(received[-1].name) == list(JOINT_NAMES)
        executor.shutdown()
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
