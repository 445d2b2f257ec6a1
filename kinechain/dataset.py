"""Recorded data at scale: forward kinematics and detections over tables, through Dask.

Optional extra ``kinechain[dataset]`` (``dask[distributed]``, ``pyarrow``, pandas through
``dask.dataframe``); every dependency is imported inside the functions, so importing
this module needs none of them.

* :func:`fk_dask`: a dask array of joint values ``Q`` (N, dof), chunked along N, to a
  dask array (N, len(frames), 4, 4) of poses ``T_base_frame`` [m], one
  :func:`~kinechain.batch.fk.fk_batch` call per chunk (``map_blocks`` with an explicit
  ``meta``: nothing is ever called on dummy inputs).
* :func:`add_poses`: a pandas or dask DataFrame whose rows hold a joint state (one list
  column such as LeRobot's ``observation.state``, or one column per joint) gets seven
  float64 columns per frame, ``{frame}.x/.y/.z`` [m, base frame] and
  ``{frame}.qx/.qy/.qz/.qw`` (unit quaternion, ``qw >= 0``), computed per partition.
* :func:`resolve_table`: detections (points in a sensor frame, with stamps) resolved into
  the base frame at their own stamps, the joint states coming from another table; one
  :class:`~kinechain.sensing.timebuffer.StateBuffer` per episode, so no stamp is ever
  interpolated across an episode boundary.
* :func:`resolve_rows`: the per-row resolution both :func:`resolve_table` and
  :mod:`kinechain.logs` use: rows outside the buffer are reported per row, not fatal.

The robot travels to Dask workers by pickling. Each worker process compiles (or loads
from numba's on-disk cache) the FK kernels once, on its first chunk;
:func:`warm_workers` measures that first-call cost per worker so a caller can report it.

Threads: Dask already runs one task per worker thread, so every chunk runs the compiled
kernel on ``kernel_threads=1`` thread by default (numba's thread count is per calling
thread); ``kernel_threads=None`` leaves numba's own setting.
"""

from __future__ import annotations

import contextlib
import importlib
import math
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from kinechain.constants import ROUND_TRIP_TOLERANCE_M
from kinechain.errors import (
    ConfigurationError,
    ExtrapolationError,
    MissingDependencyError,
    ShapeError,
    TimestampError,
)

if TYPE_CHECKING:  # pragma: no cover
    from kinechain.robot.model import Robot
    from kinechain.sensing.timebuffer import StateBuffer

__all__ = [
    "POSE_FIELDS",
    "RESOLVED_FIELDS",
    "StateSpec",
    "add_poses",
    "fk_dask",
    "pose_columns",
    "resolve_rows",
    "resolve_table",
    "state_matrix",
    "warm_workers",
]

#: The seven columns :func:`add_poses` writes per frame: position [m] and unit quaternion.
POSE_FIELDS = ("x", "y", "z", "qx", "qy", "qz", "qw")

#: The columns :func:`resolve_rows` returns per detection (besides the stamp).
RESOLVED_FIELDS = ("x", "y", "z", "round_trip_error", "gap", "trusted", "error")

#: Extra state buffered past an episode's span so its last stamp is inside [s].
_WINDOW_MARGIN_S = 1.0

_INSTALL = {"dataset": 'pip install "kinechain[dataset]"', "logs": 'pip install "kinechain[logs]"'}


def _need(module: str, extra: str = "dataset") -> Any:
    """Import ``module`` or raise :class:`MissingDependencyError` with the pip command."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingDependencyError(
            f"kinechain.{extra} needs {module.split('.')[0]} ({exc}); install it with "
            f"{_INSTALL[extra]}"
        ) from None


@contextlib.contextmanager
def _kernel_threads(n: int | None) -> Iterator[None]:
    """Run the compiled FK kernel on ``n`` threads in this (calling) thread."""
    if n is None:
        yield
        return
    try:
        import numba
    except ImportError:  # pragma: no cover - the numpy backend has no threads
        yield
        return
    old = numba.get_num_threads()
    numba.set_num_threads(max(1, min(int(n), numba.config.NUMBA_NUM_THREADS)))
    try:
        yield
    finally:
        numba.set_num_threads(old)


# ------------------------------------------------------------------- validation
def _frames(robot: Robot, frames: Any) -> tuple[str, ...]:
    if frames is None:
        return tuple(robot.link_names)
    if isinstance(frames, str):
        raise ConfigurationError(
            f"frames must be a sequence of frame names, got the string {frames!r}; "
            f"pass [{frames!r}]"
        )
    out = tuple(frames)
    for f in out:
        robot.frame_index(f)  # FrameNotFoundError with suggestions
    if not out:
        raise ConfigurationError("frames is empty; name at least one frame, e.g. frames=['tool']")
    return out


def _robot_token(robot: Robot) -> str:
    """A deterministic token of what the robot computes (URDF, base, sensors)."""
    from dask.base import tokenize

    sensors = [
        (s.name, s.parent, np.asarray(s.T_parent_sensor.matrix).tobytes())
        for s in robot.sensors.values()
    ]
    return tokenize(robot.name, robot.urdf.text, robot.floating_base, robot.frame_names, sensors)


def _check_columns(columns: Sequence[str], wanted: Sequence[str], what: str) -> None:
    have = list(columns)
    for c in wanted:
        if c not in have:
            from kinechain.errors import suggest

            close = suggest(str(c), [str(h) for h in have])
            hint = ("; did you mean " + " or ".join(repr(x) for x in close) + "?") if close else ""
            raise ConfigurationError(
                f"{what} {c!r} is not a column of the table{hint}; columns: {have[:30]}"
            )


# ------------------------------------------------------------------------ fk_dask
def _fk_block(
    q: np.ndarray,
    robot: Robot,
    frames: tuple[str, ...],
    dtype: np.dtype,
    check_limits: bool,
    kernel_threads: int | None,
) -> np.ndarray:
    with _kernel_threads(kernel_threads):
        return robot.fk_batch(
            np.ascontiguousarray(q), frames=frames, dtype=dtype, check_limits=check_limits
        )


def fk_dask(
    robot: Robot,
    Q: Any,
    frames: Sequence[str] | None = None,
    *,
    dtype: Any = np.float64,
    check_limits: bool = True,
    kernel_threads: int | None = 1,
) -> Any:
    """Poses ``T_base_frame`` of ``frames`` for a dask array of configurations.

    Args:
        robot: a loaded :class:`~kinechain.robot.model.Robot` (pickled to the workers).
        Q: joint values, a dask (or numpy) array of shape (N, dof) in
            :attr:`Robot.joint_names` order [rad or m], chunked along N; the dof axis
            is rechunked to one chunk.
        frames: frame names; ``None`` means :attr:`Robot.link_names`.
        dtype: ``np.float64`` or ``np.float32`` output.
        check_limits: reject values outside the URDF limits (raised when computed).
        kernel_threads: threads of the compiled kernel per task (default 1: Dask
            runs one task per worker thread); ``None`` leaves numba's setting.

    Returns:
        A lazy dask array (N, len(frames), 4, 4) [m], chunks ``(Q.chunks[0], F, 4, 4)``.

    Raises:
        ConfigurationError: ``Q`` not 2-D with ``dof`` columns, or not numeric.
        FrameNotFoundError: an unknown frame. ShapeError: an unknown dtype.
    """
    da = _need("dask.array")
    fr = _frames(robot, frames)
    dt = np.dtype(dtype) if dtype in (np.float64, np.float32, "float64", "float32") else None
    if dt is None:
        raise ShapeError(f"dtype must be float64 or float32, got {dtype!r}")
    if not isinstance(Q, da.Array):
        Q = da.from_array(np.asarray(Q), chunks=(max(1, min(len(Q), 1 << 17)), -1))
    if Q.ndim != 2 or Q.shape[1] != robot.dof:
        raise ConfigurationError(
            f"{robot.name} takes Q of shape (N, {robot.dof}) in joint_names order "
            f"{list(robot.joint_names)}, got {Q.shape}"
        )
    if not np.issubdtype(Q.dtype, np.number) or np.issubdtype(Q.dtype, np.complexfloating):
        raise ConfigurationError(f"Q must hold real numbers, got dtype {Q.dtype}")
    Q = Q.astype(np.float64).rechunk({1: -1})
    from dask.base import tokenize

    name = "kinechain-fk-" + tokenize(
        Q.name, fr, dt.str, check_limits, kernel_threads, _robot_token(robot)
    )
    return Q.map_blocks(
        _fk_block,
        robot,
        fr,
        dt,
        bool(check_limits),
        kernel_threads,
        dtype=dt,
        chunks=(Q.chunks[0], (len(fr),), (4,), (4,)),
        new_axis=[2, 3],
        meta=np.empty((0, 0, 0, 0), dt),
        name=name,
    )


# ---------------------------------------------------------------- joint states
@dataclass(frozen=True)
class StateSpec:
    """Where a table row keeps its joint state, and how to read it.

    Attributes:
        column: the list column (e.g. ``"observation.state"``), or ``None``.
        joint_columns: one column per joint, in :attr:`Robot.joint_names` order, or ``()``.
        positions: for a list column, the entry of each joint (``joint_names`` order).
        width: the list length every row must have.
        scale: per joint, the factor to [rad] or [m] (pi/180 for angles in degrees).
    """

    column: str | None
    joint_columns: tuple[str, ...]
    positions: tuple[int, ...]
    width: int
    scale: tuple[float, ...]

    @property
    def columns(self) -> tuple[str, ...]:
        """The table columns the state is read from."""
        return (self.column,) if self.column is not None else self.joint_columns

    @classmethod
    def build(
        cls,
        robot: Robot,
        *,
        state_column: str | None = None,
        joint_columns: Sequence[str] | Mapping[str, str] | None = None,
        state_names: Sequence[str] | None = None,
        degrees: bool = False,
    ) -> StateSpec:
        """Validate the choice: exactly one of ``state_column`` and ``joint_columns``.

        ``state_names`` names the entries of the list column (default: the robot's
        ``joint_names``, in order); every joint must be among them, extra entries
        are ignored. ``joint_columns`` is a sequence in ``joint_names`` order or a
        mapping ``joint -> column``. ``degrees``: revolute and continuous joint values
        are in degrees (prismatic stay in metres).
        """
        if (state_column is None) == (joint_columns is None):
            raise ConfigurationError(
                "give the joint state as state_column='observation.state' (one list column) "
                "or as joint_columns=[...] (one column per joint), not both and not neither"
            )
        scale = tuple(
            math.pi / 180.0 if degrees and robot.joints[n].type != "prismatic" else 1.0
            for n in robot.joint_names
        )
        if state_column is not None:
            names = tuple(robot.joint_names) if state_names is None else tuple(state_names)
            missing = [n for n in robot.joint_names if n not in names]
            if missing:
                raise ConfigurationError(
                    f"state_names {list(names)} lack joint(s) {missing} of {robot.name}; "
                    f"name every joint of {list(robot.joint_names)}"
                )
            pos = tuple(names.index(n) for n in robot.joint_names)
            return cls(str(state_column), (), pos, len(names), scale)
        if isinstance(joint_columns, Mapping):
            unknown = [j for j in joint_columns if j not in robot.joint_names]
            if unknown:
                robot.values({unknown[0]: 0.0})  # JointNotFoundError with suggestions
            missing = [n for n in robot.joint_names if n not in joint_columns]
            if missing:
                raise ConfigurationError(
                    f"joint_columns names no column for joint(s) {missing} of {robot.name}"
                )
            cols = tuple(str(joint_columns[n]) for n in robot.joint_names)
        else:
            assert joint_columns is not None
            if isinstance(joint_columns, str):
                raise ConfigurationError(
                    f"joint_columns must be a sequence of column names, got the string "
                    f"{joint_columns!r}; for one list column pass state_column={joint_columns!r}"
                )
            cols = tuple(str(c) for c in joint_columns)
            if len(cols) != robot.dof:
                raise ConfigurationError(
                    f"joint_columns needs one column per joint of {robot.name} "
                    f"{list(robot.joint_names)}, got {len(cols)}: {list(cols)}"
                )
        return cls(None, cols, tuple(range(robot.dof)), robot.dof, scale)


def _list_values(values: Any, spec: StateSpec, n: int) -> np.ndarray:
    """A list column (pandas Series of arrays/lists, or Arrow) as float64 (n, width)."""
    pa = _need("pyarrow")
    pc = _need("pyarrow.compute")
    col = spec.column
    if isinstance(values, (pa.Array, pa.ChunkedArray)) or _is_arrow_series(values):
        arr = values if isinstance(values, (pa.Array, pa.ChunkedArray)) else pa.array(values)
        if isinstance(arr, pa.ChunkedArray):
            arr = arr.combine_chunks()
        if not (pa.types.is_list(arr.type) or pa.types.is_large_list(arr.type)) and not (
            pa.types.is_fixed_size_list(arr.type)
        ):
            raise ConfigurationError(
                f"state column {col!r} must hold one list of joint values per row, "
                f"got Arrow type {arr.type}"
            )
        if arr.null_count:
            row = int(np.flatnonzero(np.asarray(arr.is_null()))[0])
            raise ConfigurationError(f"state column {col!r}: row {row} is null")
        lengths = np.asarray(pc.list_value_length(arr), dtype=np.int64)
        _check_lengths(lengths, spec)
        flat = arr.flatten()
        try:
            V = np.asarray(flat.to_numpy(zero_copy_only=False), dtype=np.float64)
        except (TypeError, ValueError, pa.ArrowInvalid):
            raise ConfigurationError(
                f"state column {col!r} must hold numbers, got {flat.type}"
            ) from None
        return V.reshape(n, spec.width)
    seq = list(values)
    if (seq and isinstance(seq[0], str)) or "str" in str(getattr(values, "dtype", "")):
        first = repr(str(seq[0])[:40]) if seq else "''"
        raise ConfigurationError(
            f"state column {col!r} holds strings such as {first}, not lists of "
            "numbers: dask.dataframe.from_pandas converts object columns to strings; build the "
            "frame under dask.config.set({'dataframe.convert-string': False}), or read the "
            "Parquet files with dask.dataframe.read_parquet"
        )
    lengths = np.fromiter((np.size(v) for v in seq), np.int64, len(seq))
    _check_lengths(lengths, spec)
    try:
        return np.array(seq, dtype=np.float64).reshape(n, spec.width)
    except (TypeError, ValueError):
        raise ConfigurationError(f"state column {col!r} must hold numbers") from None


def _is_arrow_series(values: Any) -> bool:
    dtype = getattr(values, "dtype", None)
    return type(dtype).__name__ == "ArrowDtype"


def _check_lengths(lengths: np.ndarray, spec: StateSpec) -> None:
    bad = np.flatnonzero(lengths != spec.width)
    if len(bad):
        r = int(bad[0])
        raise ConfigurationError(
            f"state column {spec.column!r}: row {r} holds {int(lengths[r])} values, expected "
            f"{spec.width} (one per name of state_names, or joint_names by default)"
        )


def state_matrix(table: Any, spec: StateSpec) -> np.ndarray:
    """Joint values (N, dof) [rad or m], ``joint_names`` order, from a pandas or Arrow table."""
    n = table.num_rows if hasattr(table, "num_rows") else len(table)
    _check_columns(_column_names(table), spec.columns, "state column")
    if spec.column is not None:
        V = _list_values(table[spec.column], spec, n)
        Q = V[:, list(spec.positions)]
    else:
        Q = np.empty((n, len(spec.joint_columns)))
        for k, c in enumerate(spec.joint_columns):
            col = table[c]
            a = col.to_numpy() if hasattr(col, "to_numpy") else np.asarray(col)
            try:
                Q[:, k] = np.asarray(a, dtype=np.float64)
            except (TypeError, ValueError):
                raise ConfigurationError(f"joint column {c!r} must hold numbers") from None
    scale = np.asarray(spec.scale)
    if (scale != 1.0).any():
        Q = Q * scale
    return np.ascontiguousarray(Q)


def _column_names(table: Any) -> list[str]:
    if hasattr(table, "column_names"):
        return list(table.column_names)
    return [str(c) for c in table.columns]


# ---------------------------------------------------------------------- poses
def pose_columns(M: np.ndarray, frames: Sequence[str]) -> dict[str, np.ndarray]:
    """``{frame}.x/.y/.z`` [m] and ``{frame}.qx/.qy/.qz/.qw`` (``qw >= 0``) from (N, F, 4, 4).

    The quaternion is :meth:`Transform.quaternion_xyzw`'s, vectorised (SciPy's
    conversion, sign fixed so ``qw >= 0``).
    """
    from scipy.spatial.transform import Rotation

    out: dict[str, np.ndarray] = {}
    for k, f in enumerate(frames):
        T = M[:, k]
        for i, axis in enumerate("xyz"):
            out[f"{f}.{axis}"] = np.ascontiguousarray(T[:, i, 3], dtype=np.float64)
        q = Rotation.from_matrix(T[:, :3, :3]).as_quat() if len(T) else np.empty((0, 4))
        q[q[:, 3] < 0] *= -1.0
        for i, c in enumerate(("qx", "qy", "qz", "qw")):
            out[f"{f}.{c}"] = np.ascontiguousarray(q[:, i])
    return out


def _pose_names(frames: Sequence[str]) -> list[str]:
    return [f"{f}.{c}" for f in frames for c in POSE_FIELDS]


def _poses_partition(
    pdf: Any,
    robot: Robot,
    frames: tuple[str, ...],
    spec: StateSpec,
    check_limits: bool,
    kernel_threads: int | None,
) -> Any:
    """One pandas partition with its pose columns appended."""
    Q = state_matrix(pdf, spec)
    with _kernel_threads(kernel_threads):
        M = robot.fk_batch(Q, frames=frames, check_limits=check_limits)
    cols = pose_columns(M, frames)
    out = pdf.copy(deep=False)
    for name, values in cols.items():
        out[name] = values
    return out


def add_poses(
    robot: Robot,
    df: Any,
    *,
    frames: Sequence[str],
    state_column: str | None = None,
    joint_columns: Sequence[str] | Mapping[str, str] | None = None,
    state_names: Sequence[str] | None = None,
    degrees: bool = False,
    check_limits: bool = True,
    kernel_threads: int | None = 1,
) -> Any:
    """Append, per frame, seven float64 pose columns to a table of joint states.

    Args:
        robot: the robot whose joint states the rows hold.
        df: a pandas or dask DataFrame (the caller's frame is not modified).
        frames: frames to add, e.g. ``["gripper"]``.
        state_column: one list column per row (LeRobot's ``"observation.state"``).
        joint_columns: or one column per joint (``joint_names`` order, or a mapping).
        state_names: names of the list entries (default ``robot.joint_names``).
        degrees: angles in the table are degrees (converted to rad).
        check_limits: reject states outside the URDF limits (``JointLimitError``).
        kernel_threads: as :func:`fk_dask`.

    Returns:
        The same kind of frame with columns ``{frame}.x/.y/.z`` [m, base frame] and
        ``{frame}.qx/.qy/.qz/.qw`` appended (same partitions for a dask frame).

    Raises:
        ConfigurationError: both or neither state choice, a missing column, a row of the
        wrong length, a pose column that already exists. FrameNotFoundError: unknown frame.
        JointLimitError: a state outside the limits (raised when computed).
    """
    fr = _frames(robot, frames)
    spec = StateSpec.build(
        robot,
        state_column=state_column,
        joint_columns=joint_columns,
        state_names=state_names,
        degrees=degrees,
    )
    columns = [str(c) for c in df.columns]
    _check_columns(columns, spec.columns, "state column")
    new = _pose_names(fr)
    clash = [c for c in new if c in columns]
    if clash:
        raise ConfigurationError(
            f"the table already has pose column(s) {clash[:7]}; drop them first "
            "(df.drop(columns=[...])) or choose other frames"
        )
    args = (robot, fr, spec, bool(check_limits), kernel_threads)
    if not hasattr(df, "map_partitions"):  # pandas
        return _poses_partition(df, *args)
    meta = df._meta.copy()
    for c in new:
        meta[c] = np.empty(0, np.float64)
    return df.map_partitions(_poses_partition, *args, meta=meta)


# ---------------------------------------------------------------- resolution
def _per_row_round_trip(
    Ms: np.ndarray, index: np.ndarray, p_m: np.ndarray, out: np.ndarray
) -> np.ndarray:
    """``||T^-1 (T p) - p||_2`` per row [m], applying the inverse ``(R^T, -R^T t)``."""
    R = Ms[:, :3, :3]
    t = Ms[:, :3, 3]
    Rinv = np.ascontiguousarray(np.swapaxes(R, 1, 2))
    tinv = -np.matmul(Rinv, t[:, :, None])[:, :, 0]
    back = np.matmul(np.take(Rinv, index, axis=0), out[:, :, None])[:, :, 0]
    back += np.take(tinv, index, axis=0)
    back -= p_m
    return np.sqrt(np.einsum("ni,ni->n", back, back))


def _outside_message(buffer: StateBuffer, stamp: float) -> tuple[str, float]:
    """Kinechain's own refusal for a stamp the buffer cannot answer, and its gap [s]."""
    try:
        buffer.configuration_at(stamp)
    except (ExtrapolationError, TimestampError) as exc:
        gap = abs(float(getattr(exc, "offset_ms", math.nan))) * 1e-3
        return str(exc), gap
    return "", math.nan  # pragma: no cover - only called for stamps outside


def resolve_rows(
    robot: Robot,
    buffer: StateBuffer,
    points: Any,
    stamps: Any,
    *,
    sensor: str,
    target: str | None = None,
    unit: str = "m",
) -> dict[str, Any]:
    """Resolve each detection at its own stamp; rows the buffer cannot answer are reported.

    Args:
        robot: the robot ``buffer`` holds states of.
        buffer: a :class:`~kinechain.sensing.timebuffer.StateBuffer`.
        points: detections in the sensor frame, (N, 3), in ``unit``.
        stamps: one stamp per detection, (N,) [s].
        sensor, target, unit: as :func:`kinechain.sensing.sensors.resolve`.

    Returns:
        Columns as arrays of length N: ``x, y, z`` [m, in ``target``; NaN where not
        resolved], ``round_trip_error`` [m] (per row), ``gap`` [s] (to the nearest
        buffer sample; outside the buffer, how far outside), ``trusted`` (bool) and
        ``error`` (``None``, or kinechain's message for that row: extrapolation, a NaN
        stamp or detection). Points and stamps inside are resolved in one
        :func:`~kinechain.sensing.sensors.resolve` call; its checks (sensor, target, unit)
        raise as usual.
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    s = np.asarray(stamps, dtype=np.float64).reshape(-1)
    if len(s) != len(p):
        raise ShapeError(f"one stamp per detection: {len(p)} points, {len(s)} stamps")
    n = len(p)
    xyz = np.full((n, 3), np.nan)
    eps = np.full(n, np.nan)
    gap = np.full(n, np.nan)
    trusted = np.zeros(n, bool)
    errors: list[str | None] = [None] * n
    ok = np.isfinite(p).all(axis=1) & np.isfinite(s)
    if len(buffer):
        ok &= (s >= buffer.oldest) & (s <= buffer.latest)
    else:
        ok[:] = False
    for i in np.flatnonzero(~ok).tolist():
        if not np.isfinite(p[i]).all():
            errors[i] = f"detection {p[i].tolist()} is not finite"
        else:
            errors[i], gap[i] = _outside_message(buffer, float(s[i]))
    if ok.any():
        res = robot.resolve(
            p[ok], sensor=sensor, stamp=s[ok], buffer=buffer, target=target, unit=unit,
            allow_untrusted=True,
        )  # fmt: skip
        from kinechain.constants import UNIT_SCALE_M

        pts = np.asarray(res.points)
        xyz[ok] = pts
        gap[ok] = np.asarray(res.gap)
        e = _per_row_round_trip(
            res.transforms, res.transform_index, p[ok] * UNIT_SCALE_M[unit], pts
        )
        eps[ok] = e
        trusted[ok] = e <= ROUND_TRIP_TOLERANCE_M
    return {
        "x": xyz[:, 0], "y": xyz[:, 1], "z": xyz[:, 2], "round_trip_error": eps,
        "gap": gap, "trusted": trusted, "error": errors,
    }  # fmt: skip


@dataclass(frozen=True)
class _ResolveSpec:
    sensor: str
    target: str | None
    unit: str
    point_columns: tuple[str, str, str]
    stamp_column: str
    state_stamp_column: str
    episode_column: str | None
    state: StateSpec
    check_limits: bool
    prefix: str


def _episode_buffer(robot: Robot, st: Any, spec: _ResolveSpec) -> StateBuffer:
    """A buffer of one episode's states (sorted by stamp), covering the whole episode."""
    from kinechain.sensing.timebuffer import StateBuffer

    t = np.asarray(st[spec.state_stamp_column].to_numpy(), dtype=np.float64)
    Q = state_matrix(st, spec.state)
    order = np.argsort(t, kind="stable")
    span = float(t.max() - t.min()) if len(t) else 0.0
    buf = StateBuffer(robot, window=span + _WINDOW_MARGIN_S, check_limits=spec.check_limits)
    for i in order.tolist():
        buf.add(float(t[i]), Q[i])
    return buf


def _resolve_partition(det: Any, states: Any, robot: Robot, spec: _ResolveSpec) -> Any:
    """One pandas partition of detections, resolved episode by episode."""
    n = len(det)
    cols: dict[str, Any] = {
        "x": np.full(n, np.nan), "y": np.full(n, np.nan), "z": np.full(n, np.nan),
        "round_trip_error": np.full(n, np.nan), "gap": np.full(n, np.nan),
        "trusted": np.zeros(n, bool), "error": np.full(n, None, dtype=object),
    }  # fmt: skip
    ep = spec.episode_column
    if ep is None:
        groups = [(None, np.arange(n), states)]
    else:
        det_ep = det[ep].to_numpy()
        st_ep = states[ep].to_numpy()
        groups = []
        for e in dict.fromkeys(det_ep.tolist()):
            groups.append((e, np.flatnonzero(det_ep == e), states[st_ep == e]))
    P = np.column_stack([det[c].to_numpy(dtype=np.float64) for c in spec.point_columns])
    S = det[spec.stamp_column].to_numpy(dtype=np.float64)
    for e, rows, st in groups:
        if len(st) == 0:
            cols["error"][rows] = f"episode {e!r} has no joint states in the state table"
            continue
        buf = _episode_buffer(robot, st, spec)
        r = resolve_rows(
            robot, buf, P[rows], S[rows], sensor=spec.sensor, target=spec.target, unit=spec.unit
        )
        for k in RESOLVED_FIELDS:
            cols[k][rows] = r[k]
    out = det.copy(deep=False)
    for k in RESOLVED_FIELDS:
        out[spec.prefix + k if k in ("x", "y", "z") else k] = cols[k]
    return out


def resolve_table(
    robot: Robot,
    df: Any,
    *,
    sensor: str,
    state: Any,
    point_columns: Sequence[str] = ("x", "y", "z"),
    stamp_column: str = "timestamp",
    state_stamp_column: str | None = None,
    state_column: str | None = None,
    joint_columns: Sequence[str] | Mapping[str, str] | None = None,
    state_names: Sequence[str] | None = None,
    degrees: bool = False,
    episode_column: str | None = "episode_index",
    target: str | None = None,
    unit: str = "m",
    check_limits: bool = True,
) -> Any:
    """Detections resolved at their own stamps, with joint states from another table.

    Args:
        robot: the robot the sensor is attached to.
        df: detections, a pandas or dask DataFrame: ``point_columns`` in the sensor
            frame [``unit``], ``stamp_column`` [s] and ``episode_column``.
        sensor: the attached sensor the points are in.
        state: the joint states, a pandas or dask DataFrame with ``state_stamp_column``
            (default: ``stamp_column``) [s], ``episode_column`` and the state
            (``state_column`` or ``joint_columns``, as :func:`add_poses`).
        episode_column: the column naming episodes; each episode gets its own
            :class:`~kinechain.sensing.timebuffer.StateBuffer`, so no detection is interpolated
            across an episode boundary. ``None``: the whole state table is one episode.
        target: the frame to resolve into (default the base frame).

    Returns:
        The detections with columns ``{target}.x/.y/.z`` [m], ``round_trip_error`` [m],
        ``gap`` [s], ``trusted`` and ``error`` (``None``, or why the row was not resolved:
        outside its episode's states, no states for the episode) appended. A pandas
        input keeps its row order; a dask input with a dask ``state`` is hash-shuffled
        by episode (rows grouped by episode; sort by stamp if order matters).

    Raises:
        ConfigurationError: a missing column, an invalid state choice. SensorError,
        FrameNotFoundError, UnitMismatchError: as :func:`~kinechain.sensing.sensors.resolve`.
        TimestampError: two different states at one stamp of one episode.
    """
    if sensor not in robot.sensors:
        robot.resolve(np.zeros(3), sensor=sensor)  # SensorError with suggestions
    pc = tuple(point_columns)
    if len(pc) != 3:
        raise ConfigurationError(f"point_columns names three columns (x, y, z), got {list(pc)}")
    spec = _ResolveSpec(
        sensor=sensor,
        target=target,
        unit=unit,
        point_columns=pc,  # type: ignore[arg-type]
        stamp_column=stamp_column,
        state_stamp_column=state_stamp_column or stamp_column,
        episode_column=episode_column,
        state=StateSpec.build(
            robot,
            state_column=state_column,
            joint_columns=joint_columns,
            state_names=state_names,
            degrees=degrees,
        ),
        check_limits=bool(check_limits),
        prefix=f"{target or robot.base_frame}.",
    )
    ep = [episode_column] if episode_column else []
    _check_columns([str(c) for c in df.columns], [*pc, stamp_column, *ep], "detection column")
    _check_columns(
        [str(c) for c in state.columns],
        [spec.state_stamp_column, *ep, *spec.state.columns],
        "state column",
    )
    det_dask, st_dask = hasattr(df, "map_partitions"), hasattr(state, "map_partitions")
    if not det_dask:
        st = state.compute() if st_dask else state
        return _resolve_partition(df, st, robot, spec)
    meta = df._meta.copy()
    for k in RESOLVED_FIELDS:
        name = spec.prefix + k if k in ("x", "y", "z") else k
        meta[name] = np.empty(0, bool if k == "trusted" else object if k == "error" else float)
    if not st_dask or episode_column is None:
        st = state.compute() if st_dask else state
        return df.map_partitions(_resolve_partition, st, robot, spec, meta=meta)
    dd = _need("dask.dataframe")
    n = max(df.npartitions, state.npartitions)
    a = df.shuffle(on=episode_column, npartitions=n)
    b = state.shuffle(on=episode_column, npartitions=n)
    return dd.map_partitions(
        _resolve_partition, a, b, robot, spec, meta=meta, align_dataframes=False
    )


# -------------------------------------------------------------------- workers
def _first_call(robot: Robot, frames: tuple[str, ...], kernel_threads: int | None) -> float:
    """Seconds of this process's first FK call (kernel compile or cache load) [s]."""
    t0 = time.perf_counter()
    with _kernel_threads(kernel_threads):
        robot.fk_batch(np.asarray(robot.values())[None, :], frames=frames)
    return time.perf_counter() - t0


def warm_workers(
    client: Any, robot: Robot, frames: Sequence[str] | None = None, kernel_threads: int | None = 1
) -> dict[str, float]:
    """Run one FK call on every worker of a ``distributed.Client``; seconds per worker.

    The first call in a process compiles numba's kernels or loads them from numba's
    on-disk cache (``cache=True``: ``kinechain/__pycache__``); later calls in that
    process pay nothing. This is the first-compile cost a caller should report.
    """
    fr = _frames(robot, frames)
    return {str(k): float(v) for k, v in client.run(_first_call, robot, fr, kernel_threads).items()}
