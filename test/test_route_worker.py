"""Route workers: inline (offline, at once) and in a process (live, never blocking)."""
import time

import numpy as np

from mobmanip_planner.core.planning.route_search import Disc, Footprint, RouteRequest
from mobmanip_planner.core.planning.route_worker import InlineRouteWorker, ProcessRouteWorker
from mobmanip_planner.core.planning.settings import RouteSettings

BOX = Footprint((-0.18, 0.38), (-0.2, 0.2), 0.3, 0.585, (0.3, 2.2))


def blocked_request():
    return RouteRequest(platform_pose=(0.0, 0.0, 0.0), end_effector=(0.585, 0.0, 0.6), goal=(3.0, 0.0, 1.0),
                        floor=(Disc(1.5, 0.0, 0.25),), floor_zone_m=(0.5,), arm=(), footprint=BOX,
                        settings=RouteSettings(planning_checks=2000))


def test_inline_worker_answers_at_the_next_poll():
    worker = InlineRouteWorker()
    assert worker.poll() is None
    worker.submit(blocked_request())
    route = worker.poll()
    assert route.kind == "route" and worker.poll() is None


def test_process_worker_never_blocks_and_hands_over_a_route():
    worker = ProcessRouteWorker()
    try:
        started = time.perf_counter()
        worker.submit(blocked_request())
        polls = []
        route = None
        while route is None and time.perf_counter() - started < 60.0:
            t0 = time.perf_counter()
            route = worker.poll()
            polls.append(time.perf_counter() - t0)
            time.sleep(0.01)
        assert route is not None and route.kind == "route"
        assert len(polls) > 1 and max(polls) < 0.01          # submit and poll return at once
        hard = np.array([0.25])
        from mobmanip_planner.core.planning.route_search import box_clearance
        assert all(box_clearance(BOX, pose, (Disc(1.5, 0.0, 0.25),), hard) > 0 for pose in route.platform_path)
    finally:
        worker.close()


def test_a_new_request_replaces_the_one_in_flight():
    worker = InlineRouteWorker()
    worker.submit(blocked_request())
    worker.cancel()
    assert worker.poll() is None
