"""Who evaluates a single query: Pinocchio, or a compiled engine installed in its place.

:meth:`Robot.fk`, :meth:`Robot.transform`, :meth:`Robot.at` and :meth:`Robot.jacobian`
compute with Pinocchio (always available, nothing to compile), and a small
:meth:`Robot.fk_batch` takes the batch layer's full path. :meth:`Robot.warm_up` compiles
(or loads from numba's on-disk cache) the batch layer's one-call kernels and installs them
here (:func:`install`): from then on, in this process, those calls hand their joint values
to the engine, which returns the result, or ``None`` where it does not apply (a base pose, a chain deep enough
for drift checks, a value out of bounds, an unknown frame, an input other than a float64
array or a complete dict). On ``None`` the usual path runs and raises its usual error,
so every error is the same with or without an engine.

The robot layer imports nothing above it: the batch layer installs itself here. Both
paths agree to float64 rounding (tested against each other); the engine gives the bits
of ``fk_batch``.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any, Protocol

import numpy as np

from kinechain.robot.layout import RobotLayout

__all__ = ["INSTALLED", "SingleEngine", "current", "install", "using"]


class SingleEngine(Protocol):
    """Evaluates one configuration of a layout, or returns ``None`` so that the Pinocchio
    path runs instead. ``joints`` is what the caller passed (never written); an engine
    takes what it can check itself (the common inputs: a float64 array of shape (dof,) in
    ``joint_names`` order [rad or m], a dict of every joint by name) and returns ``None``
    for the rest."""

    def poses(self, layout: RobotLayout, joints: Any, check_limits: bool) -> np.ndarray | None:
        """``T_base_frame`` of every frame, ``frame_names`` order, shape (F, 4, 4) [m]."""
        ...

    def poses_and_inverses(
        self, layout: RobotLayout, joints: Any, check_limits: bool
    ) -> np.ndarray | None:
        """``T_base_frame`` of every frame and each one's inverse ``T_frame_base``, shape
        (2, F, 4, 4) [m] (what ``Robot.at`` stores)."""
        ...

    def relative(
        self, layout: RobotLayout, joints: Any, target: str, source: str, check_limits: bool
    ) -> np.ndarray | None:
        """``T_target_source``, shape (4, 4) [m]."""
        ...

    def jacobian(
        self, layout: RobotLayout, joints: Any, frame: str, expressed_in: str, check_limits: bool
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """``(J, poses)``: the geometric Jacobian (6, dof) of ``frame``'s origin, both halves
        in ``expressed_in``'s axes, mimic joints folded into their leaders (as
        :func:`kinechain.robot.jacobian.jacobian`), and every frame's pose (F, 4, 4) [m]."""
        ...

    def batch(
        self, layout: RobotLayout, Q: Any, frames: Any, check_limits: bool
    ) -> np.ndarray | None:
        """``fk_batch(Q, frames)`` of a small float64 batch ``Q`` (N, dof), shape
        (N, len(frames), 4, 4) [m] (``frames`` ``None``: the links)."""
        ...


#: ``INSTALLED[0]``: the installed engine, or ``None`` (Pinocchio). One list slot, read
#: without a lock (the hot paths read it directly), replaced with one assignment; change
#: it through :func:`install` or :func:`using`.
INSTALLED: list[SingleEngine | None] = [None]


def current() -> SingleEngine | None:
    """The installed engine, or ``None`` when Pinocchio serves single queries."""
    return INSTALLED[0]


def install(engine: SingleEngine | None) -> None:
    """Make ``engine`` serve single queries in this process (``None``: Pinocchio)."""
    INSTALLED[0] = engine


@contextmanager
def using(engine: SingleEngine | None) -> Iterator[None]:
    """Serve single queries with ``engine`` inside the block, then restore the previous.

    One process-wide slot, not one per thread: nest blocks strictly (as ``with``
    statements do); two blocks that end out of order restore the wrong engine."""
    before = INSTALLED[0]
    INSTALLED[0] = engine
    try:
        yield
    finally:
        INSTALLED[0] = before
