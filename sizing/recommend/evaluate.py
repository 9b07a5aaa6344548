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

Battery open-circuit voltage is the cells' nominal voltage (3.7 V per LiPo cell unless
the catalog says otherwise), so thrust-to-weight and hover throttle are judged at the
middle of the discharge, under sag; at the end of the discharge the margins are smaller.
"""

from __future__ import annotations

import math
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
BLOCK = 8192  # builds per evaluation block (cache-sized)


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


def _take(d: dict, idx) -> dict:
    return {k: v[idx] for k, v in d.items()}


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
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            self.alpha = float(req.no_load_exponent)
            # No-load current I0(omega) = i0a omega**alpha + i0b (Drela's I0 scaled from
            # the speed it was measured at; i0b = I0 when that speed is unknown).
            wref = np.abs(mot["w_ref"])
            known = ~np.isnan(wref) & (wref != 0)
            self.kv, self.rm = mot["kv"], mot["rm"]
            self.i0a = np.where(known, mot["i0"] / wref**self.alpha, 0.0)
            self.i0b = np.where(known, 0.0, mot["i0"])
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


def _derived(parts: Parts, req: Requirements) -> _Derived:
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


def _index(d: _Derived, base, z):
    """Grid interval k and fraction f of ln-speeds z (clamped to the table, as PropellerTable.lookup)."""
    x = z * d.inv
    x += d.off
    np.maximum(x, 0.0, out=x)
    np.minimum(x, d.gmax, out=x)
    i = x.astype(np.intp)
    x -= i
    i += base
    return i, x


def _no_load(d: _Derived, i0a, i0b, w):
    i0 = np.sqrt(w) if d.alpha == 0.5 else np.power(w, d.alpha)
    i0 *= i0a
    i0 += i0b
    return i0


def _hover_core(d: _Derived, ln_target, z, base, kv, rm, i0a, i0b, kq0, r_esc, extra_power=None):
    """Motor-side point for a thrust per rotor (static rotor + extra shaft power [W]).

    ``ln_target`` is ln(T / kT0), ``z`` the ln-speed guess (at the reference CT). Two
    Newton steps on ln CT(omega) + 2 ln omega = ln(T / kT0), in z = ln omega, with the
    table's d ln CT / d ln omega; CP follows to first order in the last step.
    """
    for _ in range(2):  # Newton on ln(CT) + 2 ln(omega) = ln(T / kT)
        k, f = _index(d, base, z)
        dc = d.dctf.take(k, mode="clip")
        ct = f * dc
        ct += d.ctf.take(k, mode="clip")
        res = np.log(ct)
        res += z
        res += z
        res -= ln_target
        dc *= d.inv
        dc /= ct
        dc += 2.0
        res /= dc  # minus the Newton step in z
        z = z - res
    dp = d.dcpf.take(k, mode="clip")
    cp = f * dp
    cp += d.cpf.take(k, mode="clip")
    dp *= d.inv
    dp /= cp  # d ln CP / d ln omega
    dp *= res
    np.negative(dp, out=dp)
    cp *= np.exp(dp, out=dp)
    w = np.exp(z, out=z)
    current = cp * kq0
    current *= w
    current *= w
    if extra_power is not None:
        current += extra_power / w
    current *= kv
    current += _no_load(d, i0a, i0b, w)
    v_motor = w / kv
    v_motor += current * rm
    power = current * r_esc
    power += v_motor
    power *= current  # drawn from the bus per rotor [W]
    return w, current, v_motor, power


def _full_core(d: _Derived, req, base, kv, rm, i0a, i0b, kq0, kt0, v_oc, r_b, r_esc, iterations=3):
    """Full-throttle point: quadratic in omega with CP and I0 frozen, fixed-point refreshed.

    Each refresh shrinks the error by about |d ln CP / d ln omega| ~ 0.05; CT and CP at
    the final speed follow to first order from the last table lookup.
    """
    n = req.rotor_count
    r_tot = rm + r_esc
    r_tot += n * r_b
    b = 1.0 / kv
    b2 = b * b
    big_k = kq0 * kv
    big_k *= r_tot
    big_k *= -4.0
    w = 0.8 * kv * v_oc
    c_fixed = req.auxiliary_power / np.maximum(v_oc, 1e-9)  # payload current at V_oc (small)
    c_fixed *= r_b
    c_fixed -= v_oc
    for it in range(iterations):
        w_prev = w
        k, f = _index(d, base, np.log(w))
        dp = d.dcpf.take(k, mode="clip")
        cp = f * dp
        cp += d.cpf.take(k, mode="clip")
        c = _no_load(d, i0a, i0b, w)
        c *= r_tot
        c += c_fixed
        disc = big_k * cp
        disc *= c
        disc += b2
        np.maximum(disc, 0.0, out=disc)
        np.sqrt(disc, out=disc)
        disc += b
        w = c / disc
        w *= -2.0
        np.fmax(w, 0.0, out=w)  # 0 where the motor cannot turn (c >= 0)
    dc = d.dctf.take(k, mode="clip")
    ct = f * dc
    ct += d.ctf.take(k, mode="clip")
    ratio = w / w_prev
    stuck = ~(w_prev > 0)
    if stuck.any():
        ratio[stuck] = 1.0
    dc *= d.inv
    dc /= ct
    ct *= np.power(ratio, dc, out=dc)
    dp *= d.inv
    dp /= cp
    cp *= np.power(ratio, dp, out=dp)
    current = cp * kq0
    current *= w
    current *= w
    current *= kv
    current += _no_load(d, i0a, i0b, w)
    thrust = ct * kt0
    thrust *= w
    thrust *= w
    v_motor = w / kv
    v_motor += current * rm
    v_motor *= current
    return w, current, thrust, v_motor


def _hover(parts, req, im, ip, thrust, r_esc, extra_power=0.0, base=None):
    """Motor-side point for a thrust per rotor (static rotor + extra shaft power [W]).

    Speed from T = kT CT(omega) omega^2 by two Newton steps in ln(omega) (the table
    gives d ln CT / d ln omega), from the guess at a reference CT; CP follows to first
    order in the last step. Independent of the battery.
    """
    d = _derived(parts, req)
    im, ip = np.asarray(im, dtype=np.intp), np.asarray(ip, dtype=np.intp)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        thrust = np.asarray(thrust, dtype=float)
        ln_target = np.log(thrust) - d.ln_kt0[ip]
        z = 0.5 * ln_target - d.half_ln_ct_ref[ip]
        extra = None if np.all(np.asarray(extra_power) == 0.0) else np.asarray(extra_power, dtype=float)
        return _hover_core(d, ln_target, z, d.base[ip], d.kv[im], d.rm[im], d.i0a[im], d.i0b[im], d.kq0[ip], np.asarray(r_esc, dtype=float), extra)


def _bus(power_total, v_oc, r_b):
    """Battery current and bus voltage for a total power drawn (sag): P = (V_oc - R I) I."""
    disc = r_b * power_total
    disc *= -4.0
    disc += v_oc * v_oc
    ok = disc >= 0.0
    current = np.sqrt(disc)
    current += v_oc
    np.divide(power_total, current, out=current)
    current *= 2.0
    if not ok.all():
        current[~ok] = np.inf
    v_bus = r_b * current
    np.subtract(v_oc, v_bus, out=v_bus)
    return current, v_bus, ok


def _full_throttle(parts, req, im, ip, v_oc, r_b, r_esc, iterations=3, base=None):
    """Full-throttle point: quadratic in omega with CP and I0 frozen, fixed-point refreshed.

    Each refresh shrinks the error by about |d ln CP / d ln omega| ~ 0.05; CT and CP at
    the final speed follow to first order from the last table lookup.
    """
    d = _derived(parts, req)
    im, ip = np.asarray(im, dtype=np.intp), np.asarray(ip, dtype=np.intp)
    v_oc, r_b, r_esc = (np.asarray(x, dtype=float) for x in (v_oc, r_b, r_esc))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        return _full_core(d, req, d.base[ip], d.kv[im], d.rm[im], d.i0a[im], d.i0b[im], d.kq0[ip], d.kt0[ip], v_oc, r_b, r_esc, iterations)


#: Per-build outputs of :func:`evaluate` (besides ``margins``).
OUTPUTS = ("gtow", "hover_time", "hover_speed", "hover_current", "hover_motor_current", "hover_throttle", "hover_power",
           "max_current", "max_thrust", "thrust_to_weight", "max_speed", "tip_mach", "charge_drawn", "usable_charge", "cost")


def evaluate(parts: Parts, req: Requirements, im, ip, ie, ib, *, esc_override=None):
    """Evaluate builds (index arrays into the parts), vectorised.

    Parameters
    ----------
    parts, req : the catalog arrays and the requirements.
    im, ip, ie, ib : int arrays   Motor, propeller, ESC and battery-configuration indices
                                  (broadcast together). ``ie`` is ignored when
                                  ``esc_override`` is given.
    esc_override : dict, optional A virtual ESC (``mass``, ``resistance`` arrays, and
                                  NaN ratings) used by the search for bounds.

    Returns
    -------
    dict of arrays: ``gtow`` [kg], ``hover_time`` [s], ``hover_speed`` [rad/s],
    ``hover_current`` (battery side, per rotor) [A], ``hover_motor_current`` [A],
    ``hover_throttle`` [-], ``max_current`` (full throttle, per rotor) [A],
    ``max_thrust`` [N per rotor], ``thrust_to_weight`` [-], ``max_speed`` [rad/s],
    ``tip_mach`` [-], ``charge_drawn`` [C], ``usable_charge`` [C], ``cost`` [USD, NaN when
    unknown], and ``margins`` (dict limit -> relative margin, NaN when not checkable).

    Every build gets the whole evaluation (hover and full-throttle operating points,
    every mission segment, the mass closure and all limits); the work is done in
    cache-sized blocks written into preallocated outputs, on part-level arrays derived
    once per catalog (:class:`_Derived`).
    """
    im, ip, ie, ib = np.broadcast_arrays(*(np.asarray(x, dtype=np.intp) for x in (im, ip, ie, ib)))
    shape = im.shape
    im, ip, ie, ib = (a.ravel() for a in (im, ip, ie, ib))
    esc = None if esc_override is None else {k: np.broadcast_to(np.asarray(v, dtype=float), shape).ravel() for k, v in esc_override.items()}
    d = _derived(parts, req)
    size = im.size
    out = {k: np.empty(size) for k in OUTPUTS}
    margins = {k: np.empty(size) for k in LIMIT_NAMES}
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for s in range(0, size, BLOCK):  # cache-sized blocks: 1.5-2 x faster than one huge batch
            sl = slice(s, s + BLOCK)
            e = None if esc is None else {k: v[sl] for k, v in esc.items()}
            _block(parts, d, req, im[sl], ip[sl], ie[sl], ib[sl], e, {k: v[sl] for k, v in out.items()}, {k: v[sl] for k, v in margins.items()})
    res = {k: v.reshape(shape) for k, v in out.items()}
    res["margins"] = {k: v.reshape(shape) for k, v in margins.items()}
    return res


def _block(parts, d: _Derived, req, im, ip, ie, ib, esc, o, mg):
    """One block of builds: every output written into the views ``o`` and ``mg``."""
    n = req.rotor_count
    mot, prop, bat = parts.motor, parts.prop, parts.battery
    if esc is None:
        pe = parts.esc
        e_mass, r_e, e_price = pe["mass"][ie], pe["resistance"][ie], pe["price"][ie]
        e_cont, e_burst = pe["continuous"][ie], pe["burst"][ie]
    else:
        e_mass, r_e, e_price, e_cont, e_burst = esc["mass"], esc["resistance"], esc["price"], esc["continuous"], esc["burst"]
    kv, rm, i0a, i0b = d.kv[im], d.rm[im], d.i0a[im], d.i0b[im]
    kq0, base = d.kq0[ip], d.base[ip]
    v_oc, r_b = bat["voltage"][ib], bat["resistance"][ib]

    m = o["gtow"]
    np.add(mot["mass"][im], prop["mass"][ip], out=m)
    m += e_mass
    m *= n
    m += req.fixed_mass
    m += bat["mass"][ib]
    m /= req.closure_divisor
    weight = m * G
    aux = req.auxiliary_power

    # Hover at take-off weight: the reported hover point.
    ln_w = np.log(weight)
    ln_target = ln_w - (d.ln_kt0[ip] + math.log(n))
    z = 0.5 * ln_target
    z -= d.half_ln_ct_ref[ip]
    w_h, i_mh, v_mh, p_h = _hover_core(d, ln_target, z, base, kv, rm, i0a, i0b, kq0, r_e)
    o["hover_speed"][...] = w_h
    o["hover_motor_current"][...] = i_mh
    p_tot = o["hover_power"]
    np.multiply(p_h, n, out=p_tot)
    p_tot += aux
    i_bat_h, v_bus_h, ok_h = _bus(p_tot, v_oc, r_b)
    all_ok_h = bool(ok_h.all())
    thr = o["hover_throttle"]
    np.multiply(i_mh, r_e, out=thr)
    thr += v_mh
    thr /= v_bus_h
    np.multiply(thr, i_mh, out=o["hover_current"])
    usable = o["usable_charge"]
    np.take(d.usable, ib, out=usable)
    ht = o["hover_time"]
    np.divide(usable, i_bat_h, out=ht)
    if not all_ok_h:
        ht[~ok_h] = 0.0

    # Full throttle at the nominal voltage under sag.
    w_f, i_f, t_f, p_f = _full_core(d, req, base, kv, rm, i0a, i0b, kq0, d.kt0[ip], v_oc, r_b, r_e)
    o["max_speed"][...] = w_f
    o["max_current"][...] = i_f
    o["max_thrust"][...] = t_f
    tw = o["thrust_to_weight"]
    np.multiply(t_f, n, out=tw)
    tw /= weight

    # Mission: charge drawn over the segments; sustained currents for the ESC rating.
    charge = o["charge_drawn"]
    charge[...] = 0.0
    sustained = i_mh.copy()
    if not all_ok_h:
        sustained[~ok_h] = np.inf
    feasible_power = ok_h if all_ok_h else ok_h.copy()
    all_ok = all_ok_h
    for seg in req.mission_segments():  # a loop over a mission's few segments
        if seg.full_throttle:
            p_seg = p_f * n
            p_seg += aux
            i_seg, _, ok = _bus(p_seg, v_oc, r_b)
            i_seg *= seg.duration
            charge += i_seg
        else:
            if seg.thrust_ratio == 1.0 and seg.mass_drop == 0.0 and seg.drag == 0.0 and seg.climb_rate == 0.0:
                i_ms, i_seg, ok = i_mh, i_bat_h, ok_h  # hover at take-off weight: computed above
            else:
                w_s = (m - seg.mass_drop) * G * seg.thrust_ratio
                thrust = np.sqrt(w_s * w_s + seg.drag * seg.drag) / n
                extra = thrust * seg.climb_rate + seg.drag * seg.speed / n
                lt = np.log(thrust)
                lt -= d.ln_kt0[ip]
                zs = 0.5 * lt
                zs -= d.half_ln_ct_ref[ip]
                _, i_ms, _, p_s = _hover_core(d, lt, zs, base, kv, rm, i0a, i0b, kq0, r_e, extra)
                p_s *= n
                p_s += aux
                i_seg, _, ok = _bus(p_s, v_oc, r_b)
            seg_ok = bool(ok.all())
            if seg_ok:
                charge += i_seg * seg.duration
                np.maximum(sustained, i_ms, out=sustained)
            else:
                charge += np.where(ok, i_seg, np.inf) * seg.duration
                np.maximum(sustained, np.where(ok, i_ms, np.inf), out=sustained)
        if not bool(ok.all()):
            if all_ok:
                feasible_power = feasible_power.copy()
            feasible_power &= ok
            all_ok = False

    # Limits (relative margins; NaN where the limit is unknown).
    mg["prop_frame"][...] = d.frame[ip]
    if d.prop_range_unknown:
        mg["prop_motor_range"][...] = np.nan
    else:
        mg["prop_motor_range"][...] = _range_margin(prop["diameter"][ip], mot["min_prop"][im], mot["max_prop"][im], rtol=0.005)
    si = d.s_idx[ib]
    k = im * d.n_s
    k += si
    np.take(d.cells_motor, k, out=mg["cells_motor"])
    if esc is None:
        np.multiply(ie, d.n_s, out=k)
        k += si
        np.take(d.cells_esc, k, out=mg["cells_esc"])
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
    np.multiply(w_f, d.tip_factor[ip], out=tip)
    x = mg["tip_mach"]
    np.maximum(tip, 1e-12, out=x)
    np.divide(req.max_tip_mach, x, out=x)
    x -= 1.0
    for name, key, lim, value in (("prop_speed", "max_speed", prop, w_f), ("motor_current", "max_current", mot, i_f), ("motor_power", "max_power", mot, p_f)):
        x = mg[name]
        if d.unknown[key]:
            x[...] = np.nan
        else:
            np.divide(lim[key][ip if lim is prop else im], value, out=x)
            x -= 1.0
    x = mg["endurance"]
    np.divide(usable, charge, out=x)
    x -= 1.0
    if not all_ok:
        x[~feasible_power] = -1.0
    x = mg["esc_continuous"]
    sustained *= req.esc_sustained_margin
    np.maximum(sustained, i_f, out=sustained)
    np.divide(e_cont, sustained, out=x)
    x -= 1.0
    x = mg["esc_burst"]
    np.divide(e_burst, i_f * req.esc_burst_margin, out=x)
    x -= 1.0
    x = mg["battery_current"]
    cur = i_f * n
    cur += aux / v_oc
    cur *= req.battery_margin
    np.divide(bat["max_current"][ib], cur, out=x)
    x -= 1.0
    c = o["cost"]
    np.add(mot["price"][im], prop["price"][ip], out=c)
    c += e_price
    c *= n
    c += bat["price"][ib]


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
    ok = None
    for name in LIMIT_NAMES:
        mg = margins[name]
        bad = mg < 0.0
        ok = ~bad if ok is None else ok & ~bad
    return ok


def first_failure(margins: dict) -> np.ndarray:
    """Index into :data:`LIMITS` of the first failing limit, -1 when feasible."""
    shape = np.shape(margins[LIMIT_NAMES[0]])
    out = np.full(shape, -1, dtype=np.int16)
    for k in range(len(LIMIT_NAMES) - 1, -1, -1):
        out = np.where(margins[LIMIT_NAMES[k]] < 0.0, k, out)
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
