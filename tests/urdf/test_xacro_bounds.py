"""Expanding xacro runs the file's code: the bounds kinechain puts around it (a child
process with a wall-time, memory and output bound, no environment variables), the reads it
allows (the file's own directory tree and package_dirs), and the known ways out of
xacro's namespaces that it closes."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

import kinechain.urdf.xacro_files as xs
from kinechain.cli import main
from kinechain.errors import XacroError
from kinechain.urdf import read_urdf, xacro_run
from kinechain.urdf.xacro_files import expand_xacro

pytest.importorskip("xacro")

NS = 'xmlns:xacro="http://www.ros.org/wiki/xacro"'


def _write(path: Path, body: str, name: str = "r") -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f'<?xml version="1.0"?>\n<robot name="{name}" {NS}>\n{body}\n</robot>\n')
    return path


def _link_names(text: str) -> tuple[str, ...]:
    return read_urdf(text).link_names


def macro_bomb(levels: int = 20) -> str:
    """Each macro calls the next twice: 2**levels links from about 2 kB of text."""
    lines = [f'<xacro:macro name="m{levels}" params="p"><link name="l${{p}}"/></xacro:macro>']
    for i in range(levels - 1, -1, -1):
        lines.append(
            f'<xacro:macro name="m{i}" params="p"><xacro:m{i + 1} p="${{p}}a"/>'
            f'<xacro:m{i + 1} p="${{p}}b"/></xacro:macro>'
        )
    return "\n".join([*lines, '<xacro:m0 p="x"/>'])


# --------------------------------------------------------------------------- unbounded work


def test_a_2_kB_macro_bomb_ends_at_the_wall_time_bound(tmp_path, monkeypatch):
    monkeypatch.setattr(xs, "XACRO_TIMEOUT_S", 2.0)
    bomb = _write(tmp_path / "bomb.urdf.xacro", macro_bomb())
    assert bomb.stat().st_size < 2100  # 2**20 links asked for
    with pytest.raises(XacroError) as info:
        expand_xacro(bomb)
    assert str(info.value) == (
        f"{bomb}: xacro: the expansion did not finish within XACRO_TIMEOUT_S = 2 s (the "
        "wall-time bound); its macros or includes may multiply without end"
    )


def test_an_include_bomb_ends_at_the_wall_time_bound(tmp_path, monkeypatch):
    monkeypatch.setattr(xs, "XACRO_TIMEOUT_S", 2.0)
    depth = 25  # each file includes the next twice: 2**25 includes
    for i in range(depth):
        body = (
            f'<xacro:include filename="f{i + 1}.xacro"/>' * 2
            if i < depth - 1
            else '<link name="a"/>'
        )
        _write(tmp_path / f"f{i}.xacro", body)
    with pytest.raises(XacroError, match=r"did not finish within XACRO_TIMEOUT_S = 2 s"):
        expand_xacro(tmp_path / "f0.xacro")


def test_code_in_an_argument_is_under_the_same_bound(tmp_path, monkeypatch):
    monkeypatch.setattr(xs, "XACRO_TIMEOUT_S", 1.5)
    path = _write(
        tmp_path / "arg.xacro", '<xacro:arg name="x" default="1"/><link name="${$(arg x)}"/>'
    )
    assert _link_names(expand_xacro(path)) == ("1",)
    with pytest.raises(XacroError, match=r"did not finish within XACRO_TIMEOUT_S = 1.5 s"):
        expand_xacro(path, {"x": "python.sum(python.range(10**12))"})  # hours of CPU


def test_memory_is_bounded_in_the_child(tmp_path, monkeypatch):
    monkeypatch.setattr(xs, "XACRO_MAX_MEMORY_BYTES", 512 * 1024 * 1024)
    path = _write(tmp_path / "big.xacro", "<link name=\"${len('ab' * 2**29)}\"/>")  # 1 GiB str
    with pytest.raises(XacroError) as info:
        expand_xacro(path)
    assert str(info.value).startswith(
        f"{path}: xacro: the expansion ran out of its memory bound, XACRO_MAX_MEMORY_BYTES = "
        "536870912 bytes"
    )


def test_the_caller_s_environment_does_not_reach_the_file(tmp_path, monkeypatch):
    monkeypatch.setenv("KC_XACRO_SECRET", "hunter2")
    path = _write(tmp_path / "env.xacro", '<link name="$(optenv KC_XACRO_SECRET unset)"/>')
    assert _link_names(expand_xacro(path)) == ("unset",)  # the default: no variable there
    path = _write(tmp_path / "env2.xacro", '<link name="$(env KC_XACRO_SECRET)"/>')
    with pytest.raises(XacroError, match="environment variable 'KC_XACRO_SECRET' is not set"):
        expand_xacro(path)
    # the one variable the interpreter may need to start is passed, then emptied too
    start = os.environ.get("LD_LIBRARY_PATH", "")
    monkeypatch.setenv("LD_LIBRARY_PATH", f"{start}:/kc-xacro-test" if start else "/kc-xacro-test")
    path = _write(tmp_path / "env3.xacro", '<link name="$(optenv LD_LIBRARY_PATH unset)"/>')
    assert _link_names(expand_xacro(path)) == ("unset",)


# --------------------------------------------------------------------------- namespaces


@pytest.mark.parametrize(
    "body, args, missing",
    [
        ('<link name="$(eval open)"/>', None, "open"),  # $(eval) had all of Python's builtins
        ('<link name="${python.len(python.vars(python.type))}"/>', None, "vars"),
        ('<xacro:arg name="x" default="1"/><link name="${$(arg x)}"/>', "python.type(1)", "type"),
    ],
    ids=["eval-builtins", "python-vars", "code-in-an-argument"],
)
def test_known_escapes_from_xacro_s_namespaces_are_closed(tmp_path, body, args, missing):
    path = _write(tmp_path / "escape.xacro", body)
    with pytest.raises(XacroError, match=f"name '{missing}' is not defined"):
        expand_xacro(path, None if args is None else {"x": args})


def test_eval_and_expressions_keep_what_robot_files_use(tmp_path):
    body = (
        '<xacro:arg name="n" default="3"/><link name="a$(eval n * 2)"/>'
        '<link name="b${python.len(python.str(python.sorted([3, 1])))}"/>'
        '<link name="c${max(1, 2)}_${math.floor(pi)}"/>'
    )
    text = expand_xacro(_write(tmp_path / "ok.xacro", body))
    # by hand: 3 * 2; len("[1, 3]") = 6; max 2; floor(pi) = 3
    assert [line.strip() for line in text.splitlines() if "<link" in line] == [
        '<link name="a6"/>',
        '<link name="b6"/>',
        '<link name="c2_3"/>',
    ]


# --------------------------------------------------------------------------- reads


def _package_with_a_sibling(tmp_path: Path) -> tuple[Path, Path]:
    """``pkg/urdf/r.xacro`` including ``pkg_evil/part.xacro``: a sibling folder whose name
    starts with the package's (outside it, though a string prefix says inside)."""
    evil = _write(tmp_path / "pkg_evil" / "part.xacro", '<link name="stolen"/>')
    main_file = _write(
        tmp_path / "pkg" / "urdf" / "r.xacro",
        '<xacro:include filename="$(find pkg)/../pkg_evil/part.xacro"/>',
    )
    return main_file, evil


def test_an_include_outside_the_declared_directories_is_refused(tmp_path):
    main_file, evil = _package_with_a_sibling(tmp_path)
    pkg = tmp_path / "pkg"
    with pytest.raises(XacroError) as info:
        expand_xacro(main_file, package_dirs={"pkg": pkg})
    assert str(info.value) == (
        f'{main_file}: xacro: the file reads "{evil}", outside the directories it may read '
        f"(its own directory tree and package_dirs: {main_file.parent}, {pkg}); if you trust "
        f'it, declare the folder: package_dirs={{"pkg_evil": "{evil.parent}"}}'
    )
    # declared, it is read
    dirs = {"pkg": pkg, "pkg_evil": evil.parent}
    assert _link_names(expand_xacro(main_file, package_dirs=dirs)) == ("stolen",)


def test_a_yaml_file_or_a_symlink_leading_outside_is_refused(tmp_path):
    secret = tmp_path / "elsewhere" / "secret.yaml"
    secret.parent.mkdir()
    secret.write_text("token: hunter2\n")
    body = f'<xacro:property name="y" value="${{xacro.load_yaml(\'{secret}\')}}"/>'
    body += '<link name="${y.token}"/>'  # properties are lazy: the use reads the file
    path = _write(tmp_path / "robot" / "y.xacro", body)
    with pytest.raises(XacroError, match=f'reads "{secret}", outside the directories'):
        expand_xacro(path)
    link = tmp_path / "robot" / "inside.yaml"
    os.symlink(secret, link)
    path = _write(tmp_path / "robot" / "s.xacro", body.replace(str(secret), str(link)))
    with pytest.raises(XacroError, match="outside the directories it may read"):
        expand_xacro(path)


def test_the_cli_names_package_dir_for_a_read_outside(tmp_path, capsys):
    main_file, evil = _package_with_a_sibling(tmp_path)
    argv = ["fk", str(main_file), "--package-dir", f"pkg={tmp_path / 'pkg'}"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.strip().endswith(f"declare the folder: --package-dir pkg_evil={evil.parent}")
    assert "package_dirs=" not in err.split("declare the folder")[1]


def test_the_cli_names_xacro_arg_for_a_missing_argument(tmp_path, capsys):
    path = _write(tmp_path / "a.urdf.xacro", '<link name="$(arg side)_link"/>')
    assert main(["fk", str(path)]) == 2
    assert capsys.readouterr().err.strip().endswith("pass --xacro-arg side=...")


def test_text_reads_only_under_the_current_directory(tmp_path, monkeypatch):
    _write(tmp_path / "here" / "part.xacro", '<link name="p"/>')
    monkeypatch.chdir(tmp_path / "here")
    text = f'<robot name="t" {NS}><xacro:include filename="part.xacro"/></robot>'
    assert _link_names(expand_xacro(text)) == ("p",)
    outside = f'<robot name="t" {NS}><xacro:include filename="../other.xacro"/></robot>'
    with pytest.raises(XacroError, match=f'reads "{tmp_path / "other.xacro"}"'):
        expand_xacro(outside)


# --------------------------------------------------------------------------- the child itself

#: Stand-ins for a child whose file's code escaped: it writes past the output bound (under
#: the real child's limits), is killed, or forges its report.
_CHILDREN = {
    "writes-too-much": (
        "import json, sys\n"
        f"sys.path.insert(0, {str(xacro_run.CHILD_SCRIPT.parent)!r})\n"
        "import xacro_child\n"
        "xacro_child.limit(json.loads(sys.stdin.buffer.read()))\n"
        "sys.stdout.buffer.write(b'x' * 5000)\n",
        ": it wrote more than 3000 bytes (the output bound, MAX_URDF_BYTES + "
        "XACRO_MAX_REPORT_BYTES)",
    ),
    "killed": (
        "import os, signal\nos.kill(os.getpid(), signal.SIGKILL)\n",
        "the expansion process ended without a result: it was killed by SIGKILL",
    ),
    "forged-report": (
        'import sys\nsys.stdin.read()\nprint(\'{"ok": true, "warnings": 5}\')\n',
        "xacro: the expansion process sent a malformed report",
    ),
}


@pytest.mark.parametrize("case", sorted(_CHILDREN))
def test_a_child_that_breaks_its_protocol_is_a_xacro_error(tmp_path, monkeypatch, case):
    script, fragment = _CHILDREN[case]
    child = tmp_path / "child.py"
    child.write_text(script)
    monkeypatch.setattr(xacro_run, "CHILD_SCRIPT", child)
    monkeypatch.setattr(xs, "MAX_URDF_BYTES", 2000)
    monkeypatch.setattr(xs, "XACRO_MAX_REPORT_BYTES", 1000)
    path = _write(tmp_path / "r.xacro", '<link name="a"/>')
    with pytest.raises(XacroError) as info:
        expand_xacro(path)
    assert str(info.value).startswith(f"{path}: xacro: ")
    assert fragment in str(info.value), str(info.value)


#: Ways out of ``${...}`` that need no double underscore at the top level of an expression:
#: a generator's running frame leads to xacro's module globals (``os``, so any file, the
#: caller's environment through /proc/<ppid>/environ, processes); a double underscore
#: inside a comprehension is in a nested code object, which xacro's own name check skips;
#: str.format reads attributes named in its format string.
FRAME_ESCAPE = "list(q := (q.gi_frame.f_back.f_back.f_globals for x in [1]))[0]['os'].getppid()"


@pytest.mark.parametrize(
    "expression, names",
    [
        (FRAME_ESCAPE, ("gi_frame", "f_back", "f_globals")),
        ("[c.__name__ for c in [x.__class__ for x in [1]]][0]", ("__name__", "__class__")),
        ("len([x.__class__.__base__.__subclasses__() for x in [1]][0])", ("__subclasses__",)),
        ("xacro.dotify.mro()[-1]", ("mro",)),
        ("fs.replace('|', '_').format(1)", ("format",)),  # fs = {0._|_class_|_}
    ],
    ids=["generator-frame", "dunder-in-comprehension", "subclasses", "mro", "format"],
)
def test_introspection_in_expressions_is_refused(tmp_path, monkeypatch, expression, names):
    monkeypatch.setenv("KC_XACRO_SECRET", "hunter2")
    fs = '<xacro:property name="fs" value="{0._|_class_|_}"/>'
    path = _write(tmp_path / "frames.xacro", f'{fs}<link name="${{{expression}}}"/>')
    pattern = '"(' + "|".join(names) + ")\", which reaches Python's internals"
    with pytest.raises(XacroError, match=pattern):
        expand_xacro(path)
    # the same code arriving through an argument
    path = _write(
        tmp_path / "arg.xacro",
        f'{fs}<xacro:arg name="x" default="1"/><link name="${{$(arg x)}}"/>',
    )
    with pytest.raises(XacroError, match=pattern):
        expand_xacro(path, {"x": expression})


def test_the_caller_s_environment_is_not_read_through_proc(tmp_path, monkeypatch):
    """The escape above, carried to its end: the parent's /proc/<pid>/environ."""
    monkeypatch.setenv("KC_XACRO_SECRET", "hunter2")
    os_ = "list(q := (q.gi_frame.f_back.f_back.f_globals for x in [1]))[0]['os']"
    read = "o.read(o.open('/proc/' + str(o.getppid()) + '/environ', 0), 10**6)"
    body = (
        f'<xacro:property name="o" value="${{{os_}}}"/>'
        f"<link name=\"${{[e for e in {read}.split(b'\\0') if b'KC_XACRO' in e][0].decode()}}\"/>"
    )
    path = _write(tmp_path / "proc.xacro", body)
    with pytest.raises(XacroError, match="reaches Python's internals"):
        expand_xacro(path)


def test_expressions_robot_files_write_still_evaluate(tmp_path):
    body = (
        '<xacro:property name="f_len" value="0.5"/>'
        "<link name=\"a${'%.2f' % (f_len * 3)}\"/>"
        "<link name=\"b${'%.1f' % f_len}_${[i * 2 for i in python.range(3)][-1]}\"/>"
        "<link name=\"c${''.join(['x', 'y'])}\"/>"
    )
    text = expand_xacro(_write(tmp_path / "fine.xacro", body))
    # by hand: 1.50; 0.5 and (2 * 2); "xy"
    assert [line.strip() for line in text.splitlines() if "<link" in line] == [
        '<link name="a1.50"/>',
        '<link name="b0.5_4"/>',
        '<link name="cxy"/>',
    ]


def test_text_expands_where_the_current_directory_is_gone(tmp_path, monkeypatch):
    gone = tmp_path / "gone"
    gone.mkdir()
    monkeypatch.chdir(gone)
    gone.rmdir()  # os.getcwd() now raises FileNotFoundError
    text = f'<robot name="t" {NS}><link name="l${{1 + 1}}"/></robot>'
    assert _link_names(expand_xacro(text)) == ("l2",)
    include = f'<robot name="t" {NS}><xacro:include filename="/etc/hostname"/></robot>'
    with pytest.raises(XacroError, match='reads "/etc/hostname", outside the directories'):
        expand_xacro(include)


def test_a_path_that_is_not_utf_8_expands(tmp_path):
    """xacro writes the file's path into a comment; a byte that is not UTF-8 in it (POSIX
    paths are bytes) made the expansion fail ("surrogates not allowed")."""
    folder = os.fsdecode(os.fsencode(tmp_path) + b"/\xffdir")
    os.mkdir(folder)
    _write(Path(folder) / "part.xacro", '<link name="p"/>')
    main_file = _write(Path(folder) / "r.xacro", '<xacro:include filename="part.xacro"/>')
    assert _link_names(expand_xacro(main_file)) == ("p",)


def test_xacro_text_up_to_the_input_bound_expands(monkeypatch):
    """Text the input bound (MAX_URDF_BYTES) accepts reaches the child whole: a 5 MiB
    string crashed it (its request was read only up to 4 MiB: a JSONDecodeError)."""
    links = "".join(f'<link name="l{i:07d}_{"x" * 40}"/>' for i in range(90_000))
    text = f'<robot name="big" {NS}><xacro:property name="a" value="1"/>{links}</robot>'
    assert 5 * 2**20 < len(text) < xs.MAX_URDF_BYTES
    out = expand_xacro(text)
    assert out.count("<link ") == 90_000 and 'name="l0089999_' in out


def _symlink_install(tmp_path: Path) -> tuple[Path, Path, Path]:
    """A colcon --symlink-install layout: ``install/share/pkg/...`` holds a link to each file
    of ``src/pkg/...``. The robot includes its macro and reads a YAML file by $(find pkg)."""
    src, share = tmp_path / "src" / "pkg", tmp_path / "install" / "share" / "pkg"
    body = (
        '<xacro:include filename="$(find pkg)/urdf/parts.xacro"/>'
        '<xacro:property name="c" value="${xacro.load_yaml(\'$(find pkg)/config/c.yaml\')}"/>'
        '<link name="base_${c.side}"/><joint name="j" type="fixed"><parent link="part"/>'
        '<child link="base_${c.side}"/></joint>'
    )
    _write(src / "urdf" / "robot.urdf.xacro", body)
    _write(src / "urdf" / "parts.xacro", '<link name="part"/>')
    (src / "config").mkdir()
    (src / "config" / "c.yaml").write_text("side: left\n")
    for rel in ("urdf/robot.urdf.xacro", "urdf/parts.xacro", "config/c.yaml"):
        (share / rel).parent.mkdir(parents=True, exist_ok=True)
        os.symlink(src / rel, share / rel)
    return src, share, share / "urdf" / "robot.urdf.xacro"


def test_a_symlinked_xacro_file_may_read_itself_and_its_real_folder(tmp_path):
    """The file the user names is read whatever it links to (it was refused as 'outside'
    its own folder, with a fix that changed nothing), and so is its real folder."""
    src, share, robot = _symlink_install(tmp_path)
    (src / "config" / "c.yaml").unlink()
    (src / "urdf" / "c.yaml").write_text("side: right\n")
    text = robot.read_text().replace("config/c.yaml", "urdf/c.yaml")
    (src / "urdf" / "robot.urdf.xacro").write_text(text)  # through the link too
    os.symlink(src / "urdf" / "c.yaml", share / "urdf" / "c.yaml")
    assert _link_names(expand_xacro(robot, package_dirs={"pkg": share})) == ("part", "base_right")


def test_a_link_leading_outside_names_its_target_and_a_fix_that_works(tmp_path):
    src, share, robot = _symlink_install(tmp_path)
    with pytest.raises(XacroError) as info:
        expand_xacro(robot, package_dirs={"pkg": share})
    message = str(info.value)
    linked = share / "config" / "c.yaml"
    assert f'reads "{linked}" (a link to "{src / "config" / "c.yaml"}"), outside' in message
    fix = f'package_dirs={{"config": "{src / "config"}"}}'
    assert message.endswith(f"if you trust it, declare the folder: {fix}")
    dirs = {"pkg": share, "config": src / "config"}
    assert _link_names(expand_xacro(robot, package_dirs=dirs)) == ("part", "base_left")


@pytest.mark.parametrize("executable", ["/nonexistent/python3", ""])
def test_no_interpreter_to_run_the_child_is_a_xacro_error(tmp_path, monkeypatch, executable):
    """sys.executable missing (a deleted venv) or empty (an embedding application)."""
    import sys

    path = _write(tmp_path / "ok.xacro", '<link name="a"/>')
    monkeypatch.setattr(sys, "executable", executable)
    with pytest.raises(XacroError) as info:
        expand_xacro(path)
    assert str(info.value).startswith(
        f"{path}: xacro: cannot start the expansion process ({executable or '<empty>'}, "
        "sys.executable): "
    )


def test_a_text_cut_by_the_output_bound_is_never_returned(tmp_path, monkeypatch):
    """The report fits, the text after it does not (xacro's warnings are part of what the
    child writes): the child's write fails part-way, and its cut text was returned as the
    expansion (82830 of 91 kB here, ending inside an attribute)."""
    monkeypatch.setattr(xs, "MAX_URDF_BYTES", 100_000)
    monkeypatch.setattr(xs, "XACRO_MAX_REPORT_BYTES", 10_000)
    loud = "".join(f"<link name=\"w{i}${{xacro.warning('{'w' * 9000}')}}\"/>" for i in range(3))
    twelve = "".join(f'<link name="l${{p}}_{k}_{"x" * 60}"/>' for k in range(12))
    ten = "".join(f'<xacro:m1 p="${{p}}{k}"/>' for k in range(10))
    body = (
        f'<xacro:macro name="m1" params="p">{twelve}</xacro:macro>'
        f'<xacro:macro name="m2" params="p">{ten}</xacro:macro>'
        + loud
        + "".join(f'<xacro:m2 p="{k}"/>' for k in range(9))  # 1080 links, about 91 kB
    )
    path = _write(tmp_path / "cut.xacro", body)
    with pytest.raises(XacroError, match="it wrote more than 110000 bytes"):
        expand_xacro(path)
