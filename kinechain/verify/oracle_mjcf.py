"""The oracle's own reading of MJCF (MuJoCo XML): MuJoCo's forward kinematics, by hand.

Part of the independent oracle (:mod:`kinechain.verify.oracle`). It shares no code with
kinechain's MJCF loader (:mod:`kinechain.mjcf`), which translates MJCF into URDF: here the
file is read with plain ElementTree, rotations are unit quaternions ``(w, x, y, z)``
multiplied as MuJoCo's engine does, and the poses are composed with MuJoCo's own
``mj_kinematics`` recurrence, body by body::

    xpos = xpos_parent + R(q_parent) pos        xquat = q_parent * quat
    for each joint (pos p, axis a, reference value ref, in the body frame):
        anchor = xpos + R(xquat) p
        slide:  xpos = xpos + R(xquat) a (value - ref)
        hinge:  xquat = xquat * quat(a, value - ref);  xpos = anchor - R(xquat) p
    site / camera: xpos + R(xquat) pos, xquat * quat

It imports nothing of kinechain but the ground's errors and constants. Names follow the
loader's documented rule (an unnamed body, joint, site or camera is ``<kind><id>`` by its
MuJoCo id; a name another frame holds gets ``_`` appended), and cameras are reported in the
optical convention (z forward, y down: MuJoCo's camera frame turned a half-turn about x).
Joint values are MuJoCo's ``qpos`` by joint name ([rad] hinge, [m] slide); a follower of a
linear joint equality is derived here from its polycoef; a free root body's pose is
``root_pose`` (``T_world_body``, (4, 4)).
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from kinechain.constants import MAX_URDF_BYTES
from kinechain.errors import MJCFError, MJCFUnsupportedError

__all__ = ["MjcfOracle", "is_mjcf", "parse_mjcf"]

_ORIENT = ("quat", "axisangle", "euler", "xyaxes", "zaxis")
_TINY = 1e-15
_MAX_INCLUDES = 64


# ----------------------------------------------------------------------- quaternions
def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


def _qrot(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``v`` rotated by the unit quaternion ``q``: ``q (0, v) q*``."""
    conj = np.array([q[0], -q[1], -q[2], -q[3]])
    return _qmul(_qmul(q, np.array([0.0, *v])), conj)[1:]


def _qaxis(axis: np.ndarray, angle: float) -> np.ndarray:
    a = axis / np.linalg.norm(axis)
    return np.array([math.cos(angle / 2), *(math.sin(angle / 2) * a)])


def _qmat(q: np.ndarray) -> np.ndarray:
    """The rotation matrix of a unit quaternion: its columns are the rotated unit axes."""
    return np.column_stack([_qrot(q, e) for e in np.eye(3)])


def _matq(R: np.ndarray) -> np.ndarray:
    """A unit quaternion of a rotation matrix (Shepperd: the largest of four squares)."""
    t = np.trace(R)
    squares = [1 + t, 1 + 2 * R[0, 0] - t, 1 + 2 * R[1, 1] - t, 1 + 2 * R[2, 2] - t]
    k = int(np.argmax(squares))
    s = math.sqrt(squares[k]) * 2
    if k == 0:
        q = [s / 4, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    elif k == 1:
        q = [(R[2, 1] - R[1, 2]) / s, s / 4, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s]
    elif k == 2:
        q = [(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, s / 4, (R[1, 2] + R[2, 1]) / s]
    else:
        q = [(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, s / 4]
    q = np.array(q)
    return q / np.linalg.norm(q)


# ----------------------------------------------------------------------- reading
def is_mjcf(source: str | os.PathLike[str]) -> bool:
    """Whether ``source`` (a file path, or XML text) is an MJCF document (root ``<mujoco>``)."""
    try:
        root = _read(source)[0]
    except (MJCFError, OSError, ValueError):
        return False
    return root.tag == "mujoco"


def _read(source: str | os.PathLike[str]) -> tuple[ET.Element, str, str | None]:
    """``(root, where, folder)`` of a file or text; no DTD."""
    if isinstance(source, str) and source.lstrip().startswith("<"):
        data, where, folder = source.encode("utf-8"), "MJCF text", None
    else:
        path = os.fsdecode(os.fspath(source))
        with open(path, "rb") as f:
            data = f.read(MAX_URDF_BYTES + 1)
        where, folder = path, os.path.dirname(os.path.realpath(path))
    if len(data) > MAX_URDF_BYTES or b"<!DOCTYPE" in data or b"<!ENTITY" in data:
        raise MJCFError(f"{where}: too large, or declares a DTD; the oracle refuses it")
    try:
        return ET.fromstring(data), where, folder
    except ET.ParseError as exc:
        raise MJCFError(f"{where}: not well-formed XML: {exc}") from None


def _spliced(
    element: ET.Element, folder: str | None, roots: tuple[str, ...], count: list[int]
) -> None:
    """Replace each ``<include file=...>`` by its file's top-level children (paths from the
    main file's folder, never outside it and ``roots``)."""
    out: list[ET.Element] = []
    for child in list(element):
        if child.tag != "include":
            _spliced(child, folder, roots, count)
            out.append(child)
            continue
        count[0] += 1
        target = os.path.realpath(
            os.path.join(folder or "/nonexistent", child.attrib.get("file", ""))
        )
        inside = any(os.path.commonpath([target, r]) == r for r in (folder, *roots) if r)
        if folder is None or count[0] > _MAX_INCLUDES or not inside:
            raise MJCFError(f"include {child.attrib.get('file')!r}: not read by the oracle")
        included = _read(target)[0]
        _spliced(included, folder, roots, count)
        out.extend(list(included))
    for child in list(element):
        element.remove(child)
    element.extend(out)


def _floats(attrs: Mapping[str, str], key: str, default: tuple[float, ...]) -> np.ndarray:
    return np.array([float(t) for t in attrs[key].split()]) if key in attrs else np.array(default)


@dataclass
class _Settings:
    radians: bool = False
    seq: str = "xyz"
    #: class -> tag -> attributes (inheritance resolved)
    classes: dict[str, dict[str, dict[str, str]]] = field(default_factory=dict)

    def angle(self, a: float) -> float:
        return a if self.radians else a * math.pi / 180.0


def _read_defaults(node: ET.Element, name: str, inherited: dict, settings: _Settings) -> None:
    own = {tag: dict(a) for tag, a in inherited.items()}
    for child in node:
        if child.tag == "default":
            continue
        merged = own.setdefault(child.tag, {})
        if any(k in child.attrib for k in (*_ORIENT, "fromto")):
            for k in (*_ORIENT, "fromto"):
                merged.pop(k, None)
        merged.update(child.attrib)
    settings.classes[name] = own
    for child in node:
        if child.tag == "default":
            _read_defaults(child, child.attrib["class"], own, settings)


def _attrs(element: ET.Element, cls: str | None, settings: _Settings) -> dict[str, str]:
    name = element.attrib.get("class", cls or "main")
    if name not in settings.classes:
        raise MJCFError(f"<{element.tag}>: class {name!r} unknown to the oracle")
    base = dict(settings.classes[name].get(element.tag, {}))
    if any(k in element.attrib for k in (*_ORIENT, "fromto")):
        for k in (*_ORIENT, "fromto"):
            base.pop(k, None)
    base.update(element.attrib)
    return base


def _orientation(attrs: Mapping[str, str], settings: _Settings) -> np.ndarray:
    """The quaternion of an element's orientation attribute (or ``fromto``)."""
    if "fromto" in attrs:
        f = _floats(attrs, "fromto", ())
        return _z_to(f[:3] - f[3:])
    if "quat" in attrs:
        q = _floats(attrs, "quat", ())
        return q / np.linalg.norm(q)
    if "axisangle" in attrs:
        v = _floats(attrs, "axisangle", ())
        return _qaxis(v[:3], settings.angle(v[3]))
    if "euler" in attrs:
        q = np.array([1.0, 0.0, 0.0, 0.0])
        for letter, a in zip(settings.seq, _floats(attrs, "euler", ())):
            step = _qaxis(np.eye(3)["xyzXYZ".index(letter) % 3], settings.angle(a))
            q = _qmul(q, step) if letter.islower() else _qmul(step, q)
        return q
    if "xyaxes" in attrs:
        v = _floats(attrs, "xyaxes", ())
        x = v[:3] / np.linalg.norm(v[:3])
        y = v[3:] - np.dot(v[3:], x) * x
        y = y / np.linalg.norm(y)
        return _matq(np.column_stack([x, y, np.cross(x, y)]))
    if "zaxis" in attrs:
        return _z_to(_floats(attrs, "zaxis", ()))
    return np.array([1.0, 0.0, 0.0, 0.0])


def _z_to(v: np.ndarray) -> np.ndarray:
    """The shortest rotation taking z onto ``v`` (a half-turn about x for -z)."""
    v = v / np.linalg.norm(v)
    axis = np.cross([0.0, 0.0, 1.0], v)
    s = np.linalg.norm(axis)
    if s < _TINY:
        return np.array([1.0, 0, 0, 0]) if v[2] > 0 else np.array([0.0, 1.0, 0, 0])
    return _qaxis(axis, math.atan2(s, v[2]))


def _pose(attrs: Mapping[str, str], settings: _Settings) -> tuple[np.ndarray, np.ndarray]:
    if "fromto" in attrs:
        f = _floats(attrs, "fromto", ())
        return (f[:3] + f[3:]) / 2, _orientation(attrs, settings)
    return _floats(attrs, "pos", (0.0, 0.0, 0.0)), _orientation(attrs, settings)


# ----------------------------------------------------------------------- the tree
@dataclass
class _OJoint:
    name: str
    kind: str  # "hinge", "slide", "ball" (name: its three angles' labels, by commas), "free"
    pos: np.ndarray
    axis: np.ndarray
    ref: float


@dataclass
class _OBody:
    name: str
    parent: int
    pos: np.ndarray
    quat: np.ndarray
    joints: list[_OJoint] = field(default_factory=list)
    #: (name, pos, quat, is camera)
    frames: list[tuple[str, np.ndarray, np.ndarray, bool]] = field(default_factory=list)


class _Builder:
    def __init__(
        self, settings: _Settings, taken: set[str], owner: dict[str, str], joints: set[str]
    ) -> None:
        self.settings, self.taken, self.owner, self.joint_names = settings, taken, owner, joints
        self.bodies: list[_OBody] = [_OBody("world", -1, np.zeros(3), np.array([1.0, 0, 0, 0]))]
        self.counts = {"joint": 0, "site": 0, "camera": 0}

    def name(self, element: ET.Element, kind: str, i: int, namespace: set[str]) -> str:
        """An element's own name, or ``<kind><id>`` (``i`` < 0: ``kind`` itself), ``_``
        appended while ``namespace`` holds it."""
        own = element.attrib.get("name")
        if own and (kind == "joint" or self.owner.get(own) == kind):
            return own
        base = own or (kind if i < 0 else f"{kind}{i}")
        while base in namespace:
            base += "_"
        namespace.add(base)
        return base

    def body(self, element: ET.Element, parent: int, fpos, fquat, cls) -> None:
        """``element`` (a body, or the worldbody with ``parent`` -1) and its subtree."""
        cls = element.attrib.get("childclass", cls)
        if parent >= 0:
            p, q = _pose(element.attrib, self.settings)
            name = self.name(element, "body", len(self.bodies), self.taken)
            me = _OBody(name, parent, fpos + _qrot(fquat, p), _qmul(fquat, q))
            self.bodies.append(me)
        else:
            me = self.bodies[0]
        children: list[tuple[ET.Element, np.ndarray, np.ndarray, str | None]] = []
        self.items(element, me, np.zeros(3), np.array([1.0, 0, 0, 0]), cls, children)
        index = self.bodies.index(me)
        for child, cp, cq, ccls in children:
            self.body(child, index, cp, cq, ccls)

    def items(self, element, me: _OBody, fpos, fquat, cls, children) -> None:
        for child in element:
            tag = child.tag
            if tag == "frame":
                p, q = _pose(child.attrib, self.settings)
                ccls = child.attrib.get("childclass", cls)
                self.items(child, me, fpos + _qrot(fquat, p), _qmul(fquat, q), ccls, children)
            elif tag == "body":
                children.append((child, fpos, fquat, cls))
            elif tag in ("joint", "freejoint"):
                me.joints.append(self.joint(child, fpos, fquat, cls))
            elif tag in ("site", "camera"):
                attrs = _attrs(child, cls, self.settings)
                kind = tag
                i = self.counts[kind]
                self.counts[kind] += 1
                if tag == "camera" and attrs.get("mode", "fixed") != "fixed":
                    continue
                p, q = _pose(attrs, self.settings)
                name = self.name(child, kind, i, self.taken)
                me.frames.append((name, fpos + _qrot(fquat, p), _qmul(fquat, q), tag == "camera"))

    def joint(self, element, fpos, fquat, cls) -> _OJoint:
        i = self.counts["joint"]
        self.counts["joint"] += 1
        if element.tag == "freejoint":
            return _OJoint(element.attrib.get("name", f"joint{i}"), "free", fpos, fpos, 0.0)
        attrs = _attrs(element, cls, self.settings)
        kind = attrs.get("type", "hinge")
        if kind not in ("hinge", "slide", "free", "ball"):
            raise MJCFError(
                f"<joint type={kind!r}>: the oracle reads hinge, slide, ball and free joints"
            )
        ref = float(attrs.get("ref", "0"))
        ref = self.settings.angle(ref) if kind == "hinge" else ref
        name = self.name(element, "joint", i, self.joint_names)
        if kind == "ball":  # its value: three angles, labelled as the loader documents
            name = ",".join(self.name(ET.Element("joint"), f"{name}__{c}", -1, self.joint_names)
                            for c in "xyz")  # fmt: skip
        pos = fpos + _qrot(fquat, _floats(attrs, "pos", (0.0, 0.0, 0.0)))
        axis = _qrot(fquat, _floats(attrs, "axis", (0.0, 0.0, 1.0)))
        return _OJoint(name, kind, pos, axis / np.linalg.norm(axis), ref)


def _reserve(worldbody: ET.Element) -> tuple[set[str], dict[str, str], set[str]]:
    """Frame names (bodies first, then sites, then cameras), who holds each, joint names."""
    owner: dict[str, str] = {}
    joints: set[str] = set()
    for kind in ("body", "site", "camera"):
        for element in worldbody.iter(kind):
            name = element.attrib.get("name")
            if name and name not in owner:
                owner[name] = kind
    for tag in ("joint", "freejoint"):
        joints.update(e.attrib["name"] for e in worldbody.iter(tag) if e.attrib.get("name"))
    return set(owner) | {"world"}, owner, joints


# ----------------------------------------------------------------------- the oracle
@dataclass(eq=False)
class MjcfOracle:
    """A read MJCF model: bodies in MuJoCo's order, linear joint couplings."""

    name: str
    bodies: tuple[_OBody, ...]
    #: follower -> (leader, c0, c1, follower ref, leader ref)
    followers: dict[str, tuple[str, float, float, float, float]]
    #: the free root body, or ``"world"``
    root: str = "world"
    #: bodies that are not the robot's (loose objects, scenery beside a free robot)
    left_out: frozenset[str] = frozenset()

    @property
    def links(self) -> tuple[str, ...]:
        """Every frame of the robot the oracle poses: bodies (the world first), sites,
        cameras; not those of the bodies left out."""
        kept = [b for b in self.bodies if b.name not in self.left_out]
        return tuple([b.name for b in kept] + [f[0] for b in kept for f in b.frames])

    def forward_kinematics(
        self, joints: Mapping[str, float] | None = None, *, root_pose: np.ndarray | None = None
    ) -> dict[str, np.ndarray]:
        """``{frame: T_world_frame}`` (4, 4) for every body, site and camera (optical)."""
        values = self._values(dict(joints or {}))
        xpos: list[np.ndarray] = []
        xquat: list[np.ndarray] = []
        out: dict[str, np.ndarray] = {}
        for body in self.bodies:
            if body.parent < 0:
                p, q = np.zeros(3), np.array([1.0, 0, 0, 0])
            else:
                p = xpos[body.parent] + _qrot(xquat[body.parent], body.pos)
                q = _qmul(xquat[body.parent], body.quat)
            for j in body.joints:
                if j.kind == "free":  # a loose object stays where the file puts it
                    if body.name == self.root:
                        T = np.eye(4) if root_pose is None else np.asarray(root_pose, float)
                        p, q = T[:3, 3].copy(), _matq(T[:3, :3])
                    continue
                anchor = p + _qrot(q, j.pos)
                if j.kind == "ball":  # R = Rx(x) Ry(y) Rz(z) in the body frame
                    turn = np.array([1.0, 0, 0, 0])
                    for label, axis in zip(j.name.split(","), np.eye(3)):
                        turn = _qmul(turn, _qaxis(axis, values.get(label, 0.0)))
                    q = _qmul(q, turn)
                    p = anchor - _qrot(q, j.pos)
                    continue
                v = values.get(j.name, 0.0) - j.ref
                if j.kind == "slide":
                    p = p + _qrot(q, j.axis) * v
                else:
                    q = _qmul(q, _qaxis(j.axis, v))
                    p = anchor - _qrot(q, j.pos)
            q = q / np.linalg.norm(q)
            xpos.append(p)
            xquat.append(q)
            out[body.name] = _homogeneous(_qmat(q), p)
            for name, fp, fq, camera in body.frames:
                R = _qmat(_qmul(q, fq))
                out[name] = _homogeneous(
                    R @ np.diag([1.0, -1.0, -1.0]) if camera else R, p + _qrot(q, fp)
                )
        return out

    def _values(self, values: dict[str, float]) -> dict[str, float]:
        """The joint values with every equality follower derived from its leader."""
        for _ in range(len(self.followers) + 1):
            for f, (leader, c0, c1, f0, l0) in self.followers.items():
                values[f] = f0 + c0 + c1 * (values.get(leader, 0.0) - l0)
        return values


def _homogeneous(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def parse_mjcf(
    source: str | os.PathLike[str], roots: tuple[str | os.PathLike[str], ...] = ()
) -> MjcfOracle:
    """Read an MJCF file (or text) for the oracle; includes may read inside its folder
    and ``roots``."""
    root, where, folder = _read(source)
    if root.tag != "mujoco":
        raise MJCFError(f"{where}: not MJCF (the root is <{root.tag}>)")
    _spliced(root, folder, tuple(os.path.realpath(r) for r in roots), [0])
    settings = _Settings()
    for compiler in root.iter("compiler"):
        settings.radians = (
            compiler.attrib.get("angle", "radian" if settings.radians else "degree") == "radian"
        )
        settings.seq = compiler.attrib.get("eulerseq", settings.seq)
    settings.classes["main"] = {}
    for default in root.findall("default"):
        _read_defaults(
            default, default.attrib.get("class", "main"), settings.classes["main"], settings
        )
    worldbody = ET.Element("worldbody")
    for w in root.findall("worldbody"):
        worldbody.extend(list(w))
    taken, owner, joint_names = _reserve(worldbody)
    builder = _Builder(settings, taken, owner, joint_names)
    builder.body(worldbody, -1, np.zeros(3), np.array([1.0, 0, 0, 0]), None)
    robot_root, left_out = _robot(builder.bodies)
    if robot_root != "world":
        builder.bodies[0].frames.clear()  # frames fixed in the world: not the robot's
    by_name = {j.name: j for b in builder.bodies for j in b.joints}
    followers = {}
    for eq in root.iter("equality"):
        for e in eq.findall("joint"):
            if e.attrib.get("active", "true") == "false":
                continue
            c = _floats(e.attrib, "polycoef", (0.0, 1.0, 0.0, 0.0, 0.0))
            j1, j2 = by_name[e.attrib["joint1"]], by_name[e.attrib["joint2"]]
            followers[j1.name] = (j2.name, float(c[0]), float(c[1]), j1.ref, j2.ref)
    stem = os.path.splitext(os.path.basename(where))[0]
    name = root.attrib.get("model") or (stem if folder else "mjcf")
    return MjcfOracle(name, tuple(builder.bodies), followers, robot_root, left_out)


def _robot(bodies: list[_OBody]) -> tuple[str, frozenset[str]]:
    """``(the robot's root: its free body or "world", the bodies not of the robot)``.

    Per top-level body (a child of the world) with its subtree: a lone free one is the
    robot; beside others, a free one without other joints is a loose object, not the robot;
    then the robot is the world's other bodies, or, when none of those has a joint, the one
    free body with more joints; else the file is refused."""
    top_of: list[int] = []  # each body's top-level ancestor (itself at the top)
    for k, b in enumerate(bodies):
        top_of.append(-1 if b.parent < 0 else k if b.parent == 0 else top_of[b.parent])
    tops = [i for i, b in enumerate(bodies) if b.parent == 0]
    count = {
        i: sum(len(bodies[k].joints) for k in range(len(bodies)) if top_of[k] == i) for i in tops
    }
    free = [i for i in tops if any(j.kind == "free" for j in bodies[i].joints)]
    if not free:
        return "world", frozenset()
    if len(tops) == 1:
        return bodies[free[0]].name, frozenset()
    loose = [i for i in free if count[i] == 1]
    other = [i for i in tops if i not in free]
    articulated = [i for i in free if count[i] > 1]
    if not articulated and other:
        out, root = loose, "world"
    elif len(articulated) == 1 and all(count[i] == 0 for i in other):
        out, root = loose + other, bodies[articulated[0]].name
    else:
        raise MJCFUnsupportedError(
            "free bodies beside other bodies under <worldbody>: the oracle cannot tell "
            "which is the robot"
        )
    return root, frozenset(bodies[k].name for k in range(len(bodies)) if top_of[k] in out)
