"""meshcat, imported on first use, and its bundled viewer (``main.min.js``).

meshcat is a dependency of kinechain, but importing it pulls in its server (pyzmq), so
the snapshots layer imports it only when a page is made.
"""

from __future__ import annotations

import functools
import types
import warnings
from pathlib import Path

from kinechain.errors import MissingDependencyError

__all__ = ["meshcat_modules", "main_js", "visualizer"]


@functools.cache
def meshcat_modules() -> types.SimpleNamespace:
    """meshcat's modules: ``meshcat``, ``mg`` (geometry), ``tf`` (transformations),
    ``umsgpack``, ``SceneTree``, ``find_node``, ``walk`` and the viewer's path ``main_js``.

    Raises:
        MissingDependencyError: meshcat is not installed.
    """
    try:
        with warnings.catch_warnings():  # meshcat imports its server: pyzmq deprecations
            warnings.simplefilter("ignore", DeprecationWarning)
            import meshcat
        import meshcat.geometry as mg
        import meshcat.transformations as mtf
        import umsgpack
        from meshcat.servers.tree import SceneTree, find_node, walk
    except ImportError as exc:  # pragma: no cover - meshcat is a dependency
        raise MissingDependencyError(
            f"kinechain.snapshot needs meshcat ({exc}); pip install meshcat"
        ) from None
    viewer_dir = Path(meshcat.__file__).resolve().parent / "viewer" / "dist"
    return types.SimpleNamespace(
        meshcat=meshcat,
        mg=mg,
        tf=mtf,
        umsgpack=umsgpack,
        SceneTree=SceneTree,
        find_node=find_node,
        walk=walk,
        main_js=viewer_dir / "main.min.js",
    )


@functools.cache
def main_js() -> str:
    """meshcat's bundled viewer, read once per process (inlined into every page)."""
    path = meshcat_modules().main_js
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:  # pragma: no cover - a broken meshcat installation
        raise MissingDependencyError(f"meshcat's viewer {path} cannot be read: {exc}") from None
    if "</script" in text.lower():  # pragma: no cover - would end the inline <script> early
        raise MissingDependencyError(f"{path} contains '</script' and cannot be inlined")
    return text


def visualizer(window: object) -> object:
    """A ``meshcat.Visualizer`` sending its commands to ``window`` (no server, no socket)."""
    return meshcat_modules().meshcat.Visualizer(window=window)
