"""A whole configuration in one flag (``--joints`` in ``robot.joint_names`` order), ``--config``
on every command that takes joint values, and ``--srdf FILE`` for an SRDF that is not beside
the robot file.

Expected values: the SRDF text read with ElementTree, the oracle's forward kinematics, and
the library's own calls with the same values (the CLI adds only the flags)."""

from __future__ import annotations

import json
import math
import shutil
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from kinechain.cli import main
from kinechain.loading import load
from kinechain.robot.registry import get_entry
from kinechain.verify import oracle

PANDA = load("panda")
#: Panda's joint values in joint_names order [rad, rad, ..., m (the finger)].
PANDA_Q = (0.3, -0.4, 0.2, -1.9, 0.1, 1.6, 0.5, 0.02)
PANDA_SRDF = PANDA.source.srdf.source


def _srdf_default() -> dict[str, float]:
    """Panda's SRDF state "default", read from the SRDF text (not through kinechain)."""
    root = ET.parse(PANDA_SRDF).getroot()
    state = next(gs for gs in root.iter("group_state") if gs.get("name") == "default")
    return {j.get("name"): float(j.get("value")) for j in state.iter("joint")}


def run_json(capsys, argv: list[str]) -> dict:
    assert main(argv) == 0, capsys.readouterr().err
    return json.loads(capsys.readouterr().out)


def one_error_line(capsys, argv: list[str], fragment: str) -> str:
    assert main(argv) == 2
    out = capsys.readouterr()
    lines = out.err.splitlines()
    assert out.out == "" and len(lines) == 1, out.err
    assert fragment in lines[0], lines[0]
    return lines[0]


#: Every command that takes joint values, with what it needs besides them.
COMMANDS = {
    "fk": ["fk", "panda", "--frames", "panda_hand"],
    "lookup": ["lookup", "panda", "panda_hand", "panda_link3"],
    "jacobian": ["jacobian", "panda", "panda_hand"],
    "resolve": ["resolve", "panda", "--sensor", "hand_camera", "--point", "0.01,0.02,0.3"],
    "project": ["project", "panda", "--sensor", "hand_camera", "--point", "0.5,0.1,0.4"],
}


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_joints_and_config_work_on_every_command_that_takes_joints(capsys, command):
    out = run_json(capsys, [*COMMANDS[command], "--joints", ",".join(map(str, PANDA_Q)), "--json"])
    assert out["joints"] == dict(zip(PANDA.joint_names, PANDA_Q)) and out["defaulted"] == []
    out = run_json(capsys, [*COMMANDS[command], "--config", "default", "--json"])
    assert out["joints"] == _srdf_default() and out["defaulted"] == []


def test_snapshot_takes_joints_and_config(capsys, tmp_path):
    page = str(tmp_path / "p.html")
    base = ["snapshot", "panda", "--meshes", "shapes", "-o", page]
    assert main([*base, "--joints", ",".join(map(str, PANDA_Q))]) == 0
    assert main([*base, "--config", "default"]) == 0
    assert capsys.readouterr().out.count(page) == 2
    one_error_line(capsys, [*base, "--joints", "0.1,0.2"], "--joints takes 8 values for panda")


def test_joints_poses_are_the_oracles(capsys):
    out = run_json(capsys, ["fk", "panda", "--joints", ",".join(map(str, PANDA_Q)), "--json"])
    T = oracle.forward_kinematics(get_entry("panda").urdf, dict(zip(PANDA.joint_names, PANDA_Q)))
    for link in ("panda_link4", "panda_hand", "panda_leftfinger"):
        np.testing.assert_allclose(out["frames"][link]["matrix"], T[link], atol=1e-12)


def test_joints_with_degrees_converts_angles_not_the_prismatic_finger(capsys):
    deg = (10.0, -20.0, 30.0, -100.0, 5.0, 90.0, 45.0, 0.03)
    out = run_json(capsys, ["fk", "panda", "--joints", ",".join(map(str, deg)), "--degrees", "--json"])  # fmt: skip
    expected = [math.radians(v) for v in deg[:7]] + [0.03]
    assert list(out["joints"].values()) == pytest.approx(expected, abs=1e-15)
    assert main(["fk", "panda", "--joints", ",".join(map(str, deg)), "--degrees"]) == 0
    text = capsys.readouterr().out
    assert "given -100 deg" in text and "+0.030000 m" in text


def test_joints_refusals_are_one_line_naming_the_count_and_the_joints(capsys):
    line = one_error_line(capsys, ["fk", "ur5", "--joints", "0.1,0.2"], "--joints takes 6 values")
    assert line == (
        "kinechain fk: error: --joints takes 6 values for ur5, one per joint in this order: "
        "shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, "
        "wrist_3_joint; got 2"
    )
    six = "--joints=0,0,0,0,0,0"
    one_error_line(
        capsys,
        ["fk", "ur5", six, "--joint", "elbow_joint=1"],
        "--joint elbow_joint=1 and --joints both set elbow_joint",
    )
    one_error_line(
        capsys,
        ["fk", "panda", "--joints=" + ",".join(map(str, PANDA_Q)), "--config", "default"],
        "--joints sets every joint of panda, leaving none to --config default",
    )
    one_error_line(capsys, ["fk", "ur5", "--joints", "1,,2"], "value 2 of 3: '' is not a number")
    one_error_line(capsys, ["fk", "ur5", "--joints", "-1,0"], "e.g. --joints=-0.1,0,0.5")
    # a value outside its limits: the CLI's limit message, as with --joint
    one_error_line(capsys, ["fk", "ur5", "--joints=0,0,10,0,0,0"], "did you mean --degrees?")


def test_srdf_flag_reads_an_srdf_that_is_not_beside_the_robot_file(capsys, tmp_path):
    urdf = tmp_path / "robot" / "arm.urdf"
    urdf.parent.mkdir()
    shutil.copy(get_entry("panda").urdf, urdf)
    srdf = tmp_path / "elsewhere" / "states.srdf"
    srdf.parent.mkdir()
    shutil.copy(PANDA_SRDF, srdf)
    line = one_error_line(capsys, ["fk", str(urdf), "--config", "default"], "default")
    assert "Named configurations: []" in line  # no SRDF beside arm.urdf
    out = run_json(capsys, ["fk", str(urdf), "--srdf", str(srdf), "--config", "default", "--json"])
    assert out["joints"] == _srdf_default()
    line = one_error_line(capsys, ["fk", str(urdf), "--srdf", str(tmp_path / "none.srdf")], "")
    assert (
        line.startswith("kinechain fk: error: argument --srdf: file ") and "does not exist" in line
    )


def test_srdf_flag_names_a_fifo_for_what_it_is(capsys, tmp_path):
    """A FIFO exists: it is refused as one (without opening it), not as a missing file."""
    import os

    fifo = tmp_path / "states.srdf"
    os.mkfifo(fifo)
    assert main(["fk", "panda", "--srdf", str(fifo)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith(
        f'argument --srdf: "{fifo}" is a FIFO (named pipe), not a file; give a file'
    )
