"""xacro files expanded without ROS.

Most robot packages ship ``robot.urdf.xacro``, not ``robot.urdf``.
:func:`expand_xacro` expands one with the ``xacro`` package from PyPI (the optional
extra ``kinechain[xacro]``) and returns URDF text that :func:`kinechain.load` reads
like any URDF. ROS is not needed: ``$(find pkg)`` (in attributes and in
``$(eval find('pkg'))``) and ``package://pkg/...`` in ``<xacro:include filename>``
and ``xacro.load_yaml`` resolve through ``package_dirs``:

* a mapping ``{"pkg": "/path/to/pkg"}``: the package's own directory;
* a sequence of directories that hold package folders (``/ws/src`` for
  ``/ws/src/pkg``), searched in order;
* when neither names the package and ROS is installed, xacro's own lookup
  (``ament_index_python``) is tried last.

``package://`` mesh URIs stay as they are in the expanded text;
:func:`package_search_dirs` gives the directories ``Robot.package_dirs`` (and
:func:`kinechain.urdf.mesh_paths.resolve_mesh`) need to find those meshes.

xacro keeps its state in module globals (the file stack, the substitution
arguments, the include list), so expansions are serialised by one lock, and
kinechain's hooks (the ``$(find)`` resolver, the ``package://`` include
resolver, the message sink) are installed only while that lock is held and
restored afterwards, even on error. Code that calls ``xacro`` itself from another
thread at the same moment would see those hooks; kinechain never does.

Expanding a xacro file evaluates its ``${...}`` expressions (xacro's restricted
Python): expand only files you would run.
"""

from __future__ import annotations

import contextlib
import os
import re
import threading
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from kinechain.constants import MAX_URDF_BYTES
from kinechain.errors import MissingDependencyError, URDFError, suggest

__all__ = [
    "XACRO_MARKERS",
    "XacroExpansion",
    "expand_xacro",
    "expand_xacro_detailed",
    "looks_like_xacro",
    "is_xacro_path",
    "package_search_dirs",
]

#: One expansion at a time: xacro's state lives in module globals.
_LOCK = threading.Lock()

_STRING_SOURCE = "<string>"
#: What marks unexpanded xacro in XML text: a substitution, an expression, an element.
XACRO_MARKERS = ("$(", "${", "<xacro:")
_COMMENT = re.compile(r"<!--.*?(?:-->|\Z)", re.S)
_DECLARED_ARG = re.compile(r"""<xacro:arg\b[^>]*\bname\s*=\s*["']([^"']+)["']""")
_USED_ARG = re.compile(r"""\$\(\s*arg\s+([^\s)]+)|\barg\(\s*["']([^"']+)["']""")

PackageDirs = Mapping[str, "str | os.PathLike[str]"] | Sequence["str | os.PathLike[str]"]


@dataclass(frozen=True)
class XacroExpansion:
    """The result of one expansion.

    Attributes:
        text: the expanded URDF XML.
        source: the xacro file, or ``"<string>"``.
        warnings: one-line ``file: xacro: ...`` notes (xacro's own warnings, and
            ``xacro_args`` that no processed file declares or uses).
        includes: every file the expansion read besides ``source``, in order.
        package_dirs: directories for ``Robot.package_dirs``
            (:func:`package_search_dirs` of the ``package_dirs`` given).
    """

    text: str
    source: str
    warnings: tuple[str, ...] = ()
    includes: tuple[str, ...] = ()
    package_dirs: tuple[Path, ...] = ()


def looks_like_xacro(text: str) -> bool:
    """Whether XML text holds unexpanded xacro outside its comments.

    True for a ``$(...)`` substitution, a ``${...}`` expression or an ``<xacro:...>``
    element. A bare ``xmlns:xacro`` declaration does not count: files xacro has
    already expanded keep it (39 of example-robot-data's URDFs do), and so do
    comments quoting xacro source (17 hold ``${`` in comments only).
    """
    if not any(marker in text for marker in XACRO_MARKERS):
        return False
    bare = _COMMENT.sub("", text)
    return any(marker in bare for marker in XACRO_MARKERS)


def is_xacro_path(path: str | os.PathLike[str]) -> bool:
    """Whether a file name ends in ``.xacro`` (``robot.urdf.xacro``, ``robot.xacro``)."""
    return os.fspath(path).lower().endswith(".xacro")


def package_search_dirs(package_dirs: PackageDirs | None) -> tuple[Path, ...]:
    """Directories that ``package://pkg/...`` mesh URIs resolve against.

    For a mapping ``{"pkg": dir}``: ``dir``'s parent when ``dir`` is named ``pkg``
    (``parent/pkg/rest`` is then found), else ``dir`` itself (``dir/rest``, the
    fallback of :func:`kinechain.urdf.mesh_paths.resolve_mesh`). A sequence is kept as it is.
    Absolute paths, without duplicates, in order.
    """
    out: list[Path] = []
    if package_dirs is None:
        return ()
    if isinstance(package_dirs, Mapping):
        for pkg, d in package_dirs.items():
            p = Path(d).absolute()
            out.append(p.parent if p.name == pkg else p)
    else:
        out = [Path(d).absolute() for d in _as_sequence(package_dirs)]
    return tuple(dict.fromkeys(out))


def _as_sequence(package_dirs: Any) -> Sequence[Any]:
    if isinstance(package_dirs, (str, os.PathLike)):
        return [package_dirs]
    return list(package_dirs)


class _UnknownPackage(LookupError):
    """Raised inside xacro by kinechain's ``$(find)``; carries the package name."""

    def __init__(self, package: str) -> None:
        super().__init__(package)
        self.package = package


class _Resolver:
    """``$(find pkg)`` and ``package://pkg/rest`` through ``package_dirs``."""

    def __init__(self, package_dirs: PackageDirs | None, ros_find: Any) -> None:
        self.mapping: dict[str, Path] = {}
        self.roots: list[Path] = []
        if isinstance(package_dirs, Mapping):
            self.mapping = {str(k): Path(v).absolute() for k, v in package_dirs.items()}
        elif package_dirs is not None:
            self.roots = [Path(d).absolute() for d in _as_sequence(package_dirs)]
        self.ros_find = ros_find

    def find(self, pkg: str) -> str:
        if pkg in self.mapping:
            return str(self.mapping[pkg])
        for root in self.roots:
            if (root / pkg).is_dir():
                return str(root / pkg)
        try:
            return str(self.ros_find(pkg))
        except Exception:  # noqa: BLE001 - no ROS, or ROS does not know it either
            raise _UnknownPackage(pkg) from None

    def known(self) -> list[str]:
        names = list(self.mapping)
        for root in self.roots:
            with contextlib.suppress(OSError):
                names += sorted(p.name for p in root.iterdir() if p.is_dir())
        return names

    def filename(self, spec: str, original: Any) -> str:
        if isinstance(spec, str) and spec.startswith("package://"):
            pkg, _, rest = spec[len("package://") :].partition("/")
            return os.path.join(self.find(pkg), rest)
        return original(spec)


def _import_xacro(source: str) -> Any:
    try:
        import xacro
        import xacro.substitution_args  # noqa: F401 - the $(find) resolver lives here
    except ImportError as exc:
        raise MissingDependencyError(
            f'{source}: expanding xacro needs the xacro package: pip install "kinechain[xacro]" '
            f"({exc})"
        ) from None
    return xacro


@contextlib.contextmanager
def _hooks(xacro: Any, resolver: _Resolver, messages: list[tuple[Any, str]]) -> Iterator[None]:
    """Install kinechain's resolvers and message sink in xacro; restore them on exit."""
    sub = xacro.substitution_args
    color = xacro.color
    saved = (
        sub._eval_find,
        sub._eval_dict.get("find"),
        xacro.abs_filename_spec,
        color.message,
        xacro.print_location,
        xacro.verbosity,
        xacro.filestack,
        xacro.macrostack,
    )
    original_abs = xacro.abs_filename_spec

    def message(msg: Any, *args: Any, **kwargs: Any) -> None:
        text = " ".join(" ".join(str(m).split()) for m in (msg, *args))
        where = (xacro.filestack or [None])[-1]
        messages.append((where, f"{kwargs.get('alt_text') or ''}{text}".strip()))

    sub._eval_find = resolver.find
    sub._eval_dict["find"] = resolver.find
    xacro.abs_filename_spec = lambda spec: resolver.filename(spec, original_abs)
    color.message = message
    xacro.print_location = lambda: None  # the file is named in each message instead
    xacro.verbosity = 0
    try:
        yield
    finally:
        sub._eval_find, find, xacro.abs_filename_spec, color.message = saved[:4]
        sub._eval_dict["find"] = find
        xacro.print_location, xacro.verbosity, xacro.filestack, xacro.macrostack = saved[4:8]
        xacro.substitution_args_context["arg"] = {}


def _error(source: str, exc: BaseException, xacro: Any, resolver: _Resolver) -> URDFError:
    """A one-line URDFError for anything xacro raised."""
    inner = [f for f in (xacro.filestack or []) if f]
    where = f" (in {inner[-1]})" if inner and inner[-1] != source else ""
    cause: BaseException | None = exc
    while cause is not None and not isinstance(cause, _UnknownPackage):
        cause = getattr(cause, "exc", None) or cause.__cause__ or cause.__context__
    if isinstance(cause, _UnknownPackage):
        pkg = cause.package
        close = suggest(pkg, resolver.known())
        hint = (" (did you mean " + " or ".join(f'"{c}"' for c in close) + "?)") if close else ""
        return URDFError(
            f'{source}: xacro: package "{pkg}" ($(find {pkg}) or package://{pkg}) is not in '
            f'package_dirs; pass package_dirs={{"{pkg}": "/path/to/{pkg}"}}{hint}{where}'
        )
    arg_exc = getattr(exc, "exc", None)
    if type(arg_exc).__name__ == "ArgException":
        name = str(arg_exc)
        return URDFError(
            f'{source}: xacro: the file needs the argument "{name}" ($(arg {name})), which has '
            f'no default; pass xacro_args={{"{name}": "..."}}{where}'
        )
    if isinstance(arg_exc, OSError):
        name = str(arg_exc.filename or "")
        return URDFError(
            f'{source}: xacro: cannot read the included file "{name}": '
            f"{arg_exc.strerror or arg_exc}{_elsewhere(name)}{where}"
        )
    if type(exc).__name__ == "ExpatError":
        return URDFError(f"{source}: xacro: not well-formed XML: {exc}{where}")
    text = " ".join(str(exc).split()) or type(exc).__name__
    return URDFError(f"{source}: xacro cannot expand it: {text}{where}")


def _elsewhere(name: str) -> str:
    """``; did you mean "..."?`` for a file of that name in a sibling folder."""
    path = Path(name)
    try:
        found = sorted(path.parent.parent.glob(f"*/{path.name}")) if path.name else []
    except (OSError, ValueError):
        found = []
    return f'; did you mean "{found[0]}"?' if found else ""


def _unused_args(
    source: str, args: Mapping[str, str], files: Sequence[str], text: str | None
) -> list[str]:
    """Warnings for ``xacro_args`` that no processed file declares or uses."""
    if not args:
        return []
    seen: set[str] = set()
    bodies = [text] if text is not None else []
    for f in files:
        with contextlib.suppress(OSError, UnicodeDecodeError):
            bodies.append(Path(f).read_text(encoding="utf-8"))
    for body in bodies:
        seen.update(_DECLARED_ARG.findall(body))
        seen.update(a or b for a, b in _USED_ARG.findall(body))
    out = []
    for name in args:
        if name not in seen:
            close = suggest(name, sorted(seen))
            hint = ("; did you mean " + " or ".join(f'"{c}"' for c in close) + "?") if close else ""
            out.append(
                f'{source}: xacro: argument "{name}" is declared by no <xacro:arg> and used by no '
                f"$(arg) of the files expanded; it has no effect{hint}"
            )
    return out


def _check_args(source: str, xacro_args: Mapping[str, Any] | None) -> dict[str, str]:
    if xacro_args is None:
        return {}
    if not isinstance(xacro_args, Mapping):
        raise URDFError(
            f"{source}: xacro_args must be a mapping name -> value, e.g. "
            f'xacro_args={{"prefix": "left_"}}, not {type(xacro_args).__name__}'
        )
    out = {}
    for k, v in xacro_args.items():
        if not isinstance(k, str) or not re.fullmatch(r"[A-Za-z_][\w.-]*", k):
            raise URDFError(f"{source}: xacro argument name {k!r} is not a valid xacro name")
        out[k] = v if isinstance(v, str) else str(v).lower() if isinstance(v, bool) else str(v)
    return out


def _read(path: str | os.PathLike[str]) -> tuple[str, str | None]:
    """``(source name, text or None for a file)``; a missing file is a URDFError."""
    if isinstance(path, str) and path.lstrip(" \t\r\n\ufeff").startswith("<"):
        return _STRING_SOURCE, path
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"expand_xacro expects a path or XML text, not {type(path).__name__}")
    p = Path(path)
    if not p.is_file():
        what = "is a directory" if p.is_dir() else "does not exist"
        raise URDFError(f'xacro file "{p}" {what}; pass the path of a .xacro file')
    if p.stat().st_size > MAX_URDF_BYTES:
        raise URDFError(f"{p}: larger than MAX_URDF_BYTES = {MAX_URDF_BYTES} bytes")
    return str(p.absolute()), None


def expand_xacro(
    path: str | os.PathLike[str],
    xacro_args: Mapping[str, Any] | None = None,
    package_dirs: PackageDirs | None = None,
) -> str:
    """Expand a xacro file into URDF XML text; see :func:`expand_xacro_detailed`."""
    return expand_xacro_detailed(path, xacro_args, package_dirs).text


def expand_xacro_detailed(
    path: str | os.PathLike[str],
    xacro_args: Mapping[str, Any] | None = None,
    package_dirs: PackageDirs | None = None,
) -> XacroExpansion:
    """Expand a xacro file (or xacro XML text) into URDF XML, without ROS.

    Args:
        path: the ``.xacro`` file; or xacro XML text (a ``str`` starting with ``<``,
            whose relative includes resolve against the current directory).
        xacro_args: ``<xacro:arg>`` values by name (``$(arg name)``); non-strings are
            converted with ``str`` (booleans as ``true``/``false``).
        package_dirs: where ``$(find pkg)`` and ``package://pkg`` point: a mapping
            ``{"pkg": "/path/to/pkg"}``, or directories holding package folders.

    Returns:
        The :class:`XacroExpansion` (text, warnings, included files, mesh search dirs).

    Raises:
        MissingDependencyError: ``xacro`` is not installed (``pip install "kinechain[xacro]"``).
        URDFError: a missing file, a package not in ``package_dirs``, an argument
            without value, malformed XML, or any other xacro error (its message,
            the file and the included file where it happened).
    """
    source, text = _read(path)
    args = _check_args(source, xacro_args)
    xacro = _import_xacro(source)
    messages: list[tuple[Any, str]] = []
    with _LOCK:
        resolver = _Resolver(package_dirs, xacro.substitution_args._eval_find)
        first_include = len(xacro.all_includes)
        try:
            with _hooks(xacro, resolver, messages):
                try:
                    doc = _process(xacro, source, text, dict(args))
                except Exception as exc:  # noqa: BLE001 - xacro raises anything
                    raise _error(source, exc, xacro, resolver) from None
        finally:
            includes = tuple(dict.fromkeys(str(f) for f in xacro.all_includes[first_include:]))
            del xacro.all_includes[first_include:]
    out = doc.toprettyxml(indent="  ")
    if len(out.encode("utf-8")) > MAX_URDF_BYTES:
        raise URDFError(
            f"{source}: the expanded URDF is larger than MAX_URDF_BYTES = {MAX_URDF_BYTES} bytes"
        )
    warnings = [f"{where or source}: xacro: {m.removeprefix('warning: ')}" for where, m in messages]
    warnings += _unused_args(
        source, args, ([] if text is not None else [source]) + list(includes), text
    )
    return XacroExpansion(out, source, tuple(warnings), includes, package_search_dirs(package_dirs))


def _process(xacro: Any, source: str, text: str | None, args: dict[str, str]) -> Any:
    """Run xacro on a file or on text; the DOM document."""
    if text is None:
        return xacro.process_file(source, mappings=args, verbosity=0)
    xacro.init_stacks(None)
    doc = xacro.parse(text)
    xacro.process_doc(doc, mappings=args, verbosity=0)
    return doc
