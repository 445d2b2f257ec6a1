"""Lens models: what every distortion map of normalised image coordinates shares.

A lens maps normalised image coordinates ``(x, y) = (X/Z, Y/Z)`` (optical frame: z forward,
x right, y down) to distorted ones ``(xd, yd)`` [dimensionless]. All-zero coefficients are
the ideal pinhole.

The *field* of a lens is the disc of normalised radii ``r < field_radius`` on which its
distortion map is one-to-one (before the first fold of the radial profile, a zero of its
radial factor, or a pole of ``rational_polynomial``).

Adding a model is one new module plus its registration: the module holds the formula
(arithmetic and ufuncs only, so numba can compile it) and a :class:`LensModel` subclass
(:mod:`kinechain.camera.lens_brown_conrady`, :mod:`kinechain.camera.lens_equidistant`), and
its row in :data:`kinechain.camera.lens_models.LENSES` gives its distortion model name and
coefficient names. Projection, back-projection, undistortion (the numpy solver, damped Newton
on the formula), Jacobians, the resolve and covariance paths and snapshots then serve it; a
branch of the compiled undistortion kernel (:mod:`kinechain.camera.undistort`) is a speed-up
for a model already served, never needed for an answer.
"""

from __future__ import annotations

import abc
import math
from functools import cached_property
from typing import Any

import numpy as np
from numpy.polynomial import polynomial as npoly

from kinechain.camera.pixels import real_list
from kinechain.constants import MAX_MAGNITUDE
from kinechain.errors import SensorError

__all__ = ["LensModel", "REAL_ROOT_TOLERANCE", "smallest_positive_root"]

#: A root of the fold polynomials counts as real when its imaginary part is within this
#: of its magnitude [dimensionless, relative].
REAL_ROOT_TOLERANCE = 1e-9


class LensModel(abc.ABC):
    """A distortion map of normalised image coordinates, ``(x, y) -> (xd, yd)``.

    A subclass names its formula (a function as
    :func:`kinechain.camera.lens_brown_conrady.brown_conrady_map`, written with arithmetic and
    ufuncs only, so numba can compile it), how many coefficients it takes, and
    :meth:`_fold_radius`; everything else (projection, undistortion, Jacobians) is built on
    :meth:`distort` once, by :class:`~kinechain.camera.cameras.CameraIntrinsics`. Adding a
    model: see the module docstring.
    """

    formula: staticmethod
    #: The branch of the compiled undistortion kernel that serves this model
    #: (:data:`kinechain.camera.undistort.COMPILED_MODELS`); -1: none, the numpy solver
    #: (damped Newton on :attr:`formula`) serves it.
    kernel_id: int = -1
    #: Undistort by the bracketed Newton in the angle off axis (a radial map of the angle,
    #: as ``equidistant``) rather than by damped Newton in the image plane.
    angle_solver: bool = False
    n_coefficients: int
    #: How many coefficients the model takes (0: the pinhole).
    sizes: tuple[int, ...]

    def __init__(self, coefficients: Any) -> None:
        """``coefficients`` in ROS/OpenCV order, real and finite, of magnitude at most
        ``MAX_MAGNITUDE``, as many as :attr:`sizes` allows; else a :class:`SensorError`."""
        name = type(self).__name__
        c = real_list(coefficients, f"{name} coefficients")
        if c.size not in self.sizes:
            *most, last = self.sizes[1:]
            counts = f"{', '.join(map(str, most))} or {last}" if most else str(last)
            raise SensorError(
                f"{name} takes {counts} coefficients, got {c.size} (none: the ideal pinhole)"
            )
        if not np.isfinite(c).all() or (c.size and np.abs(c).max() > MAX_MAGNITUDE):
            raise SensorError(
                f"{name} coefficients must be finite and at most MAX_MAGNITUDE = "
                f"{MAX_MAGNITUDE:g} in magnitude, got {c.tolist()}"
            )
        self.coefficients = tuple(c.tolist())
        self.is_identity = not any(self.coefficients)
        c = self.coefficients + (0.0,) * (self.n_coefficients - len(self.coefficients))
        self.c = np.array(c)
        self.c.flags.writeable = False

    def distort(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, ...]:
        """``(xd, yd, dxd/dx, dxd/dy, dyd/dx, dyd/dy)`` at normalised ``(x, y)``, arrays (N,)
        [dimensionless]."""
        return type(self).formula(x, y, self.c)

    @abc.abstractmethod
    def _fold_radius(self) -> float:
        """Smallest normalised radius > 0 where the map stops being one-to-one (inf: never)."""

    @cached_property
    def field_radius(self) -> float:
        """Normalised radius ``r = tan(angle off axis)`` bounding the valid field (inf: none)."""
        return math.inf if self.is_identity else self._fold_radius()


def smallest_positive_root(*polys: np.ndarray) -> float:
    """Smallest real root > 0 of any of the polynomials (ascending coefficients), or inf."""
    best = math.inf
    for c in polys:
        c = npoly.polytrim(np.asarray(c, float), tol=0.0)
        if len(c) < 2:
            continue
        for z in npoly.polyroots(c):
            if abs(z.imag) <= REAL_ROOT_TOLERANCE * max(1.0, abs(z)) and z.real > 0.0:
                best = min(best, float(z.real))
    return best
