"""The robot drawn as simple shapes, the ground grid, and the page's camera.

Positions are in the robot's base frame [m] (meshcat's world, z up).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kinechain.snapshots.markers import rotation_y_to
from kinechain.snapshots.meshcat_api import meshcat_modules, visualizer
from kinechain.snapshots.scene import (
    GROUND_PATH,
    ROBOT_PATH,
    Recorder,
    node_name,
    send,
    translation,
)

__all__ = ["CAMERA_FOV_DEG", "add_shapes", "add_ground", "view", "add_camera"]

#: Vertical field of view of meshcat's default camera [deg] (``main.min.js``).
CAMERA_FOV_DEG = 75.0

_SHAPE_COLOR = 0x8A9BB0
_GRID_COLOR = 0xB4BAC2
#: Camera direction from the target: azimuth and elevation [rad].
_VIEW_AZIMUTH = math.radians(35.0)
_VIEW_ELEVATION = math.radians(25.0)
#: Scene radius below which the view does not zoom in further [m].
_MIN_RADIUS_M = 0.25
#: Joint offsets shorter than this get no cylinder [m].
_MIN_OFFSET_M = 1e-6
_BACKGROUND = ((1.0, 1.0, 1.0), (0.80, 0.84, 0.89))  # top, bottom (RGB in [0, 1])


def add_shapes(robot: Any, poses: Any, rec: Recorder, radius: float) -> None:
    """A sphere per link origin and a cylinder per joint offset (parent to child link),
    at ``poses`` (the robot's :class:`RobotState`); ``radius`` [m] is the scene's."""
    mg = meshcat_modules().mg
    material = mg.MeshLambertMaterial(color=_SHAPE_COLOR)
    r_link = float(np.clip(0.06 * radius, 0.008, 0.05))
    for link in robot.link_names:
        sphere = mg.Mesh(mg.Sphere(r_link), material)
        send(
            rec,
            f"{ROBOT_PATH}/links/{node_name(link)}",
            sphere,
            translation(poses[link].translation),
        )
    for j in robot.source.urdf.joints:
        a, b = poses[j.parent].translation, poses[j.child].translation
        n = float(np.linalg.norm(b - a))
        if n < _MIN_OFFSET_M:
            continue
        M = np.eye(4)
        M[:3, :3] = rotation_y_to((b - a) / n)
        M[:3, 3] = (a + b) / 2
        cylinder = mg.Mesh(mg.Cylinder(n, r_link * 0.55), material)
        send(rec, f"{ROBOT_PATH}/joints/{node_name(j.name)}", cylinder, M)


def add_ground(rec: Recorder, points: np.ndarray) -> None:
    """A ground grid (z = 0) sized to the scene (``points`` (N, 3) [m]), in place of
    meshcat's 20 m one.

    Each line is drawn in 0.5 m pieces: renderers that drop a whole line crossing
    the camera's near plane (SwiftShader does) then drop a piece, not the line.
    """
    mg = meshcat_modules().mg
    reach = float(np.max(np.abs(points[:, :2]))) if len(points) else 0.5
    half = float(np.clip(math.ceil(reach * 1.25 / 0.5) * 0.5, 0.5, 5.0))
    step = 0.1 if half <= 1.5 else 0.25
    ticks = np.arange(-half, half + step / 2, step)
    cuts = np.linspace(-half, half, int(round(2 * half / 0.5)) + 1)  # 0.5 m pieces
    segs = []
    for a, b in zip(cuts[:-1], cuts[1:]):
        for t in ticks:
            segs += [(a, t, 0.0), (b, t, 0.0), (t, a, 0.0), (t, b, 0.0)]
    lines = mg.LineSegments(
        mg.PointsGeometry(np.array(segs, dtype=np.float32).T),
        mg.LineBasicMaterial(color=_GRID_COLOR),
    )
    send(rec, GROUND_PATH, lines)
    visualizer(rec)["/Grid"].set_property("visible", False)


def view(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Camera ``(eye, target)`` [m] showing every point (N, 3) (the frames, the detections)."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    target = (lo + hi) / 2
    radius = max(float(np.linalg.norm(hi - lo)) / 2, _MIN_RADIUS_M)
    radius = radius * 1.1 + 0.05  # meshes extend beyond the link origins
    ce, se = math.cos(_VIEW_ELEVATION), math.sin(_VIEW_ELEVATION)
    direction = np.array([ce * math.cos(_VIEW_AZIMUTH), ce * math.sin(_VIEW_AZIMUTH), se])
    distance = radius / math.sin(math.radians(CAMERA_FOV_DEG) / 2)
    return target + distance * direction, target


def add_camera(rec: Recorder, eye: np.ndarray, target: np.ndarray) -> None:
    """Aim meshcat's default camera (``/Cameras/default``), which orbits its node's origin.

    The camera object sits under ``/Cameras/default/rotated`` (a +90 deg rotation
    about x: three.js is y-up, the scene z-up), so its position there is
    ``(dx, dz, -dy)`` for the world offset ``eye - target``.
    """
    vis = visualizer(rec)
    vis["/Cameras/default"].set_transform(translation(target))
    d = np.asarray(eye, dtype=float) - np.asarray(target, dtype=float)
    vis["/Cameras/default/rotated/<object>"].set_property(
        "position", [float(d[0]), float(d[2]), float(-d[1])]
    )
    top, bottom = _BACKGROUND
    vis["/Background"].set_property("top_color", list(top))
    vis["/Background"].set_property("bottom_color", list(bottom))
