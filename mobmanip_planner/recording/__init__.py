"""Recording runs to MCAP (rosbag2 layout) and reading them back; ROS-free."""

from .mcap_io import MarkerSpec, McapScan, RecordingError, RunRecorder, read_run, read_run_report, scan_mcap

__all__ = ["MarkerSpec", "McapScan", "RecordingError", "RunRecorder", "read_run", "read_run_report", "scan_mcap"]
