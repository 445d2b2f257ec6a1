"""kinechain.urdf: reading and validating robot files before Pinocchio sees them.

* :func:`read_urdf` (:mod:`~kinechain.urdf.reader`) -> :class:`UrdfRobot`
  (:mod:`~kinechain.urdf.document`) of :class:`UrdfLink` and :class:`UrdfJoint`
  (:mod:`~kinechain.urdf.elements`); the steps: XML with line numbers
  (:mod:`~kinechain.urdf.xml_nodes`), the source (:mod:`~kinechain.urdf.sources`),
  attributes (:mod:`~kinechain.urdf.attributes`), ``<link>`` (:mod:`~kinechain.urdf.links`),
  ``<joint>`` (:mod:`~kinechain.urdf.joints`), the tree (:mod:`~kinechain.urdf.tree`);
* mesh files: :mod:`~kinechain.urdf.meshes` (:func:`resolve_mesh`, roots, content checks);
* SRDF named states: :mod:`~kinechain.urdf.srdf`, :mod:`~kinechain.urdf.srdf_states`;
* xacro expansion without ROS: :mod:`~kinechain.urdf.xacro_files`.

Modules of this package import each other by their full path, never through this file.
"""

from kinechain.urdf.document import UrdfRobot
from kinechain.urdf.elements import (
    GEOMETRY_KINDS,
    JOINT_TYPES,
    UrdfGeometry,
    UrdfJoint,
    UrdfLink,
    UrdfMimic,
)
from kinechain.urdf.mesh_paths import resolve_mesh
from kinechain.urdf.reader import MAX_DOF, read_urdf
from kinechain.urdf.srdf import Srdf, find_srdf, read_srdf
from kinechain.urdf.srdf_states import (
    base_pose,
    get_named_configuration,
    named_configurations,
    robot_named_configurations,
)
from kinechain.urdf.tree import MAX_TREE_DEPTH
from kinechain.urdf.xacro_files import (
    XacroExpansion,
    expand_xacro,
    expand_xacro_detailed,
    is_xacro_path,
    looks_like_xacro,
    package_search_dirs,
)
from kinechain.urdf.xml_nodes import MAX_XML_DEPTH

__all__ = [
    "read_urdf",
    "UrdfRobot",
    "UrdfJoint",
    "UrdfLink",
    "UrdfMimic",
    "UrdfGeometry",
    "JOINT_TYPES",
    "GEOMETRY_KINDS",
    "MAX_DOF",
    "MAX_TREE_DEPTH",
    "MAX_XML_DEPTH",
    "resolve_mesh",
    "Srdf",
    "read_srdf",
    "find_srdf",
    "named_configurations",
    "robot_named_configurations",
    "get_named_configuration",
    "base_pose",
    "XacroExpansion",
    "expand_xacro",
    "expand_xacro_detailed",
    "is_xacro_path",
    "looks_like_xacro",
    "package_search_dirs",
]
