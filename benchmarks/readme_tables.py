"""Rewrite the README's performance table from a ``benchmarks/floors.py --json`` file.

    python benchmarks/readme_tables.py benchmarks/floors.json [--readme README.md] [--check]

Replaces what lies between ``<!-- floors-table:start -->`` and ``<!-- floors-table:end -->``
with one row per ratio of that run (each next to its floor or peer, its target and the load
average the run saw), and the README's other measured numbers that run took: the pickled
Panda's size ("(a Panda: about N kB)") and ``warm_up()``'s cost. ``--check`` changes nothing
and exits 1 when the README differs from what the file gives.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
START, END = "<!-- floors-table:start -->", "<!-- floors-table:end -->"


def _us(x: float) -> str:
    return f"{x:.3g} us" if x >= 0.1 else f"{x * 1000:.3g} ns"


def rows(res: dict) -> list[tuple[str, str, str, str, str]]:
    """(what, kinechain, floor or peer, ratio, target) per ratio of the run."""
    out = []
    for r in res.get("jacobian", []):
        what = f"`jacobian_batch` {r['robot']} `{r['frame']}`, N = {r['n']:,}, per configuration"
        out.append((what, _us(r["jacobian_batch us"]),
                    f"floor (its chain's batch forward pass + writing (N, 6, dof)): "
                    f"{_us(r['floor us'])}", f"{r['jacobian / floor']:.2f}x", "<= 1.5x"))  # fmt: skip
        if "pytorch-kinematics us" in r:
            out.append(("the same, against pytorch-kinematics (CPU, float64)",
                        _us(r["jacobian_batch us"]),
                        f"pytorch-kinematics `jacobian`: {_us(r['pytorch-kinematics us'])}",
                        f"{r['pytorch-kinematics jacobian / jacobian']:.1f}x faster",
                        ">= 10x"))  # fmt: skip
    if "fk_write" in res:
        r = res["fk_write"]
        out.append((f"`fk_batch` {r['robot']}, every link ({r['links']}), N = {r['n']:,}, "
                    f"`out=`, per configuration", _us(r["fk_batch out= us"]),
                    f"write bound (filling the same array): {_us(r['write bound us'])}",
                    f"{r['fk_batch out= / write bound']:.2f}x", "<= 1.3x"))  # fmt: skip
    for r in res.get("fk_peer", []):
        out.append((f"`fk_batch` {r['robot']}, every link ({r['links']}), N = {r['n']:,}",
                    _us(r["fk_batch us"]),
                    f"pytorch-kinematics `forward_kinematics`: {_us(r['pytorch-kinematics us'])}",
                    f"{r['pytorch-kinematics fk / fk_batch']:.1f}x faster", ">= 10x"))  # fmt: skip
    if "dataset" in res:
        d = res["dataset"]
        out.append((f"dataset poses, {d['robot']}, {d['rows']:,} rows in {d['files']} Parquet "
                    "files, one Dask worker, per row", _us(d["dask 1 worker us/row"]),
                    f"floor (Parquet read + write alone, pyarrow on one thread as in a worker, "
                    f"{_us(d['parquet read + write alone us/row'])}"
                    f" + `fk_batch` on one thread {_us(d['fk_batch 1 thread us/row'])}): "
                    f"{_us(d['floor us/row'])}", f"{d['dask 1 worker / floor']:.2f}x",
                    "<= 1.25x"))  # fmt: skip
        out.append(("the same, two Dask workers", _us(d["dask 2 workers us/row"]),
                    f"one worker: {_us(d['dask 1 worker us/row'])}",
                    f"speed-up {d['dask 2 workers speed-up']:.2f}x", ">= 1.7x"))  # fmt: skip
    for r in res.get("single", {}).values():
        base = ("`framesForwardKinematics` + one `.homogeneous`" if r["call"].startswith(
            "transform") else "`framesForwardKinematics`")  # fmt: skip
        out.append((f"`{r['call']}`, Panda, no `warm_up()`", _us(r["kinechain us"]),
                    f"{base}: {_us(r['baseline us'])}", f"{r['ratio']:.2f}x",
                    "<= 1.5x" if r["call"].startswith("transform") else "<= 3x"))  # fmt: skip
    return out


def section(res: dict) -> str:
    load = res.get("load before"), res.get("load after")
    lines = [
        START,
        f"Measured by `python benchmarks/floors.py --json` ({res.get('cpus')} CPUs, load "
        f"average {load[0][0]:.1f} before and {load[1][0]:.1f} after the run; each figure "
        "the best of interleaved repeats against its floor or peer in the same run):",
        "",
        "| what | kinechain | floor or peer | ratio | target |",
        "|---|---|---|---|---|",
    ]
    lines += [f"| {a} | {b} | {c} | {d} | {e} |" for a, b, c, d, e in rows(res)]
    o = res.get("others")
    if o:
        lines += ["", f"`robot.warm_up()` in a fresh process whose kernels are cached: "
                  f"{o['warm_up s (fresh process, cached kernels), best of 3']:.2f} s."]  # fmt: skip
    lines.append(END)
    return "\n".join(lines)


def rewrite(text: str, res: dict) -> str:
    if START not in text or END not in text:
        raise SystemExit(f"the README has no {START} ... {END} block")
    head, rest = text.split(START, 1)
    text = head + section(res) + rest.split(END, 1)[1]
    o = res.get("others")
    if o:
        kb = f"{o['pickled panda bytes'] / 1000:.1f}"
        text = re.sub(r"\(a Panda: about [\d.]+ kB\)", f"(a Panda: about {kb} kB)", text)
    return text


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("json", type=Path)
    ap.add_argument("--readme", type=Path, default=ROOT / "README.md")
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args(argv)
    res = json.loads(a.json.read_text())
    old = a.readme.read_text()
    new = rewrite(old, res)
    if a.check:
        print("README up to date" if new == old else "README differs from the run")
        return 0 if new == old else 1
    a.readme.write_text(new)
    print(f"rewrote {a.readme}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
