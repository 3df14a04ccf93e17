"""A Kinect frame with perception's boxes drawn on it, as the robot saw the table."""

from __future__ import annotations

import html
import logging

import numpy as np


def kinect_frame(report) -> None:
    """The Kinect's RGB frame now, with perception's boxes projected into it."""
    from bus_schema import keys
    from bus_schema.arrays import decode_array
    from bus_schema.errors import RpcError
    from services.common.transform import fetch_transform

    client = report.client
    try:
        grab = client.kinect.grab(noise=False, timeout=20)
        snap = client.perception.snapshot(frames=1, timeout=60)
    except RpcError as exc:
        report.section("What the Kinect sees", f"<p>No frame: {html.escape(exc.message)}.</p>")
        return
    key = keys.calibration_transform(client.robot)
    matrix = fetch_transform(client.session, key, logging.getLogger("afford.report"), 5.0)
    rgb = decode_array(grab.rgb, "rgb", dtype="uint8", shape=(None, None, 3))
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 6))
    ax.imshow(rgb)
    ax.set_axis_off()
    k = grab.info
    drawn = 0
    if matrix is not None:
        to_camera = np.linalg.inv(matrix)
        for obj in snap.objects:
            if obj.presence <= 0:
                continue
            corners = box_corners(np.array(obj.box))
            cam = corners @ to_camera[:3, :3].T + to_camera[:3, 3]
            if (cam[:, 2] <= 0).any():
                continue
            u = k.fx * cam[:, 0] / cam[:, 2] + k.cx
            v = k.fy * cam[:, 1] / cam[:, 2] + k.cy
            for a, b in EDGES:
                ax.plot([u[a], u[b]], [v[a], v[b]], color="lime", linewidth=1)
            ax.text(u.min(), v.min() - 4, f"#{obj.id}", color="lime", fontsize=8)
            drawn += 1
    caption = (
        f"The Kinect's RGB frame at sim time {grab.sim_time:.2f} s, perception's "
        f"{drawn} box(es) drawn from the calibrated transform"
    )
    report.section("What the Kinect sees", report.figure(fig, "kinect", caption))


EDGES = [(0, 1), (1, 3), (3, 2), (2, 0), (4, 5), (5, 7), (7, 6), (6, 4), (0, 4), (1, 5),
         (2, 6), (3, 7)]  # fmt: skip


def box_corners(box: np.ndarray) -> np.ndarray:
    """The 8 corners of a perceived box (x, y, z, theta, dim_x, dim_y, dim_z; z the centre),
    robot frame."""
    x, y, z, theta, dx, dy, dz = box
    c, s = np.cos(theta), np.sin(theta)
    out = []
    for sx in (-0.5, 0.5):
        for sy in (-0.5, 0.5):
            for sz in (-0.5, 0.5):
                u, v = sx * dx, sy * dy
                out.append((x + c * u - s * v, y + s * u + c * v, z + sz * dz))
    return np.array(out)
