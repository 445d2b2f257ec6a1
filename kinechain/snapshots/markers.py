"""Markers drawn into a snapshot's scene: frame triads, text labels, camera frustums,
detection points, their covariance ellipsoids and the ghost's links.

Every function records meshcat commands into a :class:`~kinechain.snapshots.scene.Recorder`;
positions and transforms are in the robot's base frame [m] unless a docstring says
otherwise.
"""

from __future__ import annotations

import uuid
from collections.abc import Sequence
from typing import Any

import numpy as np

from kinechain.snapshots.meshcat_api import meshcat_modules, visualizer
from kinechain.snapshots.scene import ELLIPSOIDS_PATH, Recorder, send, translation

__all__ = [
    "ELLIPSOID_SIGMAS",
    "FRUSTUM_EDGE_PIXELS",
    "MAX_SPHERES",
    "rotation_y_to",
    "basic_material",
    "add_label",
    "add_triad",
    "frustum_lines",
    "add_frustum",
    "add_points",
    "ellipsoid_matrix",
    "add_ellipsoids",
    "add_ghost_links",
]

#: Points drawn as individual spheres (each its own scene node); more are drawn as a cloud.
MAX_SPHERES = 256

#: Ellipsoids drawn around detections enclose this many standard deviations.
ELLIPSOID_SIGMAS = 3.0

#: Pixels per image edge back-projected to draw a frustum's border (the distorted edge).
FRUSTUM_EDGE_PIXELS = 16

_GHOST_LINK_COLOR = 0xFF8A80
_FRUSTUM_COLOR = 0xFF9100
_ELLIPSOID_COLOR = 0x00BFFF
_AXIS_COLORS = (0xE53935, 0x43A047, 0x1E88E5)  # x, y, z

#: A frustum's "image up" tick, as a fraction of its depth.
_TICK_FRACTION = 0.15


def rotation_y_to(direction: np.ndarray) -> np.ndarray:
    """A rotation (3, 3) taking +y (three.js' cylinder axis) onto ``direction`` (unit)."""
    y = np.array([0.0, 1.0, 0.0])
    v = np.cross(y, direction)
    c = float(np.dot(y, direction))
    if c > 1.0 - 1e-12:
        return np.eye(3)
    if c < -1.0 + 1e-9:  # (anti)parallel: half a turn about x
        return np.diag([1.0, -1.0, -1.0])
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + K + K @ K * (1.0 / (1.0 + c))


def basic_material(color: int, **kwargs: Any) -> Any:
    """An unlit material of ``color`` (0xRRGGBB): a rendered pixel has exactly that colour."""
    return meshcat_modules().mg.MeshBasicMaterial(color=color, **kwargs)


def _text_sprite(text: str, size: float) -> dict[str, Any]:
    """A text label: a three.js Sprite textured by meshcat's ``_text`` canvas texture."""
    obj, mat, tex = (str(uuid.uuid4()) for _ in range(3))
    s = size
    texture = {"uuid": tex, "type": "_text", "text": text, "font_size": 40}
    texture["font_face"] = "sans-serif"
    material = {"uuid": mat, "type": "SpriteMaterial", "map": tex, "transparent": True}
    material["depthTest"] = False
    return {
        "metadata": {"version": 4.5, "type": "Object"},
        "geometries": [],
        "textures": [texture],
        "materials": [material],
        "object": {
            "uuid": obj,
            "type": "Sprite",
            "name": "label",
            "material": mat,
            "renderOrder": 10,
            "matrix": [s, 0, 0, 0, 0, s, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1],
        },
    }


def add_label(rec: Recorder, path: str, text: str, offset: Sequence[float], size: float) -> None:
    """A text label at ``offset`` [m] in its parent node, ``size`` [m] high."""
    rec.record({"type": "set_object", "path": path, "object": _text_sprite(text, size)})
    visualizer(rec)[path].set_transform(translation(offset))


def add_triad(rec: Recorder, path: str, T: np.ndarray, length: float, label: str) -> None:
    """Three axis cylinders (x red, y green, z blue) ``length`` [m] long at ``T`` (4x4,
    base frame), and a text label."""
    mg = meshcat_modules().mg
    radius = length * 0.05
    rotations = (
        rotation_y_to(np.array([1.0, 0.0, 0.0])),
        np.eye(3),
        rotation_y_to(np.array([0.0, 0.0, 1.0])),
    )
    for axis, (name, R, color) in enumerate(zip("xyz", rotations, _AXIS_COLORS)):
        M = np.eye(4)
        M[:3, :3] = R
        M[axis, 3] = length / 2
        geom = mg.Mesh(mg.Cylinder(length, radius), basic_material(color))
        send(rec, f"{path}/{name}", geom, M)
    send(rec, f"{path}/origin", mg.Mesh(mg.Sphere(radius * 1.6), basic_material(0x222222)))
    add_label(rec, f"{path}/label", label, (0.0, 0.0, length * 1.25), length * 1.8)
    visualizer(rec)[path].set_transform(np.asarray(T, dtype=float))


def _finite_runs_ends(finite: np.ndarray) -> list[int]:
    """Rows of a closed border that end a run of finite rows (next to a NaN row)."""
    m = len(finite)
    return [
        i for i in range(m) if finite[i] and (not finite[(i - 1) % m] or not finite[(i + 1) % m])
    ]


def frustum_lines(intr: Any, depth: float, n: int = FRUSTUM_EDGE_PIXELS) -> np.ndarray:
    """Line segments (2k, 3) of a camera's frustum in its optical frame (z forward, y down) [m].

    Drawn from the camera model itself: the image border back-projected at ``depth``
    along z (``intr.border(depth, n)``, the distorted edge, ``n`` pixels per edge,
    clockwise from the top-left corner of ``[-0.5, width - 0.5] x [-0.5, height - 0.5]``);
    border pixels beyond the lens's field (NaN rows) are dropped. The segments are, in
    order: a ray from the optical centre to each finite corner (top-left, top-right,
    bottom-right, bottom-left) and to each end of a run of finite border points when
    pixels were dropped; the border between consecutive finite points; a tick from the
    middle of the top edge towards -y (image "up").
    """
    border = np.asarray(intr.border(depth, n), dtype=float)
    finite = np.isfinite(border).all(axis=1)
    m = len(border)
    rays = [k * n for k in range(4) if finite[k * n]]
    rays += [i for i in _finite_runs_ends(finite) if i not in rays]
    segs: list[np.ndarray] = []
    for i in rays:
        segs += [np.zeros(3), border[i]]
    for i in range(m):
        j = (i + 1) % m
        if finite[i] and finite[j]:
            segs += [border[i], border[j]]
    top_mid = border[n // 2] if n % 2 == 0 else (border[n // 2] + border[n // 2 + 1]) / 2
    if np.isfinite(top_mid).all():
        segs += [top_mid, top_mid + np.array([0.0, -_TICK_FRACTION * depth, 0.0])]
    return np.array(segs).reshape(-1, 3)


def add_frustum(rec: Recorder, path: str, T: np.ndarray, intr: Any, depth: float) -> None:
    """The frustum of camera ``intr`` at ``depth`` [m], placed at ``T`` (4x4) in its parent."""
    mg = meshcat_modules().mg
    segs = frustum_lines(intr, depth).astype(np.float32).T
    lines = mg.LineSegments(mg.PointsGeometry(segs), mg.LineBasicMaterial(color=_FRUSTUM_COLOR))
    send(rec, path, lines, np.asarray(T, dtype=float))


def add_points(rec: Recorder, path: str, P: np.ndarray, color: int, radius: float) -> None:
    """Points ``P`` (N, 3) [m]: a sphere each (``radius`` [m]), or one cloud above
    :data:`MAX_SPHERES`."""
    mg = meshcat_modules().mg
    if len(P) <= MAX_SPHERES:
        for i, p in enumerate(P):
            sphere = mg.Mesh(mg.Sphere(radius), basic_material(color))
            send(rec, f"{path}/{i}", sphere, translation(p))
    else:
        cloud = mg.PointsGeometry(P.astype(np.float32).T)
        send(
            rec, f"{path}/cloud", mg.Points(cloud, mg.PointsMaterial(size=radius * 2, color=color))
        )


def ellipsoid_matrix(p: np.ndarray, C: np.ndarray, sigmas: float = ELLIPSOID_SIGMAS) -> np.ndarray:
    """4x4 placing a unit sphere as the ``sigmas``-sigma ellipsoid of covariance ``C`` at ``p``.

    ``C = V diag(lambda) V^T``: the columns of ``V`` scaled by ``sigmas sqrt(lambda)`` [m].
    """
    lam, V = np.linalg.eigh(np.asarray(C, float))
    if np.linalg.det(V) < 0:
        V[:, 0] = -V[:, 0]
    M = np.eye(4)
    M[:3, :3] = V * (sigmas * np.sqrt(np.clip(lam, 0.0, None)))
    M[:3, 3] = p
    return M


def add_ellipsoids(rec: Recorder, P: np.ndarray, C: np.ndarray) -> None:
    """The 3-sigma ellipsoid of each covariance ``C`` (N, 3, 3) [m^2] at ``P`` (N, 3) [m]."""
    mg = meshcat_modules().mg
    material = mg.MeshLambertMaterial(color=_ELLIPSOID_COLOR, opacity=0.35, transparent=True)
    for i, (p, c) in enumerate(zip(P, C)):
        ellipsoid = mg.Mesh(mg.Sphere(1.0), material)
        send(rec, f"{ELLIPSOIDS_PATH}/{i}", ellipsoid, ellipsoid_matrix(p, c))


def add_ghost_links(rec: Recorder, path: str, P: np.ndarray, G: np.ndarray) -> None:
    """A line from each detection ``P[i]`` to its ghost ``G[i]`` (both (N, 3) [m])."""
    mg = meshcat_modules().mg
    segs = np.empty((2 * len(P), 3), dtype=np.float32)
    segs[0::2] = P
    segs[1::2] = G
    material = mg.LineBasicMaterial(color=_GHOST_LINK_COLOR)
    send(rec, path, mg.LineSegments(mg.PointsGeometry(segs.T), material))
