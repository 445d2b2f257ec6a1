"""Rows/s of end-effector poses for a 1M-row Parquet dataset: plain fk_batch vs Dask workers.

Run: ``.venv/bin/python benchmarks/bench_dataset.py [--rows 1000000] [--files 20]``.

In one run, on the same data (so100, frame ``gripper``, LeRobot-style Parquet files with
an ``observation.state`` list column, float32):

* ``fk_batch``: one process, joint values already in memory, no I/O; with the compiled
  kernel on 1 thread (what each Dask task uses) and on all threads;
* ``parquet, 1 process``: the same per-file pipeline as the Dask tasks (read, FK,
  seven pose columns, write), in a plain loop, no Dask;
* ``parquet read + write alone``: that loop without FK (seven zero columns per frame),
  the floor any pipeline that reads and rewrites the files pays;
* ``dask 1 worker`` / ``dask 2 workers``: ``distributed.LocalCluster`` of worker
  processes (1 thread each) running that pipeline over the files (what
  ``kinechain dataset poses --workers N`` does), the robot pickled to the workers.

Targets (issue 18): 2 workers >= 1.6x 1 worker; 1 worker within 1.5x of plain fk_batch
(its 1-thread figure: the same compute per core). Each worker's first FK call (numba
compile or on-disk cache load) is measured and printed, and excluded from rows/s.
"""

from __future__ import annotations

import argparse
import logging
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

import kinechain as kc
from kinechain.dataset import (
    StateSpec,
    TableColumns,
    kernel_threads,
    pose_columns,
    poses_file,
    state_matrix,
    warm_workers,
)

FRAMES = ("gripper",)


def write_dataset(root: Path, robot: kc.Robot, rows: int, files: int) -> list[Path]:
    import pyarrow as pa
    import pyarrow.parquet as pq

    rng = np.random.default_rng(0)
    per = rows // files
    paths = []
    for e in range(files):
        Q = robot.random_configuration(per, seed=rng).astype(np.float32)
        table = pa.table(
            {
                "episode_index": np.full(per, e, np.int64),
                "frame_index": np.arange(per, dtype=np.int64),
                "timestamp": np.arange(per, dtype=np.float32) / 30.0,
                "observation.state": pa.FixedSizeListArray.from_arrays(Q.reshape(-1), 6),
            }
        )
        path = root / "data" / "chunk-000" / f"episode_{e:06d}.parquet"
        path.parent.mkdir(parents=True, exist_ok=True)
        pq.write_table(table, path)
        paths.append(path)
    return paths


def best_of(fn, reps: int = 3) -> float:
    best = float("inf")
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def io_only(files: list[Path], out: Path, frames: tuple[str, ...]) -> None:
    """The pipeline's Parquet I/O alone: read each file, append seven float64 columns per
    frame (zeros, no FK), write it with the same options as ``poses_file``."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from kinechain.dataset.files import dictionary_columns
    from kinechain.dataset.poses import pose_names

    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    for k, f in enumerate(files):
        table = pq.read_table(f)
        for name in pose_names(frames):
            table = table.append_column(name, pa.array(np.zeros(table.num_rows)))
        pq.write_table(table, out / f"{k}.parquet", use_dictionary=dictionary_columns(table))


def run_cluster(n: int, robot, files, out: Path, spec) -> tuple[float, dict[str, float], float]:
    from distributed import Client, wait

    try:
        from kinechain.dataset.deps import local_cluster
    except ImportError:  # an older checkout timed against this one: its plain cluster
        from distributed import LocalCluster

        def local_cluster(n, processes, silence_logs):  # noqa: ANN001, ANN202
            return LocalCluster(n_workers=n, threads_per_worker=1, processes=processes,
                                dashboard_address=":0", silence_logs=silence_logs)  # fmt: skip

    t0 = time.perf_counter()
    # the cluster `kinechain dataset poses --workers n` starts, warmed as it warms it
    with local_cluster(n, True, logging.ERROR) as cluster, Client(cluster) as client:
        start = time.perf_counter() - t0
        rf = client.scatter(robot, broadcast=True, hash=False)
        try:
            warm = warm_workers(client, robot, FRAMES, scattered=rf)
        except TypeError:  # an older checkout: the robot sent to each worker again
            warm = warm_workers(client, robot, FRAMES)

        def once() -> None:
            shutil.rmtree(out, ignore_errors=True)
            futs = client.map(
                poses_file, [str(f) for f in files],
                [str(out / f"{k}.parquet") for k in range(len(files))],
                robot=rf, frames=FRAMES, spec=spec, check_limits=True, pure=False,
            )  # fmt: skip
            wait(futs)
            for f in futs:
                f.result()

        return best_of(once, reps=2), warm, start


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=1_000_000)
    ap.add_argument("--files", type=int, default=20)
    a = ap.parse_args()
    robot = kc.load("so100")
    spec = StateSpec.build(robot, TableColumns(state_column="observation.state"))
    tmp = Path(tempfile.mkdtemp(prefix="kc-bench-dataset-"))
    try:
        files = write_dataset(tmp / "in", robot, a.rows, a.files)
        rows = (a.rows // a.files) * a.files
        import pyarrow.parquet as pq

        Q = np.concatenate([state_matrix(pq.read_table(f), spec) for f in files])
        robot.fk_batch(Q[:10], frames=FRAMES)  # compile here, outside the timings
        with kernel_threads(1):
            robot.fk_batch(Q[:10000], frames=FRAMES)
        with kernel_threads(1):
            t_fk1 = best_of(lambda: robot.fk_batch(Q, frames=FRAMES))
        t_fkn = best_of(lambda: robot.fk_batch(Q, frames=FRAMES))
        t_cols = best_of(lambda: pose_columns(robot.fk_batch(Q, frames=FRAMES), FRAMES))
        out1 = tmp / "out-plain"

        def plain() -> None:
            shutil.rmtree(out1, ignore_errors=True)
            for k, f in enumerate(files):
                poses_file(str(f), str(out1 / f"{k}.parquet"), robot, FRAMES, spec, True)

        t_plain = best_of(plain, reps=2)
        t_io = best_of(lambda: io_only(files, tmp / "out-io", FRAMES), reps=2)
        t_d1, warm1, s1 = run_cluster(1, robot, files, tmp / "out-1", spec)
        t_d2, warm2, s2 = run_cluster(2, robot, files, tmp / "out-2", spec)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    import pickle

    r = {
        "fk_batch, 1 thread, in memory": rows / t_fk1,
        f"fk_batch, all threads ({os.cpu_count()} cores), in memory": rows / t_fkn,
        "fk_batch + 7 pose columns, all threads, in memory": rows / t_cols,
        "parquet pipeline, 1 process, no Dask": rows / t_plain,
        "parquet read + write alone (no FK), 1 process": rows / t_io,
        "dask LocalCluster, 1 worker": rows / t_d1,
        "dask LocalCluster, 2 workers": rows / t_d2,
    }
    print(f"so100, frame gripper, {rows:,} rows in {len(files)} Parquet files")
    for k, v in r.items():
        print(f"  {k:<55s} {v:>14,.0f} rows/s")
    print(f"  cluster start: 1 worker {s1:.2f} s, 2 workers {s2:.2f} s")
    print(
        "  first FK call per worker (numba compile or cache load): "
        f"1 worker {list(np.round(list(warm1.values()), 2))} s, "
        f"2 workers {list(np.round(list(warm2.values()), 2))} s"
    )
    print(f"  pickled robot: {len(pickle.dumps(robot))} bytes")
    sp = r["dask LocalCluster, 2 workers"] / r["dask LocalCluster, 1 worker"]
    ov = r["fk_batch, 1 thread, in memory"] / r["dask LocalCluster, 1 worker"]
    print(f"  2 workers / 1 worker = {sp:.2f}x (target >= 1.6x): {'ok' if sp >= 1.6 else 'MISSED'}")
    print(
        f"  fk_batch 1 thread / 1 worker = {ov:.2f}x (target <= 1.5x): "
        f"{'ok' if ov <= 1.5 else 'MISSED'}"
    )
    io = r["fk_batch, 1 thread, in memory"] / r["parquet read + write alone (no FK), 1 process"]
    print(f"  Parquet I/O alone takes {io:.2f}x the time of fk_batch on 1 thread")


if __name__ == "__main__":
    main()
