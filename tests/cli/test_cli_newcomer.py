"""What a newcomer trips over on the command line (issue 20), each with its fix.

Expected values come from the oracle (plain 4x4 products of the URDF text), from hand
computations, or from the message the fix promises.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

import kinechain
from kinechain.cli import main
from kinechain.cli.parser import build_parser
from kinechain.robot.registry import get_entry
from kinechain.verify import oracle


def one_error_line(capsys, argv: list[str], fragment: str) -> str:
    assert main(argv) == 2
    out = capsys.readouterr()
    assert out.out == ""
    lines = out.err.splitlines()
    assert len(lines) == 1, out.err
    assert lines[0].startswith(f"kinechain {argv[0]}: error: "), lines[0]
    assert fragment in lines[0], lines[0]
    return lines[0]


def run_json(capsys, argv: list[str], code: int = 0) -> dict:
    assert main(argv) == code
    return json.loads(capsys.readouterr().out)


def _rpy(r: float, p: float, y: float) -> np.ndarray:
    """URDF's fixed-axis roll, pitch, yaw: Rz(y) @ Ry(p) @ Rx(r), written out by hand."""
    cr, sr, cp, sp, cy, sy = (
        math.cos(r),
        math.sin(r),
        math.cos(p),
        math.sin(p),
        math.cos(y),
        math.sin(y),
    )
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


PANDA_J = {f"panda_joint{k}": v for k, v in zip(range(1, 8), (0.3, -0.4, 0.2, -1.9, 0.1, 1.6, 0.5))}
PANDA_J["panda_finger_joint1"] = 0.02
PANDA_ARGS = [f"--joint={k}={v}" for k, v in PANDA_J.items()]


# ------------------------------------------------------------ hints in CLI words
def test_a_value_in_degrees_given_as_radians_suggests_degrees(capsys):
    line = one_error_line(
        capsys, ["fk", "ur5_camera", "--joint", "shoulder_pan_joint=90"], "did you mean --degrees?"
    )
    assert "90 deg = 1.5708 rad is inside them" in line and "--no-check-limits" in line
    assert "check_limits" not in line.replace("--no-check-limits", "")
    # a value that is outside in degrees too gets no degrees hint
    line = one_error_line(
        capsys, ["fk", "panda", "--joint", "panda_joint4=1"], "outside its limits"
    )
    assert "--degrees" not in line


def test_with_degrees_the_value_is_shown_as_given(capsys):
    line = one_error_line(
        capsys, ["fk", "ur5_camera", "--joint", "shoulder_pan_joint=400", "--degrees"], "400 deg"
    )
    assert "(6.98132 rad)" in line and "[-360, 360] deg" in line
    assert main(["fk", "worked_example_arm", "--joint", "wrist_joint=90", "--degrees"]) == 0
    assert "  wrist_joint  +1.570796 rad  given 90 deg" in capsys.readouterr().out.splitlines()


def test_an_unknown_target_names_cli_flags_not_keywords(capsys):
    line = one_error_line(
        capsys, ["resolve", "panda", "--sensor", "hand_camera", "--point", "0,0,1", "--target", "nowhere"],
        'Frame "nowhere" is not a frame of panda',
    )  # fmt: skip
    assert "base_pose" not in line and "StateBuffer" not in line and "@cli" not in line


def test_an_unknown_sensor_names_the_flags_that_attach_one(capsys):
    urdf = str(get_entry("three_link_arm").urdf)
    line = one_error_line(
        capsys,
        ["resolve", urdf, "--sensor", "grippr", "--point", "0,0,1"],
        'did you mean "gripper"',
    )
    assert "--sensor-at LINK --sensor-xyz X,Y,Z --sensor-rpy R,P,Y" in line
    assert "attach_sensor" not in line


def test_any_frame_can_be_the_sensor_frame(capsys):
    # three_link_arm (a URDF path: no declared sensor): the point (0.1, 0.2, 0.3) in gripper
    urdf = get_entry("three_link_arm").urdf
    out = run_json(
        capsys, ["resolve", str(urdf), "--sensor", "gripper", "--point", "0.1,0.2,0.3", "--json"]
    )
    T = oracle.forward_kinematics(urdf, {})["gripper"]
    np.testing.assert_allclose(out["points"], [T[:3, :3] @ [0.1, 0.2, 0.3] + T[:3, 3]], atol=1e-12)
    assert out["sensor"] == "gripper" and out["trusted"] is True
    # the same on panda with every joint given, into another link
    argv = [
        "resolve",
        "panda",
        "--sensor",
        "panda_hand",
        "--point",
        "0,0,0.1",
        "--target",
        "panda_link3",
    ]
    out = run_json(capsys, [*argv, *PANDA_ARGS, "--json"])
    links = oracle.forward_kinematics(get_entry("panda").urdf, PANDA_J)
    T = np.linalg.inv(links["panda_link3"]) @ links["panda_hand"]
    np.testing.assert_allclose(out["points"], [T[:3, :3] @ [0, 0, 0.1] + T[:3, 3]], atol=1e-12)


def test_a_sensor_attached_for_the_call(capsys):
    xyz, rpy = (0.05, -0.02, 0.1), (0.3, -0.2, 1.1)
    argv = [
        "resolve",
        "panda",
        "--sensor",
        "cam",
        "--sensor-at",
        "panda_link7",
        "--point",
        "0.2,0.1,0.9",
    ]
    argv += ["--sensor-xyz", ",".join(map(str, xyz)), "--sensor-rpy", ",".join(map(str, rpy))]
    out = run_json(capsys, [*argv, *PANDA_ARGS, "--json"])
    T7 = oracle.forward_kinematics(get_entry("panda").urdf, PANDA_J)["panda_link7"]
    p7 = _rpy(*rpy) @ [0.2, 0.1, 0.9] + xyz
    np.testing.assert_allclose(out["points"], [T7[:3, :3] @ p7 + T7[:3, 3]], atol=1e-12)
    one_error_line(
        capsys, ["resolve", "panda", "--sensor", "panda_hand", "--sensor-xyz", "0,0,1", "--point", "1,2,3"],
        "--sensor-xyz and --sensor-rpy go with --sensor-at LINK",
    )  # fmt: skip


def test_implausibly_far_detections_suggest_millimetres(capsys):
    # (120, -50, 310) "m" is 336 m from the camera, beyond its 20 m range: millimetres meant
    argv = ["resolve", "ur5_camera", "--sensor", "wrist_camera", "--point", "120,-50,310"]
    assert main(argv) == 0
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("warning: ")
    assert "336.2 m" in lines[0] and "pass --unit mm (now --unit m)" in lines[0]
    assert 'unit="' not in lines[0]
    assert main([*argv, "--unit", "mm"]) == 0 and capsys.readouterr().err == ""


# ------------------------------------------------------------- what was computed
def test_fk_and_lookup_text_name_the_base_frame_and_the_joints(capsys):
    assert main(["fk", "ur5_camera", "--joint", "elbow_joint=0.5", "--frames", "base"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "ur5_camera: poses T_world_<frame> in base frame world [m]"
    assert "  elbow_joint          +0.500000 rad  given" in lines
    assert "  wrist_1_joint        +0.000000 rad  * neutral (not given)" in lines
    # the link "base" is turned 180 degrees about z from the base frame "world"
    T = oracle.forward_kinematics(get_entry("ur5_camera").urdf, {})["base"]
    np.testing.assert_allclose(T[:3, :3], np.diag([-1.0, -1.0, 1.0]), atol=1e-12)
    assert "quat_xyzw (+0.000000, +0.000000, +1.000000, +0.000000)" in lines[-1]
    assert main(["lookup", "panda", "panda_hand", "panda_link0", "--joint", "panda_joint4=-1"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "panda (base frame panda_link0): T_panda_hand_panda_link0 [m]"
    assert "  panda_joint4         -1.000000 rad  given" in lines
    assert "  panda_finger_joint1  +0.000000 m    * neutral (not given)" in lines


def test_help_texts_name_the_base_frame_and_show_defaults(capsys):
    assert main(["resolve", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "default: the robot's base frame" in text and "'world' for ur5_camera" in text
    assert main(["bench", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "(default panda)" in text and "(default 10000)" in text
    assert main(["check", "--help"]) == 0
    assert "(default 20)" in capsys.readouterr().out


def _options(parser):
    for action in parser._actions:  # argparse offers no public list of a parser's actions
        if action.choices and isinstance(action.choices, dict):
            for name, sub in action.choices.items():
                yield from ((f"{name} {c}", a) for c, a in _options(sub))
        elif action.option_strings:
            yield "", action


def test_every_option_of_every_command_has_help():
    missing = [
        f"{cmd} {'/'.join(a.option_strings)}"
        for cmd, a in _options(build_parser())
        if not (a.help or "").strip()
    ]
    assert not missing
    assert len(list(_options(build_parser()))) > 100  # every subcommand was walked


def test_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"kinechain {kinechain.__version__}"


# --------------------------------------------------------------------- the CLI itself
def test_frames_with_spaces_after_commas(capsys):
    out = run_json(
        capsys, ["fk", "panda", "--frames", "panda_hand, panda_link1 ", *PANDA_ARGS, "--json"]
    )
    assert list(out["frames"]) == ["panda_hand", "panda_link1"]
    links = oracle.forward_kinematics(get_entry("panda").urdf, PANDA_J)
    for name in ("panda_hand", "panda_link1"):
        np.testing.assert_allclose(out["frames"][name]["matrix"], links[name], atol=1e-12)


def test_snapshot_refuses_a_non_html_output(capsys, tmp_path):
    png = tmp_path / "out.png"
    argv = ["snapshot", "worked_example_arm", "--meshes", "shapes", "-o", str(png)]
    one_error_line(
        capsys, argv, "a snapshot is an HTML page; give a name ending in .html (e.g. out.html)"
    )
    assert list(tmp_path.iterdir()) == []


def test_fk_of_a_directory_says_it_is_a_directory(capsys, tmp_path):
    one_error_line(capsys, ["fk", str(tmp_path)], f'"{tmp_path}" is a directory, not a URDF file')


def test_drift_plot_without_matplotlib_is_one_line_with_a_clone_hint(tmp_path):
    png = tmp_path / "d.png"
    code = (
        "import sys; sys.modules['matplotlib'] = None\n"
        "from kinechain.cli import main\n"
        f"sys.exit(main(['drift', '--iterations', '10', '--plot', {str(png)!r}]))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.splitlines() == [
        "kinechain drift: error: --plot needs matplotlib, which is not installed; "
        'pip install "kinechain[plot]" (from a clone: pip install ".[plot]")'
    ]
    assert not png.exists()


@pytest.mark.parametrize(
    ("value", "fragment"),
    [
        ("0", "argument --workers: 0 is out of range: give a whole number from 1 to 1024"),
        ("-2", "argument --workers: -2 is out of range"),
        ("x", "argument --workers: 'x' is not a whole number"),
    ],
)
def test_dataset_workers_is_a_bounded_positive_whole_number(capsys, tmp_path, value, fragment):
    argv = ["dataset", "poses", str(tmp_path), "--robot", "so100", "--frames", "gripper"]
    assert main([*argv, "--workers", value, "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert (
        len(err) == 1
        and err[0] == f"kinechain dataset poses: error: {fragment}"
        or fragment in err[0]
    )
