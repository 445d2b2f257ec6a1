"""The page around a recorded scene: meshcat's viewer inline, the scene commands, the
caption (the legend) and the facts as JSON.

The page is made the way ``meshcat-server`` makes its static HTML: the bundled
``main.min.js`` inline, then every command's msgpack bytes, base64-encoded, replayed by a
synchronous script (so the scene is complete when the page's scripts have run). The facts
sit in ``<script id="kinechain-snapshot" type="application/json">``.
"""

from __future__ import annotations

import functools
import html
import json
from collections.abc import Iterable, Iterator
from importlib import metadata
from typing import Any

from kinechain.snapshots.meshcat_api import main_js

__all__ = ["page_chunks", "json_for_script", "generator_version"]

_HEAD = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="generator" content="kinechain {version}">
<title>{title}</title>
<style>
body {{ margin: 0; overflow: hidden; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#kinechain-caption {{ position: absolute; left: 8px; top: 8px; max-width: 48vw;
  font: 13px/1.35 sans-serif; color: #111; background: rgba(255,255,255,0.85);
  padding: 6px 9px; border-radius: 4px; pointer-events: none; white-space: pre-wrap; }}
#kinechain-caption b {{ font-size: 15px; }}
#kinechain-caption .err {{ color: #b00020; font-weight: bold; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="kinechain-caption">{caption}</div>
<script>
"""

# The replay: decode every command synchronously, in order, so the scene is
# complete when this script ends; then make the camera orbit its node's origin.
_REPLAY = """</script>
<script type="application/json" id="kinechain-snapshot">{facts}</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
window.kinechainSnapshot = (function () {
  var commands = [
"""

_TAIL = """  ];
  var status = {commands: commands.length, failed: 0, errors: [], loaded: false};
  function bytes(s) {
    var bin = atob(s), n = bin.length, a = new Uint8Array(n);
    for (var i = 0; i < n; i++) a[i] = bin.charCodeAt(i);
    return a;
  }
  for (var k = 0; k < commands.length; k++) {
    try { viewer.handle_command_bytearray(bytes(commands[k])); }
    catch (e) { status.failed++; if (status.errors.length < 5) status.errors.push(String(e)); }
    commands[k] = null;
  }
  // STL files may carry zero facet normals (the UR5's do), which meshcat keeps: such
  // meshes render black. Recompute the normals of any mesh that has a zero one.
  viewer.scene.traverse(function (o) {
    var n = o.isMesh && o.geometry && o.geometry.attributes && o.geometry.attributes.normal;
    if (!n) return;
    for (var i = 0; i < n.array.length; i += 3) {
      if (n.array[i] === 0 && n.array[i + 1] === 0 && n.array[i + 2] === 0) { o.geometry.computeVertexNormals(); status.normals = (status.normals || 0) + 1; return; }
    }
  });
  // meshcat 0.3.2's OrbitControls orbit a target given in the camera's parent
  // frame, but Object3D.lookAt takes world coordinates: aim in the parent frame.
  var cam = viewer.camera;
  cam.lookAt = function (v) {
    var m = new MeshCat.THREE.Matrix4().lookAt(this.position, v, this.up);
    this.quaternion.setFromRotationMatrix(m);
  };
  viewer.controls.update();
  viewer.set_dirty();
  if (status.failed) {
    var c = document.getElementById("kinechain-caption");
    var p = document.createElement("div");
    p.className = "err";
    p.textContent = status.failed + " of " + status.commands + " scene commands failed: " + status.errors.join("; ");
    c.appendChild(p);
  }
  status.loaded = true;
  return status;
})();
</script>
</body>
</html>
"""


@functools.cache
def generator_version() -> str:
    """kinechain's version as installed (the page's ``generator`` meta tag)."""
    try:
        return metadata.version("kinechain")
    except metadata.PackageNotFoundError:  # pragma: no cover - a source tree not installed
        return "unknown"


#: JSON's own escapes for the characters HTML's tokenizer reacts to inside a ``<script>``.
_SCRIPT_ESCAPES = str.maketrans({"<": "\\u003c", ">": "\\u003e", "&": "\\u0026"})


def json_for_script(obj: Any) -> str:
    """JSON safe as the text of a ``<script>`` element, and still JSON.

    Every ``<``, ``>`` and ``&`` is written as its ``\\uXXXX`` escape (they occur only inside
    strings), so none of ``</script``, ``<script``, ``<!--`` or ``-->`` can end the element
    or send the tokenizer into its escaped states; ``json.dumps`` already writes every
    non-ASCII character (U+2028 and U+2029 too) as an escape. ``json.loads`` and
    ``JSON.parse`` read back exactly ``obj``.
    """
    return json.dumps(obj, separators=(",", ":")).translate(_SCRIPT_ESCAPES)


def page_chunks(
    commands: Iterable[str], *, title: str, caption: str, facts: dict[str, Any]
) -> Iterator[str]:
    """The page, in pieces (written one by one: a visual Panda page is ~14 MB).

    Args:
        commands: the scene's commands, each msgpack bytes base64-encoded, in replay order.
        title: the page title (plain text; escaped here).
        caption: the legend, HTML (its parts escaped by the caller).
        facts: what the page shows, as JSON-able data.
    """
    yield _HEAD.format(version=generator_version(), title=html.escape(title), caption=caption)
    yield main_js()
    yield _REPLAY.replace("{facts}", json_for_script(facts))
    for cmd in commands:
        yield '"'
        yield cmd
        yield '",\n'
    yield _TAIL
