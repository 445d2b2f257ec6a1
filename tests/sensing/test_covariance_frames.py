"""Covariance and epsilon where the suite was blind (issue 21) and through real lenses
(issue 15): outer frames, floating bases, per-point stamps, base poses of resolve_batch, the
undistortion Jacobian, and epsilon against a closed form with the bad row in every position.
Expected values: Monte Carlo through the oracle's own FK, hand formulas, closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

import kinechain
from kinechain import load
from kinechain.sensing.roundtrip import BLOCK_ROWS, apply_many, apply_one, gate
from kinechain.sensing.timebuffer import StateBuffer
from kinechain.transform import Transform
from kinechain.verify import oracle

PANDA_JOINTS = {
    "panda_joint1": 0.3,
    "panda_joint2": -0.4,
    "panda_joint3": 0.2,
    "panda_joint4": -2.1,
    "panda_joint5": 0.1,
    "panda_joint6": 1.9,
    "panda_joint7": 0.6,
    "panda_finger_joint1": 0.02,
}


def rel(C_mc: np.ndarray, C: np.ndarray) -> float:
    return float(np.linalg.norm(C_mc - C) / np.linalg.norm(C))


def oracle_samples(robot, joints, sensor, p, sigma, n, rng, root_pose=None, outer=None):
    """Points ``p`` (sensor frame) through the oracle's chain with N(0, sigma^2) on every joint."""
    tree = oracle.parse(robot.source.entry.urdf)
    s = robot.sensors[sensor]
    T_ps = np.array(s.T_parent_sensor.matrix)
    names = robot.joint_names
    base = np.array([joints[k] for k in names])
    out = np.empty((n, 3))
    for i, dq in enumerate(rng.normal(0.0, sigma, (n, len(names)))):
        links = tree.forward_kinematics(dict(zip(names, base + dq)), root_pose=root_pose)
        T = links[s.parent] @ T_ps
        if outer is not None:
            T = outer @ T
        out[i] = T[:3, :3] @ p + T[:3, 3]
    return out


def test_joint_noise_in_an_outer_frame_is_rotated_into_it(panda):
    # odom is rotated 70 deg about z and 30 deg about x from the base: a covariance left in
    # base axes (or rotated the wrong way) is off by far more than 5 %
    T_odom_base = Transform.from_xyz_rpy(
        (1.0, -2.0, 0.3), (0.5, 0.0, 1.2), to_frame="odom", from_frame="panda_link0"
    )
    p = np.array([0.05, -0.02, 0.6])
    res = kinechain.resolve(panda.at(PANDA_JOINTS, base_pose=T_odom_base), p, sensor="hand_camera", target="odom", noise=kinechain.Noise(joint_sigma=0.003))  # fmt: skip
    pts = oracle_samples(
        panda, PANDA_JOINTS, "hand_camera", p, 0.003, 4000, np.random.default_rng(11),
        outer=np.array(T_odom_base.matrix),
    )  # fmt: skip
    assert rel(np.cov(pts.T), res.covariance) < 0.05
    base = kinechain.resolve(
        panda.at(PANDA_JOINTS), p, sensor="hand_camera", noise=kinechain.Noise(joint_sigma=0.003)
    )
    assert rel(base.covariance, res.covariance) > 0.3  # the unrotated one would fail


def test_floating_base_pose_and_a_target_beyond_the_base():
    robot = load("panda", floating_base=True)
    T_w_root = Transform.from_xyz_rpy(
        (0.4, 0.2, 0.8), (0.3, -0.6, 2.0), to_frame="world", from_frame="panda_link0"
    )
    p = np.array([0.05, -0.02, 0.6])
    # without a buffer: the point itself, against the oracle with that root pose
    res = kinechain.resolve(robot.at(PANDA_JOINTS, base_pose=T_w_root), p, sensor="hand_camera")
    links = oracle.parse(robot.source.entry.urdf).forward_kinematics(
        PANDA_JOINTS, root_pose=np.array(T_w_root.matrix)
    )
    T = links["panda_hand"] @ np.array(robot.sensors["hand_camera"].T_parent_sensor.matrix)
    np.testing.assert_allclose(res.points, T[:3, :3] @ p + T[:3, 3], rtol=0, atol=1e-12)
    assert res.frame == "world"
    # covariance in world (the base frame) and in panda_link3 (a frame beyond the base)
    for target in ("world", "panda_link3"):
        r = kinechain.resolve(robot.at(PANDA_JOINTS, base_pose=T_w_root), p, sensor="hand_camera", target=target, noise=kinechain.Noise(joint_sigma=0.003))  # fmt: skip
        rng = np.random.default_rng(5)
        tree = oracle.parse(robot.source.entry.urdf)
        names = robot.joint_names
        base = np.array([PANDA_JOINTS[k] for k in names])
        T_ps = np.array(robot.sensors["hand_camera"].T_parent_sensor.matrix)
        out = np.empty((4000, 3))
        for i, dq in enumerate(rng.normal(0.0, 0.003, (4000, len(names)))):
            L = tree.forward_kinematics(
                dict(zip(names, base + dq)), root_pose=np.array(T_w_root.matrix)
            )
            T_wt = np.eye(4) if target == "world" else L[target]
            T = np.linalg.inv(T_wt) @ L["panda_hand"] @ T_ps
            out[i] = T[:3, :3] @ p + T[:3, 3]
        assert rel(np.cov(out.T), r.covariance) < 0.05, target


def test_stamped_covariance_uses_every_stamp(arm):
    # wrist_joint turns about the base z axis; at angle th the point lands at
    # Rz(th) (0.8, 0.1) in x, y and a joint noise sigma moves it along Rz(th) (-0.1, 0.8):
    # Sigma(th) = sigma^2 w w^T with w = Rz(th) (-0.1, 0.8, 0)   (test_covariance.py, th = 0)
    buf = StateBuffer(arm)
    buf.add(0.0, {"wrist_joint": 0.0})
    buf.add(1.0, {"wrist_joint": 2.0})
    stamps = np.array([0.25, 0.75, 0.25, 1.0])
    p = np.tile([0.3, 0.1, 0.2], (4, 1))
    sigma = 0.01
    res = kinechain.resolve(
        buf.at(stamps), p, sensor="wrist_camera", noise=kinechain.Noise(joint_sigma=sigma)
    )
    for k, t in enumerate(stamps):
        th = 2.0 * t
        w = np.array(
            [
                -0.1 * math.cos(th) - 0.8 * math.sin(th),
                -0.1 * math.sin(th) + 0.8 * math.cos(th),
                0.0,
            ]
        )
        np.testing.assert_allclose(res.covariance[k], sigma**2 * np.outer(w, w), rtol=0, atol=1e-15)


def test_resolve_batch_uses_its_base_poses():
    robot = load("panda", floating_base=True)
    rng = np.random.default_rng(2)
    names = robot.joint_names
    n = 5
    lo, hi = robot.layout.sampling_bounds()
    Q = rng.uniform(lo, hi, (n, robot.dof))
    poses = np.stack(
        [
            np.array(
                Transform.from_xyz_rpy(
                    rng.uniform(-1, 1, 3),
                    rng.uniform(-3, 3, 3),
                    to_frame="world",
                    from_frame="panda_link0",
                ).matrix
            )
            for _ in range(n)
        ]
    )
    p = rng.uniform(-0.3, 0.3, (n, 3)) + [0, 0, 0.5]
    res = kinechain.resolve(kinechain.states(robot, Q, base_poses=poses), p, sensor="hand_camera")
    tree = oracle.parse(robot.source.entry.urdf)
    T_ps = np.array(robot.sensors["hand_camera"].T_parent_sensor.matrix)
    for i in range(n):
        T = tree.forward_kinematics(dict(zip(names, Q[i])), root_pose=poses[i])["panda_hand"] @ T_ps
        np.testing.assert_allclose(res.points[i], T[:3, :3] @ p[i] + T[:3, 3], rtol=0, atol=1e-12)


def test_pixel_noise_goes_through_the_undistortion_jacobian(panda):
    # the declared hand camera has the wide lens; near the corner the pinhole
    # Jacobian is off by far more than 5 %, the undistortion's agrees with Monte Carlo
    cam = panda.sensors["hand_camera"].intrinsics
    uv, depth, sp, sd = np.array([600.0, 40.0]), 1.3, 0.8, 0.01
    res = kinechain.resolve(
        panda.at(PANDA_JOINTS),
        kinechain.Pixels(uv, depth),
        sensor="hand_camera",
        noise=kinechain.Noise(pixel_sigma=sp, depth_sigma=sd),
    )
    rng = np.random.default_rng(9)
    n = 20000
    UV = uv + rng.normal(0.0, sp, (n, 2))
    Z = depth + rng.normal(0.0, sd, n)
    P = cam.back_project(UV, Z)  # the exact (nonlinear) map, checked against OpenCV elsewhere
    T = oracle.forward_kinematics(panda.source.entry.urdf, PANDA_JOINTS)["panda_hand"] @ np.array(
        panda.sensors["hand_camera"].T_parent_sensor.matrix
    )
    C_mc = np.cov((P @ T[:3, :3].T).T)
    assert rel(C_mc, res.covariance) < 0.05
    # the pinhole first-order covariance (the old formula) would not pass
    from kinechain.sensing.covariance import pixel_covariance

    S_pin = pixel_covariance(
        uv[None], [depth], cam.fx, cam.fy, cam.cx, cam.cy, pixel_sigma=sp, depth_sigma=sd
    )[0]
    assert rel(C_mc, T[:3, :3] @ S_pin @ T[:3, :3].T) > 0.1


# ---------------------------------------------------------------- epsilon, closed form
def scaled(R: np.ndarray, t: np.ndarray, s: float) -> np.ndarray:
    """A non-rigid 'transform' s R, t: its inverse formula (R^T s, -s R^T t) maps T p back to
    s^2 p, so the round trip is exactly (s^2 - 1) p."""
    M = np.eye(4)
    M[:3, :3] = s * R
    M[:3, 3] = t
    return M


R0 = np.array(
    Transform.from_xyz_rpy((0, 0, 0), (0.3, -0.2, 1.1), to_frame="a", from_frame="b").rotation
)
T0 = np.array([0.4, -1.2, 2.0])


@pytest.mark.parametrize(
    "pos", [0, 1, BLOCK_ROWS - 1, BLOCK_ROWS, BLOCK_ROWS + 1, 2 * BLOCK_ROWS + 9]
)
def test_epsilon_is_the_worst_row_wherever_it_sits(pos):
    s = 1.0 + 1e-6
    n = 2 * BLOCK_ROWS + 10
    p = np.random.default_rng(pos).uniform(-1.0, 1.0, (n, 3))
    p[pos] = (30.0, -40.0, 120.0)  # |p| = 130: the worst row
    expected = (s * s - 1.0) * 130.0
    M = scaled(R0, T0, s)
    rt = apply_one(M, p, 1.0)
    assert rt.row == pos and rt.eps2 == pytest.approx(expected**2, rel=1e-8)
    # per-row transforms: the bad row's own transform is the scaled one, the others rigid
    Ms = np.stack([scaled(R0, T0, 1.0), M])
    index = np.zeros(n, int)
    index[pos] = 1
    p2 = p.copy()
    p2[pos] = (0.3, -0.4, 1.2)  # |p| = 1.3
    rt2 = apply_many(Ms, index, p2, 1.0)
    assert rt2.row == pos and math.sqrt(rt2.eps2) == pytest.approx((s * s - 1.0) * 1.3, rel=1e-8)
    # the gate reports it and refuses it
    pts, eps, row, trusted = gate(p, False, rt, ("a", "b"), True)
    assert (row, trusted) == (pos, False) and eps == pytest.approx(expected, rel=1e-8)
    from kinechain.errors import UntrustedTransformError

    with pytest.raises(UntrustedTransformError, match=rf"worst row {pos}\b"):
        gate(p, False, rt, ("a", "b"), False)
    # in millimetres the same points give the same metres' epsilon / 1000
    rt_mm = apply_one(M, p, 1e-3)
    assert math.sqrt(rt_mm.eps2) == pytest.approx(expected * 1e-3, rel=1e-8)
