"""Pose rows (x, y, z, qx, qy, qz, qw) of many poses: the compiled quaternion against the
scalar one (bit for bit), SciPy (an outside peer), and the group identity q -> R(q) = R."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import kinechain as kc
from kinechain.batch.pose_rows import POSE_ROW_FIELDS, pose_rows
from kinechain.dataset.poses import POSE_FIELDS
from kinechain.errors import ShapeError
from kinechain.rotation import (
    quaternion_from_entries,
    quaternion_xyzw,
    reproject_rotation,
    rotation_from_quaternion,
)


def _poses(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    M = np.zeros((len(R), 1, 4, 4))
    M[:, 0, :3, :3], M[:, 0, :3, 3], M[:, 0, 3, 3] = R, t, 1.0
    return M


def _branch_cases() -> np.ndarray:
    """Rotations that take each of Markley's four branches (trace largest, then m00, m11,
    m22 largest), including the exact half turns about x, y and z."""
    rots = [np.eye(3), Rotation.from_rotvec([0.1, -0.2, 0.3]).as_matrix()]
    for axis in np.eye(3):
        for angle in (math.pi, math.pi - 1e-9, 2.5, -2.9):
            rots.append(Rotation.from_rotvec(angle * axis).as_matrix())
    rots.append(
        Rotation.from_rotvec(math.pi * np.array([1.0, 1.0, 0.0]) / math.sqrt(2)).as_matrix()
    )
    return np.array(rots)


def test_compiled_rows_equal_the_scalar_quaternion_bit_for_bit():
    R = np.concatenate([_branch_cases(), Rotation.random(200, random_state=3).as_matrix()])
    t = np.random.default_rng(0).normal(size=(len(R), 3))
    rows = pose_rows(_poses(R, t))
    assert rows.shape == (1, 7, len(R)) and rows.dtype == np.float64
    np.testing.assert_array_equal(rows[0, :3].T, t)
    for n in range(len(R)):
        assert np.array_equal(rows[0, 3:, n], quaternion_xyzw(R[n]))
        T = kc.Transform(R[n], t[n], to_frame="base", from_frame="tool")
        assert np.array_equal(rows[0, 3:, n], T.quaternion_xyzw())


def test_branches_give_the_hand_computed_half_turns():
    # a half turn about x, y, z is the quaternion (1,0,0,0), (0,1,0,0), (0,0,1,0)
    for axis in np.eye(3):
        R = np.diag(2.0 * axis * axis - 1.0)  # diag(1, -1, -1) for x, ...
        q = quaternion_xyzw(R)
        np.testing.assert_array_equal(q, np.r_[axis, 0.0])
    # Rz(pi/2): (0, 0, sin(pi/4), cos(pi/4))
    h = math.sqrt(0.5)
    np.testing.assert_allclose(
        quaternion_from_entries((0.0, -1.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
        (0.0, 0.0, h, h), rtol=0, atol=2e-16,
    )  # fmt: skip


@settings(max_examples=300, deadline=None)
@given(
    st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda v: np.linalg.norm(v) > 1e-3)
)
def test_quaternion_matches_scipy_and_rotates_as_the_matrix(v):
    R = Rotation.from_quat(v).as_matrix()
    q = quaternion_xyzw(R)
    ref = Rotation.from_matrix(R).as_quat()
    ref = -ref if ref[3] < 0 else ref
    assert q[3] >= 0 and abs(np.linalg.norm(q) - 1) < 4e-16
    if q[3] > 1e-8:  # away from w = 0, where q and -q both have w >= 0
        np.testing.assert_allclose(q, ref, rtol=0, atol=2e-15)
    np.testing.assert_allclose(rotation_from_quaternion(q), R, rtol=0, atol=2e-15)


def test_float32_poses_and_several_frames():
    R = Rotation.random(50, random_state=5).as_matrix()
    M = np.concatenate([_poses(R, np.ones((50, 3))), _poses(R[::-1], np.zeros((50, 3)))], 1)
    rows, rows32 = pose_rows(M), pose_rows(M.astype(np.float32))
    assert rows32.shape == rows.shape == (2, 7, 50)
    for n in range(50):
        assert np.array_equal(rows[1, 3:, n], quaternion_xyzw(M[n, 1, :3, :3]))
    np.testing.assert_allclose(rows32, rows, rtol=0, atol=1e-6)  # float32 entries, float64 math


def test_a_drifted_rotation_is_reprojected_first():
    R = Rotation.from_rotvec([0.3, 0.2, -0.1]).as_matrix() + 1e-8 * np.arange(9.0).reshape(3, 3)
    np.testing.assert_array_equal(quaternion_xyzw(R), quaternion_xyzw(reproject_rotation(R)))


def test_shapes_and_field_order():
    assert POSE_ROW_FIELDS == POSE_FIELDS == ("x", "y", "z", "qx", "qy", "qz", "qw")
    assert pose_rows(np.zeros((0, 2, 4, 4))).shape == (2, 7, 0)
    with pytest.raises(ShapeError, match=r"pose_rows takes float poses of shape \(N, F, 4, 4\)"):
        pose_rows(np.zeros((3, 4, 4)))
    with pytest.raises(ShapeError, match="got int64"):
        pose_rows(np.zeros((3, 1, 4, 4), np.int64))
