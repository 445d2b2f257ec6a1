"""``kinechain robots ROBOT``: one robot inspected: its joints (types, limits, units, mimic
relations), the order ``--joints`` takes, frames, sensors with their intrinsics, named
states, base frame, floating base, DOF, and the files it came from.

Units: joint values and limits are [rad] for revolute and continuous joints and [m] for
prismatic ones; a sensor's ``T_parent_sensor`` is [m] with roll, pitch, yaw [rad] (URDF's
fixed-axis convention) and quaternion ``(x, y, z, w)``; intrinsics are [px].
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

__all__ = ["print_robot", "robot_json"]

#: The unit of each URDF joint type's value(s).
JOINT_UNITS = {
    "revolute": "rad",
    "continuous": "rad",
    "prismatic": "m",
    "planar": "m, m, rad",
    "floating": "m, quaternion",
}


def _bound(x: float) -> float | None:
    """A limit for JSON: ``None`` where there is none (``-inf`` / ``inf``)."""
    return float(x) if math.isfinite(x) else None


def _value_unit(robot: Any, name: str) -> str:
    """The unit of one entry of ``robot.joint_names`` (a planar coordinate included)."""
    slot = robot.layout.joints.get(name)
    return "m" if slot is not None and slot.type == "prismatic" else "rad"


def _files(robot: Any, given: str | None) -> dict[str, str | None]:
    """Where the robot came from: its URDF (the file ``given`` on the command line for a
    xacro file, whose expansion is text), its SRDF and (registry robots declaring sensors)
    the sensors file; ``None`` for what it has not."""
    from kinechain.robot.registry import kinechain_robots_dir

    entry = robot.source.entry
    srdf = getattr(robot.source.srdf, "source", None)
    sensors = None
    if entry is not None and entry.sensors:
        sensors = str(kinechain_robots_dir() / "sensors.json")
    urdf = str(entry.urdf) if entry is not None else robot.source.urdf.source
    if entry is None and urdf.startswith("<") and given is not None:
        urdf = given  # expanded xacro: the file it was expanded from
    return {"urdf": urdf, "srdf": None if srdf is None else str(srdf), "sensors": sensors}


def _joint_rows(robot: Any) -> list[dict[str, Any]]:
    """Every moving URDF joint: type, limits and unit, mimic relation, parent and child."""
    links = {j.name: (j.parent, j.child) for j in robot.source.urdf.joints}
    rows = []
    for name, info in robot.joints.items():
        mimic = None
        if info.mimic is not None:
            leader, multiplier, offset = info.mimic
            mimic = {"joint": leader, "multiplier": multiplier, "offset": offset}
        # a planar joint's coordinate moves that joint's child
        parent, child = links.get(info.planar or name, (None, None))
        rows.append(
            {
                "name": name,
                "type": info.type,
                "unit": JOINT_UNITS.get(info.type, ""),
                "lower": _bound(info.lower),
                "upper": _bound(info.upper),
                "mimic": mimic,
                "parent": parent,
                "child": child,
            }
        )
    return rows


def _sensor_row(sensor: Any) -> dict[str, Any]:
    T = sensor.T_parent_sensor
    intrinsics = sensor.intrinsics
    return {
        "name": sensor.name,
        "parent": sensor.parent,
        "xyz": [float(x) for x in T.translation],
        "rpy": [float(x) + 0.0 for x in T.rpy()],  # + 0.0: no -0
        "quaternion_xyzw": [float(x) for x in T.quaternion_xyzw()],
        "max_range": sensor.max_range,
        "intrinsics": None if intrinsics is None else _intrinsics(intrinsics),
    }


def _intrinsics(intrinsics: Any) -> dict[str, Any]:
    """Every field of the camera model (``fx`` ... [px], the lens model and coefficients)."""
    out = {}
    for f in dataclasses.fields(intrinsics):
        value = getattr(intrinsics, f.name)
        out[f.name] = list(value) if isinstance(value, tuple) else value
    return out


def robot_json(robot: Any, given: str | None = None) -> dict[str, Any]:
    """The inspection of ``robot`` as plain JSON values (see the module docstring);
    ``given``: the robot as named on the command line."""
    entry = robot.source.entry
    frames = [{"name": f.name, "kind": f.kind} for f in robot.layout.frames]
    return {
        "name": robot.name,
        "source": entry.source if entry is not None else "file",
        "description": entry.description if entry is not None else None,
        "base_frame": robot.base_frame,
        "floating_base": robot.layout.floating_base,
        "dof": robot.dof,
        "joint_names": [
            {"name": n, "unit": _value_unit(robot, n), "neutral": v}
            for n, v in zip(robot.joint_names, robot.values().tolist())
        ],
        "joints": _joint_rows(robot),
        "frames": frames,
        "sensors": [_sensor_row(s) for s in robot.sensors.values()],
        "named_configurations": {k: dict(v) for k, v in robot.named_configurations.items()},
        "files": _files(robot, given),
        "warnings": len(robot.warnings),
    }


def _limits_text(row: dict[str, Any]) -> str:
    if row["type"] not in ("revolute", "prismatic", "continuous"):
        return "-"
    lo, hi = row["lower"], row["upper"]
    if lo is None and hi is None:
        return f"unlimited [{row['unit']}]"
    return f"[{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}] [{row['unit']}]"


def _joint_lines(info: dict[str, Any]) -> list[str]:
    rows = info["joints"]
    out = [f"joints ({len(rows)} moving; limits [rad] or [m]):"]
    w = max([len(r["name"]) for r in rows] + [4])
    t = max([len(r["type"]) for r in rows] + [4])
    for r in rows:
        m = r["mimic"]
        mimic = ""
        if m:
            sign = "-" if m["offset"] < 0 else "+"
            mimic = (
                f"  mimics {m['joint']}: {m['multiplier']:g} * {m['joint']} {sign} "
                f"{abs(m['offset']):g}"
            )
        out.append(
            f"  {r['name']:<{w}}  {r['type']:<{t}}  {_limits_text(r)}  "
            f"{r['parent']} -> {r['child']}{mimic}"
        )
    order = ", ".join(f"{j['name']} [{j['unit']}]" for j in info["joint_names"])
    out.append(f"--joints order ({len(info['joint_names'])} values): {order or '(none)'}")
    return out


def _sensor_lines(info: dict[str, Any]) -> list[str]:
    out = [f"sensors ({len(info['sensors'])}):"]
    for s in info["sensors"]:
        xyz = ", ".join(f"{x:g}" for x in s["xyz"])
        rpy = ", ".join(f"{x:.6g}" for x in s["rpy"])
        rng = "" if s["max_range"] is None else f", max_range {s['max_range']:g} m"
        out.append(f"  {s['name']} on {s['parent']}: xyz ({xyz}) m, rpy ({rpy}) rad{rng}")
        k = s["intrinsics"]
        if k is not None:
            lens = ", ".join(f"{d:g}" for d in k["distortion"]) or "none"
            out.append(
                f"    camera: fx {k['fx']:g}, fy {k['fy']:g}, cx {k['cx']:g}, cy {k['cy']:g}, "
                f"skew {k['skew']:g} [px]; image {k['width']} x {k['height']} px; "
                f"{k['distortion_model']} distortion ({lens})"
            )
    return out


def print_robot(info: dict[str, Any]) -> None:
    """The text form of :func:`robot_json`'s ``info``."""
    print(
        f"{info['name']} ({info['source']}){': ' + info['description'] if info['description'] else ''}"
    )
    print(
        f"base frame {info['base_frame']}; floating base {'yes' if info['floating_base'] else 'no'}; "
        f"{info['dof']} DOF"
    )
    for what, path in info["files"].items():
        print(f"  {what + ' file':<13} {path or '(none)'}")
    for line in _joint_lines(info) + _sensor_lines(info):
        print(line)
    frames = info["frames"]
    print(f"frames ({len(frames)}): " + ", ".join(f"{f['name']} ({f['kind']})" for f in frames))
    states = info["named_configurations"]
    print(f"named configurations ({len(states)}; --config NAME):")
    for name, joints in states.items():
        print(f"  {name}: " + ", ".join(f"{j}={v:g}" for j, v in joints.items()))
