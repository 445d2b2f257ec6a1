"""``kinechain ik`` and ``kinechain check --ik``: the printed joints put the frame at the
target by the oracle, unreachable targets are one line and exit 2, approximate answers exit 1."""

from __future__ import annotations

import json

import numpy as np
import pytest

import kinechain as kc
from kinechain.cli import main
from kinechain.verify.oracle import forward_kinematics

PANDA = kc.load("panda")
UR5_JOINTS = kc.load("ur5").joint_names
TARGET = ["--xyz", "0.5,0.1,0.3", "--rpy", "3.141592653589793,0,0"]


def test_ik_json_joints_reach_the_target_by_the_oracle(capsys):
    assert main(["ik", "panda", "panda_hand", *TARGET, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["converged"] and out["confirmed"] and out["units"]["panda_joint1"] == "rad"
    assert out["units"]["panda_finger_joint1"] == "m"
    pose = forward_kinematics(PANDA.source.urdf.text, out["joints"])["panda_hand"]
    expected = kc.Transform.from_xyz_rpy([0.5, 0.1, 0.3], [np.pi, 0, 0], to_frame="panda_link0",
                                         from_frame="panda_hand").matrix  # fmt: skip
    assert np.abs(pose - expected).max() <= 2e-6


def test_ik_text_prints_every_joint_with_its_unit_and_the_residuals(capsys):
    assert main(["ik", "ur5", "tool0", "--xyz", "0.4,0.1,0.3", "--position-only",
                 "--from", "0,-1,1,0,0,0"]) == 0  # fmt: skip
    out = capsys.readouterr().out
    assert "tool0 at T_world_tool0 (position): converged" in out
    assert "(confirmed)" in out and out.count(" rad\n") == 6
    values = [float(line.split()[1]) for line in out.splitlines()[2:]]
    p = forward_kinematics(kc.load("ur5").source.urdf.text, dict(zip(UR5_JOINTS, values)))["tool0"]
    assert np.abs(p[:3, 3] - [0.4, 0.1, 0.3]).max() <= 2e-6


def test_an_unreachable_target_is_one_line_and_exit_2(capsys):
    assert main(["ik", "panda", "panda_hand", "--xyz", "2.5,0,0.3", "--time-budget", "0.01"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and len(captured.err.strip().splitlines()) == 1
    assert "no solution for frame" in captured.err and "--time-budget" in captured.err
    assert "--allow-approximate to print the best (exit 1)" in captured.err
    argv = ["ik", "panda", "panda_hand", "--xyz", "2.5,0,0.3", "--time-budget", "0.01",
            "--allow-approximate", "--json"]  # fmt: skip
    assert main(argv) == 1
    out = json.loads(capsys.readouterr().out)
    assert not out["converged"] and out["position_error_m"] > 1.0


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["--from", "ready"], "--from takes a named state of panda (default)"),
        (["--free", "panda_finger_joint2"], "--free ...,panda_finger_joint1"),
        (["--quat", "0,0,0,1"], "give the orientation once"),
    ],
)
def test_bad_ik_flags_are_one_line(capsys, argv, fragment):
    assert main(["ik", "panda", "panda_hand", *TARGET, *argv]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and fragment in err


def test_check_ik_solves_and_confirms(capsys):
    assert main(["check", "three_link_arm", "ur5", "--ik", "--samples", "3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [r["solved"] for r in out["ik"]] == [3, 3] and out["passed"]
    assert all(r["oracle_position_error"] <= 1e-6 for r in out["ik"])
