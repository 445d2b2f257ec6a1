"""A sensor the CLI attaches for one call (a frame used as ``--sensor``, or a sensor given
``--camera-info``) is a twin named ``<name>@cli`` inside; every line the user reads
(text, JSON, warnings, errors) names it as the user did."""

from __future__ import annotations

import json
from pathlib import Path

from kinechain.cli import main

YAML = str(Path(__file__).resolve().parents[2] / "examples" / "wrist_camera.yaml")


def test_a_frame_used_as_a_sensor_is_named_as_given_in_errors(capsys):
    for command, extra in (("project", ["--point", "1,1,1"]), ("resolve", ["--pixel", "1,1", "--depth", "1"])):  # fmt: skip
        assert main([command, "ur5_camera", "--sensor", "tool0", *extra]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f'kinechain {command}: error: sensor "tool0" of ur5_camera has no ')
        assert "@cli" not in err and len(err.splitlines()) == 1
    # an untrusted result through a frame: the message says where the points came from
    argv = ["resolve", "ur5_camera", "--sensor", "wrist_3_link", "--point", "1e14,3e13,1e13"]
    assert main([*argv, "--joint=elbow_joint=0.7", "--joint=wrist_1_joint=0.3"]) == 2
    err = capsys.readouterr().err
    assert "resolving 1 point(s) from wrist_3_link into world" in err and "@cli" not in err


def test_a_sensor_given_camera_info_is_named_as_given_in_warnings_and_json(capsys):
    argv = ["resolve", "ur5_camera", "--sensor", "wrist_camera", "--camera-info", YAML]
    argv += ["--point", "120,-50,310"]  # metres given for millimetres: beyond max_range
    assert main(argv) == 0
    out = capsys.readouterr()
    assert out.err.startswith("warning: 1 detection(s) (row(s) [0]) lie up to 336.2 m from ")
    assert 'from sensor "wrist_camera", beyond its max_range' in out.err
    assert "@cli" not in out.err + out.out and "from wrist_camera in the base frame" in out.out
    assert main([*argv, "--json"]) == 0
    out = capsys.readouterr()
    result = json.loads(out.out)
    assert result["sensor"] == "wrist_camera" and "@cli" not in out.out + out.err
    assert 'from sensor "wrist_camera", beyond' in result["warnings"][0]
