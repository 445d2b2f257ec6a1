"""Forward kinematics over tables: a dask array of configurations to poses, and pose
columns appended to a pandas or dask DataFrame of joint states.

* :func:`fk_dask`: a dask array ``Q`` (N, dof), chunked along N, to a dask array
  (N, len(frames), 4, 4) of poses ``T_base_frame`` [m], one
  :func:`~kinechain.batch.fk.fk_batch` call per chunk (``map_blocks`` with an explicit
  ``meta``: nothing is ever called on dummy inputs).
* :func:`add_poses`: seven float64 columns per frame, ``{frame}.x/.y/.z`` [m, base frame]
  and ``{frame}.qx/.qy/.qz/.qw`` (unit quaternion, ``qw >= 0``), computed per partition.
* :func:`warm_workers`: the first-call (numba compile or cache load) cost per worker.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from kinechain.checks import name_list, real_floats
from kinechain.dataset.columns import check_table
from kinechain.dataset.deps import check_threads, kernel_threads, need
from kinechain.dataset.states import StateSpec, TableColumns, check_columns, state_matrix
from kinechain.errors import ConfigurationError, ShapeError

__all__ = [
    "POSE_FIELDS",
    "add_poses",
    "check_frames",
    "fk_dask",
    "pose_columns",
    "pose_names",
    "warm_workers",
]

#: The output dtypes :func:`fk_dask` computes.
FLOAT_DTYPES = (np.float64, np.float32, "float64", "float32")

#: The seven columns :func:`add_poses` writes per frame: position [m] and unit quaternion.
POSE_FIELDS = ("x", "y", "z", "qx", "qy", "qz", "qw")


def check_frames(robot: Any, frames: Any) -> tuple[str, ...]:
    """``frames`` as a validated tuple of frame names (``None``: every link)."""
    if frames is None:
        return tuple(robot.link_names)
    if isinstance(frames, str):
        raise ConfigurationError(
            f"frames must be a sequence of frame names, got the string {frames!r}; "
            f"pass [{frames!r}]"
        )
    out = name_list(frames, "frames")
    for f in out:
        robot.layout.index(f)  # FrameNotFoundError with suggestions
    if not out:
        raise ConfigurationError("frames is empty; name at least one frame, e.g. frames=['tool']")
    return out


def _robot_token(robot: Any) -> str:
    """A deterministic token of what the robot computes (URDF, base, sensors)."""
    tokenize = need("dask.base").tokenize

    sensors = [
        (s.name, s.parent, np.asarray(s.T_parent_sensor.matrix).tobytes())
        for s in robot.sensors.values()
    ]
    return tokenize(
        robot.name, robot.source.urdf.text, robot.layout.floating_base, robot.frame_names, sensors
    )


def _fk_block(
    q: np.ndarray, robot: Any, frames: tuple[str, ...], dtype: np.dtype, check_limits: bool,
    threads: int | None,
) -> np.ndarray:  # fmt: skip
    with kernel_threads(threads):
        return robot.fk_batch(
            np.ascontiguousarray(q), frames=frames, dtype=dtype, check_limits=check_limits
        )


def _dask_configurations(da: Any, robot: Any, Q: Any) -> Any:
    if Q is None:
        raise ConfigurationError(
            f"Q is None; pass joint values of shape (N, {robot.dof}) in joint_names order"
        )
    if not isinstance(Q, da.Array):
        Q = real_floats(Q, "Q", ConfigurationError)  # no bool, str, complex, ragged list
    if Q.ndim != 2 or Q.shape[1] != robot.dof:
        hint = "; for one configuration pass Q[None, :]" if Q.shape == (robot.dof,) else ""
        raise ConfigurationError(
            f"{robot.name} takes Q of shape (N, {robot.dof}) in joint_names order "
            f"{list(robot.joint_names)}, got {Q.shape}{hint}"
        )
    if not np.issubdtype(Q.dtype, np.number) or np.issubdtype(Q.dtype, np.complexfloating):
        raise ConfigurationError(f"Q must hold real numbers, got dtype {Q.dtype}")
    if not isinstance(Q, da.Array):
        Q = da.from_array(Q, chunks=(max(1, min(len(Q), 1 << 17)), -1))
    return Q.astype(np.float64).rechunk({1: -1})


def fk_dask(
    robot: Any,
    Q: Any,
    frames: Sequence[str] | None = None,
    *,
    dtype: Any = np.float64,
    check_limits: bool = True,
    kernel_threads: int | None = 1,
) -> Any:
    """Poses ``T_base_frame`` of ``frames`` for a dask array of configurations.

    Args:
        robot: a loaded Robot (pickled to the workers).
        Q: joint values, a dask (or numpy) array of shape (N, dof) in ``robot.joint_names``
            order [rad or m], chunked along N; the dof axis is rechunked to one chunk.
        frames: frame names; ``None`` means ``robot.link_names``.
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
    da = need("dask.array")
    fr = check_frames(robot, frames)
    check_threads(kernel_threads)
    dt = None
    if isinstance(dtype, (type, str, np.dtype)) and dtype in FLOAT_DTYPES:
        dt = np.dtype(dtype)
    if dt is None:
        raise ShapeError(f"dtype must be float64 or float32, got {dtype!r}")
    Q = _dask_configurations(da, robot, Q)
    tokenize = need("dask.base").tokenize
    name = "kinechain-fk-" + tokenize(
        Q.name, fr, dt.str, check_limits, kernel_threads, _robot_token(robot)
    )
    return Q.map_blocks(
        _fk_block, robot, fr, dt, bool(check_limits), kernel_threads, dtype=dt,
        chunks=(Q.chunks[0], (len(fr),), (4,), (4,)), new_axis=[2, 3],
        meta=np.empty((0, 0, 0, 0), dt), name=name,
    )  # fmt: skip


def pose_columns(M: np.ndarray, frames: Sequence[str]) -> dict[str, np.ndarray]:
    """``{frame}.x/.y/.z`` [m] and ``{frame}.qx/.qy/.qz/.qw`` (``qw >= 0``) from (N, F, 4, 4).

    The quaternion is :meth:`Transform.quaternion_xyzw`'s, bit for bit, compiled
    (:func:`kinechain.batch.pose_rows.pose_rows`); each column is a contiguous float64 view.
    """
    from kinechain.batch.pose_rows import pose_rows

    names = name_list(frames, "frames")
    rows = pose_rows(M)
    if len(names) != len(rows):
        raise ShapeError(f"{len(names)} frame names for poses of {len(rows)} frames (M.shape[1])")
    frames = names
    return {f"{f}.{c}": rows[k, i] for k, f in enumerate(frames) for i, c in enumerate(POSE_FIELDS)}


def pose_names(frames: Sequence[str]) -> list[str]:
    """The column names :func:`add_poses` appends for ``frames``, in order."""
    frames = name_list(frames, "frames")
    return [f"{f}.{c}" for f in frames for c in POSE_FIELDS]


def _poses_partition(
    pdf: Any, robot: Any, frames: tuple[str, ...], spec: StateSpec, check_limits: bool,
    threads: int | None,
) -> Any:  # fmt: skip
    """One pandas partition with its pose columns appended."""
    Q = state_matrix(pdf, spec)
    with kernel_threads(threads):
        M = robot.fk_batch(Q, frames=frames, check_limits=check_limits)
    out = pdf.copy(deep=False)
    for name, values in pose_columns(M, frames).items():
        out[name] = values
    return out


def add_poses(
    robot: Any,
    df: Any,
    *,
    frames: Sequence[str],
    columns: TableColumns,
    check_limits: bool = True,
    kernel_threads: int | None = 1,
) -> Any:
    """Append, per frame, seven float64 pose columns to a table of joint states.

    Args:
        robot: the robot whose joint states the rows hold.
        df: a pandas or dask DataFrame (the caller's frame is not modified).
        frames: frames to add, e.g. ``["gripper"]``.
        columns: where each row keeps its joint state, a
            :class:`~kinechain.dataset.states.TableColumns`: one list column
            (``TableColumns(state_column="observation.state")``, its entries named by
            ``state_names``) or one column per joint (``joint_columns``); ``degrees``:
            angles in the table are degrees (converted to rad).
        check_limits: reject states outside the URDF limits (``JointLimitError``).
        kernel_threads: as :func:`fk_dask`.

    Returns:
        The same kind of frame with columns ``{frame}.x/.y/.z`` [m, base frame] and
        ``{frame}.qx/.qy/.qz/.qw`` appended (same partitions for a dask frame).

    Raises:
        ConfigurationError: ``columns`` not a TableColumns, both or neither state choice,
        a missing column, a row of the wrong length, a pose column that already exists. FrameNotFoundError: unknown frame.
        JointLimitError: a state outside the limits (raised when computed).
    """
    check_table(df, "df (the table of joint states)")
    fr = check_frames(robot, frames)
    check_threads(kernel_threads)
    spec = StateSpec.build(robot, columns)
    have = [str(c) for c in df.columns]
    check_columns(have, spec.columns, "state column")
    new = pose_names(fr)
    clash = [c for c in new if c in have]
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


#: Rows of the warm-up call: enough for the chunked kernels a file's call runs (their
#: parallel variant is loaded from ``PARALLEL_MIN`` = 2048 rows on), not only the
#: few-row kernel.
WARM_ROWS = 4096


def _first_call(robot: Any, frames: tuple[str, ...], threads: int | None) -> float:
    """Seconds of this process's first FK call (kernel compile or cache load) [s]: the
    kernels a task's call of many rows runs, and the pose-columns kernel."""
    t0 = time.perf_counter()
    Q = np.repeat(np.asarray(robot.values())[None, :], WARM_ROWS, axis=0)
    with kernel_threads(threads):
        robot.fk_batch(Q[:1], frames=frames)
        pose_columns(robot.fk_batch(Q, frames=frames), frames)
    return time.perf_counter() - t0


def warm_workers(
    client: Any,
    robot: Any,
    frames: Sequence[str] | None = None,
    kernel_threads: int | None = 1,
    *,
    scattered: Any = None,
) -> dict[str, float]:
    """Run one FK call on every worker of a ``distributed.Client``; seconds per worker.

    The first call in a process compiles numba's kernels or loads them from numba's
    on-disk cache (``cache=True``); later calls in that process pay nothing. The call is
    one of :data:`WARM_ROWS` rows with its pose columns, so every kernel a file's task
    runs is loaded here, none in the first task. This is the first-compile cost a caller
    should report.

    ``scattered``: the robot already on every worker (``client.scatter(robot,
    broadcast=True)``), which the tasks will use: the call runs on that object on each
    worker (its plans are built here too, not in the first task); ``robot`` still names
    the frames. Without it ``robot`` is sent to each worker for the call.
    """
    if not callable(getattr(client, "run", None)):
        raise ConfigurationError(
            f"client must be a distributed.Client, got {type(client).__name__}"
        )
    fr = check_frames(robot, frames)
    check_threads(kernel_threads)
    if scattered is None:
        ran = client.run(_first_call, robot, fr, kernel_threads)
        return {str(k): float(v) for k, v in ran.items()}
    futures = {
        str(w): client.submit(_first_call, scattered, fr, kernel_threads, workers=[w],
                              allow_other_workers=False, pure=False)
        for w in client.scheduler_info()["workers"]
    }  # fmt: skip
    return {w: float(f.result()) for w, f in futures.items()}
