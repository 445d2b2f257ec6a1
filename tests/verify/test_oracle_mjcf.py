"""The MJCF oracle (kinechain.verify.oracle_mjcf) against MuJoCo, and ``kinechain.check`` on
MJCF robots: the oracle reads the file on its own, and the robot's kernels and Pinocchio
reference must agree with it on every body, site and camera."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import kinechain as kc
from kinechain.verify.check import robot_chain
from kinechain.verify.oracle_mjcf import is_mjcf, parse_mjcf

MODELS = Path(__file__).resolve().parents[1] / "mjcf" / "models"
FILES = sorted(p.name for p in MODELS.glob("*.xml"))
TOLERANCE = 1e-9


def _load(path: Path) -> kc.Robot:
    with warnings.catch_warnings():  # the cameras model's tracking camera is left out
        warnings.simplefilter("ignore", kc.KinechainWarning)
        return kc.load(path)


@pytest.mark.parametrize("name", FILES)
def test_the_mjcf_oracle_agrees_with_mujoco(name):
    """The oracle's poses at random qpos against MuJoCo's mj_kinematics (bodies, sites,
    fixed cameras in the optical convention), followers set from MuJoCo's eq_data."""
    mujoco = pytest.importorskip("mujoco")
    model = mujoco.MjModel.from_xml_path(str(MODELS / name))
    data = mujoco.MjData(model)
    tree = parse_mjcf(MODELS / name)
    rng = np.random.default_rng(1)
    flip = np.diag([1.0, -1.0, -1.0])
    for _ in range(6):
        qpos = model.qpos0.copy()
        values, root = {}, None
        for j in range(model.njnt):
            a = model.jnt_qposadr[j]
            if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
                quat = rng.normal(size=4)
                qpos[a : a + 7] = [*rng.uniform(-1, 1, 3), *(quat / np.linalg.norm(quat))]
                root = np.eye(4)
                mujoco.mju_quat2Mat(m := np.zeros(9), qpos[a + 3 : a + 7])
                root[:3, :3], root[:3, 3] = m.reshape(3, 3), qpos[a : a + 3]
                continue
            lo, hi = model.jnt_range[j] if model.jnt_limited[j] else (-3.0, 3.0)
            qpos[a] = rng.uniform(lo, hi)
            values[model.joint(j).name or f"joint{j}"] = qpos[a]
        for _ in range(model.neq + 1):  # followers, leaders first
            for e in range(model.neq):
                j1, j2, c = model.eq_obj1id[e], model.eq_obj2id[e], model.eq_data[e]
                a1, a2 = model.jnt_qposadr[j1], model.jnt_qposadr[j2]
                qpos[a1] = model.qpos0[a1] + c[0] + c[1] * (qpos[a2] - model.qpos0[a2])
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        mujoco.mj_camlight(model, data)
        got = tree.forward_kinematics(values, root_pose=root)
        want = {
            model.body(b).name or f"body{b}": (data.xpos[b], data.xmat[b])
            for b in range(model.nbody)
        }
        want.update(
            {
                model.site(s).name or f"site{s}": (data.site_xpos[s], data.site_xmat[s])
                for s in range(model.nsite)
            }
        )
        for c in range(model.ncam):
            if model.cam_mode[c] == 0:
                R = data.cam_xmat[c].reshape(3, 3) @ flip
                want[model.cam(c).name or f"camera{c}"] = (data.cam_xpos[c], R)
        if root is not None:  # world-fixed frames of a free-root model are not the robot's
            want = {k: v for k, v in want.items() if k in got}
        assert set(want) <= set(got)
        for frame, (p, R) in want.items():
            T = got[frame]
            assert np.abs(T[:3, 3] - p).max() <= TOLERANCE, frame
            assert np.abs(T[:3, :3] - np.reshape(R, (3, 3))).max() <= TOLERANCE, frame


@pytest.mark.parametrize("name", FILES)
def test_check_holds_an_mjcf_robot_to_the_mjcf_oracle(name):
    """``kinechain check`` reads an MJCF robot's file with the MJCF oracle: the kernels and
    Pinocchio agree with it on every body, site and camera (and the Jacobians with the URDF
    oracle on the translation)."""
    robot = _load(MODELS / name)
    report = kc.check(robot, samples=6, jacobians=True)
    assert report.passed, report
    assert report.links == len(parse_mjcf(MODELS / name).links)
    assert report.max_translation_error <= TOLERANCE


def test_check_fails_an_mjcf_robot_whose_chain_is_wrong():
    """A chain that forgets the hinge ref (the pose at qpos = ref moved to qpos = 0): the
    check must see it."""
    robot = _load(MODELS / "hinge_ref.xml")
    good = robot_chain(robot, parse_mjcf(MODELS / "hinge_ref.xml").links)

    def forgets_ref(joints, base):
        shifted = dict(joints)
        shifted["shoulder"] = joints["shoulder"] - np.radians(30.0)
        return good(shifted, base)

    assert not kc.check(robot, samples=4, chain=forgets_ref).passed
    assert kc.check(robot, samples=4, chain=good).passed


def test_the_oracle_tells_mjcf_from_urdf():
    assert is_mjcf(MODELS / "hinge_ref.xml") and is_mjcf("<mujoco/>")
    assert not is_mjcf("<robot name='r'/>") and not is_mjcf(MODELS / "missing.xml")
