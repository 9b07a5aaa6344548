"""Validation on real catalogs (../shared/data): the refits land near the paper's laws.

Loose by nature: the paper fitted 2018 eCalc/DriveCalc/Tattu/HobbyKing data by hand,
the shared folder holds DriveCalc 2006-2015 and other catalogs, so only the physics
(exponents near the paper's, masses within the scatter) is checked, not coefficients.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from rotorbase.regressions import builtin_laws
from rotorbase.regressions.fit import FitOptions, fit_law

pytestmark = [pytest.mark.shared_data, pytest.mark.slow]


@pytest.fixture(scope="module")
def drivecalc(shared_data):
    from rotorbase.catalog.validate import validate
    from rotorbase.plugins import registry

    path = shared_data / "drivecalc" / "DCbase.dcd"
    if not path.exists():
        pytest.skip("DriveCalc database not in the shared data")
    tables = registry.get("drivecalc").read(path).tables
    out = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for kind in ("motor", "esc"):
            out[kind] = validate(kind, tables[kind])[0]
    return out


def test_drivecalc_motor_resistance_near_paper(drivecalc):
    law = builtin_laws().laws["motor_resistance"]
    res = fit_law(law, drivecalc["motor"], FitOptions(robust="huber", bootstrap=50))
    st = res.law.stats_dict()
    assert st["n"] > 1500  # about 1,970 motors with mass and Rm
    # the paper's exponent -0.8896 within 0.15 (the bootstrap interval is about +-0.04)
    assert abs(res.law.coef()["exponent"] + 0.8896) < 0.15
    assert st["n_outliers"] > 0  # DriveCalc holds gross Rm outliers (up to 14 ohm)
    assert 0.3 < res.law.spread < 1.2


def test_drivecalc_esc_mass_near_paper(drivecalc):
    law = builtin_laws().laws["esc_mass"]
    res = fit_law(law, drivecalc["esc"], FitOptions(robust="huber", bootstrap=50))
    # slope in g/A within 20 % of the paper's 0.9546 (different ESC generations)
    np.testing.assert_allclose(res.law.coef()["slope"], 0.9546, rtol=0.2)
