"""The independent check of an answer (``kinechain.ik.confirm``) against the oracle's own
forward kinematics: every link of robots with fixed joints between and after the moving
ones, prismatic and mimic joints, targets in the root and in another link, and a target
off by a known translation and rotation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ik_robots import SLIDER_ARM

import kinechain as kc
from kinechain.ik.confirm import oracle_error, pose_difference
from kinechain.robot.registry import kinechain_robots_dir
from kinechain.verify.oracle import parse

#: A pose the oracle composes two ways agrees to this [m] and [rad].
AGREE = 1e-12


def robots() -> list[kc.Robot]:
    gripper = kinechain_robots_dir() / "parallel_gripper.urdf"  # mimic joints
    return [kc.load("panda"), kc.load(SLIDER_ARM), kc.load(str(gripper))]


@pytest.mark.parametrize("robot", robots(), ids=lambda r: r.name)
def test_every_link_in_the_root_and_in_another_link_matches_the_oracle(robot):
    text = robot.source.urdf.text
    tree = parse(text)
    rng = np.random.default_rng(5)
    for _ in range(3):
        named = robot.random_configuration(rng)
        q = robot.values(named)
        poses = tree.forward_kinematics(named)
        ref = tree.links[len(tree.links) // 2]
        for link in tree.links:
            got = oracle_error(text, robot.layout, q, None, poses[link], (tree.root, link))
            assert got[0] <= AGREE and got[1] <= AGREE, link
            T_ref_link = np.linalg.solve(poses[ref], poses[link])
            got = oracle_error(text, robot.layout, q, None, T_ref_link, (ref, link))
            assert got[0] <= AGREE and got[1] <= AGREE, (ref, link)


def test_a_target_off_by_a_known_shift_and_turn_reports_them():
    robot = kc.load("panda")
    text = robot.source.urdf.text
    named = robot.random_configuration(np.random.default_rng(2))
    q = robot.values(named)
    T = parse(text).forward_kinematics(named)["panda_hand"]
    c, s = math.cos(0.2), math.sin(0.2)
    off = np.array([[c, -s, 0, 0.01], [s, c, 0, -0.02], [0, 0, 1, 0.0], [0, 0, 0, 1]])
    got = oracle_error(text, robot.layout, q, None, T @ off, ("panda_link0", "panda_hand"))
    assert got == pytest.approx((math.hypot(0.01, 0.02), 0.2), abs=AGREE)


def test_pose_difference_by_hand():
    c, s = math.cos(2.5), math.sin(2.5)  # beyond a quarter turn: the atan2 branch
    B = np.array([[1, 0, 0, 3.0], [0, c, -s, 4.0], [0, s, c, 0.0], [0, 0, 0, 1]])
    assert pose_difference(np.eye(4), B) == pytest.approx((5.0, 2.5), abs=1e-15)
    assert pose_difference(B, B) == (0.0, 0.0)
