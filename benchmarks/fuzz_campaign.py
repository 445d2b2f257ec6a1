"""A long URDF fuzzing campaign: the generators of ``tests/test_fuzz.py`` with a big budget.

    python benchmarks/fuzz_campaign.py --minutes 10
    python benchmarks/fuzz_campaign.py --examples 20000 --workers 2 --out fuzz-out

Three fuzzers take turns: random URDF trees with a fixed base, random trees with a
floating base, and mutated registry URDFs (random base). Every case must either raise a
``KinechainError`` from ``kinechain.load`` or load with Pinocchio's FK equal to the
oracle (``test_fuzz.run_case``). The random choices come from a seeded numpy generator,
one per case (``--seed`` and the case number), so every case can be replayed; one case
in ten is written to a file (UTF-8, UTF-8 with BOM, Latin-1 or UTF-16) and loaded by path.

Cases run in worker processes, so a crash (a signal, or the kernel's OOM killer) is
caught: each worker writes the case it is about to load to ``worker-K.current.urdf``;
when a worker dies, that file becomes ``crash-*.urdf`` and the worker is restarted with
a fresh seed. A property violation (a non-kinechain exception, or FK that disagrees)
is saved as ``violation-*.urdf`` after a greedy reduction to a minimal URDF, next to a
``.json`` with the fuzzer, seed, case number and message. (``KINECHAIN_FUZZ_CRASH_AT=N``
makes a worker abort on case N: it tests this machinery.)

The report gives the number of cases, how many loaded, how many were rejected per error
class, the most common ``RobotLoadError`` messages (URDFs kinechain's validator passed but
Pinocchio refused: validator gaps), the violations and the crashes. ``summary.json`` in
``--out`` holds the same numbers.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO), str(REPO / "tests" / "urdf")]

FUZZERS = ("random", "random_floating", "mutation")


# --------------------------------------------------------------------------- one case


def make_case(
    seed: int, index: int, *, max_links: int, known_bugs: bool
) -> tuple[str, str, bool, str | None]:
    """``(fuzzer, URDF text, floating_base, file encoding or None)`` of case ``index``."""
    import numpy as np
    import test_fuzz as F

    src = F.NumpySource(np.random.default_rng([seed, index]))
    fuzzer = FUZZERS[index % len(FUZZERS)]
    if fuzzer == "mutation":
        bases = F.base_texts()
        text = F.mutate_urdf(src, bases[src.choice(sorted(bases))], known_bugs=known_bugs)
        fb = src.chance(0.5)
    else:
        text = F.random_urdf(src, max_links=max_links, known_bugs=known_bugs)
        fb = fuzzer == "random_floating"
    encoding = src.choice(F.ENCODINGS[1:]) if src.chance(0.1) else None  # load from a file
    return fuzzer, text, fb, encoding


def run_one(
    text: str, floating_base: bool, seed: int, known_bugs: bool, encoding: str | None = None
) -> tuple[str, str]:
    """``(kind, detail)``: kind is "loaded", a KinechainError class name, or "violation:..."."""
    import test_fuzz as F

    try:
        out = F.run_case(
            text,
            floating_base=floating_base,
            seed=seed,
            samples=3,
            known_bugs=known_bugs,
            encoding=encoding,
        )
    except F.PropertyViolation as exc:
        return "violation:PropertyViolation", str(exc)
    except Exception as exc:  # anything but a KinechainError is a violation
        return f"violation:{type(exc).__name__}", f"{type(exc).__name__}: {exc}"
    return out.kind, out.message


def signature(kind: str, detail: str) -> str:
    """What makes two violations the same bug (for reduction)."""
    words = re.sub(r'"[^"]*"|\d[\w.+-]*', "_", detail).split()
    return kind + ":" + " ".join(words[:3])


# --------------------------------------------------------------------------- reduction


def reduce_urdf(text: str, still_fails: Callable[[str], bool], budget_s: float = 60.0) -> str:
    """Greedy reduction: drop elements (outermost first), then attributes, while
    ``still_fails`` holds; text that is not XML is reduced line by line."""
    deadline = time.monotonic() + budget_s
    try:
        root = ET.fromstring(text)
    except ET.ParseError:
        return _reduce_lines(text, still_fails, deadline)

    def now() -> str:
        return ET.tostring(root, encoding="unicode")

    if not still_fails(now()):  # serialisation changed the verdict: keep the original
        return text

    def try_remove(elements: list[ET.Element]) -> bool:
        """Remove top-level ``elements``; keep that if it still fails, else restore."""
        kids = list(root)
        removed = sorted((kids.index(e), e) for e in elements if e in kids)
        for _, e in removed:
            root.remove(e)
        if still_fails(now()):
            return True
        for i, e in removed:
            root.insert(i, e)
        return False

    def subtree(joint: ET.Element) -> list[ET.Element]:
        """A joint, its child link, and everything below that link."""
        child = joint.find("child")
        out, todo = [joint], [child.get("link") if child is not None else None]
        while todo:
            name = todo.pop()
            out += [lk for lk in root.findall("link") if lk.get("name") == name]
            for j in root.findall("joint"):
                p = j.find("parent")
                c = j.find("child")
                if p is not None and p.get("link") == name and j not in out:
                    out.append(j)
                    todo.append(c.get("link") if c is not None else None)
        return out

    def contract(joint: ET.Element) -> bool:
        """Remove a joint and its child link, hanging the link's children on its parent."""
        p, c = joint.find("parent"), joint.find("child")
        if p is None or c is None:
            return False
        moved = [
            e
            for j in root.findall("joint")
            if (e := j.find("parent")) is not None and e.get("link") == c.get("link")
        ]
        for e in moved:
            e.set("link", p.get("link", ""))
        links = [lk for lk in root.findall("link") if lk.get("name") == c.get("link")]
        if try_remove([joint, *links]):
            return True
        for e in moved:
            e.set("link", c.get("link", ""))
        return False

    progress = True
    while progress and time.monotonic() < deadline:  # whole branches first
        progress = (
            any(try_remove(subtree(j)) for j in reversed(root.findall("joint")))
            or any(contract(j) for j in reversed(root.findall("joint")))
            or any(try_remove([e]) for e in reversed(list(root)))
        )

    progress = True
    while progress and time.monotonic() < deadline:
        progress = False
        for parent in list(root.iter()):
            for i in range(len(parent) - 1, -1, -1):
                child = parent[i]
                del parent[i]
                if still_fails(now()):
                    progress = True
                    break
                parent.insert(i, child)
            if progress or time.monotonic() > deadline:
                break
        if progress:
            continue
        for element in root.iter():
            for name in list(element.attrib):
                value = element.attrib.pop(name)
                if still_fails(now()):
                    progress = True
                else:
                    element.attrib[name] = value
    return now()


def _reduce_lines(text: str, still_fails: Callable[[str], bool], deadline: float) -> str:
    lines = text.splitlines(keepends=True)
    i = 0
    while i < len(lines) and time.monotonic() < deadline:
        trial = lines[:i] + lines[i + 1 :]
        if still_fails("".join(trial)):
            lines = trial
        else:
            i += 1
    return "".join(lines)


# --------------------------------------------------------------------------- a worker


def worker(args: argparse.Namespace) -> int:
    """Run cases ``[first_index, last_index)`` until ``until``; one log line per case.

    The log (``worker-K.log.jsonl``) is appended and flushed case by case, so it
    survives a crash; a restarted worker appends to it."""
    out = Path(args.out)
    current = out / f"worker-{args.worker_id}.current.urdf"
    meta_path = out / f"worker-{args.worker_id}.current.json"
    log_path = out / f"worker-{args.worker_id}.log.jsonl"
    seen: Counter[str] = Counter()  # violation signatures already reduced and saved
    saved = 0
    for rec in _read_log(log_path):
        if "signature" in rec:
            seen[rec["signature"]] += 1
            saved += "file" in rec
    index = args.first_index
    crash_at = int(os.environ.get("KINECHAIN_FUZZ_CRASH_AT", "-1"))  # tests the crash path
    with log_path.open("a", encoding="utf-8") as log:
        while index < args.last_index and time.time() < args.until:
            fuzzer, text, fb, enc = make_case(
                args.seed, index, max_links=args.max_links, known_bugs=args.known_bugs
            )
            current.write_text(text, errors="surrogatepass")
            meta = {
                "fuzzer": fuzzer,
                "seed": args.seed,
                "index": index,
                "floating_base": fb,
                "encoding": enc,
            }
            meta_path.write_text(json.dumps(meta))
            if index == crash_at:
                os.abort()
            kind, detail = run_one(text, fb, index, args.known_bugs, enc)
            rec: dict[str, Any] = {"fuzzer": fuzzer, "index": index, "kind": kind}
            if kind == "RobotLoadError":
                rec["message"] = _normalise(detail)
            if kind.startswith("violation:"):
                sig = signature(kind, detail)
                rec.update(
                    signature=sig,
                    floating_base=fb,
                    encoding=enc,
                    seed=args.seed,
                    message=detail[:2000],
                )
                seen[sig] += 1
                if seen[sig] == 1:  # reduce and save the first of each kind only

                    def still_fails(
                        t: str,
                        sig: str = sig,
                        fb: bool = fb,
                        i: int = index,
                        enc: str | None = enc,
                    ) -> bool:
                        k, d = run_one(t, fb, i, args.known_bugs, enc)
                        return k.startswith("violation:") and signature(k, d) == sig

                    reduced = reduce_urdf(text, still_fails, budget_s=args.reduce_seconds)
                    stem = out / f"violation-w{args.worker_id}-{saved}"
                    saved += 1
                    stem.with_suffix(".urdf").write_text(reduced, errors="surrogatepass")
                    stem.with_suffix(".original.urdf").write_text(text, errors="surrogatepass")
                    rec["file"] = str(stem.with_suffix(".urdf"))
                    stem.with_suffix(".json").write_text(json.dumps(rec, indent=2))
            log.write(json.dumps(rec) + "\n")
            log.flush()
            index += 1
    current.unlink(missing_ok=True)
    meta_path.unlink(missing_ok=True)
    return 0


def _read_log(path: Path) -> list[dict[str, Any]]:
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError:
        return []
    out = []
    for line in lines:
        try:
            out.append(json.loads(line))
        except ValueError:  # a line cut by a crash
            pass
    return out


def _normalise(message: str) -> str:
    m = re.sub(r'"[^"]*"|\[[^\]]*\]', "…", message)
    m = re.sub(r"\s+", " ", m)
    m = re.sub(r"at line \d+ in \S+", "", m)
    return m[:200]


# --------------------------------------------------------------------------- the parent


def campaign(args: argparse.Namespace) -> int:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for pattern in ("worker-*", "violation-*", "crash-*", "summary.json"):
        for old in out.glob(pattern):  # findings of an earlier campaign in this folder
            old.unlink()
    start = time.time()
    until = start + args.minutes * 60 if args.minutes else float("inf")
    total = args.examples if args.examples else 10**12
    workers = max(1, args.workers)
    share = -(-total // workers)
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]),
    }
    merged: dict[str, Any] = {
        "cases": 0,
        "by_fuzzer": {f: Counter() for f in FUZZERS},
        "robot_load_errors": Counter(),
        "violations": [],
        "violation_counts": Counter(),
        "crashes": [],
    }
    # one slot per worker: (process, seed, first, last); restarted after a crash
    slots: dict[int, tuple[subprocess.Popen[bytes], int, int, int]] = {}

    def spawn(k: int, seed: int, first: int, last: int) -> None:
        cmd = [
            sys.executable,
            __file__,
            "--worker-id",
            str(k),
            "--seed",
            str(seed),
            "--first-index",
            str(first),
            "--last-index",
            str(last),
            "--until",
            repr(until),
            "--out",
            str(out),
            "--max-links",
            str(args.max_links),
            "--reduce-seconds",
            str(args.reduce_seconds),
        ] + (["--known-bugs"] if args.known_bugs else [])
        slots[k] = (subprocess.Popen(cmd, env=env), seed, first, last)

    for k in range(workers):
        spawn(k, args.seed, k * share, min(total, (k + 1) * share))
    restarts = 0
    try:
        while slots:
            time.sleep(0.2)
            for k, (proc, seed, _first, last) in list(slots.items()):
                rc = proc.poll()
                if rc is None:
                    continue
                del slots[k]
                if rc == 0:
                    continue
                # a crash: keep the input, restart after it
                current = out / f"worker-{k}.current.urdf"
                meta = out / f"worker-{k}.current.json"
                info = json.loads(meta.read_text()) if meta.exists() else {}
                name = f"crash-w{k}-{len(merged['crashes'])}"
                if current.exists():
                    os.replace(current, out / f"{name}.urdf")
                how = f"signal {signal.Signals(-rc).name}" if rc < 0 else f"exit code {rc}"
                info.update({"how": how, "file": str(out / f"{name}.urdf")})
                (out / f"{name}.json").write_text(json.dumps(info, indent=2))
                merged["crashes"].append(info)
                print(f"worker {k} died ({how}) on case {info.get('index')}; restarting")
                restarts += 1
                if "index" not in info:  # died before its first case: do not loop
                    continue
                next_first = int(info["index"]) + 1
                if next_first < last and time.time() < until and restarts < 50:
                    spawn(k, seed, next_first, last)
    except KeyboardInterrupt:
        for proc, *_ in slots.values():
            proc.terminate()
        for proc, *_ in slots.values():
            proc.wait()
    for log in sorted(out.glob("worker-*.log.jsonl")):
        for rec in _read_log(log):
            merged["cases"] += 1
            merged["by_fuzzer"][rec["fuzzer"]][rec["kind"]] += 1
            if rec["kind"] == "RobotLoadError":
                merged["robot_load_errors"][rec.get("message", "")] += 1
            if "signature" in rec:
                merged["violation_counts"][rec["signature"]] += 1
                if "file" in rec:
                    merged["violations"].append(rec)
    merged["cases"] += len(merged["crashes"])
    elapsed = time.time() - start
    _report(merged, elapsed, out, args)
    return 1 if merged["violation_counts"] or merged["crashes"] else 0


def _report(merged: dict[str, Any], elapsed: float, out: Path, args: argparse.Namespace) -> None:
    for c in merged["crashes"]:  # a crashed case counts as a violation of its fuzzer
        merged["by_fuzzer"].get(c.get("fuzzer"), Counter())["violation:crash"] += 1
    total: Counter[str] = Counter()
    for counts in merged["by_fuzzer"].values():
        total.update(counts)
    cases = merged["cases"]
    print(
        f"\nURDF fuzz campaign: {cases} cases in {elapsed:.0f} s "
        f"({cases / max(elapsed, 1e-9):.0f}/s, {args.workers} workers, seed {args.seed}"
        f"{', known bugs included' if args.known_bugs else ''})"
    )

    def loaded(c: Counter[str]) -> int:
        return sum(v for k, v in c.items() if k.startswith("loaded"))

    def rejected(c: Counter[str]) -> dict[str, int]:
        return {k: v for k, v in c.most_common() if not k.startswith(("loaded", "violation:"))}

    def violations(c: Counter[str]) -> int:
        return sum(v for k, v in c.items() if k.startswith("violation:"))

    print(f"{'fuzzer':<16} {'cases':>8} {'loaded':>8} {'violated':>8}  rejected (by error class)")
    for f in [*FUZZERS, "all"]:
        counts = total if f == "all" else merged["by_fuzzer"][f]
        listed = ", ".join(f"{k} {v}" for k, v in rejected(counts).items()) or "-"
        print(
            f"{f:<16} {sum(counts.values()):>8} {loaded(counts):>8} {violations(counts):>8}  "
            f"{listed}"
        )
    overflows = total.get("loaded (FK overflows)", 0)
    if overflows:
        print(f"  of the loaded: {overflows} with poses that overflow to inf/NaN (lengths ~1e308)")
    if merged["robot_load_errors"]:
        print("\nRobotLoadError (validator passed, Pinocchio refused), most common:")
        for msg, n in merged["robot_load_errors"].most_common(10):
            print(f"  {n:>6}  {msg}")
    counts = merged["violation_counts"]
    print(
        f"\nviolations: {sum(counts.values())} cases, {len(counts)} kinds "
        "(the first case of each kind per worker is reduced and saved)"
    )
    for v in merged["violations"]:
        print(
            f"  {counts[v['signature']]:>6} x {v['kind']} ({v['fuzzer']}, case {v['index']}): "
            f"{v['message'][:150]}"
        )
        print(f"         minimal URDF: {v['file']}")
    print(f"crashes: {len(merged['crashes'])}")
    for c in merged["crashes"]:
        print(f"  {c['how']} ({c.get('fuzzer')}, case {c.get('index')}): {c['file']}")
    summary = {
        "cases": cases,
        "seconds": elapsed,
        "workers": args.workers,
        "seed": args.seed,
        "known_bugs": args.known_bugs,
        "loaded": loaded(total),
        "loaded_with_fk_overflow": overflows,
        "rejected": rejected(total),
        "by_fuzzer": {f: dict(c) for f, c in merged["by_fuzzer"].items()},
        "robot_load_errors": dict(merged["robot_load_errors"].most_common(50)),
        "violations": merged["violations"],
        "violation_counts": dict(counts),
        "crashes": merged["crashes"],
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    print(f"\nsummary: {out / 'summary.json'}")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    budget = p.add_mutually_exclusive_group()
    budget.add_argument("--minutes", type=float, help="run for this long [min]")
    budget.add_argument("--examples", type=int, help="run this many cases")
    p.add_argument("--seed", type=int, default=0, help="campaign seed (default 0)")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="worker processes")
    p.add_argument("--out", default="fuzz-out", help="folder for findings and summary.json")
    p.add_argument("--max-links", type=int, default=16, help="largest random robot [links]")
    p.add_argument("--reduce-seconds", type=float, default=60.0, help="reduction budget [s]")
    p.add_argument("--known-bugs", action="store_true", help="also generate the known-bug inputs")
    # worker mode (internal)
    p.add_argument("--worker-id", type=int, help=argparse.SUPPRESS)
    p.add_argument("--first-index", type=int, default=0, help=argparse.SUPPRESS)
    p.add_argument("--last-index", type=int, default=10**12, help=argparse.SUPPRESS)
    p.add_argument("--until", type=float, default=float("inf"), help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.worker_id is not None:
        return worker(args)
    if not args.minutes and not args.examples:
        args.minutes = 1.0
    return campaign(args)


if __name__ == "__main__":
    sys.exit(main())
