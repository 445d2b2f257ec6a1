"""Tests of batched geometric Jacobians (kinechain.batch.jacobian.jacobian_batch), issue 16.

Expected values come from outside the library: the oracle's geometric Jacobian (its own
joint axes and origins, no Pinocchio), and Pinocchio's ``computeFrameJacobian``
(LOCAL_WORLD_ALIGNED and LOCAL) mapped to joint-value columns by the layout's velocity map
(mimic joints folded with their multipliers), on every loadable registry robot.
"""

from __future__ import annotations

import zlib

import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation

from kinechain.batch.backend import numba_available
from kinechain.batch.jacobian import jacobian_batch
from kinechain.errors import (
    ConfigurationError,
    FrameNotFoundError,
    JointLimitError,
    KinechainError,
    ShapeError,
)
from kinechain.loading import load
from kinechain.robot.registry import registry
from kinechain.verify.oracle import parse

#: Largest entry error against Pinocchio and the oracle [m/s or rad/s per unit rate].
ATOL = 1e-12
#: Configurations per robot (the oracle is pure Python: keep it small).
N = 3
BACKENDS = ["numpy"] + (["numba"] if numba_available() else [])

_ROBOTS: dict[str, object] = {}


def robot_or_skip(name: str):
    if name not in _ROBOTS:
        try:
            _ROBOTS[name] = load(name)
        except KinechainError as exc:  # the registry has a few URDFs kinechain rejects
            _ROBOTS[name] = exc
    robot = _ROBOTS[name]
    if isinstance(robot, Exception):
        pytest.skip(f"{name} does not load: {type(robot).__name__}")
    return robot


def random_base(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 7) base poses: xyz in [-1, 1] m and a uniformly random unit quaternion xyzw."""
    base = np.zeros((n, 7))
    base[:, :3] = rng.uniform(-1, 1, (n, 3))
    quat = rng.normal(size=(n, 4))
    base[:, 3:] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    return base


def base_matrix(xyzquat: np.ndarray) -> np.ndarray:
    """One (7,) ``(x, y, z, qx, qy, qz, qw)`` as a 4x4 pose [m], by scipy (an outside peer)."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_quat(xyzquat[3:]).as_matrix()
    T[:3, 3] = xyzquat[:3]
    return T


def sample(robot, n: int, seed: int):
    rng = np.random.default_rng(seed)
    Q = robot.random_configuration(n, seed=rng)
    base = random_base(rng, n) if robot.layout.floating_base else None
    return Q, base


def pinocchio_jacobian(robot, q_values, base7, frame: str, ref) -> np.ndarray:
    """Pinocchio's frame Jacobian in joint-value columns (6, dof)."""
    layout = robot.layout
    T = None if base7 is None else base_matrix(base7)
    q = robot.q(q_values, base_pose=T, check_limits=False)
    fid = layout.pin_frame_ids[layout.index(frame)]
    J = pin.computeFrameJacobian(layout.model, layout.model.createData(), q, fid, ref)
    return J @ layout.velocity_map


@pytest.mark.parametrize("name", sorted(registry()))
def test_every_robot_matches_the_oracle(name: str) -> None:
    """Base frame, body frame and another link's frame, at a middle and the last link."""
    robot = robot_or_skip(name)
    Q, base = sample(robot, N, zlib.crc32(name.encode()))
    tree = parse(robot.source.urdf.text)
    links = robot.link_names
    frame, other = links[-1], links[len(links) // 2]
    for expressed_in in (None, frame, other):
        results = {
            b: jacobian_batch(
                robot, Q, frame, expressed_in=expressed_in, base_poses=base, backend=b
            )
            for b in BACKENDS
        }
        for i in range(N):
            T = None if base is None else base_matrix(base[i])
            want = tree.jacobian(
                frame, dict(zip(robot.joint_names, Q[i])), expressed_in=expressed_in, base_pose=T
            )
            assert want.shape == (6, robot.dof)
            for b, J in results.items():
                assert J.shape == (N, 6, robot.dof)
                err = np.abs(J[i] - want).max(initial=0.0)
                assert err <= ATOL, (b, expressed_in, i, err)


@pytest.mark.parametrize("name", ["panda", "ur5", "talos", "parallel_gripper", "anymal"])
@pytest.mark.parametrize("backend", BACKENDS)
def test_matches_pinocchio_compute_frame_jacobian(name: str, backend: str) -> None:
    robot = robot_or_skip(name)
    Q, base = sample(robot, 4, 1)
    for frame in (robot.link_names[-1], robot.link_names[1]):
        for ref, expressed_in in ((pin.LOCAL_WORLD_ALIGNED, None), (pin.LOCAL, frame)):
            J = jacobian_batch(
                robot, Q, frame, expressed_in=expressed_in, base_poses=base, backend=backend
            )
            for i in range(4):
                b = None if base is None else base[i]
                want = pinocchio_jacobian(robot, Q[i], b, frame, ref)
                assert np.abs(J[i] - want).max() <= ATOL, (frame, ref, i)


def test_mimic_columns_fold_multipliers() -> None:
    """parallel_gripper: the thumb moves with knuckle_joint through thumb_joint's mimic
    multiplier 2, so knuckle's column is its own plus 2x thumb_joint's; dropping the
    multiplier (the oracle with multiplier 1) would differ by far more than ATOL."""
    robot = robot_or_skip("parallel_gripper")
    Q, _ = sample(robot, 2, 7)
    J = jacobian_batch(robot, Q, "thumb")
    text = robot.source.urdf.text
    dropped = parse(text.replace('joint="knuckle_joint" multiplier="2"', 'joint="knuckle_joint"'))
    tree = parse(text)
    k = robot.joint_names.index("knuckle_joint")
    for i in range(2):
        joints = dict(zip(robot.joint_names, Q[i]))
        np.testing.assert_allclose(J[i], tree.jacobian("thumb", joints), rtol=0, atol=ATOL)
        wrong = dropped.jacobian("thumb", joints)
        assert np.abs(J[i, :, k] - wrong[:, k]).max() > 1e-3


@pytest.mark.parametrize("backend", BACKENDS)
def test_sensor_frame_and_any_expression_frame(backend: str) -> None:
    """A sensor frame (not a link) and an expression frame other than frame and base."""
    robot = robot_or_skip("ur5_camera")
    Q, _ = sample(robot, 3, 3)
    J = jacobian_batch(robot, Q, "wrist_camera", backend=backend)
    L = jacobian_batch(robot, Q, "wrist_camera", expressed_in="wrist_camera", backend=backend)
    E = jacobian_batch(robot, Q, "wrist_camera", expressed_in="tool0", backend=backend)
    for i in range(3):
        want = pinocchio_jacobian(robot, Q[i], None, "wrist_camera", pin.LOCAL_WORLD_ALIGNED)
        assert np.abs(J[i] - want).max() <= ATOL
        want = pinocchio_jacobian(robot, Q[i], None, "wrist_camera", pin.LOCAL)
        assert np.abs(L[i] - want).max() <= ATOL
        R = robot.fk(Q[i])["tool0"].matrix[:3, :3]  # R_base_tool0
        rot = np.kron(np.eye(2), R.T)
        assert np.abs(E[i] - rot @ want_base(robot, Q[i])).max() <= ATOL
    # the base frame named explicitly is the default
    base = jacobian_batch(robot, Q, "wrist_camera", expressed_in=robot.base_frame)
    np.testing.assert_array_equal(base, jacobian_batch(robot, Q, "wrist_camera"))


def want_base(robot, q) -> np.ndarray:
    return pinocchio_jacobian(robot, q, None, "wrist_camera", pin.LOCAL_WORLD_ALIGNED)


@pytest.mark.skipif(not numba_available(), reason="numba is not installed")
def test_backends_agree_over_many_chunks() -> None:
    robot = robot_or_skip("talos")
    Q, base = sample(robot, 3000, 4)  # parallel kernel, several chunks, a partial one
    for e in (None, "arm_left_7_link"):
        a = jacobian_batch(robot, Q, "arm_left_7_link", expressed_in=e, base_poses=base)
        b = jacobian_batch(
            robot, Q, "arm_left_7_link", expressed_in=e, base_poses=base, backend="numpy"
        )
        assert np.abs(a - b).max() <= ATOL


def test_out_facade_and_columns_outside_the_chain() -> None:
    robot = robot_or_skip("panda")
    Q, _ = sample(robot, 5, 5)
    out = np.full((5, 6, robot.dof), np.nan)
    assert jacobian_batch(robot, Q, "panda_link3", out=out) is out
    np.testing.assert_array_equal(out, robot.jacobian_batch(Q, "panda_link3"))
    # joints 4.. do not move link 3: zero columns, and link 0 (the base) has none at all
    assert (out[:, :, 3:] == 0.0).all() and np.abs(out[:, :, :3]).max() > 0.1
    assert (jacobian_batch(robot, Q, "panda_link0") == 0.0).all()
    assert jacobian_batch(robot, np.zeros((0, robot.dof)), "panda_hand").shape == (0, 6, 8)


def test_errors() -> None:
    robot = robot_or_skip("panda")
    Q, _ = sample(robot, 2, 6)
    with pytest.raises(FrameNotFoundError, match="did you mean"):
        jacobian_batch(robot, Q, "panda_hnd")
    with pytest.raises(FrameNotFoundError, match="did you mean"):
        jacobian_batch(robot, Q, "panda_hand", expressed_in="panda_lnk3")
    with pytest.raises(FrameNotFoundError, match="one frame name"):
        jacobian_batch(robot, Q, ["panda_hand"])
    with pytest.raises(ShapeError, match=r"shape \(2, 6, 8\)"):
        jacobian_batch(robot, Q, "panda_hand", out=np.empty((2, 8, 6)))
    with pytest.raises(ShapeError, match="float64"):
        jacobian_batch(robot, Q, "panda_hand", out=np.empty((2, 6, 8), np.float32))
    bad = Q.copy()
    bad[1, 1] = 10.0
    with pytest.raises(JointLimitError, match=r'row 1: joint "panda_joint2"'):
        jacobian_batch(robot, bad, "panda_hand")
    assert np.isfinite(jacobian_batch(robot, bad, "panda_hand", check_limits=False)).all()
    with pytest.raises(ConfigurationError, match="fixed base"):
        jacobian_batch(robot, Q, "panda_hand", base_poses=np.zeros((2, 7)))
    with pytest.raises(ConfigurationError, match="backend"):
        jacobian_batch(robot, Q, "panda_hand", backend="torch")
