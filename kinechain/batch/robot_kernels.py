"""The kernels a robot holds: chosen once, when the robot is built.

:func:`kernels_for` turns the backend :func:`kinechain.batch.backend.choose` picks into the
object that serves the robot's single queries (:mod:`kinechain.batch.single`): the compiled
one-call kernels (:class:`~kinechain.batch.compiled_single.CompiledSingle`) with numba, the
numpy batch path of one without it. The compiled kernels are compiled on their first use on
a machine, with one line on stderr (:mod:`kinechain.batch.notice`), and loaded from numba's
on-disk cache by every later process.
"""

from __future__ import annotations

import kinechain.batch.backend as backend
from kinechain.batch.single import SingleKernels

__all__ = ["kernels_for"]


def kernels_for(requested: str = "auto") -> SingleKernels:
    """The single-query kernels for ``requested`` (``"auto"``, ``"numba"`` or ``"numpy"``;
    see :func:`kinechain.batch.backend.choose`)."""
    if backend.choose(requested) == "numba":
        from kinechain.batch.compiled_single import CompiledSingle  # imports numba

        return CompiledSingle()
    return SingleKernels()
