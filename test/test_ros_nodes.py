"""The ROS 2 nodes over real DDS (rclpy Jazzy): planner, plant, scenario, record, replay.

Nodes run in this process on one executor (one rclpy context on a private domain id,
localhost discovery only); one test starts ``python -m mobmanip_planner.ros.planner_node``
as a subprocess to prove the entry point. The module is skipped when rclpy cannot start DDS.
"""
from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy", reason="rclpy (ROS 2 Jazzy) is not installed")

from diagnostic_msgs.msg import DiagnosticStatus  # noqa: E402
from geometry_msgs.msg import PointStamped  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402
from visualization_msgs.msg import Marker, MarkerArray  # noqa: E402

from mobmanip_planner.recording.mcap_io import MarkerSpec, read_run  # noqa: E402
from mobmanip_planner.ros import qos  # noqa: E402
from mobmanip_planner.ros.conversions import (JOINT_NAMES, joint_state_msg, marker_array_msg,  # noqa: E402
                                              point_stamped_msg)

ROOT = Path(__file__).resolve().parents[1]
DOMAIN_ID = 100 + os.getpid() % 100
FREE_SPACE = str(ROOT / "config" / "free_space_scenario.yaml")
STATUS_TOPIC = "/planner/status"


@pytest.fixture(scope="module")
def ros_context():
    saved = {k: os.environ.get(k) for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")}
    os.environ["ROS_DOMAIN_ID"] = str(DOMAIN_ID)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    context = rclpy.Context()
    try:
        rclpy.init(context=context, domain_id=DOMAIN_ID)
    except Exception as exc:  # noqa: BLE001 - any reason DDS cannot start here
        pytest.skip(f"rclpy cannot initialise DDS: {exc!r}")
    yield context
    rclpy.try_shutdown(context=context)
    for key, value in saved.items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value


class Harness:
    """An executor with a probe node that publishes inputs and records every output."""

    def __init__(self, context):
        self.context = context
        self.executor = SingleThreadedExecutor(context=context)
        self.probe = rclpy.create_node("test_probe", context=context)
        self.executor.add_node(self.probe)
        self.nodes = []
        self.status: list[tuple[float, DiagnosticStatus]] = []
        self.commands: list[tuple[float, np.ndarray]] = []
        self.references: list[JointState] = []
        self.joint_states: list[JointState] = []
        p = self.probe
        p.create_subscription(DiagnosticStatus, STATUS_TOPIC, lambda m: self.status.append((time.monotonic(), m)), 100)
        p.create_subscription(Float64MultiArray, "/effort_controller/commands",
                              lambda m: self.commands.append((time.monotonic(), np.array(m.data))), 100)
        p.create_subscription(JointState, "/planner/reference", self.references.append, 100)
        p.create_subscription(JointState, "/joint_states", self.joint_states.append, 100)
        self.goal = p.create_publisher(PointStamped, "/goal", qos.RELIABLE)
        self.goal_best_effort = p.create_publisher(PointStamped, "/goal", qos.PERMISSIVE)
        # what a default `ros2 topic pub /obstacles ...` offers: reliable, volatile
        self.obstacles = p.create_publisher(MarkerArray, "/obstacles", qos.RELIABLE)

    def add(self, node):
        self.executor.add_node(node)
        self.nodes.append(node)
        return node

    def remove(self, node) -> None:
        self.executor.remove_node(node)
        self.nodes.remove(node)
        node.destroy_node()

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def spin_until(self, predicate, timeout: float):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            result = predicate()
            if result:
                return result
            self.executor.spin_once(timeout_sec=0.01)
        return predicate()

    def wait_status(self, state: str, timeout: float, after: int = 0, where=None) -> dict | None:
        """Values of the first status with message ``state`` received after index ``after``."""
        def find():
            for _, msg in self.status[after:]:
                values = {kv.key: kv.value for kv in msg.values}
                if msg.message == state and (where is None or where(values)):
                    return values
            return None
        return self.spin_until(find, timeout)

    def wait_subscribers(self, publisher, timeout: float = 5.0) -> None:
        assert self.spin_until(lambda: publisher.get_subscription_count() > 0, timeout), "no subscriber matched"

    def close(self) -> None:
        for node in list(self.nodes):
            self.remove(node)
        self.executor.remove_node(self.probe)
        self.probe.destroy_node()
        self.executor.shutdown()


@pytest.fixture
def bus(ros_context):
    harness = Harness(ros_context)
    yield harness
    harness.close()


def planner_node(bus, **params):
    from mobmanip_planner.ros.planner_node import PlannerNode

    return bus.add(PlannerNode(context=bus.context,
                               parameter_overrides=[Parameter(k, value=v) for k, v in params.items()]))


def plant_node(bus, **params):
    from mobmanip_planner.ros.plant_node import PlantNode

    return bus.add(PlantNode(context=bus.context,
                             parameter_overrides=[Parameter(k, value=v) for k, v in params.items()]))


def assert_commands_safe(bus, model, start: int = 0) -> None:
    u = np.array([c for _, c in bus.commands[start:]])
    assert u.size and u.shape[1] == 5
    assert np.all(np.isfinite(u)), "a published control is not finite"
    assert np.all(u >= model.u_min) and np.all(u <= model.u_max), "a published control exceeds its limit"
    for ref in bus.references:
        assert np.all(np.isfinite(ref.position)) and np.all(np.isfinite(ref.velocity)) and np.all(np.isfinite(ref.effort))


def end_effector_start(law, scenario_path=FREE_SPACE):
    from mobmanip_planner.core.io.scenario import load_scenario

    return np.asarray(law.kinematics(np.array(load_scenario(scenario_path).start_q))[0], dtype=float)


# --- (a) reaching a goal, pre-emption, safe commands ------------------------------------------
def test_planner_and_plant_reach_a_goal_after_preemption(bus, law):
    planner = planner_node(bus, scenario=FREE_SPACE, case="sim1")
    plant_node(bus, scenario=FREE_SPACE, case="sim1")
    assert bus.wait_status("idle", 5.0), "planner did not see the plant's /joint_states"
    bus.wait_subscribers(bus.goal)
    f0 = end_effector_start(law)
    first, second = f0 + [0.0, 0.4, 0.1], f0 + [0.3, 0.0, 0.0]
    bus.goal.publish(point_stamped_msg(first, "world"))
    assert bus.wait_status("moving", 2.0, where=lambda v: math.isclose(float(v["goal_y"]), first[1], abs_tol=1e-6))
    bus.spin_for(1.0)
    n_status = len(bus.status)
    t_goal = time.monotonic()
    bus.goal.publish(point_stamped_msg(second, "world"))            # pre-empts the first goal
    assert bus.wait_status("moving", 2.0, after=n_status,
                           where=lambda v: math.isclose(float(v["goal_x"]), second[0], abs_tol=1e-6))
    reached = bus.wait_status("reached", 20.0, after=n_status)
    wall_to_reach = time.monotonic() - t_goal
    assert reached, f"not reached; last status {bus.status[-1][1].message}: {bus.status[-1][1].values}"
    assert math.isclose(float(reached["goal_x"]), second[0], abs_tol=1e-6)
    q = np.array(bus.joint_states[-1].position)
    assert np.linalg.norm(law.kinematics(q)[0] - second) < 6e-3, "measured end-effector is not at the goal"
    assert_commands_safe(bus, planner.model)
    t = np.array([s for s, _ in bus.commands])
    period = np.diff(t)
    own = [{kv.key: float(kv.value) for kv in m.values if kv.key.startswith(("period", "step"))}
           for _, m in bus.status]
    own = [v for v in own if v]
    print(f"\nreached {wall_to_reach:.2f} s (wall) after the pre-empting goal; command interval at the probe: "
          f"mean {1e3 * period.mean():.2f} ms, std {1e3 * period.std():.2f} ms, max {1e3 * period.max():.2f} ms; "
          f"timer period in the node: {min(v['period_ms_min'] for v in own):.2f}.."
          f"{max(v['period_ms_max'] for v in own):.2f} ms, step <= {max(v['step_ms_max'] for v in own):.2f} ms")
    assert 0.005 < period.mean() < 0.02, "control loop far from its 100 Hz"


# --- (b) rejected goals -----------------------------------------------------------------------
def test_bad_goals_are_rejected_with_a_reason(bus, law):
    planner_node(bus, scenario=FREE_SPACE, case="sim2")
    plant_node(bus, scenario=FREE_SPACE, case="sim2")
    assert bus.wait_status("idle", 5.0)
    bus.wait_subscribers(bus.goal)
    bus.wait_subscribers(bus.goal_best_effort)

    n = len(bus.status)
    bus.goal_best_effort.publish(point_stamped_msg([math.nan, 1.0, 1.0], "world"))   # best effort matches too
    values = bus.wait_status("rejected", 2.0, after=n)
    assert values and "not finite" in values["reason"], values

    n = len(bus.status)
    bus.goal.publish(point_stamped_msg(end_effector_start(law) + [0.2, 0, 0], "map"))
    values = bus.wait_status("rejected", 2.0, after=n)
    assert values and "'map'" in values["reason"] and "'world'" in values["reason"], values

    # a sphere around a point, then that point as the goal: inside an obstacle
    inside = [2.0, 2.0, 1.0]
    sphere = MarkerSpec(ns="obstacles", id=0, type="sphere", position=inside, scale=(0.4, 0.4, 0.4), frame_id="world")
    bus.wait_subscribers(bus.obstacles)
    n = len(bus.status)
    bus.obstacles.publish(marker_array_msg([sphere]))
    assert bus.wait_status("rejected", 2.0, after=n, where=lambda v: v["obstacles"] == "1")
    bus.goal.publish(point_stamped_msg(inside, "world"))
    values = bus.wait_status("rejected", 2.0, after=n, where=lambda v: "inside obstacle" in v["reason"])
    assert values, bus.status[-1][1].values

    n = len(bus.status)                                     # and a valid goal still starts
    bus.goal.publish(point_stamped_msg(end_effector_start(law) + [0.1, 0, 0], "world"))
    assert bus.wait_status("moving", 2.0, after=n)


# --- (c) obstacles: latched set for late joiners, malformed arrays ----------------------------
def test_obstacles_latched_for_late_planner_and_malformed_array_ignored(bus, tmp_path):
    from mobmanip_planner.ros.scenario_node import ScenarioNode

    scenario = tmp_path / "one_cylinder.yaml"
    scenario.write_text(FREE_SPACE_WITH_CYLINDER)
    bus.add(ScenarioNode(context=bus.context, parameter_overrides=[Parameter("scenario", value=str(scenario))]))
    bus.spin_for(0.2)
    # the planner starts after the (transient-local) publication and without the scenario's obstacles
    planner_node(bus, scenario=FREE_SPACE, use_scenario_obstacles=False)
    plant_node(bus, scenario=FREE_SPACE)
    values = bus.wait_status("idle", 5.0, where=lambda v: v["obstacles"] == "1")
    assert values, f"late-joining planner did not get the latched /obstacles: {bus.status[-1][1].values}"

    elliptic = Marker(ns="obstacles", id=7, type=Marker.CYLINDER, action=Marker.ADD)
    elliptic.header.frame_id = "world"
    elliptic.pose.position.x, elliptic.pose.position.z = 3.0, 0.1
    elliptic.pose.orientation.w = 1.0
    elliptic.scale.x, elliptic.scale.y, elliptic.scale.z = 0.5, 0.3, 0.2
    bus.wait_subscribers(bus.obstacles)
    n = len(bus.status)
    bus.obstacles.publish(MarkerArray(markers=[elliptic]))
    values = bus.wait_status("idle", 2.0, after=n, where=lambda v: v["obstacle_error"] != "")
    assert values, "no status reported the malformed marker"
    assert "scale" in values["obstacle_error"] and values["obstacles"] == "1"
    assert "scale" in values["reason"]
    n_cmd = len(bus.commands)
    bus.spin_for(0.3)
    assert len(bus.commands) - n_cmd > 10, "planner stopped publishing after a malformed array"

    n = len(bus.status)
    clear = MarkerSpec(ns="", id=0, type="delete_all", frame_id="world")
    bus.obstacles.publish(marker_array_msg([clear]))
    assert bus.wait_status("idle", 2.0, after=n, where=lambda v: v["obstacles"] == "0" and not v["obstacle_error"])


FREE_SPACE_WITH_CYLINDER = """
start_q: [0.0, 0.0, 1.5707963267948966, 0.0, 0.0, 0.0, 0.5, 0.3]
goal: [3.5, 2.0, 1.0]
obstacles:
  - {type: cylinder, center: [2.5, 0.5, 0.1], radius: 0.25, height: 0.2}
safety_zone: 0.5
"""


# --- (d) stale measurements -------------------------------------------------------------------
def test_stale_state_faults_holds_safely_and_recovers(bus):
    planner = planner_node(bus, scenario=FREE_SPACE, state_timeout_s=0.2)
    plant = plant_node(bus, scenario=FREE_SPACE)
    assert bus.wait_status("idle", 5.0)
    n, n_cmd = len(bus.status), len(bus.commands)
    t_stop = time.monotonic()
    bus.remove(plant)
    values = bus.wait_status("fault", 2.0, after=n)
    latency = next(t for t, msg in bus.status[n:] if msg.message == "fault") - t_stop
    assert values and "stale" in values["reason"], values
    assert latency < 0.2 + 0.3, f"fault reported {latency:.3f} s after the plant stopped"
    bus.spin_for(0.5)
    assert len(bus.commands) - n_cmd > 30, "no hold command while faulted"
    assert_commands_safe(bus, planner.model, start=n_cmd)

    # a malformed measurement is not a fresh one: still fault, and the status says why
    bad = joint_state_msg(JOINT_NAMES[1:], np.zeros(7), np.zeros(7))
    n = len(bus.status)
    bus.probe.create_publisher(JointState, "/joint_states", qos.RELIABLE).publish(bad)
    values = bus.wait_status("fault", 2.0, after=n, where=lambda v: "base_x" in v["reason"])
    assert values, bus.status[-1][1].values
    print(f"\nfault {latency * 1e3:.0f} ms after the plant stopped (state_timeout_s 0.2)")

    n = len(bus.status)
    plant = plant_node(bus, scenario=FREE_SPACE)
    values = bus.wait_status("idle", 5.0, after=n)
    assert values and "resumed" in values["reason"], "recovery does not hold idle"

    # a goal received while stale is kept and starts with the next fresh measurement
    n = len(bus.status)
    bus.remove(plant)
    assert bus.wait_status("fault", 2.0, after=n)
    n = len(bus.status)
    bus.goal.publish(point_stamped_msg([0.1, 0.7, 0.5], "world"))
    assert bus.wait_status("fault", 2.0, after=n, where=lambda v: "pending" in v["reason"])
    plant_node(bus, scenario=FREE_SPACE)
    assert bus.wait_status("moving", 5.0, after=n, where=lambda v: v["goal_x"] == "0.100000")


# --- (e) record and replay --------------------------------------------------------------------
def test_record_then_replay(bus, tmp_path):
    from mobmanip_planner.ros.record_node import RecordNode
    from mobmanip_planner.ros.replay_node import ReplayNode
    from mobmanip_planner.ros.scenario_node import ScenarioNode

    bus.add(ScenarioNode(context=bus.context))           # latched obstacles before the recorder starts
    plant = plant_node(bus, scenario=FREE_SPACE)
    bus.spin_for(0.3)
    path = tmp_path / "live.mcap"
    recorder = bus.add(RecordNode(str(path), context=bus.context))
    bus.spin_for(1.5)
    bus.remove(recorder)                                  # closes the file
    run = read_run(path)
    assert len(run["/joint_states"]) > 50, {k: len(v) for k, v in run.items()}
    t, first = run["/joint_states"][0]
    assert list(first.name) == list(JOINT_NAMES) and abs(t - time.time()) < 60, "stamps are not receive (wall) time"
    assert len(run["/obstacles"]) == 1 and len(run["/obstacles"][0][1].markers) == 14

    bus.remove(plant)
    bus.spin_for(0.2)
    n = len(bus.joint_states)
    replay = bus.add(ReplayNode(str(path), rate=2.0, topics=["/joint_states"], context=bus.context))
    assert bus.spin_until(replay.subscribers_matched, 5.0)
    replay.start()
    assert bus.spin_until(replay.finished.is_set, 5.0)
    bus.spin_for(0.2)
    received = len(bus.joint_states) - n
    assert replay.published["/joint_states"] == len(run["/joint_states"])
    assert received >= 0.8 * len(run["/joint_states"]), f"received {received} of {len(run['/joint_states'])}"
    assert list(bus.joint_states[-1].name) == list(JOINT_NAMES)


# --- parameters from a params file: ranges are enforced ---------------------------------------
def test_params_file_ranges(ros_context, tmp_path):
    from rclpy.exceptions import ParameterException

    from mobmanip_planner.ros.planner_node import PlannerNode

    good = tmp_path / "good.yaml"
    good.write_text("mobmanip_planner:\n  ros__parameters:\n    control_rate_hz: 50\n    case: sim3\n")
    node = PlannerNode(context=ros_context, cli_args=["--ros-args", "--params-file", str(good)])
    try:
        assert node.control_rate_hz == 50.0 and node.case.name == "sim3" and node.planner.period_s == 0.02
    finally:
        node.destroy_node()
    bad = tmp_path / "bad.yaml"
    bad.write_text("mobmanip_planner:\n  ros__parameters:\n    state_timeout_s: 50.0\n")
    with pytest.raises(ParameterException, match="state_timeout_s"):
        PlannerNode(context=ros_context, cli_args=["--ros-args", "--params-file", str(bad)])


# --- the entry point, in a subprocess ---------------------------------------------------------
def test_planner_entry_point_publishes_status(bus):
    env = {k: v for k, v in os.environ.items() if k not in ("_ROS_WHEELS_BOOTSTRAP_COMPLETE", "LD_LIBRARY_PATH")}
    env.update(ROS_DOMAIN_ID=str(DOMAIN_ID), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               PYTHONPATH=os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]))
    proc = subprocess.Popen([sys.executable, "-m", "mobmanip_planner.ros.planner_node",
                             "--ros-args", "-p", "case:=sim2"], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        values = bus.wait_status("fault", 25.0)       # no plant: fault, 'no valid /joint_states'
        assert values and "joint_states" in values["reason"], values
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            out, _ = proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, _ = proc.communicate()
    assert proc.returncode == 0, out
    assert "planner up" in out
