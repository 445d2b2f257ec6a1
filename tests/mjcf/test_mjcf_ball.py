"""Ball joints: three continuous joints ``<name>__x``, ``__y``, ``__z`` through the joint's
anchor, ``R = Rx(x) Ry(y) Rz(z)`` in the body frame. MuJoCo, given the quaternion
``qx * qy * qz`` of those angles as the joint's qpos, must agree on every body and site, as
must the MJCF oracle; inverse kinematics moves them like any joint."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import kinechain as kc
from kinechain.verify.oracle_mjcf import parse_mjcf

MODEL = Path(__file__).parent / "ball" / "ball_chain.xml"
TOLERANCE = 1e-9
BALLS = ("shoulder", "elbow", "joint3")


def test_a_ball_joint_is_three_angles_named_after_it():
    robot = kc.load(MODEL)
    want = [f"shoulder__{c}" for c in "xyz"] + ["twist"]
    want += [f"{b}__{c}" for b in BALLS[1:] for c in "xyz"]
    assert list(robot.joint_names) == want
    assert all(robot.joints[n].type == "continuous" for n in want if n != "twist")
    assert {"upper", "fore", "body4", "grip", "site1"} <= set(robot.frame_names)


def test_every_body_and_site_agrees_with_mujoco_and_the_oracle():
    mujoco = pytest.importorskip("mujoco")
    model = mujoco.MjModel.from_xml_path(str(MODEL))
    data = mujoco.MjData(model)
    robot = kc.load(MODEL)
    tree = parse_mjcf(MODEL)
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(10):
        values = {n: float(rng.uniform(-3.0, 3.0)) for n in robot.joint_names}
        values["twist"] = float(rng.uniform(-2.0, 2.0))
        for j in range(model.njnt):
            a = model.jnt_qposadr[j]
            name = model.joint(j).name or f"joint{j}"
            if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_BALL:
                q = np.array([1.0, 0, 0, 0])
                for c, axis in zip("xyz", np.eye(3)):
                    turn = np.zeros(4)
                    mujoco.mju_axisAngle2Quat(turn, axis, values[f"{name}__{c}"])
                    mujoco.mju_mulQuat(q, q.copy(), turn)
                data.qpos[a : a + 4] = q
            else:
                data.qpos[a] = values[name]
        mujoco.mj_kinematics(model, data)
        state = robot.at(values)
        oracle = tree.forward_kinematics(values)
        frames = {model.body(b).name or f"body{b}": (data.xpos[b], data.xmat[b])
                  for b in range(1, model.nbody)}  # fmt: skip
        frames |= {model.site(s).name or f"site{s}": (data.site_xpos[s], data.site_xmat[s])
                   for s in range(model.nsite)}  # fmt: skip
        for frame, (p, R) in frames.items():
            for T in (np.asarray(state[frame].matrix), oracle[frame]):
                assert np.abs(T[:3, 3] - p).max() <= TOLERANCE, frame
                assert np.abs(T[:3, :3] - R.reshape(3, 3)).max() <= TOLERANCE, frame
                checked += 1
    assert checked == 10 * 2 * 6


def test_check_and_inverse_kinematics_through_ball_joints():
    robot = kc.load(MODEL)
    report = kc.check(robot, samples=6, jacobians=True)
    assert report.passed, report
    q = robot.random_configuration(np.random.default_rng(4))
    target = robot.transform("world", "grip", q)
    solution = robot.ik(target, "grip")
    assert solution.converged and solution.confirmed
    assert max(solution.oracle_error) <= 1e-6
