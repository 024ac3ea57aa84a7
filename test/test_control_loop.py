"""ros/control_loop.py: the loop's deadline schedule, its timing statistics, when the status is
due, and the signal dispositions while processes start (no DDS)."""

import signal
import threading
import time

from mobmanip_planner.ros.control_loop import (
    ControlLoop,
    LoopStats,
    StatusSchedule,
    realtime_python_threads,
    realtime_thread,
    signals_ignored,
)


class Context:
    def __init__(self):
        self.alive = True

    def ok(self):
        return self.alive


def test_the_loop_ticks_every_period_until_stopped():
    ticks, ran = [], threading.Event()

    def tick():
        ticks.append(time.monotonic())
        if len(ticks) == 5:
            ran.set()

    loop = ControlLoop(0.01, tick, Context())
    loop.start()
    assert ran.wait(2.0) and not loop.stopping
    loop.stop()
    count = len(ticks)
    time.sleep(0.05)
    assert loop.stopping and len(ticks) == count and loop.scheduling == "ordinary"
    gaps = [b - a for a, b in zip(ticks, ticks[1:5])]
    assert min(gaps) > 0.004 and sum(gaps) / len(gaps) < 0.05


def test_the_loop_ends_when_its_context_does():
    context, ticks = Context(), []

    def tick():
        ticks.append(1)
        context.alive = len(ticks) < 3

    loop = ControlLoop(0.001, tick, context)
    loop.start()
    loop._thread.join(2.0)
    assert not loop._thread.is_alive() and len(ticks) == 3


def test_no_priority_asked_is_ordinary_scheduling():
    assert realtime_thread(0) == "ordinary"
    assert realtime_python_threads(0) == 0
    assert realtime_thread(1).startswith(("SCHED_FIFO 1", "ordinary ("))


def test_the_stats_report_the_periods_and_the_slowest_step_in_ms():
    stats = LoopStats()
    assert stats.values() == {}
    for dt in (0.009, 0.010, 0.011):
        stats.period(dt)
    stats.step(0.002)
    stats.step(0.001)
    assert stats.values() == {
        "period_ms_mean": "10.000",
        "period_ms_min": "9.000",
        "period_ms_max": "11.000",
        "step_ms_max": "2.000",
    }
    stats.clipped = True
    stats.reset()
    assert stats.values() == {} and not stats.clipped


def test_the_status_is_due_on_a_change_when_forced_or_after_its_period():
    schedule = StatusSchedule(0.1)
    assert schedule.due("moving", 0.0)  # the first
    assert not schedule.due("moving", 0.05)
    assert schedule.due("reached", 0.06)  # a change
    assert not schedule.due("reached", 0.1) and schedule.due("reached", 0.1, force=True)
    assert schedule.due("reached", 0.21)  # the period
    schedule.changed()
    assert schedule.due("reached", 0.22)


def test_signals_are_ignored_while_processes_start_and_restored_after():
    before = signal.getsignal(signal.SIGTERM)
    with signals_ignored():
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
        assert signal.getsignal(signal.SIGTERM) is signal.SIG_IGN
        assert signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, set())
    assert signal.getsignal(signal.SIGTERM) is before
    assert signal.SIGINT not in signal.pthread_sigmask(signal.SIG_BLOCK, set())
