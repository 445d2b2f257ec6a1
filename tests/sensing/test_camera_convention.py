"""A camera reads pixels in its optical frame (z forward), never along a body frame's x axis.

Expected values: the oracle's ``T_world_camera_link`` (its own URDF reading, no Pinocchio),
the body-to-optical rotation written out by hand, and OpenCV's ``undistortPoints`` (iterated
to convergence) for the ray of a pixel through ``examples/wrist_camera.yaml``'s lens.
"""

from __future__ import annotations

import json
import math
import pickle
import warnings
from pathlib import Path

import cv2
import numpy as np
import pytest

import kinechain
from kinechain.camera.cameras import CameraIntrinsics
from kinechain.camera.sensor import Sensor
from kinechain.cli import main
from kinechain.errors import KinechainWarning, SensorError
from kinechain.transform import Transform
from kinechain.verify import oracle

YAML = str(Path(__file__).resolve().parents[2] / "examples" / "wrist_camera.yaml")
#: optical z (forward) = body x, optical x (right) = -body y, optical y (down) = -body z
R_BODY_OPTICAL_BY_HAND = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
#: examples/wrist_camera.yaml, read by eye
K = np.array([[612.4, 0.0, 318.7], [0.0, 614.1, 243.2], [0.0, 0.0, 1.0]])
D = np.array([-0.28, 0.07, 0.0008, -0.0005, 0.0])
PIXEL, DEPTH = (320.0, 240.0), 0.5
ISSUE_ARGV = ["resolve", "ur5_camera", "--sensor", "camera_link", "--camera-info", YAML]
ISSUE_ARGV += ["--pixel", "320,240", "--depth", "0.5"]
CAM = CameraIntrinsics(600.0, 600.0, 320.0, 240.0, 640, 480)


def point_in_optical_frame() -> np.ndarray:
    """The pixel's ray from OpenCV, scaled to z = DEPTH [m]."""
    crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-15)
    xy = cv2.undistortPoints(np.array([[PIXEL]]), K, D, criteria=crit).reshape(2)
    return np.array([xy[0] * DEPTH, xy[1] * DEPTH, DEPTH])


def T_world_camera_link(robot) -> np.ndarray:
    return oracle.forward_kinematics(robot.source.entry.urdf, dict(robot.at().joints))[
        "camera_link"
    ]


def expected_world(robot, R_link_camera: np.ndarray) -> np.ndarray:
    T = T_world_camera_link(robot)
    return T[:3, :3] @ R_link_camera @ point_in_optical_frame() + T[:3, 3]


def identity(parent: str, name: str) -> Transform:
    return Transform(np.eye(3), [0.0, 0.0, 0.0], to_frame=parent, from_frame=name)


# --------------------------------------------------------------- the command line
def test_the_issue_command_is_refused_naming_the_flag(capsys):
    """The camera on camera_link (a body frame, x forward) read the pixel along camera_link's
    z axis: (1.317, 0.223, 0.062) "trusted". Now one line, exit 2, naming the flag."""
    assert main(ISSUE_ARGV) == 2
    out = capsys.readouterr()
    err = out.err.strip().splitlines()
    assert out.out == "" and len(err) == 1, err
    assert err[0].startswith("kinechain resolve: error: --sensor camera_link --camera-info: ")
    assert "pixels are only meaningful in a camera's optical frame" in err[0]
    assert "Pass --camera-convention body for a camera looking along camera_link's x axis" in err[0]
    assert "--sensor wrist_camera" in err[0] and "convention=" not in err[0]
    project = ["project", "ur5_camera", "--sensor", "camera_link", "--camera-info", YAML]
    assert main([*project, "--point", "1,0.2,0.06"]) == 2
    assert "--camera-convention body" in capsys.readouterr().err


def test_the_optical_frame_and_the_body_flag_give_the_hand_computed_point(ur5, capsys):
    """Through wrist_camera (camera_link's optical frame), and through camera_link with
    --camera-convention body, the pixel lies 0.5 m along camera_link's x axis:
    (0.820, 0.721, 0.063); with --camera-convention optical the caller says camera_link
    itself looks along its z axis, and gets that geometry (1.317, 0.223, 0.062)."""
    right = expected_world(ur5, R_BODY_OPTICAL_BY_HAND)
    np.testing.assert_allclose(right, [0.819856, 0.721450, 0.063448], atol=1e-6)
    optical = ["resolve", "ur5_camera", "--sensor", "wrist_camera", "--camera-info", YAML]
    optical += ["--pixel", "320,240", "--depth", "0.5"]
    assert main(optical) == 0
    assert "  [0] (+0.819856, +0.721450, +0.063448)" in capsys.readouterr().out
    for argv in (optical, [*ISSUE_ARGV, "--camera-convention", "body"]):
        assert main([*argv, "--json"]) == 0
        out = json.loads(capsys.readouterr().out)
        np.testing.assert_allclose(out["points"], [right], rtol=0, atol=1e-9)
    assert main([*ISSUE_ARGV, "--camera-convention", "optical", "--json"]) == 0
    wrong_axis = expected_world(ur5, np.eye(3))
    np.testing.assert_allclose(wrong_axis, [1.317250, 0.222511, 0.061903], atol=1e-6)
    points = json.loads(capsys.readouterr().out)["points"]
    np.testing.assert_allclose(points, [wrong_axis], rtol=0, atol=1e-9)


def test_camera_convention_flag_refusals(capsys):
    """The flag describes --camera-info's frame, and cannot turn an optical sensor again."""
    argv = ["resolve", "ur5_camera", "--sensor", "wrist_camera", "--pixel", "1,1", "--depth", "1"]
    cases = (
        ([*argv, "--camera-convention", "body"], "give it with --camera-info FILE.yaml"),
        (
            [*argv, "--camera-info", YAML, "--camera-convention", "body"],
            "sensor wrist_camera of ur5_camera is an optical frame already (z forward)",
        ),
        (
            [*ISSUE_ARGV[:2], "--sensor", "cam_link", "--sensor-at", "tool0", *ISSUE_ARGV[4:]],
            "Pass --camera-convention body if --sensor-rpy places the camera's body frame",
        ),
    )
    for args, fragment in cases:
        assert main(args) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and fragment in err[0], err


def test_a_link_named_optical_cannot_be_turned_again_by_the_body_flag(capsys, tmp_path):
    """A robot link whose name ends in _optical_frame is optical (as attach_sensor takes
    it): --camera-convention body would append R_BODY_OPTICAL to it, and read every pixel
    along its x axis, as it is refused for an optical sensor. Without the flag it reads."""
    urdf = (Path(__file__).resolve().parents[2] / "robots" / "ur5_camera.urdf").read_text()
    joint = (
        '<link name="cam_optical_frame"/><joint name="cam_joint" type="fixed">'
        '<parent link="camera_link"/><child link="cam_optical_frame"/>'
        '<origin xyz="0 0 0" rpy="-1.5707963267948966 0 -1.5707963267948966"/></joint></robot>'
    )
    path = tmp_path / "ur5_optical.urdf"
    path.write_text(urdf.replace("</robot>", joint))
    argv = ["resolve", str(path), "--sensor", "cam_optical_frame", "--camera-info", YAML]
    argv += ["--pixel", "320,240", "--depth", "0.5"]
    assert main([*argv, "--camera-convention", "body"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].endswith(
        "--camera-convention body: cam_optical_frame of ur5_camera is an optical frame "
        "already (its name ends in _optical_frame or _optical); leave out --camera-convention"
    ), err
    assert main([*argv, "--json"]) == 0
    # by hand: the optical frame is camera_link turned by R_BODY_OPTICAL, as wrist_camera
    T = T_world_camera_link(kc_load_ur5())
    want = T[:3, :3] @ R_BODY_OPTICAL_BY_HAND @ point_in_optical_frame() + T[:3, 3]
    got = json.loads(capsys.readouterr().out)["points"]
    np.testing.assert_allclose(got, [want], rtol=0, atol=1e-12)


def kc_load_ur5():
    from kinechain.loading import load

    return load("ur5_camera")


def test_a_camera_whose_names_say_nothing_is_warned_once_on_the_cli(capsys):
    argv = [*ISSUE_ARGV[:2], "--sensor", "cam", "--sensor-at", "tool0", *ISSUE_ARGV[4:]]
    assert main(argv) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith('warning: camera sensor "cam" on "tool0" is ')
    assert "pass --camera-convention optical to state it" in err[0]
    assert main([*argv, "--camera-convention", "optical"]) == 0
    assert capsys.readouterr().err == ""


# --------------------------------------------------------------------- Python
def test_a_camera_on_a_body_frame_is_refused(ur5):
    """No rotation of its own on camera_link (a body frame), or a name of a body frame."""
    with pytest.raises(SensorError, match='Pass convention="body" if T_parent_sensor places'):
        ur5.attach_sensor("cam", "camera_link", identity("camera_link", "cam"), intrinsics=CAM)
    for name in ("c_link", "camera_color_frame"):
        T = Transform.from_xyz_rpy([0, 0, 0.05], [0.3, 0, 0], to_frame="tool0", from_frame=name)
        with pytest.raises(SensorError, match=f'its name "{name}" is a ROS body frame'):
            ur5.attach_sensor(name, "tool0", T, intrinsics=CAM)
    with pytest.raises(SensorError, match='has the axes of "camera_link"'):
        Sensor("cam", "camera_link", identity("camera_link", "cam"), CAM)
    assert "cam" not in ur5.frame_names and "c_link" not in ur5.frame_names
    with pytest.raises(SensorError, match="convention = 'Optical' must be \"optical\""):
        ur5.attach_sensor("cam", "tool0", identity("tool0", "cam"), convention="Optical")


def test_convention_body_appends_r_body_optical(ur5):
    """convention="body": T_parent_sensor is the camera's body frame; the sensor frame is
    T_parent_body @ [R_body_optical | 0], and reads the pixel as wrist_camera does."""
    T_body = Transform(np.eye(3), [0.01, 0.02, 0.03], to_frame="camera_link", from_frame="cam")
    s = ur5.attach_sensor("cam", "camera_link", T_body, intrinsics=CAM, convention="body")
    by_hand = np.eye(4)
    by_hand[:3, :3], by_hand[:3, 3] = R_BODY_OPTICAL_BY_HAND, [0.01, 0.02, 0.03]
    np.testing.assert_allclose(np.asarray(s.T_parent_sensor.matrix), by_hand, atol=1e-15)
    assert s.convention == "optical" and s.T_parent_sensor.name == "T_camera_link_cam"
    res = kinechain.resolve(ur5.at(), kinechain.Pixels([320.0, 240.0], 0.5), sensor="cam")
    T = T_world_camera_link(ur5)
    p_opt = np.array([0.0, 0.0, 0.5])  # the principal point of CAM, 0.5 m out
    want = T[:3, :3] @ (R_BODY_OPTICAL_BY_HAND @ p_opt + [0.01, 0.02, 0.03]) + T[:3, 3]
    np.testing.assert_allclose(res.points, want, rtol=0, atol=1e-12)
    # the same pixel seen by a camera on camera_link's axes lies 0.5 m along its z instead
    assert np.linalg.norm(res.points - (T[:3, 2] * 0.5 + T[:3, 3])) > 0.5


def test_how_a_camera_frame_is_known_optical(ur5):
    """Declared, said, named, or placed on an optical parent (or by R_body_optical from a
    body parent): attached silently (warnings are errors here)."""
    assert ur5.sensors["wrist_camera"].convention == "optical"  # declared optical_from_body
    rpy = (-math.pi / 2, 0.0, -math.pi / 2)  # R_body_optical as an rpy
    with warnings.catch_warnings():
        warnings.simplefilter("error", KinechainWarning)
        T = Transform.from_xyz_rpy([0, 0, 0], rpy, to_frame="camera_link", from_frame="a")
        assert ur5.attach_sensor("a", "camera_link", T, intrinsics=CAM).convention == "optical"
        named = identity("camera_link", "b_optical_frame")
        s = ur5.attach_sensor("b_optical_frame", "camera_link", named, intrinsics=CAM)
        assert s.convention == "optical"
        s = ur5.attach_sensor(
            "c", "b_optical_frame", identity("b_optical_frame", "c"), intrinsics=CAM
        )
        assert s.convention == "optical"
        said = identity("camera_link", "d")
        s = ur5.attach_sensor("d", "camera_link", said, intrinsics=CAM, convention="optical")
        assert s.convention == "optical" and s.T_parent_sensor == said
        lidar = ur5.attach_sensor("lidar_link", "tool0", identity("tool0", "lidar_link"))
        assert lidar.convention is None  # no intrinsics: no pixels to misread
    copy = pickle.loads(pickle.dumps(ur5))
    assert {n: s.convention for n, s in copy.sensors.items()} == {
        n: s.convention for n, s in ur5.sensors.items()
    }


def test_declared_registry_cameras_are_optical(panda, arm):
    assert panda.sensors["hand_camera"].convention == "optical"
    # the worked example's camera: no intrinsics declared, its frame optical all the same
    # (sensors.json's "convention": "optical"), so --camera-info on it warns of nothing
    assert arm.sensors["wrist_camera"].convention == "optical"


def test_the_worked_example_camera_reads_camera_info_without_a_warning(arm, capsys):
    argv = ["resolve", "worked_example_arm", "--sensor", "wrist_camera", "--camera-info", YAML]
    assert main([*argv, "--pixel", "320,240", "--depth", "0.5", "--json"]) == 0
    out = capsys.readouterr()
    assert out.err == ""
    # by hand: the base -> wrist -> camera chain at the neutral pose is a pure translation
    # with identity rotations (tests/conftest.py), so the point is the optical point moved
    T = oracle.forward_kinematics(arm.source.entry.urdf, dict(arm.at().joints))["camera"]
    np.testing.assert_allclose(T[:3, :3], np.eye(3), atol=1e-15)
    want = point_in_optical_frame() + T[:3, 3]
    np.testing.assert_allclose(json.loads(out.out)["points"], [want], rtol=0, atol=1e-12)


def test_a_camera_whose_names_say_nothing_is_taken_as_optical_with_a_warning(panda):
    """ "cam" on panda_hand, rotated by the caller's mount: optical, as attach_sensor's
    contract says, with a KinechainWarning asking for convention=; as an error it raises
    before anything is attached."""
    T = Transform.from_xyz_rpy(
        [0.05, 0, 0.04], [0, 0, -math.pi / 2], to_frame="panda_hand", from_frame="cam"
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error", KinechainWarning)
        with pytest.raises(KinechainWarning, match='pass convention="optical" to state it'):
            panda.attach_sensor("cam", "panda_hand", T, intrinsics=CAM)
    assert "cam" not in panda.frame_names
    with pytest.warns(KinechainWarning, match='camera sensor "cam" on "panda_hand" is taken as an'):
        s = panda.attach_sensor("cam", "panda_hand", T, intrinsics=CAM)
    assert s.convention is None and s.T_parent_sensor == T
