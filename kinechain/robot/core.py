"""The core of a :class:`~kinechain.robot.model.Robot`: its Pinocchio model and layout,
joint values by name, sensors as opaque records, and pickling.

A Robot hides Pinocchio's configuration layout: users give joint values by name (or as
a sequence in :attr:`RobotCore.joint_names` order); continuous joints take an angle [rad]
although Pinocchio stores (cos, sin); mimic joints follow their leader (value =
multiplier x leader + offset) and are not set by the user; a planar joint takes its three
coordinates ``NAME:x`` [m], ``NAME:y`` [m], ``NAME:yaw`` [rad] although Pinocchio stores
(x, y, cos, sin); a floating base is set by a pose (``base_pose``). The
single-configuration kinematics (``fk``, ``transform``) and the convenience methods of
the layers above are on :class:`~kinechain.robot.model.Robot`.
"""

from __future__ import annotations

import dataclasses
import threading
import zlib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from kinechain.arrays import real_floats
from kinechain.errors import ConfigurationError, RobotLoadError, SensorError
from kinechain.robot.building import build_model
from kinechain.robot.configuration import ConfigurationMap, JointInfo
from kinechain.robot.layout import RobotLayout, build_layout
from kinechain.robot.registry import RobotEntry
from kinechain.transform import Transform
from kinechain.urdf.reader import UrdfRobot, read_urdf
from kinechain.urdf.srdf import Srdf, named_configurations

__all__ = ["RobotCore", "GENERIC_ROBOT_NAMES", "MAX_RANDOM_ROWS", "PICKLE_VERSION"]

#: URDF robot names too generic to title a robot by (pybullet's r2d2.urdf is "physics").
GENERIC_ROBOT_NAMES = frozenset({"", "physics", "plane", "robot", "model", "urdf", "default"})

#: Layout of a pickled Robot (see :meth:`RobotCore.__reduce__`).
PICKLE_VERSION = 2


#: The most configurations ``random_values`` draws in one call (a 7-dof robot: 560 MB).
MAX_RANDOM_ROWS = 10_000_000


class RobotCore:
    """A robot model: Pinocchio underneath, URDF names on top (see the module docstring).

    Every method may be called from any number of threads at once: each thread computes
    in its own Pinocchio ``Data`` (:meth:`pinocchio_data`), and :meth:`add_sensor`
    publishes a new :attr:`layout` in one assignment (readers see the old or the new
    one, never a mix). A Robot pickles and deep-copies as its URDF text, options, SRDF
    and sensors; Pinocchio is rebuilt on the other side.

    Attributes:
        name: registry name, or the URDF robot name.
        urdf: the validated URDF (:class:`kinechain.urdf.reader.UrdfRobot`).
        entry: the registry entry, or ``None`` for a file or text.
        floating_base: whether a free-flyer root joint was added.
        package_dirs: directories ``package://`` URIs resolve against.
        srdf: the SRDF read at load (:class:`kinechain.urdf.srdf.Srdf`), or ``None``.
        joints: :class:`JointInfo` of every moving joint by name (read-only).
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
    ) -> None:
        self.urdf = urdf
        self.name = name
        self.entry = entry
        self.floating_base = bool(floating_base)
        self.package_dirs = tuple(Path(p) for p in package_dirs)
        self.srdf = srdf
        self._extra_warnings = tuple(warnings)
        self._attach_lock = threading.Lock()  # serialises add_sensor only
        model = build_model(urdf, self.floating_base)
        self._layout = build_layout(urdf, model, robot=name, floating_base=self.floating_base)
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
        self.joints: Mapping[str, JointInfo] = config.joints
        self._warnings = tuple(urdf.warnings) + self._extra_warnings + srdf_warnings

    # ------------------------------------------------------------ the layout
    @property
    def layout(self) -> RobotLayout:
        """The current :class:`~kinechain.robot.layout.RobotLayout` (replaced, never
        changed, when a sensor is attached: read it once per computation)."""
        return self._layout

    @property
    def model(self) -> pin.Model:
        """The ``pinocchio.Model`` (read-only; replaced, not changed, by :meth:`add_sensor`)."""
        return self._layout.model

    def pinocchio_data(self) -> pin.Data:
        """This thread's Pinocchio ``Data`` for the current :attr:`model`."""
        return self._layout.pinocchio_data()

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
    def mimic_joint_names(self) -> tuple[str, ...]:
        """Mimic joints (derived from their leaders), URDF document order."""
        return self._layout.mimic_joint_names

    @property
    def link_names(self) -> tuple[str, ...]:
        """URDF links, root first, parents before children."""
        return self._layout.link_names

    @property
    def frame_names(self) -> tuple[str, ...]:
        """Links, then sensors (and the base frame first for a floating base)."""
        return self._layout.frame_names

    def frame_index(self, frame: str) -> int:
        """Index of ``frame`` in :attr:`frame_names`; :class:`FrameNotFoundError` suggests."""
        return self._layout.index(frame)

    @property
    def dof(self) -> int:
        """Number of independent joints a user sets (a floating base adds 6 more)."""
        return self._layout.dof

    @property
    def display_name(self) -> str:
        """A title for this robot: :attr:`name`, or the URDF file's stem when the name is
        generic (``"physics"`` for pybullet's ``r2d2.urdf``) and differs from the stem."""
        source = self.urdf.source
        if self.entry is not None or source.startswith("<"):  # a registry name, or text
            return self.name
        stem = Path(source).name.split(".")[0]
        generic = self.name.strip().lower() in GENERIC_ROBOT_NAMES
        return stem if generic and stem and stem != self.name else self.name

    @property
    def warnings(self) -> tuple[str, ...]:
        """One-line warnings from loading: the URDF's (file:line), xacro's and the SRDF's."""
        return self._warnings

    @property
    def named_configurations(self) -> Mapping[str, Mapping[str, float]]:
        """SRDF named configurations: name -> {joint: value [rad or m]} (read-only;
        joints a state does not set take their neutral value). Empty without an SRDF."""
        return self._config.named

    # ------------------------------------------------------------ joint values
    @property
    def limits(self) -> Mapping[str, tuple[float, float]]:
        """``joint -> (lower, upper)`` [rad] or [m]; ``(-inf, inf)`` where unlimited."""
        return self._config.limits.as_mapping()

    def neutral(self) -> dict[str, float]:
        """The default joint values by name: 0 where a joint's limits contain 0, else the
        middle of its limits (Panda's ``panda_joint4`` -> -1.5708). A joint not given to
        :meth:`values`, ``fk``, ``transform`` ... takes this value (unless ``strict=True``)."""
        return dict(zip(self.joint_names, self._layout.neutral.tolist()))

    def random_configuration(
        self, n: int | np.random.Generator | None = None, seed: Any = None
    ) -> Any:
        """Uniform joint values within limits [rad or m].

        A joint without finite limits, or with limits wider than ``WIDE_ANGLE_SPAN`` (four
        turns; iris's rotors write +-1e16 rad) or ``WIDE_LENGTH_SPAN_M`` (100 m), is drawn
        from one turn (``[-pi, pi]`` where its limits allow) or 2 m (``[-1, 1]`` m) inside
        its limits: :func:`kinechain.robot.limits.sampling_bounds`.

        Args:
            n: ``None`` for one configuration (a dict by joint name), or how many:
                then an array of shape (n, dof) in :attr:`joint_names` order [rad or m].
                (A ``numpy.random.Generator`` passed here is taken as ``seed``.)
            seed: an int seed, a ``numpy.random.Generator``, or ``None`` (fresh entropy).
        """
        if isinstance(n, np.random.Generator):
            n, seed = None, n
        if n is not None and (isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0):
            raise ConfigurationError(
                f"random_configuration(n=...) takes a count >= 0 or None, got {n!r}; "
                "pass a seed as seed=..."
            )
        if not (seed is None or isinstance(seed, np.random.Generator)) and (
            isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0
        ):
            raise ConfigurationError(
                f"random_configuration: seed must be a whole number >= 0, a "
                f"numpy.random.Generator or None, got {seed!r:.40}"
            )
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        if n is None:
            return dict(zip(self.joint_names, self.random_values(rng).tolist()))
        return self.random_values(rng, int(n))

    def random_values(self, rng: np.random.Generator, n: int | None = None) -> np.ndarray:
        """Uniform joint values within :meth:`sampling_bounds`, shape (dof,) or (n, dof),
        ``joint_names`` order [rad or m].

        ``rng``: a ``numpy.random.Generator`` (``np.random.default_rng(seed)``); ``n``:
        ``None`` or a count in ``[0, MAX_RANDOM_ROWS]`` (ConfigurationError otherwise)."""
        if not isinstance(rng, np.random.Generator):
            raise ConfigurationError(
                f"random_values takes a numpy.random.Generator, e.g. "
                f"np.random.default_rng(0), got {type(rng).__name__}"
            )
        lo, hi = self._config.limits.sampling
        if n is not None and not (
            isinstance(n, (int, np.integer)) and not isinstance(n, bool)
            and 0 <= n <= MAX_RANDOM_ROWS
        ):  # fmt: skip
            raise ConfigurationError(
                f"random_values: n must be a whole number of configurations in "
                f"[0, MAX_RANDOM_ROWS = {MAX_RANDOM_ROWS:,}], got {n!r}"
            )
        size = (len(lo),) if n is None else (int(n), len(lo))
        return rng.uniform(lo, hi, size=size)

    def sampling_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lower, upper)`` arrays used for sampling [rad or m]: the limits, and where a
        joint is unlimited or absurdly wide, one turn or 2 m inside them
        (:func:`kinechain.robot.limits.sampling_bounds`). Fresh, writeable copies."""
        lo, hi = self._config.limits.sampling
        return lo.copy(), hi.copy()

    def values(
        self, joints: Any = None, *, check_limits: bool = True, strict: bool = False
    ) -> np.ndarray:
        """Joint values as a vector in :attr:`joint_names` order [rad or m], validated.

        Args:
            joints: ``None`` (every joint at its neutral value, see :meth:`neutral`), a
                mapping by joint name (missing joints at neutral), a sequence of ``dof``
                numbers, or the name of an SRDF state (:attr:`named_configurations`).
                Continuous joints take an angle [rad]; mimic joints are derived. A planar
                joint ``P`` takes three values, ``P:x`` [m], ``P:y`` [m] (in its plane) and
                ``P:yaw`` [rad] (about its axis), by name one by one or together as
                ``{"P": (x, y, yaw)}`` (:mod:`kinechain.robot.planar`).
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
        """Pinocchio's configuration vector, shape ``(model.nq,)``, for these joint values
        (as :meth:`values`) and ``base_pose`` (floating base: ``T_base_root``, a Transform
        or a 4x4 matrix [m]; ``None`` is the identity)."""
        return self._config.q(joints, base_pose, check_limits, strict)

    def q_from_values(self, v: np.ndarray, base_pose: Any = None) -> np.ndarray:
        """Pinocchio ``q`` (nq,) from a validated value vector (``joint_names`` order, as
        :meth:`values` returns) and ``base_pose`` (as :meth:`q`). Only the dtype is checked
        here (real numbers: ConfigurationError for complex, strings, booleans)."""
        if type(v) is not np.ndarray or v.dtype.kind != "f":
            v = real_floats(v, f"{self.name}: q_from_values values", ConfigurationError)
        return self._config.q_from_values(v, base_pose)

    # ---------------------------------------------------------------- sensors
    @property
    def sensors(self) -> Mapping[str, Any]:
        """Attached sensors by name, attach order (read-only; :meth:`add_sensor` adds one)."""
        return self._layout.sensors

    def add_sensor(self, sensor: Any) -> None:
        """Add the frame of ``sensor`` and store the record, atomically (thread-safe).

        ``sensor``: a record with ``name``, ``parent`` (an existing frame) and
        ``T_parent_sensor`` (a Transform [m]; the caller validated it:
        :func:`kinechain.sensing.sensors.attach_sensor`). The frame goes into a copy of the
        Pinocchio model and a new layout, published in one assignment under the robot's
        lock: callers computing meanwhile keep the layout they started with.

        Raises :class:`SensorError` when the name is taken, :class:`FrameNotFoundError`
        for an unknown parent.
        """
        name, parent = getattr(sensor, "name", None), getattr(sensor, "parent", None)
        T_record = getattr(sensor, "T_parent_sensor", None)
        if not (
            isinstance(name, str) and isinstance(parent, str) and isinstance(T_record, Transform)
        ):
            raise SensorError(
                "add_sensor takes a sensor record (name, parent, T_parent_sensor: a "
                f"Transform), got {type(sensor).__name__}; use robot.attach_sensor(...)"
            )
        T = np.array(T_record.matrix, float)
        with self._attach_lock:
            old = self._layout
            if old.has_frame(name):
                kind = "sensor" if name in old.sensors else "frame"
                raise SensorError(
                    f'sensor "{name}" collides with an existing {kind} of {self.name}; '
                    "choose another name"
                )
            self._layout = old.attach_frame(name, sensor.parent, T, record=sensor)

    # ------------------------------------------------------ pickle and copy
    def __reduce__(self) -> tuple[Any, ...]:
        """Pickle (and deep-copy) as the URDF text, the options, the SRDF and the sensors.

        The URDF text travels zlib-compressed; the Pinocchio model, its data and every
        derived table are rebuilt by :func:`unpickle_robot`, which validates the text
        again. Sensor records pickle by value. The copy computes exactly what the
        original does.
        """
        state = {
            "version": PICKLE_VERSION,
            "urdf": zlib.compress(self.urdf.text.encode("utf-8")),
            "source": self.urdf.source,
            "urdf_warnings": self.urdf.warnings,
            "name": self.name,
            "floating_base": self.floating_base,
            "package_dirs": tuple(str(p) for p in self.package_dirs),
            "entry": self.entry,
            "srdf": self.srdf,
            "warnings": self._extra_warnings,
            "sensors": tuple(self._layout.sensors.values()),
            "class": type(self),  # by reference: Robot
        }
        return (unpickle_robot, (state,))

    def __repr__(self) -> str:
        return (
            f"Robot({self.name!r}, dof={self.dof}, links={len(self.link_names)}, "
            f"base_frame={self.base_frame!r}, floating_base={self.floating_base})"
        )


def unpickle_robot(state: Mapping[str, Any]) -> RobotCore:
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
    )
    for sensor in state["sensors"]:
        robot.add_sensor(sensor)
    return robot
