""":class:`UrdfRobot`: a validated URDF document, its links and joints in document order."""

from __future__ import annotations

from dataclasses import dataclass, field

from kinechain.checks import lookup
from kinechain.errors import FrameNotFoundError, JointNotFoundError
from kinechain.urdf.elements import UrdfJoint, UrdfLink
from kinechain.urdf.tree import tree_order

__all__ = ["UrdfRobot"]


@dataclass(frozen=True)
class UrdfRobot:
    """A validated URDF: a tree of links joined by joints.

    ``source`` is the file path as given, or ``"<string>"`` for XML text; ``links`` and
    ``joints`` are in document order (only top-level ``<joint>`` elements are
    kinematic joints; those inside ``<transmission>`` or ``<gazebo>`` are not);
    ``root`` is the one link that is the child of no joint; ``text`` is the XML
    text that was read. ``warnings`` are one-line messages
    (``file:line: element: what was wrong; what kinechain did``) about what was read
    leniently because it does not touch kinematics (see :func:`read_urdf`).
    ``display_name`` is the ``name=`` given to :func:`read_urdf` (e.g.
    ``"robot.urdf.xacro (expanded)"``), ``None`` when none was; :attr:`label` is what
    messages call the source.
    """

    name: str
    source: str
    links: tuple[UrdfLink, ...]
    joints: tuple[UrdfJoint, ...]
    root: str
    text: str = field(repr=False)
    warnings: tuple[str, ...] = ()
    display_name: str | None = None
    _joint_index: dict[str, UrdfJoint] = field(init=False, repr=False, compare=False)
    _link_index: dict[str, UrdfLink] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_joint_index", {j.name: j for j in self.joints})
        object.__setattr__(self, "_link_index", {lk.name: lk for lk in self.links})

    @property
    def label(self) -> str:
        """The name messages give the source: ``display_name``, else ``source``."""
        return self.source if self.display_name is None else self.display_name

    @property
    def link_names(self) -> tuple[str, ...]:
        """Link names in document order."""
        return tuple(lk.name for lk in self.links)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint names in document order."""
        return tuple(j.name for j in self.joints)

    def joint(self, name: str) -> UrdfJoint:
        """The joint called ``name``; :class:`JointNotFoundError` (with suggestions) if none."""
        return lookup(self._joint_index, name, JointNotFoundError, self.name, self.joint_names)

    def link(self, name: str) -> UrdfLink:
        """The link called ``name``; :class:`FrameNotFoundError` (with suggestions) if none."""
        return lookup(
            self._link_index, name, FrameNotFoundError, self.name, self.link_names, "link"
        )

    def tree_order(self, *, siblings: str = "document") -> tuple[str, ...]:
        """Link names root first, every parent before its children.

        Depth-first pre-order. ``siblings="document"`` (default) visits the
        children of a link in the document order of their joints;
        ``siblings="name"`` visits them sorted by joint name, which is the order
        urdfdom, and so Pinocchio, builds its joints in.
        """
        return tree_order(self.root, self.joints, siblings)
