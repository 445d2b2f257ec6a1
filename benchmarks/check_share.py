"""The share of kinechain's code lines that check inputs, per package and in all.

Run: python benchmarks/check_share.py [PACKAGE_DIR]   (default: the kinechain/ beside this)

Code lines: the non-blank lines of ``kinechain/**/*.py`` that are neither comments nor
docstrings. Check lines: the lines of every ``if`` statement whose body ends in ``raise``
(the test and the message), of every ``except`` handler that ends in ``raise``, and of every
other ``raise`` statement. Read with :mod:`ast`, never by importing the package.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path


def _docstring_lines(tree: ast.Module) -> set[int]:
    lines: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant):
            if isinstance(node.value.value, str):
                lines.update(range(node.lineno, (node.end_lineno or node.lineno) + 1))
    return lines


def code_lines(source: str, tree: ast.Module) -> set[int]:
    """Line numbers of code: not blank, not a comment, not a docstring (or other bare string)."""
    docs = _docstring_lines(tree)
    return {
        i
        for i, text in enumerate(source.splitlines(), 1)
        if text.strip() and not text.strip().startswith("#") and i not in docs
    }


def check_lines(tree: ast.Module) -> set[int]:
    """Line numbers of refusals: ``if ...: raise``, ``except ...: raise``, ``raise``."""
    lines: set[int] = set()
    for node in ast.walk(tree):
        last = node.body[-1] if isinstance(node, (ast.If, ast.ExceptHandler)) else None
        if isinstance(last, ast.Raise):
            lines.update(range(node.lineno, (last.end_lineno or last.lineno) + 1))
        elif isinstance(node, ast.Raise):
            lines.update(range(node.lineno, (node.end_lineno or node.lineno) + 1))
    return lines


def main(package: Path) -> None:
    per: dict[str, list[int]] = {}
    for path in sorted(package.rglob("*.py")):
        source = path.read_text(encoding="utf-8")
        tree = ast.parse(source)
        code = code_lines(source, tree)
        part = path.relative_to(package).parts[0]
        key = part if (package / part).is_dir() else "flat modules"
        total = per.setdefault(key, [0, 0])
        total[0] += len(code)
        total[1] += len(check_lines(tree) & code)
    code_all, checks_all = (sum(v[k] for v in per.values()) for k in (0, 1))
    print(f"kinechain: {checks_all} of {code_all} code lines check inputs "
          f"({100 * checks_all / code_all:.1f}%)")  # fmt: skip
    for key, (code, checks) in sorted(per.items()):
        print(f"  {key:14s} {checks:5d} of {code:5d} ({100 * checks / code:.1f}%)")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parents[1] / "kinechain")
