"""Detections in tables resolved at their own stamps.

* :func:`resolve_rows`: the per-row resolution both :func:`resolve_table` and
  :mod:`kinechain.logs` use: rows outside the buffer are reported per row, not fatal.
* :func:`resolve_table`: detections (points in a sensor frame, with stamps) resolved into
  the base frame at their own stamps, the joint states coming from another table; one
  :class:`~kinechain.sensing.timebuffer.StateBuffer` per episode, so no stamp is ever
  interpolated across an episode boundary.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinechain.checks import MAX_STAMP_S, name_list, real_floats
from kinechain.constants import ROUND_TRIP_TOLERANCE_M, UNIT_SCALE_M
from kinechain.dataset.columns import check_table, in_context, real_column, row_name
from kinechain.dataset.deps import need
from kinechain.dataset.states import (
    StateSpec,
    TableColumns,
    check_columns,
    state_matrix,
    table_columns,
)
from kinechain.errors import (
    ConfigurationError,
    ExtrapolationError,
    KinechainError,
    ShapeError,
    TimestampError,
)
from kinechain.sensing.resolve import resolve

__all__ = ["RESOLVED_FIELDS", "per_row_round_trip", "resolve_rows", "resolve_table"]

#: The columns :func:`resolve_rows` returns per detection (besides the stamp).
RESOLVED_FIELDS = ("x", "y", "z", "round_trip_error", "gap", "trusted", "error")

#: Extra state buffered past an episode's span so its last stamp is inside [s].
WINDOW_MARGIN_S = 1.0


def per_row_round_trip(
    Ms: np.ndarray, index: np.ndarray, p_m: np.ndarray, out: np.ndarray
) -> np.ndarray:
    """``||T^-1 (T p) - p||_2`` per row [m], applying the inverse ``(R^T, -R^T t)``.

    ``Ms`` (K, 4, 4) transforms, ``index`` (N,) the transform of each row, ``p_m`` (N, 3)
    the detections [m] and ``out`` (N, 3) their resolved points [m].
    """
    R = Ms[:, :3, :3]
    t = Ms[:, :3, 3]
    Rinv = np.ascontiguousarray(np.swapaxes(R, 1, 2))
    tinv = -np.matmul(Rinv, t[:, :, None])[:, :, 0]
    back = np.matmul(np.take(Rinv, index, axis=0), out[:, :, None])[:, :, 0]
    back += np.take(tinv, index, axis=0)
    back -= p_m
    return np.sqrt(np.einsum("ni,ni->n", back, back))


def _outside_message(buffer: Any, stamp: float) -> tuple[str, float]:
    """Kinechain's own refusal for a stamp the buffer cannot answer, and its gap [s]."""
    try:
        buffer.at(stamp)
    except (ExtrapolationError, TimestampError) as exc:
        gap = abs(float(getattr(exc, "offset_ms", math.nan))) * 1e-3
        return str(exc), gap
    return "", math.nan  # pragma: no cover - only called for stamps outside


def _inside(buffer: Any, p: np.ndarray, s: np.ndarray) -> np.ndarray:
    ok = np.isfinite(p).all(axis=1) & np.isfinite(s)
    if len(buffer):
        return ok & (s >= buffer.oldest) & (s <= buffer.latest)
    return np.zeros_like(ok)


def _detections(points: Any, stamps: Any) -> tuple[np.ndarray, np.ndarray]:
    """Points (N, 3) and stamps (N,) as float64: real numbers only (no str, bool, complex,
    int beyond float64, ragged list); NaN is kept, for a per-row report."""
    if points is None or stamps is None:
        raise ShapeError("points and stamps are required: points (N, 3), one stamp per point")
    p = real_floats(points, "detections (points)")
    if p.shape == (3,):
        p = p[None, :]
    if p.ndim != 2 or p.shape[1] != 3:
        raise ShapeError(f"detections (points) must have shape (3,) or (N, 3), got {p.shape}")
    s = real_floats(stamps, "stamps", TimestampError)
    if s.ndim > 1:
        raise TimestampError(f"stamps must be one per detection, shape (N,), got {s.shape}")
    s = s.reshape(-1)
    if len(s) != len(p):
        raise ShapeError(f"one stamp per detection: {len(p)} points, {len(s)} stamps")
    return p, s


def resolve_rows(
    robot: Any,
    buffer: Any,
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
        sensor, target, unit: as :func:`kinechain.sensing.resolve.resolve`.

    Returns:
        Columns as arrays of length N: ``x, y, z`` [m, in ``target``; NaN where not
        resolved], ``round_trip_error`` [m] (per row), ``gap`` [s] (to the nearest
        buffer sample; outside the buffer, how far outside), ``trusted`` (bool) and
        ``error`` (``None``, or kinechain's message for that row). Rows inside are
        resolved in one ``kinechain.resolve`` call; its checks (sensor, target, unit) raise,
        also when no row is inside.

    Raises:
        ShapeError: points not (3,) or (N, 3) real numbers (a string, boolean, complex
            number or int beyond float64), or not one stamp per point.
        TimestampError: stamps that are not real numbers, or not (N,).
    """
    p, s = _detections(points, stamps)
    n = len(p)
    xyz, eps, gap = np.full((n, 3), np.nan), np.full(n, np.nan), np.full(n, np.nan)
    trusted = np.zeros(n, bool)
    errors: list[str | None] = [None] * n
    ok = _inside(buffer, p, s)
    for i in np.flatnonzero(~ok).tolist():
        if not np.isfinite(p[i]).all():
            errors[i] = f"detection {p[i].tolist()} is not finite"
        else:
            errors[i], gap[i] = _outside_message(buffer, float(s[i]))
    # called with no row inside too: its checks of sensor, target and unit always run
    res = resolve(
        buffer.at(s[ok]), p[ok], sensor=sensor, target=target, unit=unit, allow_untrusted=True
    )
    if ok.any():
        xyz[ok] = np.asarray(res.points)
        gap[ok] = np.asarray(res.gap)
        eps[ok] = per_row_round_trip(
            res.transforms, res.transform_index, p[ok] * UNIT_SCALE_M[unit], xyz[ok]
        )
        trusted[ok] = eps[ok] <= ROUND_TRIP_TOLERANCE_M
    return {
        "x": xyz[:, 0], "y": xyz[:, 1], "z": xyz[:, 2], "round_trip_error": eps,
        "gap": gap, "trusted": trusted, "error": errors,
    }  # fmt: skip


@dataclass(frozen=True)
class ResolveSpec:
    """What :func:`resolve_table` resolves: sensor, target, unit and where columns are."""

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

    def name(self, field: str) -> str:
        """The output column of ``field`` (``x, y, z`` get the target frame's prefix)."""
        return self.prefix + field if field in ("x", "y", "z") else field


def _state_stamps(st: Any, spec: ResolveSpec, where: str) -> np.ndarray:
    """The state table's stamps [s]: real, finite, within ``MAX_STAMP_S``; else a
    TimestampError naming the column and the row."""
    c = spec.state_stamp_column
    t = real_column(st[c], f"state stamp column {c!r}{where}", st.index, TimestampError)
    bad = np.flatnonzero(~(np.abs(t) <= MAX_STAMP_S))
    if len(bad):
        r = int(bad[0])
        raise TimestampError(
            f"state stamp column {c!r}{where}: {row_name(st.index, r)} is {t[r]}; every joint "
            f"state needs a finite stamp [s] within MAX_STAMP_S = {MAX_STAMP_S:g} s"
        )
    return t


def _episode_buffer(robot: Any, st: Any, spec: ResolveSpec, episode: Any) -> Any:
    """A buffer of one episode's states (sorted by stamp), covering the whole episode."""
    from kinechain.sensing.timebuffer import StateBuffer

    where = "" if spec.episode_column is None else f" (episode {episode!r})"
    t = _state_stamps(st, spec, where)
    Q = state_matrix(st, spec.state)
    span = float(t.max() - t.min()) if len(t) else 0.0
    buf = StateBuffer(robot, window=span + WINDOW_MARGIN_S, check_limits=spec.check_limits)
    for i in np.argsort(t, kind="stable").tolist():
        try:
            buf.add(float(t[i]), Q[i])
        except KinechainError as exc:
            raise in_context(exc, f"state table{where}, {row_name(st.index, i)}") from None
    return buf


def _groups(det: Any, states: Any, spec: ResolveSpec) -> list[tuple[Any, np.ndarray, Any]]:
    """``(episode, detection rows, its states)`` per episode, in order of first detection;
    detections without an episode (NaN, None) are in no group. A state without an
    episode is refused."""
    c = spec.episode_column
    if c is None:
        return [(None, np.arange(len(det)), states)]
    st_missing = np.asarray(states[c].isna(), bool)
    if st_missing.any():
        r = int(np.flatnonzero(st_missing)[0])
        raise ConfigurationError(
            f"state episode column {c!r}: {row_name(states.index, r)} has no episode (NaN or "
            "None); give every joint state its episode, or pass episode_column=None"
        )
    det_ep = det[c].to_numpy()
    has = ~np.asarray(det[c].isna(), bool)
    if not has.all():  # None never equals an episode (pd.NA would not even compare)
        det_ep = np.where(has, det_ep.astype(object), None)
    st_ep = states[c].to_numpy()
    return [
        (e, np.flatnonzero(det_ep == e), states[st_ep == e])
        for e in dict.fromkeys(det_ep[has].tolist())
    ]


def _partition_columns(det: Any, spec: ResolveSpec) -> tuple[np.ndarray, np.ndarray]:
    """Points (N, 3) and stamps (N,) of a partition: numbers only (a string, boolean,
    complex or huge int is refused naming the column and row); NaN is reported per row."""
    P = np.column_stack(
        [
            real_column(det[c], f"detection column {c!r}", det.index, ShapeError)
            for c in spec.point_columns
        ]
    )
    c = spec.stamp_column
    S = real_column(det[c], f"detection stamp column {c!r}", det.index, TimestampError)
    return P.reshape(len(det), 3), S


def _resolve_partition(det: Any, states: Any, robot: Any, spec: ResolveSpec) -> Any:
    """One pandas partition of detections, resolved episode by episode."""
    n = len(det)
    cols: dict[str, Any] = {
        "x": np.full(n, np.nan), "y": np.full(n, np.nan), "z": np.full(n, np.nan),
        "round_trip_error": np.full(n, np.nan), "gap": np.full(n, np.nan),
        "trusted": np.zeros(n, bool), "error": np.full(n, None, dtype=object),
    }  # fmt: skip
    P, S = _partition_columns(det, spec)
    if spec.episode_column is not None:
        cols["error"][np.asarray(det[spec.episode_column].isna(), bool)] = (
            f"{spec.episode_column} is missing (NaN or None): the detection belongs to no "
            "episode, so no joint state can be chosen"
        )
    for e, rows, st in _groups(det, states, spec):
        if len(st) == 0:
            cols["error"][rows] = f"episode {e!r} has no joint states in the state table"
            continue
        buf = _episode_buffer(robot, st, spec, e)
        r = resolve_rows(
            robot, buf, P[rows], S[rows], sensor=spec.sensor, target=spec.target, unit=spec.unit
        )
        for k in RESOLVED_FIELDS:
            cols[k][rows] = r[k]
    out = det.copy(deep=False)
    for k in RESOLVED_FIELDS:
        out[spec.name(k)] = cols[k]
    return out


def _resolve_dask(df: Any, state: Any, robot: Any, spec: ResolveSpec) -> Any:
    """A dask frame of detections: per partition, states shuffled by episode when dask too."""
    meta = df._meta.copy()
    for k in RESOLVED_FIELDS:
        kind = bool if k == "trusted" else object if k == "error" else float
        meta[spec.name(k)] = np.empty(0, kind)
    st_dask = hasattr(state, "map_partitions")
    if not st_dask or spec.episode_column is None:
        st = state.compute() if st_dask else state
        return df.map_partitions(_resolve_partition, st, robot, spec, meta=meta)
    dd = need("dask.dataframe")
    n = max(df.npartitions, state.npartitions)
    a = df.shuffle(on=spec.episode_column, npartitions=n)
    b = state.shuffle(on=spec.episode_column, npartitions=n)
    return dd.map_partitions(
        _resolve_partition, a, b, robot, spec, meta=meta, align_dataframes=False
    )


def _point_columns(point_columns: Any) -> tuple[str, str, str]:
    pc = name_list(point_columns, "point_columns", "['x', 'y', 'z']")
    if len(pc) != 3:
        raise ConfigurationError(f"point_columns names three columns (x, y, z), got {list(pc)}")
    return pc  # type: ignore[return-value]


def _check_tables(df: Any, state: Any, spec: ResolveSpec) -> None:
    check_table(df, "df (the detections)")
    check_table(state, "state (the joint states)")
    ep = [spec.episode_column] if spec.episode_column else []
    check_columns(
        [str(c) for c in df.columns], [*spec.point_columns, spec.stamp_column, *ep],
        "detection column",
    )  # fmt: skip
    check_columns(
        [str(c) for c in state.columns],
        [spec.state_stamp_column, *ep, *spec.state.columns],
        "state column",
    )


def resolve_table(
    robot: Any,
    df: Any,
    *,
    sensor: str,
    state: Any,
    columns: TableColumns,
    target: str | None = None,
    unit: str = "m",
    check_limits: bool = True,
) -> Any:
    """Detections resolved at their own stamps, with joint states from another table.

    ``columns`` (a :class:`~kinechain.dataset.states.TableColumns`) names the columns.
    ``df``: detections, a pandas or dask DataFrame: ``point_columns`` in the sensor frame
    [``unit``], ``stamp_column`` [s] and ``episode_column``. ``state``: the joint states,
    a pandas or dask DataFrame with ``state_stamp_column`` (default: ``stamp_column``)
    [s], ``episode_column`` and the state (``state_column`` or ``joint_columns``, as
    :func:`~kinechain.dataset.poses.add_poses`). Each episode gets its own StateBuffer, so
    no detection is interpolated across an episode boundary (``episode_column=None``: the
    whole state table is one episode). ``target``: default the base frame.

    Returns the detections with ``{target}.x/.y/.z`` [m], ``round_trip_error`` [m],
    ``gap`` [s], ``trusted`` and ``error`` (``None``, or why the row was not resolved)
    appended. A pandas input keeps its row order; a dask input with a dask ``state`` is
    hash-shuffled by episode (sort by stamp if order matters).

    Values are read strictly (no string parsed, no boolean read as 1). Per row (``error``,
    not raised): a NaN point or stamp, a stamp outside its episode's states, no episode.

    Raises ConfigurationError (``columns`` not a TableColumns, a missing column, an invalid
    state choice, a joint value
    that is not a number, a state without an episode), ShapeError (a point column that is
    not numbers), TimestampError (a stamp column that is not numbers, a NaN state stamp,
    two states at one stamp of one episode), SensorError, FrameNotFoundError,
    UnitMismatchError (as ``kinechain.resolve``, checked before any row is read).
    """
    # SensorError, FrameNotFoundError, UnitMismatchError here, not when computed
    resolve(robot.at(), np.zeros(3), sensor=sensor, target=target, unit=unit)
    c = table_columns(columns)
    pc = _point_columns(c.point_columns)
    spec = ResolveSpec(
        sensor=sensor, target=target, unit=unit, point_columns=pc,
        stamp_column=c.stamp_column, state_stamp_column=c.state_stamp_column or c.stamp_column,
        episode_column=c.episode_column, state=StateSpec.build(robot, c),
        check_limits=bool(check_limits), prefix=f"{target or robot.base_frame}.",
    )  # fmt: skip
    _check_tables(df, state, spec)
    if hasattr(df, "map_partitions"):
        return _resolve_dask(df, state, robot, spec)
    st = state.compute() if hasattr(state, "map_partitions") else state
    return _resolve_partition(df, st, robot, spec)
