"""What a snapshot could not embed, and the labelled stand-in boxes drawn in its place.

Two kinds, each one line in :attr:`Snapshot.warnings <kinechain.snapshots.page.Snapshot>`,
one entry on the page's legend and in its facts (``not_embedded``):

* :class:`Refused`: a mesh, texture or material library that
  :mod:`kinechain.urdf.meshes` refused, that is missing or unreadable. A refused mesh is
  replaced by a box at its origin; a refused texture or material leaves its mesh drawn
  without it.
* :class:`Dropped`: a ``<visual>``/``<collision>`` the URDF reader dropped as malformed
  (:attr:`UrdfLink.dropped_visuals <kinechain.urdf.reader.UrdfLink>`), e.g.
  ``<mesh scale="1 1 1 1">``: a box at its link's origin (its own origin is not
  trusted).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from kinechain.errors import KinechainError, URDFError
from kinechain.snapshots.markers import add_label
from kinechain.snapshots.meshcat_api import meshcat_modules, visualizer
from kinechain.snapshots.scene import STAND_IN_COLOR, STAND_INS_PATH, Recorder, node_name, send
from kinechain.urdf.meshes import Refusal

__all__ = ["Refused", "Dropped", "StandIn", "dropped_elements", "add_stand_ins"]

_STRICT_HINT = "or strict=False to draw a stand-in"


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class StandIn:
    """A box drawn where a shape could not be: its link, label and ``placement``
    ``T_link_box`` (4x4 [m], read-only)."""

    link: str
    label: str
    placement: np.ndarray = field(default_factory=lambda: _frozen(np.eye(4)))


@dataclass(frozen=True)
class Refused:
    """A mesh, texture or material library that a link's geometry does not embed."""

    link: str
    prefix: str  # 'robot.urdf:12: link "base": visual ' (the URDF line of the <mesh>)
    refusal: Refusal
    stand_in: bool  # the whole mesh is replaced by a box (else: drawn without a texture)

    def warning(self) -> str:
        """The one-line warning (names the URDF file and line)."""
        what = "drawn as a stand-in box" if self.stand_in else "drawn without it"
        return f"{self.prefix}{self.refusal.describe()}; {what}; {self.refusal.hint}"

    def legend(self) -> str:
        """The legend's line (no local path)."""
        what = "stand-in box" if self.stand_in else f"drawn without its {self.refusal.kind}"
        return f'{what}: link "{self.link}": {self.refusal.short()}'

    def facts(self) -> dict[str, Any]:
        """The page's ``not_embedded`` entry."""
        r = self.refusal
        return {
            "link": self.link,
            "kind": r.kind,
            "reference": r.reference,
            "mesh": r.parent,
            "reason": r.reason,
            "stand_in": self.stand_in,
        }

    def error(self) -> KinechainError:
        """What ``strict=True`` raises (the refusal's class)."""
        err = self.refusal.error(self.prefix)
        return type(err)(f"snapshot: {err}, {_STRICT_HINT}")


@dataclass(frozen=True)
class Dropped:
    """A malformed ``<visual>``/``<collision>`` the URDF reader dropped."""

    link: str
    source: str  # the URDF file as given
    line: int  # the element's start tag
    tag: str  # "visual" | "collision"
    reason: str  # the reader's reason, e.g. '<mesh scale="1 1 1 1">: expected 3 numbers, got 4'
    stand_in: bool = True

    def warning(self) -> str:
        """The one-line warning (names the URDF file and line)."""
        return (
            f'{self.source}:{self.line}: link "{self.link}": malformed <{self.tag}> dropped '
            f"by the URDF reader ({self.reason}); drawn as a stand-in box at the link's origin"
        )

    def legend(self) -> str:
        """The legend's line (no local path)."""
        return f'stand-in box: link "{self.link}": malformed <{self.tag}> (line {self.line})'

    def facts(self) -> dict[str, Any]:
        """The page's ``not_embedded`` entry."""
        return {
            "link": self.link,
            "kind": self.tag,
            "reference": None,
            "mesh": None,
            "reason": f"malformed: {self.reason}",
            "stand_in": True,
            "line": self.line,
        }

    def error(self) -> KinechainError:
        """What ``strict=True`` raises."""
        return URDFError(
            f'snapshot: {self.source}:{self.line}: link "{self.link}": malformed <{self.tag}> '
            f'({self.reason}); fix the element, pass meshes="shapes", {_STRICT_HINT}'
        )

    def box(self) -> StandIn:
        """The stand-in: a box at the link's origin."""
        return StandIn(self.link, f"{self.link}: malformed <{self.tag}> (line {self.line})")


def _reason(warnings: Sequence[str], link: str, tag: str, line: int) -> str:
    """The URDF reader's reason for dropping the element (from its warning), or
    ``"malformed"`` when no warning names it."""
    tail = f"; this <{tag}> (line {line}) is dropped"
    head = f'link "{link}" <{tag}>: '
    for w in warnings:
        if tail in w:
            text = w[: w.index(tail)]
            return text[text.index(head) + len(head) :] if head in text else text
    return "malformed"


def dropped_elements(urdf: Any, tag: str) -> tuple[Dropped, ...]:
    """The ``<tag>`` elements (``"visual"``/``"collision"``) the reader dropped, URDF order."""
    out = []
    for link in urdf.links:
        lines = link.dropped_visuals if tag == "visual" else link.dropped_collisions
        for line in lines:
            reason = _reason(urdf.warnings, link.name, tag, line)
            out.append(Dropped(link.name, str(urdf.source), int(line), tag, reason))
    return tuple(out)


def add_stand_ins(rec: Recorder, boxes: Sequence[StandIn], poses: Any, radius: float) -> list[str]:
    """A labelled box per stand-in at ``poses[link] @ placement`` (base frame); their
    scene paths. ``radius`` [m] is the scene's (the box's side follows it)."""
    if not boxes:
        return []
    mg = meshcat_modules().mg
    side = float(np.clip(0.08 * radius, 0.03, 0.12))
    material = mg.MeshLambertMaterial(color=STAND_IN_COLOR, opacity=0.8, transparent=True)
    paths = []
    for k, box in enumerate(boxes):
        T = np.asarray(poses[box.link].matrix) @ box.placement
        path = f"{STAND_INS_PATH}/{k}_{node_name(box.link)}"
        send(rec, f"{path}/box", mg.Mesh(mg.Box([side, side, side]), material))
        add_label(rec, f"{path}/label", box.label, (0.0, 0.0, side * 1.3), side * 6.0)
        visualizer(rec)[path].set_transform(T)
        paths.append(path)
    return paths
