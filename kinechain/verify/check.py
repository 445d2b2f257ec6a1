"""Cross-check the robot's two kinematics paths against the independent oracle.

For a robot, :func:`check` evaluates every link's pose with each path under test and with
:mod:`kinechain.verify.oracle` (plain 4x4 products from the URDF XML, sharing no code), at
the neutral configuration, four limit corners and ``samples`` random configurations within
limits, and reports the largest translation [m] and rotation [rad] disagreement per link
against ``CHECK_TRANSLATION_TOLERANCE_M`` and ``CHECK_ROTATION_TOLERANCE_RAD``. The paths
(:data:`PATHS`): ``"compiled"``, :meth:`Robot.fk` and :meth:`Robot.jacobian` (the kernels
that serve every query), and ``"pinocchio"``, the reference (Pinocchio on the robot's ``q``:
``robot.layout.reference_poses`` / ``reference_jacobian``). The report's maxima are the
worst of both; ``CheckReport.paths`` gives each path's own.

With ``jacobians=True`` it also compares, at the same configurations, the robot's
:meth:`Robot.jacobian` of every link with the oracle's geometric Jacobian
(:meth:`~kinechain.verify.oracle.OracleTree.jacobian`, built from each joint's own axis),
expressed in the base frame and in the link itself (the body Jacobian), and reports the
largest entry of the difference per link, with the column and frame where it occurred,
against :data:`~kinechain.verify.report.CHECK_JACOBIAN_TOLERANCE`.

The robot is taken duck-typed (this module imports nothing of kinechain above the ground):
it needs ``name``, ``dof``, ``joint_names``, ``link_names``, ``base_frame``, ``source.urdf``
(``.source``, ``.text``, ``.root``), ``layout`` (``floating_base``, ``sampling_bounds()``,
``reference_poses(q)``, ``reference_jacobian(q, frame, expressed_in, include_base)``,
``index(frame)``), ``values(None)`` (the neutral values), ``q(joints, base_pose=,
check_limits=)``, ``fk(joints, base_pose=, check_limits=)`` returning poses with public
``frame_names`` and ``matrices``, and for Jacobians ``jacobian(frame, joints, *, expressed_in=,
include_base=, base_pose=, check_limits=)`` returning a value with ``.matrix``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from types import MappingProxyType
from typing import Any

import numpy as np

import kinechain.verify.oracle as oracle
import kinechain.verify.oracle_mjcf as oracle_mjcf
from kinechain.checks import flag, real_floats, whole_number
from kinechain.errors import ConfigurationError
from kinechain.transform import Transform
from kinechain.verify.inputs import MAX_SAMPLES, seed_value
from kinechain.verify.oracle_jacobian import TWIST_LABELS
from kinechain.verify.report import CheckReport, JacobianError, LinkError
from kinechain.verify.tally import JacobianTally, PoseTally, rotation_angle

__all__ = [
    "Chain",
    "CheckReport",
    "JacobianError",
    "JacobianFunction",
    "LinkError",
    "PATHS",
    "check",
    "configurations",
    "oracle_tree",
    "reference_chain",
    "reference_jacobian",
    "robot_chain",
    "robot_jacobian",
    "rotation_angle",
]

#: A chain under test: joint values by name (and a base pose 4x4 or None) -> link -> T_base_link.
Chain = Callable[[Mapping[str, float], "np.ndarray | None"], Mapping[str, np.ndarray]]
#: A Jacobian under test: ``(frame, joints, base_pose, expressed_in) -> J`` (6, n) with
#: ``n = dof`` (``6 + dof`` for a floating base, base columns first); ``expressed_in=None``
#: is the base frame; ``base_pose`` is ``T_base_root`` (4, 4) or None.
JacobianFunction = Callable[
    [str, Mapping[str, float], "np.ndarray | None", "str | None"], np.ndarray
]


#: What :func:`check` reads of a robot (duck-typed), and of its ``source.urdf``.
ROBOT_ATTRIBUTES = (
    "name",
    "dof",
    "joint_names",
    "link_names",
    "base_frame",
    "source",
    "layout",
    "values",
    "q",
)
#: The paths :func:`check` compares with the oracle by default: the kernels that serve every
#: query of a robot, and the Pinocchio reference.
PATHS = ("compiled", "pinocchio")
URDF_ATTRIBUTES = ("source", "text", "root")


def check_robot(robot: Any, *needs: str) -> None:
    """``robot`` has what :func:`check` reads (and the methods ``needs``), else a
    ConfigurationError naming what it lacks."""
    missing = [a for a in ROBOT_ATTRIBUTES + needs if not hasattr(robot, a)]
    if not missing:
        urdf = getattr(robot.source, "urdf", None)
        missing = [f"source.urdf.{a}" for a in URDF_ATTRIBUTES if not hasattr(urdf, a)]
    if missing:
        raise ConfigurationError(
            f'check(robot): robot must be a loaded robot, such as kinechain.load("panda"); '
            f"got {type(robot).__name__} (it has no {', '.join(missing)})"
        )


def _check_seed(seed: Any) -> int | np.random.Generator:
    """A seed of :func:`check`: a whole number from 0 to MAX_SEED, or a numpy Generator."""
    return seed if isinstance(seed, np.random.Generator) else seed_value(seed)


def _check_function(value: Any, name: str, kind: str) -> None:
    """``value`` (the ``name`` argument) is None or callable."""
    if value is not None and not callable(value):
        raise ConfigurationError(
            f"{name} must be a function (a kinechain.verify.check.{kind}) or None for the "
            f"robot's own, got {type(value).__name__}"
        )


def _checked_poses(got: Any, links: tuple[str, ...]) -> dict[str, np.ndarray]:
    """The poses a chain under test returned, each a real (4, 4) array (NaN is left to the
    tally, which counts it as an infinite error), else a ConfigurationError."""
    if not isinstance(got, Mapping):
        raise ConfigurationError(
            f"the chain under test returned {type(got).__name__}, not a mapping "
            "{link: T_base_link (4, 4)}"
        )
    poses = {}
    for link in links:
        if link not in got:
            raise ConfigurationError(f'the chain under test returned no pose for link "{link}"')
        pose = real_floats(got[link], f'the chain\'s pose of link "{link}"', ConfigurationError)
        if pose.shape != (4, 4):
            raise ConfigurationError(
                f'the chain under test returned a pose of shape {pose.shape} for link "{link}"; '
                "give T_base_link (4, 4)"
            )
        poses[link] = pose
    return poses


def oracle_tree(robot: Any) -> oracle.OracleTree | oracle_mjcf.MjcfOracle:
    """The oracle's own reading of the robot's file: an MJCF file (``source.format`` "mjcf")
    read by the MJCF oracle (:mod:`kinechain.verify.oracle_mjcf`, MuJoCo's kinematics:
    bodies, sites, cameras), a URDF file by the URDF oracle (its own decoding of the
    declared encoding), else the robot's URDF text (for MJCF text: its translation)."""
    source = robot.source.urdf.source
    if source != "<string>" and getattr(robot.source, "format", "urdf") == "mjcf":
        return oracle_mjcf.parse_mjcf(source, tuple(robot.source.package_dirs))
    return oracle.parse(source if source != "<string>" else robot.source.urdf.text)


def configurations(robot: Any, samples: int, rng: np.random.Generator) -> list[np.ndarray]:
    """Neutral, four limit corners (all lower, all upper, alternating both ways), then
    ``samples`` uniform draws within ``robot.layout.sampling_bounds()``; each (dof,) [rad or m]."""
    samples = whole_number(samples, "samples", 0, MAX_SAMPLES, "MAX_SAMPLES")
    lo, hi = robot.layout.sampling_bounds()
    configs = [robot.values(None)]
    alt = np.arange(len(lo)) % 2 == 0
    configs += [lo.copy(), hi.copy(), np.where(alt, lo, hi), np.where(alt, hi, lo)]
    if samples:
        configs += list(rng.uniform(lo, hi, size=(samples, len(lo))))
    return configs


def _random_base_pose(rng: np.random.Generator) -> np.ndarray:
    """A uniformly random rotation and a translation in [-2, 2]^3 [m], shape (4, 4)."""
    from scipy.spatial.transform import Rotation

    T = np.eye(4)
    T[:3, :3] = Rotation.random(random_state=rng).as_matrix()
    T[:3, 3] = rng.uniform(-2.0, 2.0, 3)
    return T


def _base_transform(robot: Any, base_pose: np.ndarray | None) -> Transform | None:
    """``T_base_root`` as the labelled transform a robot's ``base_pose=`` takes."""
    if base_pose is None:
        return None
    return Transform.from_matrix(
        base_pose, to_frame=robot.base_frame, from_frame=robot.source.urdf.root
    )


def robot_chain(robot: Any, frames: tuple[str, ...] | None = None) -> Chain:
    """The robot's own :meth:`fk` as a :data:`Chain` (limits not checked), for ``frames``
    (default: every link)."""
    names = tuple(robot.link_names) if frames is None else frames

    def chain(
        joints: Mapping[str, float], base_pose: np.ndarray | None
    ) -> Mapping[str, np.ndarray]:
        poses = robot.fk(joints, base_pose=_base_transform(robot, base_pose), check_limits=False)
        index = {name: k for k, name in enumerate(poses.frame_names)}
        return {n: poses.matrices[index[n]] for n in names}

    return chain


def reference_chain(robot: Any, frames: tuple[str, ...] | None = None) -> Chain:
    """The Pinocchio reference path as a :data:`Chain` (``robot.layout.reference_poses`` at
    the robot's ``q``; limits not checked), for ``frames`` (default: every link)."""
    names = tuple(robot.link_names) if frames is None else frames

    def chain(
        joints: Mapping[str, float], base_pose: np.ndarray | None
    ) -> Mapping[str, np.ndarray]:
        base = _base_transform(robot, base_pose)
        layout = robot.layout
        P = layout.reference_poses(robot.q(joints, base_pose=base, check_limits=False))
        return {n: P[layout.index(n)] for n in names}

    return chain


def _jacobian_path(robot: Any, reference: bool) -> JacobianFunction:
    """One of the two Jacobian paths as a :data:`JacobianFunction`: the base pose labelled
    ``T_base_root``, limits not checked, the six base columns included for a floating base;
    ``reference``: Pinocchio's at the robot's ``q``, else the robot's own :meth:`jacobian`."""

    def jacobian(
        frame: str,
        joints: Mapping[str, float],
        base_pose: np.ndarray | None,
        expressed_in: str | None,
    ) -> np.ndarray:
        base = _base_transform(robot, base_pose)
        layout = robot.layout
        floating = bool(layout.floating_base)
        if reference:
            q = robot.q(joints, base_pose=base, check_limits=False)
            out = robot.base_frame if expressed_in is None else expressed_in
            return layout.reference_jacobian(q, frame, out, floating)
        J = robot.jacobian(
            frame,
            joints,
            expressed_in=expressed_in,
            include_base=floating,
            base_pose=base,
            check_limits=False,
        )
        return np.asarray(J.matrix)

    return jacobian


def reference_jacobian(robot: Any) -> JacobianFunction:
    """The Pinocchio reference Jacobian as a :data:`JacobianFunction` (the six base columns
    included for a floating base)."""
    return _jacobian_path(robot, reference=True)


def robot_jacobian(robot: Any) -> JacobianFunction:
    """The robot's own :meth:`jacobian` as a :data:`JacobianFunction` (limits not checked;
    the six base columns included for a floating base)."""
    return _jacobian_path(robot, reference=False)


class _JacobianCheck:
    """Compares :data:`JacobianFunction` s (by path name) with the oracle's Jacobians, link by
    link, expressed in the base frame and in each link; columns in the robot's order."""

    def __init__(
        self, robot: Any, tree: oracle.OracleTree, under_test: Mapping[str, JacobianFunction]
    ) -> None:
        self.robot, self.tree, self.under_test = robot, tree, dict(under_test)
        self.floating = bool(robot.layout.floating_base)
        base = tuple(f"base:{c}" for c in TWIST_LABELS) if self.floating else ()
        columns = base + tuple(robot.joint_names)
        theirs = tree.jacobian_columns(include_base=self.floating)
        if sorted(theirs) != sorted(columns):
            raise ConfigurationError(
                f"{robot.name}: the oracle's Jacobian columns {list(theirs)} are not the "
                f"robot's {list(columns)}; check(..., jacobians=True) needs the same joints"
            )
        self.order = [theirs.index(c) for c in columns]
        self.tally = JacobianTally(robot.link_names, columns)  # every path
        self.tallies = {p: JacobianTally(robot.link_names, columns) for p in self.under_test}

    def add(self, joints: Mapping[str, float], base_pose: np.ndarray | None) -> None:
        """Every link's Jacobians at one configuration."""
        kw = {"base_pose": base_pose, "include_base": self.floating}
        world = self.tree.jacobians(joints, frames=self.robot.link_names, **kw)
        body = self.tree.jacobians(joints, frames=self.robot.link_names, body=True, **kw)
        for link in self.robot.link_names:
            for expressed_in, label, ref in (
                (None, self.robot.base_frame, world),
                (link, link, body),
            ):
                for path, under_test in self.under_test.items():
                    got = real_floats(
                        under_test(link, joints, base_pose, expressed_in),
                        f'the Jacobian under test of link "{link}"',
                        ConfigurationError,
                    )
                    want = ref[link][:, self.order]
                    self.tally.add(joints, link, label, got, want)
                    self.tallies[path].add(joints, link, label, got, want)


def check(
    robot: Any,
    samples: int = 20,
    seed: int = 0,
    *,
    chain: Chain | None = None,
    jacobians: bool = False,
    jacobian: JacobianFunction | None = None,
) -> CheckReport:
    """Cross-check ``robot``'s chain (and with ``jacobians=True`` its Jacobians) against
    the oracle.

    Args:
        robot: a loaded robot (duck-typed; see the module docstring).
        samples: random configurations within limits (plus neutral and 4 corners), a whole
            number from 0 to :data:`~kinechain.verify.inputs.MAX_SAMPLES`.
        seed: seeds the configurations (and base poses of a floating base): a whole number
            from 0 to :data:`~kinechain.verify.inputs.MAX_SEED`, or a numpy Generator.
        chain: the implementation under test, ``(joints, base_pose) -> {link: T_base_link}``;
            default: both :data:`PATHS`, the robot's :meth:`Robot.fk` (its kernels) and
            the Pinocchio reference. Tests feed deliberately broken chains here to prove
            the check can fail.
        jacobians: also compare every link's Jacobian with the oracle's, in the base frame
            and in the link itself, at the same configurations.
        jacobian: the Jacobian under test (a :data:`JacobianFunction`; implies
            ``jacobians=True``); default: both :data:`PATHS` (:meth:`Robot.jacobian` and
            the Pinocchio reference).

    Returns:
        A :class:`CheckReport`: the worst of every path under test, and in
        ``paths`` each path's own maxima (``"chain"`` / ``"jacobian"`` for those given).
    """
    samples = whole_number(samples, "samples", 0, MAX_SAMPLES, "MAX_SAMPLES")
    rng = np.random.default_rng(_check_seed(seed))
    jacobians = flag(jacobians, "jacobians") or jacobian is not None
    _check_function(chain, "chain", "Chain")
    _check_function(jacobian, "jacobian", "JacobianFunction")
    needs = ("fk",) if chain is None else ()
    check_robot(robot, *needs, *(("jacobian",) if jacobians and jacobian is None else ()))
    tree = oracle_tree(robot)
    mjcf = isinstance(tree, oracle_mjcf.MjcfOracle)
    links = tuple(tree.links) if mjcf else tuple(robot.link_names)
    configs = configurations(robot, samples, rng)
    floating = robot.layout.floating_base
    bases = [_random_base_pose(rng) if floating else None for _ in configs]
    chains = (
        {"chain": chain}
        if chain
        else dict(zip(PATHS, (robot_chain(robot, links), reference_chain(robot, links))))
    )
    poses = PoseTally(links)  # every path
    per_path = {p: PoseTally(links) for p in chains}
    jacobian_check = None
    if jacobians:
        functions = {"jacobian": jacobian} if jacobian else dict(
            zip(PATHS, (robot_jacobian(robot), reference_jacobian(robot)))
        )  # fmt: skip
        # an MJCF robot's Jacobians: the URDF oracle's, on the translation its poses passed
        geometric = oracle.parse(robot.source.urdf.text) if mjcf else tree
        jacobian_check = _JacobianCheck(robot, geometric, functions)
    for v, base in zip(configs, bases):
        joints = dict(zip(robot.joint_names, v.tolist()))
        want = tree.forward_kinematics(joints, root_pose=base)
        for path, under_test in chains.items():
            got = _checked_poses(under_test(joints, base), links)
            poses.add(joints, got, want)
            per_path[path].add(joints, got, want)
        if jacobian_check is not None:
            jacobian_check.add(joints, base)
    extra = jacobian_check.tally.fields() if jacobian_check is not None else {}
    return CheckReport(
        robot=robot.name,
        dof=robot.dof,
        links=len(links),
        samples=len(configs),
        **poses.fields(),
        **extra,
        paths=_path_maxima(per_path, jacobian_check),
    )


def _path_maxima(
    poses: Mapping[str, PoseTally], jacobians: _JacobianCheck | None
) -> Mapping[str, Mapping[str, float]]:
    """Each path's largest errors (read-only): translation [m], rotation [rad], Jacobian entry."""
    out: dict[str, dict[str, float]] = {}
    for path, tally in poses.items():
        f = tally.fields()
        out[path] = {k: f[k] for k in ("max_translation_error", "max_rotation_error")}
    for path, tally in (jacobians.tallies if jacobians is not None else {}).items():
        out.setdefault(path, {})["max_jacobian_error"] = tally.fields()["max_jacobian_error"]
    return MappingProxyType({p: MappingProxyType(v) for p, v in out.items()})
