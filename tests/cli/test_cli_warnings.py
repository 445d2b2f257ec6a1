"""Warnings on stderr: about what the user chose in full, about files the user did not choose
(a listing's registry files, SRDF states other than ``--config``'s) in one summary line;
``--verbose`` shows them, ``--quiet`` silences them; each warning is printed once.

The expected counts come from the files' text (ElementTree), not from kinechain."""

from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

from kinechain.cli import main
from kinechain.robot.registry import get_entry, registry

HUMANOID_SRDF = get_entry("simple_humanoid").urdf.parent.parent / "srdf" / "simple_humanoid.srdf"


def _limits(urdf) -> dict[str, tuple[float, float]]:
    root = ET.parse(urdf).getroot()
    out = {}
    for j in root.iter("joint"):
        lim = j.find("limit")
        if j.get("type") in ("revolute", "prismatic") and lim is not None:
            out[j.get("name")] = (float(lim.get("lower", 0)), float(lim.get("upper", 0)))
    return out


def _states_outside_limits() -> dict[str, list[str]]:
    """simple_humanoid's SRDF states: the joints each sets outside the URDF's limits."""
    limits = _limits(get_entry("simple_humanoid").urdf)
    out: dict[str, list[str]] = {}
    for gs in ET.parse(HUMANOID_SRDF).getroot().iter("group_state"):
        for j in gs.iter("joint"):
            lo, hi = limits.get(j.get("name"), (-1e300, 1e300))
            if not lo - 1e-9 <= float(j.get("value")) <= hi + 1e-9:
                out.setdefault(gs.get("name"), []).append(j.get("name"))
    return out


def _stderr(capsys, argv: list[str]) -> list[str]:
    assert main(argv) == 0
    return capsys.readouterr().err.splitlines()


def test_fk_summarises_the_srdf_states_not_asked_for(capsys):
    outside = _states_outside_limits()
    assert list(outside) == ["half_sitting"] and len(outside["half_sitting"]) == 4
    assert _stderr(capsys, ["fk", "simple_humanoid"]) == [
        "warning: 4 warnings about SRDF states not asked for (half_sitting); --verbose shows them"
    ]
    full = _stderr(capsys, ["fk", "simple_humanoid", "--verbose"])
    assert len(full) == 4 and all('state "half_sitting": joint "' in line for line in full)
    assert [line.split('joint "')[1].split('"')[0] for line in full] == outside["half_sitting"]
    assert _stderr(capsys, ["--quiet", "fk", "simple_humanoid"]) == []


def test_the_state_asked_for_shows_its_own_warnings_in_full(capsys):
    argv = ["fk", "simple_humanoid", "--config", "half_sitting", "--no-check-limits"]
    lines = _stderr(capsys, argv)
    assert len(lines) == 4 and all(line.startswith("warning: ") for line in lines)
    assert all('state "half_sitting"' in line for line in lines)
    assert all(line.endswith("use it with --no-check-limits") for line in lines)  # CLI words
    assert _stderr(capsys, [*argv, "--quiet"]) == lines  # about the user's own choice


def test_a_listing_summarises_the_registry_files_in_one_line(capsys):
    full = _stderr(capsys, ["robots", "--verbose"])
    assert len(full) >= 20 and all(line.startswith("warning: ") for line in full)
    # every line names a file of the registry (an example-robot-data or kinechain file)
    folders = {str(e.urdf.parent.parent) for e in registry().values()}
    assert all(any(f in line for f in folders) for line in full)
    assert _stderr(capsys, ["robots"]) == [
        f"warning: {len(full)} warnings about the registry's files; --verbose shows them"
    ]
    assert _stderr(capsys, ["robots", "--quiet"]) == []


def test_verbose_and_quiet_together_are_one_usage_line(capsys):
    assert main(["--verbose", "fk", "ur5", "--quiet"]) == 2
    out = capsys.readouterr()
    assert out.out == ""
    assert out.err.splitlines() == ["kinechain: error: give --verbose or --quiet, not both"]


@pytest.mark.parametrize("flag", ["--verbose", "--quiet"])
def test_help_lists_the_global_flags(capsys, flag):
    assert main(["fk", "--help"]) == 0
    assert f"  {flag}  " in capsys.readouterr().out


def test_each_warning_is_printed_once_even_with_python_warnings_shown():
    """kc.load also issues its warnings through Python's warnings (KinechainWarning); with
    every Python warning shown (-W always) the CLI still prints each line once."""
    argv = ["fk", "simple_humanoid", "--config", "half_sitting", "--no-check-limits"]
    run = subprocess.run(
        [sys.executable, "-W", "always", "-m", "kinechain", *argv], capture_output=True, text=True
    )
    assert run.returncode == 0, run.stderr
    lines = run.stderr.splitlines()
    assert len(lines) == 4 and all(line.startswith("warning: ") for line in lines), run.stderr


def test_snapshot_prints_a_far_detections_warning_once_in_its_own_flags(tmp_path, capsys):
    # (120, -50, 310) given as metres is |p| = sqrt(113000) = 336.15 m from the camera: far
    # beyond its 20 m range, and the snapshot command (which has no --unit) says so once.
    page = tmp_path / "page.html"
    argv = ["snapshot", "ur5_camera", "--sensor", "wrist_camera", "--point", "120,-50,310"]
    assert main([*argv, "-o", str(page)]) == 0
    lines = [line for line in capsys.readouterr().err.splitlines() if line.startswith("warning")]
    assert lines == [
        'warning: 1 detection(s) (row(s) [0]) lie up to 336.2 m from sensor "wrist_camera", '
        "beyond its max_range of 20 m; were they given in millimetres? give --point in metres "
        "(kinechain snapshot has no --unit)"
    ]
    assert page.is_file()
