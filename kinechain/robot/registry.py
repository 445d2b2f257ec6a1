"""The robot registry: data, not code.

One frozen mapping from a short robot name to a :class:`RobotEntry`. It holds
every URDF that ``example-robot-data`` ships (located through the installed
distribution's metadata) and kinechain's own robots under ``robots/``.

Naming:

* example-robot-data robots that its own Python loaders name keep that name
  (``panda``, ``ur5``, ``talos``, ...; the keyword table
  :data:`kinechain.robot.registry_table.EXAMPLE_ROBOT_DATA`);
* every other URDF is named by its file stem, lower-cased, with every run of
  characters other than ``[a-z0-9]`` replaced by ``_``; when that name is taken
  (two packages ship ``anymal.urdf``), it is prefixed by its package name
  without ``_description``/``_data`` (``anymal_c_simple_anymal``).

This module reads no URDF and imports no Pinocchio: loading is
:func:`kinechain.load`'s job.
"""

from __future__ import annotations

import functools
import importlib.metadata
import importlib.resources
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

from kinechain.errors import RobotNotFoundError
from kinechain.robot.registry_table import (
    DEFAULT_ROBOT,
    EXAMPLE_ROBOT_DATA,
    KINECHAIN_ROBOTS,
    RobotDescription,
)

__all__ = [
    "RobotEntry",
    "RobotDescription",
    "registry",
    "get_entry",
    "erd_robots_dir",
    "kinechain_robots_dir",
    "DEFAULT_ROBOT",
]

ERD = "example-robot-data"
KINECHAIN = "kinechain"


@dataclass(frozen=True, kw_only=True)
class RobotEntry:
    """One registry robot.

    Attributes:
        name: short unique registry name.
        urdf: absolute path of the URDF file.
        package_dirs: directories that ``package://`` mesh URIs resolve against.
        floating_base: whether the robot normally has a free-flyer root joint.
        description: one line.
        source: "example-robot-data" or "kinechain".
        sensors: sensor declarations from ``robots/sensors.json`` (raw dicts; see
            :func:`kinechain.loading.attach_declared_sensors`), empty when it declares none.
    """

    name: str
    urdf: Path
    package_dirs: tuple[Path, ...]
    floating_base: bool
    description: str
    source: str
    sensors: tuple[MappingProxyType, ...] = field(default=(), compare=False)

    def __getstate__(self) -> dict[str, object]:
        """Pickle and deep-copy the read-only sensor declarations as plain dicts."""
        state = dict(self.__dict__)
        state["sensors"] = tuple(dict(s) for s in self.sensors)
        return state

    def __setstate__(self, state: dict[str, object]) -> None:
        for key, value in state.items():
            if key == "sensors":
                value = tuple(MappingProxyType(dict(s)) for s in value)  # type: ignore[attr-defined]
            object.__setattr__(self, key, value)


def erd_robots_dir() -> Path:
    """``share/example-robot-data/robots`` of the installed example-robot-data."""
    try:
        dist = importlib.metadata.distribution(ERD)
    except importlib.metadata.PackageNotFoundError as exc:  # pragma: no cover
        raise RobotNotFoundError(f"{ERD} is not installed; pip install {ERD}") from exc
    for f in dist.files or ():
        parts = Path(str(f)).parts
        if "example-robot-data" in parts and "robots" in parts:
            i = parts.index("robots")
            return Path(str(dist.locate_file(Path(*parts[: i + 1])))).resolve()
    # cmeel layout, as a fallback when RECORD lists no robot file
    return Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))).resolve()


def kinechain_robots_dir() -> Path:
    """The ``robots/`` data of kinechain: the checkout's when the package is imported from a
    checkout (``robots/`` beside the ``kinechain/`` folder; an editable install maps
    ``kinechain._robots`` to the checkout it was made from, which need not be this one),
    else the installed ``kinechain._robots``."""
    beside = Path(__file__).resolve().parents[2] / "robots"
    if (beside / "sensors.json").is_file():
        return beside
    try:
        path = Path(str(importlib.resources.files("kinechain._robots")))
        if (path / "sensors.json").is_file():
            return path
    except ModuleNotFoundError:  # pragma: no cover - a checkout without installation
        pass
    return beside


def _rule_name(rel: Path) -> str:
    return re.sub(r"[^a-z0-9]+", "_", rel.stem.lower()).strip("_")


def _package_name(rel: Path) -> str:
    pkg = rel.parts[0]
    for suffix in ("_description", "_data"):
        pkg = pkg.removesuffix(suffix)
    return re.sub(r"[^a-z0-9]+", "_", pkg.lower()).strip("_")


@functools.cache
def registry() -> MappingProxyType[str, RobotEntry]:
    """The frozen registry, name -> :class:`RobotEntry`, sorted by name."""
    erd = erd_robots_dir()
    erd_pkg = (erd.parent.parent,)  # package://example-robot-data/robots/... -> share/
    own = kinechain_robots_dir()
    sensors = json.loads((own / "sensors.json").read_text())
    entries: dict[str, RobotEntry] = {}

    def add(d: RobotDescription, folder: Path, pkgs: tuple[Path, ...], source: str) -> None:
        declared = sensors.get("robots", {}).get(d.name, ())
        entries[d.name] = RobotEntry(
            name=d.name,
            urdf=folder / d.path,
            package_dirs=pkgs,
            floating_base=d.floating_base,
            description=d.description,
            source=source,
            sensors=tuple(MappingProxyType(dict(s)) for s in declared),
        )

    for d in EXAMPLE_ROBOT_DATA:
        add(d, erd, erd_pkg, ERD)
    for d in KINECHAIN_ROBOTS:
        add(d, own, erd_pkg + (own,), KINECHAIN)

    claimed = {e.urdf for e in entries.values()}
    for urdf in sorted(erd.glob("**/*.urdf")):
        if urdf in claimed:
            continue
        rel = urdf.relative_to(erd)
        name = _rule_name(rel)
        if name in entries:
            name = f"{_package_name(rel)}_{name}"
        desc = f"{ERD} {rel.parts[0]}: {urdf.name}"
        add(RobotDescription(name=name, path=str(rel), floating_base=False, description=desc),
            erd, erd_pkg, ERD)  # fmt: skip
    return MappingProxyType(dict(sorted(entries.items())))


def get_entry(name: str) -> RobotEntry:
    """The registry entry ``name``; :class:`RobotNotFoundError` suggests the nearest names."""
    reg = registry()
    try:
        return reg[name]
    except KeyError:
        raise RobotNotFoundError.for_name(
            name, "the kinechain registry", reg, hint="or give a URDF file path"
        ) from None
