"""Benchmark: sizing 1,000 missions, vectorised across missions vs one at a time (brentq).

Run from the repository root:

    python benchmarks/bench_sizing.py [--missions 1000] [--loop-sample 40]

The missions are a payload x flight-time grid around examples/agri-quad.toml. The
vectorised path (``size_many``: every step, BEMT included, on arrays over all missions,
the GTOW root by a vectorised Chandrupatla solve) sizes all of them; the baseline
(``size`` per mission: scipy brentq, the same steps on one mission) sizes a sample of
them in the same process, and the time per mission of both is printed with the ratio.
The two agree on the GTOW to the solvers' tolerance, which is checked.
"""

from __future__ import annotations

import argparse
import time
import warnings
from pathlib import Path

import numpy as np

from rotorbase.regressions import load_lawset
from rotorbase.sizing import Mission, size, size_many

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def grid(n):
    base = Mission.from_toml(EXAMPLES / "agri-quad.toml")
    k = int(round(np.sqrt(n)))
    payloads = np.linspace(4.0, 12.0, k)
    times = np.linspace(5.0, 16.0, int(np.ceil(n / k))) * 60.0
    ms = [base.with_value("payload", p).with_value("flight_time", t) for p in payloads for t in times]
    return ms[:n]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--missions", type=int, default=1000)
    ap.add_argument("--loop-sample", type=int, default=40)
    args = ap.parse_args(argv)
    laws = load_lawset("vu2019")
    missions = grid(args.missions)
    warnings.simplefilter("ignore")
    size(missions[0], laws)  # warm-up (imports, caches)

    t0 = time.perf_counter()
    results, failures = size_many(missions, laws, errors="coerce")
    t_vec = time.perf_counter() - t0
    closed = sum(r is not None for r in results)

    rng = np.random.default_rng(0)
    sample = rng.choice(len(missions), size=min(args.loop_sample, len(missions)), replace=False)
    t0 = time.perf_counter()
    loop = {}
    for i in sample:  # the baseline: one mission at a time
        try:
            loop[i] = size(missions[i], laws)
        except Exception:  # noqa: BLE001  (a mission that does not close costs its time too)
            loop[i] = None
    t_loop = time.perf_counter() - t0

    diffs = [abs(loop[i].gtow / results[i].gtow - 1) for i in sample if loop[i] is not None and results[i] is not None]
    per_vec = t_vec / len(missions)
    per_loop = t_loop / len(sample)
    print(f"missions: {len(missions)} (payload 4-12 kg x flight time 5-16 min, agri-quad), closed: {closed}, "
          f"not closing: {len(failures)}")
    print(f"vectorised size_many: {t_vec:.2f} s total, {1e3 * per_vec:.2f} ms per mission")
    print(f"loop of size (brentq), {len(sample)} sampled missions: {t_loop:.2f} s, {1e3 * per_loop:.1f} ms per mission")
    print(f"speed-up per mission: {per_loop / per_vec:.1f} x")
    print(f"largest GTOW difference between the two paths: {max(diffs, default=float('nan')):.2e} (relative)")


if __name__ == "__main__":
    main()
