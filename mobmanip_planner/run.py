"""``mobmanip-run``: one offline run of a scenario case, recorded to MCAP, with a summary.

Planner and simulated plant run in one process in simulated time (no DDS). Exit status:

* 0 the goal was reached;
* 1 the run ended otherwise (``stuck``, ``fault``, ``rejected``, time limit);
* 2 bad input (scenario file, case name, arguments, output paths): one line on stderr,
  nothing written;
* 130 interrupted (SIGINT or SIGTERM): the recording is closed with its summary and the
  summary JSON says ``state: interrupted``.

Every output path is checked before the run starts. Whatever ends the run (the end, an
error, a signal), the MCAP file is closed readable and the summary JSON is written.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import signal
import sys
import time
from pathlib import Path

import numpy as np

from .core.base.errors import InputError
from .core.io.case_sections import PLANT_ENGINES
from .core.io.scenario import default_scenario_path, load_scenario, obstacle_set, one_line
from .core.model.robots import urdf_root_link
from .core.planning.command import STATE_LEVEL
from .core.planning.feasibility import check_goal, check_start

STATUS_PERIOD_S = 0.1  # /planner/status and /planner/robot_markers are recorded at 10 Hz
INTERRUPTED = "interrupted"
EXIT_REACHED, EXIT_NOT_REACHED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
#: DiagnosticStatus level of a recorded state (``command.STATE_LEVEL``; an interruption warns)
LEVEL = {**STATE_LEVEL, INTERRUPTED: 1}


class Interrupted(BaseException):
    """SIGINT or SIGTERM during a run (raised at the next control step, or at once on a second signal)."""


def _text(state) -> str:
    """A state as its contract string (the planner's states may be an Enum)."""
    return str(getattr(state, "value", state))


def robot_description(scenario, model) -> str | None:
    """The robot's URDF for ``/robot_description`` (``core/model/robots.robot_urdf``: the robot
    file's URDF, or the paper robot's generated one); None when none is available."""
    try:
        from .core.model.robots import robot_urdf

        text = robot_urdf(model)
    except Exception:  # noqa: BLE001 - no description: the topic is left out, the run goes on
        text = None
    return text if isinstance(text, str) and text else None


def base_transform(q) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
    """world -> base_link of the planar base pose (x_c, y_c, theta): translation and quaternion."""
    x, y, theta = float(q[0]), float(q[1]), float(q[2])
    return (x, y, 0.0), (0.0, 0.0, math.sin(theta / 2), math.cos(theta / 2))


class BagObserver:
    """Records a run on the contract's topics (message stamps in simulated time).

    ``/tf`` holds ``world`` -> the URDF's root link (``base_link`` for the paper robot) at the
    measured base pose of every control step.

    ``prepare`` writes what is known before the run (``/robot_description``, ``/goal``,
    ``/obstacles``); ``step`` the state, reference, commands and ``/tf`` of every control
    step and ``/planner/status`` + ``/planner/robot_markers`` at 10 Hz; ``finish`` the last
    status and closes the file (also after an error or a signal).
    """

    def __init__(self, path: Path):
        from .recording.mcap_io import RunRecorder

        self.path = path
        self.recorder = RunRecorder(path)
        self._next_status_t = 0.0
        self._last_state = None
        self.scenario = self.law = None

    def prepare(self, scenario, model) -> None:
        from .visual.markers import obstacle_markers

        self.scenario = scenario
        self.frame = scenario.world_frame
        self.names = list(model.joint_names)
        self._effort_pad = np.zeros(model.n - len(model.actuator_names))
        urdf = robot_description(scenario, model)
        if urdf:
            self.recorder.string("/robot_description", 0.0, urdf)
        self.base_frame = urdf_root_link(urdf)
        self.recorder.point("/goal", 0.0, scenario.goal, frame_id=self.frame)
        self.recorder.markers(
            "/obstacles", 0.0, obstacle_markers(scenario.obstacles, scenario.safety_zone, frame_id=self.frame)
        )

    def start(self, scenario, case, planner) -> None:
        self.planner, self.law = planner, planner.law

    def obstacles(self, t_s: float, specs) -> None:
        """A changed obstacle set (scenario ``events``), as the whole new array."""
        from .visual.markers import obstacle_markers

        zone = self.scenario.safety_zone
        self.recorder.markers(
            "/obstacles", t_s, obstacle_markers(specs, zone, frame_id=self.frame, replace=True)
        )

    def step(self, command, q, q_dot) -> None:
        from .core.planning.command import status_values
        from .visual.robot_markers import robot_markers

        rec, t = self.recorder, command.t_s
        rec.joint_state("/joint_states", t, self.names, q, q_dot)
        xyz, quat = base_transform(q)
        rec.tf("/tf", t, [(self.frame, self.base_frame, xyz, quat)])
        rec.joint_state(
            "/planner/reference",
            t,
            self.names,
            command.q_ref,
            command.q_dot_ref,
            np.concatenate([self._effort_pad, command.u]),
        )
        rec.float64_array("/effort_controller/commands", t, command.u)
        state = _text(command.state)
        if t >= self._next_status_t or state != self._last_state:
            rec.status(
                "/planner/status",
                t,
                LEVEL.get(state, 2),
                "mobmanip_planner",
                state,
                status_values(command, self.scenario.goal),
            )
            rec.markers(
                "/planner/robot_markers",
                t,
                robot_markers(
                    self.law,
                    q,
                    self.scenario.goal,
                    self.scenario.obstacles,
                    self.scenario.safety_zone,
                    frame_id=self.frame,
                ),
            )
            self._next_status_t = t + STATUS_PERIOD_S
            self._last_state = state

    def finish(self, t_s: float, state: str, reason: str) -> None:
        """The final ``/planner/status`` (when it is not the last one recorded) and close."""
        try:
            if self.scenario is not None and state != self._last_state:
                goal = self.scenario.goal
                self.recorder.status(
                    "/planner/status",
                    max(t_s, 0.0),
                    LEVEL.get(state, 2),
                    "mobmanip_planner",
                    state,
                    {
                        "state": state,
                        "goal_x": f"{goal[0]:.6f}",
                        "goal_y": f"{goal[1]:.6f}",
                        "goal_z": f"{goal[2]:.6f}",
                        "reason": reason,
                    },
                )
        finally:
            self.recorder.close()


class ProgressObserver:
    """A progress bar on a terminal (simulated time against the time limit), log lines otherwise."""

    def __init__(self, time_limit_s: float, stream=sys.stderr):
        self.stream = stream
        self.time_limit_s = time_limit_s
        self.interactive = hasattr(stream, "isatty") and stream.isatty()
        self.bar = None
        self._next_log_t = 0.0
        if self.interactive:
            from tqdm import tqdm

            self.bar = tqdm(
                total=round(time_limit_s, 2),
                unit="s sim",
                file=stream,
                leave=False,
                bar_format="{l_bar}{bar}| {n:.1f}/{total:.0f} s sim {postfix}",
            )

    def step(self, command, q, q_dot):
        if self.bar is not None:
            if int(command.t_s * 100) % 10 == 0:
                self.bar.n = round(command.t_s, 2)
                self.bar.set_postfix_str(f"error {command.error_norm:.3f} m, {command.state}", refresh=True)
        elif command.t_s >= self._next_log_t:
            print(
                f"t = {command.t_s:6.1f} s  error {command.error_norm:.4f} m  state {command.state}",
                file=self.stream,
                flush=True,
            )
            self._next_log_t += 5.0

    def close(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None


class RunTracker:
    """The last step seen (for the summary of a run that did not finish) and the signal check."""

    def __init__(self):
        self.t_s = 0.0
        self.steps = 0
        self.q = None
        self.command = None
        self.stop_requested = ""

    def step(self, command, q, q_dot):
        self.t_s, self.q, self.command = command.t_s, np.array(q, dtype=float), command
        self.steps += 1
        if self.stop_requested:
            raise Interrupted(self.stop_requested)


def _observer(bag: BagObserver | None, progress: ProgressObserver | None, tracker: RunTracker):
    from .core.runner import RunObserver

    steppers = [o.step for o in (bag, progress) if o is not None] + [tracker.step]

    def on_step(command, q, q_dot):
        for step in steppers:
            step(command, q, q_dot)

    def on_start(scenario, case, planner):
        if bag is not None:
            bag.start(scenario, case, planner)

    def on_obstacles(t_s, specs):
        if bag is not None:
            bag.obstacles(t_s, specs)

    return RunObserver(on_start=on_start, on_step=on_step, on_obstacles=on_obstacles)


class _OneLineParser(argparse.ArgumentParser):
    """argparse with one line (no usage block) and exit 2 for a bad argument."""

    def error(self, message):
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: {one_line(message)} (see --help)\n")


def _finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text[:40]!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: {text[:40]!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = _OneLineParser(prog="mobmanip-run", description=__doc__.splitlines()[0])
    parser.add_argument(
        "--scenario",
        type=Path,
        default=None,
        help=f"scenario YAML (default: the paper's, {default_scenario_path()})",
    )
    parser.add_argument("--case", default="sim2", help="case name in the scenario (default: sim2)")
    parser.add_argument(
        "--goal",
        type=_finite_float,
        nargs=3,
        metavar=("X", "Y", "Z"),
        help="override the scenario's goal (world frame, m)",
    )
    parser.add_argument(
        "--engine",
        choices=PLANT_ENGINES,
        default=None,
        help="plant engine: builtin (the hand-written (8)) or mujoco; default: the case's plant.engine",
    )
    parser.add_argument("--bag", type=Path, default=None, help="record the run to this .mcap file")
    parser.add_argument("--summary-json", type=Path, default=None, help="write the summary as JSON here")
    parser.add_argument("--quiet", action="store_true", help="no progress output")
    return parser


def check_output_path(path: Path, option: str, suffix: str | None = None) -> None:
    """An output file that can be written: not a directory, in a folder that exists (or can be
    made) and is writable. Raises :class:`InputError` with one line."""
    if suffix is not None and path.suffix != suffix:
        raise InputError(f"{option} {path}: the file must end in '{suffix}'")
    if path.is_dir():
        raise InputError(f"{option} {path}: is a directory, not a file")
    if path.exists() and not os.access(path, os.W_OK):
        raise InputError(f"{option} {path}: the file exists and is not writable")
    parent = path.absolute().parent
    ancestor = parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise InputError(f"{option} {path}: {ancestor} is not a directory")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise InputError(f"{option} {path}: cannot write in {ancestor}")


def _prepare(args):
    """Everything that can be checked before the run: scenario, case, goal, output paths."""
    scenario = load_scenario(args.scenario)
    if args.goal is not None:
        scenario = scenario.with_goal(args.goal)
    case = scenario.case(args.case)
    if args.engine is not None:
        case = dataclasses.replace(case, plant_engine=args.engine)
    if args.bag is not None:
        check_output_path(args.bag, "--bag", ".mcap")
    if args.summary_json is not None:
        check_output_path(args.summary_json, "--summary-json")
        if args.bag is not None and args.summary_json.absolute() == args.bag.absolute():
            raise InputError(f"--summary-json {args.summary_json}: the same file as --bag")
    return scenario, case


def _unfinished_json(scenario, case, law, tracker: RunTracker, state: str, reason: str, wall_s: float):
    """The contract's summary of a run that ended early (signal, error, rejection): what is known,
    null for the statistics only a finished run has (``runner.unfinished_summary``)."""
    from .core.runner import unfinished_summary

    if law is None:  # the robot's law was never built: only the task is known
        known = {"reached": False, "state": state, "reason": reason, "case": case.name}
        return {**known, "scenario": scenario.source, "goal": list(scenario.goal), "wall_time_s": wall_s}
    summary = unfinished_summary(
        scenario, case, law, tracker.q, state, reason, tracker.t_s, tracker.steps, wall_s
    )
    return summary.to_json_dict()


def _write_json(path: Path, data: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2) + "\n")


def _start_configuration(scenario, model) -> np.ndarray:
    return np.array(scenario.start_configuration(model), dtype=float)


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # --help (0) or a bad argument (2, one line printed)
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    try:
        scenario, case = _prepare(args)
    except InputError as exc:
        print(f"mobmanip-run: {one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("mobmanip-run: interrupted before the run started", file=sys.stderr)
        return EXIT_INTERRUPTED

    tracker = RunTracker()
    handlers = {}

    def on_signal(signum, frame):
        name = signal.Signals(signum).name
        if tracker.stop_requested:  # a second signal: stop at once
            raise Interrupted(name)
        tracker.stop_requested = name

    for sig in (signal.SIGINT, signal.SIGTERM):
        handlers[sig] = signal.signal(sig, on_signal)
    bag = progress = law = bad_robot = None
    wall_start = time.perf_counter()
    state, reason, summary = "fault", "", None
    try:
        from .core.assemble import law_of

        law = law_of(scenario)  # build (or load) the generated code before the clock starts
        if args.bag is not None:
            bag = BagObserver(args.bag)
            bag.prepare(scenario, law.model)
        obstacles = (
            obstacle_set(scenario.obstacles, scenario.safety_zone, scenario.delta, case.rho)
            if scenario.obstacles
            else None
        )
        # feasibility up front: an impossible task is rejected before any motion
        q0 = _start_configuration(scenario, law.model)
        rejection = check_start(law, q0, obstacles) or check_goal(law, scenario.goal, obstacles)
        if rejection:
            state, reason = "rejected", rejection
        else:
            from .core.runner import run_case

            if not args.quiet:
                progress = ProgressObserver(case.time_limit_s)
            summary = run_case(scenario, case, observer=_observer(bag, progress, tracker), law=law)
            state, reason = _text(summary.state), summary.reason
    except (Interrupted, KeyboardInterrupt) as exc:
        state, reason = INTERRUPTED, f"{exc.args[0] if exc.args else 'SIGINT'} at t = {tracker.t_s:.2f} s"
    except InputError as exc:
        if law is not None:  # bad input found during the run: a fault of the run
            state, reason = "fault", one_line(exc, 300)
        else:  # the robot itself (robot file): bad input, nothing written
            bad_robot = one_line(exc)
    except Exception as exc:  # noqa: BLE001 - an error mid-run still finishes the files
        state, reason = "fault", f"{type(exc).__name__}: {one_line(exc, 300)}"
    finally:
        for sig in handlers:  # no signal may interrupt the closing of the files
            signal.signal(sig, signal.SIG_IGN)
        if progress is not None:
            progress.close()
        if bag is not None:
            try:
                bag.finish(tracker.t_s, state, reason)
            except Exception as exc:  # noqa: BLE001 - e.g. the disk is full: say so, keep the summary
                print(
                    f"mobmanip-run: the recording {args.bag} could not be closed: {one_line(exc, 200)}",
                    file=sys.stderr,
                )
    wall = time.perf_counter() - wall_start
    if bad_robot is not None:
        for sig, handler in handlers.items():
            signal.signal(sig, handler)
        print(f"mobmanip-run: {bad_robot}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if summary is not None:
        if args.bag is not None:
            summary.bag = str(args.bag)
        data = summary.to_json_dict()
        if not args.quiet:
            print(summary.text())
    else:
        data = _unfinished_json(scenario, case, law, tracker, state, reason, wall)
        if args.bag is not None:
            data["bag"] = str(args.bag)
        print(f"mobmanip-run: case {case.name}: {state}: {reason}", file=sys.stderr)
    if args.summary_json is not None:
        try:
            _write_json(args.summary_json, data)
        except OSError as exc:
            print(f"mobmanip-run: cannot write {args.summary_json}: {exc.strerror or exc}", file=sys.stderr)
            state = state if state == INTERRUPTED else "fault"
            data["reached"] = False
    for sig, handler in handlers.items():
        signal.signal(sig, handler)
    if state == INTERRUPTED:
        return EXIT_INTERRUPTED
    return EXIT_REACHED if data.get("reached") else EXIT_NOT_REACHED


if __name__ == "__main__":
    sys.exit(main())
