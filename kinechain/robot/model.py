"""The Robot: a Pinocchio model with URDF names on top, and its convenience methods.

:class:`Robot` is :class:`~kinechain.robot.core.RobotCore` (model, layout, joint values
by name, sensors, pickling) plus the single-configuration kinematics of this layer
(:meth:`Robot.fk`, :meth:`Robot.transform`, :meth:`Robot.jacobian`, :meth:`Robot.at`) and
the one sanctioned upward link: convenience methods that delegate, lazily and in one
line, to the layers above (:meth:`Robot.fk_batch`, :meth:`Robot.jacobian_batch`,
:meth:`Robot.attach_sensor`, :meth:`Robot.resolve`, :meth:`Robot.resolve_batch`,
:meth:`Robot.resolve_pixels`, :meth:`Robot.project`). Robots are built by
:func:`kinechain.loading.load` (``kinechain.load``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

import kinechain.robot.engines as engines
from kinechain.robot.building import captured_stderr
from kinechain.robot.chain import Poses, forward_kinematics, relative_transform
from kinechain.robot.configuration import JointInfo
from kinechain.robot.core import RobotCore
from kinechain.robot.joint_types import SUPPORTED_JOINT_TYPES
from kinechain.robot.limits import LIMIT_SLACK
from kinechain.transform import Transform

__all__ = [
    "Robot",
    "JointInfo",
    "LIMIT_SLACK",
    "SUPPORTED_JOINT_TYPES",
    "captured_stderr",
]


class Robot(RobotCore):
    """A robot model: Pinocchio underneath, URDF names on top.

    See :class:`~kinechain.robot.core.RobotCore` for construction, attributes, joint
    values, threads and pickling. Joint values (``joints``) are given as
    :meth:`~kinechain.robot.core.RobotCore.values` takes them: ``None`` (neutral), a
    mapping by joint name, a sequence in :attr:`joint_names` order [rad or m], or an SRDF
    state name such as ``"half_sitting"``.
    """

    # -------------------------------------------------------------- kinematics
    def fk(
        self,
        joints: Any = None,
        *,
        base_pose: Any = None,
        check_limits: bool = True,
        strict: bool = False,
    ) -> Poses:
        """Every frame's pose ``T_base_frame`` (``to_frame=base_frame``, unit m).

        Args:
            joints: joint values (see the class docstring); joints not given take their
                neutral value (:meth:`neutral`) unless ``strict``.
            base_pose: floating base only: ``T_base_root`` (Transform or 4x4 [m]).
            check_limits: refuse values outside the URDF limits (``JointLimitError``).
            strict: refuse a configuration that leaves a joint unset (``ConfigurationError``).

        Returns:
            An immutable mapping ``frame name -> Transform`` over :attr:`frame_names`
            (links, sensors, and the base).
        """
        engine = engines.INSTALLED[0]
        if engine is not None and base_pose is None:
            layout = self.layout
            M = engine.poses(layout, joints, check_limits)
            if M is not None:
                return Poses(layout, layout.base_frame, M)
        q = self.q(joints, base_pose=base_pose, check_limits=check_limits, strict=strict)
        return forward_kinematics(self, q)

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
        engine = engines.INSTALLED[0]
        if engine is not None and base_pose is None:
            M = engine.relative(self.layout, joints, target, source, check_limits)
            if M is not None:
                return Transform.from_rigid(M, target, source, "m")
        q = self.q(joints, base_pose=base_pose, check_limits=check_limits, strict=strict)
        return relative_transform(self, target, source, q)

    def jacobian(
        self,
        frame: str,
        joints: Any = None,
        *,
        expressed_in: str | None = None,
        include_base: bool = False,
        base_pose: Any = None,
        check_limits: bool = True,
    ) -> Any:
        """The geometric Jacobian of ``frame`` at one configuration, shape (6, dof)
        (linear [m/rad or m/m] first, then angular), columns in :attr:`joint_names` order
        (mimic joints folded into their leader's column); ``include_base`` adds the
        floating base's 6 columns first. ``expressed_in``: the frame whose axes express
        the twist (default: :attr:`base_frame`). See :func:`kinechain.robot.jacobian.jacobian`."""
        from kinechain.robot.jacobian import jacobian

        return jacobian(
            self,
            frame,
            joints,
            expressed_in=expressed_in,
            include_base=include_base,
            base_pose=base_pose,
            check_limits=check_limits,
        )

    def at(self, joints: Any = None, *, base_pose: Any = None, check_limits: bool = True) -> Any:
        """This robot at one configuration: a frozen state whose poses, transforms and
        Jacobians all use ``joints`` (validated once, as :meth:`fk`).
        See :func:`kinechain.robot.state.at`."""
        from kinechain.robot.state import at

        return at(self, joints, base_pose=base_pose, check_limits=check_limits)

    # ------------------------------------------- convenience: the layers above
    def warm_up(self) -> float:
        """Compile (or load from numba's on-disk cache) the compiled kernels, and let them
        serve :meth:`fk`, :meth:`transform`, :meth:`at`, :meth:`jacobian` and small
        :meth:`fk_batch` calls in this process (every robot): a float64 array or a complete
        dict of joint values then costs one kernel call instead of Pinocchio plus
        validation. Also loads :meth:`fk_batch`'s kernels.
        Until then Pinocchio serves those calls (nothing to compile). Both paths agree to
        float64 rounding and raise the same errors. Returns the seconds it took [s] (the
        README's "Single queries in a loop" gives measured ones). See
        :func:`kinechain.batch.single.warm_up`. Raises :class:`MissingDependencyError`
        without numba."""
        from kinechain.batch.warm import warm_up

        return warm_up(self)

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
            backend: ``"auto"``, ``"numpy"`` or ``"numba"``.

        Returns:
            Shape (N, len(frames), 4, 4), ``dtype``; in ``link_names`` order by default.
            See :func:`kinechain.batch.fk.fk_batch`. After :meth:`warm_up` a small float64
            batch (no ``out``, no base poses) is served by the compiled engine directly.
        """
        engine = engines.INSTALLED[0]
        if engine is not None and out is None and base_poses is None and dtype is np.float64:
            if backend == "auto" or backend == "numba":
                M = engine.batch(self.layout, Q, frames, check_limits)
                if M is not None:
                    return M
        return self._fk_batch(Q, frames, out, dtype, base_poses, check_limits, backend)

    def _fk_batch(
        self, Q: Any, frames: Any, out: Any, dtype: Any, base_poses: Any, check_limits: bool,
        backend: str,
    ) -> np.ndarray:  # fmt: skip
        """:meth:`fk_batch` through the batch layer: every check, every backend."""
        from kinechain.batch import fk  # (a module import: cheaper per call than its function)

        return fk.fk_batch(self, Q, frames, out, dtype, base_poses, check_limits, backend)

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
        from kinechain.batch.jacobian import jacobian_batch

        return jacobian_batch(
            self, Q, frame, expressed_in=expressed_in, out=out, check_limits=check_limits,
            base_poses=base_poses, backend=backend,
        )  # fmt: skip

    def attach_sensor(
        self,
        name: str,
        parent: str,
        T_parent_sensor: Transform,
        *,
        intrinsics: Any = None,
        max_range: float | None = None,
        convention: str | None = None,
    ) -> Any:
        """Attach a sensor frame ``name`` to frame ``parent`` by ``T_parent_sensor`` [m]
        (labelled ``to_frame=parent, from_frame=name``), optionally with camera
        ``intrinsics`` (:class:`~kinechain.sensing.cameras.CameraIntrinsics`) and the
        largest plausible detection distance ``max_range`` [m] (cameras: 20 m). A camera's
        frame is its optical frame (z forward, x right, y down): ``convention="optical"``
        says ``T_parent_sensor`` places it, ``convention="body"`` that it places the
        camera's ROS body frame (x forward; R_BODY_OPTICAL is appended). Returns the
        :class:`~kinechain.sensing.sensors.Sensor`. Thread-safe. Raises
        :class:`SensorError` (name taken, a camera on a body frame), :class:`FrameNotFoundError`
        (unknown parent), :class:`FrameMismatchError` (labels).
        See :func:`kinechain.sensing.sensors.attach_sensor`."""
        from kinechain.sensing.sensors import attach_sensor

        return attach_sensor(
            self, name, parent, T_parent_sensor, intrinsics=intrinsics, max_range=max_range,
            convention=convention,
        )  # fmt: skip

    def resolve(
        self,
        points: Any,
        *,
        sensor: str,
        joints: Any = None,
        target: str | None = None,
        unit: str = "m",
        frame: str | None = None,
        stamp: Any = None,
        buffer: Any = None,
        allow_untrusted: bool = False,
        check_limits: bool = True,
        base_pose: Transform | None = None,
        joint_sigma: Any = None,
        extrinsic_covariance: Any = None,
        point_covariance: Any = None,
        noise: Any = None,
        state: Any = None,
    ) -> Any:
        """Map detections given in sensor frame ``sensor`` into ``target``.

        Args:
            points: shape (3,) or (N, 3), in ``unit`` (``"m"``, ``"mm"``, ...).
            sensor: an attached sensor (:attr:`sensors`); ``frame``: the frame the points
                are declared in, checked against it.
            joints: joint values (as :meth:`values`); not with ``buffer``.
            target: a robot frame (default :attr:`base_frame`) or a frame ``base_pose``
                or the ``buffer`` knows.
            stamp, buffer: look the configuration up at ``stamp`` in a ``StateBuffer``.
            allow_untrusted: accept a chain whose round trip exceeds the tolerance.
            base_pose: ``T_target_base`` for a target outside the robot.
            joint_sigma, extrinsic_covariance, point_covariance: noise, giving
                ``Resolution.covariance`` [m^2]; or grouped: ``noise`` (a
                :class:`~kinechain.sensing.options.Noise`) and ``state`` (a
                :class:`~kinechain.sensing.options.StateSource`: stamp and buffer).

        Returns:
            A :class:`~kinechain.sensing.sensors.Resolution` (points [m], transform,
            round-trip error). See :func:`kinechain.sensing.resolve.resolve`.
        """
        from kinechain.sensing.resolve import resolve

        return resolve(
            self, points, sensor=sensor, joints=joints, target=target, unit=unit, frame=frame,
            stamp=stamp, buffer=buffer, allow_untrusted=allow_untrusted,
            check_limits=check_limits, base_pose=base_pose, joint_sigma=joint_sigma,
            extrinsic_covariance=extrinsic_covariance, point_covariance=point_covariance,
            noise=noise, state=state,
        )  # fmt: skip

    def resolve_batch(
        self,
        points: Any,
        Q: Any,
        *,
        sensor: str,
        target: str | None = None,
        unit: str = "m",
        frame: str | None = None,
        allow_untrusted: bool = False,
        check_limits: bool = True,
        base_poses: Any = None,
    ) -> Any:
        """N detections (N, 3) in ``unit``, each with its own configuration: row ``i`` of
        ``Q`` (N, dof), :attr:`joint_names` order [rad or m]; ``base_poses`` as
        :meth:`fk_batch`; the rest as :meth:`resolve`. Returns a ``Resolution`` whose
        ``transforms`` are (N, 4, 4). See :func:`kinechain.sensing.resolve.resolve_batch`."""
        from kinechain.sensing.resolve import resolve_batch

        return resolve_batch(
            self, points, Q, sensor=sensor, target=target, unit=unit, frame=frame,
            allow_untrusted=allow_untrusted, check_limits=check_limits, base_poses=base_poses,
        )  # fmt: skip

    def resolve_pixels(
        self,
        uv: Any,
        depth: Any,
        *,
        sensor: str,
        unit: str = "m",
        frame: str | None = None,
        pixel_sigma: float | None = None,
        depth_sigma: float | None = None,
        depth_kind: str = "z",
        joints: Any = None,
        target: str | None = None,
        stamp: Any = None,
        buffer: Any = None,
        allow_untrusted: bool = False,
        check_limits: bool = True,
        base_pose: Transform | None = None,
        joint_sigma: Any = None,
        extrinsic_covariance: Any = None,
        point_covariance: Any = None,
        noise: Any = None,
        state: Any = None,
    ) -> Any:
        """Pixel detections ``uv`` [px], (2,) or (N, 2), with ``depth`` along the optical
        axis (``depth_kind="z"``) or along the ray (``"range"``) in ``unit``
        (scalar or (N,)), back-projected through the camera sensor's
        intrinsics and resolved into ``target``; ``pixel_sigma`` [px] and ``depth_sigma``
        [unit] give a covariance; the rest as :meth:`resolve`.
        See :func:`kinechain.sensing.resolve.resolve_pixels`."""
        from kinechain.sensing.resolve import resolve_pixels

        return resolve_pixels(
            self, uv, depth, sensor=sensor, unit=unit, frame=frame, pixel_sigma=pixel_sigma,
            depth_sigma=depth_sigma, depth_kind=depth_kind, joints=joints, target=target, stamp=stamp, buffer=buffer,
            allow_untrusted=allow_untrusted, check_limits=check_limits, base_pose=base_pose,
            joint_sigma=joint_sigma, extrinsic_covariance=extrinsic_covariance,
            point_covariance=point_covariance, noise=noise, state=state,
        )  # fmt: skip

    def project(
        self,
        points: Any,
        *,
        sensor: str,
        joints: Any = None,
        frame: str | None = None,
        base_pose: Any = None,
    ) -> Any:
        """Project points given in ``frame`` (default :attr:`base_frame`) [m], (3,) or
        (N, 3), into camera sensor ``sensor``'s image at ``joints``: pixels [px].
        See :func:`kinechain.sensing.project.project`."""
        from kinechain.sensing.project import project

        return project(self, points, sensor=sensor, joints=joints, frame=frame, base_pose=base_pose)
