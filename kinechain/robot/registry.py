"""The robot registry: data, not code.

One frozen mapping from a short robot name to a :class:`RobotEntry`. It holds
every URDF that ``example-robot-data`` ships (located through the installed
distribution's metadata) and kinechain's own robots under ``robots/``.

Naming:

* example-robot-data robots that its own Python loaders name keep that name
  (``panda``, ``ur5``, ``talos``, ...; table ``_LOADER_NAMES``);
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

from kinechain.errors import RobotNotFoundError, unknown_name_message

__all__ = ["RobotEntry", "registry", "get_entry", "erd_robots_dir", "kinechain_robots_dir"]

ERD = "example-robot-data"
KINECHAIN = "kinechain"


@dataclass(frozen=True)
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
            :mod:`kinechain.sensing.sensors`), empty when it declares none.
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


# name -> (path under example-robot-data/robots, floating base, description)
_LOADER_NAMES: dict[str, tuple[str, bool, str]] = {
    "a1": ("a1_description/urdf/a1.urdf", True, "Unitree A1 quadruped"),
    "alex_nub_hands": (
        "alex_description/urdf/alex_nub_hands.urdf",
        False,
        "Alex humanoid upper body, nub hands",
    ),
    "alex_psyonic_hands": (
        "alex_description/urdf/alex_psyonic_hands.urdf",
        False,
        "Alex humanoid upper body, Psyonic hands",
    ),
    "alex_sake_hands": (
        "alex_description/urdf/alex_sake_hands.urdf",
        False,
        "Alex humanoid upper body, Sake hands",
    ),
    "allegro_left_hand": (
        "allegro_hand_description/urdf/allegro_left_hand.urdf",
        False,
        "Allegro left hand, 16 DOF",
    ),
    "allegro_right_hand": (
        "allegro_hand_description/urdf/allegro_right_hand.urdf",
        False,
        "Allegro right hand, 16 DOF",
    ),
    "anymal": (
        "anymal_b_simple_description/robots/anymal.urdf",
        True,
        "ANYbotics ANYmal B quadruped",
    ),
    "anymal_c": (
        "anymal_c_simple_description/urdf/anymal.urdf",
        True,
        "ANYbotics ANYmal C quadruped",
    ),
    "anymal_kinova": (
        "anymal_b_simple_description/robots/anymal-kinova.urdf",
        True,
        "ANYmal B with a Kinova arm",
    ),
    "asr_twodof": ("asr_twodof_description/urdf/TwoDofs.urdf", False, "ASR two-DOF arm"),
    "b1": ("b1_description/urdf/b1.urdf", True, "Unitree B1 quadruped"),
    "b1_z1": ("b1_description/urdf/b1-z1.urdf", True, "Unitree B1 quadruped with a Z1 arm"),
    "baxter": ("baxter_description/urdf/baxter.urdf", False, "Rethink Baxter dual-arm robot"),
    "bolt": ("bolt_description/robots/bolt.urdf", True, "ODRI Bolt biped"),
    "borinot": (
        "borinot_description/urdf/borinot_flying_arm_2.urdf",
        True,
        "Borinot aerial manipulator",
    ),
    "double_pendulum": (
        "double_pendulum_description/urdf/double_pendulum.urdf",
        False,
        "Double pendulum, revolute joints",
    ),
    "double_pendulum_continuous": (
        "double_pendulum_description/urdf/double_pendulum_continuous.urdf",
        False,
        "Double pendulum, continuous joints",
    ),
    "double_pendulum_simple": (
        "double_pendulum_description/urdf/double_pendulum_simple.urdf",
        False,
        "Double pendulum, simple geometry",
    ),
    "finger_edu": ("finger_edu_description/robots/finger_edu.urdf", False, "ODRI finger, 3 DOF"),
    "g1": ("g1_description/urdf/g1_29dof_rev_1_0.urdf", True, "Unitree G1 humanoid, 29 DOF"),
    "go1": ("go1_description/urdf/go1.urdf", True, "Unitree Go1 quadruped"),
    "go2": ("go2_description/urdf/go2.urdf", True, "Unitree Go2 quadruped"),
    "hector": ("hector_description/robots/quadrotor_base.urdf", True, "Hector quadrotor"),
    "hextilt": (
        "hextilt_description/urdf/hextilt_flying_arm_5.urdf",
        True,
        "Hextilt aerial manipulator",
    ),
    "human": ("human_description/robots/human.urdf", True, "Human body model"),
    "hyq": ("hyq_description/robots/hyq_no_sensors.urdf", True, "IIT HyQ quadruped"),
    "icub": ("icub_description/robots/icub.urdf", True, "IIT iCub humanoid"),
    "icub_reduced": (
        "icub_description/robots/icub_reduced.urdf",
        True,
        "IIT iCub humanoid, reduced",
    ),
    "iris": ("iris_description/robots/iris_simple.urdf", True, "3DR Iris quadrotor"),
    "kinova": ("kinova_description/robots/kinova.urdf", False, "Kinova Jaco arm"),
    "laikago": ("laikago_description/urdf/laikago.urdf", True, "Unitree Laikago quadruped"),
    "panda": ("panda_description/urdf/panda.urdf", False, "Franka Emika Panda arm with gripper"),
    "panda_collision": (
        "panda_description/urdf/panda_collision.urdf",
        False,
        "Franka Panda, collision-geometry URDF",
    ),
    "pr2": ("pr2_description/urdf/pr2.urdf", True, "Willow Garage PR2"),
    "quadruped": ("quadruped_description/urdf/quadruped.urdf", True, "Generic quadruped"),
    "romeo": ("romeo_description/urdf/romeo.urdf", True, "Aldebaran Romeo humanoid"),
    "simple_humanoid": (
        "simple_humanoid_description/urdf/simple_humanoid.urdf",
        True,
        "Simple humanoid",
    ),
    "simple_humanoid_classical": (
        "simple_humanoid_description/urdf/simple_humanoid_classical.urdf",
        True,
        "Simple humanoid, classical",
    ),
    "solo8": ("solo_description/robots/solo.urdf", True, "ODRI Solo 8 quadruped"),
    "solo12": ("solo_description/robots/solo12.urdf", True, "ODRI Solo 12 quadruped"),
    "talos": ("talos_data/robots/talos_reduced.urdf", True, "PAL Talos humanoid, reduced"),
    "talos_arm": ("talos_data/robots/talos_left_arm.urdf", False, "PAL Talos left arm"),
    "talos_box": (
        "talos_data/robots/talos_reduced_box.urdf",
        True,
        "PAL Talos humanoid, reduced, box geometry",
    ),
    "talos_full": ("talos_data/robots/talos_full_v2.urdf", True, "PAL Talos humanoid, full"),
    "talos_full_box": (
        "talos_data/robots/talos_full_v2_box.urdf",
        True,
        "PAL Talos humanoid, full, box geometry",
    ),
    "tiago": ("tiago_description/robots/tiago.urdf", False, "PAL TIAGo mobile manipulator"),
    "tiago_dual": ("tiago_description/robots/tiago_dual.urdf", False, "PAL TIAGo dual-arm"),
    "tiago_no_hand": (
        "tiago_description/robots/tiago_no_hand.urdf",
        False,
        "PAL TIAGo without hand",
    ),
    "tiago_pro": ("tiago_pro_description/robots/tiago_pro.urdf", False, "PAL TIAGo Pro"),
    "ur3": ("ur_description/urdf/ur3_robot.urdf", False, "Universal Robots UR3"),
    "ur3_gripper": (
        "ur_description/urdf/ur3_gripper.urdf",
        False,
        "Universal Robots UR3 with gripper",
    ),
    "ur3_limited": (
        "ur_description/urdf/ur3_joint_limited_robot.urdf",
        False,
        "Universal Robots UR3, joint-limited",
    ),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", False, "Universal Robots UR5"),
    "ur5_gripper": (
        "ur_description/urdf/ur5_gripper.urdf",
        False,
        "Universal Robots UR5 with gripper",
    ),
    "ur5_limited": (
        "ur_description/urdf/ur5_joint_limited_robot.urdf",
        False,
        "Universal Robots UR5, joint-limited",
    ),
    "ur10": ("ur_description/urdf/ur10_robot.urdf", False, "Universal Robots UR10"),
    "ur10_limited": (
        "ur_description/urdf/ur10_joint_limited_robot.urdf",
        False,
        "Universal Robots UR10, joint-limited",
    ),
    "z1": ("z1_description/urdf/z1.urdf", False, "Unitree Z1 arm"),
}

# kinechain's own robots under robots/: name -> (file, floating base, description)
_OWN_ROBOTS: dict[str, tuple[str, bool, str]] = {
    "worked_example_arm": (
        "worked_example_arm.urdf",
        False,
        "The source document's worked example: base -> wrist -> camera, identity rotations",
    ),
    "three_link_arm": (
        "three_link_arm.urdf",
        False,
        "The source document's exercise: world -> shoulder -> elbow -> gripper",
    ),
    "ur5_camera": (
        "ur5_camera.urdf",
        False,
        "UR5 with a wrist camera mount (the tour's default robot)",
    ),
}

#: The robot `kinechain tour` uses.
DEFAULT_ROBOT = "ur5_camera"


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
    """The ``robots/`` data of kinechain: installed as ``kinechain._robots``, or the checkout's."""
    try:
        path = Path(str(importlib.resources.files("kinechain._robots")))
        if (path / "sensors.json").is_file():
            return path
    except ModuleNotFoundError:  # pragma: no cover - a checkout without installation
        pass
    return Path(__file__).resolve().parents[2] / "robots"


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

    def add(name: str, urdf: Path, pkgs: tuple[Path, ...], ff: bool, desc: str, src: str) -> None:
        declared = tuple(MappingProxyType(dict(s)) for s in sensors.get("robots", {}).get(name, ()))
        entries[name] = RobotEntry(name, urdf, pkgs, ff, desc, src, declared)

    for name, (rel, ff, desc) in _LOADER_NAMES.items():
        add(name, erd / rel, erd_pkg, ff, desc, ERD)
    for name, (rel, ff, desc) in _OWN_ROBOTS.items():
        add(name, own / rel, erd_pkg + (own,), ff, desc, KINECHAIN)

    claimed = {e.urdf for e in entries.values()}
    for urdf in sorted(erd.glob("**/*.urdf")):
        if urdf in claimed:
            continue
        rel = urdf.relative_to(erd)
        name = _rule_name(rel)
        if name in entries:
            name = f"{_package_name(rel)}_{name}"
        desc = f"{ERD} {rel.parts[0]}: {urdf.name}"
        add(name, urdf, erd_pkg, False, desc, ERD)
    return MappingProxyType(dict(sorted(entries.items())))


def get_entry(name: str) -> RobotEntry:
    """The registry entry ``name``; :class:`RobotNotFoundError` suggests the nearest names."""
    reg = registry()
    try:
        return reg[name]
    except KeyError:
        raise RobotNotFoundError(
            unknown_name_message("robot", name, "the kinechain registry", list(reg))
            + "; or give a URDF file path"
        ) from None
