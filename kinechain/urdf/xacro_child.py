"""The child process that expands one xacro file; run as a script, never imported by kinechain.

Expanding xacro runs the file's code. :mod:`kinechain.urdf.xacro_run` therefore starts this
script in a separate Python process (``python -I -S``: no environment-driven imports, no
site hooks) and bounds it from outside (wall time) and from inside, before xacro is imported:

* ``RLIMIT_AS`` [bytes]: the address space (a ``MemoryError`` past it);
* ``RLIMIT_FSIZE`` [bytes]: every file it writes, its output included;
* ``RLIMIT_CPU`` [s]: a second time bound should the parent die;
* ``RLIMIT_NPROC`` = 0: it cannot start processes (ignored for root);
* ``os.environ`` emptied: ``$(env NAME)`` fails and ``$(optenv NAME default)`` is its default.

Within xacro it narrows what the file's code can reach: ``$(find pkg)`` and ``package://``
resolve through the declared package directories only; every file xacro opens (includes,
``xacro.load_yaml``) must lie inside the allowed directories (symlinks resolved);
``$(eval ...)`` sees the few builtins ``${...}`` offers instead of all of Python's;
``python.type`` / ``python.vars`` are removed; and every expression is refused before it runs
if it names Python's internals anywhere in it, nested comprehensions included (a double
underscore, a generator's frame, ``mro``, ``str.format``'s attribute reads: see
:data:`INTERNALS`), the known ways from xacro's namespaces to ``os``.
None of this is a sandbox: other ways out may exist, and code that finds one runs with the
user's rights (inside the limits above).

Protocol: stdin is one JSON request; stdout is one JSON line (the report), followed on
success by the expanded URDF text (UTF-8). Only the standard library and xacro are used.
"""

from __future__ import annotations

import ast
import json
import os
import re
import sys
from typing import Any

try:
    import resource
except ImportError:  # Windows: no resource limits; the parent's time bound still holds
    resource = None  # type: ignore[assignment]

#: xacro warnings reported at most [count]; more are summarised in one line.
MAX_WARNINGS = 200
#: The builtins ``$(eval ...)`` may use: those xacro's ``${...}`` offers, less type and vars.
SAFE_BUILTINS = (
    "abs all any bool complex dict divmod enumerate filter float frozenset hash int "
    "isinstance issubclass len list map max min ord range repr reversed round set slice "
    "sorted str sum tuple zip"
).split()
#: Attribute names that lead from an expression's values to frames, code objects and
#: classes, and so to module globals (``os``): generator, coroutine and traceback frames, a
#: class's ``mro``, and ``format`` / ``format_map``, whose format strings read attributes
#: (``'{0.__class__}'``) from text built at run time. Any name starting with ``__`` too.
INTERNALS = frozenset(
    "gi_frame gi_code gi_yieldfrom cr_frame cr_code cr_await cr_origin ag_frame ag_code "
    "ag_await f_back f_globals f_locals f_builtins f_code tb_frame tb_next mro format "
    "format_map".split()
)
_DECLARED_ARG = re.compile(r"""<xacro:arg\b[^>]*\bname\s*=\s*["']([^"']+)["']""")
_USED_ARG = re.compile(r"""\$\(\s*arg\s+([^\s)]+)|\barg\(\s*["']([^"']+)["']""")


class UnknownPackage(LookupError):
    """``$(find pkg)`` or ``package://pkg`` of a package no declared directory holds."""

    def __init__(self, package: str) -> None:
        super().__init__(package)
        self.package = package


class Outside(PermissionError):
    """A file xacro would open outside the allowed directories: ``path`` as named, ``real``
    with symlinks resolved (what lies outside)."""

    def __init__(self, path: str, real: str) -> None:
        super().__init__(path)
        self.path, self.real = path, real


def limit(request: dict[str, Any]) -> None:
    """Lower the soft and hard limits (hard too: the file's code cannot raise them again)."""
    if resource is None:
        return
    bounds = (
        (resource.RLIMIT_AS, int(request["max_memory_bytes"])),
        (resource.RLIMIT_FSIZE, int(request["max_file_bytes"])),
        (resource.RLIMIT_CPU, int(request["max_cpu_s"])),
        (resource.RLIMIT_NPROC, 0),
    )
    for which, value in bounds:
        _, hard = resource.getrlimit(which)
        value = value if hard == resource.RLIM_INFINITY else min(value, hard)
        try:
            resource.setrlimit(which, (value, value))
        except (ValueError, OSError):  # a platform without this limit (macOS and RLIMIT_AS)
            pass


def inside(path: str, allowed: list[str]) -> bool:
    """Whether ``path`` (symlinks resolved) lies in one of the ``allowed`` real directories;
    by path components, so ``/x/pkg_evil`` is not inside ``/x/pkg``."""
    real = os.path.realpath(path)
    return any(os.path.commonpath([real, d]) == d for d in allowed)


class Resolver:
    """``$(find pkg)``, ``package://pkg/rest`` and the containment of every file opened."""

    def __init__(self, request: dict[str, Any], original_abs: Any) -> None:
        self.mapping: dict[str, str] = dict(request["mapping"])
        self.roots: list[str] = list(request["roots"])
        self.allowed = [os.path.realpath(d) for d in request["allowed"]]
        self.original_abs = original_abs

    def find(self, pkg: str) -> str:
        if pkg in self.mapping:
            return self.mapping[pkg]
        for root in self.roots:
            if os.path.isdir(os.path.join(root, pkg)):
                return os.path.join(root, pkg)
        raise UnknownPackage(pkg)

    def check(self, path: str) -> str:
        if not inside(path, self.allowed):
            raise Outside(os.path.abspath(path), os.path.realpath(path))
        return path

    def filename(self, spec: Any) -> str:
        if isinstance(spec, str) and spec.startswith("package://"):
            pkg, _, rest = spec[len("package://") :].partition("/")
            return self.check(os.path.join(self.find(pkg), rest))
        return self.check(self.original_abs(spec))


def internal_name(expr: str) -> str | None:
    """The first name in ``expr`` that reaches Python's internals (:data:`INTERNALS`, or a
    double underscore), anywhere in the expression; None if there is none, or if it is not
    Python (xacro's own compile then reports it)."""
    try:
        tree = ast.parse(expr.strip(), mode="eval")
    except (SyntaxError, ValueError):
        return None
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute):
            name = node.attr
        elif isinstance(node, ast.Name):
            name = node.id
        else:
            continue
        if name.startswith("__") or (isinstance(node, ast.Attribute) and name in INTERNALS):
            return name
    return None


def refuse_internals(expr: str, error: type[Exception]) -> None:
    """Raise ``error`` naming the first name of ``expr`` that reaches Python's internals."""
    name = internal_name(expr)
    if name is not None:
        hint = " (use % to format)" if name in ("format", "format_map") else ""
        raise error(
            f'the expression uses "{name}", which reaches Python\'s internals (double '
            f"underscores, frames, code, classes); kinechain refuses it in ${{...}} and "
            f"$(eval ...){hint}"
        )


def checked_safe_eval(original: Any, error: type[Exception]) -> Any:
    """xacro's ``safe_eval`` (``${...}``, YAML unit tags) after :func:`refuse_internals`."""

    def safe_eval(expr: str, globals: Any, locals: Any = None) -> Any:  # noqa: A002
        refuse_internals(expr, error)
        return original(expr, globals, locals)

    return safe_eval


def restricted_eval(sub: Any) -> Any:
    """xacro's ``$(eval ...)`` evaluator with SAFE_BUILTINS instead of all of Python's."""
    import builtins

    safe = {name: getattr(builtins, name) for name in SAFE_BUILTINS}

    class Names(dict):
        def __init__(self, context: dict[str, Any]) -> None:
            super().__init__()
            self.context = context

        def __missing__(self, key: str) -> Any:
            args = self.context["arg"]
            if key == "arg":
                return lambda name: sub.convert_value(args[name], "auto")
            if key == "dirname":
                return lambda: os.path.abspath(os.path.dirname(self.context["filename"]))
            if key in sub._eval_dict:
                return sub._eval_dict[key]
            return sub.convert_value(args[key], "auto")

    def evaluate(s: str, context: dict[str, Any]) -> str:
        context.setdefault("arg", {})
        if "__" in s:
            raise sub.SubstitutionException("$(eval ...) may not contain double underscores")
        refuse_internals(s, sub.SubstitutionException)
        return str(eval(s, {"__builtins__": safe}, Names(context)))  # noqa: S307 - xacro's own

    return evaluate


def install(xacro: Any, resolver: Resolver, messages: list[tuple[Any, str]]) -> None:
    """kinechain's hooks: package lookup, containment, the message sink, narrower eval."""
    sub = xacro.substitution_args
    sub._eval_find = resolver.find
    sub._eval_dict["find"] = resolver.find
    sub._eval = restricted_eval(sub)
    symbols = xacro.create_global_symbols()
    for name in ("type", "vars"):
        dict.pop(symbols["python"], name, None)
    xacro._global_symbols = symbols
    xacro.safe_eval = checked_safe_eval(xacro.safe_eval, xacro.XacroException)
    xacro.abs_filename_spec = resolver.filename
    original_parse = xacro.parse

    def parse(inp: Any, filename: Any = None) -> Any:
        if inp is None and filename:
            resolver.check(filename)
        return original_parse(inp, filename)

    def message(msg: Any, *args: Any, **kwargs: Any) -> None:
        text = " ".join(" ".join(str(m).split()) for m in (msg, *args))
        where = (xacro.filestack or [None])[-1]
        messages.append((where, f"{kwargs.get('alt_text') or ''}{text}".strip()))

    xacro.parse = parse
    xacro.color.message = message
    xacro.print_location = lambda: None  # the file is named in each message instead
    xacro.verbosity = 0


def _chain(exc: BaseException) -> list[BaseException]:
    """``exc`` and what it wraps (xacro's ``.exc``, causes, contexts), without repeats."""
    out: list[BaseException] = []
    cause: BaseException | None = exc
    while cause is not None and cause not in out:
        out.append(cause)
        cause = getattr(cause, "exc", None) or cause.__cause__ or cause.__context__
    return out


def classify(exc: BaseException, xacro: Any) -> dict[str, Any]:
    """What went wrong, for the parent's message (``kind`` and its details)."""
    inner = [f for f in (xacro.filestack or []) if f]
    report: dict[str, Any] = {"ok": False, "where": str(inner[-1]) if inner else None}
    chain = _chain(exc)
    arg_exc = getattr(exc, "exc", None)
    for e in chain:
        if isinstance(e, MemoryError):
            return {**report, "kind": "memory"}
        if isinstance(e, UnknownPackage):
            return {**report, "kind": "unknown_package", "package": e.package}
        if isinstance(e, Outside):
            return {**report, "kind": "outside", "path": e.path, "real": e.real}
    if type(arg_exc).__name__ == "ArgException":
        return {**report, "kind": "missing_arg", "name": str(arg_exc)}
    if isinstance(arg_exc, OSError):
        reason = arg_exc.strerror or str(arg_exc)
        return {
            **report,
            "kind": "unreadable",
            "name": str(arg_exc.filename or ""),
            "reason": reason,
        }
    if type(exc).__name__ == "ExpatError":
        return {**report, "kind": "xml", "message": str(exc)}
    text = " ".join(str(exc).split()) or type(exc).__name__
    return {**report, "kind": "other", "message": text}


def argument_names(request: dict[str, Any], includes: list[str]) -> list[str]:
    """Every argument name the processed files declare (``<xacro:arg>``) or use."""
    bodies = [request["text"]] if request["text"] is not None else []
    for f in ([request["source"]] if request["text"] is None else []) + includes:
        try:
            with open(f, encoding="utf-8") as stream:
                bodies.append(stream.read(int(request["max_output_bytes"])))
        except (OSError, UnicodeDecodeError):
            continue
    seen: set[str] = set()
    for body in bodies:
        seen.update(_DECLARED_ARG.findall(body))
        seen.update(a or b for a, b in _USED_ARG.findall(body))
    return sorted(seen)


def expand(xacro: Any, request: dict[str, Any]) -> tuple[dict[str, Any], str]:
    """Run xacro on the request's file or text: the report and the expanded text."""
    messages: list[tuple[Any, str]] = []
    install(xacro, Resolver(request, xacro.abs_filename_spec), messages)
    args = dict(request["args"])
    if request["text"] is None:
        doc = xacro.process_file(request["source"], mappings=args, verbosity=0)
    else:
        xacro.init_stacks(None)
        doc = xacro.parse(request["text"])
        xacro.process_doc(doc, mappings=args, verbosity=0)
    text = doc.toprettyxml(indent="  ")
    size = len(text.encode("utf-8", "surrogateescape"))  # a path's undecodable bytes as they are
    if size > int(request["max_output_bytes"]):
        return {"ok": False, "kind": "too_big", "size": size, "where": None}, ""
    includes = list(dict.fromkeys(str(f) for f in xacro.all_includes))
    shown = [[w, m] for w, m in messages[:MAX_WARNINGS]]
    if len(messages) > MAX_WARNINGS:
        shown.append([None, f"{len(messages) - MAX_WARNINGS} more xacro warnings not shown"])
    names = argument_names(request, includes) if args else []
    return {"ok": True, "warnings": shown, "includes": includes, "names": names}, text


def main() -> int:
    # read whole: the parent wrote it (xacro text up to MAX_URDF_BYTES, JSON-escaped)
    request = json.loads(sys.stdin.buffer.read())
    limit(request)
    os.environ.clear()
    sys.path[:] = list(request["sys_path"])
    text = ""
    try:
        import xacro
        import xacro.substitution_args  # noqa: F401 - the $(find) resolver lives here
    except ImportError as exc:
        report: dict[str, Any] = {"ok": False, "kind": "no_xacro", "message": str(exc)}
    else:
        try:
            report, text = expand(xacro, request)
        except MemoryError:
            report = {"ok": False, "kind": "memory", "where": None}
        except Exception as exc:  # noqa: BLE001 - xacro raises anything
            report = classify(exc, xacro)
    sys.stdout.buffer.write(json.dumps(report).encode("utf-8") + b"\n")
    sys.stdout.buffer.write(text.encode("utf-8", "surrogateescape"))
    sys.stdout.buffer.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
