"""Strict on kinematics, lenient elsewhere (issue 17).

Inline URDFs equivalent, in what matters here, to pybullet_data files that yourdfpy,
PyBullet and Pinocchio load and kinechain used to refuse (pybullet is not a dependency):

* ``racecar/racecar_differential.urdf``: a visual ``<mesh scale="1 1 1 1">``;
* ``cube_no_rotation.urdf``: ``<limit lower="1" upper="-1">``, PyBullet's "no limit";
* ``differential/diff_ring.urdf``: whitespace before ``<?xml``;
* ``quadruped/quadruped.urdf``, ``quadruped/minitaur.urdf``: revolute ``<limit>`` without
  ``lower``/``upper``.

Each loads with a one-line ``file:line`` warning, and its kinematics agree three ways:
kinechain's Robot (Pinocchio), the independent oracle, and poses worked out by hand. The
cases where the kinematics themselves are ambiguous stay errors, in both readers.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pytest

import kinechain as kc
from kinechain.errors import URDFError
from kinechain.urdf.reader import read_urdf
from kinechain.verify import oracle

#: Agreement of the Robot (Pinocchio), the oracle and hand-derived poses [m, dimensionless].
ATOL = 1e-12


def rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def pose(R: np.ndarray, p: tuple[float, float, float]) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def agree(text: str | pathlib.Path, joints: dict[str, float]) -> dict[str, np.ndarray]:
    """Poses of every link from the Robot and from the oracle; assert they agree; return them."""
    robot = kc.load(text)
    poses = robot.fk(joints)
    by_oracle = oracle.parse(text).forward_kinematics(joints)
    assert set(by_oracle) == set(robot.source.urdf.link_names)
    for link, T in by_oracle.items():
        np.testing.assert_allclose(poses[link].matrix, T, atol=ATOL, err_msg=link)
    return by_oracle


# --------------------------------------------------------------------------- racecar

RACECAR = """<?xml version="1.0"?>
<robot name="racecar">
  <link name="base_link">
    <visual>
      <geometry><mesh filename="meshes/chassis_differential.STL" scale="1 1 1 1"/></geometry>
    </visual>
    <collision><geometry><box size="0.5 0.3 0.1"/></geometry></collision>
  </link>
  <link name="left_steering_hinge"/>
  <link name="left_front_wheel"/>
  <joint name="left_steering_hinge_joint" type="revolute">
    <parent link="base_link"/>
    <child link="left_steering_hinge"/>
    <origin xyz="0.325 0.1 0.05" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0" upper="1.0" effort="10" velocity="100"/>
  </joint>
  <joint name="left_front_wheel_joint" type="continuous">
    <parent link="left_steering_hinge"/>
    <child link="left_front_wheel"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 -1"/>
  </joint>
</robot>
"""


def test_racecar_visual_mesh_with_four_scale_numbers_is_dropped_with_a_warning() -> None:
    r = read_urdf(RACECAR)
    assert r.warnings == (
        '<string>:5: link "base_link" <visual>: <mesh scale="1 1 1 1">: expected 3 numbers, '
        'got 4 (for example scale="0 0 0"); this <visual> (line 4) is dropped '
        "(kinematics are unaffected)",
    )
    base = r.link("base_link")
    assert base.visuals == () and base.dropped_visuals == (4,)
    assert [c.kind for c in base.collisions] == ["box"]  # the rest of the link is kept
    steer, spin = 0.5, 0.3
    poses = agree(RACECAR, {"left_steering_hinge_joint": steer, "left_front_wheel_joint": spin})
    hinge = pose(rz(steer), (0.325, 0.1, 0.05))  # by hand: origin then Rz(steer)
    np.testing.assert_allclose(poses["left_steering_hinge"], hinge, atol=ATOL)
    # the wheel: Rz(steer) Rx(pi/2) R(-z, spin) = Rz(steer) Rx(pi/2) Rz(-spin), same point
    wheel = pose(rz(steer) @ rx(math.pi / 2) @ rz(-spin), (0.325, 0.1, 0.05))
    np.testing.assert_allclose(poses["left_front_wheel"], wheel, atol=ATOL)


# --------------------------------------------------------------------------- cube


CUBE_NO_ROTATION = """<?xml version="1.0"?>
<robot name="cube">
  <link name="world"/>
  <link name="x_slider"/>
  <link name="cube"/>
  <joint name="x_joint" type="prismatic">
    <parent link="world"/>
    <child link="x_slider"/>
    <axis xyz="1 0 0"/>
    <limit lower="1" upper="-1" effort="1000" velocity="10"/>
  </joint>
  <joint name="y_joint" type="prismatic">
    <parent link="x_slider"/>
    <child link="cube"/>
    <origin xyz="0 0 0.5"/>
    <axis xyz="0 1 0"/>
    <limit lower="1" upper="-1" effort="1000" velocity="10"/>
  </joint>
</robot>
"""


def test_cube_lower_above_upper_means_no_limit() -> None:
    r = read_urdf(CUBE_NO_ROTATION)
    assert [(j.lower, j.upper) for j in r.joints] == [(None, None), (None, None)]
    assert r.warnings == tuple(
        f'<string>:{line}: joint "{name}": <limit lower="1" upper="-1">: lower is above upper; '
        "read as no position limit (PyBullet's convention), so joint values are not checked; "
        "give lower <= upper to limit it"
        for line, name in ((10, "x_joint"), (17, "y_joint"))
    )
    robot = kc.load(CUBE_NO_ROTATION)
    assert robot.layout.limits == {
        "x_joint": (-math.inf, math.inf),
        "y_joint": (-math.inf, math.inf),
    }
    # 7 m and -3 m: outside both [1, -1] readings, checked (check_limits defaults to True)
    poses = agree(CUBE_NO_ROTATION, {"x_joint": 7.0, "y_joint": -3.0})
    np.testing.assert_allclose(poses["cube"], pose(np.eye(3), (7.0, -3.0, 0.5)), atol=ATOL)


# --------------------------------------------------------------------------- diff ring


DIFF_RING = """  \n\t\n<?xml version="1.0" ?>
<robot name="diff_ring">
  <link name="ring"/>
  <link name="spoke"/>
  <joint name="hub" type="continuous">
    <parent link="ring"/>
    <child link="spoke"/>
    <origin xyz="0 0 0.2"/>
    <axis xyz="0 0 1"/>
  </joint>
</robot>
"""


@pytest.mark.parametrize("as_file", [False, True])
def test_whitespace_before_the_xml_declaration_is_accepted(
    as_file: bool, tmp_path: pathlib.Path
) -> None:
    source: str | pathlib.Path = DIFF_RING
    where = "<string>"
    if as_file:
        source = tmp_path / "diff_ring.urdf"
        source.write_text(DIFF_RING)
        where = str(source)
    r = read_urdf(source)
    assert r.warnings == (
        f"{where}:3: whitespace before the <?xml ...?> declaration (not well-formed XML, which "
        "TinyXML2, and so Pinocchio, accepts); read as if the declaration came first",
    )
    assert r.joint("hub").line == 7  # lines are counted in the file as it is
    assert r.text == DIFF_RING  # and the text is kept as it was read
    poses = agree(source, {"hub": 2.0})
    np.testing.assert_allclose(poses["spoke"], pose(rz(2.0), (0.0, 0.0, 0.2)), atol=ATOL)


def test_line_numbers_after_leading_whitespace_stay_those_of_the_file() -> None:
    text = DIFF_RING.replace('<origin xyz="0 0 0.2"/>', '<origin xyz="0 0 zero"/>')
    with pytest.raises(URDFError, match=r'^<string>:10: joint "hub": <origin xyz="0 0 zero">'):
        read_urdf(text)


# --------------------------------------------------------------------------- quadruped


MINITAUR = """<?xml version="1.0"?>
<robot name="minitaur">
  <link name="base_chassis_link"/>
  <link name="motor_front_leftL_link"/>
  <link name="lower_leg_front_leftL_link"/>
  <joint name="motor_front_leftL_joint" type="revolute">
    <parent link="base_chassis_link"/>
    <child link="motor_front_leftL_link"/>
    <origin xyz="0.21 0.25 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="3.5" velocity="16"/>
  </joint>
  <joint name="knee_front_leftL_link" type="revolute">
    <parent link="motor_front_leftL_link"/>
    <child link="lower_leg_front_leftL_link"/>
    <origin xyz="0 0.0 -0.1"/>
    <axis xyz="0 1 0"/>
    <limit effort="3.5" velocity="16" upper="0.5"/>
  </joint>
</robot>
"""


def test_revolute_limit_without_lower_and_upper_is_unlimited() -> None:
    """PyBullet reads a missing lower/upper as 0/-1, i.e. lower > upper: no limit;
    yourdfpy leaves both None (no limit). kinechain reads no limit too, with a warning
    (the URDF default 0, 0, which urdfdom stores, would lock the joint at 0). One missing
    bound keeps the URDF default 0 for that side, as urdfdom and PyBullet's lower do."""
    r = read_urdf(MINITAUR)
    motor, knee = r.joints
    assert (motor.lower, motor.upper) == (None, None)
    assert (knee.lower, knee.upper) == (0.0, 0.5)
    assert r.warnings == (
        '<string>:11: joint "motor_front_leftL_joint": <limit> has neither lower nor upper; '
        "read as no position limit (as PyBullet and yourdfpy do; the URDF default 0, 0 would "
        'lock the joint), so joint values are not checked; give lower="..." upper="..." to '
        "limit it",
    )
    robot = kc.load(MINITAUR)
    assert robot.layout.limits["motor_front_leftL_joint"] == (-math.inf, math.inf)
    assert robot.layout.limits["knee_front_leftL_link"] == (0.0, 0.5)
    a, b = 2.5, 0.25
    poses = agree(MINITAUR, {"motor_front_leftL_joint": a, "knee_front_leftL_link": b})
    # by hand: about y, Ry(a) Ry(b) = Ry(a + b); the knee sits 0.1 m down the motor's -z
    knee_origin = (0.21 - 0.1 * math.sin(a), 0.25, -0.1 * math.cos(a))  # Ry(a) (0, 0, -0.1)
    np.testing.assert_allclose(
        poses["lower_leg_front_leftL_link"], pose(ry(a + b), knee_origin), atol=ATOL
    )
    with pytest.raises(kc.JointLimitError):
        robot.fk({"motor_front_leftL_joint": a, "knee_front_leftL_link": 0.7})  # above 0.5


# --------------------------------------------------------------------------- xacro signs


def test_xacro_in_a_mesh_filename_loads_with_a_warning() -> None:
    text = RACECAR.replace(
        'filename="meshes/chassis_differential.STL" scale="1 1 1 1"',
        'filename="$(find racecar)/meshes/chassis.STL"',
    )
    r = read_urdf(text)
    assert r.warnings == (
        '<string>:5: the file looks like unexpanded xacro (<mesh filename="$(find racecar)/'
        'meshes/chassis.STL">); expand it first: kc.load("robot.urdf.xacro", xacro_args={...}), '
        "or run xacro on it",
    )


# --------------------------------------------------------------------------- still strict


STRICT = {
    "rpy with 4 numbers": (
        RACECAR.replace('rpy="1.5707963267948966 0 0"', 'rpy="1.5707963267948966 0 0 0"'),
        '<string>:21: joint "left_front_wheel_joint": <origin rpy="1.5707963267948966 0 0 0">: '
        "expected 3 numbers, got 4",
        "rpy",
    ),
    "xacro in an origin": (
        RACECAR.replace('xyz="0.325 0.1 0.05"', 'xyz="${wheelbase/2} 0.1 0.05"'),
        '<string>:14: joint "left_steering_hinge_joint": <origin xyz="${wheelbase/2} 0.1 0.05">: '
        'unexpanded xacro expression; expand it first: kc.load("robot.urdf.xacro", '
        "xacro_args={...}), or run xacro on it",
        "${wheelbase/2}",
    ),
    "missing mimic leader": (
        RACECAR.replace(
            '<axis xyz="0 0 -1"/>', '<axis xyz="0 0 -1"/><mimic joint="right_steering_joint"/>'
        ),
        '<string>:18: joint "left_front_wheel_joint": mimics joint "right_steering_joint", '
        "which does not exist",
        "right_steering_joint",
    ),
    "text after </robot>": (
        RACECAR + "trailing text\n",
        "<string>:25: not well-formed XML: junk after document element",
        "well-formed",
    ),
    "non-URDF joint type": (
        RACECAR.replace('type="continuous"', 'type="spherical"'),
        '<string>:18: joint "left_front_wheel_joint": type "spherical" is not a URDF joint type',
        "spherical",
    ),
}


@pytest.mark.parametrize("case", STRICT)
def test_ambiguous_kinematics_stay_errors_in_both_readers(case: str) -> None:
    text, message, in_oracle = STRICT[case]
    with pytest.raises(URDFError) as info:
        read_urdf(text)
    assert str(info.value).startswith(message), str(info.value)
    with pytest.raises(URDFError) as info:
        oracle.parse(text)
    assert in_oracle in str(info.value), str(info.value)


def test_xacro_hint_is_added_to_other_errors_of_a_xacro_file() -> None:
    text = RACECAR.replace('<link name="left_front_wheel"/>', "").replace(
        'filename="meshes/chassis_differential.STL"', 'filename="$(find racecar)/chassis.STL"'
    )
    with pytest.raises(URDFError) as info:
        read_urdf(text)
    message = str(info.value)
    assert 'child link "left_front_wheel" does not exist' in message
    assert message.endswith(
        '(the file looks like unexpanded xacro: <mesh filename="$(find racecar)/chassis.STL"> on '
        'line 5; expand it first: kc.load("robot.urdf.xacro", xacro_args={...}), or run xacro '
        "on it)"
    )
