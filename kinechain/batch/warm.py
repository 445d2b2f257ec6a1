"""``Robot.warm_up``: compile the one-call kernels and install the single-query engine, or
say that numba is missing (Pinocchio then keeps serving single queries)."""

from __future__ import annotations

from typing import Any

import kinechain.batch.backend as backend
from kinechain.errors import MissingDependencyError

__all__ = ["warm_up"]


def warm_up(robot: Any) -> float:
    """:func:`kinechain.batch.single.warm_up` for ``robot``; the seconds it took [s].

    Raises:
        MissingDependencyError: numba is not installed.
    """
    if not backend.numba_available():
        raise MissingDependencyError(
            f"{robot.name}.warm_up() compiles numba kernels and needs numba (pip install "
            "numba); without it fk, transform and at keep running on Pinocchio"
        )
    from kinechain.batch.single import warm_up as compile_and_install

    return compile_and_install(robot)
