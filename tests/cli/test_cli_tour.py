"""The tour fails loudly: a step that raises on bad input stops it, one line naming the step,
exit 2; a check that fails (the oracle disagreeing with Pinocchio) lets it finish, then
names the step, exit 1. Both through real inputs: an output that cannot be written, and a
robot whose kilometre-scale offsets put float64 rounding above the oracle's 1e-9 m."""

from __future__ import annotations

from kinechain.cli import main
from kinechain.loading import load
from kinechain.verify.check import check

#: Three revolute joints 1e9 m apart: rounding in two different FK products reaches 1e-7 m.
FAR_ARM = """<robot name="far_arm">
  <link name="base"/><link name="a"/><link name="b"/><link name="c"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 1 0"/>
    <origin xyz="1e9 0 0" rpy="0.3 0.2 0.1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="b"/><child link="c"/><axis xyz="1 0 0"/>
    <origin xyz="1e9 1e9 0" rpy="0.1 0.5 0.7"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>
"""


def test_a_failed_oracle_check_names_its_step_and_exits_1(capsys, tmp_path):
    urdf = tmp_path / "far_arm.urdf"
    urdf.write_text(FAR_ARM)
    report = check(load(str(urdf)), samples=20, seed=0)  # the tour's own check, failing
    assert not report.passed and report.max_translation_error > 1e-9
    assert main(["tour", "--robot", str(urdf), "--out-dir", str(tmp_path / "out")]) == 1
    out = capsys.readouterr()
    assert "-> FAIL (tolerance 1e-9)" in out.out
    assert "5. Snapshot" in out.out and (tmp_path / "out" / "kinechain-tour.html").is_file()
    assert out.err.splitlines() == [
        "kinechain tour: FAILED step 3 (the oracle check): Pinocchio and the oracle disagree "
        f"by up to {report.max_translation_error:.1e} m and {report.max_rotation_error:.1e} rad "
        f"(tolerance 1e-9; `kinechain check {urdf}` names the link)"
    ]


def test_a_step_that_raises_stops_the_tour_naming_the_step_and_exits_2(capsys, tmp_path):
    (tmp_path / "kinechain-tour.html").mkdir()  # the page's path is taken by a directory
    assert main(["tour", "--out-dir", str(tmp_path)]) == 2
    out = capsys.readouterr()
    assert "4. The mug seen by wrist_camera" in out.out and "5. Snapshot" not in out.out
    (line,) = out.err.splitlines()
    assert line.startswith("kinechain tour: error: step 5 (the snapshot page) failed: --out-dir: ")
    assert f'"{tmp_path / "kinechain-tour.html"}" is a directory' in line


def test_run_tour_returns_the_same_codes(capsys, tmp_path):
    from kinechain.tour import TOUR_CHECK_FAILED, TOUR_OK, TOUR_STEP_FAILED, run_tour

    assert (TOUR_OK, TOUR_CHECK_FAILED, TOUR_STEP_FAILED) == (0, 1, 2)
    (tmp_path / "taken" / "kinechain-tour.html").mkdir(parents=True)
    assert run_tour(tmp_path / "taken", "worked_example_arm") == TOUR_STEP_FAILED
    assert run_tour(tmp_path / "free", "worked_example_arm") == TOUR_OK
    capsys.readouterr()
