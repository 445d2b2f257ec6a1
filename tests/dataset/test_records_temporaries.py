"""The dataset and log writers leave no temporary behind: none after an error, and a killed
writer's temporaries are removed by the next run.

The kill is real: a child process creates its temporary through the writers' own
:func:`~kinechain.dataset.writing.write_atomically`, says so on stdout and blocks on
reading stdin; the test then SIGKILLs it (no sleeps, no timing).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed")
pytest.importorskip("mcap_ros2.writer")
pytest.importorskip("pyarrow")

import kinechain as kc  # noqa: E402
from kinechain.cli import main  # noqa: E402
from kinechain.dataset.writing import TEMP_MARK, remove_stale, temporary_path  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

#: The child: write a temporary for argv[1] (real Parquet bytes), print its path, block.
KILLED_WRITER = """
import sys
import pyarrow as pa, pyarrow.parquet as pq
from kinechain.dataset.writing import write_atomically

def write(tmp):
    pq.write_table(pa.table({"x": [1.0, 2.0]}), tmp)
    print(tmp, flush=True)
    sys.stdin.readline()  # blocks until killed

write_atomically(sys.argv[1], write)
"""


def _load(name: str):
    import importlib.util

    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _temporaries(root: Path) -> list[str]:
    return sorted(p.name for p in root.rglob("*") if ".tmp" in p.name)


def _killed_writer_temporary(dst: Path) -> Path:
    """The temporary a SIGKILLed writer of ``dst`` left (the child is reaped)."""
    child = subprocess.Popen(
        [sys.executable, "-c", KILLED_WRITER, str(dst)],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    tmp = Path(child.stdout.readline().strip())
    assert tmp.is_file() and tmp.parent == dst.parent and TEMP_MARK in tmp.name
    child.send_signal(signal.SIGKILL)
    assert child.wait() == -signal.SIGKILL
    child.stdin.close()
    child.stdout.close()
    assert tmp.is_file()  # a kill leaves it: nothing in the writer can run
    return tmp


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("lerobot")
    _load("lerobot_poses").build_dataset(root, 2, 20)
    return root


def _poses(data: Path, out: Path, *extra: str) -> int:
    return main(["dataset", "poses", str(data), "--robot", "so100", "--frames", "gripper",
                 "--degrees", "-o", str(out), *extra])  # fmt: skip


def test_a_failed_dataset_write_leaves_no_temporary(dataset, tmp_path, capsys):
    """An output that cannot be renamed into place (a directory holds its name) left
    ``episode_000000.parquet.tmp-PID`` beside it."""
    out = tmp_path / "out"
    (out / "chunk-000" / "episode_000000.parquet").mkdir(parents=True)
    rc = _poses(dataset / "data", out)
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and "Is a directory" in err[-1]
    assert sorted(p.name for p in (out / "chunk-000").iterdir()) == [
        "episode_000000.parquet",  # the directory, untouched
        "episode_000001.parquet",  # the other file, written
    ]
    assert _temporaries(out) == []


def test_a_killed_dataset_writer_is_cleaned_up_by_the_next_run(dataset, tmp_path, capsys):
    out = tmp_path / "out"
    dst = out / "chunk-000" / "episode_000001.parquet"
    dst.parent.mkdir(parents=True)
    stale = _killed_writer_temporary(dst)
    live = temporary_path(dst)  # this (live) process's: not stale
    live.write_bytes(b"in progress")
    other = dst.with_name(dst.name + f"{TEMP_MARK}00000000-1-0")  # another machine's
    other.write_bytes(b"elsewhere")
    rc = _poses(dataset / "data", out)
    err = capsys.readouterr().err
    assert rc == 0
    assert not stale.exists() and live.exists() and other.exists()
    assert f"removed 1 temporary file(s) a killed run left, e.g. {stale}" in err
    names = sorted(p.name for p in dst.parent.iterdir())
    assert names == sorted(["episode_000000.parquet", "episode_000001.parquet", live.name,
                            other.name])  # fmt: skip


def test_a_killed_log_writer_is_cleaned_up_by_the_next_run(tmp_path, capsys):
    log = tmp_path / "sample.mcap"
    _load("sample_log").write_log(log)
    out = tmp_path / "det.parquet"
    stale = _killed_writer_temporary(out)
    unrelated = tmp_path / f"notes.txt{TEMP_MARK}{stale.name.split(TEMP_MARK)[1]}"
    unrelated.write_bytes(b"another output's")
    rc = main(["log", "resolve", str(log), "--robot", "ur5_camera", "--sensor", "wrist_camera",
               "--detections", "/detections", "-o", str(out)])  # fmt: skip
    capsys.readouterr()
    assert rc == 0 and out.is_file() and not stale.exists()
    assert unrelated.exists()  # a temporary of another output is not this run's to remove
    assert remove_stale([tmp_path / "notes.txt"]) == [unrelated]


def test_what_is_not_a_stale_temporary_file_does_not_stop_the_write(tmp_path, capsys):
    """A directory bearing a dead writer's temporary name is not a temporary kinechain
    wrote: left alone, and the output is written all the same (was: 'cannot write ...:
    [Errno 21] Is a directory', exit 2)."""
    log = tmp_path / "sample.mcap"
    _load("sample_log").write_log(log)
    out = tmp_path / "det.parquet"
    stale = _killed_writer_temporary(out)
    stale.unlink()
    stale.mkdir()
    (stale / "keep.txt").write_text("not kinechain's")
    # a link bearing such a name is no temporary kinechain wrote either (it writes files)
    target = tmp_path / "target.txt"
    target.write_text("linked to")
    link = stale.with_name(stale.name.rsplit("-", 1)[0] + "-7")  # the same dead writer
    os.symlink(target, link)
    rc = main(["log", "resolve", str(log), "--robot", "ur5_camera", "--sensor", "wrist_camera",
               "--detections", "/detections", "-o", str(out)])  # fmt: skip
    err = capsys.readouterr().err
    assert "error" not in err and "removed" not in err, err
    assert rc == 0 and out.is_file() and (stale / "keep.txt").is_file()
    assert link.is_symlink() and target.read_text() == "linked to"
    assert remove_stale([out]) == []


#: The child: resolve the log once (compiles), then write the table with files limited
#: to argv[2] bytes (SIGXFSZ ignored, so the write fails with EFBIG, as on a full disk).
LIMITED_WRITER = """
import resource, signal, sys
from kinechain.cli import main

log, limit, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
argv = ["log", "resolve", log, "--robot", "ur5_camera", "--sensor", "wrist_camera",
        "--detections", "/detections", "-o"]
assert main(argv + [out + ".first"]) == 0
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, (limit, resource.getrlimit(resource.RLIMIT_FSIZE)[1]))
sys.exit(main(argv + [out]))
"""


def test_a_failed_log_write_leaves_no_temporary(tmp_path):
    """A write that fails half-way (the file size limit, as a full disk) left
    ``det.parquet.tmp-PID``."""
    log = tmp_path / "sample.mcap"
    _load("sample_log").write_log(log)
    out = tmp_path / "det.parquet"
    run = subprocess.run(
        [sys.executable, "-c", LIMITED_WRITER, str(log), "1024", str(out)],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    err = run.stderr.strip().splitlines()
    assert run.returncode == 2, run.stderr
    assert err[-1].startswith("kinechain log: error: ") and f'cannot write "{out}"' in err[-1]
    assert "File too large" in err[-1]
    assert (tmp_path / "det.parquet.first").stat().st_size > 1024  # the limit bites
    assert sorted(p.name for p in tmp_path.iterdir()) == ["det.parquet.first", "sample.mcap"]


def test_write_parquet_to_a_directory_leaves_nothing(tmp_path):
    log = tmp_path / "sample.mcap"
    _load("sample_log").write_log(log)
    from kinechain.logs import resolve_log

    res = resolve_log(log, kc.load("ur5_camera"), sensor="wrist_camera", detections="/detections")
    (tmp_path / "det.parquet").mkdir()
    with pytest.raises(kc.OutputPathError, match='cannot write ".*det.parquet"'):
        res.write_parquet(tmp_path / "det.parquet")
    with pytest.raises(kc.OutputPathError, match="the output path is empty"):
        res.write_parquet("")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["det.parquet", "sample.mcap"]
    assert np.isfinite(res.columns["x"][0])


def test_a_temporary_name_fits_the_file_system(tmp_path):
    """An output name near the 255-byte limit still gets a temporary it can create, and
    remove_stale recognises it as that output's."""
    dst = tmp_path / ("é" * 120 + ".parquet")  # 248 bytes
    tmp = temporary_path(dst)
    assert len(os.fsencode(tmp.name)) <= 255
    tmp.write_bytes(b"")
    assert remove_stale([dst]) == []  # this process is alive
