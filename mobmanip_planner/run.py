"""``mobmanip-run``: one offline run of a scenario case, recorded to MCAP, with a summary.

Planner and simulated plant run in one process in simulated time (no DDS). Exit status 0
when the goal was reached, 1 when the run ended otherwise (stuck, fault, time limit),
2 for bad input (scenario file, case name, arguments).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from .core.planning.planner import STATE_LEVEL, status_values
from .core.assemble import paper_robot_law
from .core.runner import RunObserver, run_case
from .core.io.scenario import ScenarioError, default_scenario_path, load_scenario

STATUS_PERIOD_S = 0.1      # /planner/status and /planner/robot_markers are recorded at 10 Hz


class BagObserver(RunObserver):
    """Records a run on the contract's topics (message stamps in simulated time)."""

    def __init__(self, path: Path):
        from .recording.mcap_io import RunRecorder

        super().__init__(on_start=self.start, on_step=self.step, on_end=self.end)
        self.path = path
        self.recorder = RunRecorder(path)
        self._next_status_t = 0.0
        self._last_state = None

    def start(self, scenario, case, planner):
        from .visual.markers import obstacle_markers

        self.scenario, self.planner, self.law = scenario, planner, planner.law
        self.model = planner.model
        self.names = list(self.model.joint_names)
        self._effort_pad = np.zeros(self.model.n - len(self.model.actuator_names))
        self.frame = scenario.world_frame
        self.recorder.point("/goal", 0.0, scenario.goal, frame_id=self.frame)
        self._obstacle_markers = obstacle_markers(scenario.obstacles, scenario.safety_zone, frame_id=self.frame)
        self.recorder.markers("/obstacles", 0.0, self._obstacle_markers)

    def step(self, command, q, q_dot):
        from .visual.markers import robot_markers

        rec, t = self.recorder, command.t_s
        rec.joint_state("/joint_states", t, self.names, q, q_dot)
        rec.joint_state("/planner/reference", t, self.names, command.q_ref, command.q_dot_ref,
                        np.concatenate([self._effort_pad, command.u]))
        rec.float64_array("/effort_controller/commands", t, command.u)
        if t >= self._next_status_t or command.state != self._last_state:
            rec.status("/planner/status", t, STATE_LEVEL[command.state], "mobmanip_planner", command.state,
                       status_values(command, self.scenario.goal))
            rec.markers("/planner/robot_markers", t, robot_markers(
                self.law, q, self.scenario.goal, self.scenario.obstacles, self.scenario.safety_zone, frame_id=self.frame))
            self._next_status_t = t + STATUS_PERIOD_S
            self._last_state = command.state

    def end(self, summary):
        self.recorder.close()


class ProgressObserver(RunObserver):
    """A progress bar on a terminal (simulated time against the time limit), log lines otherwise."""

    def __init__(self, time_limit_s: float, stream=sys.stderr):
        super().__init__(on_step=self.step, on_end=self.end)
        self.stream = stream
        self.time_limit_s = time_limit_s
        self.interactive = hasattr(stream, "isatty") and stream.isatty()
        self.bar = None
        self._next_log_t = 0.0
        if self.interactive:
            from tqdm import tqdm

            self.bar = tqdm(total=round(time_limit_s, 2), unit="s sim", file=stream, leave=False,
                            bar_format="{l_bar}{bar}| {n:.1f}/{total:.0f} s sim {postfix}")

    def step(self, command, q, q_dot):
        if self.bar is not None:
            if int(command.t_s * 100) % 10 == 0:
                self.bar.n = round(command.t_s, 2)
                self.bar.set_postfix_str(f"error {command.error_norm:.3f} m, {command.state}", refresh=True)
        elif command.t_s >= self._next_log_t:
            print(f"t = {command.t_s:6.1f} s  error {command.error_norm:.4f} m  state {command.state}",
                  file=self.stream, flush=True)
            self._next_log_t += 5.0

    def end(self, summary):
        if self.bar is not None:
            self.bar.close()


def combine(observers: list[RunObserver]) -> RunObserver:
    return RunObserver(
        on_start=lambda *a: [o.on_start(*a) for o in observers],
        on_step=lambda *a: [o.on_step(*a) for o in observers],
        on_end=lambda *a: [o.on_end(*a) for o in observers],
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="mobmanip-run", description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", type=Path, default=None,
                        help=f"scenario YAML (default: the paper's, {default_scenario_path()})")
    parser.add_argument("--case", default="sim2", help="case name in the scenario (default: sim2)")
    parser.add_argument("--goal", type=float, nargs=3, metavar=("X", "Y", "Z"),
                        help="override the scenario's goal (world frame, m)")
    parser.add_argument("--bag", type=Path, default=None, help="record the run to this .mcap file")
    parser.add_argument("--summary-json", type=Path, default=None, help="write the summary as JSON here")
    parser.add_argument("--quiet", action="store_true", help="no progress output")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        scenario = load_scenario(args.scenario)
        if args.goal is not None:
            scenario = scenario.with_goal(args.goal)
        case = scenario.case(args.case)
        if args.bag is not None and args.bag.suffix != ".mcap":
            raise ScenarioError(f"--bag {args.bag}: the recording must be a .mcap file")
    except ScenarioError as exc:
        print(f"mobmanip-run: {exc}", file=sys.stderr)
        return 2
    observers = []
    if args.bag is not None:
        observers.append(BagObserver(args.bag))
    if not args.quiet:
        observers.append(ProgressObserver(case.time_limit_s))
    paper_robot_law()  # build (or load) the generated code before the clock starts
    summary = run_case(scenario, case, observer=combine(observers))
    if args.bag is not None:
        summary.bag = str(args.bag)
    if not args.quiet:
        print(summary.text())
    if args.summary_json is not None:
        args.summary_json.parent.mkdir(parents=True, exist_ok=True)
        args.summary_json.write_text(json.dumps(summary.to_json_dict(), indent=2) + "\n")
    return 0 if summary.reached else 1


if __name__ == "__main__":
    sys.exit(main())
