"""The one exception hierarchy of kinechain.

Every error kinechain raises on bad input is a :class:`KinechainError`. The
subclasses say *what* was wrong; their messages say *where* (file, element,
joint, frame) and *what would have been valid*.
"""

from __future__ import annotations

import difflib
import importlib
import warnings
from collections.abc import Iterable
from types import ModuleType
from typing import ClassVar, TypeVar

_E = TypeVar("_E", bound="KinechainError")

__all__ = [
    "KinechainError",
    "FrameMismatchError",
    "UnitMismatchError",
    "NotRigidError",
    "ShapeError",
    "URDFError",
    "XacroError",
    "RobotNotFoundError",
    "RobotLoadError",
    "JointNotFoundError",
    "ConfigurationError",
    "JointLimitError",
    "FrameNotFoundError",
    "SensorError",
    "UntrustedTransformError",
    "ExtrapolationError",
    "TimestampError",
    "MeshNotFoundError",
    "MissingDependencyError",
    "OutputPathError",
    "UnsafeMeshError",
    "IKError",
    "NoSolutionError",
    "CalibrationError",
    "DegenerateMotionError",
    "KinechainWarning",
    "warn",
    "OPTIONAL_EXTRAS",
    "missing_dependency",
    "optional_import",
    "suggest",
    "unknown_name_message",
]

#: How many valid choices an error message lists before it abbreviates.
MAX_LISTED_CHOICES = 30


class KinechainError(Exception):
    """Base class of every error kinechain raises on purpose.

    ``Error.for_name(name, owner, choices)`` builds the message of a failed name lookup itself
    (``Frame "panda_hnd" is not a frame of panda; did you mean "panda_hand"? Frames: [...]``) and
    keeps its context on the error: ``.name``, ``.owner`` and ``.choices`` (the valid names).
    """

    #: What a failed lookup of this error names ("frame", "joint", ...).
    kind: ClassVar[str] = "name"
    name: str | None = None
    owner: str | None = None
    choices: tuple[str, ...] = ()

    @classmethod
    def for_name(
        cls: type[_E],
        name: object,
        owner: str,
        choices: Iterable[str],
        *,
        kind: str | None = None,
        hint: str = "",
    ) -> _E:
        """The error for ``name`` not being one of ``choices`` of ``owner``.

        ``kind`` overrides the class's noun (a :class:`ConfigurationError` for a "named
        configuration"); ``hint`` is appended after the list, e.g. how to add such a name.
        """
        listed = tuple(str(c) for c in choices)
        message = unknown_name_message(kind or cls.kind, str(name), owner, listed)
        err = cls(message + (f"; {hint}" if hint else ""))
        err.name, err.owner, err.choices = str(name), owner, listed
        return err


class FrameMismatchError(KinechainError, ValueError):
    """Two transforms or a transform and points whose frames do not cancel."""


class UnitMismatchError(KinechainError, ValueError):
    """Lengths in different units met without an explicit conversion."""


class NotRigidError(KinechainError, ValueError):
    """A matrix that is not a rigid transform (off SO(3), det <= 0, NaN/inf).

    ``error`` carries the measured ``||R^T R - I||_F`` (``nan`` when the input
    held non-finite numbers).
    """

    def __init__(self, message: str, error: float = float("nan")) -> None:
        super().__init__(message)
        self.error = float(error)


class ShapeError(KinechainError, ValueError):
    """An array of the wrong shape, dtype, or with non-finite entries."""


class URDFError(KinechainError, ValueError):
    """A URDF that cannot be read, or that violates the URDF format."""


class XacroError(URDFError):
    """A xacro file that cannot be expanded: its own error, a bound of the expansion
    (time, memory, output size), a read outside the declared directories, or unexpanded
    xacro in a file kinechain was not asked to expand."""


class MJCFError(URDFError):
    """An MJCF (MuJoCo XML) file that cannot be read: malformed XML, a bad number, an
    ``<include>`` outside the model's folder, a reference to a class or joint that does not
    exist. Messages name the file, the line and the element."""


class MJCFUnsupportedError(MJCFError):
    """A valid MJCF model whose kinematics kinechain cannot represent faithfully (a ball
    joint, a free joint below the top level or beside other bodies, a nonlinear joint
    coupling, ``<replicate>``): refused with the element and line, never approximated."""


class _NotFound(KinechainError, KeyError):
    """A failed name lookup: a ``KeyError`` (so ``Mapping.get`` and ``in`` work) whose
    message prints without ``KeyError``'s quotes."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


class RobotNotFoundError(_NotFound):
    """A robot name that is neither a registry entry nor a URDF file."""

    kind = "robot"


class RobotLoadError(KinechainError, RuntimeError):
    """A registry entry whose files exist but cannot be loaded."""


class JointNotFoundError(_NotFound):
    """A joint name the robot does not have."""

    kind = "joint"


class ConfigurationError(KinechainError, ValueError):
    """A configuration of the wrong length, with NaN/inf, or setting a mimic joint."""


class JointLimitError(ConfigurationError):
    """A joint value outside the URDF limits (opt out with ``check_limits=False``)."""


class FrameNotFoundError(_NotFound):
    """A frame name the robot does not have."""

    kind = "frame"


class SensorError(KinechainError, ValueError):
    """A sensor attached to a missing link, or whose name collides with a frame."""


class UntrustedTransformError(KinechainError, ArithmeticError):
    """A round-trip error above tolerance; ``epsilon`` carries it [m]."""

    def __init__(self, message: str, epsilon: float) -> None:
        super().__init__(message)
        self.epsilon = float(epsilon)


class ExtrapolationError(KinechainError, LookupError):
    """A stamp outside the time buffer (in the past or in the future)."""


class TimestampError(KinechainError, ValueError):
    """A NaN, out-of-order or repeated timestamp."""


class MeshNotFoundError(KinechainError, FileNotFoundError):
    """A mesh file named by a URDF that does not exist on disk."""


class MissingDependencyError(KinechainError, ImportError):
    """An optional dependency (an extra) that is not installed."""


class OutputPathError(KinechainError, OSError):
    """An output path that is not a regular file or a new path (a device node, FIFO,
    socket or directory), or that cannot be written."""


class UnsafeMeshError(MeshNotFoundError):
    """A mesh or texture a snapshot refuses to embed: outside the robot's roots, not a
    mesh/texture format, or not what its suffix claims (``strict=True``)."""


class IKError(KinechainError, ArithmeticError):
    """Inverse kinematics that found no answer to trust."""


class NoSolutionError(IKError):
    """No configuration within the tolerances was found within the budget. ``best`` is the
    best one found (a :class:`kinechain.IKSolution` with ``converged=False``); the message
    gives its residual and what to try."""

    best: object = None


class CalibrationError(KinechainError, ValueError):
    """Calibration inputs that cannot give an answer: samples of the wrong shape or labels,
    too few usable samples, a refinement that does not converge."""


class DegenerateMotionError(CalibrationError):
    """Robot motions that cannot determine a hand-eye calibration: too few poses, rotations
    too small, or all rotation axes (nearly) parallel. The message names the motion that
    would fix it. ``axis_ratio`` carries the smallest over the largest singular value of the
    stacked relative rotation vectors; ``max_rotation_deg`` the largest relative rotation."""

    def __init__(
        self, message: str, axis_ratio: float = float("nan"), max_rotation_deg: float = 0.0
    ) -> None:
        super().__init__(message)
        self.axis_ratio = float(axis_ratio)
        self.max_rotation_deg = float(max_rotation_deg)


class KinechainWarning(UserWarning):
    """Category of every warning kinechain issues through Python's :mod:`warnings`.

    The same text is kept on the result (``robot.warnings``, ``resolution.warnings``, ...), so
    a caller can read it there, filter it (``warnings.filterwarnings("ignore",
    category=kc.KinechainWarning)``) or turn it into an error (``"error"``).
    """


def warn(messages: Iterable[str], *, stacklevel: int = 3) -> None:
    """Issue each message as a :class:`KinechainWarning` (the caller keeps them on its result)."""
    for message in messages:
        warnings.warn(message, KinechainWarning, stacklevel=stacklevel)


#: The optional modules (top-level names) each extra installs: ``pip install
#: "kinechain[EXTRA]"`` (pyproject.toml's optional dependencies).
OPTIONAL_EXTRAS: dict[str, tuple[str, ...]] = {
    "dataset": ("dask", "distributed", "pyarrow"),
    "logs": ("mcap", "mcap_ros2", "pyarrow"),
    "xacro": ("xacro",),
    "yaml": ("yaml",),
    "plot": ("matplotlib",),
}

#: The distribution a module comes from, where its name differs from the module's.
_DISTRIBUTIONS = {"yaml": "PyYAML", "mcap_ros2": "mcap-ros2-support"}


def _extra_of(module: str, extra: str | None) -> str | None:
    """The extra to install for ``module``: ``extra`` when it holds the module, else the
    first that does (``None``: not an optional module)."""
    if extra is not None and module in OPTIONAL_EXTRAS.get(extra, ()):
        return extra
    return next((e for e, mods in OPTIONAL_EXTRAS.items() if module in mods), None)


def missing_dependency(
    module: str, needed_for: str, extra: str | None = None, reason: str = ""
) -> MissingDependencyError:
    """The one-line error for the optional ``module`` (top-level name) missing: what needs
    it, and the pip command of its extra (``extra``, or the one holding it), from a package
    index and from a clone."""
    extra = _extra_of(module, extra) or extra or module
    what = _DISTRIBUTIONS.get(module, module)
    return MissingDependencyError(
        f"{needed_for} needs {what}, which is not installed{reason}; "
        f'pip install "kinechain[{extra}]" (from a clone: pip install ".[{extra}]")'
    )


def optional_import(module: str, needed_for: str, extra: str | None = None) -> ModuleType:
    """Import the optional ``module`` (``"pyarrow.parquet"``), or raise
    :func:`missing_dependency`'s :class:`MissingDependencyError` for it, or for the optional
    module it needs (dask's ``dataframe`` without pyarrow names pyarrow). ``extra``: the
    extra to name when it holds the module (pyarrow is in ``dataset`` and ``logs``). Every
    optional import of kinechain goes through here."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        name = str(getattr(exc, "name", None) or "").split(".")[0]
        missing = name if _extra_of(name, extra) else module.split(".")[0]
        if _extra_of(missing, extra) is None:
            raise
        first = (str(exc).splitlines() or [type(exc).__name__])[0]
        reason = "" if missing == name else f" ({first})"
        raise missing_dependency(missing, needed_for, extra, reason) from None


def suggest(name: str, choices: Iterable[str], n: int = 3) -> list[str]:
    """Return up to ``n`` names of ``choices`` closest to ``name``."""
    choices = list(choices)
    close = difflib.get_close_matches(name, choices, n=n, cutoff=0.6)
    if not close:
        lowered = name.lower()
        close = [c for c in choices if lowered in c.lower() or c.lower() in lowered][:n]
    return close


def unknown_name_message(kind: str, name: str, owner: str, choices: Iterable[str]) -> str:
    """``Frame "panda_hnd" is not a frame of panda; did you mean "panda_hand"? Frames: [...]``."""
    choices = list(choices)
    close = suggest(name, choices)
    msg = f'{kind.capitalize()} "{name}" is not a {kind} of {owner}'
    if close:
        msg += "; did you mean " + " or ".join(f'"{c}"' for c in close) + "?"
    else:
        msg += "."
    listed = choices[:MAX_LISTED_CHOICES]
    more = f", ... ({len(choices) - len(listed)} more)" if len(choices) > len(listed) else ""
    msg += f" {kind.capitalize()}s: [" + ", ".join(listed) + more + "]"
    return msg
