"""Names a snapshot carries or is written under: robot, frame and title text holding HTML's
script-ending sequences (the facts must stay JSON, in Python and in Chromium), and page file
names up to the file system's 255-byte limit (the temporary beside the page must fit too)."""

from __future__ import annotations

import html
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from kinechain.loading import load
from kinechain.snapshots.html_page import json_for_script
from kinechain.snapshots.page import snapshot
from kinechain.snapshots.writing import tmp_prefix

sys.path.insert(0, str(Path(__file__).resolve().parent))
import browser  # noqa: E402  (tests/browser.py: the headless-Chromium harness)

needs_chromium = pytest.mark.skipif(browser.chromium() is None, reason=browser.SKIP_REASON)

#: Every sequence HTML's tokenizer reacts to inside a <script>, and an ampersand.
HOSTILE = "a<!--b</script>c<script>d-->e&f</SCRIPT >g"
ROBOT_NAME = f"robot {HOSTILE}"
FRAME = f"tip {HOSTILE}"
TITLE = f"title {HOSTILE}"

_FACTS = re.compile(r'<script type="application/json" id="kinechain-snapshot">(.*?)</script>', re.S)


def _hostile_robot():
    def attr(s: str) -> str:
        return html.escape(s, quote=True)  # the URDF's XML attribute spelling

    return load(
        f'<robot name="{attr(ROBOT_NAME)}"><link name="base"/><link name="{attr(FRAME)}"/>'
        f'<joint name="j" type="fixed"><parent link="base"/><child link="{attr(FRAME)}"/>'
        '<origin xyz="0.1 0.2 0.3"/></joint></robot>'
    )


def test_facts_stay_json_when_names_hold_script_endings(tmp_path):
    robot = _hostile_robot()
    assert robot.name == ROBOT_NAME and FRAME in robot.frame_names
    snap = snapshot(robot, tmp_path / "page.html", frames=[FRAME], title=TITLE)
    text = snap.path.read_text(encoding="utf-8")
    raw = _FACTS.search(text).group(1)
    # nothing in the element that HTML's tokenizer could end it at or escape into
    assert "<" not in raw and ">" not in raw and "&" not in raw
    facts = json.loads(raw)  # "<\!--" (not a JSON escape) made this fail
    assert facts["robot"] == ROBOT_NAME == facts["display_name"]
    assert [row[3] for row in facts["frames"][FRAME][:3]] == pytest.approx([0.1, 0.2, 0.3])
    # the page still has exactly its three script elements (viewer, facts, replay)
    assert len(re.findall(r"<script[\s>]", text, re.I)) == 3
    assert len(re.findall(r"</script", text, re.I)) == 3
    # the title is plain text in <title>, escaped
    assert f"<title>{html.escape(TITLE)}</title>" in text


@pytest.mark.parametrize(
    "value",
    [HOSTILE, "\u2028\u2029", "</script", "<!--<script>", "-->", {"k<!--": ["</x>", 1.5]}],
)
def test_json_for_script_reads_back_exactly(value):
    """JSON's own escapes: ``json.loads`` gives back exactly the value, by definition."""
    text = json_for_script(value)
    assert json.loads(text) == value
    assert not set(text) & set("<>&\u2028\u2029")


@needs_chromium
def test_chromium_parses_the_facts_and_runs_the_page(tmp_path):
    """The browser's own tokenizer: the facts element's text is JSON.parse-able and the
    replay script after it ran (a ``<!--<script>`` left raw would have swallowed it)."""
    snap = snapshot(_hostile_robot(), tmp_path / "page.html", frames=[FRAME], title=TITLE)
    read_facts = (
        "<script>(function () { var s = window.kinechainSnapshot || {};"
        ' var f = JSON.parse(document.getElementById("kinechain-snapshot").textContent);'
        " s.facts_robot = f.robot; s.facts_frames = Object.keys(f.frames); })();</script>"
    )
    result = browser.probe(snap.path, before=read_facts)
    status = result.data.get("status") or {}
    assert status.get("loaded") is True and status.get("failed") == 0, result.data
    assert status["facts_robot"] == ROBOT_NAME
    assert FRAME in status["facts_frames"]


# --------------------------------------------------------------------------- #
# Long page names                                                              #
# --------------------------------------------------------------------------- #

#: The longest ``PID-N`` a temporary's name ends with: Linux's largest PID, a 16-digit count.
LONGEST_SERIAL = "4194304-" + "9" * 16


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


@pytest.mark.parametrize(
    "name",
    [
        "p" * 245 + ".html",  # 250 bytes
        "\u00e9" * 122 + ".html",  # 249 bytes in UTF-8, two per character
        "q" * 250,  # 250 bytes, no suffix
    ],
)
def test_a_page_name_that_fits_the_file_system_can_be_written(arm, tmp_path, name):
    """Names of more than about 225 bytes were refused: the temporary beside the page,
    ``.NAME.kinechain-tmp-PID-N``, exceeded the 255-byte limit."""
    page = tmp_path / name
    assert len(os.fsencode(name)) <= 255 == os.pathconf(tmp_path, "PC_NAME_MAX")
    # a killed run's temporary of this very name, left behind, is found and removed
    stale = tmp_path / f"{tmp_prefix(page)}{_dead_pid()}-0"
    assert len(os.fsencode(tmp_prefix(page) + LONGEST_SERIAL)) <= 255
    stale.write_text("left by a killed run")
    snap = snapshot(arm, page)
    assert snap.path == page and page.stat().st_size == snap.size_bytes > 100_000
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]
    assert json.loads(_FACTS.search(page.read_text(encoding="utf-8")).group(1))["robot"]


def test_long_names_get_distinct_temporaries_and_short_ones_keep_theirs(tmp_path):
    a, b = tmp_path / ("x" * 240 + "a.html"), tmp_path / ("x" * 240 + "b.html")
    assert tmp_prefix(a) != tmp_prefix(b)
    assert tmp_prefix(a) == tmp_prefix(Path(str(a)))  # the same on every write
    assert tmp_prefix(a).startswith("." + "x" * 100) and ".kinechain-tmp-" in tmp_prefix(a)
    assert tmp_prefix(tmp_path / "p.html") == ".p.html.kinechain-tmp-"
