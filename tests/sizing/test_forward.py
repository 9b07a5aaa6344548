"""Forward flight: component drag, trim and Glauert's inclined inflow."""

from __future__ import annotations

import numpy as np
import pytest

from rotorbase.sizing import forward as fw
from rotorbase.sizing.mission import Airframe


def test_glauert_limits():
    t, a, rho = 50.0, 0.45, 1.225
    vh = fw.hover_induced_velocity(t, a, rho)
    assert fw.glauert_induced_velocity(t, a, 0.0, 0.0, rho) == pytest.approx(vh, rel=1e-12)
    # high speed: v_i -> v_h^2 / V
    assert fw.glauert_induced_velocity(t, a, 200.0, 0.0, rho) == pytest.approx(vh**2 / 200.0, rel=1e-3)
    # axial climb (tilt 90 deg): v = -V/2 + sqrt(V^2/4 + v_h^2)
    vc = 3.0
    assert fw.glauert_induced_velocity(t, a, vc, np.pi / 2, rho) == pytest.approx(-vc / 2 + np.sqrt(vc**2 / 4 + vh**2), rel=1e-12)


def test_forward_power_reduces_to_hover_and_falls_at_moderate_speed():
    t, a, p_h, w, r = 50.0, 0.45, 600.0, 300.0, 0.38
    p0 = fw.forward_power(p_h, t, a, 0.0, 0.0, w, r)["power"]
    assert p0 == pytest.approx(p_h, rel=1e-12)
    p8 = fw.forward_power(p_h, t, a, 8.0, np.radians(3.0), w, r)["power"]
    assert p8 < p_h  # induced power falls faster than the parasitic power grows


def test_trim():
    tilt, thrust = fw.trim(100.0, 10.0)
    assert np.tan(tilt) == pytest.approx(0.1)
    assert thrust == pytest.approx(np.hypot(100, 10))


def test_drag_areas():
    assert fw.arm_yaw_factor(4) == pytest.approx(4 * np.sin(np.pi / 4) ** 3)
    assert fw.arm_yaw_factor(np.array([4, 8])).shape == (2,)
    d = 0.762
    dims = fw.resolve_airframe(Airframe(), d, 4, liquid_volume=0.01)
    assert dims["arm_length"] == pytest.approx(d * 1.1 / (2 * np.sin(np.pi / 4)))
    assert dims["arm_diameter"] == pytest.approx(0.06 * d)
    da = fw.drag_area(dims, 4)
    parts = sum(da[k] for k in ("arms", "legs", "motors", "body", "tank"))
    assert da["total"] == pytest.approx(parts)
    assert da["tank"] > 0
    assert fw.parasitic_drag(8.0, da["total"]) == pytest.approx(0.5 * 1.225 * 64 * da["total"])
    given = fw.resolve_airframe(Airframe(arm_length=0.5), d, 4)
    assert given["arm_length"] == 0.5
