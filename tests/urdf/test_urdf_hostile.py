"""Hostile inputs to both URDF readers (kinechain.urdf.reader and the oracle): DTDs and files that
are not regular files (issue 12). Each case is checked on both, which are written apart."""

from __future__ import annotations

import os
import pathlib
import socket
import threading
from collections.abc import Callable

import numpy as np
import pytest

from kinechain.errors import URDFError
from kinechain.urdf.reader import read_urdf
from kinechain.verify import oracle

#: How long a reader may take on a FIFO before it counts as blocked [s].
BLOCK_TIMEOUT_S = 10.0

ROBOT = (
    '<robot name="r"><link name="a"/><link name="b"/>'
    '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
    '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
    "</robot>\n"
)
# The robot without an axis: the DTD below would give it "0 0 1" in a reader that
# applies attribute defaults (expat does) and leave it at "1 0 0" in TinyXML2 (Pinocchio).
ROBOT_NO_AXIS_XYZ = ROBOT.replace('<axis xyz="0 0 1"/>', "<axis/>")

READERS: dict[str, Callable[[object], object]] = {
    "read_urdf": read_urdf,  # type: ignore[dict-item]
    "oracle.parse": oracle.parse,  # type: ignore[dict-item]
}


def _refusal(reader: str, source: object) -> str:
    with pytest.raises(URDFError) as info:
        READERS[reader](source)
    return str(info.value)


# --------------------------------------------------------------------------- DTDs

DTDS = {
    "attlist": '<!DOCTYPE robot [\n<!ATTLIST axis xyz CDATA "0 0 1">\n]>\n',
    "entity": '<!DOCTYPE robot [\n<!ENTITY z "0 0 1">\n]>\n',
    "element": "<!DOCTYPE robot [\n<!ELEMENT robot ANY>\n]>\n",
    "empty_subset": "<!DOCTYPE robot []>\n",
    "external": '<!DOCTYPE robot SYSTEM "urdf.dtd">\n',
}


@pytest.mark.parametrize("reader", READERS)
@pytest.mark.parametrize("dtd", DTDS)
def test_doctype_with_a_dtd_is_refused(reader: str, dtd: str, tmp_path: pathlib.Path) -> None:
    text = '<?xml version="1.0"?>\n' + DTDS[dtd] + ROBOT_NO_AXIS_XYZ
    path = tmp_path / "dtd.urdf"
    path.write_text(text)
    for source in (text, path):
        message = _refusal(reader, source)
        assert message.endswith("URDF needs no DTD; remove the DOCTYPE"), message
        where = "<string>" if reader == "read_urdf" else "URDF text"
        assert message.startswith(f"{path if source is path else where}:"), message
    if reader == "read_urdf":  # the reader says what it found, on the line it is on
        found = {
            "attlist": ':3: the DOCTYPE declares attribute "xyz" of <axis> with the default '
            '"0 0 1"',
            "entity": ':3: the DOCTYPE declares the XML entity "z"',
            "element": ":3: the DOCTYPE declares the element <robot>",
            "empty_subset": ":2: <!DOCTYPE robot [...]> has an internal DTD subset",
            "external": ':2: <!DOCTYPE robot> names an external DTD "urdf.dtd"',
        }[dtd]
        assert found in message, message
    else:
        assert message.startswith(f"{path}:2: the <!DOCTYPE> "), message


@pytest.mark.parametrize("reader", READERS)
def test_attribute_default_would_have_changed_the_axis(reader: str) -> None:
    """Before the fix the ATTLIST default made the axis z for kinechain, x for Pinocchio."""
    text = DTDS["attlist"] + ROBOT_NO_AXIS_XYZ
    assert "needs no DTD" in _refusal(reader, text)
    # without the DOCTYPE, <axis/> is refused by the reader (no xyz) and by the oracle
    assert "has no xyz" in _refusal(reader, ROBOT_NO_AXIS_XYZ)


@pytest.mark.parametrize("reader", READERS)
def test_bare_doctype_and_comments_are_accepted(reader: str) -> None:
    text = '<?xml version="1.0"?>\n<!-- <!DOCTYPE x [ ] > -->\n<!DOCTYPE robot>\n' + ROBOT
    READERS[reader](text)
    tree = oracle.parse(text)
    pose = tree.forward_kinematics({"j": np.pi / 2})["b"]
    np.testing.assert_allclose(pose[:3, 0], [0.0, 1.0, 0.0], atol=1e-15)  # z axis: x -> y


# --------------------------------------------------------------------------- special files


def _call_with_timeout(func: Callable[[], object], fifo: pathlib.Path | None) -> BaseException:
    """Run ``func`` in a thread; return what it raised. If it is still running after
    BLOCK_TIMEOUT_S, release a reader blocked on ``fifo`` and fail the test."""
    outcome: list[BaseException] = []

    def run() -> None:
        try:
            func()
        except BaseException as exc:  # noqa: BLE001 - handed to the test
            outcome.append(exc)
        else:
            outcome.append(AssertionError("no error was raised"))

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    thread.join(BLOCK_TIMEOUT_S)
    if thread.is_alive():
        if fifo is not None:  # give the blocked open() a writer, then EOF
            os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
        thread.join(BLOCK_TIMEOUT_S)
        pytest.fail(f"the reader blocked for more than {BLOCK_TIMEOUT_S} s")
    return outcome[0]


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs on this system")
@pytest.mark.parametrize("reader", READERS)
def test_fifo_is_refused_without_blocking(reader: str, tmp_path: pathlib.Path) -> None:
    fifo = tmp_path / "robot.urdf"
    os.mkfifo(fifo)
    error = _call_with_timeout(lambda: READERS[reader](fifo), fifo)
    assert isinstance(error, URDFError), repr(error)
    assert str(error).startswith(f"{fifo}: is a FIFO (named pipe), not a regular file"), error


@pytest.mark.parametrize("reader", READERS)
def test_directory_is_named_as_one(reader: str, tmp_path: pathlib.Path) -> None:
    message = _refusal(reader, tmp_path)
    assert message.startswith(f"{tmp_path}: is a directory, not a"), message
    assert "does not exist" not in message


@pytest.mark.skipif(not os.path.exists("/dev/null"), reason="no /dev/null")
@pytest.mark.parametrize("reader", READERS)
def test_character_device_is_refused(reader: str) -> None:
    message = _refusal(reader, "/dev/null")
    assert message.startswith("/dev/null: is a character device, not a regular file"), message


@pytest.mark.skipif(not hasattr(socket, "AF_UNIX"), reason="no Unix sockets")
@pytest.mark.parametrize("reader", READERS)
def test_socket_is_refused(reader: str, tmp_path: pathlib.Path) -> None:
    path = tmp_path / "s.urdf"
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as server:
        server.bind(str(path))
        message = _refusal(reader, path)
    assert message.startswith(f"{path}: is a socket, not a regular file"), message


@pytest.mark.parametrize("reader", READERS)
def test_symlink_to_a_regular_file_is_read(reader: str, tmp_path: pathlib.Path) -> None:
    target = tmp_path / "real.urdf"
    target.write_text(ROBOT)
    link = tmp_path / "link.urdf"
    link.symlink_to(target)
    got = READERS[reader](link)
    links = [getattr(lk, "name", lk) for lk in got.links]  # UrdfLink or the oracle's names
    assert links == ["a", "b"]  # ROBOT's links, read through the symlink
