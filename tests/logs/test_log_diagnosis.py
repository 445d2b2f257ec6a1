"""``kinechain log diagnose`` and ``kinechain.logs.diagnosis.diagnose_log`` on MCAP logs written
with mcap-ros2-support's writer: a UR5's wrist camera sees a static object while the arm
moves; one log's detections arrive 65 ms after their stamps (a system looking the transform
up on arrival: a stale lookup), the other's camera sits 8 mm off its declared mount (a
drifted calibration). Detections are made from the oracle's forward kinematics."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("mcap_ros2.writer")

import kinechain as kc  # noqa: E402
from kinechain.cli import main  # noqa: E402
from kinechain.logs.diagnosis import diagnose_log  # noqa: E402
from kinechain.verify import oracle  # noqa: E402

ROBOT = kc.load("ur5_camera")
TREE = oracle.parse(str(kc.registry()["ur5_camera"].urdf))
T0 = 1_700_000_000
OBJECT = np.array([0.45, 0.15, 0.05])
SEP = "=" * 80 + "\n"
HEADER = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"
TIME = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
JOINT_STATE = (
    "std_msgs/Header header\n\nstring[] name\nfloat64[] position\nfloat64[] velocity\n"
    "float64[] effort\n" + SEP + HEADER + SEP + TIME
)
POINT_STAMPED = (
    "std_msgs/Header header\nPoint point\n" + SEP + HEADER + SEP + TIME + SEP
    + "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n"
)  # fmt: skip


def trajectory(t):
    q0 = np.array([0.3, -1.4, 1.6, -1.8, -1.57, 0.0])
    w = np.array([1.1, 0.8, 0.9, 1.4, 1.2, 1.5])
    return q0 + 0.25 * np.sin(np.outer(np.atleast_1d(t), w) + np.arange(6))


def header(t, frame):
    ns = round(t * 1e9)
    return {"stamp": {"sec": T0 + ns // 10**9, "nanosec": ns % 10**9}, "frame_id": frame}


def write_log(path, shift_xyz, arrival_delay):
    """States at 200 Hz for 8 s; a detection every 0.2 s, logged ``arrival_delay`` late."""
    from mcap_ros2.writer import Writer

    T_link_cam = np.asarray(ROBOT.sensors["wrist_camera"].T_parent_sensor).copy()
    T_link_cam[:3, 3] += T_link_cam[:3, :3] @ np.asarray(shift_xyz)
    rng = np.random.default_rng(0)
    events = []
    for k in range(1600):
        t = k / 200.0
        q = trajectory(t)[0]
        msg = {"header": header(t, ""), "name": list(ROBOT.joint_names),
               "position": q.tolist(), "velocity": [], "effort": []}  # fmt: skip
        events.append((t, "/joint_states", msg))
        if k % 40 == 20 and k < 1500:
            fk = TREE.forward_kinematics(dict(zip(ROBOT.joint_names, q)))
            T = np.linalg.inv(fk["world"]) @ fk["camera_link"] @ T_link_cam
            p = (np.linalg.inv(T) @ np.append(OBJECT, 1.0))[:3] + rng.normal(size=3) * 5e-4
            point = {"header": header(t, "wrist_camera"), "point": dict(zip("xyz", p.tolist()))}
            events.append((t + arrival_delay, "/object", point))
    with open(path, "wb") as f:
        w = Writer(f)
        js = w.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE)
        ps = w.register_msgdef("geometry_msgs/msg/PointStamped", POINT_STAMPED)
        for t, topic, msg in sorted(events, key=lambda e: e[0]):
            ns = T0 * 10**9 + round(t * 1e9)
            w.write_message(
                topic, js if topic == "/joint_states" else ps, msg, log_time=ns, publish_time=ns
            )
        w.finish()


def test_a_log_of_stale_lookups_is_named(tmp_path):
    path = tmp_path / "stale.mcap"
    write_log(path, (0.0, 0.0, 0.0), 0.065)
    found = diagnose_log(path, ROBOT, sensor="wrist_camera", detections="/object")
    assert found.verdict == "stale_lookup"
    np.testing.assert_allclose(found.gaps, 0.065, atol=1e-6)
    assert found.fits["stale_lookup"].values["k"] == pytest.approx(1.0, abs=0.05)


def test_log_diagnose_names_a_shifted_mount(tmp_path, capsys):
    path = tmp_path / "drift.mcap"
    write_log(path, (0.008, -0.003, 0.0), 0.065)
    argv = ["log", "diagnose", str(path), "--robot", "ur5_camera", "--sensor", "wrist_camera",
            "--detections", "/object", "--lookup-delay", "0", "--json"]  # fmt: skip
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["verdict"] == "drifted_calibration"
    np.testing.assert_allclose(
        out["fits"]["drifted_calibration"]["values"]["b"], [0.008, -0.003, 0.0], atol=1.5e-3
    )
    assert main(argv[:-1]) == 0
    assert capsys.readouterr().out.startswith(
        "drifted_calibration: the errors stay a constant offset"
    )
    assert main([*argv[:5], "--sensor", "wrist_camra", *argv[7:]]) == 2
    assert 'did you mean "wrist_camera"' in capsys.readouterr().err
