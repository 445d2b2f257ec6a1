"""The cross-check: every registry robot passes, and deliberately broken chains fail
with the right link named (negative controls prove the check can fail)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import kinechain.verify.check as check_module
from kinechain import URDFError
from kinechain.constants import CHECK_ROTATION_TOLERANCE_RAD, CHECK_TRANSLATION_TOLERANCE_M
from kinechain.loading import load
from kinechain.robot.registry import registry
from kinechain.verify.check import check, rotation_angle
from kinechain.verify.oracle import parse

UNLOADABLE = {"ur_ur3", "alex_psyonic_hands"}  # see test_model: broken example-robot-data files


@pytest.mark.parametrize("name", sorted(set(registry()) - UNLOADABLE))
def test_every_registry_robot_passes_the_cross_check(name):
    report = check(load(name), samples=6, seed=11)
    assert report.passed, (report.worst_link, report.max_translation_error)
    assert report.max_translation_error <= CHECK_TRANSLATION_TOLERANCE_M
    assert report.max_rotation_error <= CHECK_ROTATION_TOLERANCE_RAD
    assert report.samples == 6 + 5  # random + neutral + 4 limit corners
    robot = load(name)
    # an MJCF robot is checked on every body, site and camera (its cameras are its sensors)
    frames = set(robot.link_names) | (
        set(robot.sensors) if robot.source.format == "mjcf" else set()
    )
    assert set(report.per_link) == frames


def test_unloadable_entries_are_really_broken():
    for name in UNLOADABLE:
        with pytest.raises(URDFError):
            load(name)


def test_rotation_angle_is_accurate_for_tiny_angles():
    a = 1e-12
    R = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
    assert rotation_angle(np.eye(3), R) == pytest.approx(a, rel=1e-6)
    Rz = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]])  # 90 degrees
    assert rotation_angle(np.eye(3), Rz) == pytest.approx(math.pi / 2, rel=1e-12)


# ------------------------------------------------------------------ negative controls
def _R(axis, angle):
    x, y, z = np.asarray(axis, float) / np.linalg.norm(axis)
    c, s, C = math.cos(angle), math.sin(angle), 1 - math.cos(angle)
    return np.array(
        [
            [c + x * x * C, x * y * C - z * s, x * z * C + y * s],
            [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
            [z * x * C - y * s, z * y * C + x * s, c + z * z * C],
        ]
    )


def buggy_chain(robot, *, swap=(), mm_joint=None, rpy_xyz_order=False, ignore_mimic_offset=False):
    """A small hand-written FK from the URDF with one deliberate bug switched on."""
    joints = {j.child: j for j in robot.source.urdf.joints}

    def chain(values, base_pose):
        v = dict(values)
        if swap:
            a, b = swap
            v[a], v[b] = v[b], v[a]
        out = {robot.source.urdf.root: np.eye(4) if base_pose is None else base_pose}
        for link in robot.link_names[1:]:
            j = joints[link]
            roll, pitch, yaw = j.rpy
            if rpy_xyz_order:  # the bug: Rx Ry Rz instead of Rz Ry Rx
                R0 = _R((1, 0, 0), roll) @ _R((0, 1, 0), pitch) @ _R((0, 0, 1), yaw)
            else:
                R0 = _R((0, 0, 1), yaw) @ _R((0, 1, 0), pitch) @ _R((1, 0, 0), roll)
            origin = np.eye(4)
            origin[:3, :3] = R0
            origin[:3, 3] = np.array(j.xyz) * (1000.0 if j.name == mm_joint else 1.0)
            if j.mimic:
                q = j.mimic.multiplier * v[j.mimic.joint] + (
                    0 if ignore_mimic_offset else j.mimic.offset
                )
            else:
                q = v.get(j.name, 0.0)
            motion = np.eye(4)
            if j.type in ("revolute", "continuous"):
                motion[:3, :3] = _R(j.axis, q)
            elif j.type == "prismatic":
                motion[:3, 3] = np.array(j.axis) * q
            out[link] = out[j.parent] @ origin @ motion
        return out

    return chain


INLINE = """<robot name="controls">
  <link name="l0"/><link name="l1"/><link name="l2"/><link name="l3"/>
  <joint name="j1" type="revolute"><parent link="l0"/><child link="l1"/>
    <origin xyz="0.1 0.2 0.3" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.4 0 0" rpy="0.3 0.4 0.5"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/>
    <mimic joint="j1" multiplier="2" offset="0.2"/></joint>
</robot>"""


def test_the_hand_written_chain_itself_passes():
    # without a bug the control chain agrees: the failures below are the bugs
    assert check(load("panda"), samples=5, chain=buggy_chain(load("panda"))).passed
    assert check(load(INLINE), samples=5, chain=buggy_chain(load(INLINE))).passed


def test_negative_control_two_joints_swapped():
    robot = load("panda")
    report = check(
        robot, samples=5, chain=buggy_chain(robot, swap=("panda_joint2", "panda_joint3"))
    )
    assert not report.passed
    assert report.first_failing_link == "panda_link2"  # joint2's child is the first to move wrongly


def test_negative_control_translation_in_mm():
    robot = load("panda")
    report = check(robot, samples=5, chain=buggy_chain(robot, mm_joint="panda_joint4"))
    assert not report.passed
    assert report.first_failing_link == "panda_link4"
    assert report.max_translation_error > 10.0  # metres: 1000x the 0.0825 m offset


def test_negative_control_rpy_in_the_wrong_order():
    robot = load(INLINE)
    report = check(robot, samples=5, chain=buggy_chain(robot, rpy_xyz_order=True))
    assert not report.passed
    assert report.first_failing_link == "l2"  # j2 is the only origin with a compound rpy


def test_negative_control_mimic_offset_ignored():
    robot = load(INLINE)
    report = check(robot, samples=5, chain=buggy_chain(robot, ignore_mimic_offset=True))
    assert not report.passed
    assert report.first_failing_link == "l3"
    assert report.per_link["l2"].rotation <= CHECK_ROTATION_TOLERANCE_RAD
    # the offset is a 0.2 rad error about j3's axis, wherever the configuration is
    assert report.per_link["l3"].rotation == pytest.approx(0.2, abs=1e-9)


def test_report_json_shape():
    d = check(load("ur5"), samples=2).to_dict()
    assert set(d) >= {
        "robot",
        "dof",
        "links",
        "samples",
        "max_translation_error",
        "max_rotation_error",
        "worst_link",
        "passed",
    }
    assert d["robot"] == "ur5" and d["dof"] == 6 and d["passed"] is True


# ------------------------------------------------------------------ the report itself


def _wrong_only_at(chain, corner, link, shift_m):
    """``chain`` with ``link`` moved by ``shift_m`` along x at the configuration ``corner``
    (joint values by name) and nowhere else."""

    def broken(values, base_pose):
        out = dict(chain(values, base_pose))
        if all(values[n] == v for n, v in corner.items()):
            T = np.array(out[link], dtype=float)
            T[0, 3] += shift_m
            out[link] = T
        return out

    return broken


def test_worst_configuration_is_where_the_chain_is_wrong():
    # INLINE's limits are [-2, 2]: the corners are (-2, -2), (2, 2), (-2, 2) and (2, -2)
    # (lower and upper alternating, the first joint at its upper limit); the chain is wrong
    # only at the last one, so that is the worst configuration whatever the random samples
    robot = load(INLINE)
    corner = {"j1": 2.0, "j2": -2.0}
    chain = _wrong_only_at(buggy_chain(robot), corner, "l2", 1e-6)
    report = check(robot, samples=5, seed=4, chain=chain)
    assert not report.passed
    assert dict(report.worst_configuration) == corner
    assert report.worst_link == "l2" and report.first_failing_link == "l2"
    assert report.per_link["l2"].translation == pytest.approx(1e-6, rel=1e-6)
    assert report.per_link["l3"].translation <= CHECK_TRANSLATION_TOLERANCE_M
    # a passing check names the configuration of its largest (tiny) error, one of those run
    good = check(robot, samples=0, chain=buggy_chain(robot))
    assert set(good.worst_configuration) == {"j1", "j2"}


def test_worst_jacobian_configuration_is_where_the_jacobian_is_wrong(peer_jacobian):
    robot = load(INLINE)
    corner = {"j1": -2.0, "j2": 2.0}
    peer = peer_jacobian(robot)

    def jacobian(frame, joints, base_pose, expressed_in):
        J = peer(frame, joints, base_pose, expressed_in)
        if frame == "l3" and all(joints[n] == v for n, v in corner.items()):
            J = J.copy()
            J[4, 1] += 1e-6  # wy of j2's column
        return J

    report = check(robot, samples=5, seed=4, jacobian=jacobian)
    assert report.passed is False
    assert report.max_translation_error <= CHECK_TRANSLATION_TOLERANCE_M
    assert dict(report.worst_jacobian_configuration) == corner
    assert report.worst_jacobian_link == "l3" == report.first_failing_jacobian_link
    assert report.worst_jacobian_column == "j2"
    assert report.max_jacobian_error == pytest.approx(1e-6, rel=1e-6)


def test_report_repr_is_one_line():
    robot = load("panda")
    report = check(robot, samples=1, jacobians=True)
    text = repr(report)
    assert "\n" not in text and len(text) < 300, text
    assert text.startswith("CheckReport('panda': passed, 6 configurations, 8 dof, 13 links; ")
    assert f"max |dt| {report.max_translation_error:.2e} m" in text
    assert f"max |dR| {report.max_rotation_error:.2e} rad at '{report.worst_link}'" in text
    assert f"max |dJ| {report.max_jacobian_error:.2e} at '{report.worst_jacobian_link}'" in text
    # the worst links are named, not every link (the old repr listed per_link in full)
    assert sum(f"'{link}'" in text for link in robot.link_names) <= 2
    failing = check(robot, samples=1, chain=buggy_chain(robot, mm_joint="panda_joint4"))
    assert repr(failing).startswith("CheckReport('panda': FAILED, ")
    assert "max |dJ|" not in repr(failing)  # Jacobians were not checked there


# ------------------------------------------------------------------ exit status


def test_a_failing_check_exits_1_on_the_command_line(tmp_path, monkeypatch, capsys):
    """A robot and an oracle made to disagree: the oracle reads INLINE with j2's origin 1 mm
    longer than the file the robot was loaded from."""
    from kinechain.cli import main

    path = tmp_path / "controls.urdf"
    path.write_text(INLINE, encoding="utf-8")
    assert main(["check", str(path), "--samples", "2"]) == 0  # the same robot agrees
    assert "1/1 robots pass" in capsys.readouterr().out
    longer = INLINE.replace('<origin xyz="0.4 0 0"', '<origin xyz="0.401 0 0"')
    assert longer != INLINE
    monkeypatch.setattr(check_module, "oracle_tree", lambda robot: parse(longer))
    report = check(load(path), samples=2)
    assert report.passed is False and report.first_failing_link == "l2"
    assert report.per_link["l2"].translation == pytest.approx(1e-3, rel=1e-6)
    assert main(["check", str(path), "--samples", "2"]) == 1
    out = capsys.readouterr().out
    assert "FAIL" in out and "0/1 robots pass" in out
    assert main(["check", str(path), "--samples", "2", "--json"]) == 1
    assert json.loads(capsys.readouterr().out)["passed"] is False


def test_a_failing_jacobian_check_exits_1_on_the_command_line(monkeypatch, capsys, peer_jacobian):
    from kinechain.cli import main

    assert main(["check", "ur5", "--samples", "1", "--jacobians"]) == 0
    capsys.readouterr()
    monkeypatch.setattr(
        check_module,
        "robot_jacobian",
        lambda robot: peer_jacobian(robot, flip_column="shoulder_lift_joint"),
    )
    report = check(load("ur5"), samples=1, jacobians=True)
    assert report.passed is False and report.worst_jacobian_column == "shoulder_lift_joint"
    assert report.max_translation_error <= CHECK_TRANSLATION_TOLERANCE_M  # poses still agree
    assert main(["check", "ur5", "--samples", "1", "--jacobians"]) == 1
    assert "FAIL" in capsys.readouterr().out
