"""The catalog benchmark runs end to end on a tiny synthetic catalog (not a timing test)."""

from __future__ import annotations

import importlib.util

import pytest


@pytest.mark.slow
def test_bench_catalog_smoke(repo, capsys):
    spec = importlib.util.spec_from_file_location("bench_catalog", repo / "benchmarks" / "bench_catalog.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    assert bench.main(["--parts", "1000", "--no-drivecalc", "--repeat", "1"]) == 0
    out = capsys.readouterr().out
    assert "ingest 1,000 synthetic parts" in out and "filtered list" in out and "peak resident memory" in out
    assert "WARNING" not in out  # the filtered list and the naive mask found the same rows
