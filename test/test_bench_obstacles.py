"""The 5,000-obstacle figures (bench_obstacles.py): names, units, and a step cost that does not
grow with the obstacle count (the law sees only the obstacles near the robot)."""

from __future__ import annotations

from mobmanip_planner import bench_obstacles


def test_figures_name_each_count_and_the_law_sees_only_nearby_obstacles():
    out = bench_obstacles.figures(steps=300, counts=(10, 2000))
    assert [f["name"] for f in out] == ["law_step_p99_us_obstacles_10", "law_step_p99_us_obstacles_2000"]
    assert all(f["unit"] == "us" and f["value"] > 0 for f in out)
    assert out[1]["selected_last"] < 60 and out[1]["selections"] >= 1 and out[1]["steps_in_a_zone"] > 0
    # the same density: the median step with 2000 obstacles within 3x of that with 10 (noise-tolerant)
    assert out[1]["median_us"] < 3.0 * out[0]["median_us"] + 20.0


def test_obstacle_field_keeps_its_density():
    shapes, side = bench_obstacles.obstacle_field(400)
    assert len(shapes) == 400 and side == 20.0
    assert {type(s).__name__ for s in shapes} == {"Sphere", "Cylinder", "Box"}
