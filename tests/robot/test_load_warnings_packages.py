"""kc.load: the caller's package_dirs find a plain URDF's package:// meshes, and the warnings
kept on robot.warnings are issued through Python's warnings too (KinechainWarning, pointing
at the line that called load)."""

from __future__ import annotations

import struct
import warnings

import pytest

import kinechain as kc
from kinechain.errors import KinechainWarning
from kinechain.snapshots import Meshes, snapshot
from kinechain.urdf.mesh_paths import resolve_mesh

MESH = "package://meshpkg/meshes/part.stl"


def _binary_stl() -> bytes:
    """A one-triangle binary STL (80-byte header, count, normal, 3 vertices, attribute)."""
    header = b"kinechain package_dirs test".ljust(80, b" ")
    triangle = struct.pack("<12fH", 0, 0, 1, 0, 0, 0, 0.1, 0, 0, 0, 0.1, 0, 0)
    return header + struct.pack("<I", 1) + triangle


def _robot_and_package(tmp_path):
    """``robot/arm.urdf`` (no package.xml anywhere above it) whose visual is ``MESH``, and
    ``share/meshpkg/meshes/part.stl``, a package folder the URDF's own directory does not hold."""
    stl = tmp_path / "share" / "meshpkg" / "meshes" / "part.stl"
    stl.parent.mkdir(parents=True)
    stl.write_bytes(_binary_stl())
    urdf = tmp_path / "robot" / "arm.urdf"
    urdf.parent.mkdir()
    urdf.write_text(
        '<robot name="arm"><link name="base"><visual><geometry>'
        f'<mesh filename="{MESH}"/></geometry></visual></link></robot>'
    )
    return urdf, stl


@pytest.mark.parametrize("form", ["sequence", "mapping"])
def test_package_dirs_find_the_meshes_of_a_plain_urdf(tmp_path, form):
    urdf, stl = _robot_and_package(tmp_path)
    share = tmp_path / "share"
    given = [share] if form == "sequence" else {"meshpkg": share / "meshpkg"}
    robot = kc.load(urdf, package_dirs=given)
    assert robot.source.package_dirs == (share, urdf.parent)  # the caller's, then the URDF's folder
    found = resolve_mesh(MESH, urdf_dir=urdf.parent, package_dirs=robot.source.package_dirs)
    assert found == stl
    # the snapshot embeds the real file: strict=True refuses any stand-in
    snap = snapshot(robot, tmp_path / "arm.html", meshes=Meshes(strict=True))
    assert snap.warnings == ()
    # without package_dirs the mesh is not found, and only a stand-in could be drawn
    alone = kc.load(urdf)
    assert alone.source.package_dirs == (urdf.parent,)
    with pytest.raises(kc.MeshNotFoundError, match="package directories: "):
        resolve_mesh(MESH, urdf_dir=urdf.parent, package_dirs=alone.source.package_dirs)


SRDF = """<robot name="arm"><group_state name="home" group="all">
  <joint name="j" value="0.5"/><joint name="elbow" value="0.1"/>
</group_state></robot>"""

ARM = """<robot name="arm"><link name="a"/><link name="b"/>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"""


def test_load_warnings_are_python_warnings_attributed_to_the_caller(tmp_path):
    srdf = tmp_path / "arm.srdf"
    srdf.write_text(SRDF)
    with pytest.warns(KinechainWarning) as caught:
        robot = kc.load(ARM, srdf=srdf)  # the line the warning names
    line = test_load_warnings_are_python_warnings_attributed_to_the_caller.__code__.co_firstlineno
    assert len(robot.warnings) == 1 and "elbow" in robot.warnings[0]
    assert [str(w.message) for w in caught] == list(robot.warnings)
    assert {(w.filename, w.lineno) for w in caught} == {(__file__, line + 4)}
    # a category callers can raise on or silence
    with warnings.catch_warnings():
        warnings.simplefilter("error", KinechainWarning)
        with pytest.raises(KinechainWarning, match='Joint "elbow" is not a joint of arm'):
            kc.load(ARM, srdf=srdf)
        warnings.simplefilter("ignore", KinechainWarning)
        assert kc.load(ARM, srdf=srdf).warnings == robot.warnings  # still kept on the robot
    # a registry robot's warnings too; a robot without warnings issues none
    with pytest.warns(KinechainWarning) as humanoid:
        kept = kc.load("simple_humanoid").warnings
    assert len(kept) == 4 and [str(w.message) for w in humanoid] == list(kept)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert kc.load(ARM).warnings == ()
