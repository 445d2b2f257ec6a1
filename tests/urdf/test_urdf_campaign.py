"""URDF reading where the campaign found the tests blind: a mimic whose follower leaves
``MAX_MAGNITUDE`` only at its leader's *upper* limit (every other case overflowed at the
lower one, so checking one end passed)."""

from __future__ import annotations

import pytest

import kinechain as kc
from kinechain.constants import MAX_MAGNITUDE
from kinechain.errors import URDFError


def _mimic(multiplier: str, lower: str, upper: str) -> str:
    """A revolute leader ``j`` (limits ``lower``, ``upper`` [rad]) and a prismatic follower
    ``f = multiplier * j`` [m]."""
    return f"""<robot name="m"><link name="a"/><link name="b"/><link name="c"/>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="{lower}" upper="{upper}" effort="1" velocity="1"/></joint>
  <joint name="f" type="prismatic"><parent link="b"/><child link="c"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
    <mimic joint="j" multiplier="{multiplier}" offset="0"/></joint>
</robot>"""


@pytest.mark.parametrize("multiplier", ["1e60", "-1e60"])
def test_a_mimic_overflowing_only_at_the_leaders_upper_limit_is_refused(multiplier):
    """|1e60 x 1e50| = 1e110 > MAX_MAGNITUDE at the upper limit; at the lower limit (-1) the
    follower is only 1e60 in magnitude, well within it."""
    assert MAX_MAGNITUDE == 1e100 and abs(float(multiplier) * -1.0) <= MAX_MAGNITUDE
    with pytest.raises(URDFError) as info:
        kc.load(_mimic(multiplier, "-1", "1e50"))
    assert str(info.value) == (
        f'<string>:4: joint "f": <mimic multiplier="{float(multiplier):g}" offset="0">: over '
        'the limits [-1, 1e+50] of "j" the follower\'s value (multiplier x leader + offset) '
        "reaches 1e+110, beyond MAX_MAGNITUDE = 1e+100; forward kinematics would overflow"
    )


def test_the_same_mimic_within_the_bound_at_both_limits_loads():
    robot = kc.load(_mimic("1e60", "-1", "1e40"))  # reaches 1e100 at the upper limit: at it
    assert robot.joint_names == ("j",)


@pytest.mark.parametrize(
    "where, text, shown, code, at",
    [
        ("joint", 'joint name="j&#10;k"', "'j\\nk'", "000A", 1),  # a forged output line
        ("link", 'link name="a&#x9b;2J"', "'a\\x9b2J'", "009B", 1),  # C1 CSI: a terminal escape
        ("robot", 'robot name="r&#x85;x"', "'r\\x85x'", "0085", 1),  # C1 next line (XML forbids C0)
    ],
    ids=["newline-in-a-joint", "csi-in-a-link", "escape-in-the-robot"],
)
def test_a_name_with_a_control_character_is_refused(where, text, shown, code, at):
    """XML normalises literal line breaks in attributes, but character references survive:
    such names were printed raw by kinechain robots, fk and every other command."""
    urdf = (
        '<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="revolute">'
        '<parent link="a"/><child link="b"/><axis xyz="0 0 1"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
    )
    if where == "link":
        urdf = urdf.replace('link name="a"', text).replace(
            'parent link="a"', 'parent link="a&#x9b;2J"'
        )
    else:
        urdf = urdf.replace(f'{where} name="{"j" if where == "joint" else "r"}"', text)
    with pytest.raises(URDFError) as info:
        kc.load(urdf)
    assert f"name={shown}>: the name holds the control character U+{code} at position {at}" in (
        str(info.value)
    )
