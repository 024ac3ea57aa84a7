"""core/gain_search.py: the paper's procedure for the largest constant time scale c of the gains
(Sec. 3.3, simulation 2): bisection over whole offline plans, against a known threshold and on
the obstacle-free task."""

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from mobmanip_planner.core import batch, gain_search
from mobmanip_planner.core.gain_search import largest_constant_scale
from mobmanip_planner.core.io.scenario import load_scenario
from mobmanip_planner.core.runner import run_case


@pytest.fixture(scope="module")
def free_space(config_dir):
    return load_scenario(config_dir / "free_space_scenario.yaml")


@pytest.fixture
def fake_runs(monkeypatch, free_space):
    """run_case replaced by a peak control ratio known in closed form, ``peak(c)``; records the trials."""
    trials = []

    def install(peak, reached=lambda c: True):
        nominal = free_space.case("sim1")

        def run(scenario, case, law=None, kinematic=False):
            c = case.lambda_v / nominal.lambda_v
            trials.append(SimpleNamespace(c=c, case=case, law=law, kinematic=kinematic))
            return SimpleNamespace(reached=reached(c), max_control_ratio=peak(c))

        monkeypatch.setattr(batch, "run_case", run)  # the engine's runs (inline: one worker)
        return nominal

    install.trials = trials
    return install


def test_bisection_finds_the_threshold_from_below(free_space, fake_runs):
    """peak(c) = 2 c^2 keeps the limits up to c* = 1/sqrt(2)."""
    case = fake_runs(lambda c: 2 * c * c)
    c, peak = largest_constant_scale(free_space, case, tolerance=0.01, law="the law")
    c_star = 1 / np.sqrt(2)
    assert c_star - 0.01 <= c <= c_star and peak == pytest.approx(2 * c * c) and peak <= 1.0
    # log2(1 / 0.01) = 7 halvings and one trial at c = 1 (the answer's peak is its trial's)
    assert len(fake_runs.trials) == 8


def test_each_trial_is_a_kinematic_plan_with_time_scaled_gains_and_no_limits(free_space, fake_runs):
    case = fake_runs(lambda c: 2 * c * c)
    case = replace(case, control_limits=True, online_scaling=True)
    largest_constant_scale(free_space, case, tolerance=0.05, law="the law")
    for trial in fake_runs.trials:
        # (31): lambda_v scales with c, lambda_l with c^2; lambda_ll is not a gain of (14)'s time scale
        assert trial.case.lambda_l == pytest.approx(case.lambda_l * trial.c**2)
        assert trial.case.lambda_ll == case.lambda_ll
        assert trial.case.control_limits is False and trial.case.online_scaling is False
        assert trial.kinematic is True and trial.law == "the law"
    assert sorted({round(t.c, 6) for t in fake_runs.trials})[-1] == 1.0


def test_gains_within_the_limits_at_c_1_are_kept(free_space, fake_runs):
    case = fake_runs(lambda c: 0.8 * c)
    assert largest_constant_scale(free_space, case) == (1.0, pytest.approx(0.8))


def test_a_trial_that_does_not_reach_counts_as_a_violation(free_space, fake_runs):
    """Below c = 0.3 the plan no longer reaches: such trials count as beyond the limits."""
    case = fake_runs(lambda c: 2 * c * c, reached=lambda c: c > 0.3)
    c, _ = largest_constant_scale(free_space, case, tolerance=0.01)
    assert 1 / np.sqrt(2) - 0.01 <= c <= 1 / np.sqrt(2)
    case = fake_runs(lambda c: 0.1, reached=lambda c: False)
    assert largest_constant_scale(free_space, case, tolerance=0.05) == (0.0, float("inf"))


def test_no_scale_within_the_limits_gives_zero_and_inf(free_space, fake_runs):
    """E.g. an obstacle push of (21) alone beyond the limits, whatever the gains."""
    case = fake_runs(lambda c: 1.5 + c)
    assert largest_constant_scale(free_space, case, tolerance=0.05) == (0.0, float("inf"))
    assert all(t.c > 0 for t in fake_runs.trials)


def test_no_scale_within_the_limits_at_the_default_tolerance(free_space, fake_runs):
    case = fake_runs(lambda c: 1.5 + c)
    assert largest_constant_scale(free_space, case) == (0.0, float("inf"))


def test_paper_procedure_on_the_obstacle_free_task_gives_the_documented_c(free_space):
    """config/paper_scenario.yaml: the procedure gives c = 0.469 for the sim-1 gains on the
    obstacle-free task. Whole kinematic plans at 20 Hz (the peak of (29) is at the start of the
    motion, the same at 100 Hz): at c the planned controls keep the limits, at c + 0.03 they
    do not."""
    case = replace(free_space.case("sim1"), control_rate_hz=20.0)
    c, peak = largest_constant_scale(free_space, case, tolerance=0.02)
    assert c == pytest.approx(0.469, abs=0.01) and peak <= 1.0
    above = replace(case, lambda_v=case.lambda_v * (c + 0.03), lambda_l=case.lambda_l * (c + 0.03) ** 2)
    assert run_case(free_space, above, kinematic=True).max_control_ratio > 1.0


def test_rounds_of_k_trials_shrink_the_bracket_k_plus_1_times(free_space, fake_runs):
    """With workers = 3 each round runs three scales (inline here: the fake runs stay in this
    process) and keeps a quarter of the bracket; the answer is the same threshold."""
    case = fake_runs(lambda c: 2 * c * c)
    calls = []
    real = batch.run_jobs

    def counted(jobs, **options):
        calls.append(len(jobs))
        return real(jobs, **{**options, "workers": 1})

    gain_search.batch.run_jobs, saved = counted, batch.run_jobs
    try:
        c, peak = largest_constant_scale(free_space, case, tolerance=0.01, workers=3)
    finally:
        gain_search.batch.run_jobs = saved
    assert 1 / np.sqrt(2) - 0.01 <= c <= 1 / np.sqrt(2) and peak <= 1.0
    # c = 1 alone, then rounds of three: 1 / 4^4 < 0.01 after four rounds
    assert calls[0] == 1 and set(calls[1:]) == {3} and len(calls) == 5


def test_a_trial_that_raises_stops_the_search_with_its_message(free_space, monkeypatch):
    def run(scenario, case, law=None, kinematic=False):
        raise ValueError("plant blew up")

    monkeypatch.setattr(batch, "run_case", run)
    with pytest.raises(RuntimeError, match="plant blew up"):
        largest_constant_scale(free_space, free_space.case("sim1"))


def test_the_search_runs_in_worker_processes(free_space):
    """Two spawned workers give the same answer as the inline search (the real kinematic runs,
    at 20 Hz and a coarse tolerance to stay quick)."""
    case = replace(free_space.case("sim1"), control_rate_hz=20.0)
    inline = largest_constant_scale(free_space, case, tolerance=0.1)
    pooled = largest_constant_scale(free_space, case, tolerance=0.1, workers=2)
    assert pooled[0] == pytest.approx(0.469, abs=0.1) and inline[0] == pytest.approx(0.469, abs=0.1)
