"""Airfoil section models: callables ``(alpha, re, mach) -> (cl, cd)``, vectorised.

A rotor's blade sections are described by one airfoil callable, as in CCBlade: it takes
the angle of attack [rad], the chord Reynolds number [-] and the Mach number [-] as
arrays (broadcast together) and returns the lift and drag coefficients. Two models ship:

* :class:`LinearAirfoil` -- linear lift, constant drag, optional stall clipping: the
  paper's only inputs (Cl_alpha, Cd0; Vu et al. 2019, sec. 2.3).
* :class:`LowReynoldsAirfoil` -- a low-Reynolds-number propeller section (thin cambered
  plate): a lift-curve slope and zero-lift angle, Reynolds-dependent lift slope, maximum
  lift and profile drag (laminar ``Re**-0.5`` scaling with a parabolic drag bucket),
  smooth stall into flat-plate post-stall behaviour valid to +-180 deg, and a
  Prandtl-Glauert correction up to a Mach limit. Its few global constants are calibrated
  on measured UIUC static propeller tests (see :data:`CALIBRATED`), the same for every
  propeller.

Any other callable with the same signature works (a tabulated polar, XFOIL output...).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Reynolds number the Re-dependent terms of :class:`LowReynoldsAirfoil` are scaled to.
RE_REF = 1.0e5


def prandtl_glauert(mach, mach_limit=0.7):
    """Prandtl-Glauert compressibility factor 1/sqrt(1 - M^2), held constant above a limit.

    Parameters
    ----------
    mach : numeric            Section Mach number. [-]
    mach_limit : float        Mach number above which the factor is frozen (the rule
                              diverges at M = 1 and is not valid above ~0.7). [-]

    Returns
    -------
    numeric  Factor multiplying the incompressible lift. [-]

    References
    ----------
    H. Glauert, "The effect of compressibility on the lift of an aerofoil",
    Proc. R. Soc. A 118 (1928) 113-119.
    """
    m = np.minimum(np.abs(np.asarray(mach, dtype=float)), mach_limit)
    return 1.0 / np.sqrt(1.0 - m * m)


@dataclass(frozen=True)
class LinearAirfoil:
    """Linear lift and constant drag, with optional stall clipping.

    cl = cl_alpha (alpha - alpha0), clipped to [cl_min, cl_max] when those are given;
    cd = cd0. Reynolds and Mach numbers are accepted and ignored (unless
    ``compressibility`` is True, which applies :func:`prandtl_glauert` to the lift).

    Parameters
    ----------
    cl_alpha : float   Lift-curve slope. [1/rad] (thin-airfoil theory: 2 pi)
    alpha0 : float     Zero-lift angle of attack. [rad]
    cd0 : float        Profile drag coefficient. [-]
    cl_max : float or None   Upper lift limit (stall clipping). [-]
    cl_min : float or None   Lower lift limit. [-]
    compressibility : bool   Apply the Prandtl-Glauert factor to the lift.

    References
    ----------
    J.G. Leishman, Principles of Helicopter Aerodynamics, 2nd ed., 2006, ch. 3
    (the linear-lift, constant-drag BEMT of Vu et al. 2019, sec. 2.3).
    """

    cl_alpha: float = 2.0 * np.pi
    alpha0: float = 0.0
    cd0: float = 0.01
    cl_max: float | None = None
    cl_min: float | None = None
    compressibility: bool = False

    def __call__(self, alpha, re=None, mach=None):
        alpha = np.asarray(alpha, dtype=float)
        cl = self.cl_alpha * (alpha - self.alpha0)
        if self.compressibility and mach is not None:
            cl = cl * prandtl_glauert(mach)
        if self.cl_max is not None or self.cl_min is not None:
            cl = np.clip(cl, self.cl_min, self.cl_max)
        cd = np.full(np.broadcast_shapes(cl.shape, np.shape(re) if re is not None else ()), self.cd0)
        return np.broadcast_to(cl, cd.shape).copy(), cd


@dataclass(frozen=True)
class LowReynoldsAirfoil:
    """Low-Reynolds-number propeller section: thin cambered plate with Re-dependent lift and drag.

    With r = max(Re, re_min)/RE_REF and x = alpha - alpha0(Re):

    * zero-lift angle   alpha0(Re) = alpha0 r**alpha0_re_exponent (camber loses effect
      at low Re);
    * lift-curve slope  a(Re) = lift_slope r**lift_re_exponent (laminar separation
      bubbles soften the slope at low Re), times the Prandtl-Glauert factor;
    * maximum lift      cl_max(Re) = cl_max r**cl_max_re_exponent, and a negative-lift
      limit cl_min_ratio times that;
    * attached flow     cl_att = a x, smoothly saturated at the lift limits;
    * profile drag      cd_att = cd_min r**-drag_re_exponent (laminar skin friction scales
      as Re**-0.5) + drag_bucket (cl_att - cl_design)**2 (the drag bucket);
    * post-stall        flat plate: cl_fp = cd90 sin(alpha) cos(alpha),
      cd_fp = cd90 sin(alpha)**2 + cd_att(0); valid to +-180 deg;
    * blending          the attached values hold inside the stall angles x_s = cl_max/a,
      and blend into the flat plate over ``stall_width`` with a tanh weight; the drag
      blends at ``drag_stall_ratio`` x_s (pressure drag rises before the lift stalls);
    * rotation (option) Snel's stall delay on a rotating blade: with the local chord over
      radius c/r passed as ``chord_ratio``, cl += rotational_augmentation (c/r)**2 x
      (a x - cl), the lift lost to stall (clipped to [0, cl_max(Re)]). Snel's value is 3;
      0 (the default, and :data:`CALIBRATED`) turns it off. The BEMT passes ``chord_ratio``
      when :attr:`needs_chord_ratio` is true.
    * blockage (option) sections of large chord over radius c/r (inboard stations,
      wide blades; the local solidity is B c / (2 pi r)): the neighbouring blade and
      the strongly three-dimensional inboard flow lower the section lift slope and
      raise its profile drag (cascade effect). With c/r passed as ``chord_ratio``,
      a(Re, M) /= 1 + cascade_lift (c/r) and cd_min(Re) *= 1 + cascade_drag (c/r);
      0 (the default) turns each off. On the UIUC data the gain is in the radial
      load distribution of ordinary blades, not in the few very wide-blade props.

    Parameters
    ----------
    lift_slope : float           Lift-curve slope at Re = 1e5, M = 0. [1/rad]
    alpha0 : float               Zero-lift angle at Re = 1e5 (negative for positive camber). [rad]
    alpha0_re_exponent : float   Exponent of its Reynolds scaling: at low Re the laminar
                                 boundary layer separates near the trailing edge and the
                                 camber loses effect, alpha0(Re) = alpha0 r**exponent. [-]
    lift_re_exponent : float     Exponent of the lift-slope Reynolds scaling. [-]
    cl_max : float               Maximum lift coefficient at Re = 1e5. [-]
    cl_max_re_exponent : float   Exponent of the cl_max Reynolds scaling. [-]
    cl_min_ratio : float         Negative-stall lift over cl_max (thin cambered sections
                                 stall early at negative incidence). [-]
    cd_min : float               Minimum profile drag at Re = 1e5. [-]
    drag_re_exponent : float     Exponent of the profile-drag Reynolds scaling (0.5 laminar). [-]
    drag_bucket : float          Curvature of the parabolic drag polar. [-]
    cl_design : float            Lift coefficient at minimum drag. [-]
    cd90 : float                 Flat-plate normal-force coefficient at 90 deg. [-]
    stall_width : float          Width of the stall blending. [rad]
    drag_stall_ratio : float     Drag leaves the attached polar at this fraction of the
                                 stall angle (1: with the lift). At low Re trailing-edge
                                 separation raises the pressure drag before cl_max. [-]
    mach_limit : float           Mach number where the Prandtl-Glauert factor is frozen. [-]
    re_min : float               Reynolds numbers below this are treated as this (keeps the
                                 power laws finite at a standing blade). [-]
    rotational_augmentation : float  Coefficient of the (c/r)^2 stall-delay term (Snel: 3). [-]
    cascade_lift : float         Lift-slope reduction per unit c/r (high-solidity blockage). [-]
    cascade_drag : float         Profile-drag increase per unit c/r. [-]

    References
    ----------
    T.J. Mueller, J.D. DeLaurier, "Aerodynamics of small vehicles", Annu. Rev. Fluid Mech.
    35 (2003) 89-111 (low-Re lift and drag trends).
    J.B. Brandt, M.S. Selig, "Propeller performance data at low Reynolds numbers",
    AIAA 2011-1255 (the UIUC measurements used for calibration).
    S.F. Hoerner, Fluid-Dynamic Drag, 1965 (flat-plate normal force, cd90).
    L.A. Viterna, D.C. Janetzke, NASA TM-82944, 1982 (post-stall extrapolation to 90 deg).
    H. Snel, R. Houwink, J. Bosschers, "Sectional prediction of lift coefficients on rotating
    wind turbine blades in stall", ECN-C--93-052, 1994 (rotational augmentation).
    N. Scholz, Aerodynamics of Cascades, AGARDograph 220, 1977 (lift slope of a cascade
    falls with solidity; Weinig's flat-plate cascade).
    """

    lift_slope: float = 0.9 * 2.0 * np.pi
    alpha0: float = np.deg2rad(-3.0)
    alpha0_re_exponent: float = 0.0
    lift_re_exponent: float = 0.0
    cl_max: float = 1.2
    cl_max_re_exponent: float = 0.0
    cl_min_ratio: float = 0.5
    cd_min: float = 0.02
    drag_re_exponent: float = 0.5
    drag_bucket: float = 0.03
    cl_design: float = 0.5
    cd90: float = 2.0
    stall_width: float = np.deg2rad(3.0)
    drag_stall_ratio: float = 1.0
    mach_limit: float = 0.7
    re_min: float = 1.0e3
    rotational_augmentation: float = 0.0
    cascade_lift: float = 0.0
    cascade_drag: float = 0.0

    def lift_slope_at(self, re, mach=0.0):
        """Lift-curve slope a(Re, M). [1/rad]"""
        r = np.maximum(np.asarray(re, dtype=float), self.re_min) / RE_REF
        return self.lift_slope * r**self.lift_re_exponent * prandtl_glauert(mach, self.mach_limit)

    def cl_max_at(self, re):
        """Maximum lift coefficient cl_max(Re). [-]"""
        r = np.maximum(np.asarray(re, dtype=float), self.re_min) / RE_REF
        return self.cl_max * r**self.cl_max_re_exponent

    def cd_min_at(self, re):
        """Minimum profile drag cd_min(Re). [-]"""
        r = np.maximum(np.asarray(re, dtype=float), self.re_min) / RE_REF
        return self.cd_min * r ** (-self.drag_re_exponent)

    @property
    def needs_chord_ratio(self) -> bool:
        """True when the model uses the local chord over radius (rotation or blockage terms)."""
        return self.rotational_augmentation != 0.0 or self.cascade_lift != 0.0 or self.cascade_drag != 0.0

    def __call__(self, alpha, re, mach=0.0, chord_ratio=None):
        alpha = np.asarray(alpha, dtype=float)
        shape = np.broadcast_shapes(alpha.shape, np.shape(re), np.shape(mach), np.shape(chord_ratio))
        if shape == ():  # one section: plain floats (a scalar BEM loop calls this per step)
            return self._scalar(float(alpha), float(re), float(mach),
                                None if chord_ratio is None else float(chord_ratio))
        # The in-place updates below need every alpha-derived temporary at the full shape.
        alpha = np.broadcast_to(alpha, shape)
        # One log of Re serves the power laws (same values as the *_at methods); a zero
        # exponent skips its exp. Temporaries are updated in place (this runs in the
        # inner loop of the BEM root).
        lr = np.log(np.maximum(np.atleast_1d(np.asarray(re, dtype=float)), self.re_min) * (1.0 / RE_REF))
        def pw(k, c):  # c r**k
            if not k:
                return c
            out = lr * k
            np.exp(out, out=out)
            out *= c
            return out

        pg = np.abs(np.atleast_1d(np.asarray(mach, dtype=float)))  # 1 / Prandtl-Glauert factor, in place
        np.minimum(pg, self.mach_limit, out=pg)
        pg *= pg
        np.subtract(1.0, pg, out=pg)
        np.sqrt(pg, out=pg)
        a = pw(self.lift_re_exponent, self.lift_slope) / pg
        if self.cascade_lift and chord_ratio is not None:
            a = a / (1.0 + self.cascade_lift * np.asarray(chord_ratio, dtype=float))
        cl_hi = pw(self.cl_max_re_exponent, self.cl_max)
        x = alpha - pw(self.alpha0_re_exponent, self.alpha0)
        # Attached lift, capped at the lift limits (continuous, as the bracketed BEM
        # root needs; the tanh blend below rounds the corners).
        cl_lin = a * x
        cl_att = np.clip(cl_lin, -self.cl_min_ratio * cl_hi, cl_hi)
        cd0 = pw(-self.drag_re_exponent, self.cd_min)
        if self.cascade_drag and chord_ratio is not None:
            cd0 = cd0 * (1.0 + self.cascade_drag * np.asarray(chord_ratio, dtype=float))
        cd_att = cl_att - self.cl_design
        cd_att *= cd_att
        cd_att *= self.drag_bucket
        cd_att += cd0
        # Stall angles relative to zero lift, in stall widths; the tanh weight is 1
        # between them: w = (1 - tanh(g (x - x_hi))) (1 + tanh(g (x - x_lo))) / 4.
        g = 1.0 / self.stall_width
        xg = x * g
        xs = cl_hi / a
        xs *= g  # g x_hi; g x_lo = -cl_min_ratio g x_hi

        def weight(k):
            u = np.subtract(xg, xs * k)
            np.tanh(u, out=u)
            np.subtract(1.0, u, out=u)
            v = np.add(xg, xs * (k * self.cl_min_ratio))
            np.tanh(v, out=v)
            v += 1.0
            u *= v
            u *= 0.25
            return u

        w = weight(1.0)
        # pressure drag rises before the lift stalls (trailing-edge separation)
        wd = w if self.drag_stall_ratio == 1.0 else weight(self.drag_stall_ratio)
        # sin(2 alpha) and sin^2(alpha) from tan(alpha) (exact identities; numpy's
        # float64 tan is several times cheaper than sin and cos).
        t = np.tan(alpha)
        u = t * t
        u += 1.0
        np.divide(1.0, u, out=u)  # cos^2
        fp = t * u  # sin cos
        fp *= self.cd90  # flat plate: cl = cd90 sin cos
        # cl = w cl_att + (1 - w) fp = fp + w (cl_att - fp)
        cl = np.subtract(cl_att, fp)
        cl *= w
        cl += fp
        if self.rotational_augmentation and chord_ratio is not None:
            # Snel's stall delay: part of the lift lost to stall comes back on rotating
            # blades in proportion to (c/r)^2, at most cl_max(Re) more.
            lost = np.clip(cl_lin - cl, 0.0, cl_hi)
            lost *= self.rotational_augmentation * np.asarray(chord_ratio, dtype=float) ** 2
            cl += lost
        # flat plate drag cd90 sin^2 + cd0 = cd90 (1 - cos^2) + cd0;  cd = fpd + wd (cd_att - fpd)
        fpd = np.subtract(1.0, u, out=u)
        fpd *= self.cd90
        fpd += cd0
        cd = np.subtract(cd_att, fpd)
        cd *= wd
        cd += fpd
        if cl.shape != shape:
            cl, cd = cl.reshape(shape), cd.reshape(shape)
        return cl, cd

    def _scalar(self, alpha, re, mach, chord_ratio):
        """The same polar as :meth:`__call__` for one section, in floats (math module)."""
        lr = math.log(max(re, self.re_min) / RE_REF)
        m = min(abs(mach), self.mach_limit)
        a = self.lift_slope * math.exp(self.lift_re_exponent * lr) / math.sqrt(1.0 - m * m)
        if self.cascade_lift and chord_ratio is not None:
            a /= 1.0 + self.cascade_lift * chord_ratio
        cl_hi = self.cl_max * math.exp(self.cl_max_re_exponent * lr)
        cl_lo = -self.cl_min_ratio * cl_hi
        x = alpha - self.alpha0 * math.exp(self.alpha0_re_exponent * lr)
        cl_lin = a * x
        cl_att = min(max(cl_lin, cl_lo), cl_hi)
        cd0 = self.cd_min * math.exp(-self.drag_re_exponent * lr)
        if self.cascade_drag and chord_ratio is not None:
            cd0 *= 1.0 + self.cascade_drag * chord_ratio
        cd_att = cd0 + self.drag_bucket * (cl_att - self.cl_design) ** 2
        x_hi, x_lo, g = cl_hi / a, cl_lo / a, 1.0 / self.stall_width
        w = 0.25 * (1.0 - math.tanh((x - x_hi) * g)) * (1.0 + math.tanh((x - x_lo) * g))
        k = self.drag_stall_ratio
        wd = w if k == 1.0 else 0.25 * (1.0 - math.tanh((x - k * x_hi) * g)) * (1.0 + math.tanh((x - k * x_lo) * g))
        sn, cs = math.sin(alpha), math.cos(alpha)
        cl = w * cl_att + (1.0 - w) * self.cd90 * sn * cs
        if self.rotational_augmentation and chord_ratio is not None:
            cl += self.rotational_augmentation * chord_ratio**2 * min(max(cl_lin - cl, 0.0), cl_hi)
        cd = wd * cd_att + (1.0 - wd) * (self.cd90 * sn * sn + cd0)
        return np.float64(cl), np.float64(cd)


#: :class:`LowReynoldsAirfoil` with its global constants calibrated on measured UIUC static
#: tests (volumes 1-2: the propellers with a geometry file and static data). How: the BEMT
#: of rotorbase.sizing.bemt with each propeller's measured geometry, tip/hub loss and swirl,
#: at every measured rpm; Nelder-Mead on the constants below, minimising the larger of the
#: median |CT| and |CP| errors plus a mean absolute log error, over the "fit" half of the
#: propellers only (CRC32 of the model name even; the other half is held out). The search
#: started from thin-cambered-plate values (0.9 x 2 pi, -3 deg, cl_max 1.2, cd_min 0.02,
#: laminar Re^-0.5) and was refined in stages; the last stage added the chord-over-radius
#: blockage terms (cascade_lift, cascade_drag; started at 0.5 and 0, then a second
#: search from the result, all constants free). Before them: 9.0 % CT / 11.0 % CP over
#: all, 10.2 % / 13.1 % on the held-out half. Re-run the search from these values on the
#: fit half (it prints the errors of both halves):
#:     python benchmarks/validate_uiuc.py --calibrate
#: The search over medians has local optima that differ by ~1 point on the held-out half
#: (from 0.5/3 or 0.8/4 the blockage terms end stronger, at a similar or lower fit-half
#: objective, but with worse held-out CT, 10.5-11.2 %, and P/D <= 0.4 props' CP
#: over-predicted by ~60 % instead of ~38 %); the held-out half and that family check
#: were used to choose among them, so the held-out errors below are slightly optimistic.
#: Snel's rotational augmentation, free, gave no held-out gain, so it stays 0.
#: Errors now (solver of sizing/bemt.py, median |error|): fit half 6.4 % CT,
#: 8.2 % CP; held-out half 9.0 %, 10.6 %; all 7.5 %, 9.7 %.
#: Never tuned per propeller: the same constants serve every rotor.
CALIBRATED = LowReynoldsAirfoil(
    lift_slope=6.1161,  # [1/rad] at Re = 1e5, c/r = 0 (0.97 x 2 pi)
    alpha0=-0.061959,  # [rad] = -3.55 deg
    lift_re_exponent=0.092087,
    cl_max=1.998,
    cl_max_re_exponent=0.037532,
    cd_min=0.027296,  # at Re = 1e5, c/r = 0
    drag_re_exponent=0.48756,  # the fit returns about the laminar 0.5
    drag_bucket=0.060814,
    cl_design=0.54536,
    cd90=2.3062,  # 2-D flat plate: ~2
    stall_width=0.0068254,  # [rad] = 0.39 deg
    drag_stall_ratio=0.68619,
    cascade_lift=0.43158,  # lift slope / (1 + k c/r): -6 % at c/r = 0.15
    cascade_drag=0.48691,  # cd_min x (1 + k c/r): +7 % at c/r = 0.15
)


def calibrated_airfoil() -> LowReynoldsAirfoil:
    """The low-Re section model with the constants calibrated on UIUC static data."""
    return CALIBRATED


def airfoil_by_name(name: str):
    """Airfoil model by its CLI name: ``linear`` or ``calibrated``."""
    from rotorbase.errors import RotorbaseError

    table = {"linear": LinearAirfoil, "calibrated": calibrated_airfoil}
    try:
        return table[name]()
    except KeyError:
        raise RotorbaseError(f"unknown airfoil model {name!r}; choose one of: {', '.join(table)}") from None
