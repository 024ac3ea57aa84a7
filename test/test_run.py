"""mobmanip-run: outputs checked first, every ending (reached, time limit, rejected, fault, signal)
leaves a readable MCAP with /robot_description and /tf and a summary JSON."""

import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader

from mobmanip_planner import run
from mobmanip_planner.core.sim.plant import Plant, PlantDiverged
from mobmanip_planner.recording import read_run_report

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def short_scenario(tmp_path, config_dir):
    """The free-space task with a 1.5 s time limit: a run that ends at its time limit."""
    data = yaml.safe_load((config_dir / "free_space_scenario.yaml").read_text())
    data["cases"] = {"short": {"lambda_v": 2.2, "lambda_l": 1.1, "time_limit_s": 1.5}}
    path = tmp_path / "short.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _summary_in_file(path: Path):
    with open(path, "rb") as f:
        return make_reader(f).get_summary()


def _run_short(scenario: Path, bag: Path, js: Path) -> int:
    """``run`` of the ``short`` case into a bag and a summary file, quietly: its exit code."""
    return run.main(
        ["--scenario", str(scenario), "--case", "short", "--bag", str(bag)]
        + ["--summary-json", str(js), "--quiet"]
    )


def test_a_run_records_robot_description_and_tf_at_the_base_pose(short_scenario, tmp_path, law):
    bag, js = tmp_path / "run.mcap", tmp_path / "run.json"
    assert _run_short(short_scenario, bag, js) == 1  # time limit: not reached
    summary = json.loads(js.read_text())
    assert summary["reached"] is False and summary["steps"] > 100
    assert _summary_in_file(bag) is not None
    data, lost = read_run_report(bag)
    assert lost == ""
    ((t0, description),) = data["/robot_description"]
    assert t0 == 0.0 and "<robot" in description.data and "end_effector" in description.data
    tf, states = data["/tf"], data["/joint_states"]
    assert len(tf) == len(states) > 100
    for (t_tf, msg), (t_js, state) in zip(tf, states):
        (transform,) = msg.transforms
        assert (
            t_tf == t_js and transform.header.frame_id == "world" and transform.child_frame_id == "base_link"
        )
        x, y, theta = state.position[:3]
        tr, rot = transform.transform.translation, transform.transform.rotation
        assert (tr.x, tr.y, tr.z) == (x, y, 0.0)
        assert math.atan2(2 * rot.w * rot.z, 1 - 2 * rot.z**2) == pytest.approx(
            math.remainder(theta, 2 * math.pi), abs=1e-12
        )
        assert rot.x == rot.y == 0.0 and rot.z**2 + rot.w**2 == pytest.approx(1.0)
    assert data["/planner/status"][-1][1].message != "reached"


@pytest.mark.parametrize(
    "goal, word",
    [
        ((3.5, 2.0, 0.05), "below the arm's reach"),
        ((3.5, 2.0, 10.0), "above the arm's reach"),
        ((0.5, 1.3, 0.7), "inside obstacle 4"),
    ],
)
def test_an_impossible_goal_is_rejected_within_a_second(tmp_path, law, capsys, goal, word):
    bag, js = tmp_path / "rejected.mcap", tmp_path / "rejected.json"
    start = time.perf_counter()
    code = run.main(["--goal", *map(str, goal), "--bag", str(bag), "--summary-json", str(js), "--quiet"])
    assert time.perf_counter() - start < 1.0
    assert code == 1
    summary = json.loads(js.read_text())
    assert summary["state"] == "rejected" and not summary["reached"] and word in summary["reason"]
    assert summary["steps"] == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "rejected" in err[0]
    data, _ = read_run_report(bag)
    assert data["/planner/status"][-1][1].message == "rejected" and not data.get("/joint_states")


@pytest.mark.parametrize(
    "option, make, message",
    [
        ("--bag", lambda d: (d / "x.mcap").mkdir() or d / "x.mcap", "is a directory"),
        ("--bag", lambda d: d / "run.bag", "must end in '.mcap'"),
        ("--bag", lambda d: (d / "file").write_text("") or d / "file" / "run.mcap", "is not a directory"),
        ("--summary-json", lambda d: d, "is a directory"),
        (
            "--summary-json",
            lambda d: (d / "file").write_text("") or d / "file" / "s.json",
            "is not a directory",
        ),
    ],
)
def test_output_paths_are_checked_before_the_run(tmp_path, capsys, option, make, message):
    target = make(tmp_path)
    before = sorted(tmp_path.rglob("*"))
    start = time.perf_counter()
    assert run.main([option, str(target), "--quiet"]) == 2
    assert time.perf_counter() - start < 1.0  # before the run, not after it
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    assert sorted(tmp_path.rglob("*")) == before  # nothing written


def test_same_file_for_bag_and_summary_is_refused(tmp_path, capsys):
    assert run.main(["--bag", str(tmp_path / "a.mcap"), "--summary-json", str(tmp_path / "a.mcap")]) == 2


def test_an_error_mid_run_still_closes_the_recording_and_writes_the_summary(
    short_scenario, tmp_path, monkeypatch, law, capsys
):
    """The plant diverges after 50 control steps: the run ends `fault` (exit 1, no traceback),
    the MCAP has its summary and the steps before, the JSON says fault and why."""
    original = Plant.step
    calls = {"n": 0}

    def failing_step(self, u, duration_s=None):
        calls["n"] += 1
        if calls["n"] > 50:
            raise PlantDiverged("plant state is not finite at t = 0.5 s")
        return original(self, u, duration_s)

    monkeypatch.setattr(Plant, "step", failing_step)
    bag, js = tmp_path / "fault.mcap", tmp_path / "fault.json"
    assert _run_short(short_scenario, bag, js) == 1
    summary = json.loads(js.read_text())
    assert summary["state"] == "fault" and not summary["reached"] and "not finite" in summary["reason"]
    assert _summary_in_file(bag) is not None
    data, lost = read_run_report(bag)
    assert lost == "" and len(data["/joint_states"]) >= 50
    assert data["/planner/status"][-1][1].message == "fault"
    assert "Traceback" not in capsys.readouterr().err


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_during_a_run_closes_the_mcap_and_writes_an_interrupted_summary(tmp_path, sig):
    bag, js = tmp_path / "int.mcap", tmp_path / "int.json"
    child = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "mobmanip_planner.run",
            "--case",
            "sim2",
            "--bag",
            str(bag),
            "--summary-json",
            str(js),
            "--quiet",
        ],
        cwd=ROOT,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 60
    while (not bag.exists() or bag.stat().st_size < 20_000) and time.monotonic() < deadline:
        time.sleep(0.1)  # the run is under way: its first chunks are on disk
    child.send_signal(sig)
    _, err = child.communicate(timeout=30)
    assert child.returncode == 130
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "interrupted" in lines[0] and signal.Signals(sig).name in lines[0], err
    summary = json.loads(js.read_text())
    assert summary["state"] == "interrupted" and summary["reached"] is False and summary["steps"] > 0
    stats = _summary_in_file(bag)
    assert stats is not None and stats.statistics.message_count > 100
    data, lost = read_run_report(bag)
    assert lost == "" and data["/planner/status"][-1][1].message == "interrupted"
    assert data["/joint_states"][-1][0] == pytest.approx(summary["final_time"])


def test_the_tf_child_is_the_urdf_root_link():
    from mobmanip_planner.core.model.robots import robot_model, robot_urdf

    assert run.urdf_root_link(robot_urdf(robot_model("paper"))) == "base_link"
    assert run.urdf_root_link(robot_urdf(robot_model("tiago"))) == "base_footprint"
    assert run.urdf_root_link(None) == run.urdf_root_link("<not xml") == "base_link"


def test_engine_option(tmp_path, capsys, monkeypatch):
    """``--engine mujoco``: the run integrates with MuJoCo (where this build's cases carry the engine);
    a bad engine is bad input."""

    assert run.main(["--engine", "ode"]) == 2
    assert "--engine" in capsys.readouterr().err
    pytest.importorskip("mujoco")
    from mobmanip_planner.core.sim.mujoco_plant import MujocoPlant

    built = []
    original = MujocoPlant.__init__

    def spy(self, *args, **kwargs):
        built.append(self)
        original(self, *args, **kwargs)

    summary = tmp_path / "s.json"
    monkeypatch.setattr(MujocoPlant, "__init__", spy)
    code = run.main(["--engine", "mujoco", "--quiet", "--summary-json", str(summary)])
    data = json.loads(summary.read_text())
    assert code == 0 and data["reached"] and len(built) == 1, data
    assert data["final_error"] < 0.005 and data["max_constraint_residual"] < 1e-8


def test_timed_obstacle_changes_are_recorded_as_new_obstacle_arrays(short_scenario, tmp_path):
    """A scenario's ``events`` change the obstacles in simulated time: the recording holds the
    first set at t = 0 and each changed set (DELETEALL first, so a removed one disappears)."""
    data = yaml.safe_load(short_scenario.read_text())
    data["obstacles"] = [{"type": "sphere", "center": [3.0, 3.0, 1.0], "radius": 0.2, "id": "a"}]
    data["events"] = [
        {
            "t": 0.5,
            "add": {"type": "cylinder", "center": [-2.0, -2.0, 0.5], "radius": 0.2, "height": 1.0, "id": "b"},
        },
        {"t": 1.0, "remove": "a"},
    ]
    path = tmp_path / "events.yaml"
    path.write_text(yaml.safe_dump(data))
    bag = tmp_path / "events.mcap"
    assert _run_short(path, bag, tmp_path / "events.json") == 1  # its time limit
    arrays = read_run_report(bag)[0]["/obstacles"]
    kinds = [[(m.ns, m.type, m.action) for m in msg.markers if m.ns == "obstacles"] for _, msg in arrays]
    times = [t for t, _ in arrays]
    assert times[0] == 0.0 and kinds[0] == [("obstacles", 2, 0)]  # the sphere
    assert times[1] == pytest.approx(0.5, abs=0.011) and sorted(k[1] for k in kinds[1] if k[2] == 0) == [2, 3]
    assert times[2] == pytest.approx(1.0, abs=0.011) and [k[1] for k in kinds[2] if k[2] == 0] == [3]
    assert all(k[0] == ("obstacles", 0, 3) for k in kinds[1:])  # each changed set replaces the last
