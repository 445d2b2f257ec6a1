"""xacro files expanded without ROS.

**Expanding xacro is running the file's code.** ``${...}`` and ``$(eval ...)`` are Python
expressions, and escapes from the namespace xacro gives them are known; arguments passed
in ``xacro_args`` are code too where the file evaluates them (``${$(arg x)}``). Expand only
files you would run. kinechain contains the expansion but does not sandbox it: it runs in
a separate Python process (:mod:`kinechain.urdf.xacro_run`) bounded in wall time
(``XACRO_TIMEOUT_S``), memory (``XACRO_MAX_MEMORY_BYTES``) and output
(``MAX_URDF_BYTES``), without the caller's environment variables (``$(env NAME)`` fails,
``$(optenv NAME default)`` is its default), and it narrows what the file can reach
(:mod:`kinechain.urdf.xacro_child`): files are opened only inside the allowed directories,
``$(eval ...)`` gets a short list of builtins, ``python.type`` and ``python.vars`` are
removed. Code that escapes anyway runs with your rights inside those bounds.

Most robot packages ship ``robot.urdf.xacro``, not ``robot.urdf``. :func:`expand_xacro`
expands one with the ``xacro`` package from PyPI (the optional extra ``kinechain[xacro]``)
and returns URDF text that :func:`kinechain.load` reads like any URDF. ROS is not needed
and not consulted: ``$(find pkg)`` (in attributes and in ``$(eval find('pkg'))``) and
``package://pkg/...`` in ``<xacro:include filename>`` and ``xacro.load_yaml`` resolve
through ``package_dirs`` only:

* a mapping ``{"pkg": "/path/to/pkg"}``: the package's own directory;
* a sequence of directories that hold package folders (``/ws/src`` for
  ``/ws/src/pkg``), searched in order.

The allowed directories, where every file xacro opens must lie (symlinks resolved, by
path components: ``/x/pkg_evil`` is not inside ``/x/pkg``), are those ``package_dirs``
directories and the xacro file's own directory with everything below it (for xacro text,
the current directory). A read elsewhere is an :class:`~kinechain.errors.XacroError`
naming the file and the ``package_dirs`` entry that would allow it.

``package://`` mesh URIs stay as they are in the expanded text;
:func:`package_search_dirs` gives the directories ``Robot.package_dirs`` (and
:func:`kinechain.urdf.mesh_paths.resolve_mesh`) need to find those meshes. Each expansion
is its own process, so expansions in threads do not share xacro's module globals.
"""

from __future__ import annotations

import contextlib
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from kinechain.constants import (
    MAX_URDF_BYTES,
    XACRO_MAX_MEMORY_BYTES,
    XACRO_MAX_REPORT_BYTES,
    XACRO_TIMEOUT_S,
)
from kinechain.errors import URDFError, XacroError, optional_import, suggest, warn
from kinechain.urdf.xacro_run import XacroBounds, run_child

__all__ = [
    "XACRO_MARKERS",
    "XacroExpansion",
    "expand_xacro",
    "expand_xacro_detailed",
    "xacro_expansion",
    "looks_like_xacro",
    "xacro_sign",
    "is_xacro_path",
    "package_search_dirs",
]

_STRING_SOURCE = "<string>"
#: What marks unexpanded xacro in XML text: a substitution, an expression, an element.
XACRO_MARKERS = ("$(", "${", "<xacro:")
_COMMENT = re.compile(r"<!--.*?(?:-->|\Z)", re.S)
_MARKER = re.compile(r"\$\(|\$\{|<xacro:")
_NOT_READ = re.compile(r"<(gazebo|transmission)\b(?:[^>]*/>|.*?</\1\s*>)", re.S)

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


def xacro_sign(text: str) -> tuple[int, str] | None:
    """The first sign of unexpanded xacro that touches the robot: ``(line, the text there)``
    (``(3, '<xacro:macro name="arm"')``), or None. Comments never count, and a ``$(...)`` or
    ``${...}`` inside ``<gazebo>`` or ``<transmission>`` does not either: simulator plugin
    settings of real URDFs hold them, and kinechain reads neither element."""
    skipped = [m.span() for m in _COMMENT.finditer(text)] if "<!--" in text else []
    quiet = skipped + [m.span() for m in _NOT_READ.finditer(text)]
    for m in _MARKER.finditer(text):
        i = m.start()
        inside = quiet if m.group() != "<xacro:" else skipped
        if not any(a <= i < b for a, b in inside):
            return text.count("\n", 0, i) + 1, text[i : i + 40].split("\n")[0].strip()
    return None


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


def _split_dirs(package_dirs: PackageDirs | None) -> tuple[dict[str, str], list[str]]:
    """``(mapping package -> directory, directories holding packages)``, absolute."""
    if isinstance(package_dirs, Mapping):
        return {str(k): os.path.abspath(os.fspath(v)) for k, v in package_dirs.items()}, []
    if package_dirs is None:
        return {}, []
    return {}, [os.path.abspath(os.fspath(d)) for d in _as_sequence(package_dirs)]


def _known(mapping: Mapping[str, str], roots: Sequence[str]) -> list[str]:
    """Every package name the declared directories offer, for "did you mean"."""
    names = list(mapping)
    for root in roots:
        with contextlib.suppress(OSError):
            names += sorted(p.name for p in Path(root).iterdir() if p.is_dir())
    return names


def _import_xacro(source: str) -> None:
    """Refuse early, in the caller's words, when xacro is not installed."""
    optional_import("xacro", f"{source}: expanding xacro")  # only whether it imports


def _outside(source: str, path: str, real: str, allowed: Sequence[str]) -> XacroError:
    """The refusal of a read outside; a symlink is named with its target, whose folder is
    the one to declare (containment compares targets)."""
    folder = os.path.dirname(real)
    shown = f'"{path}"' + (f' (a link to "{real}")' if real != path else "")
    return XacroError(
        f"{source}: xacro: the file reads {shown}, outside the directories it may read "
        f"(its own directory tree and package_dirs: {', '.join(allowed)}); if you trust it, "
        f'declare the folder: package_dirs={{"{os.path.basename(folder)}": "{folder}"}}'
    )


def _error(source: str, report: Mapping[str, Any], known: list[str], bounds: XacroBounds,
           allowed: Sequence[str]) -> XacroError:  # fmt: skip
    """The one-line error of a failed expansion's report."""
    inner = report.get("where")
    where = f" (in {inner})" if inner and inner != source else ""
    kind = report.get("kind")
    if kind == "unknown_package":
        pkg = report["package"]
        close = suggest(pkg, known)
        hint = (" (did you mean " + " or ".join(f'"{c}"' for c in close) + "?)") if close else ""
        return XacroError(
            f'{source}: xacro: package "{pkg}" ($(find {pkg}) or package://{pkg}) is not in '
            f'package_dirs; pass package_dirs={{"{pkg}": "/path/to/{pkg}"}}{hint}{where}'
        )
    if kind == "outside":
        return _outside(source, report["path"], report.get("real", report["path"]), allowed)
    if kind == "missing_arg":
        name = report["name"]
        return XacroError(
            f'{source}: xacro: the file needs the argument "{name}" ($(arg {name})), which has '
            f'no default; pass xacro_args={{"{name}": "..."}}{where}'
        )
    if kind == "unreadable":
        name = report["name"]
        return XacroError(
            f'{source}: xacro: cannot read the included file "{name}": '
            f"{report['reason']}{_elsewhere(name)}{where}"
        )
    if kind == "memory":
        return XacroError(
            f"{source}: xacro: the expansion ran out of its memory bound, XACRO_MAX_MEMORY_BYTES"
            f" = {bounds.max_memory_bytes} bytes; its macros or expressions may grow without end"
        )
    if kind == "too_big":
        return XacroError(
            f"{source}: the expanded URDF is larger than MAX_URDF_BYTES = "
            f"{bounds.max_output_bytes} bytes ({report['size']} bytes)"
        )
    if kind == "xml":
        return XacroError(f"{source}: xacro: not well-formed XML: {report['message']}{where}")
    return XacroError(f"{source}: xacro cannot expand it: {report.get('message')}{where}")


def _elsewhere(name: str) -> str:
    """``; did you mean "..."?`` for a file of that name in a sibling folder."""
    path = Path(name)
    try:
        found = sorted(path.parent.parent.glob(f"*/{path.name}")) if path.name else []
    except (OSError, ValueError):
        found = []
    return f'; did you mean "{found[0]}"?' if found else ""


def _unused_args(source: str, args: Mapping[str, str], seen: Sequence[str]) -> list[str]:
    """Warnings for ``xacro_args`` that no processed file declares or uses."""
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
    """``xacro_args`` as xacro's strings: booleans as ``"true"``/``"false"`` (xacro's
    spelling), other non-strings through ``str``."""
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
        out[k] = _xacro_value(v)
    return out


def _xacro_value(value: Any) -> str:
    """An argument value as xacro reads it: a bool as ``"true"``/``"false"`` (xacro's
    spelling; Python's ``"True"`` would be another string), a str as it is, else ``str``."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return value if isinstance(value, str) else str(value)


def _read(path: str | os.PathLike[str]) -> tuple[str, str | None]:
    """``(source name, text or None for a file)``; a missing file is a URDFError."""
    if isinstance(path, str) and path.lstrip(" \t\r\n\ufeff").startswith("<"):
        if len(path.encode("utf-8", "surrogatepass")) > MAX_URDF_BYTES:
            raise URDFError(
                f"{_STRING_SOURCE}: larger than MAX_URDF_BYTES = {MAX_URDF_BYTES} bytes"
            )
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


def _own_dirs(source: str, text: str | None) -> list[str]:
    """A file's own directory and, for a symlink, its target's; for text, the current one
    (none where it was deleted)."""
    if text is None:
        return list(
            dict.fromkeys([os.path.dirname(source), os.path.dirname(os.path.realpath(source))])
        )
    with contextlib.suppress(OSError):
        return [os.getcwd()]
    return []


def _bounds() -> XacroBounds:
    """The bounds in force (read at each call, so they can be changed for one process)."""
    return XacroBounds(
        XACRO_TIMEOUT_S, XACRO_MAX_MEMORY_BYTES, MAX_URDF_BYTES, XACRO_MAX_REPORT_BYTES
    )


def xacro_expansion(
    path: str | os.PathLike[str],
    xacro_args: Mapping[str, Any] | None = None,
    package_dirs: PackageDirs | None = None,
) -> XacroExpansion:
    """:func:`expand_xacro_detailed` without issuing its warnings through Python's
    :mod:`warnings` (:func:`kinechain.load` issues them with the robot's)."""
    source, text = _read(path)
    args = _check_args(source, xacro_args)
    _import_xacro(source)
    mapping, roots = _split_dirs(package_dirs)
    allowed = [*_own_dirs(source, text), *mapping.values(), *roots]
    request = {"source": None if text is not None else source, "text": text, "args": args,
               "mapping": mapping, "roots": roots, "allowed": allowed}  # fmt: skip
    bounds = _bounds()
    report, out = run_child(request, bounds, source)
    try:
        if not report.get("ok"):
            raise _error(source, report, _known(mapping, roots), bounds, allowed)
        warnings = [
            f"{where or source}: xacro: {str(m).removeprefix('warning: ')}"
            for where, m in report["warnings"]
        ]
        warnings += _unused_args(source, args, [str(n) for n in report.get("names", [])])
        includes = tuple(str(f) for f in report["includes"])
    except XacroError:
        raise
    except (KeyError, TypeError, ValueError):  # a report the file's code wrote itself
        raise XacroError(
            f"{source}: xacro: the expansion process sent a malformed report"
        ) from None
    return XacroExpansion(out, source, tuple(warnings), includes, package_search_dirs(package_dirs))


def expand_xacro(
    path: str | os.PathLike[str],
    xacro_args: Mapping[str, Any] | None = None,
    package_dirs: PackageDirs | None = None,
) -> str:
    """Expand a xacro file into URDF XML text; see :func:`expand_xacro_detailed`.

    Expanding runs the file's code (see the module docstring for what is bounded)."""
    expansion = xacro_expansion(path, xacro_args, package_dirs)
    warn(expansion.warnings, stacklevel=3)
    return expansion.text


def expand_xacro_detailed(
    path: str | os.PathLike[str],
    xacro_args: Mapping[str, Any] | None = None,
    package_dirs: PackageDirs | None = None,
) -> XacroExpansion:
    """Expand a xacro file (or xacro XML text) into URDF XML, without ROS.

    Expanding runs the file's code: it happens in a child process bounded in wall time
    (``XACRO_TIMEOUT_S`` [s]), memory (``XACRO_MAX_MEMORY_BYTES`` [bytes]) and output
    (``MAX_URDF_BYTES`` [bytes]), without the caller's environment variables, reading only
    inside the allowed directories; it is not a sandbox (module docstring).

    Args:
        path: the ``.xacro`` file; or xacro XML text (a ``str`` starting with ``<``,
            whose relative includes resolve against, and must lie under, the current
            directory).
        xacro_args: ``<xacro:arg>`` values by name (``$(arg name)``); non-strings are
            converted with ``str``, booleans as xacro's ``true``/``false``.
        package_dirs: where ``$(find pkg)`` and ``package://pkg`` point, and where the
            file may read besides its own directory tree: a mapping
            ``{"pkg": "/path/to/pkg"}``, or directories holding package folders.

    Returns:
        The :class:`XacroExpansion` (text, warnings, included files, mesh search dirs). Its
        warnings are also issued as :class:`~kinechain.errors.KinechainWarning`.

    Raises:
        MissingDependencyError: ``xacro`` is not installed (``pip install "kinechain[xacro]"``).
        XacroError: a bound exceeded (time, memory, output), a file read outside the allowed
            directories, a package not in ``package_dirs``, an argument without value,
            malformed XML, or any other xacro error (its message, the file and the
            included file where it happened).
        URDFError: a missing file or invalid ``xacro_args``.
    """
    expansion = xacro_expansion(path, xacro_args, package_dirs)
    warn(expansion.warnings, stacklevel=3)
    return expansion
