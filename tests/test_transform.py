"""Transform: group axioms (hypothesis), the source document's worked example and
exercise by hand, and every refusal (frames, units, rigidity)."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from kinechain import (
    FrameMismatchError,
    KinechainError,
    NotRigidError,
    ShapeError,
    Transform,
    UnitMismatchError,
    compose,
)

ATOL = 1e-9

finite = st.floats(-10.0, 10.0, allow_nan=False, allow_infinity=False)
vec3 = st.tuples(finite, finite, finite)
quat = st.tuples(*(st.floats(-1, 1) for _ in range(4))).filter(
    lambda q: sum(x * x for x in q) > 1e-2
)
frame = st.sampled_from(["a", "b", "c", "d"])


def transforms(to_frame: str, from_frame: str):
    return st.builds(
        lambda t, q: Transform.from_xyz_quat(t, q, to_frame=to_frame, from_frame=from_frame),
        vec3,
        quat,
    )


points = st.lists(vec3, min_size=1, max_size=20).map(np.array)


# ------------------------------------------------------------ group axioms
@settings(max_examples=200, deadline=None)
@given(transforms("a", "b"), transforms("b", "c"))
def test_closure_is_rigid_and_labelled(T_ab, T_bc):
    T_ac = T_ab @ T_bc
    assert (T_ac.to_frame, T_ac.from_frame) == ("a", "c")
    # ||R^T R - I||_F of the product, recomputed from the public matrices: rounding, not zero
    R = (T_ab.matrix @ T_bc.matrix)[:3, :3]
    assert T_ac.orthogonality_error() == np.linalg.norm(R.T @ R - np.eye(3))
    assert T_ac.orthogonality_error() < 1e-12
    assert np.linalg.det(T_ac.rotation) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(T_ac.matrix[3], [0, 0, 0, 1])


@settings(max_examples=200, deadline=None)
@given(transforms("a", "b"))
def test_identity(T_ab):
    assert (Transform.identity("a") @ T_ab).allclose(T_ab, 1e-12)
    assert (T_ab @ Transform.identity("b")).allclose(T_ab, 1e-12)


@settings(max_examples=200, deadline=None)
@given(transforms("a", "b"))
def test_inverse(T_ab):
    T_ba = T_ab.inverse()
    assert (T_ba.to_frame, T_ba.from_frame) == ("b", "a")
    assert (T_ab @ T_ba).allclose(Transform.identity("a"), 1e-9)
    assert (T_ba @ T_ab).allclose(Transform.identity("b"), 1e-9)
    np.testing.assert_allclose(T_ba.matrix, np.linalg.inv(T_ab.matrix), atol=1e-9)
    # the definition ||T inv(T) - I_4||_F with numpy's general inverse, recomputed here
    M = T_ab.matrix
    assert T_ab.identity_error() == np.linalg.norm(M @ np.linalg.inv(M) - np.eye(4))
    assert T_ab.identity_error() < 1e-12


@settings(max_examples=200, deadline=None)
@given(transforms("a", "b"), transforms("b", "c"), transforms("c", "d"))
def test_associativity(T_ab, T_bc, T_cd):
    assert ((T_ab @ T_bc) @ T_cd).allclose(T_ab @ (T_bc @ T_cd), 1e-9)
    assert compose(T_ab, T_bc, T_cd).allclose(T_ab @ T_bc @ T_cd, 0.0)


@settings(max_examples=200, deadline=None)
@given(transforms("a", "b"), transforms("b", "c"), points)
def test_apply_compose_consistency(T_ab, T_bc, p_c):
    via_chain = (T_ab @ T_bc).apply(p_c)
    step_by_step = T_ab.apply(T_bc.apply(p_c))
    np.testing.assert_allclose(via_chain, step_by_step, atol=1e-9)
    # the definition p_A = R p_B + t, row by row, written out independently
    R, t = T_bc.rotation, T_bc.translation
    expected = np.array([R @ p + t for p in p_c])
    np.testing.assert_allclose(T_bc.apply(p_c), expected, atol=1e-12)
    # max_i ||T^-1 (T p_i) - p_i|| from apply and inverse (each checked above / in test_inverse)
    back = T_ab.inverse().apply(T_ab.apply(p_c))
    assert T_ab.round_trip_error(p_c) == np.linalg.norm(back - p_c, axis=1).max()
    assert T_ab.round_trip_error(p_c) < 1e-12


@settings(max_examples=100, deadline=None)
@given(frame, frame)
def test_inverse_swaps_labels(a, b):
    T = Transform.from_xyz_rpy((1, 2, 3), (0.1, 0.2, 0.3), to_frame=a, from_frame=b)
    assert (T.inverse().to_frame, T.inverse().from_frame) == (b, a)
    assert T.inverse().inverse().allclose(T, 1e-15)


# ----------------------------------------------- the source document by hand
def test_worked_example_exactly():
    T_base_wrist = Transform(np.eye(3), [0.0, 0.0, 1.0], to_frame="base", from_frame="wrist")
    T_wrist_camera = Transform(np.eye(3), [0.5, 0.0, 0.25], to_frame="wrist", from_frame="camera")
    T_base_camera = T_base_wrist @ T_wrist_camera
    p_camera = np.array([0.30, 0.10, 0.20])
    p_base = T_base_camera @ p_camera
    # x = 0.30 + 0.50 + 0.00, y = 0.10, z = 0.20 + 0.25 + 1.00
    np.testing.assert_allclose(p_base, [0.80, 0.10, 1.45], atol=1e-15)
    back = T_base_camera.inverse().apply(p_base, frame="base")
    assert np.max(np.abs(back - p_camera)) < 1e-12
    # by hand: R = I, so T p = p + t and T^-1 q = q - t, each an IEEE sum of two numbers
    # (t = (0.5, 0, 1.25)); x and z come back off by an ulp of 0.3 and 0.2 respectively
    dx, dz = (0.3 + 0.5) - 0.5 - 0.3, (0.2 + 1.25) - 1.25 - 0.2
    assert dx != 0.0 and dz != 0.0
    expected = math.sqrt(dx * dx + dz * dz)
    assert T_base_camera.round_trip_error(p_camera) == pytest.approx(expected, rel=1e-15)
    # t is dyadic, so the general inverse is exact and T inv(T) is exactly I_4
    assert T_base_camera.identity_error() == 0.0


def test_three_link_exercise_by_hand():
    T_world_shoulder = Transform(np.eye(3), [0, 0, 1], to_frame="world", from_frame="shoulder")
    T_shoulder_elbow = Transform.from_xyz_rpy(
        [0.4, 0, 0], [0, 0, math.radians(45)], to_frame="shoulder", from_frame="elbow"
    )
    T_elbow_gripper = Transform(np.eye(3), [0.3, 0, 0], to_frame="elbow", from_frame="gripper")
    T_world_gripper = T_world_shoulder @ T_shoulder_elbow @ T_elbow_gripper
    # the 0.3 m forward offset is rotated by 45 deg about z: (0.3 cos45, 0.3 sin45, 0)
    c = math.sqrt(0.5)
    expected = [0.4 + 0.3 * c, 0.3 * c, 1.0]
    np.testing.assert_allclose(T_world_gripper.translation, expected, atol=1e-15)
    # T T^-1 = I_4
    np.testing.assert_allclose(
        T_world_gripper.matrix @ T_world_gripper.inverse().matrix, np.eye(4), atol=1e-15
    )
    # the wrong order (rotation applied to the shoulder offset instead) lands elsewhere
    wrong = (T_elbow_gripper.matrix @ T_shoulder_elbow.matrix @ T_world_shoulder.matrix)[:3, 3]
    assert np.linalg.norm(wrong - expected) > 0.1


def test_examples_match_the_tour_functions():
    from kinechain.tour import three_link_exercise, worked_example

    np.testing.assert_allclose(worked_example()["p_base"], [0.8, 0.1, 1.45], atol=1e-15)
    c = math.sqrt(0.5)
    np.testing.assert_allclose(
        three_link_exercise()["gripper_position"], [0.4 + 0.3 * c, 0.3 * c, 1.0], atol=1e-15
    )


# --------------------------------------------------------------- refusals
def test_wrong_order_raises_frame_mismatch_naming_both():
    T_base_wrist = Transform(np.eye(3), [0, 0, 1], to_frame="base", from_frame="wrist")
    T_wrist_camera = Transform(np.eye(3), [0.5, 0, 0.25], to_frame="wrist", from_frame="camera")
    with pytest.raises(FrameMismatchError) as exc:
        T_wrist_camera @ T_base_wrist
    msg = str(exc.value)
    assert "T_wrist_camera @ T_base_wrist" in msg and '"camera" != "base"' in msg
    assert "Did you mean T_base_wrist @ T_wrist_camera?" in msg
    with pytest.raises(FrameMismatchError, match=r"\.inverse\(\)"):
        T_base_wrist @ T_wrist_camera.inverse().inverse().inverse()
    assert isinstance(exc.value, KinechainError)


def test_points_declared_in_another_frame_raise():
    T = Transform(np.eye(3), [0, 0, 1], to_frame="base", from_frame="wrist")
    with pytest.raises(FrameMismatchError, match='given in frame "camera"'):
        T.apply([0, 0, 0], frame="camera")


def test_units_never_mix():
    T_m = Transform(np.eye(3), [0, 0, 1], to_frame="base", from_frame="wrist")
    T_mm = Transform(np.eye(3), [500, 0, 250], to_frame="wrist", from_frame="camera", unit="mm")
    with pytest.raises(UnitMismatchError, match=r"\[m\].*\[mm\]"):
        T_m @ T_mm
    T_ok = T_m @ T_mm.to_unit("m")
    np.testing.assert_allclose(T_ok.translation, [0.5, 0, 1.25], atol=1e-15)
    assert T_mm.to_unit("cm").translation[0] == pytest.approx(50.0)
    with pytest.raises(UnitMismatchError):
        T_m.apply([1, 2, 3], unit="mm")
    with pytest.raises(UnitMismatchError, match="valid units"):
        Transform(np.eye(3), [0, 0, 0], to_frame="a", from_frame="b", unit="inch")


def test_non_orthogonal_block_raises_with_measured_error():
    R = np.eye(3)
    R[0, 1] = 1e-3
    with pytest.raises(NotRigidError) as exc:
        Transform(R, [0, 0, 0], to_frame="a", from_frame="b")
    assert exc.value.error == pytest.approx(np.linalg.norm(R.T @ R - np.eye(3)))
    with pytest.raises(NotRigidError, match=r"T_a_b is not a rotation: det R = -1 \(a reflection"):
        Transform(np.diag([1.0, 1.0, -1.0]), [0, 0, 0], to_frame="a", from_frame="b")
    with pytest.raises(NotRigidError, match="NaN"):
        Transform(np.eye(3), [np.nan, 0, 0], to_frame="a", from_frame="b")
    with pytest.raises(NotRigidError, match="bottom row"):
        Transform.from_matrix(np.diag([1, 1, 1, 2.0]), to_frame="a", from_frame="b")
    with pytest.raises(ShapeError):
        Transform(np.eye(2), [0, 0, 0], to_frame="a", from_frame="b")
    with pytest.raises(ShapeError):
        Transform(np.eye(3), [0, 0], to_frame="a", from_frame="b")


def test_points_must_be_finite_and_shaped():
    T = Transform.identity("a")
    with pytest.raises(ShapeError, match=r"row\(s\) \[1\]"):
        T.apply([[0, 0, 0], [np.nan, 0, 0]])
    with pytest.raises(ShapeError, match=r"\(3,\) or \(N, 3\)"):
        T.apply(np.zeros((2, 4)))
    with pytest.raises(ShapeError, match="real numbers"):
        T.apply(["a", "b", "c"])


def test_float32_drifted_block_is_repaired():
    rng = np.random.default_rng(0)
    R = Rotation.from_rotvec(rng.normal(size=3) * 0.7).as_matrix()
    T = np.eye(4, dtype=np.float32)
    T[:3, :3] = R
    T[:3, 3] = [0.3, -0.2, 0.5]
    for _ in range(200):  # the source document's lab loop, in float32
        T = T @ T @ np.linalg.inv(T)
    drifted = Transform.from_matrix(T.astype(float), to_frame="a", from_frame="b", allow_drift=True)
    assert drifted.orthogonality_error() > 1e-8  # float32 really drifted
    repaired = drifted.reprojected()
    assert repaired.orthogonality_error() < 1e-12
    R_rep = repaired.rotation
    assert repaired.orthogonality_error() == np.linalg.norm(R_rep.T @ R_rep - np.eye(3))
    assert np.linalg.det(repaired.rotation) == pytest.approx(1.0, abs=1e-12)
    assert (repaired.to_frame, repaired.from_frame) == ("a", "b")
    # and the repair is the nearest rotation, not an arbitrary one
    assert np.linalg.norm(repaired.rotation - drifted.rotation) < 1e-5


def test_immutable_and_read_only():
    T = Transform.from_xyz_rpy([1, 2, 3], [0.1, 0.2, 0.3], to_frame="a", from_frame="b")
    with pytest.raises(AttributeError):
        T.to_frame = "z"  # type: ignore[misc]
    with pytest.raises(ValueError):
        T.matrix[0, 3] = 5.0
    with pytest.raises(ValueError):
        T.translation[0] = 5.0
    src = np.eye(3)
    T2 = Transform(src, [0, 0, 0], to_frame="a", from_frame="b")
    src[0, 0] = 7.0
    assert T2.rotation[0, 0] == 1.0
    assert pickle.loads(pickle.dumps(T)) == T


def test_rpy_is_fixed_axis_z_y_x():
    roll, pitch, yaw = 0.3, -0.4, 1.1

    def Rx(a):
        return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])

    def Ry(a):
        return np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])

    def Rz(a):
        return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])

    T = Transform.from_xyz_rpy([0, 0, 0], [roll, pitch, yaw], to_frame="a", from_frame="b")
    np.testing.assert_allclose(T.rotation, Rz(yaw) @ Ry(pitch) @ Rx(roll), atol=1e-15)
    assert not np.allclose(T.rotation, Rx(roll) @ Ry(pitch) @ Rz(yaw))


def test_conversions_round_trip_through_pinocchio_and_scipy():
    T = Transform.from_xyz_quat([1, -2, 0.5], [0.1, 0.2, 0.3, 0.9], to_frame="a", from_frame="b")
    se3 = T.to_se3()
    assert isinstance(se3, pin.SE3)
    back = Transform.from_se3(se3, to_frame="a", from_frame="b")
    assert back.allclose(T, 1e-15)
    se3.translation = np.zeros(3)  # mutating Pinocchio's object does not touch ours
    assert back.translation[0] == 1.0
    rot = T.to_rotation()
    np.testing.assert_allclose(rot.as_matrix(), T.rotation, atol=1e-15)
    T3 = Transform.from_rotation(rot, [1, -2, 0.5], to_frame="a", from_frame="b")
    assert T3.allclose(T, 1e-15)
    q = T.quaternion_xyzw()
    np.testing.assert_allclose(
        q, np.array([0.1, 0.2, 0.3, 0.9]) / np.linalg.norm([0.1, 0.2, 0.3, 0.9])
    )
    mm = T.to_unit("mm").to_se3()  # Pinocchio is always in metres
    np.testing.assert_allclose(mm.translation, [1, -2, 0.5], atol=1e-12)


def test_apply_million_points_vectorised():
    rng = np.random.default_rng(1)
    p = rng.normal(size=(1_000_000, 3))
    T = Transform.from_xyz_rpy([0.1, 0.2, 0.3], [0.4, 0.5, 0.6], to_frame="a", from_frame="b")
    out = T.apply(p)
    assert out.shape == p.shape
    idx = rng.integers(0, len(p), 50)
    for i in idx:
        np.testing.assert_allclose(out[i], T.rotation @ p[i] + T.translation, atol=1e-12)


def test_long_compose_chains_do_not_drift():
    rng = np.random.default_rng(4)
    frames = [f"f{i}" for i in range(2001)]
    chain = [
        Transform.from_xyz_rpy(rng.normal(size=3), rng.uniform(-3, 3, 3), to_frame=a, from_frame=b)
        for a, b in zip(frames[:-1], frames[1:])
    ]
    T = compose(*chain)
    assert (T.to_frame, T.from_frame) == ("f0", "f2000")
    assert T.orthogonality_error() < 1e-12
    # a drifted link (accepted explicitly) is repaired by the chain's guard
    R = np.eye(3)
    R[0, 1] = 1e-8
    drifted = Transform(R, [0, 0, 0], to_frame="f2000", from_frame="g", allow_drift=True)
    assert drifted.orthogonality_error() > 1e-9
    assert compose(T, drifted).orthogonality_error() < 1e-12
    # and a plain @ keeps what it was given: the guard lives in compose
    assert (T @ drifted).orthogonality_error() > 1e-9


# ------------------------------------------------ conventions a newcomer reaches for (issue 20)
@given(
    st.floats(-math.pi + 1e-6, math.pi - 1e-6),
    st.floats(-math.pi / 2 + 1e-6, math.pi / 2 - 1e-6),
    st.floats(-math.pi + 1e-6, math.pi - 1e-6),
)
def test_rpy_inverts_from_xyz_rpy(roll, pitch, yaw):
    T = Transform.from_xyz_rpy([0, 0, 0], [roll, pitch, yaw], to_frame="a", from_frame="b")
    assert T.rpy() == pytest.approx((roll, pitch, yaw), abs=1e-9)
    # and agrees with scipy's extrinsic xyz Euler angles, an outside peer
    assert T.rpy() == pytest.approx(
        tuple(Rotation.from_matrix(T.rotation).as_euler("xyz")), abs=1e-9
    )


def test_rpy_at_gimbal_lock_rebuilds_the_same_rotation():
    T = Transform.from_xyz_rpy([0, 0, 0], [0.3, math.pi / 2, -0.2], to_frame="a", from_frame="b")
    roll, pitch, yaw = T.rpy()
    assert pitch == pytest.approx(math.pi / 2) and roll == 0.0
    again = Transform.from_xyz_rpy([0, 0, 0], [roll, pitch, yaw], to_frame="a", from_frame="b")
    assert np.allclose(again.rotation, T.rotation, atol=1e-12)


def test_quaternion_orders():
    # 90 degrees about z by hand: (x, y, z, w) = (0, 0, sin 45, cos 45)
    T = Transform.from_xyz_rpy([0, 0, 0], [0, 0, math.pi / 2], to_frame="a", from_frame="b")
    h = math.sqrt(0.5)
    assert T.quaternion_xyzw() == pytest.approx([0, 0, h, h])
    assert T.quaternion_wxyz() == pytest.approx([h, 0, 0, h])


def test_asarray_is_a_read_only_copy_of_the_matrix():
    T = Transform(np.eye(3), [1.0, 2.0, 3.0], to_frame="a", from_frame="b")
    A = np.asarray(T)
    assert A.shape == (4, 4) and A.dtype == np.float64
    assert A.tolist() == [[1, 0, 0, 1], [0, 1, 0, 2], [0, 0, 1, 3], [0, 0, 0, 1]]
    assert not A.flags.writeable and not np.shares_memory(A, T.matrix)
    assert np.asarray(T, dtype=np.float32).dtype == np.float32
    # numpy 2's copy=: np.array's copy is the caller's own; copy=False gives no copy and
    # nothing writable; a dtype that needs a copy with copy=False is refused (numpy's rule)
    own = np.array(T)
    assert own.flags.writeable and not np.shares_memory(own, T.matrix)
    view = np.asarray(T, copy=False)
    assert np.shares_memory(view, T.matrix) and not view.flags.writeable
    with pytest.raises(ShapeError, match=r"copy=False\): T_a_b holds float64, so this dtype"):
        np.asarray(T, dtype=np.float32, copy=False)


def test_an_unlabelled_matrix_cannot_compose_with_a_transform():
    T = Transform(np.eye(3), [1.0, 2.0, 3.0], to_frame="a", from_frame="b")
    with pytest.raises(ShapeError, match=r"ndarray @ T_a_b is not defined.*points \(N, 3\)"):
        np.eye(4) @ T


def test_points_as_columns_are_refused_with_the_transpose_hint():
    T = Transform(np.eye(3), [1.0, 2.0, 3.0], to_frame="a", from_frame="b")
    pts = np.zeros((5, 3))
    with pytest.raises(
        ShapeError, match=r"got \(3, 5\); points are rows: pass the transpose, shape \(5, 3\)"
    ):
        T @ pts.T


def test_is_trusted_is_the_source_documents_identity_check():
    """``is_trusted`` is ``||T inv(T) - I||_F <= tolerance`` (the source document's
    ``np.allclose(T @ np.linalg.inv(T), np.eye(4))``), computed here independently."""
    T = Transform.from_xyz_rpy([0.1, 0.2, 0.3], [0.1, 0.2, 0.3], to_frame="a", from_frame="b")
    assert T.identity_error() < 1e-15 and T.is_trusted()
    # an ill-conditioned drifted block: the general inverse no longer undoes it exactly
    R = np.diag([1e9, 1.0, 1e-9]) @ T.rotation
    D = Transform(R, [1.0, 2.0, 3.0], to_frame="a", from_frame="b", allow_drift=True)
    M = np.eye(4)
    M[:3, :3], M[:3, 3] = R, [1.0, 2.0, 3.0]
    expected = float(np.linalg.norm(M @ np.linalg.inv(M) - np.eye(4)))
    assert expected > 1e-9  # the case really is untrusted at the default tolerance
    assert D.identity_error() == expected
    assert not D.is_trusted()
    assert D.is_trusted(tolerance=expected) and not D.is_trusted(tolerance=expected / 2)


def _scaled(s: float) -> Transform:
    """A drifted block ``diag(s, 1, 1/s) R``: its general inverse loses about ``s^2 eps``."""
    R0 = Transform.from_xyz_rpy([0, 0, 0], [0.1, 0.2, 0.3], to_frame="a", from_frame="b").rotation
    R = np.diag([s, 1.0, 1.0 / s]) @ R0
    return Transform(R, [1.0, 2.0, 3.0], to_frame="a", from_frame="b", allow_drift=True)


def test_is_trusted_at_and_around_its_default_tolerance():
    """The default is IDENTITY_TOLERANCE = 1e-6 and the comparison is ``<=``: one block a few
    times below it, one a few times above, and the boundary itself, to the next float."""
    from kinechain.constants import IDENTITY_TOLERANCE

    assert IDENTITY_TOLERANCE == 1e-6
    below, above = _scaled(3e4), _scaled(5e5)
    e_below, e_above = below.identity_error(), above.identity_error()
    assert 1e-8 < e_below < IDENTITY_TOLERANCE / 3 and 3 * IDENTITY_TOLERANCE < e_above < 1e-4
    assert below.is_trusted() and not above.is_trusted()
    assert not below.is_trusted(tolerance=1e-8) and above.is_trusted(tolerance=1e-4)
    for e, T in ((e_below, below), (e_above, above)):
        assert T.is_trusted(tolerance=e)  # at the tolerance: trusted
        assert not T.is_trusted(tolerance=float(np.nextafter(e, 0.0)))
        assert T.is_trusted(tolerance=float(np.nextafter(e, 1.0)))
    # a pure translation by dyadic numbers inverts exactly: trusted even at tolerance 0
    exact = Transform(np.eye(3), [0.5, -2.0, 1.25], to_frame="a", from_frame="b")
    assert exact.identity_error() == 0.0 and exact.is_trusted(tolerance=0.0)


def test_round_trip_error_is_the_worst_point_not_the_first():
    """R = I, t = (1000.1, -2000.2, 0.5): T p = p + t and T^-1 q = q - t exactly as IEEE sums,
    so each point's error is computed here by hand in float arithmetic. The first point
    comes back exactly; the worst is the second."""
    t = (1000.1, -2000.2, 0.5)
    pts = [[0.0, 0.0, 0.0], [0.3, 0.1, 0.2], [0.0123, 0.0456, 0.789], [0.2, -0.7, 0.1]]
    T = Transform(np.eye(3), t, to_frame="a", from_frame="b")
    per_point = [math.sqrt(sum(((p + s) - s - p) ** 2 for p, s in zip(q, t))) for q in pts]
    assert per_point[0] == 0.0 and max(per_point) == per_point[1]
    assert len(set(per_point)) == 4  # first, last, mean and worst all differ
    assert T.round_trip_error(pts) == pytest.approx(max(per_point), rel=1e-15)
    assert T.round_trip_error(pts[2:]) == pytest.approx(per_point[2], rel=1e-15)
    assert 1e-14 < T.round_trip_error(pts) < 1e-12  # ulps of 2000, far below a millimetre


# ------------------------------------------------------------ hostile arguments
def test_translations_beyond_max_magnitude_are_refused_so_products_cannot_overflow():
    from kinechain.constants import MAX_MAGNITUDE

    with pytest.raises(ShapeError, match=r"T_a_a: translation 1e\+308 m is beyond MAX_MAGNITUDE"):
        Transform(np.eye(3), [1e308, 0, 0], to_frame="a", from_frame="a")
    with pytest.raises(ShapeError, match="beyond MAX_MAGNITUDE"):
        Transform.from_xyz_rpy([0, -2e100, 0], [0, 0, 0], to_frame="a", from_frame="b")
    A = Transform(np.eye(3), [MAX_MAGNITUDE, 0, 0], to_frame="a", from_frame="a")
    assert np.isfinite((A @ A).matrix).all() and (A @ A).translation[0] == 2 * MAX_MAGNITUDE


def test_comparisons_and_tolerances_take_numbers_only():
    T = Transform.identity("a")
    U = Transform(np.eye(3), [1.0, 0, 0], to_frame="a", from_frame="a")
    with pytest.raises(ShapeError, match="allclose compares two Transforms, got NoneType"):
        T.allclose(None)
    for atol, match in (("x", "atol must be real numbers"), (np.inf, "finite number >= 0"),
                        (-1, "finite number >= 0"), ([1e-9], "one number")):  # fmt: skip
        with pytest.raises(ShapeError, match=match):
            T.allclose(U, atol=atol)  # np.inf or -1 made any two transforms "close" before
    with pytest.raises(ShapeError, match="tolerance must be one number"):
        T.is_trusted(tolerance=[1])
    with pytest.raises(UnitMismatchError, match=r"Unknown length unit \['m'\]"):
        Transform.identity("a", unit=["m"])
    with pytest.raises(ShapeError, match=r"T_a_a @ float: a Transform composes with a Transform"):
        T @ 5.0
    assert T.round_trip_error(np.zeros((0, 3))) == 0.0  # no point, no error


def test_a_4x4_given_to_the_constructor_points_to_from_matrix():
    """``Transform(np.eye(4))`` was a bare TypeError about missing arguments."""
    builder = "Transform.from_matrix(M, to_frame=..., from_frame=...)"
    for call in (
        lambda: Transform(np.eye(4)),
        lambda: Transform(np.eye(4), to_frame="a", from_frame="b"),
        lambda: Transform(rotation=np.eye(4), to_frame="a", from_frame="b"),
    ):
        with pytest.raises(ShapeError, match=r"Transform\(M\) with a homogeneous 4x4 M: use ") as e:
            call()
        assert builder in str(e.value) and isinstance(e.value, KinechainError)
    with pytest.raises(ShapeError, match=r"got \(4, 4\); for a homogeneous 4x4 use Transform"):
        Transform(np.eye(4), [0, 0, 0], to_frame="a", from_frame="b")
    with pytest.raises(ShapeError, match=r"needs a translation of shape \(3,\)"):
        Transform(np.eye(3), to_frame="a", from_frame="b")
    # the pointer is right: from_matrix takes that 4x4
    M = np.eye(4)
    M[:3, 3] = [1.0, 2.0, 3.0]
    assert Transform.from_matrix(M, to_frame="a", from_frame="b").translation.tolist() == [1, 2, 3]
