"""The MJCF corpus peer check: kinechain (and its MJCF oracle) against MuJoCo on every MJCF
file that pip packages ship.

    pip download --no-deps gymnasium dm_control gymnasium-robotics robosuite metaworld -d WHEELS
    PYTHONPATH=. python benchmarks/mjcf_corpus.py --wheels WHEELS [--samples 4] [--json OUT]

The wheels are unpacked (no code runs; only their data files are kept) into a scratch folder;
every ``.xml`` file whose root element is ``<mujoco>`` is a candidate (its includes may read
inside its own package: ``kc.load(path, package_dirs=[package])``). For each: MuJoCo loads
it (``MjModel.from_xml_path``; a file MuJoCo cannot load, such as an include fragment, is
counted and left out), kinechain loads it (``kinechain.load``), and at ``--samples`` random
configurations (hinges and slides in range, or in [-3, 3] when unlimited; a free root at a
random pose; joint-equality followers from MuJoCo's own polynomial) every body, site and
fixed camera of MuJoCo's ``mj_kinematics`` / ``mj_camlight`` is compared with kinechain's
``robot.at(...)`` and with the MJCF oracle (``kinechain.verify.oracle_mjcf``). A file agrees
when every frame is within 1e-9 m and 1e-9 in every rotation entry. Printed: files, MuJoCo
loads, kinechain loads, agreeing, refused by reason, other kinechain errors, the worst error,
the oracle's agreement, and each disagreeing or failing file.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import tempfile
import warnings
import zipfile
from collections import Counter
from pathlib import Path

import mujoco
import numpy as np

import kinechain as kc
from kinechain.errors import MJCFUnsupportedError
from kinechain.verify.oracle_mjcf import parse_mjcf

TOLERANCE = 1e-9
UNLIMITED = (-3.0, 3.0)
FLIP = np.diag([1.0, -1.0, -1.0])
#: Data files kept from a wheel (never code).
KEEP = re.compile(r".*\.(xml|stl|obj|msh|png|ply)$", re.I)


def unpack(wheels: Path, into: Path) -> list[Path]:
    """Unpack each wheel's data files; the ``.xml`` files whose first element is <mujoco>."""
    for wheel in sorted(wheels.glob("*.whl")):
        with zipfile.ZipFile(wheel) as z:
            for name in z.namelist():
                if KEEP.match(name) and ".." not in name:
                    z.extract(name, into / wheel.stem)
    found = []
    for path in sorted(into.rglob("*.xml")):
        head = path.read_bytes()[:4096].decode("utf-8", "replace")
        if re.search(r"^\s*(<\?.*?\?>\s*)?(<!--.*?-->\s*)*<mujoco[\s>/]", head, re.S):
            found.append(path)
    return found


def _name(model, kind: str, i: int) -> str:
    name = getattr(model, kind)(i).name
    return name if name else f"{'camera' if kind == 'cam' else kind}{i}"


def robot_roots(model) -> tuple[set[int], int | None]:
    """MuJoCo's view of which top-level bodies are the robot's, by the rule kinechain
    documents (a lone free body is the robot; loose objects, free bodies without other
    joints, are not; beside a free body with joints, jointless bodies are scenery):
    ``(the robot's top-level body ids, its free root body id or None)``."""
    free = int(mujoco.mjtJoint.mjJNT_FREE)
    tops = [b for b in range(1, model.nbody) if model.body_parentid[b] == 0]
    joints = {t: 0 for t in tops}
    for b in range(1, model.nbody):
        joints[int(model.body_rootid[b])] += int(model.body_jntnum[b])
    is_free = {
        t: model.body_jntnum[t] > 0 and int(model.jnt_type[model.body_jntadr[t]]) == free
        for t in tops
    }
    frees = [t for t in tops if is_free[t]]
    if not frees:
        return set(tops), None
    if len(tops) == 1:
        return set(tops), tops[0]
    moving = [t for t in frees if joints[t] > 1]
    fixed = [t for t in tops if not is_free[t]]
    if not moving and fixed:
        return set(fixed), None
    if len(moving) == 1 and not any(joints[t] for t in fixed):
        return {moving[0]}, moving[0]
    return set(), None  # kinechain refuses it


def _configuration(model, rng, root: int | None):
    """``(qpos, joint values, base pose 4x4 or None)``: random, followers set from eq_data;
    the base pose is the free joint of body ``root`` (None: no free root; loose objects move
    at random too)."""
    qpos = model.qpos0.copy()
    values, base = {}, None
    free, scalar = (
        int(mujoco.mjtJoint.mjJNT_FREE),
        (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)),
    )
    for j in range(model.njnt):
        a = model.jnt_qposadr[j]
        kind = int(model.jnt_type[j])
        if kind == free:
            quat = rng.normal(size=4)
            quat /= np.linalg.norm(quat)
            qpos[a : a + 3], qpos[a + 3 : a + 7] = rng.uniform(-1, 1, 3), quat
            if model.jnt_bodyid[j] != root:  # a loose object's
                continue
            R = np.zeros(9)
            mujoco.mju_quat2Mat(R, quat)
            base = np.eye(4)
            base[:3, :3], base[:3, 3] = R.reshape(3, 3), qpos[a : a + 3]
        elif kind in scalar:
            lo, hi = model.jnt_range[j] if model.jnt_limited[j] else UNLIMITED
            qpos[a] = rng.uniform(lo, hi)
            values[_name(model, "joint", j)] = float(qpos[a])
    followers = [
        (model.eq_obj1id[e], model.eq_obj2id[e], model.eq_data[e])
        for e in range(model.neq)
        if int(model.eq_type[e]) == int(mujoco.mjtEq.mjEQ_JOINT) and model.eq_active0[e]
    ]
    for _ in range(len(followers) + 1):
        for j1, j2, c in followers:
            a1, a2 = model.jnt_qposadr[j1], model.jnt_qposadr[j2]
            qpos[a1] = model.qpos0[a1] + c[0] + c[1] * (qpos[a2] - model.qpos0[a2])
    for j1, _, _ in followers:
        values.pop(_name(model, "joint", j1), None)
    return qpos, values, base


def frame_names(model) -> dict[tuple[str, int], str]:
    """kinechain's frame name of each body, site and camera (kind, id): its own name, unless
    a body (or, for a camera, a site) holds it; then, as for an unnamed one
    (``<kind><id>``), ``_`` appended until free (kinechain.mjcf.bodies' documented rule)."""
    kinds = (("body", model.nbody), ("site", model.nsite), ("cam", model.ncam))
    owner: dict[str, str] = {}
    for kind, n in kinds:
        for i in range(n):
            own = getattr(model, kind)(i).name
            if own and own not in owner:
                owner[own] = kind
    taken = set(owner) | {"world"}
    out = {}
    for kind, n in kinds:
        for i in range(n):
            own = getattr(model, kind)(i).name
            if own and owner[own] == kind:
                out[(kind, i)] = own
                continue
            base = own or f"{'camera' if kind == 'cam' else kind}{i}"
            while base in taken:
                base += "_"
            taken.add(base)
            out[(kind, i)] = base
    return out


def _frames(model, data, world_frames: bool, kept: set[int]):
    """MuJoCo's pose of every frame of the robot: bodies under the top-level bodies
    ``kept``, their sites and fixed cameras, and the world's when ``world_frames``."""

    def ours(b: int) -> bool:
        return (b == 0 and world_frames) or int(model.body_rootid[b]) in kept

    names = frame_names(model)
    out = {}
    for b in range(1, model.nbody):
        if ours(b):
            out[names[("body", b)]] = (data.xpos[b], data.xmat[b].reshape(3, 3))
    for s in range(model.nsite):
        if ours(int(model.site_bodyid[s])):
            out[names[("site", s)]] = (data.site_xpos[s], data.site_xmat[s].reshape(3, 3))
    for c in range(model.ncam):
        if int(model.cam_mode[c]) == 0 and ours(int(model.cam_bodyid[c])):
            out[names[("cam", c)]] = (data.cam_xpos[c], data.cam_xmat[c].reshape(3, 3) @ FLIP)
    return out


def compare(path: Path, model, samples: int, rng, root: Path) -> tuple[float, float, int, int]:
    """Worst error of kinechain and of the oracle over every frame of the robot; frames
    compared; top-level bodies left out. Includes may read inside ``root``, the package the
    file came with. A frame of the robot that kinechain or the oracle lacks is a KeyError."""
    data = mujoco.MjData(model)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = kc.load(path, package_dirs=[root])
    tree = parse_mjcf(path, (root,))
    floating = robot.layout.floating_base
    kept, free_root = robot_roots(model)
    tops = sum(1 for b in range(1, model.nbody) if model.body_parentid[b] == 0)
    worst_robot = worst_oracle = 0.0
    count = 0
    for _ in range(samples):
        qpos, values, base = _configuration(model, rng, free_root)
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        mujoco.mj_camlight(model, data)
        pose = None
        if base is not None and floating:
            pose = kc.Transform.from_matrix(
                base, to_frame="world", from_frame=robot.source.urdf.root
            )
        state = robot.at(values, base_pose=pose, check_limits=False)
        oracle = tree.forward_kinematics(values, root_pose=base)
        frames = _frames(model, data, base is None, kept)
        count = len(frames)
        everything = _frames(model, data, True, set(range(model.nbody)))
        extra = (set(everything) - set(frames) - {"world"}) & set(robot.frame_names)
        if extra:  # a body left out in MuJoCo's view, kept by kinechain
            raise KeyError(f"frames not of MuJoCo's robot: {sorted(extra)[:4]}")
        for name, (p, R) in frames.items():
            T = np.asarray(state[name].matrix)
            worst_robot = max(worst_robot, np.abs(T[:3, 3] - p).max(), np.abs(T[:3, :3] - R).max())
            U = oracle[name]
            worst_oracle = max(
                worst_oracle, np.abs(U[:3, 3] - p).max(), np.abs(U[:3, :3] - R).max()
            )
    return float(worst_robot), float(worst_oracle), count, tops - len(kept)


def reason(exc: Exception) -> str:
    """The kind of refusal: the message after ``FILE:LINE: <element>:``, first clause."""
    text = str(exc)
    m = re.search(r":\d+: <[^>]*>: (.*)", text)
    text = m.group(1) if m else text
    text = re.sub(r'"[^"]*"', '"..."', text)
    return re.split(r"[;(:]", text)[0].strip()[:80]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--wheels", type=Path, required=True, help="folder of downloaded wheels")
    ap.add_argument("--samples", type=int, default=4)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", type=Path, help="write the table and each file's result here")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    rows = []
    with tempfile.TemporaryDirectory() as scratch:
        files = unpack(args.wheels, Path(scratch))
        for path in files:
            rel = str(path.relative_to(scratch))
            try:
                model = mujoco.MjModel.from_xml_path(str(path))
            except Exception:  # noqa: BLE001 - MuJoCo refuses it: not in the corpus
                rows.append({"file": rel, "mujoco": False})
                continue
            row = {"file": rel, "mujoco": True}
            try:
                package = Path(scratch) / Path(rel).parts[0]
                row["robot"], row["oracle"], row["frames"], row["left_out"] = compare(
                    path, model, args.samples, rng, package
                )
            except MJCFUnsupportedError as exc:
                row["refused"] = reason(exc)
            except Exception as exc:  # noqa: BLE001 - counted and listed
                row["error"] = f"{type(exc).__name__}: {reason(exc)}"
            rows.append(row)
    report(rows)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    return 0


def report(rows: list[dict]) -> None:
    loaded = [r for r in rows if r["mujoco"]]
    ok = [r for r in loaded if "robot" in r]
    agree = [r for r in ok if r["robot"] <= TOLERANCE]
    oracle = [r for r in ok if r["oracle"] <= TOLERANCE]
    refused = Counter(r["refused"] for r in loaded if "refused" in r)
    errors = Counter(r["error"] for r in loaded if "error" in r)
    print(
        f"files {len(rows)}; MuJoCo loads {len(loaded)}; kinechain loads {len(ok)}; "
        f"agreeing {len(agree)} (oracle {len(oracle)}); refused {sum(refused.values())}; "
        f"other errors {sum(errors.values())}"
    )
    scenes = [r for r in ok if r.get("left_out")]
    print(
        f"of those loaded, {len(scenes)} scenes with {sum(r['left_out'] for r in scenes)} "
        "top-level bodies left out (loose objects, scenery beside a free robot)"
    )
    if ok:
        worst = max(ok, key=lambda r: r["robot"])
        print(
            f"worst kinechain error {worst['robot']:.2e} ({worst['file']}); worst oracle "
            f"error {max(r['oracle'] for r in ok):.2e}"
        )
    for what, counts in (("refused", refused), ("error", errors)):
        for text, n in counts.most_common():
            print(f"  {what:7s} {n:4d}  {text}")
    for r in ok:
        if r["robot"] > TOLERANCE or r["oracle"] > TOLERANCE:
            print(f"  disagree {r['robot']:.2e} oracle {r['oracle']:.2e}  {r['file']}")
    for r in loaded:
        if "error" in r:
            print(f"  error   {r['file']}: {r['error']}")


if __name__ == "__main__":
    sys.exit(main())
