"""Recording runs to MCAP (rosbag2 layout) and reading them back; ROS-free."""

from .mcap_io import MarkerSpec, RunRecorder, read_run

__all__ = ["MarkerSpec", "RunRecorder", "read_run"]
