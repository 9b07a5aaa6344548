"""Whole-build evaluation with the real parts: operating points, mass closure, limits.

A build is one motor, one propeller and one ESC per rotor, and a battery made of
``packs`` identical packs (``series_packs`` in series x ``parallel_packs`` in
parallel). Everything here is vectorised over arrays of builds given as index
arrays into the part arrays of :class:`Parts`; no Python loop over parts.

Mass closure. With real parts every mass is known except structure and wires, which
are fractions of the take-off weight, so the fixed point
GTOW = payload + avionics + N (motor + ESC + propeller) + packs + (s + w) GTOW
has the closed-form solution below (exact, no iteration).

Operating points (per rotor, the N branches in parallel on one battery):
- hover: thrust = weight / N -> propeller speed (CT(omega) fixed point) -> torque ->
  motor current and voltage (Drela model, :mod:`rotorbase.sizing.motor`) -> electrical
  power; the battery current follows from P = (V_oc - R_b I) I (sag), the throttle from
  the bus voltage;
- full throttle: d = 1, V_motor = V_oc - R_b (N I + I_pa) - R_esc I, solved as a quadratic
  in omega with CP and I0 frozen, refreshed by fixed-point iteration and extrapolated
  by Aitken's delta-squared (the recommender's
  fast path; :func:`rotorbase.sizing.motor.operating_point` is the bracketed reference
  it is tested against);
- mission segments: each is a thrust level for a duration (hover, climb, forward
  flight as the vector sum of weight and drag, spraying as the payload at the
  segment's mid-points, full throttle) and adds current x time to the charge drawn.

Implementation: whatever depends on one part only is derived once per (parts,
requirements) and cached on the parts (:class:`_Derived`: no-load-current coefficients,
log propeller constants, flattened CT/CP tables with their interval increments, the frame
margin and tip-speed factor per propeller, usable charge per battery, the cell-range
margins per part and distinct cell count), packed into one contiguous matrix per part
kind. The per-build work is compiled by numba (:func:`_evaluate_kernel`) and runs over
batches of :data:`BATCH` builds: each stage (a Newton step of the hover point, a
refresh of the full-throttle point, a mission segment, the margins) is a short loop
over the batch's contiguous scratch arrays that LLVM vectorises (SIMD, with the
vectorisable log and exp of :mod:`._vecmath`), the part and table lookups being separate
gather loops; the outputs are written once, with the verdict (the first failing limit).
The earlier whole-array numpy version made ~250 passes over memory per build and ran
at about half the rate (benchmarks/bench_recommend.py times this against a plain Python
loop doing the same arithmetic, after checking they agree to 1e-9). The part arrays of
a :class:`Parts` must not be modified in place after its first evaluation (make a new
:class:`Parts` instead). The kernels are compiled on first use (about 25 s) and cached
on disk (numba ``cache=True``), so later runs start at once.

Battery open-circuit voltage is the cells' nominal voltage (3.7 V per LiPo cell unless
the catalog says otherwise), so thrust-to-weight and hover throttle are judged at the
middle of the discharge, under sag; at the end of the discharge the margins are smaller.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np
from numba import literal_unroll

from rotorbase import units as u
from rotorbase.sizing import motor as mm

from ._vecmath import compiled
from ._vecmath import exp as _exp
from ._vecmath import log as _log

G = u.STANDARD_GRAVITY

#: The limits every build is checked against, in the order a failure is attributed.
#: Each margin is relative: value >= 0 passes, -0.12 means 12 % short of the limit.
LIMITS = (
    ("prop_frame", "propeller diameter within the frame limits"),
    ("prop_motor_range", "propeller diameter within the motor's rated range"),
    ("cells_motor", "cell count within the motor's rated range and maximum voltage"),
    ("cells_esc", "cell count within the ESC's rated range and maximum voltage"),
    ("thrust_to_weight", "thrust-to-weight at full throttle >= load factor"),
    ("hover_throttle", "hover throttle <= limit"),
    ("tip_mach", "tip Mach at full throttle <= limit"),
    ("prop_speed", "full-throttle speed <= propeller's rated speed"),
    ("endurance", "usable battery charge >= charge the mission draws"),
    ("motor_current", "full-throttle current <= motor's max current"),
    ("motor_power", "full-throttle input power <= motor's max power"),
    ("esc_continuous", "ESC continuous rating >= margin x sustained and >= full-throttle current"),
    ("esc_burst", "ESC burst rating >= margin x full-throttle current"),
    ("battery_current", "battery C-rating current >= margin x full-throttle current"),
)
LIMIT_NAMES = tuple(n for n, _ in LIMITS)


@dataclass(frozen=True)
class Segment:
    """One thrust level of a mission, flown for a duration.

    duration [s]; thrust_ratio: thrust over weight (1 for hover, > 1 for climb);
    mass_drop: payload already released at this point [kg]; drag: horizontal drag to
    balance (forward flight) [N]; climb_rate: vertical speed [m/s]; speed: airspeed
    [m/s]; full_throttle: flown at full throttle.

    Power charged: the static rotor at the thrust sqrt(W^2 + D^2) plus the work rate
    T v_climb + D V, with no credit for the induced-power relief of forward flight
    (conservative at spraying speeds).
    """

    duration: float
    thrust_ratio: float = 1.0
    mass_drop: float = 0.0
    drag: float = 0.0
    climb_rate: float = 0.0
    speed: float = 0.0
    full_throttle: bool = False
    label: str = "hover"


@dataclass(frozen=True)
class Requirements:
    """What a build must do, in SI units (from a mission file through :mod:`.mission`).

    Defaults are stated and documented in the CLI help and README.
    """

    rotor_count: int
    payload_mass: float  # [kg]
    avionics_mass: float = 0.0  # [kg]
    payload_power: float = 0.0  # [W]
    avionics_power: float = 0.0  # [W]
    flight_time: float = 0.0  # required hover time [s] (informative when segments are given)
    segments: tuple[Segment, ...] = ()
    load_factor: float = 1.8  # [-] full-throttle thrust / weight
    min_cells: int = 1
    max_cells: int = 14
    structure_fraction: float = 0.20  # of GTOW
    wire_fraction: float = 0.05  # of GTOW
    usable_fraction: float = 0.80  # of rated capacity
    density: float = 1.225  # [kg/m^3]
    speed_of_sound: float = 340.3  # [m/s]
    max_tip_mach: float = 0.7  # [-]
    min_diameter: float = 0.0  # [m] frame
    max_diameter: float = math.inf  # [m] frame
    hover_throttle_limit: float = 0.8  # [-]
    esc_sustained_margin: float = 1.2  # ESC continuous >= this x highest sustained current
    esc_burst_margin: float = 1.1  # ESC burst >= this x full-throttle current
    battery_margin: float = 1.1  # C-rating current >= this x full-throttle current
    max_parallel_packs: int = 2
    max_series_packs: int = 4
    cell_max_voltage: float = 4.2  # [V] for the voltage limits of motors and ESCs
    esc_burst_default: float = 1.1  # burst = this x continuous when unknown (Vu 2019: 1.1-1.7)
    no_load_exponent: float = mm.NO_LOAD_EXPONENT

    @property
    def fixed_mass(self) -> float:
        return self.payload_mass + self.avionics_mass

    @property
    def auxiliary_power(self) -> float:
        return self.payload_power + self.avionics_power

    @property
    def closure_divisor(self) -> float:
        return 1.0 - self.structure_fraction - self.wire_fraction

    def mission_segments(self) -> tuple[Segment, ...]:
        return self.segments or (Segment(self.flight_time),)


@dataclass(frozen=True)
class Parts:
    """Part arrays of one catalog, in SI, ready for vectorised evaluation.

    ``motor``, ``prop``, ``esc``, ``pack`` are dicts of equal-length arrays; ``battery``
    holds the battery configurations (pack index x series packs x parallel packs).
    ``table`` is the :class:`~.propeller.PropellerTable` of the propellers.
    ``assumptions`` lists every fallback used (e.g. a law for a missing resistance).
    """

    motor: dict
    prop: dict
    esc: dict
    battery: dict
    table: object
    assumptions: tuple = field(default=())


def gtow(parts: Parts, req: Requirements, im, ip, esc_mass, ib):
    """Take-off mass of builds, closed with the structure and wire fractions. [kg]"""
    n = req.rotor_count
    total = req.fixed_mass + n * (parts.motor["mass"][im] + parts.prop["mass"][ip] + esc_mass) + parts.battery["mass"][ib]
    return total / req.closure_divisor


# Rows of the part matrices handed to the compiled kernels (one row per field, one
# column per part: a gather is one load from a contiguous row).
_MOT = ("mass", "kv", "rm", "i0a", "i0b", "min_prop", "max_prop", "min_cells", "max_cells", "max_voltage", "max_current", "max_power", "price")
_PROP = ("mass", "ln_kt0", "half_ln_ct_ref", "kq0", "kt0", "frame", "tip_factor", "diameter", "max_speed", "price")
_ESC = ("mass", "resistance", "continuous", "burst", "price", "min_cells", "max_cells", "max_voltage")
_BAT = ("mass", "voltage", "resistance", "usable", "series", "max_current", "price", "s_index")
(M_MASS, M_KV, M_RM, M_I0A, M_I0B, M_MINP, M_MAXP, M_MINC, M_MAXC, M_VMAX, M_IMAX, M_PMAX, M_PRICE) = range(len(_MOT))
(P_MASS, P_LNKT0, P_HLNCT, P_KQ0, P_KT0, P_FRAME, P_TIP, P_DIA, P_WMAX, P_PRICE) = range(len(_PROP))
(E_MASS, E_R, E_CONT, E_BURST, E_PRICE, E_MINC, E_MAXC, E_VMAX) = range(len(_ESC))
(B_MASS, B_V, B_R, B_USABLE, B_SERIES, B_IMAX, B_PRICE, B_SIDX) = range(len(_BAT))
# Scalars of the requirements, in one float array.
_SCALARS = ("rotor_count", "ln_rotor_count", "fixed_mass", "closure_divisor", "auxiliary_power", "no_load_exponent", "load_factor",
            "hover_throttle_limit", "max_tip_mach", "esc_sustained_margin", "esc_burst_margin", "battery_margin",
            "cell_max_voltage", "prop_range_unknown", "inv", "off", "gmax", "n_series")
(S_N, S_LNN, S_FIXED, S_DIV, S_AUX, S_ALPHA, S_LOAD, S_THR, S_TIP, S_ESCM, S_BURSTM, S_BATM, S_CELLV, S_PRU, S_INV, S_OFF, S_GMAX,
 S_NS) = range(len(_SCALARS))
# Columns of the mission-segment matrix.
(G_DUR, G_RATIO, G_DROP, G_DRAG, G_CLIMB, G_SPEED, G_FULL, G_PLAIN) = range(8)


def _matrix(fields: dict, names) -> np.ndarray:
    return np.ascontiguousarray(np.vstack([np.asarray(fields[k], dtype=float) for k in names]))


class _Derived:
    """Per-part arrays derived once per (parts, requirements), cached on the parts.

    Everything of a build that depends on one part only is computed here on the part
    arrays (no-load-current coefficients, log propeller constants, the frame margin and
    tip-speed factor per propeller, usable charge per battery), and packed with the
    catalog values into one contiguous matrix per part kind for the compiled kernels.
    The propeller tables are flattened with their per-interval increments, so that a
    lookup is an index computation and two loads per coefficient.
    """

    def __init__(self, parts: Parts, req: Requirements):
        mot, prop, esc, bat, tab = parts.motor, parts.prop, parts.esc, parts.battery, parts.table
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            alpha = float(req.no_load_exponent)
            # No-load current I0(omega) = i0a omega**alpha + i0b (Drela's I0 scaled from
            # the speed it was measured at; i0b = I0 when that speed is unknown).
            wref = np.abs(mot["w_ref"])
            known = ~np.isnan(wref) & (wref != 0)
            m = dict(mot, i0a=np.where(known, mot["i0"] / wref**alpha, 0.0), i0b=np.where(known, 0.0, mot["i0"]))
            dia = prop["diameter"]
            frame = np.minimum(req.max_diameter / dia - 1.0, dia / req.min_diameter - 1.0 if req.min_diameter > 0 else np.inf)
            p = dict(prop, ln_kt0=np.log(prop["kt0"]), half_ln_ct_ref=0.5 * np.log(prop["ct_ref"]), frame=frame,
                     tip_factor=dia / 2.0 / req.speed_of_sound)
            # Cell-range margins tabulated per part and distinct cell count (two lookups
            # per build instead of seven).
            s_values, s_index = np.unique(bat["series"], return_inverse=True)
            b = dict(bat, usable=bat["capacity"] * req.usable_fraction, s_index=s_index.astype(float))
            sv = s_values[None, :]
            self.cells_motor = _cells_margin(sv, mot["min_cells"][:, None], mot["max_cells"][:, None], mot["max_voltage"][:, None], req.cell_max_voltage).ravel()
            self.cells_esc = _cells_margin(sv, esc["min_cells"][:, None], esc["max_cells"][:, None], esc["max_voltage"][:, None], req.cell_max_voltage).ravel()
            self.motor, self.prop, self.esc, self.battery = _matrix(m, _MOT), _matrix(p, _PROP), _matrix(esc, _ESC), _matrix(b, _BAT)
            g = tab.speeds.size
            self.base = np.arange(dia.size, dtype=np.intp) * g
            self.ctf = np.ascontiguousarray(tab.ct, dtype=float).ravel()
            self.cpf = np.ascontiguousarray(tab.cp, dtype=float).ravel()
            pad = np.zeros((tab.ct.shape[0], 1))
            self.dctf = np.concatenate([np.diff(tab.ct, axis=1), pad], axis=1).ravel()
            self.dcpf = np.concatenate([np.diff(tab.cp, axis=1), pad], axis=1).ravel()
            inv = 1.0 / tab.log_step
            prop_range_unknown = not (np.isfinite(mot["min_prop"]).any() or np.isfinite(mot["max_prop"]).any())
            values = dict(rotor_count=req.rotor_count, ln_rotor_count=math.log(req.rotor_count), fixed_mass=req.fixed_mass,
                          closure_divisor=req.closure_divisor, auxiliary_power=req.auxiliary_power, no_load_exponent=alpha,
                          load_factor=req.load_factor, hover_throttle_limit=req.hover_throttle_limit, max_tip_mach=req.max_tip_mach,
                          esc_sustained_margin=req.esc_sustained_margin, esc_burst_margin=req.esc_burst_margin,
                          battery_margin=req.battery_margin, cell_max_voltage=req.cell_max_voltage,
                          prop_range_unknown=float(prop_range_unknown), inv=inv, off=-(math.log(tab.speeds[0]) * inv), gmax=g - 1.000001,
                          n_series=s_values.size)
            self.scalars = np.array([values[k] for k in _SCALARS], dtype=float)
            self.price_unknown = any(bool(np.isnan(np.asarray(x["price"], dtype=float)).all()) for x in (mot, prop, bat))
            segs = req.mission_segments()
            self.segments = np.array([[s.duration, s.thrust_ratio, s.mass_drop, s.drag, s.climb_rate, s.speed, float(s.full_throttle),
                                       float(not s.full_throttle and s.thrust_ratio == 1.0 and s.mass_drop == 0.0 and s.drag == 0.0 and s.climb_rate == 0.0)]
                                      for s in segs], dtype=float).reshape(len(segs), 8)

    def tables(self):
        return self.ctf, self.cpf, self.dctf, self.dcpf


def _derived(parts: Parts, req: Requirements) -> _Derived:
    """The :class:`_Derived` arrays of (parts, req), cached on ``parts`` per requirements."""
    try:
        hash(req)
    except TypeError:  # e.g. segments given as a list: no caching
        return _Derived(parts, req)
    cache = parts.__dict__.setdefault("_derived_cache", {})
    d = cache.get(req)
    if d is None:
        if len(cache) > 8:
            cache.clear()
        d = cache[req] = _Derived(parts, req)
    return d


def _cells_margin(s, lo, hi, vmax, cell_max_voltage):
    """Cell count s within [lo, hi] cells and s x full-cell voltage <= vmax (relative margin)."""
    return np.fmin(_range_margin(s, lo, hi), _upper(vmax, s * cell_max_voltage))


# ----------------------------------------------------------------------------- compiled kernels
# The arithmetic is the one the docstring above describes, in the same order as the
# plain-Python reference of benchmarks/bench_recommend.py (checked there to 1e-9);
# NaN and infinity propagate as in numpy (error_model="numpy": x / 0 is inf, not an error).
# fastmath={"contract"} lets LLVM fuse a * b + c into one FMA instruction (one rounding
# instead of two; NaN and infinity semantics unchanged): about 15 % faster, the results
# move by an ulp or so.
_JIT = dict(cache=True, error_model="numpy", nogil=True, fastmath={"contract"})
_INLINE = dict(_JIT, inline="always")


@compiled(**_INLINE)
def _maxp(a, b):
    """max(a, b) propagating NaN (numpy.maximum)."""
    return a if (a >= b or a != a) else b


@compiled(**_INLINE)
def _minp(a, b):
    """min(a, b) propagating NaN (numpy.minimum)."""
    return a if (a <= b or a != a) else b


@compiled(**_INLINE)
def _fmin(a, b):
    """min(a, b) ignoring a NaN (numpy.fmin)."""
    if a != a:
        return b
    if b != b:
        return a
    return a if a <= b else b


@compiled(**_INLINE)
def _range(x, lo, hi, rtol):
    """Relative margin of x inside [lo, hi] (NaN bounds are not checked; both NaN: NaN)."""
    lo_ok, hi_ok = math.isfinite(lo), math.isfinite(hi)
    if not (lo_ok or hi_ok):
        return math.nan
    up = hi * (1.0 + rtol) / x - 1.0 if hi_ok else math.inf
    down = x / (lo * (1.0 - rtol)) - 1.0 if lo_ok else math.inf
    return _minp(up, down)


@compiled(**_INLINE)
def _cells(s, lo, hi, vmax, cell_v):
    return _fmin(_range(s, lo, hi, 0.0), vmax / (s * cell_v) - 1.0)


#: Builds per batch inside the compiled kernels. Each stage of the evaluation runs over a
#: whole batch before the next, as short loops over contiguous scratch arrays that LLVM
#: vectorises (SIMD, with the vectorisable log/exp of :mod:`._vecmath`); the table and
#: part lookups are separate gather loops. The batch's scratch arrays (~35 x BATCH
#: doubles) stay in the L2 cache. 960 measured best on the reference machine (AMD EPYC,
#: AVX-512): 768-1152 are within noise, powers of two (256, 512, 1024) are 10-30 %
#: slower (cache-set conflicts between the scratch rows).
BATCH = 960


@compiled(**_INLINE)
def _take(src, idx, out, cnt):
    """out[j] = src[idx[j]] for j < cnt (a gather; kept out of the SIMD loops)."""
    for j in range(cnt):
        out[j] = src[idx[j]]


@compiled(**_INLINE)
def _take_drive(M, P, base, mi, pi, bs, kv, rm, i0a, i0b, kq0, cnt):
    """What both operating points need of a batch's motor-propeller pairs: the start of
    each propeller's table, the motor's Kv, Rm, no-load coefficients, the torque constant."""
    for j in range(cnt):
        m, p = mi[j], pi[j]
        bs[j] = base[p]
        kv[j], rm[j], i0a[j], i0b[j], kq0[j] = M[M_KV, m], M[M_RM, m], M[M_I0A, m], M[M_I0B, m], P[P_KQ0, p]


@compiled(**_INLINE)
def _take2(src_a, src_b, idx, out_a, out_b, cnt):
    """Two gathers at the same indices."""
    for j in range(cnt):
        k = idx[j]
        out_a[j] = src_a[k]
        out_b[j] = src_b[k]


@compiled(**_INLINE)
def _locate_all(z, base, kidx, f, cnt, inv, off, gmax):
    """Flat table index and fraction of ln-speeds z (clamped to the table; NaN gives NaN)."""
    for j in range(cnt):
        x = z[j] * inv + off
        if x < 0.0:
            x = 0.0
        if x > gmax:
            x = gmax
        k = np.int64(x) if x == x else np.int64(0)
        kidx[j] = base[j] + k
        f[j] = x - np.float64(k)


@compiled(**_INLINE)
def _no_load(w, i0a, i0b, alpha):
    return (math.sqrt(w) if alpha == 0.5 else _exp(alpha * _log(w))) * i0a + i0b


@compiled(**_JIT)
def _hover_batch(cnt, lt, z, base, kv, rm, i0a, i0b, kq0, r_esc, extra, has_extra, ctf, cpf, dctf, dcpf, sc,
                 w, cur, vm, pw, kidx, f, res, t1, t2):
    """Motor-side hover points of ``cnt`` items (static rotor + extra shaft power [W]).

    ``lt`` is ln(T / kT0), ``z`` the ln-speed guess at the reference CT (overwritten).
    Two Newton steps on ln CT(omega) + 2 ln omega = ln(T / kT0) in z = ln omega, with
    the table's d ln CT / d ln omega; CP follows to first order in the last step.
    Writes speed [rad/s] ``w``, motor current [A] ``cur``, motor voltage [V] ``vm`` and
    bus power per rotor [W] ``pw``; ``kidx``, ``f``, ``res``, ``t1``, ``t2`` are scratch.
    """
    inv, off, gmax, alpha = sc[S_INV], sc[S_OFF], sc[S_GMAX], sc[S_ALPHA]
    for _ in range(2):  # Newton on ln(CT) + 2 ln(omega) = ln(T / kT)
        _locate_all(z, base, kidx, f, cnt, inv, off, gmax)
        _take2(dctf, ctf, kidx, t1, t2, cnt)
        for j in range(cnt):
            dc = t1[j]
            ct = f[j] * dc + t2[j]
            r = (_log(ct) + z[j] + z[j] - lt[j]) / (dc * inv / ct + 2.0)
            res[j] = r
            z[j] -= r
    _take2(dcpf, cpf, kidx, t1, t2, cnt)
    for j in range(cnt):
        dp = t1[j]
        cp = f[j] * dp + t2[j]
        cp *= _exp(-(dp * inv / cp * res[j]))
        ww = _exp(z[j])
        c = cp * kq0[j] * ww * ww
        if has_extra:
            c += extra[j] / ww
        c = c * kv[j] + _no_load(ww, i0a[j], i0b[j], alpha)
        v = ww / kv[j] + c * rm[j]
        w[j] = ww
        cur[j] = c
        vm[j] = v
        pw[j] = (c * r_esc[j] + v) * c


@compiled(**_JIT)
def _full_batch(cnt, base, kv, rm, i0a, i0b, kq0, kt0, v_oc, r_b, r_esc, iterations, ctf, cpf, dctf, dcpf, sc,
                w, cur, thrust, pw, kidx, f, wp, rt, cf, t1, t2, t3, t4, wpp):
    """Full-throttle points of ``cnt`` items: quadratic in omega with CP and I0 frozen,
    fixed-point refreshed ``iterations`` times.

    omega = -2 c / (b + sqrt(b^2 - 4 a c)), a = kQ0 CP Kv R_tot, b = 1 / Kv,
    c = I0 R_tot - V_oc + R_b P_aux / V_oc, R_tot = Rm + R_esc + N R_b. Each refresh
    shrinks the error by a factor of about |d ln CP / d ln omega| (0.05-0.5), so the
    last three iterates are extrapolated by Aitken's delta-squared (guarded: kept only
    when it moves the speed by at most the last step); CT and CP at the final speed
    follow to first order from the last table lookup. Against the bracketed solve the
    speed is then within 2e-8 (median) and 4e-4 (worst, steep CP) with three
    refreshes (tests/recommend/test_evaluate.py). Writes speed [rad/s] ``w``,
    motor current [A] ``cur``, thrust [N] ``thrust`` and motor input power [W] ``pw``;
    the other arrays are scratch.
    """
    inv, off, gmax, alpha, n, aux = sc[S_INV], sc[S_OFF], sc[S_GMAX], sc[S_ALPHA], sc[S_N], sc[S_AUX]
    for j in range(cnt):
        vo, rb = v_oc[j], r_b[j]
        rt[j] = rm[j] + r_esc[j] + rb * n
        v_safe = 1e-9 if vo < 1e-9 else vo
        cf[j] = (aux / v_safe * rb - vo) * -2.0
        w[j] = kv[j] * 0.8 * vo
    for it in range(iterations):
        for j in range(cnt):  # table interval of ln(omega), as _locate_all
            if it > 0:
                wpp[j] = wp[j]
            wj = w[j]
            wp[j] = wj
            x = _log(wj) * inv + off
            if x < 0.0:
                x = 0.0
            if x > gmax:
                x = gmax
            k = np.int64(x) if x == x else np.int64(0)
            kidx[j] = base[j] + k
            f[j] = x - np.float64(k)
        _take2(dcpf, cpf, kidx, t1, t2, cnt)
        for j in range(cnt):
            cp = f[j] * t1[j] + t2[j]
            r_tot = rt[j]
            c = _no_load(wp[j], i0a[j], i0b[j], alpha) * (r_tot * -2.0) + cf[j]
            b = 1.0 / kv[j]
            disc = kq0[j] * kv[j] * r_tot * 2.0 * cp * c + b * b
            if disc < 0.0:
                disc = 0.0
            wn = c / (math.sqrt(disc) + b)
            if not (wn > 0.0):
                wn = 0.0  # the motor cannot turn (c >= 0)
            w[j] = wn
            t4[j] = cp
    if iterations >= 2:  # Aitken's delta-squared on the last three iterates
        for j in range(cnt):
            w1, w2, w3 = wpp[j], wp[j], w[j]
            d2 = w3 - w2
            den = d2 - (w2 - w1)
            wa = w3 - d2 * d2 / den
            if den != 0.0 and wa > 0.0 and abs(wa - w3) <= abs(d2):
                w[j] = wa
    _take2(dctf, ctf, kidx, t3, t2, cnt)
    for j in range(cnt):
        ww, w_prev, dc, dp = w[j], wp[j], t3[j], t1[j]
        ct, cp = f[j] * dc + t2[j], t4[j]
        lr = _log(ww / w_prev)
        if not (w_prev > 0.0):
            lr = 0.0
        if lr < -50.0:  # omega = 0: thrust and torque are 0 whatever the coefficients
            lr = -50.0
        ct *= _exp(dc * inv / ct * lr)
        cp *= _exp(dp * inv / cp * lr)
        c = cp * kq0[j] * ww * ww * kv[j] + _no_load(ww, i0a[j], i0b[j], alpha)
        cur[j] = c
        thrust[j] = ct * kt0[j] * ww * ww
        pw[j] = (ww / kv[j] + c * rm[j]) * c


@compiled(**_INLINE)
def _bus(power, v_oc, r_b):
    """Battery current and bus voltage for a total power drawn (sag): P = (V_oc - R I) I."""
    disc = r_b * power * -4.0 + v_oc * v_oc
    ok = disc >= 0.0
    current = power / (math.sqrt(disc) + v_oc) * 2.0
    if not ok:
        current = math.inf
    return current, v_oc - r_b * current, ok


@compiled(**_JIT)
def _hover_kernel(im, ip, thrust, r_esc, extra, has_extra, M, P, base, ctf, cpf, dctf, dcpf, sc, w_out, i_out, v_out, p_out):
    kidx = np.empty(BATCH, dtype=np.int64)
    bs = np.empty(BATCH, dtype=np.int64)
    S = np.empty((12, BATCH))
    for start in range(0, im.size, BATCH):
        stop = min(start + BATCH, im.size)
        cnt = stop - start
        mi, pi = im[start:stop], ip[start:stop]
        _take_drive(M, P, base, mi, pi, bs, S[2], S[3], S[4], S[5], S[6], cnt)
        _take(P[P_LNKT0], pi, S[7], cnt)
        _take(P[P_HLNCT], pi, S[8], cnt)
        for j in range(cnt):
            lt = _log(thrust[start + j]) - S[7, j]
            S[0, j] = lt
            S[1, j] = 0.5 * lt - S[8, j]
        _hover_batch(cnt, S[0], S[1], bs, S[2], S[3], S[4], S[5], S[6], r_esc[start:stop], extra[start:stop], has_extra, ctf, cpf, dctf, dcpf, sc,
                     w_out[start:stop], i_out[start:stop], v_out[start:stop], p_out[start:stop], kidx, S[9], S[10], S[11], S[7])


@compiled(**_JIT)
def _full_kernel(im, ip, v_oc, r_b, r_esc, iterations, M, P, base, ctf, cpf, dctf, dcpf, sc, w_out, i_out, t_out, p_out):
    kidx = np.empty(BATCH, dtype=np.int64)
    bs = np.empty(BATCH, dtype=np.int64)
    S = np.empty((16, BATCH))
    for start in range(0, im.size, BATCH):
        stop = min(start + BATCH, im.size)
        cnt = stop - start
        mi, pi = im[start:stop], ip[start:stop]
        _take_drive(M, P, base, mi, pi, bs, S[0], S[1], S[2], S[3], S[4], cnt)
        _take(P[P_KT0], pi, S[5], cnt)
        _full_batch(cnt, bs, S[0], S[1], S[2], S[3], S[4], S[5], v_oc[start:stop], r_b[start:stop], r_esc[start:stop], iterations,
                    ctf, cpf, dctf, dcpf, sc, w_out[start:stop], i_out[start:stop], t_out[start:stop], p_out[start:stop],
                    kidx, S[6], S[7], S[8], S[9], S[10], S[11], S[12], S[13], S[14])


@compiled(**_JIT)
def _evaluate_kernel(im, ip, ie, ib, M, P, E, B, base, ctf, cpf, dctf, dcpf, sc, seg, cells_m, cells_e, esc_direct, cost_unknown, o, mg, fail):
    """Every output of :func:`evaluate` for each build j, written into o[k][j], mg[k][j]
    and fail[j] (index of the first failing limit, -1 when feasible)."""
    n, aux, cell_v, G_ = sc[S_N], sc[S_AUX], sc[S_CELLV], G
    kidx = np.empty(BATCH, dtype=np.int64)
    bs = np.empty(BATCH, dtype=np.int64)
    S = np.empty((33, BATCH))
    zero = np.zeros(BATCH)
    okh = np.empty(BATCH, dtype=np.bool_)
    fp = np.empty(BATCH, dtype=np.bool_)
    # Rows of S: part values gathered once per batch, then the stage results.
    KV, RM, I0A, I0B, KQ0, KT0, LNKT0, HLNCT, RE, VO, RB = 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10
    LT, Z, VMH, PH, PF, IBH, CHG, SUS, EXTRA, WS, IMS, VS, PS = 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23
    X0 = 24  # 24..32: scratch of the stage functions and the margins' gathered ratings
    for start in range(0, im.size, BATCH):
        stop = min(start + BATCH, im.size)
        cnt = stop - start
        mi, pi, ei, bi = im[start:stop], ip[start:stop], ie[start:stop], ib[start:stop]
        mass = o[0][start:stop]
        for j in range(cnt):  # the part values, gathered once per batch
            m, p, e, b = mi[j], pi[j], ei[j], bi[j]
            bs[j] = base[p]
            S[KV, j], S[RM, j], S[I0A, j], S[I0B, j] = M[M_KV, m], M[M_RM, m], M[M_I0A, m], M[M_I0B, m]
            S[KQ0, j], S[KT0, j], S[LNKT0, j], S[HLNCT, j] = P[P_KQ0, p], P[P_KT0, p], P[P_LNKT0, p], P[P_HLNCT, p]
            S[RE, j], S[VO, j], S[RB, j] = E[E_R, e], B[B_V, b], B[B_R, b]
            # mass closure (exact: structure and wires are fractions of the GTOW)
            mass[j] = ((M[M_MASS, m] + P[P_MASS, p] + E[E_MASS, e]) * n + sc[S_FIXED] + B[B_MASS, b]) / sc[S_DIV]
        lt, z = S[LT], S[Z]
        for j in range(cnt):
            x = _log(mass[j] * G_) - sc[S_LNN] - S[LNKT0, j]
            lt[j] = x
            z[j] = 0.5 * x - S[HLNCT, j]
        # Hover at take-off weight (the reported hover point) and full throttle at the
        # nominal voltage under sag, written straight into the outputs where they can.
        o_ht, o_wh, o_ic, o_imh, o_thr, o_ph, o_us = o[1][start:stop], o[2][start:stop], o[3][start:stop], o[4][start:stop], o[5][start:stop], o[6][start:stop], o[13][start:stop]
        o_if, o_tf, o_tw, o_wf, o_tip, o_chg = o[7][start:stop], o[8][start:stop], o[9][start:stop], o[10][start:stop], o[11][start:stop], o[12][start:stop]
        _hover_batch(cnt, lt, z, bs, S[KV], S[RM], S[I0A], S[I0B], S[KQ0], S[RE], zero, False, ctf, cpf, dctf, dcpf, sc,
                     o_wh, o_imh, S[VMH], S[PH], kidx, S[X0], S[X0 + 1], S[X0 + 2], S[X0 + 3])
        _full_batch(cnt, bs, S[KV], S[RM], S[I0A], S[I0B], S[KQ0], S[KT0], S[VO], S[RB], S[RE], 3, ctf, cpf, dctf, dcpf, sc,
                    o_wf, o_if, o_tf, S[PF], kidx, S[X0], S[X0 + 1], S[X0 + 2], S[X0 + 3], S[X0 + 4], S[X0 + 5], S[X0 + 6], S[X0 + 7], S[X0 + 8])
        _take(B[B_USABLE], bi, o_us, cnt)
        for j in range(cnt):
            p_tot = S[PH, j] * n + aux
            i_bat, v_bus, ok = _bus(p_tot, S[VO, j], S[RB, j])
            i_m = o_imh[j]
            thr = (i_m * S[RE, j] + S[VMH, j]) / v_bus
            o_ht[j] = o_us[j] / i_bat if ok else 0.0
            o_ic[j] = thr * i_m
            o_thr[j] = thr
            o_ph[j] = p_tot
            S[IBH, j] = i_bat
            okh[j] = ok
            fp[j] = ok
            S[CHG, j] = 0.0
            S[SUS, j] = i_m if ok else math.inf
        # Mission: charge drawn over the segments; sustained currents for the ESC rating.
        for s in range(seg.shape[0]):  # a loop over a mission's few segments
            dur = seg[s, G_DUR]
            if seg[s, G_FULL] != 0.0:
                for j in range(cnt):
                    i_seg, _, ok = _bus(S[PF, j] * n + aux, S[VO, j], S[RB, j])
                    S[CHG, j] += i_seg * dur
                    fp[j] = fp[j] and ok
                continue
            plain = seg[s, G_PLAIN] != 0.0
            if not plain:  # a thrust level of its own: one more hover solve
                drop, ratio, drag, climb, speed = seg[s, G_DROP], seg[s, G_RATIO], seg[s, G_DRAG], seg[s, G_CLIMB], seg[s, G_SPEED]
                for j in range(cnt):
                    ws = (mass[j] - drop) * G_ * ratio
                    thrust = math.sqrt(ws * ws + drag * drag) / n
                    S[EXTRA, j] = thrust * climb + drag * speed / n
                    x = _log(thrust) - S[LNKT0, j]
                    lt[j] = x
                    z[j] = 0.5 * x - S[HLNCT, j]
                _hover_batch(cnt, lt, z, bs, S[KV], S[RM], S[I0A], S[I0B], S[KQ0], S[RE], S[EXTRA], True, ctf, cpf, dctf, dcpf, sc,
                             S[WS], S[IMS], S[VS], S[PS], kidx, S[X0], S[X0 + 1], S[X0 + 2], S[X0 + 3])
            for j in range(cnt):
                if plain:  # hover at take-off weight: computed above
                    im_s, i_seg, ok = o_imh[j], S[IBH, j], okh[j]
                else:
                    im_s = S[IMS, j]
                    i_seg, _, ok = _bus(S[PS, j] * n + aux, S[VO, j], S[RB, j])
                if ok:
                    S[CHG, j] += i_seg * dur
                    S[SUS, j] = _maxp(S[SUS, j], im_s)
                else:
                    S[CHG, j] += math.inf * dur
                    if S[SUS, j] == S[SUS, j]:
                        S[SUS, j] = math.inf
                fp[j] = fp[j] and ok
        _take(P[P_TIP], pi, o_tip, cnt)
        for j in range(cnt):
            o_tw[j] = o_tf[j] * n / (mass[j] * G_)
            o_chg[j] = S[CHG, j]
            o_tip[j] *= o_wf[j]
        # The limits (relative margins; NaN where the limit is unknown), in LIMIT_NAMES
        # order: the catalog values are gathered first (scalar loads), the margins are
        # then computed in loops without gathers, which LLVM vectorises (divisions).
        n_s = np.int64(sc[S_NS])
        m0, m2, m3, cost = mg[0][start:stop], mg[2][start:stop], mg[3][start:stop], o[14][start:stop]
        DIA, MINP, MAXP, WMAX, IMAX, PMAX, CONT, BURST, BIMAX = X0, X0 + 1, X0 + 2, X0 + 3, X0 + 4, X0 + 5, X0 + 6, X0 + 7, X0 + 8
        for j in range(cnt):
            m, p, e, b = mi[j], pi[j], ei[j], bi[j]
            si = np.int64(B[B_SIDX, b])
            m0[j] = P[P_FRAME, p]
            m2[j] = cells_m[m * n_s + si]
            S[DIA, j], S[MINP, j], S[MAXP, j] = P[P_DIA, p], M[M_MINP, m], M[M_MAXP, m]
            S[WMAX, j], S[IMAX, j], S[PMAX, j] = P[P_WMAX, p], M[M_IMAX, m], M[M_PMAX, m]
            S[CONT, j], S[BURST, j], S[BIMAX, j] = E[E_CONT, e], E[E_BURST, e], B[B_IMAX, b]
            if esc_direct:  # a virtual ESC per build (the search's bounds)
                m3[j] = _cells(B[B_SERIES, b], E[E_MINC, e], E[E_MAXC, e], E[E_VMAX, e], cell_v)
            else:
                m3[j] = cells_e[e * n_s + si]
            if not cost_unknown:
                cost[j] = (M[M_PRICE, m] + P[P_PRICE, p] + E[E_PRICE, e]) * n + B[B_PRICE, b]
        if cost_unknown:  # a part kind without any price: no build has a cost
            cost[:cnt] = math.nan
        m1 = mg[1][start:stop]
        if sc[S_PRU] != 0.0:
            m1[:cnt] = math.nan
        else:
            for j in range(cnt):
                m1[j] = _range(S[DIA, j], S[MINP, j], S[MAXP, j], 0.005)
        m4, m5, m6, m8 = mg[4][start:stop], mg[5][start:stop], mg[6][start:stop], mg[8][start:stop]
        lf, thl, tipl = sc[S_LOAD], sc[S_THR], sc[S_TIP]
        for j in range(cnt):
            m4[j] = o_tw[j] / lf - 1.0
            m5[j] = thl / o_thr[j] - 1.0 if okh[j] else -1.0
            m6[j] = tipl / _maxp(o_tip[j], 1e-12) - 1.0
            m8[j] = o_us[j] / S[CHG, j] - 1.0 if fp[j] else -1.0
        m7, m9, m10 = mg[7][start:stop], mg[9][start:stop], mg[10][start:stop]
        for j in range(cnt):  # NaN where no part of the catalog gives the rating
            m7[j] = S[WMAX, j] / o_wf[j] - 1.0
            m9[j] = S[IMAX, j] / o_if[j] - 1.0
            m10[j] = S[PMAX, j] / S[PF, j] - 1.0
        m11, m12, m13 = mg[11][start:stop], mg[12][start:stop], mg[13][start:stop]
        escm, burstm, batm = sc[S_ESCM], sc[S_BURSTM], sc[S_BATM]
        for j in range(cnt):
            i_f = o_if[j]
            m11[j] = S[CONT, j] / _maxp(S[SUS, j] * escm, i_f) - 1.0
            m12[j] = S[BURST, j] / (i_f * burstm) - 1.0
            m13[j] = S[BIMAX, j] / ((aux / S[VO, j] + i_f * n) * batm) - 1.0
        # The verdict: the first failing limit in LIMITS order (NaN margins do not fail).
        fl = fail[start:stop]
        fl[:cnt] = -1
        for k in literal_unroll(_LIMITS_REVERSED):
            mk = mg[k][start:stop]
            for j in range(cnt):
                if mk[j] < 0.0:
                    fl[j] = k


def kernels_cached() -> bool:
    """Whether the compiled kernels are cached on disk already (a hint for the CLI's
    "compiling" message: numba still checks the cache against this machine; False when
    unsure)."""
    try:
        return all(os.path.exists(k._cache._cache_file._index_path) for k in (_evaluate_kernel, _hover_kernel, _full_kernel))
    except AttributeError:  # numba internals moved: say nothing rather than guess
        return False


def _flat(*arrays, dtype=float):
    arrays = np.broadcast_arrays(*(np.asarray(a) for a in arrays))
    return arrays[0].shape, [np.ascontiguousarray(a, dtype=t).ravel() for a, t in zip(arrays, dtype)]


def _hover(parts, req, im, ip, thrust, r_esc, extra_power=0.0):
    """Motor-side point for a thrust per rotor (static rotor + extra shaft power [W]).

    Speed from T = kT CT(omega) omega^2 by two Newton steps in ln(omega) (the table
    gives d ln CT / d ln omega), from the guess at a reference CT; CP follows to first
    order in the last step. Independent of the battery. Returns (speed [rad/s], motor
    current [A], motor voltage [V], bus power per rotor [W]) in the broadcast shape.
    """
    d = _derived(parts, req)
    shape, (im, ip, thrust, r_esc, extra) = _flat(im, ip, thrust, r_esc, extra_power, dtype=(np.intp, np.intp, float, float, float))
    outs = [np.empty(im.size) for _ in range(4)]
    _hover_kernel(im, ip, thrust, r_esc, extra, bool(np.any(extra != 0.0)), d.motor, d.prop, d.base, *d.tables(), d.scalars, *outs)
    return tuple(o.reshape(shape) for o in outs)


def _full_throttle(parts, req, im, ip, v_oc, r_b, r_esc, iterations=3):
    """Full-throttle point (:func:`_full_point`) for arrays of (motor, propeller, bus).

    Returns (speed [rad/s], motor current [A], thrust [N], motor input power [W]).
    """
    d = _derived(parts, req)
    shape, (im, ip, v_oc, r_b, r_esc) = _flat(im, ip, v_oc, r_b, r_esc, dtype=(np.intp, np.intp, float, float, float))
    outs = [np.empty(im.size) for _ in range(4)]
    _full_kernel(im, ip, v_oc, r_b, r_esc, int(iterations), d.motor, d.prop, d.base, *d.tables(), d.scalars, *outs)
    return tuple(o.reshape(shape) for o in outs)


_LIMITS_REVERSED = tuple(range(len(LIMIT_NAMES) - 1, -1, -1))

#: Per-build outputs of :func:`evaluate` (besides ``margins``), in the kernel's order.
OUTPUTS = ("gtow", "hover_time", "hover_speed", "hover_current", "hover_motor_current", "hover_throttle", "hover_power",
           "max_current", "max_thrust", "thrust_to_weight", "max_speed", "tip_mach", "charge_drawn", "usable_charge", "cost")


def evaluate(parts: Parts, req: Requirements, im, ip, ie, ib, *, esc_override=None, out=None):
    """Evaluate builds (index arrays into the parts), vectorised.

    Parameters
    ----------
    parts, req : the catalog arrays and the requirements.
    im, ip, ie, ib : int arrays   Motor, propeller, ESC and battery-configuration indices
                                  (broadcast together). ``ie`` is ignored when
                                  ``esc_override`` is given.
    esc_override : dict, optional A virtual ESC per build (``mass``, ``resistance``,
                                  ``price``, ``continuous``, ``burst``, ``min_cells``,
                                  ``max_cells``, ``max_voltage`` arrays; NaN ratings are
                                  not checked) used by the search for bounds.
    out : dict, optional          The result of an earlier call, to be overwritten instead
                                  of allocating ~30 new arrays (fresh memory costs a page
                                  fault per 4 kB, a third of the evaluation time): used
                                  when it has this call's shape, or for 1-D builds when it
                                  is at least as long (the result is then a prefix view).

    Returns
    -------
    dict of arrays: ``gtow`` [kg], ``hover_time`` [s], ``hover_speed`` [rad/s],
    ``hover_current`` (battery side, per rotor) [A], ``hover_motor_current`` [A],
    ``hover_throttle`` [-], ``hover_power`` (from the bus, all rotors + payload) [W],
    ``max_current`` (full throttle, per rotor) [A], ``max_thrust`` [N per rotor],
    ``thrust_to_weight`` [-], ``max_speed`` [rad/s], ``tip_mach`` [-], ``charge_drawn`` [C],
    ``usable_charge`` [C], ``cost`` [USD, NaN when unknown], ``margins`` (dict
    limit -> relative margin, NaN when not checkable) and ``first_failure`` (int16
    index into :data:`LIMITS` of the first failing limit, -1 when the build is
    feasible: the same as :func:`first_failure` of the margins).

    Every build gets the whole evaluation (hover and full-throttle operating points,
    every mission segment, the mass closure and all limits) in one compiled pass per
    build (:func:`_evaluate_kernel`), from part-level matrices derived once per catalog
    and requirements (:class:`_Derived`).
    """
    im, ip, ie, ib = np.broadcast_arrays(*(np.asarray(x, dtype=np.intp) for x in (im, ip, ie, ib)))
    shape = im.shape
    im, ip, ib = (np.ascontiguousarray(a).ravel() for a in (im, ip, ib))
    size = im.size
    d = _derived(parts, req)
    if esc_override is None:
        esc, ie = d.esc, np.ascontiguousarray(ie).ravel()
    else:  # one virtual ESC per build
        esc = np.ascontiguousarray(np.vstack([np.broadcast_to(np.asarray(esc_override[k], dtype=float), shape).ravel() for k in _ESC]))
        ie = np.arange(size, dtype=np.intp)
    if out is not None and _reusable(out, shape, size):
        margins = {k: out["margins"][k].reshape(-1)[:size] for k in LIMIT_NAMES}
        fail = out["first_failure"].reshape(-1)[:size]
        out = {k: out[k].reshape(-1)[:size] for k in OUTPUTS}
    else:
        out = {k: np.empty(size) for k in OUTPUTS}
        margins = {k: np.empty(size) for k in LIMIT_NAMES}
        fail = np.empty(size, dtype=np.int16)
    cost_unknown = bool(d.price_unknown or np.isnan(esc[E_PRICE]).all())
    _evaluate_kernel(im, ip, ie, ib, d.motor, d.prop, esc, d.battery, d.base, *d.tables(), d.scalars, d.segments,
                     d.cells_motor, d.cells_esc, esc_override is not None, cost_unknown,
                     tuple(out[k] for k in OUTPUTS), tuple(margins[k] for k in LIMIT_NAMES), fail)
    res = {k: v.reshape(shape) for k, v in out.items()}
    res["margins"] = {k: v.reshape(shape) for k, v in margins.items()}
    res["first_failure"] = fail.reshape(shape)
    return res


def _reusable(out: dict, shape, size) -> bool:
    """Whether an earlier result can hold this call's: same shape, or 1-D and at least as long."""
    f = out.get("first_failure")
    if not isinstance(f, np.ndarray) or f.dtype != np.int16 or not f.flags.c_contiguous or (f.shape != shape and not (len(shape) == 1 and f.ndim == 1 and f.size >= size)):
        return False
    arrays = [out.get(k) for k in OUTPUTS] + [out.get("margins", {}).get(k) for k in LIMIT_NAMES]
    for a in arrays:
        if not isinstance(a, np.ndarray) or a.dtype != float or not a.flags.c_contiguous:
            return False
        if a.shape != shape and not (len(shape) == 1 and a.ndim == 1 and a.size >= size):
            return False
    return True


def _upper(limit, value):
    """Relative margin of ``value`` under ``limit``; NaN when the limit is unknown."""
    return limit / value - 1.0


def _range_margin(x, lo, hi, rtol=0.0):
    """Relative margin of x inside [lo, hi] (NaN bounds are not checked)."""
    up = np.where(np.isfinite(hi), hi * (1 + rtol) / x - 1.0, np.inf)
    down = np.where(np.isfinite(lo), x / (lo * (1 - rtol)) - 1.0, np.inf)
    out = np.minimum(up, down)
    return np.where(np.isfinite(lo) | np.isfinite(hi), out, np.nan)


def feasible(margins: dict) -> np.ndarray:
    """True where no checkable limit fails (NaN margins are not checkable)."""
    shape = np.shape(margins[LIMIT_NAMES[0]])
    bad = np.zeros(shape, dtype=bool)
    tmp = np.empty(shape, dtype=bool)
    for name in LIMIT_NAMES:
        bad |= np.less(margins[name], 0.0, out=tmp)
    return np.logical_not(bad, out=bad)


def first_failure(margins: dict) -> np.ndarray:
    """Index into :data:`LIMITS` of the first failing limit, -1 when feasible."""
    shape = np.shape(margins[LIMIT_NAMES[0]])
    out = np.full(shape, -1, dtype=np.int16)
    tmp = np.empty(shape, dtype=bool)
    for k in range(len(LIMIT_NAMES) - 1, -1, -1):
        np.copyto(out, k, where=np.less(margins[LIMIT_NAMES[k]], 0.0, out=tmp))
    return out


#: Limits that are ranges of a catalog rating (cells, diameters): pass or fail, they are
#: not "margins" a build is close to, so the tightest margin is taken over the others.
CATEGORICAL = ("prop_frame", "prop_motor_range", "cells_motor", "cells_esc")


def tightest(margins: dict):
    """(index into LIMIT_NAMES of the tightest checkable continuous limit, its margin)."""
    names = [n for n in LIMIT_NAMES if n not in CATEGORICAL]
    stack = np.stack([np.where(np.isfinite(margins[n]), margins[n], np.inf) for n in names])
    k = np.argmin(stack, axis=0)
    idx = np.array([LIMIT_NAMES.index(n) for n in names])
    return idx[k], np.take_along_axis(stack, k[None], axis=0)[0]
