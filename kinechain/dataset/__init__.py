"""Recorded data at scale: forward kinematics and detections over tables, through Dask.

Optional extra ``kinechain[dataset]`` (``dask[distributed]``, ``pyarrow``, pandas through
``dask.dataframe``); every dependency is imported inside the functions, so importing
this package needs none of them.

* :func:`fk_dask` (:mod:`~kinechain.dataset.poses`): a dask array of joint values
  (N, dof) to poses (N, len(frames), 4, 4) [m], one ``fk_batch`` call per chunk.
* :func:`add_poses`: a pandas or dask DataFrame of joint states gets seven float64
  columns per frame, ``{frame}.x/.y/.z`` [m, base frame] and ``{frame}.qx/.qy/.qz/.qw``.
* :func:`resolve_table` (:mod:`~kinechain.dataset.detections`): detections resolved into
  the base frame at their own stamps, one StateBuffer per episode.
* :func:`resolve_rows`: the per-row resolution :mod:`kinechain.logs` uses too.
* :mod:`~kinechain.dataset.states`: where a table keeps its joint states and detections
  (:class:`TableColumns`) and that choice validated for a robot (:class:`StateSpec`);
  :mod:`~kinechain.dataset.files`: the Parquet files of ``kinechain dataset poses``.

The robot travels to Dask workers by pickling. Each worker process compiles (or loads
from numba's on-disk cache) the FK kernels once, on its first chunk;
:func:`warm_workers` measures that first-call cost per worker so a caller can report it.

Threads: Dask already runs one task per worker thread, so every chunk runs the compiled
kernel on ``kernel_threads=1`` thread by default (numba's thread count is per calling
thread); ``kernel_threads=None`` leaves numba's own setting.
"""

from __future__ import annotations

from kinechain.dataset.deps import kernel_threads, need
from kinechain.dataset.detections import RESOLVED_FIELDS, resolve_rows, resolve_table
from kinechain.dataset.files import plan_files, poses_file
from kinechain.dataset.poses import (
    POSE_FIELDS,
    add_poses,
    check_frames,
    fk_dask,
    pose_columns,
    warm_workers,
)
from kinechain.dataset.states import StateSpec, TableColumns, state_matrix

__all__ = [
    "POSE_FIELDS",
    "RESOLVED_FIELDS",
    "StateSpec",
    "TableColumns",
    "add_poses",
    "check_frames",
    "fk_dask",
    "kernel_threads",
    "need",
    "plan_files",
    "pose_columns",
    "poses_file",
    "resolve_rows",
    "resolve_table",
    "state_matrix",
    "warm_workers",
]
