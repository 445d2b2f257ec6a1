"""MJCF joint equality constraints as URDF mimic joints.

``<equality><joint joint1="f" joint2="l" polycoef="c0 c1 c2 c3 c4"/>`` holds
``f - f0 = c0 + c1 (l - l0) + c2 (l - l0)^2 + ...`` with ``f0``, ``l0`` the joints' ``ref``
(``qpos0``), so a linear one (``c2 = c3 = c4 = 0``) is the mimic
``f = c1 l + (f0 + c0 - c1 l0)``. A follower of a follower is composed onto the first
leader. Refused (:class:`MJCFUnsupportedError`): a nonlinear polynomial, a constraint
without ``joint2`` (a joint held at a constant), a joint that follows two others. An
inactive constraint (``active="false"``) is left out with a warning.
"""

from __future__ import annotations

from kinechain.errors import MJCFError, MJCFUnsupportedError
from kinechain.mjcf.defaults import Defaults
from kinechain.mjcf.frames import numbers
from kinechain.mjcf.pieces import Joint
from kinechain.mjcf.xml_tree import Element

__all__ = ["apply_equalities"]


def _relation(
    element: Element, attrs: dict[str, str], joints: dict[str, Joint]
) -> tuple[str, str, float, float]:
    """``(follower, leader, multiplier, offset)`` of one ``<equality><joint>``."""
    follower, leader = attrs.get("joint1"), attrs.get("joint2")
    if not follower:
        raise MJCFError(f'{element.where()}: a joint equality needs joint1="..."')
    if not leader:
        raise MJCFUnsupportedError(
            f"{element.where()}: a joint equality without joint2 holds {follower} at a "
            "constant; kinechain has no such joint: remove the joint or the constraint"
        )
    for name in (follower, leader):
        if name not in joints:
            raise MJCFError(
                f'{element.where()}: joint "{name}" is not a hinge or slide joint of the model'
            )
    c = numbers(element, attrs, "polycoef", 5) if "polycoef" in attrs else [0.0, 1.0, 0, 0, 0]
    if any(float(x) != 0.0 for x in c[2:]):
        raise MJCFUnsupportedError(
            f'{element.where()}: polycoef="{attrs["polycoef"]}" couples {follower} to '
            f"{leader} by a nonlinear polynomial; kinechain's mimic joints are linear"
        )
    f0, l0 = joints[follower].ref, joints[leader].ref
    c0, c1 = float(c[0]), float(c[1])
    return follower, leader, c1, f0 + c0 - c1 * l0


def apply_equalities(
    root: Element, defaults: Defaults, joints: dict[str, Joint], warnings: list[str]
) -> None:
    """Set the ``mimic`` of every joint a linear joint equality makes follow another."""
    relations: dict[str, tuple[str, float, float]] = {}
    for equality in root.all("equality"):
        for element in equality.all("joint"):
            attrs = defaults.attributes(element, None)
            if attrs.get("active", "true") == "false":
                warnings.append(f"{element.where()}: an inactive joint equality; left out")
                continue
            follower, leader, m, o = _relation(element, attrs, joints)
            if follower in relations:
                raise MJCFUnsupportedError(
                    f"{element.where()}: joint {follower} already follows "
                    f"{relations[follower][0]}; a joint follows one leader"
                )
            relations[follower] = (leader, m, o)
    for follower in relations:
        leader, m, o = relations[follower]
        seen = {follower}
        while leader in relations:  # compose onto the first leader
            if leader in seen:
                raise MJCFUnsupportedError(
                    f"{root.where()}: joint equalities form a cycle at {leader}"
                )
            seen.add(leader)
            nxt, m2, o2 = relations[leader]
            leader, m, o = nxt, m * m2, m * o2 + o
        joints[follower].mimic = (leader, m, o)
