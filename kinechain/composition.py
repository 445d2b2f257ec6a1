"""Long chains of transforms without drift: :func:`compose`."""

from __future__ import annotations

from kinechain.constants import REPROJECT_THRESHOLD
from kinechain.errors import ShapeError
from kinechain.transform import Transform

__all__ = ["COMPOSE_CHECK_EVERY", "compose"]

#: ``compose`` measures the accumulated rotation every this many products.
COMPOSE_CHECK_EVERY = 16


def compose(*transforms: Transform) -> Transform:
    """Fold ``T_1 @ T_2 @ ... @ T_n`` left to right with the frame and unit checks of ``@``.

    Long chains do not drift: every :data:`COMPOSE_CHECK_EVERY` products and at the
    end, ``||R^T R - I||_F`` of the running product is measured and, past
    :data:`~kinechain.constants.REPROJECT_THRESHOLD`, the rotation is re-projected
    onto SO(3) (SVD).
    """
    if not transforms:
        raise ShapeError("compose() needs at least one transform")
    out = transforms[0]
    if not isinstance(out, Transform):
        raise ShapeError(f"compose() takes Transform objects, got {type(out).__name__}")
    for k, t in enumerate(transforms[1:], 1):
        if not isinstance(t, Transform):
            raise ShapeError(f"compose() takes Transform objects, got {type(t).__name__}")
        out = out @ t
        if k % COMPOSE_CHECK_EVERY == 0:
            out = _guard_drift(out)
    return _guard_drift(out)


def _guard_drift(T: Transform) -> Transform:
    return T.reprojected() if T.orthogonality_error() > REPROJECT_THRESHOLD else T
