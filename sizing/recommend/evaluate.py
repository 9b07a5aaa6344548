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
  in omega with CP and I0 frozen, refreshed by fixed-point iteration (the recommender's
  fast path; :func:`rotorbase.sizing.motor.operating_point` is the bracketed reference
  it is tested against);
- mission segments: each is a thrust level for a duration (hover, climb, forward
  flight as the vector sum of weight and drag, spraying as the payload at the
  segment's mid-points, full throttle) and adds current x time to the charge drawn.

Implementation (speed without changing the arithmetic): whatever depends on one part
only is derived once per (parts, requirements) and cached on the parts
(:class:`_Derived`: no-load-current coefficients, log propeller constants, flattened CT/CP
tables with their interval increments, the frame margin per propeller, the cell-range
margins per part and distinct cell count, usable charge per battery); the per-build
work runs in blocks of :data:`BLOCK` builds, in place (``out=``) in scratch buffers
reused from block to block and call to call (:class:`_Work`), written into
preallocated outputs (optionally those of an earlier call, ``evaluate(..., out=...)``).
Allocating ~100 temporaries per block cost as much as the arithmetic (heap growth and
page faults). The part arrays of a :class:`Parts` must not be modified in place after
its first evaluation (make a new :class:`Parts` instead).

Battery open-circuit voltage is the cells' nominal voltage (3.7 V per LiPo cell unless
the catalog says otherwise), so thrust-to-weight and hover throttle are judged at the
middle of the discharge, under sag; at the end of the discharge the margins are smaller.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass, field

import numpy as np

from rotorbase import units as u
from rotorbase.sizing import motor as mm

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
BLOCK = 8192  # builds per evaluation block (bounds the scratch memory: ~60 buffers x BLOCK)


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


class _Derived:
    """Per-part arrays derived once per (parts, requirements), cached on the parts.

    Everything of a build that depends on one part only (or on one part and the
    battery's cell count: the categorical cell-range margins, tabulated per distinct
    cell count) is computed here on the part arrays, so that the per-build work is
    the coupled physics alone. The propeller tables are flattened with their
    per-interval increments, so that a lookup is two gathers per coefficient.
    """

    def __init__(self, parts: Parts, req: Requirements):
        mot, prop, esc, bat, tab = parts.motor, parts.prop, parts.esc, parts.battery, parts.table
        self._local = threading.local()
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            self.alpha = float(req.no_load_exponent)
            # No-load current I0(omega) = i0a omega**alpha + i0b (Drela's I0 scaled from
            # the speed it was measured at; i0b = I0 when that speed is unknown).
            wref = np.abs(mot["w_ref"])
            known = ~np.isnan(wref) & (wref != 0)
            self.kv, self.rm = mot["kv"], mot["rm"]
            self.i0a = np.where(known, mot["i0"] / wref**self.alpha, 0.0)
            self.i0b = np.where(known, 0.0, mot["i0"])
            self.i0_all_scaled = bool(np.all(self.i0b == 0.0))
            self.kt0, self.kq0 = prop["kt0"], prop["kq0"]
            self.ln_kt0 = np.log(prop["kt0"])
            self.half_ln_ct_ref = 0.5 * np.log(prop["ct_ref"])
            g = tab.speeds.size
            self.base = np.arange(prop["diameter"].size, dtype=np.intp) * g
            self.inv = 1.0 / tab.log_step
            self.off = -(math.log(tab.speeds[0]) * self.inv)
            self.gmax = g - 1.000001
            self.ctf = np.ascontiguousarray(tab.ct, dtype=float).ravel()
            self.cpf = np.ascontiguousarray(tab.cp, dtype=float).ravel()
            pad = np.zeros((tab.ct.shape[0], 1))
            self.dctf = np.concatenate([np.diff(tab.ct, axis=1), pad], axis=1).ravel()
            self.dcpf = np.concatenate([np.diff(tab.cp, axis=1), pad], axis=1).ravel()
            dia = prop["diameter"]
            self.frame = np.minimum(req.max_diameter / dia - 1.0, dia / req.min_diameter - 1.0 if req.min_diameter > 0 else np.inf)
            lo, hi = mot["min_prop"], mot["max_prop"]
            self.prop_range_unknown = not (np.isfinite(lo).any() or np.isfinite(hi).any())
            self.tip_factor = dia / 2.0 / req.speed_of_sound
            # Battery configurations.
            self.usable = bat["capacity"] * req.usable_fraction
            self.s_values, s_idx = np.unique(bat["series"], return_inverse=True)
            self.s_idx = s_idx.astype(np.intp)
            self.n_s = self.s_values.size
            s = self.s_values[None, :]
            self.cells_motor = _cells_margin(s, mot["min_cells"][:, None], mot["max_cells"][:, None], mot["max_voltage"][:, None], req.cell_max_voltage).ravel()
            self.cells_esc = _cells_margin(s, esc["min_cells"][:, None], esc["max_cells"][:, None], esc["max_voltage"][:, None], req.cell_max_voltage).ravel()
            self.unknown = {k: bool(np.isnan(v).all()) for k, v in (("max_current", mot["max_current"]), ("max_power", mot["max_power"]), ("max_speed", prop["max_speed"]))}

    def work(self, capacity: int) -> "_Work":
        """This thread's scratch buffers (reused across calls: no fresh pages per call)."""
        w = getattr(self._local, "work", None)
        if w is None or w.capacity < capacity:
            w = self._local.work = _Work(capacity)
        return w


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


class _Work:
    """Named scratch buffers of one block length, reused from block to block.

    The evaluation writes every intermediate into these (``out=``), so a block
    allocates nothing: with ~100 temporaries per block, allocation and the page
    faults of a heap that grows and shrinks cost as much as the arithmetic.
    """

    def __init__(self, capacity: int):
        self.capacity, self.n = capacity, capacity
        self._bufs: dict = {}

    def __call__(self, name, dtype=float):
        b = self._bufs.get(name)
        if b is None:
            b = self._bufs[name] = np.empty(self.capacity, dtype=dtype)
        return b[: self.n]

    def i(self, name):
        return self(name, np.intp)

    def b(self, name):
        return self(name, bool)


def _gather(table, idx, out):
    return np.take(table, idx, out=out, mode="clip")


def _index(d: _Derived, W: _Work, base, z):
    """Grid interval k and fraction f of ln-speeds z (clamped to the table, as PropellerTable.lookup)."""
    x = W("ix")
    np.multiply(z, d.inv, out=x)
    x += d.off
    np.clip(x, 0.0, d.gmax, out=x)
    fl = W("ifl")
    np.floor(x, out=fl)
    k = W.i("ik")
    np.copyto(k, fl, casting="unsafe")
    x -= fl
    k += base
    return k, x


def _no_load(d: _Derived, i0a, i0b, w, out):
    if d.alpha == 0.5:
        np.sqrt(w, out=out)
    else:
        np.power(w, d.alpha, out=out)
    out *= i0a
    if not d.i0_all_scaled:
        out += i0b
    return out


def _hover_core(d: _Derived, W: _Work, tag, ln_target, z, base, kv, rm, i0a, i0b, kq0, r_esc, extra_power=None):
    """Motor-side point for a thrust per rotor (static rotor + extra shaft power [W]).

    ``ln_target`` is ln(T / kT0), ``z`` the ln-speed guess at the reference CT
    (overwritten by the speed). Two Newton steps on ln CT(omega) + 2 ln omega =
    ln(T / kT0) in z = ln omega, with the table's d ln CT / d ln omega; CP follows to
    first order in the last step. Results live in the buffers tagged ``tag``.
    """
    dc, ct, c0, res = W("h_dc"), W("h_ct"), W("h_c0"), W("h_res")
    for _ in range(2):  # Newton on ln(CT) + 2 ln(omega) = ln(T / kT)
        k, f = _index(d, W, base, z)
        _gather(d.dctf, k, dc)
        np.multiply(f, dc, out=ct)
        ct += _gather(d.ctf, k, c0)
        np.log(ct, out=res)
        res += z
        res += z
        res -= ln_target
        dc *= d.inv
        dc /= ct
        dc += 2.0
        res /= dc  # minus the Newton step in z
        z -= res
    dp, cp = dc, ct
    _gather(d.dcpf, k, dp)
    np.multiply(f, dp, out=cp)
    cp += _gather(d.cpf, k, c0)
    dp *= d.inv
    dp /= cp  # d ln CP / d ln omega
    dp *= res
    np.negative(dp, out=dp)
    cp *= np.exp(dp, out=dp)
    w = np.exp(z, out=z)
    current = W("hc" + tag)
    np.multiply(cp, kq0, out=current)
    current *= w
    current *= w
    if extra_power is not None:
        current += np.divide(extra_power, w, out=c0)
    current *= kv
    current += _no_load(d, i0a, i0b, w, c0)
    v_motor = W("hv" + tag)
    np.divide(w, kv, out=v_motor)
    v_motor += np.multiply(current, rm, out=c0)
    power = W("hp" + tag)
    np.multiply(current, r_esc, out=power)
    power += v_motor
    power *= current  # drawn from the bus per rotor [W]
    return w, current, v_motor, power


def _full_core(d: _Derived, W: _Work, req, base, kv, rm, i0a, i0b, kq0, kt0, v_oc, r_b, r_esc, iterations=3):
    """Full-throttle point: quadratic in omega with CP and I0 frozen, fixed-point refreshed.

    Each refresh shrinks the error by about |d ln CP / d ln omega| ~ 0.05; CT and CP at
    the final speed follow to first order from the last table lookup.
    """
    n = req.rotor_count
    c0 = W("f_c0")
    r_tot = W("f_rt")
    np.add(rm, r_esc, out=r_tot)
    r_tot += np.multiply(r_b, n, out=c0)
    b, b2 = W("f_b"), W("f_b2")
    np.divide(1.0, kv, out=b)
    np.multiply(b, b, out=b2)
    # omega = -2 c / (b + sqrt(b^2 - 4 a c)) with a = kQ0 CP Kv R_tot, written with
    # c2 = -2 c and k2 = 2 kQ0 Kv R_tot: omega = c2 / (b + sqrt(b^2 + k2 CP c2)).
    big_k = W("f_k")
    np.multiply(kq0, kv, out=big_k)
    big_k *= r_tot
    big_k *= 2.0
    r_tot2 = W("f_rt2")
    np.multiply(r_tot, -2.0, out=r_tot2)
    w, w_prev = W("f_w"), W("f_wp")
    np.multiply(kv, 0.8, out=w)
    w *= v_oc
    c_fixed = W("f_cf")  # payload current at V_oc (small) through the battery resistance
    np.maximum(v_oc, 1e-9, out=c_fixed)
    np.divide(req.auxiliary_power, c_fixed, out=c_fixed)
    c_fixed *= r_b
    c_fixed -= v_oc
    c_fixed *= -2.0
    zl, dp, cp, c, disc = W("f_z"), W("f_dp"), W("f_cp"), W("f_c"), W("f_disc")
    for _ in range(iterations):
        w, w_prev = w_prev, w
        np.log(w_prev, out=zl)
        k, f = _index(d, W, base, zl)
        _gather(d.dcpf, k, dp)
        np.multiply(f, dp, out=cp)
        cp += _gather(d.cpf, k, c0)
        _no_load(d, i0a, i0b, w_prev, c)
        c *= r_tot2
        c += c_fixed  # c2 = -2 c
        np.multiply(big_k, cp, out=disc)
        disc *= c
        disc += b2
        np.maximum(disc, 0.0, out=disc)
        np.sqrt(disc, out=disc)
        disc += b
        np.divide(c, disc, out=w)
        np.fmax(w, 0.0, out=w)  # 0 where the motor cannot turn (c >= 0)
    dc, ct = W("f_dc"), W("f_ct")
    _gather(d.dctf, k, dc)
    np.multiply(f, dc, out=ct)
    ct += _gather(d.ctf, k, c0)
    # First order in ln(omega / omega_prev) (clamped: omega = 0 where the motor cannot
    # turn, and then thrust and torque are 0 whatever the coefficients).
    lr = W("f_ratio")
    np.divide(w, w_prev, out=lr)
    stuck = ~(w_prev > 0)
    if stuck.any():
        lr[stuck] = 1.0
    np.log(lr, out=lr)
    np.maximum(lr, -50.0, out=lr)
    dc *= d.inv
    dc /= ct
    dc *= lr
    ct *= np.exp(dc, out=dc)
    dp *= d.inv
    dp /= cp
    dp *= lr
    cp *= np.exp(dp, out=dp)
    current = W("f_i")
    np.multiply(cp, kq0, out=current)
    current *= w
    current *= w
    current *= kv
    current += _no_load(d, i0a, i0b, w, c0)
    thrust = W("f_t")
    np.multiply(ct, kt0, out=thrust)
    thrust *= w
    thrust *= w
    power = W("f_p")
    np.divide(w, kv, out=power)
    power += np.multiply(current, rm, out=c0)
    power *= current
    return w, current, thrust, power


def _flat(*arrays, dtype=float):
    arrays = np.broadcast_arrays(*(np.asarray(a) for a in arrays))
    return arrays[0].shape, [np.ascontiguousarray(a, dtype=t).ravel() for a, t in zip(arrays, dtype)]


def _hover(parts, req, im, ip, thrust, r_esc, extra_power=0.0, base=None):
    """Motor-side point for a thrust per rotor (static rotor + extra shaft power [W]).

    Speed from T = kT CT(omega) omega^2 by two Newton steps in ln(omega) (the table
    gives d ln CT / d ln omega), from the guess at a reference CT; CP follows to first
    order in the last step. Independent of the battery.
    """
    d = _derived(parts, req)
    shape, (im, ip, thrust, r_esc, extra) = _flat(im, ip, thrust, r_esc, extra_power, dtype=(np.intp, np.intp, float, float, float))
    has_extra = not np.all(extra == 0.0)

    def block(W, sl):
        ln_target = np.log(thrust[sl]) - d.ln_kt0[ip[sl]]
        z = 0.5 * ln_target - d.half_ln_ct_ref[ip[sl]]
        m, p = im[sl], ip[sl]
        return _hover_core(d, W, "", ln_target, z, d.base[p], d.kv[m], d.rm[m], d.i0a[m], d.i0b[m], d.kq0[p], r_esc[sl], extra[sl] if has_extra else None)

    return _blocks(d, im.size, shape, 4, block)


def _blocks(d: _Derived, size, shape, n_out, block):
    """Run ``block(work, slice)`` over blocks of BLOCK items, into ``n_out`` new arrays."""
    outs = [np.empty(size) for _ in range(n_out)]
    W = d.work(min(size, BLOCK))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for s in range(0, size, BLOCK):
            sl = slice(s, s + BLOCK)
            W.n = min(BLOCK, size - s)
            for o, r in zip(outs, block(W, sl)):
                o[sl] = r
    return tuple(o.reshape(shape) for o in outs)


def _bus(W: _Work, tag, power_total, v_oc, r_b):
    """Battery current and bus voltage for a total power drawn (sag): P = (V_oc - R I) I."""
    disc = W("b_d")
    np.multiply(r_b, power_total, out=disc)
    disc *= -4.0
    disc += np.multiply(v_oc, v_oc, out=W("b_t"))
    ok = W.b("bo" + tag)
    np.greater_equal(disc, 0.0, out=ok)
    current = W("bi" + tag)
    np.sqrt(disc, out=current)
    current += v_oc
    np.divide(power_total, current, out=current)
    current *= 2.0
    if not ok.all():
        current[~ok] = np.inf
    v_bus = W("bv" + tag)
    np.multiply(r_b, current, out=v_bus)
    np.subtract(v_oc, v_bus, out=v_bus)
    return current, v_bus, ok


def _full_throttle(parts, req, im, ip, v_oc, r_b, r_esc, iterations=3, base=None):
    """Full-throttle point: quadratic in omega with CP and I0 frozen, fixed-point refreshed.

    Each refresh shrinks the error by about |d ln CP / d ln omega| ~ 0.05; CT and CP at
    the final speed follow to first order from the last table lookup.
    """
    d = _derived(parts, req)
    shape, (im, ip, v_oc, r_b, r_esc) = _flat(im, ip, v_oc, r_b, r_esc, dtype=(np.intp, np.intp, float, float, float))

    def block(W, sl):
        m, p = im[sl], ip[sl]
        return _full_core(d, W, req, d.base[p], d.kv[m], d.rm[m], d.i0a[m], d.i0b[m], d.kq0[p], d.kt0[p], v_oc[sl], r_b[sl], r_esc[sl], iterations)

    return _blocks(d, im.size, shape, 4, block)


#: Per-build outputs of :func:`evaluate` (besides ``margins``).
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
    esc_override : dict, optional A virtual ESC (``mass``, ``resistance`` arrays, and
                                  NaN ratings) used by the search for bounds.
    out : dict, optional          The result of an earlier call, to be overwritten instead
                                  of allocating ~30 new arrays (fresh memory costs a page
                                  fault per 4 kB, as much as the arithmetic): used when it
                                  has this call's shape, or for 1-D builds when it is at
                                  least as long (the result is then a prefix view of it).

    Returns
    -------
    dict of arrays: ``gtow`` [kg], ``hover_time`` [s], ``hover_speed`` [rad/s],
    ``hover_current`` (battery side, per rotor) [A], ``hover_motor_current`` [A],
    ``hover_throttle`` [-], ``max_current`` (full throttle, per rotor) [A],
    ``max_thrust`` [N per rotor], ``thrust_to_weight`` [-], ``max_speed`` [rad/s],
    ``tip_mach`` [-], ``charge_drawn`` [C], ``usable_charge`` [C], ``cost`` [USD, NaN when
    unknown], and ``margins`` (dict limit -> relative margin, NaN when not checkable).

    Every build gets the whole evaluation (hover and full-throttle operating points,
    every mission segment, the mass closure and all limits). The work is done in
    cache-sized blocks, in place in reused scratch buffers (:class:`_Work`), written
    into preallocated outputs, from part-level arrays derived once per catalog
    (:class:`_Derived`).
    """
    im, ip, ie, ib = np.broadcast_arrays(*(np.asarray(x, dtype=np.intp) for x in (im, ip, ie, ib)))
    shape = im.shape
    im, ip, ie, ib = (a.ravel() for a in (im, ip, ie, ib))
    esc = None if esc_override is None else {k: np.broadcast_to(np.asarray(v, dtype=float), shape).ravel() for k, v in esc_override.items()}
    d = _derived(parts, req)
    size = im.size
    if out is not None and _reusable(out, shape, size):
        margins = {k: out["margins"][k].reshape(-1)[:size] for k in LIMIT_NAMES}
        out = {k: out[k].reshape(-1)[:size] for k in OUTPUTS}
    else:
        out = {k: np.empty(size) for k in OUTPUTS}
        margins = {k: np.empty(size) for k in LIMIT_NAMES}
    W = d.work(min(size, BLOCK))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for s in range(0, size, BLOCK):  # blocks: the scratch buffers stay small
            sl = slice(s, s + BLOCK)
            W.n = min(BLOCK, size - s)
            e = None if esc is None else {k: v[sl] for k, v in esc.items()}
            _block(parts, d, W, req, im[sl], ip[sl], ie[sl], ib[sl], e, {k: v[sl] for k, v in out.items()}, {k: v[sl] for k, v in margins.items()})
    res = {k: v.reshape(shape) for k, v in out.items()}
    res["margins"] = {k: v.reshape(shape) for k, v in margins.items()}
    return res


def _reusable(out: dict, shape, size) -> bool:
    """Whether an earlier result can hold this call's: same shape, or 1-D and at least as long."""
    arrays = [out.get(k) for k in OUTPUTS] + [out.get("margins", {}).get(k) for k in LIMIT_NAMES]
    for a in arrays:
        if not isinstance(a, np.ndarray) or a.dtype != float or not a.flags.c_contiguous:
            return False
        if a.shape != shape and not (len(shape) == 1 and a.ndim == 1 and a.size >= size):
            return False
    return True


def _block(parts, d: _Derived, W: _Work, req, im, ip, ie, ib, esc, o, mg):
    """One block of builds: every output written into the views ``o`` and ``mg``."""
    n = req.rotor_count
    mot, prop, bat = parts.motor, parts.prop, parts.battery
    if esc is None:
        pe = parts.esc
        e_mass, r_e = _gather(pe["mass"], ie, W("e_mass")), _gather(pe["resistance"], ie, W("e_r"))
    else:
        e_mass, r_e = esc["mass"], esc["resistance"]
    kv, rm, i0a, i0b = (_gather(getattr(d, a), im, W("m_" + a)) for a in ("kv", "rm", "i0a", "i0b"))
    kq0, base = _gather(d.kq0, ip, W("p_kq0")), _gather(d.base, ip, W.i("p_base"))
    v_oc, r_b = _gather(bat["voltage"], ib, W("b_v")), _gather(bat["resistance"], ib, W("b_r"))
    t = W("t")
    aux = req.auxiliary_power

    m = o["gtow"]
    _gather(mot["mass"], im, m)
    m += _gather(prop["mass"], ip, t)
    m += e_mass
    m *= n
    m += req.fixed_mass
    m += _gather(bat["mass"], ib, t)
    m /= req.closure_divisor
    weight = W("weight")
    np.multiply(m, G, out=weight)

    # Hover at take-off weight: the reported hover point.
    ln_target, z = W("h_lt"), o["hover_speed"]
    np.log(weight, out=ln_target)
    ln_target -= math.log(n)
    ln_target -= _gather(d.ln_kt0, ip, t)
    np.multiply(ln_target, 0.5, out=z)
    z -= _gather(d.half_ln_ct_ref, ip, t)
    w_h, i_mh, v_mh, p_h = _hover_core(d, W, "h", ln_target, z, base, kv, rm, i0a, i0b, kq0, r_e)
    o["hover_motor_current"][...] = i_mh
    p_tot = o["hover_power"]
    np.multiply(p_h, n, out=p_tot)
    p_tot += aux
    i_bat_h, v_bus_h, ok_h = _bus(W, "h", p_tot, v_oc, r_b)
    all_ok_h = bool(ok_h.all())
    thr = o["hover_throttle"]
    np.multiply(i_mh, r_e, out=thr)
    thr += v_mh
    thr /= v_bus_h
    np.multiply(thr, i_mh, out=o["hover_current"])
    usable = o["usable_charge"]
    _gather(d.usable, ib, usable)
    ht = o["hover_time"]
    np.divide(usable, i_bat_h, out=ht)
    if not all_ok_h:
        ht[~ok_h] = 0.0

    # Full throttle at the nominal voltage under sag.
    w_f, i_f, t_f, p_f = _full_core(d, W, req, base, kv, rm, i0a, i0b, kq0, _gather(d.kt0, ip, W("p_kt0")), v_oc, r_b, r_e)
    o["max_speed"][...] = w_f
    o["max_current"][...] = i_f
    o["max_thrust"][...] = t_f
    tw = o["thrust_to_weight"]
    np.multiply(t_f, n, out=tw)
    tw /= weight

    # Mission: charge drawn over the segments; sustained currents for the ESC rating.
    charge = o["charge_drawn"]
    charge[...] = 0.0
    sustained = W("sustained")
    np.copyto(sustained, i_mh)
    if not all_ok_h:
        sustained[~ok_h] = np.inf
    feasible_power = W.b("feasible_power")
    np.copyto(feasible_power, ok_h)
    all_ok = all_ok_h
    for seg in req.mission_segments():  # a loop over a mission's few segments
        if seg.full_throttle:
            p_seg = W("seg_p")
            np.multiply(p_f, n, out=p_seg)
            p_seg += aux
            i_seg, _, ok = _bus(W, "s", p_seg, v_oc, r_b)
            charge += np.multiply(i_seg, seg.duration, out=t)
        else:
            if seg.thrust_ratio == 1.0 and seg.mass_drop == 0.0 and seg.drag == 0.0 and seg.climb_rate == 0.0:
                i_ms, i_seg, ok = i_mh, i_bat_h, ok_h  # hover at take-off weight: computed above
            else:
                w_s = (m - seg.mass_drop) * G * seg.thrust_ratio
                thrust = np.sqrt(w_s * w_s + seg.drag * seg.drag) / n
                extra = thrust * seg.climb_rate + seg.drag * seg.speed / n
                lt, zs = W("s_lt"), W("s_z")
                np.log(thrust, out=lt)
                lt -= _gather(d.ln_kt0, ip, t)
                np.multiply(lt, 0.5, out=zs)
                zs -= _gather(d.half_ln_ct_ref, ip, t)
                _, i_ms, _, p_s = _hover_core(d, W, "s", lt, zs, base, kv, rm, i0a, i0b, kq0, r_e, extra)
                p_s *= n
                p_s += aux
                i_seg, _, ok = _bus(W, "s", p_s, v_oc, r_b)
            if ok.all():
                charge += np.multiply(i_seg, seg.duration, out=t)
                np.maximum(sustained, i_ms, out=sustained)
            else:
                charge += np.where(ok, i_seg, np.inf) * seg.duration
                np.maximum(sustained, np.where(ok, i_ms, np.inf), out=sustained)
        if not ok.all():
            feasible_power &= ok
            all_ok = False

    # Limits (relative margins; NaN where the limit is unknown).
    _gather(d.frame, ip, mg["prop_frame"])
    if d.prop_range_unknown:
        mg["prop_motor_range"][...] = np.nan
    else:
        mg["prop_motor_range"][...] = _range_margin(prop["diameter"][ip], mot["min_prop"][im], mot["max_prop"][im], rtol=0.005)
    si = _gather(d.s_idx, ib, W.i("si"))
    k = W.i("k")
    np.multiply(im, d.n_s, out=k)
    k += si
    _gather(d.cells_motor, k, mg["cells_motor"])
    if esc is None:
        np.multiply(ie, d.n_s, out=k)
        k += si
        _gather(d.cells_esc, k, mg["cells_esc"])
    else:
        mg["cells_esc"][...] = _cells_margin(bat["series"][ib], esc["min_cells"], esc["max_cells"], esc["max_voltage"], req.cell_max_voltage)
    x = mg["thrust_to_weight"]
    np.divide(tw, req.load_factor, out=x)
    x -= 1.0
    x = mg["hover_throttle"]
    np.divide(req.hover_throttle_limit, thr, out=x)
    x -= 1.0
    if not all_ok_h:
        x[~ok_h] = -1.0
    tip = o["tip_mach"]
    np.multiply(w_f, _gather(d.tip_factor, ip, t), out=tip)
    x = mg["tip_mach"]
    np.maximum(tip, 1e-12, out=x)
    np.divide(req.max_tip_mach, x, out=x)
    x -= 1.0
    for name, key, lim, idx, value in (("prop_speed", "max_speed", prop, ip, w_f), ("motor_current", "max_current", mot, im, i_f), ("motor_power", "max_power", mot, im, p_f)):
        x = mg[name]
        if d.unknown[key]:
            x[...] = np.nan
        else:
            np.divide(_gather(lim[key], idx, t), value, out=x)
            x -= 1.0
    x = mg["endurance"]
    np.divide(usable, charge, out=x)
    x -= 1.0
    if not all_ok:
        x[~feasible_power] = -1.0
    if esc is None:
        e_cont, e_burst = _gather(parts.esc["continuous"], ie, W("e_c")), _gather(parts.esc["burst"], ie, W("e_b"))
    else:
        e_cont, e_burst = esc["continuous"], esc["burst"]
    x = mg["esc_continuous"]
    sustained *= req.esc_sustained_margin
    np.maximum(sustained, i_f, out=sustained)
    np.divide(e_cont, sustained, out=x)
    x -= 1.0
    x = mg["esc_burst"]
    np.divide(e_burst, np.multiply(i_f, req.esc_burst_margin, out=t), out=x)
    x -= 1.0
    x = mg["battery_current"]
    cur = W("cur")
    np.divide(aux, v_oc, out=cur)
    cur += np.multiply(i_f, n, out=t)
    cur *= req.battery_margin
    np.divide(_gather(bat["max_current"], ib, t), cur, out=x)
    x -= 1.0
    c = o["cost"]
    _gather(mot["price"], im, c)
    c += _gather(prop["price"], ip, t)
    c += esc["price"] if esc is not None else _gather(parts.esc["price"], ie, t)
    c *= n
    c += _gather(bat["price"], ib, t)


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
