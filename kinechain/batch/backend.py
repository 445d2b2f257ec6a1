"""The one place the backend is chosen: ``"numba"`` (compiled, :mod:`kinechain.batch.kernels`)
when numba imports, else ``"numpy"`` (:mod:`kinechain.batch.numpy_backend`).

A robot's kernels are chosen once, when it is built (:func:`choose` through
:func:`kinechain.batch.robot_kernels.kernels_for`); the batch calls' ``backend=`` argument
goes through the same function."""

from __future__ import annotations

from kinechain.errors import ConfigurationError, MissingDependencyError

__all__ = ["BACKENDS", "choose", "numba_available"]

#: Backends the batch calls accept.
BACKENDS = ("auto", "numpy", "numba")

_NUMBA: list[bool] = []


def numba_available() -> bool:
    """Whether the compiled backend can run (numba imports); checked once."""
    if not _NUMBA:
        try:
            import kinechain.batch.kernels  # noqa: F401
        except ImportError:
            _NUMBA.append(False)
        else:
            _NUMBA.append(True)
    return _NUMBA[0]


def choose(backend: str = "auto", call: str = "fk_batch") -> str:
    """``"numba"`` or ``"numpy"`` for the ``backend`` argument of ``call``:
    ``"auto"`` takes numba when installed. Raises :class:`ConfigurationError` for an
    unknown name, :class:`MissingDependencyError` for ``"numba"`` without numba."""
    if backend not in BACKENDS:
        raise ConfigurationError(f"backend must be one of {list(BACKENDS)}, got {backend!r}")
    if backend == "numpy":
        return backend
    if numba_available():
        return "numba"
    if backend == "numba":
        raise MissingDependencyError(
            f'{call}(backend="numba") needs numba (pip install numba); backend="numpy" or '
            '"auto" works without it'
        )
    return "numpy"
