"""Self-contained HTML snapshots of a robot at a configuration.

:func:`snapshot` writes one HTML file that opens offline in any browser (no
server, no network, no open port): the robot at the given joint values, a
labelled triad per requested frame, each sensor's frame (and, for a camera with
intrinsics, its viewing frustum), detection points and, optionally, a red
"ghost" of the same detections composed the wrong way round::

    import kinechain
    from kinechain import snapshot, wrong_order_ghost

    robot = kinechain.load("ur5_camera")
    joints = {"shoulder_lift_joint": -1.0, "elbow_joint": 1.2}
    p_cam = [0.02, -0.01, 0.30]                                   # in the camera frame [m]
    p_base = robot.transform(robot.base_frame, "wrist_camera", joints).apply(p_cam)
    ghost = wrong_order_ghost(robot, joints, "wrist_camera", p_cam)
    snapshot(robot, joints, "mug.html", frames=["tool0"], points=p_base, ghost=ghost)

How the page is made: the scene is built in-process with meshcat's Python
client against a recording "window" (any object with ``send(command)`` and
``get_scene()``), the robot geometry by Pinocchio's ``MeshcatVisualizer`` from
``pinocchio.buildGeomFromUrdf``. The recorded scene tree becomes the page the
way ``meshcat-server`` makes its static HTML: the bundled ``main.min.js``
inline, then every command's msgpack bytes, base64-encoded, replayed by a
synchronous script (so the scene is complete when the page's scripts have run).

Scene paths (meshcat node paths, useful to inspect a page): the robot under
``/meshcat/robot``; frame ``F`` at ``/meshcat/frames/F``; sensor ``S`` at
``/meshcat/sensors/S`` (frustum ``.../frustum``); detection ``i`` at
``/meshcat/points/detections/i`` and its ghost at ``/meshcat/points/ghost/i``. A
``/`` in a name becomes ``_`` in its path. The page also carries its facts as
JSON in ``<script id="kinechain-snapshot" type="application/json">``.

Mesh modes: ``"visual"`` (the URDF's visual meshes: the Panda is ~14 MB),
``"collision"`` (~1 MB for the Panda) or ``"shapes"`` (a sphere per link and a
cylinder per joint offset, a few kB; needs no mesh file at all). A robot whose
URDF has no geometry of the requested kind is drawn as shapes
(:attr:`Snapshot.meshes` says what was drawn).

What a page may carry (docs/snapshots.md): only mesh files, textures and material
libraries under the robot's own roots (plus ``mesh_roots``), checked to be STL, OBJ,
COLLADA, PNG or JPEG (:mod:`kinechain.urdf.meshes`). A mesh that is refused, missing or
unreadable is drawn as a labelled stand-in box at its link (under ``/meshcat/stand_ins``),
listed on the page's legend and in :attr:`Snapshot.warnings`; ``strict=True`` raises
instead. The page is written only to a regular file or a new path.

The ghost (:func:`wrong_order_ghost`) is the source document's "wrong order"
bug: the chain ``T_base_sensor = T_base_l1 T_l1_l2 ... T_ln_sensor`` multiplied
in reversed order (``bug="reversed"``, the default), or, with
``bug="inverted"``, the inverse ``T_sensor_base`` applied where ``T_base_sensor``
belongs (reading the subscripts backwards).
"""

from __future__ import annotations

import base64
import functools
import html
import itertools
import json
import math
import os
import stat as stat_module
import tempfile
import threading
import time
import types
import warnings
from collections import OrderedDict
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from kinechain.errors import (
    FrameNotFoundError,
    KinechainError,
    MissingDependencyError,
    OutputPathError,
    RobotLoadError,
    ShapeError,
)
from kinechain.urdf import meshes as mf

if TYPE_CHECKING:  # pragma: no cover
    from kinechain.robot.model import Robot

__all__ = [
    "Snapshot",
    "snapshot",
    "wrong_order_ghost",
    "MESH_MODES",
    "GHOST_BUGS",
    "ROBOT_PATH",
    "FRAMES_PATH",
    "SENSORS_PATH",
    "DETECTIONS_PATH",
    "GHOST_PATH",
    "CAMERA_FOV_DEG",
    "DETECTION_COLOR",
    "GHOST_COLOR",
    "STAND_INS_PATH",
    "STAND_IN_COLOR",
]

#: What ``meshes=`` accepts.
MESH_MODES: tuple[str, ...] = ("visual", "collision", "shapes")

#: What ``wrong_order_ghost(bug=...)`` accepts.
GHOST_BUGS: tuple[str, ...] = ("reversed", "inverted")

#: meshcat node paths of the scene's parts.
ROBOT_PATH = "/meshcat/robot"
FRAMES_PATH = "/meshcat/frames"
SENSORS_PATH = "/meshcat/sensors"
DETECTIONS_PATH = "/meshcat/points/detections"
GHOST_PATH = "/meshcat/points/ghost"

#: Vertical field of view of meshcat's default camera [deg] (``main.min.js``).
CAMERA_FOV_DEG = 75.0

#: Colours (0xRRGGBB) of detection points and of their ghost; drawn unlit, so a
#: rendered pixel has exactly this colour.
DETECTION_COLOR = 0x00E5FF
GHOST_COLOR = 0xFF1744
_GHOST_LINK_COLOR = 0xFF8A80
_FRUSTUM_COLOR = 0xFF9100
_SHAPE_COLOR = 0x8A9BB0
_GRID_COLOR = 0xB4BAC2
_AXIS_COLORS = (0xE53935, 0x43A047, 0x1E88E5)  # x, y, z

#: Points drawn as individual spheres (each its own scene node); more are drawn as a cloud.
_MAX_SPHERES = 256

#: Camera direction from the target: azimuth and elevation [rad].
_VIEW_AZIMUTH = math.radians(35.0)
_VIEW_ELEVATION = math.radians(25.0)

#: Scene radius below which the view does not zoom in further [m].
_MIN_RADIUS_M = 0.25

_BACKGROUND = ((1.0, 1.0, 1.0), (0.80, 0.84, 0.89))  # top, bottom (RGB in [0, 1])


@dataclass(frozen=True)
class Snapshot:
    """A written snapshot.

    Attributes:
        path: the HTML file (absolute).
        size_bytes: its size [bytes].
        meshes: what was drawn for the robot: ``"visual"``, ``"collision"`` or ``"shapes"``.
        objects: number of scene objects in the page (meshes, markers, labels).
        seconds: wall time the generation took [s].
        warnings: one line per mesh, texture or material library that was not embedded
            (refused, missing, outside the robot's roots, unreadable), naming the URDF
            line, the link, the file and the reason; each refused mesh is drawn as a
            labelled stand-in box and listed on the page's legend. Empty when every
            mesh was embedded.
    """

    path: Path
    size_bytes: int
    meshes: str
    objects: int
    seconds: float
    warnings: tuple[str, ...] = ()

    def __str__(self) -> str:
        return f"{self.path} ({self.size_bytes} bytes)"


# --------------------------------------------------------------------------- #
# meshcat, imported on first use                                               #
# --------------------------------------------------------------------------- #


@functools.cache
def _meshcat() -> types.SimpleNamespace:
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
def _main_js() -> str:
    """meshcat's bundled viewer, read once per process."""
    path = _meshcat().main_js
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:  # pragma: no cover - a broken meshcat installation
        raise MissingDependencyError(f"meshcat's viewer {path} cannot be read: {exc}") from None
    if "</script" in text.lower():  # pragma: no cover - would end the inline <script> early
        raise MissingDependencyError(f"{path} contains '</script' and cannot be inlined")
    return text


# --------------------------------------------------------------------------- #
# The recording window                                                         #
# --------------------------------------------------------------------------- #


class _Recorder:
    """A meshcat "window" that records commands into a scene tree, in-process.

    The tree semantics are those of ``meshcat/servers/zmqserver.py``: per node the
    last object (which clears earlier properties), its properties, the last
    transform. Each command is stored msgpack-packed and base64-encoded.
    """

    def __init__(self) -> None:
        self.tree = _meshcat().SceneTree()

    def send(self, command: Any) -> None:
        data = command.lower()
        self.record(data)

    def record(self, data: dict[str, Any]) -> None:
        mc = _meshcat()
        kind = data["type"]
        parts = [p for p in str(data.get("path", "")).split("/") if p]
        if kind == "delete":
            if parts:
                parent = mc.find_node(self.tree, parts[:-1])
                parent.pop(parts[-1], None)
            else:
                self.tree = mc.SceneTree()
            return
        encoded = base64.b64encode(mc.umsgpack.packb(data)).decode("ascii")
        node = mc.find_node(self.tree, parts)
        if kind == "set_object":
            node.object = encoded
            node.properties = []
        elif kind == "set_transform":
            node.transform = encoded
        elif kind == "set_property":
            node.properties.append(encoded)
        elif kind == "set_animation":  # pragma: no cover - not used by snapshots
            node.animation = encoded
        else:  # pragma: no cover - meshcat sends nothing else
            raise KinechainError(f"snapshot: unsupported meshcat command {kind!r}")

    def commands(self) -> Iterator[str]:
        """Every command, base64, in the order meshcat-server replays a scene."""
        for node in _meshcat().walk(self.tree):
            if node.object is not None:
                yield node.object
            yield from node.properties
            if node.transform is not None:
                yield node.transform
            if node.animation is not None:  # pragma: no cover - not used
                yield node.animation

    def count_objects(self) -> int:
        return sum(node.object is not None for node in _meshcat().walk(self.tree))

    def get_scene(self) -> str:
        """The static page of what was recorded (meshcat's ``static_html`` API)."""
        return "".join(_page_chunks(self, title="MeshCat", caption="", facts={}))

    # meshcat's Visualizer calls these on some code paths; there is no browser here.
    def open(self) -> _Recorder:  # pragma: no cover
        return self

    def wait(self) -> str:  # pragma: no cover
        return ""


def _copy_tree(src: Any, dst: Any) -> None:
    """Copy the object/properties/transform of ``src`` into ``dst`` (strings are shared)."""
    dst.object = src.object
    dst.properties = list(src.properties)
    dst.transform = src.transform
    dst.animation = src.animation
    for name, child in src.items():
        _copy_tree(child, dst[name])


# --------------------------------------------------------------------------- #
# Robot geometry (cached: the meshes do not depend on the configuration)       #
# --------------------------------------------------------------------------- #


@dataclass(frozen=True)
class _Problem:
    """A mesh, texture or material library that a link's geometry does not embed."""

    link: str
    prefix: str  # 'robot.urdf:12: link "base": ' (the URDF line of the <mesh>)
    refusal: mf.Refusal
    stand_in: bool  # the whole mesh is replaced by a box (else: drawn without a texture)

    def warning(self) -> str:
        what = "drawn as a stand-in box" if self.stand_in else "drawn without it"
        return f"{self.prefix}{self.refusal.describe()}; {what}; {self.refusal.hint}"

    def legend(self) -> str:
        what = "stand-in box" if self.stand_in else f"drawn without its {self.refusal.kind}"
        return f'{what}: link "{self.link}": {self.refusal.short()}'


@dataclass(frozen=True)
class _StandIn:
    """A box drawn where a refused mesh would be: its link, joint and placement."""

    link: str
    reference: str
    label: str
    joint: int  # parent joint index in the Pinocchio model
    placement: np.ndarray  # 4x4, the mesh origin in the joint frame [m]


@dataclass
class _RobotGeometry:
    """The robot's geometry loaded once: the objects recorded, and the visualizer."""

    visualizer: Any  # pinocchio.visualize.MeshcatVisualizer
    objects: Any  # a SceneTree holding the set_object / set_property commands
    count: int
    problems: tuple[_Problem, ...] = ()
    stand_ins: tuple[_StandIn, ...] = ()
    signatures: tuple[tuple[str, int, int, int, int], ...] = ()


_GEOMETRY_CACHE: OrderedDict[tuple[Any, ...], _RobotGeometry] = OrderedDict()
_GEOMETRY_CACHE_SIZE = 2
_GEOMETRY_LOCK = threading.Lock()


#: A one-triangle mesh that Pinocchio loads in place of each real mesh file: the
#: page embeds the checked bytes of the real file, so Pinocchio (assimp) never opens it.
_PLACEHOLDER_STL = (
    "solid kinechain_placeholder\nfacet normal 0 0 1\nouter loop\n"
    "vertex 0 0 0\nvertex 0.001 0 0\nvertex 0 0.001 0\nendloop\nendfacet\n"
    "endsolid kinechain_placeholder\n"
)
_placeholder_dir: Path | None = None


def _placeholders(n: int) -> list[Path]:
    """``n`` distinct placeholder mesh files (a per-process temporary directory)."""
    global _placeholder_dir
    if _placeholder_dir is None or not _placeholder_dir.is_dir():
        import atexit
        import shutil

        _placeholder_dir = Path(tempfile.mkdtemp(prefix="kinechain-snapshot-"))
        atexit.register(shutil.rmtree, _placeholder_dir, True)
    paths = [_placeholder_dir / f"{k}.stl" for k in range(n)]
    for p in paths:
        if not p.is_file():
            p.write_text(_PLACEHOLDER_STL)
    return paths


def _geometries(robot: Robot, mode: str) -> list[tuple[str, Any]]:
    """``(link, UrdfGeometry)`` of every visual (or collision) of the URDF."""
    out = []
    for link in robot.urdf.links:
        for g in link.visuals if mode == "visual" else link.collisions:
            out.append((link.name, g))
    return out


def _locate_meshes(robot: Robot, mode: str, roots: mf.MeshRoots) -> dict[str, Any]:
    """Every mesh reference of ``mode`` -> its :class:`~kinechain.urdf.meshes.Located` file,
    or the :class:`~kinechain.urdf.meshes.Refusal` saying why it is not read."""
    located: dict[str, Any] = {}
    for _link, g in _geometries(robot, mode):
        if g.kind == "mesh" and g.filename is not None and g.filename not in located:
            located[g.filename] = mf.locate(g.filename, roots)
    return located


def _urdf_with_placeholders(text: str, meshes: dict[str, Path]) -> str:
    """The URDF text with each mesh reference in ``meshes`` replaced by ``meshes[ref]``."""
    import re
    from xml.sax.saxutils import quoteattr

    pattern = re.compile(r"(<mesh\b[^>]*?\bfilename\s*=\s*)(\"[^\"]*\"|'[^']*')", re.S)

    def sub(m: re.Match[str]) -> str:
        value = html.unescape(m.group(2)[1:-1])  # XML's entities and character references
        path = meshes.get(value)
        return m.group(0) if path is None else m.group(1) + quoteattr(str(path))

    return pattern.sub(sub, text)


def _geometry_key(
    robot: Robot, mode: str, roots: mf.MeshRoots, located: dict[str, Any]
) -> tuple[Any, ...]:
    files = tuple(
        (ref, loc.real, loc.signature) if isinstance(loc, mf.Located) else (ref, loc.describe())
        for ref, loc in sorted(located.items())
    )
    return (
        robot.urdf.text,
        str(robot.urdf.source),
        tuple(str(p) for p in robot.package_dirs),
        roots.extra,
        robot.model.nq,
        tuple(robot.model.names),
        mode,
        files,
    )


def _problems(robot: Robot, mode: str, loaded: dict[str, Any]) -> tuple[_Problem, ...]:
    """What each link's geometry does not embed, in URDF order."""
    src = robot.urdf.source
    out: list[_Problem] = []
    for link, g in _geometries(robot, mode):
        m = loaded.get(g.filename) if g.kind == "mesh" else None
        if m is None:
            continue
        prefix = f'{src}:{g.line}: link "{link}": {mode} '
        if isinstance(m, mf.Refusal):
            out.append(_Problem(link, prefix, m, True))
        else:
            out += [_Problem(link, prefix, r, False) for r in m.refusals]
    return tuple(out)


def _load_geometry(robot: Robot, mode: str, roots: mf.MeshRoots) -> _RobotGeometry | None:
    """The robot's geometry of ``mode``; ``None`` when the URDF has none of that kind."""
    if not _geometries(robot, mode):
        return None
    located = _locate_meshes(robot, mode, roots)
    key = _geometry_key(robot, mode, roots, located)
    with _GEOMETRY_LOCK:
        hit = _GEOMETRY_CACHE.get(key)
        if hit is not None and mf.unchanged(hit.signatures):
            _GEOMETRY_CACHE.move_to_end(key)
            return hit
    loaded = {
        ref: mf.load(loc) if isinstance(loc, mf.Located) else loc for ref, loc in located.items()
    }
    geometry = _build_geometry(robot, mode, loaded)
    geometry.problems = _problems(robot, mode, loaded)
    geometry.signatures = tuple(
        s for m in loaded.values() if isinstance(m, mf.LoadedMesh) for s in m.signatures
    )
    with _GEOMETRY_LOCK:
        _GEOMETRY_CACHE[key] = geometry
        while len(_GEOMETRY_CACHE) > _GEOMETRY_CACHE_SIZE:
            _GEOMETRY_CACHE.popitem(last=False)
    return geometry


def _decode_text(data: bytes) -> str:
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return data.decode("latin-1")


def _meshcat_mesh(mesh: mf.LoadedMesh) -> Any:
    """meshcat's object for a checked mesh: its bytes, never a path to read again."""
    mc = _meshcat()
    if mesh.fmt == "stl":
        _, extcode = mc.mg.threejs_type(np.uint8)
        return mc.mg.MeshGeometry(mc.umsgpack.Ext(extcode, mesh.data), "stl")
    if mesh.fmt == "obj":
        return mc.mg.MeshGeometry(_decode_text(mesh.data), "obj")
    from pinocchio.visualize.meshcat_visualizer import DaeMeshGeometry

    obj = DaeMeshGeometry.__new__(DaeMeshGeometry)  # its __init__ would read files itself
    mc.mg.ReferenceSceneElement.__init__(obj)
    obj.path = None
    obj.material = None
    obj.intrinsic_transform = mc.tf.identity_matrix()
    obj.dae_raw = _decode_text(mesh.data)
    obj.img_resources = dict(mesh.resources)
    return obj


@functools.cache
def _visualizer_class() -> type:
    """Pinocchio's MeshcatVisualizer, drawing only the meshes kinechain checked."""
    try:
        from pinocchio.visualize import MeshcatVisualizer
    except ImportError as exc:  # pragma: no cover - meshcat is a dependency
        raise MissingDependencyError(f"pinocchio.visualize.MeshcatVisualizer: {exc}") from None

    class CheckedMeshVisualizer(MeshcatVisualizer):  # type: ignore[misc, valid-type]
        checked: dict[str, mf.LoadedMesh] = {}

        def loadMeshFromFile(self, geometry_object: Any) -> Any:  # noqa: N802 (Pinocchio's)
            mesh = self.checked.get(geometry_object.meshPath)
            if mesh is None:  # pragma: no cover - every mesh is a checked placeholder
                warnings.warn(
                    f"mesh {geometry_object.name} was not checked", UserWarning, stacklevel=2
                )
                return None
            return _meshcat_mesh(mesh)

    return CheckedMeshVisualizer


def _pinocchio_geometry(robot: Robot, mode: str, text: str) -> Any:
    from kinechain.robot.model import captured_stderr

    gtype = pin.GeometryType.VISUAL if mode == "visual" else pin.GeometryType.COLLISION
    dirs = [str(p) for p in robot.package_dirs]
    failure: Exception | None = None
    with captured_stderr() as err:
        try:
            model = pin.GeometryModel()
            pin.buildGeomFromUrdfString(robot.model, text, gtype, model, dirs)
        except (RuntimeError, ValueError, OSError) as exc:
            failure = exc
    if failure is not None:
        detail = (err[0].strip() + " ") if err and err[0].strip() else ""
        raise RobotLoadError(
            f"{robot.urdf.source}: Pinocchio cannot build the {mode} geometry: {detail}{failure}"
        ) from None
    return model


def _stand_ins(robot: Robot, model: Any, refused: dict[str, mf.Refusal]) -> list[_StandIn]:
    """Take the geometry objects of refused meshes out of ``model``; their stand-ins."""
    out, names = [], []
    for g in model.geometryObjects:
        refusal = refused.get(g.meshPath)
        if refusal is None:
            continue
        link = robot.model.frames[g.parentFrame].name
        name = os.path.basename(refusal.reference.rstrip("/")) or refusal.reference
        label = f"{link}: {name} {refusal.reason}"
        placement = np.array(g.placement.homogeneous)
        placement.setflags(write=False)
        out.append(_StandIn(link, refusal.reference, label, int(g.parentJoint), placement))
        names.append(str(g.name))
    for name in names:  # after the loop: removing invalidates Pinocchio's element references
        model.removeGeometryObject(name)
    return out


#: ``meshPath`` Pinocchio gives the URDF's primitive shapes (no file).
_PRIMITIVE_PATHS = frozenset({"", "BOX", "SPHERE", "CYLINDER", "CAPSULE", "CONE"})


def _check_only_placeholders(robot: Robot, model: Any, placeholders: set[str]) -> None:
    """Refuse a geometry model holding a file that was not replaced by a placeholder
    (Pinocchio would have read it itself, unchecked)."""
    for g in model.geometryObjects:
        if g.meshPath not in placeholders and g.meshPath not in _PRIMITIVE_PATHS:
            raise KinechainError(
                f'{robot.urdf.source}: geometry "{g.name}" names a mesh file kinechain did '
                'not check; pass meshes="shapes" to draw the robot without mesh files'
            )


def _build_geometry(robot: Robot, mode: str, loaded: dict[str, Any]) -> _RobotGeometry:
    from kinechain.robot.model import captured_stderr

    mc = _meshcat()
    # Pinocchio reads the placements, scales and colours; every mesh file stands in as a
    # one-triangle placeholder (assimp never opens a URDF's file), and the visualizer
    # draws each placeholder from the checked bytes of its real file.
    refs = sorted(loaded)
    stand_ins = dict(zip(refs, _placeholders(len(refs))))
    text = _urdf_with_placeholders(robot.urdf.text, stand_ins)
    model = _pinocchio_geometry(robot, mode, text)
    _check_only_placeholders(robot, model, {str(p) for p in stand_ins.values()})
    refused = {str(stand_ins[r]): m for r, m in loaded.items() if isinstance(m, mf.Refusal)}
    boxes = _stand_ins(robot, model, refused)

    recorder = _Recorder()
    viz = _visualizer_class()(robot.model, None, model)
    viz.checked = {str(stand_ins[r]): m for r, m in loaded.items() if isinstance(m, mf.LoadedMesh)}
    with warnings.catch_warnings(record=True) as caught, captured_stderr():
        warnings.simplefilter("always")
        try:
            viz.initViewer(viewer=mc.meshcat.Visualizer(window=recorder), open=False)
            viz.loadViewerModel(rootNodeName=ROBOT_PATH.rsplit("/", 1)[1])
        except Exception as exc:  # Pinocchio's viewer raises anything (XML, I/O, Boost)
            raise KinechainError(
                f"{robot.urdf.source}: cannot load the {mode} geometry for the snapshot: {exc}"
            ) from None
        finally:
            viz.checked = {}  # the bytes live on in the recorded commands only
    problems = [str(w.message) for w in caught if issubclass(w.category, UserWarning)]
    problems = [p for p in problems if "geometry object" in p or "mesh" in p.lower()]
    if problems:
        raise KinechainError(
            f"{robot.urdf.source}: the {mode} geometry cannot be drawn: " + "; ".join(problems)
        )
    # keep only the objects and their properties: transforms are per configuration
    for node in mc.walk(recorder.tree):
        node.transform = None
    return _RobotGeometry(viz, recorder.tree, recorder.count_objects(), stand_ins=tuple(boxes))


def _add_robot(
    robot: Robot, q: np.ndarray, mode: str, rec: _Recorder, roots: mf.MeshRoots
) -> _RobotGeometry | None:
    """Record the robot's meshes at ``q``; ``None`` when it has no geometry of ``mode``."""
    geometry = _load_geometry(robot, mode, roots)
    if geometry is None:
        return None
    mc = _meshcat()
    _copy_tree(geometry.objects, rec.tree)
    with _GEOMETRY_LOCK:  # the cached visualizer is shared: swap its window under the lock
        viz = geometry.visualizer
        viz.viewer = mc.meshcat.Visualizer(window=rec)
        try:
            viz.display(q)
        finally:
            viz.viewer = None
    return geometry


#: meshcat node path of the stand-ins drawn for meshes that were not embedded.
STAND_INS_PATH = "/meshcat/stand_ins"
#: Colour (0xRRGGBB) of a stand-in box.
STAND_IN_COLOR = 0xFF6D00


def _add_stand_ins(
    robot: Robot, q: np.ndarray, boxes: Sequence[_StandIn], rec: _Recorder, radius: float
) -> list[str]:
    """A labelled box per refused mesh, at its mesh origin at ``q``; their scene paths."""
    if not boxes:
        return []
    mg = _meshcat().mg
    data = pin.Data(robot.model)  # a private Data: the robot's is never shared
    pin.forwardKinematics(robot.model, data, q)
    side = float(np.clip(0.08 * radius, 0.03, 0.12))
    material = mg.MeshLambertMaterial(color=STAND_IN_COLOR, opacity=0.8, transparent=True)
    paths = []
    for k, box in enumerate(boxes):
        T = data.oMi[box.joint].homogeneous @ box.placement
        path = f"{STAND_INS_PATH}/{k}_{_node(box.link)}"
        _send(rec, f"{path}/box", mg.Mesh(mg.Box([side, side, side]), material))
        _add_label(rec, f"{path}/label", box.label, (0.0, 0.0, side * 1.3), side * 6.0)
        _meshcat().meshcat.Visualizer(window=rec)[path].set_transform(T)
        paths.append(path)
    return paths


# --------------------------------------------------------------------------- #
# Markers                                                                      #
# --------------------------------------------------------------------------- #


def _node(name: str) -> str:
    """A name as one meshcat path element."""
    return name.replace("/", "_") or "_"


def _send(rec: _Recorder, path: str, obj: Any = None, matrix: np.ndarray | None = None) -> None:
    vis = _meshcat().meshcat.Visualizer(window=rec)[path]
    if obj is not None:
        vis.set_object(obj)
    if matrix is not None:
        vis.set_transform(np.asarray(matrix, dtype=float))


def _translation(p: Sequence[float]) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


def _rotation_y_to(direction: np.ndarray) -> np.ndarray:
    """A rotation taking +y (three.js' cylinder axis) onto ``direction`` (unit)."""
    y = np.array([0.0, 1.0, 0.0])
    v = np.cross(y, direction)
    c = float(np.dot(y, direction))
    if c > 1.0 - 1e-12:
        return np.eye(3)
    if c < -1.0 + 1e-9:  # (anti)parallel: half a turn about x
        return np.diag([1.0, -1.0, -1.0])
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + K + K @ K * (1.0 / (1.0 + c))


def _basic(color: int, **kwargs: Any) -> Any:
    return _meshcat().mg.MeshBasicMaterial(color=color, **kwargs)


class _TextSprite:
    """A text label: a three.js Sprite textured by meshcat's ``_text`` canvas texture."""

    def __init__(self, text: str, size: float) -> None:
        import uuid

        self.text = text
        self.size = size
        self.uuids = [str(uuid.uuid4()) for _ in range(3)]

    def lower(self) -> dict[str, Any]:
        obj, mat, tex = self.uuids
        s = self.size
        return {
            "metadata": {"version": 4.5, "type": "Object"},
            "geometries": [],
            "textures": [
                {
                    "uuid": tex,
                    "type": "_text",
                    "text": self.text,
                    "font_size": 40,
                    "font_face": "sans-serif",
                }
            ],
            "materials": [
                {
                    "uuid": mat,
                    "type": "SpriteMaterial",
                    "map": tex,
                    "transparent": True,
                    "depthTest": False,
                }
            ],
            "object": {
                "uuid": obj,
                "type": "Sprite",
                "name": "label",
                "material": mat,
                "renderOrder": 10,
                "matrix": [s, 0, 0, 0, 0, s, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1],
            },
        }


def _add_label(rec: _Recorder, path: str, text: str, offset: Sequence[float], size: float) -> None:
    mc = _meshcat()
    rec.record({"type": "set_object", "path": path, "object": _TextSprite(text, size).lower()})
    vis = mc.meshcat.Visualizer(window=rec)[path]
    vis.set_transform(_translation(offset))


def _add_triad(rec: _Recorder, path: str, T: np.ndarray, length: float, label: str) -> None:
    """Three axis cylinders (x red, y green, z blue) at ``T``, and a text label."""
    mg = _meshcat().mg
    radius = length * 0.05
    rotations = (
        _rotation_y_to(np.array([1.0, 0.0, 0.0])),
        np.eye(3),
        _rotation_y_to(np.array([0.0, 0.0, 1.0])),
    )
    for axis, (name, R, color) in enumerate(zip("xyz", rotations, _AXIS_COLORS)):
        M = np.eye(4)
        M[:3, :3] = R
        M[axis, 3] = length / 2
        _send(rec, f"{path}/{name}", mg.Mesh(mg.Cylinder(length, radius), _basic(color)), M)
    _send(rec, f"{path}/origin", mg.Mesh(mg.Sphere(radius * 1.6), _basic(0x222222)))
    _add_label(rec, f"{path}/label", label, (0.0, 0.0, length * 1.25), length * 1.8)
    vis = _meshcat().meshcat.Visualizer(window=rec)[path]
    vis.set_transform(np.asarray(T, dtype=float))


def _frustum_lines(intr: Any, depth: float) -> np.ndarray:
    """Line segments (2k, 3) of a camera frustum in its optical frame (z forward, y down)."""
    corners = []
    for u, v in ((0, 0), (intr.width, 0), (intr.width, intr.height), (0, intr.height)):
        corners.append(np.array([(u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy, 1.0]) * depth)
    segs = []
    for k, c in enumerate(corners):
        segs += [np.zeros(3), c, c, corners[(k + 1) % 4]]
    # a tick on the image's top edge, towards -y (image "up")
    top_mid = (corners[0] + corners[1]) / 2
    segs += [top_mid, top_mid + np.array([0.0, -0.15 * depth, 0.0])]
    return np.array(segs)


def _add_frustum(rec: _Recorder, path: str, T: np.ndarray, intr: Any, depth: float) -> None:
    mg = _meshcat().mg
    segs = _frustum_lines(intr, depth).astype(np.float32).T
    lines = mg.LineSegments(mg.PointsGeometry(segs), mg.LineBasicMaterial(color=_FRUSTUM_COLOR))
    _send(rec, path, lines, np.asarray(T, dtype=float))


def _add_points(rec: _Recorder, path: str, P: np.ndarray, color: int, radius: float) -> None:
    mg = _meshcat().mg
    if len(P) <= _MAX_SPHERES:
        for i, p in enumerate(P):
            _send(rec, f"{path}/{i}", mg.Mesh(mg.Sphere(radius), _basic(color)), _translation(p))
    else:
        cloud = mg.PointsGeometry(P.astype(np.float32).T)
        _send(
            rec, f"{path}/cloud", mg.Points(cloud, mg.PointsMaterial(size=radius * 2, color=color))
        )


#: Ellipsoids drawn around detections enclose this many standard deviations.
ELLIPSOID_SIGMAS = 3.0
ELLIPSOIDS_PATH = "/meshcat/points/ellipsoids"
_ELLIPSOID_COLOR = 0x00BFFF


def ellipsoid_matrix(p: np.ndarray, C: np.ndarray, sigmas: float = ELLIPSOID_SIGMAS) -> np.ndarray:
    """4x4 placing a unit sphere as the ``sigmas``-sigma ellipsoid of covariance ``C`` at ``p``.

    ``C = V diag(lambda) V^T``: the columns of ``V`` scaled by ``sigmas sqrt(lambda)`` [m].
    """
    lam, V = np.linalg.eigh(np.asarray(C, float))
    if np.linalg.det(V) < 0:
        V[:, 0] = -V[:, 0]
    M = np.eye(4)
    M[:3, :3] = V * (sigmas * np.sqrt(np.clip(lam, 0.0, None)))
    M[:3, 3] = p
    return M


def _add_ellipsoids(rec: _Recorder, P: np.ndarray, C: np.ndarray) -> None:
    mg = _meshcat().mg
    material = mg.MeshLambertMaterial(color=_ELLIPSOID_COLOR, opacity=0.35, transparent=True)
    for i, (p, c) in enumerate(zip(P, C)):
        _send(
            rec, f"{ELLIPSOIDS_PATH}/{i}", mg.Mesh(mg.Sphere(1.0), material), ellipsoid_matrix(p, c)
        )


def _add_ghost_links(rec: _Recorder, path: str, P: np.ndarray, G: np.ndarray) -> None:
    mg = _meshcat().mg
    segs = np.empty((2 * len(P), 3), dtype=np.float32)
    segs[0::2] = P
    segs[1::2] = G
    lines = mg.LineSegments(
        mg.PointsGeometry(segs.T), mg.LineBasicMaterial(color=_GHOST_LINK_COLOR)
    )
    _send(rec, path, lines)


def _add_shapes(robot: Robot, poses: Any, rec: _Recorder, radius: float) -> None:
    """A sphere per link origin and a cylinder per joint offset (parent to child link)."""
    mg = _meshcat().mg
    material = mg.MeshLambertMaterial(color=_SHAPE_COLOR)
    r_link = float(np.clip(0.06 * radius, 0.008, 0.05))
    for link in robot.link_names:
        p = poses[link].translation
        _send(
            rec,
            f"{ROBOT_PATH}/links/{_node(link)}",
            mg.Mesh(mg.Sphere(r_link), material),
            _translation(p),
        )
    for j in robot.urdf.joints:
        a, b = poses[j.parent].translation, poses[j.child].translation
        d = b - a
        n = float(np.linalg.norm(d))
        if n < 1e-6:
            continue
        M = np.eye(4)
        M[:3, :3] = _rotation_y_to(d / n)
        M[:3, 3] = (a + b) / 2
        geom = mg.Cylinder(n, r_link * 0.55)
        _send(rec, f"{ROBOT_PATH}/joints/{_node(j.name)}", mg.Mesh(geom, material), M)


def _add_ground(rec: _Recorder, points: np.ndarray) -> None:
    """A ground grid (z = 0) sized to the scene, in place of meshcat's 20 m one.

    Each line is drawn in 0.5 m pieces: renderers that drop a whole line crossing
    the camera's near plane (SwiftShader does) then drop a piece, not the line.
    """
    mg = _meshcat().mg
    reach = float(np.max(np.abs(points[:, :2]))) if len(points) else 0.5
    half = float(np.clip(math.ceil(reach * 1.25 / 0.5) * 0.5, 0.5, 5.0))
    step = 0.1 if half <= 1.5 else 0.25
    ticks = np.arange(-half, half + step / 2, step)
    cuts = np.linspace(-half, half, int(round(2 * half / 0.5)) + 1)  # 0.5 m pieces
    segs = []
    for a, b in zip(cuts[:-1], cuts[1:]):
        for t in ticks:
            segs += [(a, t, 0.0), (b, t, 0.0), (t, a, 0.0), (t, b, 0.0)]
    lines = mg.LineSegments(
        mg.PointsGeometry(np.array(segs, dtype=np.float32).T),
        mg.LineBasicMaterial(color=_GRID_COLOR),
    )
    _send(rec, "/meshcat/ground", lines)
    _meshcat().meshcat.Visualizer(window=rec)["/Grid"].set_property("visible", False)


# --------------------------------------------------------------------------- #
# Camera                                                                       #
# --------------------------------------------------------------------------- #


def _view(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Camera ``(eye, target)`` [m] showing every point (the frames, the detections)."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    target = (lo + hi) / 2
    radius = max(float(np.linalg.norm(hi - lo)) / 2, _MIN_RADIUS_M)
    radius = radius * 1.1 + 0.05  # meshes extend beyond the link origins
    ce, se = math.cos(_VIEW_ELEVATION), math.sin(_VIEW_ELEVATION)
    direction = np.array([ce * math.cos(_VIEW_AZIMUTH), ce * math.sin(_VIEW_AZIMUTH), se])
    distance = radius / math.sin(math.radians(CAMERA_FOV_DEG) / 2)
    return target + distance * direction, target


def _add_camera(rec: _Recorder, eye: np.ndarray, target: np.ndarray) -> None:
    """Aim meshcat's default camera (``/Cameras/default``), which orbits its node's origin.

    The camera object sits under ``/Cameras/default/rotated`` (a +90 deg rotation
    about x: three.js is y-up, the scene z-up), so its position there is
    ``(dx, dz, -dy)`` for the world offset ``eye - target``.
    """
    vis = _meshcat().meshcat.Visualizer(window=rec)
    vis["/Cameras/default"].set_transform(_translation(target))
    d = np.asarray(eye, dtype=float) - np.asarray(target, dtype=float)
    vis["/Cameras/default/rotated/<object>"].set_property(
        "position", [float(d[0]), float(d[2]), float(-d[1])]
    )
    top, bottom = _BACKGROUND
    vis["/Background"].set_property("top_color", list(top))
    vis["/Background"].set_property("bottom_color", list(bottom))


# --------------------------------------------------------------------------- #
# The page                                                                     #
# --------------------------------------------------------------------------- #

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


def _json_for_script(obj: Any) -> str:
    """JSON safe inside a ``<script>`` element."""
    return json.dumps(obj, separators=(",", ":")).replace("</", "<\\/").replace("<!--", "<\\!--")


def _page_chunks(
    rec: _Recorder, *, title: str, caption: str, facts: dict[str, Any]
) -> Iterator[str]:
    from kinechain import __version__

    yield _HEAD.format(version=__version__, title=html.escape(title), caption=caption)
    yield _main_js()
    yield _REPLAY.replace("{facts}", _json_for_script(facts))
    for cmd in rec.commands():
        yield '"'
        yield cmd
        yield '",\n'
    yield _TAIL


@functools.cache
def _file_mode() -> int:
    """Permissions a newly created file gets under the current umask."""
    umask = os.umask(0o022)
    os.umask(umask)
    return 0o666 & ~umask


def _write_atomically(path: Path, chunks: Iterable[str]) -> int:
    """Write ``chunks`` to a temporary file beside ``path``, then ``os.replace`` it.

    ``path`` must be a regular file or a new path (:func:`_output_target`). The
    temporary file, ``.NAME.kinechain-tmp-PID-N``, is removed on every error path
    (an exception while the chunks are generated, ``KeyboardInterrupt`` too); one
    left by a killed run (its PID no longer running) is removed by the next write
    beside it. An existing file keeps its permission bits. Returns the size [bytes].
    """
    target, mode = _output_target(path)
    _remove_stale_temporaries(target)
    tmp = target.parent / f"{_TMP_PREFIX.format(name=target.name)}{os.getpid()}-{next(_TMP_SERIAL)}"
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(tmp, flags, 0o600)
    except OSError as exc:
        raise OutputPathError(
            f'snapshot: cannot write in "{target.parent}": {exc.strerror}; '
            "choose a directory you can write to"
        ) from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as f:
            for chunk in chunks:
                f.write(chunk)
            f.flush()
            os.fsync(f.fileno())
            os.fchmod(f.fileno(), mode)
            size = os.fstat(f.fileno()).st_size
        _output_target(target)  # still a regular file or absent (nothing replaced a FIFO)
        os.replace(tmp, target)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except OSError:  # pragma: no cover - already gone
            pass
        if isinstance(exc, OSError) and not isinstance(exc, KinechainError):
            raise OutputPathError(f'snapshot: cannot write "{target}": {exc}') from None
        raise
    return size


#: Name of a temporary file beside the page ``NAME`` (the PID and a counter follow).
_TMP_PREFIX = ".{name}.kinechain-tmp-"
_TMP_SERIAL = itertools.count()


def _output_target(path: Path) -> tuple[Path, int]:
    """The file to write for ``path`` (a symlink is followed) and the mode it gets.

    Raises OutputPathError (before anything is written) for a directory, device node,
    FIFO or socket, a missing or non-directory parent, or an existing file this process
    may not write.
    """
    target = Path(os.path.realpath(path)) if path.is_symlink() else path
    if not target.parent.is_dir():
        raise OutputPathError(
            f'snapshot: directory "{target.parent}" does not exist; create it or choose '
            "another path"
        )
    try:
        st = os.stat(target)
    except FileNotFoundError:
        return target, _file_mode()
    except OSError as exc:
        raise OutputPathError(f'snapshot: cannot use "{target}": {exc.strerror}') from None
    if not stat_module.S_ISREG(st.st_mode):
        kind = _file_kind(st.st_mode)
        fix = (
            f'pass a file path such as "{target}/snapshot.html"'
            if kind == "a directory"
            else "choose another path"
        )
        raise OutputPathError(
            f'snapshot: "{target}" is {kind}; a snapshot is written only to a regular file '
            f"or a new path: {fix}"
        )
    if not os.access(target, os.W_OK):
        raise OutputPathError(
            f'snapshot: "{target}" is not writable; change its permissions or choose another path'
        )
    return target, stat_module.S_IMODE(st.st_mode)


def _file_kind(mode: int) -> str:
    s = stat_module
    for test, name in (
        (s.S_ISDIR, "a directory"),
        (s.S_ISCHR, "a character device"),
        (s.S_ISBLK, "a block device"),
        (s.S_ISFIFO, "a FIFO (named pipe)"),
        (s.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return name
    return "not a regular file"  # pragma: no cover - doors, whiteouts


def _pid_running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # EPERM: it runs, as someone else
        return True
    return True


def _remove_stale_temporaries(target: Path) -> list[Path]:
    """Remove ``.NAME.kinechain-tmp-PID-N`` files beside ``target`` whose PID is not running."""
    prefix = _TMP_PREFIX.format(name=target.name)
    removed = []
    try:
        names = [n for n in os.listdir(target.parent) if n.startswith(prefix)]
    except OSError:
        return removed
    for name in names:
        pid_text = name[len(prefix) :].split("-", 1)[0]
        if not pid_text.isdigit() or _pid_running(int(pid_text)):
            continue
        p = target.parent / name
        try:
            if stat_module.S_ISREG(os.lstat(p).st_mode):
                os.unlink(p)
                removed.append(p)
        except OSError:  # pragma: no cover - removed meanwhile
            pass
    return removed


# --------------------------------------------------------------------------- #
# Public API                                                                   #
# --------------------------------------------------------------------------- #


def _as_points(points: Any, what: str) -> np.ndarray:
    try:
        P = np.array(points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"snapshot: {what} must be numbers of shape (N, 3) [m]: {exc}") from None
    if P.ndim == 1 and P.shape == (3,):
        P = P.reshape(1, 3)
    if P.ndim != 2 or P.shape[1] != 3:
        raise ShapeError(f"snapshot: {what} must have shape (N, 3) or (3,) [m], got {P.shape}")
    if not np.isfinite(P).all():
        raise ShapeError(f"snapshot: {what} must be finite")
    return P


def _sensor_names(robot: Robot, sensors: Any) -> list[str]:
    if sensors is True:
        return list(robot.sensors)
    if sensors is False or sensors is None:
        return []
    names = [sensors] if isinstance(sensors, str) else list(sensors)
    for n in names:
        if n not in robot.sensors:
            from kinechain.errors import unknown_name_message

            raise FrameNotFoundError(
                unknown_name_message("sensor", n, robot.name, list(robot.sensors))
            )
    return names


def _fmt_value(x: float) -> str:
    return f"{x:.4g}"


def snapshot(
    robot: Robot | str,
    joints: Any,
    path: str | os.PathLike[str],
    *,
    frames: Iterable[str] = (),
    sensors: bool | Iterable[str] = True,
    points: Any = None,
    ghost: Any = None,
    title: str | None = None,
    meshes: str = "visual",
    covariance: Any = None,
    mesh_roots: Iterable[str | os.PathLike[str]] = (),
    strict: bool = False,
) -> Snapshot:
    """Write a self-contained HTML page of ``robot`` at ``joints``; return its path and size.

    Args:
        robot: a :class:`~kinechain.robot.model.Robot`, or a name/path for :func:`kinechain.load`.
        joints: joint values as :meth:`Robot.values` takes them (``None``: neutral).
        path: the HTML file to write (replaced atomically; its directory must exist).
        frames: frames to draw as labelled triads (x red, y green, z blue).
        sensors: ``True`` (every sensor of the robot), ``False``, or sensor names: each
            drawn as a triad, cameras with intrinsics with their frustum.
        points: detections in the base frame [m], shape (N, 3) or (3,): cyan spheres.
        ghost: the same detections computed wrongly, in the base frame [m]: red
            spheres, each joined to its detection when both have N points (see
            :func:`wrong_order_ghost`).
        title: the page title and caption (default: robot name and configuration).
        meshes: ``"visual"``, ``"collision"`` or ``"shapes"`` (see the module docstring).
        covariance: covariance of each detection in the base frame [m^2], shape (3, 3)
            or (N, 3, 3) (``Resolution.covariance``): each drawn as its 3-sigma ellipsoid.
        mesh_roots: directories besides the robot's own roots that mesh files, textures
            and material libraries may be read from (see :mod:`kinechain.urdf.meshes`).
        strict: refuse (raise) instead of drawing a stand-in for a mesh, texture or
            material library that is not embedded.

    Returns:
        The :class:`Snapshot`; its ``warnings`` name every file that was not embedded.

    Raises:
        UnsafeMeshError: with ``strict=True``, a mesh/texture outside the robot's roots or
            not of an embedded format (the file and the option that allows it are named).
        MeshNotFoundError: with ``strict=True``, a mesh or texture that is missing or
            unreadable.
        OutputPathError: ``path`` is a directory, device node, FIFO or socket, its
            directory does not exist, or it cannot be written.
        FrameNotFoundError: an unknown frame or sensor (with suggestions).
        ShapeError: points or ghost of the wrong shape or not finite.
        KinechainError: a bad ``meshes`` value, or geometry Pinocchio cannot load.
        ConfigurationError, JointLimitError, JointNotFoundError: bad joint values.
    """
    t0 = time.perf_counter()
    if meshes not in MESH_MODES:
        raise KinechainError(f"snapshot: meshes must be one of {list(MESH_MODES)}, got {meshes!r}")
    if not hasattr(robot, "fk"):
        from kinechain.robot.model import load

        robot = load(robot)  # type: ignore[arg-type]
    frames = [frames] if isinstance(frames, str) else list(frames)
    for f in frames:
        robot.frame_index(f)  # FrameNotFoundError with suggestions
    sensor_names = _sensor_names(robot, sensors)
    P = _as_points(points, "points") if points is not None else np.empty((0, 3))
    G = _as_points(ghost, "ghost") if ghost is not None else np.empty((0, 3))
    C = None
    if covariance is not None:
        C = np.asarray(covariance, dtype=float).reshape(-1, 3, 3)
        if len(C) != len(P) or not np.isfinite(C).all():
            raise ShapeError(
                f"snapshot: covariance must be finite with shape (N, 3, 3) for the {len(P)} "
                f"point(s), got {np.shape(covariance)}"
            )
    out = Path(os.fspath(path)).absolute()
    _output_target(out)  # a directory, device, FIFO or socket is refused before any work
    roots = mf.robot_roots(robot.urdf.source, robot.package_dirs, mesh_roots)

    values = robot.values(joints)
    q = robot.q_from_values(values)
    poses = robot.fk(dict(zip(robot.joint_names, values.tolist())))
    origins = np.array([poses[n].translation for n in poses])
    eye, target = _view(np.vstack([origins, P, G]))
    radius = float(np.linalg.norm(eye - target)) * math.sin(math.radians(CAMERA_FOV_DEG) / 2)
    triad = float(np.clip(0.16 * radius, 0.03, 0.3))
    dot = float(np.clip(0.025 * radius, 0.004, 0.05))

    rec = _Recorder()
    drawn = meshes
    geometry = None if meshes == "shapes" else _add_robot(robot, q, meshes, rec, roots)
    if geometry is None:
        drawn = "shapes"
        _add_shapes(robot, poses, rec, radius)
    problems = geometry.problems if geometry is not None else ()
    if strict and problems:
        p = problems[0]
        err = p.refusal.error(p.prefix)
        raise type(err)(f"snapshot: {err}, or strict=False to draw a stand-in") from None
    stand_in_paths = _add_stand_ins(robot, q, geometry.stand_ins if geometry else (), rec, radius)
    for f in frames:
        _add_triad(rec, f"{FRAMES_PATH}/{_node(f)}", poses[f].matrix, triad, f)
    sensor_facts = {}
    for s in sensor_names:
        sensor = robot.sensors[s]
        T = poses[s].matrix
        _add_triad(rec, f"{SENSORS_PATH}/{_node(s)}", T, triad * 0.7, s)
        facts_s: dict[str, Any] = {"parent": sensor.parent, "T_base_sensor": np.asarray(T).tolist()}
        if sensor.intrinsics is not None:
            _add_frustum(
                rec, f"{SENSORS_PATH}/{_node(s)}/frustum", np.eye(4), sensor.intrinsics, 1.5 * triad
            )
            i = sensor.intrinsics
            facts_s["intrinsics"] = {
                k: getattr(i, k) for k in ("fx", "fy", "cx", "cy", "width", "height")
            }
        sensor_facts[s] = facts_s
    if len(P):
        _add_points(rec, DETECTIONS_PATH, P, DETECTION_COLOR, dot)
    if C is not None:
        _add_ellipsoids(rec, P, C)
    if len(G):
        _add_points(rec, GHOST_PATH, G, GHOST_COLOR, dot)
        if len(G) == len(P):
            _add_ghost_links(rec, "/meshcat/points/ghost_links", P, G)
    _add_ground(rec, np.vstack([origins, P, G]))
    _add_camera(rec, eye, target)

    joint_text = ", ".join(f"{n}={_fmt_value(v)}" for n, v in zip(robot.joint_names, values))
    heading = title if title is not None else f"{robot.name}"
    lines = [f"<b>{html.escape(heading)}</b>", html.escape(f"{robot.name} ({drawn}): {joint_text}")]
    if len(P):
        lines.append(
            f'<span style="color:#{DETECTION_COLOR:06x}">&#9679;</span> detections (base frame)'
        )
    if len(G):
        lines.append(
            f'<span style="color:#{GHOST_COLOR:06x}">&#9679;</span> ghost: the same detections, wrong composition order'
        )
    for p in problems:
        lines.append(
            f'<span class="stand-in" style="color:#{STAND_IN_COLOR:06x}">&#9632;</span> '
            + html.escape(p.legend())
        )
    facts = {
        "robot": robot.name,
        "base_frame": robot.base_frame,
        "meshes": drawn,
        "joints": dict(zip(robot.joint_names, values.tolist())),
        "frames": {f: np.asarray(poses[f].matrix).tolist() for f in frames},
        "sensors": sensor_facts,
        "points": P.tolist(),
        "ghost": G.tolist(),
        "camera": {
            "eye": eye.tolist(),
            "target": target.tolist(),
            "up": [0.0, 0.0, 1.0],
            "fov_deg": CAMERA_FOV_DEG,
        },
        "paths": {
            "robot": ROBOT_PATH,
            "frames": {f: f"{FRAMES_PATH}/{_node(f)}" for f in frames},
            "sensors": {s: f"{SENSORS_PATH}/{_node(s)}" for s in sensor_names},
            "detections": DETECTIONS_PATH,
            "ghost": GHOST_PATH,
            "ellipsoids": ELLIPSOIDS_PATH,
        },
        "covariance": None if C is None else C.tolist(),
        "not_embedded": [
            {
                "link": p.link,
                "kind": p.refusal.kind,
                "reference": p.refusal.reference,
                "mesh": p.refusal.parent,
                "reason": p.refusal.reason,
                "stand_in": p.stand_in,
            }
            for p in problems
        ],
    }
    facts["paths"]["stand_ins"] = stand_in_paths
    page_title = title if title is not None else f"{robot.name} - kinechain snapshot"
    size = _write_atomically(
        out, _page_chunks(rec, title=page_title, caption="\n".join(lines), facts=facts)
    )
    return Snapshot(
        out,
        size,
        drawn,
        rec.count_objects(),
        time.perf_counter() - t0,
        tuple(dict.fromkeys(p.warning() for p in problems)),
    )


def _chain_to(robot: Robot, frame: str, poses: Any) -> list[np.ndarray]:
    """The transforms ``T_base_l1, T_l1_l2, ..., T_ln_frame`` [m] along the tree to ``frame``."""
    robot.frame_index(frame)  # FrameNotFoundError with suggestions
    sensors = robot.sensors
    parent_of = {j.child: j.parent for j in robot.urdf.joints}
    names = [frame]
    node = sensors[frame].parent if frame in sensors else frame
    if frame in sensors:
        names.append(node)
    while node in parent_of:
        node = parent_of[node]
        names.append(node)
    if robot.base_frame != robot.urdf.root and frame != robot.base_frame:
        names.append(robot.base_frame)
    names.reverse()  # base first
    chain = []
    for a, b in zip(names, names[1:]):
        Ta, Tb = np.asarray(poses[a].matrix), np.asarray(poses[b].matrix)
        chain.append(np.linalg.solve(Ta, Tb))  # T_a_b = T_base_a^-1 T_base_b
    return chain


def wrong_order_ghost(
    robot: Robot,
    joints: Any,
    sensor: str,
    p_sensor: Any,
    *,
    bug: str = "reversed",
) -> np.ndarray:
    """Where detections land when the base-from-sensor chain is composed wrongly [m].

    The right answer is ``p_base = T_base_sensor p_sensor`` with
    ``T_base_sensor = T_base_l1 T_l1_l2 ... T_ln_sensor`` (each factor the pose
    of a link, or of the sensor, in its parent at ``joints``).

    Args:
        robot: the robot.
        joints: joint values (as :meth:`Robot.values` takes them).
        sensor: the frame the detections are in (a sensor or any frame).
        p_sensor: points in that frame [m], shape (3,) or (N, 3).
        bug: ``"reversed"`` (default; the source document's "wrong order"):
            the same factors multiplied in reversed order,
            ``T_ln_sensor ... T_l1_l2 T_base_l1``; ``"inverted"``: the inverse
            ``T_sensor_base`` applied in place of ``T_base_sensor``.

    Returns:
        The wrong points in the base frame [m], the shape of ``p_sensor``.
        With every rotation the identity the ``"reversed"`` ghost coincides with
        the right answer (translations commute), as the document notes.
    """
    if bug not in GHOST_BUGS:
        raise KinechainError(
            f"wrong_order_ghost: bug must be one of {list(GHOST_BUGS)}, got {bug!r}"
        )
    p = np.array(p_sensor, dtype=float)
    single = p.shape == (3,)
    P = _as_points(p, "p_sensor")
    poses = robot.fk(joints)
    if bug == "reversed":
        M = np.eye(4)
        for T in reversed(_chain_to(robot, sensor, poses)):
            M = M @ T
    else:
        robot.frame_index(sensor)
        M = np.linalg.inv(np.asarray(poses[sensor].matrix))
    out = P @ M[:3, :3].T + M[:3, 3]
    return out[0] if single else out
