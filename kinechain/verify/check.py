"""Cross-check the Pinocchio-based chain against the independent oracle.

For a robot, :func:`check` evaluates every link's pose with the chain under test
(by default :meth:`Robot.fk`, i.e. Pinocchio plus kinechain's conversion code)
and with :mod:`kinechain.verify.oracle` (plain 4x4 products from the URDF XML, sharing
no code), at the neutral configuration, four limit corners and ``samples``
random configurations within limits, and reports the largest translation [m]
and rotation [rad] disagreement per link against
``CHECK_TRANSLATION_TOLERANCE_M`` and ``CHECK_ROTATION_TOLERANCE_RAD``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from kinechain.constants import CHECK_ROTATION_TOLERANCE_RAD, CHECK_TRANSLATION_TOLERANCE_M
from kinechain.transform import Transform
from kinechain.verify import oracle

if TYPE_CHECKING:  # pragma: no cover
    from kinechain.robot.model import Robot

__all__ = ["CheckReport", "LinkError", "check", "rotation_angle"]

#: A chain under test: joint values by name (and a base pose 4x4 or None) -> link -> T_base_link.
Chain = Callable[[Mapping[str, float], "np.ndarray | None"], Mapping[str, np.ndarray]]


def rotation_angle(R_a: np.ndarray, R_b: np.ndarray) -> float:
    """Angle [rad] of ``R_a^T R_b``, accurate for tiny angles: ``2 asin(||R_a - R_b||_F / (2 sqrt 2))``."""
    d = float(np.linalg.norm(np.asarray(R_a) - np.asarray(R_b)))
    return 2.0 * math.asin(min(1.0, d / (2.0 * math.sqrt(2.0))))


@dataclass(frozen=True)
class LinkError:
    """Largest disagreement of one link over all configurations: [m] and [rad]."""

    translation: float
    rotation: float


@dataclass(frozen=True)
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
        passed: both maxima within tolerance.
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

    @property
    def passed(self) -> bool:
        return (
            self.max_translation_error <= self.translation_tolerance
            and self.max_rotation_error <= self.rotation_tolerance
        )

    def __getstate__(self) -> dict[str, Any]:
        """Pickle and deep-copy the read-only mappings as plain dicts."""
        state = dict(self.__dict__)
        state["per_link"] = dict(self.per_link)
        state["worst_configuration"] = dict(self.worst_configuration)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        for key, value in state.items():
            if key in ("per_link", "worst_configuration"):
                value = MappingProxyType(dict(value))
            object.__setattr__(self, key, value)

    def to_dict(self) -> dict[str, Any]:
        """The JSON row of ``kinechain check --json``."""
        return {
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


def _configurations(robot: Robot, samples: int, rng: np.random.Generator) -> list[np.ndarray]:
    lo, hi = robot.sampling_bounds()
    configs = [robot.values(None)]
    alt = np.arange(len(lo)) % 2 == 0
    configs += [lo.copy(), hi.copy(), np.where(alt, lo, hi), np.where(alt, hi, lo)]
    configs += list(robot.random_values(rng, samples)) if samples else []
    return configs


def _random_base_pose(rng: np.random.Generator) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    T = np.eye(4)
    T[:3, :3] = Rotation.random(random_state=rng).as_matrix()
    T[:3, 3] = rng.uniform(-2.0, 2.0, 3)
    return T


def _pinocchio_chain(robot: Robot) -> Chain:
    def chain(
        joints: Mapping[str, float], base_pose: np.ndarray | None
    ) -> Mapping[str, np.ndarray]:
        bp = None
        if base_pose is not None:
            bp = Transform.from_matrix(
                base_pose, to_frame=robot.base_frame, from_frame=robot.urdf.root
            )
        poses = robot.fk(joints, base_pose=bp, check_limits=False)
        return {n: poses.matrices[poses._index[n]] for n in robot.link_names}

    return chain


def check(
    robot: Robot,
    samples: int = 20,
    seed: int = 0,
    *,
    chain: Chain | None = None,
) -> CheckReport:
    """Cross-check ``robot``'s chain against the oracle.

    Args:
        robot: a loaded robot.
        samples: random configurations within limits (plus neutral and 4 corners).
        seed: seeds the configurations (and base poses of a floating base).
        chain: the implementation under test, ``(joints, base_pose) -> {link: T_base_link}``;
            default: the Pinocchio-based :meth:`Robot.fk`. Tests feed deliberately
            broken chains here to prove the check can fail.
    """
    rng = np.random.default_rng(seed)
    # the oracle reads the file itself (its own decoding of the declared encoding)
    source = robot.urdf.source
    tree = oracle.parse(source if source != "<string>" else robot.urdf.text)
    under_test = chain or _pinocchio_chain(robot)
    links = robot.link_names
    t_err = np.zeros(len(links))
    r_err = np.zeros(len(links))
    worst = (-1.0, 0, None)  # (score, link index, configuration)
    configs = _configurations(robot, samples, rng)
    for v in configs:
        joints = dict(zip(robot.joint_names, v.tolist()))
        base = _random_base_pose(rng) if robot.floating_base else None
        got = under_test(joints, base)
        ref = tree.forward_kinematics(joints, root_pose=base)
        for k, name in enumerate(links):
            A, B = got[name], ref[name]
            te = float(np.linalg.norm(A[:3, 3] - B[:3, 3]))
            re = rotation_angle(A[:3, :3], B[:3, :3])
            t_err[k] = max(t_err[k], te)
            r_err[k] = max(r_err[k], re)
            score = max(te / CHECK_TRANSLATION_TOLERANCE_M, re / CHECK_ROTATION_TOLERANCE_RAD)
            if score > worst[0]:
                worst = (score, k, joints)
    failing = [
        n
        for k, n in enumerate(links)
        if t_err[k] > CHECK_TRANSLATION_TOLERANCE_M or r_err[k] > CHECK_ROTATION_TOLERANCE_RAD
    ]
    return CheckReport(
        robot=robot.name,
        dof=robot.dof,
        links=len(links),
        samples=len(configs),
        per_link=MappingProxyType(
            {n: LinkError(float(t_err[k]), float(r_err[k])) for k, n in enumerate(links)}
        ),
        max_translation_error=float(t_err.max(initial=0.0)),
        max_rotation_error=float(r_err.max(initial=0.0)),
        worst_link=links[worst[1]],
        worst_configuration=MappingProxyType(dict(worst[2] or {})),
        first_failing_link=failing[0] if failing else None,
    )
