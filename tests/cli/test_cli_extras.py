"""A missing optional dependency is one line naming its extra, for an install from a package
index (``pip install "kinechain[dataset]"``) and from a clone (``pip install ".[dataset]"``),
and exit 2: never a traceback. Each case runs the CLI in a child interpreter where the
module cannot be imported (a ``sys.meta_path`` finder refuses it and its submodules)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

#: The child: refuse MODULE (and MODULE.*) at import, then run the CLI on argv.
CHILD = """
import importlib.abc, sys

class Refuse(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == {module!r} or name.startswith({module!r} + "."):
            raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
        return None

sys.meta_path.insert(0, Refuse())
from kinechain.cli import main
sys.exit(main(sys.argv[1:]))
"""


def _run_without(module: str, argv: list[str]) -> subprocess.CompletedProcess:
    code = CHILD.format(module=module)
    return subprocess.run(
        [sys.executable, "-c", code, *argv], capture_output=True, text=True, timeout=300
    )


def _line(command: str, needed_for: str, what: str, extra: str) -> str:
    return (
        f"kinechain {command}: error: {needed_for} needs {what}, which is not installed; "
        f'pip install "kinechain[{extra}]" (from a clone: pip install ".[{extra}]")'
    )


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    """One small LeRobot-style Parquet file of so100 states (6 joints) [rad]."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    root = tmp_path_factory.mktemp("data")
    states = [list(row) for row in np.zeros((4, 6))]
    pq.write_table(pa.table({"observation.state": states}), root / "episode_000000.parquet")
    return root


@pytest.mark.parametrize(
    ("module", "what"), [("pyarrow", "pyarrow"), ("dask", "dask"), ("distributed", "distributed")]
)
def test_dataset_poses_without_the_dataset_extra(dataset, tmp_path, module, what):
    argv = ["dataset", "poses", str(dataset), "--robot", "so100", "--frames", "gripper"]
    done = _run_without(module, [*argv, "-o", str(tmp_path / "out")])
    assert (done.returncode, done.stdout) == (2, ""), done.stderr
    assert done.stderr.splitlines() == [_line("dataset", "kinechain.dataset", what, "dataset")]
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("module", "what"),
    [("mcap", "mcap"), ("mcap_ros2", "mcap-ros2-support"), ("pyarrow", "pyarrow")],
)
def test_log_resolve_without_the_logs_extra(tmp_path, module, what):
    log = tmp_path / "run.mcap"
    log.write_bytes(b"not read: every optional module is imported first")
    argv = ["log", "resolve", str(log), "--robot", "ur5_camera", "--sensor", "wrist_camera"]
    done = _run_without(module, [*argv, "--detections", "/det", "-o", str(tmp_path / "o.parquet")])
    assert (done.returncode, done.stdout) == (2, ""), done.stderr
    assert done.stderr.splitlines() == [_line("log", "kinechain.logs", what, "logs")]


def test_camera_info_without_the_yaml_extra():
    yaml = str(EXAMPLES / "wrist_camera.yaml")
    argv = ["resolve", "ur5_camera", "--sensor", "wrist_camera", "--camera-info", yaml]
    done = _run_without("yaml", [*argv, "--pixel", "320,240", "--depth", "0.5"])
    assert (done.returncode, done.stdout) == (2, ""), done.stderr
    needed_for = f"reading camera_info file {yaml}"
    assert done.stderr.splitlines() == [_line("resolve", needed_for, "PyYAML", "yaml")]


def test_drift_plot_without_the_plot_extra(tmp_path):
    png = tmp_path / "d.png"
    done = _run_without("matplotlib", ["drift", "--iterations", "10", "--plot", str(png)])
    assert (done.returncode, done.stdout) == (2, ""), done.stderr
    assert done.stderr.splitlines() == [_line("drift", "--plot", "matplotlib", "plot")]
    assert not png.exists()


def test_a_xacro_file_without_the_xacro_extra(tmp_path):
    path = tmp_path / "arm.urdf.xacro"
    path.write_text(
        '<robot name="arm" xmlns:xacro="http://www.ros.org/wiki/xacro">'
        '<xacro:property name="l" value="0.5"/><link name="base"/></robot>'
    )
    done = _run_without("xacro", ["fk", str(path)])
    assert (done.returncode, done.stdout) == (2, ""), done.stderr
    (line,) = done.stderr.splitlines()
    assert line.startswith("kinechain fk: error: ") and "xacro" in line
    assert 'pip install "kinechain[xacro]" (from a clone: pip install ".[xacro]")' in line


def test_the_library_names_the_extra_and_an_optional_module_another_needs():
    """``optional_import`` (every optional import goes through it) in the library's words."""
    code = (
        "import sys; sys.modules['pyarrow'] = None\n"
        "from kinechain.errors import MissingDependencyError, optional_import\n"
        "for module, extra in (('pyarrow.parquet', 'logs'), ('dask.dataframe', None)):\n"
        "    try:\n"
        "        optional_import(module, 'this call', extra)\n"
        "    except MissingDependencyError as exc:\n"
        "        print(exc)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.stdout.splitlines() == [
        'this call needs pyarrow, which is not installed; pip install "kinechain[logs]" '
        '(from a clone: pip install ".[logs]")',
        'this call needs pyarrow, which is not installed; pip install "kinechain[dataset]" '
        '(from a clone: pip install ".[dataset]")',
    ], done.stderr


def test_no_optional_module_is_imported_around_the_helper():
    """Every import of an optional module goes through ``errors.optional_import`` (or the
    records layer's ``need``, which calls it): no ``import pyarrow`` that would end in a
    traceback. The xacro child process imports xacro itself and reports its absence."""
    import ast

    from kinechain.errors import OPTIONAL_EXTRAS

    optional = {m for mods in OPTIONAL_EXTRAS.values() for m in mods}
    package = Path(__file__).resolve().parents[2] / "kinechain"
    raw = []
    for path in sorted(package.rglob("*.py")):
        if path.name == "xacro_child.py":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names = [node.module or ""]
            else:
                continue
            raw += [f"{path.name}:{node.lineno} {n}" for n in names if n.split(".")[0] in optional]
    assert raw == []
    assert optional == {
        "pyarrow",
        "dask",
        "distributed",
        "mcap",
        "mcap_ros2",
        "xacro",
        "yaml",
        "matplotlib",
    }
