"""Building the Pinocchio model of a validated URDF.

The URDF was read and validated by :mod:`kinechain.urdf.reader`; here it is checked
for what Pinocchio would model differently from the URDF (a clear error, not a wrong
pose), then built with Pinocchio *without* its mimic option: Pinocchio then treats
mimic joints as ordinary joints and kinechain derives their values itself, which
presents the URDF's semantics for every mimic relation (and works on Pinocchio
versions without mimic support). Pinocchio's planar joint ignores the URDF axis, so each
planar joint's frame is turned to the URDF's plane once the model is built
(:mod:`kinechain.layout.planar`). Whatever Pinocchio prints goes into the error
message, never to the user's terminal.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator

import pinocchio as pin

from kinechain.constants import MAX_MAGNITUDE
from kinechain.errors import RobotLoadError, URDFError
from kinechain.layout.joint_types import SUPPORTED_JOINT_TYPES, value_names
from kinechain.layout.planar import orient_planar_joints
from kinechain.urdf.reader import UrdfRobot

__all__ = ["captured_stderr", "check_for_pinocchio", "build_model", "RESERVED_NAMES"]

#: Names Pinocchio reserves for its own root joint and frame.
RESERVED_NAMES = ("universe",)


@contextlib.contextmanager
def captured_stderr() -> Iterator[list[str]]:
    """Redirect the process's file descriptor 2 (C++ ``std::cerr`` too) into a buffer.

    Yields a list that holds, after the block, one string: what was written to fd 2.
    """
    out: list[str] = []
    try:
        saved = os.dup(2)
    except OSError:  # pragma: no cover - no fd 2
        yield out
        return
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield out
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            out.append(tmp.read().decode("utf-8", "replace"))


def check_for_pinocchio(urdf: UrdfRobot) -> None:
    """Refuse what Pinocchio would model differently from the URDF (:class:`URDFError`):
    unsupported joint types, names Pinocchio reserves, a planar joint's coordinate name
    that another joint has, origins beyond ``MAX_MAGNITUDE``."""
    names = set(urdf.joint_names)
    for j in urdf.joints:
        where = f'{urdf.source}:{j.line}: joint "{j.name}"'
        if j.type not in SUPPORTED_JOINT_TYPES:
            raise URDFError(
                f"{where}: kinechain's Robot does not support {j.type} joints inside a URDF (a "
                "floating joint's value is a 6-D pose, not joint values); for a free-flying "
                "root, remove the joint and load with floating_base=True (its pose is then "
                f"base_pose); supported: {', '.join(SUPPORTED_JOINT_TYPES)}"
            )
        taken = names.intersection(value_names(j.name, j.type)) if j.type == "planar" else ()
        if taken:
            raise URDFError(
                f'{where}: the planar joint\'s coordinate "{sorted(taken)[0]}" is also the name of '
                "another joint; rename one of them"
            )
        if j.name in RESERVED_NAMES:
            raise URDFError(
                f"{where}: the name is reserved by Pinocchio for its root; rename the joint"
            )
        if max(map(abs, j.xyz)) > MAX_MAGNITUDE:
            raise URDFError(
                f"{where}: origin xyz {list(j.xyz)} is beyond MAX_MAGNITUDE = {MAX_MAGNITUDE:g} m "
                "(forward kinematics would overflow float64)"
            )
    for link in urdf.links:
        if link.name in RESERVED_NAMES:
            raise URDFError(
                f'{urdf.source}:{link.line}: link "{link.name}": the name is reserved by Pinocchio '
                "for its root frame; rename the link"
            )


def root_joint_name(urdf: UrdfRobot) -> str:
    """A name for the free-flyer root joint that no URDF joint has."""
    taken = set(urdf.joint_names)
    root = next((n for n in ("root_joint", "kinechain_root_joint") if n not in taken), None)
    return root if root is not None else "kinechain_root_joint_" + str(len(taken))


def build_model(urdf: UrdfRobot, floating_base: bool) -> pin.Model:
    """The ``pinocchio.Model`` of ``urdf`` (a free-flyer root joint when ``floating_base``).

    Raises :class:`URDFError` (see :func:`check_for_pinocchio`) and
    :class:`RobotLoadError` when Pinocchio cannot build it (its own message included).
    """
    check_for_pinocchio(urdf)
    with captured_stderr() as err:
        try:
            if floating_base:
                root = root_joint_name(urdf)
                model = pin.buildModelFromXML(urdf.text, pin.JointModelFreeFlyer(), root)
            else:
                model = pin.buildModelFromXML(urdf.text)
        except (RuntimeError, ValueError) as exc:
            failure: Exception | None = exc
        else:
            failure = None
    if failure is not None:
        detail = (err[0].strip() + " ") if err and err[0].strip() else ""
        raise RobotLoadError(f"{urdf.source}: Pinocchio cannot build this URDF: {detail}{failure}")
    orient_planar_joints(model, ((j.name, j.axis) for j in urdf.joints if j.type == "planar"))
    return model
