"""The examples/ scripts run and print the source document's numbers."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def run(name: str) -> str:
    out = subprocess.run(
        [sys.executable, str(EXAMPLES / name)],
        capture_output=True,
        text=True,
        check=True,
        timeout=120,
    )
    return out.stdout


def test_worked_example_script():
    out = run("worked_example.py")
    assert "base point: [0.8, 0.1, 1.45]" in out
    assert "round trip: [0.3, 0.1, 0.2]" in out
    assert "wrong order refused: FrameMismatchError" in out


def test_three_link_exercise_script():
    out = run("three_link_exercise.py")
    c = math.sqrt(0.5)
    expected = [round(0.4 + 0.3 * c, 4), round(0.3 * c, 4), 1.0]
    assert f"gripper in world: {expected}" in out
