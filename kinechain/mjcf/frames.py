"""MJCF numbers, the ``<compiler>`` settings and the spatial frame of an element.

An element's frame is its ``pos`` [m] and one orientation: ``quat`` (w x y z, normalised),
``axisangle`` (axis normalised, angle), ``euler`` (three angles about the axes of the
compiler's ``eulerseq``: a lower-case letter rotates about the moving frame's axis, an
upper-case one about the parent's fixed axis), ``xyaxes`` (x, then y made orthogonal to
it; z = x cross y) or ``zaxis`` (the shortest rotation taking z onto it; a half-turn about
x for -z). Angles are degrees unless ``<compiler angle="radian">`` (``quat`` and ``fovy``
are never affected). Each frame is a 4x4 ``T_parent_element`` (numpy, float64), composed
with the ground's rotations (:mod:`kinechain.rotation`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kinechain.errors import MJCFError
from kinechain.mjcf.xml_tree import Element
from kinechain.rotation import rotation_from_quaternion

__all__ = [
    "ORIENTATIONS",
    "Compiler",
    "axis_rotation",
    "compiler_of",
    "element_frame",
    "numbers",
    "translation",
    "unit",
    "zaxis_rotation",
]

#: The attributes that give an orientation; at most one per element.
ORIENTATIONS = ("quat", "axisangle", "euler", "xyaxes", "zaxis")
#: A vector shorter than this has no direction (MuJoCo's ``mjMINVAL``) [dimensionless].
MIN_NORM = 1e-15


@dataclass(frozen=True)
class Compiler:
    """The ``<compiler>`` settings that change kinematics or where meshes are."""

    degrees: bool = True
    eulerseq: str = "xyz"
    autolimits: bool = True
    meshdir: str = ""

    def angle(self, value: float) -> float:
        """An angle of the file in radians."""
        return math.radians(value) if self.degrees else value


def compiler_of(root: Element) -> Compiler:
    """The settings of every ``<compiler>`` of the document, later ones overriding."""
    found: dict[str, str] = {}
    for element in root.all("compiler"):
        found.update(element.attrib)
        where = element.where()
        if found.get("angle", "degree") not in ("degree", "radian"):
            raise MJCFError(f'{where}: angle="{found["angle"]}"; MuJoCo reads degree or radian')
        seq = found.get("eulerseq", "xyz")
        if len(seq) != 3 or any(c not in "xyzXYZ" for c in seq):
            raise MJCFError(f'{where}: eulerseq="{seq}"; give three letters of xyzXYZ')
    meshdir = found.get("meshdir", found.get("assetdir", ""))
    return Compiler(
        degrees=found.get("angle", "degree") == "degree",
        eulerseq=found.get("eulerseq", "xyz"),
        autolimits=found.get("autolimits", "true") == "true",
        meshdir=meshdir,
    )


def numbers(element: Element, attrs: dict[str, str], name: str, count: int) -> np.ndarray:
    """The ``count`` finite numbers of attribute ``name`` (from ``attrs``, the element's
    attributes with its defaults), shape (count,); an MJCFError naming the element."""
    text = attrs[name]
    parts = text.split()
    try:
        values = np.array([float(p) for p in parts], dtype=float)
    except ValueError:
        raise MJCFError(f'{element.where()}: {name}="{text}" is not {count} numbers') from None
    if values.shape != (count,):
        raise MJCFError(f'{element.where()}: {name}="{text}": expected {count} numbers')
    if not np.all(np.isfinite(values)):
        raise MJCFError(f'{element.where()}: {name}="{text}" holds a non-finite number')
    return values


def unit(element: Element, v: np.ndarray, what: str) -> np.ndarray:
    """``v`` normalised; an MJCFError for a vector with no direction."""
    n = float(np.linalg.norm(v))
    if not n > MIN_NORM:
        raise MJCFError(f"{element.where()}: {what} {v.tolist()} has no direction")
    return v / n


def axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """The rotation by ``angle`` [rad] about the unit ``axis``, (3, 3), as a quaternion."""
    s = math.sin(angle / 2.0)
    return rotation_from_quaternion([axis[0] * s, axis[1] * s, axis[2] * s, math.cos(angle / 2.0)])


def zaxis_rotation(z: np.ndarray) -> np.ndarray:
    """The shortest rotation taking (0, 0, 1) onto the unit vector ``z``, (3, 3); for
    ``z`` opposite, the half-turn about x (MuJoCo's choice)."""
    axis = np.array([-z[1], z[0], 0.0])  # (0, 0, 1) x z
    s = float(np.linalg.norm(axis))
    if s < MIN_NORM:
        return np.eye(3) if z[2] > 0 else np.diag([1.0, -1.0, -1.0])
    return axis_rotation(axis / s, math.atan2(s, float(z[2])))


def _euler(element: Element, angles: np.ndarray, compiler: Compiler) -> np.ndarray:
    """The rotation of ``euler`` angles under ``compiler.eulerseq``."""
    R = np.eye(3)
    for letter, angle in zip(compiler.eulerseq, angles):
        e = np.zeros(3)
        e["xyz".index(letter.lower())] = 1.0
        step = axis_rotation(e, compiler.angle(float(angle)))
        R = R @ step if letter.islower() else step @ R
    return R


def _xyaxes(element: Element, v: np.ndarray) -> np.ndarray:
    """The rotation whose x and y columns are ``v[:3]``, ``v[3:]`` made orthonormal."""
    x = unit(element, v[:3], "xyaxes x")
    y = unit(element, v[3:] - x * float(x @ v[3:]), "xyaxes y (orthogonalised)")
    return np.column_stack([x, y, np.cross(x, y)])


def _rotation(element: Element, attrs: dict[str, str], compiler: Compiler) -> np.ndarray:
    """The rotation of the element's one orientation attribute (the identity if none)."""
    given = [a for a in ORIENTATIONS if a in attrs]
    if len(given) > 1:
        raise MJCFError(
            f"{element.where()}: {' and '.join(given)}: MuJoCo takes one orientation per element"
        )
    if not given:
        return np.eye(3)
    kind = given[0]
    if kind == "quat":
        w, x, y, z = numbers(element, attrs, "quat", 4)
        if not math.hypot(w, x, y, z) > MIN_NORM:
            raise MJCFError(f'{element.where()}: quat="{attrs["quat"]}" has no rotation')
        return rotation_from_quaternion([x, y, z, w])
    if kind == "axisangle":
        v = numbers(element, attrs, "axisangle", 4)
        return axis_rotation(unit(element, v[:3], "axisangle axis"), compiler.angle(v[3]))
    if kind == "euler":
        return _euler(element, numbers(element, attrs, "euler", 3), compiler)
    if kind == "xyaxes":
        return _xyaxes(element, numbers(element, attrs, "xyaxes", 6))
    return zaxis_rotation(unit(element, numbers(element, attrs, "zaxis", 3), "zaxis"))


def translation(p: np.ndarray) -> np.ndarray:
    """The 4x4 translation by ``p`` [m]."""
    T = np.eye(4)
    T[:3, 3] = p
    return T


def element_frame(element: Element, attrs: dict[str, str], compiler: Compiler) -> np.ndarray:
    """``T_parent_element`` (4, 4) of ``pos`` and the orientation in ``attrs``; with
    ``fromto`` (sites, geoms), the frame at the segment's middle with z along it, pointing
    from the ``to`` end to the ``from`` end (MuJoCo's choice)."""
    T = np.eye(4)
    if "fromto" in attrs:
        ft = numbers(element, attrs, "fromto", 6)
        d = ft[:3] - ft[3:]
        T[:3, 3] = (ft[:3] + ft[3:]) / 2.0
        if float(np.linalg.norm(d)) > MIN_NORM:
            T[:3, :3] = zaxis_rotation(d / np.linalg.norm(d))
        return T
    if "pos" in attrs:
        T[:3, 3] = numbers(element, attrs, "pos", 3)
    T[:3, :3] = _rotation(element, attrs, compiler)
    return T
