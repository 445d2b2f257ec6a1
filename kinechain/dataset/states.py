"""Joint states in tables: where a row keeps its joint values, and reading them as (N, dof).

A row holds its joint state either in one list column (LeRobot's ``observation.state``)
or in one column per joint. :class:`TableColumns` names the columns a table keeps things in
(the joint state, and for detections their points, stamps and episodes);
:class:`StateSpec` is its joint-state choice validated against a robot; :func:`state_matrix`
reads a pandas or Arrow table into joint values [rad or m] in ``robot.joint_names`` order.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinechain.checks import name_list
from kinechain.dataset.columns import (
    TO_NUMERIC,
    check_table,
    describe_item,
    is_missing,
    real_column,
    real_rows,
    row_name,
)
from kinechain.dataset.deps import need
from kinechain.errors import ConfigurationError

__all__ = ["StateSpec", "TableColumns", "check_columns", "column_names", "state_matrix"]


def check_columns(columns: Sequence[str], wanted: Sequence[str], what: str) -> None:
    """Raise a :class:`ConfigurationError` (with "did you mean") for a missing column."""
    have = list(columns)
    for c in wanted:
        if c not in have:
            from kinechain.errors import suggest

            close = suggest(str(c), [str(h) for h in have])
            hint = ("; did you mean " + " or ".join(repr(x) for x in close) + "?") if close else ""
            raise ConfigurationError(
                f"{what} {c!r} is not a column of the table{hint}; columns: {have[:30]}"
            )


def column_names(table: Any) -> list[str]:
    """The column names of a pandas/dask frame or an Arrow table."""
    if hasattr(table, "column_names"):
        return list(table.column_names)
    return [str(c) for c in table.columns]


@dataclass(frozen=True)
class TableColumns:
    """Where a table keeps its joint states (and, for detections, points, stamps, episodes).

    Checked where it is used (``add_poses``, ``resolve_table``), against the robot and the
    table; ``add_poses`` reads the joint-state fields only.

    Attributes:
        state_column: the list column holding each row's joint state (LeRobot's
            ``"observation.state"``), or ``None``; exactly one of it and ``joint_columns``.
        joint_columns: or one column per joint: names in ``robot.joint_names`` order, or a
            mapping ``joint -> column``.
        state_names: the names of the list column's entries (default
            ``robot.joint_names``, in order); every joint must be among them, extra entries
            are ignored.
        degrees: revolute and continuous joint values are in degrees (prismatic stay in m).
        point_columns: the detection table's point columns (x, y, z) in the sensor frame.
        stamp_column: the detection table's stamp column [s].
        state_stamp_column: the state table's stamp column [s] (default ``stamp_column``).
        episode_column: the column naming each row's episode in both tables, or ``None``
            (the whole state table is one episode).
    """

    state_column: str | None = None
    joint_columns: Sequence[str] | Mapping[str, str] | None = None
    state_names: Sequence[str] | None = None
    degrees: bool = False
    point_columns: Sequence[str] = ("x", "y", "z")
    stamp_column: str = "timestamp"
    state_stamp_column: str | None = None
    episode_column: str | None = "episode_index"


def table_columns(columns: Any) -> TableColumns:
    """``columns`` if it is a :class:`TableColumns`, else a ConfigurationError naming it."""
    if not isinstance(columns, TableColumns):
        raise ConfigurationError(
            "columns must be a TableColumns, e.g. columns=TableColumns(state_column="
            f"'observation.state'), got {type(columns).__name__}"
        )
    return columns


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
    def build(cls, robot: Any, columns: TableColumns) -> StateSpec:
        """Validate the joint-state choice of ``columns`` (a :class:`TableColumns`) for
        ``robot``: exactly one of ``state_column`` and ``joint_columns``, every joint named.
        """
        columns = table_columns(columns)
        state_column, joint_columns = columns.state_column, columns.joint_columns
        state_names, degrees = columns.state_names, columns.degrees
        if (state_column is None) == (joint_columns is None):
            raise ConfigurationError(
                "give the joint state as state_column='observation.state' (one list column) "
                "or as joint_columns=[...] (one column per joint), not both and not neither"
            )
        if not (
            isinstance(degrees, (bool, np.bool_)) or (type(degrees) is int and degrees in (0, 1))
        ):
            raise ConfigurationError(f"degrees must be True or False, got {degrees!r}")
        scale = tuple(
            math.pi / 180.0 if degrees and robot.joints[n].type != "prismatic" else 1.0
            for n in robot.joint_names
        )
        if state_column is not None:
            pos, width = _list_positions(robot, state_names)
            return cls(str(state_column), (), pos, width, scale)
        cols = _joint_columns(robot, joint_columns)
        return cls(None, cols, tuple(range(robot.dof)), robot.dof, scale)


def _list_positions(robot: Any, state_names: Sequence[str] | None) -> tuple[tuple[int, ...], int]:
    names = (
        tuple(robot.joint_names) if state_names is None else name_list(state_names, "state_names")
    )
    twice = [n for k, n in enumerate(names) if n in names[:k]]
    if twice:
        raise ConfigurationError(
            f"state_names names {twice[0]!r} twice; name each entry of the list column once"
        )
    missing = [n for n in robot.joint_names if n not in names]
    if missing:
        raise ConfigurationError(
            f"state_names {list(names)} lack joint(s) {missing} of {robot.name}; "
            f"name every joint of {list(robot.joint_names)}"
        )
    return tuple(names.index(n) for n in robot.joint_names), len(names)


def _joint_columns(robot: Any, joint_columns: Any) -> tuple[str, ...]:
    if isinstance(joint_columns, Mapping):
        unknown = [j for j in joint_columns if j not in robot.joint_names]
        if unknown:
            robot.values({unknown[0]: 0.0})  # JointNotFoundError with suggestions
        missing = [n for n in robot.joint_names if n not in joint_columns]
        if missing:
            raise ConfigurationError(
                f"joint_columns names no column for joint(s) {missing} of {robot.name}"
            )
        return tuple(str(joint_columns[n]) for n in robot.joint_names)
    if isinstance(joint_columns, str):
        raise ConfigurationError(
            f"joint_columns must be a sequence of column names, got the string "
            f"{joint_columns!r}; for one list column pass state_column={joint_columns!r}"
        )
    cols = tuple(str(c) for c in name_list(joint_columns, "joint_columns"))
    if len(cols) != robot.dof:
        raise ConfigurationError(
            f"joint_columns needs one column per joint of {robot.name} "
            f"{list(robot.joint_names)}, got {len(cols)}: {list(cols)}"
        )
    return cols


def _is_arrow_series(values: Any) -> bool:
    dtype = getattr(values, "dtype", None)
    return type(dtype).__name__ == "ArrowDtype"


def _length(v: Any) -> int:
    if isinstance(v, (list, tuple)):
        return len(v)
    try:
        return int(np.size(v))
    except ValueError:  # pragma: no cover - an object numpy cannot size
        return -1


def _check_lengths(lengths: np.ndarray, spec: StateSpec, index: Any = None) -> None:
    bad = np.flatnonzero(lengths != spec.width)
    if len(bad):
        r = int(bad[0])
        raise ConfigurationError(
            f"state column {spec.column!r}: {row_name(index, r)} holds {int(lengths[r])} values, "
            f"expected {spec.width} (one per name of state_names, or joint_names by default)"
        )


def _arrow_values(values: Any, spec: StateSpec, n: int, index: Any) -> np.ndarray:
    """An Arrow list column (or a pandas Series backed by Arrow) as float64 (n, width)."""
    pa = need("pyarrow")
    pc = need("pyarrow.compute")
    col = spec.column
    arr = values if isinstance(values, (pa.Array, pa.ChunkedArray)) else pa.array(values)
    if isinstance(arr, pa.ChunkedArray):
        arr = arr.combine_chunks()
    t = arr.type
    if not (pa.types.is_list(t) or pa.types.is_large_list(t) or pa.types.is_fixed_size_list(t)):
        raise ConfigurationError(
            f"state column {col!r} must hold one list of joint values per row, "
            f"got Arrow type {arr.type}"
        )
    if arr.null_count:
        row = int(np.flatnonzero(np.asarray(arr.is_null()))[0])
        raise ConfigurationError(f"state column {col!r}: {row_name(index, row)} is null")
    if not (pa.types.is_fixed_size_list(t) and t.list_size == spec.width):
        _check_lengths(np.asarray(pc.list_value_length(arr), dtype=np.int64), spec, index)
    flat = arr.flatten()
    if not (pa.types.is_integer(flat.type) or pa.types.is_floating(flat.type)):
        raise ConfigurationError(
            f"state column {col!r} must hold lists of numbers (int or float), got Arrow type "
            f"{arr.type}" + (f"; {TO_NUMERIC}" if pa.types.is_string(flat.type) else "")
        )
    V = np.asarray(flat.to_numpy(zero_copy_only=False), dtype=np.float64)
    return V.reshape(n, spec.width)


def _list_values(values: Any, spec: StateSpec, n: int, index: Any) -> np.ndarray:
    """A list column (pandas Series of arrays/lists, or Arrow) as float64 (n, width)."""
    pa = need("pyarrow")
    if isinstance(values, (pa.Array, pa.ChunkedArray)) or _is_arrow_series(values):
        return _arrow_values(values, spec, n, index)
    col = spec.column
    seq = list(values)
    if (seq and isinstance(seq[0], str)) or "str" in str(getattr(values, "dtype", "")):
        first = repr(str(seq[0])[:40]) if seq else "''"
        raise ConfigurationError(
            f"state column {col!r} holds strings such as {first}, not lists of "
            "numbers: dask.dataframe.from_pandas converts object columns to strings; build the "
            "frame under dask.config.set({'dataframe.convert-string': False}), or read the "
            "Parquet files with dask.dataframe.read_parquet"
        )
    for r, v in enumerate(seq):
        if not isinstance(v, (list, tuple, np.ndarray)):
            if is_missing(v):
                what = "is null (no joint state)"
            elif isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool):
                what = f"holds the single number {v!r}"
            else:
                what = f"holds {describe_item(v)}"
            raise ConfigurationError(
                f"state column {col!r}: {row_name(index, r)} {what}; every row needs a list "
                "of joint values"
            )
    _check_lengths(np.fromiter((_length(v) for v in seq), np.int64, len(seq)), spec, index)
    return real_rows(seq, f"state column {col!r}", spec.width, index)


def state_matrix(table: Any, spec: StateSpec) -> np.ndarray:
    """Joint values (N, dof) [rad or m], ``joint_names`` order, from a pandas or Arrow table."""
    check_table(table, "the state table", arrow=True)
    n = table.num_rows if hasattr(table, "num_rows") else len(table)
    check_columns(column_names(table), spec.columns, "state column")
    index = getattr(table, "index", None)
    if spec.column is not None:
        Q = _list_values(table[spec.column], spec, n, index)
        if spec.positions != tuple(range(spec.width)):
            Q = Q[:, list(spec.positions)]
    else:
        Q = np.empty((n, len(spec.joint_columns)))
        for k, c in enumerate(spec.joint_columns):
            Q[:, k] = real_column(table[c], f"joint column {c!r}", index)
    scale = np.asarray(spec.scale)
    if (scale != 1.0).any():
        Q = Q * scale
    return np.ascontiguousarray(Q)
