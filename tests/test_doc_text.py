"""kinechain's docstrings and comments carry no issue numbers and no measured timings.

A docstring or comment says what the code does and why; which issue asked for it is the
history's business, and how long it takes is a measurement that belongs to ``benchmarks/``
and the README (it goes stale in the code). The texts are read from the source: every
module, class and function docstring (:mod:`ast`) and every comment (:mod:`tokenize`; a run
of full-line comments is one text).

The patterns are narrow so that units and physical durations stay allowed:

* an issue number is ``issue 19`` / ``issues 15, 16`` / ``PR 7`` / ``pull request #7`` /
  ``ticket 3`` or a bare ``#12``; the word "issue" alone (``kinechain issues warnings``) is
  not;
* a timing is a speed ratio (``5x faster``, ``2-5x less``, ``3 times slower``), or a sentence
  holding both a duration (a number with ``ns``, ``µs``, ``us``, ``ms``, ``s``, ``seconds`` or
  ``minutes``) and a word about the cost of running code (``costs``, ``took``, ``takes``,
  ``spent``, ``per call`` / ``per configuration`` / ..., ``each``, ``query``, ``run``,
  ``faster``, ``slower``, ``benchmark``). A unit in brackets (``[s]``, ``[m]``,
  ``[rad/s]``) has no number, and a duration the code works with (``default 10 s``, a stamp
  spacing of ``1.9 µs``, ``0.3 m/s x 0.065 s``) has no cost word.
"""

from __future__ import annotations

import ast
import io
import re
import tokenize
from collections.abc import Iterator
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "kinechain"

ISSUE = re.compile(
    r"\b(?:issues?|tickets?|PRs?|pull\s+requests?)\s*#?\d+\b|(?<![\w&#])#\d+\b", re.IGNORECASE
)
_NUMBER = r"\d(?:[\d,]*\d)?(?:\.\d+)?(?:e-?\d+)?"
DURATION = re.compile(
    rf"{_NUMBER}(?:\s*-\s*{_NUMBER})?\s*(?:ns|µs|μs|us|ms|s|secs?|seconds?|minutes?|mins?)\b"
)
COST = re.compile(
    r"\b(?:costs?|took|takes|spent|each|quer(?:y|ies)|runs?|faster|slower|benchmark\w*|"
    r"per\s+(?:call|query|configuration|element|row|point|frame|pixel|iteration))\b",
    re.IGNORECASE,
)
RATIO = re.compile(
    rf"\b{_NUMBER}(?:\s*-\s*{_NUMBER})?\s*(?:x|×|times)\s+"
    r"(?:faster|slower|quicker|less|more|the\s+(?:cost|time))\b",
    re.IGNORECASE,
)
#: Sentences end at a full stop, semicolon, ! or ? followed by white space, or a blank line.
SENTENCE_END = re.compile(r"[.;!?](?:\s+|$)|\n\s*\n")


def issue_number(text: str) -> str | None:
    """The first issue number in ``text``, or None."""
    found = ISSUE.search(text)
    return found.group() if found else None


def timing(text: str) -> str | None:
    """The first speed ratio, or the first sentence with a duration and a cost word, or None."""
    ratio = RATIO.search(text)
    if ratio:
        return ratio.group()
    for sentence in SENTENCE_END.split(text):
        if DURATION.search(sentence) and COST.search(sentence):
            return " ".join(sentence.split())
    return None


def has_issue_number(text: str) -> bool:
    return issue_number(text) is not None


def has_timing(text: str) -> bool:
    return timing(text) is not None


def texts(path: Path) -> Iterator[tuple[int, str]]:
    """(first line, text) of every docstring and comment of the module at ``path``."""
    source = path.read_text()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            doc = ast.get_docstring(node, clean=True)
            if doc:
                yield (node.body[0].lineno, doc)
    block: list[str] = []
    start = last = 0
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type != tokenize.COMMENT:
            continue
        line, text = tok.start[0], tok.string.lstrip("#:").strip()
        full_line = tok.line[: tok.start[1]].strip() == ""
        if block and full_line and line == last + 1:
            block.append(text)
        else:
            if block:
                yield (start, " ".join(block))
            block, start = [text], line
        last = line if full_line else -2  # an inline comment stands alone
    if block:
        yield (start, " ".join(block))


MODULES = sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)


def findings(find) -> list[str]:
    """``file:line: what`` for every docstring or comment in which ``find`` finds something
    (the line is the text's first)."""
    return [
        f"{path.relative_to(PACKAGE.parent)}:{line}: {found[:160]!r}"
        for path in MODULES
        for line, text in texts(path)
        if (found := find(text)) is not None
    ]


def test_no_issue_numbers_in_docstrings_or_comments():
    bad = findings(issue_number)
    assert not bad, "issue numbers (history belongs to git):\n" + "\n".join(bad)


def test_no_timings_in_docstrings_or_comments():
    bad = findings(timing)
    assert not bad, "timings (they belong to benchmarks/ and the README):\n" + "\n".join(bad)


@pytest.mark.parametrize(
    "text",
    [
        "The compiled path for a handful of configurations (issue 19).",
        "CLI commands for the features of issues 15, 16, 17 and 19.",
        "see #12 for the discussion",
        "merged in PR 7",
    ],
)
def test_the_issue_pattern_finds_an_issue_number(text):
    assert has_issue_number(text)


@pytest.mark.parametrize(
    "text",
    [
        "Category of every warning kinechain issues through Python's warnings.",
        "Issue each message as a KinechainWarning.",
        "&#9679; an HTML entity",
        "shape (N, 3) [m]",
    ],
)
def test_the_issue_pattern_leaves_other_text_alone(text):
    assert not has_issue_number(text)


@pytest.mark.parametrize(
    "text",
    [
        "Cost (Panda, every link): at N = 1 about 2.4 µs through fk_batch(q[None]).",
        "0.22-0.24 µs per configuration, against 0.70 µs for a Pinocchio call",
        "numba checks the type of each of its twenty arguments (about 1.8 µs)",
        "without numba's per-call type dispatch (0.2 us of a 2 us query)",
        "Pinocchio's XML reading is quadratic in them (100,000 took 30 s in one file).",
        "Returns the seconds it took (about 0.5 s from the cache, 10-20 s on a first run).",
        "a complete dict then costs one kernel call, 2-5x less than Pinocchio",
        "about 5x faster than numpy for all links",
        "a Python loop of 4x4 products, about 20 us each",
    ],
)
def test_the_timing_pattern_finds_a_timing(text):
    assert has_timing(text)


@pytest.mark.parametrize(
    "text",
    [
        "how long samples are kept [s], measured back from the latest sample (default 10 s)",
        "Largest stamp magnitude accepted [s]: 1e10 s is 317 years of Unix time, and float64 "
        "stamps there are still spaced 1.9 µs apart",
        "the detection is stamped 65 ms before the latest state, so resolving it with the "
        "latest state misplaces it by 0.3 m/s x 0.065 s = 1.95 cm",
        "Rows (vx, vy, vz, wx, wy, wz) [m/s, rad/s per unit joint rate]",
        "gap_before: stamp - t_before [s], from the sample at or before each stamp",
        "output memory is N x links x 128 bytes per configuration",
        "Wall-time bound of one xacro expansion [s]; each call runs in a child process",
        "a 3x4 product per frame, each row (x, y, z)",
    ],
)
def test_the_timing_pattern_leaves_units_and_durations_alone(text):
    assert not has_timing(text)
