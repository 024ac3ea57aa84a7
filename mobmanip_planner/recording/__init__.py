"""Recording runs to MCAP (rosbag2 layout) and reading them back; ROS-free."""

from .marker_spec import MarkerSpec
from .mcap_io import RunRecorder
from .mcap_reading import McapScan, RecordingError, read_run, read_run_report, scan_mcap

__all__ = [
    "MarkerSpec",
    "McapScan",
    "RecordingError",
    "RunRecorder",
    "read_run",
    "read_run_report",
    "scan_mcap",
]
