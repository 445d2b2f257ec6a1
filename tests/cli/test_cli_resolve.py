"""``kinechain resolve`` through ``main([...])``: values by hand or from the oracle."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kinechain.cli import main
from kinechain.robot.registry import get_entry
from kinechain.verify import oracle


def _json(capsys, argv: list[str], code: int = 0) -> dict:
    assert main(argv) == code
    return json.loads(capsys.readouterr().out)


def test_worked_example_json(capsys):
    out = _json(
        capsys,
        [
            "resolve",
            "worked_example_arm",
            "--sensor",
            "wrist_camera",
            "--point",
            "0.3,0.1,0.2",
            "--json",
        ],
    )
    assert (out["robot"], out["sensor"], out["target"], out["unit"]) == (
        "worked_example_arm",
        "wrist_camera",
        "base",
        "m",
    )
    np.testing.assert_allclose(out["points"], [[0.80, 0.10, 1.45]], rtol=0, atol=1e-12)
    assert out["round_trip_error"] < 1e-12 and out["trusted"] is True
    assert out["joints"] == {"wrist_joint": 0.0}


def test_millimetres_several_points_joints_and_target(capsys):
    argv = ["resolve", "worked_example_arm", "--sensor", "wrist_camera", "--unit", "mm"]
    argv += ["--point", "300,100,200", "--point", "0,0,0", "--json"]
    out = _json(capsys, argv)
    # (300, 100, 200) mm = the worked example; the sensor origin is at (0.50, 0, 1.25)
    np.testing.assert_allclose(out["points"], [[0.8, 0.1, 1.45], [0.5, 0.0, 1.25]], atol=1e-12)
    assert out["input_unit"] == "mm" and out["unit"] == "m"
    # wrist_joint = 90 deg: Rz(90) (x, y) = (-y, x) of the wrist point (0.80, 0.10)
    argv = ["resolve", "worked_example_arm", "--sensor", "wrist_camera", "--point", "0.3,0.1,0.2"]
    out = _json(capsys, argv + ["--joint", "wrist_joint=90", "--degrees", "--json"])
    np.testing.assert_allclose(out["points"], [[-0.10, 0.80, 1.45]], rtol=0, atol=1e-12)
    out = _json(capsys, argv + ["--target", "wrist", "--json"])
    assert out["target"] == "wrist"
    np.testing.assert_allclose(out["points"], [[0.80, 0.10, 0.45]], rtol=0, atol=1e-12)


def test_text_output(capsys):
    argv = ["resolve", "worked_example_arm", "--sensor", "wrist_camera", "--point", "0.3,0.1,0.2"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "1 detection(s) from wrist_camera in the base frame base [m]" in text
    assert "(+0.800000, +0.100000, +1.450000)" in text
    assert "trusted" in text
    # the configuration used, with units, the defaulted joint marked
    assert "  wrist_joint  +0.000000 rad  * neutral (not given)" in text.splitlines()


def test_pixels_against_the_oracle(capsys):
    # fx = fy = 615, cx = 320, cy = 240: pixel (443, 117) at 1.23 m -> (0.246, -0.246, 1.23)
    joints = {"shoulder_pan_joint": 0.4, "elbow_joint": -1.1, "wrist_2_joint": 0.7}
    argv = ["resolve", "ur5_camera", "--sensor", "wrist_camera", "--json"]
    argv += [f"--joint={k}={v}" for k, v in joints.items()]
    links = oracle.forward_kinematics(get_entry("ur5_camera").urdf, joints)
    T = links["camera_link"]
    R_body_optical = np.array([[0, 0, 1], [-1, 0, 0], [0, -1, 0]])  # by hand
    expected = T[:3, :3] @ R_body_optical @ [0.246, -0.246, 1.23] + T[:3, 3]
    out = _json(capsys, argv + ["--pixel", "443,117", "--depth", "1.23"])
    assert out["target"] == "world"
    np.testing.assert_allclose(out["points"], [expected], rtol=0, atol=1e-12)
    # in millimetres, two pixels sharing one depth; then one depth per pixel
    two = ["--pixel", "443,117", "--pixel", "320,240", "--unit", "mm"]
    out = _json(capsys, argv + two + ["--depth", "1230"])
    np.testing.assert_allclose(out["points"][0], expected, rtol=0, atol=1e-12)
    axis = T[:3, 3] + 1.23 * T[:3, 0]  # the principal ray is camera_link's x axis
    np.testing.assert_allclose(out["points"][1], axis, rtol=0, atol=1e-12)
    out = _json(capsys, argv + two + ["--depth", "1230", "--depth", "2460"])
    np.testing.assert_allclose(out["points"][1], T[:3, 3] + 2.46 * T[:3, 0], atol=1e-12)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--point", "0.3,0.1,0.2", "--unit", "inch"], "valid units"),
        ([], "not both and not neither"),
        (["--point", "1,2,3", "--pixel", "1,2", "--depth", "1"], "not both"),
        (["--point", "1,2"], "3 finite comma-separated numbers"),
        (["--point", "1,2,3", "--depth", "1"], "--depth goes with --pixel"),
        (["--pixel", "1,2"], "one --depth for every --pixel"),
        (["--pixel", "1,2", "--depth", "1"], "no camera intrinsics"),
        (["--point", "1,2,3", "--target", "odom"], "is not a frame"),
        (["--point", "1,2,3", "--joint", "wrist=1"], 'did you mean "wrist_joint"'),
    ],
)
def test_errors_exit_2_with_one_line(capsys, extra, message):
    argv = ["resolve", "worked_example_arm", "--sensor", "wrist_camera", *extra]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("kinechain resolve: error: ") and message in err


def test_unknown_sensor_and_pixel_depth_errors(capsys):
    assert main(["resolve", "worked_example_arm", "--sensor", "wrist_cam", "--point", "1,2,3"]) == 2
    assert 'did you mean "wrist_camera"' in capsys.readouterr().err
    argv = ["resolve", "ur5_camera", "--sensor", "wrist_camera", "--pixel", "1,2", "--depth", "-1"]
    assert main(argv) == 2
    assert "depth must be finite and > 0" in capsys.readouterr().err


def test_untrusted_far_point(capsys):
    # 1e12 m away, float64 cannot round-trip to 1e-6 m (ulp(1e12) ~ 1.2e-4 m)
    argv = ["resolve", "ur5_camera", "--sensor", "wrist_camera", "--point", "7e11,-9e11,1e12"]
    argv += ["--joint", "shoulder_pan_joint=0.4", "--joint", "elbow_joint=-1.1"]
    assert main(argv) == 2
    assert "round-trip error epsilon" in capsys.readouterr().err
    out = _json(capsys, argv + ["--allow-untrusted", "--json"], code=1)
    assert out["trusted"] is False and out["round_trip_error"] > 1e-6


#: R_body_optical by hand: the columns are the optical axes (z forward = body x, x right =
#: -body y, y down = -body z) in camera_link's body frame (robots/sensors.json's wrist_camera)
R_BODY_OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def _oracle_point(urdf, joints: dict, p_optical: np.ndarray) -> np.ndarray:
    T = oracle.forward_kinematics(urdf, joints)["camera_link"]
    return T[:3, :3] @ (R_BODY_OPTICAL @ p_optical) + T[:3, 3]


def test_joint_sigma_with_degrees_is_in_degrees(capsys):
    """``--degrees`` applies to ``--joint-sigma`` too: 1 deg of noise on every joint gives
    ``sigma^2 J J^T`` with sigma = radians(1) and J = d p_world / d q, here by central
    differences of the oracle's chain (no kinechain code), not 1 rad (3283 times more)."""
    import json
    import math

    from kinechain.cli import main

    argv = ["resolve", "ur5_camera", "--sensor", "wrist_camera", "--point", "0.1,0,0.5"]
    argv += ["--degrees", "--joint", "shoulder_pan_joint=10", "--joint-sigma", "1", "--json"]
    assert main(argv) == 0
    got = np.array(json.loads(capsys.readouterr().out)["covariance"])
    urdf = get_entry("ur5_camera").urdf
    names = list(oracle.parse(urdf).independent_joint_names)
    q = {n: 0.0 for n in names} | {"shoulder_pan_joint": math.radians(10)}
    p, h = np.array([0.1, 0.0, 0.5]), 1e-6  # [m] in the optical frame, [rad]
    J = np.stack(
        [
            (_oracle_point(urdf, q | {n: q[n] + h}, p) - _oracle_point(urdf, q | {n: q[n] - h}, p))
            / (2 * h)
            for n in names
        ],
        axis=1,
    )  # (3, 6)
    assert J.shape == (3, 6)
    want = math.radians(1) ** 2 * J @ J.T
    np.testing.assert_allclose(got[0], want, rtol=1e-6, atol=1e-15)
    # a robot with a prismatic joint: the flag cannot mean one unit for all its joints
    assert (
        main(
            [
                "resolve",
                "panda",
                "--sensor",
                "hand_camera",
                "--point",
                "0.1,0,0.5",
                "--degrees",
                "--joint-sigma",
                "1",
            ]
        )
        == 2
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "prismatic joints (panda_finger_joint1)" in err[0]
