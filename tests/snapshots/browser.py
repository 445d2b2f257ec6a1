"""Headless Chromium for the snapshot tests: no extra Python package, no server.

Two ways to look at a snapshot page (an HTML file opened as ``file://``):

* :func:`probe` copies the page with a probe script appended. The page's own
  scripts build the whole scene synchronously, so the probe runs after them:
  it reads the meshcat scene graph (``window.viewer``, meshcat's ``Viewer``),
  renders the scene itself at a fixed size, reads the pixels back
  (``gl.readPixels``), renders it again with the robot hidden (the control), and
  writes what it found as JSON into a ``<pre>`` element; ``chromium --dump-dom``
  prints the DOM, and the JSON is parsed out of it.
* :func:`screenshot` takes a PNG of the page as it is (its own render loop),
  after a virtual-time budget.

Chromium is Debian's ``chromium`` package (``apt-get install chromium``); set
``KINECHAIN_CHROMIUM`` to use another binary. WebGL runs on SwiftShader (ANGLE);
``--use-gl=swiftshader`` gives a blank page.
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

#: The apt package the browser tests need.
APT_PACKAGE = "chromium"

#: Size the probe renders at [px].
WIDTH, HEIGHT = 640, 480

#: How long one Chromium run may take [s].
TIMEOUT_S = 90

_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-extensions",
    "--mute-audio",
    "--hide-scrollbars",
)


def chromium() -> str | None:
    """The Chromium binary, or ``None`` when none is installed."""
    env = os.environ.get("KINECHAIN_CHROMIUM")
    if env:
        return env
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        found = shutil.which(name)
        if found:
            return found
    return None


SKIP_REASON = (
    "headless Chromium not found: apt-get install chromium "
    "(or set KINECHAIN_CHROMIUM to a Chromium binary)"
)


#: Wall time of each Chromium run of this process [s] (the tests report it).
RUN_SECONDS: list[float] = []


def _run(args: list[str], page: Path, *, window: tuple[int, int] = (800, 600)) -> str:
    exe = chromium()
    if exe is None:
        raise RuntimeError(SKIP_REASON)
    with tempfile.TemporaryDirectory(prefix="kinechain-chromium-") as profile:
        cmd = [
            exe,
            *_FLAGS,
            f"--user-data-dir={profile}",
            f"--window-size={window[0]},{window[1]}",
            *args,
            page.resolve().as_uri(),
        ]
        t0 = time.perf_counter()
        proc = subprocess.run(
            cmd, capture_output=True, text=True, timeout=TIMEOUT_S, stdin=subprocess.DEVNULL
        )
        RUN_SECONDS.append(time.perf_counter() - t0)
    if proc.returncode != 0:
        raise RuntimeError(f"chromium exited {proc.returncode}: {proc.stderr.strip()[-2000:]}")
    return proc.stdout


# --------------------------------------------------------------------------- #
# Probe                                                                        #
# --------------------------------------------------------------------------- #

_PROBE_JS = r"""
<script>
(function () {
  var SPEC = %(spec)s;
  var out = {ok: false};
  try {
    out.status = window.kinechainSnapshot || null;
    if (typeof viewer === "undefined" || !viewer.scene_tree) throw new Error("no meshcat viewer on the page");
    var W = SPEC.width, H = SPEC.height;
    viewer.set_3d_pane_size(W, H);
    function find(path) {
      var n = viewer.scene_tree, parts = path.split("/").filter(function (p) { return p.length; });
      for (var i = 0; i < parts.length; i++) { n = n.children[parts[i]]; if (!n) return null; }
      return n;
    }
    function shown(o) { for (; o; o = o.parent) if (!o.visible) return false; return true; }
    viewer.scene.updateMatrixWorld(true);
    var robot = find(SPEC.robot);
    out.robot_meshes = 0; out.robot_vertices = 0;
    if (robot) robot.object.traverse(function (o) {
      if (o.isMesh && shown(o) && o.geometry && o.geometry.attributes && o.geometry.attributes.position
          && o.geometry.attributes.position.count > 0) {
        out.robot_meshes++; out.robot_vertices += o.geometry.attributes.position.count;
      }
    });
    out.world = {};
    // meshcat rotates its three.js scene (z up -> y up): report poses in the scene's frame
    var sceneInv = new MeshCat.THREE.Matrix4().copy(viewer.scene.matrixWorld).invert();
    SPEC.paths.forEach(function (p) {
      var n = find(p);
      out.world[p] = n ? new MeshCat.THREE.Matrix4().multiplyMatrices(sceneInv, n.object.matrixWorld).toArray() : null;
    });
    var cam = viewer.camera;
    cam.updateMatrixWorld(true);
    out.camera = {world: cam.matrixWorld.toArray(), projection: cam.projectionMatrix.toArray()};
    var gl = viewer.renderer.getContext();
    var bw = gl.drawingBufferWidth, bh = gl.drawingBufferHeight;
    out.buffer = [bw, bh];
    function grab() {
      viewer.render();
      var px = new Uint8Array(bw * bh * 4);
      gl.readPixels(0, 0, bw, bh, gl.RGBA, gl.UNSIGNED_BYTE, px);
      return px;
    }
    var full = grab();
    var bare = full;
    if (robot) { var was = robot.object.visible; robot.object.visible = false; bare = grab(); robot.object.visible = was; }
    var diff = 0, background = 0, c0 = [full[0], full[1], full[2]];
    for (var i = 0; i < full.length; i += 4) {
      if (Math.abs(full[i] - bare[i]) > 24 || Math.abs(full[i + 1] - bare[i + 1]) > 24 || Math.abs(full[i + 2] - bare[i + 2]) > 24) diff++;
    }
    out.robot_pixels = diff;
    out.pixels = bw * bh;
    out.colors = {};
    Object.keys(SPEC.colors).forEach(function (name) {
      var c = SPEC.colors[name], r = (c >> 16) & 255, g = (c >> 8) & 255, b = c & 255, tol = SPEC.tolerance;
      var n = 0, sx = 0, sy = 0;
      for (var y = 0; y < bh; y++) for (var x = 0; x < bw; x++) {
        var k = 4 * (y * bw + x);
        if (Math.abs(full[k] - r) <= tol && Math.abs(full[k + 1] - g) <= tol && Math.abs(full[k + 2] - b) <= tol) {
          n++; sx += x; sy += (bh - 1 - y);
        }
      }
      out.colors[name] = n ? {count: n, x: sx / n, y: sy / n} : {count: 0};
    });
    out.ok = true;
  } catch (e) {
    out.error = String(e && e.stack ? e.stack : e);
  }
  // drop the (large) scripts from the DOM that --dump-dom prints; the scene is built
  var scripts = document.querySelectorAll("script");
  for (var s = 0; s < scripts.length; s++) scripts[s].parentNode.removeChild(scripts[s]);
  var pre = document.createElement("pre");
  pre.id = "kinechain-probe";
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
})();
</script>
"""

_PRE = re.compile(r'<pre id="kinechain-probe">(.*?)</pre>', re.S)


def _html_unescape(s: str) -> str:
    import html

    return html.unescape(s)


@dataclass
class ProbeResult:
    """What the probe read back from a rendered page."""

    data: dict[str, Any]
    seconds: float
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return bool(self.data.get("ok"))

    @property
    def robot_meshes(self) -> int:
        return int(self.data.get("robot_meshes", 0))

    @property
    def robot_pixels(self) -> int:
        return int(self.data.get("robot_pixels", 0))

    def world(self, path: str) -> np.ndarray | None:
        m = self.data.get("world", {}).get(path)
        return None if m is None else np.array(m, dtype=float).reshape(4, 4).T  # column-major

    def color(self, name: str) -> dict[str, float]:
        return self.data.get("colors", {}).get(name, {"count": 0})


def inject(page: Path, dest: Path, script: str) -> Path:
    """Copy ``page`` to ``dest`` with ``script`` (HTML) inserted before the last ``</body>``."""
    text = page.read_text(encoding="utf-8")
    k = text.rfind("</body>")
    if k < 0:
        text = text + script
    else:
        text = text[:k] + script + text[k:]
    dest.write_text(text, encoding="utf-8")
    return dest


def probe(
    page: Path,
    *,
    paths: list[str] = (),  # type: ignore[assignment]
    colors: dict[str, int] | None = None,
    robot_path: str = "/meshcat/robot",
    before: str = "",
    tolerance: int = 3,
) -> ProbeResult:
    """Open ``page`` in headless Chromium and read the scene back (see the module docstring).

    ``before``: HTML (a ``<script>``) to run before the probe, e.g. to hide the robot.
    """
    spec = {
        "width": WIDTH,
        "height": HEIGHT,
        "robot": robot_path,
        "paths": list(paths),
        "colors": dict(colors or {}),
        "tolerance": tolerance,
    }
    with tempfile.TemporaryDirectory(prefix="kinechain-probe-") as d:
        probed = inject(page, Path(d) / page.name, before + _PROBE_JS % {"spec": json.dumps(spec)})
        t0 = time.perf_counter()
        dom = _run(["--dump-dom"], probed)
        seconds = time.perf_counter() - t0
    m = _PRE.search(dom)
    if m is None:
        return ProbeResult(
            {"ok": False, "error": "the probe wrote nothing (page did not run)"}, seconds
        )
    return ProbeResult(json.loads(_html_unescape(m.group(1))), seconds)


def hide_robot_script(robot_path: str = "/meshcat/robot") -> str:
    """A script that hides the robot node (for the negative control)."""
    parts = [p for p in robot_path.split("/") if p]
    walk = "".join(f".children[{json.dumps(p)}]" for p in parts)
    return f"<script>viewer.scene_tree{walk}.object.visible = false; viewer.set_dirty();</script>\n"


def without_commands(page: Path, dest: Path) -> Path:
    """A copy of ``page`` whose scene commands were never replayed (a page that loaded nothing)."""
    text = page.read_text(encoding="utf-8")
    start = text.index("var commands = [") + len("var commands = [")
    end = text.index("\n  ];", start)
    dest.write_text(text[:start] + text[end:], encoding="utf-8")
    return dest


class NotDrawn(AssertionError):
    """The robot was not drawn on the page."""


def assert_robot_drawn(result: ProbeResult, *, meshes: int, min_fraction: float = 0.005) -> None:
    """Raise :class:`NotDrawn` unless the page drew ``meshes`` robot meshes covering pixels.

    The pixel count is the difference between the page rendered as it is and the
    same scene with the robot hidden (the control), so a blank, half-loaded or
    robot-less page fails.
    """
    d = result.data
    if not result.ok:
        raise NotDrawn(f"robot not drawn: the probe failed: {d.get('error')}")
    status = d.get("status") or {}
    if not status.get("loaded") or status.get("failed"):
        raise NotDrawn(f"robot not drawn: the page's scene did not load: {status}")
    if result.robot_meshes < meshes:
        raise NotDrawn(
            f"robot not drawn: {result.robot_meshes} visible robot meshes, expected {meshes}"
        )
    need = int(min_fraction * d.get("pixels", WIDTH * HEIGHT))
    if result.robot_pixels < need:
        raise NotDrawn(
            f"robot not drawn: {result.robot_pixels} pixels change when the robot is hidden "
            f"(need >= {need})"
        )


# --------------------------------------------------------------------------- #
# Screenshot                                                                   #
# --------------------------------------------------------------------------- #


def screenshot(page: Path, png: Path, *, before: str = "", budget_ms: int = 3000) -> Path:
    """A PNG of ``page`` (800 x 600) after ``budget_ms`` of virtual time."""
    with tempfile.TemporaryDirectory(prefix="kinechain-shot-") as d:
        shown = inject(page, Path(d) / page.name, before) if before else page
        _run([f"--virtual-time-budget={budget_ms}", f"--screenshot={png}"], shown)
    if not png.is_file():
        raise RuntimeError(f"chromium wrote no screenshot {png}")
    return png


# --------------------------------------------------------------------------- #
# The camera a snapshot page uses, in Python                                   #
# --------------------------------------------------------------------------- #


def project(
    p: np.ndarray, eye: np.ndarray, target: np.ndarray, *, fov_deg: float, width: int, height: int
) -> np.ndarray:
    """Pixel ``(x, y)`` (origin top-left) of world point ``p`` for a pinhole camera at ``eye``
    looking at ``target``, world z up, vertical field of view ``fov_deg`` (three.js' camera)."""
    eye, target, p = (np.asarray(v, dtype=float) for v in (eye, target, p))
    f = target - eye
    f /= np.linalg.norm(f)
    r = np.cross(f, [0.0, 0.0, 1.0])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    d = p - eye
    xc, yc, zc = d @ r, d @ u, d @ f
    t = math.tan(math.radians(fov_deg) / 2)
    ndc_x = xc / (zc * t * width / height)
    ndc_y = yc / (zc * t)
    return np.array([(ndc_x + 1) / 2 * width, (1 - ndc_y) / 2 * height])
