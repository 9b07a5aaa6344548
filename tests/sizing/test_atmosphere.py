"""ISA atmosphere against the standard's tabulated values (ISO 2533 / US Std Atm 1976)."""

from __future__ import annotations

import numpy as np
import pytest

from rotorbase.sizing import atmosphere as isa


def test_sea_level():
    assert isa.density() == pytest.approx(1.225, rel=1e-4)
    assert isa.speed_of_sound() == pytest.approx(340.29, rel=1e-4)
    assert isa.dynamic_viscosity() == pytest.approx(1.7894e-5, rel=1e-3)
    assert isa.pressure(0.0) == pytest.approx(101325.0)


def test_tabulated_altitudes():
    # US Standard Atmosphere 1976 (geometric altitude; tables are geopotential, <0.2 % apart below 3 km)
    h = np.array([1000.0, 2000.0, 3000.0])
    np.testing.assert_allclose(isa.density(h), [1.1117, 1.0066, 0.90925], rtol=2e-3)
    np.testing.assert_allclose(isa.temperature(h), [281.65, 275.15, 268.65], rtol=1e-9)


def test_hot_day_is_thinner_and_vectorised():
    rho = isa.density(np.array([0.0, 0.0]), np.array([0.0, 20.0]))
    assert rho[1] == pytest.approx(1.225 * 288.15 / 308.15, rel=1e-4)
    assert isa.pressure(15000.0) < isa.pressure(11000.0)
    with pytest.raises(ValueError):
        isa.density(30000.0)
