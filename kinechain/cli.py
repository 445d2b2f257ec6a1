"""The ``kinechain`` command line: argparse subcommands, one function each.

``main(argv=None) -> int`` is the entry point of the ``kinechain`` console script
and of ``python -m kinechain``. User errors (any :class:`KinechainError`) print one
line on stderr and exit 2; ``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

from .errors import ConfigurationError, KinechainError

__all__ = ["main"]

#: Exit codes.
EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


# --------------------------------------------------------------------- helpers
def _print_json(obj: Any) -> None:
    print(json.dumps(obj, indent=2, allow_nan=False))


def _floats(text: str, n: int, what: str) -> list[float]:
    parts = [p for p in text.replace(" ", "").split(",") if p != ""]
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        raise ConfigurationError(
            f"{what} must be {n} comma-separated numbers, got {text!r}"
        ) from None
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise ConfigurationError(f"{what} must be {n} finite comma-separated numbers, got {text!r}")
    return vals


def _parse_joints(items: Sequence[str] | None) -> dict[str, float]:
    """``["NAME=VALUE", ...]`` -> ``{name: value}``."""
    out: dict[str, float] = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep or not name:
            raise ConfigurationError(f"--joint takes NAME=VALUE, got {item!r}")
        try:
            out[name] = float(value)
        except ValueError:
            raise ConfigurationError(f"--joint {name}: {value!r} is not a number") from None
    return out


def _joint_values(robot: Any, args: argparse.Namespace) -> dict[str, float]:
    """``--joint`` values by name [rad] or [m]; with ``--degrees`` angles convert from degrees."""
    joints = _parse_joints(args.joint)
    if getattr(args, "degrees", False):
        for name, value in joints.items():
            info = robot.joints.get(name)
            if info is None or info.type != "prismatic":
                joints[name] = math.radians(value)
    return joints


def _used_joints(robot: Any, joints: dict[str, float]) -> dict[str, float]:
    return dict(zip(robot.joint_names, robot.values(joints).tolist()))


def _pose_json(T: Any) -> dict[str, Any]:
    return {
        "matrix": np.asarray(T.matrix).tolist(),
        "translation": np.asarray(T.translation).tolist(),
        "quaternion_xyzw": T.quaternion_xyzw().tolist(),
    }


def _add_joint_args(p: argparse.ArgumentParser, degrees: bool = True) -> None:
    p.add_argument(
        "--joint",
        action="append",
        metavar="NAME=VALUE",
        help="joint value [rad] or [m]; repeat for several joints (others stay at neutral)",
    )
    if degrees:
        p.add_argument("--degrees", action="store_true", help="--joint angles are in degrees")


def _load(name: str) -> Any:
    from .model import load

    return load(name)


# ----------------------------------------------------------------- subcommands
def _cmd_tour(args: argparse.Namespace) -> int:
    from .tour import run_tour

    return run_tour(out_dir=args.out_dir, robot_name=args.robot)


def _cmd_robots(args: argparse.Namespace) -> int:
    from .model import load
    from .robots import registry

    rows, failed = [], []
    for name, entry in registry().items():
        try:
            robot = load(name)
        except KinechainError as exc:
            failed.append({"name": name, "source": entry.source, "reason": str(exc)})
            continue
        rows.append(
            {
                "name": name,
                "dof": robot.dof,
                "links": len(robot.link_names),
                "floating_base": robot.floating_base,
                "source": entry.source,
                "description": entry.description,
            }
        )
    if args.json:
        _print_json({"robots": rows, "failed": failed})
        return EXIT_OK
    w = max(len(r["name"]) for r in rows)
    print(f"{'name':<{w}}  {'dof':>3}  {'links':>5}  {'floating':>8}  source")
    for r in rows:
        print(
            f"{r['name']:<{w}}  {r['dof']:>3}  {r['links']:>5}  "
            f"{'yes' if r['floating_base'] else 'no':>8}  {r['source']}"
        )
    for f in failed:
        print(f"{f['name']}: cannot be loaded: {f['reason']}")
    print(f"{len(rows)} robots load, {len(failed)} cannot")
    return EXIT_OK


def _cmd_fk(args: argparse.Namespace) -> int:
    robot = _load(args.robot)
    joints = _joint_values(robot, args)
    poses = robot.fk(joints)
    names = args.frames.split(",") if args.frames else list(robot.link_names)
    frames = {n: poses[n] for n in names}
    if args.json:
        _print_json(
            {
                "robot": robot.name,
                "base_frame": robot.base_frame,
                "unit": "m",
                "joints": _used_joints(robot, joints),
                "frames": {n: _pose_json(T) for n, T in frames.items()},
            }
        )
        return EXIT_OK
    print(f"{robot.name}: poses in {robot.base_frame} [m]")
    w = max(len(n) for n in frames)
    for n, T in frames.items():
        x, y, z = T.translation
        qx, qy, qz, qw = T.quaternion_xyzw()
        print(
            f"  {n:<{w}}  xyz ({x:+.6f}, {y:+.6f}, {z:+.6f})  quat_xyzw ({qx:+.6f}, {qy:+.6f}, {qz:+.6f}, {qw:+.6f})"
        )
    return EXIT_OK


def _cmd_lookup(args: argparse.Namespace) -> int:
    robot = _load(args.robot)
    joints = _joint_values(robot, args)
    T = robot.transform(args.target, args.source, joints)
    if args.json:
        _print_json(
            {
                "robot": robot.name,
                "target": args.target,
                "source": args.source,
                "unit": "m",
                "joints": _used_joints(robot, joints),
                **_pose_json(T),
            }
        )
        return EXIT_OK
    print(T)
    print(np.array2string(np.asarray(T.matrix), precision=6, suppress_small=True))
    return EXIT_OK


def _cmd_check(args: argparse.Namespace) -> int:
    from .check import check
    from .model import load
    from .robots import registry

    names = list(registry()) if args.all else list(args.robot)
    if not names:
        raise ConfigurationError("name robots to check, or pass --all")
    rows, skipped = [], []
    progress = sys.stderr if (args.json or len(names) > 1) else None
    for i, name in enumerate(names, 1):
        if progress is not None:
            print(f"[{i}/{len(names)}] {name}", file=progress, flush=True)
        try:
            robot = load(name)
        except KinechainError as exc:
            if not args.all:
                raise
            skipped.append({"robot": name, "reason": str(exc)})
            continue
        rows.append(check(robot, samples=args.samples, seed=args.seed))
    passed = all(r.passed for r in rows)
    if args.json:
        _print_json({"robots": [r.to_dict() for r in rows], "skipped": skipped, "passed": passed})
    else:
        w = max([len(r.robot) for r in rows] + [5])
        print(
            f"{'robot':<{w}}  {'dof':>3}  {'links':>5}  {'samples':>7}  "
            f"{'max |dt| [m]':>12}  {'max |dR| [rad]':>14}  verdict"
        )
        for r in rows:
            print(
                f"{r.robot:<{w}}  {r.dof:>3}  {r.links:>5}  {r.samples:>7}  "
                f"{r.max_translation_error:>12.2e}  {r.max_rotation_error:>14.2e}  "
                f"{'pass' if r.passed else 'FAIL'}"
            )
        for s in skipped:
            print(f"{s['robot']}: not checked, cannot be loaded: {s['reason']}")
        for r in rows:
            if not r.passed:
                print(
                    f"{r.robot}: FAILED at link {r.worst_link} (first failing link "
                    f"{r.first_failing_link}) with joints {dict(r.worst_configuration)}"
                )
        print(
            f"{sum(r.passed for r in rows)}/{len(rows)} robots pass (tolerances 1e-9 m, 1e-9 rad)"
        )
    return EXIT_OK if passed else EXIT_FAILED


def _cmd_drift(args: argparse.Namespace) -> int:
    from .drift import plot, run_lab

    iterations = tuple(int(x) for x in args.iterations.split(","))
    report = run_lab(iterations=iterations, seed=args.seed)
    if args.plot:
        plot(report, args.plot)
    if args.json:
        _print_json(report.to_dict())
    else:
        print(report.table())
        if args.plot:
            print(f"plot: {args.plot}")
    return EXIT_OK


def _cmd_bench(args: argparse.Namespace) -> int:
    from .batch import bench

    result = bench(args.robot, args.n)
    if args.json:
        _print_json(result)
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


def _cmd_snapshot(args: argparse.Namespace) -> int:
    from .snapshots import snapshot, wrong_order_ghost

    robot = _load(args.robot)
    joints = _joint_values(robot, args)
    frames = [f for f in (args.frames or "").split(",") if f]
    given = np.array([_floats(p, 3, "--point") for p in args.point or ()]).reshape(-1, 3)
    if args.ghost and not args.sensor:
        raise ConfigurationError("--ghost needs --sensor: the ghost composes the sensor's chain")
    if args.sensor and not len(given):
        raise ConfigurationError("--sensor needs at least one --point X,Y,Z (in the sensor frame)")
    points = ghost = None
    if args.sensor and args.sensor in robot.sensors and hasattr(robot, "resolve"):
        points = robot.resolve(given, sensor=args.sensor, joints=joints).points
    elif args.sensor:
        points = robot.transform(robot.base_frame, args.sensor, joints).apply(given)
    elif len(given):
        points = given
    if args.ghost:
        ghost = wrong_order_ghost(robot, joints, args.sensor, given)
    snap = snapshot(
        robot,
        joints,
        args.output,
        frames=frames,
        points=points,
        ghost=ghost,
        title=args.title,
        meshes=args.meshes,
    )
    if args.json:
        _print_json(
            {
                "path": str(snap.path),
                "size_bytes": snap.size_bytes,
                "meshes": snap.meshes,
                "objects": snap.objects,
                "seconds": snap.seconds,
            }
        )
    else:
        print(f"{snap.path} ({snap.size_bytes} bytes)")
    return EXIT_OK


def _cmd_resolve(args: argparse.Namespace) -> int:
    from .constants import ROUND_TRIP_TOLERANCE_M

    robot = _load(args.robot)
    joints = _joint_values(robot, args)
    if bool(args.point) == bool(args.pixel):
        raise ConfigurationError(
            "resolve takes detections as --point X,Y,Z or as --pixel U,V with --depth D "
            "(each repeatable), not both and not neither"
        )
    kwargs: dict[str, Any] = {
        "sensor": args.sensor,
        "joints": joints,
        "target": args.target,
        "unit": args.unit,
        "allow_untrusted": args.allow_untrusted,
    }
    if args.joint_sigma is not None:
        kwargs["joint_sigma"] = args.joint_sigma
    if args.point:
        if args.depth_sigma is not None or args.pixel_sigma is not None:
            raise ConfigurationError("--depth-sigma and --pixel-sigma go with --pixel detections")
        if args.depth:
            raise ConfigurationError("--depth goes with --pixel; a --point carries its own z")
        points = np.array([_floats(p, 3, "--point") for p in args.point])
        res = robot.resolve(points, **kwargs)
    else:
        uv = np.array([_floats(p, 2, "--pixel") for p in args.pixel])
        depths = list(args.depth or ())
        if len(depths) not in (1, len(uv)):
            raise ConfigurationError(
                f"give one --depth for every --pixel, or one for all: got {len(uv)} "
                f"pixel(s) and {len(depths)} depth(s)"
            )
        depth = np.array(depths) if len(depths) == len(uv) else depths[0]
        if args.depth_sigma is not None or args.pixel_sigma is not None:
            kwargs["depth_sigma"] = args.depth_sigma or 0.0
            kwargs["pixel_sigma"] = args.pixel_sigma or 0.0
        res = robot.resolve_pixels(uv, depth, **kwargs)
    rows = np.atleast_2d(res.points).tolist()
    eps = res.round_trip_error
    if args.json:
        _print_json(
            {
                "robot": robot.name,
                "sensor": res.sensor,
                "target": res.frame,
                "unit": "m",
                "input_unit": args.unit,
                "joints": _used_joints(robot, joints),
                "points": rows,
                "round_trip_error": eps if math.isfinite(eps) else None,
                "trusted": res.trusted,
                **(
                    {"covariance": np.reshape(res.covariance, (-1, 3, 3)).tolist()}
                    if res.covariance is not None
                    else {}
                ),
            }
        )
    else:
        print(f"{robot.name}: {len(rows)} detection(s) from {res.sensor} in {res.frame} [m]")
        for i, (x, y, z) in enumerate(rows):
            print(f"  [{i}] ({x:+.6f}, {y:+.6f}, {z:+.6f})")
        if res.covariance is not None:
            sig = np.sqrt(np.diagonal(np.reshape(res.covariance, (-1, 3, 3)), axis1=1, axis2=2))
            for i, (sx, sy, sz) in enumerate(sig):
                print(f"  [{i}] 1-sigma ({sx:.6f}, {sy:.6f}, {sz:.6f}) m")
        verdict = "trusted" if res.trusted else "NOT trusted"
        print(f"round-trip error {eps:.3e} m: {verdict} (tolerance {ROUND_TRIP_TOLERANCE_M:g} m)")
    return EXIT_OK if res.trusted else EXIT_FAILED


# ---------------------------------------------------------------------- parser
def _build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="kinechain",
        description="Frame-labelled SE(3) chains and forward kinematics on Pinocchio.",
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser("tour", help="the guided tour: worked example, robot FK, oracle, sensor")
    p.add_argument("--robot", default=None, help="robot for the tour (default: the tour's arm)")
    p.add_argument("--out-dir", default=".", help="where the tour writes its snapshot")
    p.set_defaults(func=_cmd_tour)

    p = sub.add_parser("robots", help="list the registry robots")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_robots)

    p = sub.add_parser("fk", help="poses of frames in the base frame")
    p.add_argument("robot", metavar="ROBOT|URDF_PATH")
    _add_joint_args(p)
    p.add_argument("--frames", help="comma-separated frames (default: every link)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_fk)

    p = sub.add_parser("lookup", help="T_TARGET_SOURCE between two frames")
    p.add_argument("robot", metavar="ROBOT|URDF_PATH")
    p.add_argument("target")
    p.add_argument("source")
    _add_joint_args(p)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_lookup)

    p = sub.add_parser("check", help="cross-check robots against the independent oracle")
    p.add_argument("robot", nargs="*", metavar="ROBOT")
    p.add_argument("--all", action="store_true", help="every registry robot")
    p.add_argument("--samples", type=int, default=20, help="random configurations per robot")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_check)

    p = sub.add_parser("drift", help="the drift lab: T = T @ T @ inv(T) off SO(3)")
    p.add_argument("--iterations", default="10,100,1000", help="comma-separated counts")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--plot", metavar="FILE.png", help="draw the curves (needs kinechain[plot])")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_drift)

    p = sub.add_parser("bench", help="time batched FK (fk_batch) against Pinocchio's loop")
    p.add_argument("robot", nargs="?", default="panda", metavar="ROBOT")
    p.add_argument("--n", type=int, default=10_000, help="configurations (default 10000)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_bench)

    p = sub.add_parser("snapshot", help="a self-contained HTML page of the robot (opens offline)")
    p.add_argument("robot", metavar="ROBOT|URDF_PATH")
    _add_joint_args(p)
    p.add_argument("--frames", help="comma-separated frames drawn as labelled triads")
    p.add_argument(
        "--point",
        action="append",
        metavar="X,Y,Z",
        help="a detection [m], in --sensor's frame (else in the base frame); repeatable",
    )
    p.add_argument("--sensor", help="the frame the --point detections are given in")
    p.add_argument(
        "--ghost", action="store_true", help="also draw the detections composed in the wrong order"
    )
    p.add_argument("--meshes", choices=("visual", "collision", "shapes"), default="visual")
    p.add_argument("--title", help="page title")
    p.add_argument("-o", "--output", required=True, metavar="FILE.html")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_snapshot)

    p = sub.add_parser(
        "resolve", help="sensor detections (points or pixels with depth) in a target frame"
    )
    p.add_argument("robot", metavar="ROBOT|URDF_PATH")
    p.add_argument("--sensor", required=True, help="the sensor the detections come from")
    p.add_argument(
        "--point",
        action="append",
        metavar="X,Y,Z",
        help="a detection in the sensor frame, in --unit; repeatable",
    )
    p.add_argument(
        "--pixel",
        action="append",
        metavar="U,V",
        help="a pixel detection [px] of a camera sensor (needs --depth); repeatable",
    )
    p.add_argument(
        "--depth",
        action="append",
        type=float,
        metavar="D",
        help="depth along the optical axis, in --unit: one per --pixel, or one for all",
    )
    p.add_argument("--unit", default="m", help="unit of --point / --depth: m, cm or mm (default m)")
    p.add_argument("--target", help="frame to resolve into (default: the base frame)")
    _add_joint_args(p)
    p.add_argument(
        "--allow-untrusted",
        action="store_true",
        help="print an untrusted result (exit 1) instead of failing",
    )
    p.add_argument(
        "--joint-sigma", type=float, metavar="S", help="joint noise, one sigma [rad or m]"
    )
    p.add_argument(
        "--depth-sigma", type=float, metavar="S", help="depth noise, one sigma, in --unit"
    )
    p.add_argument("--pixel-sigma", type=float, metavar="S", help="pixel noise, one sigma [px]")
    p.add_argument(
        "--json", action="store_true", help="JSON, with the covariance when noise is given"
    )
    p.set_defaults(func=_cmd_resolve)

    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 ok, 1 a check failed, 2 bad input)."""
    parser = _build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except KinechainError as exc:
        if args.debug:
            raise
        print(f"kinechain {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
