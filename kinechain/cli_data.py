"""CLI subcommands for recorded data: ``kinechain dataset poses`` and ``kinechain log resolve``.

:func:`add_data_commands` registers both on the ``kinechain`` parser's subparsers; each
handler takes the parsed ``args`` and returns the exit code. User errors (any
:class:`~kinechain.errors.KinechainError`) print one line on stderr and exit 2 (through
the caller's ``main``); progress goes to stderr, results and rows/s to stdout.
"""

from __future__ import annotations

import argparse
import glob
import logging
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from kinechain.errors import ConfigurationError, KinechainError, OutputPathError

__all__ = ["add_data_commands", "main"]

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2

#: Per-message problems printed on stderr before the rest are only counted.
MAX_LISTED_PROBLEMS = 50


class _Progress:
    """A one-line progress bar on stderr: ``[#####.....] 3/10 files, 1,234 rows``."""

    def __init__(self, total: int, what: str, width: int = 30) -> None:
        self.total, self.what, self.width, self.done, self.rows = total, what, width, 0, 0

    def update(self, rows: int) -> None:
        self.done += 1
        self.rows += rows
        fill = self.width * self.done // max(self.total, 1)
        bar = "#" * fill + "." * (self.width - fill)
        print(
            f"\r[{bar}] {self.done}/{self.total} {self.what}, {self.rows:,} rows",
            end="" if self.done < self.total else "\n",
            file=sys.stderr,
            flush=True,
        )


# ------------------------------------------------------------ dataset poses
def _input_files(spec: str) -> tuple[Path, list[Path]]:
    """``(root, files)``: a directory's ``*.parquet`` (recursively), a glob, or one file."""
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


def _output_paths(root: Path, files: list[Path], out_dir: str) -> list[Path]:
    out = Path(out_dir)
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


def _poses_file(src: str, dst: str, robot: Any, frames: tuple[str, ...], spec: Any,
                check_limits: bool) -> int:  # fmt: skip
    """Read one Parquet file, append pose columns, write it (atomically); its row count."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from .dataset import _kernel_threads, pose_columns, state_matrix

    try:
        table = pq.read_table(src)
        Q = state_matrix(table, spec)
        with _kernel_threads(1):
            M = robot.fk_batch(Q, frames=frames, check_limits=check_limits)
        new = pose_columns(M, frames)
        for name, values in new.items():
            if name in table.column_names:
                raise ConfigurationError(f"column {name!r} already exists")
            table = table.append_column(name, pa.array(values))
    except KinechainError as exc:
        try:
            wrapped = type(exc)(f"{src}: {exc}")
        except TypeError:  # pragma: no cover - classes with extra arguments
            raise exc from None
        raise wrapped from None
    Path(dst).parent.mkdir(parents=True, exist_ok=True)
    tmp = f"{dst}.tmp-{os.getpid()}"
    # dictionary-encode the original columns only: for float poses it is wasted work
    pq.write_table(table, tmp, use_dictionary=[c for c in table.column_names if c not in new])
    os.replace(tmp, dst)
    return table.num_rows


def _client(args: argparse.Namespace) -> Any:
    from .dataset import _need

    distributed = _need("distributed")
    if args.scheduler:
        if args.workers:
            raise ConfigurationError("give --workers (a local cluster) or --scheduler, not both")
        return distributed.Client(args.scheduler)
    if args.workers is not None:
        if args.workers < 1:
            raise ConfigurationError(f"--workers must be at least 1, got {args.workers}")
        cluster = distributed.LocalCluster(
            n_workers=args.workers, threads_per_worker=1, processes=True,
            dashboard_address=":0", silence_logs=logging.ERROR,
        )  # fmt: skip
    else:
        cluster = distributed.LocalCluster(
            n_workers=1, threads_per_worker=os.cpu_count() or 1, processes=False,
            dashboard_address=":0", silence_logs=logging.ERROR,
        )  # fmt: skip
    return distributed.Client(cluster)


def _cmd_dataset_poses(args: argparse.Namespace) -> int:
    import pyarrow.parquet as pq

    from kinechain.robot.model import load

    from .dataset import StateSpec, _frames, warm_workers

    robot = load(args.robot)
    frames = _frames(robot, [f for f in args.frames.split(",") if f])
    joint_columns = [c for c in args.joint_columns.split(",") if c] if args.joint_columns else None
    spec = StateSpec.build(
        robot, state_column=None if joint_columns else args.state_column,
        joint_columns=joint_columns, degrees=args.degrees,
    )  # fmt: skip
    root, files = _input_files(args.data)
    dsts = _output_paths(root, files, args.output)
    names = pq.read_schema(files[0]).names
    missing = [c for c in spec.columns if c not in names]
    if missing:
        raise ConfigurationError(
            f"{files[0]} has no column {missing[0]!r}; columns: {names[:30]} "
            "(pass --state-column or --joint-columns)"
        )
    client = _client(args)
    try:
        warm = warm_workers(client, robot, frames)
        print(
            f"FK kernels ready on {len(warm)} worker(s): first call "
            + ", ".join(f"{s:.2f} s" for s in warm.values())
            + " (numba compiles once per worker process, or loads its on-disk cache)",
            file=sys.stderr,
        )
        robot_f = client.scatter(robot, broadcast=True, hash=False)
        t0 = time.perf_counter()
        futures = client.map(
            _poses_file, [str(f) for f in files], [str(d) for d in dsts], robot=robot_f,
            frames=frames, spec=spec, check_limits=not args.no_check_limits, pure=False,
        )  # fmt: skip
        from distributed import as_completed

        bar = _Progress(len(files), "files")
        for fut in as_completed(futures):
            bar.update(fut.result())
        elapsed = time.perf_counter() - t0
    finally:
        cluster = getattr(client, "cluster", None)
        client.close()
        if cluster is not None:
            cluster.close()
    rows = bar.rows
    print(
        f"{rows:,} rows in {len(files)} file(s) -> {args.output}: {rows / elapsed:,.0f} rows/s "
        f"({elapsed:.2f} s on {len(warm)} worker(s); first-call kernel cost "
        f"{max(warm.values()):.2f} s, not included)"
    )
    return EXIT_OK


# --------------------------------------------------------------- log resolve
def _cmd_log_resolve(args: argparse.Namespace) -> int:
    from kinechain.robot.model import load

    from .logs import resolve_log

    out = Path(args.output)
    if out.is_dir() or (out.exists() and not out.is_file()):
        raise OutputPathError(f'output "{out}" is not a regular file path; give -o OUT.parquet')
    robot = load(args.robot)
    if args.sensor not in robot.sensors:
        robot.resolve([0.0, 0.0, 0.0], sensor=args.sensor)  # SensorError with suggestions
    if not Path(args.log).is_file():
        raise ConfigurationError(f'MCAP log "{args.log}" does not exist or is not a file')
    print(f"reading {args.log} ...", file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    res = resolve_log(
        args.log, robot, sensor=args.sensor, detections=args.detections,
        joint_topic=args.joint_topic, base_topic=args.base_topic, odom_frame=args.odom_frame,
        base_child_frame=args.base_child_frame, target=args.target,
    )  # fmt: skip
    elapsed = time.perf_counter() - t0
    bar = _Progress(1, "log")
    bar.update(len(res))
    st = res.states
    print(
        f"{st.messages} joint states ({len(st.buffer)} stored, {st.base_samples} base poses); "
        f"names not joints: {list(st.extra_names)}; joints never set: {list(st.missing_joints)}",
        file=sys.stderr,
    )
    for line in st.dropped[:MAX_LISTED_PROBLEMS]:
        print(f"dropped: {line}", file=sys.stderr)
    for line in res.problems[:MAX_LISTED_PROBLEMS]:
        print(f"not resolved: {line}", file=sys.stderr)
    if len(res.problems) > MAX_LISTED_PROBLEMS:
        print(
            f"... {len(res.problems) - MAX_LISTED_PROBLEMS} more not resolved (see the error column)",
            file=sys.stderr,
        )
    tmp = out.with_name(out.name + f".tmp-{os.getpid()}")
    res.write_parquet(tmp)
    os.replace(tmp, out)
    c = res.columns
    ok = sum(e is None for e in c["error"])
    untrusted = int(sum(1 for e, t in zip(c["error"], c["trusted"]) if e is None and not t))
    print(
        f"{len(res)} detections -> {out} (frame {res.frame} [m]): {ok} resolved, "
        f"{len(res) - ok} not, {untrusted} untrusted; {len(res) / max(elapsed, 1e-9):,.0f} rows/s"
    )
    return EXIT_FAILED if untrusted else EXIT_OK


# -------------------------------------------------------------------- parser
def add_data_commands(subparsers: Any) -> None:
    """Register ``dataset poses`` and ``log resolve`` on ``kinechain``'s subparsers."""
    p = subparsers.add_parser("dataset", help="Parquet datasets: add end-effector poses (Dask)")
    sp = p.add_subparsers(dest="data_command", metavar="SUBCOMMAND", required=True)
    q = sp.add_parser("poses", help="append {frame}.x/.y/.z/.qx/.qy/.qz/.qw columns")
    q.add_argument("data", metavar="DATA_DIR_OR_GLOB", help="dataset directory, glob or file")
    q.add_argument("--robot", required=True, help="registry robot or URDF path")
    q.add_argument("--state-column", default="observation.state", help="list column of joints")
    q.add_argument("--joint-columns", help="instead: comma-separated columns, joint_names order")
    q.add_argument("--frames", required=True, help="comma-separated frames, e.g. gripper")
    q.add_argument("--degrees", action="store_true", help="angles in the table are degrees")
    q.add_argument("--no-check-limits", action="store_true", help="accept values past limits")
    q.add_argument("-o", "--output", required=True, metavar="OUT_DIR")
    q.add_argument("--workers", type=int, help="a local cluster of N worker processes")
    q.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler")
    q.set_defaults(func=_cmd_dataset_poses)

    p = subparsers.add_parser("log", help="ROS 2 MCAP logs: detections at their stamps")
    sp = p.add_subparsers(dest="data_command", metavar="SUBCOMMAND", required=True)
    r = sp.add_parser("resolve", help="every PointStamped resolved at its header.stamp")
    r.add_argument("log", metavar="LOG.mcap")
    r.add_argument("--robot", required=True, help="registry robot or URDF path")
    r.add_argument("--sensor", required=True, help="the sensor the detections come from")
    r.add_argument("--detections", required=True, metavar="TOPIC", help="PointStamped topic")
    r.add_argument("--joint-topic", default="/joint_states", help="JointState topic")
    r.add_argument("--base-topic", help="/tf or an Odometry topic for a moving base")
    r.add_argument("--odom-frame", default="odom", help="outer frame of the base pose")
    r.add_argument("--base-child-frame", help="child_frame_id of the base (default base frame)")
    r.add_argument("--target", help="frame to resolve into (default: the base frame)")
    r.add_argument("-o", "--output", required=True, metavar="OUT.parquet")
    r.set_defaults(func=_cmd_log_resolve)


def main(argv: Sequence[str] | None = None) -> int:
    """A ``kinechain`` parser with just these subcommands (tests; cli.py wires the rest)."""
    parser = argparse.ArgumentParser(prog="kinechain")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    add_data_commands(sub)
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except KinechainError as exc:
        if args.debug:
            raise
        print(f"kinechain {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
