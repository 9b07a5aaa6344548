"""GTOW closure: the root closes the mass balance; batch and scalar paths agree; failures explain."""

from __future__ import annotations


import numpy as np
import pytest

from rotorbase.errors import SizingError
from rotorbase.regressions import load_lawset
from rotorbase.sizing.closure import size, size_many
from rotorbase.sizing.mission import Mission

QUAD = {
    "payload_mass": "2 kg", "avionics_mass": "200 g", "avionics_power": "10 W", "flight_time": "12 min",
    "vehicle": {"rotor_count": 4}, "propeller": {"diameter": "15 in", "pitch": "5 in"}, "battery": {"cells": 6},
}


def quad(**over):
    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in QUAD.items()}
    for k, v in over.items():
        if isinstance(v, dict):
            data.setdefault(k, {}).update(v)
        else:
            data[k] = v
    return Mission.from_dict(data, source="quad")


@pytest.fixture(scope="module")
def laws():
    return load_lawset("vu2019")


@pytest.fixture(scope="module")
def base(laws):
    return size(quad(), laws)


def test_mass_balance_closes(base, laws):
    parts = sum(base.mass_breakdown().values())
    # brentq xtol 1e-7 kg on the GTOW
    assert parts == pytest.approx(base.gtow, abs=1e-6)
    assert base.structure_mass == pytest.approx(0.20 * base.gtow)
    assert base.motor_mass == pytest.approx(laws.motor_mass(base.max_power / 4), rel=1e-9)
    assert base.esc_mass == pytest.approx(laws.esc_mass(base.max_continuous_current), rel=1e-9)
    assert base.battery_mass == pytest.approx(laws.battery_mass(base.battery_capacity, 6), rel=1e-9)
    assert base.hover_thrust * 4 == pytest.approx(base.gtow * 9.80665, rel=1e-6)
    assert base.max_thrust == pytest.approx(1.8 * base.gtow * 9.80665, rel=1e-6)
    assert base.hover_time == pytest.approx(base.flight_time, rel=1e-6)  # hover-only mission
    assert base.ok


def test_batch_equals_scalar(laws):
    ms = [quad(payload_mass=f"{p} kg") for p in (1.0, 2.0, 3.0)]
    vec, _ = size_many(ms, laws)
    loop, _ = size_many(ms, laws, vectorised=False)
    for a, b in zip(vec, loop):
        assert a.gtow == pytest.approx(b.gtow, rel=1e-6)  # both solve to 1e-7 kg
    g = [r.gtow for r in vec]
    assert np.all(np.diff(g) > 0)


def test_longer_flight_needs_more(base, laws):
    r = size(base_mission := quad(flight_time="15 min"), laws)
    assert r.gtow > base.gtow and r.battery_capacity > base.battery_capacity
    assert base_mission.flight_time == 900


def test_divergence_raises_with_reasons(laws):
    with pytest.raises(SizingError) as exc:
        size(quad(payload_mass="20 kg", flight_time="60 min"), laws)
    msg = str(exc.value)
    assert "no take-off mass closes" in msg
    assert "Residuals" in msg and "less payload" in msg and "more cells" in msg


def test_full_throttle_share_raises_capacity(base, laws):
    data = {k: v for k, v in QUAD.items() if k != "flight_time"}
    m = Mission.from_dict(dict(data, profile=[{"kind": "hover", "duration": "12 min"},
                                               {"kind": "full_throttle", "share": 0.2}]))
    r = size(m, laws)
    assert r.flight_time == pytest.approx(720)
    assert r.battery_capacity > base.battery_capacity


def test_tip_mach_grows_diameter(laws):
    m = quad(propeller={"diameter": "8 in", "pitch": "2.7 in", "max_diameter": "16 in"}, limits={"tip_mach": 0.45},
             payload_mass="1 kg")
    r = size(m, laws)
    assert r.tip_mach < 0.45
    assert r.diameter > 8 * 0.0254


def test_tip_mach_exceeded_is_reported(laws):
    m = quad(limits={"tip_mach": 0.2})
    with pytest.warns(UserWarning, match="tip Mach"):
        r = size(m, laws)
    assert not r.ok


def test_models_and_recovery(base, laws):
    ms = [quad(electrical={"model": "paper"}), quad(electrical={"motor_model": "first-order"}),
          quad(recovery={"fall_time": "0.5 s", "response_time": "0.5 s", "drag_area": "0.05 m^2"})]
    rs, _ = size_many(ms, laws)
    for r in rs:
        assert 0.8 * base.gtow < r.gtow < 1.25 * base.gtow
    fo = rs[1]
    assert fo.kv_rule.startswith("first-order")
    rec = rs[2]
    assert rec.load_factor > 1.0 and rec.load_factor < 1 + 9.80665 * 0.5 / (9.80665 * 0.5)


def test_result_frames(base):
    d = base.to_dict()
    for key in ("gtow_kg", "battery_capacity_mAh", "battery_mass_kg", "max_continuous_current_A", "max_power_W",
                "kv_rpm_per_V", "motor_mass_kg", "esc_mass_kg", "propeller_mass_kg", "frame_and_wires_mass_kg",
                "hover_rpm", "hover_power_W", "hover_time_min", "tip_mach", "iterations"):
        assert key in d
    f = base.to_frame()
    assert set(f.columns) == {"quantity", "value", "unit"}
    assert f.loc[f.quantity == "gtow", "unit"].item() == "kg"
    assert len(base.segments_frame()) == 1
    with pytest.raises(Exception):
        base.gtow = 1.0  # type: ignore[misc]


def test_climb_costs_energy(base, laws):
    data = {k: v for k, v in QUAD.items() if k != "flight_time"}
    m = Mission.from_dict(dict(data, profile=[{"kind": "climb", "rate": "3 m/s", "duration": "2 min"},
                                               {"kind": "hover", "duration": "10 min"}]))
    r = size(m, laws)
    assert r.flight_time == pytest.approx(720)
    climb, hover = r.segments
    assert climb["shaft_power_W"] > hover["shaft_power_W"]
    assert r.battery_capacity > base.battery_capacity


def test_laws_json_resolves_next_to_the_mission(tmp_path):
    p = tmp_path / "m.toml"
    p.write_text('laws = "fitted.json"\npayload_mass = "1 kg"\nflight_time = "5 min"\n[propeller]\ndiameter = "10 in"\n')
    assert Mission.from_toml(p).laws == str(tmp_path / "fitted.json")


def test_c_rating_can_set_the_capacity(base, laws):
    c_used = base.battery_max_current / (base.battery_capacity / 3600.0)  # C-rate the base design needs
    r = size(quad(battery={"c_rating": 0.8 * c_used}), laws)
    assert r.capacity_rule.startswith("current")
    # the pack is just big enough for the max current at that C-rating
    assert r.battery_current_limit == pytest.approx(r.battery_max_current, rel=1e-8)
    assert r.battery_capacity > base.battery_capacity


def test_paper_circuit_needs_paper_motor(laws):
    from rotorbase.errors import MissionError

    with pytest.raises(MissionError, match="needs motor_model"):
        size(quad(electrical={"model": "paper", "motor_model": "first-order"}), laws)
