"""The source document's pick pipeline, end to end in MuJoCo: stale lookup, its fix, a bad mount.

A 7-joint arm (``robots/mj_arm7.xml``, registry ``mj_arm7``) rides a mobile base along world x
at 0.3 m/s past a table. Its wrist RGB-D camera (MuJoCo's renderer, headless) takes an image;
OpenCV finds the green block by colour and its top face by depth; the detection reaches the
pipeline 65 ms after its stamp, by which time the base has moved 19.5 mm. kinechain resolves
the pixel and its depth into the world frame through a ``StateBuffer`` of the recorded joint
states (the base slide included), the base stops, the grasp pose is expressed in the base
frame from the current state, solved with ``robot.ik`` (the arm's seven joints move, the base
slide is held), and MuJoCo's position actuators take the arm there. The reach error is the
distance of the ``tcp`` site (MuJoCo's ``site_xpos``) from the block's centre
(``data.xpos``).

Three modes, each a series of seeded grasps at random spots on the table:

- ``stamped``: the detection resolved at its image stamp (``buffer.at(stamp)``);
- ``now``: resolved with the latest state at processing time (tf2's ``Time()``): the grasp
  misses by about speed x latency = 19.5 mm along the base's motion;
- ``shifted_mount``: stamped lookups, but kinechain's camera mount is 8 mm off MuJoCo's true
  camera (along the optical y axis): a constant offset that does not scale with speed.

Each mode also drives once past one block taking images every 40 ms and hands the detections
to ``kc.diagnose_detections``, which names the stale lookup and the drifted calibration.

    MUJOCO_GL=egl python examples/pick_in_mujoco.py --grasps 20 --out benchmarks

writes ``pick_results.md`` (the table), ``pick_results.svg`` (reach error per grasp by mode)
and ``pick_grasp.html`` (kinechain's snapshot page of one grasp) into ``--out``. Rendering is
headless through EGL (Mesa's software rasteriser where there is no GPU: Debian's ``libegl1``,
``libegl-mesa0`` and ``libgl1-mesa-dri``); ``MUJOCO_GL=osmesa`` needs ``libosmesa6``.
MuJoCo and OpenCV are this example's own dependencies (``pip install ".[test]"``), never
kinechain's.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import argparse
import copy
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import cv2
import mujoco
import numpy as np

import kinechain as kc

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "robots" / "mj_arm7_scene.xml"
ROBOT = "mj_arm7"
SPEED = 0.3  # m/s, the base along world x
LATENCY = 0.065  # s, from the image's stamp to its detection reaching the pipeline
T_IMAGE = 0.3  # s after an episode starts: the image is taken (the block has settled)
MOUNT_SHIFT = (0.0, 0.008, 0.0)  # m, kinechain's mount error in the camera's optical frame
BLOCK_HALF = 0.02  # m, half the block's edge
CAMERA = "wrist_camera"
SHIFTED = "wrist_camera_shifted"
ARM = tuple(f"joint{i}" for i in range(1, 8))
MODES = ("stamped", "now", "shifted_mount")
#: Where the camera looks from at the image: straight down, this high above the table [m].
OBSERVE = (0.0, 0.55, 0.89)
#: The blocks' spots: world x [m], y [m] across the table (reachable from the base's path).
BLOCK_X = (0.2, 1.8)
BLOCK_Y = (0.47, 0.63)
#: The camera's x offset from the block at the image [m] (the block anywhere in view).
VIEW_OFFSET = 0.04
#: Top-face pixels: block-coloured and within this much of the nearest block depth [m].
TOP_FACE_DEPTH = 0.002
#: The block's colour in OpenCV's HSV (hue 0-180).
HSV_LOW, HSV_HIGH = (45, 120, 40), (80, 255, 255)
MOVE_S = 0.8  # s, the arm's move to the grasp (minimum jerk)
SETTLE_S = (0.4, 3.0)  # s after the move: at least, at most
SETTLED_RAD_S = 1e-4  # rad/s, the arm at rest
SURVEY_IMAGES, SURVEY_PERIOD = 10, 0.04  # images of one block for the diagnosis, s apart
SURVEY_ROLL_RATE = 1.0  # rad/s, the wrist's roll while it looks
DOWN = np.diag([1.0, -1.0, -1.0])  # R_world_frame of a frame whose z points down


@dataclass(frozen=True)
class Detection:
    """The block in one image: the top face's centroid [px] and its depth along the optical
    axis [m], with the face's pixel count."""

    uv: tuple[float, float]
    depth: float
    pixels: int


@dataclass(frozen=True)
class Grasp:
    """One grasp: the block's true centre, the centre the pipeline resolved and where the
    TCP arrived (world frame [m]); the detection, the true top-face centre's pixel by
    kinechain's projection and its depth by MuJoCo's camera pose; timings [s]; the joint
    values where the arm came to rest and the block's rotation (world frame)."""

    mode: str
    block: np.ndarray
    resolved: np.ndarray
    reached: np.ndarray
    detection: Detection
    true_uv: np.ndarray
    true_depth: float
    render_s: float
    ik_s: float
    settle_s: float
    values: np.ndarray
    block_rotation: np.ndarray

    @property
    def error_mm(self) -> float:
        return 1e3 * float(np.linalg.norm(self.reached - self.block))

    @property
    def along_motion_mm(self) -> float:
        return 1e3 * float(self.reached[0] - self.block[0])


def detect(rgb: np.ndarray, depth: np.ndarray) -> Detection:
    """The block's top face: its colour (HSV threshold, the largest contour), then the
    pixels of it nearest the camera (the face the camera looks straight down on)."""
    mask = cv2.inRange(cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV), HSV_LOW, HSV_HIGH)
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        raise RuntimeError("no block in the image")
    blob = np.zeros_like(mask)
    cv2.drawContours(blob, [max(contours, key=cv2.contourArea)], -1, 255, cv2.FILLED)
    blob &= mask
    near = float(depth[blob > 0].min())
    top = ((blob > 0) & (depth < near + TOP_FACE_DEPTH)).astype(np.uint8)
    m = cv2.moments(top, binaryImage=True)
    uv = (m["m10"] / m["m00"], m["m01"] / m["m00"])
    return Detection(uv, float(np.median(depth[top > 0])), int(top.sum()))


def min_jerk(a: np.ndarray, b: np.ndarray, s: float) -> np.ndarray:
    s = min(max(s, 0.0), 1.0)
    return a + (b - a) * (10 * s**3 - 15 * s**4 + 6 * s**5)


class PickScene:
    """The MuJoCo scene and the kinechain robot of its arm."""

    def __init__(self) -> None:
        self.model = mujoco.MjModel.from_xml_path(str(SCENE))
        self.data = mujoco.MjData(self.model)
        self.dt = float(self.model.opt.timestep)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", kc.KinechainWarning)
            self.robot = kc.load(ROBOT)
        cam = self.robot.sensors[CAMERA]
        self.width, self.height = cam.intrinsics.width, cam.intrinsics.height
        self.renderer = mujoco.Renderer(self.model, self.height, self.width)
        shift = kc.Transform(np.eye(3), MOUNT_SHIFT, to_frame=CAMERA, from_frame=SHIFTED)
        T_shifted = cam.T_parent_sensor @ shift
        self.robot.attach_sensor(
            SHIFTED, cam.parent, T_shifted, intrinsics=cam.intrinsics, convention="optical"
        )
        jid = {n: mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in
               self.robot.joint_names}  # fmt: skip
        self.qadr = np.array([self.model.jnt_qposadr[jid[n]] for n in self.robot.joint_names])
        self.vadr = np.array([self.model.jnt_dofadr[jid[n]] for n in self.robot.joint_names])
        self.arm = np.array([self.robot.joint_names.index(n) for n in ARM])
        self.base = self.robot.joint_names.index("base_x")
        block = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, "block")
        self.block_qadr = int(self.model.jnt_qposadr[block])
        self.block_body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "block")
        self.tcp = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, "tcp")
        self.cam = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, CAMERA)
        self.observe = self._observe_values()
        self.camera_x = float(self.robot.at(self.observe).transform("world", CAMERA).translation[0])

    def _observe_values(self) -> np.ndarray:
        """The arm's joints with the camera straight down at ``OBSERVE`` (base at x = 0)."""
        target = kc.Transform(DOWN, OBSERVE, to_frame="world", from_frame=CAMERA)
        start = np.zeros(self.robot.dof)
        start[self.arm] = [0.0, 0.3, 0.0, 1.2, 0.0, 1.6, 0.0]  # the arm bent toward the table
        start[self.robot.joint_names.index("finger_left")] = 0.04
        sol = self.robot.ik(target, CAMERA, start, free=ARM, options=ik_options())
        return np.array(sol.values)

    def values(self) -> np.ndarray:
        """kinechain's joint values, MuJoCo's qpos (robot.joint_names order)."""
        return self.data.qpos[self.qadr].copy()

    def reset(self, block_xy: np.ndarray, yaw: float, base_x: float) -> None:
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[self.qadr] = self.observe
        self.data.qpos[self.qadr[self.base]] = base_x
        self.data.qpos[self.block_qadr : self.block_qadr + 7] = [
            *block_xy, 0.4 + BLOCK_HALF, np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)
        ]  # fmt: skip
        self.data.ctrl[: len(ARM)] = self.observe[self.arm]
        self.data.ctrl[len(ARM)] = 0.04  # the gripper open
        mujoco.mj_forward(self.model, self.data)

    def step(self, base_x: float, speed: float) -> None:
        """One step of MuJoCo with the base prescribed: at ``base_x`` [m] moving at
        ``speed`` [m/s] after the step."""
        self.data.qvel[self.vadr[self.base]] = speed
        mujoco.mj_step(self.model, self.data)
        self.data.qpos[self.qadr[self.base]] = base_x
        self.data.qvel[self.vadr[self.base]] = speed

    def render(self) -> tuple[np.ndarray, np.ndarray]:
        """The wrist camera's RGB (H, W, 3) and depth (H, W) [m along the optical axis]."""
        mujoco.mj_forward(self.model, self.data)
        self.renderer.update_scene(self.data, camera=self.cam)
        rgb = self.renderer.render().copy()
        self.renderer.enable_depth_rendering()
        self.renderer.update_scene(self.data, camera=self.cam)
        depth = self.renderer.render().copy()
        self.renderer.disable_depth_rendering()
        return rgb, depth

    def true_top(self) -> tuple[np.ndarray, float]:
        """The block's top-face centre (world [m]) and its depth along the camera's optical
        axis by MuJoCo's own camera pose (MuJoCo's camera looks along its -z)."""
        centre = self.data.xpos[self.block_body].copy()
        top = centre + self.data.xmat[self.block_body].reshape(3, 3) @ [0, 0, BLOCK_HALF]
        R = self.data.cam_xmat[self.cam].reshape(3, 3)
        return top, float(-(R.T @ (top - self.data.cam_xpos[self.cam]))[2])


def ik_options() -> kc.IKOptions:
    return kc.IKOptions(time_budget=None, max_iterations=4000, restarts=50, seed=0)


class Episode:
    """One drive past a block: the base moves, the joint states go into a StateBuffer."""

    def __init__(
        self, scene: PickScene, block_xy: np.ndarray, yaw: float, base_x0: float,
        roll: tuple[float, float] = (0.0, 0.0), speed: float = SPEED,
    ) -> None:  # fmt: skip
        """The base starts at ``base_x0`` [m] moving at ``speed`` [m/s]; ``roll``: the wrist
        (joint7) commanded at ``rate`` [rad/s] through its observing value at time ``mid``
        [s], ``(rate, mid)``; ``(0, 0)`` holds it."""
        self.scene, self.x0, self.roll, self.speed = scene, base_x0, roll, speed
        self.stop: float | None = None
        scene.reset(block_xy, yaw, base_x0)
        if roll[0]:
            self.scene.data.qpos[scene.qadr[scene.arm[-1]]] = self.wrist(0.0)
            self.scene.data.ctrl[len(ARM) - 1] = self.wrist(0.0)
            mujoco.mj_forward(scene.model, scene.data)
        self.buffer = kc.StateBuffer(scene.robot, check_limits=False)  # readings, not commands
        self.buffer.add(0.0, scene.values())

    @property
    def time(self) -> float:
        return float(self.scene.data.time)

    def advance(self, until: float, record: bool = True) -> None:
        """Step to ``until`` [s], recording every step's joint states at its stamp."""
        s = self.scene
        for _ in range(round((until - self.time) / s.dt)):
            t = self.time + s.dt
            moving = self.stop is None or t <= self.stop
            x = self.x0 + self.speed * (t if moving else self.stop)
            if self.roll[0]:
                s.data.ctrl[len(ARM) - 1] = self.wrist(t)
            s.step(x, self.speed if moving else 0.0)
            if record:
                self.buffer.add(round(self.time, 9), s.values())

    def wrist(self, t: float) -> float:
        rate, mid = self.roll
        return float(self.scene.observe[self.scene.arm[-1]] + rate * (t - mid))

    def image(self) -> tuple[float, Detection, float]:
        """The image at the current stamp: its stamp, the detection, the render time [s]."""
        start = time.perf_counter()
        rgb, depth = self.scene.render()
        render_s = time.perf_counter() - start
        return round(self.time, 9), detect(rgb, depth), render_s


def resolve(buffer: kc.StateBuffer, mode: str, stamp: float, det: Detection) -> np.ndarray:
    """The block's top-face centre in the world frame [m] as ``mode`` resolves it."""
    state = buffer.at(buffer.latest if mode == "now" else stamp)
    sensor = SHIFTED if mode == "shifted_mount" else CAMERA
    pixels = kc.Pixels(np.array(det.uv), det.depth)
    return np.asarray(kc.resolve(state, pixels, sensor=sensor, target="world").points)


def grasp(scene: PickScene, mode: str, rng: np.random.Generator, speed: float = SPEED) -> Grasp:
    """One grasp of ``mode`` at a random spot, the base at ``speed`` [m/s] (see the module
    docstring)."""
    block_xy = np.array([rng.uniform(*BLOCK_X), rng.uniform(*BLOCK_Y)])
    base_x = block_xy[0] + rng.uniform(-VIEW_OFFSET, VIEW_OFFSET) - scene.camera_x
    ep = Episode(scene, block_xy, rng.uniform(-np.pi, np.pi), base_x - speed * T_IMAGE,
                 speed=speed)  # fmt: skip
    ep.advance(T_IMAGE)
    stamp, det, render_s = ep.image()
    top, true_depth = scene.true_top()
    projected = kc.project(ep.buffer.at(stamp), top, sensor=CAMERA, frame="world")
    ep.stop = stamp + LATENCY
    ep.advance(stamp + LATENCY)  # the detection arrives; the base stops
    resolved = resolve(ep.buffer, mode, stamp, det) - [0.0, 0.0, BLOCK_HALF]

    start = time.perf_counter()
    now = scene.robot.at(scene.values())
    T_world_tcp = kc.Transform(DOWN, resolved, to_frame="world", from_frame="tcp")
    T_base_tcp = now.transform("base", "world") @ T_world_tcp
    sol = scene.robot.ik(T_base_tcp, "tcp", now, free=ARM, options=ik_options())
    ik_s = time.perf_counter() - start

    settle_s = move_arm(ep, np.asarray(sol.values)[scene.arm])
    return Grasp(
        mode, scene.data.xpos[scene.block_body].copy(), resolved,
        scene.data.site_xpos[scene.tcp].copy(), det, np.asarray(projected.pixels).reshape(2),
        true_depth, render_s, ik_s, settle_s, scene.values(),
        scene.data.xmat[scene.block_body].reshape(3, 3).copy(),
    )  # fmt: skip


def move_arm(ep: Episode, goal: np.ndarray) -> float:
    """Command the arm to ``goal`` (minimum jerk) and step until it rests; the seconds of
    simulated time after the move."""
    s = ep.scene
    ctrl0 = s.data.ctrl[: len(ARM)].copy()
    t0 = ep.time
    while ep.time < t0 + MOVE_S + SETTLE_S[1]:
        s.data.ctrl[: len(ARM)] = min_jerk(ctrl0, goal, (ep.time - t0) / MOVE_S)
        ep.advance(ep.time + s.dt, record=False)
        after = ep.time - t0 - MOVE_S
        if after >= SETTLE_S[0] and np.abs(s.data.qvel[s.vadr[s.arm]]).max() < SETTLED_RAD_S:
            break
    return ep.time - t0 - MOVE_S


def survey(scene: PickScene, mode: str, rng: np.random.Generator, speed: float = SPEED):
    """One drive past a block with ``SURVEY_IMAGES`` images, the wrist rolling (so that the
    camera turns: a mount offset then moves in the world, a stale lookup follows the
    motion): ``kc.diagnose_detections`` on the detections as ``mode`` looked them up (the
    block's true top face the reference)."""
    block_xy = np.array([rng.uniform(*BLOCK_X), rng.uniform(*BLOCK_Y)])
    span = speed * SURVEY_PERIOD * (SURVEY_IMAGES - 1)
    base_x = block_xy[0] - span / 2 - scene.camera_x
    mid = T_IMAGE + SURVEY_PERIOD * (SURVEY_IMAGES - 1) / 2
    ep = Episode(scene, block_xy, rng.uniform(-np.pi, np.pi), base_x - speed * T_IMAGE,
                 roll=(SURVEY_ROLL_RATE, mid), speed=speed)  # fmt: skip
    stamps, points = [], []
    sensor = scene.robot.sensors[CAMERA].intrinsics
    for k in range(SURVEY_IMAGES):
        ep.advance(T_IMAGE + k * SURVEY_PERIOD)
        stamp, det, _ = ep.image()
        stamps.append(stamp)
        points.append(sensor.back_project(np.array(det.uv), det.depth))
    ep.advance(stamps[-1] + LATENCY)
    stamps = np.array(stamps)
    lookups = np.round(stamps + LATENCY, 9) if mode == "now" else stamps
    top, _ = scene.true_top()
    return kc.diagnose_detections(
        ep.buffer, np.array(points).reshape(-1, 3), reference=top, stamps=stamps,
        lookup_stamps=lookups, target="world",
        sensor=SHIFTED if mode == "shifted_mount" else CAMERA,
    )  # fmt: skip


def run(
    grasps: int = 20, seed: int = 0, modes=MODES, diagnose: bool = True, scene=None,
    speed: float = SPEED,
):  # fmt: skip
    """``grasps`` grasps of each mode (the same seeded spots in every mode), the base at
    ``speed`` [m/s], and each mode's diagnosis: ``(scene, {mode: [Grasp]}, {mode:
    DetectionDiagnosis})``."""
    scene = PickScene() if scene is None else scene
    results, diagnoses = {}, {}
    for mode in modes:
        rng = np.random.default_rng(seed)
        results[mode] = [grasp(scene, mode, rng, speed) for _ in range(grasps)]
        if diagnose:
            diagnoses[mode] = survey(scene, mode, rng, speed)
    return scene, results, diagnoses


def table(results, diagnoses, seconds: float, size: tuple[int, int], renderer: str) -> str:
    """The markdown table of reach errors by mode, with the run's settings (``size`` the
    image's width and height [px], ``renderer`` the OpenGL renderer's name)."""
    predicted = 1e3 * SPEED * LATENCY
    lines = [
        "| mode | grasps | median reach error [mm] | worst [mm] | median along the motion (x) [mm] | predicted offset [mm] | diagnosis |",
        "|---|---|---|---|---|---|---|",
    ]
    expect = {"stamped": "0", "now": f"{predicted:.1f} (speed x latency)",
              "shifted_mount": f"{1e3 * float(np.linalg.norm(MOUNT_SHIFT)):.1f} (the mount shift)"}  # fmt: skip
    for mode, gs in results.items():
        e = np.array([g.error_mm for g in gs])
        x = np.median([g.along_motion_mm for g in gs])
        d = diagnoses.get(mode)
        verdict = f"`{d.verdict}`" if d is not None else "-"
        lines.append(f"| `{mode}` | {len(gs)} | {np.median(e):.2f} | {e.max():.2f} | {x:.2f} | {expect[mode]} | {verdict} |")  # fmt: skip
    every = [g for gs in results.values() for g in gs]
    px = max(float(np.linalg.norm(np.array(g.detection.uv) - g.true_uv)) for g in every)
    dz = max(abs(g.detection.depth - g.true_depth) for g in every)
    lines += [
        "",
        f"Base speed {SPEED} m/s, latency {1e3 * LATENCY:.0f} ms, kinechain's mount shifted "
        f"{1e3 * float(np.linalg.norm(MOUNT_SHIFT)):.0f} mm along the optical y axis in "
        f"`shifted_mount`; {CAMERA} {size[0]} x {size[1]} px rendered headless with "
        f"MUJOCO_GL={os.environ.get('MUJOCO_GL')} ({renderer}), MuJoCo {mujoco.__version__}, "
        f"OpenCV {cv2.__version__}.",
        f"Detection vs truth over all {len(every)} images: worst pixel distance of the true "
        f"top-face centre (kinechain's projection) from the detected centroid {px:.2f} px, "
        f"worst depth error {1e3 * dz:.2f} mm (MuJoCo's camera pose).",
        f"Per grasp (median): render {1e3 * np.median([g.render_s for g in every]):.1f} ms, "
        f"IK {1e3 * np.median([g.ik_s for g in every]):.1f} ms; whole run {seconds:.1f} s "
        f"(load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores).",
    ]
    for mode, d in diagnoses.items():
        lines.append(f"- `{mode}` diagnosis: {d.explanation}")
    return "\n".join(lines) + "\n"


def svg(results) -> str:
    """Reach error per grasp by mode, drawn by hand (no plotting dependency)."""
    colours = {"stamped": "#1b9e77", "now": "#d95f02", "shifted_mount": "#7570b3"}
    W, H, left, bottom, top = 640, 360, 60, 40, 20
    n = max(len(gs) for gs in results.values())
    ymax = 5 * np.ceil(max(g.error_mm for gs in results.values() for g in gs) / 5 + 0.2)

    def xy(i: float, e: float) -> tuple[float, float]:
        return left + (W - left - 20) * (i + 0.5) / n, H - bottom - (H - bottom - top) * e / ymax

    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="12">',
           f'<rect width="{W}" height="{H}" fill="white"/>']  # fmt: skip
    for k in range(int(ymax // 5) + 1):
        _, y = xy(0, 5 * k)
        out.append(f'<line x1="{left}" y1="{y:.1f}" x2="{W - 20}" y2="{y:.1f}" stroke="#ddd"/>')
        out.append(f'<text x="{left - 6}" y="{y + 4:.1f}" text-anchor="end">{5 * k}</text>')
    out.append(f'<text x="14" y="{H / 2}" transform="rotate(-90 14 {H / 2})" text-anchor="middle">reach error [mm]</text>')  # fmt: skip
    out.append(f'<text x="{(W + left) / 2}" y="{H - 8}" text-anchor="middle">grasp</text>')
    _, y = xy(0, 1e3 * SPEED * LATENCY)
    out.append(f'<line x1="{left}" y1="{y:.1f}" x2="{W - 20}" y2="{y:.1f}" stroke="#d95f02" stroke-dasharray="4 3"/>')  # fmt: skip
    out.append(f'<text x="{W - 22}" y="{y - 8:.1f}" text-anchor="end" fill="#d95f02">speed x latency</text>')  # fmt: skip
    for j, (mode, gs) in enumerate(results.items()):
        c = colours.get(mode, "black")
        for i, g in enumerate(gs):
            px, py = xy(i, g.error_mm)
            out.append(f'<circle cx="{px:.1f}" cy="{py:.1f}" r="3.5" fill="{c}"/>')
        out.append(f'<circle cx="{left + 20 + 150 * j}" cy="{top + 4}" r="4" fill="{c}"/>')
        out.append(f'<text x="{left + 28 + 150 * j}" y="{top + 8}">{mode}</text>')
    out.append("</svg>")
    return "\n".join(out) + "\n"


def snapshot_page(scene: PickScene, path: Path, g: Grasp) -> None:
    """kinechain's snapshot page of the arm where the grasp left it: the block's true centre
    as the frame ``block`` (MuJoCo's pose of it, attached to a copy of the robot), the
    centre the pipeline resolved as the detection (cyan), the ``tcp`` frame."""
    robot = copy.deepcopy(scene.robot)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", kc.KinechainWarning)
        robot.attach_sensor(
            "block", "world", kc.Transform(g.block_rotation, g.block, to_frame="world",
                                           from_frame="block"),
        )  # fmt: skip
        kc.snapshot(
            robot.at(g.values), path, frames=["tcp"], sensors=[CAMERA, "block"],
            points=g.resolved[None],
            title=f"{ROBOT}: a '{g.mode}' grasp, the tcp {g.error_mm:.1f} mm from the block's "
            "centre (the frame 'block'; cyan: where the pipeline resolved it)",
        )  # fmt: skip


def gl_renderer() -> str:
    """The OpenGL renderer the render context runs on (``GL_RENDERER``), e.g. Mesa's
    llvmpipe (software) where there is no GPU."""
    try:
        from OpenGL import GL

        return GL.glGetString(GL.GL_RENDERER).decode()
    except Exception as exc:  # noqa: BLE001 - a name for the table, never a failure
        return f"renderer unknown: {type(exc).__name__}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grasps", type=int, default=20, help="grasps per mode")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=ROOT / "out" / "pick")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    scene, results, diagnoses = run(args.grasps, args.seed)
    size = (scene.width, scene.height)
    text = table(results, diagnoses, time.perf_counter() - start, size, gl_renderer())
    command = f"MUJOCO_GL={os.environ['MUJOCO_GL']} python examples/pick_in_mujoco.py --grasps {args.grasps} --seed {args.seed}"  # fmt: skip
    (args.out / "pick_results.md").write_text(
        f"# The pick pipeline in MuJoCo\n\n`{command}`\n\n{text}"
    )
    (args.out / "pick_results.svg").write_text(svg(results))
    snapshot_page(scene, args.out / "pick_grasp.html", results["now"][0])
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
