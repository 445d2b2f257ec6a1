"""Robot files as found: a misspelt number's message points at the character (pybullet's
biped2d_pybullet.urdf writes ``-1.57.``, bike.urdf ``"0.07, 0, -0.69"``), and a mimic whose
follower values overflow (``multiplier="1e308" offset="1e308"``) is refused at load."""

from __future__ import annotations

import math

import numpy as np
import pytest

import kinechain as kc
from kinechain.constants import MAX_MAGNITUDE
from kinechain.errors import URDFError


def _fixed(origin: str) -> str:
    return (
        '<robot name="r"><link name="a"/><link name="b"/>\n<joint name="j" type="fixed">'
        f'<parent link="a"/><child link="b"/><origin {origin}/></joint></robot>'
    )


@pytest.mark.parametrize(
    ("origin", "message"),
    [
        (  # biped2d_pybullet.urdf: a second decimal point
            'rpy="0 0 -1.57."',
            '<string>:2: joint "j": <origin rpy="0 0 -1.57.">: "-1.57." is not a number: "." '
            "at column 10 of the value is not part of a number",
        ),
        (  # bike.urdf: numbers separated by commas
            'xyz="0.07, 0, -0.69"',
            '<string>:2: joint "j": <origin xyz="0.07, 0, -0.69">: "0.07," is not a number: '
            '"," at column 5 of the value is not part of a number; separate the numbers with '
            "spaces, not commas",
        ),
        (
            'xyz="0,0,1"',
            '<string>:2: joint "j": <origin xyz="0,0,1">: expected 3 numbers, got 1 (for '
            'example xyz="0 0 0"); separate the numbers with spaces, not commas',
        ),
        (
            'xyz="1 2e 3"',
            '<string>:2: joint "j": <origin xyz="1 2e 3">: "2e" is not a number: "e" at '
            "column 4 of the value is not part of a number",
        ),
    ],
)
def test_a_misspelt_number_is_refused_pointing_at_the_character(origin, message):
    with pytest.raises(URDFError) as info:
        kc.load(_fixed(origin))
    assert str(info.value) == message
    # the column names the character itself
    raw = origin.split('"')[1]
    if "column" in message:
        column = int(message.split("at column ")[1].split()[0])
        assert f'"{raw[column - 1]}" at column {column}' in message


def _mimic(multiplier: str, offset: str, lower: str = "-1", upper: str = "1") -> str:
    return f"""<robot name="m"><link name="a"/><link name="b"/><link name="c"/>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="{lower}" upper="{upper}" effort="1" velocity="1"/></joint>
  <joint name="f" type="prismatic"><parent link="b"/><child link="c"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
    <mimic joint="j" multiplier="{multiplier}" offset="{offset}"/></joint>
</robot>"""


def test_a_mimic_whose_follower_overflows_is_refused_at_load():
    assert MAX_MAGNITUDE == 1e100
    with pytest.raises(URDFError) as info:
        kc.load(_mimic("1e308", "1e308"))
    assert str(info.value) == (
        '<string>:4: joint "f": <mimic multiplier="1e+308"> is beyond MAX_MAGNITUDE = 1e+100; '
        "the follower's values (multiplier x leader + offset) would overflow forward kinematics"
    )
    with pytest.raises(URDFError, match=r'joint "f": <mimic offset="1e\+308"> is beyond'):
        kc.load(_mimic("1", "1e308"))
    # each within the bound, but together beyond it over the leader's limits
    with pytest.raises(URDFError) as info:
        kc.load(_mimic("1e60", "0", lower="-1e50"))
    assert str(info.value) == (
        '<string>:4: joint "f": <mimic multiplier="1e+60" offset="0">: over the limits '
        '[-1e+50, 1] of "j" the follower\'s value (multiplier x leader + offset) reaches '
        "1e+110, beyond MAX_MAGNITUDE = 1e+100; forward kinematics would overflow"
    )


def test_a_mimic_at_the_bound_loads_and_its_poses_are_finite_and_by_hand():
    robot = kc.load(_mimic("5e99", "5e99"))  # |5e99 x 1 + 5e99| = 1e100: at the bound
    for q in ({"j": 1.0}, {"j": -1.0}, {"j": 0.0}):
        T = np.asarray(robot.fk(q, check_limits=False)["c"])
        assert np.isfinite(T).all()
    batch = robot.fk_batch(np.array([[1.0], [0.25]]), check_limits=False)
    assert np.isfinite(np.asarray(batch)).all()
    assert np.isfinite(robot.jacobian("c", {"j": 0.25}, check_limits=False).matrix).all()
    # a plain mimic: f = 2 j + 0.1 slides along b's x, which turns with j about z
    gentle = kc.load(_mimic("2", "0.1"))
    t = np.asarray(gentle.fk({"j": 0.3})["c"])[:3, 3]
    f = 2 * 0.3 + 0.1
    np.testing.assert_allclose(t, [f * math.cos(0.3), f * math.sin(0.3), 0.0], atol=1e-15)
