"""``kinechain check``, ``drift``, ``bench`` and ``tour``: checks and measurements."""

from __future__ import annotations

import argparse
from typing import Any

from kinechain.cli.args import int_in, int_list, out_directory, output_file
from kinechain.cli.bounds import (
    EXIT_FAILED,
    EXIT_OK,
    MAX_BENCH_N,
    MAX_DRIFT_ITERATIONS,
    MAX_SAMPLES,
    MAX_SEED,
)
from kinechain.cli.help import add_command, add_flag, add_json
from kinechain.cli.joints import load_robot
from kinechain.cli.output import print_json, say
from kinechain.errors import ConfigurationError, KinechainError, optional_import

__all__ = ["add_verify_commands", "cmd_bench", "cmd_check", "cmd_drift", "cmd_tour"]


#: Targets per robot of ``check --ik`` (at most; ``--samples`` when fewer).
IK_SAMPLES = 5


def _check_one(robot: Any, args: argparse.Namespace) -> Any:
    from kinechain.verify.check import check

    if args.ik:
        from kinechain.ik.check import check_ik

        args.ik_reports.append(check_ik(robot, min(args.samples, IK_SAMPLES), args.seed))
    if not args.jacobians:
        return check(robot, samples=args.samples, seed=args.seed)
    return check(robot, samples=args.samples, seed=args.seed, jacobians=True)


def _ik_lines(reports: list[Any]) -> list[str]:
    lines = []
    for r in reports:
        if r.frame is None:
            lines.append(f"{r.robot}: ik not checked (no joint moves any link)")
            continue
        lines.append(
            f"{r.robot}: ik of {r.frame}: {r.solved}/{r.targets} reachable targets solved and "
            f"confirmed by the oracle (worst {r.oracle_position_error:.1e} m, "
            f"{r.oracle_rotation_error:.1e} rad) {'pass' if r.passed else 'FAIL'}"
        )
    return lines


def _check_rows(args: argparse.Namespace) -> tuple[list[Any], list[dict[str, str]]]:
    """Load the robots to check (every named one first: a bad name fails before any
    work), then check each; returns the reports and the registry robots skipped."""
    from kinechain.robot.registry import registry

    if args.all and args.robot:
        raise ConfigurationError("name robots to check or pass --all, not both")
    names = list(registry()) if args.all else list(args.robot)
    if not names:
        raise ConfigurationError("name robots to check, or pass --all")
    loaded: dict[str, Any] = {} if args.all else {n: load_robot(n, args) for n in names}
    rows, skipped = [], []
    for i, name in enumerate(names, 1):
        if args.json or len(names) > 1:
            say(f"[{i}/{len(names)}] {name}")
        robot = loaded.get(name)
        if robot is None:
            try:
                robot = load_robot(name, args, chosen=False)  # --all: the registry's files
            except KinechainError as exc:
                skipped.append({"robot": name, "reason": str(exc)})
                continue
        rows.append(_check_one(robot, args))
    return rows, skipped


def jacobian_error(report: Any) -> float | None:
    """The largest Jacobian error of a report (``None`` without ``--jacobians``)."""
    value = getattr(report, "max_jacobian_error", None)
    return None if value is None else float(value)


def _check_table(rows: list[Any], skipped: list[dict[str, str]], jacobians: bool) -> None:
    w = max([len(r.robot) for r in rows] + [5])
    extra = f"  {'max |dJ|':>10}" if jacobians else ""
    print(
        f"{'robot':<{w}}  {'dof':>3}  {'links':>5}  {'samples':>7}  "
        f"{'max |dt| [m]':>12}  {'max |dR| [rad]':>14}{extra}  verdict"
    )
    for r in rows:
        jac = jacobian_error(r) if jacobians else None
        cell = (
            f"  {jac:>10.2e}" if jac is not None else ("  " + "n/a".rjust(10) if jacobians else "")
        )
        print(
            f"{r.robot:<{w}}  {r.dof:>3}  {r.links:>5}  {r.samples:>7}  "
            f"{r.max_translation_error:>12.2e}  {r.max_rotation_error:>14.2e}{cell}  "
            f"{'pass' if r.passed else 'FAIL'}"
        )
    for r in rows:
        if getattr(r, "paths", None):
            print(f"{r.robot}: {r.path_summary()}")
    for s in skipped:
        print(f"{s['robot']}: not checked, cannot be loaded: {s['reason']}")
    for r in rows:
        if r.passed:
            continue
        if r.first_failing_link is not None or not getattr(r, "jacobians_checked", False):
            print(
                f"{r.robot}: FAILED at link {r.worst_link} (first failing link "
                f"{r.first_failing_link}) with joints {dict(r.worst_configuration)}"
            )
        else:
            print(
                f"{r.robot}: Jacobian FAILED at link {r.worst_jacobian_link}, column "
                f"{r.worst_jacobian_column}, expressed in {r.worst_jacobian_expressed_in}, "
                f"with joints {dict(r.worst_jacobian_configuration or {})}"
            )


def cmd_check(args: argparse.Namespace) -> int:
    """``kinechain check``: each robot against the independent oracle; exit 1 on a failure."""
    args.ik_reports = []
    rows, skipped = _check_rows(args)
    passed = all(r.passed for r in rows) and all(r.passed for r in args.ik_reports)
    if args.json:
        out = {"robots": [r.to_dict() for r in rows], "skipped": skipped, "passed": passed}
        if args.ik:
            out["ik"] = [r.to_dict() for r in args.ik_reports]
        print_json(out)
        return EXIT_OK if passed else EXIT_FAILED
    _check_table(rows, skipped, args.jacobians)
    for line in _ik_lines(args.ik_reports):
        print(line)
    summary = f"{sum(r.passed for r in rows)}/{len(rows)} robots pass (tolerances 1e-9 m, 1e-9 rad)"
    errors = [e for e in (jacobian_error(r) for r in rows) if e is not None]
    if args.jacobians and errors:
        summary += f"; largest Jacobian error {max(errors):.2e}"
    if args.ik:
        solved = [r for r in args.ik_reports if r.frame is not None]
        summary += f"; ik: {sum(r.passed for r in solved)}/{len(solved)} robots solve every target"
    print(summary)
    return EXIT_OK if passed else EXIT_FAILED


def _need_matplotlib() -> None:
    optional_import("matplotlib.figure", "--plot")


def cmd_drift(args: argparse.Namespace) -> int:
    """``kinechain drift``: the drift lab (``T = T @ T @ inv(T)`` leaving SO(3))."""
    from kinechain.verify.drift import plot, run_lab

    if args.plot:
        _need_matplotlib()  # before the lab runs: one error, at once
    report = run_lab(iterations=args.iterations, seed=args.seed)
    if args.plot:
        plot(report, args.plot)
    if args.json:
        print_json(report.to_dict())
    else:
        print(report.table())
        if args.plot:
            print(f"plot: {args.plot}")
    return EXIT_OK


def _cmd_bench_single(args: argparse.Namespace) -> int:
    from kinechain.bench.single import format_rows, run

    rows = run(args.robot)
    if args.json:
        print_json({"robot": args.robot, "single": rows})
        return EXIT_OK
    print(
        f"{args.robot}: single queries through the robot's kernels (fk, transform, at, "
        "jacobian; compiled before timing), each next to raw Pinocchio in this process [µs]"
    )
    print(format_rows(rows))
    return EXIT_OK


def cmd_bench(args: argparse.Namespace) -> int:
    """``kinechain bench``: batched FK against Pinocchio's loop (``--single``: one query)."""
    if args.single:
        return _cmd_bench_single(args)
    from kinechain.bench.batch import bench

    result = bench(load_robot(args.robot, args), args.n)
    if args.json:
        print_json(result)
        return EXIT_OK
    numba = "numba" if result["numba"] else "numba not installed"
    print(
        f"{result['robot']}: {result['links']} links, {result['dof']} dof, "
        f"N = {result['n']}, {numba}, {result['threads']} thread(s); µs per configuration"
    )
    for name, us in result["us_per_config"].items():
        print(f"  {name:28s} " + ("n/a (not installed)" if us is None else f"{us:10.3f}"))
    for name, ratio in result["ratios"].items():
        print(f"  {name:40s} {ratio:8.1f}x")
    return EXIT_OK


def cmd_tour(args: argparse.Namespace) -> int:
    """``kinechain tour``: the guided tour; ``--out-dir`` is created when missing."""
    from kinechain.tour import run_tour

    return run_tour(out_dir=args.out_dir, robot_name=args.robot)


def _add_check(sub: Any, common: argparse.ArgumentParser) -> None:
    p = add_command(sub, "check", "cross-check robots against the independent oracle", common)
    p.add_argument("robot", nargs="*", metavar="ROBOT", help="registry robots or URDF files")
    add_flag(p, "--all", "every registry robot")
    p.add_argument(
        "--samples",
        type=int_in(0, MAX_SAMPLES),
        default=20,
        help=f"random configurations per robot, 0 to {MAX_SAMPLES}, plus the neutral one "
        "and 4 corners (default 20)",
    )
    p.add_argument(
        "--seed",
        type=int_in(0, MAX_SEED),
        default=0,
        help="seed of the configurations, 0 to 2^64-1",
    )
    add_flag(
        p,
        "--jacobians",
        "also compare every link's Jacobian with the oracle's; prints the largest error",
    )
    add_flag(
        p,
        "--ik",
        f"also solve {IK_SAMPLES} random reachable targets of each robot's deepest link (at "
        "most --samples) with inverse kinematics, each answer confirmed by the oracle",
    )
    add_json(p, "every report")
    p.set_defaults(func=cmd_check)


def _add_drift(sub: Any, common: argparse.ArgumentParser) -> None:
    p = add_command(sub, "drift", "the drift lab: T = T @ T @ inv(T) off SO(3)", common)
    p.add_argument(
        "--iterations",
        type=int_list(1, MAX_DRIFT_ITERATIONS),
        default=(10, 100, 1000),
        help=f"comma-separated counts, each 1 to {MAX_DRIFT_ITERATIONS} (default 10,100,1000)",
    )
    p.add_argument(
        "--seed", type=int_in(0, MAX_SEED), default=0, help="seed of the start pose, 0 to 2^64-1"
    )
    p.add_argument(
        "--plot",
        type=output_file,
        metavar="FILE.png",
        help='draw the curves into a PNG (needs matplotlib: pip install "kinechain[plot]")',
    )
    add_json(p, "every run")
    p.set_defaults(func=cmd_drift)


def _add_bench(sub: Any, common: argparse.ArgumentParser) -> None:
    p = add_command(sub, "bench", "time batched FK (fk_batch) against Pinocchio's loop", common)
    p.add_argument(
        "robot", nargs="?", default="panda", metavar="ROBOT", help="registry robot (default panda)"
    )
    p.add_argument(
        "--n",
        type=int_in(1, MAX_BENCH_N),
        default=10_000,
        help=f"configurations, 1 to {MAX_BENCH_N} (default 10000)",
    )
    add_flag(p, "--single", "time single queries (transform, fk, at) next to raw Pinocchio instead")
    add_json(p, "the timings")
    p.set_defaults(func=cmd_bench)


def _add_tour(sub: Any, common: argparse.ArgumentParser) -> None:
    p = add_command(
        sub, "tour", "the guided tour: worked example, robot FK, oracle, sensor", common
    )
    p.add_argument(
        "--robot", default=None, help="robot for the tour (default: the tour's arm, ur5_camera)"
    )
    p.add_argument(
        "--out-dir",
        type=out_directory,
        default=".",
        help="where the tour writes its snapshot, created if missing (default: .)",
    )
    p.set_defaults(func=cmd_tour)


def add_verify_commands(sub: Any, common: argparse.ArgumentParser) -> None:
    """Register ``tour``, ``check``, ``drift`` and ``bench``."""
    _add_tour(sub, common)
    _add_check(sub, common)
    _add_drift(sub, common)
    _add_bench(sub, common)
