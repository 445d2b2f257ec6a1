"""The registry is data: unique names, the loaders' names, the README table matches it."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from kinechain import RobotNotFoundError
from kinechain.robot.registry import DEFAULT_ROBOT, erd_robots_dir, get_entry, registry

README = Path(__file__).resolve().parents[2] / "README.md"


def test_every_shipped_urdf_has_exactly_one_entry():
    shipped = sorted(erd_robots_dir().glob("**/*.urdf"))
    assert len(shipped) >= 60
    erd_entries = [e for e in registry().values() if e.source == "example-robot-data"]
    assert sorted(e.urdf for e in erd_entries) == shipped


def test_loader_names_point_at_the_documented_files():
    expected = {
        "panda": "panda.urdf",
        "ur5": "ur5_robot.urdf",
        "ur10": "ur10_robot.urdf",
        "kinova": "kinova.urdf",
        "pr2": "pr2.urdf",
        "tiago": "tiago.urdf",
        "talos": "talos_reduced.urdf",
        "solo12": "solo12.urdf",
        "anymal": "anymal.urdf",
        "go2": "go2.urdf",
        "g1": "g1_29dof_rev_1_0.urdf",
        "double_pendulum_continuous": "double_pendulum_continuous.urdf",
    }
    for name, filename in expected.items():
        entry = get_entry(name)
        assert entry.urdf.name == filename and entry.urdf.is_file()
    assert get_entry("talos").floating_base and not get_entry("panda").floating_base


def test_rule_names_are_predictable():
    reg = registry()
    assert reg["so100"].urdf.name == "so100.urdf"
    assert reg["xarm7"].urdf.name == "xarm7.urdf"
    # a stem already taken gets its package prefix: ur3.urdf vs the loaders' ur3
    assert reg["ur_ur3"].urdf.name == "ur3.urdf"
    for name in reg:
        assert re.fullmatch(r"[a-z0-9_]+", name), name


def test_own_robots_ship_with_the_package():
    for name in ("worked_example_arm", "three_link_arm", DEFAULT_ROBOT, "mj_arm7"):
        entry = get_entry(name)
        assert entry.source == "kinechain" and entry.urdf.is_file()


def test_unknown_name_suggests():
    with pytest.raises(RobotNotFoundError, match='did you mean "talos"'):
        get_entry("tallos")


def test_readme_table_matches_the_registry():
    text = README.read_text()
    table = text.split("<!-- robot-table:start -->")[1].split("<!-- robot-table:end -->")[0]
    rows = {}
    for line in table.strip().splitlines()[2:]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        rows[cells[0].strip("`")] = cells[1:]
    reg = registry()
    assert list(rows) == list(reg)
    for name, (source, floating, description) in rows.items():
        e = reg[name]
        assert (source, floating == "yes", description) == (
            e.source,
            e.floating_base,
            e.description,
        )
