"""Route searches beside the control loop: the control step never waits for one.

``InlineRouteWorker`` searches at once, in the caller (offline runs in simulated time: the
search takes no simulated time, so runs are reproducible step for step). ``ProcessRouteWorker``
searches in a separate process (live nodes: the search holds no lock that the control thread
needs, not even Python's); the planner polls it every control step and keeps the robot at rest
on the law (26) meanwhile. Both hand over a :class:`~.route_search.Route`.
"""

from __future__ import annotations

import gc
import multiprocessing
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

from .route_search import Route, RouteRequest, plan_route
from .route_types import RouteKind


#: the worker process's niceness: a search is background work, and on a machine with few cores
#: the control process must get the CPU first when both are ready to run
WORKER_NICENESS = 10


#: in the worker process: the number of the latest request (shared memory, written by the parent)
_latest_request = None


def _init_worker(latest_request) -> None:
    """In the worker process: Ctrl-C and SIGTERM are the parent's to handle (it closes the
    worker), so the worker never prints a KeyboardInterrupt traceback of its own; and it runs
    at a lower priority than the control process (``WORKER_NICENESS``)."""
    import os
    import signal

    global _latest_request
    _latest_request = latest_request

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    _exit_with_parent()
    try:
        os.nice(WORKER_NICENESS)
    except (AttributeError, OSError):  # not on this platform, or not allowed: run as is
        pass


def _exit_with_parent() -> None:
    """In the worker process: exit as soon as the parent process ends, however it ends (a
    killed node never calls ``close()``; the worker ignores SIGTERM and would block on its
    call queue for ever, whose writing end it holds itself)."""
    import os
    import threading
    from multiprocessing import parent_process
    from multiprocessing.connection import wait

    parent = parent_process()
    if parent is None:
        return

    def watch() -> None:
        wait([parent.sentinel])
        os._exit(0)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


def _search(request: RouteRequest, number: int) -> Route:
    """In the worker process: request ``number``, abandoned as soon as a newer one is submitted
    (a search runs for seconds on a loaded machine; the robot waits at rest for its answer)."""
    return plan_route(request, superseded=lambda: _latest_request.value != number)


def _warm_up() -> bool:
    """Import OMPL in the worker before the first request (a second or so, once)."""
    from .route_search import _ompl

    _ompl()
    return True


class InlineRouteWorker:
    """Searches in the caller; :meth:`poll` returns the result of the last :meth:`submit`."""

    def __init__(self):
        self._result: Route | None = None

    def submit(self, request: RouteRequest) -> None:
        self._result = plan_route(request)

    def poll(self) -> Route | None:
        result, self._result = self._result, None
        return result

    @property
    def busy(self) -> bool:
        return False

    def cancel(self) -> None:
        self._result = None

    def close(self) -> None:
        self._result = None


class ProcessRouteWorker:
    """Searches in one worker process; a new request replaces the one in flight: a queued one is
    dropped and a running one stops at its next termination check (shared request number)."""

    def __init__(self):
        context = multiprocessing.get_context("spawn")
        self._latest = context.RawValue("q", 0)
        self._pool = ProcessPoolExecutor(
            max_workers=1, mp_context=context, initializer=_init_worker, initargs=(self._latest,)
        )
        self._pool.submit(_warm_up)
        self._future: Future | None = None

    def submit(self, request: RouteRequest) -> None:
        self.cancel()
        try:
            self._future = self._pool.submit(_search, request, self._latest.value)
        except (BrokenProcessPool, RuntimeError) as exc:
            self._future = Future()
            self._future.set_result(
                Route(RouteKind.NONE, reason=f"the route worker is not available ({exc})")
            )

    def poll(self) -> Route | None:
        if self._future is None or not self._future.done():
            return None
        future, self._future = self._future, None
        if future.cancelled():
            return None
        try:
            return future.result()
        except Exception as exc:  # noqa: BLE001 - a failed search is a decision, never a crash
            return Route(RouteKind.NONE, reason=f"the route search failed: {type(exc).__name__}: {exc}")

    @property
    def busy(self) -> bool:
        return self._future is not None and not self._future.done()

    def cancel(self) -> None:
        """Drop the request in flight: a queued one never runs, a running one stops."""
        if self._future is not None:
            self._future.cancel()
        self._future = None
        self._latest.value += 1

    def close(self) -> None:
        """Stop at once: a search in flight is abandoned, the worker process terminated, and the
        pool's queues released now (the node leaves with ``os._exit``, which runs no clean-up: the
        resource tracker then reported "5 leaked semaphore objects" at every stop)."""
        if self._pool is None:
            return
        self.cancel()
        pool, self._pool = self._pool, None
        processes = list((getattr(pool, "_processes", None) or {}).values())  # no public handle
        for process in processes:
            if process.is_alive():
                process.kill()  # the worker ignores SIGTERM (see ``_init_worker``)
        pool.shutdown(wait=True, cancel_futures=True)
        for process in processes:
            process.join(1.0)
        del pool, processes
        gc.collect()  # unlinks the queues' semaphores
