"""Tests of the single-query timings (kinechain.bench.single) and ``kinechain bench --single``:
what each row holds, and which engine served it (timings themselves are benchmarks/')."""

from __future__ import annotations

import json

import pytest

from kinechain.cli import main


def run_json(capsys, argv: list[str], code: int = 0) -> dict:
    assert main(argv) == code, capsys.readouterr().err
    return json.loads(capsys.readouterr().out)


def test_bench_single_prints_each_call_next_to_pinocchio(capsys):
    out = run_json(capsys, ["bench", "--single", "--json"])
    rows = out["single"]
    calls = [r["call"] for r in rows]
    assert "transform('panda_hand', 'panda_link0', array)" in calls
    assert any(c.startswith("fk(") for c in calls) and any(c.startswith("fk_batch(") for c in calls)
    for r in rows:
        assert r["kinechain_us"] > 0 and r["baseline_us"] > 0
        assert r["ratio"] == pytest.approx(r["kinechain_us"] / r["baseline_us"], rel=1e-12)
        assert r["engine"] == "compiled"  # the robot's kernels, compiled before timing
    assert any(c.endswith("1st of pair") for c in calls)


def test_bench_single_times_the_robot_kernels_with_or_without_compiling_first():
    from kinechain.bench.single import run

    rows = run("worked_example_arm", rounds=1, compiled=False)
    assert {r["engine"] for r in rows} == {"compiled"}
    assert all(r["kinechain_us"] > 0 and r["baseline_us"] > 0 for r in rows)
