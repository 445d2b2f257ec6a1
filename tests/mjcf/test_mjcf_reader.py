"""kinechain's MJCF reading on its own: what is refused (file, line, element), cameras as
sensors, the path taken, pickling. The poses against MuJoCo are in test_mjcf_mujoco.py."""

from __future__ import annotations

import math
import pickle
from pathlib import Path

import numpy as np
import pytest

import kinechain as kc
from kinechain.errors import MJCFError, MJCFUnsupportedError
from kinechain.mjcf.reader import read_mjcf

MODELS = Path(__file__).parent / "models"


def _model(body: str, extra: str = "", compiler: str = "") -> str:
    return f"<mujoco>{compiler}<worldbody>{body}</worldbody>{extra}</mujoco>"


ARM = '<body name="a"><joint name="j1"/><geom size="0.1"/>{}</body>'

REFUSED = {
    "ball": (
        ARM.format('<body name="b"><joint name="k" type="ball" range="0 60"/></body>'),
        "",
        "a ball joint with a range (a cone on its whole rotation)",
    ),
    "free-inside": (
        ARM.format('<body name="b"><freejoint name="f"/></body>'),
        "",
        "a free joint inside the tree",
    ),
    "free-beside": (
        '<body name="a"><freejoint/><body name="a1"><joint name="ja"/></body></body>'
        '<body name="b"><joint name="jb"/></body>',
        "",
        "free bodies under <worldbody> ('a') beside other bodies, and kinechain cannot tell "
        "which is the robot",
    ),
    "nonlinear": (
        ARM.format('<body name="b"><joint name="k"/></body>'),
        '<equality><joint joint1="k" joint2="j1" polycoef="0 1 0.5 0 0"/></equality>',
        "by a nonlinear polynomial; kinechain's mimic joints are linear",
    ),
    "constant": (
        ARM.format(""),
        '<equality><joint joint1="j1"/></equality>',
        "a joint equality without joint2 holds j1 at a constant",
    ),
    "replicate": (
        '<replicate count="2" offset="0 0.1 0"><body name="r"/></replicate>',
        "",
        "kinechain does not read <replicate>",
    ),
}


@pytest.mark.parametrize("case", sorted(REFUSED))
def test_what_kinechain_cannot_represent_is_refused_with_its_element_and_line(case):
    body, extra, fragment = REFUSED[case]
    with pytest.raises(MJCFUnsupportedError, match=r"<string>:1: <") as info:
        kc.load(_model(body, extra))
    assert fragment in str(info.value)


MALFORMED = {
    "number": ('<body name="a" pos="0 x 0"/>', 'pos="0 x 0" is not 3 numbers'),
    "count": ('<body name="a" pos="0 1"/>', 'pos="0 1": expected 3 numbers'),
    "two-orientations": (
        '<body name="a" quat="1 0 0 0" euler="0 0 1"/>',
        "quat and euler: MuJoCo takes one orientation per element",
    ),
    "class": (
        '<body name="a"><joint name="j" class="arm"/></body>',
        'default class "arm" does not exist',
    ),
    "limited": (
        '<body name="a"><joint name="j" limited="true"/></body>',
        'limited="true" without range="lower upper"',
    ),
    "range": ('<body name="a"><joint name="j" range="1 -1"/></body>', "lower above upper"),
    "axis": (
        '<body name="a"><joint name="j" axis="0 0 0"/></body>',
        "axis [0.0, 0.0, 0.0] has no direction",
    ),
    "include-in-text": (
        '<include file="arm.xml"/>',
        "includes are read relative to the model file's folder; load the file by its path",
    ),
}


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_a_malformed_model_is_an_mjcf_error_naming_file_line_and_element(case):
    body, fragment = MALFORMED[case]
    with pytest.raises(MJCFError, match=r"<string>:1: <") as info:
        kc.load(_model(body))
    assert fragment in str(info.value)
    assert not isinstance(info.value, MJCFUnsupportedError)


def test_an_include_is_read_only_inside_the_models_folder(tmp_path):
    """Inside the model's folder tree, or a directory given as ``package_dirs``; an
    included file's root may be any tag (``<mujocoinclude>``), as in MuJoCo."""
    (tmp_path / "outside.xml").write_text("<mujoco><worldbody/></mujoco>")
    inner = tmp_path / "model"
    inner.mkdir()
    (inner / "robot.xml").write_text(_model('<include file="../outside.xml"/>'))
    with pytest.raises(MJCFError, match=r"robot.xml:1: <include>: .*outside the model's folder"):
        kc.load(inner / "robot.xml")
    assert kc.load(inner / "robot.xml", package_dirs=[tmp_path]).link_names == ("world",)
    (inner / "part.xml").write_text('<mujocoinclude><body name="b"/></mujocoinclude>')
    (inner / "robot.xml").write_text(_model('<include file="part.xml"/>'))
    assert kc.load(inner / "robot.xml").link_names == ("world", "b")
    (inner / "robot.xml").write_text(_model('<include file="gone.xml"/>'))
    with pytest.raises(MJCFError, match=r'<include file="gone.xml">: no such file'):
        kc.load(inner / "robot.xml")
    (inner / "robot.xml").write_text(_model('<include file="robot.xml"/>'))
    with pytest.raises(MJCFError, match="includes nested deeper than 16 files"):
        kc.load(inner / "robot.xml")


def test_a_model_that_is_not_xml_names_the_file(tmp_path):
    path = tmp_path / "broken.xml"
    path.write_text("<mujoco><worldbody></mujoco>")
    with pytest.raises(MJCFError, match=r"broken.xml:1: not well-formed XML"):
        kc.load(path)


def test_the_path_taken_is_kinechains_reading_and_the_model_is_warning_free():
    """The robot is built from kinechain's reading (the URDF translation, never Pinocchio's
    MJCF parser), loads without a warning and names its MJCF source in messages."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        robot = kc.load(MODELS / "hinge_ref.xml")
    assert robot.warnings == ()
    assert robot.source.format == "mjcf" and robot.source.path == str(MODELS / "hinge_ref.xml")
    assert robot.source.urdf.text.startswith('<?xml version="1.0"?>\n<robot name="hinge_ref">')
    assert robot.source.urdf.display_name == f"{MODELS / 'hinge_ref.xml'} (as URDF)"
    assert set(robot.link_names) >= {"world", "upper", "lower", "hand"}


def test_a_free_root_body_is_the_floating_base_and_can_be_fixed():
    robot = kc.load(MODELS / "free_root.xml")
    assert robot.layout.floating_base and robot.base_frame == "world"
    assert robot.source.urdf.root == "torso" and robot.joint_names == ("hip",)
    fixed = kc.load(MODELS / "free_root.xml", floating_base=False)
    assert not fixed.layout.floating_base and fixed.base_frame == "torso"


def test_mjcf_text_loads_as_the_file_does():
    text = (MODELS / "eulerseq.xml").read_text()
    a, b = kc.load(text), kc.load(MODELS / "eulerseq.xml")
    q = b.random_configuration(seed=4)
    for frame in b.frame_names:
        assert np.array_equal(a.fk(q)[frame].matrix, b.fk(q)[frame].matrix)


def test_cameras_are_optical_sensors_with_their_intrinsics():
    """fovy over the resolution's height (square pixels), focal lengths on a sensor, the
    principal point at the image centre in pixel-centre coordinates; a tracking camera is
    left out with a warning, a camera without resolution is a frame only."""
    with pytest.warns(kc.KinechainWarning, match=r'cameras.xml:14: <camera name="chase">'):
        robot = kc.load(MODELS / "cameras.xml")
    eye = robot.sensors["eye"]
    f = 240.0 / math.tan(math.radians(29.0))
    assert (eye.intrinsics.fx, eye.intrinsics.fy) == pytest.approx((f, f), rel=1e-15)
    assert (eye.intrinsics.cx, eye.intrinsics.cy) == (319.5, 239.5)
    assert (eye.intrinsics.width, eye.intrinsics.height) == (640, 480)
    pin = robot.sensors["pinhole"].intrinsics
    assert (pin.fx, pin.fy) == pytest.approx((0.0035 * 1280 / 0.00512, 0.0036 * 720 / 0.00288))
    assert "chase" not in robot.sensors
    assert robot.sensors["plain"].intrinsics is None
    assert robot.sensors["eye"].convention == "optical"


def test_a_point_on_the_cameras_view_axis_projects_to_the_image_centre():
    """MuJoCo's camera looks along its -z: a point 1 m along the written camera's -z lands on
    the principal point; one at the top edge of fovy on row -0.5 (the image's top border)."""
    with pytest.warns(kc.KinechainWarning):
        robot = kc.load(MODELS / "cameras.xml")
    state = robot.at({"pan": 0.3})
    T_base_eye = state["eye"]
    # the eye camera's written axes: x = (0, -1, 0), y = (0, 0, 1), so -z = (1, 0, 0) in head
    R_head = np.asarray(state["head"].matrix)[:3, :3]
    p_head = np.asarray(state["head"].matrix)[:3, 3]
    centre = p_head + R_head @ np.array([0.05 + 1.0, 0.0, 0.0])
    top = p_head + R_head @ np.array([0.05 + 1.0, 0.0, math.tan(math.radians(29.0))])
    uv = kc.project(state, np.array([centre, top]), sensor="eye").pixels
    assert uv[0] == pytest.approx([319.5, 239.5], abs=1e-9)
    assert uv[1] == pytest.approx([319.5, -0.5], abs=1e-9)
    assert T_base_eye.to_frame == robot.base_frame


def test_an_mjcf_robot_pickles_and_computes_the_same():
    robot = kc.load(MODELS / "equality.xml")
    copy = pickle.loads(pickle.dumps(robot))
    q = robot.random_configuration(seed=7)
    for frame in robot.frame_names:
        assert np.array_equal(copy.fk(q)[frame].matrix, robot.fk(q)[frame].matrix)
    assert copy.joints["tip"].mimic == robot.joints["tip"].mimic


def test_a_follower_of_a_follower_is_composed_onto_the_first_leader():
    """tip - 0 = -0.05 + 0.8 (knuckle - ref_k); knuckle - ref_k = 0.1 - 20 (left - 0), with
    ref_k = 10 deg: tip = 0.8 (0.1 - 20 left) - 0.05, by hand."""
    reading = read_mjcf(MODELS / "equality.xml")
    joints = {j.name: j for j in reading.urdf.joints}
    mimic = joints["tip"].mimic
    assert mimic.joint == "left"
    assert mimic.multiplier == pytest.approx(-16.0, rel=1e-15)
    assert mimic.offset == pytest.approx(0.8 * 0.1 - 0.05, rel=1e-15)
    right = joints["right"].mimic  # right - 0.01 = 0.002 + 1.5 left
    assert (right.joint, right.multiplier, right.offset) == ("left", 1.5, pytest.approx(0.012))


def test_the_command_line_reads_mjcf_and_refuses_in_one_line(tmp_path, capsys):
    from kinechain.cli import main

    assert main(["fk", str(MODELS / "hinge_ref.xml"), "--joint", "shoulder=0.5", "--json"]) == 0
    out = capsys.readouterr().out
    assert '"hand"' in out and '"shoulder"' in out
    (tmp_path / "ball.xml").write_text(
        _model(ARM.format('<body name="b"><joint name="k" type="ball" range="0 60"/></body>'))
    )
    assert main(["fk", str(tmp_path / "ball.xml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'ball.xml:1: <joint name="k">: a ball joint with a range' in err[0]


def test_telling_mjcf_from_urdf_reads_the_prologue_once():
    """Whitespace, the declaration and comments may come before <mujoco>; a URDF, or a long
    run of whitespace or an unclosed comment, is not MJCF (read in one pass: a pattern with
    nested repetition took minutes on a URDF's first 4 kB)."""
    from kinechain.mjcf.xml_tree import looks_like_mjcf

    assert looks_like_mjcf(b'\xef\xbb\xbf <?xml version="1.0"?>\n<!-- a -->\n<mujoco model="m">')
    assert looks_like_mjcf("<mujoco/>") and looks_like_mjcf("<mujoco")
    assert not looks_like_mjcf("<mujocox/>") and not looks_like_mjcf("<robot name='r'/>")
    assert not looks_like_mjcf(" \n" * 50_000 + "<robot/>")
    assert not looks_like_mjcf("<!-- " + "- " * 50_000)
    head = (MODELS.parents[2] / "robots" / "ur5_camera.urdf").read_bytes()[:4096]
    assert not looks_like_mjcf(head)
