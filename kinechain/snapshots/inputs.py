"""Checks of what :func:`~kinechain.snapshots.page.snapshot` and
:func:`~kinechain.snapshots.ghost.wrong_order_ghost` are given, each failure a one-line
:class:`~kinechain.errors.KinechainError` naming the argument."""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinechain.checks import real_floats
from kinechain.constants import MAX_MAGNITUDE
from kinechain.errors import (
    ConfigurationError,
    FrameNotFoundError,
    KinechainError,
    OutputPathError,
    ShapeError,
)
from kinechain.robot.state import RobotState
from kinechain.snapshots.scene import MESH_MODES

__all__ = [
    "COVARIANCE_TOLERANCE",
    "BasePoints",
    "Meshes",
    "as_points",
    "as_state",
    "check_roots",
    "check_title",
    "covariances",
    "frame_names",
    "mesh_mode",
    "page_path",
    "sensor_names",
]

#: Asymmetry and negative eigenvalues a drawn covariance may have, relative to its largest
#: entry [dimensionless] (float64 rounding of a computed covariance, not a wrong one).
COVARIANCE_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Meshes:
    """What a snapshot draws for the robot, and the files it may read for it.

    Attributes:
        mode: ``"visual"``, ``"collision"`` or ``"shapes"`` (see :mod:`kinechain.snapshots.page`).
        mesh_roots: directories besides the robot's own roots that mesh files, textures and
            material libraries may be read from (see :mod:`kinechain.urdf.meshes`); one path
            or several.
        strict: raise instead of drawing a stand-in for a file that is not embedded or a
            malformed element the URDF reader dropped.
    """

    mode: str = "visual"
    mesh_roots: Any = ()
    strict: bool = False


@dataclass(frozen=True)
class BasePoints:
    """Detections in the base frame and, optionally, their covariance, as drawn on a page.

    Attributes:
        points: the detections in the base frame [m], shape (N, 3) or (3,).
        covariance: each detection's covariance in the base frame [m^2], shape (3, 3) or
            (N, 3, 3), drawn as its 3-sigma ellipsoid; ``None``: none drawn.
    """

    points: Any
    covariance: Any = None


def as_state(state: Any) -> Any:
    """``state`` itself, or the neutral state of the robot (loaded by name or path)."""
    if isinstance(state, RobotState):
        return state
    if not hasattr(state, "fk"):
        from kinechain.loading import load

        state = load(state)
    return state.at()


def as_points(points: Any, what: str) -> np.ndarray:
    """``points`` as a new (N, 3) float array [m]; a (3,) point becomes (1, 3).

    Raises:
        ShapeError: not numbers, not (N, 3) or (3,), or not finite (``what`` names them).
    """
    P = real_floats(points, f"snapshot: {what} (shape (N, 3) [m])")
    if P.ndim == 1 and P.shape == (3,):
        P = P.reshape(1, 3)
    if P.ndim != 2 or P.shape[1] != 3:
        raise ShapeError(f"snapshot: {what} must have shape (N, 3) or (3,) [m], got {P.shape}")
    if not (np.abs(P) <= MAX_MAGNITUDE).all():  # NaN fails too
        raise ShapeError(
            f"snapshot: {what} must be finite and within MAX_MAGNITUDE = {MAX_MAGNITUDE:g} m"
        )
    return P


def sensor_names(robot: Any, sensors: Any) -> list[str]:
    """The sensors to draw: ``True`` every sensor, ``False``/``None`` none, or names.

    Raises:
        FrameNotFoundError: an unknown sensor (with suggestions).
    """
    if sensors is True:
        return list(robot.sensors)
    if sensors is False or sensors is None:
        return []
    names = [sensors] if isinstance(sensors, str) else _names(sensors, "sensors")
    for n in names:
        if n not in robot.sensors:
            raise FrameNotFoundError.for_name(n, robot.name, list(robot.sensors), kind="sensor")
    return names


def frame_names(robot: Any, frames: Iterable[str] | str) -> list[str]:
    """The frames to draw as triads (a single name allowed).

    Raises:
        FrameNotFoundError: an unknown frame (with suggestions).
    """
    if frames is None:
        return []
    names = [frames] if isinstance(frames, str) else _names(frames, "frames")
    for f in names:
        robot.layout.index(f)
    return names


def _names(values: Any, what: str) -> list[str]:
    """An iterable of names as a list; ConfigurationError for anything else."""
    try:
        names = list(values)
    except TypeError:
        raise ConfigurationError(
            f"snapshot: {what} must be a frame name or a list of names, got {type(values).__name__}"
        ) from None
    return names


def check_title(title: Any) -> str | None:
    """``None`` or text UTF-8 can encode (the page is UTF-8); ConfigurationError else."""
    if title is None:
        return None
    if not isinstance(title, str):
        raise ConfigurationError(f"snapshot: title must be text, got {type(title).__name__}")
    try:
        title.encode("utf-8")
    except UnicodeEncodeError as exc:
        raise ConfigurationError(
            f"snapshot: title holds {title[exc.start : exc.end]!r} at position {exc.start}, "
            "which UTF-8 cannot encode (a lone surrogate); pass valid text"
        ) from None
    return title


def check_roots(mesh_roots: Any) -> list[Any]:
    """``mesh_roots``: one directory path or a list of them; ConfigurationError else."""
    if isinstance(mesh_roots, (str, os.PathLike)):
        return [mesh_roots]
    try:
        roots = list(mesh_roots)
    except TypeError:
        roots = [None]
    if not all(isinstance(r, (str, os.PathLike)) for r in roots):
        raise ConfigurationError(
            f"snapshot: mesh_roots must be directory paths, got {mesh_roots!r:.60}"
        )
    return roots


def covariances(covariance: Any, n: int) -> np.ndarray | None:
    """``covariance`` (3, 3) or (N, 3, 3) [m^2] as (n, 3, 3); ``None`` when not given.

    Raises:
        ShapeError: not finite, or not one 3x3 per point.
    """
    if covariance is None:
        return None
    C = real_floats(covariance, "snapshot: covariance (shape (N, 3, 3) [m^2])")
    if C.size % 9:
        raise ShapeError(
            f"snapshot: covariance must have shape (N, 3, 3) for the {n} point(s), got {C.shape}"
        )
    C = C.reshape(-1, 3, 3)
    if len(C) != n or not np.isfinite(C).all():
        raise ShapeError(
            f"snapshot: covariance must be finite with shape (N, 3, 3) for the {n} "
            f"point(s), got {np.shape(covariance)}"
        )
    scale = np.abs(C).max(axis=(1, 2), initial=0.0)
    asym = np.abs(C - np.swapaxes(C, 1, 2)).max(axis=(1, 2), initial=0.0)
    low = np.linalg.eigvalsh((C + np.swapaxes(C, 1, 2)) / 2).min(axis=1, initial=0.0)
    bad = (asym > COVARIANCE_TOLERANCE * scale) | (low < -COVARIANCE_TOLERANCE * scale)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise ShapeError(
            f"snapshot: covariance {k} must be symmetric positive semi-definite [m^2] "
            f"(asymmetry {asym[k]:.3g}, smallest eigenvalue {low[k]:.3g})"
        )
    return C


def mesh_mode(meshes: Any) -> str:
    """``meshes`` checked to be one of :data:`~kinechain.snapshots.scene.MESH_MODES`."""
    if meshes not in MESH_MODES:
        raise KinechainError(f"snapshot: meshes must be one of {list(MESH_MODES)}, got {meshes!r}")
    return str(meshes)


def page_path(path: Any) -> Any:
    """``path`` checked to be a file path the file system can name.

    Raises:
        OutputPathError: no path given, or not a path.
    """
    if path is None:
        raise OutputPathError(
            'snapshot: no output file; pass path="snapshot.html" (joints are optional: '
            "the neutral configuration by default)"
        )
    if not isinstance(path, (str, os.PathLike)):
        raise OutputPathError(
            f"snapshot: path must be a file path, got {type(path).__name__} (joint values "
            "go in the state: snapshot(robot.at(joints), path))"
        )
    try:
        os.fsencode(path)
    except (UnicodeEncodeError, TypeError):
        raise OutputPathError(
            f"snapshot: path {path!r:.80} cannot be a file name here (a character the file "
            "system encoding cannot write); choose another name"
        ) from None
    return path
