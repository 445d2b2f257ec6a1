"""Optional dependencies of the records layer, and the compiled kernel's thread count."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

import numpy as np

from kinechain.errors import ConfigurationError, optional_import

__all__ = ["INSTALL", "check_threads", "kernel_threads", "need"]

#: The pip command of each optional extra.
INSTALL = {"dataset": 'pip install "kinechain[dataset]"', "logs": 'pip install "kinechain[logs]"'}


def need(module: str, extra: str = "dataset") -> Any:
    """Import ``module`` or raise :class:`MissingDependencyError`, one line naming the extra
    to install (:func:`kinechain.errors.optional_import`); ``extra`` names the package that
    needs it (``kinechain.dataset``, ``kinechain.logs``)."""
    return optional_import(module, f"kinechain.{extra}", extra)


def check_threads(n: Any) -> None:
    """Refuse a ``kernel_threads`` that is neither ``None`` nor a whole number >= 1."""
    if n is None:
        return
    if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ConfigurationError(
            f"kernel_threads must be a whole number >= 1 (or None: numba's own setting), got {n!r}"
        )


@contextlib.contextmanager
def kernel_threads(n: int | None) -> Iterator[None]:
    """Run the compiled FK kernel on ``n`` threads in this (calling) thread.

    ``None`` leaves numba's setting; without numba (the numpy backend) nothing changes.
    Anything but ``None`` or a whole number >= 1 is a ConfigurationError.
    """
    check_threads(n)
    if n is None:
        yield
        return
    try:
        import numba
    except ImportError:  # pragma: no cover - the numpy backend has no threads
        yield
        return
    old = numba.get_num_threads()
    numba.set_num_threads(max(1, min(int(n), numba.config.NUMBA_NUM_THREADS)))
    try:
        yield
    finally:
        numba.set_num_threads(old)
