"""``robot.source``: where a robot came from, as one frozen value that pickles with it."""

from __future__ import annotations

import copy
import dataclasses
import pickle
from pathlib import Path

import pytest

import kinechain as kc
from kinechain.robot.registry import get_entry

DATA = Path(__file__).resolve().parents[1] / "urdf" / "data" / "xacro"
DEMO_PKG = DATA / "demo_description"
DEMO = DEMO_PKG / "urdf" / "arm.urdf.xacro"

ARM = """<robot name="solo_arm"><link name="a"/><link name="b"/>
  <joint name="j" type="continuous"><parent link="a"/><child link="b"/></joint></robot>"""


def test_a_registry_robot_names_its_file_entry_srdf_and_format():
    robot = kc.load("panda")
    src = robot.source
    entry = get_entry("panda")
    assert src.format == "urdf" and src.entry == entry
    assert src.path == str(entry.urdf) and src.urdf.name == "panda"
    assert src.srdf is not None and src.srdf.state_names == ("default",)
    assert set(entry.package_dirs) <= set(src.package_dirs)
    with pytest.raises(dataclasses.FrozenInstanceError):
        src.format = "mjcf"  # type: ignore[misc]


def test_text_and_xacro_sources_say_what_was_read(tmp_path):
    text = kc.load(ARM).source
    assert (text.format, text.path, text.entry, text.srdf) == ("urdf", "<string>", None, None)
    assert text.package_dirs == ()
    path = tmp_path / "solo_arm.urdf"
    path.write_text(ARM)
    from_file = kc.load(path).source
    assert from_file.path == str(path) and from_file.package_dirs == (tmp_path.resolve(),)
    xacro = kc.load(DEMO, package_dirs={"demo_description": DEMO_PKG}).source
    assert xacro.format == "xacro" and xacro.urdf.name == "demo_arm"


@pytest.mark.parametrize("clone", [lambda r: pickle.loads(pickle.dumps(r)), copy.deepcopy])
def test_the_source_travels_with_a_pickled_robot(clone):
    robot = kc.load(DEMO, package_dirs={"demo_description": DEMO_PKG})
    twin = clone(robot)
    assert twin.source.format == "xacro" and twin.source.path == robot.source.path
    assert twin.source.urdf.text == robot.source.urdf.text
    assert twin.source.package_dirs == robot.source.package_dirs
