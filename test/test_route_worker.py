"""Route workers: inline (offline, at once) and in a process (live, never blocking)."""

import time

import numpy as np

from mobmanip_planner.core.planning.route_search import Disc, Footprint, RouteRequest
from mobmanip_planner.core.planning.route_worker import InlineRouteWorker, ProcessRouteWorker
from mobmanip_planner.core.planning.settings import RouteSettings

BOX = Footprint((-0.18, 0.38), (-0.2, 0.2), 0.3, 0.585, (0.3, 2.2))


def blocked_request():
    return RouteRequest(
        platform_pose=(0.0, 0.0, 0.0),
        end_effector=(0.585, 0.0, 0.6),
        goal=(3.0, 0.0, 1.0),
        floor=(Disc(1.5, 0.0, 0.25),),
        floor_zone_m=(0.5,),
        arm=(),
        footprint=BOX,
        settings=RouteSettings(planning_checks=2000),
    )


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
        assert len(polls) > 1 and max(polls) < 0.01  # submit and poll return at once
        hard = np.array([0.25])
        from mobmanip_planner.core.planning.route_search import box_clearance

        assert all(
            box_clearance(BOX, pose, (Disc(1.5, 0.0, 0.25),), hard) > 0 for pose in route.platform_path
        )
    finally:
        worker.close()


def hopeless_request():
    """No route exists (the start is walled in): each of the search's margins runs to its 5 s cap."""
    ring = tuple(
        Disc(1.3 * np.cos(a), 1.3 * np.sin(a), 0.35) for a in np.linspace(0, 2 * np.pi, 16, endpoint=False)
    )
    return RouteRequest(
        platform_pose=(0.0, 0.0, 0.0),
        end_effector=(0.585, 0.0, 0.6),
        goal=(3.0, 0.0, 1.0),
        floor=ring,
        floor_zone_m=(0.5,) * len(ring),
        arm=(),
        footprint=BOX,
        settings=RouteSettings(planning_checks=10_000_000, planning_time_s=5.0),
    )


def test_a_running_search_stops_when_a_new_request_arrives():
    """A search that would run 15 s or more is abandoned when the next request is submitted:
    the new request's route arrives as fast as alone (before: queued behind the old search)."""
    worker = ProcessRouteWorker()
    try:
        worker._pool.submit(time.sleep, 0).result(timeout=60)  # the worker has started
        worker.submit(hopeless_request())
        time.sleep(1.0)  # it is searching now
        assert worker.busy
        started = time.perf_counter()
        worker.submit(blocked_request())
        route = None
        while route is None and time.perf_counter() - started < 30.0:
            route = worker.poll()
            time.sleep(0.01)
        took = time.perf_counter() - started
        assert route is not None and route.kind == "route", route
        assert took < 5.0, f"the new request waited {took:.1f} s behind the abandoned search"
    finally:
        worker.close()


def test_a_new_request_replaces_the_one_in_flight():
    worker = InlineRouteWorker()
    worker.submit(blocked_request())
    worker.cancel()
    assert worker.poll() is None


def _alive(pid: int) -> bool:
    import os

    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as stat:  # a zombie has ended too
        return stat.read().split(")")[-1].split()[0] != "Z"


def _wait_gone(pid: int, timeout_s: float = 10.0) -> bool:
    deadline = time.perf_counter() + timeout_s
    while time.perf_counter() < deadline:
        if not _alive(pid):
            return True
        time.sleep(0.05)
    return False


def _worker_pids(worker) -> list[int]:
    deadline = time.perf_counter() + 30.0
    while time.perf_counter() < deadline:
        pids = [p.pid for p in (worker._pool._processes or {}).values() if p.pid is not None]
        if pids:
            return pids
        time.sleep(0.05)
    raise AssertionError("the worker process did not start")


def test_close_ends_the_worker_process_even_during_a_search():
    import os

    worker = ProcessRouteWorker()
    worker._pool.submit(time.sleep, 0).result(timeout=60)  # the worker has started
    pids = _worker_pids(worker)
    worker.submit(blocked_request())
    assert os.getpriority(os.PRIO_PROCESS, pids[0]) > os.getpriority(
        os.PRIO_PROCESS, 0
    )  # below the control loop
    worker.close()
    assert all(_wait_gone(pid) for pid in pids)


def test_the_worker_process_exits_when_its_parent_is_killed():
    import os
    import signal
    import subprocess
    import sys

    code = (
        "import time\n"
        "from mobmanip_planner.core.planning.route_worker import ProcessRouteWorker\n"
        "if __name__ == '__main__':\n"
        "    w = ProcessRouteWorker()\n"
        "    w._pool.submit(time.sleep, 0).result()\n"
        "    print(*[p.pid for p in w._pool._processes.values()], flush=True)\n"
        "    time.sleep(60)\n"
    )
    parent = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        pids = [int(pid) for pid in parent.stdout.readline().split()]
        assert pids and all(_alive(pid) for pid in pids)
    finally:
        os.kill(parent.pid, signal.SIGKILL)  # no close(): the parent just dies
        parent.wait()
    assert all(_wait_gone(pid) for pid in pids)
