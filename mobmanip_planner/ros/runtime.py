"""Start-up and spin idiom shared by the nodes' ``main()`` and constructors.

``run_node`` initialises rclpy, builds the node (a start-up error is logged as fatal and gives
exit status 2), runs it (``rclpy.spin`` unless the node's ``main`` passes its own loop) and
always destroys the node and shuts rclpy down; Ctrl-C and an external shutdown end it quietly.
"""
from __future__ import annotations

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException

from ..core.io.scenario import ScenarioError
from .params import ParameterError

#: Errors of a node's set-up that end ``main`` with status 2 (bad scenario or parameters).
START_ERRORS = (ScenarioError, ParameterError, ParameterException, ValueError)


def guarded_setup(node, setup, *args) -> None:
    """Call ``setup(*args)``; if it raises, destroy ``node`` and re-raise."""
    try:
        setup(*args)
    except Exception:
        node.destroy_node()
        raise


def run_node(node_factory, logger_name: str, args=None, run=rclpy.spin, errors=START_ERRORS) -> int:
    """``rclpy.init(args)``, ``node_factory()``, ``run(node)``; the exit status of ``main``.

    2 when ``node_factory`` raises one of ``errors`` (logged as fatal under ``logger_name``),
    else 0; the node is destroyed and rclpy shut down in every case.
    """
    rclpy.init(args=args)
    try:
        node = node_factory()
    except errors as exc:
        rclpy.logging.get_logger(logger_name).fatal(f"cannot start: {exc}")
        rclpy.try_shutdown()
        return 2
    try:
        run(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
