"""Start-up, spin and bounded shutdown shared by the nodes' ``main()``.

``run_node`` initialises rclpy *without* its signal handlers and installs its own for SIGINT
and SIGTERM. A start-up error is logged as fatal and gives exit status 2. The node spins on a
:class:`~rclpy.executors.SingleThreadedExecutor` (``threads > 1``: a MultiThreadedExecutor;
measured at twice the CPU for the same callbacks, so the planner runs its control loop in a
thread of its own instead).

On the first SIGINT or SIGTERM:

1. a **deadline** is armed (:data:`SHUTDOWN_DEADLINE_S`): a POSIX timer whose expiry runs
   ``_exit(0)`` in a thread of the C library, so it fires even when the interpreter is stuck
   in middleware code that holds the GIL (FastDDS ``destroy_participant`` was seen to
   busy-spin there);
2. the spin loop ends, the node's ``close()`` runs (the recorder finishes its file), the
   executor waits for running callbacks, the node is destroyed and rclpy shut down;
3. the process ends with ``os._exit(0)`` right away (nothing left for interpreter
   finalisation to hang on). Exit status 0, no traceback, within the deadline.

A further signal during shutdown is ignored (the deadline holds).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import signal
import sys
import threading
import time

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

from ..core.io.scenario import ScenarioError
from .params import ParameterError

#: Errors of a node's set-up that end ``main`` with status 2 (bad scenario or parameters).
START_ERRORS = (ScenarioError, ParameterError, ParameterException, ValueError)

#: seconds from the first SIGINT/SIGTERM to a forced exit with status 0
SHUTDOWN_DEADLINE_S = 1.5


def guarded_setup(node, setup, *args) -> None:
    """Call ``setup(*args)``; if it raises, destroy ``node`` and re-raise."""
    try:
        setup(*args)
    except Exception:
        node.destroy_node()
        raise


def guarded_callback(node, callback):
    """``callback`` that logs instead of raising: bad input must never stop the executor."""

    def guarded(msg):
        try:
            callback(msg)
        except Exception as exc:  # noqa: BLE001 - last resort; the checks raise their own errors first
            if node.context.ok():
                name = getattr(callback, "__name__", "callback")
                node.get_logger().error(f"{name}: input ignored after an error: {exc!r}")

    return guarded


def _flush() -> None:
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except Exception:  # noqa: BLE001 - a closed pipe must not stop the exit
            pass


class _SigEvent(ctypes.Structure):
    """glibc ``struct sigevent`` (64 bytes) with the SIGEV_THREAD members."""

    _fields_ = [
        ("sigev_value", ctypes.c_void_p),
        ("sigev_signo", ctypes.c_int),
        ("sigev_notify", ctypes.c_int),
        ("sigev_notify_function", ctypes.c_void_p),
        ("sigev_notify_attributes", ctypes.c_void_p),
        ("_pad", ctypes.c_int * 8),
    ]


class _TimeSpec(ctypes.Structure):
    _fields_ = [("tv_sec", ctypes.c_long), ("tv_nsec", ctypes.c_long)]


class _ITimerSpec(ctypes.Structure):
    _fields_ = [("it_interval", _TimeSpec), ("it_value", _TimeSpec)]


def _arm_c_deadline(seconds: float) -> bool:
    """A POSIX timer (SIGEV_THREAD) that calls the C library's ``_exit(0)``: needs no GIL."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        try:
            timer_create, timer_settime = libc.timer_create, libc.timer_settime
        except AttributeError:  # glibc < 2.34: in librt
            librt = ctypes.CDLL(ctypes.util.find_library("rt") or "librt.so.1", use_errno=True)
            timer_create, timer_settime = librt.timer_create, librt.timer_settime
        event = _SigEvent()
        event.sigev_value = 0  # _exit(0)
        event.sigev_notify = 2  # SIGEV_THREAD
        event.sigev_notify_function = ctypes.cast(libc._exit, ctypes.c_void_p).value
        timer = ctypes.c_void_p()
        if timer_create(1, ctypes.byref(event), ctypes.byref(timer)) != 0:  # CLOCK_MONOTONIC
            return False
        whole = int(seconds)
        spec = _ITimerSpec(it_value=_TimeSpec(whole, int((seconds - whole) * 1e9)))
        if timer_settime(timer, 0, ctypes.byref(spec), None) != 0:
            return False
        _arm_c_deadline.keep = (event, timer, spec)  # keep the structures alive
        return True
    except (OSError, AttributeError, TypeError):
        return False


def arm_deadline(seconds: float = SHUTDOWN_DEADLINE_S) -> None:
    """Exit with status 0 after ``seconds`` whatever the process is doing."""
    _flush()
    if _arm_c_deadline(seconds):
        return

    def fire():
        time.sleep(seconds)
        _flush()
        os._exit(0)

    threading.Thread(target=fire, name="shutdown-deadline", daemon=True).start()


class ShutdownRequest:
    """SIGINT/SIGTERM handling: the first signal arms the deadline and sets :attr:`requested`."""

    def __init__(self, raise_interrupt: bool):
        self.requested = threading.Event()
        self.signum = None
        self._raise = raise_interrupt
        self._previous = {}

    def install(self) -> None:
        for signum in (signal.SIGINT, signal.SIGTERM):
            try:
                self._previous[signum] = signal.signal(signum, self._handle)
            except (ValueError, OSError):  # not the main thread (a test): leave the handlers alone
                pass

    def restore(self) -> None:
        for signum, handler in self._previous.items():
            try:
                signal.signal(signum, handler)
            except (ValueError, OSError, TypeError):
                pass

    def _handle(self, signum, _frame) -> None:
        if self.requested.is_set():
            return
        self.signum = signum
        self.requested.set()
        arm_deadline()
        if self._raise:
            raise KeyboardInterrupt


def spin_until(executor, stop: threading.Event, until=None) -> None:
    """Spin ``executor`` until ``stop`` is set, rclpy shuts down, or ``until()`` is true."""
    while not stop.is_set() and rclpy.ok():
        if until is not None and until():
            return
        executor.spin_once(timeout_sec=0.05)


def run_node(
    node_factory,
    logger_name: str,
    args=None,
    run=None,
    errors=START_ERRORS,
    threads: int = 1,
    before_init=None,
) -> int:
    """``rclpy.init(args)``, ``node_factory()``, spin; the exit status of ``main``.

    ``run``: ``None`` spins the executor until a signal; a callable ``run(node)``
    (older style, spins by itself with ``rclpy.spin_once``) is interrupted by a
    KeyboardInterrupt on the signal; a callable with attribute ``executor_aware = True`` is
    called as ``run(node, executor, stop_event)``. Returns 2 when ``node_factory`` raises one
    of ``errors``, else 0; after a signal the process exits with status 0 from here.
    ``before_init()`` runs just before ``rclpy.init`` (the middleware's threads start there and
    inherit the calling thread's scheduling).
    """
    custom = run is not None and run is not rclpy.spin and not getattr(run, "executor_aware", False)
    shutdown = ShutdownRequest(raise_interrupt=custom)
    shutdown.install()
    if before_init is not None:
        before_init()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    status = 0
    node = executor = None
    try:
        try:
            node = node_factory()
        except errors as exc:
            rclpy.logging.get_logger(logger_name).fatal(f"cannot start: {exc}")
            status = 2
            return status
        executor = MultiThreadedExecutor(num_threads=threads) if threads > 1 else SingleThreadedExecutor()
        executor.add_node(node)
        try:
            if custom:
                run(node)
            elif run is not None and getattr(run, "executor_aware", False):
                run(node, executor, shutdown.requested)
            else:
                spin_until(executor, shutdown.requested)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
    except KeyboardInterrupt:  # a signal during start-up
        pass
    finally:
        _finish(node, executor, shutdown)
    return status


def _finish(node, executor, shutdown: ShutdownRequest) -> None:
    shutdown._raise = False  # a signal from here on only arms the deadline
    try:
        close = getattr(node, "close", None)
        if callable(close):
            close()
        if executor is not None:
            executor.shutdown(timeout_sec=0.5)
        if node is not None:
            node.destroy_node()
    except Exception as exc:  # noqa: BLE001 - shutting down: report in one line, never a traceback
        if not shutdown.requested.is_set():
            raise
        print(
            f"[{getattr(node, 'get_name', lambda: 'node')()}] error while shutting down: {exc!r}",
            file=sys.stderr,
        )
    finally:
        rclpy.try_shutdown()
        if shutdown.requested.is_set():
            _flush()
            os._exit(0)
        shutdown.restore()


def run_file_node(node_factory, logger_name: str, args, run) -> int:
    """:func:`run_node` of a node that reads or writes a file (``mobmanip-record``,
    ``mobmanip-replay``): a file it cannot open or read at the start is a clean exit status 2."""
    return run_node(node_factory, logger_name, args, run=run, errors=(OSError, ValueError))
