"""Parquet files of a dataset: which files, where their outputs go, and one file's poses.

:func:`plan_files` finds the input files (a directory's ``*.parquet``, a glob, or one
file), maps each onto the output directory (refusing to overwrite an input) and checks
that the first file has the state columns; :func:`poses_file` appends pose columns to
one file and writes it atomically (one task of ``kinechain dataset poses``).
"""

from __future__ import annotations

import glob
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from kinechain.dataset.columns import in_context
from kinechain.dataset.deps import kernel_threads, need
from kinechain.dataset.poses import pose_columns
from kinechain.dataset.states import StateSpec, state_matrix
from kinechain.dataset.writing import write_atomically
from kinechain.errors import ConfigurationError, KinechainError, OutputPathError

__all__ = [
    "FilePlan",
    "dictionary_columns",
    "input_files",
    "output_paths",
    "plan_files",
    "poses_file",
]


@dataclass(frozen=True)
class FilePlan:
    """Input files, their output paths (same relative layout), and the state spec."""

    root: Path
    files: tuple[Path, ...]
    outputs: tuple[Path, ...]
    spec: StateSpec


def _path(value: Any, what: str, keyword: str, fix: str) -> str:
    """``value`` as a path string; not a path, or an empty one (which the file system would
    read as the current directory), is a ConfigurationError naming ``keyword``."""
    if not isinstance(value, (str, os.PathLike)):
        raise ConfigurationError(f"{what} must be a path, got {type(value).__name__} {value!r}")
    p = os.fspath(value)
    if not p:
        raise ConfigurationError(
            f"{keyword} is an empty path, which would mean the current directory; {fix}"
        )
    return p


def _parquet(read: Any, path: Any) -> Any:
    """``read(path)`` (a pyarrow.parquet reader); a file it cannot read is a
    ConfigurationError naming it, never pyarrow's own exception."""
    pa = need("pyarrow")

    try:
        return read(path)
    except FileNotFoundError:
        raise ConfigurationError(f'Parquet file "{path}" does not exist') from None
    except (OSError, pa.ArrowException) as exc:  # ArrowInvalid: not Parquet, truncated
        raise ConfigurationError(f'"{path}" is not a readable Parquet file: {exc}') from None


def input_files(spec: str) -> tuple[Path, list[Path]]:
    """``(root, files)``: a directory's ``*.parquet`` (recursively), a glob, or one file."""
    spec = _path(
        spec, "the dataset (a directory, glob or .parquet file)", "data",
        "give the dataset directory, a glob or a .parquet file",
    )  # fmt: skip
    p = Path(spec)
    if p.is_dir():
        files = sorted(f for f in p.rglob("*.parquet") if f.is_file())
        root = p
    elif any(ch in spec for ch in "*?["):
        files = sorted(Path(f) for f in glob.glob(spec, recursive=True) if Path(f).is_file())
        stem = spec.split("*")[0].split("?")[0].split("[")[0]
        root = Path(stem) if stem.endswith(os.sep) else Path(stem).parent
    else:
        files, root = ([p], p.parent) if p.is_file() else ([], p)
    if not files:
        raise ConfigurationError(
            f'no Parquet files in "{spec}"; give a dataset directory, a glob such as '
            '"data/**/*.parquet", or a .parquet file'
        )
    return root, files


def output_paths(root: Path, files: list[Path], out_dir: str) -> list[Path]:
    """Each file's output path under ``out_dir``; an input is never overwritten."""
    out = Path(
        _path(out_dir, "the output directory", "out_dir", 'give an output directory such as "out"')
    )
    if out.exists() and not out.is_dir():
        raise OutputPathError(f'output "{out}" exists and is not a directory; give -o a directory')
    dsts = [out / f.relative_to(root) for f in files]
    srcs = {f.resolve() for f in files}
    for d in dsts:
        if d.resolve() in srcs:
            raise OutputPathError(
                f'output "{d}" would overwrite its input; choose another -o directory'
            )
    return dsts


def plan_files(data: str, out_dir: str, spec: StateSpec) -> FilePlan:
    """The files of ``data``, their outputs under ``out_dir``, and a column check."""
    pq = need("pyarrow.parquet")

    root, files = input_files(data)
    dsts = output_paths(root, files, out_dir)
    names = _parquet(pq.read_schema, files[0]).names
    missing = [c for c in spec.columns if c not in names]
    if missing:
        raise ConfigurationError(
            f"{files[0]} has no column {missing[0]!r}; columns: {names[:30]} "
            "(pass --state-column or --joint-columns)"
        )
    return FilePlan(root, tuple(files), tuple(dsts), spec)


def _with_poses(table: Any, robot: Any, frames: tuple[str, ...], spec: StateSpec,
                check_limits: bool) -> tuple[Any, dict[str, Any]]:  # fmt: skip
    pa = need("pyarrow")

    Q = state_matrix(table, spec)
    with kernel_threads(1):
        M = robot.fk_batch(Q, frames=frames, check_limits=check_limits)
    new = pose_columns(M, frames)
    for name, values in new.items():
        if name in table.column_names:
            raise ConfigurationError(f"column {name!r} already exists")
        table = table.append_column(name, pa.array(values))
    return table, new


def dictionary_columns(table: Any) -> list[str]:
    """Columns worth dictionary encoding: integers, strings, booleans (episode and frame
    indices, task names). Float columns, and lists of floats such as a joint state, are
    left plain: their values rarely repeat, and trying cost about 10% of the write time
    of a 50k-row so100 file."""
    pa = need("pyarrow")

    t = pa.types
    return [
        f.name for f in table.schema
        if t.is_integer(f.type) or t.is_string(f.type) or t.is_large_string(f.type)
        or t.is_boolean(f.type) or t.is_dictionary(f.type)
    ]  # fmt: skip


def poses_file(src: str, dst: str, robot: Any, frames: tuple[str, ...], spec: StateSpec,
               check_limits: bool) -> int:  # fmt: skip
    """Read one Parquet file, append pose columns, write it (atomically: a temporary beside
    ``dst``, removed on any error, renamed into place); its row count.

    A :class:`KinechainError` is raised again with the file's name in front.
    """
    pq = need("pyarrow.parquet")

    table = _parquet(pq.read_table, src)  # its message names the file
    try:
        table, new = _with_poses(table, robot, frames, spec, check_limits)
    except KinechainError as exc:
        raise in_context(exc, str(src)) from None
    Path(dst).parent.mkdir(parents=True, exist_ok=True)
    columns = dictionary_columns(table)
    write_atomically(dst, lambda tmp: pq.write_table(table, tmp, use_dictionary=columns))
    return table.num_rows
