"""mobmanip-sweep (mobmanip_planner/sweep.py): the Wilson interval, the command line (rows to a
file, one summary line per family, a folder of scenario files, bad options, --ray without Ray)
and the bench's figures of a sweep (bench_sweep.py). The engine's own tests: test_batch.py."""

import json
import math
import sys

import pytest
from sweep_jobs import jobs as _jobs
import yaml

from mobmanip_planner import sweep
from mobmanip_planner.core import batch
from mobmanip_planner.core.io import scene_families as sf


@pytest.fixture(scope="module")
def inline_rows():
    return batch.run_jobs(_jobs(), workers=1)


def test_wilson_interval_against_known_values():
    # 10 of 20: (0.2993, 0.7007); 20 of 20: lower n / (n + z^2) = 0.8389; 0 of 10: upper 0.2775
    low, high = sweep.wilson_interval(10, 20)
    assert low == pytest.approx(0.29929, abs=1e-4) and high == pytest.approx(0.70071, abs=1e-4)
    assert sweep.wilson_interval(20, 20)[0] == pytest.approx(20 / (20 + 1.959963984540054**2))
    assert sweep.wilson_interval(20, 20)[1] == 1.0
    assert sweep.wilson_interval(0, 10) == (0.0, pytest.approx(0.27753, abs=1e-4))
    assert all(math.isnan(v) for v in sweep.wilson_interval(0, 0))


def test_without_ray_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    with pytest.raises(RuntimeError, match=r"mobmanip_planner\[ray\]"):
        batch.run_jobs(_jobs(scenes=1), ray_address="auto")
    assert sweep.main(["--family", "between", "--scenes", "1", "--ray", "auto", "--no-progress"]) == 2


def test_command_line_writes_rows_and_one_summary_per_family(tmp_path, capsys, inline_rows):
    out = tmp_path / "rows.jsonl"
    argv = ["--family", "between", "--family", "doorway", "--scenes", "2", "--kinematic"]
    argv += ["--time-limit", "20", "--workers", "1", "--out", str(out), "--no-progress"]
    assert sweep.main(argv) == 0
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    assert rows == inline_rows
    lines = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [line["family"] for line in lines] == ["between", "doorway", "all"]
    keys = {"family", "scenes", "reached_share", "wilson_lower", "false_successes", "T_median", "T_p95"}
    assert all(keys | {"min_clearance"} <= set(line) for line in lines)
    assert lines[-1]["scenes"] == 4


def test_command_line_runs_a_folder_of_scenario_files(tmp_path, capsys):
    folder = tmp_path / "mine"
    folder.mkdir()
    for i in range(2):
        scene = sf.family_scene("between", 9, i)
        (folder / f"s{i}.yaml").write_text(yaml.safe_dump(scene.data))
    out = tmp_path / "rows.jsonl"
    argv = ["--scenarios", str(folder), "--case", "sim2", "--kinematic", "--time-limit", "20"]
    assert sweep.main(argv + ["--workers", "1", "--out", str(out), "--no-progress"]) == 0
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    assert [(r["scene"], r["family"], r["case"]) for r in rows] == [
        ("s0", "mine", "sim2"),
        ("s1", "mine", "sim2"),
    ]
    assert json.loads(capsys.readouterr().out.splitlines()[0])["family"] == "mine"


def test_bad_options_exit_2(capsys):
    assert sweep.main(["--family", "nope", "--no-progress"]) == 2
    assert "unknown family" in capsys.readouterr().err
    assert sweep.family_names(["all"]) == list(sf.ROOM_FAMILIES)
    assert sweep.family_names(["dense,between", "dense"]) == ["dense", "between"]


def test_bench_figures_of_a_sweep_name_every_family():
    from mobmanip_planner import bench_sweep

    rows = []
    for i, family in enumerate(sf.ROOM_FAMILIES):
        for reached in (True, False):
            rows.append(
                {"family": family, "case": "sweep", "state": "reached" if reached else "stuck"}
                | {"reached": reached, "false_success": False, "final_time": 10.0 + i, "min_clearance": 0.2}
            )
    figures = {f["name"]: f for f in bench_sweep.sweep_figures(rows)}
    assert figures["rooms_sweep_scenes"]["value"] == 12
    assert figures["rooms_sweep_reached_share"]["value"] == 0.5
    assert figures["rooms_sweep_wilson_lower"]["value"] == pytest.approx(sweep.wilson_interval(6, 12)[0])
    assert figures["rooms_sweep_false_successes"]["value"] == 0
    assert figures["rooms_sweep_min_surface_clearance_m"]["value"] == 0.2
    for family in sf.ROOM_FAMILIES:
        assert figures[f"rooms_sweep_{family}_reached_share"]["value"] == 0.5
        assert figures[f"rooms_sweep_{family}_reached_share"]["failures"] == {"stuck": 1}
