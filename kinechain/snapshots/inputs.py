"""Checks of what :func:`~kinechain.snapshots.page.snapshot` and
:func:`~kinechain.snapshots.ghost.wrong_order_ghost` are given, each failure a one-line
:class:`~kinechain.errors.KinechainError` naming the argument."""

from __future__ import annotations

import os
from collections.abc import Iterable
from typing import Any

import numpy as np

from kinechain.arrays import real_floats
from kinechain.errors import FrameNotFoundError, KinechainError, OutputPathError, ShapeError
from kinechain.snapshots.scene import MESH_MODES

__all__ = ["as_points", "sensor_names", "frame_names", "covariances", "mesh_mode", "page_path"]

#: The suffix of a page file (a second positional argument with it is the path).
PAGE_SUFFIX = ".html"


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
    if not np.isfinite(P).all():
        raise ShapeError(f"snapshot: {what} must be finite")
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
    names = [sensors] if isinstance(sensors, str) else list(sensors)
    for n in names:
        if n not in robot.sensors:
            raise FrameNotFoundError.for_name(n, robot.name, list(robot.sensors), kind="sensor")
    return names


def frame_names(robot: Any, frames: Iterable[str] | str) -> list[str]:
    """The frames to draw as triads (a single name allowed).

    Raises:
        FrameNotFoundError: an unknown frame (with suggestions).
    """
    names = [frames] if isinstance(frames, str) else list(frames)
    for f in names:
        robot.frame_index(f)
    return names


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
    return C


def mesh_mode(meshes: Any) -> str:
    """``meshes`` checked to be one of :data:`~kinechain.snapshots.scene.MESH_MODES`."""
    if meshes not in MESH_MODES:
        raise KinechainError(f"snapshot: meshes must be one of {list(MESH_MODES)}, got {meshes!r}")
    return str(meshes)


def page_path(joints: Any, path: Any) -> tuple[Any, Any]:
    """``(joints, path)`` with the path required: ``snapshot(robot, "x.html")`` (a path
    where the joints go, no ``path``) means the neutral configuration at ``"x.html"``.

    Raises:
        OutputPathError: no path given.
    """
    if path is None:
        is_page = isinstance(joints, os.PathLike) or (
            isinstance(joints, str) and joints.lower().endswith(PAGE_SUFFIX)
        )
        if not is_page:
            raise OutputPathError(
                'snapshot: no output file; pass path="snapshot.html" (joints are optional: '
                "the neutral configuration by default)"
            )
        joints, path = None, joints
    return joints, path
