"""Reference: the sizing of Vu, Dang & Le Dinh (2019), Tables 1-2 (DJI Agras MG-1).

Source: N.A. Vu, D.K. Dang, T. Le Dinh, Aerosp. Sci. Technol. 90 (2019) 314-326, Table 2
(calculated by the paper, and given by DJI). Two kinds of checks:

* validation (loose): the GTOW rotorbase computes from Table 1 and the inputs chosen in
  examples/mg1.toml (the paper does not give N_b, Cl_alpha, Cd0, b, f, I_0, M_crit, the
  atmosphere) lies within 5 % of the paper's 21680 g and of DJI's 22500 g. 5 % is the
  acceptance band of the issue: the performance side depends on those unpublished
  inputs (cd0 0.010 -> 0.015 moves the GTOW from 21.6 to 22.8 kg).
* verification (tight): the component masses follow from the computed power and current
  exactly as in Table 2 (motor mass from the max power per motor, ESC mass from the max
  current per ESC, battery = 2 x eq 8, 59.95 g propellers at 21 in, frames and wires
  25 % of GTOW), and the printed Table 2 masses reproduce from the printed power and
  current to the paper's rounding.
"""

from __future__ import annotations

import pytest

from rotorbase.regressions import load_lawset
from rotorbase.sizing import Mission, size
from rotorbase.units import MAH

PAPER_GTOW, DJI_GTOW = 21.680, 22.500  # kg


@pytest.fixture(scope="module")
def laws():
    return load_lawset("vu2019")


@pytest.fixture(scope="module")
def mg1(repo, laws):
    return size(Mission.from_toml(repo / "examples" / "mg1.toml"), laws)


def test_gtow_within_5_percent_of_paper_and_dji(mg1):
    assert abs(mg1.gtow / PAPER_GTOW - 1) <= 0.05
    assert abs(mg1.gtow / DJI_GTOW - 1) <= 0.05


def test_component_masses_follow_table2_rules(mg1, laws):
    n = 8
    assert mg1.motor_mass == pytest.approx(laws.motor_mass(mg1.max_power / n), rel=1e-12)
    assert mg1.esc_mass == pytest.approx(laws.esc_mass(mg1.max_continuous_current), rel=1e-12)
    cap_mah = mg1.battery_capacity / MAH
    assert mg1.battery_mass == pytest.approx(2 * (0.1169 * cap_mah + 132) * 1e-3, rel=1e-12)  # 12S = 2 x eq 8
    assert mg1.battery_rule.startswith("12S: 2 x 6S")
    assert mg1.propeller_mass * 1e3 == pytest.approx(59.95, abs=0.01)  # eq 9 at 21 in, kappa2 = 1.1
    assert mg1.frame_and_wires_mass == pytest.approx(0.25 * mg1.gtow, rel=1e-12)
    total = 10.0 + 0.386 + mg1.battery_mass + n * (mg1.motor_mass + mg1.esc_mass + mg1.propeller_mass) + 0.25 * mg1.gtow
    assert total == pytest.approx(mg1.gtow, abs=1e-6)  # closure tolerance 1e-7 kg


def test_table2_masses_from_printed_power_and_current(laws):
    # Table 2's own numbers through the same laws: rounding of the paper's printed values
    assert laws.motor_mass(6252 / 8) * 1e3 == pytest.approx(234.2, abs=0.05)
    assert laws.esc_mass(25.3) * 1e3 == pytest.approx(23.72, abs=0.005)
    assert laws.battery_mass(13097 * MAH, 12) * 1e3 == pytest.approx(3326.1, abs=0.05)
    total = 10000 + 386 + 3326.1 + 8 * (234.2 + 23.72 + 59.95) + 0.25 * 21700
    assert total == pytest.approx(21680.1, abs=0.05)


def test_performance_side_is_plausible(mg1):
    # loose: the paper's unpublished inputs drive these (Table 2: 13097 mAh, 25.3 A, 6252 W, 113.5 rpm/V;
    # DJI 12000 mAh, 25 A, 6400 W, 130 rpm/V)
    assert 10000 < mg1.battery_capacity / MAH < 16000
    assert 15 < mg1.max_continuous_current < 30
    assert 5000 < mg1.max_power < 8000
    assert 100 < mg1.kv / (2 * 3.141592653589793 / 60) < 150
    assert mg1.tip_mach < 0.7
