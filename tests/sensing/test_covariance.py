"""First-order detection covariance: hand-computed cases and Monte Carlo agreement."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import kinechain
from kinechain import ShapeError, load
from kinechain.sensing.covariance import joint_covariance, pixel_covariance, point_covariance
from kinechain.tour import TOUR_JOINTS

WORKED = load("worked_example_arm")


def test_joint_noise_on_the_worked_example_by_hand():
    # wrist_joint rotates about base z; the detection (0.3, 0.1, 0.2) in the camera lands at
    # (0.8, 0.1, 1.45): a small rotation dtheta moves it by dtheta * z x (0.8, 0.1, 0)
    # = dtheta * (-0.1, 0.8, 0), so Sigma = sigma^2 [[0.01, -0.08, 0], [-0.08, 0.64, 0], [0, 0, 0]]
    sigma = 0.01
    q = {"wrist_joint": 0.0}  # joint values
    C = point_covariance(
        WORKED.at(q, check_limits=False),
        "wrist_camera",
        "base",
        np.array([[0.3, 0.1, 0.2]]),
        joint_cov=joint_covariance(WORKED, sigma),
    )
    expected = sigma**2 * np.array([[0.01, -0.08, 0], [-0.08, 0.64, 0], [0, 0, 0]])
    np.testing.assert_allclose(C[0], expected, atol=1e-15)


def test_extrinsic_and_point_noise_rotate_into_the_target():
    # rotating the wrist by 90 deg about z: sensor x -> base y, sensor y -> base -x
    q = {"wrist_joint": np.pi / 2}
    S_rho = np.diag([1.0, 4.0, 9.0]) * 1e-6
    ext = np.zeros((6, 6))
    ext[:3, :3] = S_rho  # translation-only extrinsic noise
    p = np.zeros((1, 3))  # at the sensor origin, the rotation part has no lever arm
    C = point_covariance(
        WORKED.at(q, check_limits=False), "wrist_camera", "base", p, extrinsic_cov=ext
    )[0]
    np.testing.assert_allclose(C, np.diag([4.0, 1.0, 9.0]) * 1e-6, atol=1e-18)
    C2 = point_covariance(
        WORKED.at(q, check_limits=False), "wrist_camera", "base", p, point_cov=S_rho
    )[0]
    np.testing.assert_allclose(C2, C, atol=1e-18)
    # rotation noise about the sensor z with a lever arm of 0.3 m along sensor x
    ext = np.zeros((6, 6))
    ext[5, 5] = 1e-4
    C3 = point_covariance(
        WORKED.at(q, check_limits=False),
        "wrist_camera",
        "base",
        np.array([[0.3, 0, 0]]),
        extrinsic_cov=ext,
    )[0]
    # d p_sensor = phi_z * (z x (0.3, 0, 0)) = phi_z * (0, 0.3, 0); in base: (-0.3, 0, 0) phi_z
    np.testing.assert_allclose(C3, np.diag([0.09e-4, 0, 0]), atol=1e-18)


def test_pixel_covariance_by_hand():
    # u = cx + 10 px, depth 2 m, fx = 500: x = 10 * 2 / 500 = 0.04 m
    C = pixel_covariance(
        np.array([[330.0, 240.0]]),
        np.array([2.0]),
        500,
        500,
        320,
        240,
        pixel_sigma=1.0,
        depth_sigma=0.01,
    )[0]
    # dx = z/fx du + (u - cx)/fx dz = 0.004 du + 0.02 dz ; dy = 0.004 dv ; dz = dz
    expected = np.array(
        [
            [0.004**2 + 0.02**2 * 1e-4, 0, 0.02 * 1e-4],
            [0, 0.004**2, 0],
            [0.02 * 1e-4, 0, 1e-4],
        ]
    )
    np.testing.assert_allclose(C, expected, atol=1e-15)


def monte_carlo(robot, joints, sensor, target, p, S_q, S_xi, S_p, n, rng):
    """Sample every source, compose the perturbed chain exactly, return the sample covariance."""
    v = robot.values(joints)
    sens = robot.sensors[sensor]
    T_ps = np.array(sens.T_parent_sensor.matrix)
    dq = rng.multivariate_normal(np.zeros(robot.dof), S_q, n)
    xi = rng.multivariate_normal(np.zeros(6), S_xi, n)
    dp = rng.multivariate_normal(np.zeros(3), S_p, n)
    out = np.empty((n, 3))
    for i in range(n):
        T_tp = robot.transform(target, sens.parent, v + dq[i], check_limits=False).matrix
        T_ps_i = T_ps @ pin.exp6(pin.Motion(xi[i])).homogeneous  # local perturbation
        out[i] = (T_tp @ T_ps_i @ np.append(p + dp[i], 1.0))[:3]
    return np.cov(out.T)


@pytest.mark.parametrize(
    "name, sensor, joints",
    [("ur5_camera", "wrist_camera", TOUR_JOINTS), ("panda", "hand_camera", None)],
)
def test_monte_carlo_agrees_within_5_percent(name, sensor, joints):
    robot = load(name)
    p = np.array([0.12, -0.05, 0.31])
    S_q = joint_covariance(robot, 0.002)  # 2 mrad on every joint
    S_xi = np.diag([1e-3, 1e-3, 1e-3, 2e-3, 2e-3, 2e-3]) ** 2  # 1 mm, 2 mrad
    S_p = np.diag([1e-3, 1e-3, 3e-3]) ** 2
    q = joints
    C = point_covariance(
        robot.at(q, check_limits=False),
        sensor,
        robot.base_frame,
        p[None],
        joint_cov=S_q,
        extrinsic_cov=S_xi,
        point_cov=S_p,
    )[0]
    C_mc = monte_carlo(
        robot, joints, sensor, robot.base_frame, p, S_q, S_xi, S_p, 10_000, np.random.default_rng(7)
    )
    rel = np.linalg.norm(C_mc - C) / np.linalg.norm(C)
    assert rel < 0.05, rel


def test_monte_carlo_with_a_moving_target_frame():
    # the target is a link the joint noise also moves: the relative Jacobian and the adjoint
    robot = load("ur5_camera")
    p = np.array([0.05, 0.02, 0.4])
    S_q = joint_covariance(
        robot, {"shoulder_pan_joint": 0.01, "elbow_joint": 0.005, "wrist_2_joint": 0.01}
    )
    S0 = np.zeros((6, 6))
    S_p0 = np.zeros((3, 3))
    C = point_covariance(
        robot.at(TOUR_JOINTS, check_limits=False),
        "wrist_camera",
        "upper_arm_link",
        p[None],
        joint_cov=S_q,
    )[0]
    C_mc = monte_carlo(
        robot,
        TOUR_JOINTS,
        "wrist_camera",
        "upper_arm_link",
        p,
        S_q,
        S0,
        S_p0,
        10_000,
        np.random.default_rng(3),
    )
    assert np.linalg.norm(C_mc - C) / np.linalg.norm(C) < 0.05
    # shoulder_pan moves both frames rigidly together: its noise alone contributes nothing
    C_pan = point_covariance(
        robot.at(TOUR_JOINTS, check_limits=False),
        "wrist_camera",
        "upper_arm_link",
        p[None],
        joint_cov=joint_covariance(robot, {"shoulder_pan_joint": 0.01}),
    )[0]
    np.testing.assert_allclose(C_pan, 0.0, atol=1e-15)


def test_bad_covariances_are_refused():
    q = None  # neutral
    with pytest.raises(ShapeError, match="shape"):
        point_covariance(
            WORKED.at(q, check_limits=False),
            "wrist_camera",
            "base",
            np.zeros((1, 3)),
            extrinsic_cov=np.eye(3),
        )
    with pytest.raises(ShapeError, match="symmetric"):
        point_covariance(
            WORKED.at(q, check_limits=False),
            "wrist_camera",
            "base",
            np.zeros((1, 3)),
            extrinsic_cov=np.triu(np.ones((6, 6))),
        )
    with pytest.raises(ShapeError, match="semi-definite"):
        point_covariance(
            WORKED.at(q, check_limits=False),
            "wrist_camera",
            "base",
            np.zeros((1, 3)),
            point_cov=-np.eye(3),
        )
    with pytest.raises(ShapeError, match='did you mean "wrist_joint"'):
        joint_covariance(WORKED, {"wrist_jont": 0.1})
    with pytest.raises(ShapeError, match=">= 0"):
        joint_covariance(WORKED, -1.0)


# ----------------------------------------------------------- through resolve and the CLI
def test_resolve_returns_the_propagated_covariance():
    robot = load("ur5_camera")
    p = np.array([[0.12, -0.05, 0.31], [0.0, 0.1, 0.5]])
    S_xi = np.diag([1e-3] * 3 + [2e-3] * 3) ** 2
    res = kinechain.resolve(
        robot.at(TOUR_JOINTS),
        p,
        sensor="wrist_camera",
        noise=kinechain.Noise(joint_sigma=0.002, extrinsic_covariance=S_xi),
    )
    # Monte Carlo through the exact chain, each row with its own lever arm
    S_q = joint_covariance(robot, 0.002)
    for k, rng in enumerate((np.random.default_rng(21), np.random.default_rng(22))):
        C_mc = monte_carlo(
            robot, TOUR_JOINTS, "wrist_camera", robot.base_frame, p[k], S_q, S_xi,
            np.zeros((3, 3)), 10_000, rng,
        )  # fmt: skip
        assert np.linalg.norm(C_mc - res.covariance[k]) / np.linalg.norm(C_mc) < 0.05, k
    assert res.covariance.shape == (2, 3, 3) and not res.covariance.flags.writeable
    single = kinechain.resolve(
        robot.at(TOUR_JOINTS), p[0], sensor="wrist_camera", noise=kinechain.Noise(joint_sigma=0.002)
    )
    assert single.covariance.shape == (3, 3)
    assert kinechain.resolve(robot.at(TOUR_JOINTS), p, sensor="wrist_camera").covariance is None


def test_point_covariance_in_mm_is_converted():
    res_m = kinechain.resolve(
        WORKED.at(),
        [0.3, 0.1, 0.2],
        sensor="wrist_camera",
        noise=kinechain.Noise(point_covariance=np.eye(3) * 1e-6),
    )
    res_mm = kinechain.resolve(
        WORKED.at(),
        [300, 100, 200],
        sensor="wrist_camera",
        unit="mm",
        noise=kinechain.Noise(point_covariance=np.eye(3)),
    )  # 1 mm^2
    np.testing.assert_allclose(res_mm.covariance, res_m.covariance, atol=1e-18)
    np.testing.assert_allclose(res_m.covariance, np.eye(3) * 1e-6, atol=1e-18)  # R = I


def test_resolve_pixels_propagates_pixel_and_depth_noise():
    robot = load("ur5_camera")
    k = robot.sensors["wrist_camera"].intrinsics
    res = kinechain.resolve(
        robot.at(TOUR_JOINTS),
        kinechain.Pixels([330.0, 240.0], 0.5),
        sensor="wrist_camera",
        noise=kinechain.Noise(pixel_sigma=1.0, depth_sigma=0.004),
    )
    # by hand, the pinhole (ur5's camera has no distortion): x = (u - cx) z / fx, y, z = z;
    # J = d(x, y, z)/d(u, v, z) = [[z/fx, 0, (u-cx)/fx], [0, z/fy, (v-cy)/fy], [0, 0, 1]]
    J = np.array(
        [[0.5 / k.fx, 0, (330.0 - k.cx) / k.fx], [0, 0.5 / k.fy, (240.0 - k.cy) / k.fy], [0, 0, 1]]
    )
    S_p = J @ np.diag([1.0, 1.0, 0.004**2]) @ J.T
    R = robot.transform(robot.base_frame, "wrist_camera", TOUR_JOINTS).rotation
    np.testing.assert_allclose(res.covariance, R @ S_p @ R.T, atol=1e-18)


def test_cli_resolve_json_carries_the_covariance(capsys):
    import json

    from kinechain.cli import main

    argv = [
        "resolve",
        "ur5_camera",
        "--sensor",
        "wrist_camera",
        "--pixel",
        "330,240",
        "--depth",
        "0.5",
        "--depth-sigma",
        "0.004",
        "--pixel-sigma",
        "1",
        "--joint-sigma",
        "0.002",
        "--json",
    ]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    robot = load("ur5_camera")
    res = kinechain.resolve(
        robot.at(),
        kinechain.Pixels([330.0, 240.0], 0.5),
        sensor="wrist_camera",
        noise=kinechain.Noise(joint_sigma=0.002, pixel_sigma=1.0, depth_sigma=0.004),
    )
    np.testing.assert_allclose(out["covariance"][0], res.covariance, atol=1e-18)


def test_huge_noise_and_misshapen_point_covariance_are_kinechain_errors():
    robot = load("ur5_camera")
    p = [0.1, 0.2, 1.0]
    # 1e200 squared overflows float64 (OverflowError from Python's float power before)
    with pytest.raises(ShapeError, match=r"joint_sigma = 1e\+200 must be finite, >= 0"):
        kinechain.resolve(
            robot.at(), p, sensor="wrist_camera", noise=kinechain.Noise(joint_sigma=1e200)
        )
    with pytest.raises(ShapeError, match=r"joint_sigma\['elbow_joint'\] = 1e\+200"):
        kinechain.resolve(
            robot.at(),
            p,
            sensor="wrist_camera",
            noise=kinechain.Noise(joint_sigma={"elbow_joint": 1e200}),
        )
    with pytest.raises(ShapeError, match="joint_sigma must be a real number"):
        kinechain.resolve(
            robot.at(), p, sensor="wrist_camera", noise=kinechain.Noise(joint_sigma=True)
        )
    # a (2, 2) covariance was reshaped to (3, 3) and failed with numpy's ValueError
    with pytest.raises(
        ShapeError, match=r"point_covariance must have shape \(3, 3\) or \(1, 3, 3\)"
    ):
        kinechain.resolve(
            robot.at(), p, sensor="wrist_camera", noise=kinechain.Noise(point_covariance=np.eye(2))
        )
    with pytest.raises(
        ShapeError, match=r"point_covariance must have shape \(3, 3\) or \(2, 3, 3\)"
    ):
        kinechain.resolve(
            robot.at(),
            [p, p],
            sensor="wrist_camera",
            noise=kinechain.Noise(point_covariance=np.zeros((3, 3, 3))),
        )
    with pytest.raises(ShapeError, match="point_covariance must be real numbers"):
        kinechain.resolve(
            robot.at(),
            p,
            sensor="wrist_camera",
            noise=kinechain.Noise(point_covariance=np.eye(3) * (1 + 1j)),
        )
    with pytest.raises(ShapeError, match=r"pixel_sigma = 1e\+200"):
        kinechain.resolve(
            robot.at(),
            kinechain.Pixels([320, 240], 1.0),
            sensor="wrist_camera",
            noise=kinechain.Noise(pixel_sigma=1e200),
        )
    with pytest.raises(ShapeError, match=r"depth_sigma = -0.1 must be finite, >= 0"):
        kinechain.resolve(
            robot.at(),
            kinechain.Pixels([320, 240], 1.0),
            sensor="wrist_camera",
            noise=kinechain.Noise(depth_sigma=-0.1),
        )


def test_a_covariance_that_overflows_is_refused_not_returned_as_inf():
    # each entry finite, the propagated 3x3 not: 1e300 m^2 of extrinsic noise at a lever arm
    robot = load("ur5_camera")
    with pytest.raises(ShapeError, match="overflows float64"):
        kinechain.resolve(
            robot.at(),
            [1e5, 0.0, 1.0],
            sensor="wrist_camera",
            noise=kinechain.Noise(extrinsic_covariance=np.eye(6) * 1e300),
        )
