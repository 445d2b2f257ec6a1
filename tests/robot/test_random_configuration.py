"""random_configuration draws unlimited or absurdly wide joints from a sane window: one turn
for angles, 2 m for lengths, inside the limits (iris's rotors write +-1e16 rad)."""

from __future__ import annotations

import math

import numpy as np

import kinechain as kc
from kinechain.layout import limits

#: (name, type, lower, upper) of the joints of the chain below; None: no <limit> bounds.
JOINTS = [
    ("wide_rev", "revolute", 5.0, 1e9),  # far wider than four turns
    ("rotor", "revolute", -1e16, 1e16),  # iris's "unlimited"
    ("legs", "revolute", -10.0, 10.0),  # solo's +-10 rad: under four turns, kept
    ("spin", "continuous", None, None),
    ("rail", "prismatic", -1e6, 1e6),
    ("far_rail", "prismatic", 200.0, 1e4),
    ("gantry", "prismatic", -50.0, 50.0),  # 100 m: not wider than WIDE_LENGTH_SPAN_M
]


def _chain() -> str:
    links = "".join(f'<link name="l{i}"/>' for i in range(len(JOINTS) + 1))
    joints = ""
    for i, (name, jtype, lo, hi) in enumerate(JOINTS):
        limit = (
            f'<limit lower="{lo!r}" upper="{hi!r}" effort="1" velocity="1"/>'
            if lo is not None
            else ""
        )
        joints += (
            f'<joint name="{name}" type="{jtype}"><parent link="l{i}"/><child link="l{i + 1}"/>'
            f'<axis xyz="0 0 1"/>{limit}</joint>'
        )
    return f'<robot name="wide">{links}{joints}</robot>'


def test_wide_and_unlimited_joints_are_sampled_from_a_sane_window():
    assert limits.WIDE_ANGLE_SPAN == 8 * math.pi and limits.WIDE_LENGTH_SPAN_M == 100.0
    robot = kc.load(_chain())
    lo, hi = robot.layout.sampling_bounds()
    pi = math.pi
    np.testing.assert_array_equal(lo, [5.0, -pi, -10.0, -pi, -1.0, 200.0, -50.0])
    np.testing.assert_array_equal(hi, [5.0 + 2 * pi, pi, 10.0, pi, 1.0, 202.0, 50.0])
    Q = robot.random_configuration(2000, seed=3)
    assert ((Q >= lo) & (Q <= hi)).all()
    # the draws fill their windows (not a point inside them)
    np.testing.assert_array_less(Q.min(axis=0) - lo, 0.05 * (hi - lo))
    np.testing.assert_array_less(hi - Q.max(axis=0), 0.05 * (hi - lo))
    one = robot.random_configuration(seed=3)
    assert set(one) == {n for n, *_ in JOINTS} and abs(one["rotor"]) <= pi


def test_iris_rotors_are_drawn_within_one_turn():
    robot = kc.load("iris_iris")
    rotors = [n for n in robot.joint_names if robot.layout.limits[n] == (-1e16, 1e16)]
    assert len(rotors) == 4
    Q = robot.random_configuration(500, seed=0)
    columns = [robot.joint_names.index(n) for n in rotors]
    assert np.abs(Q[:, columns]).max() <= math.pi
    assert np.abs(Q[:, columns]).max() > 3.0  # a whole turn, not a sliver
    assert kc.check(robot, samples=20, seed=1).passed
