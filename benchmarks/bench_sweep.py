"""Sweep throughput: missions per second, serial against a dask LocalCluster on this
machine's cores, and how the time grows with the number of missions and the catalog size.

    python benchmarks/bench_sweep.py [--workers N] [--missions 8,16,32]

Every run sizes the same missions through :func:`rotorbase.sizing.sweep.run_sweep`; the
serial run in this process is the baseline of each row (ratio = serial time / time).
The cluster is started once and its start-up time is reported apart. The catalog-size
rows add the recommend step (top-3 builds) on synthetic catalogs
(:func:`rotorbase.sizing.recommend.synthetic.synthetic_catalog`) of growing size.
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
import warnings
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def sweep_file(work: Path, n: int, recommend: bool) -> Path:
    """A [sample] sweep of ``n`` missions around the agriculture quad (payload x flight time)."""
    rec = '\n[recommend]\ntop = 3\nobjective = "mass"\n' if recommend else ""
    p = work / f"bench-{n}-{int(recommend)}.toml"
    p.write_text(
        f'base = "{(REPO / "examples" / "agri-quad.toml").as_posix()}"\nchunk = 4\n'
        f'[sample]\nn = {n}\nmethod = "sobol"\nseed = 1\n'
        'payload = { from = "4 kg", to = "14 kg" }\nflight_time = { from = "8 min", to = "20 min" }\n' + rec,
        encoding="utf-8",
    )
    return p


def timed(fn):
    t = time.perf_counter()
    out = fn()
    return time.perf_counter() - t, out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--missions", default="8,16,32")
    args = ap.parse_args(argv)
    sizes = [int(x) for x in args.missions.split(",")]
    warnings.simplefilter("ignore")

    from dask.distributed import Client, LocalCluster

    from rotorbase.sizing.recommend.synthetic import synthetic_catalog
    from rotorbase.sizing.sweep import load_sweep, run_sweep

    work = Path(tempfile.mkdtemp(prefix="rotorbase-bench-sweep-"))
    # warm-up: the first sizing in a process builds the unit registry and the law set
    run_sweep(load_sweep(sweep_file(work, 2, False)), work / "warm.parquet")
    t_start, cluster = timed(lambda: LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None))
    client = Client(cluster)
    address = cluster.scheduler_address
    run_sweep(load_sweep(sweep_file(work, 2 * args.workers, False)), work / "warm-dask.parquet", scheduler=address)
    print(f"machine: {os.cpu_count()} cores; LocalCluster of {args.workers} worker processes started in {t_start:.1f} s (not counted below)")

    print(f"\n{'sizing only':24s} {'serial [s]':>11s} {'missions/s':>11s} {'dask [s]':>9s} {'missions/s':>11s} {'ratio':>6s}  same table")
    for n in sizes:
        spec = load_sweep(sweep_file(work, n, False))
        ts, a = timed(lambda: run_sweep(spec, work / f"s{n}.parquet"))
        td, b = timed(lambda: run_sweep(spec, work / f"d{n}.parquet", scheduler=address))
        same = a.drop(columns="warnings").equals(b.drop(columns="warnings"))
        print(f"{n:4d} missions{'':14s} {ts:11.2f} {n / ts:11.2f} {td:9.2f} {n / td:11.2f} {ts / td:6.2f}  {same}")

    n = sizes[0]
    print(f"\n{'+ recommend, catalog':24s} {'parts':>7s} {'serial [s]':>11s} {'missions/s':>11s} {'dask [s]':>9s} {'ratio':>6s}  ({n} missions, top 3)")
    for scale in (1, 4, 16):
        tables = synthetic_catalog(40 * scale, 20 * scale, 15 * scale, 10 * scale, seed=scale)
        parts = sum(len(t) for t in tables.values())
        spec = load_sweep(sweep_file(work, n, True))
        ts, a = timed(lambda: run_sweep(spec, work / f"rs{scale}.parquet", tables=tables))
        td, b = timed(lambda: run_sweep(spec, work / f"rd{scale}.parquet", scheduler=address, tables=tables))
        assert a.drop(columns="warnings").equals(b.drop(columns="warnings"))
        print(f"synthetic x{scale:<14d} {parts:7d} {ts:11.2f} {n / ts:11.2f} {td:9.2f} {ts / td:6.2f}")
    client.close()
    cluster.close()
    shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
