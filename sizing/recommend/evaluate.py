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


def _hover(parts, req, im, ip, thrust, r_esc, extra_power=0.0, base=None):
    """Motor-side point for a thrust per rotor (static rotor + extra shaft power [W]).

    Speed from T = kT CT(omega) omega^2 by two Newton steps in ln(omega) (the table
    gives d ln CT / d ln omega), from the guess at a reference CT; CP follows to first
    order in the last step. Independent of the battery.
    """
    tab = parts.table
    if base is None:
        base = ip * tab.speeds.size
    kt0 = parts.prop["kt0"][ip]
    kq0 = parts.prop["kq0"][ip]
    kv = parts.motor["kv"][im]
    target = thrust / kt0
    w = np.sqrt(target / parts.prop["ct_ref"][ip])
    for _ in range(2):  # Newton on ln(CT) + 2 ln(omega) = ln(T / kT)
        ct, cp, sct, scp = tab.lookup(base, w)
        step = (target / (ct * w * w)) ** (1.0 / (2.0 + sct))
        w = w * step
    cp = cp * step**scp
    i0 = mm.no_load_current_at_speed(parts.motor["i0"][im], w, parts.motor["w_ref"][im], req.no_load_exponent)
    current = (kq0 * cp * w * w + extra_power / w) * kv + i0
    v_motor = w / kv + current * parts.motor["rm"][im]
    power = current * (v_motor + current * r_esc)  # drawn from the bus per rotor [W]
    return w, current, v_motor, power


def _bus(power_total, v_oc, r_b):
    """Battery current and bus voltage for a total power drawn (sag): P = (V_oc - R I) I."""
    disc = v_oc * v_oc - 4.0 * r_b * power_total
    ok = disc >= 0.0
    root = np.sqrt(np.where(ok, disc, 0.0))
    current = np.where(ok, 2.0 * power_total / (v_oc + root), np.inf)
    return current, v_oc - r_b * current, ok


def _full_throttle(parts, req, im, ip, v_oc, r_b, r_esc, iterations=3, base=None):
    """Full-throttle point: quadratic in omega with CP and I0 frozen, fixed-point refreshed.

    Each refresh shrinks the error by about |d ln CP / d ln omega| ~ 0.05; CT and CP at
    the final speed follow to first order from the last table lookup.
    """
    tab = parts.table
    if base is None:
        base = ip * tab.speeds.size
    kv = parts.motor["kv"][im]
    rm = parts.motor["rm"][im]
    i0r = parts.motor["i0"][im]
    wref = parts.motor["w_ref"][im]
    kq0 = parts.prop["kq0"][ip]
    n = req.rotor_count
    r_tot = rm + r_esc + n * r_b
    b = 1.0 / kv
    w = 0.8 * kv * v_oc
    i_aux = req.auxiliary_power / np.maximum(v_oc, 1e-9)  # payload current at V_oc (small)
    c_fixed = r_b * i_aux - v_oc
    for _ in range(iterations):
        w_prev = w
        ct, cp, sct, scp = tab.lookup(base, w)
        i0 = mm.no_load_current_at_speed(i0r, w, wref, req.no_load_exponent)
        a = kq0 * cp * kv * r_tot
        c = i0 * r_tot + c_fixed
        disc = b * b - 4.0 * a * c
        w = np.where(c < 0, -2.0 * c / (b + np.sqrt(np.maximum(disc, 0.0))), 0.0)
    ratio = np.where(w_prev > 0, w / w_prev, 1.0)
    ct = ct * ratio**sct
    cp = cp * ratio**scp
    i0 = mm.no_load_current_at_speed(i0r, w, wref, req.no_load_exponent)
    current = kq0 * cp * w * w * kv + i0
    thrust = parts.prop["kt0"][ip] * ct * w * w
    v_motor = w / kv + current * rm
    return w, current, thrust, v_motor * current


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
    """
    im, ip, ie, ib = np.broadcast_arrays(*(np.asarray(x, dtype=np.intp) for x in (im, ip, ie, ib)))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        if im.ndim != 1 or im.size <= 2 * BLOCK:
            return _evaluate(parts, req, im, ip, ie, ib, esc_override)
        # Blocks that stay in the CPU cache are 1.5-2 x faster than one huge batch.
        outs = []
        for s in range(0, im.size, BLOCK):
            sl = slice(s, s + BLOCK)
            esc = None if esc_override is None else {k: np.broadcast_to(v, im.shape)[sl] for k, v in esc_override.items()}
            outs.append(_evaluate(parts, req, im[sl], ip[sl], ie[sl], ib[sl], esc))
        return {k: ({n: np.concatenate([o[k][n] for o in outs]) for n in outs[0][k]} if k == "margins" else np.concatenate([o[k] for o in outs]))
                for k in outs[0]}


def _evaluate(parts, req, im, ip, ie, ib, esc_override):
    im, ip, ie, ib = np.broadcast_arrays(*(np.asarray(x, dtype=np.intp) for x in (im, ip, ie, ib)))
    n = req.rotor_count
    bat = parts.battery
    if esc_override is None:
        esc = _take(parts.esc, ie)
    else:
        esc = {k: np.broadcast_to(v, im.shape) for k, v in esc_override.items()}
    m = gtow(parts, req, im, ip, esc["mass"], ib)
    weight = m * G
    v_oc = bat["voltage"][ib]
    r_b = bat["resistance"][ib]
    r_e = esc["resistance"]
    s = bat["series"][ib]

    base = ip * parts.table.speeds.size
    # Hover at take-off weight: the reported hover point.
    w_h, i_mh, v_mh, p_h = _hover(parts, req, im, ip, weight / n, r_e, base=base)
    i_bat_h, v_bus_h, ok_h = _bus(n * p_h + req.auxiliary_power, v_oc, r_b)
    throttle_h = (v_mh + i_mh * r_e) / v_bus_h
    hover_current = throttle_h * i_mh
    usable = bat["capacity"][ib] * req.usable_fraction
    hover_time = np.where(ok_h, usable / i_bat_h, 0.0)

    # Full throttle at the nominal voltage under sag.
    w_f, i_f, t_f, p_f = _full_throttle(parts, req, im, ip, v_oc, r_b, r_e, base=base)
    tw = n * t_f / weight

    # Mission: charge drawn over the segments; sustained currents for the ESC rating.
    charge = np.zeros(im.shape)
    sustained = np.where(ok_h, i_mh, np.inf)
    feasible_power = ok_h.copy()
    for seg in req.mission_segments():  # a loop over a mission's few segments
        if seg.full_throttle:
            i_seg, _, ok = _bus(n * p_f + req.auxiliary_power, v_oc, r_b)
            charge = charge + i_seg * seg.duration
            feasible_power &= ok
            continue
        if seg.thrust_ratio == 1.0 and seg.mass_drop == 0.0 and seg.drag == 0.0 and seg.climb_rate == 0.0:
            i_ms, i_seg, ok = i_mh, i_bat_h, ok_h  # hover at take-off weight: computed above
        else:
            w_s = (m - seg.mass_drop) * G * seg.thrust_ratio
            thrust = np.sqrt(w_s * w_s + seg.drag * seg.drag) / n
            extra = thrust * seg.climb_rate + seg.drag * seg.speed / n
            _, i_ms, _, p_s = _hover(parts, req, im, ip, thrust, r_e, extra_power=extra, base=base)
            i_seg, _, ok = _bus(n * p_s + req.auxiliary_power, v_oc, r_b)
        charge = charge + np.where(ok, i_seg, np.inf) * seg.duration
        sustained = np.maximum(sustained, np.where(ok, i_ms, np.inf))
        feasible_power &= ok

    dia = parts.prop["diameter"][ip]
    tip = w_f * dia / 2.0 / req.speed_of_sound
    mot = parts.motor
    v_max_cells = s * req.cell_max_voltage
    margins = {
        "prop_frame": np.minimum(req.max_diameter / dia - 1.0, dia / req.min_diameter - 1.0 if req.min_diameter > 0 else np.inf),
        "prop_motor_range": _range_margin(dia, mot["min_prop"][im], mot["max_prop"][im], rtol=0.005),
        "cells_motor": np.fmin(_range_margin(s, mot["min_cells"][im], mot["max_cells"][im]), _upper(mot["max_voltage"][im], v_max_cells)),
        "cells_esc": np.fmin(_range_margin(s, esc["min_cells"], esc["max_cells"]), _upper(esc["max_voltage"], v_max_cells)),
        "thrust_to_weight": tw / req.load_factor - 1.0,
        "hover_throttle": np.where(ok_h, req.hover_throttle_limit / throttle_h - 1.0, -1.0),
        "tip_mach": req.max_tip_mach / np.maximum(tip, 1e-12) - 1.0,
        "prop_speed": _upper(parts.prop["max_speed"][ip], w_f),
        "endurance": np.where(feasible_power, usable / charge - 1.0, -1.0),
        "motor_current": _upper(mot["max_current"][im], i_f),
        "motor_power": _upper(mot["max_power"][im], p_f),
        "esc_continuous": _upper(esc["continuous"], np.maximum(req.esc_sustained_margin * sustained, i_f)),
        "esc_burst": _upper(esc["burst"], req.esc_burst_margin * i_f),
        "battery_current": _upper(bat["max_current"][ib], req.battery_margin * (n * i_f + req.auxiliary_power / v_oc)),
    }
    cost = n * (mot["price"][im] + parts.prop["price"][ip] + esc["price"]) + bat["price"][ib]
    return {
        "gtow": m,
        "hover_time": hover_time,
        "hover_speed": w_h,
        "hover_current": hover_current,
        "hover_motor_current": i_mh,
        "hover_throttle": throttle_h,
        "hover_power": n * p_h + req.auxiliary_power,
        "max_current": i_f,
        "max_thrust": t_f,
        "thrust_to_weight": tw,
        "max_speed": w_f,
        "tip_mach": tip,
        "charge_drawn": charge,
        "usable_charge": usable,
        "cost": cost,
        "margins": margins,
    }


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
