"""One DDS context for a test module, on its own domain and on this host only (test_ros_nodes,
test_plant_node)."""

import os

import pytest
import rclpy


def dds_context(domain_id: int):
    """Yield an initialised ``rclpy.Context`` (skip the test if DDS cannot start), then shut it down
    and restore the environment."""
    saved = {k: os.environ.get(k) for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")}
    os.environ["ROS_DOMAIN_ID"] = str(domain_id)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    context = rclpy.Context()
    try:
        rclpy.init(context=context, domain_id=domain_id)
    except Exception as exc:  # noqa: BLE001 - any reason DDS cannot start here
        pytest.skip(f"rclpy cannot initialise DDS: {exc!r}")
    yield context
    rclpy.try_shutdown(context=context)
    for key, value in saved.items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value
