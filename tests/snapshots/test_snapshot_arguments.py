"""Snapshot arguments of the wrong kind: one KinechainError naming the argument, nothing
written (raw TypeError/AttributeError/UnicodeEncodeError/OverflowError before; a negative
or asymmetric covariance was drawn as if it were one)."""

from __future__ import annotations

import numpy as np
import pytest

from kinechain import (
    BasePoints,
    ConfigurationError,
    Meshes,
    OutputPathError,
    ShapeError,
    load,
    snapshot,
)


@pytest.fixture
def arm():
    return load("worked_example_arm")


def test_arguments_of_the_wrong_kind(arm, tmp_path):
    page = tmp_path / "page.html"
    cases = [
        (OutputPathError, "path must be a file path, got int", {"path": 1}),
        (ConfigurationError, "title must be text, got int", {"title": 1}),
        (ConfigurationError, "UTF-8 cannot encode \\(a lone surrogate\\)", {"title": "\ud800"}),
        (ConfigurationError, "frames must be a frame name or a list of names", {"frames": 1}),
        (ConfigurationError, "sensors must be a frame name or a list of names", {"sensors": 1}),
        (ConfigurationError, "mesh_roots must be directory paths", {"meshes": Meshes(mesh_roots=1)}),
        (ShapeError, "points must be finite and within MAX_MAGNITUDE", {"points": [[1e308, 0, 0]]}),
        (ShapeError, "symmetric positive semi-definite",
         {"points": BasePoints([[0, 0, 1.0]], -np.eye(3))}),
        (ShapeError, r"symmetric positive semi-definite \[m\^2\] \(asymmetry 0.5",
         {"points": BasePoints([[0, 0, 1.0]], [[1, 0.5, 0], [0, 1, 0], [0, 0, 1.0]])}),
    ]  # fmt: skip
    for error, match, kw in cases:
        kw = {"path": page, **kw}
        with pytest.raises(error, match=match):
            snapshot(arm, **kw)
        assert not page.exists()


def test_what_is_still_accepted(arm, tmp_path):
    page = tmp_path / "page.html"
    s = snapshot(
        arm,
        page,
        frames=None,
        title="Ünïcode arm",
        points=BasePoints([[1e3, 0, 0]], np.eye(3) * 1e-4),
        meshes=Meshes(mesh_roots=str(tmp_path)),
    )
    assert page.stat().st_size == s.size_bytes and "Ünïcode arm" in page.read_text("utf-8")


def test_a_path_the_file_system_cannot_name(arm, tmp_path):
    with pytest.raises(OutputPathError, match="cannot be a file name here"):
        snapshot(arm, str(tmp_path / "\ud800.html"), meshes="shapes")
