"""A calibrated wrist camera: lens distortion from a ROS calibration YAML file, detections in
raw pixels, points in the robot's base frame.

The camera on Panda's hand (examples/wrist_camera.yaml, the format ROS's camera calibrator
writes) has a wide lens (plumb_bob, k1 = -0.28). Four markers lie on the table at known
base-frame positions; a detector reported their raw (distorted) pixels and the depth image
their depth along the optical axis (REP-118). ``kinechain.resolve`` of ``Pixels`` undistorts (to convergence),
back-projects and resolves them; ``project`` maps the markers back into the image. Treating
the raw pixels as an ideal pinhole's misplaces them by centimetres.

    python examples/calibrated_camera.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import kinechain
import kinechain as kc
from kinechain.camera.cameras import CameraIntrinsics
from kinechain.transform import Transform

YAML = Path(__file__).with_name("wrist_camera.yaml")
JOINTS = {
    "panda_joint1": 0.0,
    "panda_joint2": -0.3,
    "panda_joint4": -2.2,
    "panda_joint6": 1.9,
    "panda_joint7": 0.785,
}
#: Known marker positions on the table, base frame panda_link0 [m].
MARKERS = np.array([[0.60, 0.15, 0.0], [0.55, -0.20, 0.0], [0.40, 0.00, 0.0], [0.68, 0.22, 0.0]])
#: What the detector reported: raw pixels [px] (u right, v down) and depth along z [m].
PIXELS = np.array(
    [
        [508.27890078, 353.05844825],
        [69.05717589, 288.88472367],
        [318.71450378, 96.24556136],
        [581.65509599, 443.22062028],
    ]
)
DEPTH = np.full(4, 0.466193311)


def main() -> None:
    camera = CameraIntrinsics.from_camera_info(YAML)
    print(
        f"camera from {YAML.name}: {camera.width}x{camera.height}, {camera.distortion_model} {camera.distortion}"
    )
    robot = kc.load("panda")
    mount = Transform.from_xyz_rpy(
        (0.05, 0.0, 0.04), (0.0, 0.0, -np.pi / 2), to_frame="panda_hand", from_frame="wrist_camera"
    )
    # the mount places the camera's optical frame (z forward, x right, y down)
    robot.attach_sensor(
        "wrist_camera", "panda_hand", mount, intrinsics=camera, convention="optical"
    )

    res = kinechain.resolve(
        robot.at(JOINTS), kinechain.Pixels(PIXELS, DEPTH), sensor="wrist_camera"
    )
    err = np.linalg.norm(res.points - MARKERS, axis=1)
    print(f"markers in {res.frame} [m]:")
    for p in res.points:
        print(f"  ({p[0]:+.6f}, {p[1]:+.6f}, {p[2]:+.6f})")
    print(f"largest error vs the known markers: {err.max():.1e} m (pixels given to 1e-8 px)")
    print(
        f"trusted: {res.trusted}, round-trip epsilon {res.round_trip_error:.1e} m, "
        f"pixel round trip {res.pixel_round_trip_error:.1e} px"
    )

    uv, visible = kinechain.project(robot.at(JOINTS), MARKERS, sensor="wrist_camera")
    print(
        f"markers projected back: largest pixel error {np.abs(uv - PIXELS).max():.1e} px, "
        f"all visible: {bool(np.all(visible))}"
    )

    pinhole = CameraIntrinsics(
        camera.fx, camera.fy, camera.cx, camera.cy, camera.width, camera.height
    )
    T = np.array(robot.transform("panda_link0", "wrist_camera", JOINTS).matrix)
    naive = pinhole.back_project(PIXELS, DEPTH) @ T[:3, :3].T + T[:3, 3]
    print(
        f"the same pixels as an ideal pinhole: up to {np.linalg.norm(naive - MARKERS, axis=1).max() * 1e3:.1f} mm off"
    )


if __name__ == "__main__":
    main()
