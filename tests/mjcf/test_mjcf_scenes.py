"""MJCF scenes: a robot among loose objects and scenery. The robot is loaded, the bodies
that are not the robot's are left out with a warning naming each, and every frame that
is kept agrees with MuJoCo (whose loose objects move as they like) and with the oracle;
a file whose robot cannot be told is refused by both readers."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import kinechain as kc
from kinechain.verify.oracle_mjcf import parse_mjcf

SCENES = Path(__file__).parent / "scenes"
TOLERANCE = 1e-9
#: MuJoCo's camera looks along -z with y up; optical is z forward, y down.
MUJOCO_FROM_OPTICAL = np.diag([1.0, -1.0, -1.0])

#: file -> (the robot's frames, the bodies left out (in file order), floating base)
EXPECTED = {
    "loose_objects.xml": (
        ("world", "world_mark", "base", "body3", "site2", "fore", "wrist"),
        ("cube", "ball"),
        False,
    ),
    "free_robot_scenery.xml": (("world", "torso", "leg", "foot"), ("table", "box"), True),
}


def _load(name: str) -> tuple[kc.Robot, list[str]]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot = kc.load(SCENES / name)
    return robot, [str(w.message) for w in caught if issubclass(w.category, kc.KinechainWarning)]


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_the_robot_is_kept_and_the_rest_left_out_with_a_warning(name):
    frames, left_out, floating = EXPECTED[name]
    robot, said = _load(name)
    assert set(robot.frame_names) == set(frames)
    assert robot.layout.floating_base is floating
    message = next(m for m in said if "left out, not part of the robot" in m)
    shown = [f'"{b}" (line ' for b in left_out]
    assert all(s in message for s in shown), message
    assert message.index(shown[0]) < message.index(shown[1])  # file order
    assert message in robot.warnings


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_every_kept_frame_agrees_with_mujoco_and_the_oracle(name):
    mujoco = pytest.importorskip("mujoco")
    frames, left_out, floating = EXPECTED[name]
    robot, _ = _load(name)
    tree = parse_mjcf(SCENES / name)
    assert set(tree.links) == set(frames)
    model = mujoco.MjModel.from_xml_path(str(SCENES / name))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(3)
    compared = 0
    for _ in range(6):
        qpos = model.qpos0.copy()
        values, base, root = {}, None, None
        for j in range(model.njnt):
            a = model.jnt_qposadr[j]
            if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:  # loose objects move too
                quat = rng.normal(size=4)
                qpos[a : a + 7] = [*rng.uniform(-1, 1, 3), *(quat / np.linalg.norm(quat))]
                if model.body(model.jnt_bodyid[j]).name not in left_out:
                    m = np.zeros(9)
                    mujoco.mju_quat2Mat(m, qpos[a + 3 : a + 7])
                    root = np.eye(4)
                    root[:3, :3], root[:3, 3] = m.reshape(3, 3), qpos[a : a + 3]
                    w, x, y, z = qpos[a + 3 : a + 7]
                    base = kc.Transform.from_xyz_quat(
                        qpos[a : a + 3], [x, y, z, w], to_frame="world", from_frame="torso"
                    )
                continue
            lo, hi = model.jnt_range[j]
            qpos[a] = rng.uniform(lo, hi)
            values[model.joint(j).name or f"joint{j}"] = float(qpos[a])
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        mujoco.mj_camlight(model, data)
        state = robot.at(values, base_pose=base) if floating else robot.at(values)
        oracle = tree.forward_kinematics(values, root_pose=root)
        want = {model.body(b).name or f"body{b}": (data.xpos[b], data.xmat[b])
                for b in range(1, model.nbody)}  # fmt: skip
        want |= {model.site(s).name or f"site{s}": (data.site_xpos[s], data.site_xmat[s])
                 for s in range(model.nsite)}  # fmt: skip
        want |= {model.cam(c).name: (data.cam_xpos[c], data.cam_xmat[c].reshape(3, 3)
                                     @ MUJOCO_FROM_OPTICAL) for c in range(model.ncam)}  # fmt: skip
        for frame in frames[1:]:
            p, R = want[frame]
            for T in (np.asarray(state[frame].matrix), oracle[frame]):
                assert np.abs(T[:3, 3] - p).max() <= TOLERANCE, frame
                assert np.abs(T[:3, :3] - np.reshape(R, (3, 3))).max() <= TOLERANCE, frame
                compared += 1
    assert compared == 6 * 2 * (len(frames) - 1)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_check_holds_the_scene_robot_to_the_oracle(name):
    robot, _ = _load(name)
    report = kc.check(robot, samples=4, jacobians=True)
    assert report.passed, report
    assert report.links == len(EXPECTED[name][0])


def test_two_free_robots_are_refused_by_the_loader_and_the_oracle():
    with pytest.raises(kc.MJCFUnsupportedError, match=r"two_robots.xml:4: <body name=\"a\">") as e:
        kc.load(SCENES / "two_robots.xml")
    assert "cannot tell which is the robot" in str(e.value)
    assert "load a file holding only the robot" in str(e.value)
    with pytest.raises(kc.MJCFUnsupportedError, match="cannot tell which is the robot"):
        parse_mjcf(SCENES / "two_robots.xml")
