"""Running maxima of a cross-check: pose errors and Jacobian errors per link, and where the
worst of each occurred. :func:`kinechain.verify.check.check` feeds them one configuration at
a time and turns their :meth:`fields` into a :class:`~kinechain.verify.report.CheckReport`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from types import MappingProxyType
from typing import Any

import numpy as np

from kinechain.checks import real_floats
from kinechain.constants import CHECK_ROTATION_TOLERANCE_RAD, CHECK_TRANSLATION_TOLERANCE_M
from kinechain.errors import ShapeError
from kinechain.verify.report import CHECK_JACOBIAN_TOLERANCE, JacobianError, LinkError

__all__ = ["JacobianTally", "PoseTally", "rotation_angle"]


def rotation_angle(R_a: np.ndarray, R_b: np.ndarray) -> float:
    """Angle [rad] of ``R_a^T R_b``, accurate for tiny angles:
    ``2 asin(||R_a - R_b||_F / (2 sqrt 2))``; NaN where either holds NaN."""
    blocks = [real_floats(R, name) for R, name in ((R_a, "R_a"), (R_b, "R_b"))]
    for R, name in zip(blocks, ("R_a", "R_b")):
        if R.shape != (3, 3):
            raise ShapeError(f"rotation_angle: {name} must have shape (3, 3), got {R.shape}")
    d = float(np.linalg.norm(blocks[0] - blocks[1]))
    if math.isnan(d):  # NaN is no angle (min() below would make it pi)
        return math.nan
    return 2.0 * math.asin(min(1.0, d / (2.0 * math.sqrt(2.0))))


def _no_nan(error: float) -> float:
    """An error, with NaN (a NaN pose) counted as infinite."""
    return math.inf if math.isnan(error) else error


class PoseTally:
    """The largest translation [m] and rotation [rad] error of each link so far."""

    def __init__(self, links: Sequence[str]) -> None:
        self.links = tuple(links)
        self.translation = np.zeros(len(self.links))
        self.rotation = np.zeros(len(self.links))
        self._worst: tuple[float, int, Mapping[str, float] | None] = (-1.0, 0, None)

    def add(
        self,
        joints: Mapping[str, float],
        got: Mapping[str, np.ndarray],
        ref: Mapping[str, np.ndarray],
    ) -> None:
        """One configuration: ``got`` and ``ref`` map each link to ``T_base_link`` (4, 4)."""
        for k, name in enumerate(self.links):
            A, B = got[name], ref[name]
            te = float(np.linalg.norm(A[:3, 3] - B[:3, 3]))
            re = rotation_angle(A[:3, :3], B[:3, :3])
            te, re = _no_nan(te), _no_nan(re)  # NaN is no agreement (max() would drop it)
            self.translation[k] = max(self.translation[k], te)
            self.rotation[k] = max(self.rotation[k], re)
            score = max(te / CHECK_TRANSLATION_TOLERANCE_M, re / CHECK_ROTATION_TOLERANCE_RAD)
            if score > self._worst[0]:
                self._worst = (score, k, joints)

    def fields(self) -> dict[str, Any]:
        """The pose fields of a :class:`~kinechain.verify.report.CheckReport`."""
        t_err, r_err = self.translation, self.rotation
        failing = [
            n
            for k, n in enumerate(self.links)
            if t_err[k] > CHECK_TRANSLATION_TOLERANCE_M or r_err[k] > CHECK_ROTATION_TOLERANCE_RAD
        ]
        per_link = {
            n: LinkError(float(t_err[k]), float(r_err[k])) for k, n in enumerate(self.links)
        }
        return {
            "per_link": MappingProxyType(per_link),
            "max_translation_error": float(t_err.max(initial=0.0)),
            "max_rotation_error": float(r_err.max(initial=0.0)),
            "worst_link": self.links[self._worst[1]],
            "worst_configuration": MappingProxyType(dict(self._worst[2] or {})),
            "first_failing_link": failing[0] if failing else None,
        }


class JacobianTally:
    """The largest ``|J_robot - J_oracle|`` entry of each link so far, with its column.

    ``columns`` labels the Jacobian columns (``base:vx`` ... for a floating base, then the
    joint names). A Jacobian of the wrong shape counts as an infinite error in the column
    ``"(shape)"``.
    """

    def __init__(self, links: Sequence[str], columns: Sequence[str]) -> None:
        self.links = tuple(links)
        self.columns = tuple(columns)
        self.per_link: dict[str, JacobianError] = {}
        self._worst: tuple[float, str, JacobianError, Mapping[str, float]] | None = None

    def add(
        self,
        joints: Mapping[str, float],
        link: str,
        expressed_in: str,
        got: np.ndarray,
        ref: np.ndarray,
    ) -> None:
        """One Jacobian pair of ``link`` at ``joints``, both (6, len(columns))."""
        got = np.asarray(got, dtype=float)
        if got.shape != ref.shape:
            error, column = math.inf, "(shape)"
        else:
            diff = np.abs(got - ref)
            diff = np.where(np.isnan(diff), math.inf, diff)  # NaN is no agreement
            row, col = np.unravel_index(int(np.argmax(diff)), diff.shape) if diff.size else (0, 0)
            error = float(diff[row, col]) if diff.size else 0.0
            column = self.columns[col] if diff.size else "(none)"
        found = JacobianError(error, column, expressed_in)
        if link not in self.per_link or error > self.per_link[link].error:
            self.per_link[link] = found
        if self._worst is None or error > self._worst[0]:
            self._worst = (error, link, found, joints)

    def fields(self) -> dict[str, Any]:
        """The Jacobian fields of a :class:`~kinechain.verify.report.CheckReport`."""
        per_link = {n: self.per_link[n] for n in self.links if n in self.per_link}
        failing = [n for n, e in per_link.items() if not e.error <= CHECK_JACOBIAN_TOLERANCE]
        fields: dict[str, Any] = {
            "jacobians_checked": True,
            "jacobian_per_link": MappingProxyType(per_link),
            "max_jacobian_error": 0.0,
            "first_failing_jacobian_link": failing[0] if failing else None,
        }
        if self._worst is not None:
            error, link, found, joints = self._worst
            fields.update(
                max_jacobian_error=error,
                worst_jacobian_link=link,
                worst_jacobian_column=found.column,
                worst_jacobian_expressed_in=found.expressed_in,
                worst_jacobian_configuration=MappingProxyType(dict(joints)),
            )
        return fields
