"""The error catalogue (docs/errors.md): configuration, transform, frame and CLI rows,
and a check that every row of the catalogue names a test that exists."""

from __future__ import annotations

import ast
import math
import re
from pathlib import Path

import numpy as np
import pytest

import kinechain.errors
from kinechain import (
    ConfigurationError,
    FrameMismatchError,
    FrameNotFoundError,
    JointLimitError,
    JointNotFoundError,
    KinechainError,
    NotRigidError,
    RobotNotFoundError,
    SensorError,
    ShapeError,
    Transform,
    UnitMismatchError,
    load,
)
from kinechain.cli import main

DOCS = Path(__file__).resolve().parent.parent / "docs" / "errors.md"
TESTS = Path(__file__).resolve().parent

PANDA = load("panda")


# ------------------------------------------------------------------ configurations
def test_unknown_joint_name_suggests():
    with pytest.raises(JointNotFoundError, match='did you mean "panda_joint7"'):
        PANDA.fk({"panda_joint_7": 0.1})


def test_setting_a_mimic_joint_directly():
    with pytest.raises(ConfigurationError, match='set "panda_finger_joint1" instead'):
        PANDA.fk({"panda_finger_joint2": 0.01})


def test_wrong_length():
    with pytest.raises(ConfigurationError, match=r"takes 8 joint values .* got shape \(9,\)"):
        PANDA.fk(np.zeros(9))


def test_nan_and_inf_values():
    for bad in (math.nan, math.inf, -math.inf):
        with pytest.raises(ConfigurationError, match="values must be finite"):
            PANDA.fk({"panda_joint1": bad})
        with pytest.raises(ConfigurationError, match='"panda_joint1" has value'):
            PANDA.fk([bad, 0, 0, -1, 0, 1, 0, 0], check_limits=False)


def test_out_of_limits():
    with pytest.raises(JointLimitError, match=r"outside its limits \[-2.8973, 2.8973\] \(rad\)"):
        PANDA.fk({"panda_joint1": 3.0})


def test_wrong_dtype_or_shape():
    with pytest.raises(ConfigurationError, match="must be numbers"):
        PANDA.fk(["a"] * 8)
    with pytest.raises(ConfigurationError, match=r"got shape \(2, 8\)"):
        PANDA.fk(np.zeros((2, 8)))
    with pytest.raises(ConfigurationError, match="takes one number"):
        PANDA.fk({"panda_joint1": "fast"})


def test_floating_base_pose_not_rigid():
    talos = load("talos")
    bad = np.eye(4)
    bad[0, 1] = 0.1
    with pytest.raises(NotRigidError, match="not rigid"):
        talos.fk(base_pose=bad)
    with pytest.raises(FrameMismatchError, match="T_world_base_link"):
        talos.fk(base_pose=Transform.identity("base_link"))


# -------------------------------------------------------------- transforms & points
def test_non_rigid_or_nan_matrices():
    with pytest.raises(NotRigidError, match=r"\|\|R\^T R - I\|\|_F = "):
        Transform.from_matrix(np.diag([1.1, 1, 1, 1]), to_frame="a", from_frame="b")
    with pytest.raises(NotRigidError, match="NaN or inf"):
        Transform.from_matrix(np.full((4, 4), np.nan), to_frame="a", from_frame="b")


def test_wrong_shapes():
    with pytest.raises(ShapeError, match=r"shape \(4, 4\)"):
        Transform.from_matrix(np.eye(3), to_frame="a", from_frame="b")
    with pytest.raises(ShapeError, match=r"\(3,\) or \(N, 3\)"):
        Transform.identity("a").apply(np.zeros((5, 2)))


@pytest.mark.parametrize(
    "bad, fragment",
    [
        ([10**400, 0, 0], "dtype object"),  # an int beyond float64 (an OverflowError before)
        (["a", 0, 0], "dtype <U"),  # a ValueError before
        ([1j, 0, 0], "dtype complex128"),  # a TypeError before
        (np.array([1 + 1j, 0, 0]), "dtype complex128"),  # the imaginary part dropped before
        ([[1, 2], [3]], "must be real numbers: setting an array element"),  # ragged
    ],
)
def test_transform_values_that_are_not_real_numbers(bad, fragment):
    with pytest.raises(ShapeError, match=r"translation must be real numbers") as err:
        Transform(np.eye(3), bad, to_frame="a", from_frame="b")
    assert fragment in str(err.value)
    with pytest.raises(ShapeError, match=r"matrix must be real numbers"):
        Transform.from_matrix([[10**400] * 4] * 4, to_frame="a", from_frame="b")
    with pytest.raises(ShapeError, match=r"quat_xyzw must be real numbers"):
        Transform.from_xyz_quat([0, 0, 0], [0, 0, 1j, 1], to_frame="a", from_frame="b")
    with pytest.raises(ShapeError, match=r"rpy must be real numbers"):
        Transform.from_xyz_rpy([0, 0, 0], [0, "x", 0], to_frame="a", from_frame="b")


@pytest.mark.parametrize("joints", [{"panda_joint1": 10**400}, [10**400] + [0] * 7])
def test_an_int_beyond_float64_is_a_configuration_error(joints):
    with pytest.raises(
        ConfigurationError,
        match=r'joint "panda_joint1" is an integer of 1329 bits, beyond MAX_MAGNITUDE',
    ):
        PANDA.fk(joints)


def test_complex_and_other_non_real_inputs_are_refused_not_truncated(tmp_path):
    """numpy drops an imaginary part with only a warning: each of these became a silently
    wrong number before (J @ qdot, fk_batch base poses, snapshot points and covariances)."""
    J = PANDA.jacobian("panda_hand", PANDA.values())
    for qdot in (np.full(PANDA.dof, 1j), ["a"] * PANDA.dof, {"panda_joint1": True}):
        with pytest.raises(ShapeError, match=r"J @ qdot: .* must be real numbers"):
            J @ qdot
    solo = load("solo12", floating_base=True)
    with pytest.raises(ConfigurationError, match=r"base_poses must be real numbers .*complex"):
        solo.fk_batch(solo.values()[None], base_poses=np.eye(4)[None] * (1 + 0j))
    from kinechain import BasePoints, snapshot

    page = tmp_path / "page.html"
    with pytest.raises(ShapeError, match=r"snapshot: points .* must be real numbers"):
        snapshot(PANDA.at(PANDA.values()), page, points=np.array([[1j, 0, 0]]))
    with pytest.raises(ShapeError, match=r"snapshot: covariance .* must be real numbers"):
        snapshot(PANDA, page, points=BasePoints([[0, 0, 1.0]], np.eye(3) * 1j))
    assert not page.exists()


def test_points_with_nan():
    with pytest.raises(ShapeError, match=r"NaN or inf \(row\(s\) \[2\]"):
        Transform.identity("a").apply([[0, 0, 0], [1, 1, 1], [0, np.nan, 0]])


def test_points_declared_in_one_frame_applied_in_another():
    T = PANDA.transform("panda_link0", "panda_hand")
    with pytest.raises(FrameMismatchError, match='given in frame "hand_camera"'):
        T.apply([0.1, 0, 0], frame="hand_camera")


def test_unit_mismatches():
    a = Transform.identity("a", unit="mm")
    with pytest.raises(UnitMismatchError, match=r"\[mm\] @ .*\[m\]"):
        a @ Transform.identity("a")
    with pytest.raises(UnitMismatchError, match="valid units"):
        a.to_unit("furlong")


def test_composition_in_the_wrong_order():
    T_ab = Transform.identity("a")
    T_cd = Transform(np.eye(3), [1, 0, 0], to_frame="c", from_frame="d")
    with pytest.raises(FrameMismatchError, match="inner frames do not cancel"):
        T_ab @ T_cd


# --------------------------------------------------------------------------- frames
def test_unknown_frame():
    with pytest.raises(FrameNotFoundError, match='Frame "panda_hnd" is not a frame of panda'):
        PANDA.transform("panda_link0", "panda_hnd")


def test_sensor_attached_to_a_missing_link():
    robot = load("ur5")
    T = Transform.identity("cam")
    with pytest.raises(FrameNotFoundError, match='did you mean "tool0"'):
        robot.attach_sensor(
            "cam", "tool", Transform(T.rotation, T.translation, to_frame="tool", from_frame="cam")
        )


def test_sensor_name_collides_with_a_link():
    robot = load("ur5")
    T = Transform(np.eye(3), [0, 0, 0], to_frame="tool0", from_frame="ee_link")
    with pytest.raises(SensorError, match='"ee_link" collides with an existing frame'):
        robot.attach_sensor("ee_link", "tool0", T)


def test_unknown_robot():
    with pytest.raises(RobotNotFoundError, match='did you mean "kinova"'):
        load("kinnova")


# ------------------------------------------------------------------------------ CLI
BAD_URDFS = {
    "not_xml": "this is not xml",
    "truncated": '<robot name="r"><link name="a"/><joint name="j" type="fixed">',
    "no_name": "<robot><link name='a'/></robot>",
    "cycle": (
        '<robot name="r"><link name="a"/><link name="b"/>'
        '<joint name="j1" type="fixed"><parent link="a"/><child link="b"/></joint>'
        '<joint name="j2" type="fixed"><parent link="b"/><child link="a"/></joint></robot>'
    ),
    "spherical": (
        '<robot name="r"><link name="a"/><link name="b"/>'
        '<joint name="j" type="spherical"><parent link="a"/><child link="b"/></joint></robot>'
    ),
}


@pytest.mark.parametrize("case", sorted(BAD_URDFS))
def test_cli_bad_urdf_is_one_line_and_exit_2(tmp_path, capsys, case):
    path = tmp_path / f"{case}.urdf"
    path.write_text(BAD_URDFS[case])
    assert main(["fk", str(path), "--json"]) == 2
    out = capsys.readouterr()
    assert out.out == ""
    assert len(out.err.strip().splitlines()) == 1 and str(path) in out.err


@pytest.mark.parametrize(
    "argv",
    [
        ["fk", "panda", "--joint", "panda_finger_joint2=0.01"],
        ["fk", "panda", "--joint", "panda_joint1=inf"],
        ["lookup", "panda", "panda_link0", "panda_hnd"],
        ["fk", "kinnova"],
    ],
)
def test_cli_configuration_and_frame_errors_exit_2(capsys, argv):
    assert main(argv) == 2
    out = capsys.readouterr()
    assert out.out == "" and len(out.err.strip().splitlines()) == 1


def test_cli_debug_shows_the_traceback():
    with pytest.raises(KinechainError):
        main(["--debug", "lookup", "panda", "panda_link0", "panda_hnd"])


# ------------------------------------------------------- errors build their own messages
def test_for_name_builds_the_message_and_keeps_the_context():
    err = FrameNotFoundError.for_name("panda_hnd", "panda", ["panda_hand", "panda_link0"])
    assert str(err) == (
        'Frame "panda_hnd" is not a frame of panda; did you mean "panda_hand" or "panda_link0"? '
        "Frames: [panda_hand, panda_link0]"
    )
    assert (err.name, err.owner, err.choices) == (
        "panda_hnd",
        "panda",
        ("panda_hand", "panda_link0"),
    )
    assert isinstance(err, KeyError)  # Mapping.get and ``in`` keep working
    err = ConfigurationError.for_name(
        "x", "talos", ["half_sitting"], kind="named configuration", hint="see the SRDF"
    )
    assert str(err) == (
        'Named configuration "x" is not a named configuration of talos. '
        "Named configurations: [half_sitting]; see the SRDF"
    )
    many = [f"j{k}" for k in range(40)]
    assert str(JointNotFoundError.for_name("q", "r", many)).endswith("j29, ... (10 more)]")


# --------------------------------------------------------------- the catalogue itself
#: A test reference in a catalogue row: `test_file.py::test_name`, optionally with its folder.
_REF = re.compile(r"(?:tests/)?(?:[\w/]+/)?(test_\w+\.py)::(test_\w+)")
_ERROR_TABLE = "| input | error class | example message | test |"


def _catalogue_rows() -> list[tuple[str, str]]:
    """``(section heading, row)`` of every error table (header ``| input | error class | example
    message | test |``)."""
    rows, inside, section = [], False, ""
    for line in DOCS.read_text().splitlines():
        if line.startswith("## "):
            section = line
        if line.startswith("| input |"):
            inside = line.strip() == _ERROR_TABLE
            continue
        if not line.startswith("|"):
            inside = False
        elif inside and set(line) - set("|- "):
            rows.append((section, line))
    return rows


def _test_functions() -> dict[str, dict[str, ast.AST]]:
    """Per test file: its module-level functions and assignments (case tables) by name."""
    out: dict[str, dict[str, ast.AST]] = {}
    for path in TESTS.rglob("test_*.py"):
        defs: dict[str, ast.AST] = {}
        for n in ast.parse(path.read_text()).body:
            if isinstance(n, ast.FunctionDef):
                defs[n.name] = n
            elif isinstance(n, ast.Assign | ast.AnnAssign):
                targets = n.targets if isinstance(n, ast.Assign) else [n.target]
                defs.update({t.id: n for t in targets if isinstance(t, ast.Name)})
        out[path.name] = defs
    return out


def _with_helpers(defs: dict[str, ast.AST], test: ast.AST) -> list:
    """The test with the module-level helpers it calls and the case tables it reads,
    transitively (``expect(text, ...)``, ``CASES[case]``)."""
    found, todo = [test], [test]
    while todo:
        for node in ast.walk(todo.pop()):
            if isinstance(node, ast.Name) and not node.id.startswith("test_"):
                helper = defs.get(node.id)
                if helper is not None and helper not in found:
                    found.append(helper)
                    todo.append(helper)
    return found


def _proves(parts: list, classes: list[str], message: str) -> tuple[bool, bool]:
    """Whether the code names one of ``classes`` and holds a string (a ``match=`` pattern or a
    fragment) that the row's example ``message`` satisfies."""
    names = {n.id for p in parts for n in ast.walk(p) if isinstance(n, ast.Name)}
    names |= {n.attr for p in parts for n in ast.walk(p) if isinstance(n, ast.Attribute)}
    strings = [
        n.value
        for p in parts
        for n in ast.walk(p)
        if isinstance(n, ast.Constant) and isinstance(n.value, str) and len(n.value) >= 6
    ]

    def matches(s: str) -> bool:
        if s in message:
            return True
        try:
            return re.search(s, message) is not None
        except re.error:
            return False

    # a test that checks a base class of the row's class (MeshNotFoundError for UnsafeMeshError)
    accepted = {
        base.__name__
        for c in classes
        if isinstance(getattr(kinechain.errors, c, None), type)
        for base in getattr(kinechain.errors, c).__mro__
        if issubclass(base, KinechainError)
    } | set(classes)
    return (not classes or bool(names & accepted)), any(matches(s) for s in strings)


def test_every_catalogue_row_is_proven_by_its_test():
    """Each row names a test that exists, names the row's error class and asserts a fragment
    (or ``match=`` pattern) that the row's example message satisfies: the catalogue and the
    tests cannot drift apart silently."""
    functions = _test_functions()
    rows = _catalogue_rows()
    assert len(rows) >= 150
    bad = []
    for section, row in rows:
        cells = [c.strip() for c in row.strip().strip("|").split(" | ")]
        refs = _REF.findall(cells[-1])
        if not refs:
            bad.append(f"no test named: {row[:100]}")
            continue
        classes = re.findall(r"`?(\w+(?:Error|Warning))`?", cells[1])
        message = " ".join(re.findall(r"`([^`]+)`", " | ".join(cells[2:-1])))
        proven_class = proven_message = not message
        for filename, name in refs:
            test = functions.get(filename, {}).get(name)
            if not isinstance(test, ast.FunctionDef):
                bad.append(f"missing test {filename}::{name}")
                continue
            c, m = _proves(_with_helpers(functions[filename], test), classes, message)
            proven_class, proven_message = proven_class or c, proven_message or m
        # the CLI turns every error into one line and exit 2: its tests check the line
        if not proven_class and section != "## Command line":
            bad.append(f"its test never names {classes}: {row[:100]}")
        if not proven_message:
            bad.append(f"its test asserts no fragment of the message: {row[:100]}")
    assert not bad, "\n".join(bad)
