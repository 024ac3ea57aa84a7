"""The benchmark entry point: ``python -m mobmanip_planner.bench --quick`` prints JSON figures."""

import contextlib
import io
import json
import math

from mobmanip_planner import bench, bench_topp


def test_quick_bench_prints_json_figures():
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        assert bench.main(["--quick"]) == 0
    lines = [line for line in buffer.getvalue().splitlines() if line.strip()]
    assert lines, "the bench printed nothing"
    records = [json.loads(line) for line in lines]  # every line is one JSON object
    for record in records:
        assert isinstance(record, dict)
        assert {"name", "value", "unit"} <= record.keys(), record
        assert isinstance(record["name"], str) and isinstance(record["unit"], str)
        assert isinstance(record["value"], float), record
    law = [r for r in records if "law" in r["name"] and r["unit"] == "us" and "error" not in r]
    assert law, "no law timing in microseconds"
    assert all(math.isfinite(r["value"]) and r["value"] > 0 for r in law), law
    names = {r["name"] for r in records}
    assert {"law_free_us", "law_obstacles_us"} <= names


def test_only_selects_a_group():
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        bench.main(["--quick", "--only", "law_free"])
    names = [json.loads(line)["name"] for line in buffer.getvalue().splitlines() if line.strip()]
    assert "law_free_us" in names and "law_obstacles_us" not in names


def test_clean_path_drops_blown_up_tail():
    import numpy as np

    path = np.zeros((5, 8))
    path[:, 3] = np.arange(5) * 0.01
    path[4] = 1e9
    assert len(bench_topp.clean_path(path)) == 4
    path[3, 0] = np.nan
    assert len(bench_topp.clean_path(path)) == 3


def _records(args):
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        assert bench.main(args) == 0
    return {
        r["name"]: r for r in (json.loads(line) for line in buffer.getvalue().splitlines() if line.strip())
    }


def test_quick_clutter_sweep_reaches_its_scenes_and_never_claims_a_false_success():
    """The sweep's figures come from measured states; an exception would be an "error" record."""
    from mobmanip_planner import bench_planning

    figures = {}
    bench_planning.bench_clutter_sweep(True, lambda name, value, unit, **extra: figures.update({name: value}))
    assert figures["clutter_sweep_scenes"] == 4
    assert figures["clutter_sweep_false_successes"] == 0
    assert figures["clutter_sweep_reached_share"] >= 0.75
    assert figures["clutter_sweep_min_clearance_m"] > 0.0


def test_route_search_figure_is_measured_not_swallowed():
    records = _records(["--quick", "--only", "route_search"])
    assert "error" not in records["route_search_ms"] and records["route_search_ms"]["value"] > 0
