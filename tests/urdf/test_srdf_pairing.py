"""Which SRDF states a robot takes: an SRDF path that is a FIFO, a one-number joint given
several numbers, states that name mostly joints of another robot, and an SRDF paired by its
file name that fits none of the robot's joints."""

from __future__ import annotations

import os
import threading
from pathlib import Path

import pytest

import kinechain as kc
from kinechain.errors import URDFError
from kinechain.robot.registry import erd_robots_dir, get_entry
from kinechain.urdf import srdf_states
from kinechain.urdf.srdf import read_srdf
from kinechain.urdf.srdf_states import named_configurations

#: How long the FIFO test waits for a refusal before it unblocks a reader that opened the
#: FIFO [s]: a guard against a hang, not a timing assertion (the refusal never opens it).
FIFO_GUARD_S = 20.0

#: Four revolute joints a, b, c, d in a row.
FOUR = (
    """<robot name="four">
  <link name="l0"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="l4"/>
"""
    + "".join(
        f"""  <joint name="{j}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
"""
        for i, j in enumerate("abcd")
    )
    + "</robot>"
)


def _srdf(states: dict[str, dict[str, str]]) -> str:
    body = "".join(
        f'  <group_state name="{s}" group="all">\n'
        + "".join(f'    <joint name="{j}" value="{v}"/>\n' for j, v in joints.items())
        + "  </group_state>\n"
        for s, joints in states.items()
    )
    return f'<robot name="four">\n{body}</robot>\n'


def _call_with_guard(fifo: Path, call) -> BaseException | None:
    """Run ``call()`` in a thread; if it is still running after FIFO_GUARD_S (it opened the
    FIFO and blocks), open the FIFO's other end so that it returns, and report the hang."""
    outcome: list[BaseException | None] = []

    def run() -> None:
        try:
            call()
            outcome.append(None)
        except BaseException as exc:  # noqa: BLE001 - handed to the test
            outcome.append(exc)

    worker = threading.Thread(target=run, daemon=True)
    worker.start()
    worker.join(FIFO_GUARD_S)
    if worker.is_alive():  # blocked in open(): a writer that closes at once unblocks it
        os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
        worker.join(FIFO_GUARD_S)
        pytest.fail(f"reading the SRDF FIFO {fifo} blocked instead of being refused")
    return outcome[0]


def test_an_srdf_that_is_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "robot.srdf"
    os.mkfifo(fifo)
    for call in (lambda: kc.load(FOUR, srdf=fifo), lambda: read_srdf(str(fifo))):
        error = _call_with_guard(fifo, call)
        assert isinstance(error, URDFError)
        assert str(error) == (
            f"{fifo}: is a FIFO (named pipe), not an SRDF file; kinechain reads an SRDF only "
            "from a regular file (or pass the XML text as srdf=...)"
        )


def test_several_numbers_for_a_one_number_joint_leave_the_state_out(tmp_path):
    path = tmp_path / "four.srdf"
    path.write_text(_srdf({"bad": {"a": "0.1 0.2", "b": "0.5"}, "good": {"a": "0.3"}}))
    robot = kc.load(FOUR, srdf=path)
    assert dict(robot.named_configurations) == {"good": {"a": 0.3}}
    assert robot.warnings == (
        f'{path}:3: state "bad": joint "a" of four takes one value, the SRDF gives 2 '
        '(value="0.1 0.2"), so the state is left out; write one number, e.g. value="0.5"',
    )
    with pytest.raises(kc.ConfigurationError, match='"bad" is not a named configuration'):
        robot.fk("bad")


def test_a_state_naming_mostly_unknown_joints_is_left_out():
    states = {
        # 3 of 4 joints unknown (> 1/2) and 1 of the robot's 4 set (< 1/2): another robot's
        "other": {"a": "0.1", "x1": "0", "x2": "0", "x3": "0"},
        # 3 of 5 unknown, but 2 of the robot's 4 set (not fewer than half): kept
        "part": {"a": "0.1", "b": "0.2", "x1": "0", "x2": "0", "x3": "0"},
        # 2 of 4 unknown: not more than half, kept
        "half": {"a": "0.1", "x1": "0", "x2": "0", "c": "0.3"},
    }
    confs, warnings = named_configurations(read_srdf(_srdf(states)), "abcd", robot_name="four")
    assert srdf_states.MOSTLY_UNKNOWN_FRACTION == 0.5
    assert confs == {"part": {"a": 0.1, "b": 0.2}, "half": {"a": 0.1, "c": 0.3}}
    assert warnings[1] == (
        '<string>:2: state "other" names mostly joints that four does not have (3 of its 4) '
        "and sets only 1 of its 4 joints, so it is left out (is the SRDF for another robot?)"
    )
    assert len(warnings) == 4  # one "not joints of four" line per state, and the one above


def test_romeo_laas_small_is_not_paired_with_romeos_srdf():
    romeo_srdf = erd_robots_dir() / "romeo_description" / "srdf" / "romeo.srdf"
    robot = kc.load("romeo_laas_small")
    assert robot.source.srdf is None and dict(robot.named_configurations) == {}
    assert (
        f"{romeo_srdf}: SRDF not used: none of its 1 states fits the joints of RomeoH37 "
        "(an SRDF for another robot, found by its file name); named configurations unavailable"
    ) in robot.warnings
    # the same SRDF asked for explicitly is read, and its one state is left out, saying why
    asked = kc.load(get_entry("romeo_laas_small").urdf, srdf=romeo_srdf)
    assert asked.source.srdf is not None and dict(asked.named_configurations) == {}
    assert asked.warnings[-1].endswith(
        'state "half_sitting" names mostly joints that RomeoH37 does not have (60 of its 61) '
        "and sets only 1 of its 33 joints, so it is left out (is the SRDF for another robot?)"
    )
    # romeo itself (the SRDF's robot) keeps the state, and talos_arm, a part of talos,
    # keeps talos.srdf's half_sitting for the 6 of its 7 joints the state sets
    assert len(kc.load("romeo").named_configurations["half_sitting"]) == 31
    arm = kc.load("talos_arm").named_configurations["half_sitting"]
    assert arm["arm_left_4_joint"] == pytest.approx(-0.525366) and len(arm) == 6


def test_an_srdf_found_by_file_name_that_fits_no_joint_is_not_paired(tmp_path):
    urdf = tmp_path / "pkg" / "robots" / "four.urdf"
    urdf.parent.mkdir(parents=True)
    urdf.write_text(FOUR)
    srdf = tmp_path / "pkg" / "srdf" / "other.srdf"  # the folder's only SRDF: found
    srdf.parent.mkdir()
    srdf.write_text(_srdf({"s": {"x1": "0", "x2": "0"}, "t": {"y": "1"}}))
    robot = kc.load(urdf)
    assert robot.source.srdf is None
    assert robot.warnings == (
        f"{srdf}: SRDF not used: none of its 2 states fits the joints of four (an SRDF for "
        "another robot, found by its file name); named configurations unavailable",
    )
    srdf.write_text(_srdf({"s": {"x1": "0", "x2": "0"}, "t": {"a": "1"}}))  # one state fits
    assert dict(kc.load(urdf).named_configurations) == {"t": {"a": 1.0}}
