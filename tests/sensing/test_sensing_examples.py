"""The sensing examples run and print what they claim (issue 15's calibrated camera)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_calibrated_camera_example():
    pytest.importorskip("yaml")
    out = subprocess.run(
        [sys.executable, str(EXAMPLES / "calibrated_camera.py")],
        capture_output=True, text=True, check=True, timeout=120,
    ).stdout  # fmt: skip
    assert "camera from wrist_camera.yaml: 640x480, plumb_bob (-0.28, 0.07" in out
    # the known markers (0.60, 0.15, 0), (0.55, -0.20, 0), (0.40, 0, 0), (0.68, 0.22, 0)
    for x, y in ((0.6, 0.15), (0.55, -0.2), (0.4, 0.0), (0.68, 0.22)):
        row = rf"\({re.escape(f'{x:+.6f}')}, [+-]{abs(y):.6f}, [+-]0\.000000\)"
        assert re.search(row, out), (x, y, out)
    err = float(re.search(r"largest error vs the known markers: (\S+) m", out).group(1))
    assert err < 1e-8
    assert "trusted: True" in out and "all visible: True" in out
    naive = float(re.search(r"ideal pinhole: up to (\S+) mm off", out).group(1))
    assert naive > 10.0
