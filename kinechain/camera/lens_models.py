"""The lens models kinechain knows, one row each: a distortion model's name, its lens class
and its coefficient names in ROS/OpenCV order.

A new camera model is one module (its formula and :class:`~kinechain.camera.lens.LensModel`
subclass, see :mod:`kinechain.camera.lens`) plus its row in :data:`LENSES`. Every reader of
the models (``CameraIntrinsics``, camera_info files, the calibration-file reader) looks them
up here when it is called.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from types import MappingProxyType

from kinechain.camera.lens import LensModel
from kinechain.camera.lens_brown_conrady import BrownConrady
from kinechain.camera.lens_equidistant import Equidistant

__all__ = ["DISTORTION_MODELS", "LENSES", "LENS_MODELS", "LensRow"]


@dataclass(frozen=True)
class LensRow:
    """One distortion model: its lens class and its coefficient names (ROS/OpenCV order)."""

    lens: type[LensModel]
    coefficients: tuple[str, ...]


#: Distortion model name -> its row.
LENSES: Mapping[str, LensRow] = MappingProxyType(
    {
        "plumb_bob": LensRow(BrownConrady, ("k1", "k2", "p1", "p2", "k3")),
        "rational_polynomial": LensRow(
            BrownConrady, ("k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6")
        ),
        "equidistant": LensRow(Equidistant, ("k1", "k2", "k3", "k4")),
    }
)


class _Column(Mapping):
    """A read-only view of one field of every row of :data:`LENSES`, read when asked."""

    def __init__(self, field: str) -> None:
        self._field = field

    def __getitem__(self, model: str) -> object:
        return getattr(LENSES[model], self._field)

    def __iter__(self) -> Iterator[str]:
        return iter(LENSES)

    def __len__(self) -> int:
        return len(LENSES)

    def __repr__(self) -> str:
        return repr(dict(self))


#: Distortion model name -> its coefficient names, in ROS/OpenCV order (a view of LENSES).
DISTORTION_MODELS: Mapping[str, tuple[str, ...]] = _Column("coefficients")
#: Distortion model name -> its lens class (a view of LENSES).
LENS_MODELS: Mapping[str, type[LensModel]] = _Column("lens")
