"""The source document's stale tf2 lookup, reproduced and fixed.

A wrist camera on a mobile base moving at 0.3 m/s along odom x; the camera's
detection is stamped 65 ms before the latest robot state. Resolving it with the
latest state (tf2's ``Time()``) misplaces it by 0.3 m/s x 0.065 s = 1.95 cm;
resolving it at its own stamp matches the ground truth.

    PYTHONPATH=. python examples/stale_lookup.py
"""

from __future__ import annotations

import numpy as np

import kinechain
from kinechain import load
from kinechain.sensing.timebuffer import StateBuffer
from kinechain.transform import Transform

SPEED = 0.3  # m/s, along odom x
LAG = 0.065  # s, detection stamp before the latest state
RATE = 100.0  # Hz, robot state (joint states + odometry)


def odom_from_base(t: float) -> Transform:
    """Where the base really is at time t [s]: T_odom_base."""
    return Transform(np.eye(3), [SPEED * t, 0.0, 0.0], to_frame="odom", from_frame="base")


def main() -> None:
    robot = load("worked_example_arm")
    buf = StateBuffer(robot)  # 10 s window, like tf2's cache
    for k in range(int(RATE) + 1):  # one second of states
        t = k / RATE
        buf.add(t, {"wrist_joint": 0.0}, base_pose=odom_from_base(t))

    p_camera = [0.30, 0.10, 0.20]  # m, the worked example's detection
    t_detection = buf.latest - LAG

    # ground truth: the camera point through the worked example's chain (base point
    # (0.80, 0.10, 1.45)) from where the base was when the image was taken
    truth = odom_from_base(t_detection).apply([0.80, 0.10, 1.45])

    fixed = kinechain.resolve(buf.at(t_detection), p_camera, sensor="wrist_camera", target="odom")
    stale = kinechain.resolve(buf.at(buf.latest), p_camera, sensor="wrist_camera", target="odom")
    err_fixed = float(np.linalg.norm(fixed.points - truth))
    err_stale = float(np.linalg.norm(stale.points - truth))

    print(f"base speed {SPEED} m/s, detection stamped {1e3 * LAG:.0f} ms before the latest state")
    print(f"ground truth in odom            : {np.round(truth, 6).tolist()} m")
    print(f"resolved at the latest state    : {np.round(stale.points, 6).tolist()} m")
    print(f"resolved at the detection stamp : {np.round(fixed.points, 6).tolist()} m")
    print(f"error with the latest state     : {err_stale:.6f} m  (expected {SPEED * LAG:.4f} m)")
    print(f"error at the detection stamp    : {err_fixed:.3e} m")
    print(
        f"round-trip epsilon, both        : {stale.round_trip_error:.1e} m, "
        f"{fixed.round_trip_error:.1e} m (a stale transform is still rigid: "
        "only the stamp catches it)"
    )
    print(
        f"gap to the buffer samples       : {1e3 * fixed.gap_before:.3f} ms before, "
        f"{1e3 * fixed.gap_after:.3f} ms after"
    )


if __name__ == "__main__":
    main()
