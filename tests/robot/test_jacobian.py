"""Frame-labelled Jacobians: hand-derived arms (planar two-link, prismatic, continuous,
mimic gripper, floating base), the oracle's geometric Jacobian on panda and solo12 at
random configurations, ``J @ qdot`` against central differences of ``fk``, ``.to()``."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from kinechain import load
from kinechain.errors import (
    ConfigurationError,
    FrameMismatchError,
    FrameNotFoundError,
    JointNotFoundError,
    ShapeError,
)
from kinechain.robot.jacobian import BASE_COLUMNS, Jacobian, Twist
from kinechain.transform import Transform
from kinechain.verify import oracle

#: Agreement with the oracle and with closed forms [m/s or rad/s per unit rate].
ORACLE_ATOL = 1e-12
#: Central-difference step [rad or m] and the agreement it allows (error ~ h^2).
FD_STEP = 1e-6
FD_ATOL = 1e-8

L1, L2 = 0.7, 0.4


def _urdf(body: str, name: str = "hand") -> str:
    return f'<robot name="{name}">{body}</robot>'


def _link(name: str) -> str:
    return f'<link name="{name}"/>'


def _joint(name, kind, parent, child, xyz="0 0 0", axis="0 0 1", extra="") -> str:  # noqa: ANN001
    limit = '<limit lower="-3" upper="3" effort="1" velocity="1"/>' if kind != "continuous" else ""
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}"/><axis xyz="{axis}"/>{limit}{extra}</joint>'
    )


PLANAR = _urdf(
    "".join(map(_link, ("base", "upper", "fore", "tip")))
    + _joint("shoulder", "revolute", "base", "upper")
    + _joint("elbow", "revolute", "upper", "fore", xyz=f"{L1} 0 0")
    + _joint("tool", "fixed", "fore", "tip", xyz=f"{L2} 0 0"),
    "planar",
)


def test_planar_two_link_arm_in_closed_form():
    robot = load(PLANAR)
    q1, q2 = 0.3, -1.1
    J = robot.jacobian("tip", {"shoulder": q1, "elbow": q2})
    s1, c1, s12, c12 = math.sin(q1), math.cos(q1), math.sin(q1 + q2), math.cos(q1 + q2)
    expected = np.array(
        [
            [-L1 * s1 - L2 * s12, -L2 * s12],
            [L1 * c1 + L2 * c12, L2 * c12],
            [0.0, 0.0],
            [0.0, 0.0],
            [0.0, 0.0],
            [1.0, 1.0],
        ]
    )
    np.testing.assert_allclose(J.matrix, expected, atol=ORACLE_ATOL)
    assert (J.frame, J.expressed_in, J.unit) == ("tip", "base", "m")
    assert J.joint_names == ("shoulder", "elbow") == J.columns
    # body frame (Pinocchio LOCAL): the tip is rotated by q1 + q2 about z
    R_tip_base = Rotation.from_euler("z", q1 + q2).as_matrix().T
    body = robot.jacobian("tip", [q1, q2], expressed_in="tip").matrix
    np.testing.assert_allclose(body[:3], R_tip_base @ expected[:3], atol=ORACLE_ATOL)
    np.testing.assert_allclose(body[3:], expected[3:], atol=ORACLE_ATOL)  # z is shared


def test_a_jacobian_is_array_like_as_numpy_2_expects():
    """``np.asarray(J)`` is the 6 x dof matrix (rows vx vy vz wx wy wz), as a read-only copy,
    like ``np.asarray(T)``; here the planar arm's closed form by hand."""
    import warnings

    q1, q2 = 0.3, -1.1
    J = load(PLANAR).jacobian("tip", {"shoulder": q1, "elbow": q2})
    s1, c1, s12, c12 = math.sin(q1), math.cos(q1), math.sin(q1 + q2), math.cos(q1 + q2)
    by_hand = [[-L1 * s1 - L2 * s12, -L2 * s12], [L1 * c1 + L2 * c12, L2 * c12]]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy 2 warns of an __array__ without copy=
        A = np.asarray(J)
        own = np.array(J)
        view = np.asarray(J, copy=False)
        single = np.asarray(J, dtype=np.float32)
    assert A.shape == (6, 2) and A.dtype == np.float64
    np.testing.assert_allclose(A[:2], by_hand, atol=ORACLE_ATOL)
    np.testing.assert_allclose(A[2:], [[0, 0], [0, 0], [0, 0], [1, 1]], atol=ORACLE_ATOL)
    assert not A.flags.writeable and not np.shares_memory(A, J.matrix)
    # np.array asks for a copy: the caller's own, writable, and J is untouched by it
    assert own.flags.writeable and not np.shares_memory(own, J.matrix)
    own[0, 0] = 99.0
    assert J.matrix[0, 0] == pytest.approx(by_hand[0][0])
    # copy=False: no copy, and still nothing writable
    assert np.shares_memory(view, J.matrix) and not view.flags.writeable
    assert single.dtype == np.float32 and single[5].tolist() == [1.0, 1.0]
    with pytest.raises(ShapeError, match=r"copy=False\): Jacobian of 'tip' holds float64"):
        np.asarray(J, dtype=np.float32, copy=False)
    # the unlabelled matrix composes as plain numpy: J qdot by hand
    np.testing.assert_allclose(np.asarray(J) @ [1.0, 0.0], (J @ [1.0, 0.0]).vector, atol=0)


def test_prismatic_joint_gives_its_axis():
    # a revolute turret, then a prismatic boom along the turret's x from 0.2 m out
    robot = load(
        _urdf(
            "".join(map(_link, ("base", "turret", "boom")))
            + _joint("turn", "revolute", "base", "turret")
            + _joint("reach", "prismatic", "turret", "boom", xyz="0.2 0 0", axis="1 0 0"),
            "polar",
        )
    )
    theta, d = 0.8, 0.5
    J = robot.jacobian("boom", {"turn": theta, "reach": d}).matrix
    r, s, c = 0.2 + d, math.sin(theta), math.cos(theta)
    expected = np.array([[-r * s, c], [r * c, s], [0, 0], [0, 0], [0, 0], [1, 0]])
    np.testing.assert_allclose(J, expected, atol=ORACLE_ATOL)


def test_continuous_joint_by_its_angle_rate():
    robot = load(
        _urdf(
            "".join(map(_link, ("base", "wheel", "rim")))
            + _joint("spin", "continuous", "base", "wheel", axis="0 1 0")
            + _joint("fix", "fixed", "wheel", "rim", xyz="0 0 0.3"),
            "wheel",
        )
    )
    a = 2.5
    # rim at R_y(a) (0, 0, 0.3) = 0.3 (sin a, 0, cos a); d/da = 0.3 (cos a, 0, -sin a)
    expected = np.array([[0.3 * math.cos(a)], [0], [-0.3 * math.sin(a)], [0], [1], [0]])
    J = robot.jacobian("rim", {"spin": a}).matrix
    np.testing.assert_allclose(J, expected, atol=ORACLE_ATOL)
    wrapped = robot.jacobian("rim", {"spin": a + 2 * math.pi}).matrix  # stored as (cos, sin)
    np.testing.assert_allclose(wrapped, expected, atol=1e-12)


GRIPPER = _urdf(
    "".join(map(_link, ("palm", "left", "right", "thumb")))
    + _joint("lead", "prismatic", "palm", "left", xyz="0 0.02 0", axis="0 1 0")
    + _joint(
        "follow", "prismatic", "palm", "right", xyz="0 -0.02 0", axis="0 1 0",
        extra='<mimic joint="lead" multiplier="-1" offset="0.01"/>',
    )
    + _joint(
        "curl", "revolute", "palm", "thumb", xyz="0.1 0 0", axis="0 0 1",
        extra='<mimic joint="lead" multiplier="2" offset="0.1"/>',
    ),
    "gripper",
)  # fmt: skip


def test_mimic_gripper_folds_followers_into_their_leader():
    robot = load(GRIPPER)
    assert robot.joint_names == ("lead",)
    lead = 0.015
    left = robot.jacobian("left", {"lead": lead}).matrix
    right = robot.jacobian("right", {"lead": lead}).matrix
    thumb = robot.jacobian("thumb", {"lead": lead}).matrix
    np.testing.assert_allclose(left[:, 0], [0, 1, 0, 0, 0, 0], atol=ORACLE_ATOL)
    np.testing.assert_allclose(right[:, 0], [0, -1, 0, 0, 0, 0], atol=ORACLE_ATOL)
    # the thumb turns at twice the lead's rate, about its own origin: no linear velocity
    np.testing.assert_allclose(thumb[:, 0], [0, 0, 0, 0, 0, 2], atol=ORACLE_ATOL)
    tree = oracle.parse(GRIPPER)
    for frame in ("left", "right", "thumb"):
        J = robot.jacobian(frame, {"lead": lead}, expressed_in="thumb").matrix
        want = tree.jacobian(frame, {"lead": lead}, expressed_in="thumb")
        np.testing.assert_allclose(J, want, atol=ORACLE_ATOL)


FLOATING = _urdf(
    _link("body") + _link("nose") + _joint("n", "fixed", "body", "nose", xyz="0.5 0 0"), "drone"
)


def test_floating_base_columns_are_the_root_link_twist():
    robot = load(FLOATING, floating_base=True)
    R = Rotation.from_euler("xyz", [0.3, -0.2, 1.1]).as_matrix()
    B = Transform(R, [1.0, 2.0, -0.5], to_frame="world", from_frame="body")
    J = robot.jacobian("nose", None, include_base=True, base_pose=B)
    assert J.columns == BASE_COLUMNS and J.matrix.shape == (6, 6)
    # v_nose = R (v_b + w_b x p), w = R w_b with p = (0.5, 0, 0) in the body frame
    p = np.array([0.5, 0.0, 0.0])
    cross = np.array([[0, p[2], -p[1]], [-p[2], 0, p[0]], [p[1], -p[0], 0]])  # w -> w x p
    expected = np.block([[R, R @ cross], [np.zeros((3, 3)), R]])
    np.testing.assert_allclose(J.matrix, expected, atol=ORACLE_ATOL)
    body = robot.jacobian("nose", include_base=True, base_pose=B, expressed_in="body").matrix
    np.testing.assert_allclose(
        body, np.block([[np.eye(3), cross], [np.zeros((3, 3)), np.eye(3)]]), atol=ORACLE_ATOL
    )
    with pytest.raises(ConfigurationError, match="fixed base.*include_base=False"):
        load(PLANAR).jacobian("tip", include_base=True)


@pytest.mark.parametrize("name", ["panda", "solo12"])
def test_matches_the_oracle_at_random_configurations(name):
    robot = load(name)
    tree = oracle.parse(robot.source.urdf.text)
    rng = np.random.default_rng(16)
    floating = robot.layout.floating_base
    worst = 0.0
    for _ in range(5):
        v = robot.random_configuration(1, seed=rng)[0]
        joints = dict(zip(robot.joint_names, v.tolist()))
        B = None
        if floating:
            B = np.eye(4)
            B[:3, :3] = Rotation.random(random_state=rng).as_matrix()
            B[:3, 3] = rng.uniform(-1, 1, 3)
        for frame in robot.link_names:
            for expressed_in in (None, frame, robot.link_names[1]):
                J = robot.jacobian(frame, v, expressed_in=expressed_in, base_pose=B,
                             include_base=floating)  # fmt: skip
                want = tree.jacobian(frame, joints, expressed_in=expressed_in, base_pose=B,
                                     include_base=floating)  # fmt: skip
                worst = max(worst, float(np.abs(J.matrix - want).max()))
    assert worst <= ORACLE_ATOL, worst
    labels = robot.jacobian(robot.link_names[-1], include_base=floating).columns
    assert labels == tree.jacobian_columns(include_base=floating)


def _rotation_log(R: np.ndarray) -> np.ndarray:
    return Rotation.from_matrix(R).as_rotvec()


def test_twist_matches_central_differences_of_fk(panda):
    rng = np.random.default_rng(3)
    v = (
        panda.random_configuration(1, seed=rng)[0] * 0.9
    )  # away from the limits, so v +- h stays inside
    qdot = rng.normal(size=panda.dof)
    for frame, expressed_in in (("panda_hand", None), ("hand_camera", "hand_camera")):
        twist = panda.jacobian(frame, v, expressed_in=expressed_in) @ qdot
        assert isinstance(twist, Twist)
        assert (twist.frame, twist.expressed_in) == (frame, expressed_in or "panda_link0")
        plus = panda.fk(v + FD_STEP * qdot)[frame].matrix
        minus = panda.fk(v - FD_STEP * qdot)[frame].matrix
        lin = (plus[:3, 3] - minus[:3, 3]) / (2 * FD_STEP)  # in the base frame
        ang = _rotation_log(plus[:3, :3] @ minus[:3, :3].T) / (2 * FD_STEP)
        R = panda.fk(v)[expressed_in].rotation.T if expressed_in else np.eye(3)
        np.testing.assert_allclose(twist.linear, R @ lin, atol=FD_ATOL)
        np.testing.assert_allclose(twist.angular, R @ ang, atol=FD_ATOL)
    J = panda.jacobian("panda_hand", v)
    by_name = J @ {"panda_joint2": 0.5, "panda_finger_joint1": -0.1}
    rates = np.zeros(panda.dof)
    rates[1], rates[7] = 0.5, -0.1
    np.testing.assert_array_equal(by_name.vector, (J @ rates).vector)


def test_to_re_expresses_with_the_stored_rotations(panda):
    v = panda.random_configuration(1, seed=np.random.default_rng(5))[0]
    J = panda.jacobian("panda_hand", v)
    for frame in ("panda_link4", "hand_camera", "panda_hand"):
        direct = panda.jacobian("panda_hand", v, expressed_in=frame)
        moved = J.to(frame)
        assert moved.expressed_in == frame
        np.testing.assert_allclose(moved.matrix, direct.matrix, atol=ORACLE_ATOL)
        np.testing.assert_allclose(moved.to("panda_link0").matrix, J.matrix, atol=ORACLE_ATOL)
    T = panda.transform("panda_link4", "panda_link0", v)
    np.testing.assert_allclose(J.to(T).matrix, J.to("panda_link4").matrix, atol=ORACLE_ATOL)
    with pytest.raises(FrameMismatchError, match="T_panda_link4_panda_link0"):
        J.to(T).to(T)  # T maps from link0, the Jacobian is now in link4
    with pytest.raises(FrameNotFoundError, match='did you mean "panda_hand"'):
        J.to("panda_hnd")


def test_refusals_and_immutability(panda):
    with pytest.raises(FrameNotFoundError, match='did you mean "panda_hand"'):
        panda.jacobian("panda_hnd")
    with pytest.raises(FrameNotFoundError, match="panda_lnk4"):
        panda.jacobian("panda_hand", expressed_in="panda_lnk4")
    J = panda.jacobian("panda_hand")
    with pytest.raises(ShapeError, match="takes 8 joint rates"):
        J @ np.zeros(7)
    with pytest.raises(JointNotFoundError, match='did you mean "panda_joint1"'):
        J @ {"panda_jiont1": 1.0}
    with pytest.raises(ValueError):
        J.matrix[0, 0] = 1.0
    with pytest.raises(AttributeError):
        J.frame = "panda_link0"  # type: ignore[misc]
    solo = load("solo12")
    Jb = solo.jacobian("FL_FOOT", include_base=True)
    with pytest.raises(ConfigurationError, match="include_base=True takes qdot as an array"):
        Jb @ {"FL_HAA": 1.0}
    twin = pickle.loads(pickle.dumps(J))
    assert isinstance(twin, Jacobian) and not twin.matrix.flags.writeable
    np.testing.assert_array_equal(twin.matrix, J.matrix)
    np.testing.assert_array_equal(twin.to("panda_link3").matrix, J.to("panda_link3").matrix)
