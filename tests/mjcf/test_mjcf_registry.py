"""The registry's MJCF robots against MuJoCo: every body, site and camera at random joints.

MuJoCo loads the registry's file itself; random in-range values go into ``qpos`` through
MuJoCo's joint addressing (a joint-equality follower from MuJoCo's own ``eq_data``
polynomial), ``mj_kinematics`` and ``mj_camlight`` run, and ``kc.load(name).at(values)`` must
agree to 1e-9 m / 1e-9 (rotation-matrix entries), cameras in the optical convention.
"""

from __future__ import annotations

import numpy as np
import pytest

import kinechain as kc
from kinechain.robot.registry import registry

mujoco = pytest.importorskip("mujoco")

TOLERANCE = 1e-9
SAMPLES = 12
MUJOCO_FROM_OPTICAL = np.diag([1.0, -1.0, -1.0])
MJCF = sorted(n for n, e in registry().items() if e.urdf.suffix == ".xml")


def test_the_registry_holds_the_pick_arm():
    assert "mj_arm7" in MJCF
    robot = kc.load("mj_arm7")
    assert robot.source.format == "mjcf" and robot.base_frame == "world"
    assert robot.dof == 9  # the base slide, seven arm joints, the left finger (the right mimics it)
    assert robot.joints["finger_right"].mimic is not None
    assert robot.sensors["wrist_camera"].intrinsics.width == 320


@pytest.mark.parametrize("name", MJCF)
def test_every_body_site_and_camera_agrees_with_mujoco(name):
    model = mujoco.MjModel.from_xml_path(str(registry()[name].urdf))
    data = mujoco.MjData(model)
    robot = kc.load(name)
    rng = np.random.default_rng(3)
    follow = [
        (model.eq_obj1id[e], model.eq_obj2id[e], model.eq_data[e][:5])
        for e in range(model.neq)
        if model.eq_type[e] == mujoco.mjtEq.mjEQ_JOINT
    ]
    worst = 0.0
    for _ in range(SAMPLES):
        qpos = model.qpos0.copy()
        values = {}
        for j in range(model.njnt):
            qpos[model.jnt_qposadr[j]] = rng.uniform(*model.jnt_range[j])
            values[model.joint(j).name] = float(qpos[model.jnt_qposadr[j]])
        for j1, j2, c in follow:
            a1, a2 = model.jnt_qposadr[j1], model.jnt_qposadr[j2]
            dx = qpos[a2] - model.qpos0[a2]
            qpos[a1] = model.qpos0[a1] + sum(c[k] * dx**k for k in range(5))
            values.pop(model.joint(j1).name)
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        mujoco.mj_camlight(model, data)
        state = robot.at(values)
        frames = [(model.body(b).name, data.xpos[b], data.xmat[b]) for b in range(1, model.nbody)]
        frames += [(model.site(s).name, data.site_xpos[s], data.site_xmat[s]) for s in range(model.nsite)]  # fmt: skip
        frames += [
            (model.cam(c).name, data.cam_xpos[c], data.cam_xmat[c].reshape(3, 3) @ MUJOCO_FROM_OPTICAL)
            for c in range(model.ncam)
        ]  # fmt: skip
        assert len(frames) == model.nbody - 1 + model.nsite + model.ncam
        for frame, p, R in frames:
            T = np.asarray(state[frame].matrix)
            worst = max(worst, np.abs(T[:3, 3] - p).max(), np.abs(T[:3, :3] - np.reshape(R, (3, 3))).max())  # fmt: skip
    assert worst <= TOLERANCE
