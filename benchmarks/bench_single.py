"""Single queries next to raw Pinocchio (issues 19 and 26), in one process per code version.

    python benchmarks/bench_single.py [--robot panda] [--before /tmp/old] [--json]

Prints each kinechain call next to its raw Pinocchio baseline (timed alternately in the
same process), the ratio and the target, with the robot's kernels serving every query
(:func:`kinechain.bench.single.run`), and the N at which one ``fk_batch`` of N
configurations beats N ``fk`` calls.

``--before DIR``: also time the checkout in DIR (``git worktree add DIR <commit>``), in
a child process with ``PYTHONPATH=DIR``, alternating with this checkout (two rounds
each, ``--alternations``), and print them side by side: an older checkout is timed twice,
with Pinocchio serving single queries (its default) and after its ``robot.warm_up()``. The timing module is read from this checkout, so
both versions are timed by the same code, on the registry robot built without its declared
sensors (older checkouts read the sensor file differently).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]
BENCH = HERE / "kinechain" / "bench" / "single.py"

_CHILD = """
import importlib.util, json, sys
spec = importlib.util.spec_from_file_location("bench_single", sys.argv[1])
bench = importlib.util.module_from_spec(spec); spec.loader.exec_module(bench)
import kinechain
plain = bench.run(sys.argv[2], compiled=False)  # the registry robot, no declared sensors
rows = bench.run(sys.argv[2])
print(json.dumps({"rows": rows, "plain": plain, "kinechain": kinechain.__file__}))
"""


def _child(root: Path, robot: str) -> tuple[list[dict], list[dict]]:
    env = dict(os.environ, PYTHONPATH=str(root))
    out = subprocess.run(
        [sys.executable, "-c", _CHILD, str(BENCH), robot],
        env=env, cwd="/", capture_output=True, text=True, check=True,
    )  # fmt: skip
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result["kinechain"].startswith(str(root)), result["kinechain"]
    return result["rows"], result["plain"]


def _best(runs: list[list[dict]]) -> list[dict]:
    """Per call, the run with the lowest kinechain time (its baseline from the same run)."""
    best: dict[str, dict] = {}
    for rows in runs:
        for r in rows:
            if r["call"] not in best or r["kinechain_us"] < best[r["call"]]["kinechain_us"]:
                best[r["call"]] = r
    return list(best.values())


def _compare(before: list[dict], after: list[dict]) -> str:
    old = {r["call"]: r for r in before}
    head = f"{'call':52} {'before us':>9} {'ratio':>6} {'after us':>9} {'ratio':>6} {'target':>7}"
    lines = [head, "-" * len(head)]
    for r in after:
        b = old.get(r["call"])
        bt = f"{b['kinechain_us']:9.2f} {b['ratio']:6.2f}" if b else f"{'-':>9} {'-':>6}"
        goal = "-" if r["target"] is None else f"<={r['target']:g}"
        lines.append(f"{r['call']:52} {bt} {r['kinechain_us']:9.2f} {r['ratio']:6.2f} {goal:>7}")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="panda")
    parser.add_argument("--before", type=Path, help="an older checkout to time alongside")
    parser.add_argument("--json", action="store_true")
    parser.add_argument(
        "--alternations", type=int, default=2, help="child runs per checkout (--before)"
    )
    args = parser.parse_args()
    sys.path.insert(0, str(HERE))
    from kinechain.bench.single import crossover, format_rows

    if args.before is None:
        import kinechain

        robot = kinechain.load(args.robot)
        from kinechain.bench.single import run

        rows = run(args.robot, robot=robot)
        if args.json:
            print(json.dumps({"compiled": rows}, indent=1))
            return
        print("the robot's kernels serving fk, transform, at, jacobian and fk_batch:")
        print(format_rows(rows))
        print(f"fk_batch beats a loop of fk from N = {crossover(robot)}")
        return
    before, plain, after = [], [], []
    for _ in range(args.alternations):  # alternate, so both see the same machine load
        rows, old_default = _child(args.before.resolve(), args.robot)
        before.append(rows)
        plain.append(old_default)
        after.append(_child(HERE, args.robot)[0])
    b, p, a = _best(before), _best(plain), _best(after)
    if args.json:
        print(json.dumps({"before": b, "before_pinocchio": p, "after": a}, indent=1))
        return
    print(f"before (Pinocchio serving): {args.before}\n{format_rows(p)}\n")
    print(f"before (after warm_up): {args.before}\n{format_rows(b)}\n\nafter: {HERE}")
    print(f"{format_rows(a)}\n\nbefore's default (Pinocchio) -> after:\n{_compare(p, a)}")
    print(f"\nbefore after warm_up -> after:\n{_compare(b, a)}")


if __name__ == "__main__":
    main()
