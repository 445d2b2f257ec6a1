"""xacro expansion without ROS: a macro-and-property fixture, example-robot-data's own
xacro files, errors, warnings, and the hooks kinechain installs in xacro."""

from __future__ import annotations

import math
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

import kinechain as kc
from kinechain.errors import MissingDependencyError, URDFError
from kinechain.robot.registry import erd_robots_dir, registry
from kinechain.urdf import read_urdf, resolve_mesh
from kinechain.urdf.xacro_files import (
    expand_xacro,
    expand_xacro_detailed,
    is_xacro_path,
    looks_like_xacro,
    package_search_dirs,
)

xacro = pytest.importorskip("xacro")

DATA = Path(__file__).parent / "data" / "xacro"
DEMO_PKG = DATA / "demo_description"
DEMO = DEMO_PKG / "urdf" / "arm.urdf.xacro"
PKGS = {"demo_description": DEMO_PKG}
ERD = erd_robots_dir()
ERD_PKGS = {"example-robot-data": ERD.parent}
HECTOR = ERD / "hector_description" / "robots"

# The demo arm by hand: base -> shoulder (z, at height 0.1) -> elbow (z, 0.3 along x)
# -> tool (fixed, L2 + tool_length along x, rotated 90 degrees about z); L2 = 0.3 * 2 / 3.
L1, L2, HEIGHT = 0.3, 0.2, 0.1


def _tool_pose(q1: float, q2: float, tool_length: float) -> np.ndarray:
    a = q1 + q2
    r = L2 + tool_length
    T = np.eye(4)
    T[:3, 3] = [L1 * math.cos(q1) + r * math.cos(a), L1 * math.sin(q1) + r * math.sin(a), HEIGHT]
    b = a + math.pi / 2
    T[:2, :2] = [[math.cos(b), -math.sin(b)], [math.sin(b), math.cos(b)]]
    return T


# --------------------------------------------------------------------------- the fixture


def test_demo_expands_loads_and_matches_the_hand_computed_pose():
    exp = expand_xacro_detailed(DEMO, {"prefix": "left_", "tool_length": 0.05}, PKGS)
    assert exp.warnings == ()
    # xacro evaluates properties lazily: the YAML file is read when L1 is first used
    assert exp.includes == (
        str((DEMO_PKG / "urdf" / "macros.xacro").absolute()),
        str((DEMO_PKG / "config" / "dims.yaml").absolute()),
    )
    assert not looks_like_xacro(exp.text)
    robot = kc.load(exp.text)
    assert robot.joint_names == ("left_shoulder_joint", "left_elbow_joint")
    assert robot.layout.limits["left_shoulder_joint"] == (-math.pi / 2, math.pi / 2)  # ${-pi/2}
    assert robot.joints["left_elbow_joint"].upper == 2.5
    assert kc.check(robot).passed
    for q1, q2 in [(0.0, 0.0), (0.4, -1.1), (-1.2, 2.3)]:
        T = robot.fk({"left_shoulder_joint": q1, "left_elbow_joint": q2})["left_tool"]
        np.testing.assert_allclose(T.matrix, _tool_pose(q1, q2, 0.05), rtol=0, atol=1e-12)


def test_demo_defaults_and_a_false_conditional():
    robot = kc.load(expand_xacro(DEMO, package_dirs=PKGS))
    assert robot.link_names == ("base_link", "upper_arm", "forearm", "tool")
    T = robot.fk({"shoulder_joint": 0.3, "elbow_joint": 0.2})["tool"]
    np.testing.assert_allclose(T.matrix, _tool_pose(0.3, 0.2, 0.1), rtol=0, atol=1e-12)
    robot = kc.load(expand_xacro(DEMO, {"with_tool": False}, PKGS))
    assert "tool" not in robot.link_names


def test_demo_package_dirs_as_folders_holding_packages():
    by_name = expand_xacro(DEMO, package_dirs=PKGS)
    by_root = expand_xacro(DEMO, package_dirs=[DATA])
    assert by_root == by_name
    assert expand_xacro(DEMO, package_dirs=str(DATA)) == by_name


def test_expanded_meshes_resolve_through_package_search_dirs():
    exp = expand_xacro_detailed(DEMO, package_dirs=PKGS)
    assert exp.package_dirs == (DATA.absolute(),)  # demo_description's parent
    (mesh,) = [g.filename for link in read_urdf(exp.text).links for g in link.visuals if g.filename]
    assert mesh == "package://demo_description/meshes/tool.stl"
    found = resolve_mesh(mesh, urdf_dir=None, package_dirs=exp.package_dirs)
    assert found == (DEMO_PKG / "meshes" / "tool.stl").absolute()
    # a package folder named differently from the package: the folder itself
    assert package_search_dirs({"other": DEMO_PKG}) == (DEMO_PKG.absolute(),)
    assert package_search_dirs([DATA, DATA]) == (DATA.absolute(),)
    assert package_search_dirs(None) == ()


def test_expansions_in_threads_do_not_mix():
    prefixes = [f"p{k}_" for k in range(16)]  # without the lock ~1 in 3 mix
    with ThreadPoolExecutor(4) as pool:
        texts = list(pool.map(lambda p: expand_xacro(DEMO, {"prefix": p}, PKGS), prefixes))
    for p, text in zip(prefixes, texts):
        robot = read_urdf(text)
        assert robot.link_names[0] == f"{p}base_link"
        assert all(n.startswith(p) for n in robot.joint_names)


def test_the_caller_s_xacro_module_is_never_touched():
    import xacro.substitution_args

    sub = xacro.substitution_args

    def state():
        return (
            sub._eval_find,
            sub._eval_dict["find"],
            xacro.abs_filename_spec,
            xacro.color.message,
            xacro.print_location,
            xacro.verbosity,
            len(xacro.all_includes),
        )

    before = state()
    expand_xacro(DEMO, package_dirs=PKGS)
    with pytest.raises(URDFError, match=r'package "demo_description" .* is not in package_dirs'):
        expand_xacro(DEMO)  # demo_description unknown
    assert state() == before  # each expansion runs in its own process
    assert xacro.substitution_args_context.get("arg", {}) == {}


# --------------------------------------------------------------------------- example-robot-data


def test_every_erd_xacro_file_is_accounted_for():
    files = sorted(p.relative_to(ERD).as_posix() for p in ERD.glob("**/*.xacro"))
    assert files == [
        "hector_description/robots/quadrotor_base.urdf.xacro",
        "hector_description/robots/quadrotor_base.xacro",
    ]


def test_erd_hector_expands_loads_passes_check_and_matches_the_shipped_urdf():
    # quadrotor_base.xacro with its include path corrected (tests/data/xacro/hector_fixed.xacro)
    exp = expand_xacro_detailed(DATA / "hector_fixed.xacro", package_dirs=ERD_PKGS)
    assert exp.includes == (str(HECTOR / "quadrotor_base.urdf.xacro"),)
    # the macro file redefines xacro's own pi: xacro's warning, naming that file
    assert exp.warnings == (
        f"{HECTOR / 'quadrotor_base.urdf.xacro'}: xacro: redefining global symbol: pi",
    )
    robot = kc.load(exp.text)
    assert kc.check(robot).passed
    shipped = read_urdf(HECTOR / "quadrotor_base.urdf")
    ours = read_urdf(exp.text)
    assert ours.name == shipped.name == "hector"
    assert ours.link_names == shipped.link_names == kc.load("hector").link_names == ("base_link",)
    for a, b in zip(ours.links, shipped.links):
        assert [g.filename for g in a.visuals + a.collisions] == [
            g.filename for g in b.visuals + b.collisions
        ]
    for link in ours.links:
        for g in link.visuals + link.collisions:
            assert resolve_mesh(g.filename, urdf_dir=None, package_dirs=exp.package_dirs).is_file()


def test_erd_quadrotor_base_xacro_names_a_file_that_is_not_shipped():
    with pytest.raises(URDFError) as info:
        expand_xacro(HECTOR / "quadrotor_base.xacro", package_dirs=ERD_PKGS)
    msg = str(info.value)
    assert msg.startswith(f"{HECTOR / 'quadrotor_base.xacro'}: xacro: cannot read the included")
    assert "hector_description/urdf/quadrotor_base.urdf.xacro" in msg
    assert f'did you mean "{HECTOR / "quadrotor_base.urdf.xacro"}"?' in msg


def test_erd_quadrotor_base_urdf_xacro_is_a_macro_library_not_a_robot():
    text = expand_xacro(HECTOR / "quadrotor_base.urdf.xacro", package_dirs=ERD_PKGS)
    with pytest.raises(URDFError, match='no name attribute; URDF requires <robot name="...">'):
        kc.load(text)


# --------------------------------------------------------------------------- detection


def test_looks_like_xacro():
    assert looks_like_xacro(DEMO.read_text())
    assert looks_like_xacro('<robot name="r"><link name="${n}"/></robot>')
    assert looks_like_xacro('<robot name="r"><x a="$(find p)/f"/></robot>')
    assert looks_like_xacro('<robot name="r"><xacro:include filename="f"/></robot>')
    assert not looks_like_xacro('<robot name="r"><!-- ${n} --><link name="a"/></robot>')
    assert not looks_like_xacro(
        '<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro"><link name="a"/></robot>'
    )
    # every registry URDF is already expanded (17 quote xacro in comments, 39 keep xmlns:xacro)
    assert [n for n, e in registry().items() if looks_like_xacro(e.urdf.read_text())] == []
    assert is_xacro_path("a/robot.urdf.xacro") and is_xacro_path("robot.XACRO")
    assert not is_xacro_path("robot.urdf")


# --------------------------------------------------------------------------- errors


def _write(tmp_path: Path, body: str, name: str = "r.urdf.xacro") -> Path:
    path = tmp_path / name
    path.write_text(
        f'<?xml version="1.0"?>\n<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
        f"{body}\n</robot>\n"
    )
    return path


def test_unknown_package_names_the_fix():
    with pytest.raises(URDFError) as info:
        expand_xacro(DEMO)
    msg = str(info.value)
    assert msg.startswith(f'{DEMO.absolute()}: xacro: package "demo_description"')
    assert 'is not in package_dirs; pass package_dirs={"demo_description": "/path/to/' in msg
    with pytest.raises(
        URDFError, match=r'"/path/to/demo_description"} \(did you mean "demo_descripton"\?\)$'
    ):
        expand_xacro(DEMO, package_dirs={"demo_descripton": DEMO_PKG})


def test_unknown_package_in_a_package_uri_include(tmp_path):
    path = _write(tmp_path, '<xacro:include filename="package://nowhere/urdf/x.xacro"/>')
    with pytest.raises(URDFError, match=r'package "nowhere" \(\$\(find nowhere\) or package://'):
        expand_xacro(path, package_dirs=[tmp_path])


def test_missing_argument_names_xacro_args(tmp_path):
    path = _write(tmp_path, '<link name="$(arg side)_link"/>')
    with pytest.raises(URDFError) as info:
        expand_xacro(path)
    assert str(info.value) == (
        f'{path}: xacro: the file needs the argument "side" ($(arg side)), which has no '
        'default; pass xacro_args={"side": "..."}'
    )
    assert 'name="left_link"' in expand_xacro(path, {"side": "left"})


def test_an_argument_no_file_uses_is_a_warning_with_a_suggestion():
    exp = expand_xacro_detailed(DEMO, {"prefx": "a_"}, PKGS)
    (w,) = exp.warnings
    assert w.startswith(f'{DEMO.absolute()}: xacro: argument "prefx" is declared by no')
    assert w.endswith('it has no effect; did you mean "prefix"?')


def test_undefined_property_is_xacro_s_message(tmp_path):
    path = _write(tmp_path, '<link name="${nope}"/>')
    with pytest.raises(URDFError) as info:
        expand_xacro(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: xacro cannot expand it: name 'nope' is not defined")
    assert "\n" not in msg


def test_error_inside_an_included_file_names_it(tmp_path):
    inner = _write(tmp_path, '<link name="${1/0}"/>', "inner.xacro")
    outer = _write(tmp_path, f'<xacro:include filename="{inner.name}"/>')
    with pytest.raises(URDFError, match=rf"division by zero.*\(in {inner}\)$"):
        expand_xacro(outer)


def test_malformed_xml(tmp_path):
    path = tmp_path / "bad.xacro"
    path.write_text('<robot name="r"><link name="a"></robot>')
    with pytest.raises(URDFError, match=rf"^{path}: xacro: not well-formed XML: mismatched tag"):
        expand_xacro(path)


def test_missing_file_and_bad_arguments(tmp_path):
    with pytest.raises(URDFError, match=r'xacro file ".*nope.xacro" does not exist'):
        expand_xacro(tmp_path / "nope.xacro")
    with pytest.raises(URDFError, match="is a directory"):
        expand_xacro(tmp_path)
    with pytest.raises(URDFError, match="xacro_args must be a mapping name -> value"):
        expand_xacro(DEMO, ["prefix=a"], PKGS)  # type: ignore[arg-type]
    with pytest.raises(URDFError, match="is not a valid xacro name"):
        expand_xacro(DEMO, {"a b": "1"}, PKGS)


def test_input_and_output_size_limits(tmp_path, monkeypatch):
    import kinechain.urdf.xacro_files as xs

    monkeypatch.setattr(xs, "MAX_URDF_BYTES", 2000)
    big = _write(tmp_path, "<!-- " + "x" * 3000 + " -->")
    with pytest.raises(URDFError, match=rf"^{big}: larger than MAX_URDF_BYTES = 2000 bytes"):
        expand_xacro(big)
    body = '<xacro:macro name="m" params="i"><link name="l${i}"/></xacro:macro>' + "".join(
        f'<xacro:m i="{i}"/>' for i in range(80)
    )
    grows = _write(tmp_path, body, "grows.xacro")
    assert grows.stat().st_size < 2000
    with pytest.raises(URDFError, match="the expanded URDF is larger than MAX_URDF_BYTES = 2000"):
        expand_xacro(grows)


def test_xacro_text_expands_too():
    text = '<robot name="t" xmlns:xacro="http://www.ros.org/wiki/xacro"><xacro:property name="n" value="b"/><link name="${n}"/></robot>'
    assert read_urdf(expand_xacro(text)).link_names == ("b",)


def test_missing_xacro_package_is_a_missing_dependency_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "xacro", None)  # what Python does when it is absent
    with pytest.raises(MissingDependencyError, match=r'pip install "kinechain\[xacro\]"'):
        expand_xacro(DEMO, package_dirs=PKGS)
