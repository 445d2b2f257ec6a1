"""The robot's meshes as meshcat objects, loaded once per robot and mesh mode.

Pinocchio's ``MeshcatVisualizer`` builds the scene from ``pinocchio.buildGeomFromUrdf``
(placements, scales, colours); each mesh file is first located and checked by
:mod:`kinechain.urdf.meshes` and only its checked bytes are embedded
(:mod:`kinechain.snapshots.mesh_objects`). The objects do not depend on the configuration:
they are cached (:func:`load_geometry`, keyed by the URDF text, its roots and each file's
signature) and placed per snapshot by :func:`add_robot`.
"""

from __future__ import annotations

import threading
import warnings
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from kinechain.errors import KinechainError, RobotLoadError
from kinechain.layout.building import captured_stderr
from kinechain.snapshots.mesh_objects import (
    placeholders,
    urdf_with_placeholders,
    visualizer_class,
    without_elements,
)
from kinechain.snapshots.meshcat_api import meshcat_modules, visualizer
from kinechain.snapshots.scene import ROBOT_PATH, Recorder, copy_tree
from kinechain.snapshots.stand_ins import Refused, StandIn
from kinechain.urdf import meshes as mf

__all__ = ["RobotGeometry", "load_geometry", "add_robot", "clear_cache", "CACHE_SIZE"]

#: Robot geometries kept (least recently used dropped first).
CACHE_SIZE = 2

#: ``meshPath`` Pinocchio gives the URDF's primitive shapes (no file).
_PRIMITIVE_PATHS = frozenset({"", "BOX", "SPHERE", "CYLINDER", "CAPSULE", "CONE"})


@dataclass
class RobotGeometry:
    """The robot's geometry loaded once: the objects recorded, and the visualizer."""

    visualizer: Any  # pinocchio.visualize.MeshcatVisualizer
    objects: Any  # a SceneTree holding the set_object / set_property commands
    count: int
    problems: tuple[Refused, ...] = ()
    stand_ins: tuple[StandIn, ...] = ()
    signatures: tuple[tuple[str, int, int, int, int], ...] = ()


_CACHE: OrderedDict[tuple[Any, ...], RobotGeometry] = OrderedDict()
_LOCK = threading.Lock()


def clear_cache() -> None:
    """Forget every cached geometry (the next snapshot builds and encodes it again)."""
    with _LOCK:
        _CACHE.clear()


def _geometries(robot: Any, mode: str) -> list[tuple[str, Any]]:
    """``(link, UrdfGeometry)`` of every well-formed visual (or collision) of the URDF."""
    out = []
    for link in robot.source.urdf.links:
        for g in link.visuals if mode == "visual" else link.collisions:
            out.append((link.name, g))
    return out


def _locate_meshes(robot: Any, mode: str, roots: mf.MeshRoots) -> dict[str, Any]:
    """Every mesh reference of ``mode`` -> its ``Located`` file, or the ``Refusal``."""
    located: dict[str, Any] = {}
    for _link, g in _geometries(robot, mode):
        if g.kind == "mesh" and g.filename is not None and g.filename not in located:
            located[g.filename] = mf.locate(g.filename, roots)
    return located


def _key(robot: Any, mode: str, roots: mf.MeshRoots, located: dict[str, Any]) -> tuple[Any, ...]:
    files = tuple(
        (ref, loc.real, loc.signature) if isinstance(loc, mf.Located) else (ref, loc.describe())
        for ref, loc in sorted(located.items())
    )
    names = (robot.layout.model.nq, *robot.layout.model.names)
    dirs = tuple(str(p) for p in robot.source.package_dirs)
    return (
        robot.source.urdf.text,
        str(robot.source.urdf.source),
        dirs,
        roots.extra,
        names,
        mode,
        files,
    )


def _problems(robot: Any, mode: str, loaded: dict[str, Any]) -> tuple[Refused, ...]:
    """What each link's geometry does not embed, in URDF order."""
    src = robot.source.urdf.source
    out: list[Refused] = []
    for link, g in _geometries(robot, mode):
        m = loaded.get(g.filename) if g.kind == "mesh" else None
        if m is None:
            continue
        prefix = f'{src}:{g.line}: link "{link}": {mode} '
        if isinstance(m, mf.Refusal):
            out.append(Refused(link, prefix, m, True))
        else:
            out += [Refused(link, prefix, r, False) for r in m.refusals]
    return tuple(out)


def load_geometry(robot: Any, mode: str, roots: mf.MeshRoots) -> RobotGeometry | None:
    """The robot's geometry of ``mode`` (``"visual"``/``"collision"``), cached; ``None``
    when the URDF has no well-formed geometry of that kind."""
    if not _geometries(robot, mode):
        return None
    located = _locate_meshes(robot, mode, roots)
    key = _key(robot, mode, roots, located)
    with _LOCK:
        hit = _CACHE.get(key)
        if hit is not None and mf.unchanged(hit.signatures):
            _CACHE.move_to_end(key)
            return hit
    loaded = {
        ref: mf.load(loc) if isinstance(loc, mf.Located) else loc for ref, loc in located.items()
    }
    geometry = _build(robot, mode, loaded)
    geometry.problems = _problems(robot, mode, loaded)
    geometry.signatures = tuple(
        s for m in loaded.values() if isinstance(m, mf.LoadedMesh) for s in m.signatures
    )
    with _LOCK:
        _CACHE[key] = geometry
        while len(_CACHE) > CACHE_SIZE:
            _CACHE.popitem(last=False)
    return geometry


def _pinocchio_geometry(robot: Any, mode: str, text: str) -> Any:
    gtype = pin.GeometryType.VISUAL if mode == "visual" else pin.GeometryType.COLLISION
    dirs = [str(p) for p in robot.source.package_dirs]
    failure: Exception | None = None
    with captured_stderr() as err:
        try:
            model = pin.GeometryModel()
            pin.buildGeomFromUrdfString(robot.layout.model, text, gtype, model, dirs)
        except (RuntimeError, ValueError, OSError) as exc:
            failure = exc
    if failure is not None:
        detail = (err[0].strip() + " ") if err and err[0].strip() else ""
        raise RobotLoadError(
            f"{robot.source.urdf.source}: Pinocchio cannot build the {mode} geometry: {detail}{failure}"
        ) from None
    return model


def _check_only_placeholders(robot: Any, model: Any, allowed: set[str]) -> None:
    """Refuse a geometry model holding a file that was not replaced by a placeholder
    (Pinocchio would have read it itself, unchecked)."""
    for g in model.geometryObjects:
        if g.meshPath not in allowed and g.meshPath not in _PRIMITIVE_PATHS:
            raise KinechainError(
                f'{robot.source.urdf.source}: geometry "{g.name}" names a mesh file kinechain did '
                'not check; pass meshes="shapes" to draw the robot without mesh files'
            )


def _take_refused(robot: Any, model: Any, refused: dict[str, mf.Refusal]) -> list[StandIn]:
    """Take the geometry objects of refused meshes out of ``model``; their stand-ins,
    placed in their link's frame (``T_link_mesh``)."""
    out, names = [], []
    for g in model.geometryObjects:
        refusal = refused.get(g.meshPath)
        if refusal is None:
            continue
        frame = robot.layout.model.frames[g.parentFrame]
        name = refusal.reference.rstrip("/").rsplit("/", 1)[-1] or refusal.reference
        T = np.linalg.solve(frame.placement.homogeneous, g.placement.homogeneous)
        T.setflags(write=False)
        out.append(StandIn(frame.name, f"{frame.name}: {name} {refusal.reason}", T))
        names.append(str(g.name))
    for name in names:  # after the loop: removing invalidates Pinocchio's element references
        model.removeGeometryObject(name)
    return out


def _pinocchio_text(robot: Any, stand_ins: dict[str, Any]) -> str:
    """The URDF text Pinocchio reads: placeholders for the meshes, dropped elements cut."""
    cut = {
        "visual": frozenset(n for lk in robot.source.urdf.links for n in lk.dropped_visuals),
        "collision": frozenset(n for lk in robot.source.urdf.links for n in lk.dropped_collisions),
    }
    return urdf_with_placeholders(without_elements(robot.source.urdf.text, cut), stand_ins)


def _record(robot: Any, mode: str, viz: Any, recorder: Recorder) -> None:
    """Let Pinocchio's visualizer record the robot's objects into ``recorder``."""
    with warnings.catch_warnings(record=True) as caught, captured_stderr():
        warnings.simplefilter("always")
        try:
            viz.initViewer(viewer=visualizer(recorder), open=False)
            viz.loadViewerModel(rootNodeName=ROBOT_PATH.rsplit("/", 1)[1])
        except Exception as exc:  # Pinocchio's viewer raises anything (XML, I/O, Boost)
            raise KinechainError(
                f"{robot.source.urdf.source}: cannot load the {mode} geometry for the snapshot: {exc}"
            ) from None
        finally:
            viz.checked = {}  # the bytes live on in the recorded commands only
    problems = [str(w.message) for w in caught if issubclass(w.category, UserWarning)]
    problems = [p for p in problems if "geometry object" in p or "mesh" in p.lower()]
    if problems:
        raise KinechainError(
            f"{robot.source.urdf.source}: the {mode} geometry cannot be drawn: "
            + "; ".join(problems)
        )


def _build(robot: Any, mode: str, loaded: dict[str, Any]) -> RobotGeometry:
    refs = sorted(loaded)
    stand_ins = dict(zip(refs, placeholders(len(refs))))
    model = _pinocchio_geometry(robot, mode, _pinocchio_text(robot, stand_ins))
    _check_only_placeholders(robot, model, {str(p) for p in stand_ins.values()})
    refused = {str(stand_ins[r]): m for r, m in loaded.items() if isinstance(m, mf.Refusal)}
    boxes = _take_refused(robot, model, refused)
    recorder = Recorder()
    viz = visualizer_class()(robot.layout.model, None, model)
    viz.checked = {str(stand_ins[r]): m for r, m in loaded.items() if isinstance(m, mf.LoadedMesh)}
    _record(robot, mode, viz, recorder)
    for node in meshcat_modules().walk(recorder.tree):  # transforms are per configuration
        node.transform = None
    return RobotGeometry(viz, recorder.tree, recorder.count_objects(), stand_ins=tuple(boxes))


def add_robot(
    robot: Any, q: np.ndarray, mode: str, rec: Recorder, roots: mf.MeshRoots
) -> RobotGeometry | None:
    """Record the robot's meshes at Pinocchio configuration ``q``; ``None`` when it has no
    geometry of ``mode``."""
    geometry = load_geometry(robot, mode, roots)
    if geometry is None:
        return None
    copy_tree(geometry.objects, rec.tree)
    with _LOCK:  # the cached visualizer is shared: swap its window under the lock
        viz = geometry.visualizer
        viz.viewer = visualizer(rec)
        try:
            viz.display(q)
        finally:
            viz.viewer = None
    return geometry
