"""``check(robot, jacobians=True)`` (issue 16): the robot's Jacobians against the oracle's on
every registry robot; negative controls (a sign flipped in one column, the wrong expression
frame, a mimic multiplier dropped) each caught and named by link and column; and both
Jacobians against central finite differences of the oracle's forward kinematics.

The Jacobian under test in the negative controls is Pinocchio's ``computeFrameJacobian``
folded by hand (tests/verify/conftest.py), sharing no code with either side; it first
passes the check unbroken, so each failure below is the planted bug.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from kinechain.constants import CHECK_ROTATION_TOLERANCE_RAD, CHECK_TRANSLATION_TOLERANCE_M
from kinechain.loading import load
from kinechain.robot.registry import registry
from kinechain.transform import Transform
from kinechain.verify.check import check, oracle_tree
from kinechain.verify.report import CHECK_JACOBIAN_TOLERANCE

UNLOADABLE = {"ur_ur3", "alex_psyonic_hands"}  # see test_check
#: Finite-difference step [rad or m] and the agreement it allows [m/s or rad/s per unit rate].
FD_STEP = 1e-6
FD_ATOL = 1e-6


@pytest.mark.parametrize("name", sorted(set(registry()) - UNLOADABLE))
def test_every_registry_robot_passes_the_jacobian_check(name):
    robot = load(name)
    report = check(robot, samples=1, seed=16, jacobians=True)
    assert report.jacobians_checked
    assert report.passed, (report.worst_jacobian_link, report.max_jacobian_error)
    assert 0.0 <= report.max_jacobian_error <= CHECK_JACOBIAN_TOLERANCE
    assert set(report.jacobian_per_link) == set(robot.link_names)
    columns = set(robot.joint_names) | {f"base:{c}" for c in ("vx", "vy", "vz", "wx", "wy", "wz")}
    assert report.worst_jacobian_column in columns
    assert report.worst_jacobian_expressed_in in {robot.base_frame, report.worst_jacobian_link}
    assert report.first_failing_jacobian_link is None


@pytest.mark.parametrize("name", sorted(set(registry()) - UNLOADABLE))
def test_both_paths_pass_the_oracle_check_and_are_reported(name):
    """The kernels (``fk``, ``jacobian``) and the Pinocchio reference, each against the oracle."""
    robot = load(name)
    report = check(robot, samples=1, seed=17, jacobians=True)
    assert report.passed, (report.worst_link, report.worst_jacobian_link)
    assert report.max_jacobian_error <= CHECK_JACOBIAN_TOLERANCE
    assert set(report.paths) == {"compiled", "pinocchio"}
    for errors in report.paths.values():
        assert errors["max_translation_error"] <= report.max_translation_error
        assert errors["max_jacobian_error"] <= report.max_jacobian_error
    worst = max(e["max_jacobian_error"] for e in report.paths.values())
    assert worst == report.max_jacobian_error  # the report's maximum is the worse path's


def test_without_jacobians_nothing_is_reported():
    report = check(load("ur5"), samples=1)
    assert not report.jacobians_checked and report.max_jacobian_error is None
    assert "max_jacobian_error" not in report.to_dict()
    assert dict(report.jacobian_per_link) == {}


@pytest.mark.parametrize("name", ["panda", "parallel_gripper", "solo12"])
def test_the_pinocchio_peer_itself_passes(name, peer_jacobian):
    # without a bug the peer agrees: the failures below are the bugs
    robot = load(name)
    report = check(robot, samples=2, seed=3, jacobian=peer_jacobian(robot))
    assert report.jacobians_checked and report.passed, report
    assert report.max_jacobian_error < 1e-12


# ------------------------------------------------------------------ negative controls


def test_negative_control_sign_flipped_in_one_column(peer_jacobian):
    robot = load("panda")
    report = check(robot, samples=3, jacobian=peer_jacobian(robot, flip_column="panda_joint3"))
    assert not report.passed
    assert report.max_translation_error <= CHECK_TRANSLATION_TOLERANCE_M  # the poses agree
    assert report.worst_jacobian_column == "panda_joint3"
    # links above joint3 have a zero column there: -0 == 0; its child is the first to fail
    assert report.first_failing_jacobian_link == "panda_link3"
    assert report.jacobian_per_link["panda_link2"].error < 1e-12
    # at panda_link3 the column is (w x 0, w): flipping it errs by 2 w, and at the neutral
    # configuration w is the base z axis, so the largest entry is exactly 2
    assert report.jacobian_per_link["panda_link3"].column == "panda_joint3"
    assert report.jacobian_per_link["panda_link3"].error == pytest.approx(2.0, abs=1e-12)


def test_negative_control_wrong_expression_frame(peer_jacobian):
    robot = load("panda")
    report = check(robot, samples=3, jacobian=peer_jacobian(robot, swap_frames=True))
    assert not report.passed
    assert report.max_rotation_error <= CHECK_ROTATION_TOLERANCE_RAD
    # panda_link1 turns about the base z axis, its only column (0, 0, 0, 0, 0, 1) reads the
    # same in both frames; panda_link2 is the first link whose frame turns it
    assert report.jacobian_per_link["panda_link1"].error < 1e-12
    assert report.first_failing_jacobian_link == "panda_link2"
    assert report.worst_jacobian_expressed_in in {"panda_link0", report.worst_jacobian_link}
    assert report.worst_jacobian_column in robot.joint_names


def test_negative_control_mimic_multiplier_dropped(peer_jacobian):
    """robots/parallel_gripper.urdf: finger_right_joint follows finger_left_joint (x -1),
    thumb_joint follows knuckle_joint (x 2), turret_follower_joint follows turret_joint
    (x 0.5), slide_joint follows finger_left_joint (x 3); each child link is moved by its
    follower alone, so the error sits in the leader's column of that link."""
    robot = load("parallel_gripper")
    report = check(robot, samples=3, jacobian=peer_jacobian(robot, drop_multipliers=True))
    assert not report.passed
    assert report.max_translation_error <= CHECK_TRANSLATION_TOLERANCE_M
    followed = {
        "finger_right": "finger_left_joint",
        "thumb": "knuckle_joint",
        "turret_follower": "turret_joint",
        "slider": "finger_left_joint",
    }
    failing = {n for n, e in report.jacobian_per_link.items() if e.error > 1e-9}
    children_of_thumb = {"tool"} if "tool" in robot.link_names else set()
    assert set(followed) <= failing <= set(followed) | children_of_thumb
    for link, leader in followed.items():
        assert report.jacobian_per_link[link].column == leader, link
    first = next(n for n in robot.link_names if n in failing)
    assert report.first_failing_jacobian_link == first
    assert report.worst_jacobian_column in set(followed.values())


def test_a_jacobian_of_the_wrong_shape_fails():
    robot = load("ur5")
    report = check(
        robot, samples=0, jacobian=lambda frame, joints, base, frame_in: np.zeros((6, 5))
    )
    assert not report.passed and report.max_jacobian_error == math.inf
    assert report.worst_jacobian_column == "(shape)"


# ------------------------------------------------------------------ finite differences


def _rotation_vector(R: np.ndarray) -> np.ndarray:
    """The rotation vector (axis * angle) of a rotation (3, 3), by SciPy."""
    return Rotation.from_matrix(R).as_rotvec()


def _fd_column(tree, frame, joints, base, plus_minus):
    """One column of the base-frame Jacobian of ``frame`` by central differences:
    ``plus_minus(sign) -> (joints, base_pose)`` moves one coordinate by +-FD_STEP."""
    (jp, bp), (jm, bm) = plus_minus(1.0), plus_minus(-1.0)
    T_plus = tree.forward_kinematics(jp, root_pose=bp)[frame]
    T_minus = tree.forward_kinematics(jm, root_pose=bm)[frame]
    v = (T_plus[:3, 3] - T_minus[:3, 3]) / (2 * FD_STEP)
    w = _rotation_vector(T_plus[:3, :3] @ T_minus[:3, :3].T) / (2 * FD_STEP)
    return np.concatenate((v, w))


def finite_difference_jacobian(robot, tree, frame, joints, base):
    """(6, n) by central differences of the oracle's FK, in the base frame: the joints in
    ``robot.joint_names`` order (mimic followers follow through the oracle), and for a
    floating base first the six base coordinates: a body twist of the root link
    (``T_base @ exp(+-h e_k)``, linear then angular)."""
    columns = []
    if robot.layout.floating_base:
        for k in range(6):

            def moved(sign, k=k):
                step = np.eye(4)
                if k < 3:
                    step[k, 3] = sign * FD_STEP
                else:
                    step[:3, :3] = Rotation.from_rotvec(
                        sign * FD_STEP * np.eye(3)[k - 3]
                    ).as_matrix()
                return joints, base @ step

            columns.append(_fd_column(tree, frame, joints, base, moved))
    for name in robot.joint_names:

        def moved(sign, name=name):
            shifted = dict(joints)
            shifted[name] = joints[name] + sign * FD_STEP
            return shifted, base

        columns.append(_fd_column(tree, frame, joints, base, moved))
    return np.column_stack(columns)


@pytest.mark.parametrize(
    "name", ["panda", "parallel_gripper", "double_pendulum_continuous", "solo12"]
)
def test_robot_and_oracle_jacobians_match_central_differences(name):
    """Both Jacobians against the derivative of the oracle's FK: every link, in the base
    frame and in the link itself (the finite difference rotated by the oracle's R^T)."""
    robot = load(name)
    tree = oracle_tree(robot)
    rng = np.random.default_rng(21)
    lo, hi = robot.layout.sampling_bounds()
    # stay inside the limits by more than the step, so that +-h is still a valid value
    joints = dict(zip(robot.joint_names, rng.uniform(lo + 1e-3, hi - 1e-3).tolist()))
    base = None
    if robot.layout.floating_base:
        base = np.eye(4)
        base[:3, :3] = Rotation.random(random_state=rng).as_matrix()
        base[:3, 3] = (0.3, -0.2, 0.5)
    bp = (
        Transform.from_matrix(base, to_frame=robot.base_frame, from_frame=robot.source.urdf.root)
        if base is not None
        else None
    )
    kw = {"include_base": robot.layout.floating_base}
    poses = tree.forward_kinematics(joints, root_pose=base)
    worst = 0.0
    for link in robot.link_names:
        J_fd = finite_difference_jacobian(robot, tree, link, joints, base)
        R = poses[link][:3, :3]
        J_fd_body = np.vstack((R.T @ J_fd[:3], R.T @ J_fd[3:]))
        for expressed_in, expected in ((None, J_fd), (link, J_fd_body)):
            J_robot = robot.jacobian(link, joints, expressed_in=expressed_in, base_pose=bp, **kw)
            J_oracle = tree.jacobian(link, joints, expressed_in=expressed_in, base_pose=base, **kw)
            np.testing.assert_allclose(J_robot.matrix, expected, atol=FD_ATOL, rtol=0)
            np.testing.assert_allclose(J_oracle, expected, atol=FD_ATOL, rtol=0)
            worst = max(worst, float(np.abs(J_robot.matrix - J_oracle).max()))
    assert worst < 1e-12  # and the two agree far below the finite-difference noise


def test_an_oracle_with_other_joints_is_refused(monkeypatch):
    import kinechain.verify.check as check_module
    from kinechain.errors import ConfigurationError
    from kinechain.verify.oracle import parse

    panda = parse(load("panda").source.urdf.text)
    monkeypatch.setattr(check_module, "oracle_tree", lambda robot: panda)
    with pytest.raises(ConfigurationError, match=r"ur5: the oracle's Jacobian columns \[.*"):
        check(load("ur5"), samples=0, jacobians=True)
