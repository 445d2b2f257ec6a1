"""The CLI's promise: every user error is one line on stderr and exit 2, naming the flag.

Each case runs ``main([...])`` in-process (capsys) and counts stderr lines; the pipe,
full-disk and FIFO cases run ``python -m kinechain`` in a real subprocess.
"""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from kinechain import JointLimitError, RobotNotFoundError
from kinechain.cli import main
from kinechain.cli.bounds import (
    EXIT_BROKEN_PIPE,
    MAX_BENCH_N,
    MAX_DRIFT_ITERATIONS,
    MAX_SAMPLES,
    MAX_SIGMA,
)
from kinechain.robot.registry import get_entry
from kinechain.verify import oracle

CAMERA = ["resolve", "worked_example_arm", "--sensor", "wrist_camera"]
PIXELS = ["resolve", "ur5_camera", "--sensor", "wrist_camera", "--pixel", "443,117"]


def one_error_line(
    capsys: pytest.CaptureFixture[str], argv: list[str], fragment: str, command: str = ""
) -> str:
    """Run ``main(argv)``: exit 2, nothing on stdout, one line on stderr holding ``fragment``
    that starts ``kinechain COMMAND: error: `` (``command`` defaults to ``argv[0]``)."""
    assert main(argv) == 2
    out = capsys.readouterr()
    assert out.out == ""
    assert "Traceback" not in out.err
    lines = out.err.splitlines()
    assert len(lines) == 1, out.err
    assert lines[0].startswith(f"kinechain {command or argv[0]}: error: "), lines[0]
    assert fragment in lines[0], lines[0]
    return lines[0]


def kinechain(*args: str, **kwargs) -> subprocess.CompletedProcess:
    """``python -m kinechain ARGS`` in a subprocess (120 s at most)."""
    return subprocess.run(
        [sys.executable, "-m", "kinechain", *args], timeout=120, check=False, **kwargs
    )


# ------------------------------------------------------------- numeric arguments
@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["check", "ur5", "--samples", "-1"], f"argument --samples: -1 is out of range: give a whole number from 0 to {MAX_SAMPLES}"),
        (["check", "ur5", "--samples", "1000000000000"], "argument --samples: 1000000000000 is out of range"),
        (["check", "ur5", "--samples", "2.5"], "argument --samples: '2.5' is not a whole number"),
        (["check", "ur5", "--samples", "abc"], "argument --samples: 'abc' is not a whole number"),
        (["check", "ur5", "--seed", "-1"], "argument --seed: -1 is out of range"),
        (["check", "ur5", "--seed", "1e3"], "argument --seed: '1e3' is not a whole number (write 1000)"),
        (["drift", "--seed", "-1"], "argument --seed: -1 is out of range"),
        (["drift", "--iterations", "a"], "argument --iterations: 'a' is not a whole number"),
        (["drift", "--iterations", ""], "argument --iterations: expected comma-separated whole numbers"),
        (["drift", "--iterations", "1e3"], "argument --iterations: '1e3' is not a whole number (write 1000)"),
        (["drift", "--iterations", "10,,20"], "argument --iterations: an empty item in '10,,20'"),
        (["drift", "--iterations", "100000000000"], f"from 1 to {MAX_DRIFT_ITERATIONS}"),
        (["bench", "--n", "1000000000000"], f"argument --n: 1000000000000 is out of range: give a whole number from 1 to {MAX_BENCH_N}"),
        (["bench", "--n", "1e3"], "argument --n: '1e3' is not a whole number (write 1000)"),
        (["bench", "--n", "9" * 5000], "argument --n: 9999999999999999999999999999999999999999... (5000 characters) is out of range"),
    ],
)  # fmt: skip
def test_whole_number_arguments(capsys, argv, fragment):
    one_error_line(capsys, argv, fragment)


@pytest.mark.parametrize(
    ("extra", "fragment"),
    [
        (["--joint-sigma", "1e200"], f"argument --joint-sigma: 1e200 is out of range: give one sigma from 0 to {MAX_SIGMA:g}"),
        (["--joint-sigma", "nan"], "argument --joint-sigma: 'nan' is not a finite number"),
        (["--joint-sigma", "-0.1"], "argument --joint-sigma: -0.1 is out of range"),
        (["--point", "1e300,0,0"], "argument --point: expected 3 finite comma-separated numbers X,Y,Z"),
        (["--point", "1,2,3,4"], "argument --point: expected 3 finite comma-separated numbers X,Y,Z, got '1,2,3,4'"),
        (["--point", "-0.1,0,0.5"], "goes after '=', e.g. --point=-0.1,0,0.5"),
        (["--point", "1,2,3", "--unit", "inch"], "argument --unit: 'inch' is not a length unit; valid units: cm, m, mm"),
        (["--point", "1,2,3", "--unit", ""], "argument --unit: '' is not a length unit"),
    ],
)  # fmt: skip
def test_resolve_point_arguments(capsys, extra, fragment):
    line = one_error_line(capsys, [*CAMERA, *extra], fragment)
    assert "unit=" not in line and "_sigma" not in line


@pytest.mark.parametrize(
    ("extra", "fragment"),
    [
        (["--depth", "nan"], "argument --depth: 'nan' is not a finite number"),
        (["--depth", "1", "--depth-sigma", "-1"], "argument --depth-sigma: -1 is out of range"),
        (["--depth", "1", "--pixel-sigma", "nan"], "argument --pixel-sigma: 'nan' is not a finite number"),
        (["--depth", "1", "--pixel-sigma", "1e300"], "argument --pixel-sigma: 1e300 is out of range"),
        (["--depth", "1e300"], "argument --depth: 1e300 is out of range (|value| <= 1e+100)"),
    ],
)  # fmt: skip
def test_resolve_pixel_arguments(capsys, extra, fragment):
    one_error_line(capsys, [*PIXELS, *extra], fragment)


@pytest.mark.parametrize(
    ("extra", "fragment"),
    [
        (["--joint", "panda_joint1=1_0"], "argument --joint: panda_joint1: '1_0' is not a number"),
        (["--joint", "panda_joint1=0x10"], "argument --joint: panda_joint1: '0x10' is not a number"),
        (["--joint", "panda_joint1=1e400"], "argument --joint: panda_joint1: 1e400 is out of range"),
        (["--joint", "panda_joint1=inf"], "argument --joint: panda_joint1: 'inf' is not a finite number"),
        (["--joint", "=1"], "argument --joint: expected NAME=VALUE, got '=1'"),
        (["--joint", "panda_joint1=0.1", "--joint", "panda_joint1=0.2"], "--joint panda_joint1 is given twice (0.1 and 0.2)"),
        (["--frames", ""], "argument --frames: expected comma-separated names, got ''"),
        (["--frames", "panda_hand,,panda_link0"], "argument --frames: an empty name in 'panda_hand,,panda_link0'"),
    ],
)  # fmt: skip
def test_fk_joint_and_frame_arguments(capsys, extra, fragment):
    one_error_line(capsys, ["fk", "panda", *extra], fragment)


def test_usage_errors_are_one_line(capsys):
    one_error_line(capsys, ["fk"], "the following arguments are required: ROBOT|URDF_PATH")
    one_error_line(capsys, ["snapshot", "panda", "--meshes", "wire", "-o", "x.html"], "--meshes")
    one_error_line(capsys, ["fk", "panda", "--bogus"], "unrecognized arguments: --bogus")
    assert main([]) == 2
    err = capsys.readouterr().err
    assert err.splitlines() == ["kinechain: error: the following arguments are required: COMMAND"]


def test_check_refuses_names_with_all_and_bad_names_before_any_work(capsys):
    one_error_line(
        capsys, ["check", "ur5", "--all"], "name robots to check or pass --all, not both"
    )
    # the unknown name fails first: no progress line for ur5 was printed, ur5 was not checked
    one_error_line(capsys, ["check", "ur5", "nosuch", "--json"], 'Robot "nosuch"')


# --------------------------------------------------------------------- output paths
def test_snapshot_output_is_a_directory_or_missing_or_under_a_file(capsys, tmp_path):
    argv = ["snapshot", "worked_example_arm", "--meshes", "shapes", "-o"]
    one_error_line(
        capsys, [*argv, str(tmp_path)], f"argument -o/--output: {tmp_path} is a directory"
    )
    missing = tmp_path / "nodir" / "x.html"
    one_error_line(
        capsys, [*argv, str(missing)], f'-o/--output: directory "{missing.parent}" does not exist'
    )
    afile = tmp_path / "afile"
    afile.write_text("keep")
    one_error_line(
        capsys, [*argv, str(afile / "x.html")], f"-o/--output: {afile / 'x.html'}: Not a directory"
    )
    one_error_line(capsys, [*argv, ""], "argument -o/--output: an empty path")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"] and afile.read_text() == "keep"


def _unwritable_dir(tmp_path: Path) -> Path:
    """A directory this process cannot create files in (root ignores mode bits: /sys)."""
    ro = tmp_path / "ro"
    ro.mkdir(mode=0o500)
    for d in (ro, Path("/sys")):
        try:
            (d / "probe").touch()
        except OSError:
            return d
        (d / "probe").unlink()
    pytest.skip("no unwritable directory on this machine")


def test_snapshot_output_in_an_unwritable_directory(capsys, tmp_path):
    d = _unwritable_dir(tmp_path)
    argv = ["snapshot", "worked_example_arm", "--meshes", "shapes", "-o", str(d / "x.html")]
    line = one_error_line(capsys, argv, "-o")
    assert str(d) in line and ("not writable" in line or "ermission denied" in line)


def test_snapshot_output_fifo_and_device_are_refused_and_kept(capsys, tmp_path):
    fifo = tmp_path / "page.html"
    os.mkfifo(fifo)
    argv = ["snapshot", "worked_example_arm", "--meshes", "shapes", "-o", str(fifo)]
    one_error_line(capsys, argv, f"argument -o/--output: {fifo} is a FIFO, not a regular file")
    assert stat.S_ISFIFO(fifo.stat().st_mode)
    dev = tmp_path / "null"
    try:
        os.mknod(dev, stat.S_IFCHR | 0o600, os.makedev(1, 3))  # a private /dev/null
    except PermissionError:
        return  # mknod needs root (CAP_MKNOD)
    argv[-1] = str(dev)
    one_error_line(capsys, argv, f"argument -o/--output: {dev} is a character device")
    assert stat.S_ISCHR(dev.stat().st_mode)


def test_drift_plot_into_a_missing_directory_or_onto_a_directory(capsys, tmp_path):
    png = tmp_path / "nodir" / "drift.png"
    argv = ["drift", "--iterations", "10", "--plot"]
    one_error_line(
        capsys, [*argv, str(png)], f'argument --plot: directory "{png.parent}" does not exist'
    )
    one_error_line(capsys, [*argv, str(tmp_path)], f"argument --plot: {tmp_path} is a directory")


def test_drift_plot_onto_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "drift.png"
    os.mkfifo(fifo)  # nobody reads it: opening it for writing would block forever
    done = kinechain(
        "drift", "--iterations", "10", "--plot", str(fifo), capture_output=True, text=True
    )
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.splitlines() == [
        f"kinechain drift: error: argument --plot: {fifo} is a FIFO, not a regular file; "
        "give a new path or a regular file"
    ]


def test_tour_out_dir_is_checked_before_the_tour_prints(capsys, tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("keep")
    one_error_line(
        capsys,
        ["tour", "--out-dir", str(afile)],
        f'argument --out-dir: "{afile}" exists and is not a directory',
    )
    one_error_line(
        capsys,
        ["tour", "--out-dir", str(afile / "sub")],
        f'argument --out-dir: "{afile / "sub"}" cannot be created: "{afile}" is not a directory',
    )
    missing = tmp_path / "nodir" / "deeper"
    one_error_line(
        capsys, ["tour", "--robot", "", "--out-dir", str(missing)], 'Robot "" is neither'
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]  # nothing created


def test_tour_creates_a_missing_out_dir(capsys, tmp_path):
    missing = tmp_path / "nodir" / "deeper"
    assert main(["tour", "--robot", "worked_example_arm", "--out-dir", str(missing)]) == 0
    out = capsys.readouterr().out
    page = missing / "kinechain-tour.html"
    assert page.is_file() and f"{page} (" in out


def test_non_utf8_arguments(capsys, tmp_path):
    # the shell passes bytes; Python decodes b"\xff" in argv as the surrogate "\udcff"
    argv = ["snapshot", "worked_example_arm", "--meshes", "shapes", "--title", "\udcff"]
    one_error_line(
        capsys,
        [*argv, "-o", str(tmp_path / "t.html")],
        r"argument --title: '\xff' is not valid UTF-8 text",
    )
    assert list(tmp_path.iterdir()) == []
    line = one_error_line(
        capsys, ["fk", "panda", "--frames", "\udcff"], r'Frame "\xff" is not a frame of panda'
    )
    assert "\udcff" not in line


def test_a_non_utf8_output_path_prints_escaped(capsys, tmp_path):
    pytest.importorskip("matplotlib")
    png = os.fsdecode(os.fsencode(tmp_path) + b"/\xff.png")  # "...\udcff.png"
    assert main(["drift", "--iterations", "10", "--plot", png]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[-1] == "plot: " + str(tmp_path) + r"/\xff.png"
    assert (os.fsencode(tmp_path) + b"/\xff.png") in [
        os.path.join(os.fsencode(tmp_path), n) for n in os.listdir(os.fsencode(tmp_path))
    ]


# -------------------------------------------------- messages in the CLI's own words
def test_limit_errors_name_the_flag_and_the_flag_works(capsys):
    line = one_error_line(
        capsys, ["fk", "panda", "--joint", "panda_joint4=1"], "pass --no-check-limits to accept it"
    )
    assert "check_limits" not in line
    one_error_line(
        capsys,
        ["lookup", "panda", "panda_hand", "panda_link0", "--joint", "panda_joint4=1"],
        "--no-check-limits",
    )
    one_error_line(
        capsys, [*CAMERA, "--point", "1,2,3", "--joint", "wrist_joint=100"], "--no-check-limits"
    )
    # with the flag: the pose of the oracle (plain 4x4 products of the URDF), no limit check
    joints = {"panda_joint4": 1.0, "panda_joint1": 0.3}
    argv = ["fk", "panda", "--no-check-limits", "--json", "--frames", "panda_hand"]
    assert main(argv + [f"--joint={k}={v}" for k, v in joints.items()]) == 0
    out = json.loads(capsys.readouterr().out)
    expected = oracle.forward_kinematics(get_entry("panda").urdf, joints)["panda_hand"]
    np.testing.assert_allclose(out["frames"]["panda_hand"]["matrix"], expected, atol=1e-12)
    assert out["joints"]["panda_joint4"] == 1.0
    argv = ["lookup", "panda", "panda_hand", "panda_link0", "--no-check-limits", "--json"]
    assert main(argv + [f"--joint={k}={v}" for k, v in joints.items()]) == 0
    out = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(out["matrix"], np.linalg.inv(expected), atol=1e-12)
    # resolve: wrist_joint is limited to [-pi, pi]; at 4 rad the worked example's point, at
    # (0.8, 0.1, 0.45) in the wrist frame, turns by Rz(4) and rises by the wrist's 1 m
    argv = [*CAMERA, "--point", "0.3,0.1,0.2", "--joint", "wrist_joint=4", "--json"]
    assert main(argv + ["--no-check-limits"]) == 0
    c, s = np.cos(4.0), np.sin(4.0)
    x, y = 0.8, 0.1
    np.testing.assert_allclose(
        json.loads(capsys.readouterr().out)["points"],
        [[c * x - s * y, s * x + c * y, 1.45]],
        atol=1e-12,
    )


def test_unit_untrusted_and_intrinsics_messages_name_flags(capsys):
    far = ["resolve", "ur5_camera", "--sensor", "wrist_camera", "--point", "7e11,-9e11,1e12"]
    line = one_error_line(
        capsys,
        far + ["--joint", "elbow_joint=-1.1"],
        "Pass --allow-untrusted to print it anyway (exit 1)",
    )
    assert "allow_untrusted" not in line and "trusted=False" not in line
    line = one_error_line(
        capsys, [*CAMERA, "--pixel", "1,2", "--depth", "1"], "no camera intrinsics"
    )
    assert "intrinsics=" not in line and "--point X,Y,Z" in line


def test_snapshot_messages_name_no_flag_it_lacks(capsys, tmp_path):
    argv = ["snapshot", "ur5_camera", "--meshes", "shapes", "-o", str(tmp_path / "x.html")]
    far = [*argv, "--sensor", "wrist_camera", "--point", "1e100,0,0"]
    line = one_error_line(capsys, far, "kinechain snapshot draws trusted detections only")
    assert "allow_untrusted" not in line and "--allow-untrusted" not in line
    # snapshot takes --no-check-limits now: a limit error names it (and --degrees here)
    line = one_error_line(
        capsys, [*argv, "--joint", "elbow_joint=100"], "or pass --no-check-limits to accept it"
    )
    assert "did you mean --degrees?" in line and "check_limits=" not in line
    assert list(tmp_path.iterdir()) == []


def test_debug_works_before_and_after_the_subcommand(capsys):
    with pytest.raises(RobotNotFoundError):
        main(["fk", "pandaa", "--debug"])
    with pytest.raises(RobotNotFoundError):
        main(["--debug", "fk", "pandaa"])
    with pytest.raises(JointLimitError):
        main(
            ["lookup", "panda", "panda_hand", "panda_link0", "--joint", "panda_joint4=1", "--debug"]
        )
    assert main(["fk", "worked_example_arm", "--debug", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["robot"] == "worked_example_arm"


# ---------------------------------------------------- pipes and full disks (real processes)
def test_closed_pipe_is_quiet():
    """``kinechain fk tiago_dual --json | head -c 10``: 105 kB of JSON into a pipe whose
    reader leaves after 10 bytes (more than the 64 kB a pipe buffers, so the writer
    meets the closed end)."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "kinechain", "fk", "tiago_dual", "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert proc.stdout is not None and proc.stderr is not None
    head = proc.stdout.read(10)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == EXIT_BROKEN_PIPE == 141
    # nothing on stderr but, on a machine whose numba cache is cold, the one-line notice of
    # the wait (compiling, or the numpy path serving meanwhile): no traceback, no
    # "Exception ignored" of a broken pipe
    assert (
        head == b'{\n  "robot'
        and [line for line in err.splitlines() if not _is_compile_notice(line)] == []
    )


def _is_compile_notice(line: str) -> bool:
    """Whether ``line`` is one of kinechain's first-use notices (kinechain.compiling)."""
    return line.startswith(
        ("kinechain: compiling the kernels of ", "kinechain: the numpy path serves ")
    )


def test_closed_pipe_through_the_shell(tmp_path):
    err = tmp_path / "err.txt"
    cmd = f"{sys.executable} -m kinechain fk tiago_dual --json 2>{err} | head -c 10 >/dev/null"
    done = subprocess.run(
        ["bash", "-c", cmd + "; echo ${PIPESTATUS[0]}"], capture_output=True, text=True, timeout=120
    )
    lines = [line for line in err.read_text().splitlines() if not _is_compile_notice(line)]
    assert done.stdout.strip() == "141" and lines == []


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
@pytest.mark.parametrize("extra", [[], ["--json"]])
def test_full_disk_on_stdout(extra):
    with open("/dev/full", "w") as full:
        done = kinechain("fk", "ur5", *extra, stdout=full, stderr=subprocess.PIPE, text=True)
    assert done.returncode == 2
    assert done.stderr.splitlines() == [
        "kinechain fk: error: cannot write to standard output: No space left on device"
    ]


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
def test_full_stderr_still_exits_2():
    with open("/dev/full", "w") as full:
        done = kinechain("fk", "pandaa", stdout=subprocess.PIPE, stderr=full)
    assert done.returncode == 2 and done.stdout == b""


# ------------------------------------------- snapshot --mesh-root, --strict, warnings
def _stl(n: int = 6, size: float = 0.2) -> bytes:
    """A binary STL: 80-byte header, triangle count, ``n`` triangles of a fan."""
    import math
    import struct

    out = bytearray(b"kinechain cli test stl".ljust(80, b" ")) + struct.pack("<I", n)
    for k in range(n):
        a, b = 2 * math.pi * k / n, 2 * math.pi * (k + 1) / n
        v = [(0, 0, size), (size * math.cos(a), size * math.sin(a), 0)]
        v.append((size * math.cos(b), size * math.sin(b), 0))
        out += struct.pack("<12fH", 0, 0, 1, *[c for p in v for c in p], 0)
    return bytes(out)


def _outside_mesh_robot(tmp_path: Path) -> tuple[Path, Path, bytes]:
    """``robot/robot.urdf`` whose only visual is ``../outside/box.stl``: outside the
    URDF's own directory (no package.xml), so outside the robot's roots."""
    (tmp_path / "robot").mkdir()
    (tmp_path / "outside").mkdir()
    stl = _stl()
    (tmp_path / "outside" / "box.stl").write_bytes(stl)
    urdf = tmp_path / "robot" / "robot.urdf"
    urdf.write_text(
        '<robot name="boxbot"><link name="base"><visual><geometry>'
        '<mesh filename="../outside/box.stl"/></geometry></visual></link></robot>'
    )
    return urdf, tmp_path / "outside", stl


def _page_payloads(page: Path) -> bytes:
    """Every base64 payload in the page's scene commands, decoded and concatenated."""
    import base64
    import re

    text = page.read_text(encoding="utf-8")
    start = text.index("var commands = [")
    block = text[start : text.index("\n  ];", start)]
    return b"".join(base64.b64decode(s) for s in re.findall(r'"([A-Za-z0-9+/=]{16,})"', block))


def test_snapshot_warns_on_stderr_and_exits_0(capsys, tmp_path):
    urdf, _, stl = _outside_mesh_robot(tmp_path)
    page = tmp_path / "page.html"
    assert main(["snapshot", str(urdf), "-o", str(page), "--json"]) == 0
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    lines = captured.err.splitlines()
    assert len(lines) == len(out["warnings"]) >= 1
    assert all(line.startswith("warning: ") for line in lines)
    assert "box.stl" in lines[0] and "--mesh-root" in lines[0] and "mesh_roots" not in lines[0]
    assert stl not in _page_payloads(page)  # the file outside the roots stays out


def test_snapshot_mesh_root_embeds_the_mesh(capsys, tmp_path):
    urdf, outside, stl = _outside_mesh_robot(tmp_path)
    page = tmp_path / "page.html"
    argv = ["snapshot", str(urdf), "-o", str(page), "--mesh-root", str(outside), "--json"]
    assert main(argv) == 0
    captured = capsys.readouterr()
    assert captured.err == "" and json.loads(captured.out)["warnings"] == []
    assert stl in _page_payloads(page)  # the same bytes, embedded


def test_snapshot_strict_refuses_in_one_line_naming_the_flags(capsys, tmp_path):
    urdf, outside, _ = _outside_mesh_robot(tmp_path)
    page = tmp_path / "page.html"
    line = one_error_line(
        capsys, ["snapshot", str(urdf), "-o", str(page), "--strict"], f"--mesh-root {outside}"
    )
    assert "box.stl" in line and "leave out --strict" in line
    assert "mesh_roots" not in line and "strict=" not in line
    assert not page.exists()
    one_error_line(
        capsys,
        ["snapshot", str(urdf), "-o", str(page), "--mesh-root", str(tmp_path / "nodir")],
        f'argument --mesh-root: directory "{tmp_path / "nodir"}" does not exist',
    )


def test_data_commands_are_wired_with_the_same_promise(capsys, tmp_path):
    argv = ["dataset", "poses", str(tmp_path), "--robot", "so100", "--frames", "gripper"]
    one_error_line(capsys, [*argv, "-o", str(tmp_path / "out")], "no Parquet files in")
    bad = [*argv, "--workers", "x", "-o", "o"]
    one_error_line(capsys, bad, "argument --workers", command="dataset poses")
    log = ["log", "resolve", str(tmp_path / "no.mcap"), "--robot", "ur5_camera"]
    log += ["--sensor", "wrist_camera", "--detections", "/d", "-o", str(tmp_path / "x.parquet")]
    one_error_line(capsys, log, "does not exist")


@pytest.mark.parametrize(
    "argv",
    [
        ["lookup", "panda", "panda_link0", "panda_hnd"],
        ["fk", "panda", "--joint", "panda_finger_joint2=0.01"],
    ],
)
def test_a_user_error_on_an_empty_cache_is_one_line_and_starts_no_build(tmp_path, argv):
    """A typo on a machine whose numba cache is empty: the error alone on stderr, and no
    background compile started for a query that never ran (no lock, no build log)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path), KINECHAIN_COMPILE="background")
    done = subprocess.run(
        [sys.executable, "-m", "kinechain", *argv], capture_output=True, text=True, env=env,
        timeout=120, check=False,
    )  # fmt: skip
    assert done.returncode == 2
    assert done.stdout == "" and len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert not list(tmp_path.glob("kinechain-prebuild*"))
