"""core/io/summary.py: control ratios, smoothness, run statistics and the JSON-safe summary."""

import json
import math

import numpy as np
import pytest

from mobmanip_planner.core.io.summary import RunStatistics, RunSummary, control_ratio, control_smoothness

U_MIN = np.array([-25.0, -25.0, -30.0, 0.0, 0.0])  # the paper robot's limits (config/paper_robot.yaml)
U_MAX = np.array([25.0, 25.0, 30.0, 450.0, 20.0])


@pytest.mark.parametrize(
    "u, expected",
    [
        ([12.5, -25.0, 45.0, 225.0, 0.0], [0.5, 1.0, 1.5, 0.5, 0.0]),  # two-sided: u / the limit on its side
        ([0.0, 0.0, 0.0, -9.0, 0.0], [0.0, 0.0, 0.0, 1.02, 0.0]),  # -9 N on 0..450 N: 1 + 9/450
        ([0.0, 0.0, 0.0, 0.0, -2.0], [0.0, 0.0, 0.0, 0.0, 1.1]),  # -2 N m on 0..20 N m: 1 + 2/20
        ([-50.0, 50.0, -3.0, 900.0, 20.0], [2.0, 2.0, 0.1, 2.0, 1.0]),
    ],
)
def test_control_ratio_two_and_one_sided_ranges(u, expected):
    np.testing.assert_allclose(control_ratio(np.array(u), U_MIN, U_MAX), expected, rtol=1e-12)


def test_control_ratio_of_a_range_below_zero():
    """The mirror case of 0..450: a range -10..0; +5 lies beyond the bound 0 by half the width."""
    np.testing.assert_allclose(
        control_ratio(np.array([5.0, -5.0]), np.array([-10.0, -10.0]), np.zeros(2)), [1.5, 0.5]
    )


def test_control_smoothness_of_a_sine():
    """u = A sin(omega t) sampled at period p: the largest jump is 2 A sin(omega p / 2); an odd
    moving average of W samples keeps G = sin(W omega p / 2) / (W sin(omega p / 2)) of the sine,
    so the ripple left is |1 - G| A / sqrt(2); both as shares of the range."""
    period, window = 0.01, 0.51  # W = 51 samples (odd: exactly centred)
    omega, t = 2 * math.pi * 1.3, np.arange(0, 40.0, 0.01)
    amplitude = np.array([10.0, 100.0])  # worst actuator: the second (100 / 450)
    u = np.sin(omega * t)[:, None] * amplitude
    span = np.array([50.0, 450.0])
    jump, ripple = control_smoothness(u, np.array([-25.0, 0.0]), np.array([25.0, 450.0]), period, window)
    assert jump == pytest.approx(2 * 100 * math.sin(omega * period / 2) / 450, rel=1e-4)
    W = 51
    G = math.sin(W * omega * period / 2) / (W * math.sin(omega * period / 2))
    expected = np.max(abs(1 - G) * amplitude / math.sqrt(2) / span)
    assert ripple == pytest.approx(expected, rel=2e-3)


def test_control_smoothness_of_a_ramp_and_a_step():
    t = np.arange(0, 5, 0.01)
    ramp = np.column_stack([2.0 * t, np.zeros_like(t)])
    jump, ripple = control_smoothness(ramp, np.array([-25.0, 0.0]), np.array([25.0, 450.0]), 0.01, 0.51)
    assert jump == pytest.approx(0.02 / 50, rel=1e-9)
    assert ripple < 1e-12  # a centred average leaves a ramp as it is
    step = np.zeros((300, 1))
    step[150:] = 45.0
    jump, ripple = control_smoothness(step, np.array([0.0]), np.array([450.0]), 0.01)
    assert jump == pytest.approx(0.1)
    assert 0 < ripple < 0.1


def test_control_smoothness_of_short_records():
    assert control_smoothness(np.ones((1, 5)), U_MIN, U_MAX, 0.01) == (0.0, 0.0)
    jump, ripple = control_smoothness(np.array([[0.0], [45.0]]), np.array([0.0]), np.array([450.0]), 0.01)
    assert (jump, ripple) == (pytest.approx(0.1), 0.0)  # shorter than the window: no ripple


def test_run_statistics_keep_peaks_minima_and_collisions():
    stats = RunStatistics(u_min=U_MIN, u_max=U_MAX)
    stats.add(0.0, np.array([12.5, 0, 0, 0, 0]), np.array([0.4, 0.3]), 1e-9, 0.03, 0.0)
    stats.add(0.01, np.array([-5.0, 0, 0, -9.0, 0]), np.array([0.2, -0.01, 0.5]), 3e-9, 0.05, 1e-3)
    stats.add(0.02, np.array([0, 0, 0, 0, 10.0]), None, 2e-9, 0.04, 0.0)
    stats.add(0.03, np.array([0, 0, 0, 0, 0.0]), np.array([0.3, -0.02, 0.6]), 0.0, 0.045, 0.0)
    np.testing.assert_allclose(stats.peak_control_ratio, [0.5, 0, 0, 1.02, 0.5])
    np.testing.assert_allclose(stats.peak_abs_control, [12.5, 0, 0, 9.0, 10.0])
    assert (stats.min_clearance, stats.min_clearance_time_s) == (-0.02, 0.03)
    assert stats.collided_obstacles == {1}
    assert stats.max_constraint_residual == 3e-9
    assert (stats.manipulability_initial, stats.manipulability_final, stats.manipulability_max) == (
        0.03,
        0.045,
        0.05,
    )
    assert stats.max_joint_limit_violation == 1e-3 and stats.steps == 4


def summary(**overrides):
    values = dict(
        reached=False,
        state="stuck",
        reason="time limit",
        case="sim1",
        scenario="s.yaml",
        goal=[3.5, 2.0, 1.0],
        final_time=12.0,
        final_error=0.0123,
        min_clearance=float("inf"),
        max_constraint_residual=1e-9,
        max_control_ratio=1.5,
        peak_control_ratio=[1.5, float("nan")],
        peak_abs_control=[1.0, 2.0],
        manipulability_initial=float("nan"),
        manipulability_final=0.06,
        manipulability_max=-float("inf"),
        manipulability_max_possible=0.0697,
        max_joint_limit_violation=0.0,
        collided_obstacles=[],
        steps=1200,
        wall_time_s=0.0,
        real_time_factor=float("inf"),
        events=[(0.5, "acceleration kick")],
    )
    values.update(overrides)
    return RunSummary(**values)


def test_to_json_dict_maps_inf_and_nan_to_json_safe_values():
    data = summary().to_json_dict()
    assert data["min_clearance"] == 1e308 and data["manipulability_max"] == -1e308
    assert data["manipulability_initial"] is None and data["real_time_factor"] == 1e308
    assert data["peak_control_ratio"] == [1.5, None]
    assert data["events"] == [[0.5, "acceleration kick"]]
    text = json.dumps(data, allow_nan=False)  # strict JSON: no NaN / Infinity tokens
    assert json.loads(text)["final_error"] == 0.0123
    assert json.loads(text)["bag"] is None and json.loads(text)["clipped_steps"] == 0


def test_text_gives_the_verdict_the_reason_and_millimetres():
    text = summary().text()
    assert text.splitlines()[0] == "case sim1: STUCK (time limit)"
    assert "12.30 mm" in text
    assert summary(reached=True, state="reached", reason="").text().splitlines()[0] == "case sim1: REACHED"
    assert "COLLIDED with obstacles [2]" in summary(collided_obstacles=[2], min_clearance=-0.01).text()
