"""The README's inverse-kinematics example runs and prints what it says."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

README = Path(__file__).resolve().parents[2] / "README.md"


def test_the_readme_example_solves_the_grasp_and_the_candidates():
    code = re.search(r"## Inverse kinematics\n\n```python\n(.*?)```", README.read_text(), re.S)
    out = subprocess.run([sys.executable, "-c", code.group(1)], capture_output=True, text=True,
                         check=True, timeout=600).stdout.splitlines()  # fmt: skip
    assert out[0] == "True True True True"
    assert out[2] == "100"
