"""The verdict of a cross-check (:func:`kinechain.verify.check.check`): plain frozen values.

Errors are the largest disagreements over every checked configuration: translation [m],
rotation [rad] per link, and, when Jacobians are checked, the largest absolute entry of
``J_robot - J_oracle`` per link [m/s or rad/s per unit joint rate] with the column and the
expression frame where it occurred.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from kinechain.constants import CHECK_ROTATION_TOLERANCE_RAD, CHECK_TRANSLATION_TOLERANCE_M

__all__ = ["CHECK_JACOBIAN_TOLERANCE", "CheckReport", "JacobianError", "LinkError"]

#: Largest accepted ``|J_robot - J_oracle|`` entry [m/s per rad/s, m/s per m/s, or rad/s per
#: rad/s]: the same 1e-9 as the pose tolerances (agreement is ~1e-15 on registry robots).
CHECK_JACOBIAN_TOLERANCE = 1e-9

#: Fields holding read-only mappings (pickled as plain dicts).
_MAPPING_FIELDS = (
    "per_link",
    "worst_configuration",
    "jacobian_per_link",
    "worst_jacobian_configuration",
    "paths",
)


@dataclass(frozen=True)
class LinkError:
    """Largest disagreement of one link over all configurations: [m] and [rad]."""

    translation: float
    rotation: float


@dataclass(frozen=True)
class JacobianError:
    """Largest Jacobian disagreement of one link over all configurations.

    Attributes:
        error: the largest ``|J_robot - J_oracle|`` entry [m/s or rad/s per unit rate].
        column: the column it sits in: a joint name, or ``base:vx`` ... ``base:wz`` for
            the six base columns of a floating base.
        expressed_in: the frame the two Jacobians were expressed in there: the base frame
            or the link itself (the body Jacobian).
    """

    error: float
    column: str
    expressed_in: str


@dataclass(frozen=True, repr=False)
class CheckReport:
    """The verdict of one robot's cross-check.

    Attributes:
        robot, dof, links: what was checked.
        samples: number of configurations evaluated (neutral + corners + random).
        per_link: link -> :class:`LinkError`.
        max_translation_error [m], max_rotation_error [rad]: over links and configurations.
        worst_link: the link with the largest error (relative to tolerance).
        worst_configuration: joint values by name [rad or m] where it occurred.
        first_failing_link: the first link in tree order over tolerance, or ``None``.
        jacobians_checked: whether :meth:`Robot.jacobian` was compared with the oracle's.
        jacobian_per_link: link -> :class:`JacobianError` (empty unless checked).
        max_jacobian_error: the largest of them [m/s or rad/s per unit rate]; ``None``
            unless checked.
        worst_jacobian_link, worst_jacobian_column, worst_jacobian_expressed_in: where the
            largest Jacobian error occurred (``None`` unless checked);
            worst_jacobian_configuration: the joint values there.
        first_failing_jacobian_link: the first link in tree order over
            :data:`CHECK_JACOBIAN_TOLERANCE`, or ``None``.
        paths: path name -> its own ``max_translation_error`` [m], ``max_rotation_error``
            [rad] (and ``max_jacobian_error`` when checked): ``"compiled"`` (the robot's
            kernels) and ``"pinocchio"`` (the reference) by default, whose worst are the
            maxima above.
        passed: every maximum within its tolerance.
    """

    robot: str
    dof: int
    links: int
    samples: int
    per_link: Mapping[str, LinkError]
    max_translation_error: float
    max_rotation_error: float
    worst_link: str
    worst_configuration: Mapping[str, float] = field(default_factory=dict)
    first_failing_link: str | None = None
    translation_tolerance: float = CHECK_TRANSLATION_TOLERANCE_M
    rotation_tolerance: float = CHECK_ROTATION_TOLERANCE_RAD
    jacobians_checked: bool = False
    jacobian_per_link: Mapping[str, JacobianError] = field(default_factory=dict)
    max_jacobian_error: float | None = None
    worst_jacobian_link: str | None = None
    worst_jacobian_column: str | None = None
    worst_jacobian_expressed_in: str | None = None
    worst_jacobian_configuration: Mapping[str, float] | None = None
    first_failing_jacobian_link: str | None = None
    jacobian_tolerance: float = CHECK_JACOBIAN_TOLERANCE
    paths: Mapping[str, Mapping[str, float]] = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        """Poses (and Jacobians, when checked) agree within their tolerances."""
        poses = (
            self.max_translation_error <= self.translation_tolerance
            and self.max_rotation_error <= self.rotation_tolerance
        )
        if not self.jacobians_checked:
            return poses
        return poses and (self.max_jacobian_error or 0.0) <= self.jacobian_tolerance

    def __repr__(self) -> str:
        """One line: robot, verdict, worst errors, counts (never every link)."""
        verdict = "passed" if self.passed else "FAILED"
        text = (
            f"CheckReport({self.robot!r}: {verdict}, {self.samples} configurations, "
            f"{self.dof} dof, {self.links} links; max |dt| {self.max_translation_error:.2e} m, "
            f"max |dR| {self.max_rotation_error:.2e} rad at {self.worst_link!r}"
        )
        if self.jacobians_checked:
            text += (
                f"; max |dJ| {self.max_jacobian_error:.2e} at {self.worst_jacobian_link!r} "
                f"column {self.worst_jacobian_column!r}"
            )
        return text + ")"

    def __getstate__(self) -> dict[str, Any]:
        """Pickle and deep-copy the read-only mappings as plain dicts."""
        state = dict(self.__dict__)
        for key in _MAPPING_FIELDS:
            if state.get(key) is not None:
                state[key] = dict(state[key])
        state["paths"] = {p: dict(v) for p, v in state.get("paths", {}).items()}
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        for key, value in state.items():
            if key == "paths":
                value = {p: MappingProxyType(dict(v)) for p, v in value.items()}
            if key in _MAPPING_FIELDS and value is not None:
                value = MappingProxyType(dict(value))
            object.__setattr__(self, key, value)

    def to_dict(self) -> dict[str, Any]:
        """The JSON row of ``kinechain check --json`` (Jacobian keys only when checked)."""
        row: dict[str, Any] = {
            "robot": self.robot,
            "dof": self.dof,
            "links": self.links,
            "samples": self.samples,
            "max_translation_error": self.max_translation_error,
            "max_rotation_error": self.max_rotation_error,
            "worst_link": self.worst_link,
            "worst_configuration": dict(self.worst_configuration),
            "first_failing_link": self.first_failing_link,
            "passed": self.passed,
        }
        if self.jacobians_checked:
            row["max_jacobian_error"] = self.max_jacobian_error
            row["worst_jacobian_link"] = self.worst_jacobian_link
            row["worst_jacobian_column"] = self.worst_jacobian_column
            row["worst_jacobian_expressed_in"] = self.worst_jacobian_expressed_in
            row["worst_jacobian_configuration"] = dict(self.worst_jacobian_configuration or {})
            row["first_failing_jacobian_link"] = self.first_failing_jacobian_link
        row["paths"] = {p: dict(v) for p, v in self.paths.items()}
        return row

    def path_summary(self) -> str:
        """One line: each path's largest errors (``pinocchio |dt| 1.1e-16 m ...``)."""
        parts = []
        for path, e in self.paths.items():
            text = (
                f"{path} |dt| {e['max_translation_error']:.2e} m, "
                f"|dR| {e['max_rotation_error']:.2e} rad"
            )
            if "max_jacobian_error" in e:
                text += f", |dJ| {e['max_jacobian_error']:.2e}"
            parts.append(text)
        return "; ".join(parts)
