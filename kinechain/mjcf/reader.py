"""Reading an MJCF (MuJoCo XML) model into kinechain's validated URDF description.

:func:`read_mjcf` reads the ``<mujoco>`` document (includes spliced in:
:mod:`kinechain.mjcf.xml_tree`), its ``<compiler>``, default classes and mesh assets, walks
``<worldbody>`` with MuJoCo's kinematics (:mod:`kinechain.mjcf.bodies`), turns linear
joint equalities into mimic joints (:mod:`kinechain.mjcf.equality`), writes the result as
URDF text (:mod:`kinechain.mjcf.urdf_text`) and validates that text with
:func:`kinechain.urdf.reader.read_urdf`. Pinocchio's model is then built from this reading,
never by Pinocchio's own MJCF parser, which misplaces many MJCF models.

The robot's frames are MuJoCo's: every body (a link of its name), every site (a link on a
fixed joint), and every camera (a sensor, optical frame); joint values are MuJoCo's
``qpos`` of each hinge [rad] and slide [m]. A body directly under ``<worldbody>`` with a free
joint, alone there, is the floating base's root link (its pose is ``base_pose``, MuJoCo's
``qpos[0:7]``); otherwise the root link is ``world``. A scene is read as its robot: loose
objects (top-level free bodies with no other joint) are left out, and beside the one free
body with joints inside (then the floating base) so is jointless scenery, each named in a
warning (:func:`kinechain.mjcf.bodies.walk_worldbody`). ``T_world_body`` of
:meth:`Robot.fk` is then MuJoCo's ``xpos``/``xmat`` after ``mj_kinematics``.

Left out with no error: geoms, meshes, lights, actuators, sensors, tendons, contact,
keyframes (geoms become the links' visual and collision shapes where URDF can draw them).
A ball joint is three continuous joints ``<name>__x``, ``__y``, ``__z`` (intrinsic x-y-z
angles in the body frame). Refused with the element and line
(:class:`~kinechain.errors.MJCFUnsupportedError`): a ball joint's range (a cone), free joints
inside the tree, a scene whose robot cannot be told, nonlinear joint
couplings, ``<replicate>``, ``<attach>``, ``<composite>``, ``<flexcomp>``.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from kinechain.errors import MJCFError, URDFError
from kinechain.mjcf.bodies import walk_worldbody
from kinechain.mjcf.defaults import Defaults
from kinechain.mjcf.equality import apply_equalities
from kinechain.mjcf.frames import compiler_of
from kinechain.mjcf.geoms import assets_of
from kinechain.mjcf.urdf_text import urdf_text
from kinechain.mjcf.xml_tree import Document, Element, read_document
from kinechain.urdf.document import UrdfRobot
from kinechain.urdf.reader import read_urdf

__all__ = ["MjcfReading", "read_mjcf"]

#: The URDF reader's warning for an unlimited prismatic joint, which an unlimited MJCF
#: slide joint is by design.
_UNLIMITED = "read as no position limit"


@dataclass(frozen=True)
class MjcfReading:
    """An MJCF model read: the validated URDF description (its ``text`` the translation),
    whether its root is a free body, the camera declarations (sensors.json style: name,
    parent, xyz [m], rpy [rad], convention, intrinsics), the reading's warnings, and the
    files read (the model, then its includes)."""

    urdf: UrdfRobot
    floating_base: bool
    sensors: tuple[dict[str, Any], ...]
    warnings: tuple[str, ...]
    files: tuple[str, ...]


def _model_name(doc: Document) -> str:
    name = doc.root.attrib.get("model")
    if name:
        return name
    return Path(doc.source).stem if doc.source != "<string>" else "mjcf"


def _worldbody(root: Element) -> Element:
    """All ``<worldbody>`` s of the document as one (includes may add several)."""
    found = root.all("worldbody")
    merged = Element("worldbody", {}, found[0].file if found else root.file, 0)
    merged.line = found[0].line if found else root.line
    for w in found:
        merged.children.extend(w.children)
    return merged


def read_mjcf(source: str | os.PathLike[str], roots: tuple[Path, ...] = ()) -> MjcfReading:
    """Read the MJCF model at ``source`` (a path, or XML text starting with ``<``);
    ``<include>`` s may read inside its folder and inside ``roots``.

    Raises:
        MJCFError: malformed XML or numbers, a missing default class or joint, an include
            outside the model's folder (file, line and element named).
        MJCFUnsupportedError: a valid model kinechain cannot represent (see the module
            docstring); an :class:`MJCFError`.
    """
    doc = read_document(source, roots)
    compiler = compiler_of(doc.root)
    defaults = Defaults(doc.root)
    assets = assets_of(doc.root, compiler, defaults, doc.folder)
    pieces, joints = walk_worldbody(_worldbody(doc.root), compiler, defaults, assets)
    apply_equalities(doc.root, defaults, joints, pieces.warnings)
    text = urdf_text(_model_name(doc), pieces)
    urdf = _validated(doc, text)
    return MjcfReading(
        urdf=urdf,
        floating_base=pieces.floating,
        sensors=tuple(pieces.cameras),
        warnings=tuple(pieces.warnings),
        files=doc.files,
    )


def _validated(doc: Document, text: str) -> UrdfRobot:
    """The URDF reader's validation of the translation (its messages name the MJCF file);
    its warning for unlimited slide joints, which MJCF means, left out; its ``source`` the
    MJCF file (or ``"<string>"``), the file the robot was read from."""
    label = f"{doc.source} (as URDF)"
    try:
        urdf = read_urdf(text, name=label)
    except URDFError as exc:
        raise MJCFError(str(exc)) from None
    kept = tuple(w for w in urdf.warnings if _UNLIMITED not in w)
    return dataclasses.replace(urdf, source=doc.source, warnings=kept)
