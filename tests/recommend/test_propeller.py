"""Propeller tables: measured data first, computed data never, the calibrated generic model else."""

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
    assert list(t.source) == ["measured", "generic", "generic"]
    ct, cp = t.coefficients(np.array([0, 0, 0, 0]), np.array([3000.0, 5000.0, 1000.0, 20000.0]) * u.RPM)
    # Grid points fall between the measured ones; log-rpm interpolation on a 48-point grid
    # reproduces the measured values to the grid's linear-interpolation error (< 1e-3).
    assert_allclose(ct[:2], [0.10, 0.11], atol=1e-3)
    assert_allclose(ct[2:], [0.10, 0.12], atol=1e-12)  # held constant outside the measured range
    assert_allclose(cp[:2], [0.040, 0.042], atol=5e-4)


def test_computed_tables_are_never_used():
    t = P.propeller_table(_props(), _perf(measured=False))
    assert list(t.source) == ["generic"] * 3


def test_carbon_calibration_is_applied_per_class():
    props = _props()
    raw = P.propeller_table(props, calibrate=False)
    cal = P.propeller_table(props)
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
    # At the median UIUC point the 2-blade fit is its own regression line.
    ct0, cp0 = P.generic_static_coefficients(9 * u.INCH, 4.5 * u.INCH, 2, 4472 * u.RPM)
    assert_allclose(ct0, P.GENERIC_CT[0] + P.GENERIC_CT[1] * 0.5, rtol=1e-12)
    assert_allclose(cp0, P.GENERIC_CP[0] + P.GENERIC_CP[1] * 0.25, rtol=1e-12)


def test_class_of_materials():
    cls = P.propeller_class(["carbon fibre", "CF", "plastic", None, "glass-fibre nylon"])
    assert list(cls) == ["carbon", "carbon", "other", "other", "other"]
