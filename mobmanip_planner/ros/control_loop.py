"""The planner node's control loop and its threads' scheduling (``planner_node.py``).

:class:`ControlLoop` calls the control step every period in a thread of its own, on a deadline
schedule; :func:`realtime_thread` puts the calling thread under SCHED_FIFO where the system
permits it (root, or an ``rtprio`` limit as a ros2_control set-up gives), as a real robot's
control loop runs, so that other processes on a busy machine cannot delay a period;
:class:`signals_ignored` starts processes with SIGINT/SIGTERM ignored; :class:`LoopStats`
keeps the loop's timing for the status, :class:`StatusSchedule` says when the status is due.
"""

from __future__ import annotations

import gc
import math
import os
import signal
import threading
import time

#: SCHED_FIFO priority of the executor's thread and of the middleware's threads (discovery,
#: reception), below the control thread's default 20
EXECUTOR_PRIORITY = 10


def realtime_thread(priority: int, inherited: bool = False) -> str:
    """SCHED_FIFO ``priority`` for the calling thread where permitted; what it got.

    By default the threads and processes it starts run ordinary (SCHED_RESET_ON_FORK, which
    Linux applies to new threads too); ``inherited=True`` lets the threads it starts inherit
    the priority (the middleware's threads, started in ``rclpy.init``: at ordinary priority a
    loaded machine delayed their discovery of a new publisher past its lifetime, and a goal
    published once was lost)."""
    if priority <= 0 or not hasattr(os, "sched_setscheduler"):
        return "ordinary"
    policy = os.SCHED_FIFO | (0 if inherited else getattr(os, "SCHED_RESET_ON_FORK", 0))
    try:
        os.sched_setscheduler(0, policy, os.sched_param(priority))  # 0: the calling thread
        return f"SCHED_FIFO {priority}"
    except (PermissionError, OSError) as exc:
        return f"ordinary ({exc.strerror or exc})"


def realtime_python_threads(priority: int) -> int:
    """SCHED_FIFO ``priority`` for every ordinary Python thread of this process (the route
    worker's result and queue threads, ...); how many were raised. Each of them holds the
    interpreter now and then: preempted by another process while it holds it, it would stall
    the control thread (a priority inversion: periods of 45-85 ms were seen under load)."""
    if priority <= 0 or not hasattr(os, "sched_setscheduler"):
        return 0
    raised = 0
    for thread in threading.enumerate():
        tid = thread.native_id
        try:
            if tid is None or os.sched_getscheduler(tid) != os.SCHED_OTHER:
                continue
            os.sched_setscheduler(
                tid, os.SCHED_FIFO | getattr(os, "SCHED_RESET_ON_FORK", 0), os.sched_param(priority)
            )
            raised += 1
        except OSError:
            pass
    return raised


def realtime_node(factory, priority_of, **kwargs):
    """``factory(**kwargs)``, a node whose control loop runs at ``priority_of(node)`` (0: ordinary).

    Every thread that holds the interpreter now and then (the executor's, which takes the
    measurements; the route worker's result and queue threads) runs just below the control
    thread, lest another process preempt it while it holds the interpreter and so stall the
    control thread; so do the middleware's threads (discovery, reception), which the first node
    starts. The route worker's process runs ordinary (SCHED_RESET_ON_FORK), and niced. What
    start-up built (compiled law, model, caches) is then kept for good (``gc.freeze``):
    collections of the cyclic garbage collector never walk it (a full one held the interpreter
    tens of ms)."""
    realtime_thread(EXECUTOR_PRIORITY, inherited=True)
    node = factory(**kwargs)
    if priority_of(node) == 0:
        ordinary_process()
    else:
        realtime_python_threads(EXECUTOR_PRIORITY)
    gc.freeze()
    return node


def ordinary_process() -> None:
    """Every thread of this process back to SCHED_OTHER (Linux: a thread id is a scheduling target)."""
    if not hasattr(os, "sched_setscheduler"):
        return
    try:
        tids = [int(t) for t in os.listdir("/proc/self/task")]
    except OSError:
        tids = [0]
    for tid in tids:
        try:
            os.sched_setscheduler(tid, os.SCHED_OTHER, os.sched_param(0))
        except OSError:
            pass


class ControlLoop:
    """Calls ``tick()`` every ``period_s`` in a thread of its own, on a deadline schedule.

    The thread sleeps until the next deadline (``Event.wait``, which leaves the interpreter to
    the other threads); a tick that ends after the next deadline is followed at once by the
    next one, and deadlines more than a period in the past are dropped (no burst of ticks)."""

    #: the shortest sleep between two ticks, s
    MIN_SLEEP_S = 5e-4

    def __init__(self, period_s: float, tick, context, realtime_priority: int = 0, logger=None):
        self.period_s = float(period_s)
        self._tick = tick
        self._context = context
        self._priority = int(realtime_priority)
        self._logger = logger
        self.scheduling = "ordinary"
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="control-loop", daemon=True)

    def start(self) -> None:
        self._thread.start()

    @property
    def stopping(self) -> bool:
        """:meth:`stop` was called (a tick that fails now is the shutdown, not a fault)."""
        return self._stop.is_set()

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=1.0)

    def _raise_priority(self) -> None:
        """SCHED_FIFO for this thread (as a real robot's control loop runs), where permitted:
        then other processes on the machine cannot delay a period; otherwise nothing changes."""
        self.scheduling = realtime_thread(self._priority)
        if self._logger is not None and self._priority > 0:
            self._logger.info(f"control loop: {self.scheduling}")

    def _run(self) -> None:
        self._raise_priority()
        deadline = time.monotonic()
        while not self._stop.is_set() and self._context.ok():
            self._tick()
            deadline += self.period_s
            delay = deadline - time.monotonic()
            if delay < -self.period_s:
                deadline = time.monotonic()  # far behind: start afresh, no burst
            # never less than MIN_SLEEP_S: a real-time thread that overruns still leaves the CPU
            if self._stop.wait(max(delay, self.MIN_SLEEP_S)):
                return


class signals_ignored:
    """While processes are started: SIGINT and SIGTERM *ignored*, so that the started processes
    begin with them ignored (an ignored disposition survives exec; a blocked mask does not, as
    Python's process spawning clears it) until ``mobmanip_planner.ros`` sets its quiet handler in
    them. They are also blocked here meanwhile, so a signal to this process is not lost: it is
    delivered when the handlers are back."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __enter__(self):
        self._mask = self._handlers = None
        if threading.current_thread() is not threading.main_thread():
            return self
        try:
            self._mask = signal.pthread_sigmask(signal.SIG_BLOCK, set(self.SIGNALS))
            self._handlers = {s: signal.signal(s, signal.SIG_IGN) for s in self.SIGNALS}
        except (AttributeError, ValueError, OSError):
            pass
        return self

    def __exit__(self, *exc):
        for sig, handler in (self._handlers or {}).items():
            signal.signal(sig, handler if handler is not None else signal.SIG_DFL)
        if self._mask is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, self._mask)
        return False


class LoopStats:
    """Control-loop timing between two status messages: timer period and step duration."""

    def __init__(self):
        self.reset()

    def reset(self) -> None:
        self._n = 0
        self._sum = 0.0
        self._max = 0.0
        self._min = math.inf
        self._step_max = 0.0
        self.clipped = False

    def period(self, dt: float) -> None:
        self._n += 1
        self._sum += dt
        self._max = max(self._max, dt)
        self._min = min(self._min, dt)

    def step(self, dt: float) -> None:
        self._step_max = max(self._step_max, dt)

    def values(self) -> dict[str, str]:
        if not self._n:
            return {}
        return {
            "period_ms_mean": f"{1e3 * self._sum / self._n:.3f}",
            "period_ms_min": f"{1e3 * self._min:.3f}",
            "period_ms_max": f"{1e3 * self._max:.3f}",
            "step_ms_max": f"{1e3 * self._step_max:.3f}",
        }


class StatusSchedule:
    """When the status is published: on every change of its key (state, reason, obstacle error),
    when asked (a goal taken), and at least every ``period_s``."""

    def __init__(self, period_s: float):
        self.period_s = float(period_s)
        self._key = None
        self._next = -math.inf

    def changed(self) -> None:
        """Publish at the next chance (e.g. new obstacles)."""
        self._key = None

    def due(self, key, now: float, force: bool = False) -> bool:
        if not (force or key != self._key or now >= self._next):
            return False
        self._key, self._next = key, now + self.period_s
        return True
