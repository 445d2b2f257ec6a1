"""The README's promises: exactly two commands, and its Python example runs as printed."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

README = Path(__file__).resolve().parent.parent / "README.md"


def test_exactly_two_commands():
    section = README.read_text().split("## Two commands")[1].split("\n## ")[0]
    blocks = re.findall(r"```bash\n(.*?)```", section, re.S)
    assert len(blocks) == 2 and all(len(b.strip().splitlines()) == 1 for b in blocks)
    install_and_tour, tests = (b.strip() for b in blocks)
    assert install_and_tour.endswith("kinechain tour") and "pip install ." in install_and_tour
    assert '".[test]"' in tests and tests.endswith("pytest")


def test_python_example_runs_and_prints_the_worked_example():
    code = re.search(r"## In Python\n\n```python\n(.*?)```", README.read_text(), re.S).group(1)
    assert len(code.strip().splitlines()) <= 12
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=300
    ).stdout.splitlines()
    assert out[0] == "[0.8  0.1  1.45]"
    assert out[1].endswith("True")


def test_the_readme_and_docs_stand_on_their_own():
    """A clone has nothing beside it: no path or link out of the repository (``../``)."""
    root = README.parent
    for doc in [README, *sorted((root / "docs").glob("*.md"))]:
        text = doc.read_text()
        assert not re.findall(r"\]\(\.\./", text), doc.name  # a link out of the clone
        assert "shared/seed" not in text, doc.name  # the source document is not in the clone
