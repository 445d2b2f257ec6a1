"""A camera_info YAML file is small and plain: its size is bounded and YAML aliases (whose
expansion is unbounded: "billion laughs") are refused, one SensorError naming the file, one
line and exit 2 on the command line."""

from __future__ import annotations

from pathlib import Path

import pytest

from kinechain.camera.camera_info import MAX_CAMERA_INFO_BYTES
from kinechain.camera.cameras import CameraIntrinsics
from kinechain.cli import main
from kinechain.errors import SensorError

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "wrist_camera.yaml"
CLI_CALLS = (
    ["resolve", "ur5_camera", "--sensor", "wrist_camera", "--pixel", "320,240", "--depth", "1"],
    ["project", "ur5_camera", "--sensor", "wrist_camera", "--point", "0.5,0.2,0.3"],
)


def alias_bomb(levels: int) -> str:
    """A camera_info whose K data is 9**(levels + 1) numbers written in a few lines: each
    level a list of nine aliases of the one before (levels=8: 387,420,489 numbers)."""
    lines = ["image_width: 640", "image_height: 480", "a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1]"]
    names = "abcdefghijklmnopqrstuvwxyz"
    for prev, name in zip(names[:levels], names[1 : levels + 1]):
        lines.append(f"{name}: &{name} [" + ", ".join([f"*{prev}"] * 9) + "]")
    lines += ["camera_matrix: {rows: 3, cols: 3, data: *" + names[levels] + "}"]
    lines += ["distortion_coefficients: {rows: 1, cols: 5, data: [0, 0, 0, 0, 0]}"]
    return "\n".join(lines) + "\n"


def one_error_line(capsys, path: Path, fragment: str) -> None:
    for argv in CLI_CALLS:
        assert main([*argv, "--camera-info", str(path)]) == 2
        out = capsys.readouterr()
        lines = out.err.splitlines()
        assert out.out == "" and len(lines) == 1, out.err
        assert lines[0].startswith(f"kinechain {argv[0]}: error: camera_info file {path} ")
        assert fragment in lines[0]


def test_yaml_aliases_are_refused(tmp_path, capsys):
    """The alias bomb (a 592-byte file of 387 million numbers with 8 levels) took 425 s and
    6.2 GB, or ended in numpy's _ArrayMemoryError; a 4-level one here. Any alias is refused,
    at its line, before anything is expanded."""
    pytest.importorskip("yaml")
    path = tmp_path / "bomb.yaml"
    path.write_text(alias_bomb(4))
    with pytest.raises(SensorError, match=r"uses the YAML alias \*a \(line 4\): aliases are"):
        CameraIntrinsics.from_camera_info(path)
    one_error_line(capsys, path, "uses the YAML alias *a (line 4)")
    merge = tmp_path / "merge.yaml"  # a merge key is an alias too
    merge.write_text("base: &b {rows: 1, cols: 5, data: [0, 0, 0, 0, 0]}\nd: {<<: *b}\n")
    with pytest.raises(SensorError, match=rf"camera_info file {merge} uses the YAML alias \*b"):
        CameraIntrinsics.from_camera_info(merge)


def test_camera_info_files_are_bounded_in_size(tmp_path, capsys):
    """A camera_info of MAX_CAMERA_INFO_BYTES loads; one byte more is refused before it is
    read (a 16.7 MB file took 354 s and 2.7 GB to load)."""
    pytest.importorskip("yaml")
    assert MAX_CAMERA_INFO_BYTES == 65536
    text = EXAMPLE.read_text()
    at_limit = tmp_path / "padded.yaml"
    at_limit.write_text(text + "#" * (MAX_CAMERA_INFO_BYTES - len(text.encode()) - 1) + "\n")
    assert at_limit.stat().st_size == MAX_CAMERA_INFO_BYTES
    assert CameraIntrinsics.from_camera_info(at_limit) == CameraIntrinsics.from_camera_info(EXAMPLE)
    over = tmp_path / "over.yaml"
    over.write_text(at_limit.read_text() + "\n")
    with pytest.raises(
        SensorError, match=r"is 65537 bytes, more than the MAX_CAMERA_INFO_BYTES = 65536 bytes"
    ):
        CameraIntrinsics.from_camera_info(over)
    one_error_line(capsys, over, "is 65537 bytes, more than the MAX_CAMERA_INFO_BYTES = 65536")
