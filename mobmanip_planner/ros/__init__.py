"""ROS 2 (Jazzy, rclpy) layer of mobmanip_planner: the nodes and their message conversions.

Nodes (one class per module, each with ``main()``; console scripts in ``setup.py``):

* :mod:`.planner_node` (``mobmanip-planner``): the planner of ``core/planning/planner.py`` at the
  control rate.
* :mod:`.plant_node` (``mobmanip-plant``): the simulated robot of ``core/sim/plant.py`` in wall time.
* :mod:`.scenario_node` (``mobmanip-scenario``): a scenario's obstacles (transient-local) and goal.
* :mod:`.record_node` (``mobmanip-record``): serialized messages of the contract topics to MCAP.
* :mod:`.replay_node` (``mobmanip-replay``): an MCAP file back onto its topics at recorded timing.

:mod:`.conversions` turns plain values into messages and checks incoming ones; :mod:`.qos`
holds the QoS profiles and the subscription that matches any publisher; :mod:`.params` declares
parameters with descriptors. Topics, QoS and behaviour on bad input: ``msg_docs/nodes.md``.
Only these modules import rclpy; ``core/``, ``recording/`` and ``visual/`` stay ROS-free.
"""

import os as _os
import signal as _signal
import sys as _sys

#: console scripts of the nodes (setup.py)
_NODE_COMMANDS = (
    "mobmanip-planner",
    "mobmanip-plant",
    "mobmanip-scenario",
    "mobmanip-record",
    "mobmanip-replay",
)


def _started_as_node() -> bool:
    """True when this import is part of starting a node program: ``python -m
    mobmanip_planner.ros.<node>`` (runpy imports the package while ``sys.argv[0]`` is still
    ``-m``), a node's console script, or a worker process spawned by one (its ``sys.argv[0]`` is
    the node's file). Never when a test or another program imports the package."""
    argv0 = _sys.argv[0] if _sys.argv else ""
    if argv0 == "-m" or _os.path.basename(argv0) in _NODE_COMMANDS:
        return True
    try:
        return bool(argv0) and _os.path.dirname(_os.path.abspath(argv0)) == _os.path.dirname(
            _os.path.abspath(__file__)
        )
    except (OSError, ValueError):
        return False


def _quiet_exit(_signum, _frame) -> None:
    """Ctrl-C or SIGTERM before the node's own handlers are installed (during the imports of
    several seconds): nothing to clean up yet, so leave at once, status 0, no traceback."""
    _os._exit(0)


if _started_as_node():
    for _sig in (_signal.SIGINT, _signal.SIGTERM):
        try:
            _signal.signal(_sig, _quiet_exit)
        except (ValueError, OSError):
            pass
    # (a worker process of a node starts with these ignored, lest Ctrl-C reach it while it
    # imports: planner_node's route worker; from here on the quiet handler takes them)
