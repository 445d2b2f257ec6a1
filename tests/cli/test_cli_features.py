"""CLI commands and flags for the features of issues 15, 16, 17 and 19: ``jacobian``,
``check --jacobians``, ``project``, ``resolve --camera-info``, ``--config``, xacro
arguments, robot warnings and ``snapshot --no-check-limits`` (``bench --single``: tests/bench).

Expected values: by hand, from the oracle, or from OpenCV (an outside peer)."""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from kinechain.cli import main
from kinechain.robot.registry import get_entry
from kinechain.verify import oracle

#: sensor_msgs' optical frame in camera_link (z forward, x right, y down), by hand.
R_BODY_OPTICAL = np.array([[0, 0, 1], [-1, 0, 0], [0, -1, 0]], float)
UR5_J = {
    "shoulder_pan_joint": 0.4,
    "shoulder_lift_joint": -0.9,
    "elbow_joint": -1.1,
    "wrist_2_joint": 0.7,
}
UR5_ARGS = [f"--joint={k}={v}" for k, v in UR5_J.items()]


def _csv(values) -> str:
    return ",".join(repr(float(v)) for v in values)


def run_json(capsys, argv: list[str], code: int = 0) -> dict:
    assert main(argv) == code, capsys.readouterr().err
    return json.loads(capsys.readouterr().out)


def one_error_line(capsys, argv: list[str], fragment: str) -> str:
    assert main(argv) == 2
    out = capsys.readouterr()
    lines = out.err.splitlines()
    assert out.out == "" and len(lines) == 1, out.err
    assert lines[0].startswith(f"kinechain {argv[0]}: error: ") and fragment in lines[0], lines[0]
    return lines[0]


# --------------------------------------------------------------------- issue 16
def test_jacobian_of_the_worked_example_by_hand(capsys):
    # camera origin p = (0.5 cos q, 0.5 sin q, 1.25); the wrist turns about z through (0, 0, 1):
    # v = z x (p - (0, 0, 1)) = (-0.5 sin q, 0.5 cos q, 0), w = (0, 0, 1)
    q = 0.5
    out = run_json(
        capsys, ["jacobian", "worked_example_arm", "camera", f"--joint=wrist_joint={q}", "--json"]
    )
    assert (out["frame"], out["expressed_in"], out["base_frame"]) == ("camera", "base", "base")
    assert out["columns"] == ["wrist_joint"] and out["rows"] == ["vx", "vy", "vz", "wx", "wy", "wz"]
    expected = [[-0.5 * math.sin(q)], [0.5 * math.cos(q)], [0], [0], [0], [1]]
    np.testing.assert_allclose(out["matrix"], expected, atol=1e-12)
    # in the camera's own frame (turned by q with the wrist): the same twist rotated by Rz(-q)
    out = run_json(
        capsys, ["jacobian", "worked_example_arm", "camera", f"--joint=wrist_joint={q}", "--expressed-in", "camera", "--json"]
    )  # fmt: skip
    np.testing.assert_allclose(out["matrix"], [[0], [0.5], [0], [0], [0], [1]], atol=1e-12)
    assert main(["jacobian", "worked_example_arm", "camera", f"--joint=wrist_joint={q}"]) == 0
    text = capsys.readouterr().out
    assert "expressed in base (base frame base)" in text
    assert "  vx [m/s]      -0.239713\n  vy [m/s]      +0.438791\n" in text  # 6 x dof, as --json


def _printed_jacobian(text: str) -> tuple[list[str], list[str], np.ndarray]:
    """(row labels, column names, matrix) of the table ``kinechain jacobian`` prints."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.split()[:1] == ["row"])
    columns = lines[start].split()[1:]
    rows = [line.split() for line in lines[start + 1 :]]
    return [r[0] for r in rows], columns, np.array([[float(x) for x in r[2:]] for r in rows])


def test_jacobian_text_is_six_by_dof_like_the_library_and_the_json(capsys):
    """The README's orientation: 6 rows vx vy vz wx wy wz, one column per joint."""
    from kinechain.loading import load

    ur5 = load("ur5")
    J = ur5.jacobian("tool0", UR5_J)
    assert main(["jacobian", "ur5", "tool0", *UR5_ARGS]) == 0
    labels, columns, M = _printed_jacobian(capsys.readouterr().out)
    assert labels == ["vx", "vy", "vz", "wx", "wy", "wz"] and columns == list(ur5.joint_names)
    assert M.shape == (6, 6)
    np.testing.assert_allclose(M, np.asarray(J.matrix), atol=5e-7)  # printed to 6 decimals
    # a 12-joint robot: 6 lines of 12 numbers; --json's matrix has the same orientation
    solo = ["jacobian", "solo12", "FL_FOOT", "--joint=FL_KFE=-1.2", "--joint=HR_HFE=0.4"]
    assert main(solo) == 0
    labels, columns, M = _printed_jacobian(capsys.readouterr().out)
    out = run_json(capsys, [*solo, "--json"])
    assert M.shape == (6, 12) and columns == out["columns"] and labels == out["rows"]
    np.testing.assert_allclose(M, out["matrix"], atol=5e-7)
    J = load("solo12").jacobian("FL_FOOT", {"FL_KFE": -1.2, "HR_HFE": 0.4})
    np.testing.assert_allclose(out["matrix"], np.asarray(J.matrix), atol=1e-15)


def test_jacobian_against_the_oracle(capsys):
    panda = get_entry("panda").urdf
    j = {f"panda_joint{k}": v for k, v in zip(range(1, 8), (0.3, -0.4, 0.2, -1.9, 0.1, 1.6, 0.5))}
    argv = ["jacobian", "panda", "panda_hand", "--expressed-in", "panda_link4", "--json"]
    out = run_json(capsys, argv + [f"--joint={k}={v}" for k, v in j.items()])
    tree = oracle.parse(panda)
    J = tree.jacobian("panda_hand", j, expressed_in="panda_link4")
    assert out["columns"] == list(tree.jacobian_columns())
    np.testing.assert_allclose(out["matrix"], J, atol=1e-12)
    # a floating base: six base columns first
    out = run_json(capsys, ["jacobian", "solo12", "FL_FOOT", "--include-base", "--json"])
    J = oracle.parse(get_entry("solo12").urdf).jacobian("FL_FOOT", {}, include_base=True)
    assert out["columns"][:6] == ["base:vx", "base:vy", "base:vz", "base:wx", "base:wy", "base:wz"]
    assert len(out["columns"]) == 18
    np.testing.assert_allclose(out["matrix"], J, atol=1e-12)


def test_check_with_jacobians(capsys):
    assert main(["check", "panda", "--samples", "2", "--jacobians"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert "max |dJ|" in lines[0] and lines[1].split()[-1] == "pass"
    largest = float(lines[-1].rsplit("largest Jacobian error ", 1)[1])
    assert 0.0 <= largest < 1e-12 and float(lines[1].split()[-2]) == largest
    out = run_json(capsys, ["check", "panda", "--samples", "2", "--jacobians", "--json"])
    assert out["robots"][0]["max_jacobian_error"] == pytest.approx(largest, abs=1e-15)


# --------------------------------------------------------------------- issue 15
def _camera_info(tmp_path, D: list[float]) -> tuple[str, np.ndarray]:
    K = np.array([[602.5, 0.0, 318.4], [0.0, 598.1, 243.2], [0.0, 0.0, 1.0]])
    text = "\n".join(
        [
            "image_width: 640",
            "image_height: 480",
            "camera_name: wrist",
            f"camera_matrix: {{rows: 3, cols: 3, data: [{_csv(K.ravel())}]}}",
            "distortion_model: plumb_bob",
            f"distortion_coefficients: {{rows: 1, cols: 5, data: [{_csv(D)}]}}",
            "rectification_matrix: {rows: 3, cols: 3, data: [1, 0, 0, 0, 1, 0, 0, 0, 1]}",
            f"projection_matrix: {{rows: 3, cols: 4, data: [{_csv(np.hstack([K, [[0], [0], [0]]]).ravel())}]}}",
        ]
    )
    path = tmp_path / "wrist.yaml"
    path.write_text(text + "\n")
    return str(path), K


def test_resolve_with_camera_info_inverts_opencv(capsys, tmp_path):
    cv2 = pytest.importorskip("cv2")
    D = [-0.28, 0.07, 8e-4, -5e-4, 0.0]
    path, K = _camera_info(tmp_path, D)
    P = np.array([[0.21, -0.12, 0.8], [-0.3, 0.2, 1.4]])  # optical frame [m]
    uv = cv2.projectPoints(P, np.zeros(3), np.zeros(3), K, np.array(D))[0].reshape(-1, 2)
    argv = ["resolve", "ur5_camera", "--sensor", "wrist_camera", "--camera-info", path, "--json"]
    for (u, v), z in zip(uv, P[:, 2]):
        argv += [f"--pixel={_csv((u, v))}", f"--depth={float(z)!r}"]
    out = run_json(capsys, argv + UR5_ARGS)
    T = oracle.forward_kinematics(get_entry("ur5_camera").urdf, UR5_J)["camera_link"]
    expected = (T[:3, :3] @ R_BODY_OPTICAL @ P.T).T + T[:3, 3]
    np.testing.assert_allclose(out["points"], expected, rtol=0, atol=1e-9)
    assert out["sensor"] == "wrist_camera" and out["trusted"] is True


def test_project_by_hand_and_behind_the_camera(capsys):
    T = oracle.forward_kinematics(get_entry("ur5_camera").urdf, UR5_J)["camera_link"]
    P = np.array([0.1, -0.05, 0.9])  # optical frame [m]; fx = fy = 615, cx = 320, cy = 240
    world = T[:3, :3] @ R_BODY_OPTICAL @ P + T[:3, 3]
    behind = T[:3, :3] @ R_BODY_OPTICAL @ [0, 0, -1.0] + T[:3, 3]
    argv = ["project", "ur5_camera", "--sensor", "wrist_camera", "--json"]
    argv += [f"--point={_csv(world)}", f"--point={_csv(behind)}"]
    out = run_json(capsys, argv + UR5_ARGS)
    uv = [615 * 0.1 / 0.9 + 320, 615 * -0.05 / 0.9 + 240]
    np.testing.assert_allclose(out["pixels"][0], uv, rtol=0, atol=1e-9)
    assert out["pixels"][1] is None and out["visible"] == [True, False]
    assert out["frame"] == "world" and out["unit"] == "px"


def test_project_with_camera_info_matches_opencv(capsys, tmp_path):
    cv2 = pytest.importorskip("cv2")
    D = [-0.28, 0.07, 8e-4, -5e-4, 0.0]
    path, K = _camera_info(tmp_path, D)
    P = np.array([0.21, -0.12, 0.8])
    T = oracle.forward_kinematics(get_entry("ur5_camera").urdf, UR5_J)["camera_link"]
    world = T[:3, :3] @ R_BODY_OPTICAL @ P + T[:3, 3]
    argv = ["project", "ur5_camera", "--sensor", "wrist_camera", "--camera-info", path, "--json"]
    out = run_json(capsys, argv + [f"--point={_csv(world)}"] + UR5_ARGS)
    uv = cv2.projectPoints(P[None], np.zeros(3), np.zeros(3), K, np.array(D))[0].reshape(2)
    np.testing.assert_allclose(out["pixels"][0], uv, rtol=0, atol=1e-9)


# --------------------------------------------------------------------- issue 17
def _srdf_states(robot_name: str) -> dict[str, dict[str, float]]:
    from kinechain.loading import load

    root = ET.parse(load(robot_name).source.srdf.source).getroot()
    return {
        gs.get("name"): {j.get("name"): float(j.get("value")) for j in gs.iter("joint")}
        for gs in root.iter("group_state")
    }


def test_config_takes_the_srdf_state(capsys):
    state = _srdf_states("panda")["default"]
    out = run_json(
        capsys, ["fk", "panda", "--config", "default", "--frames", "panda_hand", "--json"]
    )
    assert out["joints"] == state and out["defaulted"] == []
    T = oracle.forward_kinematics(get_entry("panda").urdf, state)["panda_hand"]
    np.testing.assert_allclose(out["frames"]["panda_hand"]["matrix"], T, atol=1e-12)
    # --joint overrides one joint of the state
    argv = ["lookup", "panda", "panda_link0", "panda_hand", "--config", "default", "--json"]
    out = run_json(capsys, argv + ["--joint", "panda_joint1=0.3"])
    T = oracle.forward_kinematics(get_entry("panda").urdf, {**state, "panda_joint1": 0.3})[
        "panda_hand"
    ]
    np.testing.assert_allclose(out["matrix"], T, atol=1e-12)
    assert main(["fk", "panda", "--config", "default", "--joint", "panda_joint1=0.3"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert "  panda_joint1         +0.300000 rad  given" in lines
    assert "  panda_joint2         -0.785398 rad  --config default" in lines
    line = one_error_line(capsys, ["fk", "panda", "--config", "defualt"], 'did you mean "default"')
    assert line.endswith(
        "(kinechain robots ROBOT lists them; --srdf FILE reads an SRDF that is not beside the robot file)"
    )


def test_robot_warnings_go_to_stderr(capsys, tmp_path):
    urdf = tmp_path / "cube.urdf"
    urdf.write_text(
        '<robot name="cube"><link name="a"/><link name="b"/><joint name="j" type="revolute">'
        '<parent link="a"/><child link="b"/><axis xyz="0 0 1"/>'
        '<limit lower="1" upper="-1" effort="1" velocity="1"/></joint></robot>'
    )
    assert main(["fk", str(urdf), "--joint", "j=3", "--frames", "b", "--json"]) == 0
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f'warning: {urdf}:1: joint "j"')
    assert "lower is above upper" in lines[0]
    q = json.loads(captured.out)["frames"]["b"]["quaternion_xyzw"]  # Rz(3), unlimited
    np.testing.assert_allclose(q, [0, 0, math.sin(1.5), math.cos(1.5)], atol=1e-12)


def test_xacro_arguments_and_package_dirs(capsys, tmp_path):
    pytest.importorskip("xacro")
    pkg = tmp_path / "mypkg"
    pkg.mkdir()
    (pkg / "part.xacro").write_text(
        '<robot xmlns:xacro="http://www.ros.org/wiki/xacro"><xacro:property name="h" value="0.3"/></robot>'
    )
    main_file = tmp_path / "bot.urdf.xacro"
    main_file.write_text(
        '<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="xbot">'
        '<xacro:arg name="len" default="0.5"/><xacro:include filename="$(find mypkg)/part.xacro"/>'
        '<link name="base"/><link name="tip"/><joint name="j" type="revolute"><parent link="base"/>'
        '<child link="tip"/><origin xyz="$(arg len) 0 ${h}"/><axis xyz="0 0 1"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
    )
    argv = ["lookup", str(main_file), "base", "tip", "--package-dir", f"mypkg={pkg}", "--json"]
    out = run_json(capsys, argv + ["--xacro-arg", "len=0.7", "--joint", "j=0.5"])
    np.testing.assert_allclose(out["translation"], [0.7, 0.0, 0.3], atol=1e-15)
    np.testing.assert_allclose(
        out["quaternion_xyzw"], [0, 0, math.sin(0.25), math.cos(0.25)], atol=1e-15
    )
    out = run_json(capsys, argv)
    np.testing.assert_allclose(out["translation"], [0.5, 0.0, 0.3], atol=1e-15)


def test_snapshot_takes_no_check_limits(capsys, tmp_path):
    page = tmp_path / "x.html"
    argv = ["snapshot", "panda", "--meshes", "shapes", "--joint", "panda_joint4=1", "-o", str(page)]
    line = one_error_line(capsys, argv, "pass --no-check-limits to accept it")
    assert "check_limits=" not in line and not page.exists()
    out = run_json(capsys, [*argv, "--no-check-limits", "--json"])
    assert out["path"] == str(page) and page.stat().st_size == out["size_bytes"]


def test_project_and_camera_info_refusals(capsys, tmp_path):
    argv = ["project", "ur5_camera", "--sensor", "wrist_camera", "--point", "0,0,1"]
    one_error_line(
        capsys,
        [*argv, "--no-check-limits"],
        "kinechain project takes configurations within the limits only",
    )
    missing = tmp_path / "none.yaml"
    one_error_line(
        capsys,
        [*argv, "--camera-info", str(missing)],
        f'argument --camera-info: file "{missing}" does not exist',
    )
    one_error_line(
        capsys,
        [*argv, "--camera-info", str(tmp_path)],
        f'argument --camera-info: "{tmp_path}" is a directory',
    )


def test_digits_of_other_scripts_are_not_numbers(capsys):
    """Python's float() reads "١" (Arabic-Indic one) as 1.0 and re's \\d matches it."""
    one_error_line(
        capsys,
        ["fk", "ur5_camera", "--joint", "shoulder_pan_joint=\u0661"],
        "'\u0661' is not a number",
    )
    one_error_line(
        capsys, ["check", "ur5", "--samples", "\u0663"], "'\u0663' is not a whole number"
    )
