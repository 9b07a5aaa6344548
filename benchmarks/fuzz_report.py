"""A bigger hardening campaign than the test suite runs; prints the README figures.

    python benchmarks/fuzz_report.py [--cases 1000] [--kills 20] [--seed 0]

Ingest fuzzing: ``--cases`` hostile files (tests/hardening/fuzzcases.py: nasty cells,
duplicates, encodings, truncation, binary garbage, bad units and mappings) go through
the real ``Catalog.ingest`` into one catalog, each checked for the guarantees (no
exception but a RotorbaseError, previous contents unchanged, every row accounted for).
Faults: ``--kills`` times, a child process ingesting 100,000 parts is SIGKILLed at a
random moment, and the catalog is reopened and compared with its previous contents.
"""

from __future__ import annotations

import argparse
import random
import signal
import subprocess
import sys
import tempfile
import time
import traceback
import warnings
from collections import Counter
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from tests.hardening import fuzzcases as fc  # noqa: E402

CHILD = "import sys\nfrom rotorbase.catalog import Catalog\ncat = Catalog.open(sys.argv[1], include_bundled=False)\n" \
        "print('start', flush=True)\ncat.ingest(sys.argv[2:], plugin='csv')\n"


def fuzz(n: int, seed: int, work: Path) -> Counter:
    from hypothesis import HealthCheck, given, seed as hseed, settings

    cat = fc.seeded_catalog(work)
    seen: Counter = Counter()
    first: dict[str, str] = {}

    @hseed(seed)
    @settings(max_examples=n, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(case=fc.cases())
    def run(case):
        seen["cases"] += 1
        seen["kind:" + case.kind] += 1
        try:
            seen[fc.check_case(cat, work / "w", case)] += 1
        except AssertionError:
            seen["corruption"] += 1
            first.setdefault("corruption", traceback.format_exc())
        except Exception:  # anything but a RotorbaseError would be a traceback for the user
            seen["traceback"] += 1
            first.setdefault("traceback", traceback.format_exc())

    run()
    for k, tb in first.items():
        print(f"first {k}:\n{tb}", file=sys.stderr)
    return seen


def kills(n: int, seed: int, work: Path) -> Counter:
    cat = fc.seeded_catalog(work)
    big = fc.write_synthetic_motors(work / "src" / "big.csv", 100_000, seed=seed)
    rng = random.Random(seed)
    out: Counter = Counter()

    def state():
        from rotorbase.catalog import Catalog

        df = Catalog.open(cat.root, include_bundled=False).table("motor")
        return df.sort_values(["source_file", "vendor", "model"], kind="stable").reset_index(drop=True)

    before = state()
    for _ in range(n):
        proc = subprocess.Popen([sys.executable, "-c", CHILD, str(cat.root), str(big)], stdout=subprocess.PIPE, text=True)
        proc.stdout.readline()
        time.sleep(rng.uniform(0.0, 1.5))
        killed = proc.poll() is None
        if killed:
            proc.send_signal(signal.SIGKILL)
        proc.wait()
        out["kills" if killed else "finished before the kill"] += 1
        try:
            now = state()
        except Exception:
            out["unreadable"] += 1
            continue
        seed_ok = now[now.source_file == "seed.csv"].reset_index(drop=True).equals(before[before.source_file == "seed.csv"].reset_index(drop=True))
        whole = len(now) in (len(fc.SEED_ROWS), len(fc.SEED_ROWS) + 100_000)
        if not (seed_ok and whole):
            out["corruption"] += 1
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=1000)
    ap.add_argument("--kills", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    with tempfile.TemporaryDirectory(prefix="rotorbase-fuzz-") as d:
        t = time.perf_counter()
        f = fuzz(args.cases, args.seed, Path(d) / "fuzz")
        t_f = time.perf_counter() - t
        t = time.perf_counter()
        k = kills(args.kills, args.seed, Path(d) / "kill") if args.kills else Counter()
        t_k = time.perf_counter() - t
    kinds = ", ".join(f"{key[5:]} {v}" for key, v in sorted(f.items()) if key.startswith("kind:"))
    print(f"ingest fuzzing: {f['cases']} cases, {f['traceback']} tracebacks, {f['corruption']} corruptions ({t_f:.0f} s)")
    print(f"  mutations: {kinds}")
    print(f"  outcomes: {f['ingested']} ingested, {f['empty']} read with no part accepted, {f['failed']} file reported failed, "
          f"{f['error']} user errors")
    if args.kills:
        print(f"faults: {k['kills']} SIGKILLs mid-ingest (+{k['finished before the kill']} runs that finished first), "
              f"{k['unreadable']} unreadable catalogs, {k['corruption']} corruptions ({t_k:.0f} s)")
    sys.exit(1 if f["traceback"] or f["corruption"] or k["corruption"] or k["unreadable"] else 0)


if __name__ == "__main__":
    main()
