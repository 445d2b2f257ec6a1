"""Tests of the batched-FK timings (kinechain.bench.batch.bench) and ``kinechain bench``.

What a run measures is a benchmark's business (benchmarks/bench_batch.py times bench); these
tests check what the dict and the command hold."""

from __future__ import annotations

import json

import pytest

from kinechain.batch import backend as batch_backend
from kinechain.bench import batch as batch_bench
from kinechain.errors import ConfigurationError
from kinechain.loading import load

HAVE_NUMBA = batch_backend.numba_available()


def test_bench_smoke() -> None:
    """(Its run time is a benchmark's business: benchmarks/bench_batch.py times bench.)"""
    result = batch_bench.bench(load("ur5"), n=64, budget_s=0.01)
    us = result["us_per_config"]
    assert result["robot"] == "ur5" and result["n"] == 64 and result["links"] == 11
    assert us["kinechain[numpy]"] > 0 and us["pinocchio loop compute"] > 0
    assert ("kinechain[numba]" in us) == HAVE_NUMBA
    assert "pinocchio loop + extract / kinechain" in result["ratios"]
    with pytest.raises(ConfigurationError):
        batch_bench.bench(load("ur5"), n=0)


def test_cli_bench(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    from kinechain.cli import main

    monkeypatch.setattr(batch_bench, "BENCH_BUDGET_S", 0.005)
    assert main(["bench", "ur5", "--n", "40", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["robot"] == "ur5" and result["n"] == 40
    assert result["us_per_config"]["kinechain[numpy]"] > 0
    assert main(["bench", "ur5", "--n", "40"]) == 0
    text = capsys.readouterr().out
    assert "µs per configuration" in text and "pinocchio loop + extract" in text
    assert main(["bench", "no_such_robot"]) == 2
    assert main(["bench", "ur5", "--n", "0"]) == 2
