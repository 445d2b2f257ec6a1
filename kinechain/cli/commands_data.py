"""``kinechain dataset poses`` and ``kinechain log resolve``: recorded data at scale.

Progress goes to stderr, results and rows/s to stdout; user errors are one line on
stderr and exit 2 (through :func:`kinechain.cli.main`).
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import sys
import time
from collections.abc import Callable, Iterator
from typing import Any

from kinechain.cli.args import UsageError, int_in, names
from kinechain.cli.bounds import EXIT_FAILED, EXIT_OK, MAX_WORKERS
from kinechain.cli.commands_calibration import add_log_diagnose
from kinechain.cli.help import add_command, add_flag
from kinechain.cli.joints import load_robot
from kinechain.cli.text import quote
from kinechain.errors import ConfigurationError

__all__ = ["add_data_commands", "cmd_dataset_poses", "cmd_log_resolve"]


class Progress:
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


def path_argument(fix: str) -> Callable[[str], str]:
    """An argparse type: a path that is not empty (the file system reads ``""`` as the
    current directory, which nobody means); ``fix`` says what to give instead."""

    def check(text: str) -> str:
        if not text:
            raise argparse.ArgumentTypeError(
                f"an empty path, which would mean the current directory; {fix}"
            )
        return text

    return check


#: The loggers whose records a failed run keeps out of the terminal (Dask's worker
#: "Compute Failed" tracebacks): the CLI's one-line error says it all.
DASK_LOGGERS = ("distributed", "bokeh")


class _Records(logging.Handler):
    """Keeps formatted log records in memory."""

    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.lines: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.lines.append(self.format(record))


@contextlib.contextmanager
def quiet_dask_logs() -> Iterator[None]:
    """Dask's loggers write to memory instead of stderr while the run lasts; on an error
    their lines become a note of the exception, which ``--debug``'s traceback shows and the
    one-line error leaves out."""
    keep = _Records()
    keep.setFormatter(logging.Formatter("%(asctime)s - %(name)s - %(levelname)s - %(message)s"))
    saved = []
    for name in DASK_LOGGERS:
        logger = logging.getLogger(name)
        saved.append((logger, logger.handlers[:], logger.propagate))
        logger.handlers[:] = [keep]
        logger.propagate = False
    try:
        yield
    except Exception as exc:
        if keep.lines:
            exc.add_note("Dask's log during the run:\n" + "\n".join(keep.lines))
        raise
    finally:
        for logger, handlers, propagate in saved:
            logger.handlers[:] = handlers
            logger.propagate = propagate


def _connect(distributed: Any, address: str) -> Any:
    """A ``distributed.Client`` of the scheduler at ``address``; an address Dask cannot
    parse is a usage error naming --scheduler."""
    try:
        return distributed.Client(address)
    except ValueError as exc:  # distributed's parse_address / parse_host_port
        raise UsageError(
            f"kinechain dataset poses: error: argument --scheduler: {quote(address)} is not a "
            f"Dask scheduler address ({exc}); give the address the scheduler prints, such as "
            "tcp://192.168.1.10:8786"
        ) from None


def _client(args: argparse.Namespace) -> Any:
    from kinechain.dataset.deps import local_cluster, need

    distributed = need("distributed")
    if args.scheduler:
        if args.workers:
            raise ConfigurationError("give --workers (a local cluster) or --scheduler, not both")
        return _connect(distributed, args.scheduler)
    n, processes = (args.workers, True) if args.workers else (1, False)
    # worker processes log nothing: the client reports their errors
    return distributed.Client(local_cluster(n, processes, logging.CRITICAL))


def _spec(robot: Any, args: argparse.Namespace) -> Any:
    from kinechain.dataset.states import StateSpec, TableColumns

    joint_columns = list(args.joint_columns) if args.joint_columns else None
    state_column = None if joint_columns else args.state_column
    columns = TableColumns(state_column, joint_columns, degrees=args.degrees)
    return StateSpec.build(robot, columns)


def _run_files(client: Any, robot: Any, plan: Any, frames: tuple, args: Any) -> tuple:
    """Warm the workers, then one task per file; ``(rows, seconds, warm seconds)``."""
    from kinechain.dataset.deps import need
    from kinechain.dataset.files import poses_file
    from kinechain.dataset.poses import warm_workers

    if not client.scheduler_info()["workers"]:
        raise ConfigurationError(
            "the Dask scheduler has no workers; start some (dask worker ADDRESS) or drop "
            "--scheduler to run on a local cluster"
        )
    robot_f = client.scatter(robot, broadcast=True, hash=False)
    warm = warm_workers(client, robot, frames, scattered=robot_f)
    print(
        f"FK kernels ready on {len(warm)} worker(s): first call "
        + ", ".join(f"{s:.2f} s" for s in warm.values())
        + " (numba compiles once per worker process, or loads its on-disk cache)",
        file=sys.stderr,
    )
    t0 = time.perf_counter()
    futures = client.map(
        poses_file, [str(f) for f in plan.files], [str(d) for d in plan.outputs],
        robot=robot_f, frames=frames, spec=plan.spec,
        check_limits=not args.no_check_limits, pure=False,
    )  # fmt: skip
    bar = Progress(len(plan.files), "files")
    for fut in need("distributed").as_completed(futures):
        bar.update(fut.result())
    return bar.rows, time.perf_counter() - t0, warm


def _remove_stale(outputs: Any) -> None:
    """Remove the temporaries a killed run left beside these outputs, saying so on stderr."""
    from kinechain.dataset.writing import remove_stale

    removed = remove_stale(outputs)
    if removed:
        print(
            f"removed {len(removed)} temporary file(s) a killed run left, e.g. {removed[0]}",
            file=sys.stderr,
        )


def cmd_dataset_poses(args: argparse.Namespace) -> int:
    """``kinechain dataset poses``: pose columns appended to every Parquet file."""
    from kinechain.dataset.files import plan_files
    from kinechain.dataset.poses import check_frames

    robot = load_robot(args.robot)
    frames = check_frames(robot, list(args.frames))
    plan = plan_files(args.data, args.output, _spec(robot, args))
    _remove_stale(plan.outputs)
    with quiet_dask_logs():
        client = _client(args)
        try:
            rows, elapsed, warm = _run_files(client, robot, plan, frames, args)
        finally:
            cluster = getattr(client, "cluster", None)
            client.close()
            if cluster is not None:
                cluster.close()
    print(
        f"{rows:,} rows in {len(plan.files)} file(s) -> {args.output}: "
        f"{rows / elapsed:,.0f} rows/s ({elapsed:.2f} s on {len(warm)} worker(s); "
        f"first-call kernel cost {max(warm.values()):.2f} s, not included)"
    )
    return EXIT_OK


#: Per-message problems printed on stderr before the rest are only counted.
MAX_LISTED_PROBLEMS = 50


def _report_states(res: Any) -> None:
    st = res.states
    print(
        f"{st.messages} joint states ({len(st.buffer)} stored, {st.base_samples} base poses); "
        f"names not joints: {list(st.extra_names)}; joints never set: {list(st.missing_joints)}",
        file=sys.stderr,
    )
    if st.late_joints:
        print(
            f"joints first set after the first state (held at neutral before): "
            f"{list(st.late_joints)}",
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


def cmd_log_resolve(args: argparse.Namespace) -> int:
    """``kinechain log resolve``: every PointStamped at its stamp; exit 1 if any untrusted."""
    from pathlib import Path

    from kinechain.dataset.deps import need
    from kinechain.errors import OutputPathError
    from kinechain.logs.detections import resolve_log
    from kinechain.logs.states import LogTopics
    from kinechain.sensing.lookup import find_sensor

    for module in ("mcap.reader", "mcap_ros2.decoder", "pyarrow.parquet"):
        need(module, "logs")  # every optional module first: one line, before any reading
    out = Path(args.output)
    if out.is_dir() or (out.exists() and not out.is_file()):
        raise OutputPathError(f'output "{out}" is not a regular file path; give -o OUT.parquet')
    robot = load_robot(args.robot)
    if args.sensor not in robot.sensors:
        find_sensor(robot, args.sensor)  # SensorError with suggestions
    if not Path(args.log).is_file():
        raise ConfigurationError(f'MCAP log "{args.log}" does not exist or is not a file')
    print(f"reading {args.log} ...", file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    topics = LogTopics(args.joint_topic, args.base_topic, args.odom_frame, args.base_child_frame)
    res = resolve_log(
        args.log, robot, sensor=args.sensor, detections=args.detections, topics=topics,
        target=args.target,
    )  # fmt: skip
    elapsed = time.perf_counter() - t0
    Progress(1, "log").update(len(res))
    _report_states(res)
    res.write_parquet(out)  # atomically; a killed run's temporaries of out removed first
    c = res.columns
    ok = sum(e is None for e in c["error"])
    untrusted = int(sum(1 for e, t in zip(c["error"], c["trusted"]) if e is None and not t))
    print(
        f"{len(res)} detections -> {out} (frame {res.frame} [m]): {ok} resolved, "
        f"{len(res) - ok} not, {untrusted} untrusted; {len(res) / max(elapsed, 1e-9):,.0f} rows/s"
    )
    return EXIT_FAILED if untrusted else EXIT_OK


def _add_dataset(subparsers: Any, common: argparse.ArgumentParser) -> None:
    p = add_command(
        subparsers, "dataset", "Parquet datasets: add end-effector poses (Dask)", common
    )
    sp = p.add_subparsers(dest="data_command", metavar="SUBCOMMAND", required=True)
    q = add_command(sp, "poses", "append {frame}.x/.y/.z/.qx/.qy/.qz/.qw columns", common)
    q.add_argument(
        "data",
        metavar="DATA_DIR_OR_GLOB",
        type=path_argument("give the dataset directory, a glob or a .parquet file"),
        help="dataset directory, glob or file",
    )
    q.add_argument("--robot", required=True, help="registry robot or URDF path")
    q.add_argument("--state-column", default="observation.state", help="list column of joints")
    q.add_argument(
        "--joint-columns", type=names, help="instead: comma-separated columns, joint_names order"
    )
    q.add_argument(
        "--frames", required=True, type=names, help="comma-separated frames, e.g. gripper"
    )
    add_flag(q, "--degrees", "angles in the table are degrees")
    add_flag(q, "--no-check-limits", "accept values past limits")
    q.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="OUT_DIR",
        type=path_argument("give an output directory such as out"),
        help="output directory",
    )
    q.add_argument(
        "--workers",
        type=int_in(1, MAX_WORKERS),
        help=f"a local cluster of N worker processes, 1 to {MAX_WORKERS} (default: one "
        "process, a thread per core)",
    )
    q.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler")
    q.set_defaults(func=cmd_dataset_poses)


def _add_log(subparsers: Any, common: argparse.ArgumentParser) -> None:
    p = add_command(subparsers, "log", "ROS 2 MCAP logs: detections at their stamps", common)
    sp = p.add_subparsers(dest="data_command", metavar="SUBCOMMAND", required=True)
    r = add_command(sp, "resolve", "every PointStamped resolved at its header.stamp", common)
    r.add_argument(
        "log", metavar="LOG.mcap", type=path_argument("give the MCAP log"), help="the MCAP log"
    )
    r.add_argument("--robot", required=True, help="registry robot or URDF path")
    r.add_argument("--sensor", required=True, help="the sensor the detections come from")
    r.add_argument("--detections", required=True, metavar="TOPIC", help="PointStamped topic")
    r.add_argument("--joint-topic", default="/joint_states", help="JointState topic")
    r.add_argument("--base-topic", help="/tf or an Odometry topic for a moving base")
    r.add_argument("--odom-frame", default="odom", help="outer frame of the base pose")
    r.add_argument("--base-child-frame", help="child_frame_id of the base (default: base frame)")
    r.add_argument("--target", help="frame to resolve into (default: the robot's base frame)")
    r.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="OUT.parquet",
        type=path_argument("give a file path such as detections.parquet"),
        help="output table",
    )
    r.set_defaults(func=cmd_log_resolve)
    add_log_diagnose(sp, common)


def add_data_commands(subparsers: Any, common: argparse.ArgumentParser) -> None:
    """Register ``dataset poses`` and ``log resolve``."""
    _add_dataset(subparsers, common)
    _add_log(subparsers, common)
