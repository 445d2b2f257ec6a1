"""Every CLI subcommand through main(argv), --json parsed back; user errors exit 2."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from kinechain.cli import main
from kinechain.loading import load


def run_json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_robots_json_lists_the_registry(capsys):
    from kinechain.robot.registry import registry

    out = run_json(capsys, ["robots", "--json"])
    names = {r["name"] for r in out["robots"]} | {f["name"] for f in out["failed"]}
    assert names == set(registry())
    panda = next(r for r in out["robots"] if r["name"] == "panda")
    states = panda.pop("named_configurations")
    assert panda == {
        "name": "panda",
        "dof": 8,
        "links": 13,
        "floating_base": False,
        "source": "example-robot-data",
        "description": "Franka Emika Panda arm with gripper",
        "base_frame": "panda_link0",
    }
    # the named states, against the SRDF text parsed here with ElementTree
    import xml.etree.ElementTree as ET

    root = ET.parse(load("panda").source.srdf.source).getroot()
    expected = {
        gs.get("name"): {j.get("name"): float(j.get("value")) for j in gs.iter("joint")}
        for gs in root.iter("group_state")
    }
    assert states == expected and states["default"]["panda_joint4"] == -2.35619
    ur5 = next(r for r in out["robots"] if r["name"] == "ur5_camera")
    assert ur5["base_frame"] == "world"
    assert {f["name"] for f in out["failed"]} == {"ur_ur3", "alex_psyonic_hands"}
    assert all(f["reason"] for f in out["failed"])


def test_robots_table(capsys):
    assert main(["robots"]) == 0
    out = capsys.readouterr().out
    assert "ur5_camera" in out and "robots load, 2 cannot" in out


def test_fk_json_matches_the_library(capsys):
    out = run_json(
        capsys, ["fk", "worked_example_arm", "--joint", "wrist_joint=90", "--degrees", "--json"]
    )
    assert out["robot"] == "worked_example_arm" and out["base_frame"] == "base"
    assert out["unit"] == "m" and out["joints"] == {"wrist_joint": pytest.approx(math.pi / 2)}
    # camera offset (0.5, 0, 0.25) swung by 90 deg about z
    np.testing.assert_allclose(out["frames"]["camera"]["translation"], [0, 0.5, 1.25], atol=1e-12)
    q = out["frames"]["camera"]["quaternion_xyzw"]
    np.testing.assert_allclose(q, [0, 0, math.sin(math.pi / 4), math.cos(math.pi / 4)], atol=1e-12)
    assert set(out["frames"]) == {"base", "wrist", "camera"}


def test_fk_continuous_joint_takes_plain_angles(capsys):
    a = run_json(capsys, ["fk", "double_pendulum_continuous", "--joint", "joint1=0.5", "--json"])
    b = run_json(
        capsys,
        ["fk", "double_pendulum_continuous", "--joint", f"joint1={0.5 + 2 * math.pi}", "--json"],
    )
    assert a["joints"]["joint1"] == 0.5
    for link in a["frames"]:
        np.testing.assert_allclose(
            a["frames"][link]["matrix"], b["frames"][link]["matrix"], atol=1e-12
        )


def test_fk_frames_option_and_urdf_path(capsys):
    robot = load("three_link_arm")
    out = run_json(capsys, ["fk", str(robot.source.entry.urdf), "--frames", "gripper", "--json"])
    assert list(out["frames"]) == ["gripper"] and out["robot"] == "three_link_arm"


def test_lookup_json(capsys):
    from kinechain.robot.registry import get_entry
    from kinechain.verify import oracle

    j = load("panda").random_configuration(seed=2)
    argv = ["lookup", "panda", "panda_hand", "panda_link0", "--json"]
    argv += [a for n, v in j.items() for a in ("--joint", f"{n}={v!r}")]
    out = run_json(capsys, argv)
    # the oracle: plain 4x4 products of the URDF text, T_hand_link0 = inv(T_link0_hand)
    links = oracle.forward_kinematics(get_entry("panda").urdf, j)
    expected = np.linalg.inv(links["panda_link0"]) @ links["panda_hand"]
    np.testing.assert_allclose(out["matrix"], np.linalg.inv(expected), atol=1e-12)
    np.testing.assert_allclose(out["translation"], np.linalg.inv(expected)[:3, 3], atol=1e-12)
    assert (out["target"], out["source"], out["unit"]) == ("panda_hand", "panda_link0", "m")
    assert out["joints"] == pytest.approx(j, abs=0) and out["defaulted"] == []


def test_check_all_text(capsys):
    from kinechain.robot.registry import registry

    assert main(["check", "--all", "--samples", "0"]) == 0
    captured = capsys.readouterr()
    lines = captured.out.splitlines()
    assert lines[0].split() == [
        "robot",
        "dof",
        "links",
        "samples",
        "max",
        "|dt|",
        "[m]",
        "max",
        "|dR|",
        "[rad]",
        "verdict",
    ]
    rows = [line.split() for line in lines[1:] if line.endswith((" pass", " FAIL"))]
    skipped = [line.split(":")[0] for line in lines if ": not checked, cannot be loaded: " in line]
    assert sorted(skipped) == ["alex_psyonic_hands", "ur_ur3"]
    assert sorted(r[0] for r in rows) == sorted(set(registry()) - set(skipped))
    for _name, _dof, links, samples, dt, dr, verdict in rows:
        assert verdict == "pass" and int(samples) == 5  # neutral and 4 corners
        assert float(dt) < 1e-9 and float(dr) < 1e-9 and int(links) >= 1
    assert lines[-1] == f"{len(rows)}/{len(rows)} robots pass (tolerances 1e-9 m, 1e-9 rad)"
    n = len(registry())
    progress = [line for line in captured.err.splitlines() if line.startswith("[")]
    assert progress == [f"[{i}/{n}] {name}" for i, name in enumerate(registry(), 1)]
    others = [line for line in captured.err.splitlines() if not line.startswith("[")]
    assert len(others) == 1  # the registry's files' warnings, summarised
    assert others[0].startswith("warning: ") and others[0].endswith(
        " warnings about the registry's files; --verbose shows them"
    )


def test_check_json_and_exit_code(capsys):
    out = run_json(capsys, ["check", "ur5", "panda", "--samples", "3", "--json"])
    assert out["passed"] is True
    assert [r["robot"] for r in out["robots"]] == ["ur5", "panda"]
    row = out["robots"][0]
    assert row["dof"] == 6 and row["samples"] == 8 and row["max_translation_error"] < 1e-9


def test_drift_json(capsys):
    out = run_json(capsys, ["drift", "--iterations", "10", "--json"])
    assert {(r["dtype"], r["reproject_every"]) for r in out["runs"]} == {
        (d, c) for d in ("float64", "float32") for c in (1, 10, None)
    }
    assert all(r["iterations"] == 10 for r in out["runs"])


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["fk", "pandaa"], 'did you mean "panda"'),
        (["fk", "panda", "--joint", "panda_joint9=0"], 'Joint "panda_joint9" is not a joint'),
        (["fk", "panda", "--joint", "panda_joint1"], "NAME=VALUE"),
        (["fk", "panda", "--joint", "panda_joint1=abc"], "is not a number"),
        (["fk", "panda", "--joint", "panda_joint1=nan"], "finite"),
        (["fk", "panda", "--joint", "panda_joint4=1"], "outside its limits"),
        (["fk", "panda", "--frames", "panda_hnd"], 'did you mean "panda_hand"'),
        (["lookup", "panda", "panda_hand", "nowhere"], 'Frame "nowhere"'),
        (["check"], "--all"),
    ],
)
def test_user_errors_are_one_line_on_stderr_and_exit_2(capsys, argv, fragment):
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], captured.err


def test_debug_shows_the_traceback():
    from kinechain import RobotNotFoundError

    with pytest.raises(RobotNotFoundError):
        main(["--debug", "fk", "pandaa"])


def test_python_dash_m_runs_the_same_cli():
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "kinechain",
            "lookup",
            "worked_example_arm",
            "base",
            "camera",
            "--json",
        ],
        capture_output=True,
        text=True,
        check=True,
        timeout=120,
    )
    np.testing.assert_allclose(json.loads(out.stdout)["translation"], [0.5, 0, 1.25], atol=1e-15)


def test_tour_runs_and_prints_the_worked_example(capsys, tmp_path):
    assert main(["tour", "--out-dir", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "p_base = (0.800, 0.100, 1.450)" in out
    assert "FrameMismatchError" in out and "PASS" in out
    assert "trusted (tolerance 1e-6 m)" in out
    assert 'section 4.4, "A Rigid Body, Indifferent to Your Coordinate Choices"' in out
    assert "shared/seed" not in out  # a clone has no copy of the source document
    assert "poses T_world_<frame> in its base frame 'world' [m]" in out
    assert "     shoulder_pan_joint   +0.8100 rad" in out.splitlines()
    page = tmp_path / "kinechain-tour.html"
    assert f"{page} (" in out and page.stat().st_size > 100_000


def test_tour_robot_option(capsys, tmp_path):
    # worked_example_arm: identity rotations, camera 0.5 m forward and 0.25 m up from the
    # wrist, 1 m above the base; its wrist_camera sits on the camera link
    assert main(["tour", "--robot", "worked_example_arm", "--out-dir", str(tmp_path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert (
        "2. worked_example_arm: 1 joints, 3 links; poses T_base_<frame> in its base frame 'base' [m]"
        in lines
    )
    assert "     wrist_joint  +0.0000 rad  * neutral (not given)" in lines
    assert any(
        l.strip().startswith("T_base_camera") and "xyz (0.500, 0.000, 1.250)" in l for l in lines
    )
    # the mug (0.12, -0.05, 0.31) in the camera frame is at (0.62, -0.05, 1.56) in base
    assert "   x right, y down) is at (0.620, -0.050, 1.560) m in the base frame 'base'" in lines
    # 2 mrad about the wrist's z axis through (0, 0, 1): sigma = 0.002 * (|y|, |x|, 0) [m]
    assert "   with 2 mrad of joint noise its 1-sigma is (0.100, 1.240, 0.000) mm" in lines
    assert (tmp_path / "kinechain-tour.html").is_file()


def test_snapshot_json_and_title(capsys, tmp_path):
    page = tmp_path / "arm.html"
    argv = ["snapshot", "worked_example_arm", "--meshes", "shapes", "-o", str(page)]
    out = run_json(capsys, [*argv, "--title", "Arm <1> & co", "--json"])
    assert out["path"] == str(page) and out["size_bytes"] == page.stat().st_size
    assert out["meshes"] == "shapes" and out["warnings"] == []
    assert isinstance(out["objects"], int) and out["objects"] > 3 and out["seconds"] > 0
    text = page.read_text(encoding="utf-8")
    assert "<title>Arm &lt;1&gt; &amp; co</title>" in text
    assert main(argv) == 0
    assert capsys.readouterr().out == f"{page} ({page.stat().st_size} bytes)\n"
    assert "<title>worked_example_arm" in page.read_text(encoding="utf-8")


def test_resolve_one_sigma_lines(capsys):
    # (0.3, 0.1, 0.2) in the camera is (0.8, 0.1, 1.45) in base; 10 mrad on the wrist (z axis
    # through the origin in x, y): sigma = 0.01 * (|y|, |x|, 0) = (0.001, 0.008, 0) m
    argv = ["resolve", "worked_example_arm", "--sensor", "wrist_camera", "--point", "0.3,0.1,0.2"]
    assert main([*argv, "--joint-sigma", "0.01"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert "  [0] 1-sigma (0.001000, 0.008000, 0.000000) m" in lines
    out = run_json(capsys, [*argv, "--joint-sigma", "0.01", "--json"])
    expected = np.zeros((3, 3))
    expected[:2, :2] = 1e-4 * np.outer([-0.1, 0.8], [-0.1, 0.8])  # sigma^2 J J^T, J = (-y, x, 0)
    np.testing.assert_allclose(out["covariance"], [expected], atol=1e-15)


def test_drift_table_and_plot(capsys, tmp_path):
    pytest.importorskip("matplotlib")
    png = tmp_path / "drift.png"
    assert main(["drift", "--iterations", "10,50", "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "float32" in out and "float64" in out and f"plot: {png}" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
