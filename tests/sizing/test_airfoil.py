"""Tests of the airfoil section models (exact where the model is closed-form)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from rotorbase.errors import RotorbaseError
from rotorbase.sizing.airfoil import (CALIBRATED, LinearAirfoil, LowReynoldsAirfoil, airfoil_by_name,
                                      prandtl_glauert)


def test_linear_airfoil_is_linear_with_constant_drag():
    a = LinearAirfoil(cl_alpha=5.0, alpha0=-0.05, cd0=0.02)
    alpha = np.linspace(-0.3, 0.3, 7)
    cl, cd = a(alpha, np.full(7, 5e4), 0.0)
    assert_allclose(cl, 5.0 * (alpha + 0.05), rtol=1e-15)
    assert_allclose(cd, 0.02)


def test_linear_airfoil_stall_clipping_and_broadcast():
    a = LinearAirfoil(cl_max=1.2, cl_min=-0.6)
    cl, cd = a(np.array([[-1.0], [0.1], [1.0]]), np.array([1e4, 1e5]), 0.1)
    assert cl.shape == cd.shape == (3, 2)
    assert_allclose(cl[:, 0], [-0.6, 0.2 * np.pi, 1.2])


def test_prandtl_glauert_and_limit():
    assert_allclose(prandtl_glauert(0.6), 1.25, rtol=1e-15)  # 1/sqrt(1 - 0.36) = 1.25 exactly
    assert_allclose(prandtl_glauert(0.95), prandtl_glauert(0.7))  # frozen above the limit


@pytest.mark.parametrize("foil", [LowReynoldsAirfoil(), CALIBRATED])
def test_low_re_model_is_continuous_over_the_full_circle(foil):
    # The bracketed BEM root needs a continuous residual: no jump larger than the steepest
    # slope allows over one grid step. Slopes: the lift curve (< 2 pi), the flat plate
    # (< cd90) and the tanh blend, < |attached - flat plate| / (2 stall_width) with the
    # difference below 3. A real discontinuity (a jump of order 1) would fail this.
    alpha = np.linspace(-np.pi, np.pi, 20001)
    cl, cd = foil(alpha, 5e4, 0.2)
    step = alpha[1] - alpha[0]
    bound = (2 * np.pi + 2 * foil.cd90 + 3.0 / (2 * foil.stall_width)) * step
    assert np.max(np.abs(np.diff(cl))) < bound
    assert np.max(np.abs(np.diff(cd))) < bound
    assert np.all(cd > 0)


def test_low_re_model_attached_flow_and_post_stall_limits():
    # A narrow stall blend (0.5 deg) makes the tanh weight 1 to ~1e-10 at alpha0, whose
    # distance to the stall angles is > 6 deg: then the attached model holds exactly.
    f = LowReynoldsAirfoil(stall_width=np.deg2rad(0.5))
    re = 1e5
    # small angles: linear with the stated slope, zero lift at alpha0
    cl0, _ = f(f.alpha0, re, 0.0)
    assert abs(cl0) < 1e-8
    d = 1e-4
    slope = (f(f.alpha0 + d, re, 0.0)[0] - f(f.alpha0 - d, re, 0.0)[0]) / (2 * d)
    assert_allclose(slope, f.lift_slope, rtol=1e-6)
    # 90 deg: flat plate, no lift, drag cd90 + cd_min
    cl90, cd90 = f(np.pi / 2, re, 0.0)
    assert abs(cl90) < 1e-12
    assert_allclose(cd90, f.cd90 + f.cd_min, rtol=1e-12)
    # cl_max caps the attached lift; 6 blend widths past the stall angle only the flat
    # plate is left (tanh(6) = 1 - 1.2e-5)
    x_stall = f.cl_max / f.lift_slope
    below = f.alpha0 + x_stall - 6 * f.stall_width
    above = f.alpha0 + x_stall + 6 * f.stall_width
    assert_allclose(f(below, re, 0.0)[0], f.lift_slope * (below - f.alpha0), rtol=1e-4)
    assert_allclose(f(above, re, 0.0)[0], f.cd90 * np.sin(above) * np.cos(above), rtol=1e-4)
    assert f(np.linspace(0, 0.6, 601), re, 0.0)[0].max() <= f.cl_max


def test_low_re_drag_follows_laminar_scaling():
    f = LowReynoldsAirfoil(drag_re_exponent=0.5)
    assert_allclose(f.cd_min_at(4e4) / f.cd_min_at(1.6e5), 2.0, rtol=1e-12)  # Re^-0.5
    _, cd_lo = f(0.05, 3e4, 0.0)
    _, cd_hi = f(0.05, 3e5, 0.0)
    assert cd_lo > cd_hi


def test_low_re_reynolds_floor_keeps_values_finite():
    cl, cd = CALIBRATED(np.array([0.1, 0.1]), np.array([0.0, 1.0]), 0.0)
    assert np.all(np.isfinite(cl)) and np.all(np.isfinite(cd))
    assert_allclose(cl[0], cl[1])


def test_airfoil_by_name():
    assert isinstance(airfoil_by_name("linear"), LinearAirfoil)
    assert airfoil_by_name("calibrated") is CALIBRATED
    with pytest.raises(RotorbaseError, match="linear, calibrated"):
        airfoil_by_name("naca0012")


@pytest.mark.parametrize("foil", [CALIBRATED, LowReynoldsAirfoil(drag_stall_ratio=1.0, rotational_augmentation=2.0),
                                  LowReynoldsAirfoil(cascade_lift=0.7, cascade_drag=2.0)])
def test_low_re_scalar_path_equals_array_path(foil):
    # One section at a time goes through plain floats (math module), arrays through the
    # in-place numpy code (tan-based sin/cos): the same formula, so they agree to a few
    # ulps of the O(1) coefficients over the whole circle, all Re and Mach.
    rng = np.random.default_rng(3)
    alpha = rng.uniform(-np.pi, np.pi, 300)
    re = np.exp(rng.uniform(np.log(5e2), np.log(1e7), 300))
    mach = rng.uniform(0.0, 0.9, 300)
    cr = rng.uniform(0.0, 1.0, 300)
    cl, cd = foil(alpha, re, mach, chord_ratio=cr)
    one = np.array([foil(a, r, m, chord_ratio=c) for a, r, m, c in zip(alpha, re, mach, cr)])
    assert_allclose(one[:, 0], cl, rtol=0, atol=1e-13)
    assert_allclose(one[:, 1], cd, rtol=0, atol=1e-13)
    assert np.shape(foil(0.1, 5e4, 0.1)[0]) == ()


def test_rotational_augmentation_restores_stalled_lift_only():
    base = LowReynoldsAirfoil(stall_width=np.deg2rad(0.5))
    aug = LowReynoldsAirfoil(stall_width=np.deg2rad(0.5), rotational_augmentation=3.0)
    assert aug.needs_chord_ratio and not base.needs_chord_ratio
    re = 1e5
    attached = base.alpha0 + 0.5 * base.cl_max / base.lift_slope  # half-way to stall
    stalled = base.alpha0 + base.cl_max / base.lift_slope + np.deg2rad(8.0)
    # attached flow: nothing lost to stall, nothing restored (exact up to the tanh tail)
    assert_allclose(aug(attached, re, 0.0, chord_ratio=0.5), base(attached, re, 0.0), rtol=1e-9)
    # c/r = 0 (or no chord ratio given): no effect
    assert_allclose(aug(stalled, re, 0.0, chord_ratio=0.0), base(stalled, re, 0.0), rtol=1e-15)
    assert_allclose(aug(stalled, re, 0.0), base(stalled, re, 0.0), rtol=1e-15)
    # stall: Snel's 3 (c/r)^2 of the lost lift (a x - cl) comes back; drag unchanged
    cl0, cd0 = base(stalled, re, 0.0)
    cl1, cd1 = aug(stalled, re, 0.0, chord_ratio=0.3)
    lost = min(base.lift_slope * (stalled - base.alpha0) - cl0, base.cl_max)
    assert_allclose(cl1, cl0 + 3.0 * 0.09 * lost, rtol=1e-12)
    assert cd1 == cd0


def test_low_re_broadcasts_like_numpy():
    # (5, 1) angles against 3 Reynolds numbers and a scalar Mach: a (5, 3) table equal to
    # the one-section values (the in-place array code must not depend on which input
    # carries the shape).
    alpha = np.linspace(-0.5, 1.5, 5)[:, None]
    re = np.array([2e4, 1e5, 6e5])
    cl, cd = CALIBRATED(alpha, re, 0.3)
    assert cl.shape == cd.shape == (5, 3)
    one = np.array([[CALIBRATED(a, r, 0.3) for r in re] for a in alpha[:, 0]])
    assert_allclose(cl, one[..., 0], rtol=0, atol=1e-13)
    assert_allclose(cd, one[..., 1], rtol=0, atol=1e-13)
    cl_s, _ = CALIBRATED(0.2, re, np.array([0.1, 0.2, 0.3]))
    assert cl_s.shape == (3,)


def test_cascade_terms_scale_lift_slope_and_profile_drag_with_chord_ratio():
    base = LowReynoldsAirfoil(stall_width=np.deg2rad(0.5))
    cas = LowReynoldsAirfoil(stall_width=np.deg2rad(0.5), cascade_lift=0.5, cascade_drag=2.0)
    assert cas.needs_chord_ratio and LowReynoldsAirfoil(cascade_drag=1.0).needs_chord_ratio
    re, cr = 1e5, 0.4
    # well inside the attached range of both (quarter of the stall angle, ~18 stall
    # widths from either stall): the tanh blend weight is 1 to ~1e-15, so the lift is
    # the (reduced) slope times x
    x = 0.25 * base.cl_max / base.lift_slope
    cl0, _ = base(base.alpha0 + x, re, 0.0)
    cl1, _ = cas(base.alpha0 + x, re, 0.0, chord_ratio=cr)
    assert_allclose(cl0, base.lift_slope * x, rtol=1e-12)
    assert_allclose(cl1, base.lift_slope * x / (1.0 + 0.5 * cr), rtol=1e-12)
    # at the design lift the drag is the minimum profile drag, raised by 1 + 2 c/r
    a_design = base.alpha0 + base.cl_design * (1.0 + 0.5 * cr) / base.lift_slope
    _, cd1 = cas(a_design, re, 0.0, chord_ratio=cr)
    assert_allclose(cd1, base.cd_min_at(re) * (1.0 + 2.0 * cr), rtol=1e-9)
    # no chord ratio (or c/r = 0): the plain section
    alpha = np.linspace(-0.4, 0.8, 13)
    assert_allclose(cas(alpha, re, 0.0, chord_ratio=0.0), base(alpha, re, 0.0), rtol=1e-15)
    assert_allclose(cas(alpha, re, 0.0), base(alpha, re, 0.0), rtol=1e-15)
