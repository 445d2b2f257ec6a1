"""The samples of a state buffer and their interpolation: the immutable snapshot
(:class:`Samples`) and the rules (linear;
continuous joints along the shorter arc; base poses by SLERP and linear translation; a stamp
on a sample returns that sample exactly)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kinechain.camera.arrays import readonly

__all__ = [
    "Samples",
    "empty_samples",
    "wrap",
    "bracket",
    "interpolate",
    "interpolate_poses",
]


@dataclass(frozen=True, eq=False)
class Samples:
    """An immutable snapshot of a buffer's samples, ascending in time.

    Attributes:
        t: stamps [s], shape (n,), read-only.
        V: joint values [rad or m], shape (n, dof), read-only.
        B: base poses [m], shape (n, 4, 4), read-only, or ``None``.
        kind: the base poses' kind (``"outer"``, ``"floating"``) or ``None``.
        labels: the base poses' (to_frame, from_frame), or ``None``.
    """

    t: np.ndarray
    V: np.ndarray
    B: np.ndarray | None
    kind: str | None
    labels: tuple[str, str] | None


def empty_samples(dof: int) -> Samples:
    return Samples(readonly(np.empty(0)), readonly(np.empty((0, dof))), None, None, None)


def wrap(a: np.ndarray) -> np.ndarray:
    """Angles into [-pi, pi)."""
    return np.mod(a + math.pi, 2.0 * math.pi) - math.pi


def bracket(t: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Indices ``(k0, k1)`` into stamps ``t`` bracketing each stamp of ``s``, and ``alpha``."""
    k0 = np.searchsorted(t, s, side="right") - 1
    k0 = np.clip(k0, 0, len(t) - 1)
    k1 = np.minimum(k0 + 1, len(t) - 1)
    k0 = np.where((k0 == k1) & (k0 > 0), k0 - 1, k0)  # s == the latest: alpha = 1
    dt = t[k1] - t[k0]
    with np.errstate(invalid="ignore", divide="ignore"):
        alpha = np.where(dt > 0.0, (s - t[k0]) / np.where(dt > 0.0, dt, 1.0), 0.0)
    return k0, k1, np.clip(alpha, 0.0, 1.0)


def interpolate(
    snap: Samples, s: np.ndarray, continuous: np.ndarray
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray, np.ndarray]:
    """Values (M, dof), base poses (M, 4, 4) or None, gap_before, gap_after [s] at stamps
    ``s`` (M,), all from the one snapshot ``snap`` (the caller checked the range);
    ``continuous`` (dof,) marks the joints interpolated along the shorter arc."""
    t, V, B = snap.t, snap.V, snap.B
    k0, k1, a = bracket(t, s)
    v0, v1 = V[k0], V[k1]
    ac = a[:, None]
    vals = (1.0 - ac) * v0 + ac * v1
    ct = continuous
    if ct.any():
        vals[:, ct] = v0[:, ct] + ac * wrap(v1[:, ct] - v0[:, ct])
    vals[a == 0.0] = v0[a == 0.0]  # a stamp on a sample returns that sample exactly
    vals[a == 1.0] = v1[a == 1.0]
    gap_before = np.where(s >= t[k1], s - t[k1], s - t[k0])
    gap_before = np.maximum(gap_before, 0.0)
    gap_after = np.where(s <= t[k0], t[k0] - s, t[k1] - s)
    gap_after = np.maximum(gap_after, 0.0)
    poses = None
    if B is not None:
        poses = interpolate_poses(B[k0], B[k1], a)
    return vals, poses, gap_before, gap_after


def interpolate_poses(B0: np.ndarray, B1: np.ndarray, a: np.ndarray) -> np.ndarray:
    """SLERP of the rotations and linear translations, vectorised; exact at alpha 0 and 1."""
    from scipy.spatial.transform import Rotation

    R0, R1 = B0[:, :3, :3], B1[:, :3, :3]
    rel = Rotation.from_matrix(np.matmul(np.swapaxes(R0, 1, 2), R1)).as_rotvec()
    step = Rotation.from_rotvec(a[:, None] * rel).as_matrix().reshape(-1, 3, 3)
    out = np.empty_like(B0)
    out[:, :3, :3] = np.matmul(R0, step)
    out[:, :3, 3] = (1.0 - a[:, None]) * B0[:, :3, 3] + a[:, None] * B1[:, :3, 3]
    out[:, 3] = (0.0, 0.0, 0.0, 1.0)
    out[a == 0.0] = B0[a == 0.0]
    out[a == 1.0] = B1[a == 1.0]
    return out
