"""sensor_msgs/PointCloud2 -> points (N, 3) for the sensed obstacles (``core/sensing/cloud.py``).

Reads the float32 fields ``x``, ``y``, ``z`` at their offsets, whatever else each point carries
(intensity, rgb, ring ...), in either byte order, as one strided numpy view: 100,000 points take
well under a millisecond. Rows of an organised cloud (``height`` > 1) are read alike; points with
a non-finite coordinate (no return) are dropped.
"""

from __future__ import annotations

import numpy as np

#: PointField.FLOAT32
FLOAT32 = 7


class CloudError(ValueError):
    """A PointCloud2 the planner cannot read; the message names the field or size."""


def points_from_cloud(msg) -> np.ndarray:
    """The finite (x, y, z) points of a PointCloud2 message (or an object with its fields)."""
    fields = {f.name: f for f in msg.fields}
    missing = [name for name in "xyz" if name not in fields]
    if missing:
        raise CloudError(f"PointCloud2 has no field {', '.join(missing)} (fields: {sorted(fields)})")
    for name in "xyz":
        if fields[name].datatype != FLOAT32 or fields[name].count not in (0, 1):
            raise CloudError(f"PointCloud2 field {name} must be one FLOAT32 (datatype {FLOAT32})")
    count = int(msg.width) * int(msg.height)
    step, row = int(msg.point_step), int(msg.row_step)
    data = np.frombuffer(bytes(msg.data), dtype=np.uint8)
    if count == 0:
        return np.zeros((0, 3))
    if (
        step < 12
        or row < step * int(msg.width)
        or data.size < row * (int(msg.height) - 1) + step * int(msg.width)
    ):
        raise CloudError(
            f"PointCloud2 of {msg.width} x {msg.height} points, point_step {step}, row_step {row}, "
            f"holds {data.size} bytes: too few"
        )
    dtype = np.dtype(
        {
            "names": ["x", "y", "z"],
            "formats": [">f4" if msg.is_bigendian else "<f4"] * 3,
            "offsets": [fields[name].offset for name in "xyz"],
            "itemsize": step,
        }
    )
    rows = [
        np.frombuffer(data, dtype=dtype, count=int(msg.width), offset=r * row) for r in range(int(msg.height))
    ]
    structured = np.concatenate(rows) if len(rows) > 1 else rows[0]
    points = np.column_stack((structured["x"], structured["y"], structured["z"])).astype(float)
    return points[np.all(np.isfinite(points), axis=1)]
