"""examples/pick_in_mujoco.py: the pick pipeline run in MuJoCo, on fewer grasps.

MuJoCo renders the wrist camera headless (EGL; ``tests/conftest.py`` sets ``MUJOCO_GL`` before
any test imports MuJoCo, ``.ci/run`` installs Mesa's EGL); OpenCV finds the block. Every
expected value is the truth of the simulation or the seed's arithmetic: the block's centre by
MuJoCo (``data.xpos``), the depth of its top face along the optical axis by MuJoCo's camera
pose, the predicted miss ``speed x latency`` = 0.3 m/s x 65 ms along the base's motion, the
mount shift turned into the world by the camera's rotation.
"""

from __future__ import annotations

import importlib.util
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")
cv2 = pytest.importorskip("cv2")

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "pick_in_mujoco.py"
GRASPS = 6
SEED = 7
#: The detected top-face centroid against kinechain's projection of the true centre [px].
PIXEL_TOLERANCE = 1.0
#: The detected depth against MuJoCo's [m].
DEPTH_TOLERANCE = 1e-3
#: Stamped grasps: "within a few millimetres" [m] (median, worst).
STAMPED_MEDIAN, STAMPED_WORST = 2e-3, 5e-3
#: "now" and shifted grasps against their predicted offsets [m].
OFFSET_TOLERANCE = 1.5e-3


def example():
    spec = importlib.util.spec_from_file_location("pick_in_mujoco", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def pick():
    try:  # the one thing allowed to skip: no OpenGL context on this machine
        mujoco.Renderer(mujoco.MjModel.from_xml_string("<mujoco/>"), 8, 8).close()
    except Exception as exc:  # noqa: BLE001 - any failure to make the context
        pytest.skip(f"no headless OpenGL (MUJOCO_GL=egl) here: {type(exc).__name__}: {exc}")
    return example()


@pytest.fixture(scope="module")
def ran(pick):
    return pick.run(GRASPS, SEED)


def test_the_cameras_intrinsics_are_those_of_fovy_and_resolution(ran):
    """fy = fx = (H / 2) / tan(fovy / 2), the principal point the image centre; MuJoCo renders
    images of that size."""
    scene = ran[0]
    cam = scene.robot.sensors["wrist_camera"].intrinsics
    W, H = scene.model.cam_resolution[scene.cam]
    fovy = math.radians(scene.model.cam_fovy[scene.cam])
    assert (cam.width, cam.height) == (W, H) == (320, 240)
    assert cam.fx == cam.fy == pytest.approx(H / 2 / math.tan(fovy / 2), rel=1e-12)
    assert (cam.cx, cam.cy) == ((W - 1) / 2, (H - 1) / 2)


def test_the_block_is_detected_where_kinechain_projects_its_true_top_face(ran):
    """Every image: the top face's centroid within a pixel of the true centre projected
    through kinechain's camera (the loader's intrinsics, FK at the image's stamp), and its
    depth that of MuJoCo's camera pose along the optical axis."""
    _, results, _ = ran
    for g in (g for gs in results.values() for g in gs):
        assert np.linalg.norm(np.array(g.detection.uv) - g.true_uv) <= PIXEL_TOLERANCE, g
        assert abs(g.detection.depth - g.true_depth) <= DEPTH_TOLERANCE, g
        assert g.detection.pixels > 300  # a 4 cm face 0.45 m away: about 26 x 26 px


def test_stamped_lookups_reach_the_block(ran):
    errors = np.array([np.linalg.norm(g.reached - g.block) for g in ran[1]["stamped"]])
    assert len(errors) == GRASPS
    assert np.median(errors) <= STAMPED_MEDIAN and errors.max() <= STAMPED_WORST, errors


def test_now_lookups_miss_by_speed_times_latency_along_the_motion(ran):
    pick = sys.modules["pick_in_mujoco"]
    miss = np.median([g.reached - g.block for g in ran[1]["now"]], axis=0)
    predicted = pick.SPEED * pick.LATENCY
    assert predicted == pytest.approx(0.0195)
    np.testing.assert_allclose(miss, [predicted, 0.0, 0.0], atol=OFFSET_TOLERANCE)


def test_a_shifted_mount_misses_by_the_shift_turned_into_the_world(ran):
    """The camera looks straight down (optical x, y, z = world x, -y, -z at the image), so
    kinechain's mount 8 mm along optical y misplaces the block 8 mm along world -y, at any
    speed and in any grasp."""
    pick = sys.modules["pick_in_mujoco"]
    offsets = np.array([g.reached - g.block for g in ran[1]["shifted_mount"]])
    expected = pick.DOWN @ np.array(pick.MOUNT_SHIFT)
    np.testing.assert_allclose(expected, [0.0, -0.008, 0.0])
    for o in offsets:
        np.testing.assert_allclose(o, expected, atol=OFFSET_TOLERANCE)


def test_at_half_the_speed_now_misses_half_as_far_and_the_mount_as_far(ran):
    """The seed's dilemma: a stale lookup's miss scales with the speed, a mount error does
    not (the same spots, the base at 0.15 m/s)."""
    pick = sys.modules["pick_in_mujoco"]
    scene = ran[0]
    _, slow, _ = pick.run(3, SEED, ("now", "shifted_mount"), diagnose=False, scene=scene,
                          speed=pick.SPEED / 2)  # fmt: skip
    miss = np.median([g.reached - g.block for g in slow["now"]], axis=0)
    np.testing.assert_allclose(miss, [pick.SPEED / 2 * pick.LATENCY, 0, 0], atol=OFFSET_TOLERANCE)
    for g in slow["shifted_mount"]:
        np.testing.assert_allclose(g.reached - g.block, [0, -0.008, 0], atol=OFFSET_TOLERANCE)


def test_the_diagnosis_names_the_stale_lookup_and_the_drifted_mount(ran):
    pick = sys.modules["pick_in_mujoco"]
    d = ran[2]
    assert d["stamped"].verdict == "consistent"
    assert d["now"].verdict == "stale_lookup"
    assert d["now"].fits["stale_lookup"].values["k"] == pytest.approx(1.0, abs=0.05)
    assert d["shifted_mount"].verdict == "drifted_calibration"
    # the model is w_i = o - R_i b: a mount believed s off the true one is b = -s
    b = np.array(d["shifted_mount"].fits["drifted_calibration"].values["b"])
    np.testing.assert_allclose(b, -np.array(pick.MOUNT_SHIFT), atol=OFFSET_TOLERANCE)


def test_the_outputs_table_plot_and_snapshot(ran, tmp_path):
    pick = sys.modules["pick_in_mujoco"]
    scene, results, diagnoses = ran
    text = pick.table(results, diagnoses, 1.0, (320, 240), "llvmpipe")
    for mode, gs in results.items():
        row = next(r for r in text.splitlines() if r.startswith(f"| `{mode}` |"))
        cells = [c.strip() for c in row.strip("|").split("|")]
        e = [g.error_mm for g in gs]
        assert cells[1:4] == [str(GRASPS), f"{np.median(e):.2f}", f"{max(e):.2f}"]
        assert cells[6] == f"`{diagnoses[mode].verdict}`"
    svg = pick.svg(results)
    assert svg.startswith("<svg") and svg.count("<circle") == 3 * GRASPS + 3
    page = tmp_path / "grasp.html"
    pick.snapshot_page(scene, page, results["now"][0])
    assert page.stat().st_size > 10_000 and "tcp" in page.read_text()


def test_the_readme_table_is_the_full_runs():
    """The README's pick table is the rows of ``benchmarks/pick_results.md``, 20 grasps a
    mode or more."""
    measured = (ROOT / "benchmarks" / "pick_results.md").read_text()
    readme = (ROOT / "README.md").read_text().split("## The pick pipeline in MuJoCo")[1]
    rows = re.findall(r"^\| `(\w+)` \| (\d+) \|.*$", measured, re.M)
    assert [m for m, _ in rows] == ["stamped", "now", "shifted_mount"]
    assert all(int(n) >= 20 for _, n in rows)
    for line in measured.splitlines():
        if line.startswith("| `"):
            assert line in readme, line
