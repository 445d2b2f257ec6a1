"""``kinechain calibrate``: a samples file (JSON or CSV) of oracle-made exact data gives back
the hand-made mount; bad files are one line and exit 2."""

from __future__ import annotations

import json

import numpy as np
from scipy.spatial.transform import Rotation

import kinechain as kc
from kinechain.cli import main
from kinechain.verify import oracle

ROBOT = kc.load("ur5")
Q0 = np.array([0.0, -1.2, 1.5, -1.8, -1.57, 0.0])


def pose(rotvec, xyz):
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(rotvec).as_matrix()
    T[:3, 3] = xyz
    return T


X = pose([0.0, 0.0, np.pi / 2], [0.05, -0.02, 0.08])  # T_tool0_camera, by hand


def exact_data(n=8, seed=0, spread=0.35):
    tree = oracle.parse(str(kc.registry()["ur5"].urdf))
    Q = Q0 + np.random.default_rng(seed).normal(size=(n, 6)) * spread
    G = np.array([tree.forward_kinematics(dict(zip(ROBOT.joint_names, q)))["tool0"] for q in Q])
    Z = G[0] @ X @ pose([0.1, -0.1, 0.0], [0.0, 0.0, 0.5])
    return Q, np.linalg.inv(X) @ np.linalg.inv(G) @ Z


def test_calibrate_a_json_file(tmp_path, capsys):
    Q, M = exact_data()
    doc = {
        "camera": "cam",
        "target": "board",
        "samples": [
            {"joints": dict(zip(ROBOT.joint_names, q.tolist())), "T_camera_target": m.tolist()}
            for q, m in zip(Q, M)
        ],
    }
    f = tmp_path / "samples.json"
    f.write_text(json.dumps(doc))
    assert main(["calibrate", "ur5", "--samples", str(f), "--sensor-link", "tool0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["transform"]["to_frame"] == "tool0" and out["transform"]["from_frame"] == "cam"
    np.testing.assert_allclose(out["transform"]["matrix"], X, atol=1e-9)
    assert '<child link="cam"/>' in out["urdf_joint"] and out["outliers"] == [False] * 8
    assert main(["calibrate", "ur5", "--samples", str(f), "--sensor-link", "tool0"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("T_tool0_cam: xyz [m] (0.050000, -0.020000, 0.080000)")
    assert "8 samples, 0 outliers" in text


def test_calibrate_a_csv_file(tmp_path, capsys):
    Q, M = exact_data(seed=1)
    lines = [",".join([*ROBOT.joint_names, "x", "y", "z", "qx", "qy", "qz", "qw"])]
    for q, m in zip(Q, M):
        quat = Rotation.from_matrix(m[:3, :3]).as_quat()
        lines.append(",".join(f"{v:.17g}" for v in [*q, *m[:3, 3], *quat]))
    f = tmp_path / "samples.csv"
    f.write_text("\n".join(lines) + "\n")
    assert main(["calibrate", "ur5", "--samples", str(f), "--sensor-link", "tool0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(out["transform"]["matrix"], X, atol=1e-9)


def test_bad_samples_files_are_one_line_and_exit_2(tmp_path, capsys):
    f = tmp_path / "samples.csv"
    f.write_text("x,y,z\n1,2,3\n")
    assert main(["calibrate", "ur5", "--samples", str(f), "--sensor-link", "tool0"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("kinechain calibrate: error: samples file") and "lacks the columns" in err
    assert len(err.splitlines()) == 1
    Q, M = exact_data(n=2)
    doc = {"samples": [{"joints": q.tolist(), "T_camera_target": m.tolist()} for q, m in zip(Q, M)]}
    g = tmp_path / "two.json"
    g.write_text(json.dumps(doc))
    assert main(["calibrate", "ur5", "--samples", str(g), "--sensor-link", "tool0"]) == 2
    assert "needs at least 3 samples" in capsys.readouterr().err


def test_calibrate_a_json_file_of_pixels(tmp_path, capsys):
    import cv2

    Q, M = exact_data(n=16, seed=2, spread=0.1)
    u, v = np.meshgrid(np.arange(8) * 0.03, np.arange(6) * 0.03)
    board = np.stack([u.ravel() - 0.105, v.ravel() - 0.075, np.zeros(48)], axis=1)
    K = np.array([[600.0, 0.0, 320.0], [0.0, 600.0, 240.0], [0.0, 0.0, 1.0]])
    D = np.array([-0.1, 0.02, 0.0, 0.0, 0.0])
    rows = []
    for q, m in zip(Q, M):
        uv, _ = cv2.projectPoints(
            board, Rotation.from_matrix(m[:3, :3]).as_rotvec(), m[:3, 3], K, D
        )
        seen = [
            p.tolist() if 0 <= p[0] < 639 and 0 <= p[1] < 479 else None for p in uv.reshape(-1, 2)
        ]
        if sum(p is not None for p in seen) >= 24:  # poses seeing the board
            rows.append({"joints": q.tolist(), "pixels": seen})  # None: not found (outside)
    assert len(rows) >= 6
    rows[0]["pixels"][5] = None  # a corner not found
    intrinsics = {"fx": 600.0, "fy": 600.0, "cx": 320.0, "cy": 240.0, "width": 640,
                  "height": 480, "distortion": D.tolist()}  # fmt: skip
    doc = {"board": board.tolist(), "intrinsics": intrinsics, "samples": rows}
    f = tmp_path / "pixels.json"
    f.write_text(json.dumps(doc))
    assert main(["calibrate", "ur5", "--samples", str(f), "--sensor-link", "tool0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(out["transform"]["matrix"], X, atol=1e-9)
    assert out["residual_kind"] == "pixels" and out["joint_noise_estimated"] is True
    given = ["calibrate", "ur5", "--samples", str(f), "--sensor-link", "tool0"]
    assert main([*given, "--joint-noise", "1e-4", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["joint_noise_estimated"] is False and out["joint_sigmas"] == [1e-4] * 6
    np.testing.assert_allclose(out["transform"]["matrix"], X, atol=1e-9)
    assert main([*given, "--joint-noise", "1e-4"]) == 0
    assert "joint noise [rad or m]: 0.0001 (given)" in capsys.readouterr().out
    assert main([*given, "--joint-noise", "-1"]) == 2
    assert "--joint-noise" in capsys.readouterr().err
