"""Propeller tables: measured data first, computed data never, the BEMT (default) or the
calibrated generic model else."""

from __future__ import annotations

import numpy as np
import pandas as pd
from numpy.testing import assert_allclose

from rotorbase import units as u
from rotorbase.sizing.recommend import propeller as P


def _props():
    return pd.DataFrame({"vendor": ["A", "A", "B"], "model": ["m1", "m2", "m3"], "diameter": np.array([10.0, 15.0, 30.0]) * u.INCH,
                         "pitch": np.array([4.5, 5.0, 10.0]) * u.INCH, "blade_count": [2, 2, 3], "material": ["plastic", "carbon", "carbon"]})


def _perf(measured=True):
    rpm = np.array([3000.0, 5000.0, 7000.0])
    return pd.DataFrame({"vendor": "a", "model": "M1", "rotational_speed": rpm * u.RPM, "advance_ratio": 0.0,
                         "ct": [0.10, 0.11, 0.12], "cp": [0.040, 0.042, 0.044], "measured": measured})


def test_measured_data_wins_and_is_interpolated_in_log_rpm():
    t = P.propeller_table(_props(), _perf())
    assert list(t.source) == ["measured", "bemt", "bemt"]  # the BEMT is the default model
    assert list(P.propeller_table(_props(), _perf(), model="generic").source) == ["measured", "generic", "generic"]
    ct, cp = t.coefficients(np.array([0, 0, 0, 0]), np.array([3000.0, 5000.0, 1000.0, 20000.0]) * u.RPM)
    # Grid points fall between the measured ones; log-rpm interpolation on a 48-point grid
    # reproduces the measured values to the grid's linear-interpolation error (< 1e-3).
    assert_allclose(ct[:2], [0.10, 0.11], atol=1e-3)
    assert_allclose(ct[2:], [0.10, 0.12], atol=1e-12)  # held constant outside the measured range
    assert_allclose(cp[:2], [0.040, 0.042], atol=5e-4)


def test_computed_tables_are_never_used():
    t = P.propeller_table(_props(), _perf(measured=False))
    assert list(t.source) == ["bemt"] * 3


def test_carbon_calibration_is_applied_per_class():
    props = _props()
    raw = P.propeller_table(props, model="generic", calibrate=False)
    cal = P.propeller_table(props, model="generic")
    f_ct, f_cp = P.CLASS_CALIBRATION["carbon"]
    assert_allclose(cal.ct[1:] / raw.ct[1:], f_ct, rtol=1e-12)
    assert_allclose(cal.cp[1:] / raw.cp[1:], f_cp, rtol=1e-12)
    assert_allclose(cal.ct[0], raw.ct[0] * P.CLASS_CALIBRATION["other"][0], rtol=1e-12)


def test_generic_model_trends():
    w = 4000 * u.RPM
    ct1, cp1 = P.generic_static_coefficients(0.254, 0.1143, 2, w)
    ct2, cp2 = P.generic_static_coefficients(0.254, 0.1524, 2, w)
    ct3, cp3 = P.generic_static_coefficients(0.254, 0.1143, 3, w)
    assert ct2 > ct1 and cp2 > cp1  # more pitch: more thrust and power
    assert ct3 > ct1 and cp3 > cp1  # more blades: more thrust and power
    # At the median UIUC point the 2-blade fit is its own regression curve.
    ct0, cp0 = P.generic_static_coefficients(9 * u.INCH, 4.5 * u.INCH, 2, 4472 * u.RPM)
    a, b, c = P.GENERIC_CT
    assert_allclose(ct0, a + b * 0.5 + c * 0.25, rtol=1e-12)
    a, b, c = P.GENERIC_CP
    assert_allclose(cp0, a + b * 0.5 + c * 0.25, rtol=1e-12)


def test_generic_thrust_law_is_concave_and_levels_off():
    d, w = 10 * u.INCH, 4472 * u.RPM * 0.81  # n D^2 at the reference: no Reynolds factor
    ratio = np.array([0.3, 0.45, 0.6, 0.75, 0.9])
    ct, _ = P.generic_static_coefficients(d, ratio * d, 2, w)
    steps = np.diff(ct)
    assert (steps > 0).all() and (np.diff(steps) < 0).all()  # rising, less and less
    # Beyond the vertex of the parabola and beyond the fitted P/D range nothing is
    # extrapolated: CT holds its maximum, CP its value at the end of the range.
    vertex = -P.GENERIC_CT[1] / (2 * P.GENERIC_CT[2])
    assert P.GENERIC_PD_RANGE[0] < vertex < P.GENERIC_PD_RANGE[1]
    ct_hi, cp_hi = P.generic_static_coefficients(d, np.array([vertex, 1.2, 2.0]) * d, 2, w)
    assert_allclose(ct_hi, ct_hi[0], rtol=1e-12)
    assert cp_hi[1] > cp_hi[0]
    _, cp_end = P.generic_static_coefficients(d, P.GENERIC_PD_RANGE[1] * d, 2, w)
    assert_allclose(cp_hi[2], cp_end, rtol=1e-12)
    ct_lo, _ = P.generic_static_coefficients(d, np.array([0.05, P.GENERIC_PD_RANGE[0]]) * d, 2, w)
    assert ct_lo[0] > 0 and ct_lo[0] == ct_lo[1]


def test_reynolds_term_saturates_for_thrust_not_for_power():
    d = 20 * u.INCH
    ref = P.GENERIC_RE_REFERENCE / d**2  # speed [rad/s] of n D^2 = reference
    x = np.array([1.0, P.GENERIC_RE_CLIP["ct"][1], 5.0, 10.0, P.GENERIC_RE_CLIP["cp"][1], 50.0])
    ct, cp = P.generic_static_coefficients(d, 0.33 * d, 2, x * ref)
    # CT rises with the fitted slope up to the edge of the UIUC data, then stays.
    assert_allclose(ct[1] / ct[0], P.GENERIC_RE_CLIP["ct"][1] ** P.GENERIC_RE_EXPONENT[0], rtol=1e-12)
    assert_allclose(ct[1:], ct[1], rtol=1e-12)
    # CP keeps falling with the fitted slope (friction drag) up to its own clip.
    assert_allclose(cp[3] / cp[2], 2.0 ** P.GENERIC_RE_EXPONENT[1], rtol=1e-12)
    assert cp[4] < cp[3] and cp[5] == cp[4]


def test_class_of_materials():
    cls = P.propeller_class(["carbon fibre", "CF", "plastic", None, "glass-fibre nylon", "polycarbonate", "carbon-reinforced plastic"])
    assert list(cls) == ["carbon", "carbon", "other", "other", "other", "other", "carbon"]
