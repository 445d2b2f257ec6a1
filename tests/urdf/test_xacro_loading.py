"""xacro through kc.load and the CLI: a xacro file named .urdf is refused unless expansion
is asked for, boolean arguments arrive as xacro's "true"/"false", and an argument no file
knows is a KinechainWarning as well as a line of ``.warnings``."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

import kinechain as kc
from kinechain.cli import main
from kinechain.errors import KinechainWarning, XacroError
from kinechain.urdf import read_urdf
from kinechain.urdf.xacro_files import expand_xacro, expand_xacro_detailed

pytest.importorskip("xacro")

DATA = Path(__file__).parent / "data" / "xacro"
TWOLINK = DATA / "twolink_description" / "urdf" / "twolink.urdf"
DEMO_PKG = DATA / "demo_description"
DEMO = DEMO_PKG / "urdf" / "arm.urdf.xacro"
PKGS = {"demo_description": DEMO_PKG}
NS = 'xmlns:xacro="http://www.ros.org/wiki/xacro"'


def _tip(q1: float, q2: float) -> np.ndarray:
    """tl_link2 in world by hand: up 0.1, Rz(q1), then 0.5 along x, Rz(q2)."""
    T = np.eye(4)
    T[:3, 3] = [0.5 * math.cos(q1), 0.5 * math.sin(q1), 0.1]
    c, s = math.cos(q1 + q2), math.sin(q1 + q2)
    T[:2, :2] = [[c, -s], [s, c]]
    return T


# --------------------------------------------------------------------------- xacro named .urdf


def test_a_xacro_file_named_urdf_is_refused_not_loaded_as_an_empty_robot():
    assert read_urdf(TWOLINK).link_names == ("world",)  # what it read as before: no joint
    with pytest.raises(XacroError) as info:
        kc.load(TWOLINK)
    assert str(info.value) == (
        f'{TWOLINK}:6: the file holds unexpanded xacro (<xacro:arg name="arm_id" '
        'default="tl"/>) but is not named .xacro, and expanding xacro runs the file\'s code; '
        "if you trust it, pass xacro_args={} (or its arguments) to expand it"
    )
    with pytest.raises(XacroError, match=r"^<string>:1: the file holds unexpanded xacro"):
        kc.load(f'<robot name="t" {NS}><link name="${{n}}"/></robot>')


def test_substitutions_in_elements_kinechain_does_not_read_do_not_refuse_a_urdf():
    # Real URDFs keep $(...) in simulator plugin settings; kinechain reads neither <gazebo>
    # nor <transmission>, so only a sign in what it reads (or a <xacro:...> element) refuses.
    body = (
        '<link name="a"/><link name="b"/>'
        '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
        '<origin xyz="0 0 0.25"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
    )
    plugin = (
        '<gazebo reference="b"/><gazebo><plugin name="p" filename="libp.so">'
        "<ns>$(arg ns)</ns><yaml>${prefix}</yaml></plugin></gazebo>"
        '<transmission name="t"><param>$(find pkg)</param></transmission>'
    )
    robot = kc.load(f'<robot name="t">{body}{plugin}</robot>')
    assert robot.joint_names == ("j",)
    assert np.allclose(robot.fk({"j": 0.0})["b"].translation, [0.0, 0.0, 0.25], atol=0)
    mesh = '<link name="a"><visual><geometry><mesh filename="$(find pkg)/a.stl"/></geometry>'
    in_a_mesh = body.replace('<link name="a"/>', mesh + "</visual></link>") + plugin
    an_element = body + plugin + '<gazebo><xacro:if value="1"/></gazebo>'
    for text in (in_a_mesh, an_element):
        with pytest.raises(XacroError, match="holds unexpanded xacro"):
            kc.load(f'<robot name="t" {NS}>{text}</robot>')


def test_a_xacro_file_named_urdf_expands_when_asked():
    robot = kc.load(TWOLINK, xacro_args={})
    assert robot.joint_names == ("tl_joint1", "tl_joint2")
    for q1, q2 in [(0.0, 0.0), (0.3, -0.7), (-0.9, 0.4)]:
        T = robot.fk({"tl_joint1": q1, "tl_joint2": q2})["tl_link2"]
        np.testing.assert_allclose(T.matrix, _tip(q1, q2), rtol=0, atol=1e-12)
    assert kc.load(TWOLINK, xacro_args={"arm_id": "r"}).joint_names == ("r_joint1", "r_joint2")


def test_the_cli_refuses_it_naming_xacro_and_expands_it_with_the_flag(capsys):
    assert main(["fk", str(TWOLINK)]) == 2
    assert (
        capsys.readouterr()
        .err.strip()
        .endswith("if you trust it, pass --xacro (or --xacro-arg NAME=VALUE) to expand it")
    )
    argv = ["lookup", str(TWOLINK), "world", "tl_link2", "--xacro", "--json"]
    assert main([*argv, "--joint", "tl_joint1=0.3", "--joint", "tl_joint2=0.4"]) == 0
    out = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(out["translation"], _tip(0.3, 0.4)[:3, 3], atol=1e-15)


# --------------------------------------------------------------------------- boolean arguments


def test_boolean_arguments_arrive_as_xacro_s_true_and_false(tmp_path):
    path = tmp_path / "flag.urdf.xacro"
    path.write_text(
        f'<robot name="f" {NS}><xacro:arg name="flag" default="unset"/>'
        '<link name="flag_$(arg flag)"/>'
        "<xacro:if value=\"${'$(arg flag)' == 'true'}\"><link name=\"on\"/>"
        '<joint name="j" type="fixed"><parent link="flag_$(arg flag)"/><child link="on"/>'
        "</joint></xacro:if></robot>"
    )
    # the link name is the very string that arrived; the condition holds for "true" only
    assert read_urdf(expand_xacro(path, {"flag": True})).link_names == ("flag_true", "on")
    assert read_urdf(expand_xacro(path, {"flag": False})).link_names == ("flag_false",)
    assert read_urdf(expand_xacro(path, {"flag": "True"})).link_names == ("flag_True",)


# --------------------------------------------------------------------------- warnings


def test_a_misspelt_argument_is_a_kinechain_warning_once():
    message = f'{DEMO.absolute()}: xacro: argument "prefx" is declared by no <xacro:arg>'
    with pytest.warns(KinechainWarning) as record:
        exp = expand_xacro_detailed(DEMO, {"prefx": "a_"}, PKGS)
    assert [str(w.message) for w in record] == list(exp.warnings)
    assert exp.warnings[0].startswith(message)
    assert record[0].filename == __file__  # attributed to the caller
    with pytest.warns(KinechainWarning, match='argument "prefx"'):
        expand_xacro(DEMO, {"prefx": "a_"}, PKGS)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot = kc.load(DEMO, xacro_args={"prefx": "a_"}, package_dirs=PKGS)
    mine = [str(w.message) for w in caught if issubclass(w.category, KinechainWarning)]
    assert mine == [w for w in robot.warnings if w.startswith(message)]  # once, not twice
    assert len(mine) == 1
