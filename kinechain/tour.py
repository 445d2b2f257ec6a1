"""``kinechain tour``: the README's main job, one printed step after another.

"The source document" is :data:`SOURCE_DOCUMENT`: section 4.4 of the book this project
follows, on SE(3) transforms and homogeneous coordinates; the tour prints every number of its
worked example, so it needs no copy of the book. Each step is a function ``(ctx) -> None``
in :data:`STEPS`; later features add steps. ``ctx`` is a plain dict the steps share (the
robot, the joints, ...).
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from kinechain.errors import KinechainError, OutputPathError
from kinechain.transform import Transform

__all__ = [
    "SOURCE_DOCUMENT",
    "STEPS",
    "STEP_TITLES",
    "TOUR_CHECK_FAILED",
    "TOUR_OK",
    "TOUR_STEP_FAILED",
    "run_tour",
    "three_link_exercise",
    "worked_example",
]

#: The document the tour's worked example and exercise come from.
SOURCE_DOCUMENT = (
    'section 4.4, "A Rigid Body, Indifferent to Your Coordinate Choices" (SE(3) transforms '
    "and homogeneous coordinates); the README tells the example in full"
)

#: The source document's worked example [m].
CAMERA_POINT_M = (0.30, 0.10, 0.20)
WRIST_FROM_CAMERA_M = (0.5, 0.0, 0.25)
BASE_FROM_WRIST_M = (0.0, 0.0, 1.0)

#: The tour's configuration of its default arm [rad].
TOUR_JOINTS = {  # the wrist camera looks down at a table in front of the arm
    "shoulder_pan_joint": 0.81,
    "shoulder_lift_joint": -1.29,
    "elbow_joint": 1.31,
    "wrist_1_joint": -1.17,
    "wrist_2_joint": -1.33,
    "wrist_3_joint": 0.28,
}

#: The tour's wrist-camera detection: the mug of the source document [m], optical frame.
TOUR_DETECTION_M = (0.12, -0.05, 0.31)


def _fmt(v: Any) -> str:
    return "(" + ", ".join(f"{x:.3f}" for x in np.asarray(v, float).ravel()) + ")"


def worked_example() -> dict[str, Any]:
    """The worked example with labelled transforms: returns every intermediate value."""
    T_base_wrist = Transform(np.eye(3), BASE_FROM_WRIST_M, to_frame="base", from_frame="wrist")
    T_wrist_camera = Transform(
        np.eye(3), WRIST_FROM_CAMERA_M, to_frame="wrist", from_frame="camera"
    )
    T_base_camera = T_base_wrist @ T_wrist_camera
    p_camera = np.array(CAMERA_POINT_M)
    p_wrist = T_wrist_camera.apply(p_camera, frame="camera")
    p_base = T_base_camera.apply(p_camera, frame="camera")
    p_round = T_base_camera.inverse().apply(p_base, frame="base")
    return {
        "T_base_wrist": T_base_wrist,
        "T_wrist_camera": T_wrist_camera,
        "T_base_camera": T_base_camera,
        "p_camera": p_camera,
        "p_wrist": p_wrist,
        "p_base": p_base,
        "p_round_trip": p_round,
        "round_trip_error": T_base_camera.round_trip_error(p_camera),
        "identity_error": T_base_camera.identity_error(),
    }


def three_link_exercise() -> dict[str, Any]:
    """The source document's exercise: world -> shoulder -> elbow -> gripper."""
    T_world_shoulder = Transform(np.eye(3), (0, 0, 1), to_frame="world", from_frame="shoulder")
    T_shoulder_elbow = Transform.from_xyz_rpy(
        (0.4, 0, 0), (0, 0, np.pi / 4), to_frame="shoulder", from_frame="elbow"
    )
    T_elbow_gripper = Transform(np.eye(3), (0.3, 0, 0), to_frame="elbow", from_frame="gripper")
    T_world_gripper = T_world_shoulder @ T_shoulder_elbow @ T_elbow_gripper
    return {
        "T_world_gripper": T_world_gripper,
        "gripper_position": np.array(T_world_gripper.translation),
        "identity_error": T_world_gripper.identity_error(),
    }


# ------------------------------------------------------------------------ steps
def _step_worked_example(ctx: dict[str, Any]) -> None:
    r = worked_example()
    print("1. The source document's worked example (labelled transforms, metres); the source")
    print(f"   document: {SOURCE_DOCUMENT}")
    print(f"   p_camera                      = {_fmt(r['p_camera'])}")
    print(f"   T_wrist_camera  translation   = {_fmt(r['T_wrist_camera'].translation)}")
    print(f"   T_base_wrist    translation   = {_fmt(r['T_base_wrist'].translation)}")
    print(f"   p_wrist = T_wrist_camera @ p_camera            = {_fmt(r['p_wrist'])}")
    print(f"   T_base_camera = T_base_wrist @ T_wrist_camera  -> p_base = {_fmt(r['p_base'])}")
    print(f"   round trip T_base_camera^-1 @ p_base            = {_fmt(r['p_round_trip'])}")
    print(
        f"   round-trip error {r['round_trip_error']:.1e} m, ||T T^-1 - I||_F = {r['identity_error']:.1e}"
    )
    try:
        r["T_wrist_camera"] @ r["T_base_wrist"]
    except Exception as exc:  # FrameMismatchError, shown on purpose
        print(f"   the wrong order is refused: {type(exc).__name__}: {exc}")
    x = three_link_exercise()
    print(
        f"   exercise: gripper in world = {_fmt(x['gripper_position'])}, "
        f"||T T^-1 - I||_F = {x['identity_error']:.1e}"
    )


def _joint_lines(robot: Any, joints: dict[str, float]) -> list[str]:
    """The joint values used [rad or m], ``*`` marking those not given (neutral)."""
    values = dict(zip(robot.joint_names, robot.values(joints).tolist()))
    w = max((len(n) for n in values), default=0)
    out = []
    for name, v in values.items():
        unit = "m" if robot.joints[name].type == "prismatic" else "rad"
        mark = "" if name in joints else "  * neutral (not given)"
        out.append(f"     {name:<{w}}  {v:+.4f} {unit}{mark}")
    return out


def _step_robot_fk(ctx: dict[str, Any]) -> None:
    robot = ctx["robot"]
    joints = dict(TOUR_JOINTS) if ctx["robot_name"] == "ur5_camera" else {}
    ctx["joints"] = joints
    poses = robot.fk(joints)
    print()
    print(
        f"2. {robot.name}: {robot.dof} joints, {len(robot.link_names)} links; poses "
        f"T_{robot.base_frame}_<frame> in its base frame {robot.base_frame!r} [m]"
    )
    print("   joint values used:")
    for line in _joint_lines(robot, joints):
        print(line)
    shown = [
        n
        for n in ("shoulder_link", "forearm_link", "wrist_3_link", "tool0", "camera_link")
        if n in poses
    ] or list(robot.link_names[-4:])
    for name in shown + list(robot.sensors):
        T = poses[name]
        print(
            f"   T_{robot.base_frame}_{name:<14} xyz {_fmt(T.translation)}  "
            f"quat_xyzw {_fmt(T.quaternion_xyzw())}"
        )


def _step_oracle(ctx: dict[str, Any]) -> None:
    from kinechain.verify.check import check

    report = check(ctx["robot"], samples=20, seed=0)
    print()
    print(
        f"3. Independent oracle (URDF parsed by hand, plain 4x4 products) vs Pinocchio, "
        f"{report.samples} configurations"
    )
    print(
        f"   max translation error {report.max_translation_error:.1e} m, max rotation error "
        f"{report.max_rotation_error:.1e} rad -> {'PASS' if report.passed else 'FAIL'} "
        f"(tolerance 1e-9)"
    )
    if not report.passed:
        ctx["failed"] = True
        ctx["why"] = (
            f"Pinocchio and the oracle disagree by up to {report.max_translation_error:.1e} m "
            f"and {report.max_rotation_error:.1e} rad (tolerance 1e-9; "
            f"`kinechain check {ctx['robot_name']}` names the link)"
        )


def _step_resolve(ctx: dict[str, Any]) -> None:
    from kinechain.sensing.noise import Noise
    from kinechain.sensing.resolve import resolve

    robot = ctx["robot"]
    print()
    if not robot.sensors:
        print(f"4. {robot.name} declares no sensor; skipping the detection step")
        return
    sensor = next(iter(robot.sensors))
    state = robot.at(ctx["joints"])
    res = resolve(state, TOUR_DETECTION_M, sensor=sensor, noise=Noise(joint_sigma=0.002))
    ctx["detection_sensor"], ctx["detection"] = sensor, res
    sigma = np.sqrt(np.diag(res.covariance))
    print(f"4. The mug seen by {sensor} at {_fmt(TOUR_DETECTION_M)} m (optical frame: z forward,")
    where = "the base frame " if res.frame == robot.base_frame else "frame "
    print(f"   x right, y down) is at {_fmt(res.points)} m in {where}{res.frame!r}")
    print("   (at the joint values of step 2)")
    print(
        f"   round-trip error epsilon = {res.round_trip_error:.1e} m -> "
        f"{'trusted' if res.trusted else 'NOT trusted'} (tolerance 1e-6 m)"
    )
    print(f"   with 2 mrad of joint noise its 1-sigma is {_fmt(sigma * 1000)} mm")
    if not res.trusted:
        ctx["failed"] = True
        ctx["why"] = f"the detection is not trusted (epsilon {res.round_trip_error:.1e} m)"


def _step_snapshot(ctx: dict[str, Any]) -> None:
    from kinechain.snapshots.ghost import wrong_order_ghost
    from kinechain.snapshots.page import snapshot

    robot, joints = ctx["robot"], ctx["joints"]
    state = robot.at(joints)
    path = Path(ctx["out_dir"]) / "kinechain-tour.html"
    kwargs: dict[str, Any] = {}
    if "detection" in ctx:
        res, sensor = ctx["detection"], ctx["detection_sensor"]
        kwargs = {
            "points": res,
            "ghost": wrong_order_ghost(state, sensor, np.array(TOUR_DETECTION_M)),
        }
    frames = [f for f in ("tool0", "camera_link") if f in robot.frame_names]
    # collision meshes: meshcat 0.3.2 drops parts of the UR5's visual .dae meshes
    snap = snapshot(state, path, frames=frames, meshes="collision", **kwargs)
    print()
    print(
        f"5. Snapshot (open it in any browser, no server): {snap.path} "
        f"({snap.size_bytes / 1e6:.1f} MB, {snap.meshes} meshes, {snap.seconds:.2f} s)"
    )
    if "ghost" in kwargs:
        miss = float(np.linalg.norm(kwargs["ghost"] - res.points))
        print(
            f"   red: the same mug composed in the wrong order, {miss:.3f} m away from the cyan one"
        )


STEPS: list[Callable[[dict[str, Any]], None]] = [
    _step_worked_example,
    _step_robot_fk,
    _step_oracle,
    _step_resolve,
    _step_snapshot,
]

#: What a failure calls each step (a step added without a title is named by its function).
STEP_TITLES = {
    "_step_worked_example": "the worked example",
    "_step_robot_fk": "the robot's forward kinematics",
    "_step_oracle": "the oracle check",
    "_step_resolve": "the detection",
    "_step_snapshot": "the snapshot page",
}

#: Exit codes of the tour: every check passed, a check failed, a step raised on bad input.
TOUR_OK, TOUR_CHECK_FAILED, TOUR_STEP_FAILED = 0, 1, 2


def _title(number: int, step: Callable[[dict[str, Any]], None]) -> str:
    name = getattr(step, "__name__", repr(step))
    return f"step {number} ({STEP_TITLES.get(name, name)})"


def _say(line: str) -> None:
    """One line on stderr, after the tour's own output on stdout."""
    sys.stdout.flush()
    print(line, file=sys.stderr, flush=True)


def run_tour(out_dir: str | Path = ".", robot_name: str | None = None) -> int:
    """Run every step of the tour; returns the CLI exit code: :data:`TOUR_OK` when every
    step ran and every check passed, :data:`TOUR_CHECK_FAILED` when a check failed (the
    oracle disagreeing with Pinocchio, an untrusted detection; the tour goes on, then names
    the failed steps on stderr), :data:`TOUR_STEP_FAILED` when a step raised a
    :class:`~kinechain.errors.KinechainError` or an ``OSError`` (the tour stops there and
    names the step, with the error, in one line on stderr).

    ``out_dir`` (created when missing) receives ``kinechain-tour.html``; ``robot_name``
    defaults to the registry's default robot (``ur5_camera``, base frame ``world``).
    """
    from kinechain.loading import load
    from kinechain.robot.registry import DEFAULT_ROBOT

    name = DEFAULT_ROBOT if robot_name is None else robot_name
    ctx: dict[str, Any] = {
        "robot_name": name,
        "robot": load(name),  # a bad name fails before the tour prints anything
        "out_dir": Path(out_dir),
        "failed": False,
    }
    ctx["out_dir"].mkdir(parents=True, exist_ok=True)  # a missing --out-dir is created
    failed = []
    for number, step in enumerate(STEPS, 1):
        ctx["failed"] = False
        try:
            step(ctx)
        except (KinechainError, OSError) as exc:
            _say(f"kinechain tour: error: {_title(number, step)} failed: {_words(exc)}")
            return TOUR_STEP_FAILED
        if ctx["failed"]:
            failed.append(f"{_title(number, step)}: {ctx.get('why', 'its check failed')}")
    for line in failed:
        _say(f"kinechain tour: FAILED {line}")
    return TOUR_CHECK_FAILED if failed else TOUR_OK


def _words(exc: Exception) -> str:
    """A step's error in the CLI's words (flags, not Python keywords; an output path
    named with ``--out-dir``)."""
    from kinechain.cli.errors import cli_message, os_message

    if isinstance(exc, KinechainError):
        text = cli_message(str(exc), "tour")
        return f"--out-dir: {text}" if isinstance(exc, OutputPathError) else text
    return os_message(exc, None)  # type: ignore[arg-type]
