"""Mesh and texture files a URDF names: where they may be read from, and what they are.

A page kinechain writes (a snapshot) is shared, so it may carry only files that belong to
the robot. This module decides that, without drawing anything:

* **Roots.** A mesh reference is read only from under the robot's own roots: for
  ``package://NAME/...`` the resolved directory of package ``NAME``; for a plain, relative
  or ``file://`` path the nearest ancestor of the URDF file that holds a ``package.xml``,
  or else the URDF file's own directory; plus the roots the caller adds (``mesh_roots``).
  Paths are compared after resolving symlinks and ``..`` (:func:`os.path.realpath`). The
  same rule holds for every file a mesh pulls in: COLLADA ``<init_from>`` textures, OBJ
  ``mtllib`` material libraries and their ``map_*`` images (each against the root of the
  mesh that names it, plus ``mesh_roots``).
* **Content.** Only STL (ASCII or binary), OBJ and COLLADA (``.dae``) meshes and PNG or
  JPEG textures are read, each only when it is a regular file that is what its suffix
  claims: a binary STL whose size matches its triangle count (and whose numbers are
  finite), an ASCII STL made only of STL statements, an OBJ made only of OBJ statements,
  XML with a ``COLLADA`` root and no DTD, PNG/JPEG magic bytes.

Nothing is raised for a refused file: :func:`locate` and :func:`load` return a
:class:`Refusal` that says which file, why, and which option would allow it; the caller
draws a stand-in or raises ``Refusal.error()`` (:class:`~kinechain.errors.UnsafeMeshError`
or :class:`~kinechain.errors.MeshNotFoundError`).

One module per concern, this one gathering their public names: :mod:`~kinechain.urdf.mesh_paths`
(resolution, roots, :func:`locate`, :func:`resolve_mesh`), :mod:`~kinechain.urdf.mesh_refusals`
(:class:`Refusal`, safe reads), :mod:`~kinechain.urdf.mesh_formats` (content sniffing) and
:mod:`~kinechain.urdf.mesh_files` (:func:`load` with textures and material libraries).
They import only the standard library, numpy and :mod:`kinechain.errors`.
"""

from kinechain.urdf.mesh_files import LoadedMesh, load, unchanged
from kinechain.urdf.mesh_formats import (
    BLANK_PNG,
    BLANK_PNG_URI,
    MAX_MESH_FILE_BYTES,
    MESH_FORMATS,
    TEXTURE_FORMATS,
    sniff_image,
    sniff_mesh,
)
from kinechain.urdf.mesh_paths import (
    Located,
    MeshRoots,
    locate,
    package_candidates,
    resolve_mesh,
    robot_roots,
    split_package_uri,
    urdf_root,
)
from kinechain.urdf.mesh_refusals import Refusal

__all__ = [
    "MESH_FORMATS",
    "TEXTURE_FORMATS",
    "MAX_MESH_FILE_BYTES",
    "MeshRoots",
    "Located",
    "LoadedMesh",
    "Refusal",
    "robot_roots",
    "urdf_root",
    "locate",
    "load",
    "unchanged",
    "resolve_mesh",
    "split_package_uri",
    "package_candidates",
    "sniff_mesh",
    "sniff_image",
    "BLANK_PNG",
    "BLANK_PNG_URI",
]
