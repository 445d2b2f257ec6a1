"""Self-contained HTML snapshots of a robot at a configuration: :func:`snapshot`.

:func:`snapshot` writes one HTML file that opens offline in any browser (no
server, no network, no open port): the robot at the given state, a
labelled triad per requested frame, each sensor's frame (and, for a camera with
intrinsics, its viewing frustum drawn from its lens model), detection points and,
optionally, a red "ghost" of the same detections composed the wrong way round; the
configuration is a state (``robot.at(joints)``), and the mesh choice one :class:`Meshes`
value::

    import kinechain
    from kinechain import snapshot, wrong_order_ghost

    robot = kinechain.load("ur5_camera")
    joints = {"shoulder_lift_joint": -1.0, "elbow_joint": 1.2}
    state = robot.at(joints)                                      # the configuration drawn
    p_cam = [0.02, -0.01, 0.30]                                   # in the camera frame [m]
    mug = kinechain.resolve(state, p_cam, sensor="wrist_camera")  # into the base frame
    ghost = wrong_order_ghost(state, "wrist_camera", p_cam)
    snapshot(state, "mug.html", frames=["tool0"], points=mug, ghost=ghost)
    snapshot(robot, "neutral.html")                               # the neutral configuration

How the page is made: the scene is built in-process with meshcat's Python client against
a recording "window" (:class:`~kinechain.snapshots.scene.Recorder`), the robot geometry by
Pinocchio's ``MeshcatVisualizer`` (:mod:`kinechain.snapshots.geometry`), the markers by
:mod:`kinechain.snapshots.markers`; the recorded scene tree becomes the page
(:mod:`kinechain.snapshots.html_page`), written by :mod:`kinechain.snapshots.writing`.
Scene paths are listed in :mod:`kinechain.snapshots.scene`.

Mesh modes: ``"visual"`` (the URDF's visual meshes: the Panda is ~14 MB),
``"collision"`` (~1 MB for the Panda) or ``"shapes"`` (a sphere per link and a
cylinder per joint offset, a few kB; needs no mesh file at all). A robot whose
URDF has no geometry of the requested kind is drawn as shapes
(:attr:`Snapshot.meshes` says what was drawn).

What a page may carry (docs/snapshots.md): only mesh files, textures and material
libraries under the robot's own roots (plus ``Meshes.mesh_roots``), checked to be STL, OBJ,
COLLADA, PNG or JPEG (:mod:`kinechain.urdf.meshes`). A mesh that is refused, missing or
unreadable, and a ``<visual>`` the URDF reader dropped as malformed, is drawn as a
labelled stand-in box (:mod:`kinechain.snapshots.stand_ins`), listed on the page's legend
and in :attr:`Snapshot.warnings`; ``Meshes(strict=True)`` raises instead.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from kinechain.errors import FrameMismatchError, JointLimitError, warn
from kinechain.sensing.result import Resolution
from kinechain.snapshots.geometry import add_robot
from kinechain.snapshots.html_page import page_chunks
from kinechain.snapshots.inputs import (
    BasePoints,
    Meshes,
    as_points,
    as_state,
    check_roots,
    check_title,
    covariances,
    frame_names,
    mesh_mode,
    page_path,
    sensor_names,
)
from kinechain.snapshots.legend import PageContent, caption, facts, page_title
from kinechain.snapshots.markers import (
    ELLIPSOID_SIGMAS,
    add_ellipsoids,
    add_frustum,
    add_ghost_links,
    add_points,
    add_triad,
    ellipsoid_matrix,
)
from kinechain.snapshots.scene import (
    DETECTION_COLOR,
    DETECTIONS_PATH,
    ELLIPSOIDS_PATH,
    FRAMES_PATH,
    GHOST_COLOR,
    GHOST_LINKS_PATH,
    GHOST_PATH,
    ROBOT_PATH,
    SENSORS_PATH,
    STAND_IN_COLOR,
    STAND_INS_PATH,
    Recorder,
    node_name,
)
from kinechain.snapshots.stand_ins import add_stand_ins, dropped_elements
from kinechain.snapshots.view import CAMERA_FOV_DEG, add_camera, add_ground, add_shapes, view
from kinechain.snapshots.writing import output_target, write_atomically
from kinechain.urdf.meshes import MeshRoots, robot_roots

__all__ = [
    "Snapshot",
    "snapshot",
    "Meshes",
    "BasePoints",
    "ROBOT_PATH",
    "FRAMES_PATH",
    "SENSORS_PATH",
    "DETECTIONS_PATH",
    "GHOST_PATH",
    "ELLIPSOIDS_PATH",
    "ELLIPSOID_SIGMAS",
    "CAMERA_FOV_DEG",
    "DETECTION_COLOR",
    "GHOST_COLOR",
    "STAND_INS_PATH",
    "STAND_IN_COLOR",
    "ellipsoid_matrix",
]

#: Intrinsics fields a page's facts carry for each camera.
_INTRINSICS_FACTS = ("fx", "fy", "cx", "cy", "width", "height", "distortion_model", "skew")


@dataclass(frozen=True)
class Snapshot:
    """A written snapshot.

    Attributes:
        path: the HTML file (absolute).
        size_bytes: its size [bytes].
        meshes: what was drawn for the robot: ``"visual"``, ``"collision"`` or ``"shapes"``.
        objects: number of scene objects in the page (meshes, markers, labels).
        seconds: wall time the generation took [s].
        warnings: one line per mesh, texture or material library that was not embedded
            (refused, missing, outside the robot's roots, unreadable) and per malformed
            ``<visual>``/``<collision>`` the URDF reader dropped, naming the URDF line,
            the link, the file and the reason; each is drawn as a labelled stand-in box
            (or, for a texture, its mesh without it) and listed on the page's legend.
            Empty when every shape was embedded.
    """

    path: Path
    size_bytes: int
    meshes: str
    objects: int
    seconds: float
    warnings: tuple[str, ...] = ()

    def __str__(self) -> str:
        return f"{self.path} ({self.size_bytes} bytes)"


@dataclass(frozen=True)
class _Request:
    """The checked arguments of one :func:`snapshot` call."""

    robot: Any
    state: Any  # RobotState: the configuration drawn
    out: Path
    frames: list[str]
    sensors: list[str]
    points: np.ndarray  # (N, 3) base frame [m]
    ghost: np.ndarray  # (M, 3)
    covariance: np.ndarray | None  # (N, 3, 3) [m^2]
    meshes: str
    roots: MeshRoots
    strict: bool


@dataclass(frozen=True)
class _Scale:
    """The scene's view and marker sizes [m]."""

    eye: np.ndarray
    target: np.ndarray
    radius: float
    triad: float
    dot: float


def _base_points(state: Any, points: Any) -> tuple[Any, Any]:
    """``(points, covariance)`` from an array, a :class:`BasePoints` or a ``Resolution``."""
    if isinstance(points, BasePoints):
        return points.points, points.covariance
    if isinstance(points, Resolution):
        if points.frame != state.base_frame:
            raise FrameMismatchError(
                f'snapshot: points are drawn in the base frame "{state.base_frame}", the '
                f'resolution is in "{points.frame}"; resolve with target="{state.base_frame}"'
            )
        return points.points, points.covariance
    return points, None


def _request(state: Any, path: Any, **kw: Any) -> _Request:
    """Check everything before any drawing: a bad argument or output path costs nothing."""
    choice = kw["meshes"] if isinstance(kw["meshes"], Meshes) else Meshes(kw["meshes"])
    meshes = mesh_mode(choice.mode)
    state = as_state(state)
    robot = state.robot
    frames = frame_names(robot, kw["frames"])
    sensors = sensor_names(robot, kw["sensors"])
    given, covariance = _base_points(state, kw["points"])
    P = as_points(given, "points") if given is not None else np.empty((0, 3))
    G = as_points(kw["ghost"], "ghost") if kw["ghost"] is not None else np.empty((0, 3))
    C = covariances(covariance, len(P))
    out = Path(os.fspath(path)).absolute()
    output_target(out)  # a directory, device, FIFO or socket is refused before any work
    roots = robot_roots(
        robot.source.urdf.source, robot.source.package_dirs, check_roots(choice.mesh_roots)
    )
    return _Request(robot, state, out, frames, sensors, P, G, C, meshes, roots, bool(choice.strict))


def _within_limits(robot: Any, values: np.ndarray) -> bool:
    """Whether joint ``values`` lie within ``robot``'s limits (a page's facts say so)."""
    try:
        robot.values(values)
    except JointLimitError:
        return False
    return True


def _scale(req: _Request, poses: Any) -> _Scale:
    origins = np.array([poses[n].translation for n in poses])
    eye, target = view(np.vstack([origins, req.points, req.ghost]))
    radius = float(np.linalg.norm(eye - target)) * math.sin(math.radians(CAMERA_FOV_DEG) / 2)
    triad = float(np.clip(0.16 * radius, 0.03, 0.3))
    return _Scale(eye, target, radius, triad, float(np.clip(0.025 * radius, 0.004, 0.05)))


def _draw_robot(
    req: _Request, q: np.ndarray, poses: Any, rec: Recorder, s: _Scale
) -> tuple[str, list[Any], list[str]]:
    """The robot (meshes or shapes) and its stand-ins; ``(drawn, problems, stand-in paths)``.

    Raises the first problem's error with ``strict=True`` (before anything is written).
    """
    geometry = (
        None if req.meshes == "shapes" else add_robot(req.robot, q, req.meshes, rec, req.roots)
    )
    if geometry is None:
        add_shapes(req.robot, poses, rec, s.radius)
    problems: list[Any] = list(geometry.problems) if geometry is not None else []
    boxes = list(geometry.stand_ins) if geometry is not None else []
    if req.meshes != "shapes":
        dropped = dropped_elements(req.robot.source.urdf, req.meshes)
        problems += dropped
        boxes += [d.box() for d in dropped]
    if req.strict and problems:
        raise problems[0].error() from None
    paths = add_stand_ins(rec, boxes, poses, s.radius)
    return ("shapes" if geometry is None else req.meshes), problems, paths


def _draw_sensors(req: _Request, poses: Any, rec: Recorder, s: _Scale) -> dict[str, Any]:
    """A triad per sensor, a frustum per camera; the sensors' facts."""
    out: dict[str, Any] = {}
    for name in req.sensors:
        sensor = req.robot.sensors[name]
        T = poses[name].matrix
        path = f"{SENSORS_PATH}/{node_name(name)}"
        add_triad(rec, path, T, s.triad * 0.7, name)
        f: dict[str, Any] = {"parent": sensor.parent, "T_base_sensor": np.asarray(T).tolist()}
        intr = sensor.intrinsics
        if intr is not None:
            add_frustum(rec, f"{path}/frustum", np.eye(4), intr, 1.5 * s.triad)
            f["intrinsics"] = {k: getattr(intr, k) for k in _INTRINSICS_FACTS}
            f["intrinsics"]["distortion"] = list(intr.distortion)
        out[name] = f
    return out


def _draw_markers(req: _Request, poses: Any, rec: Recorder, s: _Scale) -> None:
    """Frame triads, detections, their ellipsoids, the ghost, the ground and the camera."""
    for f in req.frames:
        add_triad(rec, f"{FRAMES_PATH}/{node_name(f)}", poses[f].matrix, s.triad, f)
    P, G = req.points, req.ghost
    if len(P):
        add_points(rec, DETECTIONS_PATH, P, DETECTION_COLOR, s.dot)
    if req.covariance is not None:
        add_ellipsoids(rec, P, req.covariance)
    if len(G):
        add_points(rec, GHOST_PATH, G, GHOST_COLOR, s.dot)
        if len(G) == len(P):
            add_ghost_links(rec, GHOST_LINKS_PATH, P, G)
    origins = np.array([poses[n].translation for n in poses])
    add_ground(rec, np.vstack([origins, P, G]))
    add_camera(rec, s.eye, s.target)


def snapshot(
    state: Any,
    path: str | os.PathLike[str] | None = None,
    *,
    frames: Iterable[str] = (),
    sensors: bool | Iterable[str] = True,
    points: Any = None,
    ghost: Any = None,
    title: str | None = None,
    meshes: str | Meshes = "visual",
) -> Snapshot:
    """Write a self-contained HTML page of the robot at ``state``; return its path and size.

    Args:
        state: the configuration drawn: a :class:`~kinechain.robot.state.RobotState`
            (``robot.at(joints, base_pose=...)``, ``robot.fk(...)``, a buffer's state), or a
            :class:`~kinechain.robot.model.Robot` or a name/path for :func:`kinechain.load`,
            drawn at its neutral configuration.
        path: the HTML file to write (replaced atomically; its directory must exist).
        frames: frames to draw as labelled triads (x red, y green, z blue).
        sensors: ``True`` (every sensor), ``False``, or names: triads, and each camera's
            frustum (its distorted image border, back-projected by its lens model).
        points: detections in the base frame [m], drawn as cyan spheres: shape (N, 3) or
            (3,); or a :class:`~kinechain.sensing.result.Resolution` into the base frame
            (its points, and its covariance when it has one); or a :class:`BasePoints`
            (points and their covariance [m^2], (3, 3) or (N, 3, 3)). Each covariance is
            drawn as its 3-sigma ellipsoid.
        ghost: the same detections computed wrongly (:func:`wrong_order_ghost`), base
            frame [m]: red spheres, each joined to its detection when both have N points.
        title: the page title and caption (default: the robot's display name).
        meshes: ``"visual"``, ``"collision"`` or ``"shapes"`` (see the module docstring), or
            a :class:`Meshes` that also names more mesh roots and ``strict``.

    Returns:
        The :class:`Snapshot`; its ``warnings`` name every shape that was not embedded (each
        issued as a :class:`~kinechain.errors.KinechainWarning` too).

    Raises:
        UnsafeMeshError, MeshNotFoundError, URDFError: with ``strict=True``, a refused,
            missing or unreadable mesh/texture, or a malformed element (each naming the
            URDF line, the link, the file and the option that allows it).
        OutputPathError: no ``path``, or not a path; ``path`` is a directory, device node,
            FIFO or socket, its directory does not exist, or it cannot be written.
        FrameNotFoundError: an unknown frame or sensor (with suggestions).
        FrameMismatchError: a ``Resolution`` not in the base frame.
        ShapeError: points, ghost or covariance of the wrong shape or not finite.
        KinechainError: a bad ``meshes``, or geometry Pinocchio cannot load.
    """
    t0 = time.perf_counter()
    req = _request(
        state, page_path(path), frames=frames, sensors=sensors, points=points, ghost=ghost,
        meshes=meshes,
    )  # fmt: skip
    snap = _make(req, check_title(title), t0)
    warn(snap.warnings)  # 3 levels up: the caller of snapshot()
    return snap


def _make(req: _Request, title: str | None, t0: float) -> Snapshot:
    """Draw the scene of ``req`` at its state, write the page, describe it."""
    robot, poses = req.robot, req.state
    values = np.asarray(poses.values)
    s = _scale(req, poses)
    rec = Recorder()
    q = robot.q(poses, check_limits=False)
    drawn, problems, stand_in_paths = _draw_robot(req, q, poses, rec, s)
    sensor_facts = _draw_sensors(req, poses, rec, s)
    _draw_markers(req, poses, rec, s)
    content = PageContent(
        robot, drawn, values, req.frames, poses, sensor_facts, req.points, req.ghost,
        req.covariance, s.eye, s.target, problems, stand_in_paths, title,
        _within_limits(robot, values),
    )  # fmt: skip
    chunks = page_chunks(
        rec.commands(), title=page_title(content), caption=caption(content), facts=facts(content)
    )
    size = write_atomically(req.out, chunks)
    warnings = tuple(dict.fromkeys(p.warning() for p in problems))
    return Snapshot(req.out, size, drawn, rec.count_objects(), time.perf_counter() - t0, warnings)
