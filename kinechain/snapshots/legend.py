"""What a snapshot page says about itself: its title, the caption (the legend, top left)
and the facts carried as JSON in ``<script id="kinechain-snapshot">``.

The legend names the robot (its display name, and the URDF's robot name when that
differs), what was drawn (visual, collision or shapes), the configuration, the base
frame every position is in (``base frame "world"``: a robot may also have a link named
``base``), the markers and every stand-in.
"""

from __future__ import annotations

import html
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from kinechain.snapshots.scene import (
    DETECTION_COLOR,
    DETECTIONS_PATH,
    ELLIPSOIDS_PATH,
    FRAMES_PATH,
    GHOST_COLOR,
    GHOST_PATH,
    ROBOT_PATH,
    SENSORS_PATH,
    STAND_IN_COLOR,
    node_name,
)
from kinechain.snapshots.view import CAMERA_FOV_DEG

__all__ = ["GENERIC_ROBOT_NAMES", "PageContent", "display_name", "page_title", "caption", "facts"]


@dataclass(frozen=True)
class PageContent:
    """Everything the legend and the facts describe (positions in the base frame [m])."""

    robot: Any
    meshes: str  # what was drawn: "visual" | "collision" | "shapes"
    values: np.ndarray  # (dof,) joint values used, robot.joint_names order [rad | m]
    frames: Sequence[str]
    poses: Any  # the robot's RobotState at ``values``
    sensors: dict[str, Any]  # sensor -> its facts
    points: np.ndarray  # (N, 3)
    ghost: np.ndarray  # (M, 3)
    covariance: np.ndarray | None  # (N, 3, 3) [m^2]
    eye: np.ndarray
    target: np.ndarray
    problems: Sequence[Any]  # Refused | Dropped, each with legend() and facts()
    stand_in_paths: Sequence[str]
    title: str | None
    within_limits: bool = True


#: URDF robot names too generic to title a robot by (pybullet's r2d2.urdf is "physics").
GENERIC_ROBOT_NAMES = frozenset({"", "physics", "plane", "robot", "model", "urdf", "default"})


def display_name(robot: Any) -> str:
    """The robot's name for people: ``robot.name``, or the URDF file's stem when the name is
    generic (``"physics"`` for pybullet's ``r2d2.urdf``) and differs from the stem."""
    source = robot.source.urdf.source
    if robot.source.entry is not None or source.startswith("<"):  # a registry name, or text
        return str(robot.name)
    stem = Path(source).name.split(".")[0]
    generic = robot.name.strip().lower() in GENERIC_ROBOT_NAMES
    return stem if generic and stem and stem != robot.name else str(robot.name)


def page_title(c: PageContent) -> str:
    """The page's ``<title>``."""
    return c.title if c.title is not None else f"{display_name(c.robot)} - kinechain snapshot"


def _robot_label(robot: Any) -> str:
    shown = display_name(robot)
    return shown if shown == robot.name else f'{shown} (URDF robot "{robot.name}")'


def _dot(color: int, text: str, cls: str = "") -> str:
    attr = f' class="{cls}"' if cls else ""
    return f'<span{attr} style="color:#{color:06x}">&#9679;</span> {html.escape(text)}'


def caption(c: PageContent) -> str:
    """The legend, HTML (every name escaped)."""
    robot = c.robot
    base = f'base frame "{robot.base_frame}"'
    joints = ", ".join(f"{n}={v:.4g}" for n, v in zip(robot.joint_names, c.values))
    heading = c.title if c.title is not None else display_name(robot)
    lines = [
        f"<b>{html.escape(heading)}</b>",
        html.escape(f"{_robot_label(robot)} ({c.meshes}): {joints}"),
        html.escape(f"positions in the {base} [m], z up; the grid is its z = 0 plane"),
    ]
    if len(c.points):
        lines.append(_dot(DETECTION_COLOR, f"detections ({base})"))
    if len(c.ghost):
        lines.append(_dot(GHOST_COLOR, "ghost: the same detections, wrong composition order"))
    for p in c.problems:
        lines.append(
            f'<span class="stand-in" style="color:#{STAND_IN_COLOR:06x}">&#9632;</span> '
            + html.escape(p.legend())
        )
    return "\n".join(lines)


def _paths(c: PageContent) -> dict[str, Any]:
    return {
        "robot": ROBOT_PATH,
        "frames": {f: f"{FRAMES_PATH}/{node_name(f)}" for f in c.frames},
        "sensors": {s: f"{SENSORS_PATH}/{node_name(s)}" for s in c.sensors},
        "detections": DETECTIONS_PATH,
        "ghost": GHOST_PATH,
        "ellipsoids": ELLIPSOIDS_PATH,
        "stand_ins": list(c.stand_in_paths),
    }


def facts(c: PageContent) -> dict[str, Any]:
    """The page's facts (JSON-able): robot, base frame, joints used, frames, sensors,
    points, camera, scene paths, covariance and what was not embedded."""
    robot = c.robot
    return {
        "robot": robot.name,
        "display_name": display_name(robot),
        "base_frame": robot.base_frame,
        "meshes": c.meshes,
        "joints": dict(zip(robot.joint_names, c.values.tolist())),
        "within_limits": bool(c.within_limits),
        "frames": {f: np.asarray(c.poses[f].matrix).tolist() for f in c.frames},
        "sensors": c.sensors,
        "points": c.points.tolist(),
        "ghost": c.ghost.tolist(),
        "camera": {
            "eye": c.eye.tolist(),
            "target": c.target.tolist(),
            "up": [0.0, 0.0, 1.0],
            "fov_deg": CAMERA_FOV_DEG,
        },
        "paths": _paths(c),
        "covariance": None if c.covariance is None else c.covariance.tolist(),
        "not_embedded": [p.facts() for p in c.problems],
    }
