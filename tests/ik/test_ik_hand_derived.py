"""Inverse kinematics against answers derived by hand: the planar two-link arm's two elbow
solutions, a target out of reach, a target reachable only at a joint limit, a continuous
joint, a prismatic joint and held joints."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ik_robots import L1, L2, SLIDER_ARM, two_link

import kinechain as kc
from kinechain.verify.oracle import forward_kinematics

POSITION = kc.IKOptions(mode="position")


def closed_form(x: float, y: float) -> list[tuple[float, float]]:
    """Both (shoulder, elbow) of the two-link arm reaching (x, y): law of cosines."""
    c2 = (x * x + y * y - L1 * L1 - L2 * L2) / (2 * L1 * L2)
    answers = []
    for elbow in (math.acos(c2), -math.acos(c2)):
        shoulder = math.atan2(y, x) - math.atan2(L2 * math.sin(elbow), L1 + L2 * math.cos(elbow))
        answers.append((shoulder, elbow))
    return answers


def target(x: float, y: float, yaw: float = 0.0, frame: str = "tip") -> kc.Transform:
    return kc.Transform.from_xyz_rpy([x, y, 0.0], [0, 0, yaw], to_frame="base", from_frame=frame)


@pytest.fixture
def arm() -> kc.Robot:
    return kc.load(two_link())


@pytest.mark.parametrize("which", [0, 1])
def test_the_two_elbow_solutions_each_from_a_start_beside_it(arm, which):
    x, y = 1.1, 0.6
    expected = closed_form(x, y)[which]
    start = {"shoulder": expected[0] + 0.3, "elbow": expected[1] - 0.3}
    sol = arm.ik(target(x, y), "tip", start, options=POSITION)
    assert sol.converged and sol.confirmed
    assert sol.joints["shoulder"] == pytest.approx(expected[0], abs=1e-6)
    assert sol.joints["elbow"] == pytest.approx(expected[1], abs=1e-6)
    assert sol.position_error <= 1e-6 and sol.oracle_error[0] <= 1e-6


def test_a_full_planar_pose_fixes_the_elbow_by_its_yaw(arm):
    x, y = 1.1, 0.6
    shoulder, elbow = closed_form(x, y)[1]
    sol = arm.ik(target(x, y, shoulder + elbow), "tip", {"shoulder": 0.5, "elbow": 0.5})
    assert sol.converged
    assert sol.values == pytest.approx([shoulder, elbow], abs=1e-6)
    assert sol.rotation_error <= 1e-6


def test_a_target_out_of_reach_is_refused_with_its_residual(arm):
    far = target(2.0, 0.0)  # reach is L1 + L2 = 1.7 m: the nearest point is 0.3 m short
    with pytest.raises(kc.NoSolutionError) as info:
        arm.ik(far, "tip", options=kc.IKOptions(mode="position", time_budget=0.01))
    best = info.value.best
    assert isinstance(best, kc.IKSolution) and not best.converged
    assert best.position_error == pytest.approx(0.3, abs=1e-6)
    assert "0.3 m" in str(info.value) and "allow_approximate=True" in str(info.value)
    approx = arm.ik(far, "tip", options=kc.IKOptions(mode="position", time_budget=0.01),
                    allow_approximate=True)  # fmt: skip
    assert not approx.converged and approx.position_error == pytest.approx(0.3, abs=1e-6)
    assert approx.oracle_error[0] == pytest.approx(0.3, abs=1e-6)
    assert approx.values[1] == pytest.approx(0.0, abs=1e-3)  # stretched out


def test_a_target_reachable_only_at_a_joint_limit():
    """Shoulder in [-1, 0.5], elbow in [0, 2.5]: the tip at shoulder 0.5, elbow 1.0 has one
    in-limit answer (its mirror needs elbow -1.0), the shoulder exactly at its upper limit."""
    robot = kc.load(two_link(shoulder_limits=(-1.0, 0.5), elbow_limits=(0.0, 2.5)))
    p = robot.at([0.5, 1.0])["tip"].translation
    sol = robot.ik(target(*p[:2]), "tip", [-0.5, 2.0], options=POSITION)
    assert sol.converged
    assert sol.values == pytest.approx([0.5, 1.0], abs=1e-6)
    assert sol.values[0] <= 0.5 and 0.0 <= sol.values[1] <= 2.5  # limits hold exactly


def test_a_continuous_joint_is_wrapped_to_one_turn():
    robot = kc.load(two_link(shoulder='type="continuous"'))
    angle = 3.0 + 4 * math.pi  # the target's configuration, two turns further
    T = robot.at([angle, 0.8])["tip"]
    sol = robot.ik(T, "tip", [-2.0, 0.3])
    assert sol.converged
    assert -math.pi <= sol.values[0] < math.pi
    assert sol.values[0] == pytest.approx(3.0, abs=1e-6)
    assert sol.values[1] == pytest.approx(0.8, abs=1e-6)


def test_a_prismatic_joint_in_metres():
    """Slide d along x, turn t about z, 0.5 m arm: tip (d + 0.5 cos t, 0.5 sin t); with t in
    [0, pi] the tip at (0.2, 0.3) gives sin t = 0.6: t = asin(0.6) (d = -0.2) or its mirror
    pi - asin(0.6) (d = 0.6)."""
    robot = kc.load(SLIDER_ARM)
    t1 = math.asin(0.6)
    for start, expected in (([-0.3, 0.5], (-0.2, t1)), ([0.7, 2.6], (0.6, math.pi - t1))):
        sol = robot.ik(target(0.2, 0.3), "tip", start, options=POSITION)
        assert sol.converged
        assert sol.values == pytest.approx(expected, abs=1e-6)


def test_held_joints_keep_their_start_values(arm):
    shoulder, elbow = closed_form(1.1, 0.6)[0]
    start = {"shoulder": shoulder, "elbow": 0.0}
    sol = arm.ik(target(1.1, 0.6), "tip", start, free=["elbow"], options=POSITION)
    assert sol.converged
    assert sol.joints["shoulder"] == shoulder  # bit for bit: never moved
    assert sol.joints["elbow"] == pytest.approx(elbow, abs=1e-6)
    held = {"shoulder": shoulder + 0.5, "elbow": 0.0}  # the elbow alone cannot reach it now
    with pytest.raises(kc.NoSolutionError):
        arm.ik(target(1.1, 0.6), "tip", held, free=["elbow"],
               options=kc.IKOptions(mode="position", time_budget=0.005))  # fmt: skip


def test_a_target_in_a_held_frame_of_the_robot(arm):
    """T_upper_tip with the shoulder held: the elbow alone, in the upper arm's frame."""
    T = kc.Transform.from_xyz_rpy([L1 + L2 * math.cos(0.4), L2 * math.sin(0.4), 0], [0, 0, 0.4],
                                  to_frame="upper", from_frame="tip")  # fmt: skip
    sol = arm.ik(T, "tip", {"shoulder": 1.0, "elbow": -1.0}, free=["elbow"])
    assert sol.converged and sol.target_frame == "upper"
    assert sol.values == pytest.approx([1.0, 0.4], abs=1e-6)
    with pytest.raises(kc.ConfigurationError, match="which the free joints"):
        arm.ik(T, "tip")  # the shoulder moves "upper" itself


def test_every_answer_lies_within_its_limits_and_the_oracle_confirms_it():
    robot = kc.load(two_link(shoulder_limits=(-1.0, 2.0), elbow_limits=(0.2, 2.5)))
    rng = np.random.default_rng(3)
    for q in robot.random_configuration(20, seed=4):
        sol = robot.ik(robot.at(q)["tip"], "tip", robot.random_configuration(seed=rng))
        assert sol.converged and sol.confirmed
        assert np.all(sol.values >= robot.layout.lower) and np.all(sol.values <= robot.layout.upper)
        oracle = forward_kinematics(robot.source.urdf.text, sol.joints)["tip"]
        assert np.abs(oracle - robot.at(q)["tip"].matrix).max() <= 2e-6


def test_weighted_orientation_reaches_the_position_and_gets_as_near_as_it_can(arm):
    """The two-link arm's yaw is fixed by its position (shoulder + elbow): a target 0.3 rad
    off that yaw is no pose answer, but the weighted mode places the tip and reports the
    0.3 rad it could not turn."""
    x, y = 1.1, 0.6
    shoulder, elbow = closed_form(x, y)[1]
    T = target(x, y, shoulder + elbow + 0.3)
    start = {"shoulder": shoulder - 0.2, "elbow": elbow + 0.2}
    with pytest.raises(kc.NoSolutionError):
        arm.ik(T, "tip", start, options=kc.IKOptions(time_budget=0.005))
    sol = arm.ik(T, "tip", start, options=kc.IKOptions(mode="weighted", orientation_weight=0.1))
    assert sol.converged and sol.position_error <= 1e-6
    assert sol.values == pytest.approx([shoulder, elbow], abs=1e-6)
    assert sol.rotation_error == pytest.approx(0.3, abs=1e-6)
    # the oracle, from the URDF on its own, sees the same tip: on the target, 0.3 rad off it
    assert sol.oracle_error == pytest.approx((0.0, 0.3), abs=1e-6)
