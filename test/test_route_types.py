"""The route layer's plain data (core/planning/route_types.py)."""

import pickle

import numpy as np

from mobmanip_planner.core.planning.route_types import Footprint, Route, RouteRequest


def test_the_paper_robots_footprint_is_its_box_reach_and_arm_column(law):
    footprint = Footprint.of(law.model)
    (x0, x1), (y0, y1) = law.model.platform_box_m()
    assert footprint.box_x_m == (x0, x1) and footprint.box_y_m == (y0, y1)
    assert footprint.reach_m == law.model.nominal_reach_m() > 0
    assert footprint.column_xy_m == (law.model.params.x_r, 0.0)
    low, high = footprint.end_effector_z_m
    assert 0.0 < low < high  # the arm's height band


def test_a_request_and_its_route_travel_to_a_worker_process_as_plain_data(law):
    request = RouteRequest(
        (0.0, 0.0, 0.0), (0.5, 0.0, 0.8), (2.0, 1.0, 1.0), (), (), (), Footprint.of(law.model)
    )
    assert pickle.loads(pickle.dumps(request)) == request
    route = Route("none", reason="blocked")
    assert route.platform_path.shape == (0, 3) and route.directions.dtype.kind == "i"
    assert np.isnan(route.margin_m) and pickle.loads(pickle.dumps(route)).reason == "blocked"


def test_route_kinds_are_an_enum_that_reads_as_its_old_strings():
    from mobmanip_planner.core.planning.route_types import RouteKind

    assert [k.value for k in RouteKind] == ["direct", "route", "none"]
    assert Route(RouteKind.ROUTE).kind == "route" and str(RouteKind.NONE) == "none"
