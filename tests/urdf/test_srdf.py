"""SRDF named states: read, merged, found beside registry URDFs, checked against peers.

Peers: the SRDF text parsed here with a regular expression (no XML parser), and
Pinocchio's own SRDF reader (``pinocchio.loadReferenceConfigurations``).
"""

from __future__ import annotations

import math
import pickle
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import kinechain as kc
from kinechain.errors import ConfigurationError, JointLimitError, KinechainError, URDFError
from kinechain.robot.registry import erd_robots_dir, registry
from kinechain.urdf.srdf import find_srdf, read_srdf
from kinechain.urdf.srdf_states import (
    SRDF_LIMIT_SLACK,
    base_pose,
    get_named_configuration,
    named_configurations,
    robot_named_configurations,
)

ERD = erd_robots_dir()
TALOS_SRDF = ERD / "talos_data" / "srdf" / "talos.srdf"
_STATE_RE = re.compile(r"<group_state\b([^>]*)>(.*?)</group_state>", re.S)
_ATTR_RE = r'{}\s*=\s*"([^"]*)"'


def _regex_states(text: str) -> dict[str, dict[str, str]]:
    """State name -> joint -> raw value string, by regular expressions over the text."""
    text = re.sub(r"<!--.*?-->", "", text, flags=re.S)
    out: dict[str, dict[str, str]] = {}
    for attrs, body in _STATE_RE.findall(text):
        name = re.search(_ATTR_RE.format("name"), attrs).group(1)
        joints = out.setdefault(name, {})
        for j in re.findall(r"<joint\b[^>]*>", body):
            joints[re.search(_ATTR_RE.format("name"), j).group(1)] = re.search(
                _ATTR_RE.format("value"), j
            ).group(1)
    return out


def _registry_srdfs() -> list[tuple[str, Path]]:
    return [(n, p) for n, e in registry().items() if (p := find_srdf(e.urdf)) is not None]


def _load(name: str) -> kc.Robot | None:
    try:
        return kc.load(name)
    except KinechainError:  # a registry URDF kinechain refuses (not this module's concern)
        return None


# --------------------------------------------------------------------------- registry


def test_every_erd_srdf_reads_with_the_states_its_text_holds():
    files = sorted(ERD.glob("*/srdf/*.srdf"))
    assert len(files) == 38  # the count of robots that ship an SRDF
    total = 0
    for f in files:
        srdf = read_srdf(f)
        expected = _regex_states(f.read_text())
        assert list(srdf.group_states) == list(expected), f
        for state, joints in expected.items():
            scalar = {j: float(v) for j, v in joints.items() if len(v.split()) == 1}
            multi = {j: tuple(map(float, v.split())) for j, v in joints.items() if " " in v.strip()}
            assert dict(srdf.group_states[state]) == scalar, (f, state)
            assert dict(srdf.base_states.get(state, {})) == multi, (f, state)
        total += len(srdf.group_states)
    assert total == 42  # group_state names over the 38 files


def test_registry_robots_find_their_srdf():
    found = dict(_registry_srdfs())
    rel = {n: str(p.relative_to(ERD)) for n, p in found.items()}
    assert rel["talos"] == "talos_data/srdf/talos.srdf"  # the only SRDF of talos_data
    assert rel["talos_full"] == "talos_data/srdf/talos.srdf"
    assert rel["ur5"] == "ur_description/srdf/ur5.srdf"  # ur5_robot.urdf: stem prefix
    assert rel["ur5_limited"] == "ur_description/srdf/ur5_joint_limited_robot.srdf"  # stem
    assert rel["anymal_kinova"] == "anymal_b_simple_description/srdf/anymal-kinova.srdf"
    assert rel["solo12"] == "solo_description/srdf/solo.srdf"
    assert rel["hyq"] == "hyq_description/srdf/hyq.srdf"  # hyq_no_sensors.urdf
    assert "ur3" not in found  # four SRDFs in ur_description, none for ur3_robot
    assert "tiago" not in found  # no srdf/ folder
    assert len(found) >= 40


def test_every_registry_state_validates_or_warns():
    checked = 0
    for name, path in _registry_srdfs():
        robot = _load(name)
        if robot is None:
            continue
        confs, warnings = robot_named_configurations(robot, read_srdf(path))
        for state, values in confs.items():
            assert set(values) <= set(robot.joint_names)
            limit_warned = any(f'state "{state}": joint' in w and "limits" in w for w in warnings)
            try:
                robot.values(values)
            except JointLimitError:
                assert limit_warned, (name, state)
            else:
                assert not limit_warned, (name, state)
            checked += 1
    assert checked >= 40


def test_kinova_arm_up_is_outside_its_limits_a_warning_not_a_clamp():
    robot = kc.load("kinova")
    srdf = read_srdf(find_srdf(robot.source.entry.urdf))
    confs, warnings = named_configurations(srdf, robot.joint_names, limits=robot.layout.limits)
    assert confs["arm_up"]["j2s6s200_joint_3"] == -1.5707  # kept as written
    (w,) = warnings
    assert 'kinova.srdf:19: state "arm_up": joint "j2s6s200_joint_3" = -1.5707' in w
    assert "outside its limits" in w and "check_limits=False" in w
    with pytest.raises(JointLimitError, match="j2s6s200_joint_3"):
        robot.values(confs["arm_up"])
    robot.values(confs["arm_up"], check_limits=False)


def test_states_agree_with_pinocchios_srdf_reader():
    compared = 0
    for name, path in _registry_srdfs():
        robot = _load(name)
        if robot is None:
            continue
        srdf = read_srdf(path)
        confs, _ = named_configurations(srdf, robot.joint_names, robot.layout.mimic_joint_names)
        model = pin.Model(robot.layout.model)
        pin.loadReferenceConfigurations(model, str(path), False)
        # Pinocchio (built without mimics) leaves mimic followers where the SRDF puts
        # them; kinechain derives them from their leader: compare independent joints.
        idx = [i for n in robot.joint_names for i in _q_indices(model, n)]
        if robot.layout.floating_base:
            idx = list(range(7)) + idx
        for state, values in confs.items():
            q_pin = np.asarray(model.referenceConfigurations[state])
            T = base_pose(srdf, state) if robot.layout.floating_base else None
            q = robot.q(values, base_pose=T, check_limits=False)
            np.testing.assert_allclose(q[idx], q_pin[idx], rtol=0, atol=1e-12)
            compared += 1
    assert compared >= 40


def _q_indices(model: pin.Model, joint: str) -> range:
    j = model.joints[model.getJointId(joint)]
    return range(j.idx_q, j.idx_q + j.nq)


def test_talos_half_sitting_matches_the_srdf_text():
    text = TALOS_SRDF.read_text()
    block = re.search(r'<group_state name="half_sitting".*?</group_state>', text, re.S).group(0)
    pairs = re.findall(r'<joint name="([^"]+)" value="([^"]+)"', block)
    assert len(pairs) == 31
    expected = {j: float(v) for j, v in pairs if j != "root_joint"}
    assert expected["leg_left_4_joint"] == 0.859395  # spot-check the regex itself
    robot = kc.load("talos")
    srdf = read_srdf(find_srdf(robot.source.entry.urdf))
    confs, warnings = robot_named_configurations(robot, srdf)
    assert warnings == ()
    assert confs["half_sitting"] == expected
    assert srdf.state_groups["half_sitting"] == ("all",)
    assert srdf.base_states["half_sitting"]["root_joint"] == (0, 0, 1.01927, 0, 0, 0, 1)
    T = base_pose(srdf, "half_sitting")
    np.testing.assert_array_equal(T[:3, 3], [0, 0, 1.01927])
    np.testing.assert_array_equal(T[:3, :3], np.eye(3))
    robot.values(confs["half_sitting"])  # within Talos's limits


def test_unknown_state_name_suggests_the_nearest():
    confs = {"half_sitting": {}, "standing": {}}
    with pytest.raises(ConfigurationError, match='did you mean "half_sitting"'):
        get_named_configuration(confs, "half_siting", "talos")
    with pytest.raises(ConfigurationError, match="talos has no named configurations"):
        get_named_configuration({}, "half_sitting", "talos")
    assert get_named_configuration(confs, "standing", "talos") == {}


# --------------------------------------------------------------------------- semantics

_TWO_GROUPS = """<?xml version="1.0"?>
<robot name="two">
  <group name="left"><joint name="a"/></group>
  <group_state name="tuck" group="left">
    <joint name="a" value="0.5"/>
    <joint name="c" value="0.25"/>
  </group_state>
  <group_state group="right" name="tuck">
    <joint name="b" value="-1e-1"/>
    <joint name="c" value="0.75"/>
  </group_state>
  <group_state name="home">
    <joint name="root_joint" value="1 2 3 0 0 0.7071067811865476 0.7071067811865476"/>
  </group_state>
  <disable_collisions link1="x" link2="y" reason="Never"/>
</robot>
"""


def test_states_of_one_name_merge_later_wins_with_a_warning():
    srdf = read_srdf(_TWO_GROUPS)
    assert list(srdf.group_states) == ["tuck", "home"]
    assert dict(srdf.group_states["tuck"]) == {"a": 0.5, "b": -0.1, "c": 0.75}
    assert srdf.state_groups == {"tuck": ("left", "right"), "home": ()}
    (w,) = srdf.warnings
    assert w.startswith('<string>:10: state "tuck" sets joint "c" to 0.75 after line 6 set 0.25')
    assert srdf.group_states["home"] == {}
    assert srdf.lines == {"tuck": 4, "home": 12}


def test_base_pose_of_a_rotated_base():
    srdf = read_srdf(_TWO_GROUPS)
    T = base_pose(srdf, "home")
    # 90 degrees about z: x -> y, y -> -x
    np.testing.assert_allclose(
        T, [[0, -1, 0, 1], [1, 0, 0, 2], [0, 0, 1, 3], [0, 0, 0, 1]], atol=1e-15
    )
    assert base_pose(srdf, "tuck") is None
    assert not T.flags.writeable


def test_base_pose_refuses_a_non_unit_quaternion_and_a_wrong_length():
    bad = _TWO_GROUPS.replace("0.7071067811865476 0.7071067811865476", "0 2")
    with pytest.raises(
        URDFError, match=r"<string>:13: state \"home\", joint \"root_joint\".*norm 2"
    ):
        base_pose(read_srdf(bad), "home")
    short = _TWO_GROUPS.replace("1 2 3 0 0 0.7071067811865476 0.7071067811865476", "1 2 3")
    with pytest.raises(URDFError, match="3 values; a floating base takes 7"):
        base_pose(read_srdf(short), "home")


def test_named_configurations_keeps_independent_joints_and_reports_the_rest():
    srdf = read_srdf(_TWO_GROUPS)
    confs, warnings = named_configurations(
        srdf,
        ["a"],
        {"b": ("a", 2.0, 0.0)},  # b = 2 a = 1.0, the SRDF says -0.1
        limits={"a": (-0.4, 0.4)},
        robot_name="two",
    )
    assert confs == {"tuck": {"a": 0.5}, "home": {}}
    assert len(warnings) == 4
    assert warnings[0] == srdf.warnings[0]
    assert (
        '<string>:5: state "tuck": joint "a" = 0.5 is outside its limits [-0.4, 0.4]'
        in (warnings[1])
    )
    assert 'joint "b" is a mimic joint; its value -0.1 is ignored' in warnings[2]
    assert '<string>:10: state "tuck": Joint "c" is not a joint of two' in warnings[3]


def test_a_consistent_mimic_value_and_a_value_at_the_limit_draw_no_warning():
    srdf = read_srdf(
        _TWO_GROUPS.replace('"-1e-1"', '"1.0"').replace(
            'name="c" value="0.75"', 'name="a" value="0.5"'
        )
    )
    confs, warnings = named_configurations(
        srdf, ["a", "c"], {"b": ("a", 2.0, 0.0)}, limits={"a": (0.0, 0.5 - SRDF_LIMIT_SLACK / 2)}
    )
    assert warnings == ()
    assert confs["tuck"] == {"a": 0.5, "c": 0.25}


def test_a_state_setting_none_of_the_robots_joints_is_left_out():
    srdf = read_srdf(_TWO_GROUPS)
    confs, warnings = named_configurations(srdf, ["x"], fixed_joints=["c"], robot_name="other")
    assert confs == {"home": {}}  # home sets only the base: kept
    assert len(warnings) == 4
    assert "2 of its 3 joints are not joints of other and are ignored: [a, b]" in warnings[1]
    assert "gives a fixed joint of other a value, ignored: [c]" in warnings[2]
    assert warnings[3] == (
        '<string>:4: state "tuck" sets none of the independent joints of other, so it is left '
        "out (is the SRDF for another robot?)"
    )


def test_srdf_pickles_and_is_frozen():
    srdf = read_srdf(_TWO_GROUPS)
    again = pickle.loads(pickle.dumps(srdf))
    assert again == srdf
    with pytest.raises(TypeError):
        srdf.group_states["tuck"]["a"] = 1.0  # type: ignore[index]
    with pytest.raises(AttributeError):
        srdf.robot = "x"  # type: ignore[misc]


# --------------------------------------------------------------------------- errors


_P = pytest.param
_R = '<robot name="r">'


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        _P(_R + '<group_state name="s"><joint name="j" value="1"/>', "not well-formed", id="xml"),
        _P(
            _R + '\n<group_state name="s"><joint name="j" value="abc"/></group_state></robot>',
            '<string>:2: state "s", joint "j": value="abc" is not a list of numbers',
            id="not-a-number",
        ),
        _P(
            _R + '<group_state name="s"><joint name="j" value="nan"/></group_state></robot>',
            "is not a list of numbers",
            id="nan",
        ),
        _P(
            _R + '<group_state name="s"><joint name="j" value="1e400"/></group_state></robot>',
            "values must be finite",
            id="overflow",
        ),
        _P(
            _R + '<group_state name="s"><joint name="j"/></group_state></robot>',
            '<joint> has no value; expected value="0.5"',
            id="no-value",
        ),
        _P(
            _R + '<group_state name="s"><joint value="1"/></group_state></robot>',
            '<string>:1: state "s": <joint> has no name',
            id="joint-no-name",
        ),
        _P(
            _R + '<group_state group="g"/></robot>', "<group_state> has no name", id="state-no-name"
        ),
        _P("<srdf/>", "the root element is <srdf>, not <robot>", id="not-robot"),
        _P(
            '<!DOCTYPE r [<!ENTITY a "aaaa">]><robot name="r"/>',
            'declares the XML entity "a"',
            id="entity",
        ),
    ],
)
def test_malformed_srdf_is_a_urdf_error_with_file_and_line(text, fragment):
    with pytest.raises(URDFError) as info:
        read_srdf(text)
    assert fragment in str(info.value)
    assert str(info.value).startswith("<string>:")


def test_missing_srdf_file(tmp_path):
    with pytest.raises(URDFError, match=r'SRDF file ".*nope.srdf" does not exist; pass srdf='):
        read_srdf(tmp_path / "nope.srdf")
    with pytest.raises(URDFError, match="is a directory, not an SRDF file"):
        read_srdf(tmp_path)


def test_srdf_too_large_or_not_utf8(tmp_path, monkeypatch):
    import kinechain.urdf.srdf as srdf_module

    path = tmp_path / "latin1.srdf"
    path.write_bytes('<robot name="caf\xe9"/>'.encode("latin-1"))
    with pytest.raises(URDFError, match=rf"^{path}: the SRDF is not valid UTF-8 text"):
        read_srdf(path)
    monkeypatch.setattr(srdf_module, "MAX_URDF_BYTES", 100)
    with pytest.raises(URDFError, match=r"talos.srdf: \d+ bytes is larger than the limit of 100"):
        read_srdf(TALOS_SRDF)


def test_srdf_error_names_the_file_and_line(tmp_path):
    path = tmp_path / "r.srdf"
    path.write_text(
        '<robot name="r">\n\n<group_state name="s">\n<joint name="j" value="1 x"/>\n</group_state></robot>'
    )
    with pytest.raises(URDFError, match=re.escape(f'{path}:4: state "s", joint "j": value="1 x"')):
        read_srdf(path)


# --------------------------------------------------------------------------- find_srdf


def _touch(path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text('<robot name="r"/>')
    return path


def test_find_srdf_search_order(tmp_path):
    urdf = _touch(tmp_path / "pkg" / "urdf" / "arm_robot.urdf")
    assert find_srdf(urdf) is None  # no srdf/ folder
    only = _touch(tmp_path / "pkg" / "srdf" / "whatever.srdf")
    assert find_srdf(urdf) == only  # the folder's only SRDF
    prefix = _touch(tmp_path / "pkg" / "srdf" / "arm.srdf")
    assert find_srdf(urdf) == prefix  # "arm" + "_robot"
    _touch(tmp_path / "pkg" / "srdf" / "ar.srdf")  # a prefix, but not at a separator
    longer = _touch(tmp_path / "pkg" / "srdf" / "arm_rob.srdf")
    assert find_srdf(urdf) == prefix  # "arm_rob" is not followed by a separator
    assert longer.exists()
    exact = _touch(tmp_path / "pkg" / "srdf" / "arm_robot.srdf")
    assert find_srdf(urdf) == exact
    beside = _touch(tmp_path / "pkg" / "urdf" / "arm_robot.srdf")
    assert find_srdf(urdf) == beside
    xacro = _touch(tmp_path / "pkg" / "urdf" / "arm_robot.urdf.xacro")
    assert find_srdf(xacro) == beside


def test_find_srdf_several_unmatched_is_none(tmp_path):
    urdf = _touch(tmp_path / "pkg" / "robots" / "leg.urdf")
    _touch(tmp_path / "pkg" / "srdf" / "arm.srdf")
    _touch(tmp_path / "pkg" / "srdf" / "hand.srdf")
    assert find_srdf(urdf) is None


def test_slack_matches_the_model():
    from kinechain.robot.model import LIMIT_SLACK

    assert SRDF_LIMIT_SLACK == LIMIT_SLACK
    assert math.isclose(SRDF_LIMIT_SLACK, 1e-9)
