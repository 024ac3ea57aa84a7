"""core/batch.py, the engine of mobmanip-sweep and of the gain search: the same rows with 1 and 2
workers and on Ray's local mode, sorted rows with the contract's fields, error rows (a run that
raises, a bad scenario in a worker), the false-success rule, skipped box scenes. Runs are short:
few scenes, the kinematic plant, a 20 s time limit."""

import json
from types import SimpleNamespace

import pytest
from sweep_jobs import FAST
from sweep_jobs import jobs as _jobs

from mobmanip_planner import sweep
from mobmanip_planner.core import batch
from mobmanip_planner.core.io import scene_families as sf


@pytest.fixture(scope="module")
def inline_rows():
    return batch.run_jobs(_jobs(), workers=1)


def test_rows_are_sorted_and_carry_the_contract_fields(inline_rows):
    assert [r["scene"] for r in inline_rows] == [
        "between-0-0000",
        "between-0-0001",
        "doorway-0-0000",
        "doorway-0-0001",
    ]
    for row in inline_rows:
        for key in (
            "scene",
            "family",
            "seed",
            "state",
            "reached",
            "final_time",
            "final_error",
            "min_clearance",
            "max_control_ratio",
            "false_success",
        ):
            assert key in row
        json.dumps(row, allow_nan=False)


def test_two_workers_give_the_same_rows(inline_rows):
    """Spawned workers, jobs finishing in any order: the same rows, in the same order."""
    jobs = _jobs()
    assert batch.run_jobs(list(reversed(jobs)), workers=2) == inline_rows


def test_ray_local_mode_gives_the_same_rows(inline_rows):
    ray = pytest.importorskip("ray", reason="Ray is the optional extra mobmanip_planner[ray]")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        assert batch.run_jobs(_jobs(), ray_address="local") == inline_rows
    finally:
        ray.shutdown()


def test_a_run_that_raises_is_an_error_row_and_not_reached(monkeypatch):
    def boom(scenario, case, law=None, kinematic=False):
        raise FloatingPointError("the plant diverged")

    monkeypatch.setattr(batch, "run_case", boom)
    rows = batch.run_jobs(_jobs(("between",), scenes=2), workers=1)
    assert [r["state"] for r in rows] == ["error", "error"]
    assert all(r["reason"] == "FloatingPointError: the plant diverged" and not r["reached"] for r in rows)
    line = sweep.summarize(rows, "between")
    assert line["errors"] == 2 and line["reached_share"] == 0.0 and line["scenes"] == 2


def test_a_bad_scenario_in_a_worker_is_an_error_row(tmp_path):
    jobs = [
        batch.Job(
            ("a", 0), str(tmp_path / "missing.yaml"), "sweep", info={"scene": "missing", "family": "a"}
        ),
        batch.Job(("a", 1), {"goal": [1, 2]}, "sweep", info={"scene": "bad", "family": "a"}),
    ]
    rows = batch.run_jobs(jobs, workers=2)
    assert [r["state"] for r in rows] == ["error", "error"]
    assert "missing.yaml" in rows[0]["reason"] and "goal" in rows[1]["reason"]


def test_false_success_rule():
    def summary(**values):
        base = dict(reached=True, final_error=0.002, min_clearance=0.2, max_control_ratio=1.0)
        return SimpleNamespace(**{**base, **values}, max_joint_limit_violation=0.0)

    assert batch.judged(summary()) == (True, False)
    assert batch.judged(summary(final_error=0.011)) == (False, True)
    assert batch.judged(summary(min_clearance=0.0)) == (False, True)
    assert batch.judged(summary(max_control_ratio=1.01)) == (False, True)
    assert batch.judged(summary(reached=False, final_error=0.5)) == (False, False)
    rows = [
        {"family": "f", "case": "c", "state": "reached", "reached": True, "false_success": True},
        {"family": "f", "case": "c", "state": "reached", "reached": True, "false_success": False},
    ]
    for row in rows:
        row.update(final_time=5.0, min_clearance=0.1)
    line = sweep.summarize(rows, "f")
    assert line["false_successes"] == 1 and line["reached_share"] == 0.5


def test_scenes_with_boxes_are_skipped_until_boxes_are_read():
    rows = batch.run_jobs(sweep.family_jobs(["shelf"], 1, 0, ["sweep"], **FAST), workers=1)
    if sf.boxes_supported():
        assert rows[0]["state"] != "skipped"
    else:
        assert rows[0]["state"] == "skipped" and "box" in rows[0]["reason"]
        assert sweep.summarize(rows, "shelf")["scenes"] == 0


def test_case_sweep_of_a_scenario_without_one_is_online_scaling_with_disturbance_and_noise(tmp_path):
    from mobmanip_planner.core.io.scenario import parse_scenario

    plain = parse_scenario({"goal": [2.0, 1.0, 0.8]})  # the built-in cases: no `sweep`
    case = batch.case_of(plain, "sweep")
    builtin = plain.case("online_scaling")
    assert case.name == "sweep" and case.online_scaling and case.control_limits
    assert case.disturbance and case.noise and case.time_limit_s == 90.0
    assert (case.lambda_v, case.lambda_l) == (builtin.lambda_v, builtin.lambda_l)
    assert batch.case_of(plain, "sim2") == plain.case("sim2")
    row = batch.run_job(batch.Job(("x",), {"goal": [2.0, 1.0, 0.8]}, "no_such_case", info={"scene": "x"}))
    assert row["state"] == "error" and "no_such_case" in row["reason"]
