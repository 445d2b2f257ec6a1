"""The public namespace: ``dir(kinechain)`` lists what ``__all__`` promises and nothing the
module merely uses (typing helpers, importlib, submodules)."""

from __future__ import annotations

import subprocess
import sys

import kinechain


def _public(names: list[str]) -> set[str]:
    return {n for n in names if not (n.startswith("__") and n.endswith("__"))}


def test_dir_lists_the_public_names_only():
    import kinechain.cli  # noqa: F401 - a submodule imported: still not listed

    assert _public(dir(kinechain)) == _public(kinechain.__all__)
    assert "__version__" in dir(kinechain) and "Transform" in dir(kinechain)
    leaked = {"Any", "importlib", "TYPE_CHECKING", "annotations", "cli"}
    assert not leaked & set(dir(kinechain))
    assert not {"Any", "importlib", "TYPE_CHECKING", "annotations"} & set(vars(kinechain))


def test_every_listed_name_resolves_and_unknown_names_raise():
    for name in kinechain.__all__:
        assert getattr(kinechain, name) is not None, name
    assert kinechain.KinechainWarning.__module__ == "kinechain.errors"
    try:
        kinechain.importlib  # noqa: B018
    except AttributeError as exc:
        assert "has no attribute 'importlib'" in str(exc)
    else:  # pragma: no cover - the failure being tested
        raise AssertionError("kinechain.importlib resolved")


def test_a_fresh_interpreter_lists_the_same_names():
    """Before any public name is used (nothing loaded lazily yet)."""
    code = "import kinechain; print(sorted(n for n in dir(kinechain) if not n.startswith('__')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == str(sorted(n for n in kinechain.__all__ if n != "__version__"))
