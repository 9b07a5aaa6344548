"""Reference: mission-profile effects the paper reports (Vu et al. 2019, sec. 4).

Validation of directions, not of numbers (the paper prints the trends, in figures):
spraying needs less than hovering with the full payload all the time; forward flight at
spraying speed needs less power than hover (induced power falls faster than parasitic
power grows at 8 m/s); time at full throttle raises the capacity. The agriculture
quadcopter of Table 1 also closes with the inputs of examples/agri-quad.toml.
"""

from __future__ import annotations

from dataclasses import replace

import pytest

from rotorbase.regressions import load_lawset
from rotorbase.sizing import Mission, size_many
from rotorbase.sizing.mission import Segment


@pytest.fixture(scope="module")
def results(repo):
    quad = Mission.from_toml(repo / "examples" / "agri-quad.toml")
    spray = Mission.from_toml(repo / "examples" / "agri-quad-spraying.toml")
    hover_spray = replace(spray, profile=(replace(spray.profile[0], speed=0.0), spray.profile[1]))
    fwd = replace(quad, profile=(Segment("forward", duration=900.0, speed=8.0),))
    ms = [quad, spray, hover_spray, fwd]
    res, _ = size_many(ms, load_lawset("vu2019"))
    return dict(zip(("hover", "spray", "hover_spray", "forward"), res))


def test_agri_quad_closes(results):
    r = results["hover"]
    assert 15 < r.gtow < 35
    assert r.battery_rule.startswith("12S")


def test_spraying_needs_less_than_full_payload_hover(results):
    assert results["spray"].gtow < results["hover"].gtow
    assert results["spray"].battery_capacity < results["hover"].battery_capacity
    assert results["hover_spray"].gtow < results["hover"].gtow


def test_forward_flight_needs_less_than_hover(results):
    assert results["forward"].gtow < results["hover"].gtow
    assert results["forward"].battery_capacity < results["hover"].battery_capacity
    seg = results["spray"].segments[0]
    assert seg["tilt_deg"] > 0


def test_payload_drop_shows_in_segments(results):
    s = results["spray"].segments
    assert s[1]["mass_start_kg"] == pytest.approx(s[0]["mass_start_kg"] - 10.0, rel=1e-9)
