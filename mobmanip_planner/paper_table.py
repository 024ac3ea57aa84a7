"""``python -m mobmanip_planner.paper_table``: every case of the paper's scenario, side by side
with the paper's published numbers (the README's results table).

Runs each case offline (planner + plant), writes ``--out DIR/<case>_summary.json`` and prints a
Markdown table. The paper publishes the task times of simulations 1 and 2 only; the other
columns compare with what its figures show.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from .core.runner import run_case
from .core.io.scenario import load_scenario

PAPER = {
    "sim1": "T = 23.97 s; controls exceed limits (Fig. 4)",
    "sim2": "T = 34.82 s; controls within limits (Fig. 5)",
    "sim3": "succeeds under D(q_dot, t) (Figs. 6b, 8)",
    "sim1_no_avoidance": "collides with 3 cylinders + 2 spheres (Fig. 3b)",
    "galicki": "T ~ sim 2; limits exceeded early; w^r stays below w_max (Figs. 9, 10)",
    "online_scaling": "(beyond the paper)",
}
ACTUATORS = ("u1", "u2", "u3", "u4", "u5")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", type=Path, default=None)
    parser.add_argument("--out", type=Path, default=Path("out/paper"))
    parser.add_argument("--cases", nargs="*", default=list(PAPER))
    args = parser.parse_args(argv)
    scenario = load_scenario(args.scenario)
    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    for name in args.cases:
        summary = run_case(scenario, scenario.case(name))
        (args.out / f"{name}_summary.json").write_text(json.dumps(summary.to_json_dict(), indent=2) + "\n")
        peaks = " ".join(f"{r:.2f}" for r in summary.peak_control_ratio)
        rows.append(
            f"| `{name}` | {summary.state} | {summary.final_time:.1f} | {summary.final_error * 1000:.1f} | "
            f"{peaks} | {summary.manipulability_final:.4f} | {summary.min_clearance:+.3f} | "
            f"{summary.collided_obstacles or '-'} | {summary.clipped_steps} | "
            f"{100 * summary.max_control_jump:.1f} / {100 * summary.control_ripple_rms:.1f} | "
            f"{PAPER.get(name, '')} |"
        )
    print(
        "| case | end state | T [s] | final error [mm] | peak u_i/limit (u1..u5) | final w^r | "
        "min clearance [m] | collided with | clipped periods | control jump / ripple [% of range] | paper |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    print("\n".join(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
