"""The Robot: the model (names, limits, frames, layout, sensors as data, one map each way
between joint values and ``q``) and its kinematics through the kernels below it.

A Robot hides Pinocchio's configuration layout: users give joint values by name (or as
a sequence in :attr:`Robot.joint_names` order); continuous joints take an angle [rad]
although Pinocchio stores (cos, sin); mimic joints follow their leader (value =
multiplier x leader + offset) and are not set by the user; a planar joint takes its three
coordinates ``NAME:x`` [m], ``NAME:y`` [m], ``NAME:yaw`` [rad] although Pinocchio stores
(x, y, cos, sin); a floating base is set by a pose (``base_pose``).

Every query (:meth:`Robot.fk`, :meth:`~Robot.transform`, :meth:`~Robot.at`,
:meth:`~Robot.jacobian`, :meth:`~Robot.fk_batch`, :meth:`~Robot.jacobian_batch`) runs on the
kernels chosen once for the robot when it is built (:mod:`kinechain.batch.robot_kernels`):
a configuration is a batch of one. Pinocchio's model stays the reference
(``robot.layout.reference_poses``, :func:`kinechain.check`). Robots are built by
:func:`kinechain.loading.load` (``kinechain.load``).
"""

from __future__ import annotations

import dataclasses
import threading
import zlib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from kinechain.batch.fk import fk_batch
from kinechain.batch.jacobian import jacobian_batch
from kinechain.batch.plan import check_frame_name
from kinechain.batch.robot_kernels import kernels_for
from kinechain.batch.single import base_columns
from kinechain.camera.sensor import Sensor
from kinechain.checks import flag, real_floats
from kinechain.errors import ConfigurationError, RobotLoadError, SensorError, ShapeError
from kinechain.ik.options import options_value
from kinechain.ik.problem import check_target, free_mask, rigid_rows
from kinechain.ik.results import IKBatch, IKSolution
from kinechain.ik.solver import Request, no_solution, solve_target, solve_targets, warm_up_ik
from kinechain.layout.building import build_model, captured_stderr
from kinechain.layout.configuration import ConfigurationMap, JointInfo
from kinechain.layout.joint_types import SUPPORTED_JOINT_TYPES
from kinechain.layout.limits import LIMIT_SLACK
from kinechain.layout.robot_layout import RobotLayout, build_layout
from kinechain.layout.sampling import draw
from kinechain.robot.jacobian import Jacobian, labelled_jacobian
from kinechain.robot.registry import RobotEntry
from kinechain.robot.source import RobotSource
from kinechain.robot.state import RobotState, classify_base_pose, is_outer, state_of
from kinechain.transform import Transform
from kinechain.urdf.reader import UrdfRobot, read_urdf
from kinechain.urdf.srdf import Srdf
from kinechain.urdf.srdf_states import named_configurations

__all__ = [
    "Robot",
    "JointInfo",
    "LIMIT_SLACK",
    "PICKLE_VERSION",
    "SUPPORTED_JOINT_TYPES",
    "captured_stderr",
    "unpickle_robot",
]

#: Layout of a pickled Robot (see :meth:`Robot.__reduce__`).
PICKLE_VERSION = 3


class Robot:
    """A robot model: URDF names on top, Pinocchio's model and the kernels underneath.

    Joint values (``joints``) are given as :meth:`values` takes them: ``None`` (neutral), a
    mapping by joint name, a sequence in :attr:`joint_names` order [rad or m], or an SRDF
    state name such as ``"half_sitting"``.

    Every method may be called from any number of threads at once: the kernels give each
    call its own output (the Pinocchio reference computes in each thread's own ``Data``),
    and :meth:`attach_sensor` publishes a new :attr:`layout` in one assignment (readers see
    the old or the new one, never a mix). A Robot pickles and deep-copies as its URDF text,
    options, SRDF and sensors; Pinocchio and the kernels are rebuilt on the other side.

    Attributes:
        name: registry name, or the URDF robot name.
        source: where the robot came from (:class:`kinechain.robot.source.RobotSource`): the
            validated description (``source.urdf``), the file format, the SRDF, the registry
            entry and the ``package://`` directories.
        joints: :class:`JointInfo` of every moving joint by name (read-only): type, limits
            ``lower`` / ``upper`` [rad or m], mimic relation.
    """

    def __init__(
        self,
        urdf: UrdfRobot,
        *,
        name: str,
        floating_base: bool,
        entry: RobotEntry | None = None,
        package_dirs: Sequence[Path] = (),
        srdf: Srdf | None = None,
        warnings: Sequence[str] = (),
        source_format: str = "urdf",
    ) -> None:
        self.name = name
        self.source = RobotSource(
            urdf, source_format, srdf, entry, tuple(Path(p) for p in package_dirs)
        )
        self._extra_warnings = tuple(warnings)
        self._attach_lock = threading.Lock()  # serialises attach_sensor only
        floating = bool(floating_base)
        model = build_model(urdf, floating)
        self._layout = build_layout(urdf, model, robot=name, floating_base=floating)
        config = ConfigurationMap(urdf, self._layout)
        named: Mapping[str, Mapping[str, float]] = {}
        srdf_warnings: tuple[str, ...] = ()
        if srdf is not None:
            named, srdf_warnings = named_configurations(
                srdf,
                self._layout.joint_names,
                {n: config.joints[n].mimic for n in self._layout.mimic_joint_names},
                limits=config.limits.as_mapping(),
                fixed_joints=sorted(config.fixed),
                robot_name=name,
                planar=config.planar,
            )
            config = ConfigurationMap(urdf, self._layout, named)
        self._config = config
        #: the kernels of every query, chosen once for this robot (numba, else numpy)
        self._kernels = kernels_for("auto")
        self.joints: Mapping[str, JointInfo] = config.joints
        self._warnings = tuple(urdf.warnings) + self._extra_warnings + srdf_warnings

    @property
    def layout(self) -> RobotLayout:
        """The current :class:`~kinechain.layout.robot_layout.RobotLayout` (replaced, never
        changed, when a sensor is attached: read it once per computation)."""
        return self._layout

    @property
    def base_frame(self) -> str:
        """Frame every ``fk`` pose is expressed in: the URDF root link, or ``"world"``
        for a floating-base robot (whose root link pose is ``base_pose``)."""
        return self._layout.base_frame

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The independent joints a user sets, in URDF document order (a planar joint ``P``
        as its coordinates ``P:x`` [m], ``P:y`` [m], ``P:yaw`` [rad])."""
        return self._layout.joint_names

    @property
    def link_names(self) -> tuple[str, ...]:
        """URDF links, root first, parents before children."""
        return self._layout.link_names

    @property
    def frame_names(self) -> tuple[str, ...]:
        """Links, then sensors (and the base frame first for a floating base)."""
        return self._layout.frame_names

    @property
    def dof(self) -> int:
        """Number of independent joints a user sets (a floating base adds 6 more)."""
        return self._layout.dof

    @property
    def warnings(self) -> tuple[str, ...]:
        """One-line warnings from loading: the URDF's (file:line), xacro's and the SRDF's."""
        return self._warnings

    @property
    def named_configurations(self) -> Mapping[str, Mapping[str, float]]:
        """SRDF named configurations: name -> {joint: value [rad or m]} (read-only;
        joints a state does not set take their neutral value). Empty without an SRDF."""
        return self._config.named

    def values(
        self, joints: Any = None, *, check_limits: bool = True, strict: bool = False
    ) -> np.ndarray:
        """Joint values as a vector in :attr:`joint_names` order [rad or m], validated.

        Args:
            joints: ``None`` (every joint at its neutral value: 0 where a joint's limits
                contain 0, else the middle of its limits; ``robot.at().joints``), a
                mapping by joint name (missing joints at neutral), a sequence of ``dof``
                numbers, or the name of an SRDF state (:attr:`named_configurations`).
                Continuous joints take an angle [rad]; mimic joints are derived. A planar
                joint ``P`` takes three values, ``P:x`` [m], ``P:y`` [m] (in its plane) and
                ``P:yaw`` [rad] (about its axis), by name one by one or together as
                ``{"P": (x, y, yaw)}`` (:mod:`kinechain.layout.planar`).
            check_limits: refuse values outside the URDF limits (+ ``LIMIT_SLACK``).
            strict: refuse a mapping (or ``None``) that leaves a joint unset.

        Raises:
            JointNotFoundError: an unknown joint name (with the nearest names).
            ConfigurationError: a mimic or fixed joint set, a missing joint with
                ``strict=True``, wrong length, non-numeric, NaN/inf, beyond
                ``MAX_MAGNITUDE``, or an unknown configuration name ("did you mean").
            JointLimitError: a value outside its limits.
        """
        return self._config.values(joints, check_limits=check_limits, strict=strict)

    def q(
        self,
        joints: Any = None,
        *,
        base_pose: Any = None,
        check_limits: bool = True,
        strict: bool = False,
    ) -> np.ndarray:
        """Pinocchio's configuration vector, shape ``(layout.model.nq,)``, for these joint
        values (as :meth:`values`, or a :class:`RobotState`: its values) and ``base_pose``
        (floating base: ``T_base_root``, a Transform or a 4x4 matrix [m]; ``None`` is the
        identity): the one map from joint values to ``q``."""
        if isinstance(joints, RobotState):
            joints = joints.values
        return self._config.q(joints, base_pose, check_limits, strict)

    def random_configuration(self, n: Any = None, seed: Any = None) -> Any:
        """Uniform joint values within limits [rad or m].

        A joint without finite limits, or with limits wider than ``WIDE_ANGLE_SPAN`` (four
        turns; iris's rotors write +-1e16 rad) or ``WIDE_LENGTH_SPAN_M`` (100 m), is drawn
        from one turn (``[-pi, pi]`` where its limits allow) or 2 m (``[-1, 1]`` m) inside
        its limits: :meth:`RobotLayout.sampling_bounds`.

        Args:
            n: ``None`` for one configuration (a dict by joint name), or how many, up to
                ``MAX_RANDOM_ROWS``: then an array of shape (n, dof) in :attr:`joint_names`
                order [rad or m]. (A ``numpy.random.Generator`` passed here is taken as
                ``seed``.)
            seed: an int seed, a ``numpy.random.Generator``, or ``None`` (fresh entropy).
        """
        one = n is None or isinstance(n, np.random.Generator)
        v = draw(self._config.limits.sampling, n, seed)
        return dict(zip(self.joint_names, v.tolist())) if one else v

    # -------------------------------------------------------------- kinematics
    def fk(
        self,
        joints: Any = None,
        *,
        base_pose: Any = None,
        check_limits: bool = True,
        strict: bool = False,
    ) -> RobotState:
        """Every frame's pose ``T_base_frame`` (``to_frame=base_frame``, unit m): the
        :class:`RobotState` at these joint values (what :meth:`at` gives; ``fk`` also takes
        ``strict``).

        Args:
            joints: joint values (see the class docstring); joints not given take their
                neutral value (as :meth:`values`) unless ``strict``.
            base_pose: floating base only: ``T_base_root`` (Transform or 4x4 [m]).
            check_limits: refuse values outside the URDF limits (``JointLimitError``).
            strict: refuse a configuration that leaves a joint unset (``ConfigurationError``).

        Returns:
            An immutable mapping ``frame name -> Transform`` over :attr:`frame_names`
            (links, sensors, and the base), with the joint values used.
        """
        layout = self._layout  # read once: names and plan that belong together
        if base_pose is None:
            M = self._kernels.poses(layout, joints, check_limits)
            if M is not None:
                v = (
                    joints
                    if type(joints) is np.ndarray
                    else self._config.fast_values(joints, False)
                )
                return state_of(self, layout, v, (M, None))
        v = self._config.values(joints, check_limits=check_limits, strict=strict)
        M = self._kernels.all_poses(layout, v, self._config.base_row(base_pose))
        return state_of(self, layout, v, (M, None), (base_pose, None))

    def transform(
        self,
        target: str,
        source: str,
        joints: Any = None,
        *,
        base_pose: Any = None,
        check_limits: bool = True,
        strict: bool = False,
    ) -> Transform:
        """``T_target_source`` [m]: maps points given in ``source`` into ``target`` (tf2's
        lookup). ``joints``, ``base_pose``, ``check_limits``, ``strict`` as :meth:`fk`.
        Raises :class:`FrameNotFoundError` for an unknown frame (with the nearest names)."""
        layout, kernels = self._layout, self._kernels
        if base_pose is None:
            M = kernels.relative(layout, joints, target, source, check_limits)
            if M is not None:
                return Transform.from_rigid(M, target, source, "m")
        v = self._config.values(joints, check_limits=check_limits, strict=strict)
        base = self._config.base_row(base_pose)
        kt, ks = layout.index(target), layout.index(source)
        M = kernels.relative(layout, v, target, source, False) if base is None else None
        if M is None:
            P = kernels.all_poses(layout, v, base)
            R = P[kt, :3, :3].T
            M = np.eye(4)
            M[:3, :3] = R @ P[ks, :3, :3]
            M[:3, 3] = R @ (P[ks, :3, 3] - P[kt, :3, 3])
        return Transform.from_rigid(M, target, source, "m")

    def jacobian(
        self,
        frame: str,
        joints: Any = None,
        *,
        expressed_in: str | None = None,
        include_base: bool = False,
        base_pose: Any = None,
        check_limits: bool = True,
    ) -> Jacobian:
        """The geometric Jacobian of ``frame`` at one configuration, shape (6, dof)
        (linear [m/rad or m/m] first, then angular), columns in :attr:`joint_names` order
        (mimic joints folded into their leader's column); ``include_base`` adds the
        floating base's 6 columns first. ``expressed_in``: the frame whose axes express
        the twist (default: :attr:`base_frame`). See :mod:`kinechain.robot.jacobian`.

        Raises:
            FrameNotFoundError: ``frame`` or ``expressed_in`` is not a frame of the robot.
            ConfigurationError: ``include_base=True`` on a fixed base; bad joint values (and
                :class:`JointLimitError`, :class:`JointNotFoundError` as :meth:`values`).
        """
        layout, kernels = self._layout, self._kernels  # read once: plan and names together
        k = layout.index(frame)
        out = layout.base_frame if expressed_in is None else expressed_in
        ke = layout.index(out)
        if include_base and not layout.floating_base:
            raise ConfigurationError(
                f"{layout.robot} has a fixed base, so its Jacobian has no base columns; pass "
                "include_base=False (or load it with floating_base=True)"
            )
        if base_pose is None and not include_base:
            got = kernels.jacobian(layout, joints, frame, out, check_limits)
            if got is not None:
                return labelled_jacobian(got[0], frame, out, layout, False, got[1][:, :3, :3])
        v = self._config.values(joints, check_limits=check_limits)
        J, poses = kernels.frame_jacobian(layout, v, frame, out, self._config.base_row(base_pose))
        if include_base:  # the base twist (v_b, w_b) in the root link's frame, then the joints
            base = base_columns(poses, k, layout.index(self.source.urdf.root))
            if frame in layout.identity_frames:  # the base frame does not move with the base
                base[:] = 0.0
            R = poses[ke, :3, :3].T  # R_out_base
            J = np.hstack((np.vstack((R @ base[:3], R @ base[3:])), J))
        return labelled_jacobian(J, frame, out, layout, include_base, poses[:, :3, :3])

    def at(
        self, joints: Any = None, *, base_pose: Any = None, check_limits: bool = True
    ) -> RobotState:
        """This robot at one configuration: a frozen state whose poses, transforms and
        Jacobians all use ``joints`` (validated once, as :meth:`fk`), the configuration every
        sensing function takes (``kinechain.resolve``, ``kinechain.project``). ``base_pose``:
        a floating base's ``T_base_root``, or an outer ``T_<outer>_<base_frame>`` Transform
        (e.g. ``T_odom_base``: the state keeps it, the poses stay in the base frame, and
        ``"odom"`` becomes a target). See :class:`kinechain.robot.state.RobotState`."""
        layout, kernels = self._layout, self._kernels
        given, outer = base_pose, None
        if base_pose is not None and (not layout.floating_base or is_outer(self, base_pose)):
            kind, given = classify_base_pose(self, base_pose)
            outer, base_pose = (given.to_frame, None) if kind == "outer" else (None, given)
        both = None
        if base_pose is None:
            both = kernels.poses_and_inverses(layout, joints, check_limits)
        v = self._config.values(joints, check_limits=check_limits)
        base = self._config.base_row(base_pose)
        if both is None and base is None:
            both = kernels.poses_and_inverses(layout, v, False)
        if both is None:
            poses = (kernels.all_poses(layout, v, base), None)
            return state_of(self, layout, v, poses, (given, outer))
        both.setflags(write=False)  # frozen before the views are taken: read-only for good
        return state_of(self, layout, v, (both[0], both[1]), (given, outer))

    def fk_batch(
        self,
        Q: Any,
        frames: Any = None,
        out: np.ndarray | None = None,
        *,
        base_poses: Any = None,
        check_limits: bool = True,
        dtype: Any = np.float64,
        backend: str = "auto",
    ) -> np.ndarray:
        """Poses ``T_base_frame`` [m] of ``frames`` for N configurations, one call.

        Args:
            Q: joint values, shape (N, dof), in :attr:`joint_names` order [rad or m].
            frames: frame names in the order wanted; ``None`` means :attr:`link_names`
                (links only: ``fk()`` also has sensors and the base; pass
                ``frames=robot.frame_names`` for every frame ``fk()`` returns).
            out: a writeable C-contiguous array of the result's shape and ``dtype``.
            base_poses: floating base only: (N, 4, 4) ``T_base_root`` or (N, 7) xyz + xyzw.
            check_limits: refuse values outside the URDF limits (``JointLimitError``).
            dtype: ``np.float64`` or ``np.float32`` (computed in float64).
            backend: ``"auto"`` (this robot's kernels), ``"numpy"`` or ``"numba"``.

        Returns:
            Shape (N, len(frames), 4, 4), ``dtype``; in ``link_names`` order by default.
            See :func:`kinechain.batch.fk.fk_batch`; a small float64 batch (no ``out``, no
            base poses) takes the one-call kernel directly.
        """
        layout = self._layout
        if out is None and base_poses is None and dtype is np.float64:
            if backend == "auto" or backend == self._kernels.backend:
                M = self._kernels.batch(layout, Q, frames, check_limits)
                if M is not None:
                    return M
        if backend == "auto":
            backend = self._kernels.batch_backend
        return fk_batch(layout, Q, frames, out, dtype, base_poses, check_limits, backend)

    def jacobian_batch(
        self,
        Q: Any,
        frame: str,
        *,
        expressed_in: str | None = None,
        out: np.ndarray | None = None,
        check_limits: bool = True,
        base_poses: Any = None,
        backend: str = "auto",
    ) -> np.ndarray:
        """Geometric Jacobians of ``frame`` for N configurations, shape (N, 6, dof)
        (linear first), ``Q`` of shape (N, dof) in :attr:`joint_names` order [rad or m];
        ``expressed_in`` as :meth:`jacobian`; ``base_poses`` and ``backend`` as
        :meth:`fk_batch`. See :func:`kinechain.batch.jacobian.jacobian_batch`."""
        return jacobian_batch(
            self._layout, Q, frame, expressed_in=expressed_in, out=out,
            check_limits=check_limits, base_poses=base_poses,
            backend=self._kernels.batch_backend if backend == "auto" else backend,
        )  # fmt: skip

    def warm_up(self) -> float:
        """Compile (or load from numba's on-disk cache) every kernel this robot's queries use,
        now, rather than on each kernel's first call; the seconds it took [s] (0.0 on the
        numpy backend). Never needed for correct answers: a query compiles what it uses the
        first time, and a process whose cache exists loads it. The inverse-kinematics kernels
        (``ik``, ``ik_batch``) are among them."""
        return self._kernels.warm_up(self._layout) + warm_up_ik(self._layout)

    # ---------------------------------------------------------- inverse kinematics
    def ik(
        self,
        target: Transform,
        frame: str,
        start: Any = None,
        *,
        free: Any = None,
        options: Any = None,
        allow_approximate: bool = False,
    ) -> IKSolution:
        """Joint values that put ``frame`` at ``target``: inverse kinematics, every answer
        confirmed by the independent oracle (:mod:`kinechain.ik`).

        Args:
            target: ``T_<ref>_<frame>`` [m], a labelled Transform; ``ref`` is the base frame
                or any frame of the robot the free joints do not move.
            frame: the frame to place (a link or a sensor).
            start: the first guess, as :meth:`values` takes joint values (``None``: the
                neutral values), an SRDF state name, or a :class:`RobotState` (a floating
                base's pose comes with it; it is held). Random restarts follow.
            free: names of the joints allowed to move (``None``: every joint); the others
                keep their start values.
            options: a :class:`kinechain.IKOptions` (tolerances [m] and [rad], budgets, mode,
                restarts, seed).
            allow_approximate: return the best found (``converged=False``) instead of
                raising when no answer is within the tolerances.

        Returns:
            An :class:`~kinechain.ik.results.IKSolution`: joint values by name, the state,
            errors [m] and [rad], iterations, restarts, converged, the oracle's error.

        Raises:
            NoSolutionError: no answer within the tolerances and the budget (``.best``).
            FrameMismatchError: a target not labelled ``T_<frame of the robot>_<frame>``.
            FrameNotFoundError, JointNotFoundError, ConfigurationError, JointLimitError:
                bad ``frame``, ``free``, ``start`` or ``options``.
        """
        opts = options_value(options)
        req = self._ik_request(frame, start, free)
        target = check_target(req.layout, target, frame)
        base = self._ik_base(start)
        solution = solve_target(req, target, opts, lambda v: self.at(v, base_pose=base))
        if not solution.converged and not flag(allow_approximate, "allow_approximate"):
            raise no_solution(solution, opts)
        return solution

    def ik_batch(
        self, targets: Any, frame: str, start: Any = None, *, free: Any = None, options: Any = None
    ) -> IKBatch:
        """Inverse kinematics of N targets in one compiled call, restarts per target: "which
        of these N grasp candidates can the arm reach, and how".

        Args:
            targets: an (N, 4, 4) array of ``T_base_frame`` [m], or a sequence of labelled
                ``T_<ref>_<frame>`` Transforms (as :meth:`ik`'s target).
            frame, start, free, options: as :meth:`ik` (one start for every target, or an
                (N, dof) array of starts).

        Returns:
            An :class:`~kinechain.ik.results.IKBatch`: values (N, dof), the converged mask,
            errors, iterations, restarts, and the oracle's check of a sample of the
            converged rows. Rows not converged hold the best found: never use them unread.
        """
        opts = options_value(options)
        many = isinstance(start, np.ndarray) and start.ndim == 2
        req = self._ik_request(frame, None if many else start, free)
        given = self._ik_targets(targets, frame, req)
        if many:
            if start.shape != (len(given), self.dof):
                raise ShapeError(
                    f"start must be one configuration or an array of shape (N, dof) = "
                    f"({len(given)}, {self.dof}), got {start.shape}"
                )
            starts = np.array([self._config.values(row) for row in start]).reshape(start.shape)
        else:
            starts = np.broadcast_to(req.start, (len(given), self.dof))
        return solve_targets(req, given, opts, starts)

    def _ik_request(self, frame: str, start: Any, free: Any) -> Request:
        layout = self._layout
        check_frame_name(layout, frame)
        if isinstance(start, RobotState):
            v = np.array(start.values, np.float64)
        else:
            v = self._config.values(start)
        base = self._ik_base(start)
        B = None
        if layout.floating_base:
            B = np.eye(4) if base is None else np.array(base.matrix, np.float64)
        return Request(layout, self.source.urdf.text, frame, v, free_mask(layout, free), B)

    def _ik_base(self, start: Any) -> Any:
        """A floating base's ``T_base_root`` from a start state (held), else None."""
        if isinstance(start, RobotState) and self._layout.floating_base:
            return start.base_pose
        return None

    def _ik_targets(self, targets: Any, frame: str, req: Request) -> Any:
        if isinstance(targets, Transform):
            raise ShapeError("ik_batch takes N targets; pass [target] for one (or use ik)")
        if isinstance(targets, np.ndarray) or (
            isinstance(targets, Sequence) and targets and not isinstance(targets[0], Transform)
        ):
            M = real_floats(targets, "targets", ShapeError)
            if M.ndim != 3 or M.shape[1:] != (4, 4):
                raise ShapeError(
                    f"targets must be an (N, 4, 4) array of T_{self.base_frame}_{frame} or a "
                    f"sequence of labelled Transforms, got shape {M.shape}"
                )
            rigid_rows(M, f"targets (T_{self.base_frame}_{frame})")
            return M
        return [check_target(req.layout, t, frame) for t in targets]

    # ---------------------------------------------------------------- sensors
    @property
    def sensors(self) -> Mapping[str, Any]:
        """Attached sensors by name, attach order (read-only; :meth:`attach_sensor` adds one)."""
        return self._layout.sensors

    def attach_sensor(
        self,
        name: Any,
        parent: str | None = None,
        T_parent_sensor: Transform | None = None,
        *,
        intrinsics: Any = None,
        max_range: float | None = None,
        convention: str | None = None,
    ) -> Sensor:
        """Attach a sensor frame ``name`` to frame ``parent`` by ``T_parent_sensor`` [m]
        (labelled ``to_frame=parent, from_frame=name``), or attach a
        :class:`~kinechain.camera.sensor.Sensor` record given whole as ``name``.

        Args:
            name: the sensor's frame name, or a ``Sensor`` record (then nothing else).
            parent, T_parent_sensor: an existing frame and the sensor's placement on it.
            intrinsics: a camera's :class:`~kinechain.camera.cameras.CameraIntrinsics`.
            max_range: the largest plausible detection distance [m] (cameras: 20 m).
            convention: ``"optical"`` (``T_parent_sensor`` places the camera's optical
                frame: z forward, x right, y down) or ``"body"`` (its ROS body frame;
                ``R_BODY_OPTICAL`` is appended); see ``Sensor``.

        Returns:
            The attached ``Sensor`` (``robot.sensors[name]``).

        The record is validated once (``Sensor``); here only the name must be free and the
        parent exist. The frame goes into a copy of the Pinocchio model and a new layout,
        published with the record in one assignment under the robot's lock: threads
        computing meanwhile see the robot without the sensor or with it, never half.

        Raises:
            SensorError: the name is taken, a bad record (see ``Sensor``), a record with
            other arguments. FrameNotFoundError: unknown parent. FrameMismatchError: labels.
        """
        if isinstance(name, Sensor):
            given = (parent, T_parent_sensor, intrinsics, max_range, convention)
            if any(v is not None for v in given):
                raise SensorError(
                    f'attach_sensor takes a Sensor record alone; sensor "{name.name}" already '
                    "holds its parent, placement, intrinsics, range and convention"
                )
            sensor = name
        else:
            sensor = Sensor(name, parent, T_parent_sensor, intrinsics, max_range, convention)  # type: ignore[arg-type]
        self._publish(sensor)
        return sensor

    def _publish(self, sensor: Sensor) -> None:
        """Add the frame of a validated record and store it, atomically."""
        T = np.array(sensor.T_parent_sensor.matrix, float)
        with self._attach_lock:
            old = self._layout
            if old.has_frame(sensor.name):
                kind = "sensor" if sensor.name in old.sensors else "frame"
                raise SensorError(
                    f'sensor "{sensor.name}" collides with an existing {kind} of {self.name}; '
                    "choose another name"
                )
            self._layout = old.attach_frame(sensor.name, sensor.parent, T, record=sensor)

    # ------------------------------------------------------ pickle and copy
    def __reduce__(self) -> tuple[Any, ...]:
        """Pickle (and deep-copy) as the URDF text, the options, the SRDF and the sensors.

        The URDF text travels zlib-compressed; the Pinocchio model, its data and every
        derived table are rebuilt by :func:`unpickle_robot`, which validates the text
        again. Sensor records pickle by value. The copy computes exactly what the
        original does.
        """
        src = self.source
        state = {
            "version": PICKLE_VERSION,
            "urdf": zlib.compress(src.urdf.text.encode("utf-8")),
            "format": src.format,
            "source": src.urdf.source,
            "urdf_warnings": src.urdf.warnings,
            "name": self.name,
            "floating_base": self._layout.floating_base,
            "package_dirs": tuple(str(p) for p in src.package_dirs),
            "entry": src.entry,
            "srdf": src.srdf,
            "warnings": self._extra_warnings,
            "sensors": tuple(self._layout.sensors.values()),
            "class": type(self),  # by reference: Robot
        }
        return (unpickle_robot, (state,))

    def __repr__(self) -> str:
        return (
            f"Robot({self.name!r}, dof={self.dof}, links={len(self.link_names)}, "
            f"base_frame={self.base_frame!r}, floating_base={self._layout.floating_base})"
        )


def unpickle_robot(state: Mapping[str, Any]) -> Robot:
    """Rebuild a pickled Robot: validate its URDF text, build Pinocchio, re-add sensors."""
    if state.get("version") != PICKLE_VERSION:
        raise RobotLoadError(
            f"cannot unpickle a Robot of pickle layout {state.get('version')!r}; this kinechain "
            f"reads layout {PICKLE_VERSION} (pickle and unpickle with the same kinechain)"
        )
    urdf = read_urdf(zlib.decompress(state["urdf"]).decode("utf-8"))
    if state["source"] != urdf.source:  # keep the file name in messages
        urdf = dataclasses.replace(urdf, source=state["source"])
    if state["urdf_warnings"] != urdf.warnings:  # warnings name the file too
        urdf = dataclasses.replace(urdf, warnings=tuple(state["urdf_warnings"]))
    robot = state["class"](
        urdf,
        name=state["name"],
        floating_base=state["floating_base"],
        entry=state["entry"],
        package_dirs=[Path(p) for p in state["package_dirs"]],
        srdf=state["srdf"],
        warnings=state["warnings"],
        source_format=state["format"],
    )
    for sensor in state["sensors"]:
        robot._publish(sensor)
    return robot
