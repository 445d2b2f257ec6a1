"""The background build: compile every kernel kinechain's calls use into numba's cache.

``python -m kinechain.prebuild --lock PATH [--dof N ...]`` is what
:mod:`kinechain.compiling` starts, detached, when a call finds a kernel missing from the
cache (``KINECHAIN_COMPILE=background``, the default). It compiles, inline, the kernels of
``fk_batch`` (one-call, chunked and parallel, float64 and float32 output), ``jacobian_batch``
(chunked and parallel), the single-query kernels with their dict entry for each ``--dof``,
the pose rows of tables, the camera undistortion and inverse kinematics (``ik``, ``ik_batch``
in parallel), prints each step's seconds, and removes
the lock file ``PATH`` (which holds its pid) when it ends. The kernels take the robot as
arrays, so one robot's calls compile them for every robot. Running it by hand fills the
cache the same way.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time
from collections.abc import Callable, Sequence

import numpy as np

import kinechain.compiling as compiling

__all__ = ["build", "main"]

#: The robot whose calls compile the kernels (kinechain's own: always installed), and its
#: frame at the end of the arm.
ROBOT = "ur5_camera"
FRAME = "tool0"


def _steps(dofs: Sequence[int]) -> list[tuple[str, Callable[[], object]]]:
    from kinechain.batch.compiled_single import compile_dict_entry, compile_kernels
    from kinechain.batch.fk import SMALL_N, fk_batch
    from kinechain.batch.jacobian import jacobian_batch
    from kinechain.batch.kernels import PARALLEL_MIN
    from kinechain.batch.pose_rows import pose_rows
    from kinechain.camera.cameras import CameraIntrinsics
    from kinechain.ik.solver import warm_up_ik
    from kinechain.loading import load

    layout = load(ROBOT).layout
    few = np.repeat(layout.neutral[None, :], SMALL_N + 1, axis=0)
    many = np.repeat(layout.neutral[None, :], PARALLEL_MIN, axis=0)
    frame = FRAME
    camera = CameraIntrinsics(
        500.0, 500.0, 320.0, 240.0, 640, 480, "plumb_bob", (-0.28, 0.07, 0.0, 0.0, 0.0)
    )
    pixels = np.array([[100.0, 80.0], [320.0, 240.0]])
    steps: list[tuple[str, Callable[[], object]]] = [
        ("single-query kernels", lambda: compile_kernels(layout)),
        ("fk_batch parallel", lambda: fk_batch(layout, many, backend="numba")),
        ("fk_batch float32", lambda: fk_batch(layout, few, dtype=np.float32, backend="numba")),
        (
            "fk_batch float32 parallel",
            lambda: fk_batch(layout, many, dtype=np.float32, backend="numba"),
        ),
        ("jacobian_batch", lambda: jacobian_batch(layout, few, frame, backend="numba")),
        ("jacobian_batch parallel", lambda: jacobian_batch(layout, many, frame, backend="numba")),
        ("pose rows", lambda: pose_rows(fk_batch(layout, few, backend="numba"))),
        (
            "pose rows float32",
            lambda: pose_rows(fk_batch(layout, few, dtype=np.float32, backend="numba")),
        ),
        ("camera undistortion", lambda: camera.back_project(pixels, np.ones(2))),
        ("ik and ik_batch", lambda: warm_up_ik(layout)),
    ]
    steps += [(f"dict entry, {d} joints", lambda d=d: compile_dict_entry(d)) for d in dofs]
    return steps


def build(dofs: Sequence[int] = ()) -> float:
    """Compile (or load from the cache) every kernel, printing each step's seconds; the
    total [s]. Runs inline whatever ``KINECHAIN_COMPILE`` says."""
    os.environ[compiling.ENVIRONMENT_VARIABLE] = "inline"
    t0 = time.perf_counter()
    for name, step in _steps(sorted(set(dofs))):
        t = time.perf_counter()
        step()
        print(f"{name}: {time.perf_counter() - t:.1f} s", flush=True)
    total = time.perf_counter() - t0
    print(
        f"kinechain prebuild (pid {os.getpid()}): every kernel cached in {total:.1f} s", flush=True
    )
    return total


def main(argv: Sequence[str] | None = None) -> int:
    """The command: ``--lock PATH`` (removed at the end if it holds this pid), ``--dof N``
    (repeatable)."""
    parser = argparse.ArgumentParser(prog="python -m kinechain.prebuild", description=__doc__)
    parser.add_argument("--lock", help="the lock file holding this process's pid")
    parser.add_argument("--dof", type=int, action="append", default=[], help="joint count")
    args = parser.parse_args(argv)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(1))  # ends through the finally below
    try:
        build(args.dof)
    finally:
        if args.lock:
            compiling.release_lock(args.lock, os.getpid())
    return 0


if __name__ == "__main__":  # pragma: no cover - run as a module
    sys.exit(main())
