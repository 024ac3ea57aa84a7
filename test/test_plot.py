"""mobmanip-plot: figures read back from the Figure objects against independently computed values."""

import struct
from pathlib import Path

import numpy as np
import pytest

from mobmanip_planner.core.model.paper_robot import PaperRobot
from mobmanip_planner import plot
from mobmanip_planner.plotting import figures, run_data
from mobmanip_planner.core.runner import RunObserver, run_case
from mobmanip_planner.core.io.scenario import load_scenario
from mobmanip_planner.recording import RunRecorder
from mobmanip_planner.visual.markers import obstacle_markers

JOINTS = PaperRobot.joint_names


def recording_observer(rec: RunRecorder, goal, scene, names, then) -> RunObserver:
    """An observer that records the goal, the obstacles of ``scene`` and ``/joint_states`` (under
    ``names``) of a run, and then calls ``then(command, q, q_dot)`` at each step."""

    def on_start(scenario, case_, planner):
        rec.point("/goal", 0.0, goal)
        rec.markers("/obstacles", 0.0, obstacle_markers(scene.obstacles, scene.safety_zone))

    def on_step(command, q, q_dot):
        rec.joint_state("/joint_states", command.t_s, names, q, q_dot)
        then(command, q, q_dot)

    return RunObserver(on_start=on_start, on_step=on_step)


def record_case(path: Path, case: str, config_dir: Path) -> dict:
    """Run a case of the free-space scenario and record it; obstacles of the paper's scene are
    published on /obstacles (the plots do not care whether the run avoided them)."""
    free = load_scenario(config_dir / "free_space_scenario.yaml")
    paper = load_scenario(config_dir / "paper_scenario.yaml")
    log = {"t": [], "q": [], "q_dot": [], "u": []}
    with RunRecorder(path) as rec:

        def on_step(command, q, q_dot):
            rec.joint_state(
                "/planner/reference",
                command.t_s,
                JOINTS,
                command.q_ref,
                command.q_dot_ref,
                [0.0, 0.0, 0.0, *command.u],
            )
            rec.float64_array("/effort_controller/commands", command.t_s, command.u)
            for key, value in (("t", command.t_s), ("q", q), ("q_dot", q_dot), ("u", command.u)):
                log[key].append(np.array(value, dtype=float))

        summary = run_case(free, free.case(case), recording_observer(rec, free.goal, paper, JOINTS, on_step))
    log = {k: np.array(v) for k, v in log.items()}
    log.update(
        summary=summary, obstacles=list(paper.obstacles), zone=paper.safety_zone, goal=np.array(free.goal)
    )
    return log


@pytest.fixture(scope="module")
def recorded(tmp_path_factory, config_dir):
    root = tmp_path_factory.mktemp("runs")
    return {
        case: (root / f"{case}.mcap", record_case(root / f"{case}.mcap", case, config_dir))
        for case in ("sim1", "sim2")
    }


@pytest.fixture(scope="module")
def single(recorded, law):
    path, log = recorded["sim1"]
    run = run_data.load_run(path)
    return run, log, figures.make_figures([run], law=law)


def lines(fig, prefix):
    return [ln for ax in fig.axes for ln in ax.get_lines() if (ln.get_gid() or "").startswith(prefix)]


def hline_values(fig, gid):
    return sorted({float(v) for ln in lines(fig, gid) for v in ln.get_ydata()})


def test_load_run_reads_the_recorded_arrays(single):
    run, log, _ = single
    assert run.name == "sim1"
    np.testing.assert_allclose(run.t, log["t"] - log["t"][0], atol=1e-9)
    np.testing.assert_allclose(run.q, log["q"], atol=0)
    np.testing.assert_allclose(run.q_dot, log["q_dot"], atol=0)
    np.testing.assert_allclose(run.u, log["u"], atol=0)
    np.testing.assert_allclose(run.goal, log["goal"])
    assert run.obstacles == log["obstacles"] and run.safety_zone_m == log["zone"]


def test_load_run_maps_joints_by_name(tmp_path):
    order = [7, 2, 0, 5, 1, 6, 3, 4]
    q = np.arange(8.0)
    with RunRecorder(tmp_path / "shuffled.mcap") as rec:
        rec.joint_state("/joint_states", 1.5, [JOINTS[i] for i in order], q[order], q[order] * 10)
    run = run_data.load_run(tmp_path / "shuffled.mcap")
    np.testing.assert_allclose(run.q[0], q)
    np.testing.assert_allclose(run.q_dot[0], q * 10)
    assert run.t0_s == 1.5 and run.t[0] == 0.0 and run.u.shape == (0, 5) and run.goal is None


def test_figures_have_the_expected_names_and_labels(single):
    _, _, figs = single
    assert tuple(figs) == figures.FIGURE_NAMES
    for name, fig in figs.items():
        assert tuple(fig.get_size_inches()) in ((8.0, 4.5), (8.0, 6.0)), name
        assert fig.dpi == 120
        for ax in fig.axes:
            assert "[" in ax.get_ylabel(), (name, ax.get_ylabel())
            assert ax.get_legend() is not None, name
        assert "[" in fig.axes[-1].get_xlabel()
    assert figs["distances"].axes[0].get_xlabel() == "time t [s]"
    assert figs["top_view"].axes[0].get_xlabel() == "x [m]"


def test_distances_figure_matches_an_independent_computation(single, law):
    run, log, figs = single
    fig = figs["distances"]
    data = lines(fig, "sim1/distance/")
    assert len(data) == 6
    assert hline_values(fig, "obstacle_radius") == [0.25]
    assert hline_values(fig, "safety_zone") == [0.5]
    for i in (0, len(run.t) // 3, len(run.t) - 1):
        points = law.points_and_jacobians(log["q"][i])[0]
        for j, spec in enumerate(log["obstacles"]):
            c = np.array(spec.center)
            best = np.inf
            for p in points:
                if spec.type == "sphere":
                    d = np.linalg.norm(p - c)
                elif abs(p[2] - c[2]) <= spec.height / 2:
                    d = np.hypot(*(p[:2] - c[:2]))
                else:
                    end = c + [0, 0, np.sign(p[2] - c[2]) * spec.height / 2]
                    d = np.linalg.norm(p - end)
                best = min(best, d)
            assert data[j].get_ydata()[i] == pytest.approx(best, abs=1e-12)


def test_obstacle_distance_conventions():
    from mobmanip_planner.core.io.scenario import ObstacleSpec

    cyl = ObstacleSpec(type="cylinder", center=(1.0, 0.0, 0.1), radius=0.25, height=0.2)
    sph = ObstacleSpec(type="sphere", center=(0.0, 0.0, 1.0), radius=0.25)
    pts = np.array([[[1.3, 0.4, 0.15]], [[1.0, 0.3, 0.6]]])  # within the height; 0.4 above the top
    d = run_data.obstacle_distances(pts, [cyl, sph])
    np.testing.assert_allclose(d[:, 0], [0.5, 0.5])
    np.testing.assert_allclose(d[:, 1], [np.linalg.norm([1.3, 0.4, -0.85]), np.linalg.norm([1.0, 0.3, -0.4])])


def test_control_figures_show_the_recorded_controls_and_limits(single, law):
    _, log, figs = single
    wheels, arm = figs["controls_wheels"], figs["controls_arm"]
    for k in (0, 1):
        (ln,) = lines(wheels, f"sim1/u/{k}")
        np.testing.assert_allclose(ln.get_ydata(), log["u"][:, k])
    assert hline_values(wheels, "limit/0") == [-25.0, 25.0]
    assert len(arm.axes) == 2
    for k, ax in ((2, arm.axes[0]), (4, arm.axes[0]), (3, arm.axes[1])):
        (ln,) = lines(arm, f"sim1/u/{k}")
        assert ln.axes is ax
        assert np.max(ln.get_ydata()) == pytest.approx(np.max(log["u"][:, k]))
    assert "[N]" in arm.axes[1].get_ylabel() and "[N m]" in arm.axes[0].get_ylabel()
    assert hline_values(arm, "limit/2") == [-30.0, 30.0]
    assert hline_values(arm, "limit/3") == [0.0, 450.0]
    assert hline_values(arm, "limit/4") == [0.0, 20.0]


def test_manipulability_figure(single, law):
    _, log, figs = single
    fig = figs["manipulability"]
    (ln,) = lines(fig, "sim1/manipulability")
    summary = log["summary"]
    assert np.max(ln.get_ydata()) == pytest.approx(summary.manipulability_max, abs=1e-12)
    assert ln.get_ydata()[0] == pytest.approx(summary.manipulability_initial, abs=1e-12)
    assert hline_values(fig, "w_max") == [pytest.approx(0.0697, abs=1e-4)]
    assert hline_values(fig, "w_max") == [pytest.approx(law.model.manipulability_max())]


def test_top_view_figure(single, law):
    run, log, figs = single
    ax = figs["top_view"].axes[0]
    assert ax.get_aspect() == 1.0
    obstacles = [p for p in ax.patches if (p.get_gid() or "").startswith("obstacle/")]
    zones = [p for p in ax.patches if (p.get_gid() or "").startswith("zone/")]
    assert len(obstacles) == 6 and len(zones) == 6
    assert {p.get_radius() for p in obstacles} == {0.25} and {p.get_radius() for p in zones} == {0.5}
    assert sorted(tuple(np.round(p.center, 9)) for p in obstacles) == sorted(
        tuple(np.round(s.center[:2], 9)) for s in log["obstacles"]
    )
    (path,) = lines(figs["top_view"], "sim1/platform_path")
    np.testing.assert_allclose(path.get_xdata(), log["q"][:, 0])
    np.testing.assert_allclose(path.get_ydata(), log["q"][:, 1])
    (ee,) = lines(figs["top_view"], "sim1/ee_path")
    f_end = law.kinematics(log["q"][-1])[0]
    assert (ee.get_xdata()[-1], ee.get_ydata()[-1]) == pytest.approx(tuple(f_end[:2]))
    outlines = lines(figs["top_view"], "sim1/outline")
    assert 4 <= len(outlines) <= 12
    first = np.column_stack([outlines[0].get_xdata(), outlines[0].get_ydata()])
    # the body rectangle at q0 (theta = pi/2): x in -0.2..0.2, y in -0.18..0.38
    np.testing.assert_allclose(first.min(axis=0), [-0.2, -0.18], atol=1e-12)
    np.testing.assert_allclose(first.max(axis=0), [0.2, 0.38], atol=1e-12)
    (goal,) = lines(figs["top_view"], "goal")
    assert (goal.get_xdata()[0], goal.get_ydata()[0]) == (3.5, 2.0)


def test_errors_figure(single, law):
    _, log, figs = single
    fig = figs["errors"]
    assert [ax.get_yscale() for ax in fig.axes] == ["log", "log"]
    (err,) = lines(fig, "sim1/error")
    e0 = np.linalg.norm(law.kinematics(log["q"][0])[0] - log["goal"])
    assert err.get_ydata()[0] == pytest.approx(e0)
    assert err.get_ydata()[-1] == pytest.approx(log["summary"].final_error, rel=1e-9)
    (res,) = lines(fig, "sim1/residual")
    expected = [np.linalg.norm(law.kinematics(q)[2] @ qd) for q, qd in zip(log["q"], log["q_dot"])]
    assert np.nanmax(res.get_ydata()) == pytest.approx(max(expected), rel=1e-9)


def test_several_runs_are_labelled_series(recorded, law):
    runs = [run_data.load_run(recorded[c][0]) for c in ("sim1", "sim2")]
    figs = figures.make_figures(runs, law=law)
    assert (
        len(lines(figs["distances"], "sim1/distance/"))
        == len(lines(figs["distances"], "sim2/distance/"))
        == 6
    )
    labels = [ln.get_label() for ln in figs["manipulability"].axes[0].get_lines()]
    assert any("sim1" in s for s in labels) and any("sim2" in s for s in labels)
    (w2,) = lines(figs["manipulability"], "sim2/manipulability")
    assert np.max(w2.get_ydata()) == pytest.approx(
        recorded["sim2"][1]["summary"].manipulability_max, abs=1e-12
    )
    wheel_labels = [ln.get_label() for ln in lines(figs["controls_wheels"], "sim2/u/")]
    assert wheel_labels == ["sim2: $u_1$ (wheel_right)", "sim2: $u_2$ (wheel_left)"]
    (t2,) = lines(figs["errors"], "sim2/error")
    assert t2.get_xdata()[-1] == pytest.approx(recorded["sim2"][1]["summary"].final_time)


def _png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", head[16:24])


def test_command_line_writes_the_pngs(recorded, tmp_path, capsys):
    out = tmp_path / "figs"
    assert plot.main([str(recorded["sim1"][0]), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    for name in figures.FIGURE_NAMES:
        png = out / f"{name}.png"
        assert png.is_file() and str(png) in printed
    assert _png_size(out / "distances.png") == (960, 540)


def test_command_line_reports_a_missing_file(tmp_path, capsys):
    assert plot.main([str(tmp_path / "nope.mcap"), "--out", str(tmp_path)]) == 2
    assert "nope.mcap" in capsys.readouterr().err


def test_a_bare_recording_draws_what_it_holds_and_says_what_not(tmp_path, law, capsys):
    """Only /joint_states: no goal, no obstacles, no controls -> no empty control or distance
    figures, and the command line says which figures are missing and why."""
    with RunRecorder(tmp_path / "bare.mcap") as rec:
        for i in range(5):
            rec.joint_state("/joint_states", 0.1 * i, JOINTS, [0.1 * i, 0, 0, 0, 0, 0, 0.5, 0.3], np.zeros(8))
    run = run_data.load_run(tmp_path / "bare.mcap")
    assert set(figures.figure_gaps([run])) == {"controls_wheels", "controls_arm", "distances"}
    figs = figures.make_figures([run], law=law)
    assert tuple(figs) == ("manipulability", "top_view", "errors")
    assert lines(figs["top_view"], "goal") == []
    (w,) = lines(figs["manipulability"], "bare/manipulability")
    assert len(w.get_ydata()) == 5
    out = tmp_path / "figs"
    (out).mkdir()
    (out / "controls_arm.png").write_bytes(b"stale")
    assert plot.main([str(tmp_path / "bare.mcap"), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "controls_wheels.png not drawn: no controls recorded" in err
    assert "distances.png not drawn: no obstacles recorded" in err
    assert sorted(p.name for p in out.iterdir()) == ["errors.png", "manipulability.png", "top_view.png"]


REFERENCE_BAG = Path(__file__).resolve().parents[1] / "bags" / "paper_sim2.mcap"


@pytest.mark.skipif(
    not REFERENCE_BAG.is_file() or REFERENCE_BAG.stat().st_size < 10_000, reason="reference bag not present"
)
def test_the_reference_bag_cut_at_half_is_drawn_from_its_readable_part(tmp_path, law, capsys):
    data = REFERENCE_BAG.read_bytes()
    half = tmp_path / "half.mcap"
    half.write_bytes(data[: len(data) // 2])
    full = run_data.load_run(REFERENCE_BAG)
    run = run_data.load_run(half)
    assert full.lost == "" and "incomplete recording" in run.lost
    # a prefix of the full run, and a substantial one
    assert 0.25 * len(full.t) < len(run.t) < len(full.t)
    np.testing.assert_array_equal(run.q, full.q[: len(run.t)])
    np.testing.assert_array_equal(run.u[: len(run.t_u)], full.u[: len(run.t_u)])
    assert len(run.obstacles) == len(full.obstacles) == 6
    out = tmp_path / "figs"
    assert plot.main([str(half), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "incomplete recording" in err and "recovered" in err
    for name in figures.FIGURE_NAMES:
        assert (out / f"{name}.png").stat().st_size > 10_000
    (u1,) = lines(figures.make_figures([run], law=law)["controls_wheels"], "half/u/0")
    assert len(u1.get_xdata()) == len(run.t_u) > 0.25 * len(full.t_u)


@pytest.mark.parametrize(
    "content, message",
    [
        (b"", "empty file"),
        (b"not an mcap file at all\n", "not an MCAP file"),
        (b"\x89MCAP0\r\n", "nothing"),
        (bytes(range(256)) * 40, "not an MCAP file"),
    ],
)
def test_command_line_gives_one_line_for_a_file_that_is_not_a_recording(tmp_path, capsys, content, message):
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(content)
    assert plot.main([str(bad), "--out", str(tmp_path / "figs")]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "figs").exists()


# --- another robot: TIAGo --------------------------------------------------------------------


def record_tiago(path: Path, config_dir: Path, time_limit_s: float = 2.0) -> dict:
    """The first seconds of TIAGo's sim2 case, recorded with TIAGo's joint and actuator names."""
    from dataclasses import replace

    from mobmanip_planner.core.assemble import law_of

    scenario = load_scenario(config_dir / "tiago_scenario.yaml")
    law = law_of(scenario)
    names = law.model.joint_names
    log = {"q": [], "u": []}
    with RunRecorder(path) as rec:

        def on_step(command, q, q_dot):
            rec.float64_array("/effort_controller/commands", command.t_s, command.u)
            log["q"].append(np.array(q, dtype=float))
            log["u"].append(np.array(command.u, dtype=float))

        case = replace(scenario.case("sim2"), time_limit_s=time_limit_s)
        observer = recording_observer(rec, scenario.goal, scenario, names, on_step)
        summary = run_case(scenario, case, observer, law=law)
    return {
        "q": np.array(log["q"]),
        "u": np.array(log["u"]),
        "summary": summary,
        "law": law,
        "n_obstacles": len(scenario.obstacles),
    }


@pytest.fixture(scope="module")
def tiago(tmp_path_factory, config_dir):
    from mobmanip_planner.core.base.errors import InputError
    from mobmanip_planner.core.model.robots import robot_model

    try:
        robot_model("tiago")
    except InputError as error:  # example-robot-data not installed
        pytest.skip(str(error))
    path = tmp_path_factory.mktemp("tiago") / "tiago.mcap"
    log = record_tiago(path, config_dir)
    run = run_data.load_run(path)
    return run, log, figures.make_figures([run])


def legend_texts(fig):
    return [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]


def test_a_tiago_recording_is_read_with_tiagos_joints_and_actuators(tiago):
    run, log, _ = tiago
    model = log["law"].model
    assert run.model is model and model.joint_names[3] == "wheel_right_joint"
    np.testing.assert_allclose(run.q, log["q"], atol=0)
    np.testing.assert_allclose(run.u, log["u"], atol=0)
    assert run.u.shape[1] == len(model.actuator_names) == 7


def test_tiago_figures_are_drawn_with_tiagos_actuator_names_and_limits(tiago):
    run, log, figs = tiago
    model = log["law"].model
    assert tuple(figs) == figures.FIGURE_NAMES
    wheels, arm = figs["controls_wheels"], figs["controls_arm"]
    assert [ln.get_label() for ln in lines(wheels, "tiago/u/")] == [
        f"$u_{k + 1}$ ({model.actuator_names[k]})" for k in (0, 1)
    ]
    assert hline_values(wheels, "limit/0") == [model.u_min[0], model.u_max[0]] == [-6.0, 6.0]
    assert "[N m]" in wheels.axes[0].get_ylabel()
    arm_legends = legend_texts(arm)
    for k in range(2, len(model.actuator_names)):
        (ln,) = lines(arm, f"tiago/u/{k}")
        assert ln.get_label() == f"$u_{k + 1}$ ({model.actuator_names[k]})" and ln.get_label() in arm_legends
        np.testing.assert_allclose(ln.get_ydata(), log["u"][:, k])
        limit = [g for g in lines(arm, "limit/") if str(k) in g.get_gid()[len("limit/") :].split(",")]
        assert sorted({float(v) for g in limit for v in g.get_ydata()}) == [model.u_min[k], model.u_max[k]]
        assert all(g.axes is ln.axes for g in limit)
    # the torso lift is prismatic: a force in N, apart from the arm's torques in N m
    (torso,) = lines(arm, "tiago/u/2")
    assert model.actuator_names[2] == "torso_lift_joint" and torso.axes.get_ylabel() == "prismatic force [N]"
    assert [ax.get_ylabel() for ax in arm.axes] == ["joint torque [N m]", "prismatic force [N]"]
    assert not any(
        "arm_joint" in text or "wheel_right)" in text for f in figs.values() for text in legend_texts(f)
    )


def test_tiago_manipulability_top_view_and_distances(tiago):
    run, log, figs = tiago
    model, law = log["law"].model, log["law"]
    assert np.isnan(model.manipulability_max()) and lines(figs["manipulability"], "w_max") == []
    (w,) = lines(figs["manipulability"], "tiago/manipulability")
    assert np.max(w.get_ydata()) == pytest.approx(log["summary"].manipulability_max, abs=1e-12)
    outline = lines(figs["top_view"], "tiago/outline")[0]
    corners = np.column_stack([outline.get_xdata(), outline.get_ydata()])  # at q0: origin, heading +x
    (x0, x1), (y0, y1) = model.platform_box_m()
    np.testing.assert_allclose(corners.min(axis=0), [x0, y0], atol=1e-12)
    np.testing.assert_allclose(corners.max(axis=0), [x1, y1], atol=1e-12)
    (ee,) = lines(figs["top_view"], "tiago/ee_path")
    assert (ee.get_xdata()[-1], ee.get_ydata()[-1]) == pytest.approx(
        tuple(law.kinematics(log["q"][-1])[0][:2])
    )
    assert len(lines(figs["top_view"], "tiago/arm")) == len(lines(figs["top_view"], "tiago/outline"))
    assert len(lines(figs["distances"], "tiago/distance/")) == log["n_obstacles"]


def test_runs_of_different_robots_are_not_mixed(tiago, single, tmp_path, capsys):
    with pytest.raises(ValueError, match="different robots|draw each robot's runs apart"):
        figures.make_figures([single[0], tiago[0]])
    assert plot.main([str(single[0].path), str(tiago[0].path), "--out", str(tmp_path / "f")]) == 2
    assert "draw each robot's runs apart" in capsys.readouterr().err


def test_a_recording_of_no_known_robot_names_the_missing_joints(tmp_path):
    with RunRecorder(tmp_path / "odd.mcap") as rec:
        rec.joint_state("/joint_states", 0.0, JOINTS[:3] + JOINTS[4:], np.zeros(7), np.zeros(7))
    with pytest.raises(ValueError, match="missing joint.s. wheel_right of robot paper"):
        run_data.load_run(tmp_path / "odd.mcap")


def test_control_units_follow_the_joint_types(law):
    from types import SimpleNamespace

    assert figures.control_units(law.model) == ("N m", "N m", "N m", "N", "N m")  # arm_joint2 is prismatic
    unknown = SimpleNamespace(actuator_names=("a", "b", "c"))
    assert figures.control_units(unknown) == ("N or N m",) * 3
