"""The offline part of the hostile-input matrix (issue "Bad input and faults").

One row per bad, hostile or impossible input to the scenario files, ``mobmanip-run``,
``mobmanip-plot`` and ``mobmanip-replay``, each with its expected outcome:

* ``bad``: exit status 2, exactly one line on stderr containing the expected words, no
  traceback, nothing written (no bag, no summary, no figures), within 1 s;
* ``rejected``: exit status 1, one line, the summary JSON says ``rejected`` with the reason,
  within 1 s (feasibility up front: no motion was simulated);
* ``ok``: accepted (the contrast: the validator is strict, not blind);
* ``salvaged``: a damaged recording is read as far as it goes (exit 0, a line says what was lost).

The live cases (topics) are in the ROS test files.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import pytest
import yaml
from scenario_text import PAPER_SCENE_HEAD

from mobmanip_planner import plot, run
from mobmanip_planner.core.io.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
REFERENCE_BAG = ROOT / "bags" / "paper_sim2.mcap"

BASE = PAPER_SCENE_HEAD + "  c: {lambda_v: 2.2, lambda_l: 1.1, time_limit_s: 1.0}\n"


def _base(**changes) -> str:
    data = yaml.safe_load(BASE)
    for key, value in changes.items():
        if key.startswith("case_"):
            data["cases"]["c"][key[5:]] = value
        else:
            data[key] = value
    return yaml.safe_dump(data)


def _case_line(text: str) -> str:
    """BASE with the case line replaced by ``text`` (raw YAML, e.g. for YAML 1.2 numbers)."""
    return BASE.replace("  c: {lambda_v: 2.2, lambda_l: 1.1, time_limit_s: 1.0}", "  c: " + text)


def _laughs() -> str:
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for i in range(1, 9):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]")
    return BASE.replace("start_q:", "description: *a8\nstart_q:", 1).replace(
        "goal:", "\n".join(lines) + "\ngoal:", 1
    )


@dataclass
class Row:
    id: str
    kind: str  # scenario | cli | plot | replay
    make: Callable  # scenario/plot/replay: (tmp) -> file content or path; cli: (tmp) -> argv
    expect: str  # bad | rejected | ok | salvaged
    words: tuple[str, ...] = ()


def _write(tmp: Path, name: str, content) -> Path:
    path = tmp / name
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content)
    return path


ROWS = [
    # --- scenario files: YAML itself ------------------------------------------------------
    Row(
        "duplicate-key",
        "scenario",
        lambda t: BASE + "goal: [1.0, 1.0, 1.0]\n",
        "bad",
        ("duplicate key 'goal'",),
    ),
    Row("billion-laughs", "scenario", lambda t: _laughs(), "bad", ("anchors and aliases",)),
    Row(
        "alias-in-start_q",
        "scenario",
        lambda t: BASE.replace("start_q: [", "x: &q [0]\nstart_q: [*q, "),
        "bad",
        ("anchors and aliases",),
    ),
    Row("merge-key", "scenario", lambda t: BASE + "<<: {safety_zone: 0.6}\n", "bad", ("unknown key(s) <<",)),
    Row(
        "file-of-2-MB",
        "scenario",
        lambda t: BASE + "# " + "x" * 2_000_000 + "\n",
        "bad",
        ("larger than the limit of 1 MB",),
    ),
    Row("binary-file", "scenario", lambda t: bytes(range(256)) * 100, "bad", ("not a text file",)),
    Row(
        "latin-1-file",
        "scenario",
        lambda t: BASE.encode() + "# caf\xe9\n".encode("latin-1"),
        "bad",
        ("not UTF-8",),
    ),
    Row("empty-file", "scenario", lambda t: "", "bad", ("must be a YAML mapping",)),
    Row("syntax-error", "scenario", lambda t: BASE + "goal: [1, 2\n", "bad", ("not valid YAML", "line")),
    Row(
        "deep-nesting",
        "scenario",
        lambda t: BASE + "description: " + "[" * 20000 + "]" * 20000 + "\n",
        "bad",
        ("maximum nesting depth",),
    ),
    Row(
        "python-tag",
        "scenario",
        lambda t: BASE + "description: !!python/object:os.system ls\n",
        "bad",
        ("not valid YAML",),
    ),
    Row(
        "5000-digit-integer",
        "scenario",
        lambda t: BASE.replace("goal: [3.5", "goal: [" + "9" * 5000),
        "bad",
        ("cannot be read",),
    ),
    Row(
        "huge-list-as-description",
        "scenario",
        lambda t: BASE + "description: [" + ", ".join(["1"] * 200_000) + "]\n",
        "bad",
        ("more than 200000 YAML nodes",),
    ),
    Row(
        "list-as-description",
        "scenario",
        lambda t: BASE + "description: [" + ", ".join(["12345"] * 5000) + "]\n",
        "bad",
        ("description must be text, got [12345, 12345",),
    ),
    Row(
        "yaml-1.1-yes-is-a-string",
        "scenario",
        lambda t: _case_line("{control_limits: yes}"),
        "bad",
        ("control_limits must be true or false, got 'yes'",),
    ),
    Row("yaml-1.2-number-1e-3", "scenario", lambda t: _case_line("{lambda_ll: 1e-3, rho: 3e3}"), "ok"),
    # --- scenario files: values -----------------------------------------------------------
    Row(
        "control-rate-1e-6",
        "scenario",
        lambda t: _base(case_control_rate_hz=1e-6),
        "bad",
        ("control_rate_hz", "outside the range [1, 1000]"),
    ),
    Row(
        "plant-step-1e-12",
        "scenario",
        lambda t: _base(case_plant_step_s=1e-12),
        "bad",
        ("plant_step_s", "outside the range [1e-05, 0.1]"),
    ),
    Row(
        "steps-per-run-cap",
        "scenario",
        lambda t: _base(case_time_limit_s=3600.0, case_control_rate_hz=1000.0, case_plant_step_s=0.001),
        "bad",
        ("3.6e+06 control steps exceeds the cap of 1e+06",),
    ),
    Row(
        "gain-1e300",
        "scenario",
        lambda t: _base(case_lambda_v=1e300),
        "bad",
        ("lambda_v", "outside the range"),
    ),
    Row(
        "gain-1e-300",
        "scenario",
        lambda t: _base(case_lambda_l=1e-300),
        "bad",
        ("lambda_l", "outside the range"),
    ),
    Row(
        "gain-as-text",
        "scenario",
        lambda t: _base(case_lambda_v="fast"),
        "bad",
        ("lambda_v must be a finite number, got 'fast'",),
    ),
    Row("gain-nan", "scenario", lambda t: _case_line("{lambda_v: .nan}"), "bad", ("finite number",)),
    Row("goal-1e300", "scenario", lambda t: _base(goal=[1e300, 0.0, 1.0]), "bad", ("beyond 1000 m",)),
    Row(
        "goal-of-two",
        "scenario",
        lambda t: _base(goal=[1.0, 2.0]),
        "bad",
        ("goal must be a list of 3 numbers",),
    ),
    Row(
        "start_q-of-seven",
        "scenario",
        lambda t: _base(start_q=[0.0] * 7),
        "bad",
        ("start_q must be a list of 8",),
    ),
    Row(
        "10001-obstacles",
        "scenario",
        lambda t: _base(
            obstacles=[
                {"type": "sphere", "center": [10.0 + i % 100, 10.0 + i // 100, 1.0], "radius": 0.2}
                for i in range(10_001)
            ]
        ),
        "bad",
        ("10001 obstacles; the limit is 10000",),
    ),
    Row(
        "revolution-not-from-0",
        "scenario",
        lambda t: _base(
            obstacles=[{"type": "revolution", "center": [2.0, 2.0, 0.0], "profile": [[0.1, 0.2], [0.5, 0.1]]}]
        ),
        "bad",
        ("obstacles[0]", "h = 0"),
    ),
    Row(
        "obstacle-type-is-a-list",
        "scenario",
        lambda t: _base(obstacles=[{"type": ["sphere"], "center": [2.0, 2.0, 1.0], "radius": 0.1}]),
        "bad",
        ("obstacles[0]",),
    ),
    Row(
        "safety-zone-1e300", "scenario", lambda t: _base(safety_zone=1e300), "bad", ("must not exceed 100 m",)
    ),
    Row(
        "section-value-out-of-range",
        "scenario",
        lambda t: _base(case_stop={"dwell_s": 100.0}),
        "bad",
        ("stop.dwell_s = 100.0 is outside the range [0, 60]",),
    ),
    Row(
        "section-value-inf",
        "scenario",
        lambda t: _case_line("{tracking: {kp: .inf}}"),
        "bad",
        ("tracking.kp must be a finite number",),
    ),
    Row(
        "unknown-section-key",
        "scenario",
        lambda t: _base(case_stop={"tolerance": 1.0}),
        "bad",
        ("stop: unknown key(s) tolerance",),
    ),
    Row(
        "unknown-robot",
        "scenario",
        lambda t: _base(robot="nonexistent_robot.yaml"),
        "bad",
        ("robot 'nonexistent_robot.yaml' is neither",),
    ),
    Row(
        "robot-file-invalid",
        "scenario",
        lambda t: _base(robot=str(_write(t, "bad_robot.yaml", "colour: red\n")), start_q=None),
        "bad",
        ("robot file", "bad_robot.yaml"),
    ),
    Row("scenario-is-a-directory", "cli", lambda t: ["--scenario", str(t)], "bad", ("Is a directory",)),
    Row(
        "scenario-missing",
        "cli",
        lambda t: ["--scenario", str(t / "none.yaml")],
        "bad",
        ("cannot read scenario",),
    ),
    # --- impossible tasks: rejected before any motion --------------------------------------
    Row(
        "goal-below-reach",
        "scenario",
        lambda t: _base(goal=[3.5, 2.0, 0.05]),
        "rejected",
        ("below the arm's reach", "0.3 m"),
    ),
    Row(
        "goal-above-reach",
        "scenario",
        lambda t: _base(goal=[3.5, 2.0, 10.0]),
        "rejected",
        ("above the arm's reach",),
    ),
    Row(
        "goal-inside-obstacle",
        "scenario",
        lambda t: _base(goal=[0.5, 1.3, 0.7]),
        "rejected",
        ("inside obstacle 1",),
    ),
    Row(
        "start-inside-obstacle",
        "scenario",
        lambda t: _base(start_q=[0.7, 0.4, 1.5707963267948966, 0.0, 0.0, 0.0, 0.5, 0.3]),
        "rejected",
        ("start configuration is inside obstacle 0",),
    ),
    Row(
        "start-beyond-joint-limit",
        "scenario",
        lambda t: _base(start_q=[0.0, 0.0, 1.5707963267948966, 0.0, 0.0, 0.0, 0.25, 0.3]),
        "rejected",
        ("arm_joint2 = 0.25 is below its joint limit 0.5",),
    ),
    # --- command line ---------------------------------------------------------------------
    Row("cli-goal-nan", "cli", lambda t: ["--goal", "nan", "0", "1"], "bad", ("not a finite number",)),
    Row("cli-goal-1e400", "cli", lambda t: ["--goal", "1e400", "0", "1"], "bad", ("not a finite number",)),
    Row("cli-goal-1e300", "cli", lambda t: ["--goal", "1e300", "0", "1"], "bad", ("beyond 1000 m",)),
    Row("cli-goal-two-numbers", "cli", lambda t: ["--goal", "3.5", "2"], "bad", ("expected 3 arguments",)),
    Row(
        "cli-goal-3.5-2-10",
        "cli",
        lambda t: ["--goal", "3.5", "2", "10"],
        "rejected",
        ("above the arm's reach",),
    ),
    Row("cli-unknown-case", "cli", lambda t: ["--case", "sim9"], "bad", ("no case 'sim9'",)),
    Row("cli-unknown-option", "cli", lambda t: ["--speed", "11"], "bad", ("unrecognized arguments",)),
    Row(
        "cli-bag-is-a-directory",
        "cli",
        lambda t: ["--bag", str(_dir(t, "d.mcap"))],
        "bad",
        ("is a directory",),
    ),
    Row(
        "cli-bag-under-a-file",
        "cli",
        lambda t: ["--bag", str(_write(t, "f", "") / "r.mcap")],
        "bad",
        ("is not a directory",),
    ),
    Row(
        "cli-summary-is-a-directory", "cli", lambda t: ["--summary-json", str(t)], "bad", ("is a directory",)
    ),
    # --- mobmanip-plot ----------------------------------------------------------------------
    Row("plot-empty-file", "plot", lambda t: b"", "bad", ("empty file",)),
    Row("plot-text-file", "plot", lambda t: b"just some text\n", "bad", ("not an MCAP file",)),
    Row("plot-magic-only", "plot", lambda t: b"\x89MCAP0\r\n", "bad", ("nothing",)),
    Row("plot-missing-file", "plot", lambda t: t / "none.mcap", "bad", ("no such recording",)),
    Row("plot-directory", "plot", lambda t: _dir(t, "bagdir"), "bad", ("not a rosbag2 bag",)),
    Row("plot-cut-before-first-chunk", "plot", lambda t: _cut(0.001), "bad", ("nothing to read",)),
    Row(
        "plot-outline-every-nan",
        "plot",
        lambda t: [str(REFERENCE_BAG), "--outline-every", "nan"],
        "bad",
        ("--outline-every must be a positive number",),
    ),
    Row(
        "plot-outline-every-text",
        "plot",
        lambda t: [str(REFERENCE_BAG), "--outline-every", "often"],
        "bad",
        ("invalid float value: 'often'",),
    ),
    Row("plot-reference-bag-cut-at-half", "plot", lambda t: _cut(0.5), "salvaged", ("incomplete recording",)),
    # --- mobmanip-replay -------------------------------------------------------------------
    Row("replay-empty-file", "replay", lambda t: b"", "bad", ("empty file",)),
    Row("replay-text-file", "replay", lambda t: b"hello\n", "bad", ("not an MCAP file",)),
    Row(
        "replay-rate-zero",
        "replay",
        lambda t: [str(REFERENCE_BAG), "--rate", "0"],
        "bad",
        ("rate must be positive",),
    ),
    Row(
        "replay-rate-text",
        "replay",
        lambda t: [str(REFERENCE_BAG), "--rate", "fast"],
        "bad",
        ("invalid float value: 'fast'",),
    ),
    Row(
        "replay-reference-bag-cut-at-half",
        "replay",
        lambda t: _cut(0.5),
        "salvaged",
        ("incomplete recording",),
    ),
]


def _dir(tmp: Path, name: str) -> Path:
    path = tmp / name
    path.mkdir()
    return path


def _cut(fraction: float) -> bytes:
    data = REFERENCE_BAG.read_bytes()
    return data[: max(int(len(data) * fraction), 16)]


def test_the_matrix_has_at_least_30_offline_rows_over_every_entry_point():
    assert len(ROWS) >= 30 and len({r.id for r in ROWS}) == len(ROWS)
    assert {r.kind for r in ROWS} == {"scenario", "cli", "plot", "replay"}


def _one_line(err: str, words) -> None:
    lines = [line for line in err.strip().splitlines() if line.strip()]
    assert len(lines) == 1, err[:2000]
    assert "Traceback" not in err and len(lines[0]) <= 600
    for word in words:
        assert word in lines[0], lines[0]


def _run_cli(argv, tmp: Path, capsys):
    bag, summary = tmp / "out" / "run.mcap", tmp / "out" / "summary.json"
    extra = (
        []
        if any(a in argv for a in ("--bag", "--summary-json"))
        else ["--bag", str(bag), "--summary-json", str(summary)]
    )
    start = time.perf_counter()
    code = run.main([*argv, *extra, "--quiet"])
    return code, time.perf_counter() - start, capsys.readouterr().err, bag, summary


#: rows whose input is large by design: PyYAML's constructor alone takes about 1.1 s for the
#: 10,001 obstacles (libyaml parses them in 0.2 s), before the count is refused
SLOW_ROWS_WALL_S = {"10001-obstacles": 4.0}


@pytest.mark.parametrize("row", ROWS, ids=[r.id for r in ROWS])
def test_hostile_input(row: Row, tmp_path, capsys, law):
    if row.make is not None and row.kind in ("plot", "replay") and not REFERENCE_BAG.is_file():
        pytest.skip("reference bag missing")
    if row.kind in ("scenario", "cli"):
        if row.kind == "scenario":
            argv = ["--scenario", str(_write(tmp_path, "scenario.yaml", row.make(tmp_path))), "--case", "c"]
        else:
            argv = row.make(tmp_path)
        if row.expect == "ok":
            assert load_scenario(Path(argv[1])).case("c").lambda_ll == pytest.approx(1e-3)
            return
        code, wall, err, bag, summary = _run_cli(argv, tmp_path, capsys)
        assert wall < SLOW_ROWS_WALL_S.get(row.id, 1.0), f"{wall:.2f} s"
        _one_line(err, row.words)
        if row.expect == "bad":
            assert code == 2
            assert not bag.exists() and not summary.exists()  # nothing that looks like a result
        else:
            assert code == 1 and row.expect == "rejected"
            data = json.loads(summary.read_text())
            assert data["state"] == "rejected" and data["reached"] is False and data["steps"] == 0
            for word in row.words:
                assert word in data["reason"]
        return
    made = row.make(tmp_path)
    if isinstance(made, list):  # arguments
        args = made
    else:
        args = [str(made if isinstance(made, Path) else _write(tmp_path, "input.mcap", made))]
    out = tmp_path / "figures"
    if row.kind == "plot":
        code = plot.main([*args, "--out", str(out)])
        err = capsys.readouterr().err
        if row.expect == "bad":
            assert code == 2 and not out.exists()
            _one_line(err, row.words)
        else:
            assert code == 0 and len(list(out.glob("*.png"))) == len(plot.FIGURE_NAMES)
            assert all(word in err for word in row.words)
        return
    # replay: a process of its own (rclpy)
    options = args[1:] or ["--rate", "1000"]
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "mobmanip_planner.ros.replay_node",
            args[0],
            *options,
            "--wait",
            "0",
            "--linger",
            "0",
            "--topics",
            "/goal",
            "/obstacles",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    err = proc.stderr
    if row.expect == "bad":
        assert proc.returncode == 2
        _one_line(err, row.words)
    else:
        assert proc.returncode == 0 and "Traceback" not in err
        assert all(word in err for word in row.words) and "/goal: 1" in err
