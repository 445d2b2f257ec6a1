"""When numba compiles: every wait is announced, and by default no call waits for it.

kinechain's compiled kernels (``cache=True``) are compiled once per machine and then loaded
from numba's on-disk cache (the package's ``__pycache__``, or ``NUMBA_CACHE_DIR``). Before a
kernel module calls a kernel not yet loaded in this process, it asks :func:`ready`, which looks
for the kernel in numba's cache index without compiling anything, and then follows
:func:`compile_mode` (the environment variable ``KINECHAIN_COMPILE``):

``background`` (the default)
    a kernel missing from the cache is not compiled in this process: the call is served by
    the numpy path (the same answers, more slowly) while one background process
    (``python -m kinechain.prebuild``, one per cache directory at a time, found through a
    lock file holding its pid) compiles every kernel into the cache. This process switches to
    the compiled kernels as soon as the cache holds them (it looks again at most every
    :data:`RECHECK_INTERVAL_S`). Where no cache directory is writable, the kernel is compiled
    in this process as with ``inline`` (the command line serves the numpy path instead:
    :func:`never_wait`).
``inline``
    compile in this process on first use (the call waits, announced).
``never``
    never compile: the cached kernels, else the numpy path; no background process.

Explicitly compiled calls (``backend="numba"``, ``Robot.warm_up``) always compile inline.

Every wait is announced once per process and kernel family, on stderr, before it begins
(:data:`COMPILE_MESSAGE`, from numba's ``"numba:compile"`` event, which fires only on a
cache miss), and so is the numpy path serving while the background process builds
(:data:`BACKGROUND_MESSAGE`) or for good (:data:`NEVER_MESSAGE`). Kernel modules register
their family (:func:`register`) with what a first compile costs.

The cache is read through numba's cache index (the dispatcher's ``_cache``: its
``_index_key`` and its index file's ``_load_index``), the same lookup numba makes before it
compiles; if those internals are missing or fail, :func:`ready` answers ``True`` and the call
behaves as before (compiles inline, announced). ``NUMBA_DISABLE_JIT`` leaves no dispatcher to
read: the kernels then run as Python, as numba makes them.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from kinechain.errors import ConfigurationError

__all__ = [
    "BACKGROUND_MESSAGE",
    "BUILD_ESTIMATE_S",
    "COMPILE_MESSAGE",
    "ENVIRONMENT_VARIABLE",
    "LOCK_NAME",
    "LOG_NAME",
    "MODES",
    "NEVER_MESSAGE",
    "RECHECK_INTERVAL_S",
    "Family",
    "acquire_lock",
    "build_process",
    "compile_mode",
    "decide",
    "families",
    "install",
    "is_cached",
    "lock_holder",
    "never_wait",
    "notices_printed",
    "ready",
    "register",
    "release_lock",
]

#: The environment variable that chooses the compile policy.
ENVIRONMENT_VARIABLE = "KINECHAIN_COMPILE"
#: Its values, the default first.
MODES = ("background", "inline", "never")
#: Shortest interval between two looks at the cache while the numpy path serves [s].
RECHECK_INTERVAL_S = 1.0
#: The lock file of the background build, in the cache directory: the builder's pid.
LOCK_NAME = "kinechain-prebuild.lock"
#: The background build's output, beside its lock file.
LOG_NAME = "kinechain-prebuild.log"
#: What the background build costs with an empty cache on a 2-core machine [s].
BUILD_ESTIMATE_S = "120-180"

#: Printed before the first compile of a family's kernels in a process.
COMPILE_MESSAGE = (
    "kinechain: compiling the kernels of {label} on first use (about {estimate} s, once per "
    "machine: numba caches them on disk)"
)
#: Printed (once per process) when the numpy path first serves a call while the background
#: build runs.
BACKGROUND_MESSAGE = (
    "kinechain: the numpy path serves {label} (same answers, slower) while a background "
    "process compiles kinechain's kernels into numba's cache (about {estimate} s, once per "
    "machine; log: {log}); every call switches to them once they are cached"
)
#: Printed (once per process) when the numpy path first serves a call for good.
NEVER_MESSAGE = (
    "kinechain: the numpy path serves {label} (same answers, slower): its compiled kernels "
    "are not cached and {reason}"
)

_PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__))


@dataclass(frozen=True)
class Family:
    """A group of kernels announced together: its ``label`` (what the user called, e.g.
    ``"fk_batch"``) and ``estimate`` (what its first compile costs with an empty cache, a
    range in seconds as text)."""

    label: str
    estimate: str


_FAMILIES: dict[str, Family] = {}
_LOCK = threading.RLock()
_STATE: dict[str, Any] = {
    "installed": False,
    "printed": set(),  # families announced in this process
    "next_look": {},  # family -> monotonic time of the next look at the cache
    "child": None,  # the background build this process started (a Popen), if any
    "built": set(),  # the dof sets of the builds this process started
    "no_wait": False,  # never_wait(): no inline compile unless asked for
}
_DEPTH = threading.local()


def register(module: str, label: str, estimate: str) -> Family:
    """Name the kernels of ``module`` (its ``__name__``, or ``module.function`` for one
    kernel) for the notices: ``label`` and the ``estimate`` of their first compile [s, as
    text such as ``"3-6"``]."""
    family = Family(label, estimate)
    _FAMILIES[module] = family
    return family


def families() -> MappingProxyType[str, Family]:
    """The registered families by module name (read-only)."""
    return MappingProxyType(_FAMILIES)


def compile_mode() -> str:
    """The compile policy: ``KINECHAIN_COMPILE`` (one of :data:`MODES`), ``"background"``
    when unset or empty. Raises :class:`ConfigurationError` for another value."""
    value = os.environ.get(ENVIRONMENT_VARIABLE, "").strip().lower()
    if not value:
        return MODES[0]
    if value not in MODES:
        raise ConfigurationError(
            f"{ENVIRONMENT_VARIABLE}={os.environ[ENVIRONMENT_VARIABLE]!r} is not a compile "
            f"policy; set it to one of {', '.join(MODES)} (or unset it: background)"
        )
    return value


@contextlib.contextmanager
def never_wait() -> Iterator[None]:
    """Within the block this process compiles inline only when asked (``KINECHAIN_COMPILE=
    inline``, ``backend="numba"``, ``warm_up``): where the background build cannot run,
    the numpy path serves. The command line runs every command in it."""
    before = _STATE["no_wait"]
    _STATE["no_wait"] = True
    try:
        yield
    finally:
        _STATE["no_wait"] = before


# ------------------------------------------------------------------ the cache, read only
def is_cached(dispatcher: Any, argtypes: tuple[Any, ...]) -> bool | None:
    """Whether numba's on-disk cache holds ``dispatcher`` compiled for exactly ``argtypes``
    (numba types), for this numba, CPU and source; ``None`` where it cannot tell (no cache,
    numba's internals changed, ``NUMBA_DISABLE_JIT``). Compiles nothing."""
    try:
        cache = dispatcher._cache
        key = cache._index_key(tuple(argtypes), dispatcher.targetctx.codegen())
        index = cache._cache_file._load_index()
        name = index.get(key)
        return name is not None and os.path.isfile(os.path.join(cache.cache_path, name))
    except Exception:  # noqa: BLE001 - any failure: today's behaviour (compile inline)
        return None


def _loaded(dispatcher: Any) -> bool:
    """Whether ``dispatcher`` has a compiled specialisation in this process (or is no
    dispatcher at all: plain Python under ``NUMBA_DISABLE_JIT``)."""
    overloads = getattr(dispatcher, "overloads", None)
    return overloads is None or len(overloads) > 0


def _has(dispatcher: Any, argtypes: tuple[Any, ...]) -> bool:
    """Whether ``dispatcher`` is compiled for exactly ``argtypes`` in this process."""
    overloads = getattr(dispatcher, "overloads", None)
    return overloads is None or tuple(argtypes) in overloads


def _writable(path: str) -> bool:
    try:
        os.makedirs(path, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
    except OSError:
        return False
    return True


def _lock_dir(dispatcher: Any) -> str | None:
    """Where the background build's lock and log live: ``NUMBA_CACHE_DIR``, else the
    package's ``__pycache__``, else beside the kernel's cache; ``None`` if none is writable."""
    try:
        import numba

        chosen = numba.config.CACHE_DIR
    except Exception:  # noqa: BLE001 - numba missing or changed
        chosen = ""
    candidates = [chosen] if chosen else [os.path.join(_PACKAGE_DIR, "__pycache__")]
    path = getattr(getattr(dispatcher, "_cache", None), "cache_path", None)
    if path:
        candidates.append(os.path.dirname(path))
    return next((c for c in candidates if _writable(c)), None)


# ------------------------------------------------------------------ the lock
def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    return True


def lock_holder(path: str) -> int | None:
    """The pid in lock file ``path`` if that process is alive, else ``None`` (no lock, or a
    stale one: a dead process's or one holding no pid, which is removed)."""
    try:
        with open(path) as f:
            text = f.read().strip()
    except OSError:
        return None
    pid = int(text) if text.isdigit() else 0
    if pid > 0 and _alive(pid):
        return pid
    with contextlib.suppress(OSError):
        os.remove(path)
    return None


def acquire_lock(path: str, pid: int) -> bool:
    """Create lock file ``path`` holding ``pid`` (written whole before it appears: a hard
    link of a finished file); ``False`` if a live process holds it (a stale lock is removed
    first)."""
    tmp = f"{path}.{os.getpid()}.{threading.get_ident()}"
    try:
        with open(tmp, "w") as f:
            f.write(str(pid))
        for _ in range(2):
            try:
                os.link(tmp, path)
            except FileExistsError:
                if lock_holder(path) is not None:
                    return False
                continue
            return True
        return False
    except OSError:
        return False
    finally:
        with contextlib.suppress(OSError):
            os.remove(tmp)


def release_lock(path: str, pid: int) -> None:
    """Remove lock file ``path`` if it holds ``pid``."""
    try:
        with open(path) as f:
            held = int(f.read().strip() or "0")
    except (OSError, ValueError):
        return
    if held == pid:
        with contextlib.suppress(OSError):
            os.remove(path)


def _write_pid(path: str, pid: int) -> None:
    tmp = f"{path}.{os.getpid()}"
    with open(tmp, "w") as f:
        f.write(str(pid))
    os.replace(tmp, path)


def build_process() -> Any:
    """The background build this process started (a :class:`subprocess.Popen`), or ``None``;
    ``build_process().wait(timeout)`` waits for it."""
    return _STATE["child"]


def _start_build(directory: str, dofs: tuple[int, ...]) -> str:
    """Start ``python -m kinechain.prebuild`` unless a live process holds the lock;
    ``"started"``, ``"running"`` (another builder) or ``"failed"``."""
    lock = os.path.join(directory, LOCK_NAME)
    if not acquire_lock(lock, os.getpid()):
        return "running"
    root = os.path.dirname(_PACKAGE_DIR)
    env = dict(os.environ)
    env[ENVIRONMENT_VARIABLE] = "inline"
    if root not in {os.path.abspath(p) for p in sys.path if p}:  # found through the cwd
        env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
    command = [sys.executable, "-m", "kinechain.prebuild", "--lock", lock]
    command += [f"--dof={d}" for d in dofs]
    try:
        with open(os.path.join(directory, LOG_NAME), "ab") as log:
            child = subprocess.Popen(
                command, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT,
                env=env, start_new_session=True, close_fds=True,
            )  # fmt: skip
    except OSError:
        release_lock(lock, os.getpid())
        return "failed"
    _write_pid(lock, child.pid)
    _STATE["child"] = child
    return "started"


# ------------------------------------------------------------------ the decision
def decide(mode: str, cached: bool | None, writable: bool, no_wait: bool) -> str:
    """What a call whose kernel is not loaded in this process does, for ``mode`` (one of
    :data:`MODES`), whether it is ``cached`` (``None``: cannot tell), whether a cache
    directory is ``writable`` and whether :func:`never_wait` was called: ``"compiled"``
    (load it, or compile inline, announced), ``"build"`` (the numpy path, with a background
    build) or ``"numpy"`` (the numpy path, nothing built)."""
    if cached is None or cached or mode == "inline":
        return "compiled"
    if mode == "never":
        return "numpy"
    if writable:
        return "build"
    return "numpy" if no_wait else "compiled"


def ready(
    module: str,
    dispatchers: Sequence[Any],
    argtypes: Callable[[], Sequence[tuple[Any, ...]]],
    dofs: tuple[int, ...] = (),
    exact: bool = False,
) -> bool:
    """Whether the caller should call the compiled ``dispatchers`` now (``True``: each is
    loaded in this process, in the cache, or to be compiled inline by the policy) or serve
    the numpy path (``False``), a background build started or running where the policy says
    so. ``module`` names the family (:func:`register`); ``argtypes()`` gives each
    dispatcher's numba argument types (called only while one is not loaded); ``dofs``: the
    joint counts whose dict entries the build should include; ``exact``: loaded means
    compiled for exactly ``argtypes()`` (else for any types)."""
    if exact:
        if all(_has(d, t) for d, t in zip(dispatchers, argtypes())):
            return True
    elif all(_loaded(d) for d in dispatchers):
        return True
    mode = compile_mode()
    if mode == "inline":
        return True
    now = time.monotonic()
    if now < _STATE["next_look"].get(module, 0.0):
        return False
    found = [is_cached(d, t) for d, t in zip(dispatchers, argtypes())]
    cached = None if None in found else all(found)
    with _LOCK:
        directory = None if cached is not False or mode == "never" else _lock_dir(dispatchers[0])
        action = decide(mode, cached, directory is not None, _STATE["no_wait"])
        if action == "build":
            action = _build(module, directory, dofs)
        elif action == "numpy":
            reason = "no cache directory is writable" if mode != "never" else None
            _announce(module, NEVER_MESSAGE, **({"reason": reason} if reason else {}))
        if action != "compiled":
            _STATE["next_look"][module] = now + RECHECK_INTERVAL_S
    return action == "compiled"


def _build(module: str, directory: str, dofs: tuple[int, ...]) -> str:
    """Start (or join) the background build and announce the numpy path; ``"compiled"``
    when this process's build ended and left the kernel out (it is compiled inline, as
    before, or served by numpy after :func:`never_wait`)."""
    child = _STATE["child"]
    if child is not None:
        child.poll()  # reaps it once it has ended (a zombie's pid looks alive)
    running = lock_holder(os.path.join(directory, LOCK_NAME)) is not None
    key = frozenset(dofs)
    if not running and any(key <= done for done in _STATE["built"]):
        if _STATE["no_wait"]:
            _announce(module, NEVER_MESSAGE, reason="the background build left them out")
            return "numpy"
        return "compiled"
    if not running:
        started = _start_build(directory, dofs)
        if started == "failed":
            return "numpy" if _STATE["no_wait"] else "compiled"
        if started == "started":
            _STATE["built"].add(key)
    _announce(module, BACKGROUND_MESSAGE, log=os.path.join(directory, LOG_NAME))
    return "numpy"


# ------------------------------------------------------------------ the notices
def _announce(module: str, template: str, **fields: str) -> None:
    """Print ``template`` for ``module``'s family: a compile notice once per process and
    family, the others once per process."""
    family = _FAMILIES.get(module, Family("compiled", "3-15"))
    key = (family.label if template is COMPILE_MESSAGE else "", template)
    with _LOCK:
        if key in _STATE["printed"]:
            return
        _STATE["printed"].add(key)
    if template is BACKGROUND_MESSAGE:
        fields["estimate"] = BUILD_ESTIMATE_S
    fields.setdefault("estimate", family.estimate)
    if template is NEVER_MESSAGE:
        fields.setdefault("reason", f"{ENVIRONMENT_VARIABLE}=never")
    print(template.format(label=family.label, **fields), file=sys.stderr, flush=True)


def notices_printed() -> tuple[str, ...]:
    """The notices printed in this process: the labels of the families announced compiling,
    ``"background"`` and ``"never"`` for the numpy-path notices; sorted."""
    names = {BACKGROUND_MESSAGE: "background", NEVER_MESSAGE: "never"}
    return tuple(sorted({names.get(t, label) for label, t in _STATE["printed"]}))


def install() -> None:
    """Register numba's ``"numba:compile"`` listener (once per process): the first compile
    of a registered family's kernel prints :data:`COMPILE_MESSAGE`, before the wait;
    compiles nested in another (a kernel calling a kernel) are part of the outer one."""
    with _LOCK:
        if _STATE["installed"]:
            return
        _STATE["installed"] = True
    from numba.core import event

    class _Notice(event.Listener):
        def on_start(self, ev: Any) -> None:
            depth = getattr(_DEPTH, "n", 0)
            _DEPTH.n = depth + 1
            if depth:
                return
            func = getattr((ev.data or {}).get("dispatcher"), "py_func", None)
            module = str(getattr(func, "__module__", ""))
            name = f"{module}.{getattr(func, '__qualname__', '')}"
            for key in (name, module):
                if key in _FAMILIES:
                    _announce(key, COMPILE_MESSAGE)
                    return

        def on_end(self, ev: Any) -> None:
            _DEPTH.n = max(0, getattr(_DEPTH, "n", 1) - 1)

    event.register("numba:compile", _Notice())


def _after_fork_in_child() -> None:
    """A forked child did not start its parent's build: it neither waits on nor reaps it
    (it still sees the build running, through its lock file)."""
    global _LOCK
    _LOCK = threading.RLock()
    _STATE["child"] = None


if hasattr(os, "register_at_fork"):  # pragma: no branch - POSIX
    os.register_at_fork(after_in_child=_after_fork_in_child)
