"""ros/runtime.py: set-up and callback guards, the signal handling of a shutdown, and the exit
status of a node that cannot start (rclpy initialised in-process, no node, no DDS traffic)."""

import signal
import threading

import pytest

rclpy = pytest.importorskip("rclpy")

from fake_node import FakeNode  # noqa: E402

from mobmanip_planner.core.io.scenario import ScenarioError  # noqa: E402
from mobmanip_planner.ros import runtime  # noqa: E402


class Node(FakeNode):
    def __init__(self, ok=True):
        super().__init__()
        self.destroyed = False
        self.context = type("Context", (), {"ok": lambda _self: ok})()

    def destroy_node(self):
        self.destroyed = True


def test_a_failed_setup_destroys_the_node_and_raises():
    node, got = Node(), []
    runtime.guarded_setup(node, got.append, 1)
    assert got == [1] and not node.destroyed
    with pytest.raises(ValueError, match="bad scenario"):
        runtime.guarded_setup(node, lambda: (_ for _ in ()).throw(ValueError("bad scenario")))
    assert node.destroyed


def test_a_failing_callback_is_logged_not_raised():
    def on_goal(msg):
        raise RuntimeError(f"cannot use {msg}")

    node = Node()
    runtime.guarded_callback(node, on_goal)("goal 1")
    assert node.logger.lines == [
        ("error", "on_goal: input ignored after an error: RuntimeError('cannot use goal 1')")
    ]
    quiet = Node(ok=False)  # shutting down: nothing logged
    runtime.guarded_callback(quiet, on_goal)("goal 2")
    assert quiet.logger.lines == []


def test_the_first_signal_requests_the_shutdown_and_arms_the_deadline_once(monkeypatch):
    armed = []
    monkeypatch.setattr(runtime, "arm_deadline", lambda: armed.append(1))
    before = signal.getsignal(signal.SIGTERM)
    request = runtime.ShutdownRequest(raise_interrupt=True)
    request.install()
    try:
        assert signal.getsignal(signal.SIGTERM) == request._handle
        with pytest.raises(KeyboardInterrupt):
            request._handle(signal.SIGTERM, None)
        request._handle(signal.SIGINT, None)  # a second one changes nothing
        assert request.requested.is_set() and request.signum == signal.SIGTERM and armed == [1]
    finally:
        request.restore()
    assert signal.getsignal(signal.SIGTERM) is before


def test_spinning_ends_when_asked():
    stop, spins = threading.Event(), []

    class Executor:
        def spin_once(self, timeout_sec):
            spins.append(timeout_sec)

    rclpy.init()
    try:
        runtime.spin_until(Executor(), stop, until=lambda: len(spins) == 3)
        assert spins == [0.05] * 3
        stop.set()
        runtime.spin_until(Executor(), stop)
        assert len(spins) == 3
    finally:
        rclpy.try_shutdown()


@pytest.mark.parametrize("error", [ScenarioError("no such case 'sim9'"), ValueError("rate 0")])
def test_a_node_that_cannot_start_gives_status_two(error, capfd):
    def factory():
        raise error

    assert runtime.run_node(factory, "test_node") == 2
    assert f"cannot start: {error}" in capfd.readouterr().err
    assert not rclpy.ok()
