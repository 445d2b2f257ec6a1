"""The body tree of an MJCF model as URDF pieces, with MuJoCo's kinematics.

MuJoCo places a body at ``T_parent_body`` (its ``pos`` and orientation, after any
enclosing ``<frame>`` s) and then applies its joints in order, each in the frame the
previous ones left: a hinge of axis ``a`` through the point ``p`` (the joint's ``pos``,
in the body frame) at value ``q`` is ``Trans(p) Rot(a, q - ref) Trans(-p)``; a slide is
``Trans(a (q - ref))``. The joint's value is MuJoCo's ``qpos`` (``ref`` is ``qpos0``, the
value at which the body sits where the file puts it). A URDF joint rotates about its own
origin and has no reference value, so each MJCF joint becomes a URDF joint whose origin is
the previous frame times ``Trans(p) Rot(a, -ref)`` (a slide: ``Trans(-ref a)``), with a
link of its own named ``<body>__<joint>`` when more follows, and a fixed joint
``Trans(-p)`` on to the body's link. A ball joint turns the body by its quaternion in the
body's own frame about the anchor ``p``: it becomes three continuous joints about the
body's x, y and z axes through ``p`` (:func:`_ball`). A body without joints hangs from its
parent on a fixed joint. Sites become links on fixed joints; cameras become sensor
declarations; geoms become the link's shapes (:mod:`kinechain.mjcf.geoms`).

Names: an element without a name is called ``<kind><id>`` by its MuJoCo id (``body3``,
``joint0``, ``site2``, ``camera0``; bodies number from the world, 0, depth first; joints,
sites and cameras body by body in that order, in document order within a body). A name
already taken (a site called as a body) gets ``_`` appended until it is free.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from kinechain.errors import MJCFError, MJCFUnsupportedError
from kinechain.mjcf.cameras import camera_declaration
from kinechain.mjcf.defaults import Defaults
from kinechain.mjcf.frames import Compiler, axis_rotation, element_frame, numbers, translation, unit
from kinechain.mjcf.geoms import Assets, geom_shapes
from kinechain.mjcf.pieces import Joint, Names, Pieces
from kinechain.mjcf.xml_tree import Element

__all__ = ["REFUSED", "walk_worldbody"]

#: Elements inside ``<worldbody>`` kinechain cannot represent, and why.
REFUSED = {
    "replicate": "it repeats a subtree with transforms kinechain does not expand",
    "attach": "it attaches another model, which kinechain does not read",
    "composite": "it generates bodies and joints MuJoCo's way, which kinechain does not",
    "flexcomp": "it generates bodies and joints MuJoCo's way, which kinechain does not",
}
#: The elements of a body that are read; any other (light, inertial, plugin) is left out.
_ITEMS = ("body", "joint", "freejoint", "site", "camera", "geom", "frame")


@dataclass
class _Item:
    """An element of a body with its placement ``T`` (enclosing frames composed) and class."""

    element: Element
    T: np.ndarray
    childclass: str | None


@dataclass
class _Walk:
    compiler: Compiler
    defaults: Defaults
    assets: Assets
    #: link (and sensor) names, and joint names: two namespaces, as in URDF
    frames: Names = field(default_factory=Names)
    joint_names: Names = field(default_factory=Names)
    #: which kind of element holds each reserved frame name
    owner: dict[str, str] = field(default_factory=dict)
    pieces: Pieces = field(default_factory=Pieces)
    ids: dict[str, int] = field(default_factory=lambda: dict.fromkeys(_COUNTED, 0))
    #: MJCF joint name -> its URDF joint (for equality constraints)
    joints: dict[str, Joint] = field(default_factory=dict)

    def name(self, element: Element, kind: str) -> str:
        """The element's own name (reserved beforehand; underscores appended where
        another kind holds it), or ``<kind><id>``."""
        i = self.ids[kind]
        self.ids[kind] = i + 1
        own = element.attrib.get("name")
        if kind == "joint":
            return own if own else self.joint_names.fresh(f"joint{i}")
        if own:
            return own if self.owner.get(own) == kind else self.frames.fresh(own)
        return self.frames.fresh(f"{kind}{i}")


_COUNTED = ("body", "joint", "site", "camera")


def _items(body: Element, childclass: str | None, compiler: Compiler) -> list[_Item]:
    """The body's elements in document order, those inside ``<frame>`` s flattened with
    the frames' placements composed (frames carry a childclass of their own)."""
    out: list[_Item] = []

    def visit(element: Element, T: np.ndarray, cls: str | None) -> None:
        for child in element.children:
            if child.tag in REFUSED:
                raise MJCFUnsupportedError(
                    f"{child.where()}: kinechain does not read <{child.tag}>: {REFUSED[child.tag]}"
                )
            if child.tag == "frame":
                frame = element_frame(child, child.attrib, compiler)
                visit(child, T @ frame, child.attrib.get("childclass", cls))
            elif child.tag in _ITEMS:
                out.append(_Item(child, T, cls))

    visit(body, np.eye(4), childclass)
    return out


def _reserve_names(worldbody: Element, walk: _Walk) -> None:
    """Reserve every name MJCF gives a body, site or camera (one namespace: frames; a
    body keeps its name over a site or camera of the same name) and every joint's."""
    order = {"body": 0, "site": 1, "camera": 2}
    found: list[tuple[int, str, str]] = []
    stack = [worldbody]
    while stack:
        element = stack.pop()
        for child in element.children:
            name = child.attrib.get("name")
            if name and child.tag in order:
                found.append((order[child.tag], child.tag, name))
            elif name and child.tag in ("joint", "freejoint"):
                walk.joint_names.reserve(name)
            stack.append(child)
    for _, kind, name in sorted(found, key=lambda f: f[0]):
        if name not in walk.owner:
            walk.owner[name] = kind
            walk.frames.reserve(name)


def walk_worldbody(
    worldbody: Element, compiler: Compiler, defaults: Defaults, assets: Assets
) -> tuple[Pieces, dict[str, Joint]]:
    """The URDF pieces of ``<worldbody>`` and the URDF joint of each MJCF hinge or slide."""
    walk = _Walk(compiler, defaults, assets)
    _reserve_names(worldbody, walk)
    names = walk.frames
    items = _items(worldbody, None, compiler)
    walk.ids["body"] = 1  # the world is body 0
    pieces = walk.pieces
    bodies = [i for i in items if i.element.tag == "body"]
    root, left_out = _robot_bodies(bodies)
    skipped = {id(b) for b in left_out}
    if left_out:
        shown = ", ".join(f'"{_label(b.element)}" (line {b.element.line})' for b in left_out[:4])
        more = f" and {len(left_out) - 4} more" if len(left_out) > 4 else ""
        pieces.warnings.append(
            f"{left_out[0].element.where()}: {len(left_out)} top-level bod(ies) left out, not "
            f"part of the robot: {shown}{more} (loose objects on a free joint, or fixed "
            "scenery beside a free robot); their poses are simulation state, not kinematics"
        )
    if root is not None:
        pieces.floating = True
        dropped = [i.element for i in items if i.element.tag in ("site", "camera")]
        for element in dropped:  # their MuJoCo ids are taken all the same
            walk.ids[element.tag] += 1
        if dropped:
            pieces.warnings.append(
                f"{dropped[0].where()}: {len(dropped)} site(s)/camera(s) fixed in the world "
                "left out: with a free root body the robot's frames move with it"
            )
        for b in bodies:  # MuJoCo numbers bodies in document order: skipped ones too
            if b is root:
                _body(walk, b, None)
            else:
                _skip(walk, b)
        return pieces, walk.joints
    names.reserve("world")
    pieces.add_link(pieces.root)
    _attach(walk, pieces.root, [i for i in items if i.element.tag != "body"])
    for b in bodies:
        if id(b) in skipped:
            _skip(walk, b)
        else:
            _body(walk, b, pieces.root)
    return pieces, walk.joints


def _robot_bodies(bodies: list[_Item]) -> tuple[_Item | None, list[_Item]]:
    """``(the free root body or None for a robot fixed to the world, the top-level bodies
    left out)``. A lone free body is the floating robot. Beside other bodies, free bodies
    with no joint inside are loose objects, left out: the robot is then the bodies fixed to
    the world, or, when those hold no joint either (scenery), the one free body with joints
    inside. Anything else cannot say which bodies are the robot: MJCFUnsupportedError."""
    free = [b for b in bodies if _free_joint(b.element) is not None]
    if not free:
        return None, []
    if len(bodies) == 1:
        return free[0], []
    inside = {id(b): _joints_inside(b.element) for b in bodies}
    moving = [b for b in free if inside[id(b)] > 1]
    loose = [b for b in free if inside[id(b)] == 1]
    fixed = [b for b in bodies if _free_joint(b.element) is None]
    if not moving and fixed:
        return None, loose
    if len(moving) == 1 and not any(inside[id(b)] for b in fixed):
        return moving[0], [b for b in bodies if b is not moving[0]]
    candidates = moving or loose
    raise MJCFUnsupportedError(
        f"{candidates[0].element.where()}: free bodies under <worldbody> "
        f"({', '.join(repr(_label(b.element)) for b in free[:4])}) beside other bodies, and "
        "kinechain cannot tell which is the robot (its one floating base is a free body with "
        "joints inside, beside loose objects and jointless scenery): load a file holding "
        "only the robot"
    )


def _label(body: Element) -> str:
    return body.attrib.get("name") or f"<body> of line {body.line}"


def _joints_inside(element: Element) -> int:
    """Joints (free ones included) in the element's subtree."""
    return sum((c.tag in ("joint", "freejoint")) + _joints_inside(c) for c in element.children)


def _skip(walk: _Walk, item: _Item) -> None:
    """A body left out: it and its subtree take their MuJoCo ids (bodies depth first;
    joints, sites and cameras body by body), so later unnamed elements keep their names."""
    walk.ids["body"] += 1
    items = _items(item.element, None, walk.compiler)
    for child in items:
        tag = "joint" if child.element.tag == "freejoint" else child.element.tag
        if tag in ("joint", "site", "camera"):
            walk.ids[tag] += 1
    for child in items:
        if child.element.tag == "body":
            _skip(walk, child)


def _free_joint(body: Element) -> Element | None:
    """The body's free joint (``<freejoint>`` or ``<joint type="free">``), if any."""
    for child in body.children:
        if child.tag == "freejoint" or (
            child.tag == "joint" and child.attrib.get("type") == "free"
        ):
            return child
    return None


def _body(walk: _Walk, item: _Item, parent: str | None) -> None:
    """One body, its joints, its sites, cameras and geoms, then its children."""
    element = item.element
    name = walk.name(element, "body")
    cls = element.attrib.get("childclass", item.childclass)
    T_parent_body = item.T @ element_frame(element, element.attrib, walk.compiler)
    items = _items(element, cls, walk.compiler)
    joints = [i for i in items if i.element.tag in ("joint", "freejoint")]
    walk.pieces.add_link(name)
    if parent is None:  # the free root body: its pose is the floating base's
        walk.pieces.root = name
        if len(joints) > 1:
            raise MJCFUnsupportedError(
                f"{joints[1].element.where()}: a joint beside a free joint in one body"
            )
        walk.ids["joint"] += 1
    else:
        _joint_chain(walk, name, parent, T_parent_body, joints)
    _attach(walk, name, [i for i in items if i.element.tag not in ("joint", "freejoint", "body")])
    for child in items:
        if child.element.tag == "body":
            _body(walk, child, name)


def _joint_chain(
    walk: _Walk, body: str, parent: str, T_parent_body: np.ndarray, joints: list[_Item]
) -> None:
    """The URDF joints (and intermediate links) between ``parent`` and ``body``."""
    pieces = walk.pieces
    T = T_parent_body
    previous = parent
    for k, item in enumerate(joints):
        attrs = walk.defaults.attributes(item.element, item.childclass)
        kind = "free" if item.element.tag == "freejoint" else attrs.get("type", "hinge")
        if kind == "free":
            raise MJCFUnsupportedError(
                f"{item.element.where()}: a free joint inside the tree: kinechain's only free "
                "joint is the floating base of a top-level body"
            )
        if kind == "ball":
            p = (
                item.T[:3, :3] @ _vector(item.element, attrs, "pos", (0.0, 0.0, 0.0))
                + item.T[:3, 3]
            )
            last = k == len(joints) - 1
            previous = _ball(
                walk, item, attrs, (body, previous), T @ translation(p), last and not np.any(p)
            )
            T = translation(-p)
            continue
        if kind not in ("hinge", "slide"):
            raise MJCFError(f'{item.element.where()}: type="{kind}" is not an MJCF joint type')
        joint = _joint(walk, item, attrs, kind)
        p = item.T[:3, :3] @ _vector(item.element, attrs, "pos", (0.0, 0.0, 0.0)) + item.T[:3, 3]
        offset = axis_rotation(np.array(joint.axis), -joint.ref) if kind == "hinge" else np.eye(3)
        step = translation(p)
        step[:3, :3] = offset
        if kind == "slide":
            step[:3, 3] -= joint.ref * np.array(joint.axis)
        last = k == len(joints) - 1
        joint.parent, joint.T = previous, T @ step
        joint.child = body if last and not np.any(p) else walk.frames.fresh(f"{body}__{joint.name}")
        if joint.child != body:
            pieces.add_link(joint.child)
        pieces.joints.append(joint)
        previous, T = joint.child, translation(-p)
    if previous != body:
        pieces.joints.append(
            Joint(walk.joint_names.fresh(f"{body}_fixed"), "fixed", previous, body, T)
        )


#: A ball joint's rotation ``R = Rx(x) Ry(y) Rz(z)`` about the body's own axes: the
#: suffixes of its three continuous joints, in chain order.
BALL_AXES = (("x", (1.0, 0.0, 0.0)), ("y", (0.0, 1.0, 0.0)), ("z", (0.0, 0.0, 1.0)))


def _ball(walk: _Walk, item: _Item, attrs: dict[str, str], links: tuple[str, str],
          T_parent_anchor: np.ndarray, ends_at_body: bool) -> str:  # fmt: skip
    """A ball joint as three continuous joints ``<name>__x``, ``__y``, ``__z`` through its
    anchor, about the body's axes (MuJoCo turns the body by the joint's quaternion in the
    body's own frame; the three angles are its intrinsic x-y-z Euler angles). A range (a
    cone on the whole rotation) has no per-axis form: refused. Returns the last link."""
    element = item.element
    limited = attrs.get("limited", "auto")
    if limited == "true" or (limited == "auto" and walk.compiler.autolimits and "range" in attrs):
        raise MJCFUnsupportedError(
            f"{element.where()}: a ball joint with a range (a cone on its whole rotation): "
            'kinechain\'s limits are per joint value; remove the range or set limited="false"'
        )
    name = walk.name(element, "joint")
    body, previous = links
    T = T_parent_anchor
    for k, (suffix, axis) in enumerate(BALL_AXES):
        joint = Joint(walk.joint_names.fresh(f"{name}__{suffix}"), "continuous", previous, "",
                      T, axis, where=element.where())  # fmt: skip
        joint.child = (
            body if k == 2 and ends_at_body else walk.frames.fresh(f"{body}__{joint.name}")
        )
        if joint.child != body:
            walk.pieces.add_link(joint.child)
        walk.pieces.joints.append(joint)
        previous, T = joint.child, np.eye(4)
    return previous


def _vector(element: Element, attrs: dict[str, str], name: str, default: tuple) -> np.ndarray:
    return numbers(element, attrs, name, 3) if name in attrs else np.array(default, dtype=float)


def _joint(walk: _Walk, item: _Item, attrs: dict[str, str], kind: str) -> Joint:
    """A hinge or slide as a URDF joint (parent, child and origin filled in by the caller)."""
    element = item.element
    name = walk.name(element, "joint")
    axis = item.T[:3, :3] @ unit(element, _vector(element, attrs, "axis", (0, 0, 1)), "axis")
    angular = kind == "hinge"
    scale = walk.compiler.angle if angular else float
    ref = scale(float(numbers(element, attrs, "ref", 1)[0])) if "ref" in attrs else 0.0
    limited = attrs.get("limited", "auto")
    if limited not in ("true", "false", "auto"):
        raise MJCFError(f'{element.where()}: limited="{limited}"; give true, false or auto')
    on = limited == "true" or (limited == "auto" and walk.compiler.autolimits and "range" in attrs)
    lower = upper = None
    if on:
        if "range" not in attrs:
            raise MJCFError(f'{element.where()}: limited="true" without range="lower upper"')
        lo, hi = numbers(element, attrs, "range", 2)
        lower, upper = scale(float(lo)), scale(float(hi))
        if lower > upper:
            raise MJCFError(f'{element.where()}: range="{attrs["range"]}": lower above upper')
    urdf_type = ("revolute" if on else "continuous") if angular else "prismatic"
    joint = Joint(
        name, urdf_type, "", "", np.eye(4), tuple(float(a) for a in axis), lower, upper,
        ref=ref, where=element.where(),
    )  # fmt: skip
    walk.joints[name] = joint
    return joint


def _attach(walk: _Walk, link: str, items: list[_Item]) -> None:
    """Sites (links on fixed joints), cameras (sensor declarations) and geoms (shapes)."""
    pieces = walk.pieces
    for item in items:
        element = item.element
        if element.tag not in ("site", "camera", "geom"):
            continue
        attrs = walk.defaults.attributes(element, item.childclass)
        T = item.T @ element_frame(element, attrs, walk.compiler)
        if element.tag == "site":
            name = walk.name(element, "site")
            pieces.add_link(name)
            pieces.joints.append(
                Joint(walk.joint_names.fresh(f"{name}_site"), "fixed", link, name, T)
            )
        elif element.tag == "camera":
            name = walk.name(element, "camera")
            declared = camera_declaration(element, attrs, name, link, T)
            if declared is None:
                pieces.warnings.append(
                    f'{element.where()}: camera mode="{attrs.get("mode")}" follows a target, '
                    "not a frame of the robot; left out"
                )
            else:
                pieces.cameras.append(declared)
        else:
            visual, collision = geom_shapes(element, attrs, T, walk.assets)
            pieces.visuals[link].extend(visual)
            pieces.collisions[link].extend(collision)
