"""Verification: the built-in `vu2019` law set against the paper's Table 2.

Source: Vu, Dang & Le Dinh (2019), Table 2 (DJI Agras MG-1, 8 motors, 12S). The paper
prints the component masses to 4-5 significant figures, so 0.1 % is the tolerance of
the printed numbers (e.g. 234.2 g is +-0.05 g = 0.02 %), not of a model: this is a
verification test of the printed equations and of the unit handling.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from rotorbase import units as u
from rotorbase.errors import ExtrapolationWarning, LawError
from rotorbase.regressions import load_lawset

RTOL = 1e-3  # 0.1 %: printed precision of Table 2 (see module docstring)


@pytest.fixture(scope="module")
def laws():
    return load_lawset("vu2019")


def test_table2_motor_mass(laws):
    # eq (1), P_m = 6252 W / 8 motors = 781.5 W per motor
    np.testing.assert_allclose(laws.motor_mass(781.5), 234.2 * u.GRAM, rtol=RTOL)


def test_table2_esc_mass(laws):
    # eq (4) with kappa1 = 1.1 at the per-ESC max continuous current
    np.testing.assert_allclose(laws.esc_mass(25.3), 23.72 * u.GRAM, rtol=RTOL)


def test_table2_battery_mass_12s(laws):
    # 12S = 2 x eq (8)
    np.testing.assert_allclose(laws.battery_mass(13097 * u.MAH, 12), 3326.1 * u.GRAM, rtol=RTOL)
    assert laws.battery_rule(12) == "12S: 2 x 6S packs in series"


def test_table2_propeller_mass(laws):
    # eq (9) with the tables' linear coefficient -0.3171 and kappa2 = 1.1
    np.testing.assert_allclose(laws.propeller_mass(21 * u.INCH), 59.95 * u.GRAM, rtol=RTOL)
    # Table 3 (30 in quadcopter) prints 125.84 g for the same law
    np.testing.assert_allclose(laws.propeller_mass(30 * u.INCH), 125.84 * u.GRAM, rtol=RTOL)


def test_table2_mass_sum(laws):
    # The paper's own closure check: 10000 + 386 + battery + 0.25 x 21700 + 8 x (motor + ESC + prop) = 21680 g
    per_rotor = laws.motor_mass(781.5) + laws.esc_mass(25.3) + laws.propeller_mass(21 * u.INCH)
    total = 10.0 + 0.386 + laws.battery_mass(13097 * u.MAH, 12) + 0.25 * 21.7 + 8 * per_rotor
    np.testing.assert_allclose(total, 21.680, rtol=RTOL)


def test_vectorised_and_scalar_agree(laws):
    p = np.array([100.0, 781.5, 5000.0])
    np.testing.assert_allclose(laws.motor_mass(p), [laws.motor_mass(x) for x in p], rtol=1e-15)
    cap = np.array([2200, 5000, 13097]) * u.MAH
    s = np.array([3, 4, 12])
    np.testing.assert_allclose(laws.battery_mass(cap, s), [laws.battery_mass(c, n) for c, n in zip(cap, s)], rtol=1e-15)
    assert isinstance(laws.motor_mass(781.5), float)


def test_printed_laws_in_si(laws):
    # eq (2) at 234.2 g; eq (3) and (5) as printed, returned in ohm
    np.testing.assert_allclose(laws.motor_resistance(0.2342), 4.489 * 234.2**-0.8896, rtol=1e-12)
    np.testing.assert_allclose(laws.esc_resistance(25.3), 0.09619 * 25.3**-0.779, rtol=1e-12)
    np.testing.assert_allclose(laws.battery_resistance(13097 * u.MAH, 12), 16.797 * 13097**-1.009, rtol=1e-12)


def test_battery_rules(laws):
    assert laws.battery_rule(6) == "6S: fitted 6S law"
    assert laws.battery_rule(7) == "7S: 1 x 4S + 1 x 3S packs in series"
    assert laws.battery_rule(8) == "8S: 2 x 4S packs in series"
    assert "scaled per cell" in laws.battery_rule(5)
    c = 5000 * u.MAH
    np.testing.assert_allclose(laws.battery_mass(c, 8), 2 * laws.battery_mass(c, 4), rtol=1e-12)
    np.testing.assert_allclose(laws.battery_mass(c, 5), 5 / 6 * laws.battery_mass(c, 6), rtol=1e-12)
    with pytest.raises(LawError, match="whole cell counts"):
        laws.battery_mass(c, 2.5)


def test_extrapolation_warns_once_naming_law_value_domain(laws):
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        laws.propeller_mass(np.array([3.0, 10.0, 40.0]) * u.INCH)
    ex = [w for w in rec if issubclass(w.category, ExtrapolationWarning)]
    assert len(ex) == 1
    msg = str(ex[0].message)
    assert "propeller_mass" in msg and "diameter = 3 in" in msg and "domain 5 to 30 in" in msg
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        laws.propeller_mass(21 * u.INCH)  # inside: no warning


def test_spread_and_roles(laws):
    for role in ("motor_mass", "motor_resistance", "esc_resistance", "esc_mass", "battery_resistance", "battery_mass", "propeller_mass"):
        assert laws.spread(role) > 0
    with pytest.raises(LawError, match="no law for 'motor_no_load_current'"):
        laws.motor_no_load_current(0.2)


def test_series_in_series_out(laws):
    import pandas as pd

    p = pd.Series([781.5, 100.0], index=["mg1", "small"])
    out = laws.motor_mass(p)
    assert isinstance(out, pd.Series) and list(out.index) == ["mg1", "small"]
    np.testing.assert_allclose(out["mg1"], 0.2342, rtol=RTOL)
