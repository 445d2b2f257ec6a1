"""kinechain's MJCF robots against MuJoCo, the peer: every body, site and camera pose.

Each model under ``models/`` holds one feature that Pinocchio's MJCF parser gets wrong. MuJoCo
loads the same file; random in-range joint values are written into ``qpos`` through MuJoCo's
own joint addressing (a mimic follower from MuJoCo's ``eq_data`` polynomial and ``qpos0``, a
free root from a random pose), ``mj_kinematics`` and ``mj_camlight`` run, and kinechain's
``robot.at(values)`` must agree on ``xpos``/``xmat``, ``site_xpos``/``site_xmat`` and
``cam_xpos``/``cam_xmat`` (turned to the optical convention) to 1e-9 m / 1e-9 rad.
"""

from __future__ import annotations

import shutil
import warnings
import zipfile
from pathlib import Path

import numpy as np
import pytest

import kinechain as kc

mujoco = pytest.importorskip("mujoco")

MODELS = Path(__file__).parent / "models"
FILES = sorted(p.name for p in MODELS.glob("*.xml"))
#: The agreement the issue asks for [m] and [rad] (rotation-matrix entries bound the angle).
TOLERANCE = 1e-9
SAMPLES = 12
#: A hinge or slide without a range is drawn from this interval [rad or m].
UNLIMITED = (-3.0, 3.0)
#: MuJoCo's camera looks along -z with y up; optical is z forward, y down.
MUJOCO_FROM_OPTICAL = np.diag([1.0, -1.0, -1.0])


def _name(model, kind: str, i: int) -> str:
    """MuJoCo's name of element ``i``, or kinechain's ``<kind><id>`` for an unnamed one."""
    name = getattr(model, kind)(i).name
    return name if name else f"{'camera' if kind == 'cam' else kind}{i}"


def _qpos(model, rng) -> tuple[np.ndarray, dict[str, float], kc.Transform | None]:
    """A random configuration: MuJoCo's qpos, kinechain's joint values, the base pose."""
    qpos = model.qpos0.copy()
    values: dict[str, float] = {}
    base = None
    for j in range(model.njnt):
        adr = model.jnt_qposadr[j]
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
            quat = rng.normal(size=4)
            quat /= np.linalg.norm(quat)
            qpos[adr : adr + 3] = rng.uniform(-2.0, 2.0, 3)
            qpos[adr + 3 : adr + 7] = quat
            w, x, y, z = quat
            base = kc.Transform.from_xyz_quat(
                qpos[adr : adr + 3], [x, y, z, w], to_frame="world",
                from_frame=_name(model, "body", model.jnt_bodyid[j]),
            )  # fmt: skip
            continue
        lo, hi = model.jnt_range[j] if model.jnt_limited[j] else UNLIMITED
        qpos[adr] = rng.uniform(lo, hi)
        values[_name(model, "joint", j)] = float(qpos[adr])
    followers = _followers(model)
    for _ in range(len(followers) + 1):  # a follower of a follower: leaders settle first
        for j1, j2, c in followers:
            a1, a2 = model.jnt_qposadr[j1], model.jnt_qposadr[j2]
            dx = qpos[a2] - model.qpos0[a2]
            qpos[a1] = model.qpos0[a1] + sum(c[k] * dx**k for k in range(5))
    for j1, _, _ in followers:
        values.pop(_name(model, "joint", j1), None)
    return qpos, values, base


def _followers(model) -> list[tuple[int, int, np.ndarray]]:
    """``(follower joint, leader joint, polycoef)`` of each active joint equality."""
    return [
        (model.eq_obj1id[e], model.eq_obj2id[e], model.eq_data[e][:5])
        for e in range(model.neq)
        if model.eq_type[e] == mujoco.mjtEq.mjEQ_JOINT and model.eq_active0[e]
    ]


def _errors(T: np.ndarray, p: np.ndarray, R: np.ndarray) -> tuple[float, float]:
    return float(np.abs(T[:3, 3] - p).max()), float(np.abs(T[:3, :3] - R).max())


def compare(path: Path, samples: int = SAMPLES, seed: int = 0) -> dict[str, float]:
    """The worst translation [m] and rotation-entry error over every body, site and camera
    at ``samples`` random configurations; raises if a frame is missing."""
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    with warnings.catch_warnings():  # the cameras model's tracking camera: its own test
        warnings.simplefilter("ignore", kc.KinechainWarning)
        robot = kc.load(path)
    rng = np.random.default_rng(seed)
    worst = {"translation": 0.0, "rotation": 0.0, "frames": 0}
    for _ in range(samples):
        qpos, values, base = _qpos(model, rng)
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        mujoco.mj_camlight(model, data)
        state = robot.at(values, base_pose=base) if base is not None else robot.at(values)
        frames = [("body", b, data.xpos[b], data.xmat[b]) for b in range(1, model.nbody)]
        frames += [("site", s, data.site_xpos[s], data.site_xmat[s]) for s in range(model.nsite)]
        frames += [
            ("cam", c, data.cam_xpos[c], data.cam_xmat[c].reshape(3, 3) @ MUJOCO_FROM_OPTICAL)
            for c in range(model.ncam)
            if model.cam_mode[c] == mujoco.mjtCamLight.mjCAMLIGHT_FIXED
        ]
        for kind, i, p, R in frames:
            T = np.asarray(state[_name(model, kind, i)].matrix)
            et, er = _errors(T, p, np.asarray(R).reshape(3, 3))
            worst["translation"] = max(worst["translation"], et)
            worst["rotation"] = max(worst["rotation"], er)
        worst["frames"] = len(frames)
    return worst


@pytest.mark.parametrize("name", FILES)
def test_every_body_site_and_camera_agrees_with_mujoco(name):
    worst = compare(MODELS / name)
    assert worst["frames"] > 0
    assert worst["translation"] <= TOLERANCE, worst
    assert worst["rotation"] <= TOLERANCE, worst


@pytest.mark.parametrize("name", FILES)
def test_joint_limits_and_order_are_mujocos(name):
    """Every hinge and slide is a joint of the robot, in MuJoCo's order, with MuJoCo's
    range in qpos units (radians for a hinge in a degree file, metres for a slide, never
    shifted by ``ref``); mimic followers are not set by the user."""
    model = mujoco.MjModel.from_xml_path(str(MODELS / name))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", kc.KinechainWarning)
        robot = kc.load(MODELS / name)
    followers = {
        _name(model, "joint", model.eq_obj1id[e])
        for e in range(model.neq)
        if model.eq_type[e] == mujoco.mjtEq.mjEQ_JOINT
    }
    scalar = [j for j in range(model.njnt) if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_FREE]
    expected = [_name(model, "joint", j) for j in scalar]
    assert list(robot.joint_names) == [n for n in expected if n not in followers]
    for j in scalar:
        info = robot.joints[_name(model, "joint", j)]
        if model.jnt_limited[j]:
            assert (info.lower, info.upper) == pytest.approx(tuple(model.jnt_range[j]), abs=1e-15)
        else:
            assert (info.lower, info.upper) == (-np.inf, np.inf)


def test_the_mujoco_wheels_test_model_with_an_asset_folder(tmp_path):
    """The MJCF the mujoco wheel ships in its test data (a zip with a meshdir via assetdir)."""
    archive = Path(mujoco.__file__).parent / "testdata" / "MJCF_Root.zip"
    if not archive.exists():
        pytest.skip("this mujoco wheel ships no MJCF_Root.zip")
    with zipfile.ZipFile(archive) as z:
        z.extractall(tmp_path)
    found = list(tmp_path.rglob("model_with_assetdir.xml"))
    assert found
    worst = compare(found[0], samples=4)
    assert worst["translation"] <= TOLERANCE and worst["rotation"] <= TOLERANCE


def test_the_mujoco_wheels_full_test_model_is_refused_for_its_ball_joint(tmp_path):
    """mujoco's testdata/model.xml has ball joints and several free bodies: refused, with
    the element and line, never approximated."""
    source = Path(mujoco.__file__).parent / "testdata" / "model.xml"
    if not source.exists():
        pytest.skip("this mujoco wheel ships no testdata/model.xml")
    shutil.copy(source, tmp_path / "model.xml")
    with pytest.raises(kc.MJCFUnsupportedError, match=r"model.xml:\d+: <"):
        kc.load(tmp_path / "model.xml")


def test_camera_intrinsics_are_mujocos_frustum():
    """Each camera's intrinsics against the frustum MuJoCo's own scene update gives it
    (``mjv_updateScene``: near plane, half height top and bottom, horizontal centre and half
    width; float32): ``fy = H near / (top - bottom)``, the principal row where the optical
    axis crosses the image, ``cy = H top / (top - bottom) - 1/2`` (pixel centres at whole
    numbers); with a sensor, ``fx`` and ``cx`` from the width and centre the same way;
    without one, square pixels at the image centre."""
    path = MODELS / "cameras.xml"
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", kc.KinechainWarning)
        robot = kc.load(path)
    scene = mujoco.MjvScene(model, maxgeom=16)
    checked = 0
    for c in range(model.ncam):
        sensor = robot.sensors.get(model.cam(c).name)
        if sensor is None or sensor.intrinsics is None:
            continue
        camera = mujoco.MjvCamera()
        camera.type, camera.fixedcamid = mujoco.mjtCamera.mjCAMERA_FIXED, c
        mujoco.mjv_updateScene(
            model, data, mujoco.MjvOption(), mujoco.MjvPerturb(), camera,
            mujoco.mjtCatBit.mjCAT_ALL, scene,
        )  # fmt: skip
        g = scene.camera[0]
        W, H = model.cam_resolution[c]
        near, top, bottom = g.frustum_near, g.frustum_top, g.frustum_bottom
        fy = H * near / (top - bottom)
        cy = H * top / (top - bottom) - 0.5
        if g.frustum_width > 0:
            fx = W * near / (2 * g.frustum_width)
            cx = W * (g.frustum_width - g.frustum_center) / (2 * g.frustum_width) - 0.5
        else:
            fx, cx = fy, (W - 1) / 2
        k = sensor.intrinsics
        got = (k.fx, k.fy, k.cx, k.cy, k.width, k.height)
        assert got == pytest.approx((fx, fy, cx, cy, W, H), rel=1e-6), model.cam(c).name
        checked += 1
    assert checked == 3
