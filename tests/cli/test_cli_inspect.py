"""``kinechain robots ROBOT``: one robot's joints, limits and units, mimic relations, frames,
sensors and intrinsics, named states, base frame, floating base, DOF and files, against the
URDF, SRDF and sensors.json text read here with ElementTree and json (not through kinechain)."""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from kinechain.cli import main
from kinechain.robot.registry import get_entry

ROBOTS = Path(__file__).resolve().parents[2] / "robots"
SENSORS = json.loads((ROBOTS / "sensors.json").read_text())


def run_json(capsys, argv: list[str]) -> dict:
    assert main(argv) == 0, capsys.readouterr().err
    return json.loads(capsys.readouterr().out)


def _urdf_joints(path: Path) -> dict[str, dict]:
    """The moving joints of a URDF file: type, limits (None: none), mimic, parent, child."""
    out = {}
    for j in ET.parse(path).getroot().findall("joint"):
        if j.get("type") == "fixed":
            continue
        lim, mimic = j.find("limit"), j.find("mimic")
        bounded = j.get("type") != "continuous" and lim is not None
        out[j.get("name")] = {
            "type": j.get("type"),
            "lower": float(lim.get("lower", 0)) if bounded else None,
            "upper": float(lim.get("upper", 0)) if bounded else None,
            "mimic": None
            if mimic is None
            else {
                "joint": mimic.get("joint"),
                "multiplier": float(mimic.get("multiplier", 1)),
                "offset": float(mimic.get("offset", 0)),
            },
            "parent": j.find("parent").get("link"),
            "child": j.find("child").get("link"),
        }
    return out


def _rows(out: dict) -> dict[str, dict]:
    return {r.pop("name"): r for r in out["joints"]}


def test_the_tour_arm_against_its_urdf_and_sensors_file(capsys):
    out = run_json(capsys, ["robots", "ur5_camera", "--json"])
    urdf = get_entry("ur5_camera").urdf
    expected = _urdf_joints(urdf)
    rows = _rows(out)
    assert {n: {k: v for k, v in r.items() if k != "unit"} for n, r in rows.items()} == expected
    assert {r["unit"] for r in rows.values()} == {"rad"}
    assert (out["base_frame"], out["floating_base"], out["dof"]) == ("world", False, 6)
    assert [j["name"] for j in out["joint_names"]] == list(expected)  # --joints order
    assert out["files"] == {
        "urdf": str(urdf),
        "srdf": None,
        "sensors": str(urdf.parent / "sensors.json"),  # installed beside the URDF
    }
    assert (urdf.parent / "sensors.json").read_bytes() == (ROBOTS / "sensors.json").read_bytes()
    links = [link.get("name") for link in ET.parse(urdf).getroot().findall("link")]
    frames = {f["name"]: f["kind"] for f in out["frames"]}
    assert {n for n, k in frames.items() if k == "link"} == set(links)
    (declared,) = SENSORS["robots"]["ur5_camera"]
    (sensor,) = out["sensors"]
    assert frames[declared["name"]] == "sensor"
    assert (sensor["name"], sensor["parent"]) == (declared["name"], declared["parent"])
    for key, value in declared["intrinsics"].items():
        assert sensor["intrinsics"][key] == value
    # optical_from_body: the fixed body-to-optical rotation rpy (-pi/2, 0, -pi/2) (sensors.json)
    assert declared["optical_from_body"] and declared["rpy"] == [0.0, 0.0, 0.0]
    assert sensor["rpy"] == pytest.approx([-math.pi / 2, 0, -math.pi / 2], abs=1e-12)
    assert sensor["xyz"] == declared["xyz"]


def test_text_names_limits_units_mimics_and_the_joints_order(capsys):
    assert main(["robots", "parallel_gripper"]) == 0
    text = capsys.readouterr().out
    joints = _urdf_joints(ROBOTS / "parallel_gripper.urdf")
    for name, j in joints.items():
        (line,) = [x for x in text.splitlines() if x.split()[:2] == [name, j["type"]]]
        unit = "m" if j["type"] == "prismatic" else "rad"
        if j["lower"] is None:
            assert f"unlimited [{unit}]" in line
        else:
            assert f"[{j['lower']:g}, {j['upper']:g}] [{unit}]" in line
        assert f"{j['parent']} -> {j['child']}" in line
        m = j["mimic"]
        if m is not None:
            sign = "-" if m["offset"] < 0 else "+"
            relation = f"{m['multiplier']:g} * {m['joint']} {sign} {abs(m['offset']):g}"
            assert line.endswith(f"mimics {m['joint']}: {relation}"), line
    independent = [n for n, j in joints.items() if j["mimic"] is None]
    order = ", ".join(
        f"{n} [{'m' if joints[n]['type'] == 'prismatic' else 'rad'}]" for n in independent
    )
    assert f"--joints order ({len(independent)} values): {order}\n" in text


def test_panda_states_sensor_intrinsics_and_srdf_file(capsys):
    out = run_json(capsys, ["robots", "panda", "--json"])
    entry = get_entry("panda")
    srdf = Path(out["files"]["srdf"])
    assert srdf.is_file() and out["files"]["urdf"] == str(entry.urdf)
    root = ET.parse(srdf).getroot()
    states = {
        gs.get("name"): {j.get("name"): float(j.get("value")) for j in gs.iter("joint")}
        for gs in root.iter("group_state")
    }
    assert out["named_configurations"] == states
    assert _rows(out)["panda_finger_joint1"]["unit"] == "m"
    assert out["joint_names"][-1] == {"name": "panda_finger_joint1", "unit": "m", "neutral": 0.0}
    (declared,) = SENSORS["robots"]["panda"]
    (sensor,) = out["sensors"]
    assert sensor["intrinsics"]["distortion"] == declared["intrinsics"]["distortion"]
    assert sensor["intrinsics"]["distortion_model"] == "plumb_bob"
    assert sensor["max_range"] == declared["max_range"]
    assert sensor["rpy"] == pytest.approx(declared["rpy"], abs=1e-12)
    assert main(["robots", "panda"]) == 0
    text = capsys.readouterr().out
    assert "camera: fx 605, fy 607.5, cx 321.3, cy 238.9, skew 0 [px]; image 640 x 480 px; " in text
    (line,) = [x for x in text.splitlines() if x.startswith("  default: ")]
    assert sorted(line[len("  default: ") :].split(", ")) == sorted(
        f"{j}={v:g}" for j, v in states["default"].items()
    )


def test_a_floating_base_robot_and_a_robot_file(capsys, tmp_path):
    out = run_json(capsys, ["robots", "solo12", "--json"])
    assert (out["base_frame"], out["floating_base"], out["dof"]) == ("world", True, 12)
    assert out["frames"][0] == {"name": "world", "kind": "base"}
    path = tmp_path / "arm.urdf"
    path.write_text((ROBOTS / "three_link_arm.urdf").read_text())
    out = run_json(capsys, ["robots", str(path), "--json"])
    assert out["source"] == "file" and out["files"] == {
        "urdf": str(path),
        "srdf": None,
        "sensors": None,
    }
    assert list(_rows(out)) == list(_urdf_joints(path))
    assert main(["robots", "pandaa"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith('kinechain robots: error: Robot "pandaa" is neither')


def test_load_options_without_a_robot_are_refused(capsys, tmp_path):
    for flag in (["--srdf", str(ROBOTS / "sensors.json")], ["--xacro"], ["--xacro-arg", "a=1"]):
        assert main(["robots", *flag]) == 2
        err = capsys.readouterr().err.splitlines()
        assert err == [
            "kinechain robots: error: --srdf, --xacro, --xacro-arg and --package-dir go with a "
            "robot to inspect: kinechain robots ROBOT --srdf FILE"
        ]


def test_a_xacro_file_names_the_file_it_was_expanded_from(capsys, tmp_path):
    path = tmp_path / "arm.urdf.xacro"
    path.write_text(
        '<robot name="arm" xmlns:xacro="http://www.ros.org/wiki/xacro">'
        '<xacro:property name="l" value="0.5"/><link name="base"/><link name="b"/>'
        '<joint name="j" type="prismatic"><parent link="base"/><child link="b"/>'
        '<origin xyz="${l} 0 0"/><limit lower="-0.1" upper="0.2" effort="1" velocity="1"/>'
        "</joint></robot>"
    )
    out = run_json(capsys, ["robots", str(path), "--json"])
    assert out["files"]["urdf"] == str(path)
    assert out["joints"] == [
        {"name": "j", "type": "prismatic", "unit": "m", "lower": -0.1, "upper": 0.2,
         "mimic": None, "parent": "base", "child": "b"}
    ]  # fmt: skip
