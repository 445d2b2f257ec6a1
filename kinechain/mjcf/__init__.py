"""kinechain.mjcf: MuJoCo's MJCF models read into kinechain's validated URDF description.

* :func:`read_mjcf` (:mod:`~kinechain.mjcf.reader`) -> :class:`MjcfReading`: the URDF
  description Pinocchio's model is built from, the floating base, the cameras;
* the steps: the document and its includes (:mod:`~kinechain.mjcf.xml_tree`), numbers,
  compiler and frames (:mod:`~kinechain.mjcf.frames`), default classes
  (:mod:`~kinechain.mjcf.defaults`), bodies and joints (:mod:`~kinechain.mjcf.bodies`),
  geoms (:mod:`~kinechain.mjcf.geoms`), cameras (:mod:`~kinechain.mjcf.cameras`), joint
  equalities (:mod:`~kinechain.mjcf.equality`), the URDF text (:mod:`~kinechain.mjcf.urdf_text`).

Modules of this package import each other by their full path, never through this file.
"""

from kinechain.mjcf.reader import MjcfReading, read_mjcf
from kinechain.mjcf.xml_tree import looks_like_mjcf

__all__ = ["MjcfReading", "looks_like_mjcf", "read_mjcf"]
