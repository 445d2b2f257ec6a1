"""Faces-layer tests written for mutants of the mutation campaign (issue 21) that no test
killed: ``benchmarks/mutation_campaign.py`` names each mutant these tests kill."""

from __future__ import annotations

import numpy as np
import pytest

from kinechain.cli import main
from kinechain.cli.errors import cli_message, kinechain_message
from kinechain.constants import ROUND_TRIP_TOLERANCE_M
from kinechain.errors import ShapeError
from kinechain.loading import load
from kinechain.sensing.covariance import check_sigma


@pytest.mark.parametrize("name", ["joint", "depth", "pixel"])
def test_cli_messages_name_the_sigma_flags_not_the_keywords(name):
    """Mutant F5 (the *_sigma -> --*-sigma rule undone). The library's own refusal of a
    negative sigma, in the CLI's words, names the flag (by hand: ``--NAME-sigma``)."""
    with pytest.raises(ShapeError) as exc:
        check_sigma(-1.0, f"{name}_sigma", "m")
    text = kinechain_message(exc.value, None)
    assert text.startswith(f"--{name}-sigma = -1.0 must be finite, >= 0")
    assert f"{name}_sigma" not in text
    # the rule keeps other words alone
    assert cli_message("a joint_sigmas list", "resolve") == "a joint_sigmas list"


# ------------------------------------------------------------ log resolve exit 1
_SEP = "=" * 80 + "\n"
_TIME = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
_HEADER = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"
_JOINT_STATE = (
    "std_msgs/Header header\n\nstring[] name\nfloat64[] position\nfloat64[] velocity\n"
    "float64[] effort\n" + _SEP + _HEADER + _SEP + _TIME
)
_POINT_STAMPED = (
    "std_msgs/Header header\nPoint point\n" + _SEP + _HEADER + _SEP + _TIME + _SEP
    + "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n"
)  # fmt: skip
_T0 = 1_700_000_000
#: one ordinary detection and one 1e12 m away (ulp(1e12 m) ~ 1.2e-4 m: its round trip fails)
_POINTS = [(0.1, -0.05, 0.8), (1e12, -2e12, 3e12)]


def _write_log(path, robot) -> None:
    from mcap_ros2.writer import Writer

    with open(path, "wb") as f:
        w = Writer(f)
        js = w.register_msgdef("sensor_msgs/msg/JointState", _JOINT_STATE)
        ps = w.register_msgdef("geometry_msgs/msg/PointStamped", _POINT_STAMPED)
        for k in range(3):
            header = {"stamp": {"sec": _T0 + k, "nanosec": 0}, "frame_id": ""}
            msg = {"header": header, "name": list(robot.joint_names),
                   "position": [0.1 * k] * robot.dof, "velocity": [], "effort": []}  # fmt: skip
            w.write_message("/joint_states", js, msg, log_time=k + 1, publish_time=k + 1)
        for i, p in enumerate(_POINTS):
            header = {"stamp": {"sec": _T0 + 1, "nanosec": 0}, "frame_id": "wrist_camera"}
            msg = {"header": header, "point": dict(zip("xyz", p))}
            w.write_message("/detections", ps, msg, log_time=10 + i, publish_time=10 + i)
        w.finish()


def test_log_resolve_exits_1_when_a_detection_is_untrusted(tmp_path, capsys):
    """Mutant F6 (``kinechain log resolve`` exits 0 whatever it found). The far detection's
    round trip fails (checked independently with a general matrix inverse), so the
    command writes its table and exits 1, saying 1 untrusted."""
    pytest.importorskip("mcap_ros2.writer")
    pytest.importorskip("pyarrow")
    robot = load("ur5_camera")
    log = tmp_path / "far.mcap"
    _write_log(log, robot)
    T = np.asarray(robot.transform(robot.base_frame, "wrist_camera", [0.1] * robot.dof).matrix)
    Ti = np.linalg.inv(T)
    p = np.array(_POINTS)
    back = (p @ T[:3, :3].T + T[:3, 3]) @ Ti[:3, :3].T + Ti[:3, 3]
    err = np.linalg.norm(back - p, axis=1)
    assert err[0] < ROUND_TRIP_TOLERANCE_M < err[1]
    out = tmp_path / "det.parquet"
    argv = ["log", "resolve", str(log), "--robot", "ur5_camera", "--sensor", "wrist_camera",
            "--detections", "/detections", "-o", str(out)]  # fmt: skip
    rc = main(argv)
    cap = capsys.readouterr()
    assert "2 resolved, 0 not, 1 untrusted" in cap.out
    assert rc == 1 and out.is_file()
