"""Fuzzing URDF loading: every input raises a KinechainError or loads with FK equal to the oracle.

The property (:func:`run_case`): ``kinechain.load(text)`` (and ``load(text,
floating_base=True)``) EITHER raises a :class:`~kinechain.errors.KinechainError`
(never another exception, never a crash), OR the robot's Pinocchio-based forward
kinematics equals :mod:`kinechain.verify.oracle` on every link to 1e-9 m / 1e-9 rad on
random configurations (:func:`compare_fk`; also :func:`kinechain.verify.check.check`).

Two generators feed it:

* :func:`random_urdf` builds random URDF trees: joint types (fixed, revolute,
  continuous, prismatic, floating, planar), axes (canonical, random, non-unit,
  tiny, zero, negative), origins (large angles, gimbal lock, odd number
  spellings), limits (missing, lower > upper), mimics (multiplier, offset,
  chains, cycles), branching, odd and colliding link/joint names, extra elements,
  and, with a small probability each, malformed numbers and broken trees.
* :func:`mutate_urdf` mutates real registry URDFs: drops attributes, deletes
  elements, garbles numbers ("nan", "1e999", "abc", "1 2", ...), swaps parents,
  duplicates names, changes joint types, truncates or splices the text.

Both take their random choices from a :class:`Source`: Hypothesis draws here (a
failure shrinks to a small URDF; ``derandomize=True`` keeps CI deterministic), a
seeded numpy generator in ``benchmarks/fuzz_campaign.py`` (fast, for long runs).

Known bugs outside ``kinechain/urdf.py`` are kept out of the inputs unless
``known_bugs=True``; each is pinned by a strict xfail test at the end of this file
(when one is fixed, its xfail fails: delete it and drop the workaround):

* a joint named ``universe`` (Pinocchio's own root joint) gets wrong FK;
* with ``floating_base=True`` a joint named ``root_joint`` (the free flyer's name)
  gets wrong FK;
* ``load()`` of a non-XML string with a path component over 255 bytes raises
  ``OSError``: text mutations never touch the first character;
* ``check()`` of a robot read from a Latin-1 or UTF-16 file fails (the oracle gets
  ``robot.source.urdf.text`` and encodes it as UTF-8 despite its declaration):
  :func:`run_case` compares against the oracle on the file and skips ``check()``.

Bugs fuzzing found in ``kinechain/urdf.py`` are fixed there and pinned below
(``@example`` regressions and ``test_regression_inputs_now_raise_urdf_errors``).
"""

from __future__ import annotations

import copy
import functools
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import textwrap
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from xml.sax.saxutils import quoteattr

import numpy as np
import pytest
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

from kinechain.constants import CHECK_ROTATION_TOLERANCE_RAD, CHECK_TRANSLATION_TOLERANCE_M
from kinechain.errors import ConfigurationError, KinechainError, RobotNotFoundError, URDFError
from kinechain.loading import load
from kinechain.robot.registry import registry
from kinechain.urdf.reader import MAX_DOF, MAX_TREE_DEPTH, MAX_XML_DEPTH, read_urdf
from kinechain.verify import oracle
from kinechain.verify.check import check, rotation_angle

REPO = Path(__file__).resolve().parents[2]

# --------------------------------------------------------------------------- sources


class Source:
    """Where a generator's random choices come from."""

    def integer(self, lo: int, hi: int) -> int:  # pragma: no cover - interface
        """An int in ``[lo, hi]`` (both included)."""
        raise NotImplementedError

    def chance(self, p: float) -> bool:  # pragma: no cover - interface
        """True with probability about ``p`` (shrinks to False)."""
        raise NotImplementedError

    def real(self, lo: float, hi: float) -> float:  # pragma: no cover - interface
        """A finite float in ``[lo, hi]``."""
        raise NotImplementedError

    def choice(self, options: Sequence[Any]) -> Any:
        """One of ``options`` (shrinks to the first)."""
        return options[self.integer(0, len(options) - 1)]


class NumpySource(Source):
    """Choices from a seeded ``numpy.random.Generator`` (the campaign's fast loop)."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def integer(self, lo: int, hi: int) -> int:
        return int(self.rng.integers(lo, hi + 1))

    def chance(self, p: float) -> bool:
        return bool(self.rng.random() < p)

    def real(self, lo: float, hi: float) -> float:
        return float(self.rng.uniform(lo, hi))


class DrawSource(Source):
    """Choices from Hypothesis's ``draw`` (shrinking works on them)."""

    def __init__(self, draw: Callable[[st.SearchStrategy[Any]], Any]) -> None:
        self.draw = draw

    def integer(self, lo: int, hi: int) -> int:
        return self.draw(st.integers(lo, hi))

    def chance(self, p: float) -> bool:
        if p <= 0.0:
            return False
        if p >= 1.0:
            return True
        return self.draw(st.integers(0, 999)) >= round((1.0 - p) * 1000)

    def real(self, lo: float, hi: float) -> float:
        return self.draw(st.floats(lo, hi, allow_nan=False, allow_infinity=False))


# --------------------------------------------------------------------------- numbers

#: Spellings no URDF parser should accept as a finite number.
BAD_NUMBERS = (
    "nan",
    "NaN",
    "inf",
    "-inf",
    "Infinity",
    "1e999",
    "-1e999",
    "abc",
    "",
    "1,5",
    "0x10",
    "1_0",
    "1e",
    ".",
    "-",
    "+",
    "1.2.3",
    "\u22121",  # unicode minus
    "\u0661",  # Arabic-Indic digit one: Python's float() reads it, urdfdom does not
    "1d0",
    "1e5x",
    "1 2",
)

#: Odd but valid spellings (all parsers must agree on their value).
ODD_NUMBERS = ("1e-400", "-0", "+0", "00.5", "4.9e-324", "1e+2", "0e0", "0.", "-.25", "1E-3")


def fmt(src: Source, x: float) -> str:
    """``x`` spelled one of several valid ways."""
    style = src.integer(0, 7)
    if style == 1:
        return f"{x:.6g}"
    if style == 2:
        return f"{x:.17g}"
    if style == 3:
        return f"{x:e}"
    if style == 4:  # ".5", "-.5"
        r = repr(x)
        return r.replace("0.", ".", 1) if r.lstrip("-").startswith("0.") else r
    if style == 5:
        return ("+" if x >= 0 else "") + repr(x)
    if style == 6 and x == int(x) and abs(x) < 1e15:
        return f"{int(x)}" + ("." if src.chance(0.5) else "")
    if style == 7:
        return f"{x:.9E}"
    return repr(x)


def attr(name: str, value: str, literal_whitespace: bool = False) -> str:
    """`` name="value"`` with XML escaping (tabs and newlines literal when asked)."""
    if not literal_whitespace:
        return f" {name}={quoteattr(value)}"
    escaped = value.replace("&", "&amp;").replace("<", "&lt;").replace('"', "&quot;")
    return f' {name}="{escaped}"'


# --------------------------------------------------------------------------- names

#: Link or joint names that are legal XML but odd; none is a known bug.
ODD_NAMES = (
    "world",
    "base",
    "universe",  # fine as a link name; see KNOWN_BUG_JOINT_NAMES
    "root_joint",
    "a b",
    " lead",
    "trail ",
    "\u00fc",
    "\u540d\u524d",
    "\U0001f600",
    "<&>\"'",
    "x" * 300,
    "0",
    "-",
    "link.1",
    "a/b",
)

#: Joint names that trigger the known Pinocchio-name collisions (model.py).
KNOWN_BUG_JOINT_NAMES = ("universe", "root_joint")

# --------------------------------------------------------------------------- random URDFs

MOVING = ("revolute", "continuous", "prismatic")
TYPES = (
    ("revolute", 30),
    ("continuous", 20),
    ("prismatic", 20),
    ("fixed", 20),
    ("floating", 5),
    ("planar", 5),
)
BAD_TYPES = ("ball", "Revolute", "", "spherical", "revolute ", "hinge")
SHAPES = (
    '<box size="0.1 0.2 0.3"/>',
    '<sphere radius="0.05"/>',
    '<cylinder radius="0.05" length="0.2"/>',
    '<mesh filename="package://nowhere/meshes/part.stl"/>',
    '<mesh filename="part.dae" scale="1 1 1"/>',
)


class _Gen:
    """One random URDF's choices.

    A *clean* case (probability ``clean``) holds no defect and must load; a *dirty* one
    draws each defect (malformed number, broken tree, invalid element...) with
    probability ``bad``; a *wild* one uses huge lengths and angles.
    """

    def __init__(
        self, src: Source, *, clean: float, bad: float, wild: float, known_bugs: bool
    ) -> None:
        self.src = src
        self.dirty = not src.chance(clean)
        self.bad = bad if self.dirty else 0.0
        self.wild = src.chance(wild)
        self.known_bugs = known_bugs
        self.version = (1, 0)

    def defect(self, scale: float = 1.0) -> bool:
        """Whether to put a defect here (never in a clean case)."""
        return self.dirty and self.src.chance(self.bad * scale)

    # ---------------------------------------------------------------- numbers
    def number(self, kind: str) -> str:
        """A number as text: ``len`` [m], ``ang`` [rad], ``mult``, ``off``, ``pos``."""
        src = self.src
        if self.defect():
            return src.choice(BAD_NUMBERS)
        if src.chance(0.03):
            return src.choice(ODD_NUMBERS)
        r = src.integer(0, 9)
        if kind == "len":
            if r <= 1:
                x = 0.0
            elif r <= 5:
                x = src.real(-1.0, 1.0)
            elif r <= 7:
                x = src.real(-10.0, 10.0)
            elif r == 8:
                x = src.choice((1.0, -1.0)) * 10.0 ** src.integer(-15, -4)
            else:
                x = src.choice((1.0, -1.0)) * 10.0 ** (src.integer(3, 12) if self.wild else 2)
        elif kind == "ang":
            if r <= 1:
                x = 0.0
            elif r <= 5:
                x = src.real(-math.pi, math.pi)
            elif r <= 7:  # multiples of pi/2: gimbal lock at pitch = +-pi/2
                x = src.integer(-4, 4) * math.pi / 2
            elif r == 8:
                x = src.real(-1e4, 1e4) if not self.wild else src.real(-1e12, 1e12)
            else:
                x = src.choice((1.0, -1.0)) * 10.0 ** src.integer(-15, -6)
        elif kind == "mult":
            x = src.choice((1.0, -1.0, 0.0, 0.5, 2.0, src.real(-3.0, 3.0), 1e-9, -7.25))
        elif kind == "off":
            x = src.choice((0.0, src.real(-1.0, 1.0), math.pi, -0.5))
        else:  # "pos": effort, velocity, damping, masses
            x = src.choice((1.0, 0.0, src.real(0.0, 100.0), 87.0))
        return fmt(src, x)

    def vector(self, name: str, parts: Sequence[str]) -> str:
        """`` name="a b c"``: spaces (rarely doubled, leading, trailing), or defects."""
        src = self.src
        parts = list(parts)
        if self.defect(0.5):  # a wrong count
            parts = parts[:-1] if src.chance(0.5) else [*parts, "0"]
        if self.defect(0.5):  # whitespace urdfdom refuses
            sep = src.choice((" \t", "\t", "\n", "\u00a0", " \n "))
            text = sep.join(parts) + (sep if src.chance(0.3) else "")
            literal = src.chance(0.5)  # a literal tab/newline rather than &#9; / &#10;
            return attr(name, text, literal and any(c in text for c in "\t\n"))
        text = src.choice((" ", " ", " ", "  ")).join(parts)
        if src.chance(0.05):
            text = f"  {text} "
        return attr(name, text)

    # ---------------------------------------------------------------- names
    def name(self, default: str, used: list[str], others: Sequence[str]) -> str:
        """``default`` mostly; else a duplicate (dirty only), another element's or an odd name."""
        name = self._name(default, used, others)
        if not self.known_bugs and default.startswith("j") and name in KNOWN_BUG_JOINT_NAMES:
            name += "_"  # a joint named like a Pinocchio joint: known bug (model.py)
        return name

    def _name(self, default: str, used: list[str], others: Sequence[str]) -> str:
        src = self.src
        if self.defect(2.0) and used:  # a duplicate: must be rejected
            return src.choice(used)
        r = src.integer(0, 99)
        if r < 85:
            return default
        if r < 92 and others:  # the name of a link (for a joint): legal
            return src.choice(others)
        name = src.choice(ODD_NAMES) + ("" if src.chance(0.5) else default)
        return default if name in used else name

    # ---------------------------------------------------------------- elements
    def joint_type(self) -> str:
        src = self.src
        if self.defect(0.5):
            return src.choice(BAD_TYPES)
        r = src.integer(0, sum(w for _, w in TYPES) - 1)
        for name, w in TYPES:
            if r < w:
                return name
            r -= w
        return "fixed"  # pragma: no cover

    def axis(self, jtype: str) -> str:
        src = self.src
        r = src.integer(0, 9)
        if r == 0:
            return ""
        if r <= 3:
            v = [0.0, 0.0, 0.0]
            v[src.integer(0, 2)] = src.choice((1.0, -1.0, 2.0, -0.5))
        elif r <= 6:
            v = [src.real(-1.0, 1.0) for _ in range(3)]
            if max(abs(c) for c in v) < 1e-3:
                v = [0.0, 0.0, 1.0]
            scale = src.choice((1.0, 2.0, 1e-3, 1e-8, 1e6, 1.0))
            v = [c * scale for c in v]
        elif r == 7:  # almost canonical
            v = [1.0, src.choice((1e-17, -1e-300, 1e-9)), 0.0]
            if src.chance(0.5):
                v = v[::-1]
        elif r == 8:  # just above the zero-length threshold (1e-9)
            v = [src.choice((1e-8, 2e-9, -3e-9)), 0.0, 0.0]
        else:
            v = [src.real(-5.0, 5.0) for _ in range(3)]
        if self.defect(2.0):  # zero, or too short to normalise
            v = [src.choice((0.0, 1e-10, 5e-10, 1e-12)), 0.0, 0.0]
        parts = [fmt(src, c) for c in v]
        if self.defect():
            parts[src.integer(0, 2)] = src.choice(BAD_NUMBERS)
        return f"<axis{self.vector('xyz', parts)}/>"

    def origin(self) -> str:
        src = self.src
        r = src.integer(0, 9)
        if r == 0:
            return ""
        if r == 1:
            return "<origin/>"
        out = "<origin"
        if r != 2:
            out += self.vector("xyz", [self.number("len") for _ in range(3)])
        if r != 3:
            out += self.vector("rpy", [self.number("ang") for _ in range(3)])
        if (self.version >= (1, 1) and self.defect()) or (
            self.version < (1, 1) and src.chance(0.01)
        ):
            out += attr("quat_xyzw", "0 0 0.7071067811865476 0.7071067811865476")
        return out + "/>"

    def limit(self, jtype: str) -> str:
        src = self.src
        needed = jtype in ("revolute", "prismatic")
        if (needed and self.defect(0.5)) or (not needed and not src.chance(0.2)):
            return ""
        span = 2.0 if jtype == "prismatic" else 4.0
        if self.wild and src.chance(0.2):
            span = 1e6
        lo, hi = sorted((src.real(-span, span), src.real(-span, span)))
        if src.chance(0.05):
            hi = lo
        if self.defect():
            lo, hi = hi + 0.5, lo  # lower above upper
        out = "<limit"
        keep = {"lower": not src.chance(0.05), "upper": not src.chance(0.05)}  # missing: 0
        if (lo if keep["lower"] else 0.0) > (hi if keep["upper"] else 0.0):
            keep = {"lower": True, "upper": True}  # a missing bound must not break the order
        for key, value in (("lower", lo), ("upper", hi)):
            if keep[key]:
                text = fmt(src, value) if not self.defect() else src.choice(BAD_NUMBERS)
                out += attr(key, text)
        for key in ("effort", "velocity"):
            if not self.defect(0.5):
                out += attr(key, self.number("pos"))
        return out + "/>"

    def joint_extras(self) -> str:
        src = self.src
        out = ""
        if src.chance(0.1):
            names = [a for a in ("damping", "friction") if src.chance(0.6)] or ["damping"]
            if self.defect():
                names = []
            out += "<dynamics" + "".join(attr(a, self.number("pos")) for a in names) + "/>"
        if src.chance(0.05):
            out += f"<calibration{attr('rising', self.number('len'))}/>"
        if src.chance(0.05):
            out += "<safety_controller" + attr("soft_lower_limit", self.number("len"))
            if not self.defect():
                out += attr("k_velocity", self.number("pos"))
            out += "/>"
        return out

    def link_body(self) -> str:
        src = self.src
        out = ""
        if src.chance(0.15):
            out += (
                "<inertial>"
                + self.origin()
                + f"<mass{attr('value', self.number('pos'))}/>"
                + "<inertia"
                + "".join(attr(a, self.number("pos")) for a in ("ixx", "ixy", "ixz", "iyy", "iyz"))
                + ("" if self.defect() else attr("izz", self.number("pos")))
                + "/></inertial>"
            )
        for tag in ("visual", "collision"):
            if src.chance(0.15):
                shape = src.choice(SHAPES)
                if self.defect():
                    shape = src.choice(('<capsule radius="1" length="1"/>', "", "<box/>"))
                material = ""
                if tag == "visual" and src.chance(0.3):  # urdfdom complains about some
                    material = src.choice(
                        (
                            '<material name="red"/>',
                            '<material name="m"><color rgba="1 0 0 1"/></material>',
                            "<material/>",
                            '<material name="x"><color rgba="1 0 0 q"/></material>',
                        )
                    )
                out += f"<{tag}>{self.origin()}<geometry>{shape}</geometry>{material}</{tag}>"
        return out


def random_urdf(
    src: Source,
    *,
    max_links: int = 8,
    clean: float = 0.5,
    bad: float = 0.03,
    wild: float = 0.03,
    known_bugs: bool = False,
) -> str:
    """A random URDF tree as XML text (see :class:`_Gen` for ``clean``, ``bad``, ``wild``)."""
    g = _Gen(src, clean=clean, bad=bad, wild=wild, known_bugs=known_bugs)
    n_links = 1 + src.integer(0, max_links - 1)
    robot_attrs = attr("name", src.choice(("r", "robot", "\u00e9", "a b")))
    if src.chance(0.1):
        v = src.choice(("1.0", "1.1", "1.2"))
        if g.defect(2.0):
            v = src.choice(("2.0", "1", "x", "1.0 "))
        robot_attrs += attr("version", v)
        g.version = {"1.1": (1, 1), "1.2": (1, 2)}.get(v, (1, 0))

    link_names: list[str] = []
    for i in range(n_links):
        link_names.append(g.name(f"l{i}", link_names, ()))
    parents = [-1] + [src.integer(0, i - 1) for i in range(1, n_links)]
    joint_names: list[str] = []
    joint_types: list[str] = []
    for i in range(1, n_links):
        joint_names.append(g.name(f"j{i}", joint_names, link_names))
        joint_types.append(g.joint_type())
    # mimics: a clean case only lets a 1-DoF joint follow a 1-DoF joint that follows none
    leaders: dict[int, int | str] = {}
    for k in range(len(joint_names)):
        if src.chance(0.15) and len(joint_names) > 1:
            other = src.integer(0, len(joint_names) - 2)
            other += other >= k
            if g.defect(3.0):  # chains, cycles, self, missing, multi-DoF: all rejected
                leaders[k] = src.choice((other, k, "nope"))
            elif (
                joint_types[k] in MOVING
                and joint_types[other] in MOVING
                and other not in leaders
                and k not in leaders.values()
            ):
                leaders[k] = other

    elements: list[str] = []
    for name in link_names:
        elements.append(f"<link{attr('name', name)}>{g.link_body()}</link>")
    for k, i in enumerate(range(1, n_links)):
        jtype = joint_types[k]
        parent = link_names[parents[i]]
        child = link_names[i]
        if g.defect(0.5):
            kind = src.integer(0, 3)
            if kind == 0:  # orphan: this link gets no joint
                continue
            if kind == 1:  # dangling link name
                parent = parent + "_missing"
            elif kind == 2:  # a cycle (or parent == child)
                parent = link_names[src.integer(i, n_links - 1)]
            else:  # a second parent joint for this link
                elements.append(
                    f"<joint{attr('name', joint_names[k] + '_twin')}{attr('type', 'fixed')}>"
                    f"<parent{attr('link', link_names[0])}/><child{attr('link', child)}/></joint>"
                )
        body = (
            (f"<parent{attr('link', parent)}/>" if not g.defect(0.2) else "")
            + (f"<child{attr('link', child)}/>" if not g.defect(0.2) else "")
            + g.origin()
            + g.axis(jtype)
            + g.limit(jtype)
            + g.joint_extras()
        )
        if k in leaders:
            leader = leaders[k]
            mimic = "<mimic" + attr(
                "joint", joint_names[leader] if isinstance(leader, int) else leader
            )
            if src.chance(0.8):
                mimic += attr("multiplier", g.number("mult"))
            if src.chance(0.8):
                mimic += attr("offset", g.number("off"))
            body += mimic + "/>"
        type_attr = attr("type", jtype) if not g.defect(0.2) else ""
        elements.append(f"<joint{attr('name', joint_names[k])}{type_attr}>{body}</joint>")

    if src.chance(0.1):
        elements.append('<material name="red"><color rgba="1 0 0 1"/></material>')
    if src.chance(0.1):
        target = src.choice(joint_names) if joint_names else "j1"
        elements.append(
            f"<transmission{attr('name', 't')}><type>SimpleTransmission</type>"
            f"<joint{attr('name', target)}><hardwareInterface>x</hardwareInterface></joint>"
            "</transmission>"
        )
    if src.chance(0.05):  # <robot> is level 1, <gazebo> level 2
        depth = src.choice((5, MAX_XML_DEPTH - 1, MAX_XML_DEPTH))
        if g.defect(3.0):
            depth = src.choice((MAX_XML_DEPTH + 1, 300, 600))
        elements.append("<gazebo>" + "<g>" * (depth - 2) + "</g>" * (depth - 2) + "</gazebo>")
    if src.chance(0.05):
        elements.append("<!-- a comment with <link name='fake'/> inside -->")

    order = list(range(len(elements)))  # document order: a random permutation
    for i in range(len(order) - 1, 0, -1):
        j = src.integer(0, i)
        order[i], order[j] = order[j], order[i]
    head = '<?xml version="1.0"?>\n' if src.chance(0.2) else ""
    sep = "\n" if src.chance(0.7) else ""
    body = sep.join(elements[i] for i in order)
    return f"{head}<robot{robot_attrs}>{sep}{body}{sep}</robot>"


@st.composite
def urdf_texts(draw: Any, **kwargs: Any) -> str:
    """Hypothesis strategy of :func:`random_urdf` texts."""
    return random_urdf(DrawSource(draw), **kwargs)


# --------------------------------------------------------------------------- mutations

#: Registry robots mutated by the second fuzzer (small, so each case is fast).
MUTATION_BASES = (
    "double_pendulum",
    "three_link_arm",
    "ur5",
    "panda",
    "kinova",
    "solo12",
    "talos_arm",
)

NUMERIC_ATTRS = frozenset(
    "xyz rpy lower upper effort velocity multiplier offset value ixx ixy ixz iyy iyz izz "
    "size radius length scale damping friction rising k_velocity soft_lower_limit".split()
)

TEXT_GARBAGE = (
    "<",
    ">",
    "&",
    "&amp;",
    "]]>",
    "<!--",
    "-->",
    '"',
    "'",
    "<!DOCTYPE r [<!ENTITY a 'b'>]>",
    "<?xml version='1.0'?>",
    "\x00",
    "\ud800",
    "\ufeff",
    "<link/>",
    '<joint name="x" type="fixed"/>',
    "\u00e9",
)


@functools.cache
def base_texts() -> dict[str, str]:
    """``name -> URDF text`` of the :data:`MUTATION_BASES` the registry has."""
    reg = registry()
    return {n: reg[n].urdf.read_text() for n in MUTATION_BASES if n in reg}


def _elements(root: ET.Element, tag: str | None = None) -> list[ET.Element]:
    return [e for e in root.iter() if e is not root and (tag is None or e.tag == tag)]


def _parent_map(root: ET.Element) -> dict[ET.Element, ET.Element]:
    return {c: p for p in root.iter() for c in p}


def _m_drop_attribute(src: Source, root: ET.Element) -> None:
    els = [e for e in root.iter() if e.attrib]
    if els:
        e = src.choice(els)
        del e.attrib[src.choice(sorted(e.attrib))]


def _m_delete_element(src: Source, root: ET.Element) -> None:
    els = _elements(root)
    if els:
        e = src.choice(els)
        _parent_map(root)[e].remove(e)


def _m_garble_number(src: Source, root: ET.Element) -> None:
    slots = [(e, a) for e in root.iter() for a in sorted(e.attrib) if a in NUMERIC_ATTRS]
    if not slots:
        return
    e, a = src.choice(slots)
    parts = e.attrib[a].split()
    if parts and src.chance(0.6):
        parts[src.integer(0, len(parts) - 1)] = src.choice(BAD_NUMBERS + ODD_NUMBERS)
        e.attrib[a] = " ".join(parts)
    else:
        e.attrib[a] = src.choice(BAD_NUMBERS + ("1 2", "1 2 3 4", "0 0 0", "1e308 1e308 1e308"))


def _m_swap_parents(src: Source, root: ET.Element) -> None:
    joints = [j for j in root.findall("joint") if j.find("parent") is not None]
    if len(joints) >= 2:
        a, b = src.choice(joints), src.choice(joints)
        pa, pb = a.find("parent"), b.find("parent")
        assert pa is not None and pb is not None
        la, lb = pa.get("link", ""), pb.get("link", "")
        pa.set("link", lb)
        pb.set("link", la)


def _m_reparent(src: Source, root: ET.Element) -> None:
    joints = [j for j in root.findall("joint") if j.find("parent") is not None]
    links = [lk.get("name", "") for lk in root.findall("link")]
    if joints and links:
        p = src.choice(joints).find("parent")
        assert p is not None
        p.set("link", src.choice([*links, "missing_link"]))


def _m_duplicate_name(src: Source, root: ET.Element) -> None:
    tag = src.choice(("link", "joint"))
    els = root.findall(tag)
    other = root.findall(src.choice(("link", "joint")))
    if els and other:
        src.choice(els).set("name", src.choice(other).get("name", ""))


def _m_rename(src: Source, root: ET.Element) -> None:
    els = root.findall(src.choice(("link", "joint")))
    if els:
        e = src.choice(els)
        e.set("name", src.choice(ODD_NAMES) + src.choice(("", "_x")))


def _m_change_type(src: Source, root: ET.Element) -> None:
    joints = root.findall("joint")
    if joints:
        j = src.choice(joints)
        j.set("type", src.choice((*(t for t, _ in TYPES), *BAD_TYPES)))


def _m_duplicate_element(src: Source, root: ET.Element) -> None:
    els = root.findall(src.choice(("link", "joint")))
    if els:
        root.append(copy.deepcopy(src.choice(els)))


def _m_set_axis(src: Source, root: ET.Element) -> None:
    joints = root.findall("joint")
    if joints:
        j = src.choice(joints)
        a = j.find("axis")
        if a is None:
            a = ET.SubElement(j, "axis")
        a.set(
            "xyz",
            src.choice(
                ("0 0 0", "1e-10 0 0", "2e-9 0 0", "0 0 -1", "0 -2 0", "1 1 1", "1 1e-17 0")
                + ("1 2", "nan 0 1", "0 0 1e999")
            ),
        )


def _m_swap_limits(src: Source, root: ET.Element) -> None:
    lims = [e for e in _elements(root, "limit") if "lower" in e.attrib or "upper" in e.attrib]
    if lims:
        e = src.choice(lims)
        lo, hi = e.get("lower"), e.get("upper")
        for k, v in (("lower", hi), ("upper", lo)):
            if v is None:
                e.attrib.pop(k, None)
            else:
                e.set(k, v)


def _m_add_mimic(src: Source, root: ET.Element) -> None:
    joints = root.findall("joint")
    if len(joints) >= 2:
        j = src.choice(joints)
        m = j.find("mimic")
        if m is None:
            m = ET.SubElement(j, "mimic")
        m.set("joint", src.choice(joints).get("name", ""))
        g = _clean(src)
        m.set("multiplier", g.number("mult"))
        m.set("offset", g.number("off"))


def _m_set_origin(src: Source, root: ET.Element) -> None:
    joints = root.findall("joint")
    if joints:
        j = src.choice(joints)
        o = j.find("origin")
        if o is None:
            o = ET.SubElement(j, "origin")
        g = _Gen(src, clean=0.0, bad=0.1, wild=0.0, known_bugs=False)
        o.set("xyz", " ".join(g.number("len") for _ in range(3)))
        o.set("rpy", " ".join(g.number("ang") for _ in range(3)))


def _clean(src: Source) -> _Gen:
    return _Gen(src, clean=1.0, bad=0.0, wild=0.0, known_bugs=False)


def _m_add_branch(src: Source, root: ET.Element) -> None:
    """A new link on a random link, through a random valid joint (branching)."""
    links = root.findall("link")
    if not links:
        return
    g = _clean(src)
    k = len(root.findall("joint"))
    jtype = src.choice(("revolute", "continuous", "prismatic", "fixed", "floating"))
    ET.SubElement(root, "link", name=f"fuzz_link_{k}")
    j = ET.SubElement(root, "joint", name=f"fuzz_joint_{k}", type=jtype)
    ET.SubElement(j, "parent", link=src.choice(links).get("name", ""))
    ET.SubElement(j, "child", link=f"fuzz_link_{k}")
    j.append(ET.fromstring(g.origin() or "<origin/>"))
    axis = g.axis(jtype)
    if axis:
        j.append(ET.fromstring(axis))
    limit = g.limit(jtype)
    if limit:
        j.append(ET.fromstring(limit))


def _m_rename_consistently(src: Source, root: ET.Element) -> None:
    """Rename a link and every reference to it (valid)."""
    links = root.findall("link")
    if links:
        lk = src.choice(links)
        old, new = lk.get("name", ""), src.choice(ODD_NAMES) + "_renamed"
        lk.set("name", new)
        for e in root.iter():
            if e.tag in ("parent", "child") and e.get("link") == old:
                e.set("link", new)


def _m_valid_type(src: Source, root: ET.Element) -> None:
    joints = root.findall("joint")
    if joints:
        j = src.choice(joints)
        jtype = src.choice([t for t, _ in TYPES])
        j.set("type", jtype)
        if jtype in ("revolute", "prismatic") and j.find("limit") is None:
            j.append(ET.fromstring('<limit effort="1" velocity="1" lower="-1.5" upper="0.5"/>'))


def _m_valid_origin(src: Source, root: ET.Element) -> None:
    joints = root.findall("joint")
    if joints:
        j = src.choice(joints)
        for o in j.findall("origin"):
            j.remove(o)
        j.insert(0, ET.fromstring(_clean(src).origin() or "<origin/>"))


def _m_valid_axis(src: Source, root: ET.Element) -> None:
    joints = root.findall("joint")
    if joints:
        j = src.choice(joints)
        for a in j.findall("axis"):
            j.remove(a)
        axis = _clean(src).axis(j.get("type", "fixed"))
        if axis:
            j.append(ET.fromstring(axis))


def _m_deep_chain(src: Source, root: ET.Element) -> None:
    """Hang a chain of fixed joints, deeper than kinechain accepts, on a random link (the
    validator must refuse it before Pinocchio's recursive parser overflows the stack)."""
    links = root.findall("link")
    if not links:
        return
    top = src.choice(links).get("name", "")
    n = MAX_TREE_DEPTH + src.choice((1, 2, 500, 4000))
    for i in range(n):
        ET.SubElement(root, "link", name=f"deep_{i}")
        j = ET.SubElement(root, "joint", name=f"deep_joint_{i}", type="fixed")
        ET.SubElement(j, "parent", link=top if i == 0 else f"deep_{i - 1}")
        ET.SubElement(j, "child", link=f"deep_{i}")


#: Mutations that (mostly) break the URDF.
BREAKING_MUTATIONS: tuple[Callable[[Source, ET.Element], None], ...] = (
    _m_drop_attribute,
    _m_delete_element,
    _m_garble_number,
    _m_swap_parents,
    _m_reparent,
    _m_duplicate_name,
    _m_rename,
    _m_change_type,
    _m_duplicate_element,
    _m_set_axis,
    _m_swap_limits,
    _m_add_mimic,
    _m_set_origin,
)

#: Mutations that keep a valid URDF valid (a new robot to compare FK on).
VALID_MUTATIONS: tuple[Callable[[Source, ET.Element], None], ...] = (
    _m_add_branch,
    _m_rename_consistently,
    _m_valid_type,
    _m_valid_origin,
    _m_valid_axis,
)


def _sanitize(root: ET.Element) -> None:
    """Steer clear of the known bugs (see the module docstring)."""
    for j in root.findall("joint"):
        if j.get("name") in KNOWN_BUG_JOINT_NAMES:
            j.set("name", j.get("name", "") + "_")


def mutate_text(src: Source, text: str, *, known_bugs: bool = False) -> str:
    """Truncate, cut, splice or repeat part of the XML text."""
    start = 0 if known_bugs else 1  # known bug: load() of long non-XML text raises OSError
    if len(text) <= start + 1:
        return text
    op = src.integer(0, 3)
    i = src.integer(start, len(text) - 1)
    if op == 0:
        return text[:i]
    if op == 1:
        j = min(len(text), i + src.integer(1, 200))
        return text[:i] + text[j:]
    if op == 2:
        return text[:i] + src.choice(TEXT_GARBAGE) + text[i:]
    j = min(len(text), i + src.integer(1, 200))
    return text[:j] + text[i:j] + text[j:]


def mutate_urdf(src: Source, text: str, *, known_bugs: bool = False) -> str:
    """1 to 3 mutations of a URDF: all breaking ones (then, sometimes, a text mutation)
    or all valid ones (a new, valid robot)."""
    root = ET.fromstring(text)
    breaking = src.chance(0.6)
    for _ in range(1 + src.integer(0, 2)):
        src.choice(BREAKING_MUTATIONS if breaking else VALID_MUTATIONS)(src, root)
    if src.chance(0.005):
        _m_deep_chain(src, root)
    if not known_bugs:
        _sanitize(root)
    out = ET.tostring(root, encoding="unicode")
    if breaking and src.chance(0.2):
        out = mutate_text(src, out, known_bugs=known_bugs)
    return out


@st.composite
def mutated_texts(draw: Any, known_bugs: bool = False) -> str:
    """Hypothesis strategy of mutated registry URDFs."""
    src = DrawSource(draw)
    bases = base_texts()
    return mutate_urdf(src, bases[src.choice(sorted(bases))], known_bugs=known_bugs)


# --------------------------------------------------------------------------- the property


class PropertyViolation(AssertionError):
    """A URDF that loaded but whose FK disagrees with the oracle (or the oracle refuses)."""


@dataclass(frozen=True)
class Outcome:
    """How one case ended: loaded (and FK agreed), or rejected with a KinechainError."""

    loaded: bool
    error: str | None = None
    message: str = ""
    overflow: bool = False  # loaded, but some poses are inf/NaN (on both sides)

    @property
    def kind(self) -> str:
        """``"loaded"``, ``"loaded (FK overflows)"`` or the error class name."""
        if self.loaded:
            return "loaded (FK overflows)" if self.overflow else "loaded"
        return str(self.error)


def _random_pose(rng: np.random.Generator) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    T = np.eye(4)
    T[:3, :3] = Rotation.random(random_state=rng).as_matrix()
    T[:3, 3] = rng.uniform(-2.0, 2.0, 3)
    return T


def _length_scale(tree: oracle.OracleTree, values: dict[str, Any]) -> float:
    """Sum of every offset and travel [m]: FK rounding grows with it."""
    total = sum(math.sqrt(sum(c * c for c in j.xyz)) for j in tree.joints)
    for v in values.values():
        if isinstance(v, float):
            total += abs(v)
        elif isinstance(v, tuple):
            total += abs(v[0]) + abs(v[1])
        else:
            total += float(np.linalg.norm(np.asarray(v)[:3, 3]))
    return total


def compare_fk(
    robot: Any,
    text: str,
    *,
    seed: int = 0,
    samples: int = 3,
    known_bugs: bool = False,
    run_check: bool = True,
) -> bool:
    """Pinocchio-based FK of ``robot`` against the oracle on ``text`` (URDF text or a file
    path); raise on disagreement; ``run_check``: also run :func:`kinechain.verify.check.check`.

    The first configuration goes through the public ``robot.fk``; the others set the
    Pinocchio coordinates of planar and floating joints too (``robot.fk`` cannot).
    Tolerance: 1e-9 m and 1e-9 rad; for robots whose offsets and travels add up to more
    than 10 km (the generators' "wild" cases) 1e-13 relative to that sum. Returns whether
    some pose overflowed (inf/NaN) on both sides (lengths near 1e308 that kinechain accepts):
    such links cannot be compared.
    """
    try:
        tree = oracle.parse(text)
    except KinechainError as exc:
        raise PropertyViolation(
            f"kinechain loaded the URDF but the oracle refuses it: {type(exc).__name__}: {exc}"
        ) from None
    rng = np.random.default_rng(seed)
    overflow = False
    multi = {
        n: robot.joints[n].type for n in robot.joint_names if robot.joints[n].type not in MOVING
    }
    model = robot.layout.model
    for k in range(samples):
        v = robot.random_configuration(1, seed=rng)[0]
        scalar = {n: float(x) for n, x in zip(robot.joint_names, v) if n not in multi}
        base = _random_pose(rng) if robot.layout.floating_base else None
        wanted: dict[str, Any] = dict(scalar)
        if k == 0:
            poses = robot.fk(scalar, base_pose=base, check_limits=False)
        else:
            q = robot.q(scalar, base_pose=base, check_limits=False)
            for n, jtype in multi.items():
                i = model.joints[model.getJointId(n)].idx_q
                if jtype == "planar":
                    x, y, yaw = rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0), rng.uniform(-4, 4)
                    q[i : i + 4] = (x, y, math.cos(yaw), math.sin(yaw))
                    wanted[n] = (float(x), float(y), float(yaw))
                else:
                    from scipy.spatial.transform import Rotation

                    T = _random_pose(rng)
                    q[i : i + 3] = T[:3, 3]
                    q[i + 3 : i + 7] = Rotation.from_matrix(T[:3, :3]).as_quat()
                    wanted[n] = T
            P = robot.layout.reference_poses(q)  # Pinocchio at this q
            poses = {n: P[k] for k, n in enumerate(robot.frame_names)}
        ref = tree.forward_kinematics(wanted, root_pose=base)
        scale = _length_scale(tree, wanted)
        tol_t = CHECK_TRANSLATION_TOLERANCE_M * max(1.0, scale / 1e4)
        for link in robot.link_names:
            A, B = np.asarray(poses[link]), ref[link]
            if not np.isfinite(B).all():  # lengths near 1e308: both sides overflow
                if np.isfinite(A).all():
                    raise PropertyViolation(
                        f'link "{link}": the oracle overflows (inf/NaN), Pinocchio does not: '
                        f"{A.tolist()} at joints {wanted}"
                    )
                overflow = True
                continue
            te = float(np.linalg.norm(A[:3, 3] - B[:3, 3]))
            re = rotation_angle(A[:3, :3], B[:3, :3])
            if not (te <= tol_t and re <= CHECK_ROTATION_TOLERANCE_RAD):
                raise PropertyViolation(
                    f'link "{link}": Pinocchio and the oracle differ by {te:.3g} m, {re:.3g} rad '
                    f"(tolerance {tol_t:.3g} m, {CHECK_ROTATION_TOLERANCE_RAD:g} rad) at joints "
                    f"{wanted} (floating_base={robot.layout.floating_base})"
                )
        if k == 0 and run_check and (not multi or known_bugs) and scale <= 1e4 and not overflow:
            report = check(robot, samples=1, seed=seed)
            if not report.passed:
                raise PropertyViolation(
                    f"check() fails: worst link {report.worst_link}, "
                    f"{report.max_translation_error:.3g} m, {report.max_rotation_error:.3g} rad"
                )
    return overflow


#: How :func:`run_case` may hand the URDF to ``load``: as text (None), or as a file in
#: one of these encodings (with a matching XML declaration).
ENCODINGS = (None, "utf-8", "utf-8-sig", "latin-1", "utf-16")

_DECLARATION = re.compile(r"\A\s*<\?xml[^>]*\?>\s*")


def encode_urdf(text: str, encoding: str) -> bytes | None:
    """The file bytes of ``text`` in ``encoding`` (None where it cannot be encoded)."""
    body = _DECLARATION.sub("", text)
    if encoding in ("utf-8", "utf-8-sig"):
        data = body.encode("utf-8", errors="surrogatepass")  # surrogates: invalid UTF-8
        return (b"\xef\xbb\xbf" if encoding == "utf-8-sig" else b"") + data
    name = {"latin-1": "ISO-8859-1", "utf-16": "UTF-16"}[encoding]
    try:
        return f'<?xml version="1.0" encoding="{name}"?>\n{body}'.encode(encoding)
    except UnicodeEncodeError:
        return None


def run_case(
    text: str,
    *,
    floating_base: bool = False,
    seed: int = 0,
    samples: int = 3,
    known_bugs: bool = False,
    encoding: str | None = None,
) -> Outcome:
    """The fuzz property on one URDF text. Raises PropertyViolation, or any non-kinechain
    exception ``load`` let through; returns how the case ended otherwise.

    With ``encoding`` the text is written to a file in that encoding and loaded by path;
    the oracle then reads the same file. (Known bug: ``check()`` hands the oracle
    ``robot.source.urdf.text``, whose declaration still names the file's encoding, and fails on
    non-ASCII names of a Latin-1 file; it is not run there unless ``known_bugs``.)
    """
    data = encode_urdf(text, encoding) if encoding else None
    if data is None:
        return _run_source(text, text, floating_base, seed, samples, known_bugs, True)
    fd, path = tempfile.mkstemp(suffix=".urdf")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        run_check = known_bugs or encoding in ("utf-8", "utf-8-sig")
        return _run_source(path, path, floating_base, seed, samples, known_bugs, run_check)
    finally:
        os.unlink(path)


def _run_source(
    source: str,
    oracle_source: str,
    floating_base: bool,
    seed: int,
    samples: int,
    known_bugs: bool,
    run_check: bool,
) -> Outcome:
    try:
        robot = load(source, floating_base=floating_base)
    except KinechainError as exc:
        return Outcome(False, type(exc).__name__, str(exc))
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        overflow = compare_fk(
            robot,
            oracle_source,
            seed=seed,
            samples=samples,
            known_bugs=known_bugs,
            run_check=run_check,
        )
    return Outcome(True, overflow=overflow)


# --------------------------------------------------------------------------- CI budget

#: Examples per fuzz test in CI (deterministic: derandomize=True, no database).
CI_EXAMPLES = int(os.environ.get("KINECHAIN_FUZZ_EXAMPLES", "800"))

FUZZ = settings(
    max_examples=CI_EXAMPLES,
    derandomize=True,
    database=None,
    deadline=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


def _chain(n: int, jtype: str = "fixed") -> str:
    """A serial chain of ``n`` joints (n + 1 links)."""
    lim = '<limit effort="1" velocity="1" lower="-1" upper="1"/>' if jtype in MOVING else ""
    links = "".join(f'<link name="l{i}"/>' for i in range(n + 1))
    joints = "".join(
        f'<joint name="j{i}" type="{jtype}"><parent link="l{i}"/><child link="l{i + 1}"/>'
        f'<origin xyz="0 0 0.01" rpy="0.01 0 0"/>{lim}</joint>'
        for i in range(n)
    )
    return f'<robot name="chain">{links}{joints}</robot>'


def _two_links(joint_body: str, *, robot_attrs: str = "", jtype: str = "revolute") -> str:
    return (
        f'<robot name="r"{robot_attrs}><link name="a"/><link name="b"/>'
        f'<joint name="j" type="{jtype}"><parent link="a"/><child link="b"/>{joint_body}</joint>'
        "</robot>"
    )


_LIM = '<limit effort="1" velocity="1" lower="-1" upper="1"/>'

#: Regressions found by fuzzing; each was loaded and then crashed, disagreed or leaked.
#: A chain deeper than MAX_TREE_DEPTH segfaulted Pinocchio's recursive parser.
DEEP_CHAIN = _chain(MAX_TREE_DEPTH + 1)
#: URDF 1.1 quat_xyzw: Pinocchio rotated the joint, the oracle (rpy only) did not.
QUAT_ORIGIN = _two_links(
    '<origin xyz="1 2 3" quat_xyzw="0 0 1 0"/>' + _LIM, robot_attrs=' version="1.1"'
)
#: A lone surrogate in the text: read_urdf raised UnicodeEncodeError.
SURROGATE = '<robot name="r"><link name="a\ud800"/></robot>'
#: Literal tab between numbers: expat sees a space, urdfdom refused it (RobotLoadError).
TAB_IN_VECTOR = _two_links('<origin xyz="1\t0 0"/>' + _LIM)
#: Arabic-Indic digit: Python's float() reads it, urdfdom refused it (RobotLoadError).
ARABIC_DIGIT = _two_links('<origin xyz="\u0661 0 0"/>' + _LIM)
#: Empty <dynamics/>: urdfdom refused it (RobotLoadError).
EMPTY_DYNAMICS = _two_links("<dynamics/>" + _LIM)
#: <axis/> without xyz: kinechain took (1, 0, 0), urdfdom (0, 0, 0): Pinocchio's revolute
#: joint scaled instead of rotating, its prismatic joint did not move; the oracle refused.
AXIS_WITHOUT_XYZ = _two_links("<axis/>" + _LIM)
#: An axis whose squared length overflows: kinechain normalised it to (0, 0, 0), Pinocchio
#: too; the oracle raised ValueError.
HUGE_AXIS = _two_links('<axis xyz="1e308 1e308 1e308"/>' + _LIM)
#: Negative effort on a 1-DoF joint: Pinocchio refused it (RobotLoadError).
NEGATIVE_EFFORT = _two_links('<limit effort="-.25" velocity="1" lower="-1" upper="1"/>')
#: URDF 1.2: urdfdom checks every <limit> (here of a fixed joint) (RobotLoadError).
V12_FIXED_LIMIT = _two_links(
    '<limit effort="1" velocity="1" lower="1" upper="0.5"/>',
    robot_attrs=' version="1.2"',
    jtype="fixed",
)


@FUZZ
@given(text=urdf_texts())
@example(text=DEEP_CHAIN)
@example(text=QUAT_ORIGIN)
@example(text=SURROGATE)
@example(text=TAB_IN_VECTOR)
@example(text=ARABIC_DIGIT)
@example(text=EMPTY_DYNAMICS)
@example(text=AXIS_WITHOUT_XYZ)
@example(text=HUGE_AXIS)
@example(text=NEGATIVE_EFFORT)
@example(text=V12_FIXED_LIMIT)
def test_random_urdf_raises_kinechain_error_or_matches_the_oracle(text: str) -> None:
    event(run_case(text, seed=len(text)).kind)


@settings(FUZZ, max_examples=max(1, CI_EXAMPLES // 4))
@given(text=urdf_texts(max_links=5), encoding=st.sampled_from(ENCODINGS[1:]))
def test_random_urdf_from_a_file(text: str, encoding: str) -> None:
    event(f"{encoding}: " + run_case(text, seed=len(text), encoding=encoding).kind)


@settings(FUZZ, max_examples=max(1, CI_EXAMPLES * 2 // 5))
@given(text=urdf_texts(max_links=6))
def test_random_urdf_with_floating_base(text: str) -> None:
    event(run_case(text, floating_base=True, seed=len(text)).kind)


@FUZZ
@given(text=mutated_texts(), floating_base=st.booleans())
def test_mutated_registry_urdf_raises_kinechain_error_or_matches_the_oracle(
    text: str, floating_base: bool
) -> None:
    event(run_case(text, floating_base=floating_base, seed=len(text), samples=2).kind)


# --------------------------------------------------------------------------- regressions


def test_regression_inputs_now_raise_urdf_errors() -> None:
    for text, fragment in (
        (DEEP_CHAIN, f"at most {MAX_TREE_DEPTH} joints"),
        (QUAT_ORIGIN, "rpy only"),
        (SURROGATE, "lone surrogate"),
        (TAB_IN_VECTOR, "plain spaces"),
        (ARABIC_DIGIT, "is not a number"),
        (EMPTY_DYNAMICS, "neither damping nor friction"),
        (_two_links(_LIM + '<safety_controller soft_lower_limit="0"/>'), "k_velocity"),
        (_two_links('<limit effort="1" velocity="1" lower="0 " upper="1"/>'), "after the number"),
        (_two_links('<origin xyz="1\n0 0"/>' + _LIM), "plain spaces"),
        (_two_links(_LIM, robot_attrs=' version="2.0"'), "unsupported URDF version"),
        (
            "<robot name='r'>" + "<g>" * MAX_XML_DEPTH + "</g>" * MAX_XML_DEPTH + "</robot>",
            "nested",
        ),
        (_chain(MAX_DOF + 1, "continuous"), "degrees of freedom"),
        (AXIS_WITHOUT_XYZ, "no xyz attribute"),
        (HUGE_AXIS, "too long to normalise"),
        (NEGATIVE_EFFORT, "effort is negative"),
        (_two_links(_LIM + '<dynamics friction="-1"/>'), "friction is negative"),
        (V12_FIXED_LIMIT, "lower is above upper"),
        (
            _two_links('<limit effort="1" velocity="1" upper="1"/>', robot_attrs=' version="1.2"'),
            "from URDF 1.2 on",
        ),
        (
            _two_links(
                '<limit effort="1" velocity="1" acceleration="-2"/>',
                robot_attrs=' version="1.2"',
                jtype="continuous",
            ),
            "acceleration is negative",
        ),
    ):
        with pytest.raises(URDFError, match=fragment):
            load(text)


def test_limits_themselves_still_load() -> None:
    assert load(_chain(MAX_TREE_DEPTH)).dof == 0  # as deep as accepted: Pinocchio copes
    assert len(read_urdf(_chain(MAX_DOF, "continuous")).joints) == MAX_DOF  # (1.1 GB to load)
    # a <limit> on a fixed joint is not checked before URDF 1.2 (nor by urdfdom)
    assert load(V12_FIXED_LIMIT.replace(' version="1.2"', "")).dof == 0
    assert load(_two_links('<axis xyz="1e150 0 0"/>' + _LIM)).source.urdf.joints[0].axis == (
        1,
        0,
        0,
    )
    nested = "<robot name='r'><link name='a'/>" + "<g>" * 254 + "</g>" * 254 + "</robot>"
    assert load(nested).link_names == ("a",)
    ok = _two_links('<origin xyz=" 1  0 0 " rpy="&#9;0 0 0"/>' + _LIM, robot_attrs=' version="1.0"')
    assert check(load(ok), samples=2).passed
    # URDF 1.0 ignores quat_xyzw (urdfdom, oracle and kinechain alike)
    ignored = _two_links('<origin xyz="1 2 3" quat_xyzw="0 0 1 0"/>' + _LIM)
    assert check(load(ignored), samples=2).passed


def test_utf16_files_load_and_are_checked_like_text(tmp_path: Path) -> None:
    """A UTF-16 file (BOM and declaration) was refused as "not valid UTF-8"; once read, a
    literal tab inside its numbers slipped past the (byte-level) whitespace check."""
    path = tmp_path / "u16.urdf"
    path.write_bytes(encode_urdf(_two_links('<origin xyz="0 0 1"/>' + _LIM), "utf-16") or b"")
    assert load(path).link_names == ("a", "b")
    path.write_bytes(encode_urdf(TAB_IN_VECTOR, "utf-16") or b"")
    with pytest.raises(URDFError, match="plain spaces"):
        load(path)


def test_deep_chain_does_not_crash_the_process() -> None:
    """The original crash (SIGSEGV at ~3,600 joints) runs in a child process."""
    code = textwrap.dedent(
        f"""
        from kinechain.errors import URDFError
        from kinechain.loading import load
        links = "".join(f'<link name="l{{i}}"/>' for i in range(5001))
        joints = "".join(
            f'<joint name="j{{i}}" type="fixed"><parent link="l{{i}}"/><child link="l{{i+1}}"/></joint>'
            for i in range(5000)
        )
        try:
            load('<robot name="c">' + links + joints + '</robot>')
        except URDFError as exc:
            print("URDFError", "{MAX_TREE_DEPTH}" in str(exc))
        """
    )
    env = {**os.environ, "PYTHONPATH": str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120
    )
    assert done.returncode == 0, (done.returncode, done.stderr[-2000:])
    assert done.stdout.strip() == "URDFError True"


# --------------------------------------------------------------------------- the fuzzers fuzz


def test_generators_cover_both_outcomes_and_every_joint_type() -> None:
    """A fuzzer that only ever rejects (or only loads) tests nothing."""
    src = NumpySource(np.random.default_rng(7))
    outcomes: dict[str, int] = {}
    types: set[str] = set()
    bases = base_texts()
    assert len(bases) >= 5, sorted(bases)  # the registry still has the small robots
    for i in range(150):
        text = random_urdf(src) if i % 2 else mutate_urdf(src, bases[sorted(bases)[i % 5]])
        out = run_case(text, seed=i, samples=1)
        key = "loaded" if out.loaded else str(out.error)
        outcomes[key] = outcomes.get(key, 0) + 1
        if out.loaded:
            types |= {j.type for j in load(text).source.urdf.joints}
    assert outcomes.get("loaded", 0) >= 30, outcomes
    assert outcomes.get("URDFError", 0) >= 30, outcomes
    assert types >= {"fixed", "revolute", "continuous", "prismatic"}, types
    # floating joints are generated, and refused by Robot with a clear URDFError
    with pytest.raises(URDFError, match="does not support floating joints"):
        load(_two_links("", jtype="floating"))


def test_compare_fk_detects_a_wrong_model() -> None:
    """The property can fail: FK of one URDF against the oracle of a slightly different one."""
    text = _two_links('<origin xyz="0 0 1"/><axis xyz="0 1 0"/>' + _LIM)
    other = text.replace('xyz="0 0 1"', 'xyz="0 0 1.000001"')
    compare_fk(load(text), text)
    with pytest.raises(PropertyViolation, match='link "b"'):
        compare_fk(load(text), other)
    with pytest.raises(PropertyViolation, match="oracle refuses"):
        compare_fk(load(text), text.replace('name="r"', ""))


def test_campaign_runs_reports_and_survives_a_crash(tmp_path: Path) -> None:
    """``benchmarks/fuzz_campaign.py``: counts, summary.json, and a worker that dies on a
    case (KINECHAIN_FUZZ_CRASH_AT) is reported with its input and replaced."""
    env = {**os.environ, "KINECHAIN_FUZZ_CRASH_AT": "7"}
    cmd = [sys.executable, str(REPO / "benchmarks" / "fuzz_campaign.py"), "--examples", "30"]
    done = subprocess.run(
        [*cmd, "--workers", "1", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert done.returncode == 1, done.stdout + done.stderr  # 1: a crash was found
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["cases"] == 30
    assert summary["loaded"] + sum(summary["rejected"].values()) == 29
    assert [c["index"] for c in summary["crashes"]] == [7]
    assert "SIGABRT" in summary["crashes"][0]["how"]
    assert (tmp_path / "crash-w0-0.urdf").read_text().lstrip().startswith(("<", "\ufeff"))
    assert "crashes: 1" in done.stdout and "random_floating" in done.stdout


# --------------------------------------------------------------------------- CLI output


WARNING_URDF = """\
<robot name="warny">
  <material name="m"><color rgba="1 0 0 x"/></material>
  <link name="base">
    <visual><geometry><box size="1 1 1"/></geometry><material/></visual>
  </link>
  <link name="tip"/>
  <joint name="j" type="continuous">
    <parent link="base"/><child link="tip"/><origin xyz="0 0 1"/>
  </joint>
</robot>
"""


def _run(args: list[str]) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    return subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, env=env, timeout=120, cwd=REPO
    )


def test_pinocchio_output_never_reaches_the_cli(tmp_path: Path) -> None:
    """urdfdom prints errors for a bad <material> (which kinechain accepts: it ignores
    materials); ``kinechain fk`` must print exactly its own output, and nothing on stderr."""
    path = tmp_path / "warny.urdf"
    path.write_text(WARNING_URDF)
    raw = _run(["-c", f"import pinocchio; pinocchio.buildModelFromUrdf({str(path)!r})"])
    assert raw.returncode == 0 and "material" in raw.stderr.lower()  # it does print

    done = _run(["-m", "kinechain", "fk", str(path), "--json", "--joint", "j=0.5"])
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""
    result = json.loads(done.stdout)  # stdout is exactly one JSON document
    assert result["robot"] == "warny" and set(result["frames"]) == {"base", "tip"}
    assert done.stdout == json.dumps(result, indent=2) + "\n"

    table = _run(["-m", "kinechain", "fk", str(path)])
    assert table.returncode == 0 and table.stderr == ""
    # the CLI's table (faces commit 91ff8ad): a header naming the base frame, the joints
    # used (one: j, not given), one line per frame (base, tip), nothing else
    lines = table.stdout.splitlines()
    assert lines[0] == "warny: poses T_base_<frame> in base frame base [m]"
    assert lines[1].startswith("joints used (1;") and lines[2].split()[0] in ("j", "j*")
    assert [ln.split()[0] for ln in lines[3:]] == ["base", "tip"]
    assert "rror" not in table.stdout and "urdfdom" not in table.stdout


# ------------------------------------------------------- bugs fuzzing found outside urdf.py
# Each was a strict xfail while open; fixed in model.py / check.py / chain.py.


def test_joint_or_link_named_universe_is_refused() -> None:
    text = _chain(2, "revolute").replace('name="j0"', 'name="universe"')
    with pytest.raises(URDFError, match="reserved by Pinocchio"):
        load(text)


def test_joint_named_root_joint_with_floating_base() -> None:
    text = _chain(2, "revolute").replace('name="j0"', 'name="root_joint"')
    compare_fk(load(text, floating_base=True), text)


def test_floating_joints_are_refused_and_planar_joints_load() -> None:
    # a floating joint's value is a 6-D pose (the message names the floating base, not a
    # planar joint); a planar joint loads with the URDF's plane, whatever its axis
    with pytest.raises(URDFError, match="does not support floating joints") as err:
        load(_two_links("", jtype="floating"))
    assert "floating_base=True" in str(err.value) and "planar joint" not in str(err.value)
    for axis in ('<axis xyz="1 0 0"/>', '<axis xyz="0 0 1"/>', '<axis xyz="0.3 -2 0.5"/>', ""):
        text = _two_links('<origin xyz="0.1 0.2 0.3" rpy="0.3 0.2 0.1"/>' + axis, jtype="planar")
        robot = load(text)
        assert robot.joint_names == ("j:x", "j:y", "j:yaw")
        compare_fk(robot, text, samples=4)


def test_long_non_xml_string_is_a_kinechain_error() -> None:
    # neither XML (no "<"), a file, nor a registry name: named as a robot that is not found
    with pytest.raises(RobotNotFoundError, match=r'^Robot "x{20}.*is neither a registry robot'):
        load("x" * 300)
    assert load("\ufeff" + _chain(2, "revolute")).dof == 2  # XML text with a BOM


def test_check_of_a_latin1_or_utf16_file(tmp_path: Path) -> None:
    text = _two_links(_LIM).replace('"b"', '"b\u00e9"')
    for encoding in ("latin-1", "utf-16"):
        path = tmp_path / f"{encoding}.urdf"
        path.write_bytes(encode_urdf(text, encoding) or b"")
        assert check(load(path), samples=1).passed


def test_overflowing_origins_raise_instead_of_nan() -> None:
    # two origins of 1e308 m each would sum to inf: refused at load (MAX_MAGNITUDE)
    text = _chain(2, "revolute").replace('xyz="0 0 0.01"', 'xyz="1e308 1e308 1e308"')
    with pytest.raises(URDFError, match="MAX_MAGNITUDE"):
        load(text)
    # and joint values, with limits unchecked, cannot overflow either
    robot = load(_chain(2, "prismatic"))
    with pytest.raises(ConfigurationError, match="MAX_MAGNITUDE"):
        robot.fk([1e200, 1e200], check_limits=False)
    poses = robot.fk([1e99, 1e99], check_limits=False)  # large but finite
    assert np.isfinite(poses.matrices).all()
