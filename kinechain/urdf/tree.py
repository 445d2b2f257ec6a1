"""The kinematic tree of a URDF: one root, no link with two parents, no cycle, bounded
depth; mimics that can work; and the order links are visited in.

Every check raises a one-line :class:`~kinechain.errors.URDFError` naming the file, the
line of the joint at fault and what would be valid.
"""

from __future__ import annotations

from collections.abc import Sequence

from kinechain.constants import MAX_MAGNITUDE
from kinechain.errors import MAX_LISTED_CHOICES
from kinechain.urdf.attributes import ReadContext, unknown
from kinechain.urdf.elements import ONE_DOF_TYPES, UrdfJoint, UrdfLink

__all__ = ["MAX_TREE_DEPTH", "check_tree", "check_mimics", "tree_order"]

#: The deepest kinematic tree accepted [joints from the root to the deepest link].
#: Pinocchio's URDF parser recurses once per joint (about 2 KiB of C stack each) and
#: crashes the process (SIGSEGV) near 3,600 joints with an 8 MiB stack, ~950 with 2 MiB.
MAX_TREE_DEPTH = 1000


def check_tree(ctx: ReadContext, links: Sequence[UrdfLink], joints: Sequence[UrdfJoint]) -> str:
    """Check that links and joints form one tree; return the root link."""
    names = [lk.name for lk in links]
    parent_joint = _check_edges(ctx, names, joints)
    _check_cycles(ctx, names, parent_joint)
    root = _single_root(ctx, links, parent_joint)
    _check_depth(ctx, root, names, parent_joint)
    return root


def _check_edges(
    ctx: ReadContext, names: Sequence[str], joints: Sequence[UrdfJoint]
) -> dict[str, UrdfJoint]:
    """Parent and child links exist and differ; each link has one parent joint at most.
    Returns child link -> its parent joint."""
    known = set(names)
    parent_joint: dict[str, UrdfJoint] = {}
    for j in joints:
        what = f'joint "{j.name}"'
        for role, link in (("parent", j.parent), ("child", j.child)):
            if link not in known:
                raise ctx.error(
                    j.line, what, f'{role} link "{link}" ' + unknown("link", link, names)
                )
        if j.parent == j.child:
            raise ctx.error(
                j.line, what, f'parent and child are the same link "{j.child}" (a cycle)'
            )
        other = parent_joint.get(j.child)
        if other is not None:
            raise ctx.error(
                j.line,
                what,
                f'link "{j.child}" is already the child of joint "{other.name}" (line '
                f"{other.line}); a link can be the child of only one joint (URDF is a tree; "
                "close loops outside the URDF)",
            )
        parent_joint[j.child] = j
    return parent_joint


def _check_cycles(
    ctx: ReadContext, names: Sequence[str], parent_joint: dict[str, UrdfJoint]
) -> None:
    """Follow parents from every link (each link walked once); a walk that comes back
    onto itself is a cycle, reported at its first joint in the document."""
    state: dict[str, int] = {}  # 1: on the current walk, 2: known to reach a root
    for start in names:
        walk: list[str] = []
        link = start
        while state.get(link) is None and link in parent_joint:
            state[link] = 1
            walk.append(link)
            link = parent_joint[link].parent
        if state.get(link) == 1:  # came back onto the current walk
            loop = walk[walk.index(link) :]
            loop_joints = [parent_joint[lk] for lk in loop]
            first = min(loop_joints, key=lambda j: j.line)
            chain = " <- ".join([f'"{lk}"' for lk in loop] + [f'"{loop[0]}"'])
            raise ctx.error(
                first.line,
                f'joint "{first.name}"',
                "the joints "
                + ", ".join(f'"{j.name}"' for j in sorted(loop_joints, key=lambda j: j.line))
                + f" form a cycle (child <- parent: {chain}); a URDF must be a tree",
            )
        for lk in walk:
            state[lk] = 2


def _single_root(
    ctx: ReadContext, links: Sequence[UrdfLink], parent_joint: dict[str, UrdfJoint]
) -> str:
    """The one link that is the child of no joint."""
    roots = [lk for lk in links if lk.name not in parent_joint]
    if len(roots) > 1:
        listed = ", ".join(f'"{lk.name}" (line {lk.line})' for lk in roots[:MAX_LISTED_CHOICES])
        if len(roots) > MAX_LISTED_CHOICES:
            listed += f", ... ({len(roots) - MAX_LISTED_CHOICES} more)"
        raise ctx.error(
            roots[1].line,
            None,
            f"{len(roots)} root links (links that are the child of no joint): {listed}; "
            "a URDF has exactly one root; connect the others with joints",
        )
    return roots[0].name


def _check_depth(
    ctx: ReadContext, root: str, names: Sequence[str], parent_joint: dict[str, UrdfJoint]
) -> None:
    """Refuse trees deeper than :data:`MAX_TREE_DEPTH` (they crash Pinocchio's parser)."""
    depth: dict[str, int] = {root: 0}
    for start in names:
        walk: list[str] = []
        link = start
        while link not in depth:
            walk.append(link)
            link = parent_joint[link].parent
        d = depth[link]
        for lk in reversed(walk):
            d += 1
            depth[lk] = d
    deepest = max(names, key=depth.__getitem__)
    if depth[deepest] <= MAX_TREE_DEPTH:
        return
    link = deepest
    while depth[link] > MAX_TREE_DEPTH + 1:
        link = parent_joint[link].parent
    j = parent_joint[link]
    raise ctx.error(
        j.line,
        f'joint "{j.name}"',
        f'the tree is {depth[deepest]} joints deep (root "{root}" to link "{deepest}"); '
        f"kinechain accepts at most {MAX_TREE_DEPTH} joints from the root to any link "
        "(deeper trees overflow the stack of Pinocchio's recursive URDF parser)",
    )


def _fmt(x: float) -> str:
    return f"{x:.12g}"


def _mimic_path(path: Sequence[UrdfJoint]) -> str:
    """``j3 mimics j2 which mimics j1``."""
    return f"{path[0].name} mimics " + " which mimics ".join(p.name for p in path[1:])


def check_mimics(ctx: ReadContext, joints: Sequence[UrdfJoint]) -> None:
    """Leaders exist and are 1-DoF, followers are 1-DoF, no chains and no cycles."""
    by_name = {j.name: j for j in joints}
    for j in joints:
        if j.mimic is not None:
            _check_leader(ctx, j, by_name)
    for j in joints:
        if j.mimic is not None and by_name[j.mimic.joint].mimic is not None:
            _refuse_chain(ctx, j, by_name)
    for j in joints:
        if j.mimic is not None:
            _check_reach(ctx, j, by_name[j.mimic.joint])


def _check_reach(ctx: ReadContext, j: UrdfJoint, leader: UrdfJoint) -> None:
    """The follower's value ``multiplier * leader + offset`` stays within ``MAX_MAGNITUDE``
    [rad or m] over the leader's limits, as every joint value must (beyond it, forward
    kinematics overflows to NaN poses); ``multiplier`` and ``offset`` themselves are
    bounded so for an unlimited leader."""
    assert j.mimic is not None
    m, o = j.mimic.multiplier, j.mimic.offset
    bound = f"MAX_MAGNITUDE = {MAX_MAGNITUDE:g}"
    what = f'joint "{j.name}"'
    for attr, value in (("multiplier", m), ("offset", o)):
        if abs(value) > MAX_MAGNITUDE:
            raise ctx.error(
                j.line,
                what,
                f'<mimic {attr}="{value:g}"> is beyond {bound}; the follower\'s values '
                f"(multiplier x leader + offset) would overflow forward kinematics",
            )
    if leader.lower is None or leader.upper is None:
        return
    reach = max(abs(m * leader.lower + o), abs(m * leader.upper + o))
    if reach > MAX_MAGNITUDE:
        raise ctx.error(
            j.line,
            what,
            f'<mimic multiplier="{m:g}" offset="{o:g}">: over the limits '
            f'[{leader.lower:g}, {leader.upper:g}] of "{leader.name}" the follower\'s value '
            f"(multiplier x leader + offset) reaches {reach:g}, beyond {bound}; forward "
            "kinematics would overflow",
        )


def _check_leader(ctx: ReadContext, j: UrdfJoint, by_name: dict[str, UrdfJoint]) -> None:
    """The follower ``j`` is 1-DoF and its leader exists, is another joint and is 1-DoF."""
    assert j.mimic is not None
    what = f'joint "{j.name}"'
    if j.type not in ONE_DOF_TYPES:
        raise ctx.error(
            j.line,
            what,
            f"a {j.type} joint cannot mimic another joint; only revolute, continuous and "
            "prismatic joints can",
        )
    leader = by_name.get(j.mimic.joint)
    if leader is None:
        raise ctx.error(
            j.line,
            what,
            f'mimics joint "{j.mimic.joint}", which '
            + unknown("joint", j.mimic.joint, list(by_name)),
        )
    if leader is j:
        raise ctx.error(j.line, what, "mimics itself (a mimic cycle)")
    if leader.type not in ONE_DOF_TYPES:
        raise ctx.error(
            j.line,
            what,
            f'mimics joint "{leader.name}", which is {leader.type} (line {leader.line}); '
            "a mimic leader must be revolute, continuous or prismatic",
        )


def _refuse_chain(ctx: ReadContext, j: UrdfJoint, by_name: dict[str, UrdfJoint]) -> None:
    """``j`` mimics a mimic: a cycle, or a chain with the equivalent direct mimic."""
    what = f'joint "{j.name}"'
    path = [j]
    seen = {j.name}
    while path[-1].mimic is not None:
        nxt = by_name[path[-1].mimic.joint]
        if nxt.name in seen:
            loop = path[[p.name for p in path].index(nxt.name) :]
            raise ctx.error(j.line, what, f"mimic cycle: {_mimic_path(loop + [nxt])}")
        path.append(nxt)
        seen.add(nxt.name)
    multiplier, offset = 1.0, 0.0
    for p in path[:-1]:
        assert p.mimic is not None
        offset += multiplier * p.mimic.offset
        multiplier *= p.mimic.multiplier
    raise ctx.error(
        j.line,
        what,
        f"mimic chains are not supported: {_mimic_path(path)}; "
        f"make {j.name} mimic {path[-1].name} with multiplier {_fmt(multiplier)} "
        f"and offset {_fmt(offset)}",
    )


def tree_order(
    root: str, joints: Sequence[UrdfJoint], siblings: str = "document"
) -> tuple[str, ...]:
    """Link names root first, every parent before its children (depth-first pre-order).

    ``siblings="document"`` visits the children of a link in the document order of their
    joints; ``siblings="name"`` sorted by joint name, the order urdfdom, and so
    Pinocchio, builds its joints in.
    """
    if siblings not in ("document", "name"):
        raise ValueError(f'siblings must be "document" or "name", not {siblings!r}')
    children: dict[str, list[tuple[str, str]]] = {}
    for j in joints:
        children.setdefault(j.parent, []).append((j.name, j.child))
    if siblings == "name":
        for kids in children.values():
            kids.sort()
    order: list[str] = []
    stack = [root]
    while stack:
        name = stack.pop()
        order.append(name)
        stack.extend(child for _, child in reversed(children.get(name, ())))
    return tuple(order)
