"""A mutation campaign over every layer of kinechain: do the tests catch bugs?

    python benchmarks/mutation_campaign.py                 # every mutant, ~10-20 min
    python benchmarks/mutation_campaign.py --only G1,S6a   # a few
    python benchmarks/mutation_campaign.py --list          # the mutants, snippets checked

Each :class:`Mutant` is one deliberate one-line bug (an off-by-one, a dropped term, a
flipped sign, a wrong index, a removed check, the neutral configuration instead of the
requested one, ...): ``old`` is an exact snippet that occurs exactly once in ``file``,
``new`` what it becomes. The committed ``HEAD`` is checked out into a temporary git
worktree (``git worktree add --detach``, removed at the end), so uncommitted edits in the
working tree never leak in. For each mutant the snippet is replaced there, the mutant's
narrowest test files run with ``python -m pytest -x -q -p no:cacheprovider`` (cwd and
``PYTHONPATH`` the worktree: the mutated copy is what is imported, verified once by
printing ``kinechain.__file__`` from that environment), and the file is restored. A
non-zero exit kills the mutant (the first failing test id is recorded); a timeout
(``--timeout``, 300 s by default) counts as killed and says so. Before the mutants, the
tests of the selection run once on the unmutated copy (``--no-baseline`` skips it): a
test that fails without a mutant would make every kill meaningless.

The table (id, layer, what, outcome, killing test) goes to stdout and JSON to ``--out``
(default ``mutation-out/summary.json``). A mutant marked ``equivalent=True`` carries the
reason it cannot be killed (its behaviour is the original's) in ``note``.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]

#: Wall-clock limit of one mutant's test run [s]; past it the mutant counts as killed.
DEFAULT_TIMEOUT_S = 300


@dataclass(frozen=True)
class Mutant:
    """One deliberate bug: ``old`` (exactly once in ``file``) becomes ``new``."""

    id: str
    layer: str
    file: str
    old: str
    new: str
    tests: tuple[str, ...]
    what: str
    equivalent: bool = False
    note: str = ""


# fmt: off
MUTANTS: tuple[Mutant, ...] = (
    # ------------------------------------------------------------------ ground
    Mutant("G1", "ground/transform", "kinechain/transform.py",
           "m[:3, 3] = -(Rt @ self._m[:3, 3])", "m[:3, 3] = -(self._m[:3, 3])",
           ("tests/test_transform.py",), "inverse drops R^T from the translation"),
    Mutant("G2", "ground/transform", "kinechain/transform.py",
           "            if self.from_frame != other.to_frame:\n",
           "            if False:\n",
           ("tests/test_transform.py",), "T_A_B @ T_C_D composes without the frame check"),
    Mutant("G3", "ground/rotation", "kinechain/rotation.py",
           "[-sp, cp * sr, cp * cr],", "[sp, cp * sr, cp * cr],",
           ("tests/test_transform.py",), "rpy matrix: flipped sign of R[2, 0]"),
    Mutant("G4", "ground/rotation", "kinechain/rotation.py",
           "U[..., :, 2] *= np.sign(np.linalg.det(U @ Vt))[..., None]",
           "U[..., :, 2] *= 1.0",
           ("tests/test_transform.py", "tests/test_rotation_mutants.py"),
           "re-projection may return a reflection (det -1)"),
    Mutant("G5", "ground/rotation", "kinechain/rotation.py",
           "return 0.0, pitch, _half_open(combined)",
           "return 0.0, pitch, _half_open(-combined)",
           ("tests/test_transform.py", "tests/test_rpy.py"),
           "rpy at gimbal lock: yaw of the wrong sign"),
    Mutant("G6", "ground/rotation", "kinechain/rotation.py",
           "    if w < 0.0:\n        n = -n\n", "    if False:\n        n = -n\n",
           ("tests/test_transform.py", "tests/test_rotation_mutants.py"),
           "quaternion_xyzw no longer fixes w >= 0"),
    Mutant("G7", "ground/composition", "kinechain/composition.py",
           "    return _guard_drift(out)\n", "    return out\n",
           ("tests/test_transform.py",), "compose skips the final drift re-projection"),
    # -------------------------------------------------------------------- urdf
    Mutant("U1", "urdf", "kinechain/urdf/joints.py",
           'offset = ctx.number(mimic_node, "offset", what, 0.0)', "offset = 0.0",
           ("tests/urdf/test_urdf.py",), "<mimic offset> is ignored when read"),
    Mutant("U2", "urdf", "kinechain/urdf/tree.py",
           "        if j.parent == j.child:\n", "        if False:\n",
           ("tests/urdf/test_urdf.py",), "a joint whose parent is its child is accepted"),
    Mutant("U3", "urdf", "kinechain/urdf/joints.py",
           "if lo > hi and ctx.version >= (1, 2):", "if lo > hi and ctx.version > (1, 2):",
           ("tests/urdf/test_urdf.py", "tests/urdf/test_urdf_lenient.py"),
           "URDF 1.2 lower > upper: off-by-one on the version"),
    Mutant("U4", "urdf", "kinechain/urdf/tree.py",
           "        if state.get(link) == 1:  # came back onto the current walk\n",
           "        if state.get(link) == 2:  # came back onto the current walk\n",
           ("tests/urdf/test_urdf.py",), "cycle detection tests the wrong walk state"),
    Mutant("U5", "urdf", "kinechain/urdf/tree.py",
           "offset += multiplier * p.mimic.offset", "offset += p.mimic.offset",
           ("tests/urdf/test_urdf.py",),
           "mimic-chain refusal suggests an offset without the multiplier"),
    # ------------------------------------------------------------------- robot
    Mutant("R1", "robot/configuration", "kinechain/layout/configuration.py",
           "A[s.idx_q, s.column], b[s.idx_q] = s.multiplier, s.offset",
           "A[s.idx_q, s.column], b[s.idx_q] = s.multiplier, 0.0",
           ("tests/robot/test_mimic_oracle.py",),
           "robot.q (Pinocchio's reference path) drops the mimic offset"),
    Mutant("R2", "robot/configuration", "kinechain/layout/configuration.py",
           "C.append(row), c.append(s.offset), cq.append(s.idx_q)",
           "C.append(row), c.append(0.0), cq.append(s.idx_q)",
           ("tests/robot/test_mimic_oracle.py",),
           "a continuous (wrapping) mimic joint drops its offset"),
    Mutant("R3", "robot/layout", "kinechain/layout/robot_layout.py",
           "(m.joint, float(m.multiplier), float(m.offset)) if m else (j.name, 1.0, 0.0)",
           "(m.joint, float(m.multiplier), 0.0) if m else (j.name, 1.0, 0.0)",
           ("tests/layout/test_layout.py", "tests/robot/test_mimic_oracle.py"),
           "the layout's JointSlot loses the mimic offset (every path)"),
    Mutant("R4", "robot/layout", "kinechain/layout/robot_layout.py",
           "upper=math.inf if j.upper is None or unlimited else float(j.upper),",
           "upper=math.inf if j.upper is None or unlimited else float(j.lower),",
           ("tests/layout/test_layout.py", "tests/robot/test_model.py"),
           "the layout's upper limit is the lower one"),
    Mutant("R5", "robot/configuration", "kinechain/layout/limits.py",
           "            if not lo_k <= x <= hi_k:\n", "            if not lo_k <= x:\n",
           ("tests/robot/test_model.py",), "values above the upper limit are accepted"),
    Mutant("R6", "kernels/single", "kinechain/batch/kernels_small.py",
           "out[4 * r + c] = a[r] * b[c] + a[4 + r] * b[4 + c] + a[8 + r] * b[8 + c]",
           "out[4 * r + c] = a[4 * r] * b[c] + a[4 * r + 1] * b[4 + c] + a[4 * r + 2] * b[8 + c]",
           ("tests/robot/test_chain.py", "tests/robot/test_mimic_oracle.py"),
           "transform(target, source): R_base_target @ R_base_source, no inverse (the kernel)"),
    Mutant("R6b", "robot/model", "kinechain/robot/model.py",
           "            R = P[kt, :3, :3].T\n",
           "            R = P[kt, :3, :3]\n",
           ("tests/robot/test_model.py",),
           "transform with a base pose (the validated path) forgets the inverse"),
    Mutant("R7", "layout/reference", "kinechain/layout/reference.py",
           "R = poses[ke, :3, :3].T @ poses[k, :3, :3]  # R_out_frame",
           "R = poses[k, :3, :3].T @ poses[ke, :3, :3]  # R_out_frame",
           ("tests/batch/test_single_kernels.py",),
           "the Pinocchio reference Jacobian (expressed_in=...) rotates the wrong way"),
    Mutant("R8", "robot/jacobian", "kinechain/robot/jacobian.py",
           "return self._R_base(to_frame).T @ self._R_base(from_frame)",
           "return self._R_base(from_frame).T @ self._R_base(to_frame)",
           ("tests/robot/test_jacobian.py",), "Jacobian.to(frame) uses R_from_to"),
    Mutant("R9", "robot/state", "kinechain/robot/state.py",
           "inv[:, :3, 3:] = -np.matmul(Rt, matrices[:, :3, 3:])",
           "inv[:, :3, 3:] = -matrices[:, :3, 3:]",
           ("tests/robot/test_state.py",), "RobotState.transform: inverse without R^T"),
    Mutant("R10", "robot/registry", "kinechain/robot/registry.py",
           'declared = sensors.get("robots", {}).get(d.name, ())', "declared = ()",
           ("tests/robot/test_robots.py", "tests/robot/test_loading.py",
            "tests/robot/test_registry_mutants.py"),
           "registry entries lose their declared sensors (robots/sensors.json)"),
    # ------------------------------------------------------------------- batch
    Mutant("B1", "batch/plan", "kinechain/batch/plan.py",
           "a.column[s], a.mul[s], a.off[s] = js.column, js.multiplier, js.offset",
           "a.column[s], a.mul[s], a.off[s] = js.column, js.multiplier, 0.0",
           ("tests/batch/test_batch.py",), "the batch plan drops the mimic offset"),
    Mutant("B2", "batch/numpy_backend", "kinechain/batch/numpy_backend.py",
           "C[3] += C[k - PX] * vals[vrow]", "C[3] -= C[k - PX] * vals[vrow]",
           ("tests/batch/test_batch.py",), "numpy backend: prismatic joints move backwards"),
    Mutant("B3", "batch/numpy_backend", "kinechain/batch/numpy_backend.py",
           "vals = vals * prog.mul + prog.off", "vals = vals * prog.mul",
           ("tests/batch/test_batch.py",), "numpy backend drops the mimic offset"),
    Mutant("B4", "batch/numpy_backend", "kinechain/batch/numpy_backend.py",
           "B = base[i0 : i0 + n].reshape(n, 3, 4).transpose(2, 1, 0)",
           "B = base[0:n].reshape(n, 3, 4).transpose(2, 1, 0)",
           ("tests/batch/test_batch.py",),
           "numpy backend: every chunk takes the first chunk's base poses"),
    Mutant("B5", "batch/checks", "kinechain/batch/checks.py",
           "        bad = (A < lo) | (A > hi)\n", "        bad = A < lo\n",
           ("tests/batch/test_batch.py",), "fk_batch accepts values above the upper limit"),
    Mutant("B6", "batch/checks", "kinechain/batch/checks.py",
           "bad = (err > ORTHOGONALITY_TOLERANCE) | ~(det > 0.0)",
           "bad = err > ORTHOGONALITY_TOLERANCE",
           ("tests/batch/test_batch.py", "tests/batch/test_batch_mutants.py"),
           "a reflected base pose (det -1) is accepted"),
    # ----------------------------------------------------------------- sensing
    Mutant("S1", "camera/cameras", "kinechain/camera/cameras.py",
           "self.fx * xd + self.skew * yd + self.cx, self.fy * yd + self.cy",
           "self.fx * xd + self.cx, self.fy * yd + self.cy",
           ("tests/camera/test_cameras.py",), "project drops the skew term"),
    Mutant("S2", "camera/lens", "kinechain/camera/lens_brown_conrady.py",
           "xd = x * rad + 2.0 * p1 * xy + p2 * (r2 + 2.0 * x * x)",
           "xd = x * rad + 2.0 * p1 * xy + p2 * (r2 + x * x)",
           ("tests/camera/test_cameras.py",), "plumb_bob tangential term: 2x^2 becomes x^2"),
    Mutant("S3", "camera/lens", "kinechain/camera/lens_equidistant.py",
           "thd = th * (1.0 + t * (k1 + t * (k2 + t * (k3 + t * k4))))",
           "thd = th * (1.0 + t * (k1 + t * (k2 + t * k3)))",
           ("tests/camera/test_cameras.py",), "equidistant (fisheye) model drops k4"),
    Mutant("S4", "camera/undistort", "kinechain/camera/undistort.py",
           "    while st[0] > tol and n < max_steps:\n", "    while st[0] > tol and n < 1:\n",
           ("tests/camera/test_cameras.py",), "undistortion stops after one Newton step"),
    Mutant("S5", "sensing/states", "kinechain/sensing/states.py",
           "self.robot, self.Q, frames=frames, base_poses=self.base_poses,",
           "self.robot, self.Q, frames=frames, base_poses=None,",
           ("tests/sensing/test_covariance_frames.py", "tests/sensing/test_states.py"),
           "per-row states ignore their base poses"),
    Mutant("S6a", "sensing/roundtrip", "kinechain/sensing/roundtrip.py",
           "q = np.matmul(bc, ones, out=sq[:m])\n        best, best_row, nonfinite = _fold(q, s,",
           "q = np.matmul(bc, ones, out=sq[:m])\n        best, best_row, nonfinite = _fold(q[:1], s,",
           ("tests/sensing/test_sensors.py",),
           "epsilon from the block's first row, not the worst (one transform)"),
    Mutant("S6b", "sensing/roundtrip", "kinechain/sensing/roundtrip.py",
           'q = np.einsum("ni,ni->n", bc, bc)\n        best, best_row, nonfinite = _fold(q, s,',
           'q = np.einsum("ni,ni->n", bc, bc)\n        best, best_row, nonfinite = _fold(q[:1], s,',
           ("tests/sensing/test_sensors.py", "tests/sensing/test_roundtrip_mutants.py"),
           "epsilon from the block's first row, not the worst (per-row transforms)"),
    Mutant("S7", "sensing/roundtrip", "kinechain/sensing/roundtrip.py",
           "trusted = eps <= ROUND_TRIP_TOLERANCE_M", "trusted = True",
           ("tests/sensing/test_sensors.py",), "the round-trip gate always trusts"),
    Mutant("S8", "sensing/timebuffer", "kinechain/sensing/timebuffer.py",
           "if len(s) and (s.min() < lo or s.max() > hi):", "if len(s) and s.min() < lo:",
           ("tests/sensing/test_timebuffer.py",), "lookups extrapolate into the future"),
    Mutant("S9", "sensing/samples", "kinechain/sensing/samples.py",
           "vals[:, ct] = v0[:, ct] + ac * wrap(v1[:, ct] - v0[:, ct])",
           "vals[:, ct] = v0[:, ct] + ac * (v1[:, ct] - v0[:, ct])",
           ("tests/sensing/test_timebuffer.py",),
           "continuous joints interpolated the long way round"),
    Mutant("S10", "sensing/samples", "kinechain/sensing/samples.py",
           "out[:, :3, 3] = (1.0 - a[:, None]) * B0[:, :3, 3] + a[:, None] * B1[:, :3, 3]",
           "out[:, :3, 3] = B0[:, :3, 3]",
           ("tests/sensing/test_timebuffer.py",), "base-pose translations not interpolated"),
    Mutant("S11", "sensing/propagation", "kinechain/sensing/propagation.py",
           "            C = R @ C @ R.T\n", "            C = C\n",
           ("tests/sensing/test_covariance_frames.py",),
           "covariance in an outer frame not rotated"),
    Mutant("S12", "sensing/states", "kinechain/sensing/states.py",
           "            st = self.buffer.at(float(t))\n",
           "            st = self.buffer.at(float(uniq[0]))\n",
           ("tests/sensing/test_covariance_frames.py",),
           "stamped covariance uses the first stamp for every point"),
    Mutant("S13", "sensing/covariance", "kinechain/sensing/covariance.py",
           "return J_s - Ad @ J_t, T_t_s", "return J_s, T_t_s",
           ("tests/sensing/test_covariance.py",),
           "relative Jacobian drops the target's motion"),
    Mutant("S14", "sensing/covariance", "kinechain/sensing/covariance.py",
           "G[:, :, 3:] = -R @ skew(p)", "G[:, :, 3:] = R @ skew(p)",
           ("tests/sensing/test_covariance.py",),
           "extrinsic rotation noise enters with a flipped sign"),
    Mutant("S15", "sensing/covariance", "kinechain/sensing/covariance.py",
           "base_pose = state.base_pose if state.outer_frame is None else None",
           "base_pose = None",
           ("tests/sensing/test_covariance_frames.py",),
           "covariance of a floating base ignores base_pose"),
    # ------------------------------------------------------------------ verify
    Mutant("V1", "verify/oracle", "kinechain/verify/oracle_values.py",
           "value = mimic.multiplier * value + mimic.offset", "value = mimic.multiplier * value",
           ("tests/verify/test_oracle.py",), "the oracle drops the mimic offset"),
    Mutant("V2", "verify/oracle", "kinechain/verify/oracle_geometry.py",
           "return homogeneous(np.eye(3), distance * np.asarray(axis, dtype=float))",
           "return homogeneous(np.eye(3), -distance * np.asarray(axis, dtype=float))",
           ("tests/verify/test_oracle.py",), "oracle prismatic joints move backwards"),
    Mutant("V3", "verify/oracle", "kinechain/verify/oracle.py",
           "T_root_joint = T_root_parent @ origin_matrix(joint.xyz, joint.rpy)",
           "T_root_joint = origin_matrix(joint.xyz, joint.rpy) @ T_root_parent",
           ("tests/verify/test_oracle.py",), "oracle composes the origin on the wrong side"),
    Mutant("V4", "verify/check", "kinechain/verify/tally.py",
           "self.translation[k] = max(self.translation[k], te)",
           "self.translation[k] = te",
           ("tests/verify/test_check.py",), "check keeps the last error, not the worst"),
    Mutant("V5", "verify/check", "kinechain/verify/tally.py",
           "if t_err[k] > CHECK_TRANSLATION_TOLERANCE_M or r_err[k] > "
           "CHECK_ROTATION_TOLERANCE_RAD",
           "if t_err[k] > CHECK_TRANSLATION_TOLERANCE_M and r_err[k] > "
           "CHECK_ROTATION_TOLERANCE_RAD",
           ("tests/verify/test_check.py",),
           "a link fails only when both its errors are too large"),
    Mutant("V6", "verify/drift", "kinechain/verify/drift.py",
           "if cadence is not None and i % cadence == 0:",
           "if cadence is not None and i % cadence == 1:",
           ("tests/verify/test_drift.py",), "drift lab re-projects off the cadence"),
    # --------------------------------------------------------------- snapshots
    Mutant("P1", "snapshots/placement", "kinechain/snapshots/page.py",
           "q = robot.q(poses, check_limits=False)",
           "q = robot.q(0 * values, check_limits=False)",
           ("tests/snapshots/test_snapshot_features.py",),
           "meshes drawn at the neutral configuration"),
    Mutant("P2", "snapshots/containment", "kinechain/urdf/mesh_paths.py",
           "    if not any(is_under(real, r) for r in allowed):\n", "    if False:\n",
           ("tests/snapshots/test_snapshot_safety.py",),
           "a mesh outside its package roots is embedded"),
    Mutant("P3", "snapshots/containment", "kinechain/urdf/mesh_paths.py",
           "    real = os.path.realpath(path)\n    allowed",
           "    real = os.path.abspath(path)\n    allowed",
           ("tests/snapshots/test_snapshot_safety.py",),
           "a symlink out of the package is not followed before the check"),
    Mutant("P4", "snapshots/writing", "kinechain/snapshots/writing.py",
           "    if not target.parent.is_dir():\n", "    if False:\n",
           ("tests/snapshots/test_snapshot_safety.py",),
           "a missing output directory is not an OutputPathError"),
    # ----------------------------------------------------------------- records
    Mutant("D1", "records/dataset", "kinechain/dataset/poses.py",
           'POSE_FIELDS = ("x", "y", "z", "qx", "qy", "qz", "qw")',
           'POSE_FIELDS = ("x", "y", "z", "qw", "qx", "qy", "qz")',
           ("tests/dataset/test_dataset.py",),
           "pose columns: the (x, y, z, w) quaternion labelled w first"),
    Mutant("D2", "records/dataset", "kinechain/dataset/detections.py",
           "back += np.take(tinv, index, axis=0)", "back -= np.take(tinv, index, axis=0)",
           ("tests/dataset/test_dataset.py",), "per-row round-trip error of the wrong inverse"),
    Mutant("D3", "records/dataset", "kinechain/dataset/detections.py",
           "(e, np.flatnonzero(det_ep == e), states[st_ep == e])",
           "(e, np.flatnonzero(det_ep == e), states)",
           ("tests/dataset/test_dataset.py",), "episodes share one buffer (interpolated across)"),
    Mutant("L1", "records/logs", "kinechain/logs/mcap_reading.py",
           "float(header.stamp.nanosec) * 1e-9", "float(header.stamp.nanosec) * 1e-6",
           ("tests/logs/test_logs.py",), "ROS stamps: nanoseconds read as microseconds"),
    Mutant("L2", "records/logs", "kinechain/logs/mcap_reading.py",
           "        by_stamp[t] = current.copy()\n", "        by_stamp[t] = current\n",
           ("tests/logs/test_logs.py",), "joint samples alias one array (all the last one)"),
    # ------------------------------------------------------------------- faces
    Mutant("F1", "faces/cli", "kinechain/cli/commands_verify.py",
           "    print(summary)\n    return EXIT_OK if passed else EXIT_FAILED",
           "    print(summary)\n    return EXIT_OK",
           ("tests/verify/test_check.py", "tests/cli/test_cli.py"),
           "kinechain check exits 0 on a failure"),
    Mutant("F2", "faces/cli", "kinechain/cli/commands_verify.py",
           '            out["ik"] = [r.to_dict() for r in args.ik_reports]\n        print_json(out)\n        return EXIT_OK if passed else EXIT_FAILED',
           '            out["ik"] = [r.to_dict() for r in args.ik_reports]\n        print_json(out)\n        return EXIT_OK',
           ("tests/verify/test_check.py", "tests/cli/test_cli.py"),
           "kinechain check --json exits 0 on a failure"),
    Mutant("F3", "faces/cli", "kinechain/cli/__init__.py",
           "# type: ignore[arg-type]\n    return EXIT_USAGE",
           "# type: ignore[arg-type]\n    return EXIT_FAILED",
           ("tests/cli/test_cli.py",), "user errors exit 1 instead of 2"),
    Mutant("F4", "faces/cli", "kinechain/cli/__init__.py",
           "            return EXIT_BROKEN_PIPE\n", "            return EXIT_USAGE\n",
           ("tests/cli/test_cli_errors.py",), "a closed stdout exits 2 instead of 141"),
    Mutant("F5", "faces/messages", "kinechain/cli/errors.py",
           'r"--\\1-sigma", _ANY', 'r"\\1_sigma", _ANY',
           ("tests/cli/test_cli_errors.py", "tests/cli/test_cli_resolve.py",
            "tests/cli/test_cli_mutants.py"),
           "messages name joint_sigma= instead of the --joint-sigma flag"),
    Mutant("F6", "faces/cli", "kinechain/cli/commands_data.py",
           "return EXIT_FAILED if untrusted else EXIT_OK", "return EXIT_OK",
           ("tests/logs/test_logs.py", "tests/cli/test_cli_mutants.py"),
           "kinechain log resolve exits 0 with untrusted detections"),
    # -------------------------------------- kinds an outside campaign found surviving
    Mutant("G8", "ground/transform", "kinechain/transform.py",
           "return float(np.max(np.linalg.norm(np.atleast_2d(back - p), axis=1)))",
           "return float(np.linalg.norm(np.atleast_2d(back - p), axis=1)[0])",
           ("tests/test_transform.py",), "Transform.round_trip_error of the first point, not the worst"),
    Mutant("G9", "ground/rotation", "kinechain/rotation.py",
           "    roll = yaw - combined if up else combined - yaw\n",
           "    roll = math.atan2(float(R[2, 1]), float(R[2, 2]))\n",
           ("tests/test_transform.py", "tests/test_rpy.py"),
           "rpy: roll from r21, r22 (ill-conditioned near gimbal lock)"),
    Mutant("G10", "ground/rotation", "kinechain/rotation.py",
           "return wrapped + 2.0 * math.pi if wrapped <= -math.pi else wrapped",
           "return wrapped",
           ("tests/test_transform.py", "tests/test_rpy.py"),
           "rpy: a half turn comes back as -pi, outside (-pi, pi]"),
    Mutant("U6", "urdf/srdf", "kinechain/urdf/srdf_states.py",
           "and len(unknown) > MOSTLY_UNKNOWN_FRACTION * len(values)",
           "and len(unknown) > len(values)",
           ("tests/urdf/test_srdf.py", "tests/urdf/test_srdf_pairing.py"),
           "an SRDF state naming mostly another robot's joints is kept"),
    Mutant("U7", "urdf/srdf", "kinechain/loading.py",
           "if read.group_states and not urdf_named_configurations(read, urdf, planar)[0]:",
           "if False:",
           ("tests/urdf/test_srdf_pairing.py", "tests/robot/test_loading.py"),
           "an SRDF found by file name is paired though none of its states fits"),
    Mutant("U8", "urdf/mimic", "kinechain/urdf/tree.py",
           "reach = max(abs(m * leader.lower + o), abs(m * leader.upper + o))",
           "reach = abs(m * leader.lower + o)",
           ("tests/urdf/test_urdf_numbers_mimic_reach.py", "tests/urdf/test_urdf_campaign.py"),
           "mimic bound: only the leader's lower limit is checked"),
    Mutant("X1", "urdf/xacro", "kinechain/urdf/xacro_files.py",
           'return "true" if value else "false"', "return str(value)",
           ("tests/urdf/test_xacro_loading.py",), 'a boolean xacro argument passed as "True"'),
    Mutant("X2", "urdf/xacro", "kinechain/urdf/xacro_child.py",
           "os.path.commonpath([real, d]) == d", "real.startswith(d)",
           ("tests/urdf/test_xacro_bounds.py",), "xacro reads contained by string prefix"),
    Mutant("X3", "urdf/xacro", "kinechain/urdf/xacro_child.py",
           "    os.environ.clear()\n", "",
           ("tests/urdf/test_xacro_bounds.py",), "the caller's environment reaches $(env)"),
    Mutant("X4", "urdf/xacro", "kinechain/urdf/xacro_child.py",
           'for name in ("type", "vars"):', "for name in ():",
           ("tests/urdf/test_xacro_bounds.py",), "python.type / python.vars left in ${...}"),
    Mutant("X5", "loading/xacro", "kinechain/loading.py",
           "    if sign is not None:", "    if False:",
           ("tests/urdf/test_xacro_loading.py",), "a xacro file named .urdf loads as a robot"),
    Mutant("X6", "urdf/xacro", "kinechain/urdf/xacro_child.py",
           "    if name is not None:\n        hint", "    if False:\n        hint",
           ("tests/urdf/test_xacro_bounds.py",),
           "expressions reaching frames / nested double underscores evaluated (os reached)"),
    Mutant("X7", "urdf/xacro", "kinechain/urdf/xacro_run.py",
           "if not isinstance(report, dict) or proc.returncode != 0:",
           "if not isinstance(report, dict):",
           ("tests/urdf/test_xacro_bounds.py",), "a child's text cut by the output bound returned"),
    # ----------------------------------------------------------- solvers (ik)
    Mutant("IK1", "solvers/lm", "kinechain/ik/lm.py",
           "    return min(max(x, lo), hi)\n", "    return x\n",
           ("tests/ik/test_ik_hand_derived.py", "tests/ik/test_ik_robots.py"),
           "ik no longer clamps a trial value into the joint's limits"),
    Mutant("IK2", "solvers/lm", "kinechain/ik/lm.py",
           "return x - 2.0 * math.pi * math.floor((x + math.pi) / (2.0 * math.pi))",
           "return x",
           ("tests/ik/test_ik_hand_derived.py", "tests/ik/test_ik_robots.py"),
           "ik returns continuous joints unwrapped (beyond one turn)"),
    Mutant("IK3", "solvers/confirm", "kinechain/ik/confirm.py",
           "return math.sqrt(dx * dx + dy * dy + dz * dz), math.atan2(s, c)",
           "return math.sqrt(dx * dx + dy * dy + dz * dz), math.atan2(s, c) / 2.0",
           ("tests/ik/test_ik_hand_derived.py", "tests/ik/test_ik_robots.py",
            "tests/ik/test_ik_confirm.py"),
           "the oracle's check of an ik answer halves its rotation error"),
    Mutant("IK4", "solvers/confirm", "kinechain/ik/confirm.py",
           "        return T @ tail\n", "        return T\n",
           ("tests/ik/test_ik_confirm.py",),
           "the oracle's check of an ik answer drops the fixed joints after the last moving one"),
    # -------------------------------------------------------------------- mjcf
    Mutant("MJ1", "mjcf/bodies", "kinechain/mjcf/bodies.py",
           'offset = axis_rotation(np.array(joint.axis), -joint.ref) if kind == "hinge"',
           'offset = axis_rotation(np.array(joint.axis), joint.ref) if kind == "hinge"',
           ("tests/mjcf/test_mjcf_mujoco.py",),
           "an MJCF hinge's ref turns the body the wrong way"),
    Mutant("MJ2", "mjcf/bodies", "kinechain/mjcf/bodies.py",
           "moving = [b for b in free if inside[id(b)] > 1]",
           "moving = [b for b in free if inside[id(b)] >= 1]",
           ("tests/mjcf/test_mjcf_scenes.py",),
           "a scene's loose objects are taken for robots (the scene is refused)"),
    Mutant("MJ3", "mjcf/bodies", "kinechain/mjcf/bodies.py",
           'left out: it and its subtree take their MuJoCo ids (bodies depth first;\n'
           '    joints, sites and cameras body by body), so later unnamed elements keep their '
           'names."""\n    walk.ids["body"] += 1\n',
           'left out: it and its subtree take their MuJoCo ids (bodies depth first;\n'
           '    joints, sites and cameras body by body), so later unnamed elements keep their '
           'names."""\n',
           ("tests/mjcf/test_mjcf_scenes.py",),
           "a body left out of a scene gives up its MuJoCo id (later unnamed bodies renamed)"),
    Mutant("MJ4", "mjcf/bodies", "kinechain/mjcf/bodies.py",
           'BALL_AXES = (("x", (1.0, 0.0, 0.0)), ("y", (0.0, 1.0, 0.0)), ("z", (0.0, 0.0, 1.0)))',
           'BALL_AXES = (("x", (1.0, 0.0, 0.0)), ("y", (0.0, 0.0, 1.0)), ("z", (0.0, 1.0, 0.0)))',
           ("tests/mjcf/test_mjcf_ball.py",),
           "a ball joint's three angles turn about the axes in the wrong order"),
    Mutant("MJ5", "verify/oracle_mjcf", "kinechain/verify/oracle_mjcf.py",
           "turn = _qmul(turn, _qaxis(axis, values.get(label, 0.0)))",
           "turn = _qmul(_qaxis(axis, values.get(label, 0.0)), turn)",
           ("tests/mjcf/test_mjcf_ball.py",),
           "the MJCF oracle composes a ball joint's angles extrinsically"),
    # ------------------------------------------------------------- calibration
    Mutant("HE1", "calibration/motion", "kinechain/calibration/samples.py",
           "    min_axis_ratio: float = 0.02", "    min_axis_ratio: float = 0.0",
           ("tests/calibration/test_hand_eye.py",),
           "hand-eye calibration answers motions about parallel axes"),
    Mutant("HE2", "calibration/hand_eye", "kinechain/calibration/hand_eye.py",
           "    outliers = scores > limit\n", "    outliers = scores > 1e300 * limit\n",
           ("tests/calibration/test_hand_eye.py", "tests/calibration/test_hand_eye_pixels.py"),
           "hand-eye calibration flags no outlier"),
    # ----------------------------------------------------- loading and camera models
    Mutant("LD1", "loading/formats", "kinechain/loading.py",
           "    return fmt.name.lower(), Reading(*fmt.read(source, xacro_args, package_dirs))",
           '    return "urdf", Reading(*fmt.read(source, xacro_args, package_dirs))',
           ("tests/robot/test_source.py",),
           "robot.source.format says urdf for a xacro file"),
    Mutant("S9", "camera/lens", "kinechain/camera/lens.py",
           "    kernel_id: int = -1\n", "    kernel_id: int = 0\n",
           ("tests/camera/test_lens_models.py",),
           "a registered lens model without a compiled branch runs Brown-Conrady's kernel"),
    Mutant("X8", "urdf/xacro", "kinechain/urdf/xacro_files.py",
           "dict.fromkeys([os.path.dirname(source), os.path.dirname(os.path.realpath(source))])",
           "dict.fromkeys([os.path.dirname(source)])",
           ("tests/urdf/test_xacro_bounds.py",), "a symlinked xacro file refused as reading itself"),
    Mutant("PL5", "robot/configuration", "kinechain/layout/configuration.py",
           "        if both:\n", "        if False:\n",
           ("tests/robot/test_planar_joints.py",),
           "a planar joint given whole and by a coordinate: one silently wins"),
    Mutant("PL6", "urdf/srdf", "kinechain/urdf/srdf_states.py",
           "kept.update(zip(robot.planar.get(joint, ()), numbers))", "pass",
           ("tests/robot/test_planar_joints.py",), "an SRDF state's planar values dropped"),
    Mutant("O5", "loading/sensors", "kinechain/loading.py",
           'else d.get("convention")', "else None",
           ("tests/sensing/test_camera_convention.py",),
           "sensors.json's convention ignored (the worked example's camera warned)"),
    Mutant("O6", "faces/sensors", "kinechain/cli/sensors.py",
           'if flag == "body" and named == "optical":', "if False:",
           ("tests/sensing/test_camera_convention.py",),
           "--camera-convention body turns a link named *_optical_frame again"),
    Mutant("U9", "urdf/attributes", "kinechain/urdf/attributes.py",
           "    if m is not None:\n        raise ctx.error(", "    if False:\n        raise ctx.error(",
           ("tests/urdf/test_urdf_campaign.py",), "names with control characters read"),
    Mutant("T3", "records/writing", "kinechain/dataset/writing.py",
           "                    if not entry.is_file(follow_symlinks=False):\n                        continue",
           "                    pass",
           ("tests/dataset/test_records_temporaries.py",),
           "a directory named like a stale temporary stops the write"),
    Mutant("R11", "robot/configuration", "kinechain/layout/configuration.py",
           "            q[self.cq] = np.cos(a)\n            q[self.cq + 1] = np.sin(a)\n",
           "            q[self.cq] = np.sin(a)\n            q[self.cq + 1] = np.cos(a)\n",
           ("tests/robot/test_model.py",), "continuous joints stored as (sin, cos)"),
    Mutant("S16", "camera/undistort", "kinechain/camera/undistort.py",
           "        x = (u - cx - s * y) / fx\n", "        x = (u - cx) / fx\n",
           ("tests/camera/test_cameras.py", "tests/sensing/test_sensing_campaign.py"),
           "pinhole back-projection ignores the skew"),
    Mutant("S17", "camera/camera_info", "kinechain/camera/camera_info.py",
           'for b in ("binning_x", "binning_y")', 'for b in ("binning_x", "binning_x")',
           ("tests/sensing/test_sensing_campaign.py", "tests/camera/test_cameras.py",
            "tests/camera/test_camera_inputs.py"),
           "camera_info binning_y read as binning_x"),
    Mutant("V7", "verify/oracle", "kinechain/verify/oracle_values.py",
           "    for follower in reversed(chain):\n", "    for follower in chain:\n",
           ("tests/verify/test_oracle.py", "tests/robot/test_mimic_oracle.py"),
           "the oracle unwinds a mimic chain from the wrong end"),
    Mutant("D4", "records/dataset", "kinechain/dataset/states.py",
           'math.pi / 180.0 if degrees and robot.joints[n].type != "prismatic" else 1.0',
           "math.pi / 180.0 if degrees else 1.0",
           ("tests/dataset/test_dataset.py", "tests/dataset/test_records_inputs.py"),
           "degrees=True scales prismatic joints too"),
    Mutant("P5", "snapshots/containment", "kinechain/urdf/mesh_paths.py",
           "        return os.path.commonpath([path, root]) == root\n",
           "        return path.startswith(root)\n",
           ("tests/snapshots/test_snapshot_safety.py",),
           "mesh containment by string prefix (/x/pkg_evil inside /x/pkg)"),
    Mutant("P6", "snapshots/placement", "kinechain/snapshots/stand_ins.py",
           "T = np.asarray(poses[box.link].matrix) @ box.placement",
           "T = box.placement @ np.asarray(poses[box.link].matrix)",
           ("tests/snapshots/test_snapshot_features.py", "tests/snapshots/test_snapshot_safety.py"),
           "a stand-in placed at placement @ T_base_link, not T_base_link @ placement"),
    Mutant("F7", "faces/tour", "kinechain/tour.py",
           "return TOUR_CHECK_FAILED if failed else TOUR_OK", "return TOUR_OK",
           ("tests/cli/test_cli_tour.py", "tests/cli/test_cli.py"),
           "the tour exits 0 after a failed check"),
    Mutant("F8", "faces/tour", "kinechain/tour.py",
           "            return TOUR_STEP_FAILED\n", "            return TOUR_OK\n",
           ("tests/cli/test_cli_tour.py", "tests/cli/test_cli.py"),
           "the tour exits 0 after a step raised"),
    Mutant("R12", "layout/sampling", "kinechain/layout/sampling.py",
           "half = np.where(metres, UNBOUNDED_LENGTH_M, UNBOUNDED_ANGLE)",
           "half = np.where(metres, UNBOUNDED_ANGLE, UNBOUNDED_LENGTH_M)",
           ("tests/robot/test_random_configuration.py",),
           "wide joints sampled over the other unit's window (one turn in m, 2 m in rad)"),
    Mutant("L3", "loading", "kinechain/loading.py",
           "package_dirs=tuple(dict.fromkeys(dirs + here)), srdf=srdf, warnings=warnings,",
           "package_dirs=here, srdf=srdf, warnings=warnings,",
           ("tests/robot/test_load_warnings_packages.py",),
           "a plain URDF's package_dirs are not searched for its meshes"),
    Mutant("E1", "ground/errors", "kinechain/errors.py",
           "warnings.warn(message, KinechainWarning, stacklevel=stacklevel)",
           "warnings.warn(message, UserWarning, stacklevel=stacklevel)",
           ("tests/robot/test_load_warnings_packages.py",),
           "warnings issued as UserWarning, not KinechainWarning"),
    Mutant("E2", "ground/errors", "kinechain/errors.py",
           '"dataset": ("dask", "distributed", "pyarrow"),', '"dataset": ("dask", "distributed"),',
           ("tests/cli/test_cli_extras.py",),
           "a missing pyarrow names the logs extra to a dataset user"),
    Mutant("O1", "camera/optical", "kinechain/camera/optical.py",
           "R_BODY_OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])",
           "R_BODY_OPTICAL = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])",
           ("tests/sensing/test_camera_convention.py",),
           "R_BODY_OPTICAL is R_optical_body (the inverse rotation)"),
    Mutant("O2", "camera/optical", "kinechain/camera/optical.py",
           "out = np.asarray(T_parent_body.matrix) @ M", "out = M @ np.asarray(T_parent_body.matrix)",
           ("tests/sensing/test_camera_convention.py",),
           'convention="body" applies R_BODY_OPTICAL on the parent side'),
    Mutant("O3", "camera/optical", "kinechain/camera/optical.py",
           '    if inferred == "body":\n        raise _refusal(name, parent)\n',
           '    if False:\n        raise _refusal(name, parent)\n',
           ("tests/sensing/test_camera_convention.py",),
           "a camera on a ROS body frame (camera_link) is accepted"),
    Mutant("O4", "camera/optical", "kinechain/camera/optical.py",
           'if outer == "body" and _is(R, R_BODY_OPTICAL):', 'if outer == "body":',
           ("tests/sensing/test_camera_convention.py", "tests/sensing/test_sensing_campaign.py"),
           "any rotation from a body-named parent counts as its optical frame"),
    Mutant("PL1", "robot/planar", "kinechain/layout/planar.py",
           "        back = turn.inverse()\n", "        back = turn\n",
           ("tests/robot/test_planar_joints.py",),
           "a planar joint's children are not re-expressed in its turned frame"),
    Mutant("PL2", "robot/planar", "kinechain/layout/planar.py",
           "J[:, col + 1] = s * vx + c * vy", "J[:, col + 1] = -s * vx + c * vy",
           ("tests/robot/test_planar_joints.py",),
           "planar Jacobian columns turned by the wrong yaw sign"),
    Mutant("PL3", "robot/planar", "kinechain/layout/planar.py",
           "return np.eye(3) if c > 0.0 else np.diag([1.0, -1.0, -1.0])", "return np.eye(3)",
           ("tests/robot/test_planar_joints.py",),
           "a planar joint with normal -z moves in the +z plane's orientation"),
    Mutant("PL4", "verify/oracle", "kinechain/verify/oracle_geometry.py",
           "return homogeneous(rotation_axis_angle(axis, yaw), x * u + y * v)",
           "return homogeneous(rotation_axis_angle(axis, yaw), x * v + y * u)",
           ("tests/robot/test_planar_joints.py", "tests/verify/test_oracle.py"),
           "the oracle's planar joint swaps its in-plane coordinates"),
    Mutant("C1", "camera/camera_info", "kinechain/camera/camera_info.py",
           "if size > MAX_CAMERA_INFO_BYTES or len(data) > MAX_CAMERA_INFO_BYTES:",
           "if False:",
           ("tests/camera/test_camera_info_bounds.py",),
           "a camera_info file over MAX_CAMERA_INFO_BYTES is not refused by its size"),
    Mutant("J1", "snapshots/page", "kinechain/snapshots/html_page.py",
           '_SCRIPT_ESCAPES = str.maketrans({"<": "\\\\u003c", ">": "\\\\u003e", "&": "\\\\u0026"})',
           '_SCRIPT_ESCAPES = str.maketrans({">": "\\\\u003e", "&": "\\\\u0026"})',
           ("tests/snapshots/test_snapshot_names.py",),
           "the page's facts JSON leaves '<' unescaped ('<!--' in a name)"),
    Mutant("W1", "sensing/resolve", "kinechain/sensing/resolve.py",
           '    issue_warnings(extra["warnings"])\n', "",
           ("tests/sensing/test_sensing_warnings.py",),
           "resolve's warnings kept on the result only, not issued"),
    Mutant("K1", "faces/cli", "kinechain/cli/joints.py",
           "    return dict(zip(names, values))\n", "    return dict(zip(names, reversed(values)))\n",
           ("tests/cli/test_cli_joints.py",), "--joints read in reverse joint order"),
    Mutant("T1", "records/writing", "kinechain/dataset/writing.py",
           "if m is None or m.group(1) != host or _alive(int(m.group(2))):",
           "if m is None or m.group(1) != host:",
           ("tests/dataset/test_records_temporaries.py",),
           "a live writer's temporary is removed as stale"),
    Mutant("T2", "records/writing", "kinechain/dataset/writing.py",
           "            os.unlink(tmp)\n", "            pass\n",
           ("tests/dataset/test_records_temporaries.py",),
           "a failed write leaves its temporary behind"),
)
# fmt: on


# ---------------------------------------------------------------- the worktree
def git(*args: str, cwd: Path = REPO) -> str:
    return subprocess.run(
        ["git", *args], cwd=cwd, check=True, capture_output=True, text=True
    ).stdout


def head_text(file: str) -> str:
    """``file`` as committed in HEAD."""
    return git("show", f"HEAD:{file}")


def check_snippets(mutants: list[Mutant]) -> dict[str, str]:
    """``id -> problem`` for every mutant whose ``old`` does not occur exactly once in HEAD."""
    problems = {}
    for m in mutants:
        try:
            n = head_text(m.file).count(m.old)
        except subprocess.CalledProcessError:
            problems[m.id] = f"{m.file} is not in HEAD"
            continue
        if n != 1:
            problems[m.id] = f"snippet occurs {n} times in {m.file}"
        elif m.old == m.new:
            problems[m.id] = "old and new are the same"
    return problems


def environment(tree: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(tree)
    env.pop("PYTEST_ADDOPTS", None)
    return env


def verify_import(tree: Path) -> str:
    """``kinechain.__file__`` as the mutated copy's environment imports it (must be in it)."""
    code = "import kinechain; print(kinechain.__file__)"
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=tree, env=environment(tree),
        capture_output=True, text=True, check=True,
    ).stdout.strip()  # fmt: skip
    if not Path(out).resolve().is_relative_to(tree.resolve()):
        raise SystemExit(f"the worktree's environment imports kinechain from {out}, not {tree}")
    return out


_FAILED = re.compile(r"^(?:FAILED|ERROR) (\S+)", re.M)


def run_tests(
    tree: Path,
    tests: tuple[str, ...],
    timeout: float,
    stop: bool = True,
    deselect: tuple[str, ...] = (),
) -> dict:
    """Run pytest on ``tests`` in ``tree`` (``deselect``: node ids left out):
    ``{rc, seconds, first_failure, failures, timed_out, tail}``."""
    # -n 0: one process (a mutant's few files do not repay starting a worker per core)
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-n", "0", *tests]
    for node in deselect:
        if node.split("::")[0] in tests:
            cmd += ["--deselect", node]
    if stop:
        cmd.insert(3, "-x")
    t0 = time.perf_counter()
    proc = subprocess.Popen(
        cmd, cwd=tree, env=environment(tree), stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT, text=True, start_new_session=True,
    )  # fmt: skip
    try:
        out, _ = proc.communicate(timeout=timeout)
        timed_out = False
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)  # the pytest run and its children only
        out, _ = proc.communicate()
        timed_out = True
    failures = _FAILED.findall(out or "")
    return {
        "rc": proc.returncode,
        "seconds": round(time.perf_counter() - t0, 1),
        "first_failure": failures[0] if failures else None,
        "failures": failures,
        "timed_out": timed_out,
        "tail": "\n".join((out or "").splitlines()[-15:]),
    }


def forget_bytecode(path: Path) -> None:
    """Drop ``path``'s cached bytecode: pyc validation is by whole-second mtime and size."""
    for pyc in path.parent.joinpath("__pycache__").glob(f"{path.stem}.*.pyc"):
        pyc.unlink()


def run_mutant(
    tree: Path, m: Mutant, timeout: float, deselect: tuple[str, ...] = ()
) -> dict[str, Any]:
    path = tree / m.file
    original = path.read_text()
    if original.count(m.old) != 1:
        return {"outcome": "stale", "killer": None, "seconds": 0.0}
    path.write_text(original.replace(m.old, m.new))
    forget_bytecode(path)
    try:
        r = run_tests(tree, m.tests, timeout, deselect=deselect)
    finally:
        path.write_text(original)
        forget_bytecode(path)
    if r["timed_out"]:
        outcome, killer = "killed (timeout)", f"timeout after {timeout:g} s"
    elif r["rc"] == 0:
        outcome, killer = "survived", None
    elif r["rc"] in (1,):
        outcome, killer = "killed", r["first_failure"]
    else:  # 2..5: collection or usage errors also expose the mutant, but say so
        outcome, killer = "killed", r["first_failure"] or f"pytest exit {r['rc']}: {r['tail']}"
    return {"outcome": outcome, "killer": killer, "seconds": r["seconds"], "rc": r["rc"],
            "tail": r["tail"] if outcome == "survived" else ""}  # fmt: skip


# --------------------------------------------------------------------- report
def table(rows: list[dict[str, Any]]) -> str:
    head = ("id", "layer", "what", "outcome", "killing test", "s")
    body = [
        (
            r["id"],
            r["layer"],
            r["what"],
            r["outcome"],
            r.get("killer") or "-",
            f"{r['seconds']:.0f}",
        )
        for r in rows
    ]
    widths = [min(70, max(len(str(x[i])) for x in (head, *body))) for i in range(len(head))]

    def fmt(row: tuple[str, ...]) -> str:
        return "  ".join(str(c)[: widths[i]].ljust(widths[i]) for i, c in enumerate(row))

    return "\n".join([fmt(head), fmt(tuple("-" * w for w in widths)), *map(fmt, body)])


def summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    counted = [r for r in rows if r["outcome"] != "stale" and not r["equivalent"]]
    killed = [r for r in counted if r["outcome"].startswith("killed")]
    return {
        "mutants": len(rows),
        "counted": len(counted),
        "killed": len(killed),
        "survived": [r["id"] for r in counted if r["outcome"] == "survived"],
        "equivalent": [r["id"] for r in rows if r["equivalent"]],
        "stale": [r["id"] for r in rows if r["outcome"] == "stale"],
        "kill_rate": round(len(killed) / len(counted), 4) if counted else None,
    }


# ----------------------------------------------------------------------- main
def select(only: str | None) -> list[Mutant]:
    if not only:
        return list(MUTANTS)
    ids = [s.strip() for s in only.split(",") if s.strip()]
    by_id = {m.id: m for m in MUTANTS}
    unknown = [i for i in ids if i not in by_id]
    if unknown:
        raise SystemExit(f"unknown mutant id(s) {unknown}; --list shows them")
    return [by_id[i] for i in ids]


def list_mutants(mutants: list[Mutant]) -> int:
    problems = check_snippets(mutants)
    for m in mutants:
        flag = f"  !! {problems[m.id]}" if m.id in problems else ""
        eq = "  (equivalent)" if m.equivalent else ""
        print(f"{m.id:5} {m.layer:22} {m.file:38} {m.what}{eq}{flag}")
        print(f"      tests: {' '.join(m.tests)}")
    layers = sorted({m.layer.split("/")[0] for m in mutants})
    print(f"\n{len(mutants)} mutants over {len(layers)} layers ({', '.join(layers)}); "
          f"{len(problems)} with a snippet problem")  # fmt: skip
    return 1 if problems else 0


def campaign(args: argparse.Namespace, mutants: list[Mutant]) -> int:
    problems = check_snippets(mutants)
    for mid, why in problems.items():
        print(f"warning: mutant {mid}: {why} (reported as stale)", file=sys.stderr)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix="kinechain-mutants-"))
    tree = tmp / "tree"
    t_start = time.perf_counter()
    git("worktree", "add", "--detach", str(tree), "HEAD")
    try:
        commit = git("rev-parse", "HEAD", cwd=tree).strip()
        imported = verify_import(tree)
        print(f"worktree {tree} at {commit[:10]}; kinechain imported from {imported}")
        baseline, deselect = None, ()
        if not args.no_baseline:
            union = tuple(dict.fromkeys(t for m in mutants for t in m.tests))
            baseline = run_tests(tree, union, args.timeout * 4, stop=False)
            print(f"baseline (unmutated, {len(union)} test files): rc {baseline['rc']}, "
                  f"{baseline['seconds']:.0f} s")  # fmt: skip
            if baseline["rc"] != 0 and not baseline["failures"]:
                print(baseline["tail"])
                raise SystemExit("the unmutated tests do not run: fix them before judging mutants")
            # a test that fails without any mutant cannot kill one: leave it out, and say so
            deselect = tuple(baseline["failures"])
            for node in deselect:
                print(f"warning: {node} fails on the unmutated HEAD; deselected for every mutant")
        rows = []
        for m in mutants:
            if m.id in problems:
                res: dict[str, Any] = {"outcome": "stale", "killer": None, "seconds": 0.0}
            else:
                res = run_mutant(tree, m, args.timeout, deselect)
            row = {**asdict(m), **res}
            rows.append(row)
            killer = res.get("killer") or ""
            print(f"{m.id:5} {res['outcome']:17} {res['seconds']:6.1f} s  {killer}", flush=True)
    finally:
        git("worktree", "remove", "--force", str(tree))
        shutil.rmtree(tmp, ignore_errors=True)
    elapsed = time.perf_counter() - t_start
    print()
    print(table(rows))
    s = summary(rows)
    print(f"\n{s['killed']}/{s['counted']} killed (kill rate {s['kill_rate']}); survived: "
          f"{s['survived'] or 'none'}; equivalent: {s['equivalent'] or 'none'}; "
          f"stale: {s['stale'] or 'none'}; {elapsed / 60:.1f} min")  # fmt: skip
    report = {"commit": commit, "imported": imported, "seconds": round(elapsed, 1),
              "baseline": baseline, "deselected": list(deselect), "summary": s,
              "mutants": rows}  # fmt: skip
    out.write_text(json.dumps(report, indent=2) + "\n")
    print(f"wrote {out}")
    return 0 if not s["survived"] else 1


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--only", help="comma-separated mutant ids (default: all)")
    p.add_argument("--list", action="store_true", help="list the mutants and check snippets")
    p.add_argument("--out", default="mutation-out/summary.json", help="the JSON report")
    p.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT_S,
                   help="seconds per mutant (a timeout counts as killed)")  # fmt: skip
    p.add_argument("--no-baseline", action="store_true",
                   help="skip the unmutated run of the selected tests")  # fmt: skip
    args = p.parse_args(argv)
    mutants = select(args.only)
    if args.list:
        return list_mutants(mutants)
    return campaign(args, mutants)


if __name__ == "__main__":
    sys.exit(main())
