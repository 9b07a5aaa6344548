"""Blade-element momentum theory (BEMT) for propellers in hover and axial climb.

Frozen records in, one pure :func:`solve` out (the CCBlade pattern). The unknown of each
blade element is its inflow angle phi, found by a *bracketed* root of one residual
(Ning 2014), so the solve either converges on every element or raises
:class:`~rotorbase.errors.ConvergenceError` naming where it could not; it never assumes
zero load. The root solve is vectorised over operating points x blade elements at once
(Chandrupatla's bracketed method on numpy arrays; the only Python loop is over iterations;
sines and cosines come from one tan and one sqrt, which numpy computes several times
faster, and blocks of 2**14 elements keep the temporaries in cache).

The residual (derived here for a propeller, hover included)
----------------------------------------------------------
Per annulus, momentum with Prandtl tip/hub loss F gives
dT = 4 pi r rho F |Va| (Va - V) dr and dQ = 4 pi r^3 rho F |Va| Omega a' dr, with Va the
axial velocity at the disk, V the climb speed and a' the angular induction; the blade
element gives dT = (1/2) rho W^2 B c cn dr, dQ = (1/2) rho W^2 B c ct r dr with
cn = cl cos(phi) - cd sin(phi), ct = cl sin(phi) + cd cos(phi). Writing
Va = Vt tan(phi), W = Vt / cos(phi) with the swirl-reduced tangential speed
Vt = Omega r (1 - a') and sigma' = B c / (2 pi r), the torque balance gives
1 - a' = 4 F |s| c_ / (4 F |s| c_ + sigma' ct) (s = sin phi, c_ = cos phi), and the thrust
balance becomes

    f(phi) = sigma' cn - 4 F |s| s + lambda_r (4 F |s| c_ + k sigma' ct) = 0,

lambda_r = V / (Omega r), k = 1 with swirl, 0 without. It has no singularity at V = 0
(hover: sigma' cn = 4 F sin^2 phi) nor at phi = 0, which is why this form is used rather
than Ning's a-based one (that divides by V). This is the METHOD.md annulus balance
4 lambda F (lambda - lambda_c) r = (sigma/2) G (lambda^2 + r^2) written in phi.
The first bracket is phi_e -+ (0.02 + 0.1 |phi_e|) around a small-angle estimate phi_e
(momentum = blade element with the airfoil's lift curve linearised, one Prandtl pass;
:func:`_inflow_estimate`); it holds a sign change on ~98 % of the benchmark's elements, which then
need ~5 Chandrupatla steps instead of ~10. Elsewhere the full ranges are used: (0, pi/2)
when f(0+) > 0 (positive lift at zero inflow, the normal case), narrowed to the side of
the first bracket that keeps the sign change, and (-pi/2, 0) otherwise (the element
drives air upward); f(pi/2) < 0 and f(-pi/2) > 0 for any physical section polar, so a
bracket exists except for impossible inputs, which raise.

Where a stalled section polar falls steeply with angle of attack, the residual can have
several roots (about 6 % of the elements of the UIUC validation, with CALIBRATED); the
solver returns the one in the bracket above, deterministically for given inputs, as every
BEM code must choose one. A scalar loop with scipy's brentq and the same bracket
sequence (benchmarks/bench_bemt.py) returns the same roots. Which root is taken moves the
UIUC median errors by up to ~0.5 points (benchmarks/validate_uiuc.py). Swirl lowers the
tangential speed by a' (profile drag included), which in hover leaves phi unchanged and
lowers thrust and power by ~5 % on a typical 10 in propeller; ``swirl=False`` drops it.

Re and Mach of each section are taken at Omega r / cos(phi): the relative speed with the
axial induction but without the swirl reduction, so the residual stays a function of
phi alone (CCBlade takes the undisturbed speed; the axial induction matters in hover).

Coefficients
------------
``ct``, ``cp`` follow the UIUC/propeller convention CT = T/(rho n^2 D^4),
CP = P/(rho n^3 D^5), n in rev/s; ``ct_omega``, ``cp_omega`` are the rotorcraft
(Vu et al. 2019, Leishman) C_T = T/(rho pi Omega^2 R^4), C_P = P/(rho pi Omega^3 R^5).

References
----------
S.A. Ning, "A simple solution method for the blade element momentum equations with
guaranteed convergence", Wind Energy 17 (2014) 1327-1345, doi:10.1002/we.1636.
J.G. Leishman, Principles of Helicopter Aerodynamics, 2nd ed., 2006, ch. 3.
N.A. Vu, D.K. Dang, T. Le Dinh, Aerosp. Sci. Technol. 90 (2019) 314-326, eqs (10)-(30).
T.R. Chandrupatla, "A new hybrid quadratic/bisection algorithm for finding the zero of
a nonlinear function without using derivatives", Adv. Eng. Softw. 28 (1997) 145-149.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from rotorbase.errors import ConvergenceError, RotorbaseError

from .airfoil import CALIBRATED, LinearAirfoil

#: Default air properties: ISA sea level.
DENSITY = 1.225  # kg/m^3
VISCOSITY = 1.81e-5  # Pa s
SPEED_OF_SOUND = 340.3  # m/s

# Bracket ends keep |phi| off 0 and pi/2 (tan and 1/cos are finite there).
_PHI_EPS = 1e-9
# Elements per chunk of the batched solve: keeps temporaries in cache and memory sane
# (2**14 was fastest of 2**11..2**16 on benchmarks/bench_bemt.py).
_CHUNK_ELEMENTS = 1 << 14


class RotorGeometryError(RotorbaseError, ValueError):
    """A rotor record or operating point is not physical (names the field and value)."""


def _array(value, name):
    a = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(a)):
        raise RotorGeometryError(f"{name} has non-finite values ({a!r}); give finite numbers")
    return a


@dataclass(frozen=True, eq=False)
class Rotor:
    """A propeller (or a batch of propellers sharing the radial stations).

    Parameters
    ----------
    tip_radius : float or array     Tip radius R. [m]  (batch shape ``B``)
    hub_radius : float or array     Hub radius; the hub loss vanishes at it. [m]
    blade_count : int or array      Number of blades. [-]
    radial_stations : array (N,)    Stations r/R, increasing, in (0, 1]. [-]
    chord : array (B..., N)         Chord at the stations. [m]
    twist : array (B..., N)         Blade angle beta at the stations (to the plane of
                                    rotation). [rad]
    airfoil : callable              ``(alpha [rad], re, mach) -> (cl, cd)``, vectorised.

    Every array field broadcasts against the others; the batch shape is what the
    operating points of :func:`solve` broadcast against.
    """

    tip_radius: float | np.ndarray
    hub_radius: float | np.ndarray
    blade_count: int | np.ndarray
    radial_stations: np.ndarray
    chord: np.ndarray
    twist: np.ndarray
    airfoil: Callable = field(default_factory=LinearAirfoil)

    def __post_init__(self):
        R = _array(self.tip_radius, "tip_radius")
        Rh = _array(self.hub_radius, "hub_radius")
        B = _array(self.blade_count, "blade_count")
        x = _array(self.radial_stations, "radial_stations")
        c = _array(self.chord, "chord")
        beta = _array(self.twist, "twist")
        if x.ndim != 1 or x.size < 2 or np.any(np.diff(x) <= 0) or x[0] <= 0 or x[-1] > 1 + 1e-12:
            raise RotorGeometryError(
                f"radial_stations must be a 1-D increasing array of r/R in (0, 1] with at least 2 stations; got {x!r}"
            )
        if c.shape[-1:] != x.shape or beta.shape[-1:] != x.shape:
            raise RotorGeometryError(
                f"chord {c.shape} and twist {beta.shape} must end with the number of stations {x.size}"
            )
        if np.any(R <= 0):
            raise RotorGeometryError(f"tip_radius must be positive; got {R!r}")
        if np.any(Rh < 0) or np.any(Rh / R > x[0] + 1e-12):
            raise RotorGeometryError(
                f"hub_radius must be >= 0 and not beyond the first station r/R = {x[0]:g}; got {Rh!r} (R = {R!r})"
            )
        if np.any(B < 1) or np.any(B != np.round(B)):
            raise RotorGeometryError(f"blade_count must be a whole number >= 1; got {B!r}")
        if np.any(c <= 0):
            raise RotorGeometryError("chord must be positive at every station")
        if not callable(self.airfoil):
            raise RotorGeometryError(f"airfoil must be a callable (alpha, re, mach) -> (cl, cd); got {self.airfoil!r}")
        for name, value in (("tip_radius", R), ("hub_radius", Rh), ("blade_count", B),
                            ("radial_stations", x), ("chord", c), ("twist", beta)):
            object.__setattr__(self, name, value)
        np.broadcast_shapes(R.shape, Rh.shape, B.shape, c.shape[:-1], beta.shape[:-1])

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """Shape of the batch of rotors (``()`` for one rotor)."""
        return np.broadcast_shapes(
            np.shape(self.tip_radius), np.shape(self.hub_radius), np.shape(self.blade_count),
            self.chord.shape[:-1], self.twist.shape[:-1],
        )

    @property
    def diameter(self):
        """Tip diameter 2R. [m]"""
        return 2.0 * self.tip_radius

    @property
    def chord_over_radius(self):
        """c/R at the stations. [-]"""
        return self.chord / np.asarray(self.tip_radius)[..., None]

    @property
    def solidity(self):
        """Thrust-weighted solidity sigma = B int c dr / (pi R^2) over the stations. [-]"""
        R = np.asarray(self.tip_radius)
        return self.blade_count * np.trapezoid(self.chord, self.radial_stations * R[..., None], axis=-1) / (np.pi * R**2)


@dataclass(frozen=True, eq=False)
class RotorPerformance:
    """The solution of :func:`solve` at each operating point (arrays of the broadcast shape).

    Attributes
    ----------
    thrust : Thrust. [N]
    torque : Shaft torque. [N m]
    power : Shaft power = torque x rotational_speed (drive losses not included). [W]
    ct, cp : UIUC coefficients T/(rho n^2 D^4), P/(rho n^3 D^5), n in rev/s. [-]
    rotational_speed : [rad/s]      axial_speed : [m/s]
    density : [kg/m^3]              diameter : [m]
    converged : True where every element's bracketed root met the tolerance (always
        True: a failure raises instead). [-]
    iterations : Largest number of root iterations used. [-]
    sections : dict of per-element arrays (``inflow_angle``, ``angle_of_attack`` [rad],
        ``reynolds``, ``mach``, ``cl``, ``cd``, ``tip_loss``, ``radius`` [m],
        ``dthrust_dr`` [N/m], ``dtorque_dr`` [N]) when asked for, else None.
    """

    thrust: np.ndarray
    torque: np.ndarray
    power: np.ndarray
    ct: np.ndarray
    cp: np.ndarray
    rotational_speed: np.ndarray
    axial_speed: np.ndarray
    density: np.ndarray
    diameter: np.ndarray
    speed_of_sound: np.ndarray
    converged: np.ndarray
    iterations: int
    sections: dict | None = None

    @property
    def ct_omega(self):
        """C_T = T/(rho pi Omega^2 R^4) (Vu et al. 2019 eq. 16). [-]"""
        return self.ct * 4.0 / np.pi**3

    @property
    def cp_omega(self):
        """C_P = P/(rho pi Omega^3 R^5). [-]"""
        return self.cp * 4.0 / np.pi**4

    @property
    def cq_omega(self):
        """C_Q = Q/(rho pi Omega^2 R^5) (equal to C_P). [-]"""
        return self.cp_omega

    @property
    def advance_ratio(self):
        """J = V/(n D). [-]"""
        n = self.rotational_speed / (2.0 * np.pi)
        return self.axial_speed / (n * self.diameter)

    @property
    def efficiency(self):
        """Propulsive efficiency T V / P (0 in hover). [-]"""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.power > 0, self.thrust * self.axial_speed / self.power, np.nan)

    @property
    def figure_of_merit(self):
        """Hover figure of merit T^1.5 / sqrt(2 rho A) / P (meaningful at V = 0). [-]"""
        area = np.pi * (self.diameter / 2.0) ** 2
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.power > 0, np.abs(self.thrust) ** 1.5 / np.sqrt(2 * self.density * area) / self.power, np.nan)

    @property
    def tip_mach(self):
        """Helical tip Mach number sqrt((Omega R)^2 + V^2)/a. [-]"""
        tip = self.rotational_speed * self.diameter / 2.0
        return np.hypot(tip, self.axial_speed) / self.speed_of_sound

    def to_frame(self):
        """The scalar results as a tidy DataFrame (one row per operating point)."""
        import pandas as pd

        cols = {
            "rotational_speed": self.rotational_speed, "axial_speed": self.axial_speed,
            "thrust": self.thrust, "torque": self.torque, "power": self.power,
            "ct": self.ct, "cp": self.cp, "figure_of_merit": self.figure_of_merit,
        }
        return pd.DataFrame({k: np.ravel(np.broadcast_to(v, np.shape(self.thrust))) for k, v in cols.items()})


# --------------------------------------------------------------------------- geometry


def _eq10_twist_deg(x):
    # Eq. (10) in Vu et al. 2019: UIUC/GWS props, x = r/R in 0.15-1. [deg]
    return 29.864 * x**3 - 72.479 * x**2 + 33.902 * x + 19.087


def _eq11_chord(x):
    # Eq. (11) in Vu et al. 2019: c/R. [-]
    return -0.4748 * x**2 + 0.3978 * x + 0.1956


#: Rules for fitting the paper's twist shape to a propeller's pitch (see generic_rotor).
TWIST_RULES = ("scale", "shift", "helical")

#: Blade shapes of :func:`generic_rotor`: the paper's eqs (10)-(11), or the median blade of
#: the UIUC propellers.
BLADES = ("paper", "uiuc-median")

# The median two-blade UIUC blade (volumes 1-2): at each station r/R, the median over the
# calibration half of the props (CRC32 of the name even; benchmarks/validate_uiuc.py) of
# c/R and of beta / atan(P / (2 pi 0.75 R)). Aggregate statistics, not data rows.
_UIUC_X = np.round(np.arange(0.15, 1.0001, 0.05), 2)
_UIUC_C = np.array([0.1550, 0.1540, 0.1640, 0.1689, 0.1775, 0.1820, 0.1887, 0.1895, 0.1860, 0.1814, 0.1810,
                    0.1670, 0.1560, 0.1420, 0.1270, 0.1145, 0.0879, 0.0420])
_UIUC_T = np.array([2.2906, 2.4196, 2.3308, 2.1449, 1.9451, 1.7748, 1.6017, 1.4831, 1.3855, 1.2834, 1.1894,
                    1.1000, 1.0312, 0.9544, 0.9005, 0.8370, 0.7497, 0.6366])


def generic_rotor(diameter, pitch, blade_count=2, *, n_elements=20, hub_ratio=0.15, airfoil=None,
                  twist_rule="scale", pitch_factor=1.0, chord_factor=1.0, blade="paper"):
    """A propeller known only by diameter, pitch and blade count (Vu et al. 2019 eqs 10-11).

    Chord follows eq. (11). The twist of eq. (10) was fitted on UIUC/GWS propellers of
    one family, so it is fitted to the propeller's pitch P: the target is the geometric
    helix angle at 75 % radius, beta_75 = atan(P' / (2 pi 0.75 R)) with P' = pitch_factor P,
    and the rule is

    * ``"scale"`` (default): beta(x) = theta_10(x) beta_75 / theta_10(0.75), i.e. eq. (10)
      multiplied so that it passes through beta_75 (theta_10(0.75) = 16.34 deg);
    * ``"shift"``: beta(x) = theta_10(x) + beta_75 - theta_10(0.75);
    * ``"helical"``: a constant-pitch helix beta(x) = atan(P' / (2 pi x R)) (eq. 11 chord).

    ``blade="uiuc-median"`` replaces eqs (10)-(11) by the median blade of the UIUC
    propellers (c/R and beta/beta_75 per station, tabulated; ``twist_rule`` is then
    unused). ``pitch_factor`` and ``chord_factor`` (1 by default) scale pitch and chord:
    :data:`GENERIC_CALIBRATED` holds the global values fitted on the UIUC static tests,
    which make the generic rotor much closer to real propellers (eq. (11) chords are
    ~45 % wider than the UIUC median blade).

    Parameters
    ----------
    diameter : numeric      Tip diameter. [m]
    pitch : numeric         Geometric pitch. [m]
    blade_count : numeric   Number of blades. [-]
    n_elements : int        Number of blade elements (n_elements + 1 stations). [-]
    hub_ratio : float       Hub radius over tip radius; also the first station (eqs 10-11
                            are fitted from x = 0.15). [-]
    airfoil : callable      Section model; default :class:`LinearAirfoil`.

    Returns
    -------
    Rotor  (batch shape = broadcast shape of diameter, pitch and blade_count)
    """
    if blade not in BLADES:
        raise RotorGeometryError(f"blade {blade!r} is unknown; choose one of {', '.join(BLADES)}")
    if twist_rule not in TWIST_RULES:
        raise RotorGeometryError(f"twist_rule {twist_rule!r} is unknown; choose one of {', '.join(TWIST_RULES)}")
    if int(n_elements) < 2:
        raise RotorGeometryError(f"n_elements must be at least 2; got {n_elements!r}")
    D = _array(diameter, "diameter")
    P = _array(pitch, "pitch") * pitch_factor
    B = _array(blade_count, "blade_count")
    if np.any(D <= 0) or np.any(P <= 0):
        raise RotorGeometryError(f"diameter and pitch must be positive; got diameter={D!r}, pitch={P!r}")
    R = D / 2.0
    x = np.linspace(hub_ratio, 1.0, int(n_elements) + 1)
    Rb = np.asarray(R)[..., None]
    Pb = np.asarray(P)[..., None]
    beta75 = np.arctan(Pb / (2.0 * np.pi * 0.75 * Rb))
    if blade == "uiuc-median":
        twist = np.interp(x, _UIUC_X, _UIUC_T) * beta75
    elif twist_rule == "scale":
        twist = np.deg2rad(_eq10_twist_deg(x)) * beta75 / np.deg2rad(_eq10_twist_deg(0.75))
    elif twist_rule == "shift":
        twist = np.deg2rad(_eq10_twist_deg(x)) + beta75 - np.deg2rad(_eq10_twist_deg(0.75))
    else:
        twist = np.arctan(Pb / (2.0 * np.pi * x * Rb))
    c_over_r = np.interp(x, _UIUC_X, _UIUC_C) if blade == "uiuc-median" else _eq11_chord(x)
    chord = chord_factor * c_over_r * Rb * np.ones_like(twist)
    shape = np.broadcast_shapes(R.shape, P.shape, B.shape)
    return Rotor(
        tip_radius=np.broadcast_to(R, shape), hub_radius=np.broadcast_to(hub_ratio * R, shape),
        blade_count=np.broadcast_to(B, shape), radial_stations=x,
        chord=np.broadcast_to(chord, shape + x.shape), twist=np.broadcast_to(twist, shape + x.shape),
        airfoil=airfoil if airfoil is not None else LinearAirfoil(),
    )


def rotor_from_geometry(r_over_R, c_over_R, beta, diameter, blade_count=2, *, hub_radius=None,
                        airfoil=None, n_elements=None):
    """A rotor from a measured blade geometry (a UIUC ``*_geom.txt`` table).

    Parameters
    ----------
    r_over_R : array (N,)        Stations r/R. [-]
    c_over_R : array (..., N)    Chord over tip radius. [-]
    beta : array (..., N)        Blade angle. [rad]
    diameter : numeric           Tip diameter. [m]
    blade_count : numeric        Number of blades. [-]
    hub_radius : numeric or None Hub radius [m]; default the first station's radius (UIUC
                                 tables start at 0.15 R, at the hub fairing).
    airfoil : callable           Section model; default :class:`LinearAirfoil`.
    n_elements : int or None     Resample onto n_elements + 1 equally spaced stations
                                 (linear interpolation) between the first and last.
    """
    x = _array(r_over_R, "r_over_R")
    c = _array(c_over_R, "c_over_R")
    b = _array(beta, "beta")
    if x.ndim != 1:
        raise RotorGeometryError("r_over_R must be 1-D")
    order = np.argsort(x)
    x, c, b = x[order], c[..., order], b[..., order]
    if n_elements is not None:
        xn = np.linspace(x[0], x[-1], int(n_elements) + 1)
        c = np.apply_along_axis(lambda v: np.interp(xn, x, v), -1, c) if c.ndim > 1 else np.interp(xn, x, c)
        b = np.apply_along_axis(lambda v: np.interp(xn, x, v), -1, b) if b.ndim > 1 else np.interp(xn, x, b)
        x = xn
    D = _array(diameter, "diameter")
    R = D / 2.0
    Rh = x[0] * R if hub_radius is None else _array(hub_radius, "hub_radius")
    return Rotor(
        tip_radius=R, hub_radius=Rh, blade_count=blade_count, radial_stations=x,
        chord=c * np.asarray(R)[..., None], twist=b,
        airfoil=airfoil if airfoil is not None else LinearAirfoil(),
    )


# --------------------------------------------------------------------------- root solver


def chandrupatla(fun, a, b, fa, fb, *, state=None, xtol=1e-10, rtol=4 * np.finfo(float).eps, max_iter=100,
                 what="root"):
    """Vectorised bracketed root of ``fun`` on each element of the brackets [a, b].

    ``fun(x, state)`` returns the residual at ``x`` for the unconverged elements that
    ``state`` describes. By default ``state`` is the array of their indices into the
    original arrays; any object with a ``take(keep)`` method (returning the state of a
    subset) may be passed instead, so that per-element constants travel with the
    unconverged set (the BEM core does this). ``fa``, ``fb`` are the residuals at the
    ends; they must differ in sign (or be zero).

    The unconverged set is compacted only when it has shrunk by a third: converged
    elements in between keep bisecting their final bracket, and their result is not
    touched, which saves the gathers of an every-iteration compaction.

    Returns
    -------
    (x, iterations) : roots [same units as a] and the number of iterations used.

    Raises ConvergenceError if an element does not converge in ``max_iter`` iterations.

    References
    ----------
    T.R. Chandrupatla, Adv. Eng. Softw. 28 (1997) 145-149; the inverse-quadratic step
    with its validity test, bisection otherwise.
    """
    a = np.array(a, dtype=float)
    b = np.array(b, dtype=float)
    fa = np.array(fa, dtype=float)
    fb = np.array(fb, dtype=float)
    n = a.size
    x_out = np.where(fa == 0, a, b)
    idx = np.flatnonzero((fa != 0) & (fb != 0))
    if state is None:
        q = idx
    else:
        q = state.take(idx) if idx.size < n else state
    a, b, fa, fb = a[idx], b[idx], fa[idx], fb[idx]
    c, fc = a.copy(), fa.copy()
    t = np.full(idx.size, 0.5)
    alive = np.ones(idx.size, dtype=bool)
    n_alive = idx.size
    it = 0
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        while n_alive and it < max_iter:
            it += 1
            xt = a + t * (b - a)
            ft = fun(xt, q)
            same = np.sign(ft) == np.sign(fa)
            c = np.where(same, a, b)
            fc = np.where(same, fa, fb)
            b = np.where(same, b, a)
            fb = np.where(same, fb, fa)
            a, fa = xt, ft
            use_a = np.abs(fa) < np.abs(fb)
            xm = np.where(use_a, a, b)
            fm = np.where(use_a, fa, fb)
            tol = 2 * rtol * np.abs(xm) + xtol
            tl = tol / np.abs(b - c)
            done = alive & ((tl > 0.5) | (fm == 0) | ~np.isfinite(tl))
            if done.any():
                x_out[idx[done]] = xm[done]
                alive &= ~done
                n_alive = int(np.count_nonzero(alive))
                if n_alive == 0:
                    break
                if n_alive < _COMPACT * alive.size:
                    keep = np.flatnonzero(alive)
                    idx, a, b, c, fa, fb, fc, tl = (v[keep] for v in (idx, a, b, c, fa, fb, fc, tl))
                    q = q.take(keep)
                    alive = np.ones(keep.size, dtype=bool)
            # Inverse quadratic step where valid (Chandrupatla's test), else bisection;
            # t_q = fa fc / ((fb - fa)(fb - fc)) + (c - a)/(b - a) fa fb / ((fc - fa)(fc - fb)).
            ba = b - a
            d_bc = fb - fc
            xi = (a - b) / (c - b)
            ph = (fa - fb) / (fc - fb)
            quad = (ph * ph < xi) & ((1 - ph) ** 2 < 1 - xi)
            t_q = fc / (fb - fa)
            t_q -= (c - a) / ba * fb / (fc - fa)
            t_q *= fa / d_bc
            t = np.where(quad, t_q, 0.5)
            np.clip(t, tl, 1 - tl, out=t)
            if n_alive < alive.size:  # converged ones: bisect their (valid, finite) bracket
                t[~alive] = 0.5
    if n_alive:
        raise ConvergenceError(
            f"{what}: the bracketed solve did not converge in {max_iter} iterations at {n_alive} of {n} "
            f"elements (first indices {idx[alive][:10].tolist()}); raise max_iter or check the inputs"
        )
    return x_out, it


#: Compact the unconverged set once it is below this share of its last size.
_COMPACT = 0.67


# --------------------------------------------------------------------------- BEM core


def _flatten(rotor: Rotor, out_shape, omega, V, rho, mu, a_sound):
    """Broadcast the rotor batch and the operating points to flat (P,) and (P, N) arrays."""
    N = rotor.radial_stations.size
    flat = {
        "R": np.broadcast_to(rotor.tip_radius, out_shape).ravel(),
        "Rh": np.broadcast_to(rotor.hub_radius, out_shape).ravel(),
        "B": np.broadcast_to(rotor.blade_count, out_shape).ravel(),
        "chord": np.broadcast_to(rotor.chord, out_shape + (N,)).reshape(-1, N),
        "twist": np.broadcast_to(rotor.twist, out_shape + (N,)).reshape(-1, N),
        "omega": np.broadcast_to(omega, out_shape).ravel(),
        "V": np.broadcast_to(V, out_shape).ravel(),
        "rho": np.broadcast_to(rho, out_shape).ravel(),
        "mu": np.broadcast_to(mu, out_shape).ravel(),
        "a": np.broadcast_to(a_sound, out_shape).ravel(),
    }
    return flat


class _Elements:
    """Per-element constants of one chunk, flattened to 1-D (P*N,).

    Everything :meth:`residual` needs is an attribute of the same length, so the
    root loop can compact the set of unconverged elements with :meth:`take`.
    """

    _CONSTS = ("twist", "sigma", "lam", "k_tip", "k_hub", "re0", "mach0", "chord_ratio")
    _FLAGS = ("tip_loss", "hub_loss", "swirl", "climb", "pass_chord_ratio")

    def __init__(self, flat, sl, x, tip_loss, hub_loss, swirl, pass_chord_ratio=False):
        N = x.size
        R = flat["R"][sl]
        P = R.size
        rep = lambda v: np.repeat(v, N)  # noqa: E731
        self.r = (R[:, None] * x[None, :]).ravel()
        self.R = rep(R)
        self.Rh = rep(flat["Rh"][sl])
        self.B = rep(flat["B"][sl])
        self.chord = flat["chord"][sl].ravel()
        self.twist = flat["twist"][sl].ravel()
        self.omega_r = rep(flat["omega"][sl]) * self.r
        self.lam = rep(flat["V"][sl]) / self.omega_r
        self.sigma = self.B * self.chord / (2.0 * np.pi * self.r)
        # Prandtl exponents times |sin phi|: f_tip = k_tip / |sin phi| (Ning 2014 eq. 19).
        with np.errstate(divide="ignore", invalid="ignore"):
            self.k_tip = np.maximum(0.5 * self.B * (self.R - self.r) / self.r, 0.0)
            self.k_hub = np.where(self.Rh > 0, np.maximum(0.5 * self.B * (self.r - self.Rh) / self.Rh, 0.0), np.inf)
        # Re and Mach at phi = 0; at phi they are these over cos(phi) (module doc).
        self.re0 = rep(flat["rho"][sl] / flat["mu"][sl]) * self.chord * self.omega_r
        self.mach0 = self.omega_r / rep(flat["a"][sl])
        # Local c/r, for section models with rotational augmentation (needs_chord_ratio).
        self.chord_ratio = self.chord / self.r
        self.tip_loss, self.hub_loss, self.swirl = tip_loss, hub_loss, swirl
        self.pass_chord_ratio = bool(pass_chord_ratio)
        self.climb = bool(np.any(self.lam != 0.0))
        self.shape = (P, N)

    def take(self, i):
        """The constants of elements ``i`` (a light copy used by the root loop)."""
        sub = object.__new__(_Elements)
        for k in self._CONSTS:
            setattr(sub, k, getattr(self, k)[i])
        for k in self._FLAGS:
            setattr(sub, k, getattr(self, k))
        return sub

    def loss(self, sa):
        """Prandtl tip and hub loss F at |sin phi| = sa (all elements of this set). [-]"""
        inv = np.maximum(sa, 1e-300)
        np.divide(-1.0, inv, out=inv)
        F = None
        if self.tip_loss:
            F = np.multiply(self.k_tip, inv)
            np.exp(F, out=F)
            np.arccos(F, out=F)
        if self.hub_loss:
            Fh = np.multiply(self.k_hub, inv)
            np.exp(Fh, out=Fh)
            np.arccos(Fh, out=Fh)
            F = Fh if F is None else np.multiply(F, Fh, out=F)
        if F is None:
            return np.ones_like(sa)
        F *= (2.0 / np.pi) if (self.tip_loss != self.hub_loss) else (2.0 / np.pi) ** 2
        return F

    def residual(self, phi, airfoil, full=False):
        """f(phi) of the module doc for every element of this set (phi in (-pi/2, pi/2))."""
        # sin and cos from one tan and one sqrt (numpy's float64 sin/cos cost ~5x more);
        # exact identities for |phi| < pi/2, where cos > 0.
        t = np.tan(phi)
        sec = t * t
        sec += 1.0
        np.sqrt(sec, out=sec)
        c = np.divide(1.0, sec)
        s = t
        s *= c
        sa = np.abs(s)
        F = self.loss(sa)
        re = self.re0 * sec
        mach = np.multiply(self.mach0, sec, out=sec)
        alpha = self.twist - phi
        if self.pass_chord_ratio:
            cl, cd = airfoil(alpha, re, mach, chord_ratio=self.chord_ratio)
        else:
            cl, cd = airfoil(alpha, re, mach)
        sig = self.sigma
        m = F * sa if full else np.multiply(F, sa, out=sa)
        m *= 4.0
        cn = cl * c
        cn -= cd * s
        f = sig * cn
        f -= m * s
        if self.climb or full:
            ct = cl * s
            ct += cd * c
        if self.climb:
            f += self.lam * (m * c + sig * ct) if self.swirl else self.lam * (m * c)
        if not full:
            return f
        return f, dict(s=s, c=c, F=F, re=re, mach=mach, alpha=alpha, cl=cl, cd=cd, cn=cn, ct=ct, m=m)


# Airfoil linearisation for the initial inflow estimate: two angles of attack on a grid
# of Reynolds numbers (log-spaced), interpolated per element.
_LIN_LOG_RE = np.linspace(np.log(1e3), np.log(1e8), 21)
_LIN_ALPHA = (-0.02, 0.06)
# Half-width of the first bracket around the estimate: absolute + relative. [rad]
_EST_ABS, _EST_REL = 0.02, 0.1


def _inflow_estimate(el: _Elements, airfoil):
    """Small-angle inflow angle of each element with a linearised lift curve. [rad]

    sigma' a (theta - phi) = 4 F phi^2 - 4 F lambda_r phi, theta = beta - alpha0, solved
    for phi (positive root) with F from a first pass at F = 1. Only a starting bracket:
    the root is then found on the full residual. NaN where there is no positive root.
    """
    K = _LIN_LOG_RE.size
    re = np.exp(np.tile(_LIN_LOG_RE, 2))
    al = np.repeat(np.asarray(_LIN_ALPHA, dtype=float), K)
    cl = np.asarray(airfoil(al, re, np.zeros(2 * K))[0], dtype=float).reshape(2, K)
    slope = (cl[1] - cl[0]) / (_LIN_ALPHA[1] - _LIN_ALPHA[0])
    ok = np.isfinite(slope) & (slope > 0.1)
    slope = np.where(ok, slope, 2.0 * np.pi)
    alpha0 = np.where(ok, _LIN_ALPHA[0] - cl[0] / slope, 0.0)
    lre = np.log(np.maximum(el.re0, 1.0))
    sa = el.sigma * np.interp(lre, _LIN_LOG_RE, slope)
    theta = el.twist - np.interp(lre, _LIN_LOG_RE, alpha0)
    F = 1.0
    for first in (True, False):
        bq = sa - 4.0 * F * el.lam
        phi = (np.sqrt(bq * bq + 16.0 * F * sa * theta) - bq) / (8.0 * F)
        if first:
            F = np.clip(el.loss(np.abs(phi)), 1e-3, 1.0)
    return phi


def _solve_chunk(el: _Elements, airfoil, xtol, max_iter, first_point=0, stations=None):
    n = el.r.size
    lo, hi = _PHI_EPS, 0.5 * np.pi - _PHI_EPS
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        # First bracket: around the small-angle estimate (two residuals per element).
        est = _inflow_estimate(el, airfoil)
        d = _EST_ABS + _EST_REL * np.abs(est)
        a = np.clip(est - d, lo, hi)
        b = np.clip(est + d, lo, hi)
        valid = np.isfinite(est) & (b > a)
        a = np.where(valid, a, lo)
        b = np.where(valid, b, hi)
        fa = el.residual(a, airfoil)
        fb = el.residual(b, airfoil)
        good = valid & (fa > 0) & (fb <= 0)
        rest = np.flatnonzero(~good)
        if rest.size:  # the full-range brackets of the module doc, narrowed by the estimate
            m = rest.size
            sub = el.take(np.tile(rest, 4))
            fe = sub.residual(np.repeat([lo, hi, -lo, -hi], m), airfoil).reshape(4, m)
            fp_lo, fp_hi, fn_lo, fn_hi = fe
            ea, eb, fea, feb, vr = a[rest], b[rest], fa[rest], fb[rest], valid[rest]
    if rest.size:
        positive = (fp_lo > 0) & (fp_hi <= 0)
        middle = ~positive & (fp_lo <= 0) & (fn_lo >= 0)
        negative = ~positive & ~middle & (fn_lo <= 0) & (fn_hi >= 0)
        bad = ~(positive | middle | negative)
        if np.any(bad):
            p, e = np.divmod(rest[bad], el.shape[1])
            pairs = ", ".join(f"(point {first_point + pi}, r/R = {stations[ei]:.3g})"
                              for pi, ei in list(zip(p.tolist(), e.tolist()))[:8])
            raise ConvergenceError(
                f"BEM: no bracket of the inflow angle on {bad.sum()} of {n} blade elements: the residual has the "
                f"same sign over (0, pi/2) and (-pi/2, 0) at {pairs}{' ...' if bad.sum() > 8 else ''} (points in "
                "flat, C order of the broadcast shape). "
                "The section polar or the operating point is not physical there (e.g. lift that does not fall "
                "off past stall, or a climb speed far above the blade speed); check the airfoil and the inputs"
            )
        ra = np.select([positive, middle], [lo, -lo], -hi)
        rb = np.select([positive, middle], [hi, lo], -lo)
        rfa = np.select([positive, middle], [fp_lo, fn_lo], fn_hi)
        rfb = np.select([positive, middle], [fp_hi, fp_lo], fn_lo)
        # In the positive range the estimate's ends split the bracket: keep the part
        # with the sign change (lower part first, as the full bracket would).
        low_part = positive & vr & (fea <= 0)
        high_part = positive & vr & ~low_part & (feb > 0)
        rb = np.where(low_part, ea, rb)
        rfb = np.where(low_part, fea, rfb)
        ra = np.where(high_part, eb, ra)
        rfa = np.where(high_part, feb, rfa)
        a[rest], b[rest], fa[rest], fb[rest] = ra, rb, rfa, rfb

    phi, iters = chandrupatla(lambda x, q: q.residual(x, airfoil), a, b, fa, fb, state=el, xtol=xtol,
                              max_iter=max_iter, what="BEM inflow angle")
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        _, q = el.residual(phi, airfoil, full=True)
    # Tangential speed with swirl: 1 - a' = 4 F |s| cos / (4 F |s| cos + sigma' ct).
    if el.swirl:
        mc = q["m"] * q["c"]
        sct = el.sigma * q["ct"]
        den = mc + sct
        factor = np.where(den > 0, mc / np.where(den > 0, den, 1.0), 0.0)
        factor = np.where((q["m"] == 0) & (sct == 0), 1.0, factor)
    else:
        factor = 1.0
    vt = el.omega_r * factor
    w2 = (vt / q["c"]) ** 2
    return phi, iters, q, w2


def solve(rotor: Rotor, rotational_speed, axial_speed=0.0, *, density=DENSITY, viscosity=VISCOSITY,
          speed_of_sound=SPEED_OF_SOUND, swirl=True, tip_loss=True, hub_loss=True, xtol=1e-10,
          max_iter=100, sections=False) -> RotorPerformance:
    """Thrust, torque and power of a rotor in hover or axial climb by BEMT.

    Parameters
    ----------
    rotor : Rotor                 The propeller(s); its batch shape broadcasts with the rest.
    rotational_speed : numeric    Shaft speed Omega, > 0. [rad/s]
    axial_speed : numeric         Climb (axial inflow) speed V >= 0; 0 is hover. [m/s]
    density : numeric             Air density. [kg/m^3]
    viscosity : numeric           Dynamic viscosity of air. [Pa s]
    speed_of_sound : numeric      Speed of sound. [m/s]
    swirl : bool                  Include the angular induction (Vu et al. 2019 eq. 23).
    tip_loss, hub_loss : bool     Prandtl tip and hub loss factors.
    xtol : float                  Absolute tolerance on each inflow angle. [rad]
    max_iter : int                Iteration limit of the bracketed root.
    sections : bool               Also return the per-element distributions.

    Returns
    -------
    RotorPerformance  with arrays of the broadcast shape of the rotor batch and the
    operating-point arguments.

    Raises
    ------
    ConvergenceError  if an element has no bracket or does not converge (never a guess).
    RotorGeometryError  for non-physical inputs (Omega <= 0, V < 0, ...).
    """
    omega = _array(rotational_speed, "rotational_speed")
    V = _array(axial_speed, "axial_speed")
    rho = _array(density, "density")
    mu = _array(viscosity, "viscosity")
    a_s = _array(speed_of_sound, "speed_of_sound")
    if np.any(omega <= 0):
        raise RotorGeometryError(f"rotational_speed must be positive [rad/s]; got min {omega.min()!r}")
    if np.any(V < 0):
        raise RotorGeometryError(
            f"axial_speed must be >= 0 (hover or climb) [m/s]; got min {V.min()!r}: axial descent puts the rotor "
            "in the vortex-ring state, where momentum theory does not hold"
        )
    if np.any(rho <= 0) or np.any(mu <= 0) or np.any(a_s <= 0):
        raise RotorGeometryError("density, viscosity and speed_of_sound must be positive")
    out_shape = np.broadcast_shapes(rotor.batch_shape, omega.shape, V.shape, rho.shape, mu.shape, a_s.shape)
    flat = _flatten(rotor, out_shape, omega, V, rho, mu, a_s)
    return _solve_flat(rotor, flat, out_shape, swirl=swirl, tip_loss=tip_loss, hub_loss=hub_loss,
                       xtol=xtol, max_iter=max_iter, sections=sections)


def _solve_flat(rotor, flat, out_shape, *, swirl, tip_loss, hub_loss, xtol, max_iter, sections):
    x = rotor.radial_stations
    N = x.size
    P = flat["R"].size
    thrust = np.empty(P)
    torque = np.empty(P)
    iters = 0
    sec = {k: np.empty((P, N)) for k in
           ("inflow_angle", "angle_of_attack", "reynolds", "mach", "cl", "cd", "tip_loss", "radius",
            "dthrust_dr", "dtorque_dr")} if sections else None
    rows = max(1, _CHUNK_ELEMENTS // N)
    for start in range(0, P, rows):
        sl = slice(start, min(P, start + rows))
        el = _Elements(flat, sl, x, tip_loss, hub_loss, swirl,
                       pass_chord_ratio=bool(getattr(rotor.airfoil, "needs_chord_ratio", False)))
        phi, it, q, w2 = _solve_chunk(el, rotor.airfoil, xtol, max_iter, start, x)
        iters = max(iters, it)
        rho = np.repeat(flat["rho"][sl], N)
        # Blade-element loads per unit span, summed over the blades.
        dT = 0.5 * rho * w2 * el.B * el.chord * q["cn"]
        dQ = 0.5 * rho * w2 * el.B * el.chord * q["ct"] * el.r
        r2 = el.r.reshape(el.shape)
        thrust[sl] = np.trapezoid(dT.reshape(el.shape), r2, axis=-1)
        torque[sl] = np.trapezoid(dQ.reshape(el.shape), r2, axis=-1)
        if sections:
            for k, v in (("inflow_angle", phi), ("angle_of_attack", q["alpha"]), ("reynolds", q["re"]),
                         ("mach", q["mach"]), ("cl", q["cl"]), ("cd", q["cd"]), ("tip_loss", q["F"]),
                         ("radius", el.r), ("dthrust_dr", dT), ("dtorque_dr", dQ)):
                sec[k][sl] = np.reshape(v, el.shape)
    omega = flat["omega"]
    rho = flat["rho"]
    D = 2.0 * flat["R"]
    n = omega / (2.0 * np.pi)
    power = torque * omega
    shp = lambda v: np.reshape(v, out_shape)  # noqa: E731
    return RotorPerformance(
        thrust=shp(thrust), torque=shp(torque), power=shp(power),
        ct=shp(thrust / (rho * n**2 * D**4)), cp=shp(power / (rho * n**3 * D**5)),
        rotational_speed=shp(omega), axial_speed=shp(flat["V"]), density=shp(rho), diameter=shp(D),
        speed_of_sound=shp(flat["a"]), converged=np.ones(out_shape, dtype=bool), iterations=iters,
        sections={k: v.reshape(out_shape + (N,)) for k, v in sec.items()} if sections else None,
    )


# --------------------------------------------------------------------------- outer solves


def speed_for_thrust(rotor: Rotor, thrust, axial_speed=0.0, *, density=DENSITY, viscosity=VISCOSITY,
                     speed_of_sound=SPEED_OF_SOUND, swirl=True, tip_loss=True, hub_loss=True,
                     rtol=1e-8, max_iter=60):
    """Rotational speed at which the rotor gives ``thrust`` (hover or axial climb).

    A vectorised bracketed root (Chandrupatla) of T(Omega) - thrust over all points at
    once; each evaluation is a full :func:`solve`, so the Reynolds (and Mach) dependence
    of the airfoil is honoured exactly. The bracket starts from the square-law estimate
    Omega ~ sqrt(T) at a reference speed and is widened until the thrust changes side.

    Parameters
    ----------
    thrust : numeric  Required thrust per rotor, > 0. [N]
    axial_speed, density, viscosity, speed_of_sound, swirl, tip_loss, hub_loss : as :func:`solve`.
    rtol : float      Relative tolerance on the speed. [-]

    Returns
    -------
    numeric  Rotational speed. [rad/s]  (broadcast shape of rotor batch and arguments)
    """
    T = _array(thrust, "thrust")
    if np.any(T <= 0):
        raise RotorGeometryError(f"thrust must be positive [N]; got min {T.min()!r}")
    V = _array(axial_speed, "axial_speed")
    rho, mu, a_s = (_array(v, k) for v, k in ((density, "density"), (viscosity, "viscosity"),
                                             (speed_of_sound, "speed_of_sound")))
    out_shape = np.broadcast_shapes(rotor.batch_shape, T.shape, V.shape, rho.shape, mu.shape, a_s.shape)
    Tt = np.broadcast_to(T, out_shape).ravel()
    R = np.broadcast_to(rotor.tip_radius, out_shape).ravel()
    kw = dict(swirl=swirl, tip_loss=tip_loss, hub_loss=hub_loss, xtol=1e-10, max_iter=100, sections=False)
    base = _flatten(rotor, out_shape, np.ones(out_shape), V, rho, mu, a_s)

    def thrust_at(om, idx):
        sub = {k: v[idx] for k, v in base.items()}
        sub["omega"] = om
        return _solve_flat(rotor, sub, (idx.size,), **kw).thrust

    # Square-law estimate from a reference tip speed of 100 m/s (plus the climb speed).
    idx_all = np.arange(Tt.size)
    om_ref = (100.0 + base["V"]) / R
    t_ref = thrust_at(om_ref, idx_all)
    est = np.where(t_ref > 0, om_ref * np.sqrt(Tt / np.where(t_ref > 0, t_ref, 1.0)), om_ref)
    lo, hi = est / 1.25, est * 1.25
    f_lo = thrust_at(lo, idx_all) - Tt
    f_hi = thrust_at(hi, idx_all) - Tt
    for _ in range(40):
        need_lo = f_lo > 0
        need_hi = f_hi < 0
        if not (need_lo.any() or need_hi.any()):
            break
        if need_lo.any():
            i = np.flatnonzero(need_lo)
            lo[i] = lo[i] / 2.0
            f_lo[i] = thrust_at(lo[i], i) - Tt[i]
        if need_hi.any():
            i = np.flatnonzero(need_hi)
            hi[i] = hi[i] * 2.0
            if np.any(hi[i] * R[i] > 20.0 * SPEED_OF_SOUND):
                raise ConvergenceError(
                    f"speed_for_thrust: no speed up to a tip speed of Mach 20 gives the thrust at "
                    f"{int(np.sum(hi[i] * R[i] > 20 * SPEED_OF_SOUND))} points (first: {Tt[i][0]:.4g} N); "
                    "the rotor cannot produce it (stalled blades or a too small rotor)"
                )
            f_hi[i] = thrust_at(hi[i], i) - Tt[i]
    else:
        raise ConvergenceError("speed_for_thrust: could not bracket the rotational speed in 40 widenings")
    om, _ = chandrupatla(
        lambda x, idx: thrust_at(x, idx) - Tt[idx], lo, hi, f_lo, f_hi,
        xtol=0.0, rtol=rtol, max_iter=max_iter, what="speed for thrust",
    )
    return om.reshape(out_shape)


def hover(rotor: Rotor, thrust, **kwargs) -> RotorPerformance:
    """The hover operating point giving ``thrust`` [N]: :func:`speed_for_thrust` then :func:`solve`."""
    om = speed_for_thrust(rotor, thrust, 0.0, **kwargs)
    solve_kw = {k: v for k, v in kwargs.items() if k in ("density", "viscosity", "speed_of_sound", "swirl",
                                                        "tip_loss", "hub_loss")}
    return solve(rotor, om, 0.0, **solve_kw)



#: Global calibration of :func:`generic_rotor` on the UIUC static tests.
#: The median UIUC blade with a pitch and a chord factor fitted (Nelder-Mead, same
#: objective and fit half as the airfoil; ``python benchmarks/validate_uiuc.py --generic-fit``).
#: On the held-out half it gives median |CT|, |CP| errors of 12.0 %, 12.0 % against
#: 29 %, 32 % for eqs (10)-(11) as printed (eq. (11) chords are ~45 % wider than real
#: props) and ~14 %, ~14 % for eqs (10)-(11) with fitted factors (an ill-conditioned fit:
#: pitch x0.5, chord x1.7-2.0). Its median bias is about -7 % on CT and CP.
#: It includes the calibrated airfoil, so ``generic_rotor(D, P, B, **GENERIC_CALIBRATED)`` is
#: the whole calibrated model (the factors were fitted with that airfoil).
GENERIC_CALIBRATED = {"blade": "uiuc-median", "twist_rule": "scale", "pitch_factor": 0.9979, "chord_factor": 0.9504,
                      "airfoil": CALIBRATED}
