"""``kinechain calibrate``: a hand-eye calibration from a samples file.

The samples file is JSON or CSV. JSON: ``{"camera": "camera", "target": "board",
"samples": [{"joints": {NAME: VALUE, ...} or [values in joint order], "T_camera_target":
4x4 rows [m]}, ...]}``; for pixels, ``"board": [[x, y, z], ...]`` [m], ``"intrinsics":
{fx, fy, cx, cy, width, height, distortion_model, distortion}`` and per sample ``"pixels":
[[u, v] or null, ...]`` [px]. CSV: one row per sample, a column per joint (the robot's joint
names) and ``x, y, z, qx, qy, qz, qw`` of ``T_camera_target`` [m].
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from kinechain.cli.args import finite, sigma, vector
from kinechain.cli.bounds import EXIT_OK
from kinechain.cli.help import add_command, add_flag, add_json, add_robot_command
from kinechain.cli.joints import load_robot
from kinechain.cli.output import print_json, say
from kinechain.errors import CalibrationError

__all__ = [
    "add_calibration_commands",
    "add_log_diagnose",
    "cmd_calibrate",
    "cmd_log_diagnose",
    "read_samples",
    "POSE_COLUMNS",
]

#: The CSV columns of ``T_camera_target``: translation [m] and quaternion (x, y, z, w).
POSE_COLUMNS = ("x", "y", "z", "qx", "qy", "qz", "qw")


def read_samples(path: str, robot: Any) -> Any:
    """:class:`~kinechain.calibration.samples.HandEyeSamples` of a ``.json`` or ``.csv`` file."""
    p = Path(path)
    if not p.is_file():
        raise CalibrationError(f'samples file "{path}" does not exist or is not a file')
    text = p.read_text(encoding="utf-8")
    if p.suffix.lower() == ".csv":
        return _csv_samples(text, robot, path)
    if p.suffix.lower() != ".json":
        raise CalibrationError(f'samples file "{path}": give a .json or .csv file')
    try:
        doc = json.loads(text)
        return _json_samples(doc, robot)
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, CalibrationError):
            raise
        raise CalibrationError(f'samples file "{path}": {type(exc).__name__}: {exc}') from None


def _json_samples(doc: dict[str, Any], robot: Any) -> Any:
    from kinechain.calibration.samples import HandEyeSamples
    from kinechain.camera.cameras import CameraIntrinsics
    from kinechain.transform import Transform

    rows = doc["samples"]
    Q = np.array([robot.values(r["joints"], strict=True) for r in rows])
    camera, target = doc.get("camera", "camera"), doc.get("target", "target")
    if "board" in doc:
        cam = CameraIntrinsics(**doc["intrinsics"])
        uv = [[(math.nan, math.nan) if p is None else p for p in r["pixels"]] for r in rows]
        return HandEyeSamples.from_pixels(Q, uv, doc["board"], cam, (camera, target))
    poses = [
        Transform.from_matrix(r["T_camera_target"], to_frame=camera, from_frame=target)
        for r in rows
    ]
    return HandEyeSamples.from_poses(Q, poses)


def _csv_samples(text: str, robot: Any, path: str) -> Any:
    from kinechain.calibration.samples import HandEyeSamples
    from kinechain.transform import Transform

    reader = csv.DictReader(text.splitlines())
    missing = [c for c in (*robot.joint_names, *POSE_COLUMNS) if c not in (reader.fieldnames or [])]
    if missing:
        raise CalibrationError(
            f'samples file "{path}" lacks the columns {missing}; a CSV needs one column per '
            f"joint ({', '.join(robot.joint_names)}) and {', '.join(POSE_COLUMNS)}"
        )
    Q, poses = [], []
    for k, row in enumerate(reader, 2):
        try:
            Q.append([float(row[n]) for n in robot.joint_names])
            v = [float(row[c]) for c in POSE_COLUMNS]
        except ValueError as exc:
            raise CalibrationError(f'samples file "{path}", line {k}: {exc}') from None
        poses.append(Transform.from_xyz_quat(v[:3], v[3:], to_frame="camera", from_frame="target"))
    return HandEyeSamples.from_poses(np.array(Q), poses)


def cmd_calibrate(args: argparse.Namespace) -> int:
    """``kinechain calibrate``: the mount, its 1-sigma, the residuals and the URDF joint."""
    from kinechain.calibration.hand_eye import calibrate_hand_eye
    from kinechain.calibration.samples import CalibrationOptions

    robot = load_robot(args.robot, args)
    samples = read_samples(args.samples, robot)
    setup = "eye_to_hand" if args.eye_to_hand else "eye_in_hand"
    options = CalibrationOptions(joint_noise=args.joint_noise)
    result = calibrate_hand_eye(robot, samples, link=args.sensor_link, setup=setup, options=options)
    for line in result.warnings:
        say(f"warning: {line}")
    if args.json:
        doc = json.loads(result.to_json())
        doc["urdf_joint"] = result.to_urdf_joint()
        print_json(doc)
        return EXIT_OK
    T, s = result.transform, result.sigma
    print(f"{T.name}: xyz [m] {_row(T.translation, 6)}  rpy [rad] {_row(T.rpy(), 6)}")
    print(f"target {result.target.name}: xyz [m] {_row(result.target.translation, 6)}")
    print(
        f"1-sigma: rotation [deg] {_row(np.degrees(s[:3]), 4)}  translation [mm] "
        f"{_row(1e3 * s[3:], 3)} (camera frame)"
    )
    unit = ("deg", "mm") if result.residual_kind == "pose" else ("px RMS", "px max")
    scale = (math.degrees(1.0), 1e3) if result.residual_kind == "pose" else (1.0, 1.0)
    print(f"{len(result.outliers)} samples, {int(result.outliers.sum())} outliers; start {result.start}, "
          f"axis ratio {result.axis_ratio:.3f}, round trip {result.round_trip_error:.1e} m")  # fmt: skip
    if result.joint_sigmas is not None:
        how = "estimated" if result.joint_noise_estimated else "given"
        print(f"joint noise [rad or m]: {result.sigmas[1]:.3g} ({how}); pixel noise "
              f"{result.sigmas[0]:.3g} px")  # fmt: skip
    for i, (a, b) in enumerate(result.residuals):
        flag = "  outlier" if result.outliers[i] else ""
        print(f"  sample {i}: {a * scale[0]:.4f} {unit[0]}, {b * scale[1]:.4f} {unit[1]}{flag}")
    print(result.to_urdf_joint())
    return EXIT_OK


def _row(v: Any, digits: int) -> str:
    return "(" + ", ".join(f"{float(x):.{digits}f}" for x in v) + ")"


def add_calibration_commands(subparsers: Any, common: argparse.ArgumentParser) -> None:
    """Register ``calibrate``."""
    p = add_robot_command(
        subparsers, "calibrate", "hand-eye calibration: the camera's mount with its 1-sigma", common
    )
    p.add_argument(
        "--samples", required=True, metavar="FILE.json|FILE.csv",
        help="one configuration and one T_camera_target (or the board's pixels) per sample",
    )  # fmt: skip
    p.add_argument(
        "--sensor-link", required=True, metavar="LINK",
        help="the link the camera is on (with --eye-to-hand: the link carrying the target)",
    )  # fmt: skip
    add_flag(p, "--eye-to-hand", "the camera is fixed in the base frame, the target on the link")
    p.add_argument(
        "--joint-noise", type=sigma, metavar="S",
        help="pixel samples: the joint readings' noise, one sigma [rad or m] (default: "
        "estimated from the samples; 0: exact readings)",
    )  # fmt: skip
    add_json(p, "the calibration (covariance, residuals, outliers, the URDF joint)")
    p.set_defaults(func=cmd_calibrate)


def cmd_log_diagnose(args: argparse.Namespace) -> int:
    """``kinechain log diagnose``: a stale lookup or a drifted calibration, with the evidence."""
    from kinechain.logs.diagnosis import diagnose_log
    from kinechain.logs.states import LogTopics
    from kinechain.sensing.lookup import find_sensor

    robot = load_robot(args.robot, args)
    if args.sensor not in robot.sensors:
        find_sensor(robot, args.sensor)  # SensorError with suggestions
    topics = LogTopics(args.joint_topic, args.base_topic, args.odom_frame, args.base_child_frame)
    found = diagnose_log(
        args.log, robot, sensor=args.sensor, detections=args.detections, topics=topics,
        lookup_delay=args.lookup_delay, target=args.target, reference=args.reference,
    )  # fmt: skip
    fits = {
        name: {"values": dict(f.values), "rms_m": f.rms_m, "bic": f.bic, "parameters": f.parameters}
        for name, f in found.fits.items()
    }
    if args.json:
        print_json({"verdict": found.verdict, "explanation": found.explanation, "fits": fits,
                    "detections": len(found.gaps), "gap_s": [float(np.min(found.gaps)),
                                                              float(np.max(found.gaps))]})  # fmt: skip
        return EXIT_OK
    print(f"{found.verdict}: {found.explanation}")
    print(
        f"{len(found.gaps)} detections, lookup gap {1e3 * found.gaps.min():.1f} to {1e3 * found.gaps.max():.1f} ms"
    )
    for name, f in found.fits.items():
        print(
            f"  {name:20s} RMS {1e3 * f.rms_m:8.3f} mm  BIC {f.bic:10.1f}  ({f.parameters} parameters)"
        )
    return EXIT_OK


def add_log_diagnose(log_subparsers: Any, common: argparse.ArgumentParser) -> None:
    """Register ``log diagnose`` under ``log``."""
    d = add_command(
        log_subparsers, "diagnose",
        "a static object's detections: stale lookup (motion x gap) or drifted calibration?", common,
    )  # fmt: skip
    d.add_argument("log", metavar="LOG.mcap", help="the MCAP log")
    d.add_argument("--robot", required=True, help="registry robot or URDF path")
    d.add_argument("--sensor", required=True, help="the sensor the detections come from")
    d.add_argument(
        "--detections",
        required=True,
        metavar="TOPIC",
        help="PointStamped topic of the static object",
    )
    d.add_argument("--joint-topic", default="/joint_states", help="JointState topic")
    d.add_argument("--base-topic", help="/tf or an Odometry topic for a moving base")
    d.add_argument("--odom-frame", default="odom", help="outer frame of the base pose")
    d.add_argument("--base-child-frame", help="child_frame_id of the base (default: base frame)")
    d.add_argument(
        "--target",
        help="the frame the object is static in (default: odom with a base topic, else the base frame)",
    )
    d.add_argument(
        "--lookup-delay", type=finite, metavar="SECONDS",
        help="the lookups lag each header.stamp by this (default: each message's log time is its lookup's stamp)",
    )  # fmt: skip
    d.add_argument(
        "--reference",
        type=vector(3, "X,Y,Z"),
        metavar="X,Y,Z",
        help="the object's known position in --target [m]",
    )
    add_json(d, "the verdict and every model's fit")
    d.set_defaults(func=cmd_log_diagnose)
