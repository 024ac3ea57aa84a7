"""The /obstacles worker (ros/obstacle_intake.py) without DDS: CDR bytes in, obstacle sets out;
one unusable marker is skipped and reported, the rest of the array kept; boxes are culled by
their own bounding sphere."""

from __future__ import annotations

import time

from mobmanip_planner.core.io.scenario import ObstacleSpec, obstacle_set
from mobmanip_planner.recording.mcap_io import MarkerSpec, RunRecorder
from mobmanip_planner.ros.obstacle_intake import ObstacleIntake, cull, parse_marker_array
from mobmanip_planner.visual.markers import obstacle_markers


class _Log:
    def __init__(self):
        self.lines = []

    def warn(self, text):
        self.lines.append(text)

    error = info = warn


def _cdr(tmp_path, markers) -> bytes:
    """A MarkerArray serialised by the project's own recorder (CDR, as on the wire)."""
    captured = []
    with RunRecorder(tmp_path / "x.mcap") as rec:
        rec._put = lambda topic, schema, ns, data: captured.append(bytes(data))
        rec.markers("/obstacles", 0.0, markers)
    return captured[0]


def _intake(log):
    return ObstacleIntake(
        lambda specs, zone: obstacle_set(specs, zone, 0.005, 3000.0),
        zone_default=0.5,
        world_frame="world",
        range_m=50.0,
        max_z_m=3.0,
        cap=10_000,
        where=lambda: ((0.0, 0.0), None),
        logger=log,
    )


def _wait(intake, sequence: int):
    deadline = time.monotonic() + 5.0
    while (intake.latest is None or intake.latest.sequence < sequence) and time.monotonic() < deadline:
        time.sleep(0.01)
    return intake.latest


def test_one_unusable_marker_is_skipped_and_reported_and_the_rest_kept(tmp_path):
    specs = [
        ObstacleSpec("sphere", (1.0, 0.0, 1.0), 0.2),
        ObstacleSpec("cylinder", (2.0, 1.0, 0.1), 0.25, 0.2),
        ObstacleSpec("box", (3.0, -1.0, 0.5), size=(0.6, 0.4, 1.0), yaw=0.3),
    ]
    tilted = MarkerSpec(
        ns="clutter", id=9, type="cube", scale=(0.3, 0.3, 0.3), orientation_xyzw=(0.3, 0.0, 0.0, 0.954)
    )
    data = _cdr(tmp_path, obstacle_markers(specs, 0.5) + [tilted])
    assert len(parse_marker_array(data).markers) == 7
    log = _Log()
    intake = _intake(log)
    try:
        intake.submit(data)
        update = _wait(intake, 1)
    finally:
        intake.close()
    assert update.error == "" and update.received == 3 and len(update.specs) == 3
    assert sorted(s.type for s in update.specs) == ["box", "cylinder", "sphere"]
    assert sorted(update.keys) == [("obstacles", 0), ("obstacles", 1), ("obstacles", 2)]
    assert len(update.obstacle_set) == 3 and update.obstacle_set.kernel_table is not None
    ((ns, mid, reason),) = update.skipped
    assert (ns, mid) == ("clutter", 9) and "tilts the box" in reason
    assert any("clutter/9" in line and "1 marker(s) skipped" in line for line in log.lines)


def test_bytes_that_cannot_be_read_keep_the_previous_set(tmp_path):
    log = _Log()
    intake = _intake(log)
    try:
        intake.submit(_cdr(tmp_path, obstacle_markers([ObstacleSpec("sphere", (1.0, 0.0, 1.0), 0.2)], 0.5)))
        assert len(_wait(intake, 1).specs) == 1
        intake.submit(b"\x00\x01\x00\x00garbage")
        update = _wait(intake, 2)
    finally:
        intake.close()
    assert "update ignored, previous set of 1 kept" in update.error and len(update.specs) == 1


def test_cull_uses_each_shapes_bounding_sphere():
    wall = ObstacleSpec("box", (10.0, 0.0, 1.0), size=(0.1, 12.0, 2.0))  # reaches y = 6 m
    far = ObstacleSpec("sphere", (10.0, 30.0, 1.0), 0.2)
    kept, culled, capped = cull([wall, far], 0.5, (0.0, 0.0), (0.0, 20.0, 1.0), 5.0, 3.0, 10)
    assert kept == (wall,) and culled == 1 and capped == 0
