"""Drela first-order motor model and the motor + propeller operating point."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from rotorbase import units as u
from rotorbase.errors import ConvergenceError
from rotorbase.sizing import motor as mm

KV = 100 * u.KV_RPM_PER_V
RM = 0.1
I0 = 0.8

pos = st.floats(min_value=1e-3, max_value=1e3, allow_nan=False)


@given(current=pos, kv=st.floats(10, 5000), i0=st.floats(0, 5))
def test_torque_and_current_are_inverse(current, kv, i0):
    kv = kv * u.KV_RPM_PER_V
    q = mm.motor_torque(current, kv, i0)
    # Round trip at double precision (a few ulps of the larger of the two terms).
    assert_allclose(mm.motor_current(q, kv, i0), current, rtol=1e-12, atol=1e-12 * i0)


@given(current=pos, omega=st.floats(1, 1e4), kv=st.floats(10, 5000), rm=st.floats(1e-3, 1.0))
def test_voltage_and_speed_are_inverse(current, omega, kv, rm):
    kv = kv * u.KV_RPM_PER_V
    v = mm.motor_voltage(current, omega, kv, rm)
    assert_allclose(mm.motor_speed(v, current, kv, rm), omega, rtol=1e-9)


@given(current=st.floats(1.0, 100), omega=st.floats(50, 5000))
def test_efficiency_is_shaft_over_electrical_power(current, omega):
    v = mm.motor_voltage(current, omega, KV, RM)
    shaft = mm.motor_torque(current, KV, I0) * omega
    assert_allclose(mm.motor_efficiency(current, v, RM, I0), shaft / (v * current), rtol=1e-12)


def test_no_load_current_scaling():
    ref = 5000 * u.RPM
    assert_allclose(mm.no_load_current_at_speed(1.0, ref, ref), 1.0)
    assert_allclose(mm.no_load_current_at_speed(1.0, 4 * ref, ref, 0.5), 2.0)
    # Unknown reference voltage keeps I0 constant.
    assert_allclose(mm.no_load_current_at_speed(1.0, 4 * ref, np.nan), 1.0)


def test_operating_point_constant_cp_matches_the_quadratic():
    """With CP constant and I0 constant, torque balance is a quadratic in omega (exact)."""
    d, cp, v = 0.762, 0.04, 44.4
    kq = cp * 1.225 * d**5 / (2 * np.pi) ** 3
    # (V - w/Kv)/R - I0 = kq w^2 Kv  ->  kq Kv R w^2 + w/Kv + I0 R - V = 0
    a, b, c = kq * KV * RM, 1 / KV, I0 * RM - v
    w_exact = (-b + np.sqrt(b * b - 4 * a * c)) / (2 * a)
    op = mm.operating_point(v, KV, RM, I0, d, cp)
    assert_allclose(op["rotational_speed"], w_exact, rtol=1e-8)  # bisection to xtol 1e-9


def test_operating_point_is_vectorised_and_balances_torque():
    v = np.array([[22.2], [44.4]])
    thr = np.array([0.5, 0.75, 1.0])
    cp = lambda w: 0.03 + 1e-6 * w  # noqa: E731  a CP that varies with speed
    op = mm.operating_point(v, KV, RM, I0, 0.6, cp, thrust_coefficient=0.09, throttle=thr, series_resistance=0.01)
    assert op["rotational_speed"].shape == (2, 3)
    w = op["rotational_speed"]
    q_prop = mm.propeller_torque(cp(w), w, 0.6)
    q_motor = mm.motor_torque(op["motor_current"], KV, I0)
    assert_allclose(q_motor, q_prop, rtol=1e-6)
    assert np.all(np.diff(w, axis=1) > 0) and np.all(np.diff(w, axis=0) > 0)  # more voltage, more speed
    assert_allclose(op["supply_current"], thr * op["motor_current"])


def test_hover_point_inverts_the_operating_point():
    ct, cp, d, v = 0.08, 0.035, 0.5, 22.2
    op = mm.operating_point(v, KV * 2, RM, I0, d, cp, thrust_coefficient=ct, throttle=0.7, series_resistance=0.005)
    hp = mm.hover_point(op["thrust"], KV * 2, RM, I0, d, ct, cp, supply_voltage=v, series_resistance=0.005)
    assert_allclose(hp["rotational_speed"], op["rotational_speed"], rtol=1e-8)
    assert_allclose(hp["throttle"], 0.7, rtol=1e-6)
    assert_allclose(hp["motor_current"], op["motor_current"], rtol=1e-6)


def test_operating_point_that_cannot_start_raises():
    with pytest.raises(ConvergenceError, match="cannot start"):
        mm.operating_point(0.05, KV, RM, 1.0, 0.5, 0.03)  # V / R = 0.5 A < I0


@settings(max_examples=30, deadline=None)
@given(v=st.floats(5, 60), d=st.floats(0.1, 1.0))
def test_thrust_grows_with_voltage(v, d):
    a = mm.operating_point(v, KV, RM, I0, d, 0.04, thrust_coefficient=0.1)
    b = mm.operating_point(1.1 * v, KV, RM, I0, d, 0.04, thrust_coefficient=0.1)
    assert b["thrust"] > a["thrust"]
