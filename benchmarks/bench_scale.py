"""Scale: ingest a synthetic catalog of one million motors with bounded memory, then query it.

    python benchmarks/bench_scale.py [--parts 1000000] [--keep DIR]

Prints: the ingest time and its peak memory (the ingest runs in a child process, so
``resource.getrusage(RUSAGE_CHILDREN).ru_maxrss`` is its peak RSS alone; target < 1 GiB),
and filtered ``catalog list`` times on the result (target < 1 s), each against a naive
baseline in the same run: ``pandas.read_csv`` of the whole file and a filter in pandas.
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from tests.hardening.fuzzcases import write_synthetic_motors  # noqa: E402

INGEST = textwrap.dedent(
    """
    import sys, time
    from rotorbase.catalog import Catalog
    t = time.perf_counter()
    r = Catalog.open(sys.argv[1], include_bundled=False).ingest([sys.argv[2]], plugin="csv")
    print(time.perf_counter() - t, r.accepted, r.rejected)
    """
)
BASELINE = textwrap.dedent(
    """
    import sys, time, pandas as pd
    t = time.perf_counter()
    df = pd.read_csv(sys.argv[1])
    print(time.perf_counter() - t, len(df))
    """
)


def child(code: str, *args: str) -> tuple[list[str], float]:
    """Run ``code`` in a fresh interpreter; its stdout fields and its peak RSS [MiB]."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    out = subprocess.run([sys.executable, "-c", code, *args], check=True, capture_output=True, text=True).stdout.split()
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    if peak <= before:  # ru_maxrss is the max over all children so far: run the big one first
        peak = before
    return out, peak / 1024.0  # Linux reports KiB


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parts", type=int, default=1_000_000)
    ap.add_argument("--keep", type=Path, default=None, help="work in this directory and keep it")
    args = ap.parse_args(argv)
    work = args.keep or Path(tempfile.mkdtemp(prefix="rotorbase-scale-"))
    src = work / "motors.csv"
    t = time.perf_counter()
    write_synthetic_motors(src, args.parts, seed=0)
    print(f"synthetic file: {args.parts:,} motors, {src.stat().st_size / 2**20:.0f} MiB, written in {time.perf_counter() - t:.1f} s")

    # the baseline first: ru_maxrss of children is a running maximum, so the second
    # child's peak is only visible if it is the larger one (it is the ingest's, below)
    (base_secs, base_rows), base_peak = child(BASELINE, str(src))
    (secs, acc, rej), peak = child(INGEST, str(work / "catalog"), str(src))
    rows = [("rotorbase catalog ingest (validate, provenance, snapshot)", float(secs), peak, f"{int(acc):,} accepted, {int(rej):,} rejected"),
            ("baseline: pandas.read_csv of the same file", float(base_secs), base_peak, f"{int(base_rows):,} rows")]
    print(f"\n{'step':60s} {'time [s]':>9s} {'peak RSS [MiB]':>15s}  notes")
    for name, s, p, note in rows:
        print(f"{name:60s} {s:9.2f} {('-' if p is None else f'{p:.0f}'):>15s}  {note}")
    if peak <= base_peak:
        print("(the ingest peaked no higher than the baseline; its figure is an upper bound)")
    print(f"ingest peak memory {peak:.0f} MiB: {'within' if peak < 1024 else 'OVER'} the 1 GiB target")

    import pandas as pd

    from rotorbase import units as u
    from rotorbase.catalog import Catalog

    cat = Catalog.open(work / "catalog", include_bundled=False)
    queries = {
        "kv 100-200 rpm/V, mass <= 300 g": {"kv": (100 * u.KV_RPM_PER_V, 200 * u.KV_RPM_PER_V), "mass": (None, 0.300)},
        "vendor Vendor007": {"vendor": "Vendor007"},
        "kv 100-200, vendor Vendor007": {"kv": (100 * u.KV_RPM_PER_V, 200 * u.KV_RPM_PER_V), "vendor": "Vendor007"},
    }
    t = time.perf_counter()
    naive = pd.read_csv(src)
    t_naive_load = time.perf_counter() - t
    print(f"\n{'catalog list motor ...':40s} {'rows':>8s} {'rotorbase [s]':>14s} {'pandas filter [s]':>18s}")
    for label, filters in queries.items():
        t = time.perf_counter()
        df = cat.table("motor", filters=filters)
        t_rb = time.perf_counter() - t
        t = time.perf_counter()
        m = pd.Series(True, index=naive.index)
        if "kv" in filters:
            m &= naive["kv_rpm_per_V"].between(100, 200)
        if "mass" in filters:
            m &= naive["mass_g"] <= 300
        if "vendor" in filters:
            m &= naive["vendor"].str.lower() == filters["vendor"].lower()
        n_naive = int(m.sum())
        t_pd = time.perf_counter() - t
        assert n_naive == len(df), (label, n_naive, len(df))
        print(f"{label:40s} {len(df):8,d} {t_rb:14.3f} {t_pd:18.3f}")
    print(f"(the pandas filters run on a table already in memory; loading it took {t_naive_load:.2f} s)")
    t = time.perf_counter()
    res = subprocess.run([sys.executable, "-m", "rotorbase.cli", "catalog", "list", "motor", "--kv", "100:200",
                          "--max-mass", "300g", "--no-bundled", "--catalog", str(work / "catalog"), "--csv"],
                         capture_output=True, text=True)
    t_cli = time.perf_counter() - t
    print(f"\nCLI end to end (python start-up included): rotorbase catalog list motor --kv 100:200 --max-mass 300g --csv: "
          f"{t_cli:.2f} s, {len(res.stdout.splitlines()) - 1:,} rows, exit {res.returncode}")
    if args.keep is None:
        import shutil

        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
