"""PointCloud2 -> points (ros/cloud_conversion.py), DDS-free."""

import numpy as np
import pytest
from sensor_msgs.msg import PointCloud2, PointField

from mobmanip_planner.ros.cloud_conversion import CloudError, points_from_cloud


def cloud(points, extra_bytes=4, bigendian=False, height=1):
    points = np.asarray(points, dtype=np.float32)
    step = 12 + extra_bytes
    order = ">" if bigendian else "<"
    record = np.zeros(
        len(points),
        dtype=np.dtype(
            {
                "names": ["x", "y", "z", "i"],
                "formats": [order + "f4"] * 3 + ["u1"] * 1,
                "offsets": [0, 4, 8, 12],
                "itemsize": step,
            }
        ),
    )
    record["x"], record["y"], record["z"] = points.T
    msg = PointCloud2()
    msg.height, msg.width = height, len(points) // height
    msg.fields = [
        PointField(name=n, offset=4 * k, datatype=PointField.FLOAT32, count=1) for k, n in enumerate("xyz")
    ]
    msg.is_bigendian, msg.point_step, msg.row_step = bigendian, step, step * msg.width
    msg.data = record.tobytes()
    return msg


@pytest.mark.parametrize("bigendian", [False, True])
def test_points_are_read_at_their_offsets_in_either_byte_order(bigendian):
    points = [[1.0, 2.0, 3.0], [-1.5, 0.25, 0.5], [np.nan, 0.0, 0.0]]
    np.testing.assert_allclose(points_from_cloud(cloud(points, bigendian=bigendian)), points[:2])


def test_an_organised_cloud_is_read_row_by_row():
    points = np.arange(24, dtype=float).reshape(8, 3)
    np.testing.assert_allclose(points_from_cloud(cloud(points, height=2)), points)


def test_a_cloud_without_z_or_too_short_is_refused_with_the_reason():
    msg = cloud([[0.0, 0.0, 0.0]])
    msg.fields = msg.fields[:2]
    with pytest.raises(CloudError, match="no field z"):
        points_from_cloud(msg)
    msg = cloud([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    msg.data = msg.data[:10]
    with pytest.raises(CloudError, match="too few"):
        points_from_cloud(msg)
