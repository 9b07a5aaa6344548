"""Recommender benchmarks, each against a baseline run in the same process.

1. Whole-build evaluations per second: rotorbase.sizing.recommend.evaluate on arrays of
   random builds (every operating point, the mission, the mass closure and all 14
   limits) against a plain Python loop over the same builds doing the same arithmetic
   with the math module.
2. A full search on a synthetic catalog of 1,000 motors x 500 propellers x 300 packs
   x 100 ESCs (objective mass, top 10), against brute force: brute force on the whole
   space would take hours, so it is timed on a random subsample of combinations and
   scaled to the whole space (stated in the output); exactness itself is proven by the
   tests on sub-catalogs.

    python benchmarks/bench_recommend.py [--builds 2000000] [--quick]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from rotorbase.sizing.recommend import search as S
from rotorbase.sizing.recommend.evaluate import LIMIT_NAMES, Requirements, evaluate
from rotorbase.sizing.recommend.parts import prepare_parts
from rotorbase.sizing.recommend.synthetic import synthetic_catalog


def _requirements():
    return Requirements(rotor_count=4, payload_mass=5.0, avionics_mass=0.5, payload_power=20.0, avionics_power=10.0,
                        flight_time=20 * 60.0, min_cells=3, max_cells=12)


def _loop_one(parts, req, im, ip, ie, ib):
    """One build, scalar Python: the same physics as evaluate() (hover, full throttle, limits)."""
    mo, pr, es, ba, tab = parts.motor, parts.prop, parts.esc, parts.battery, parts.table
    g = tab.speeds
    step = math.log(g[1] / g[0])

    def coef(w):
        x = min(max(math.log(max(w, g[0]) / g[0]) / step, 0.0), g.size - 1.000001)
        i = int(x)
        f = x - i
        ct = tab.ct[ip, i] + f * (tab.ct[ip, i + 1] - tab.ct[ip, i])
        cp = tab.cp[ip, i] + f * (tab.cp[ip, i + 1] - tab.cp[ip, i])
        return ct, cp

    n = req.rotor_count
    m = (req.fixed_mass + n * (mo["mass"][im] + pr["mass"][ip] + es["mass"][ie]) + ba["mass"][ib]) / req.closure_divisor
    kv, rm, i0r, wref = mo["kv"][im], mo["rm"][im], mo["i0"][im], mo["w_ref"][im]
    kt0, kq0, re = pr["kt0"][ip], pr["kq0"][ip], es["resistance"][ie]
    v_oc, r_b = ba["voltage"][ib], ba["resistance"][ib]

    def i0(w):
        return i0r * math.sqrt(abs(w / wref)) if math.isfinite(wref) else i0r

    thrust = m * 9.80665 / n
    w = math.sqrt(thrust / (kt0 * pr["ct_ref"][ip]))
    for _ in range(3):
        w = math.sqrt(thrust / (kt0 * coef(w)[0]))
    cp = coef(w)[1]
    cur = kq0 * cp * w * w * kv + i0(w)
    vm = w / kv + cur * rm
    p = n * cur * (vm + cur * re) + req.auxiliary_power
    disc = v_oc * v_oc - 4 * r_b * p
    i_bat = 2 * p / (v_oc + math.sqrt(disc)) if disc >= 0 else math.inf
    v_bus = v_oc - r_b * i_bat
    thr = (vm + cur * re) / v_bus
    usable = ba["capacity"][ib] * req.usable_fraction
    t_hover = usable / i_bat
    r_tot = rm + re + n * r_b
    wf = 0.8 * kv * v_oc
    for _ in range(4):
        cp = coef(wf)[1]
        a, b, c = kq0 * cp * kv * r_tot, 1 / kv, i0(wf) * r_tot + r_b * req.auxiliary_power / v_oc - v_oc
        wf = -2 * c / (b + math.sqrt(max(b * b - 4 * a * c, 0.0))) if c < 0 else 0.0
    ct, cp = coef(wf)
    i_f = kq0 * cp * wf * wf * kv + i0(wf)
    tw = n * kt0 * ct * wf * wf / (m * 9.80665)
    checks = (tw >= req.load_factor, thr <= req.hover_throttle_limit, wf * pr["diameter"][ip] / 2 / req.speed_of_sound <= req.max_tip_mach,
              t_hover >= req.flight_time, not (es["continuous"][ie] < max(1.2 * cur, i_f)), not (es["burst"][ie] < 1.1 * i_f),
              not (ba["max_current"][ib] < 1.1 * n * i_f), not (mo["max_current"][im] < i_f))
    return m, t_hover, all(checks)


def bench_evaluate(parts, req, n_builds, n_loop):
    rng = np.random.default_rng(0)
    sizes = (parts.motor["kv"].size, parts.prop["diameter"].size, parts.esc["mass"].size, parts.battery["mass"].size)
    idx = [rng.integers(0, s, n_builds) for s in sizes]
    evaluate(parts, req, *(a[:1000] for a in idx))  # warm-up
    t0, c0 = time.perf_counter(), time.process_time()
    chunk = 1 << 18
    for s in range(0, n_builds, chunk):
        met = evaluate(parts, req, *(a[s : s + chunk] for a in idx))
        ok = np.ones(met["gtow"].size, bool)
        for name in LIMIT_NAMES:
            ok &= ~(met["margins"][name] < 0)
    t_vec, c_vec = time.perf_counter() - t0, time.process_time() - c0
    t0, c0 = time.perf_counter(), time.process_time()
    for k in range(n_loop):
        _loop_one(parts, req, *(int(a[k]) for a in idx))
    t_loop, c_loop = time.perf_counter() - t0, time.process_time() - c0
    print("(rates per CPU-second of this process, single-threaded numpy; wall-clock rates in brackets: the machine is shared)")
    vec_rate, loop_rate = n_builds / c_vec, n_loop / c_loop
    print(f"whole-build evaluation, vectorised: {n_builds:,} builds in {c_vec:.2f} s CPU = {vec_rate / 1e6:.2f} million builds/s "
          f"[{n_builds / t_vec / 1e6:.2f} wall]")
    print(f"plain Python loop (same physics, {n_loop:,} builds): {loop_rate / 1e3:.1f} thousand builds/s [{n_loop / t_loop / 1e3:.1f} wall]")
    print(f"speed-up: {vec_rate / loop_rate:.0f} x")


def bench_search(sizes, sample):
    cat = synthetic_catalog(*sizes, seed=42)
    req = _requirements()
    t0 = time.perf_counter()
    parts = prepare_parts(cat["motor"], cat["propeller"], cat["esc"], cat["battery"], req)
    t_prep = time.perf_counter() - t0
    t0, c0 = time.perf_counter(), time.process_time()
    res = S.search(parts, req, objective="mass", top=10)
    t_search, c_search = time.perf_counter() - t0, time.process_time() - c0
    total = res.total
    print(f"\nsynthetic catalog {sizes[0]} motors x {sizes[1]} props x {sizes[2]} packs x {sizes[3]} ESCs: "
          f"{total:,} combinations ({parts.battery['mass'].size} battery arrangements)")
    print(f"search (exact top 10, mass): {c_search:.2f} s CPU [{t_search:.2f} s wall] (+ {t_prep:.2f} s preparing the part arrays and propeller tables); "
          f"fully evaluated {res.evaluated:,}, skipped by the bound {res.not_evaluated:,}, feasible found {res.feasible_count:,}")
    rng = np.random.default_rng(1)
    flat = rng.integers(0, total, sample)
    n_m, n_p, n_e, n_b = (parts.motor["kv"].size, parts.prop["diameter"].size, parts.esc["mass"].size, parts.battery["mass"].size)
    im, ip, ib, ie = np.unravel_index(flat, (n_m, n_p, n_b, n_e))
    c0 = time.process_time()
    for s in range(0, sample, S.CHUNK):
        met = evaluate(parts, req, im[s : s + S.CHUNK], ip[s : s + S.CHUNK], ie[s : s + S.CHUNK], ib[s : s + S.CHUNK])
        S.first_failure(met["margins"])
    t_sample = time.process_time() - c0
    t_brute = t_sample * total / sample
    print(f"brute force: {sample:,} random combinations in {t_sample:.2f} s CPU, scaled to the whole space: {t_brute:,.0f} s "
          f"({t_brute / 3600:.1f} h); the search is {t_brute / c_search:,.0f} x faster")
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--builds", type=int, default=4_000_000)
    ap.add_argument("--loop", type=int, default=20_000)
    ap.add_argument("--quick", action="store_true", help="a 10x smaller catalog for the search benchmark")
    args = ap.parse_args(argv)
    cat = synthetic_catalog(200, 100, 60, 30, seed=7)
    req = _requirements()
    parts = prepare_parts(cat["motor"], cat["propeller"], cat["esc"], cat["battery"], req)
    bench_evaluate(parts, req, args.builds, args.loop)
    sizes = (100, 50, 30, 10) if args.quick else (1000, 500, 300, 100)
    bench_search(sizes, 2_000_000)


if __name__ == "__main__":
    main()
