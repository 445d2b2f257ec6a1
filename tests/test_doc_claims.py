"""Every number the README and docs/*.md state that a test can recompute, recomputed.

Each test reads the number from the document itself (a regular expression over its text), so
editing the prose without the code, or the code without the prose, fails here. Timings are
measurements, not claims a test can check; they are left to ``benchmarks/``.
"""

from __future__ import annotations

import ast
import importlib
import pickle
import platform
import re
from functools import cache
from pathlib import Path

import numpy as np
import pytest

import kinechain as kc
from kinechain.constants import UNIT_SCALE_M
from kinechain.robot.registry import registry

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = sorted((ROOT / "docs").glob("*.md"))
PACKAGE = ROOT / "kinechain"


def readme() -> str:
    return README.read_text()


def one(pattern: str, text: str) -> re.Match[str]:
    """The one match of ``pattern`` in ``text`` (a claim stated twice or not at all fails)."""
    found = list(re.finditer(pattern, text, re.S))
    assert len(found) == 1, f"{pattern!r} matches {len(found)} times"
    return found[0]


def triple(s: str) -> np.ndarray:
    return np.array([float(x) for x in s.strip("()` ").split(",")])


# --------------------------------------------------------------- the worked example
def test_the_worked_example_as_the_readme_tells_it():
    """The README's own account of the worked example: the numbers it gives, recomputed by
    hand (identity rotations: translations add), through kinechain, and the tour's."""
    from kinechain import tour

    section = readme().split("## Two commands")[1].split("\n## ")[0]
    m = one(
        r"a block at `(\([^`]+\))` m in its own frame; the camera sits ([\d.]+) m\s+forward of "
        r"and ([\d.]+) m above the wrist, the wrist ([\d.]+) m above the base",
        section,
    )
    p_camera = triple(m.group(1))
    t_wrist_camera = np.array([float(m.group(2)), 0.0, float(m.group(3))])
    t_base_wrist = np.array([0.0, 0.0, float(m.group(4))])
    stated_base = triple(one(r"puts the block at\s+`(\([^`]+\))` m in the base frame", section)[1])
    stated_wrist = triple(one(r"via `(\([^`]+\))` m in the wrist frame", section)[1])
    stated_back = triple(one(r"brings it back to `(\([^`]+\))` m", section)[1])

    np.testing.assert_allclose(stated_wrist, p_camera + t_wrist_camera, atol=1e-12)
    np.testing.assert_allclose(stated_base, p_camera + t_wrist_camera + t_base_wrist, atol=1e-12)
    np.testing.assert_array_equal(stated_back, p_camera)
    # the tour computes the example from the same numbers
    assert tour.CAMERA_POINT_M == tuple(p_camera)
    assert tour.WRIST_FROM_CAMERA_M == tuple(t_wrist_camera)
    assert tour.BASE_FROM_WRIST_M == tuple(t_base_wrist)

    T_base_wrist = kc.Transform(np.eye(3), t_base_wrist, to_frame="base", from_frame="wrist")
    T_wrist_camera = kc.Transform(np.eye(3), t_wrist_camera, to_frame="wrist", from_frame="camera")
    T_base_camera = T_base_wrist @ T_wrist_camera
    p_base = T_base_camera @ p_camera
    np.testing.assert_allclose(p_base, stated_base, atol=1e-15)
    back = T_base_camera.inverse() @ p_base
    # "a round-trip error of about 1e-16 m": float64 rounding of three additions
    stated_eps = float(one(r"a round-trip error of about\s+([\de.-]+) m", section)[1])
    assert np.linalg.norm(back - p_camera) <= 5 * stated_eps
    with pytest.raises(kc.FrameMismatchError):
        T_wrist_camera @ T_base_wrist


# ------------------------------------------------------------------------- Panda
@cache
def panda() -> kc.Robot:
    return kc.load("panda")


def test_pickled_panda_size_is_the_readmes():
    """ "(a Panda: about 4.4 kB)": the pickle the README describes, within 0.1 kB (it holds
    the files' paths, so an install deeper in the file system pickles a few bytes larger)."""
    stated_kb = float(one(r"\(a Panda: about ([\d.]+) kB\)", readme())[1])
    size = len(pickle.dumps(panda()))
    assert abs(size / 1000 - stated_kb) <= 0.1, size


def test_panda_frame_count_is_the_readmes():
    """ "all 14 frames (13 links, the `hand_camera` sensor)": what fk returns."""
    m = one(r"all (\d+) frames \((\d+) links, the `(\w+)` sensor\)", readme())
    robot = panda()
    poses = robot.fk(dict(robot.at().joints))
    assert len(poses) == int(m[1]) == len(robot.link_names) + 1
    assert len(robot.link_names) == int(m[2])
    assert m[3] in robot.sensors and m[3] in poses.frame_names


# ---------------------------------------------------------------------- registry
def test_registry_counts_are_the_readmes():
    """ "73 robots, of which 71 load": every entry loaded; the two that cannot are the two the
    README names, each refused with a KinechainError."""
    m = one(r"(\d+) robots, of which (\d+) load", readme())
    table = readme().split("<!-- robot-table:start -->")[1].split("<!-- robot-table:end -->")[0]
    assert len(re.findall(r"^\| `", table, re.M)) == len(registry()) == int(m[1])
    failed = []
    with _quiet():
        for name in registry():
            try:
                kc.load(name)
            except kc.KinechainError:
                failed.append(name)
    assert len(registry()) - len(failed) == int(m[2])
    named = one(r"cannot be loaded say why: `(\w+)` .*?and `(\w+)`", readme())
    assert sorted(failed) == sorted(named.groups())


class _quiet:
    """Warnings about example-robot-data's files are not this test's subject."""

    def __enter__(self) -> None:
        import warnings

        self._ctx = warnings.catch_warnings()
        self._ctx.__enter__()
        warnings.simplefilter("ignore")

    def __exit__(self, *exc: object) -> None:
        self._ctx.__exit__(*exc)


NUMBER_WORDS = {"one": 1, "two": 2, "three": 3, "four": 4, "six": 6, "seven": 7}


def test_dof_stated_in_robot_descriptions():
    """ "Allegro left hand, 16 DOF", "ASR two-DOF arm", ...: the loaded robot's dof."""
    claims = {}
    for name, entry in registry().items():
        m = re.search(r"\b(\d+|[a-z]+)[ -]DOF\b", entry.description)
        if m:
            word = m[1]
            claims[name] = int(word) if word.isdigit() else NUMBER_WORDS[word]
    assert len(claims) >= 4  # allegro (2), g1, finger_edu, asr_twodof
    with _quiet():
        assert {n: kc.load(n).dof for n in claims} == claims


def test_units_are_the_readmes():
    """ "(`"m"`, `"cm"`, `"mm"`)": the units a Transform carries."""
    m = one(r"length unit of its translation \(([^)]*)\)", readme())
    assert set(re.findall(r'"(\w+)"', m[1])) == set(UNIT_SCALE_M)


# --------------------------------------------------------- named constants in docs
#: ``NAME`` (value) or NAME = value, value a number as docs write it: 1e-06, 1e+100, 10**6,
#: 10^6, 2^64-1, 10,000,000; followed by a closing bracket, punctuation or a unit.
CONSTANT = re.compile(
    r"`?\b(?P<name>[A-Z][A-Z0-9]*(?:_[A-Z0-9]+)+)\b`? ?(?:\(|= ?)"
    r"(?P<value>\d{1,3}(?:,\d{3})+|\d+(?:\.\d+)?(?:[eE][-+]?\d+)?(?:(?:\^|\*\*)\d+(?: ?- ?1)?)?)"
    r"(?=[)\];,`]|\s+(?:\||\[px\]|(?:m|s|px|bytes|rad|in|joints|items)\b)|\s*$)",
    re.M,
)


@cache
def defined_constants() -> dict[str, list[str]]:
    """Module-level UPPER_CASE names of kinechain: name -> modules defining it."""
    out: dict[str, list[str]] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        module = ".".join(path.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
        for node in ast.parse(path.read_text()).body:
            if isinstance(node, (ast.Assign, ast.AnnAssign)):
                targets = node.targets if isinstance(node, ast.Assign) else [node.target]
                for t in targets:
                    if isinstance(t, ast.Name) and t.id.isupper():
                        out.setdefault(t.id, []).append(module)
    return out


def doc_value(text: str) -> float:
    expr = text.replace(",", "").replace("^", "**").replace(" ", "")
    if not re.fullmatch(r"[\d.eE+*-]+", expr):
        raise AssertionError(f"not a number: {text!r}")
    return float(eval(expr))  # digits and operators only, checked above


def constant_claims() -> list[tuple[str, str, str]]:
    claims = []
    for doc in [README, *DOCS]:
        for m in CONSTANT.finditer(doc.read_text()):
            if m["name"] in defined_constants():
                claims.append((doc.name, m["name"], m["value"]))
    return sorted(set(claims))


def test_the_constant_scan_finds_the_claims():
    names = {name for _, name, _ in constant_claims()}
    assert {"ORTHOGONALITY_TOLERANCE", "MAX_MAGNITUDE", "PARALLEL_MIN", "MAX_SEED"} <= names
    assert len(names) >= 20


@pytest.mark.parametrize(("doc", "name", "value"), constant_claims())
def test_named_constants_have_the_documented_value(doc: str, name: str, value: str):
    """``ORTHOGONALITY_TOLERANCE` (1e-6)``, ``MAX_SEED = 2^64-1``, ...: the constant of that
    name (in every module that defines it) has that value."""
    for module in defined_constants()[name]:
        actual = getattr(importlib.import_module(module), name)
        assert float(actual) == pytest.approx(doc_value(value), rel=1e-12), (doc, module)


def test_architecture_limits_are_the_judges():
    """docs/architecture.md: "a module over 800 lines or a function over 80"."""
    text = (ROOT / "docs" / "architecture.md").read_text()
    m = one(r"a module over (\d+) lines or a function over (\d+)", text)
    judge = ast.parse((ROOT / "tests" / "test_architecture.py").read_text())
    limits = {
        n.targets[0].id: ast.literal_eval(n.value)
        for n in judge.body
        if isinstance(n, ast.Assign) and isinstance(n.targets[0], ast.Name)
        and n.targets[0].id in ("MAX_MODULE_LINES", "MAX_FUNCTION_LINES")
    }  # fmt: skip
    assert limits == {"MAX_MODULE_LINES": int(m[1]), "MAX_FUNCTION_LINES": int(m[2])}


# -------------------------------------------------------------------- snapshots.md
def test_snapshot_figures():
    """docs/snapshots.md: the inlined viewer's size, the sphere cloud and frustum sampling
    numbers, and the meshcat version whose viewer the page fixes."""
    from kinechain.snapshots import markers
    from kinechain.snapshots.meshcat_api import meshcat_modules

    text = (ROOT / "docs" / "snapshots.md").read_text()
    kb = int(one(r"`main\.min\.js`, (\d+) kB\)", text)[1])
    assert round(meshcat_modules().main_js.stat().st_size / 1000) == kb
    assert int(one(r"cyan spheres \(a cloud above (\d+)\)", text)[1]) == markers.MAX_SPHERES
    assert int(one(r"\n(\d+) pixels per edge", text)[1]) == markers.FRUSTUM_EDGE_PIXELS
    version = one(r"The page also fixes three things in meshcat ([\d.]+):", text)[1]
    from importlib.metadata import version as installed

    assert installed("meshcat") == version


# ---------------------------------------------------------------------- compiling
def test_the_compile_notices_are_quoted_verbatim():
    from kinechain.batch.notice import MESSAGE
    from kinechain.compiling import BACKGROUND_MESSAGE, NEVER_MESSAGE

    text = (ROOT / "docs" / "threads.md").read_text()
    for line in (MESSAGE, BACKGROUND_MESSAGE, NEVER_MESSAGE):
        assert f"```\n{line}\n```" in text, line


# ------------------------------------------------------------------------ drift.md
DRIFT = ROOT / "docs" / "drift.md"


@pytest.mark.skipif(
    np.__version__ != "2.4.6" or platform.machine() not in ("x86_64", "AMD64"),
    reason="docs/drift.md's tables were measured with numpy 2.4.6 on x86-64",
)
def test_drift_tables_are_run_labs():
    """The seed-0 table is ``run_lab(seed=0).table()``; the five-seed table's columns are
    the same runs' crossings and maxima."""
    from kinechain.verify.drift import run_lab

    text = DRIFT.read_text()
    seed0 = text.split("## Measured table, seed 0")[1].split("```")[1].strip("\n")
    labs = {s: run_lab(seed=s) for s in range(5)}
    assert seed0 == labs[0].table().strip("\n")

    def run(rep, dtype, cadence):
        return next(
            r
            for r in rep.runs
            if (r.dtype, r.reproject_every, r.iterations) == (dtype, cadence, 1000)
        )

    def crossed_max(r) -> str:
        return f"{r.crossed_at or '–'} / {r.orthogonality_error.max():.2e}"

    for s, rep in labs.items():
        ident = [
            max(run(rep, dt, k).identity_error.max() for k in (1, 10, None))
            for dt in ("float32", "float64")
        ]
        row = (
            f"| {s} | {crossed_max(run(rep, 'float32', None))} | "
            f"{crossed_max(run(rep, 'float32', 10))} | "
            f"{run(rep, 'float32', 1).orthogonality_error.max():.2e} | "
            f"{run(rep, 'float64', None).orthogonality_error.max():.2e} | "
            f"{ident[0]:.2e} / {ident[1]:.2e} |"
        )
        assert row in text.splitlines(), row


# ------------------------------------------------------------------ paths in docs
PATH = re.compile(r"\b((?:tests|benchmarks|examples|docs|kinechain)/[\w./-]+\.(?:py|md|yaml))")
TEST_REF = re.compile(r"\b(tests/[\w/]+\.py)::(\w+)")


def test_every_file_and_test_the_docs_name_exists():
    missing = []
    for doc in [README, *DOCS]:
        text = doc.read_text()
        missing += [f"{doc.name}: {p}" for p in PATH.findall(text) if not (ROOT / p).exists()]
        for path, name in TEST_REF.findall(text):
            source = ROOT / path
            if not source.exists() or not re.search(rf"^def {name}\(", source.read_text(), re.M):
                missing.append(f"{doc.name}: {path}::{name}")
    assert not missing


def test_the_agreement_the_readme_says_is_tested_is_the_tests():
    """ "(9e-16 here, tested at 4e-15)": the bound tests/batch/test_single_kernels.py holds
    the compiled single queries to against Pinocchio."""
    stated = float(one(r"to float64 rounding \([\de.-]+ here, tested at ([\de.-]+)\)", readme())[1])
    source = ast.parse((ROOT / "tests" / "batch" / "test_single_kernels.py").read_text())
    bound = next(
        ast.literal_eval(n.value)
        for n in source.body
        if isinstance(n, ast.Assign) and getattr(n.targets[0], "id", None) == "AGREEMENT"
    )
    assert bound == stated
