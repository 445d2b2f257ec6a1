"""The architecture holds: layers import only downwards (no sanctioned exception), no import
cycle (function-level and TYPE_CHECKING imports included), no module imports its own
package's ``__init__`` (no exception), no module reads another module's underscored names,
and the size limits of docs/architecture.md.

The import graph is read from the source with :mod:`ast`, never by importing the package, so
an import that only runs in a rarely used branch is seen too."""

from __future__ import annotations

import ast
import re
from collections.abc import Iterator
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "kinechain"

#: Layers, bottom first. A module may import its own layer or any layer below it.
LAYERS = (
    "ground",
    "urdf",
    "camera",
    "layout",
    "kernels",
    "solvers",
    "robot",
    "sensing",
    "calibration",
    "loading",
    "snapshots",
    "records",
    "faces",
)
#: The packages (or flat modules) of each layer above the ground.
LAYER_OF = {
    "urdf": "urdf",
    "mjcf": "urdf",  # MJCF read into the URDF layer's validated description
    "camera": "camera",  # the camera model: depends on the ground only
    "layout": "layout",  # joints, frames, Pinocchio's model, joint values <-> q, limits
    "batch": "kernels",  # the compiled and numpy kernels and their plan, taking a layout
    "ik": "solvers",  # inverse kinematics on the layout and the batch plan, below Robot
    "robot": "robot",
    "sensing": "sensing",
    "calibration": "calibration",  # hand-eye calibration, its check, stale lookup or drift
    "loading": "loading",  # kinechain.load: builds a Robot and attaches its declared sensors
    "snapshots": "snapshots",
    "dataset": "records",
    "logs": "records",
    "cli": "faces",
    "bench": "faces",  # timings of every layer below: only cli's bench and benchmarks/ use it
}
GROUND = (
    "errors",
    "constants",
    "checks",  # the one module of input converters
    "version",
    "arrays",
    "rotation",
    "transform",
    "composition",
    "compiling",  # the compile policy: numba's cache read, the background build, the notices
)
#: The modules of kinechain/ outside kinechain.bench that may import it.
BENCH_IMPORTERS = {"kinechain.cli.commands_verify"}
#: verify stands beside the stack: it imports only the ground; any layer above may use it.
BESIDE = "verify"
#: Largest module [lines]. A module holds one concept whole (Transform, its checks and its ways
#: in and out in one file): split a module where the concept splits, never to fit a line count;
#: this bound only says when a module has grown into two concepts.
MAX_MODULE_LINES = 800
#: Largest function [lines], for the same reason: a bound on one job per function, not a target.
MAX_FUNCTION_LINES = 80
#: The exceptions: the unrolled numba kernel is long because it is unrolled (see its docstring).
LONG_FUNCTIONS_ALLOWED = {("kinechain.batch.kernels", "_chunk")}
#: Underscored attributes of the standard library that are its public API.
STDLIB_UNDERSCORE_API = {"_replace", "_asdict", "_fields", "_make", "_exit", "_getframe"}
#: Underscored names of third-party packages read where they offer no public accessor.
THIRD_PARTY_UNDERSCORE = {
    "_meta": "dask collections: the empty frame describing a collection's columns",
    "_eval_dict": "xacro: the substitution table its $(find) hook must extend",
    "_cache": "numba: a dispatcher's on-disk cache, read to tell a cached kernel without compiling",
    "_index_key": "numba: the cache's key of a signature, the lookup numba makes before compiling",
    "_cache_file": "numba: the cache's index and data files",
    "_load_index": "numba: the cache index (signature -> data file), read without compiling",
}


def module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}
TREES = {name: ast.parse(path.read_text(), str(path)) for name, path in MODULES.items()}


def layer(module: str) -> str:
    parts = module.split(".")
    if len(parts) == 1:
        return "faces"  # kinechain/__init__.py
    if parts[1] in GROUND:
        return "ground"
    if parts[1] == BESIDE:
        return BESIDE
    return LAYER_OF.get(parts[1], "faces")


def rank(layer_name: str) -> float:
    return 0.5 if layer_name == BESIDE else LAYERS.index(layer_name)


def resolve(module: str, node: ast.ImportFrom | ast.Import) -> Iterator[str]:
    """The kinechain modules an import statement loads (a name that is a submodule counts)."""
    if isinstance(node, ast.Import):
        for alias in node.names:
            if alias.name.split(".")[0] == "kinechain":
                yield from _existing(alias.name)
        return
    base = from_base(module, node)
    if base.split(".")[0] != "kinechain":
        return
    for alias in node.names:
        full = f"{base}.{alias.name}"
        if full in MODULES:
            yield full
        else:
            yield from _existing(base)


def from_base(module: str, node: ast.ImportFrom) -> str:
    """The absolute name of the module ``from X import ...`` reads, relative imports resolved."""
    base = node.module or ""
    if node.level:
        pkg = module.split(".")
        if not MODULES[module].name == "__init__.py":
            pkg = pkg[:-1]
        pkg = pkg[: len(pkg) - (node.level - 1)]
        base = ".".join(pkg + ([base] if base else []))
    return base


def _existing(name: str) -> Iterator[str]:
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    if name:
        yield name


def imports(module: str) -> Iterator[tuple[str, ast.AST, ast.FunctionDef | None]]:
    """(imported module, the import node, the function it sits in, if any)."""

    def walk(node: ast.AST, func: ast.FunctionDef | None) -> Iterator:
        for child in ast.iter_child_nodes(node):
            f = child if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef) else func
            if isinstance(child, ast.Import | ast.ImportFrom):
                for target in resolve(module, child):
                    if target != module:
                        yield target, child, func
            yield from walk(child, f)

    yield from walk(TREES[module], None)


def _robot_class() -> tuple[str, set]:
    for name, tree in TREES.items():
        for node in tree.body:
            if isinstance(node, ast.ClassDef) and node.name == "Robot":
                return name, {n for n in node.body if isinstance(n, ast.FunctionDef)}
    raise AssertionError("no class Robot")


ROBOT_MODULE, ROBOT_METHODS = _robot_class()


def test_every_import_points_down():
    bad = []
    for module in MODULES:
        for target, node, _func in imports(module):
            a, b = layer(module), layer(target)
            if a == BESIDE and b not in ("ground", BESIDE):
                bad.append(f"{module}:{node.lineno} (verify) imports {target}")
            elif a == "ground" and b != "ground":
                bad.append(f"{module}:{node.lineno} (ground) imports {target}")
            elif rank(b) > rank(a):
                bad.append(f"{module}:{node.lineno} ({a}) imports {target} ({b}) upwards")
    assert not bad, "\n".join(bad)


def test_the_robot_layer_imports_nothing_above_it():
    """Robot's kinematics call down (the layout, the kernels): ``fk_batch`` and
    ``jacobian_batch`` import the kernels layer at module level, never inside a method."""
    upward = [
        (target, func.name if func else None)
        for module in MODULES
        if layer(module) == "robot"
        for target, _, func in imports(module)
        if rank(layer(target)) > rank("robot")
    ]
    assert not upward, upward


def test_every_package_has_a_layer():
    """A new package folder must say where it sits (``LAYER_OF``), not fall into the faces."""
    packages = {m.split(".")[1] for m, p in MODULES.items() if p.name == "__init__.py" and "." in m}
    missing = packages - set(LAYER_OF) - {BESIDE}
    assert not missing, f"packages without a layer in LAYER_OF: {sorted(missing)}"


def test_only_the_bench_command_imports_the_bench_package():
    """Timing code stays out of the library: of kinechain's own modules, only the CLI's
    ``bench`` command imports ``kinechain.bench`` (the scripts in benchmarks/ do too)."""
    bad = sorted(
        f"{module}:{node.lineno} imports {target}"
        for module in MODULES
        if module.split(".")[:2] != ["kinechain", "bench"] and module not in BENCH_IMPORTERS
        for target, node, _ in imports(module)
        if target.split(".")[:2] == ["kinechain", "bench"]
    )
    assert not bad, "\n".join(bad)


def test_timing_code_lives_in_the_bench_package():
    """No benchmark module in the layers it measures: none is named ``bench*`` outside
    ``kinechain.bench``, and no module below the faces imports :mod:`timeit`."""
    bad = [
        m for m in MODULES if "bench" in m.split(".")[-1] and not m.startswith("kinechain.bench")
    ]
    for module, tree in TREES.items():
        if rank(layer(module)) < rank("faces"):
            for node in ast.walk(tree):
                names = [a.name for a in node.names] if isinstance(node, ast.Import) else []
                if isinstance(node, ast.ImportFrom):
                    names = [node.module or ""]
                bad += [f"{module}:{node.lineno} imports timeit" for n in names if n == "timeit"]
    assert not bad, "\n".join(bad)


def test_no_import_cycle():
    graph = {m: sorted({t for t, _, _ in imports(m)}) for m in MODULES}
    cycles, state = [], {}

    def visit(m: str, stack: list[str]) -> None:
        state[m] = "open"
        stack.append(m)
        for t in graph[m]:
            if state.get(t) == "open":
                cycles.append(" -> ".join(stack[stack.index(t) :] + [t]))
            elif t not in state:
                visit(t, stack)
        stack.pop()
        state[m] = "done"

    for m in graph:
        if m not in state:
            visit(m, [])
    assert not cycles, "\n".join(cycles)


def own_package_imports(module: str, tree: ast.AST | None = None) -> Iterator[tuple[str, int]]:
    """(package, line) for each import in ``module``, at any depth (in functions, under
    ``TYPE_CHECKING``), that reads a package containing ``module`` through its ``__init__``:
    ``from kinechain.batch import notice`` in kinechain/batch/fk.py, ``from kinechain import
    constants`` or ``import kinechain`` anywhere. ``import kinechain.batch.notice as notice``
    names the defining module and is not one."""
    parts = module.split(".")
    containing = {".".join(parts[:i]) for i in range(1, len(parts))}
    for node in ast.walk(TREES[module] if tree is None else tree):
        if isinstance(node, ast.ImportFrom):
            read = [from_base(module, node)]
        elif isinstance(node, ast.Import):
            read = [alias.name for alias in node.names]
        else:
            continue
        for name in read:
            if name in containing:
                yield name, node.lineno


def test_no_module_imports_its_own_package():
    """A module imports the module that defines what it uses, never the ``__init__`` of a
    package it sits in: a name read through that ``__init__`` ties the module to everything the
    ``__init__`` imports, a package-level cycle when it imports the module back (as
    kinechain/batch/__init__.py imports fk), which the module graph above does not show."""
    found = {(m, package, line) for m in MODULES for package, line in own_package_imports(m)}
    bad = [
        f"{module}:{line} imports its own package {package}"
        for module, package, line in sorted(found)
    ]
    assert not bad, "\n".join(bad)


def test_the_own_package_rule_reads_every_form_of_import():
    """Function-level, ``TYPE_CHECKING`` and relative imports are read; importing a module by
    its full name, or a sibling package, is not reading one's own package."""
    source = """
import kinechain.batch.notice as notice
from kinechain.batch.plan import BatchPlan
from kinechain.layout import planar
from kinechain.batch import plan
if TYPE_CHECKING:
    from kinechain import Robot
def f():
    from . import backend
    import kinechain
"""
    found = sorted(own_package_imports("kinechain.batch.fk", ast.parse(source)), key=lambda f: f[1])
    assert found == [
        ("kinechain.batch", 5),
        ("kinechain", 7),
        ("kinechain.batch", 9),
        ("kinechain", 10),
    ]


def _own_underscored(tree: ast.Module) -> set[str]:
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            names.add(node.name)
        elif isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store):
            names.add(node.attr)
        elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            names.add(node.id)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            names.add(node.value)  # __slots__ entries, setattr names
    return {n for n in names if n.startswith("_")}


def test_no_module_reads_another_modules_underscored_names():
    bad = []
    for module, tree in TREES.items():
        own = _own_underscored(tree) | STDLIB_UNDERSCORE_API | set(THIRD_PARTY_UNDERSCORE)
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module and "kinechain" in node.module:
                bad += [
                    f"{module}:{node.lineno} imports {node.module}.{a.name}"
                    for a in node.names
                    if a.name.startswith("_") and not a.name.startswith("__")
                ]
            elif isinstance(node, ast.Attribute) and node.attr.startswith("_"):
                if node.attr.startswith("__") or node.attr in own:
                    continue
                bad.append(f"{module}:{node.lineno} reads .{node.attr}")
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("module", sorted(MODULES))
def test_module_and_function_sizes(module):
    lines = MODULES[module].read_text().count("\n")
    assert lines <= MAX_MODULE_LINES, f"{module}: {lines} lines"
    for node in ast.walk(TREES[module]):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            n = node.end_lineno - node.lineno + 1
            if (module, node.name) not in LONG_FUNCTIONS_ALLOWED:
                assert n <= MAX_FUNCTION_LINES, f"{module}.{node.name}: {n} lines"


def test_the_unrolled_kernel_says_why_it_is_long():
    for module, name in LONG_FUNCTIONS_ALLOWED:
        if module not in TREES:
            continue
        for node in ast.walk(TREES[module]):
            if isinstance(node, ast.FunctionDef) and node.name == name:
                doc = ast.get_docstring(node) or ""
                assert "unrolled" in doc.lower(), f"{module}.{name} does not say why it is long"


def test_no_package_binds_a_module_name_to_something_else():
    """``from kinechain.robot.registry import registry`` in ``robot/__init__.py`` would make
    ``import kinechain.robot.registry as r`` hand back the function, not the module."""
    bad = []
    for name, tree in TREES.items():
        if MODULES[name].name != "__init__.py":
            continue
        for node in tree.body:
            if isinstance(node, ast.ImportFrom):
                for alias in node.names:
                    bound = alias.asname or alias.name
                    sub = f"{name}.{bound}"
                    if sub in MODULES and node.module not in (name, None):
                        bad.append(f"{name} binds {bound!r}, the name of module {sub}")
    assert not bad, "\n".join(bad)


def test_every_package_folder_is_installed():
    """pyproject.toml lists its packages: a new folder missing from the list would work from a
    checkout and be absent from ``pip install .``."""
    text = (PACKAGE.parent / "pyproject.toml").read_text()
    block = re.search(r"^packages = \[(.*?)\]", text, re.S | re.M).group(1)
    listed = set(re.findall(r'"([\w.]+)"', block))
    folders = {m for m, p in MODULES.items() if p.name == "__init__.py"}
    assert folders <= listed, sorted(folders - listed)


#: Most parameters of a public function, method or constructor (``self`` / ``cls`` not
#: counted; ``*args`` and ``**kwargs`` one each): a call with more wants an options object.
MAX_PARAMETERS = 8
#: Callables outside it still over the bound, each to be given an options object by the
#: change that owns it (none now). A callable that comes within the bound must leave this set
#: (checked below).
PARAMETERS_PENDING: set[str] = set()


def _parameter_count(node: ast.FunctionDef, method: bool) -> int:
    a = node.args
    names = [*a.posonlyargs, *a.args, *a.kwonlyargs]
    n = len(names) + (a.vararg is not None) + (a.kwarg is not None)
    return n - 1 if method and names and names[0].arg in ("self", "cls") else n


def _public_callables(tree: ast.Module) -> Iterator[tuple[str, ast.FunctionDef, bool]]:
    """(qualified name, node, is a method) of each public function and each public method
    (constructors included) of each public class at module level."""
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and not node.name.startswith("_"):
            yield node.name, node, False
        elif isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
            for item in node.body:
                if isinstance(item, ast.FunctionDef) and (
                    item.name == "__init__" or not item.name.startswith("_")
                ):
                    yield f"{node.name}.{item.name}", item, True


def test_no_public_callable_takes_more_than_eight_parameters():
    bad, over = [], set()
    for module, tree in TREES.items():
        for name, node, method in _public_callables(tree):
            n = _parameter_count(node, method)
            if n > MAX_PARAMETERS:
                over.add(f"{module}.{name}")
                if f"{module}.{name}" not in PARAMETERS_PENDING:
                    bad.append(f"{module}.{name}: {n} parameters")
    assert not bad, "\n".join(bad)
    assert not PARAMETERS_PENDING - over, f"within the bound now: {PARAMETERS_PENDING - over}"


#: Robot's public members: the model (names, frames, layout, sensors as data), one map each
#: way between joint values and q, and the kinematics.
ROBOT_MEMBERS = {
    "name", "source", "layout", "base_frame", "joint_names",
    "link_names", "frame_names", "dof", "joints", "sensors", "named_configurations",
    "warnings", "values", "q", "at", "fk", "transform", "jacobian", "fk_batch",
    "jacobian_batch", "attach_sensor", "random_configuration", "warm_up", "ik", "ik_batch",
}  # fmt: skip


def test_robot_has_at_most_twenty_five_public_members():
    from kinechain import load

    robot = load("worked_example_arm")
    public = {n for n in dir(robot) if not n.startswith("_")}
    assert public == ROBOT_MEMBERS and len(public) <= 25, sorted(public ^ ROBOT_MEMBERS)
