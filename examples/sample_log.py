"""Write a small ROS 2 MCAP log to try ``kinechain log resolve`` on (no ROS install needed).

One second of a UR5 with a wrist camera (registry robot ``ur5_camera``): 101
``sensor_msgs/msg/JointState`` messages on ``/joint_states`` (100 Hz, every joint moving
at a constant rate), and ``geometry_msgs/msg/PointStamped`` detections on ``/detections``
in the camera's optical frame ``wrist_camera``: one every 0.1 s (between two joint states) of a point fixed at
``TARGET`` in the base frame ``world``, as the moving camera saw it at its stamp, and one
stamped 0.2 s after the last joint state (a row kinechain cannot resolve: it says why).
Resolving the log puts every other detection back at ``TARGET``::

    python examples/sample_log.py                 # writes examples/data/sample_log.mcap
    kinechain log resolve examples/data/sample_log.mcap --robot ur5_camera \\
        --sensor wrist_camera --detections /detections -o detections.parquet

Needs the ``logs`` extra (``pip install ".[logs]"``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import kinechain as kc

SEP = "=" * 80 + "\n"
HEADER = (
    "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"
    + SEP
    + "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
)
#: The ROS 2 definitions as rosbag2 stores them in MCAP schemas (dependencies appended).
JOINT_STATE_DEF = (
    "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\n"
    "float64[] effort\n" + SEP + HEADER
)
POINT_STAMPED_DEF = (
    "std_msgs/Header header\ngeometry_msgs/Point point\n"
    + SEP
    + HEADER
    + SEP
    + "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n"
)

T0 = 1_700_000_000  # the log's first stamp [s, Unix time]
RATE_HZ = 100  # joint states per second
Q0 = np.array([0.1, -1.2, 1.4, -0.6, 1.1, 0.2])  # joint values at T0 [rad]
W = np.array([0.4, 0.2, -0.3, 0.25, -0.2, 0.5])  # joint rates [rad/s]
TARGET = np.array([0.5, 0.3, 0.1])  # the detected point, in the base frame world [m]
BETWEEN_S = 0.005  # detections fall between two joint states [s]
LATE_S = 1.2  # the stamp of the detection after the log [s from T0]
OUT = Path(__file__).resolve().parent / "data" / "sample_log.mcap"


def _header(t: float, frame: str) -> dict:
    ns = round(t * 1e9)
    return {"stamp": {"sec": T0 + ns // 10**9, "nanosec": ns % 10**9}, "frame_id": frame}


def write_log(path: Path) -> list[dict]:
    """Write the log to ``path``; the detection messages, in the order written."""
    from mcap_ros2.writer import Writer

    robot = kc.load("ur5_camera")
    detections = []
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as f:
        w = Writer(f)
        js = w.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE_DEF)
        ps = w.register_msgdef("geometry_msgs/msg/PointStamped", POINT_STAMPED_DEF)
        for k in range(RATE_HZ + 1):
            t = k / RATE_HZ
            msg = {"header": _header(t, ""), "name": list(robot.joint_names),
                   "position": (Q0 + W * t).tolist(), "velocity": [], "effort": []}  # fmt: skip
            log_ns = T0 * 10**9 + round(t * 1e9)
            w.write_message("/joint_states", js, msg, log_time=log_ns, publish_time=log_ns)
            if k % 10 == 5 or k == RATE_HZ:  # at 0.055, 0.155, ... 0.955 s, and one late
                stamp = t + BETWEEN_S if k < RATE_HZ else LATE_S
                T = robot.transform("wrist_camera", robot.base_frame, Q0 + W * min(stamp, 1.0))
                p = T @ TARGET  # the target in the camera frame [m]
                det = {"header": _header(stamp, "wrist_camera"),
                       "point": dict(zip("xyz", p.tolist()))}  # fmt: skip
                w.write_message("/detections", ps, det, log_time=log_ns, publish_time=log_ns)
                detections.append(det)
        w.finish()
    return detections


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=OUT, help=f"the MCAP file (default: {OUT})")
    a = ap.parse_args()
    dets = write_log(a.out)
    print(f"wrote {a.out}: {RATE_HZ + 1} joint states on /joint_states, {len(dets)} detections "
          f"on /detections (frame wrist_camera) of the point {TARGET.tolist()} in world")  # fmt: skip
    print(
        f"try: kinechain log resolve {a.out} --robot ur5_camera --sensor wrist_camera "
        "--detections /detections -o detections.parquet"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
